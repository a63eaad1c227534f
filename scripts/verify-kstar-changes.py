#!/usr/bin/env python3
"""Checks every row of a new critical-k table that differs from a reference table by a
search at fixed k: for a row whose k* moved up, or whose status became `found`, the world's
traced spurious minimum that dies at the new k* is looked for by `navfield equilibria` at
k = born, born + 0.05, ... inside its window (the window's midpoint where it is shorter than
0.05). A row is confirmed where some search finds a spurious stable equilibrium there.

    python3 scripts/verify-kstar-changes.py NEW.csv REFERENCE.csv [--seed 1] [--bin target/release/navfield]

Prints one line per changed row and a count of those confirmed.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("new")
    p.add_argument("reference")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--k", default="1..100:1")
    p.add_argument("--bin", default="target/release/navfield")
    a = p.parse_args()
    ref = {(r["m"], r["field"], r["trial"]): r for r in csv.DictReader(open(a.reference))}
    changed = []
    for r in csv.DictReader(open(a.new)):
        o = ref.get((r["m"], r["field"], r["trial"]))
        if o is None:
            continue
        same = r["status"] == o["status"] and (
            r["status"] == "none" or abs(float(r["k_star"]) - float(o["k_star"])) <= 1.1e-3 * float(o["k_star"]))
        if not same:
            changed.append((r, o))
    confirmed = 0
    with tempfile.TemporaryDirectory() as d:
        for r, o in changed:
            world = os.path.join(d, "w.toml")
            run([a.bin, "random", "--m", r["m"], "--seed", str(a.seed), "--trial", r["trial"], "--out", world])
            for f in os.listdir(d):
                if f != "w.toml":
                    os.remove(os.path.join(d, f))
            cj = os.path.join(d, "c.json")
            run([a.bin, "continue", world, "--field", r["field"], "--k", a.k, "--out", os.path.join(d, "c.csv"),
                 "--json", cj, "--quiet", "--backend", "cpu"])
            c = json.load(open(cj))
            what = f"m={r['m']} {r['field']} trial={r['trial']}: {o['status']} {o['k_star']} -> {r['status']} {r['k_star']}"
            if r["status"] != "found":
                print(f"{what}: not a later k*, left to read by hand")
                continue
            k_star = float(r["k_star"])
            window = [b for b in c["branches"] if b["died"] == k_star and b["unstable"] == 0]
            if not window:
                print(f"{what}: no branch dies at k*")
                continue
            born = window[0]["born"] or c["ks"][0]
            ks = [born + 0.05 * i for i in range(1, 200) if born + 0.05 * i < k_star] or [0.5 * (born + k_star)]
            hits = 0
            for k in ks[:4]:
                ej = os.path.join(d, "e.json")
                run([a.bin, "equilibria", world, "--field", r["field"], "--k", repr(k), "--basin-res", "0", "--backend", "cpu",
                     "--json", ej])
                e = json.load(open(ej))
                hits += e["counts"]["spurious_stable"] > 0
            ok = hits > 0
            confirmed += ok
            print(f"{what}: window {born:.4f}..{k_star:.4f} ({k_star - born:.4f}), "
                  f"a search finds a spurious minimum at {hits} of {min(len(ks), 4)} k in it: "
                  f"{'confirmed' if ok else 'NOT CONFIRMED'}", flush=True)
    print(f"{len(changed)} rows changed, {confirmed} confirmed by a search inside the window")


if __name__ == "__main__":
    sys.exit(main())
