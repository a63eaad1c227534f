"""Fixtures for the explorer's browser tests: `navfield serve` on a free port, a headless
Chromium (the system's, /usr/bin/chromium), and a page that has loaded the explorer.

The binary is $NAVFIELD_BIN, else target/release/navfield from the repository root;
Chromium is $CHROMIUM, else /usr/bin/chromium. Playwright's own browser download is not used.
"""

import base64
import io
import json
import os
import subprocess
import threading
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

try:
    from playwright.sync_api import sync_playwright
except ImportError:  # the tests are skipped, with the reason (tests/browser/requirements.txt)
    sync_playwright = None

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
# Generous: the refined 512 x 512 map takes seconds on a busy 2-core machine.
READY_MS = 120_000


def navfield_bin():
    b = os.environ.get("NAVFIELD_BIN")
    return Path(b) if b else ROOT / "target" / "release" / "navfield"


class Server:
    def __init__(self, world):
        world = Path(world)
        if world.is_absolute() and world.is_relative_to(ROOT):
            world = world.relative_to(ROOT)  # run from ROOT: the page shows worlds/NAME.toml
        self.proc = subprocess.Popen(
            [str(navfield_bin()), "serve", str(world), "--port", "0"],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        line = self.proc.stdout.readline().strip()
        prefix = "navfield explorer: "
        if not line.startswith(prefix):
            self.proc.kill()
            err = self.proc.stderr.read()
            raise RuntimeError(f"navfield serve did not start: {line!r} {err}")
        self.url = line[len(prefix):]
        # keep the pipes drained so the server never blocks on a full pipe
        self.stderr = []
        threading.Thread(target=self._drain, args=(self.proc.stderr, self.stderr), daemon=True).start()
        threading.Thread(target=self._drain, args=(self.proc.stdout, []), daemon=True).start()

    @staticmethod
    def _drain(stream, sink):
        for line in stream:
            sink.append(line)

    def post(self, path, body):
        """POSTs JSON; returns (status, bytes)."""
        req = urllib.request.Request(
            self.url.rstrip("/") + path,
            data=json.dumps(body).encode(),
            headers={"content-type": "application/json"},
            method="POST",
        )
        try:
            with urllib.request.urlopen(req, timeout=300) as r:
                return r.status, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.read()

    def post_json(self, path, body):
        status, data = self.post(path, body)
        assert status == 200, (status, data[:400])
        return json.loads(data)

    def npy(self, path, body):
        status, data = self.post(path, body)
        assert status == 200, (status, data[:400])
        return np.lib.format.read_array(io.BytesIO(data))

    def get_json(self, path):
        with urllib.request.urlopen(self.url.rstrip("/") + path, timeout=60) as r:
            return json.loads(r.read())

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="session")
def server():
    s = Server(ROOT / "worlds" / "eight.toml")
    yield s
    s.stop()


@pytest.fixture(scope="session")
def browser():
    if sync_playwright is None:
        pytest.skip("the Python package playwright is not installed (tests/browser/requirements.txt)")
    chromium = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    if not Path(chromium).exists():
        pytest.skip(f"no Chromium at {chromium} (set CHROMIUM to one)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


class Explorer:
    """A page of the explorer, with the console's errors collected."""

    def __init__(self, browser, url):
        self.context = browser.new_context(viewport={"width": 1400, "height": 900}, accept_downloads=True)
        self.page = self.context.new_page()
        self.errors = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))
        self.page.goto(url)

    def state(self):
        return self.page.evaluate("document.body.dataset.state")

    def marks(self):
        return self.page.evaluate("window.navfieldExplorer.marks.length")

    def wait_settled(self, since=None, want="ready"):
        """Waits until data-state is `want` ("ready" or "error") and, with `since` (a count of
        marks), until the page reached it after that mark."""
        self.page.wait_for_function(
            """([since, want]) => {
                const e = window.navfieldExplorer;
                if (!e || document.body.dataset.state !== want) return false;
                if (since === null) return true;
                return want !== "ready" || e.marks.slice(since).some((m) => m.name === "ready");
            }""",
            arg=[since, want],
            timeout=READY_MS,
        )

    def map_pixels(self):
        """The hidden map canvas's pixels: (H, W, 4) uint8."""
        r = self.page.evaluate(
            """() => {
                const c = document.querySelector('[data-role=map]');
                const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                let s = '';
                for (let i = 0; i < d.length; i += 0x8000) s += String.fromCharCode.apply(null, d.subarray(i, i + 0x8000));
                return { w: c.width, h: c.height, b64: btoa(s) };
            }"""
        )
        a = np.frombuffer(base64.b64decode(r["b64"]), dtype=np.uint8)
        return a.reshape(r["h"], r["w"], 4)

    def to_client(self, x, y):
        return self.page.evaluate("([x, y]) => window.navfieldExplorer.worldToClient(x, y)", [x, y])

    def drag(self, frm, to, steps=8):
        m = self.page.mouse
        m.move(*self.to_client(*frm))
        m.down()
        m.move(*self.to_client(*to), steps=steps)
        m.up()

    def explorer_state(self):
        return self.page.evaluate("window.navfieldExplorer.state()")

    def close(self):
        self.context.close()


@pytest.fixture
def explorer(browser, server):
    e = Explorer(browser, server.url)
    yield e
    e.close()


@pytest.fixture
def open_explorer(browser):
    opened = []

    def make(url):
        e = Explorer(browser, url)
        opened.append(e)
        return e

    yield make
    for e in opened:
        e.close()
