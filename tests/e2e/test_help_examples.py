"""Every example in every command's --help runs as written (from a folder holding a copy of fixtures/)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from quatconv.cli.main import cli
from tests.paths import ROOT

# The order matters: later examples use what earlier ones wrote (door.glb, arm.glb, anim/).
COMMANDS = [[], ["convert"], ["inspect"], ["plot"]]


def examples(command: list[str]) -> list[str]:
    text = CliRunner().invoke(cli, [*command, "--help"], prog_name="quatconv").output
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("Example"))
    found = []
    for line in lines[start + 1 :]:
        if not line.strip():
            break
        found.append(line.strip())
    return found


def test_every_command_has_examples():
    assert set(cli.commands) == {"convert", "inspect", "plot"}
    for command in COMMANDS:
        assert examples(command), f"quatconv {' '.join(command)} --help has no example"


def test_every_help_example_runs(tmp_path):
    pytest.importorskip("matplotlib")
    shutil.copytree(ROOT / "fixtures", tmp_path / "fixtures")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    env["MPLCONFIGDIR"] = str(tmp_path / ".mpl")
    for command in COMMANDS:
        for line in examples(command):
            assert line.startswith(("quatconv ", "cat ")), line
            result = subprocess.run(
                ["bash", "-c", f"set -o pipefail; {line}"],
                cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120, check=False,
            )  # fmt: skip
            assert result.returncode == 0, f"{line}\n{result.stderr}"
    for made in ("door.glb", "imu.gltf", "door2.glb", "door30.glb", "arm.glb", "arm2.glb", "door.csv",
                 "anim/arm_quat.glb", "anim/tumble_matrix.glb", "health.json", "door.png", "door.svg",
                 "arm.png"):  # fmt: skip
        assert (tmp_path / made).stat().st_size > 0, made
