"""docs/scale.md's recipes, run as written: the Snakefile with the real snakemake, the Ray script with
the real Ray (both in the test extra: each installs from PyPI in seconds)."""

from __future__ import annotations

import os
import re
import shutil
import sys
import tempfile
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


def test_the_ray_recipe(tmp_path):
    """The Ray script on a local Ray instance, its /shared paths pointed at tmp_path, four takes."""
    try:
        import ray  # noqa: F401
    except ImportError:
        pytest.fail("ray is not installed: `make test` installs it (pip install -e '.[test]')", pytrace=False)
    script = next(b for b in re.findall(r"```python\n(.*?)```", PAGE, re.S) if "class RayExecutor" in b)
    shared = tmp_path / "shared"
    (shared / "takes").mkdir(parents=True)
    (shared / "anim").mkdir()
    takes = {
        "arm": "arm_quat.csv",
        "tumble": "tumble_matrix.csv",
        "imu": "imu_rotvec.csv",
        "door": "arm_quat.csv",
    }
    for take, fixture in takes.items():
        shutil.copy(FIXTURES / fixture, shared / "takes" / f"{take}.csv")
    (shared / "takes" / "imu.csv").write_text("time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,nope,0,1\n")  # exit 3
    # Ray's sockets live under its temporary folder, and a Unix socket path has at most 107 bytes: a short
    # folder of its own, not tmp_path. HOME too, for what Ray keeps there (~/.ray).
    ray_tmp = tempfile.mkdtemp(prefix="qr")
    env = {
        **os.environ,
        "RAY_TMPDIR": ray_tmp,
        "HOME": str(tmp_path / "home"),
        "RAY_USAGE_STATS_ENABLED": "0",
    }
    try:
        result = run_process(
            [sys.executable, "-c", script.replace("/shared", str(shared))], env=env, cwd=tmp_path, timeout=180
        )
    finally:
        shutil.rmtree(ray_tmp, ignore_errors=True)
    assert result.returncode == 0, result.stderr
    printed = [line.split(" ", 2) for line in result.stdout.splitlines()]
    assert [(Path(p).stem, code) for p, code, _ in printed] == [
        ("arm", "0"), ("door", "0"), ("imu", "3"), ("tumble", "0")
    ]  # fmt: skip
    assert printed[2][2].startswith(f"{shared / 'takes' / 'imu.csv'}:3: ")
    from quatconv import ConvertOptions, convert_file

    for take in ("arm", "door", "tumble"):
        alone = tmp_path / "alone" / f"{take}.glb"
        alone.parent.mkdir(exist_ok=True)
        convert_file(str(shared / "takes" / f"{take}.csv"), str(alone), ConvertOptions.from_flat(fps=30.0))
        assert (shared / "anim" / f"{take}.glb").read_bytes() == alone.read_bytes()
    assert sorted(p.name for p in (shared / "anim").iterdir()) == ["arm.glb", "door.glb", "tumble.glb"]
