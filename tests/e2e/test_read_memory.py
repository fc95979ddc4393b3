"""Reading an input reserves memory for the data that came, not for --max-input-size: under an address
space limit of 1 GB (`ulimit -v 1000000`) a small conversion with the default 1 GB input limit works.
And what a large input takes grows with its bytes a few times over: a long BVH take and a long CSV the
careful reader reads, measured."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quatconv.io.csv.reader import read_csv_with_info
from tests.paths import FIXTURES, TESTS
from tests.processes import Finished, run_quatconv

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


CAREFUL_ROWS = 600_000
CAREFUL_BYTES_PER_BYTE = 6.5
"""The memory a conversion of a CSV the careful reader reads (tests/unit/io/csv/test_careful.py) takes per
byte of its file, over what a small one takes. Rows of `node,time,qx,qy,qz,qw` are about 40 bytes: the
file's bytes (1), its numbers as float64 with each row's line and node as int64 (1.4), the quaternions
and the tracks built from them (about 2.5 at the peak) make about 5. The text held as a Python string
per line (some 50 bytes each besides its characters) until the tracks are built is about 8."""
CAREFUL_READ_BYTES_PER_BYTE = 4.0
"""The same per byte while the careful reader reads the body: the bytes and the arrays it fills (2.5 or
so), a block of lines of text at a time. The whole text as a list of lines, with a list of the lines kept
and a Python int per line number, is about 8."""


def write_careful_csv(path: Path, rows: int, last: str = "") -> int:
    """rows of three nodes' quaternions, %.4f as a logger writes them, the first node name quoted (which
    the fast parser declines), then `last`; its size."""
    names = np.array(["arm", "hand", "head"])
    with path.open("w", encoding="utf-8", newline="\n") as out:
        out.write('node,time,qx,qy,qz,qw\n"arm",0.00,0.0000,0.0000,0.0000,1.0000\n')
        for start in range(1, rows, 50_000):
            k = np.arange(start, min(rows, start + 50_000))
            half = 0.3 * np.sin(k[:, None] / 300 * np.array([0.7, 1.1, 1.3]) + k[:, None] % 3) / 2
            quats = np.hstack([np.sin(half) / np.sqrt(3), np.cos(np.abs(half).sum(axis=1, keepdims=True))])
            times = np.char.mod("%.2f", (k // 3) / 100)
            cells = np.char.mod("%.4f", quats)
            lines = [",".join(row) for row in np.column_stack([names[k % 3], times, cells]).tolist()]
            out.write("\n".join(lines) + "\n")
        out.write(last)
    return path.stat().st_size


def test_a_careful_csv_is_read_by_the_careful_reader(tmp_path):
    sample = tmp_path / "sample.csv"
    write_careful_csv(sample, 30)
    _, info = read_csv_with_info(sample)
    assert info.parser == "careful" and info.rows == 30 and info.nodes == ["arm", "hand", "head"]


def _careful_peaks(tmp_path: Path, last: str) -> tuple[float, int, Finished, Finished]:
    small, big = tmp_path / "small.csv", tmp_path / "big.csv"
    small_size, big_size = write_careful_csv(small, 1_000, last), write_careful_csv(big, CAREFUL_ROWS, last)
    runs = [
        run_quatconv(["convert", source, "-o", tmp_path / f"{source.stem}.glb", "-q"], timeout=300)
        for source in (small, big)
    ]
    per_byte = (runs[1].peak_rss_mb - runs[0].peak_rss_mb) * 2**20 / (big_size - small_size)
    return per_byte, big_size, runs[0], runs[1]


def test_a_long_careful_csv_takes_memory_in_proportion_to_its_numbers(tmp_path):
    per_byte, size, small, big = _careful_peaks(tmp_path, "")
    assert small.returncode == big.returncode == 0, small.stderr + big.stderr
    assert per_byte < CAREFUL_BYTES_PER_BYTE, (
        f"{size / 1e6:.1f} MB of CSV: peak {big.peak_rss_mb:.0f} MB against {small.peak_rss_mb:.0f} MB for "
        f"1,000 rows, {per_byte:.1f} bytes per byte"
    )


def test_the_careful_reader_holds_a_block_of_text_at_a_time(tmp_path):
    # A bad cell on the last line: the whole body is read before the error, and nothing after it runs.
    per_byte, size, small, big = _careful_peaks(tmp_path, "arm,99999,0.1,0.2,x,0.9\n")
    assert small.returncode == big.returncode == 3, small.stderr + big.stderr
    assert f"big.csv:{CAREFUL_ROWS + 2}: column 'qz': 'x' is not a number" in big.stderr
    assert per_byte < CAREFUL_READ_BYTES_PER_BYTE, (
        f"{size / 1e6:.1f} MB of CSV: peak {big.peak_rss_mb:.0f} MB against {small.peak_rss_mb:.0f} MB for "
        f"1,000 rows, {per_byte:.1f} bytes per byte"
    )
