"""read_csv's two-process parse (quatconv.io.csv.fast forks a child for the second half of a large body):
it must read what the one-process parse reads; and a 250,000-row file (5 MB, so parsed in two processes)
whose rows convert on two threads. Real processes, so e2e; the two-process tests need Linux with two
cores."""

from __future__ import annotations

import re

import numpy as np
import pytest

from quatconv import InputDataError, read_csv, read_csv_with_info
from quatconv.options import CsvReading, MotionOptions


def test_two_process_parse_takes_rows_of_empty_ignored_cells(tmp_path, monkeypatch):
    # Rows shorter than two bytes a column (empty cells in columns quatconv ignores) must still fit the
    # child's share of the buffer, or the whole file would drop to the careful reader.
    from quatconv.io.csv import fast as csv_fast

    extra = ",".join(f"x{k}" for k in range(12))
    path = tmp_path / "sparse.csv"
    path.write_text(
        f"time,qx,qy,qz,qw,{extra},last\n" + "".join(f"{k},0,0,0,1{',' * 12},5\n" for k in range(2000))
    )
    monkeypatch.setattr(csv_fast, "PARALLEL_MIN_BYTES", 1)
    clip, info = read_csv_with_info(path, motion=MotionOptions(max_step=0), parallel=True)
    assert (info.parser, clip.tracks[0].key_count) == ("fast", 2000)


def test_two_process_parse_of_a_node_file_equals_one_process_parse(tmp_path, monkeypatch):
    from quatconv.io.csv import fast as csv_fast

    rng = np.random.default_rng(4)
    rows = [
        f"j{k % 7},{k // 7 / 100:.2f},{a:.6f},{b:.6f},{c:.6f}"
        for k, (a, b, c) in enumerate(rng.uniform(-1, 1, (7000, 3)))
    ]
    path = tmp_path / "nodes.csv"
    path.write_text("node,time,rvx,rvy,rvz\n" + "\n".join(rows) + "\n")
    monkeypatch.setattr(csv_fast, "PARALLEL_MIN_BYTES", 10**12)
    single, info = read_csv_with_info(path, motion=MotionOptions(max_step=0), parallel=True)
    monkeypatch.setattr(csv_fast, "PARALLEL_MIN_BYTES", 1)
    assert csv_fast._can_fork(), "this test needs Linux with two usable cores"
    double = read_csv(path, motion=MotionOptions(max_step=0), parallel=True)
    assert info.parser == "fast" and single.nodes == double.nodes == [f"j{k}" for k in range(7)]
    for a, b in zip(single.tracks, double.tracks, strict=True):
        np.testing.assert_array_equal(a.times, b.times)
        np.testing.assert_array_equal(a.values, b.values)
        assert a.key_count == 1000


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_two_process_parse_equals_one_process_parse(tmp_path, monkeypatch, newline):
    from quatconv.io.csv import fast as csv_fast

    rng = np.random.default_rng(3)
    rows = [
        f"{k / 100:.2f},{a:.6f},{b:.6f},{c:.6f}"
        for k, (a, b, c) in enumerate(rng.uniform(-180, 180, (4000, 3)))
    ]
    rows.insert(2000, "")  # a blank line near the split point
    path = tmp_path / "p.csv"
    path.write_bytes(("time,rx,ry,rz" + newline + newline.join(rows) + newline).encode())
    monkeypatch.setattr(csv_fast, "PARALLEL_MIN_BYTES", 10**12)
    reading, motion = CsvReading(euler="xyz", degrees=True), MotionOptions(max_step=0, unwrap="never")
    single = read_csv(path, reading=reading, motion=motion, parallel=True)
    monkeypatch.setattr(csv_fast, "PARALLEL_MIN_BYTES", 1)
    assert csv_fast._can_fork(), "this test needs Linux with two usable cores"
    double = read_csv(path, reading=reading, motion=motion, parallel=True)
    np.testing.assert_array_equal(single.tracks[0].times, double.tracks[0].times)
    np.testing.assert_array_equal(single.tracks[0].values, double.tracks[0].values)
    assert double.tracks[0].key_count == 4000


@pytest.mark.parametrize("bad_row", [10, 3900])
def test_two_process_parse_leaves_bad_rows_to_the_careful_reader(tmp_path, monkeypatch, bad_row):
    from quatconv.io.csv import fast as csv_fast

    monkeypatch.setattr(csv_fast, "PARALLEL_MIN_BYTES", 1)
    rows = [f"{k / 100:.2f},0,0,{k % 90}" for k in range(4000)]
    rows[bad_row] = rows[bad_row].replace(",0,0,", ",0,zz,")
    path = tmp_path / "bad.csv"
    path.write_text("time,rx,ry,rz\n" + "\n".join(rows) + "\n")
    with pytest.raises(
        InputDataError, match=rf"^{re.escape(str(path))}:{bad_row + 2}: column 'ry': 'zz' is not a number"
    ):
        read_csv(path, reading=CsvReading(euler="xyz", degrees=True), parallel=True)


# 250,000 rows of about 20 bytes: over PARALLEL_MIN_BYTES, so the parse forks as well.
def test_threaded_conversion_reports_the_first_bad_row(tmp_path):
    from quatconv.io.csv import tracks as csv_tracks

    n = csv_tracks.THREADED_ROWS + 50_000
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    q[n - 10] = 0.0  # a zero quaternion late in the file, converted by the other thread
    q[300] = 0.0  # and the first one, which the message must name
    path = tmp_path / "big.csv"
    with path.open("w") as f:
        f.write("time,qx,qy,qz,qw\n")
        np.savetxt(f, np.column_stack([np.arange(n) / 100.0, q]), fmt="%.2f", delimiter=",")
    with pytest.raises(InputDataError, match=r"^.*big\.csv:302: quaternion has zero length"):
        read_csv(path)
