"""The README's and the guide's Python examples, run.

Every fenced block whose info string is exactly `python` (opened with ``` at column 0) in
README.md and docs/guide/src/**/*.md runs as its own script, in a fresh directory holding a
copy of the repository's worlds/ and the files of the page's earlier `LANG file=NAME` blocks,
with MPLBACKEND=Agg. Blocks marked otherwise (`python norun`, `sh`, ...) are not run; the
command-line examples (`console` blocks) are run by the Rust tests (tests/navfield/docs.rs).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO, WORLDS

PAGES = [REPO / "README.md", *sorted((REPO / "docs" / "guide" / "src").rglob("*.md"))]


def fenced_blocks(text: str) -> list[tuple[int, str, str]]:
    """(line of the opening fence, info string, body) of each fenced block."""
    blocks, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        if lines[i].startswith("```"):
            start, info, body = i + 1, lines[i][3:].strip(), []
            i += 1
            while i < len(lines) and lines[i].rstrip() != "```":
                body.append(lines[i])
                i += 1
            if i == len(lines):
                raise ValueError(f"line {start}: the block opened here is never closed")
            blocks.append((start, info, "\n".join(body) + "\n"))
        i += 1
    return blocks


def file_name(info: str) -> str | None:
    return next((w[len("file="):] for w in info.split() if w.startswith("file=")), None)


def examples() -> list:
    """One pytest parameter per `python` block: its page, line, code and the page's files
    written before it."""
    params = []
    for page in PAGES:
        files: dict[str, str] = {}
        for line, info, body in fenced_blocks(page.read_text()):
            name = file_name(info)
            if name is not None:
                files[name] = body
            elif info == "python":
                where = f"{page.relative_to(REPO)}:{line}"
                params.append(pytest.param(where, body, dict(files), id=where))
    return params


EXAMPLES = examples()


def test_the_extractor_takes_only_python_blocks_and_earlier_files():
    text = ("```toml file=w.toml\nname = 1\n```\n\n```python\nprint(1)\n```\n\n"
            "```python norun\nx\n```\n\n```sh\ny\n```\n")
    blocks = fenced_blocks(text)
    assert [(line, info) for line, info, _ in blocks] == [
        (1, "toml file=w.toml"), (5, "python"), (9, "python norun"), (13, "sh")]
    assert file_name(blocks[0][1]) == "w.toml" and blocks[0][2] == "name = 1\n"
    assert [b[1] for b in blocks].count("python") == 1
    with pytest.raises(ValueError, match="line 1"):
        fenced_blocks("```python\nprint(1)\n")
    # The docs hold Python examples, and the README one of them.
    assert len(EXAMPLES) >= 5
    assert any(p.values[0].startswith("README.md:") for p in EXAMPLES)


@pytest.mark.parametrize("where,code,files", EXAMPLES)
def test_python_example_runs(where, code, files, tmp_path):
    if "matplotlib" in code:
        pytest.importorskip("matplotlib")
    shutil.copytree(WORLDS, tmp_path / "worlds")
    for name, body in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(body)
    env = dict(os.environ, MPLBACKEND="Agg")
    env.setdefault("NAVFIELD_BIN", str(REPO / "target" / "release" / "navfield"))
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, f"{where}: the example exited {p.returncode}; stderr:\n{p.stderr}"
