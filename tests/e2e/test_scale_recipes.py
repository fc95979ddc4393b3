"""docs/scale.md's recipes that CI can afford, run as written: the Snakefile with the real snakemake.

The Ray recipe is marked untested on the page (its package is too large for the CI budget)."""

from __future__ import annotations

import os
import re
import shutil
import sys
from pathlib import Path

import pytest

from tests.paths import FIXTURES, ROOT
from tests.processes import run_process

PAGE = (ROOT / "docs" / "scale.md").read_text()
SNAKEMAKE = Path(sys.executable).parent / "snakemake"


def _snakemake() -> Path:
    if sys.version_info < (3, 11):
        pytest.skip("snakemake 8 and later need Python 3.11 (the test extra installs it there only)")
    if not SNAKEMAKE.exists():
        pytest.fail(
            "snakemake is not installed: `make test` installs it (pip install -e '.[test]')", pytrace=False
        )
    return SNAKEMAKE


def test_the_snakefile_recipe(tmp_path):
    snakemake = _snakemake()
    snakefile = next(b for b in re.findall(r"```python\n(.*?)```", PAGE, re.S) if b.startswith("# Snakefile"))
    command = next(b for b in re.findall(r"```sh\n(.*?)```", PAGE, re.S) if b.startswith("snakemake "))
    args = command.strip().split()
    assert args[0] == "snakemake" and len(command.strip().splitlines()) == 1
    (tmp_path / "Snakefile").write_text(snakefile)
    (tmp_path / "takes").mkdir()
    shutil.copy(FIXTURES / "arm_quat.csv", tmp_path / "takes" / "arm.csv")
    shutil.copy(FIXTURES / "tumble_matrix.csv", tmp_path / "takes" / "tumble.csv")
    # The rule's shell finds quatconv on PATH, as it would in a user's environment.
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    first = run_process([snakemake, *args[1:]], cwd=tmp_path, env=env, timeout=120)
    assert first.returncode == 0, first.stderr
    from quatconv import ConvertOptions, convert_file

    for take in ("arm", "tumble"):
        alone = tmp_path / "alone" / f"{take}.glb"
        alone.parent.mkdir(exist_ok=True)
        convert_file(str(tmp_path / "takes" / f"{take}.csv"), str(alone), ConvertOptions.from_flat(fps=30.0))
        assert (tmp_path / "anim" / f"{take}.glb").read_bytes() == alone.read_bytes()
    stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "anim").iterdir()}
    assert sorted(stamps) == ["arm.glb", "tumble.glb"]
    again = run_process([snakemake, *args[1:]], cwd=tmp_path, env=env, timeout=120)
    assert again.returncode == 0, again.stderr
    assert "Nothing to be done" in again.stdout + again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "anim").iterdir()} == stamps


def test_the_ray_recipe_is_marked_untested():
    assert "## Ray (untested)" in PAGE and "**untested**" in PAGE
