import pickle

import numpy as np
import pytest

import navfield
from conftest import WORLDS, cli, cli_error


def test_from_toml_reads_the_file(eight):
    assert eight.name == "eight"
    assert eight.dim == 2
    assert eight.radius > 0
    assert eight.center.shape == (2,) and eight.target.shape == (2,)
    assert len(eight.obstacles) == len(navfield.World.from_str(eight.to_toml()).obstacles)
    assert "eight" in repr(eight) and "obstacles" in repr(eight)


def test_to_toml_reads_back_to_the_same_world(eight):
    again = navfield.World.from_str(eight.to_toml())
    assert again.to_toml() == eight.to_toml()


def test_plain_python_values_make_the_same_world_as_toml():
    text = """
name = "two"
[workspace]
center = [0.0, 0.0]
radius = 10.0
[potential]
target = [1.0, 2.0]
Q = [[2.0, 0.0], [0.0, 1.0]]
[[obstacles]]
center = [4.0, -3.0]
A = [[1.0, 0.0], [0.0, 4.0]]
r = 1.5
[[obstacles]]
center = [-4.0, 3.0]
semi_axes = [2.0, 0.5]
rotation_deg = 30.0
"""
    w = navfield.World(
        name="two",
        workspace={"center": np.array([0.0, 0.0]), "radius": 10},
        potential={"target": (1.0, 2.0), "Q": [[2.0, 0.0], [0.0, 1.0]]},
        obstacles=[
            {"center": [4.0, -3.0], "A": np.diag([1.0, 4.0]), "r": 1.5},
            {"center": [-4.0, 3.0], "semi_axes": [2.0, 0.5], "rotation_deg": 30.0},
        ],
    )
    assert w.to_toml() == navfield.World.from_str(text).to_toml()
    np.testing.assert_array_equal(w.obstacles[0]["A"], [[1.0, 0.0], [0.0, 4.0]])


def test_random_is_the_command_lines_random_world():
    w = navfield.World.random(4, 7, trial=2)
    text = cli("random", "--m", 4, "--seed", 7, "--trial", 2).stdout
    assert navfield.World.from_str(text).to_toml() == w.to_toml()
    assert len(w.run["start"]) == 2


def test_check_gives_the_papers_condition_per_obstacle():
    path = WORLDS / "flat.toml"
    rows = navfield.World.from_toml(path).check()
    out = cli("check", path).stdout
    holding = sum(r["holds"] for r in rows)
    assert f"the condition holds for {holding} of {len(rows)} obstacles" in out
    for r in rows:
        assert set(r) == {"obstacle", "mu_min", "mu_max", "distance", "lhs", "rhs", "holds"}
        assert r["holds"] == (r["lhs"] < r["rhs"])


def test_a_bad_world_raises_the_command_lines_message(tmp_path):
    bad = tmp_path / "overlap.toml"
    bad.write_text(
        """
[workspace]
center = [0.0, 0.0]
radius = 10.0
[potential]
target = [0.0, 0.0]
[[obstacles]]
center = [4.0, 0.0]
A = [[1.0, 0.0], [0.0, 1.0]]
r = 2.0
[[obstacles]]
center = [5.0, 0.0]
A = [[1.0, 0.0], [0.0, 1.0]]
r = 2.0
"""
    )
    message = cli_error("check", bad)
    with pytest.raises(ValueError) as e:
        navfield.World.from_toml(bad)
    assert str(e.value) == message
    with pytest.raises(ValueError, match="overlap"):
        navfield.World.from_str(bad.read_text())


def test_bad_values_raise_value_error():
    with pytest.raises(ValueError, match="radius"):
        navfield.World(workspace={"center": [0, 0]}, potential={"target": [0, 0]})
    with pytest.raises(ValueError):
        navfield.World(workspace={"center": [0, 0], "radius": -1.0}, potential={"target": [0, 0]})
    with pytest.raises(ValueError):
        navfield.World(workspace={"center": [0, 0], "radius": 1.0}, potential={"target": [5, 0]})


def test_a_missing_file_raises_os_error(tmp_path):
    with pytest.raises(OSError):
        navfield.World.from_toml(tmp_path / "none.toml")


def test_worlds_pickle(eight):
    again = pickle.loads(pickle.dumps(eight))
    assert again.to_toml() == eight.to_toml()
