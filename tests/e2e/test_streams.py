"""Each input is read once, as a stream: a named FIFO, a process substitution and /dev/stdin convert
like the file they carry (the kind sniffed from the bytes already read), and nothing hangs."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from tests import gltf_readback
from tests.paths import FIXTURES

QUATCONV = f"{shlex.quote(sys.executable)} -m quatconv"


def shell(command: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["bash", "-c", f"set -o pipefail; {command}"], cwd=cwd, capture_output=True, text=True, timeout=60
    )


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    (tmp_path / "arm.csv").write_bytes((FIXTURES / "arm_quat.csv").read_bytes())
    result = shell(f"{QUATCONV} convert arm.csv -o arm.glb -q", tmp_path)
    assert result.returncode == 0, result.stderr
    return tmp_path


def same_animation(a: Path, b: Path) -> None:
    """The same channels with the same keys (the animation's name is the input's stem, so it differs)."""
    (got,) = gltf_readback.animations(a).values()
    (expected,) = gltf_readback.animations(b).values()
    assert got.keys() == expected.keys()
    for key, (times, values, interpolation) in expected.items():
        np.testing.assert_array_equal(got[key][0], times)
        np.testing.assert_array_equal(got[key][1], values)
        assert got[key][2] == interpolation


@pytest.mark.parametrize("source", ["arm.csv", "arm.glb"])
def test_a_named_fifo_is_read_once(folder, source):
    fifo = folder / "pipe"
    os.mkfifo(fifo)
    data = (folder / source).read_bytes()

    def feed() -> None:
        with open(fifo, "wb") as handle:  # blocks until quatconv opens the FIFO; a second open would hang
            handle.write(data)

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    result = shell(f"{QUATCONV} convert pipe -o from_fifo.glb", folder)
    writer.join(timeout=5)
    assert result.returncode == 0, result.stderr
    same_animation(folder / "from_fifo.glb", folder / "arm.glb")


@pytest.mark.parametrize("source", ["arm.csv", "arm.glb"])
def test_process_substitution_and_dev_stdin(folder, source):
    result = shell(f"{QUATCONV} convert <(cat {source}) -o substituted.glb", folder)
    assert result.returncode == 0, result.stderr
    same_animation(folder / "substituted.glb", folder / "arm.glb")
    result = shell(f"cat {source} | {QUATCONV} convert /dev/stdin -o piped.glb", folder)
    assert result.returncode == 0, result.stderr
    same_animation(folder / "piped.glb", folder / "arm.glb")


def test_inspect_reads_a_substitution_once(folder):
    result = shell(f"{QUATCONV} inspect <(cat arm.glb)", folder)
    assert result.returncode == 0, result.stderr
    assert "read as glTF (GLB), 1 animation, 6 channels on 3 nodes" in result.stdout
