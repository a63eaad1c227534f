import numpy as np
import pytest

import navfield
from conftest import WORLDS, assert_same_array, cli, load_json


@pytest.mark.parametrize("field, jacobian", [("navigation", True), ("corrected", False)])
def test_eval_equals_the_command_lines_table(tmp_path, eight, field, jacobian):
    inside = eight.obstacles[0]["center"]
    points = np.array([[0.5, 16.0], [-15.0, 5.0], inside, [30.0, 0.0], [16.0, 5.0]])
    np.save(tmp_path / "p.npy", points)
    flags = ["--jacobian"] if jacobian else []
    cli("eval", WORLDS / "eight.toml", "--field", field, "--k", 15, "--points", tmp_path / "p.npy",
        "--out", tmp_path / "v.npy", *flags)
    ev = navfield.eval(eight, points, field=field, k=15, jacobian=jacobian)
    assert_same_array(ev.table, np.load(tmp_path / "v.npy"))
    assert ev.columns == load_json(tmp_path / "v.npy.json")["columns"]
    assert ev.g.shape == (5, 2) and ev.direction.shape == (5, 2)
    assert ev.free.tolist() == [True, True, False, False, True]
    assert np.isnan(ev.g[2]).all()
    if jacobian:
        assert ev.jacobian_h.shape == (5, 2, 2)
        np.testing.assert_array_equal(ev.jacobian_h[:, 0, 1], ev["jh_xy"])
    else:
        with pytest.raises(AttributeError):
            ev.jacobian_g


def test_eval_refuses_points_of_the_wrong_dimension(eight):
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        navfield.eval(eight, np.zeros((3, 3)), k=15)
