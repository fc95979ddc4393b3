"""The row table: the keyframe rows' numbers, the node of each row, and each row's line in the file.

read_table picks the parser: numpy's on the raw bytes (fast.py) when the body is plain numbers, else the
careful line-by-line one (careful.py), which names the line of every problem. The row policies then
reorder, merge and drop rows; the table remembers where each came from, so messages name file lines.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from quatconv.errors import InputDataError
from quatconv.io.csv import careful, fast
from quatconv.io.csv.careful import body_blocks, kept_line_numbers, parse_careful
from quatconv.io.csv.fast import parse_labels, parse_numeric, rows_are_whole
from quatconv.io.csv.header import HeaderLine, Layout
from quatconv.io.csv.text import WHITESPACE, CsvSource, line_ends

_SKIPPED_LINE = re.compile(rb"(?m)^[ \t\r]*(?:#[^\n]*)?(?:\n|\Z)")

FLOAT64_INTEGERS = 2**53
"""float64 holds every integer up to this; a time column reaching it (nanoseconds since 1970 are 1.7e18)
is read again as integers, so the time rules shift it exactly."""
FAST_MAX_COLUMNS = 65536
"""Widest header the fast parser takes: numpy's parser holds a whole row's characters and cells at about
12 bytes per byte of the row, so wider files go to the careful reader, which reads a long row a run of
cells at a time (text.picked_cells) and keeps only the cells it needs."""


def _keyframe_rows(src: CsvSource, header: HeaderLine, limit: int) -> int:
    """How many rows after the header are neither blank nor comments, without parsing them.

    The line count bounds it and is cheap; the exact count is only needed when that bound exceeds limit.
    """
    if header.body_start < 0:
        lines = line_ends(src) + 1  # the file's lines, which bound the body's
        if lines <= limit:
            return lines
        return sum(len(texts) for texts, _ in body_blocks(src, header))
    data = src.data
    lines = (
        data.count(b"\n", header.body_start) + 1
    )  # the text after the last line end is a line, maybe empty
    if lines <= limit:
        return lines
    return lines - sum(1 for _ in _SKIPPED_LINE.finditer(data, header.body_start))


def check_row_count(src: CsvSource, header: HeaderLine, max_keys: int, channels: int = 1) -> None:
    """--max-keys, before any row is parsed: each row is a key of each of the channels (rotation,
    translation, scale) the header has, and the limit is on all the keys together."""
    row_count = _keyframe_rows(src, header, max_keys // channels)
    if row_count * channels > max_keys:
        each = f" of {channels} channels make {row_count * channels:,} keys" if channels > 1 else ""
        raise InputDataError(
            f"{src.at(None)}: {row_count:,} keyframe rows{each}, more than the limit of {max_keys:,} keys "
            "(raise it with --max-keys N)"
        )


@dataclass
class RowTable:
    """The keyframe rows: values in the columns of Layout.numeric_names (time, rotation, vectors), the
    node id of each row (None: one node), and where each row is in the file. A wide layout's row of
    several bodies is a row per body here (one_row_per_body), its node the body."""

    src: CsvSource
    header: HeaderLine
    values: np.ndarray
    group_ids: np.ndarray | None
    group_names: list[str]
    parser: str  # "fast" when numpy's parser read the whole body at once, else "careful"
    line_numbers: np.ndarray | None  # per parsed row, its line (None until a fast-parsed file needs one)
    origin: np.ndarray | None = None  # per row now, the parsed row it came from (None: unmoved)
    # The time column as int64 when its cells are integers beyond FLOAT64_INTEGERS (None otherwise),
    # per parsed row: what the time rules start from (policies.apply_time), before any float rounding.
    integer_times: np.ndarray | None = None
    file_rows: int | None = None  # a wide layout's rows in the file (one_row_per_body); None: self.rows
    skipped: int = 0  # rows left out as other series' (an app's skip_blank_rows)

    @property
    def rows(self) -> int:
        return int(self.values.shape[0])

    def file_line(self, parsed_row: int) -> int:
        """The line of a row as parsed (the fast path's lines are found on the first ask)."""
        if self.line_numbers is None:
            self.line_numbers = kept_line_numbers(self.src, self.header)
        return int(self.line_numbers[parsed_row])

    def line_of(self, row: int) -> int:
        """The line of a row of the table as it is now."""
        return self.file_line(int(self.origin[row]) if self.origin is not None else row)

    def one_row_per_body(self, names: list[str]) -> None:
        """A wide table (time, then each body's columns) made one row per body and time: the rows of the
        first body, then of the next, each with the line of its row (so every row rule works per body, as
        for a node column). Row counts: self.file_rows keeps the rows of the file."""
        count, bodies = self.rows, len(names)
        width = (self.values.shape[1] - 1) // bodies
        values = np.empty((count * bodies, 1 + width))
        for b in range(bodies):
            values[b * count : (b + 1) * count, 0] = self.values[:, 0]
            values[b * count : (b + 1) * count, 1:] = self.values[:, 1 + b * width : 1 + (b + 1) * width]
        self.values, self.file_rows = values, count
        self.group_ids, self.group_names = np.repeat(np.arange(bodies, dtype=np.int64), count), list(names)
        self.origin = np.tile(np.arange(count, dtype=np.int64), bodies)
        if self.integer_times is not None:
            self.integer_times = np.tile(self.integer_times, bodies)

    def rearrange(self, values: np.ndarray, group_ids: np.ndarray | None, rows: np.ndarray) -> None:
        """The table's rows replaced: rows[i] is the row now that row i of the new values came from."""
        self.origin = (self.origin if self.origin is not None else np.arange(self.rows))[rows]
        self.values, self.group_ids = values, group_ids


def _parse_fast(
    src: CsvSource, header: HeaderLine, layout: Layout, parallel: bool
) -> tuple[np.ndarray | None, tuple[np.ndarray, list[str]] | None]:
    """numpy's parser on the raw body: (values in parse_columns order, node ids and names) or (None, None)."""
    ncols, node_index, delimiter = layout.ncols, layout.node_index, layout.delimiter
    # The fast path reads the numbers with numpy, the node column apart, and skips the columns quatconv
    # does not know (but the last, read as numbers so that numpy fails a row without it: see
    # rows_are_whole; a text column there sends the file to the careful reader).
    numeric_cols = sorted(layout.parse_columns)
    read = {*numeric_cols, *([node_index] if node_index is not None else [])}
    # Counted, not listed: a header may have 50 million columns quatconv does not know.
    some_ignored, last_ignored = ncols > len(read), ncols - 1 not in read
    fast_groups: tuple[np.ndarray, list[str]] | None = None
    usecols = None
    if node_index is not None or some_ignored:
        if delimiter == WHITESPACE:
            return None, None  # rows_are_whole counts delimiters, and runs of blanks cannot be counted
        usecols = sorted({*numeric_cols, *([ncols - 1] if last_ignored else [])})
    data, body_start, skip = src.data, header.body_start, header.index + 1
    full = parse_numeric(data, body_start, skip, delimiter, ncols, usecols, parallel=parallel)
    if full is not None and usecols is not None:
        if not rows_are_whole(data, body_start, delimiter, ncols, full.shape[0]):
            full = None
        elif node_index is not None:
            fast_groups = parse_labels(data, body_start, skip, delimiter, node_index, full.shape[0])
            full = full if fast_groups is not None else None
    if full is None:
        return None, None
    position = {c: k for k, c in enumerate(usecols or range(ncols))}
    order = [position[c] for c in layout.parse_columns]
    # C order, as the careful reader builds it: full[:, order] is Fortran-ordered, and the row norms
    # downstream would then round differently in the last bit.
    values = full if order == list(range(full.shape[1])) else np.ascontiguousarray(full[:, order])
    return values, fast_groups


def read_table(
    src: CsvSource,
    header: HeaderLine,
    layout: Layout,
    on_invalid: str,
    default_node: str,
    parallel: bool = False,
) -> RowTable:
    """The rows after the header, by the fast parser where it can, else the careful one. Under an
    --on-invalid policy other than error, blank or non-finite rotation cells are read as NaN.
    parallel: the fast parser may fork a child for a large body (fast.parse_numeric). An app format whose
    export leaves other series' cells empty (layout.app.skip_blank_rows) has those rows left out
    (RowTable.skipped counts them); the fast parser never sees an empty cell."""
    fast = header.body_start >= 0 and layout.ncols <= FAST_MAX_COLUMNS
    values, groups = _parse_fast(src, header, layout, parallel) if fast else (None, None)
    line_numbers: np.ndarray | None = None
    skipped = 0
    parser = "fast" if values is not None else "careful"
    if values is None:
        channels = frozenset(layout.channel_columns)
        skip_blank = layout.app is not None and layout.app.skip_blank_rows
        careful_rows = parse_careful(
            src, header, layout, channels if on_invalid != "error" else frozenset(), skip_blank
        )
        values, groups, line_numbers = careful_rows.values, careful_rows.groups, careful_rows.lines
        skipped = careful_rows.kept - len(values)
    if values.shape[0] == 0:
        raise InputDataError(f"{src.at(header.line)}: no keyframe rows after the header")
    # Node ids per row, numbered in first-seen order, for the per-node time rules and the grouping.
    group_ids: np.ndarray | None = None
    group_names: list[str] = [default_node]
    if groups is not None:
        group_ids, group_names = groups
    table = RowTable(src, header, values, group_ids, group_names, parser, line_numbers, skipped=skipped)
    table.integer_times = _integer_times(table, layout)
    if layout.bodies:
        table.one_row_per_body([body.name for body in layout.bodies])
    return table


def _integer_times(table: RowTable, layout: Layout) -> np.ndarray | None:
    """The time column again, as int64, where float64 rounded its integers: both parsers read it with
    the same rule (an optional sign and ASCII digits, within int64), so they agree on every file."""
    times = table.values[:, 0]
    if float(np.abs(times).max()) < FLOAT64_INTEGERS:
        return None
    return integer_column(table, layout, layout.found["time"])


def integer_column(table: RowTable, layout: Layout, column: int) -> np.ndarray | None:
    """A column of the rows as parsed, as int64, by the parser that read them (both read an integer
    alike: an optional sign and ASCII digits, within int64); None when a cell is not such an integer."""
    src, header = table.src, table.header
    if table.parser == "fast":
        return fast.parse_integers(src.data, header.index + 1, layout.delimiter, column, table.rows)
    return careful.parse_integers(src, header, layout, column, table.line_numbers)


def number_column(table: RowTable, layout: Layout, column: int) -> np.ndarray | None:
    """A column the layout does not read, of the rows as parsed, as float64 by the parser that read them;
    None when a cell is not a number."""
    src, header = table.src, table.header
    if table.parser == "fast":
        return fast.parse_numbers(src.data, header.index + 1, layout.delimiter, column, table.rows)
    return careful.parse_numbers(src, header, layout, column, table.line_numbers)
