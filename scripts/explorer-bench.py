#!/usr/bin/env python3
"""Timings of the explorer in a real browser (a benchmark, not a test).

On worlds/eight.toml, navigation field, k = 15, `navfield serve --backend cpu`:

* drags: obstacle 0 is dragged (mouse down on its centre, a few moves, up) back and forth
  DRAGS times; for each, the time from pointerup to the first updated map on screen (the
  coarse exact map) and to the refined map at the chosen resolution, from the page's own
  performance.now() marks (window.navfieldExplorer.marks: "edit" at pointerup, "map" and
  "refined" when drawn). Medians and ranges are printed.
* typing: 10 values of k typed quickly into the k field, with the page's own debounce and
  with none; the basin requests the page sent, which of them the server answered (200) and
  which were ended (409 or aborted), and the server's counters from /api/progress
  (started, cancelled, finished), so that one sees the server ran only the latest.

Usage: python scripts/explorer-bench.py [--bin target/release/navfield] [--drags 10] [--res 512]
Needs the Python package playwright and /usr/bin/chromium (never `playwright install`).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]


def start_server(binary, world):
    proc = subprocess.Popen(
        [binary, "serve", str(world), "--port", "0", "--backend", "cpu"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stdout.readline().strip()
    if not line.startswith("navfield explorer: "):
        proc.kill()
        sys.exit(f"navfield serve did not start: {line!r} {proc.stderr.read()}")
    for stream in (proc.stdout, proc.stderr):
        threading.Thread(target=lambda s=stream: [None for _ in s], daemon=True).start()
    return proc, line.split(": ", 1)[1]


def counters(url):
    with urllib.request.urlopen(url + "api/progress", timeout=30) as r:
        p = json.loads(r.read())
    c = p.get("jobs", p)  # the counters, under "jobs" (or at the top in earlier servers)
    return {k: c.get(k) for k in ("started", "cancelled", "finished")}


def wait_ready(page, since):
    try:
        page.wait_for_function(
            """(since) => document.body.dataset.state === 'ready' &&
                window.navfieldExplorer.marks.slice(since).some((m) => m.name === 'ready')""",
            arg=since,
            timeout=120_000,
        )
    except Exception:
        st = page.evaluate(
            "[document.body.dataset.state, document.querySelector('[data-role=status]').textContent,"
            " document.querySelector('[data-role=error]').textContent]"
        )
        sys.exit(f"the page did not become ready: state, status, error = {st}")


def nmarks(page):
    return page.evaluate("window.navfieldExplorer.marks.length")


def client(page, x, y):
    return page.evaluate("([x, y]) => window.navfieldExplorer.worldToClient(x, y)", [x, y])


def fmt(v):
    return f"{v:7.0f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.environ.get("NAVFIELD_BIN", str(ROOT / "target" / "release" / "navfield")))
    ap.add_argument("--world", default=str(ROOT / "worlds" / "eight.toml"))
    ap.add_argument("--drags", type=int, default=10)
    ap.add_argument("--res", type=int, default=512)
    ap.add_argument("--coarse", type=int, default=None, help="the coarse map's side (default: the page's)")
    ap.add_argument("--chromium", default=os.environ.get("CHROMIUM", "/usr/bin/chromium"))
    a = ap.parse_args()

    proc, url = start_server(a.bin, a.world)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=a.chromium, headless=True, args=ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(url + "#field=navigation&k=15&res=%d&layers=basin,equilibria" % a.res)
            wait_ready(page, 0)
            if a.coarse:
                page.evaluate("(c) => { window.navfieldExplorer.coarseRes = c; }", a.coarse)
            coarse = page.evaluate("window.navfieldExplorer.coarseRes")

            # ---- drags ----
            first, refined, first_server, refined_server = [], [], [], []
            for i in range(a.drags):
                y0, y1 = (10.0, 8.5) if i % 2 == 0 else (8.5, 10.0)
                n = nmarks(page)
                page.mouse.move(*client(page, 0.0, y0))
                page.mouse.down()
                page.mouse.move(*client(page, 0.0, y1), steps=5)
                page.mouse.up()
                wait_ready(page, n)
                marks = page.evaluate("(n) => window.navfieldExplorer.marks.slice(n)", n)
                up = [m for m in marks if m["name"] == "edit"][-1]
                after = [m for m in marks if m["t"] >= up["t"]]
                f = next(m for m in after if m["name"] in ("map", "refined"))
                r = next(m for m in after if m["name"] == "refined")
                first.append(f["t"] - up["t"])
                refined.append(r["t"] - up["t"])
                first_server.append(1000 * (f.get("server_s") or 0))
                refined_server.append(1000 * (r.get("server_s") or 0))

            # ---- typing k ----
            typing = []
            for label, debounce in (("page's debounce", None), ("no debounce", 0)):
                if debounce is not None:
                    page.evaluate("(d) => { window.navfieldExplorer.kDebounceMs = d; }", debounce)
                wait_ready(page, 0)
                sent, answered, ended, all_ok = [], [], [], []
                ks = [float(v) for v in (11, 12.5, 14, 16, 18, 21, 24, 27, 31, 35 if debounce is None else 33)]

                def on_request(req):
                    if req.url.endswith("/api/basin") and req.method == "POST":
                        sent.append((req, json.loads(req.post_data)))

                def on_finished(req):
                    resp = req.response()
                    if "/api/" in req.url and req.method == "POST" and not req.url.endswith("/api/check"):
                        if resp and resp.status == 200:
                            all_ok.append(req)
                    if req.url.endswith("/api/basin"):
                        (answered if resp and resp.status == 200 else ended).append(req)

                def on_failed(req):
                    if req.url.endswith("/api/basin"):
                        ended.append(req)

                page.on("request", on_request)
                page.on("requestfinished", on_finished)
                page.on("requestfailed", on_failed)
                c0 = counters(url)
                n = nmarks(page)
                box = page.locator("[data-role=k-value]")
                for k in ks:
                    box.fill(str(k))
                    page.wait_for_timeout(25)
                wait_ready(page, n)
                page.wait_for_timeout(300)
                c1 = counters(url)
                page.remove_listener("request", on_request)
                page.remove_listener("requestfinished", on_finished)
                page.remove_listener("requestfailed", on_failed)
                by_req = {id(r): b for r, b in sent}
                done_ks = sorted({by_req[id(r)]["k"] for r in answered if id(r) in by_req})
                typing.append(
                    (label, ks, len(sent), len(answered), len(ended), done_ks, {k: c1[k] - c0[k] for k in c0}, len(all_ok))
                )
            browser.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)

    print(
        f"navfield explorer bench: {Path(a.world).name}, navigation field, k = 15, cpu backend,"
        f" res {a.res}, coarse map {coarse}x{coarse}"
    )
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    print()
    print("drag, pointerup ->            median      min      max   server's own (median)   (ms, %d drags)" % len(first))
    print(
        f"  first updated map        {fmt(statistics.median(first))}  {fmt(min(first))}  {fmt(max(first))}"
        f"   {fmt(statistics.median(first_server))}                 target <= 150"
    )
    print(
        f"  refined {a.res}x{a.res} map     {fmt(statistics.median(refined))}  {fmt(min(refined))}  {fmt(max(refined))}"
        f"   {fmt(statistics.median(refined_server))}                 target <= 1500"
    )
    print("  (server's own: the map's wall_seconds in its summary, the compute alone)")
    print()
    print("typing 10 values of k:")
    for label, ks, n_sent, n_ok, n_end, done_ks, dc, n_view in typing:
        only = done_ks == [ks[-1]]
        print(
            f"  {label:16s} basin requests sent {n_sent:2d}, answered {n_ok:2d} (k = {', '.join('%g' % k for k in done_ks)}),"
            f" ended {n_end:2d} -> {'the page drew only the latest k' if only else 'NOT only the latest k drawn'}"
        )
        print(
            f"  {'':16s} server jobs started {dc['started']}, cancelled {dc['cancelled']}, finished {dc['finished']}"
            f" ({n_view} answered for the final view, {dc['finished'] - n_view} ran to the end but were replaced)"
        )
    print("  (check runs inline on the server and is not counted as a job)")


if __name__ == "__main__":
    main()
