"""The careful parser: line by line with the csv module's rules, the authority on what a CSV means.

It names the line and column of the first problem. The fast parser (fast.py) must agree with it on every
file it accepts; everything it declines comes here. It reads the body a block of lines at a time
(text.keyframe_blocks) into numpy arrays made for every line the file could hold, its node names as
numbers into a list of the distinct names: what it holds grows with the rows as numbers, never as a
Python string or float per line or cell.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from quatconv.errors import InputDataError, quoted
from quatconv.io.csv.header import HeaderCells, HeaderLine, Layout
from quatconv.io.csv.text import (
    RUN_CHARS,
    CsvSource,
    cells,
    keyframe_blocks,
    line_ends,
    normalized,
    picked_cells,
    shown,
)

# An integer cell as numpy's int64 parser reads one (fast.parse_integers): sign, ASCII digits, blanks.
_INTEGER = re.compile(r"[ \t\x0b\x0c]*[+-]?[0-9]+[ \t\x0b\x0c]*")
_INT64 = (-(2**63), 2**63 - 1)
_NOT_FINITE = frozenset({"nan", "-nan", "+nan", "inf", "-inf", "+inf", "infinity", "-infinity", "+infinity"})


def body_blocks(
    src: CsvSource, header: HeaderLine, block: int | None = None
) -> Iterator[tuple[list[str], list[int]]]:
    """The keyframe lines after the header and their line numbers, a block at a time (keyframe_blocks)."""
    return keyframe_blocks(src, header.index + 1, header.body_start, block)


def kept_line_numbers(src: CsvSource, header: HeaderLine) -> np.ndarray:
    """The line of each keyframe line after the header (neither blank nor a comment), as int64."""
    parts = [np.asarray(numbers, dtype=np.int64) for _, numbers in body_blocks(src, header)]
    return np.concatenate(parts) if parts else np.empty(0, dtype=np.int64)


def _line_capacity(src: CsvSource, header: HeaderLine) -> int:
    """At least the keyframe lines after the header: every line end of the bytes it could be read from,
    and one (the text after the last). Arrays this long cost only the pages the rows fill."""
    return line_ends(src, max(header.body_start, 0)) + 1


def _not_a_number(src: CsvSource, line: int, header: str, cell: str, channel: bool = False) -> InputDataError:
    if cell.strip() == "":
        # A blank rotation or position cell is how loggers and mocap exports write a dropout.
        hint = " (a dropout, such as an occluded frame? --on-invalid drop|hold|interpolate takes such rows)"
        return InputDataError(
            f"{src.at(line)}: column {quoted(header)}: empty cell, expected a number{hint if channel else ''}"
        )
    hint = ""
    if re.fullmatch(r"\s*[-+]?\d+,\d+\s*", cell):
        hint = " (a decimal comma? quatconv reads '.' as the decimal point)"
    return InputDataError(f"{src.at(line)}: column {quoted(header)}: {shown(cell)} is not a number{hint}")


def _row_values(
    src: CsvSource,
    line: int,
    row: list[str] | dict[int, str],
    order: list[int],
    tolerant: frozenset[int],
    headers: HeaderCells,
    channels: frozenset[int] = frozenset(),
) -> list[float]:
    """The numbers of one row's cells at `order`; NaN for a blank or non-finite cell of a tolerant column.
    channels: the rotation, translation and scale columns, whose blank cell is a dropout (the error says
    so)."""
    out: list[float] = []
    for col in order:
        cell = row[col]
        if col in tolerant and (not cell.strip() or cell.strip().lower() in _NOT_FINITE):
            out.append(math.nan)
            continue
        try:
            # float() also takes '1_000' and non-ASCII digits; a CSV number is plain ASCII.
            if "_" in cell or not cell.isascii():
                raise ValueError(cell)
            value = float(cell)
        except ValueError:
            raise _not_a_number(src, line, headers[col], cell, col in channels) from None
        if not math.isfinite(value):
            raise InputDataError(
                f"{src.at(line)}: column {quoted(headers[col])}: {shown(cell)} is not a finite number"
            )
        out.append(value)
    return out


def _integer(cell: str) -> int | None:
    if not _INTEGER.fullmatch(cell):
        return None
    value = int(cell)
    return value if _INT64[0] <= value <= _INT64[1] else None


def _number(cell: str) -> float | None:
    try:
        return float(cell) if "_" not in cell and cell.isascii() else None
    except ValueError:
        return None


def _rows_read(
    texts: list[str], numbers: list[int], lines: np.ndarray | None, done: int
) -> tuple[list[str], list[int], int]:
    """Of a block of keyframe lines, those parse_careful read (on `lines`, where it skipped some: an app's
    blank rows), and how many of `lines` are then done."""
    if lines is None:
        return texts, numbers, done + len(texts)
    end = done + int(np.searchsorted(lines[done:], numbers[-1], side="right"))
    if end - done == len(texts):
        return texts, numbers, end
    wanted = set(lines[done:end].tolist())
    pairs = [(text, n) for text, n in zip(texts, numbers, strict=True) if n in wanted]
    return [text for text, _ in pairs], [n for _, n in pairs], end


def _parse_column(
    src: CsvSource,
    header: HeaderLine,
    layout: Layout,
    column: int,
    integers: bool,
    lines: np.ndarray | None = None,
) -> np.ndarray | None:
    capacity = len(lines) if lines is not None else _line_capacity(src, header)
    out = np.empty(capacity, dtype=np.int64 if integers else np.float64)
    convert = _integer if integers else _number
    row_index = done = 0
    for texts, numbers in body_blocks(src, header):
        texts, numbers, done = _rows_read(texts, numbers, lines, done)
        for text, line in zip(texts, numbers, strict=True):
            text = normalized(text, layout.delimiter)
            row = cells(src, line, text, layout.delimiter) if '"' in text else text.split(layout.delimiter)
            value = convert(row[column])
            if value is None:
                return None
            out[row_index] = value
            row_index += 1
    return out[:row_index]


def parse_integers(
    src: CsvSource, header: HeaderLine, layout: Layout, column: int, lines: np.ndarray | None = None
) -> np.ndarray | None:
    """One column of the rows parse_careful read (those on `lines`, when it skipped some), as int64 (the
    time column of a nanosecond log, whose digits float64 loses); None when a cell is not an integer or is
    beyond int64, as for the fast parser's parse_integers."""
    return _parse_column(src, header, layout, column, integers=True, lines=lines)


def parse_numbers(
    src: CsvSource, header: HeaderLine, layout: Layout, column: int, lines: np.ndarray | None = None
) -> np.ndarray | None:
    """One column of the rows parse_careful read (those on `lines`, when it skipped some), as float64 (a
    column quatconv does not otherwise read, such as a covariance a format checks); None when a cell is
    not a number."""
    return _parse_column(src, header, layout, column, integers=False, lines=lines)


@dataclass
class CarefulRows:
    """What parse_careful read: values in the columns of Layout.parse_columns; per row the number of its
    node and the distinct names in first-seen order (None without a node column); per row its line; and
    the keyframe lines read (more than the rows when skip_blank left some out)."""

    values: np.ndarray
    groups: tuple[np.ndarray, list[str]] | None
    lines: np.ndarray
    kept: int


@dataclass
class _Block:
    """One block's rows as parse_careful reads them, before they go into its arrays at once (a numpy
    item set per cell costs more than the parse)."""

    values: list[list[float]]
    lines: list[int]
    nodes: list[int]


def _read_block(
    src: CsvSource,
    texts: list[str],
    numbers: list[int],
    layout: Layout,
    tolerant: frozenset[int],
    skip_blank: bool,
    number: dict[str, int],
) -> _Block:
    """The rows of a block of keyframe lines (parse_careful), new node names numbered into `number`."""
    delimiter, ncols, headers, node_index = layout.delimiter, layout.ncols, layout.headers, layout.node_index
    order, channels = layout.parse_columns, frozenset(layout.channel_columns)
    read = [*order, *([node_index] if node_index is not None else [])]
    block = _Block([], [], [])
    for text, line in zip(texts, numbers, strict=True):
        # Line by line, so a quote left open cannot swallow the next lines and shift every location.
        row: list[str] | dict[int, str]
        if len(text) > RUN_CHARS:  # a wide row: the cells read, and a count of the others
            count, row = picked_cells(src, line, text, delimiter, read)
        else:
            text = normalized(text, delimiter)
            row = cells(src, line, text, delimiter) if '"' in text else text.split(delimiter)
            count = len(row)
        if count != ncols:
            what = "short row" if count < ncols else "long row"
            raise InputDataError(
                f"{src.at(line)}: {what}: expected {ncols} cells as in the header, got {count}"
            )
        if skip_blank and not any(row[col].strip() for col in order[1:]):
            continue
        block.values.append(_row_values(src, line, row, order, tolerant, headers, channels))
        block.lines.append(line)
        if node_index is not None:
            node = row[node_index].strip()
            if not node:
                raise InputDataError(f"{src.at(line)}: column {quoted(headers[node_index])}: empty node name")
            block.nodes.append(number.setdefault(node, len(number)))
    return block


def parse_careful(
    src: CsvSource,
    header: HeaderLine,
    layout: Layout,
    tolerant: frozenset[int] = frozenset(),
    skip_blank: bool = False,
    block_chars: int | None = None,
) -> CarefulRows:
    """Row by row, with the exact location of the first problem, a block of lines at a time (of about
    block_chars characters, text.BLOCK_CHARS by default).

    Cells of the tolerant columns (rotation, translation and scale columns under --on-invalid other than
    error) that are blank or not finite become NaN instead of an error: the row is then a dropout for the
    policy to handle. Elsewhere, a blank cell of such a column is an error that names --on-invalid.
    skip_blank: a row whose every numeric cell but the time is empty is no row of this file's series
    (PlotJuggler's export leaves them empty at the times of other series' samples), and is left out.
    """
    capacity = _line_capacity(src, header)
    values = np.empty((capacity, len(layout.parse_columns)))
    lines = np.empty(capacity, dtype=np.int64)
    ids = np.empty(capacity, dtype=np.int64) if layout.node_index is not None else None
    number: dict[str, int] = {}  # node name -> its number, in first-seen order
    rows = kept = 0  # rows read so far, and keyframe lines (all of them unless skip_blank left some out)
    for texts, numbers in body_blocks(src, header, block_chars):
        kept += len(texts)
        block = _read_block(src, texts, numbers, layout, tolerant, skip_blank, number)
        end = rows + len(block.lines)
        if block.lines:
            values[rows:end] = block.values
            lines[rows:end] = block.lines
        if ids is not None and block.nodes:
            ids[rows:end] = block.nodes
        rows = end
    groups = (ids[:rows], list(number)) if ids is not None else None
    return CarefulRows(values[:rows], groups, lines[:rows], kept)
