"""The careful reader a block of lines at a time (careful.parse_careful, text.keyframe_blocks): whatever the
blocks' size (one line each, a few characters, the whole file), the same rows, node numbers, lines and
errors, and the same as the csv module reading the whole file line by line."""

from __future__ import annotations

import csv
import io
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from quatconv import InputDataError, UsageError, read_csv_with_info
from quatconv.io.csv import careful, text
from quatconv.io.csv.careful import CarefulRows, parse_careful
from quatconv.io.csv.header import locate_header, read_layout
from quatconv.io.csv.table import read_table
from quatconv.io.csv.text import CsvSource, keyframe_blocks
from quatconv.options import CsvReading
from tests.paths import FIXTURES, TESTS

BLOCKS = [1, 2, 5, 17, 64, None, 10**9]  # characters a block: a line each, cuts anywhere, the whole file


def _rows(count: int) -> list[str]:
    """count rows of node,time,qx,qy,qz,qw with quoted cells here and there (one holding the delimiter),
    and comment and blank lines between them."""
    rows = []
    for k in range(count):
        node = ['"arm"', "hand", '"left, hand"', " arm "][k % 4]
        rows.append(f"{node},{k / 10:g},0,0,{0.1 * (k % 7):.1f},1")
        if k % 5 == 2:
            rows.append("# a comment" if k % 2 else "   ")
    return rows


BODY = _rows(40)
FILES = {
    "lf": ("node,time,qx,qy,qz,qw\n" + "\n".join(BODY) + "\n").encode(),
    "crlf": ("node,time,qx,qy,qz,qw\r\n" + "\r\n".join(BODY) + "\r\n").encode(),
    "lone-cr": ("node,time,qx,qy,qz,qw\r" + "\r".join(BODY) + "\r").encode(),
    "no-last-line-end": ("node,time,qx,qy,qz,qw\n" + "\n".join(BODY)).encode(),
    "bom-utf8": ("\ufeffnode,time,qx,qy,qz,qw\n" + "\n".join(BODY).replace("hand", "händ") + "\n").encode(),
    "comments-first": ("# log\n\n#time written below\nnode,time,qx,qy,qz,qw\n" + "\n".join(BODY)).encode(),
    "comment-header": ("# node,time,qx,qy,qz,qw\n" + "\n".join(b for b in BODY if "#" not in b)).encode(),
    "spaces": (
        "node time qx qy qz qw\n" + "\n".join(BODY).replace(",", "  ").replace('"left  hand"', "x")
    ).encode(),
}


def _parse(data: bytes, block: int | None, header: list[str] | None = None) -> CarefulRows:
    src = CsvSource("t.csv", data)
    located = locate_header(src, None, header)
    return parse_careful(src, located, read_layout(src, located, None), block_chars=block)


def _expected(data: bytes, delimiter: str) -> tuple[list[list[float]], list[str], list[int]]:
    """The csv module on the whole decoded text, a line at a time: each keyframe line's numbers (time,
    qx, qy, qz, qw), node and line."""
    decoded = data.decode("utf-8-sig").replace("\r\n", "\n").replace("\r", "\n")
    values, nodes, lines = [], [], []
    header_seen = False
    for number, line in enumerate(decoded.split("\n"), 1):
        if not line.strip() or (line.strip().startswith("#") and "qx" not in line):
            continue
        if not header_seen:
            header_seen = True
            continue
        line = " ".join(line.split()) if delimiter == " " else line
        cells = next(csv.reader([line], delimiter=delimiter))
        values.append([float(c) for c in cells[1:]])
        nodes.append(cells[0].strip())
        lines.append(number)
    return values, nodes, lines


@pytest.mark.parametrize("name", list(FILES))
def test_blocks_of_any_size_read_what_the_whole_file_read_line_by_line_holds(name):
    data = FILES[name]
    values, nodes, lines = _expected(data, " " if name == "spaces" else ",")
    for block in BLOCKS:
        rows = _parse(data, block)
        np.testing.assert_array_equal(rows.values, values)
        assert rows.lines.tolist() == lines and rows.kept == len(lines)
        assert rows.groups is not None
        ids, names = rows.groups
        assert [names[i] for i in ids] == nodes
        assert names == list(dict.fromkeys(nodes))  # numbered in first-seen order


def test_a_header_given_makes_the_first_line_a_row_at_any_block_size():
    data = b'"a",0,0,0,0,1\nb,1,0,0,0.6,0.8\n\n"a",2,0,0,0,1\n'
    for block in BLOCKS:
        rows = _parse(data, block, ["node", "time", "qx", "qy", "qz", "qw"])
        assert rows.lines.tolist() == [1, 2, 4]
        np.testing.assert_array_equal(rows.values[:, 0], [0, 1, 2])


def test_blocks_cover_every_line_once_and_end_at_line_ends():
    src = CsvSource("t.csv", FILES["crlf"])
    whole = list(keyframe_blocks(src, 1, len(b"node,time,qx,qy,qz,qw\r\n"), 10**9))
    assert len(whole) == 1
    for block in (1, 7, 30):
        parts = list(keyframe_blocks(src, 1, len(b"node,time,qx,qy,qz,qw\r\n"), block))
        assert len(parts) > 1
        assert [t for texts, _ in parts for t in texts] == whole[0][0]
        assert [n for _, numbers in parts for n in numbers] == whole[0][1]
        assert not any("\r" in t or "\n" in t for texts, _ in parts for t in texts)


BAD_CELL = "x"


@pytest.mark.parametrize("at", range(2, 14))
def test_a_bad_cell_is_found_at_its_line_wherever_the_blocks_are_cut(at):
    lines = [f"n,{k},0,0,0,1" for k in range(1, 14)]
    lines[at - 2] = f'"n",{at - 1},0,0,{BAD_CELL},1'
    data = ("node,time,qx,qy,qz,qw\n" + "\n".join(lines) + "\n").encode()
    for block in BLOCKS:
        with pytest.raises(InputDataError) as caught:
            _parse(data, block)
        assert str(caught.value) == f"t.csv:{at}: column 'qz': 'x' is not a number"


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ('"n",1,0,0,0', "t.csv:5: short row: expected 6 cells as in the header, got 5"),
        ('"n",1,0,0,0,1,2', "t.csv:5: long row: expected 6 cells as in the header, got 7"),
        ('" ",1,0,0,0,1', "t.csv:5: column 'node': empty node name"),
        # A quoted cell holding a line end: each line is read on its own, the first comes out short.
        ('"n\nm",1,0,0,0,1', "t.csv:5: short row: expected 6 cells as in the header, got 1"),
    ],
    ids=["short", "long", "empty-node", "line-end-in-quotes"],
)
def test_a_faulty_row_is_refused_at_its_line_at_any_block_size(row, message):
    data = f'node,time,qx,qy,qz,qw\n"n",0,0,0,0,1\n\n# c\n{row}\nn,9,0,0,0,1\n'.encode()
    for block in BLOCKS:
        with pytest.raises(InputDataError) as caught:
            _parse(data, block)
        assert str(caught.value) == message


def test_an_integer_time_column_is_read_again_the_same_at_any_block_size(monkeypatch):
    stamps = [1_718_030_736_912_338_018 + 10_000_017 * k for k in range(30)]
    data = ("time,qx,qy,qz,qw\n" + "".join(f'{t},0,0,0,"1"\n\n' for t in stamps)).encode()
    for block in (1, 9, text.BLOCK_CHARS):
        monkeypatch.setattr(text, "BLOCK_CHARS", block)
        src = CsvSource("t.csv", data)
        header = locate_header(src)
        table = read_table(src, header, read_layout(src, header, None), "error", "n")
        assert table.parser == "careful" and table.integer_times is not None
        assert table.integer_times.tolist() == stamps
        assert [table.file_line(row) for row in (0, 29)] == [2, 60]


def test_the_fast_parsers_rows_are_found_at_their_lines():
    data = b"time,qx,qy,qz,qw\n0,0,0,0,1\n\n1,0,0,0,1\n2,0,0,0,1\n"
    src = CsvSource("t.csv", data)
    header = locate_header(src)
    table = read_table(src, header, read_layout(src, header, None), "error", "n")
    assert table.parser == "fast"
    assert [table.file_line(row) for row in range(3)] == [2, 4, 5]


DATA_FILES = sorted(
    path
    for path in [*FIXTURES.glob("*.csv"), *(TESTS / "data").rglob("*.csv"), *(TESTS / "data").rglob("*.txt")]
    if "kitti" not in path.name  # KITTI's poses want their times file named
)


MESSAGES = {
    "imu": "sensor_msgs/msg/Imu",
    "odom": "nav_msgs/msg/Odometry",
    "pose": "geometry_msgs/msg/PoseStamped",
}


def _reading(path: Path) -> CsvReading:
    """What a test file needs told: XYZ for Euler angles, in degrees; hold a dropout; ROS 2's message; TUM."""
    kind = path.stem.split("_")[1] if path.stem.startswith("ros2_") else ""
    message = MESSAGES.get(kind, "geometry_msgs/msg/TransformStamped") if kind else None
    euler = "XYZ" if "euler" in path.stem else None
    fmt = "tum" if path.stem.startswith("tum_") else None
    return CsvReading(euler=euler, degrees=True, on_invalid="hold", message=message, format=fmt)


def _read(data: bytes, reading: CsvReading) -> tuple[object, ...]:
    """What reading the bytes gives: each track's node, path, times and values, and the info; or the error."""
    try:
        clip, info = read_csv_with_info(io.BytesIO(data), reading=reading, on_warning=lambda c, m: None)
    except (InputDataError, UsageError, ValueError) as exc:
        return (type(exc).__name__, str(exc))
    tracks = [(t.node, t.path, t.times.tolist(), t.values.tolist()) for t in clip.tracks]
    return tracks, repr(asdict(info))


@pytest.mark.parametrize("path", DATA_FILES, ids=[p.name for p in DATA_FILES])
def test_every_test_file_reads_the_same_in_blocks_of_a_few_characters(monkeypatch, path: Path):
    data = path.read_bytes()
    whole = _read(data, _reading(path))
    monkeypatch.setattr(text, "BLOCK_CHARS", 7)
    assert _read(data, _reading(path)) == whole


def test_a_column_is_read_again_for_the_rows_read_only_at_any_block_size(monkeypatch):
    # The rows parse_careful left out (an app's blank rows) are not read again: only those on `lines`.
    data = b'time,qx,qy,qz,qw,extra\n0,0,0,0,1,"10"\n1,,,,,11\n\n2,0,0,0,1,12\n3,,,,,13\n4,0,0,0,1,14\n'
    src = CsvSource("t.csv", data)
    header = locate_header(src)
    layout = read_layout(src, header, None)
    for block in (1, 9, text.BLOCK_CHARS):
        monkeypatch.setattr(text, "BLOCK_CHARS", block)
        read = careful.parse_numbers(src, header, layout, 5, np.array([2, 5, 7]))
        assert read is not None and read.tolist() == [10, 12, 14]
