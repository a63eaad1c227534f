"""Shared helpers: the command line's binary (the Python package is tested against it on the
same inputs) and the repository's worlds."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
WORLDS = REPO / "worlds"


def navfield_bin() -> Path:
    """NAVFIELD_BIN, else the release build `cargo test --release` leaves in target/."""
    path = Path(os.environ.get("NAVFIELD_BIN", REPO / "target" / "release" / "navfield"))
    if not path.is_file():
        pytest.fail(f"no navfield binary at {path}: run cargo build --release, or set NAVFIELD_BIN")
    return path


def cli(*args: object, check: bool = True) -> subprocess.CompletedProcess:
    """Runs `navfield ARGS` on the CPU backend's defaults; fails the test on a non-zero exit
    unless `check` is False."""
    env = dict(os.environ, NODEVICE_SELECT="1")
    p = subprocess.run(
        [str(navfield_bin()), *map(str, args)], capture_output=True, text=True, env=env
    )
    if check and p.returncode != 0:
        pytest.fail(f"navfield {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
    return p


def cli_error(*args: object) -> str:
    """The one-line message of a command that must fail with status 2, without `error: `."""
    p = cli(*args, check=False)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


def load_json(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def assert_same_array(ours: np.ndarray, theirs: np.ndarray) -> None:
    """Same dtype, shape and bytes."""
    assert ours.dtype == theirs.dtype, (ours.dtype, theirs.dtype)
    assert ours.shape == theirs.shape, (ours.shape, theirs.shape)
    assert ours.tobytes() == theirs.tobytes()


@pytest.fixture(scope="session")
def eight():
    import navfield

    return navfield.World.from_toml(WORLDS / "eight.toml")


@pytest.fixture(scope="session")
def flat():
    import navfield

    return navfield.World.from_toml(WORLDS / "flat.toml")
