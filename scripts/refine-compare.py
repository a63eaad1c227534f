#!/usr/bin/env python3
"""Refined basin maps beside exact ones, through the real binary: for each case, runs
`navfield basin` without --refine, then with it once per variant, and prints for each
variant the share of pixels with equal labels (outcome and attractor), the largest
difference of a fraction, the agent-steps ratio, the stalled pixels' agent-steps ratio and
both wall times. Standard library only.

usage: scripts/refine-compare.py NAVFIELD OUTDIR RES CASE... [-- FLAGS FOR ALL RUNS] [++ VARIANT FLAGS]...
a CASE is WORLD.toml:FIELD (k = 15), e.g. worlds/eight.toml:navigation; each `++` starts a
variant (flags added to --refine), e.g. `++ --refine-spacing 16 ++ --refine-margin 2`;
without one, the defaults. A variant whose first word is `exact` runs without --refine,
e.g. `++ exact --stop-at-equilibria`; an empty one (`++` alone) is the refined defaults.
"""
import ast
import json
import struct
import subprocess
import sys
from pathlib import Path


def npy(path):
    data = Path(path).read_bytes()
    assert data[:6] == b"\x93NUMPY", path
    if data[6] == 1:
        (hlen,) = struct.unpack("<H", data[8:10])
        start = 10
    else:
        (hlen,) = struct.unpack("<I", data[8:12])
        start = 12
    header = ast.literal_eval(data[start:start + hlen].decode("latin1"))
    body = data[start + hlen:]
    code = {"|u1": "B", "<i4": "i", "<u4": "I"}[header["descr"]]
    n = len(body) // struct.calcsize(code)
    return struct.unpack(f"<{n}{code}", body)


def run(navfield, world, field, res, prefix, extra):
    cmd = [navfield, "basin", world, "--field", field, "--k", "15", "--res", str(res), "--quiet",
           "--out", f"{prefix}.png", "--json", f"{prefix}.json", "--npy", prefix] + extra
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    summary = json.loads(Path(f"{prefix}.json").read_text())
    return summary, npy(f"{prefix}.labels.npy"), npy(f"{prefix}.attractor.npy"), npy(f"{prefix}.steps.npy")


STALLED = 4


def stalled_steps(labels, steps):
    return sum(s for l, s in zip(labels, steps) if l == STALLED)


def main():
    args = sys.argv[1:]
    variants = []
    has_variants = "++" in args
    while "++" in args:
        at = len(args) - 1 - args[::-1].index("++")
        variants.insert(0, args[at + 1:])
        args = args[:at]
    variants = variants if has_variants else [[]]
    both = []
    if "--" in args:
        both = args[args.index("--") + 1:]
        args = args[:args.index("--")]
    navfield, out, res, cases = args[0], Path(args[1]), int(args[2]), args[3:]
    out.mkdir(parents=True, exist_ok=True)
    print("| world | field | res | flags | equal labels | differing px | max fraction diff | agent-steps ratio "
          "| stalled px agent-steps ratio | audit sample / mismatches | exact s | variant s |")
    print("| --- | --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for case in cases:
        world, field = case.rsplit(":", 1)
        tag = f"{Path(world).stem}-{field}-{res}"
        e, el, ea, es = run(navfield, world, field, res, str(out / f"{tag}-exact"), both)
        e_stalled = stalled_steps(el, es)
        for n_variant, extra in enumerate(variants):
            exact = extra[:1] == ["exact"]
            flags = " ".join(extra) if exact else "--refine " + " ".join(extra)
            extra = extra[1:] if exact else ["--refine"] + extra
            name = f"{tag}-variant{n_variant}"
            r, rl, ra, rs = run(navfield, world, field, res, str(out / name), both + extra)
            n = len(el)
            diff = sum(1 for i in range(n) if el[i] != rl[i] or ea[i] != ra[i])
            fdiff = max(abs(e["fractions"][k] - r["fractions"][k]) for k in e["fractions"])
            for a, b in zip(e["attractors"], r["attractors"]):
                fdiff = max(fdiff, abs(a["fraction"] - b["fraction"]))
            if len(e["attractors"]) != len(r["attractors"]):
                fdiff = float("nan")
            audit = r["refinement"]["audit"] if r["refinement"] else None
            audit = f"{audit['sample']} / {audit['mismatches']}" if audit else "-"
            stalled = f"{stalled_steps(rl, rs) / e_stalled:.4f}" if e_stalled else "-"
            print(f"| {Path(world).name} | {field} | {res} | {flags.strip()} | {100 * (1 - diff / n):.4f}% | {diff} "
                  f"| {fdiff:.1e} | {r['agent_steps'] / e['agent_steps']:.4f} | {stalled} "
                  f"| {audit} | {e['wall_seconds']:.2f} | {r['wall_seconds']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
