"""CSV keyframes -> Clip, with file:line in every error.

The first non-comment row is a header; column names are matched case-insensitively:
time `time`/`t`; node `node`/`joint`/`bone`; Euler `rx ry rz`; axis-angle `ax ay az angle`;
rotation vector `rvx rvy rvz`; matrix `m00 .. m22` (row-major, v' = M v); quaternion `qx qy qz qw`
(any column order); translation `tx ty tz`; scale `sx sy sz`. Other columns are ignored.
"""

from __future__ import annotations

import csv
import math
import os
import re
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import numpy as np

from quatconv.core import rotations
from quatconv.core.dropouts import fill_invalid, invalid_rotations
from quatconv.core.model import Clip, Track
from quatconv.core.motion import MAX_STEP_DEGREES, MOTION_REPRESENTATIONS, NodeMotion, large_steps
from quatconv.core.timebase import (
    DEFAULT_DUPLICATES,
    DEFAULT_TIME_OFFSET,
    DEFAULT_TIME_UNIT,
    Float32TimeError,
    TimeError,
    check_float32,
    convert_times,
    order_rows,
    resolve_duplicates,
)
from quatconv.defaults import (
    COLUMN_NAMES,
    MATRIX_TOLERANCE,
    MAX_INPUT_SIZE,
    MAX_KEYS,
    NODE_NAMES,
    REPRESENTATIONS,
    TIME_NAMES,
    VECTOR_COLUMNS,
    resolve_euler,
)
from quatconv.errors import InputDataError, QuatconvWarning, RotationValueError, UsageError
from quatconv.io.csv.fast import first_seen, parse_labels, parse_numeric, rows_are_whole
from quatconv.io.source import read_input
from quatconv.system import usable_cpus

DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab"}

WarningHandler = Callable[[str, str], None]


@dataclass
class CsvInfo:
    """How a CSV file was read: what the CLI reports and tests check."""

    source: str
    representation: str
    delimiter: str
    columns: dict[str, str]  # canonical name -> header in the file
    rows: int
    nodes: list[str]
    euler: str | None = None
    euler_preset: str | None = None  # the --euler preset the sequence came from, if any
    degrees: bool | None = None
    matrix_deviation: float | None = None
    warnings: list[tuple[str, str]] = field(default_factory=list)
    parser: str = "careful"  # "fast" when numpy's parser read the whole body at once
    unwrapped: list[str] = field(default_factory=list)  # wrapped angle columns that were unwrapped
    inserted_keys: int = 0  # keys added so no step exceeds max_step
    ambiguous_steps: int = 0  # quaternion/matrix steps over max_step (taken the short way)
    time_unit: str = "s"
    frame_rate: float | None = None
    time_shift: float = 0.0  # seconds subtracted from every time
    invalid_rows: dict[str, int] = field(default_factory=dict)  # {"dropped"|"held"|"filled": rows}
    # keep_stored, quaternion input: per node, qx qy qz qw as written (length and signs untouched)
    stored_quaternions: dict[str, np.ndarray] = field(default_factory=dict)


def _warn_default(code: str, message: str) -> None:
    warnings.warn(QuatconvWarning(code, message), stacklevel=3)


class _Source:
    """The bytes of a CSV source, its text lines on demand, and how to name a line in a message."""

    def __init__(self, name: str, data: bytes):
        self.name = name
        self.data = data
        self._lines: list[str] | None = None

    def at(self, line: int | None) -> str:
        return f"{self.name}:{line}" if line is not None else self.name

    @property
    def lines(self) -> list[str]:
        """The decoded text split into lines (line n of the file is lines[n - 1])."""
        if self._lines is None:
            self._lines = _decode(self).split("\n")
        return self._lines


def _decode(src: _Source) -> str:
    data = src.data
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise InputDataError(f"{src.at(1)}: the file is UTF-16; save it as UTF-8 (quatconv reads UTF-8 CSV)")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputDataError(
            f"{src.at(line)}: not valid UTF-8 (byte 0x{data[exc.start]:02x}); "
            "save the file as UTF-8 (a Latin-1 or Windows-1252 export needs converting)"
        ) from None
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise InputDataError(f"{src.at(line)}: NUL byte in the file: not a text CSV (UTF-16 without a BOM?)")
    # CRLF and lone CR line ends are read as LF.
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _cells(src: _Source, line: int, text: str, delimiter: str) -> list[str]:
    """One line's cells by the csv module (quotes), with its errors (a cell over its size limit) located."""
    try:
        return next(csv.reader([text], delimiter=delimiter))
    except csv.Error as exc:
        raise InputDataError(f"{src.at(line)}: cannot split the line into cells: {exc}") from None


def _split_header(src: _Source, line: int, text: str, delimiter: str) -> list[str]:
    return [cell.strip().strip('"').strip() for cell in _cells(src, line, text, delimiter)]


def _detect_delimiter(src: _Source, header: str, line: int) -> str:
    counts = {d: header.count(d) for d in DELIMITERS}
    best = max(counts, key=lambda d: counts[d])
    if counts[best] == 0:
        raise InputDataError(
            f"{src.at(line)}: the header {_shown(header)} has a single column; expected columns separated "
            "by commas, semicolons or tabs (or say which with --delimiter)"
        )
    return best


SHOWN_CHARS = 40
SHOWN_HEADERS = 24


def _shown(cell: str) -> str:
    """A cell for a message: quoted, and cut short if long (a 10 MB cell must not become a 10 MB message).
    Only the blanks float() ignores are stripped, so a separator byte (\x1c-\x1f) that made it fail shows."""
    cell = cell.strip(" \t\n\r\x0b\x0c")
    return (
        repr(cell)
        if len(cell) <= SHOWN_CHARS
        else repr(cell[:SHOWN_CHARS]) + f"... ({len(cell):,} characters)"
    )


def _listed(headers: list[str]) -> str:
    """Header names for a message, the first few of a long header and how many more."""
    names = [h if len(h) <= SHOWN_CHARS else _shown(h) for h in headers[:SHOWN_HEADERS]]
    more = f", ... ({len(headers) - SHOWN_HEADERS:,} more)" if len(headers) > SHOWN_HEADERS else ""
    return ", ".join(names) + more


def _map_columns(
    src: _Source, headers: list[str], line: int, columns: Mapping[str, str] | None
) -> dict[str, int]:
    """Canonical column name -> index in the row."""
    lowered = [h.lower() for h in headers]
    # Column indices by lowered name, built once: a header of a million columns is searched in one pass.
    positions: dict[str, list[int]] = {}
    for i, h in enumerate(lowered):
        positions.setdefault(h, []).append(i)
    found: dict[str, int] = {}
    explicit = dict(columns or {})
    for name, header in explicit.items():
        if name not in COLUMN_NAMES:
            raise ValueError(
                f"--columns: unknown column name {name!r}; known names: {', '.join(COLUMN_NAMES)}"
            )
        matches = positions.get(header.strip().lower(), [])
        if not matches:
            raise InputDataError(
                f"{src.at(line)}: --columns maps {name} to {_shown(header)}, but the header has no such "
                f"column; it has: {_listed(headers)}"
            )
        found[name] = matches[0]
    shared = [h for h in sorted(set(found.values())) if list(found.values()).count(h) > 1]
    if shared:
        names = [n for n, i in found.items() if i == shared[0]]
        raise ValueError(f"--columns: {' and '.join(names)} both map to the column {headers[shared[0]]!r}")
    claimed = set(found.values())
    aliases = {name: (name,) for name in COLUMN_NAMES}
    aliases["time"] = TIME_NAMES
    aliases["node"] = NODE_NAMES
    for name, names in aliases.items():
        if name in explicit:
            continue
        matches = sorted(i for n in names for i in positions.get(n, []) if i not in claimed)
        if len(matches) > 1:
            raise InputDataError(
                f"{src.at(line)}: two columns could be the {name} column: "
                f"{', '.join(repr(headers[i]) for i in matches)}; rename one or pick one with --columns"
            )
        if matches:
            found[name] = matches[0]
    duplicate = sorted(lowered[i] for i in found.values() if len(positions[lowered[i]]) > 1)
    if duplicate:
        raise InputDataError(f"{src.at(line)}: the header names the column {duplicate[0]!r} twice")
    return found


def _representation(src: _Source, found: dict[str, int], headers: list[str], line: int) -> str:
    complete = [rep for rep, cols in REPRESENTATIONS.items() if all(c in found for c in cols)]
    partial = {
        rep: [c for c in cols if c not in found]
        for rep, cols in REPRESENTATIONS.items()
        if rep not in complete and any(c in found for c in cols)
    }
    if complete and set(found) & set(REPRESENTATIONS["axis-angle"]) == {"angle"}:
        # A lone 'angle' column beside a complete representation is some other data, not half an axis-angle.
        partial.pop("axis-angle", None)
    if partial:
        rep, missing = next(iter(partial.items()))
        raise InputDataError(
            f"{src.at(line)}: {rep} columns are incomplete: missing {', '.join(missing)} "
            f"(the header has: {_listed(headers)})"
        )
    if len(complete) > 1:
        listed = "; ".join(f"{rep} ({' '.join(REPRESENTATIONS[rep])})" for rep in complete)
        raise InputDataError(
            f"{src.at(line)}: the header holds more than one rotation representation: {listed}; "
            "keep one, or map the columns to use with --columns"
        )
    if not complete:
        expected = "; ".join(f"{rep}: {' '.join(cols)}" for rep, cols in REPRESENTATIONS.items())
        raise InputDataError(
            f"{src.at(line)}: no rotation columns found in the header ({_listed(headers)}); expected one of "
            f"{expected}"
        )
    if "time" not in found:
        raise InputDataError(
            f"{src.at(line)}: no time column (named 'time' or 't'; map another with --columns time=HEADER); "
            f"the header has: {_listed(headers)}"
        )
    for path, cols in VECTOR_COLUMNS.items():
        present = [c for c in cols if c in found]
        if present and len(present) != len(cols):
            missing = [c for c in cols if c not in found]
            raise InputDataError(
                f"{src.at(line)}: {path} columns are incomplete: missing {', '.join(missing)}"
            )
    return complete[0]


def _not_a_number(src: _Source, line: int, header: str, cell: str, delimiter: str) -> InputDataError:
    if cell.strip() == "":
        return InputDataError(f"{src.at(line)}: column {header!r}: empty cell, expected a number")
    hint = ""
    if re.fullmatch(r"\s*[-+]?\d+,\d+\s*", cell):
        hint = " (a decimal comma? quatconv reads '.' as the decimal point)"
    return InputDataError(f"{src.at(line)}: column {header!r}: {_shown(cell)} is not a number{hint}")


_NOT_FINITE = frozenset({"nan", "-nan", "+nan", "inf", "-inf", "+inf", "infinity", "-infinity", "+infinity"})


def _parse_slow(
    src: _Source,
    body_lines: list[str],
    first_line: int,
    delimiter: str,
    ncols: int,
    numeric: dict[str, int],
    node_index: int | None,
    headers: list[str],
    tolerant: frozenset[int] = frozenset(),
) -> tuple[np.ndarray, list[str] | None, np.ndarray]:
    """Row by row, with the exact location of the first problem. Returns (values, nodes, line numbers).

    Cells of the tolerant columns (rotation columns under --on-invalid other than error) that are blank
    or not finite become NaN instead of an error: the row is then a dropout for the policy to handle.
    """
    kept: list[str] = []
    line_numbers: list[int] = []
    for offset, text in enumerate(body_lines):
        stripped = text.strip()
        if not stripped or stripped.startswith("#"):
            continue
        kept.append(text)
        line_numbers.append(first_line + offset)
    order = list(numeric.values())
    values = np.empty((len(kept), len(order)))
    nodes: list[str] | None = [] if node_index is not None else None
    for row_index, (text, line) in enumerate(zip(kept, line_numbers, strict=True)):
        # Line by line, so a quote left open cannot swallow the next lines and shift every location.
        row = _cells(src, line, text, delimiter) if '"' in text else text.split(delimiter)
        if len(row) != ncols:
            what = "short row" if len(row) < ncols else "long row"
            raise InputDataError(
                f"{src.at(line)}: {what}: expected {ncols} cells as in the header, got {len(row)}"
            )
        for j, col in enumerate(order):
            cell = row[col]
            if col in tolerant and (not cell.strip() or cell.strip().lower() in _NOT_FINITE):
                values[row_index, j] = math.nan
                continue
            try:
                # float() also takes '1_000' and non-ASCII digits; a CSV number is plain ASCII.
                if "_" in cell or not cell.isascii():
                    raise ValueError(cell)
                value = float(cell)
            except ValueError:
                raise _not_a_number(src, line, headers[col], cell, delimiter) from None
            if not math.isfinite(value):
                raise InputDataError(
                    f"{src.at(line)}: column {headers[col]!r}: {_shown(cell)} is not a finite number"
                )
            values[row_index, j] = value
        if nodes is not None:
            node = row[node_index].strip()
            if not node:
                raise InputDataError(f"{src.at(line)}: column {headers[node_index]!r}: empty node name")
            nodes.append(node)
    return values, nodes, np.asarray(line_numbers, dtype=np.int64)


def _find_header(data: bytes) -> tuple[int, int] | None:
    """(index of the header line, offset just past it) in ASCII data, skipping blank and comment lines."""
    start, index = 0, 0
    while start < len(data):
        end = data.find(b"\n", start)
        end = len(data) if end < 0 else end
        stripped = data[start:end].strip()
        if stripped and not stripped.startswith(b"#"):
            return index, end + 1
        start, index = end + 1, index + 1
    return None


_SKIPPED_LINE = re.compile(rb"(?m)^[ \t\r]*(?:#[^\n]*)?(?:\n|\Z)")


def _keyframe_rows(src: _Source, header_index: int, body_start: int, limit: int) -> int:
    """How many rows after the header are neither blank nor comments, without parsing them.

    The line count bounds it and is cheap; the exact count is only needed when that bound exceeds limit.
    body_start is the byte offset of the body in the raw data, or -1 when the text was decoded.
    """
    if body_start < 0:
        body = src.lines[header_index + 1 :]
        if len(body) <= limit:
            return len(body)
        return sum(1 for line in body if line.strip() and not line.lstrip().startswith("#"))
    data = src.data
    lines = data.count(b"\n", body_start) + 1  # the text after the last line end is a line, maybe empty
    if lines <= limit:
        return lines
    return lines - sum(1 for _ in _SKIPPED_LINE.finditer(data, body_start))


def read_csv(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    euler: str | None = None,
    degrees: bool | None = None,
    matrix_tolerance: float = MATRIX_TOLERANCE,
    node: str | None = None,
    columns: Mapping[str, str] | None = None,
    delimiter: str | None = None,
    name: str | None = None,
    interpolation: str = "LINEAR",
    max_step: float = MAX_STEP_DEGREES,
    unwrap: str = "auto",
    time_unit: str = DEFAULT_TIME_UNIT,
    frame_rate: float | None = None,
    time_offset: str | float = DEFAULT_TIME_OFFSET,
    sort: bool = False,
    duplicates: str = DEFAULT_DUPLICATES,
    on_invalid: str = "error",
    on_warning: WarningHandler | None = None,
    return_info: bool = False,
    keep_stored: bool = False,
    max_keys: int = MAX_KEYS,
    max_input_size: int | None = MAX_INPUT_SIZE,
) -> Clip | tuple[Clip, CsvInfo]:
    """Read rotation keyframes from a CSV file ("-" for stdin) into a Clip of unit, sign-continuous tracks.

    euler: the sequence for rx ry rz columns ("XYZ" intrinsic, "xyz" extrinsic); required for Euler input.
    degrees: the unit of Euler and axis-angle input (required for them); rotation vectors default to radians.
    node: the node name when the file has no node column (default: the file's stem).
    columns: canonical name -> header, e.g. {"time": "timestamp", "rx": "roll"}.
    max_step: for Euler, axis-angle and rotation vectors, keys are added (interpolating the source
    parameters) so no step turns more than this many degrees; 0 turns it off. For quaternions and
    matrices, larger steps get a warning (they carry no turn count).
    unwrap: "auto" unwraps angle columns that look wrapped at +-180 degrees; "always"; "never".
    time_unit: s, ms, us, ns, or frame (with frame_rate). time_offset: "auto" shifts a clip to start at 0
    when its times are negative or too large for float32 to hold the key spacing (an epoch log); "none";
    or seconds to subtract. sort: sort rows by time within each node instead of refusing unsorted rows.
    duplicates: "error", or keep the "first" or "last" of rows with equal times, or their "mean".
    on_invalid: rows whose rotation is blank, NaN, a zero quaternion or a degenerate matrix: "error"
    (naming the line and column), "drop" them, "hold" the previous valid rotation, or "interpolate"
    between the valid neighbours (by time, per node).
    on_warning(code, message) receives warnings (default: warnings.warn with QuatconvWarning).
    keep_stored: with return_info, quaternion input, CsvInfo.stored_quaternions holds each node's keys as
    written, before they are normalized and made sign-continuous (what `quatconv inspect` checks).
    max_keys: most keyframe rows in the file, and keys in one track after --max-step insertion;
    max_input_size: most bytes to read (None: no limit). Both are checked before arrays are built.

    >>> import io
    >>> clip = read_csv(io.BytesIO(b"time,qx,qy,qz,qw\\n0,0,0,0,1\\n1,0,0,0.6,0.8\\n"), node="door")
    >>> clip.tracks[0].node, clip.tracks[0].values[1].tolist()
    ('door', [0.0, 0.0, 0.6, 0.8])
    """
    source_name, data, _ = read_input(source, "a CSV file", max_input_size)
    src = _Source(source_name, data)
    warn = on_warning or _warn_default
    collected: list[tuple[str, str]] = []

    def emit(code: str, message: str) -> None:
        collected.append((code, message))
        warn(code, message)

    # The fast path reads ASCII bytes as they are; anything else is decoded (and checked) line by line.
    data = src.data
    # Lone CR line ends and NUL bytes (UTF-16 without a BOM) are for the careful reader, which decodes.
    lone_cr = b"\r" in data and data.count(b"\r") != data.count(b"\r\n")
    ascii_bytes = data.isascii() and not lone_cr and b"\x00" not in data
    header_pos = _find_header(src.data) if ascii_bytes else None
    if header_pos is None:
        lines = src.lines
        header_index = next(
            (i for i, line in enumerate(lines) if line.strip() and not line.strip().startswith("#")), None
        )
        if header_index is None:
            raise InputDataError(f"{src.at(None)}: empty file: expected a header row and keyframe rows")
        header = lines[header_index]
        body_start = -1
    else:
        header_index, body_start = header_pos
        header = src.data[: body_start - 1].split(b"\n")[-1].decode("ascii").rstrip("\r")
    header_line = header_index + 1
    if delimiter is None:
        delimiter = _detect_delimiter(src, header, header_line)
    elif delimiter not in DELIMITERS:
        raise ValueError(f"delimiter must be one of comma, semicolon, tab, got {delimiter!r}")
    headers = _split_header(src, header_line, header, delimiter)
    found = _map_columns(src, headers, header_line, columns)
    representation = _representation(src, found, headers, header_line)
    rep_columns = REPRESENTATIONS[representation]
    node_index = found.get("node")
    if node_index is not None and node is not None:
        raise UsageError(
            f"{src.at(header_line)}: --node is for files without a node column, and this one has one"
        )
    euler_preset = None
    if euler is not None:
        sequence = resolve_euler(euler)
        euler_preset, euler = (euler, sequence) if sequence != euler else (None, euler)
        rotations.parse_euler_seq(euler)
    euler_input = representation in ("euler", "euler-sequence")
    if euler_input and euler is None:
        raise UsageError(
            f"{src.at(header_line)}: Euler columns {', '.join(rep_columns)} need their order: pass --euler SEQ "
            "(e.g. XYZ intrinsic, xyz extrinsic; README lists what Blender, Maya and ROS use)"
        )
    if representation == "euler" and euler is not None and euler[0].lower() == euler[2].lower():
        raise UsageError(
            f"{src.at(header_line)}: --euler {euler} turns about {euler[0].lower()} twice, so columns rx, ry, rz "
            "(one angle per axis) cannot say which angle is which; name the columns e1, e2, e3 "
            "(the angles in the order of the letters)"
        )
    if (euler_input or representation == "axis-angle") and degrees is None:
        raise UsageError(
            f"{src.at(header_line)}: {representation} angles need a unit: pass --degrees or --radians"
        )

    row_count = _keyframe_rows(src, header_index, body_start, max_keys)
    if row_count > max_keys:
        raise InputDataError(
            f"{src.at(None)}: {row_count:,} keyframe rows, more than the limit of {max_keys:,} keys "
            "(raise it with --max-keys N)"
        )

    numeric_names = ["time", *rep_columns] + [
        c for cols in VECTOR_COLUMNS.values() for c in cols if c in found
    ]
    numeric = {n: found[n] for n in numeric_names}
    ncols = len(headers)
    # The fast path reads the numbers with numpy, the node column apart, and skips the columns quatconv
    # does not know (but the last, read as numbers so that numpy fails a row without it: see
    # rows_are_whole; a text column there sends the file to the careful reader).
    numeric_cols = sorted(numeric.values())
    ignored = [c for c in range(ncols) if c not in numeric_cols and c != node_index]
    values = None
    fast_groups: tuple[np.ndarray, list[str]] | None = None
    if body_start >= 0:
        usecols = None
        if node_index is not None or ignored:
            usecols = sorted({*numeric_cols, *([ncols - 1] if ncols - 1 in ignored else [])})
        full = parse_numeric(src.data, body_start, header_index + 1, delimiter, ncols, usecols)
        if full is not None and usecols is not None:
            if not rows_are_whole(src.data, body_start, delimiter, ncols, full.shape[0]):
                full = None
            elif node_index is not None:
                fast_groups = parse_labels(
                    src.data, body_start, header_index + 1, delimiter, node_index, full.shape[0]
                )
                full = full if fast_groups is not None else None
        if full is not None:
            position = {c: k for k, c in enumerate(usecols or range(ncols))}
            order = [position[c] for c in numeric.values()]
            # C order, as the careful reader builds it: full[:, order] is Fortran-ordered, and the row norms
            # downstream would then round differently in the last bit.
            values = full if order == list(range(full.shape[1])) else np.ascontiguousarray(full[:, order])
    line_numbers: np.ndarray | None = None
    node_names: list[str] | None = None

    def body_lines() -> list[str]:
        body = src.lines[header_index + 1 :]
        return body[:-1] if body and body[-1] == "" else body

    parsed_carefully = values is None
    if values is None:
        tolerant = frozenset(found[c] for c in rep_columns) if on_invalid != "error" else frozenset()
        values, node_names, line_numbers = _parse_slow(
            src, body_lines(), header_line + 1, delimiter, ncols, numeric, node_index, headers, tolerant
        )
    if values.shape[0] == 0:
        raise InputDataError(f"{src.at(header_line)}: no keyframe rows after the header")

    def line_of(row: int) -> int:
        nonlocal line_numbers
        if line_numbers is None:
            _, _, line_numbers = _parse_slow(
                src, body_lines(), header_line + 1, delimiter, ncols, {}, None, headers
            )
        return int(line_numbers[row])

    # Node ids per row, numbered in first-seen order, for the per-node time rules and the grouping.
    group_ids: np.ndarray | None = None
    group_names: list[str] = [node or _default_node(src.name)]
    if node_names is not None:
        fast_groups = first_seen(node_names)
    if fast_groups is not None:
        group_ids, group_names = fast_groups
    file_line_of = line_of
    origin: np.ndarray | None = None  # row now -> row in the file, once rows are sorted or merged

    def line_of(row: int) -> int:
        return file_line_of(int(origin[row]) if origin is not None else row)

    def located(exc: TimeError, line: Callable[[int], int]) -> InputDataError:
        where = src.at(line(exc.rows[-1]))
        also = f" (line {line(exc.rows[0])})" if len(exc.rows) > 1 else ""
        return InputDataError(f"{where}: column {headers[found['time']]!r}: {exc.reason}{also}")

    try:
        times, time_shift = convert_times(values[:, 0], time_unit, frame_rate, time_offset)
        # The common case, one node with increasing times, needs neither ordering nor merging: skip
        # their sorts and copies (a million-row log would pay them in time and memory).
        simple = group_ids is None and bool(np.all(np.diff(times) > 0))
        order = np.arange(times.size) if simple else order_rows(times, group_ids, sort=sort)
    except TimeError as exc:
        raise located(exc, file_line_of) from None
    if not simple and (order != np.arange(order.size)).any():
        values, times, origin = values[order], times[order], order
        group_ids = group_ids[order] if group_ids is not None else None
    rep_width = len(rep_columns)
    try:
        kept, (rep_part, rest) = (
            (np.arange(times.size), [None, None])
            if simple
            else resolve_duplicates(
                times,
                [values[:, 1 : 1 + rep_width], values[:, 1 + rep_width :]],
                group_ids,
                duplicates,
                quaternions=[0] if representation == "quat" else (),
                angles=[0] if representation in ("euler", "euler-sequence") else (),
                period=360.0 if degrees else 2 * math.pi,
            )
        )
    except TimeError as exc:
        raise located(exc, line_of) from None
    if kept.size < times.size:
        merged = times.size - kept.size
        origin = (origin if origin is not None else np.arange(times.size))[kept]
        times = times[kept]
        values = np.column_stack([times, rep_part, rest])
        group_ids = group_ids[kept] if group_ids is not None else None
        emit(
            "I-DUPLICATES-MERGED",
            f"{src.at(None)}: {merged} row(s) repeating an earlier time were merged (--duplicates {duplicates})",
        )
    else:
        values[:, 0] = times
    invalid_counts: dict[str, int] = {}
    if on_invalid != "error":
        rep = values[:, 1 : 1 + rep_width]
        bad = invalid_rotations(representation, rep)
        if bad.any():
            if on_invalid == "drop":
                keep = ~bad
                values, times = values[keep], times[keep]
                origin = (origin if origin is not None else np.arange(keep.size))[keep]
                group_ids = group_ids[keep] if group_ids is not None else None
                if values.shape[0] == 0:
                    raise InputDataError(
                        f"{src.at(None)}: every row has an invalid rotation; nothing is left"
                    )
            else:
                try:
                    values[:, 1 : 1 + rep_width] = fill_invalid(
                        representation, rep, times, group_ids, bad, on_invalid, matrix_tolerance,
                        180.0 if degrees else math.pi,
                    )  # fmt: skip
                except ValueError as exc:
                    raise InputDataError(f"{src.at(None)}: --on-invalid {on_invalid}: {exc}") from None
            done = {"drop": "dropped", "hold": "held", "interpolate": "filled"}[on_invalid]
            invalid_counts[done] = int(bad.sum())
            emit(
                "I-INVALID-ROWS",
                f"{src.at(None)}: {int(bad.sum())} row(s) with a blank, NaN, zero or degenerate rotation were "
                f"{done} (--on-invalid {on_invalid}); the first at line {min(line_of(int(i)) for i in np.flatnonzero(bad)[:1000])}"
                if on_invalid != "drop"
                else f"{src.at(None)}: {int(bad.sum())} row(s) with a blank, NaN, zero or degenerate rotation "
                "were dropped (--on-invalid drop)",
            )
    if time_shift:
        why = "to start at 0" if time_offset == "auto" else f"(--time-offset {time_offset:g})"
        emit("I-TIME-SHIFTED", f"{src.at(None)}: times were shifted by {-time_shift:+.10g} s {why}")

    col = {n: values[:, i] for i, n in enumerate(numeric_names)}
    times = col["time"]
    negative = np.flatnonzero(times < 0)
    if negative.size:
        row = int(negative[0])
        raise InputDataError(
            f"{src.at(line_of(row))}: column {headers[found['time']]!r}: time {times[row]:g} s is negative and "
            "glTF animation times start at 0; shift the clip with --time-offset auto (or SECONDS)"
        )

    if (euler_input or representation == "axis-angle") and not degrees:
        checked = rep_columns if euler_input else ("angle",)
        for c in checked:
            peak = float(np.abs(col[c]).max())
            if peak > 2 * math.pi:
                emit(
                    "W-RADIANS-LOOK-LIKE-DEGREES",
                    f"{src.at(None)}: column {headers[found[c]]!r} is read as radians but reaches {peak:g}, "
                    "more than 2*pi; if these are degrees, pass --degrees",
                )
    if representation == "rotvec" and not degrees:
        x, y, z = (col[c] for c in rep_columns)
        peak = float(np.hypot(np.hypot(x, y), z).max())  # hypot: no overflow for huge vectors
        if peak > 2 * math.pi:
            emit(
                "W-RADIANS-LOOK-LIKE-DEGREES",
                f"{src.at(None)}: rotation vectors ({', '.join(headers[found[c]] for c in rep_columns)}) are read as "
                f"radians but reach a length of {peak:g}, more than 2*pi; if these are degrees, pass --degrees",
            )
    if representation in ("quat", "matrix"):
        ignored = [
            opt for opt, value in (("--euler", euler), ("--degrees/--radians", degrees)) if value is not None
        ]
        if ignored:
            emit(
                "W-OPTION-IGNORED",
                f"{src.at(None)}: {' and '.join(ignored)} {'have' if len(ignored) > 1 else 'has'} no effect "
                f"on {representation} input",
            )
    try:
        # The representation's columns follow the time column (numeric_names order): a view, no copy.
        quats, matrix_deviation = _to_quaternions(
            representation, values[:, 1 : 1 + len(rep_columns)], euler, bool(degrees), matrix_tolerance
        )
    except RotationValueError as exc:
        row = exc.indices[0]
        cells = ", ".join(f"{headers[found[c]]}={col[c][row]:g}" for c in rep_columns)
        raise InputDataError(f"{src.at(line_of(row))}: {exc.reason} ({cells})") from None

    ambiguous: list[int] = []  # lines of quaternion/matrix keys more than max_step from the previous one
    motion = (
        NodeMotion(
            representation,
            values[:, 1 : 1 + len(rep_columns)],
            euler,
            bool(degrees),
            unwrap,
            max_step,
            [headers[found[c]] for c in rep_columns],
            max_keys,
        )
        if representation in MOTION_REPRESENTATIONS
        else None
    )

    groups: list[tuple[str, slice | np.ndarray]]
    if group_ids is None:
        # One node: slices are views, so a million-row file is not copied again.
        groups = [(group_names[0], slice(None))]
    else:
        # One stable sort groups the rows of every node, in file order: no pass per node.
        order = np.argsort(group_ids, kind="stable")
        bounds = np.cumsum(np.bincount(group_ids, minlength=len(group_names)))[:-1]
        groups = list(zip(group_names, np.split(order, bounds), strict=True))

    tracks: list[Track] = []
    stored: dict[str, np.ndarray] = {}
    for node_name, rows in groups:
        node_times = times[rows]  # increasing: order_rows and resolve_duplicates saw to that
        _check_float32_times(src, node_times, rows, line_of, node_name if node_index is not None else None)
        key_times, node_quats = node_times, quats[rows]
        if keep_stored and representation == "quat":
            stored[node_name] = values[rows, 1:5]
        if motion is not None:
            try:
                key_times, node_quats = motion.apply(node_name, rows, node_times, node_quats)
            except InputDataError as exc:
                raise InputDataError(f"{src.at(None)}: {exc}") from None
        elif max_step > 0:
            for k in large_steps(node_quats, max_step):
                ambiguous.append(line_of(k + 1 if isinstance(rows, slice) else int(rows[k + 1])))
        node_quats = rotations.make_continuous(node_quats, copy=False)
        tracks.append(Track(node_name, "rotation", key_times, node_quats, interpolation))
        for path, cols in VECTOR_COLUMNS.items():
            if cols[0] in found:
                vec = np.stack([col[c][rows] for c in cols], axis=-1)
                huge = np.flatnonzero((np.abs(vec) > FLOAT32_MAX).any(axis=1))
                if huge.size:
                    k = int(huge[0])
                    row = k if isinstance(rows, slice) else int(rows[k])
                    raise InputDataError(
                        f"{src.at(line_of(row))}: {path} {vec[k].tolist()} is too large for glTF's float32"
                    )
                tracks.append(Track(node_name, path, node_times, vec, interpolation))

    if ambiguous:
        shown = ", ".join(str(line) for line in ambiguous[:5])
        emit(
            "W-AMBIGUOUS-STEP",
            f"{src.at(None)}: {len(ambiguous)} key(s) turn more than {max_step:g} degrees from the previous one "
            f"(first at line {shown}); {representation} keys carry no turn count, so the motion between them "
            "is taken the short way",
        )
    if motion is not None and motion.unwrapped:
        emit(
            "I-UNWRAPPED",
            f"{src.at(None)}: column(s) {', '.join(sorted(motion.unwrapped))} wrap at +-180 degrees and were "
            "unwrapped (pass --unwrap never to take them as written)",
        )
    clip = Clip(name or _default_name(src.name), tracks)
    if not return_info:
        return clip
    info = CsvInfo(
        source=src.name,
        representation=representation,
        delimiter=delimiter,
        columns={n: headers[i] for n, i in found.items()},
        rows=int(values.shape[0]),
        nodes=clip.nodes,
        euler=euler if euler_input else None,
        euler_preset=euler_preset if euler_input else None,
        degrees=degrees if euler_input or representation in ("axis-angle", "rotvec") else None,
        matrix_deviation=matrix_deviation,
        warnings=collected,
        parser="careful" if parsed_carefully else "fast",
        unwrapped=sorted(motion.unwrapped) if motion is not None else [],
        inserted_keys=motion.inserted if motion is not None else 0,
        ambiguous_steps=len(ambiguous),
        time_unit=time_unit,
        frame_rate=frame_rate,
        time_shift=time_shift,
        invalid_rows=invalid_counts,
        stored_quaternions=stored,
    )
    return clip, info


def _check_float32_times(
    src: _Source, times: np.ndarray, rows: slice | np.ndarray, line_of: Callable[[int], int], node: str | None
) -> None:
    """glTF stores times as float32 (timebase's rule): say where two keys would merge, or a time would
    overflow. The time rules have made the times >= 0 and increasing already."""
    try:
        check_float32(times)
    except Float32TimeError as exc:
        row_of = (lambda k: k) if isinstance(rows, slice) else (lambda k: int(rows[k]))
        k = exc.rows[0]
        if len(exc.rows) == 1:
            raise InputDataError(
                f"{src.at(line_of(row_of(k)))}: time {times[k]:g} s is too large for glTF's float32 times"
            ) from None
        whose = f" of node {node!r}" if node is not None else ""
        resolution = float(np.spacing(np.float32(times[k + 1])))
        raise InputDataError(
            f"{src.at(line_of(row_of(k + 1)))}: time {float(times[k + 1])!r} and line {line_of(row_of(k))}'s "
            f"{float(times[k])!r}{whose} are the same in float32, glTF's time type (resolution {resolution:.2g} s "
            "there); space the keys wider or shift the times to start near 0"
        ) from None


FLOAT32_MAX = float(np.finfo(np.float32).max)

CHUNK_ROWS = 16384
"""Rows converted at a time: keeps temporaries small (and in cache) for million-row files."""


THREADED_ROWS = 200_000
"""From this many rows, conversion runs on two threads: numpy releases the GIL in its array loops, so the
chunks convert in parallel (about 1.8x on two cores)."""


def _to_quaternions(
    representation: str, values: np.ndarray, euler: str | None, degrees: bool, tolerance: float
) -> tuple[np.ndarray, float | None]:
    """Quaternions for every row, and the worst matrix deviation for matrix input."""
    quats = np.empty((values.shape[0], 4))
    order = ["xyz".index(a) for a in euler.lower()] if representation == "euler" and euler else None

    def convert(start: int) -> float:
        part = values[start : start + CHUNK_ROWS]
        deviation = 0.0
        try:
            if representation == "euler":
                assert euler is not None
                # rx ry rz are angles about x, y, z; from_euler takes them in the order of the letters.
                q = rotations.from_euler(euler, part[:, order], degrees=degrees)
            elif representation == "euler-sequence":
                assert euler is not None
                q = rotations.from_euler(euler, part, degrees=degrees)
            elif representation == "axis-angle":
                q = rotations.from_axis_angle(part[:, :3], part[:, 3], degrees=degrees)
            elif representation == "rotvec":
                q = rotations.from_rotvec(part, degrees=degrees)
            elif representation == "matrix":
                q, deviations = rotations.from_matrix(
                    part.reshape(-1, 3, 3), tolerance=tolerance, return_deviation=True
                )
                deviation = float(deviations.max())
            else:
                q = rotations.from_quat(part)
        except RotationValueError as exc:
            raise RotationValueError(exc.reason, [start + i for i in exc.indices]) from None
        quats[start : start + len(part)] = q
        return deviation

    starts = range(0, values.shape[0], CHUNK_ROWS)
    if values.shape[0] >= THREADED_ROWS and usable_cpus() >= 2:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(2) as pool:
            # map yields in order, so the first bad chunk's error is the one raised.
            deviations = list(pool.map(convert, starts))
    else:
        deviations = [convert(start) for start in starts]
    return quats, (max(deviations, default=0.0) if representation == "matrix" else None)


def _stem(source_name: str) -> str | None:
    if source_name.startswith("<"):
        return None
    return Path(source_name).stem or None


def _default_node(source_name: str) -> str:
    return _stem(source_name) or "node"


def _default_name(source_name: str) -> str:
    return _stem(source_name) or "animation"
