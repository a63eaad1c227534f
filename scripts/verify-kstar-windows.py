#!/usr/bin/env python3
"""Checks a sample of the windows of spurious stability of a critical-k table by searches at
fixed k: inside a window (at its midpoint) `navfield equilibria` must find a spurious stable
equilibrium, and in the gap between two consecutive windows of one world (at its midpoint)
none. And a sample of the rises of their count: for a world with one, `navfield continue`
gives the births and deaths of its stable branches, and a search midway between the first
rise and the next such event must find more spurious minima than one midway between the
event before it and the rise. Windows are drawn from those inside the range (opened by a birth and closed by a death)
of rows whose method is `curves`; half of them from those that hold no integer k (the scanned
values of the default range 1..100:1) where there are enough.

    python3 scripts/verify-kstar-windows.py TABLE.csv [--sample 200] [--seed 1] [--bin target/release/navfield]

Prints each failure and the counts confirmed.
"""
import argparse
import csv
import json
import os
import random
import subprocess
import sys
import tempfile

FIELD_FLAGS = {
    "navigation": ["--field", "navigation"],
    "corrected": ["--field", "corrected"],
    "corrected+outer": ["--field", "corrected", "--outer-barrier", "on"],
}


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def windows(row):
    return [tuple(map(float, w.split(":"))) for w in row["windows"].split(";")] if row["windows"] else []


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("table")
    p.add_argument("--sample", type=int, default=200, help="windows and gaps to check, each")
    p.add_argument("--seed", type=int, default=1, help="the table's sweep seed")
    p.add_argument("--draw", type=int, default=1, help="seed of the sample's draw")
    p.add_argument("--k-first", type=float, default=1.0)
    p.add_argument("--k-last", type=float, default=100.0)
    p.add_argument("--bin", default="target/release/navfield")
    a = p.parse_args()
    rows = [r for r in csv.DictReader(open(a.table)) if r["method"] == "curves"]
    inside, gaps = [], []
    for r in rows:
        ws = windows(r)
        inside += [(r, w) for w in ws if w[0] > a.k_first and w[1] < a.k_last]
        gaps += [(r, (ws[i][1], ws[i + 1][0])) for i in range(len(ws) - 1)]
    rng = random.Random(a.draw)
    between = [(r, w) for r, w in inside if int(w[1]) < w[0]]
    others = [(r, w) for r, w in inside if int(w[1]) >= w[0]]
    half = min(len(between), a.sample // 2)
    chosen = rng.sample(between, half) + rng.sample(others, min(len(others), a.sample - half))
    chosen_gaps = rng.sample(gaps, min(len(gaps), a.sample))
    rising = rng.sample([r for r in rows if int(r["rises"]) > 0], min(a.sample, sum(int(r["rises"]) > 0 for r in rows)))
    counts = {"window": [0, 0], "gap": [0, 0], "rise": [0, 0]}
    with tempfile.TemporaryDirectory() as d:
        world, ej = os.path.join(d, "w.toml"), os.path.join(d, "e.json")
        for kind, items, want in [("window", chosen, True), ("gap", chosen_gaps, False)]:
            for r, (lo, hi) in items:
                for f in os.listdir(d):
                    os.remove(os.path.join(d, f))
                run([a.bin, "random", "--m", r["m"], "--seed", str(a.seed), "--trial", r["trial"], "--out", world])
                k = 0.5 * (lo + hi)
                run([a.bin, "equilibria", world, *FIELD_FLAGS[r["field"]], "--k", repr(k), "--basin-res", "0",
                     "--backend", "cpu", "--json", ej])
                found = json.load(open(ej))["counts"]["spurious_stable"] > 0
                counts[kind][0] += 1
                counts[kind][1] += found == want
                if found != want:
                    print(f"m={r['m']} {r['field']} trial={r['trial']}: {kind} {lo!r}..{hi!r}: a search at k = {k!r} "
                          f"finds {'a' if found else 'no'} spurious stable equilibrium", flush=True)
        for r in rising:
            for f in os.listdir(d):
                os.remove(os.path.join(d, f))
            run([a.bin, "random", "--m", r["m"], "--seed", str(a.seed), "--trial", r["trial"], "--out", world])
            cj = os.path.join(d, "c.json")
            run([a.bin, "continue", world, *FIELD_FLAGS[r["field"]], "--k", f"{a.k_first!r}..{a.k_last!r}:1",
                 "--backend", "cpu", "--out", os.path.join(d, "c.csv"), "--json", cj, "--quiet"])
            c = json.load(open(cj))
            events = sorted({k for b in c["branches"] if not b["target"] and b["unstable"] == 0
                             for k in (b["born"], b["died"]) if k is not None} | {a.k_first, a.k_last})
            rise = c["spurious_rises"][0]
            i = events.index(rise)
            before, after = 0.5 * (events[i - 1] + rise), 0.5 * (rise + events[i + 1])
            n = []
            for k in (before, after):
                os.path.exists(ej) and os.remove(ej)
                run([a.bin, "equilibria", world, *FIELD_FLAGS[r["field"]], "--k", repr(k), "--basin-res", "0",
                     "--backend", "cpu", "--json", ej])
                n.append(json.load(open(ej))["counts"]["spurious_stable"])
            counts["rise"][0] += 1
            counts["rise"][1] += n[1] > n[0]
            if n[1] <= n[0]:
                print(f"m={r['m']} {r['field']} trial={r['trial']}: rise at k = {rise!r}: searches find {n[0]} spurious "
                      f"minima at k = {before!r} and {n[1]} at k = {after!r}", flush=True)
    print(f"windows: {counts['window'][1]} of {counts['window'][0]} confirmed by a spurious minimum at their midpoint "
          f"({half} of them hold no scanned k); gaps between two windows: {counts['gap'][1]} of {counts['gap'][0]} "
          f"confirmed free of one; rises: {counts['rise'][1]} of {counts['rise'][0]} confirmed by more spurious minima "
          f"after than before")


if __name__ == "__main__":
    sys.exit(main())
