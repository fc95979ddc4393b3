"""Every example in every command's --help runs as written (from a folder holding a copy of fixtures/)."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest

from tests.cli.runner import COMMANDS, help_examples
from tests.paths import ROOT
from tests.processes import run_process


def test_every_help_example_runs(tmp_path):
    pytest.importorskip("matplotlib")
    shutil.copytree(ROOT / "fixtures", tmp_path / "fixtures")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    env["MPLCONFIGDIR"] = str(tmp_path / ".mpl")
    for command in COMMANDS:
        for line in help_examples(*command):
            assert line.startswith(("quatconv ", "cat ")), line
            result = run_process(
                ["bash", "-c", f"set -o pipefail; {line}"], cwd=tmp_path, env=env, timeout=120
            )
            assert result.returncode == 0, f"{line}\n{result.stderr}"
    for made in ("door.glb", "imu.gltf", "door2.glb", "door30.glb", "arm.glb", "arm2.glb", "door.csv",
                 "anim/arm_quat.glb", "anim/tumble_matrix.glb", "health.json", "door.png", "door.svg",
                 "arm.png", "wave.png"):  # fmt: skip
        assert (tmp_path / made).stat().st_size > 0, made
