#!/usr/bin/env python3
"""CPU seconds of `navfield continue` over k = 1..100:1 on the paper's random worlds, traced
curves against the search at every k (--scan-every-k), side by side: each world-field runs
both ways one after the other, so machine load falls on both alike.

    python3 scripts/continue-bench.py [--m 2..7] [--trials 4] [--seed 1] [--bin target/release/navfield]

Prints one line per world-field (both CPU times, both k*) and the totals and their ratio.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile


def cpu_of(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--m", default="2..7", help="obstacle counts, A..B")
    p.add_argument("--trials", type=int, default=4, help="trials per m")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--k", default="1..100:1")
    p.add_argument("--bin", default="target/release/navfield")
    a = p.parse_args()
    lo, hi = (int(v) for v in a.m.split(".."))
    totals = {"curves": 0.0, "scan": 0.0}
    with tempfile.TemporaryDirectory() as d:
        for m in range(lo, hi + 1):
            for trial in range(a.trials):
                world = os.path.join(d, f"w{m}-{trial}.toml")
                subprocess.run([a.bin, "random", "--m", str(m), "--seed", str(a.seed), "--trial", str(trial),
                                "--out", world], check=True, stdout=subprocess.DEVNULL)
                for field in ["navigation", "corrected"]:
                    row = []
                    for name, extra in [("curves", []), ("scan", ["--scan-every-k"])]:
                        out = os.path.join(d, f"c-{name}.csv")
                        js = os.path.join(d, f"c-{name}.json")
                        for f in (out, out + ".json", js):
                            if os.path.exists(f):
                                os.remove(f)
                        cmd = [a.bin, "continue", world, "--field", field, "--k", a.k, "--out", out,
                               "--json", js, "--quiet", "--backend", "cpu", *extra]
                        t = cpu_of(cmd)
                        totals[name] += t
                        c = json.load(open(js))
                        row.append((t, c["critical_k"]["k_star"], c["critical_k"]["status"], c["method"]))
                    (tc, kc, sc, mc), (ts, ks, ss, _) = row
                    print(f"m={m} trial={trial} {field:10} curves {tc:6.3f} s ({mc}: {sc} {kc})"
                          f"  scan {ts:6.3f} s ({ss} {ks})", flush=True)
    n = (hi - lo + 1) * a.trials * 2
    print(f"{n} world-fields: curves {totals['curves']:.1f} CPU-s ({totals['curves'] / n:.3f} per world-field),"
          f" scan {totals['scan']:.1f} CPU-s ({totals['scan'] / n:.3f}); ratio {totals['scan'] / totals['curves']:.1f}")


if __name__ == "__main__":
    sys.exit(main())
