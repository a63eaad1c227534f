import csv

import numpy as np
import pytest

import navfield
from conftest import cli, cli_error

PLAN = dict(m=[2, 3], k=[20, 40], trials=5, fields=["navigation", "corrected"], seed=3)
FLAGS = ["--m", "2,3", "--k", "20,40", "--trials", 5, "--fields", "navigation,corrected", "--seed", 3]
INTS = {"m", "trial", "steps", "trials", "converged"}
STRINGS = {"field", "outcome"}


def read_columns(path):
    rows = list(csv.DictReader(open(path)))
    return {name: [row[name] for row in rows] for name in rows[0]}


def same_column(name, ours, theirs, places=None):
    if name in STRINGS:
        assert ours.tolist() == theirs, name
    elif name == "obstacle" and places is None:
        assert ours.tolist() == [int(v) if v else -1 for v in theirs]
    elif name in INTS:
        assert ours.tolist() == [int(v) for v in theirs], name
    elif places is None:
        assert ours.tolist() == [float(v) for v in theirs], name
    else:
        np.testing.assert_allclose(ours, [float(v) for v in theirs], rtol=0, atol=0.6 * 10**-places)


@pytest.fixture(scope="module")
def whole():
    return navfield.sweep(backend="cpu", **PLAN)


def test_sweep_equals_the_command_lines_trials_and_summary(tmp_path, whole):
    cli("sweep", *FLAGS, "--backend", "cpu", "--quiet", "--out", tmp_path / "t.csv", "--summary", tmp_path / "s.csv")
    trials = read_columns(tmp_path / "t.csv")
    assert set(whole.trials) == set(trials) | {"eta"}
    for name, values in trials.items():
        same_column(name, whole.trials[name], values)
    assert whole.trials["m"].dtype == np.uint32 and whole.trials["obstacle"].dtype == np.int32
    assert len(whole) == 2 * 5 * 2 * 2
    summary = read_columns(tmp_path / "s.csv")
    assert set(whole.summary) == set(summary) | {"eta"}
    for name, values in summary.items():
        same_column(name, whole.summary[name], values, places=6)


def test_shards_merge_to_the_whole_sweep(whole):
    parts = [navfield.sweep(backend="cpu", shard=(i, 3), **PLAN) for i in (2, 0, 1)]
    merged = navfield.merge_sweeps(parts)
    for name in whole.trials:
        np.testing.assert_array_equal(merged.trials[name], whole.trials[name])
    for name in whole.summary:
        np.testing.assert_array_equal(merged.summary[name], whole.summary[name])
    with pytest.raises(ValueError, match="shards"):
        navfield.merge_sweeps(parts[:2])
    with pytest.raises(ValueError, match="different sweeps"):
        navfield.merge_sweeps([parts[0], navfield.sweep(backend="cpu", shard=(1, 3), **dict(PLAN, seed=4))])


def test_sweep_refuses_bad_values_with_the_command_lines_message(tmp_path):
    out = tmp_path / "t.csv"
    with pytest.raises(ValueError) as e:
        navfield.sweep(m=-1, trials=1)
    assert str(e.value) == cli_error("sweep", "--m=-1", "--trials", 1, "--out", out)
    with pytest.raises(ValueError) as e:
        navfield.sweep(m=2, trials=1, shard=(3, 2))
    assert str(e.value) == cli_error("sweep", "--m", 2, "--trials", 1, "--shard", "3/2", "--out", out)
    with pytest.raises(ValueError) as e:
        navfield.sweep(m=2, trials=1, fields="navigation,potential")
    assert str(e.value) == cli_error("sweep", "--m", 2, "--trials", 1, "--fields", "navigation,potential", "--out", out)
    with pytest.raises(ValueError) as e:
        navfield.sweep(m=2, trials=0)
    assert str(e.value) == cli_error("sweep", "--m", 2, "--trials", 0, "--out", out)
