"""quatconv as a pure function of its inputs (what remote execution and build caches rely on), and
click's shell completion."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

from tests.paths import FIXTURES
from tests.processes import run_process


def test_empty_environment_and_a_read_only_input_folder(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(FIXTURES / "door_euler.csv", src / "door.csv")
    args = ["-m", "quatconv", "convert", str(src / "door.csv"), "--euler", "XYZ", "--degrees", "--fps", "30"]
    normal = tmp_path / "normal"
    pure = tmp_path / "pure"
    work = tmp_path / "cwd"
    for folder in (normal, pure, work):
        folder.mkdir()
    ok = run_process([sys.executable, *args, "-o", normal / "door.glb"], text=False)
    assert ok.returncode == 0, ok.stderr
    os.chmod(src, 0o555)
    try:
        result = run_process(
            [sys.executable, *args, "-o", pure / "door.glb", "--depfile", pure / "door.d"],
            env={},
            cwd=work,
            text=False,
        )
    finally:
        os.chmod(src, 0o755)
    assert result.returncode == 0, result.stderr
    assert (pure / "door.glb").read_bytes() == (normal / "door.glb").read_bytes()
    assert sorted(p.name for p in pure.iterdir()) == ["door.d", "door.glb"]
    assert list(work.iterdir()) == [] and [p.name for p in src.iterdir()] == ["door.csv"]


def test_bash_completion_script():
    quatconv = Path(sys.executable).parent / "quatconv"
    result = run_process([quatconv], env={**os.environ, "_QUATCONV_COMPLETE": "bash_source"}, timeout=60)
    assert result.returncode == 0
    assert (
        "_quatconv_completion()" in result.stdout
        and "complete -o nosort -F _quatconv_completion quatconv" in result.stdout
    )
    words = run_process(
        [quatconv],
        env={
            **os.environ,
            "_QUATCONV_COMPLETE": "bash_complete",
            "COMP_WORDS": "quatconv conv",
            "COMP_CWORD": "1",
        },
        timeout=60,
    )
    assert "plain,convert" in words.stdout
