"""quatconv as a pure function of its inputs (what remote execution and build caches rely on), and
click's shell completion."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from tests.paths import FIXTURES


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
    ok = subprocess.run(
        [sys.executable, *args, "-o", str(normal / "door.glb")], capture_output=True, check=False
    )
    assert ok.returncode == 0, ok.stderr
    os.chmod(src, 0o555)
    try:
        result = subprocess.run(
            [sys.executable, *args, "-o", str(pure / "door.glb"), "--depfile", str(pure / "door.d")],
            env={}, cwd=work, capture_output=True, check=False, timeout=300,
        )  # fmt: skip
    finally:
        os.chmod(src, 0o755)
    assert result.returncode == 0, result.stderr
    assert (pure / "door.glb").read_bytes() == (normal / "door.glb").read_bytes()
    assert sorted(p.name for p in pure.iterdir()) == ["door.d", "door.glb"]
    assert list(work.iterdir()) == [] and [p.name for p in src.iterdir()] == ["door.csv"]


def test_bash_completion_script():
    quatconv = Path(sys.executable).parent / "quatconv"
    result = subprocess.run(
        [str(quatconv)], env={**os.environ, "_QUATCONV_COMPLETE": "bash_source"},
        capture_output=True, text=True, check=False, timeout=60,
    )  # fmt: skip
    assert result.returncode == 0
    assert (
        "_quatconv_completion()" in result.stdout
        and "complete -o nosort -F _quatconv_completion quatconv" in result.stdout
    )
    words = subprocess.run(
        [str(quatconv)], env={**os.environ, "_QUATCONV_COMPLETE": "bash_complete", "COMP_WORDS": "quatconv conv",
                              "COMP_CWORD": "1"},
        capture_output=True, text=True, check=False, timeout=60,
    )  # fmt: skip
    assert "plain,convert" in words.stdout
