"""quatconv.system: the CPU count every part of quatconv asks, on Linux and where the OS has no affinity
(macOS, Windows: no sched_getaffinity, no fork); and read_csv forks only when asked."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from quatconv.system import usable_cpus


def test_usable_cpus_is_the_affinity_mask_where_there_is_one(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 2, 5}, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 64)
    assert usable_cpus() == 3


def test_usable_cpus_falls_back_to_the_machine_count_without_sched_getaffinity(monkeypatch):
    # macOS and Windows have no os.sched_getaffinity.
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert usable_cpus() == 6
    monkeypatch.setattr(os, "cpu_count", lambda: None)  # "undetermined"
    assert usable_cpus() == 1


def test_usable_cpus_falls_back_when_the_affinity_call_is_refused(monkeypatch):
    def refused(pid):
        raise OSError("not permitted")

    monkeypatch.setattr(os, "sched_getaffinity", refused, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    assert usable_cpus() == 2


def test_system_imports_no_numpy():
    import subprocess

    code = "import quatconv.system, sys; print('numpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "False", done.stderr


# --- a platform without sched_getaffinity and fork (macOS, Windows) --------------------------------------------


def _write_euler_csv(path, rows: int) -> np.ndarray:
    t = np.arange(rows) / 1000.0
    angles = np.column_stack([np.zeros(rows), 20 * np.sin(t), np.linspace(0, 80, rows)])
    with path.open("w") as f:
        f.write("time,rx,ry,rz\n")
        np.savetxt(f, np.column_stack([t, angles]), fmt="%.6f", delimiter=",")
    return t


@pytest.fixture
def no_affinity_no_fork(monkeypatch):
    """os as on macOS or Windows: no sched_getaffinity, no fork; four CPUs by os.cpu_count()."""
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.delattr(os, "fork", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)


@pytest.mark.parametrize("parallel", [False, True])
def test_a_large_csv_reads_without_sched_getaffinity_or_fork(tmp_path, no_affinity_no_fork, parallel):
    from quatconv.io.csv import fast, tracks
    from quatconv.io.csv.reader import read_csv_with_info
    from quatconv.options import CsvReading, MotionOptions

    rows = tracks.THREADED_ROWS + 10_000  # the quaternions convert on two threads
    path = tmp_path / "big.csv"
    t = _write_euler_csv(path, rows)
    assert path.stat().st_size > fast.PARALLEL_MIN_BYTES  # large enough to fork, were fork there
    assert usable_cpus() == 4 and not fast._can_fork()
    clip, info = read_csv_with_info(
        path,
        reading=CsvReading(euler="XYZ", degrees=True),
        motion=MotionOptions(max_step=0),
        parallel=parallel,
    )
    assert info.parser == "fast" and clip.tracks[0].key_count == rows
    np.testing.assert_allclose(clip.tracks[0].times, np.round(t, 6), rtol=0, atol=1e-12)


def test_a_large_reduction_runs_without_sched_getaffinity(no_affinity_no_fork):
    from quatconv.core import reduce as reduce_module
    from quatconv.core.model import Clip, Track
    from quatconv.core.rotations import from_rotvec

    n = 60_000  # two tracks, 120,000 keys: over PARALLEL_MIN_KEYS, so the tracks go to threads
    assert 2 * n >= reduce_module.PARALLEL_MIN_KEYS and reduce_module._usable_cpus() == 4
    t = np.arange(n) / 1000.0
    tracks = [
        Track(
            node, "rotation", t, from_rotvec(np.stack([0.3 * np.sin(w * t), 0.2 * np.cos(w * t), 0 * t], 1))
        )
        for node, w in (("a", 0.7), ("b", 1.3))
    ]
    reduced = reduce_module.reduce_clip(Clip("c", tracks), max_error_deg=0.05)
    assert [track.node for track in reduced.tracks] == ["a", "b"]
    assert all(2 <= track.key_count < n // 10 for track in reduced.tracks)


def test_batch_uses_every_cpu_without_sched_getaffinity(no_affinity_no_fork):
    from quatconv.cli.batch import worker_count

    assert worker_count(0, 10) == 4 and worker_count(0, 3) == 3


# --- read_csv forks only when asked --------------------------------------------------------------------------


@pytest.fixture
def large_csv(tmp_path):
    from quatconv.io.csv import fast

    path = tmp_path / "large.csv"
    _write_euler_csv(path, 150_000)
    assert path.stat().st_size > fast.PARALLEL_MIN_BYTES  # the default threshold, not a patched one
    return path


def test_read_csv_does_not_fork_unless_parallel(large_csv, monkeypatch):
    from quatconv.io.csv.reader import read_csv, read_csv_with_info
    from quatconv.options import CsvReading

    def no_fork():
        raise AssertionError("read_csv forked without parallel=True")

    monkeypatch.setattr(os, "fork", no_fork)
    reading = CsvReading(euler="XYZ", degrees=True)
    assert read_csv(large_csv, reading=reading).tracks[0].key_count >= 150_000
    _, info = read_csv_with_info(large_csv, reading=reading)
    assert info.parser == "fast"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the two-process parse is for Linux")
def test_read_csv_forks_with_parallel_on_linux(large_csv, monkeypatch):
    from quatconv.io.csv import fast
    from quatconv.io.csv.reader import read_csv
    from quatconv.options import CsvReading, MotionOptions

    if not fast._can_fork():
        pytest.skip("needs two usable CPUs")
    forks = []
    real_fork = os.fork

    def counted_fork():
        forks.append(1)
        return real_fork()

    monkeypatch.setattr(os, "fork", counted_fork)
    options = {"reading": CsvReading(euler="XYZ", degrees=True), "motion": MotionOptions(max_step=0)}
    single = read_csv(large_csv, **options)
    assert forks == []
    double = read_csv(large_csv, **options, parallel=True)
    assert forks == [1]
    np.testing.assert_array_equal(single.tracks[0].times, double.tracks[0].times)
    np.testing.assert_array_equal(single.tracks[0].values, double.tracks[0].values)
