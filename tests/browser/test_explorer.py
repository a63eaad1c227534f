"""The explorer in a real browser: it loads cleanly, editing changes the map and the drawn
map is the server's labels in the figures' colours, an invalid world is reported and keeps
the last map, a share link reproduces the view, and the exported TOML passes `check`.

Run: python -m pytest -q tests/browser  (needs target/release/navfield and /usr/bin/chromium).
No timings are asserted: every wait is on <body data-state>, with generous timeouts.
"""

import subprocess

import numpy as np

from conftest import navfield_bin

# Outcome codes, as crates/math/src/flow.rs (Outcome::code / from_code) fixes them.
OUTCOMES = ["converged", "obstacle", "boundary", "step-limit", "stalled", "invalid-start"]


def rgb_code(c):
    return (int(c[0]) << 16) | (int(c[1]) << 8) | int(c[2])


def colour_mismatches(pixels, labels, attractor, palette):
    """Pixels whose colour is not the palette's for their class: attractor 0 a colour of
    the target ramp, attractor a > 0 its hue, otherwise the outcome's colour by label
    (invalid starts: the obstacle fill or the outside's white)."""
    assert pixels.shape[:2] == labels.shape == attractor.shape, (pixels.shape, labels.shape, attractor.shape)
    assert (pixels[..., 3] == 255).all(), "the map has transparent pixels"
    p = pixels[..., :3].astype(np.int64)
    code = (p[..., 0] << 16) | (p[..., 1] << 8) | p[..., 2]
    ok = np.zeros(labels.shape, dtype=bool)
    # The target's basin is shaded continuously along the ramp, of which the palette gives
    # 256 samples (neighbours differ by at most one unit per channel): a pixel passes
    # within one unit of a sample.
    target = attractor == 0
    ramp = np.array(palette["target_ramp"], dtype=np.int64)
    shades, inverse = np.unique(code[target], return_inverse=True)
    srgb = np.stack([shades >> 16, (shades >> 8) & 255, shades & 255], axis=1)
    near = np.abs(srgb[:, None, :] - ramp[None, :, :]).max(axis=2).min(axis=1)
    ok[target] = (near <= 1)[inverse.reshape(-1)]
    hues = palette["attractors"]
    for a in np.unique(attractor[attractor > 0]):
        colour = hues[a - 1] if a <= len(hues) else palette["other_attractors"]
        m = attractor == a
        ok[m] = code[m] == rgb_code(colour)
    rest = attractor < 0
    for i, name in enumerate(OUTCOMES):
        m = rest & (labels == i)
        if name == "invalid-start":
            allowed = [rgb_code(palette["obstacle"]), rgb_code(palette.get("outside", [255, 255, 255]))]
            ok[m] = np.isin(code[m], allowed)
        elif name in palette["outcomes"]:
            ok[m] = code[m] == rgb_code(palette["outcomes"][name])
    return int((~ok).sum())


def replay_arrays(server, request):
    body = dict(request)
    body.pop("channel", None)
    body.pop("raster", None)
    labels = server.npy("/api/basin", {**body, "array": "labels"})
    attractor = server.npy("/api/basin", {**body, "array": "attractor"})
    return labels, attractor


def test_loads_without_console_errors(explorer):
    explorer.wait_settled()
    assert explorer.state() == "ready"
    assert explorer.page.locator("[data-role=error]").is_hidden()
    w = explorer.page.evaluate("document.querySelector('[data-role=map]').width")
    assert w == 512
    legend = explorer.page.locator("[data-role=legend] li").all_inner_texts()
    assert any("target" in t for t in legend), legend
    assert explorer.errors == [], explorer.errors


def test_drag_changes_map_and_map_is_the_servers_labels(explorer, server):
    explorer.wait_settled()
    before = explorer.map_pixels()
    n = explorer.marks()
    # obstacle 0 of eight.toml: centre (0, 10), semi-axes 4 x 0.57; move it towards the target
    explorer.drag((0.0, 10.0), (0.0, 7.5))
    explorer.wait_settled(since=n)
    st = explorer.explorer_state()
    x, y = st["world"]["obstacles"][0]["center"]
    assert abs(x) < 0.5 and 6.5 < y < 8.5, (x, y)
    after = explorer.map_pixels()
    assert after.shape == before.shape
    assert (after != before).any(axis=2).sum() > 100, "the map did not change"
    request = explorer.page.evaluate("window.navfieldExplorer.lastBasinRequest")
    assert request["res"] == 512 and request["refine"] is True
    assert request["world"]["obstacles"][0]["center"] == st["world"]["obstacles"][0]["center"]
    labels, attractor = replay_arrays(server, request)
    palette = server.get_json("/api/start")["palette"]
    bad = colour_mismatches(after, labels, attractor, palette)
    assert bad == 0, f"{bad} pixels differ from the palette's colour for their label"


def test_invalid_world_keeps_last_map(explorer):
    explorer.wait_settled()
    before = explorer.map_pixels()
    n = explorer.marks()
    # obstacle 0 (0, 10) onto obstacle 2 (-9, 6): they overlap
    explorer.drag((0.0, 10.0), (-9.0, 6.0), steps=1)
    explorer.wait_settled(since=n, want="error")
    msg = explorer.page.locator("[data-role=error]").inner_text()
    assert "overlap" in msg, msg
    assert (explorer.map_pixels() == before).all(), "the last valid map was not kept"
    # back to a valid world: the page recovers
    n = explorer.marks()
    explorer.drag((-9.0, 6.0), (0.0, 10.0), steps=1)
    explorer.wait_settled(since=n)
    assert explorer.page.locator("[data-role=error]").is_hidden()
    before = explorer.map_pixels()
    # an obstacle leaving the workspace: a radius too small
    n = explorer.marks()
    explorer.page.fill("[data-role=radius]", "12")
    explorer.wait_settled(since=n, want="error")
    msg = explorer.page.locator("[data-role=error]").inner_text()
    assert msg.strip(), "no message"
    assert (explorer.map_pixels() == before).all(), "the last valid map was not kept"


def test_share_url_round_trips(explorer, open_explorer):
    explorer.wait_settled()
    page = explorer.page
    n = explorer.marks()
    page.select_option("[data-role=field]", "corrected")
    page.fill("[data-role=k-value]", "23.5")
    page.press("[data-role=k-value]", "Enter")
    explorer.wait_settled(since=n)
    # move obstacle 3 with the keyboard: select it by a click, then arrow right (shift: r/10)
    n = explorer.marks()
    c = explorer.to_client(-7.0, -8.0)
    page.mouse.click(*c)
    page.keyboard.press("Shift+ArrowRight")
    explorer.wait_settled(since=n)
    st = explorer.explorer_state()
    assert st["settings"]["field"] == "corrected" and st["settings"]["k"] == 23.5
    assert abs(st["world"]["obstacles"][3]["center"][0] - (-5.0)) < 1e-9, st["world"]["obstacles"][3]
    url = page.input_value("[data-role=share-url]")
    assert "#world=" in url and "field=corrected" in url and "k=23.5" in url, url
    other = open_explorer(url)
    other.wait_settled()
    st2 = other.explorer_state()
    for key in ["field", "k", "outer_barrier", "eta", "res", "layers", "slice"]:
        assert st2["settings"][key] == st["settings"][key], key
    w1, w2 = st["world"], st2["world"]
    assert w1["workspace"] == w2["workspace"] and w1["potential"]["target"] == w2["potential"]["target"]
    assert len(w1["obstacles"]) == len(w2["obstacles"])
    for a, b in zip(w1["obstacles"], w2["obstacles"]):
        assert np.allclose(a["center"], b["center"]) and np.allclose(a["semi_axes"], b["semi_axes"])
        assert abs(a.get("rotation_deg", 0) - b.get("rotation_deg", 0)) < 1e-9
    assert other.errors == [], other.errors


def test_exported_toml_passes_check(explorer, tmp_path):
    explorer.wait_settled()
    page = explorer.page
    # edit first, so the export is of the edited world: add an obstacle
    n = explorer.marks()
    page.click("[data-role=add-obstacle]")
    explorer.wait_settled(since=n)
    assert len(explorer.explorer_state()["world"]["obstacles"]) == 9
    with page.expect_download() as d:
        page.click("[data-role=export-toml]")
    path = tmp_path / "world.toml"
    d.value.save_as(path)
    text = path.read_text()
    assert text.count("[[obstacles]]") == 9, text
    r = subprocess.run([str(navfield_bin()), "check", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_k_panel_scan_and_jump(explorer):
    explorer.wait_settled()
    page = explorer.page
    page.fill("[data-role=k-scan-range]", "5..30:5")
    page.click("[data-role=k-scan]")
    page.wait_for_selector("[data-role=k-svg] svg", timeout=120_000)
    note = page.inner_text("[data-role=k-note]")
    assert "6 values of k" in note, note
    buttons = page.locator("[data-role=k-events] button")
    assert buttons.count() > 0
    k = float(buttons.first.get_attribute("data-k"))
    n = explorer.marks()
    buttons.first.click()
    explorer.wait_settled(since=n)
    assert abs(explorer.explorer_state()["settings"]["k"] - k) <= 1e-3 * k
    assert explorer.errors == [], explorer.errors


def test_3d_world_slices(open_explorer):
    from conftest import ROOT, Server

    s = Server(ROOT / "worlds" / "ellipsoids3d.toml")
    try:
        e = open_explorer(s.url + "#res=96")
        e.wait_settled()
        page = e.page
        assert page.locator("[data-role=slice-box]").is_visible()
        assert e.page.evaluate("window.navfieldExplorer.lastBasinRequest.slice") == "xy@0,0,0"
        n = e.marks()
        page.select_option("[data-role=slice-plane]", "xz")
        e.wait_settled(since=n)
        assert e.page.evaluate("window.navfieldExplorer.lastBasinRequest.slice") == "xz@0,0,0"
        assert "slice=xz%400%2C0%2C0" in page.input_value("[data-role=share-url]")
        assert e.errors == [], e.errors
    finally:
        s.stop()
