import csv

import numpy as np
import pytest

import navfield
from conftest import WORLDS, cli, cli_error

STARTS = [(0.0, -15.0), (5.0, 5.0), (0.0, -6.0), (12.5, -3.25)]


def test_simulate_equals_the_command_lines_results_and_paths(tmp_path, flat):
    path = WORLDS / "flat.toml"
    starts = tmp_path / "starts.csv"
    starts.write_text("x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in STARTS))
    cli("simulate", path, "--field", "navigation", "--k", 10, "--starts", starts, "--backend", "cpu",
        "--out", tmp_path / "r.csv", "--trajectory", tmp_path / "t.csv", "--every", 7)
    rows = list(csv.DictReader(open(tmp_path / "r.csv")))
    r = navfield.simulate(flat, np.array(STARTS), field="navigation", k=10, backend="cpu",
                          trajectories=True, every=7)
    assert r["outcome"].dtype == np.uint8 and r["outcome"].shape == (len(STARTS),)
    assert r["steps"].dtype == np.uint32 and r["obstacle"].dtype == np.int32
    assert r["final"].dtype == np.float64 and r["final"].shape == (len(STARTS), 2)
    assert [navfield.OUTCOMES[c] for c in r["outcome"]] == [row["outcome"] for row in rows]
    assert r["steps"].tolist() == [int(row["steps"]) for row in rows]
    assert r["obstacle"].tolist() == [int(row["obstacle"]) if row["obstacle"] else -1 for row in rows]
    assert r["final"].tolist() == [[float(row["x"]), float(row["y"])] for row in rows]
    assert "invalid-start" in [row["outcome"] for row in rows]
    traj = list(csv.DictReader(open(tmp_path / "t.csv")))
    for i, (p, steps) in enumerate(zip(r["paths"], r["path_steps"])):
        mine = [row for row in traj if int(row["index"]) == i]
        assert steps.dtype == np.uint32 and p.shape == (len(mine), 2)
        assert steps.tolist() == [int(row["step"]) for row in mine]
        assert p.tolist() == [[float(row["x"]), float(row["y"])] for row in mine]


def test_simulate_without_paths_gives_the_same_results(flat):
    a = navfield.simulate(flat, STARTS, field="corrected", k=4, backend="cpu")
    b = navfield.simulate(flat, STARTS, field="corrected", k=4, backend="cpu", trajectories=True)
    for key in ["outcome", "steps", "obstacle", "final"]:
        np.testing.assert_array_equal(a[key], b[key])
    assert "paths" not in a


def test_simulate_refuses_bad_starts_and_parameters(flat):
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        navfield.simulate(flat, [1.0, 2.0], field="navigation", k=4)
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        navfield.simulate(flat, [[1.0, 2.0, 3.0]], field="navigation", k=4)
    with pytest.raises(ValueError) as e:
        navfield.simulate(flat, STARTS, field="navigation", k=4, eps=-1.0)
    assert str(e.value) == cli_error("simulate", WORLDS / "flat.toml", "--field", "navigation", "--k", 4,
                                     "--eps=-1", "--start", "1,1")
