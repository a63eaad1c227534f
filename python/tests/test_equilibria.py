import navfield
from conftest import WORLDS, cli, load_json


def test_equilibria_equal_the_command_lines(tmp_path, flat):
    cli("equilibria", WORLDS / "flat.toml", "--field", "navigation", "--k", 10, "--backend", "cpu",
        "--basin-res", 32, "--json", tmp_path / "eq.json")
    theirs = load_json(tmp_path / "eq.json")
    ours = navfield.equilibria(flat, field="navigation", k=10, backend="cpu", basin_res=32)
    for key in ["equilibria", "counts", "poincare_hopf", "grid", "basin_res", "basin_clusters"]:
        assert ours[key] == theirs[key], key
    assert any(e["target"] for e in ours["equilibria"])


def test_continuation_equals_the_command_lines(tmp_path, flat):
    cli("continue", WORLDS / "flat.toml", "--field", "navigation", "--k", "2..12:2",
        "--out", tmp_path / "c.csv", "--json", tmp_path / "c.json", "--quiet")
    theirs = load_json(tmp_path / "c.json")
    seen = []
    ours = navfield.continuation(flat, "2..12:2", field="navigation",
                                 progress=lambda d, n: seen.append((d, n)))
    listed = navfield.continuation(flat, [2, 4, 6, 8, 10, 12], field="navigation")
    for key in ["ks", "branches", "critical_k"]:
        assert ours[key] == theirs[key] == listed[key], key
    assert seen and seen[-1][1] == 6
