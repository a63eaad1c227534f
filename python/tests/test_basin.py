import struct
import sys
import threading
import _thread

import numpy as np
import pytest

import navfield
from conftest import WORLDS, assert_same_array, cli, cli_error, load_json

ARRAYS = ["labels", "attractor", "steps", "final", "computed"]


def cli_map(tmp_path, world, *flags):
    prefix = tmp_path / "cli"
    cli(
        "basin", world, *flags, "--backend", "cpu", "--quiet",
        "--npy", prefix, "--json", tmp_path / "cli.json", "--out", tmp_path / "cli.png",
    )
    arrays = {a: np.load(f"{prefix}.{a}.npy") for a in ARRAYS}
    return arrays, load_json(tmp_path / "cli.json")


def png_pixels(path):
    """The PNG's header and image data chunks: equal for equal pixels from the same encoder
    (the provenance chunk, which names the command, is left out)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    out, at = [], 8
    while at < len(data):
        (n,) = struct.unpack(">I", data[at : at + 4])
        kind = data[at + 4 : at + 8]
        if kind in (b"IHDR", b"IDAT"):
            out.append(data[at + 8 : at + 8 + n])
        at += 12 + n
    return b"".join(out)


@pytest.mark.parametrize(
    "world, flags, kwargs",
    [
        ("eight.toml", ["--field", "navigation", "--k", "15", "--res", "64"],
         dict(field="navigation", k=15, res=64)),
        ("flat.toml", ["--field", "corrected", "--k", "4", "--res", "48x32", "--box", "-12,12,-12,4"],
         dict(field="corrected", k=4, res=(48, 32), box=(-12, 12, -12, 4))),
        ("flat.toml", ["--field", "navigation", "--k", "6", "--res", "64", "--refine"],
         dict(field="navigation", k=6, res=64, refine=True)),
        ("flat.toml", ["--field", "navigation", "--k", "6", "--res", "64", "--refine", "--stop-at-equilibria", "off"],
         dict(field="navigation", k=6, res=64, refine=True, stop_at_equilibria=False)),
        ("eight.toml", ["--field", "navigation", "--k", "15", "--res", "48", "--stop-at-equilibria"],
         dict(field="navigation", k=15, res=48, stop_at_equilibria=True)),
    ],
)
def test_basin_equals_the_command_lines_arrays(tmp_path, world, flags, kwargs):
    arrays, summary = cli_map(tmp_path, WORLDS / world, *flags)
    m = navfield.basin(navfield.World.from_toml(WORLDS / world), backend="cpu", **kwargs)
    for a in ARRAYS:
        assert_same_array(getattr(m, a), arrays[a])
    h, w = m.labels.shape
    assert m.shape == (h, w) and m.final.shape == (h, w, 2)
    assert m.obstacle.dtype == np.uint32 and m.obstacle.shape == (h, w)
    assert m.fractions == summary["fractions"]
    assert [(a["id"], list(a["position"]), a["pixels"]) for a in m.attractors] == [
        (a["id"], a["position"], a["pixels"]) for a in summary["attractors"]
    ]
    assert list(m.extent) == summary["grid"]["box"]
    ours = m.summary()
    for key in ["fractions", "attractors", "saddles", "trapped", "basin_entropy", "grid", "field", "k", "eta", "refinement"]:
        assert ours[key] == summary[key], key
    m.save(tmp_path / "ours.png")
    assert png_pixels(tmp_path / "ours.png") == png_pixels(tmp_path / "cli.png")


def test_saddles_unexplained_and_entropy_are_the_command_lines(tmp_path):
    # The flat world's corrected field: a saddle on the axis x = 0, whose stable manifold
    # (the axis below it) stalls at it; the odd width puts pixel centres on the axis.
    flags = ["--field", "corrected", "--k", "10", "--res", "65", "--entropy-box", "8"]
    arrays, summary = cli_map(tmp_path, WORLDS / "flat.toml", *flags)
    m = navfield.basin(navfield.World.from_toml(WORLDS / "flat.toml"), field="corrected", k=10, res=65,
                       entropy_box=8, backend="cpu")
    assert_same_array(m.attractor, arrays["attractor"])
    assert m.attractors == [] and summary["attractors"] == []
    assert [(s["id"], list(s["position"]), s["type"], s["pixels"], s["capture_radius"]) for s in m.saddles] == [
        (s["id"], s["position"], s["type"], s["pixels"], s["capture_radius"]) for s in summary["saddles"]
    ]
    assert len(m.saddles) == 1 and m.saddles[0]["type"] == "saddle"
    assert int((m.attractor == -2).sum()) == m.saddles[0]["pixels"] > 0
    assert m.unexplained == 0 == summary["trapped"]["unexplained"]
    assert m.summary()["basin_entropy"] == summary["basin_entropy"]
    assert summary["basin_entropy"]["box_pixels"] == 8


def test_a_bad_entropy_box_raises_the_command_lines_message(eight):
    path = WORLDS / "eight.toml"
    with pytest.raises(ValueError) as e:
        navfield.basin(eight, field="navigation", k=15, res=8, entropy_box=0)
    assert str(e.value) == cli_error("basin", path, "--field", "navigation", "--k", "15", "--res", "8",
                                     "--entropy-box", "0", "--out", "x.png")


def test_a_3d_slice(tmp_path):
    path = WORLDS / "ellipsoids3d.toml"
    flags = ["--field", "navigation", "--k", "20", "--res", "24", "--slice", "xz@0,0,0", "--max-steps", "3000"]
    arrays, _ = cli_map(tmp_path, path, *flags)
    m = navfield.basin(navfield.World.from_toml(path), field="navigation", k=20, res=24,
                       slice="xz@0,0,0", max_steps=3000, backend="cpu")
    for a in ARRAYS:
        assert_same_array(getattr(m, a), arrays[a])
    assert m.final.shape == (24, 24, 3)


def test_bad_input_raises_the_command_lines_message(eight):
    path = WORLDS / "eight.toml"
    with pytest.raises(ValueError) as e:
        navfield.basin(eight, field="navigation", k=-1)
    assert str(e.value) == cli_error("basin", path, "--field", "navigation", "--k", "-1", "--out", "x.png")
    with pytest.raises(ValueError) as e:
        navfield.basin(eight, k=15, slice="xz@0,0,0")
    assert str(e.value) == cli_error("basin", path, "--k", "15", "--field", "corrected", "--slice", "xz@0,0,0", "--out", "x.png")
    with pytest.raises(ValueError) as e:
        navfield.basin(eight, k=15, eta=0.0)
    assert str(e.value) == cli_error("basin", path, "--k", "15", "--field", "corrected", "--eta", "0", "--out", "x.png")
    with pytest.raises(ValueError, match="not a resolution"):
        navfield.basin(eight, k=15, res=0)
    with pytest.raises(ValueError, match="not a resolution"):
        navfield.basin(eight, k=15, res=9000)
    with pytest.raises(ValueError, match="unknown field"):
        navfield.basin(eight, k=15, field="potential")
    with pytest.raises(ValueError, match="unknown backend"):
        navfield.basin(eight, k=15, backend="tpu")
    with pytest.raises(ValueError, match="unknown precision"):
        navfield.basin(eight, k=15, precision="f16")
    with pytest.raises(ValueError) as e:
        navfield.basin(eight, k=15, res=8, backend="cpu", precision="f32")
    assert str(e.value) == cli_error("basin", path, "--k", "15", "--backend", "cpu", "--precision", "f32",
                                     "--out", "x.png")
    with pytest.raises(ValueError, match="XMIN < XMAX"):
        navfield.basin(eight, k=15, box=(1, 0, 0, 1))


def test_save_refuses_an_unknown_format(eight, tmp_path):
    m = navfield.basin(eight, field="navigation", k=15, res=16, backend="cpu")
    with pytest.raises(ValueError):
        m.save(tmp_path / "map.bmp")
    assert not (tmp_path / "map.bmp").exists()


def test_f64_on_the_gpu_gives_the_cpu_s_labels_and_says_so(eight):
    cpu = navfield.basin(eight, field="navigation", k=15, res=24, backend="cpu", precision="f64")
    assert cpu.backend.startswith("cpu")
    try:
        gpu = navfield.basin(eight, field="navigation", k=15, res=24, backend="gpu", precision="f64")
    except navfield.GpuError as e:
        pytest.skip(f"no GPU with f64: {e}")
    assert gpu.backend.endswith(", f64)")
    np.testing.assert_array_equal(gpu.labels, cpu.labels)
    np.testing.assert_array_equal(gpu.steps, cpu.steps)


def test_no_gpu_is_a_gpu_error(eight, monkeypatch):
    monkeypatch.setenv("WGPU_ADAPTER_NAME", "no adapter has this name")
    with pytest.raises(navfield.GpuError):
        navfield.basin(eight, k=15, res=8, backend="gpu")


def test_progress_reaches_the_callback_and_its_exception_stops_the_call(eight):
    seen = []
    navfield.basin(eight, field="navigation", k=15, res=32, backend="cpu",
                   progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (32 * 32, 32 * 32)

    def fail(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        navfield.basin(eight, field="navigation", k=15, res=32, backend="cpu", progress=fail)


def _with_long_switch_interval(body):
    """Runs `body` with thread switches only where a thread blocks or releases the GIL
    itself: a second thread then runs during a call only if the call releases the GIL."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        return body()
    finally:
        sys.setswitchinterval(old)


def test_basin_releases_the_gil(eight):
    state = {"inside": False, "seen_inside": None}
    go = threading.Event()

    def other():
        go.wait()
        # Reached only when the main thread lets go of the GIL.
        state["seen_inside"] = state["inside"]

    def body():
        t = threading.Thread(target=other)
        t.start()
        go.set()
        state["inside"] = True
        navfield.basin(eight, field="navigation", k=15, res=128, backend="cpu")
        state["inside"] = False
        t.join()

    _with_long_switch_interval(body)
    assert state["seen_inside"] is True


def test_ctrl_c_interrupts_basin(eight):
    go = threading.Event()
    progress = []

    def other():
        go.wait()
        # Runs once basin has released the GIL: as if Ctrl-C were pressed now.
        _thread.interrupt_main()

    def body():
        t = threading.Thread(target=other)
        t.start()
        go.set()
        try:
            with pytest.raises(KeyboardInterrupt):
                navfield.basin(eight, field="navigation", k=15, res=256, backend="cpu",
                               progress=lambda d, n: progress.append(d))
        finally:
            t.join()

    _with_long_switch_interval(body)
    # Stopped between chunks: the grid's one block never finished.
    assert progress == []


def test_no_field_is_refused_as_on_the_command_line(tmp_path):
    # flat.toml has no [run] field: the bindings take no default of their own.
    flat = navfield.World.from_toml(WORLDS / "flat.toml")
    expected = cli_error("basin", WORLDS / "flat.toml", "--k", "5", "--out", tmp_path / "x.png")
    for call in (
        lambda: navfield.basin(flat, k=5, res=8, backend="cpu"),
        lambda: navfield.simulate(flat, [[0.0, -3.0]], k=5),
        lambda: navfield.equilibria(flat, k=5, basin_res=0),
    ):
        with pytest.raises(ValueError) as e:
            call()
        assert str(e.value) == expected


def test_save_prints_at_the_size_basin_does(eight, tmp_path):
    m = navfield.basin(eight, field="navigation", k=15, res=24, backend="cpu")
    m.save(tmp_path / "ours.svg", width="7in", font_pt=9)
    cli(
        "basin", WORLDS / "eight.toml", "--field", "navigation", "--k", "15", "--res", "24",
        "--backend", "cpu", "--quiet", "--width", "7in", "--font-pt", "9", "--out", tmp_path / "cli.svg",
    )
    ours, theirs = (tmp_path / "ours.svg").read_text(), (tmp_path / "cli.svg").read_text()
    # Both 7 in wide, and laid out alike (their titles may differ, not their size).
    head = lambda s: s.split(">", 1)[0]
    assert 'width="504pt"' in head(ours) and 'width="504pt"' in head(theirs)
    m.save(tmp_path / "paths.svg", svg_text="paths")
    assert "<text" not in (tmp_path / "paths.svg").read_text()
    for kwargs, mention in [
        ({"width": "3.5"}, "with its unit"),
        ({"width": "0.5in"}, "outside"),
        ({"font_pt": 6}, "outside 7 to 72"),
        ({"svg_text": "outlines"}, "svg_text"),
    ]:
        with pytest.raises(ValueError, match=mention):
            m.save(tmp_path / "bad.svg", **kwargs)
        assert not (tmp_path / "bad.svg").exists()
