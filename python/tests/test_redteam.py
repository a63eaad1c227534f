"""Every public function fed what it must refuse: wrong types, shapes and dtypes, NaN and
infinities, sizes past the command line's limits, and Ctrl-C while it works. Each must raise
a Python exception (the command line refuses the same input with status 2), never crash the
interpreter, never run on with a silently cast value.

The wrong inputs run in child interpreters, so that an abort (a failed allocation, a panic
across the boundary) fails the one test instead of killing pytest, and the child says which
case it was on. Sizes are tiny: each case is refused before any work starts."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# Runs in the child: `CASES` is a list of (name, expected exception names, code), each code an
# expression over `nf`, `np`, the worlds `flat` (2-D, no [run] field) and `eight`, and
# `shards` (two shards of a tiny sweep). One JSON line per case, printed before it runs
# ("start") and after ("raised" or "returned"), so that a crash names its case.
CHILD = r"""
import json, sys
import numpy as np
import navfield as nf
flat = nf.World.from_toml(sys.argv[1] + "/worlds/flat.toml")
eight = nf.World.from_toml(sys.argv[1] + "/worlds/eight.toml")
NAV = dict(field="navigation", k=10)
TINY = dict(trials=2, fields="navigation", max_steps=200, backend="cpu")
shards = [nf.sweep(m=2, k=10, shard=(i, 2), **TINY) for i in range(2)]
for name, expected, code in json.loads(sys.stdin.read()):
    print(json.dumps({"case": name, "start": True}), flush=True)
    try:
        eval(code)
        got = {"returned": True}
    except BaseException as e:
        got = {"raised": type(e).__name__, "message": str(e)}
    print(json.dumps(dict(case=name, **got)), flush=True)
"""


def run_cases(cases, timeout=240):
    """Runs `cases` in one child interpreter; returns {name: outcome}. Fails, naming the
    case, if the child dies."""
    p = subprocess.run(
        [sys.executable, "-c", CHILD, str(REPO)],
        input=json.dumps(cases), capture_output=True, text=True, timeout=timeout,
        env=dict(os.environ, NAVFIELD_BACKEND="cpu"),
    )
    lines = [json.loads(line) for line in p.stdout.splitlines() if line.startswith("{")]
    done = {line["case"]: line for line in lines if "start" not in line}
    started = [line["case"] for line in lines if "start" in line]
    if p.returncode != 0:
        last = started[-1] if started else "(before the first case)"
        pytest.fail(f"the interpreter died (status {p.returncode}) on case {last!r}: {p.stderr[-2000:]}")
    return done


def check(cases):
    got = run_cases(cases)
    wrong = []
    for name, expected, _ in cases:
        g = got[name]
        if g.get("raised") not in expected:
            wrong.append(f"{name}: expected {'/'.join(expected)}, got {g}")
    assert not wrong, "\n".join(wrong)
    return got


V, T = ["ValueError"], ["TypeError"]
VT = ["ValueError", "TypeError"]


def test_simulate_and_eval_refuse_bad_points_and_numbers():
    cases = []
    for fn in ("simulate", "eval"):
        bad_points = {
            "nan row": "[[0.0, 1.0], [np.nan, 0.0]]",
            "inf": "[[np.inf, 0.0]]",
            "complex": "np.array([[1 + 1j, 0.0]])",
            "bool": "np.array([[True, False]])",
            "strings": "[['1', '2']]",
            "object": "np.array([[1.0, None]], dtype=object)",
            "None": "None",
            "3-D points in 2-D": "np.zeros((2, 3))",
            "1-D": "np.zeros(2)",
            "3 axes": "np.zeros((2, 2, 2))",
            "ragged": "[[1.0, 2.0], [3.0]]",
            "datetimes": "np.array([['2020-01-01', '2020-01-02']], dtype='datetime64[D]')",
        }
        for what, points in bad_points.items():
            cases.append((f"{fn} {what}", VT, f"nf.{fn}(flat, {points}, **NAV)"))
        bad_k = {
            "k nan": ("np.nan", V), "k inf": ("np.inf", V), "k negative": ("-1.0", V), "k zero": ("0", V),
            "k bool": ("True", T), "k complex": ("1j", T), "k numpy complex": ("np.complex128(3)", T),
            "k numpy bool": ("np.bool_(True)", T), "k string": ("'10'", T), "k array": ("np.array([1.0, 2.0])", T),
        }
        for what, (k, expected) in bad_k.items():
            cases.append((f"{fn} {what}", expected, f"nf.{fn}(flat, [[0.0, 5.0]], field='navigation', k={k})"))
        cases.append((f"{fn} field", V, f"nf.{fn}(flat, [[0.0, 5.0]], field='potential', k=10)"))
        cases.append((f"{fn} no field", V, f"nf.{fn}(flat, [[0.0, 5.0]], k=10)"))
        cases.append((f"{fn} outer barrier string", T, f"nf.{fn}(flat, [[0.0, 5.0]], outer_barrier='on', **NAV)"))
    run = "nf.simulate(flat, [[0.0, 5.0]], **NAV, "
    for what, arg, expected in [
        ("eta zero", "eta=0", V), ("eta nan", "eta=np.nan", V), ("eta complex", "eta=0.01j", T),
        ("eps negative", "eps=-1", V), ("tol nan", "tol=np.nan", V), ("tol bool", "tol=False", T),
        ("max_steps negative", "max_steps=-1", V), ("max_steps float", "max_steps=10.5", T),
        ("max_steps bool", "max_steps=True", T), ("max_steps huge", "max_steps=2**40", V),
        ("max_steps numpy float", "max_steps=np.float64(10)", T),
        ("every zero", "trajectories=True, every=0", V), ("every bool", "trajectories=True, every=True", T),
        ("backend", "backend='tpu'", V), ("precision", "precision='f16'", V),
        ("progress not callable", "progress=5", V), ("progress raises", "progress=lambda d, n: 1 / 0", ["ZeroDivisionError"]),
        ("stall string", "stall='no'", T),
    ]:
        cases.append((f"simulate {what}", expected, run + arg + ")"))
    check(cases)


def test_a_good_call_still_works_after_the_refusals():
    # The refusals above are the checks, not a closed door: real numbers of every kind pass.
    got = run_cases([
        ("numpy scalars", [], "nf.simulate(flat, np.array([[0, 5]], dtype=np.int32), field='navigation', "
                              "k=np.float32(10), eta=np.array(0.01), max_steps=np.int64(500), backend='cpu')"),
        ("empty", [], "nf.simulate(flat, np.zeros((0, 2)), **NAV)"),
        ("eval empty", [], "nf.eval(flat, np.zeros((0, 2)), **NAV)"),
    ])
    assert all(g.get("returned") for g in got.values()), got


def test_equilibria_and_continuation_refuse_what_the_command_line_refuses():
    eq = "nf.equilibria(flat, **NAV, "
    cont = "nf.continuation(flat, "
    cases = [
        ("equilibria basin_res huge", V, eq + "basin_res=100_000)"),
        ("equilibria basin_res negative", V, eq + "basin_res=-1)"),
        ("equilibria basin_res bool", T, eq + "basin_res=True)"),
        ("equilibria grid zero", V, eq + "grid=0, basin_res=0)"),
        ("equilibria grid huge", V, eq + "grid=10**6, basin_res=0)"),
        ("equilibria grid float", T, eq + "grid=4.0, basin_res=0)"),
        ("equilibria k nan", V, "nf.equilibria(flat, field='navigation', k=np.nan, basin_res=0)"),
        ("continuation too many k", V, cont + "list(np.arange(1.0, 200_002.0)), field='navigation')"),
        ("continuation range too many", V, cont + "'1..200001:1', field='navigation')"),
        ("continuation decreasing", V, cont + "[3, 2], field='navigation')"),
        ("continuation empty", V, cont + "[], field='navigation')"),
        ("continuation nan", V, cont + "[1, np.nan], field='navigation')"),
        ("continuation complex", T, cont + "[1j, 2], field='navigation')"),
        ("continuation bools", T, cont + "[True, 2], field='navigation')"),
        ("continuation garbage", V, cont + "'lots', field='navigation')"),
        ("continuation number", T, cont + "5, field='navigation')"),
        ("continuation res huge", V, cont + "[5, 6], field='navigation', res=100_000)"),
        ("continuation res zero", V, cont + "[5, 6], field='navigation', res=0)"),
        ("continuation res bool", T, cont + "[5, 6], field='navigation', res=True)"),
    ]
    got = check(cases)
    # The library's messages, which the command line prints too.
    assert got["equilibria basin_res huge"]["message"] == (
        "the seed map's resolution (--basin-res, basin_res) must be 1 to 8192 pixels a side, found 100000")
    assert got["continuation res huge"]["message"] == (
        "the basin maps' resolution (--res, res) must be 1 to 4096 pixels a side, found 100000")
    assert got["continuation too many k"]["message"] == "200001 values of k; at most 100000"


def test_basin_refuses_bad_grids_and_numbers():
    b = "nf.basin(eight, field='navigation', k=15, backend='cpu', "
    cases = [
        ("res zero", V, b + "res=0)"), ("res huge", V, b + "res=100_000)"), ("res pair zero", V, b + "res=(0, 5))"),
        ("res negative", V, b + "res=-4)"), ("res bool", V, b + "res=True)"), ("res string", V, b + "res='big')"),
        ("res float", V, b + "res=8.5)"), ("res triple", V, b + "res=(4, 4, 4))"),
        ("box empty", V, b + "res=4, box=(0, 0, 0, 0))"), ("box nan", V, b + "res=4, box=(np.nan, 1, 0, 1))"),
        ("box complex", T, b + "res=4, box=(1j, 1, 0, 1))"), ("box short", VT, b + "res=4, box=(0, 1, 0))"),
        ("box bools", T, b + "res=4, box=(False, True, False, True))"),
        ("slice in 2-D", V, b + "res=4, slice='xz@0,0,0')"),
        ("entropy_box zero", V, b + "res=4, entropy_box=0)"), ("entropy_box bool", T, b + "res=4, entropy_box=True)"),
        ("k bool", T, "nf.basin(eight, field='navigation', k=True, res=4)"),
        ("save unknown format", V, b + "res=4).save('/tmp/navfield-redteam.bmp')"),
        ("save nowhere", ["OSError"], b + "res=4).save('/nonexistent/dir/map.png')"),
    ]
    check(cases)


def test_sweep_and_merge_refuse_what_navfield_sweep_and_merge_refuse():
    s = "nf.sweep(**dict(TINY, "
    cases = [
        ("m garbage", V, s + "m='lots'))"), ("m fraction", V, s + "m=[2.5]))"), ("m negative", V, s + "m=-1))"),
        ("m huge", V, s + "m=10**9))"), ("m complex", V, s + "m=[1j]))"), ("m bools", V, s + "m=[True]))"),
        ("k nan", V, s + "m=2, k=[np.nan]))"), ("k zero", V, s + "m=2, k=[0]))"),
        ("k too many", V, s + "m=2, k=list(range(1, 100_002))))"),
        ("k range too many", V, s + "m=2, k='1..100001:1'))"),
        ("trials zero", V, s + "m=2, trials=0))"), ("trials negative", V, s + "m=2, trials=-1))"),
        ("trials bool", T, s + "m=2, trials=True))"), ("seed negative", V, s + "m=2, seed=-1))"),
        ("fields bogus", V, s + "m=2, fields='navigation,potential'))"), ("fields numbers", V, s + "m=2, fields=[1, 2]))"),
        ("shard reversed", V, s + "m=2, shard='3/2'))"), ("shard zero", V, s + "m=2, shard=(0, 0)))"),
        ("shard short", V, s + "m=2, shard=(1,)))"), ("shard bools", V, s + "m=2, shard=(True, 2)))"),
        ("shard floats", V, s + "m=2, shard=(0.5, 2)))"), ("eta zero", V, s + "m=2, eta=[0]))"),
        ("eps nan", V, s + "m=2, eps=np.nan))"), ("tol nan", V, s + "m=2, tol=np.nan))"),
        ("eps complex", T, s + "m=2, eps=1j))"),
        ("merge nothing", V, "nf.merge_sweeps([])"),
        ("merge not results", T, "nf.merge_sweeps([1, 2])"),
        ("merge a result", T, "nf.merge_sweeps(shards[0])"),
        ("merge a string", T, "nf.merge_sweeps('ab')"),
        ("merge one shard", V, "nf.merge_sweeps(shards[:1])"),
        ("merge twice", V, "nf.merge_sweeps([shards[0], shards[0]])"),
        ("merge bad manifest", V, "nf.merge_sweeps([shards[0], nf.SweepResult(shards[1].trials, shards[1].summary, {'x': 1})])"),
        ("merge bad columns", V, "nf.merge_sweeps([shards[0], nf.SweepResult({'m': [2]}, {}, shards[1].manifest)])"),
        ("merge nan manifest", V, "nf.merge_sweeps([shards[0], nf.SweepResult(shards[1].trials, shards[1].summary, "
                                  "dict(shards[1].manifest, eps=float('nan')))])"),
        ("merge stated rows", V, "nf.merge_sweeps([shards[0], nf.SweepResult(shards[1].trials, shards[1].summary, "
                                 "dict(shards[1].manifest, rows=shards[1].manifest['rows'] + 1))])"),
    ]
    got = check(cases)
    assert got["k too many"]["message"] == "k: 100001 values; at most 100000"
    assert "its manifest says" in got["merge stated rows"]["message"]


def test_the_world_refuses_bad_values():
    ws = "dict(center=[0, 0], radius=20)"
    pot = "dict(target=[0, 0])"
    cases = [
        ("radius nan", V, f"nf.World(workspace=dict(center=[0, 0], radius=np.nan), potential={pot})"),
        ("radius bool", V, f"nf.World(workspace=dict(center=[0, 0], radius=True), potential={pot})"),
        ("centre complex", V, f"nf.World(workspace=dict(center=np.array([1j, 0]), radius=20), potential={pot})"),
        ("centre 4-D", V, f"nf.World(workspace=dict(center=[0, 0, 0, 0], radius=20), potential={pot})"),
        ("no potential", T, f"nf.World(workspace={ws})"),
        ("obstacles not a list", V, f"nf.World(workspace={ws}, potential={pot}, obstacles=5)"),
        ("from_toml int", T, "nf.World.from_toml(5)"),
        ("from_toml missing", ["OSError"], "nf.World.from_toml('/nonexistent/world.toml')"),
        ("from_str garbage", V, "nf.World.from_str('[[[')"),
        ("random m bool", T, "nf.World.random(True, 1)"),
        ("random m negative", V, "nf.World.random(-1, 1)"),
        ("random m float", T, "nf.World.random(2.0, 1)"),
        ("random seed huge", V, "nf.World.random(2, 2**80)"),
        ("random trial none", T, "nf.World.random(2, 1, None)"),
    ]
    check(cases)


@pytest.mark.xfail(reason="SweepPlan (crates/analysis) has no size limit: 4e9 trials abort the "
                          "command line and Python alike, allocating the units", strict=False)
def test_a_sweep_too_large_to_list_is_refused():
    check([("trials huge", V, "nf.sweep(m='0..1000', k=10, trials=4_000_000_000, fields='navigation', "
                              "shard=(0, 4_000_000_000), backend='cpu')")])


# Ctrl-C. The child starts a long call, and a thread sends SIGINT (or asks Python to act as
# if it came) while the call works with the GIL released; the call must raise
# KeyboardInterrupt, soon, and never PanicException (numpy's API fetched while the signal is
# pending) or finish as if nothing happened.
INTERRUPTED = r"""
import os, signal, sys, threading, time, _thread
import numpy as np
import navfield as nf
eight = nf.World.from_toml(sys.argv[1] + "/worlds/eight.toml")
how, backend = sys.argv[2], sys.argv[3]
calls = {
    "basin": lambda: nf.basin(eight, field="navigation", k=15, res=200, stall=False, backend=backend),
    "sweep": lambda: nf.sweep(m="2..7", k="10..60:10", trials=150, stall=False, backend=backend),
    "equilibria": lambda: nf.equilibria(eight, field="navigation", k=15, basin_res=200, stall=False, backend=backend),
    "continuation": lambda: nf.continuation(eight, "2..40:1", field="navigation", res=64, stall=False, backend=backend),
    "simulate": lambda: nf.simulate(eight, np.random.default_rng(0).uniform(-14, 14, (40_000, 2)),
                                    field="navigation", k=15, stall=False, backend=backend),
}
def interrupt():
    time.sleep(0.5)
    if how == "kill":
        os.kill(os.getpid(), signal.SIGINT)
    else:
        _thread.interrupt_main()
threading.Thread(target=interrupt, daemon=True).start()
started = time.monotonic()
try:
    calls[sys.argv[4]]()
    print("finished")
except BaseException as e:
    print(type(e).__module__ + "." + type(e).__name__, round(time.monotonic() - started, 2))
"""

# A stop waits for the chunk (or GPU dispatch) running when it is asked, plus what asks for
# no stop (an equilibrium search at one k): seconds on CI's two cores, where the whole calls
# take tens of seconds.
PROMPT_S = 6.0


def interrupted(function, how="interrupt_main", backend="cpu"):
    p = subprocess.run(
        [sys.executable, "-c", INTERRUPTED, str(REPO), how, backend, function],
        capture_output=True, text=True, timeout=300,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout.split()


@pytest.mark.parametrize("function", ["basin", "sweep", "equilibria", "continuation", "simulate"])
def test_ctrl_c_becomes_keyboard_interrupt_soon(function):
    got = interrupted(function)
    assert got[0] == "builtins.KeyboardInterrupt", got
    assert float(got[1]) < PROMPT_S, got


def test_a_real_sigint_from_a_thread_becomes_keyboard_interrupt():
    got = interrupted("sweep", how="kill")
    assert got[0] == "builtins.KeyboardInterrupt", got
    assert float(got[1]) < PROMPT_S, got


def test_ctrl_c_stops_the_gpu_between_dispatches():
    # On llvmpipe (CI's adapter) one tile of this map runs for tens of seconds: the stop
    # comes between dispatches, not at the end of the tile.
    p = subprocess.run(
        [sys.executable, "-c", "import navfield as nf; nf.basin(nf.World.from_toml(%r), field='navigation', "
         "k=15, res=4, backend='gpu')" % str(REPO / "worlds/eight.toml")],
        capture_output=True, text=True, timeout=120,
    )
    if p.returncode != 0:
        pytest.skip(f"no GPU: {p.stderr.strip().splitlines()[-1:]}")
    got = interrupted("basin", backend="gpu")
    assert got[0] == "builtins.KeyboardInterrupt", got
    assert float(got[1]) < PROMPT_S, got


def test_no_mesa_error_line_reaches_the_user():
    # Without a desktop session (no XDG_RUNTIME_DIR), Mesa's device-select layer prints
    # "error: XDG_RUNTIME_DIR is invalid or not set in the environment." from every Vulkan
    # instance, a line that reads like navfield's own errors; navfield turns the layer off.
    env = {k: v for k, v in os.environ.items() if k not in ("XDG_RUNTIME_DIR", "NODEVICE_SELECT")}
    code = textwrap.dedent(f"""
        import navfield as nf
        w = nf.World.from_toml({str(REPO / 'worlds/eight.toml')!r})
        try:
            nf.basin(w, field="navigation", k=15, res=4, backend="gpu")
        except nf.GpuError:
            pass
        nf.basin(w, field="navigation", k=15, res=4, backend="auto")
    """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "XDG_RUNTIME_DIR" not in p.stderr, p.stderr
    assert not any(line.startswith("error:") for line in p.stderr.splitlines()), p.stderr
