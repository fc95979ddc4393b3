"""Reading an input reserves memory for the data that came, not for --max-input-size: under an address
space limit of 1 GB (`ulimit -v 1000000`) a small conversion with the default 1 GB input limit works.
And what a large input takes grows with its bytes a few times over: a long BVH take, measured."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.paths import FIXTURES, TESTS
from tests.processes import run_quatconv

LIMIT_BYTES = 1_000_000 * 1024  # ulimit -v 1000000 (kilobytes)


def limit_address_space() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_BYTES, LIMIT_BYTES))


@pytest.mark.parametrize("from_stdin", [False, True])
def test_a_small_conversion_fits_a_one_gigabyte_address_space(tmp_path, from_stdin):
    source = FIXTURES / "arm_quat.csv"
    command = [sys.executable, "-m", "quatconv", "convert", "-" if from_stdin else str(source)]
    result = subprocess.run(
        [*command, "-o", str(tmp_path / "arm.glb")],
        input=source.read_bytes() if from_stdin else None,
        capture_output=True,
        timeout=120,
        preexec_fn=limit_address_space,
        check=False,
    )
    assert result.returncode == 0, result.stderr.decode()
    assert (tmp_path / "arm.glb").stat().st_size > 0


WALK = TESTS / "data" / "bvh" / "pybvh_cmu_12_01_walk.bvh"
TAKE_FRAMES = 30_000
BVH_BYTES_PER_BYTE = 5.0
"""The memory a BVH conversion takes per byte of its file, over what a small file takes. Its numbers as
float64 are about a byte per byte ("12.3456 " is 8 characters), held with the file's bytes (1) while
the rows are parsed, then with the quaternions of the rotation tracks (about 1.3 with three channels a
joint) once the bytes are let go: 2.5 or so, with numpy's temporaries of one chunk of rows or one joint.
Holding the text twice over, or every joint's angles and quaternions at once, is twice the bound."""


def write_take(path: Path, frames: int) -> int:
    """A long take on the walk's hierarchy: each channel a smooth sine (numbers as %.4f, as a capture
    writes them), the frames written a block at a time; its size."""
    text = WALK.read_text(encoding="utf-8")
    hierarchy = text[: text.index("MOTION")]
    channels = sum(int(line.split()[1]) for line in hierarchy.splitlines() if "CHANNELS" in line)
    rng = np.random.default_rng(12)
    middle, amplitude = rng.uniform(-20, 20, channels), rng.uniform(2, 40, channels)
    hz, phase = rng.uniform(0.1, 1.2, channels), rng.uniform(0, 2 * np.pi, channels)
    with path.open("w", encoding="utf-8", newline="\n") as out:
        out.write(f"{hierarchy}MOTION\nFrames: {frames}\nFrame Time: 0.0083333\n")
        for start in range(0, frames, 5_000):
            t = np.arange(start, min(frames, start + 5_000))[:, None] / 120
            np.savetxt(out, middle + amplitude * np.sin(2 * np.pi * hz * t + phase), fmt="%.4f")
    return path.stat().st_size


def test_a_long_bvh_take_takes_memory_in_proportion_to_its_bytes_a_few_times_over(tmp_path):
    take = tmp_path / "take.bvh"
    size = write_take(take, TAKE_FRAMES)
    small = run_quatconv(["convert", WALK, "-o", tmp_path / "walk.glb", "--mesh", "none", "-q"])
    big = run_quatconv(["convert", take, "-o", tmp_path / "take.glb", "--mesh", "none", "-q"])
    assert small.returncode == big.returncode == 0, small.stderr + big.stderr
    per_byte = (big.peak_rss_mb - small.peak_rss_mb) * 2**20 / (size - WALK.stat().st_size)
    assert per_byte < BVH_BYTES_PER_BYTE, (
        f"{size / 1e6:.1f} MB of BVH: peak {big.peak_rss_mb:.0f} MB against {small.peak_rss_mb:.0f} MB for "
        f"the walk, {per_byte:.1f} bytes per byte"
    )
