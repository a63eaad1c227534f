#!/usr/bin/env python3
"""A large map against an exact smaller one by subsampling: pixel (F r + o, F c + o) of the
large map and pixel (r, c) of the small one must have the same centre (basin --box chosen so;
BENCHMARKS.md, "Refined basin maps"). Prints how many of the subsampled pixels have equal
labels and attractor ids, and the attractors' fractions and positions in both summaries.
Standard library only.

usage: scripts/subsample-compare.py LARGE_PREFIX SMALL_PREFIX F O
"""
import array
import ast
import json
import sys
from pathlib import Path


def npy(path, code):
    data = Path(path).read_bytes()
    assert data[:6] == b"\x93NUMPY", path
    (hlen, start) = (int.from_bytes(data[8:10], "little"), 10) if data[6] == 1 else (int.from_bytes(data[8:12], "little"), 12)
    header = ast.literal_eval(data[start:start + hlen].decode("latin1"))
    a = array.array(code)
    a.frombytes(data[start + hlen:])
    return header["shape"], a


def main():
    large, small, f, o = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    (lh, lw), ll = npy(f"{large}.labels.npy", "B")
    _, la = npy(f"{large}.attractor.npy", "i")
    (sh, sw), sl = npy(f"{small}.labels.npy", "B")
    _, sa = npy(f"{small}.attractor.npy", "i")
    assert lh == f * sh and lw == f * sw, (lh, lw, sh, sw)
    same = 0
    for r in range(sh):
        for c in range(sw):
            i, j = (f * r + o) * lw + f * c + o, r * sw + c
            same += ll[i] == sl[j] and la[i] == sa[j]
    n = sh * sw
    print(f"{same} of {n} subsampled pixels equal ({100 * same / n:.4f}%), {n - same} differ")
    ls = json.loads(Path(f"{large}.manifest.json").read_text())
    ss = json.loads(Path(f"{small}.manifest.json").read_text())
    for a, b in zip(ls["attractors"], ss["attractors"]):
        d = max(abs(x - y) for x, y in zip(a["position"], b["position"]))
        print(f"attractor {a['id']}: fraction {a['fraction']:.6f} vs {b['fraction']:.6f}, position differs by {d:.1e}")
    print(f"attractors: {len(ls['attractors'])} vs {len(ss['attractors'])}")


if __name__ == "__main__":
    main()
