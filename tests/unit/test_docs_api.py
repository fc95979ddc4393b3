"""docs/api.md's examples run as written (from a folder holding the repository's fixtures)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "api.md").read_text(), re.S)


def test_the_page_has_examples():
    assert len(BLOCKS) >= 4


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_api_example_runs(index, tmp_path, monkeypatch):
    (tmp_path / "fixtures").symlink_to(ROOT / "fixtures")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "data").symlink_to(ROOT / "tests" / "data")
    (tmp_path / "build").mkdir()
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in BLOCKS[: index + 1]:  # later blocks may use names of earlier ones
        exec(compile(block, f"docs/api.md block {index}", "exec"), namespace)
