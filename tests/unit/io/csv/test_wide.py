"""Wide headers and rows: read a run of cells at a time, in memory a small multiple of the file."""

from __future__ import annotations

import csv
import io
import tracemalloc

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quatconv import InputDataError, read_csv_with_info
from quatconv.io.csv import text
from tests.fast_tier import examples

MEMORY_PER_BYTE = 6  # peak memory of a read over the file's size; the old reader took 33-39 here


def _peak_per_byte(data: bytes) -> float:
    tracemalloc.start()
    try:
        read_csv_with_info(io.BytesIO(data))
        return tracemalloc.get_traced_memory()[1] / len(data)
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize(
    "data",
    [
        # 200,000 empty header names, and a row of as many empty cells.
        b"time,qw,qx,qy,qz" + b"," * 200_000 + b"\n0,1,0,0,0" + b"," * 200_000 + b"\n",
        # Quoted names (the csv module's rules), a comment line, 200,000 two-letter names.
        b'"time",qw,qx,qy,qz' + b",ab" * 200_000 + b"\n# c\n0,1,0,0,0" + b",1" * 200_000 + b"\n",
    ],
    ids=["empty-names", "quoted-names"],
)
def test_a_header_and_row_of_200_000_cells_take_a_few_bytes_per_byte(data):
    assert _peak_per_byte(data) < MEMORY_PER_BYTE


def test_a_wide_file_reads_the_columns_it_knows_wherever_they_are():
    names = [f"c{i}" for i in range(100_000)]
    names[70_000:70_000] = ["time", "qw", "qx", "qy", "qz"]
    names[99_000:99_000] = ["node"]
    row = ["7"] * len(names)
    for name, value in {"time": "0.5", "qw": "0", "qx": "0", "qy": "0", "qz": "1", "node": '"a,b"'}.items():
        row[names.index(name)] = value
    clip, info = read_csv_with_info(io.BytesIO((",".join(names) + "\n" + ",".join(row) + "\n").encode()))
    assert info.parser == "careful" and info.columns["node"] == "node"
    assert clip.nodes == ["a,b"] and clip.tracks[0].times.tolist() == [0.5]
    assert clip.tracks[0].values.tolist() == [[0.0, 0.0, 1.0, 0.0]]


def test_a_wide_row_of_the_wrong_width_is_named_with_its_count():
    header = "time,qw,qx,qy,qz" + ",x" * 100_000
    data = f"{header}\n0,1,0,0,0{',1' * 100_001}\n".encode()
    with pytest.raises(
        InputDataError, match=r":2: long row: expected 100005 cells as in the header, got 100006"
    ):
        read_csv_with_info(io.BytesIO(data))


def test_many_columns_of_one_name_are_listed_a_few_at_a_time():
    data = ("time," * 100_000 + "qw,qx,qy,qz\n").encode()
    with pytest.raises(InputDataError) as caught:
        read_csv_with_info(io.BytesIO(data))
    message = str(caught.value)
    assert message.startswith("<stream>:1: two columns could be the time column: 'time', 'time'")
    assert len(message) < 1000


CELLS = st.text(alphabet='a,"; ', max_size=40)


@settings(max_examples=examples(300), deadline=None)
@given(line=CELLS, run=st.integers(1, 6), delimiter=st.sampled_from([",", ";"]))
def test_runs_of_cells_join_to_the_cells_of_the_whole_line(line, run, delimiter):
    original = text.RUN_CHARS
    text.RUN_CHARS = run  # tiny runs: every cut, inside and outside quotes
    try:
        src = text.CsvSource("t.csv", b"")
        whole = next(csv.reader([line], delimiter=delimiter))
        assert [c for r in text.cell_runs(src, 1, line, delimiter, quotes=True) for c in r] == whole
        split = [c for r in text.cell_runs(src, 1, line, delimiter, quotes=False) for c in r]
        assert split == line.split(delimiter)
        count, picked = text.picked_cells(src, 1, line, delimiter, [0, 2, 5])
        expected = whole if '"' in line else line.split(delimiter)
        assert count == len(expected) and picked == {i: expected[i] for i in (0, 2, 5) if i < count}
    finally:
        text.RUN_CHARS = original
