"""CSV keyframes -> Clip, with file:line in every error.

The first non-comment row is a header (or the last `#` comment line before the rows, when it names
them; or the names --header gives); column names are matched case-insensitively, with units and
decorations stripped (names.py):
time `time`/`t`/`timestamp`/`stamp`; node `node`/`joint`/`bone`; Euler `rx ry rz`; axis-angle `ax ay az angle`;
rotation vector `rvx rvy rvz`; matrix `m00 .. m22` (row-major, v' = M v); quaternion `qx qy qz qw`
(any column order); translation `tx ty tz`; scale `sx sy sz`. Other columns are ignored. Several bodies
side by side (`Hand:qx`, `head_quat_w`) are a node each (bodies.py); an OptiTrack Motive export is read
as such a layout once io/motive.py has read its header rows.

A log format (formats/: tum, euroc, kitti, ros1, ros2, motive), named or recognised from the file's first
lines, first says what the file cannot: its delimiter and column names, the columns to use, the time
unit, and where the rows lack them their times. An app export (apps/: PlotJuggler and the phone apps) is
recognised by its header, or named (formats/app.py).

The steps, each in its module: text.py (the bytes, decoding, how a message shows a cell), header.py (the
header, delimiter, columns, representation; bodies.py), table.py (the fast parser of fast.py or the careful one of
careful.py, and the row table), policies.py (the core's row policies, their rows said as lines),
tracks.py (quaternions, per-node motion and tracks). This module runs them in order.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, BinaryIO

import numpy as np

from quatconv.core.model import Clip
from quatconv.core.motion import FullTurns
from quatconv.core.units import LENGTH_UNITS
from quatconv.errors import QuatconvWarning
from quatconv.io.csv.angle_check import check_angles
from quatconv.io.csv.formats.base import FormatRead, Peek, choose, headerless_hint
from quatconv.io.csv.header import Layout, locate_header, read_angles, read_layout
from quatconv.io.csv.policies import (
    apply_invalid,
    apply_time,
    check_times_not_negative,
    note_time_shift,
    scale_lengths,
)
from quatconv.io.csv.stamps import combine_stamp
from quatconv.io.csv.table import RowTable, check_row_count, read_table
from quatconv.io.csv.text import CsvSource, default_name, default_node
from quatconv.io.csv.tracks import TrackSettings, build_tracks, note_motion, table_quaternions, unit_warnings
from quatconv.io.source import read_input
from quatconv.options import CsvReading, Limits, MotionOptions, TimeOptions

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
    unwrapped: list[str] = field(default_factory=list)  # angle columns with steps unwrapped
    inserted_keys: int = 0  # keys added for turns of half a turn or more (or so no step exceeds max_step)
    ambiguous_steps: int = 0  # quaternion/matrix steps over the limit (taken the short way)
    max_step: float | None = None  # the max_step in effect: None, keys only for turns
    time_unit: str = "s"
    time_unit_why: str = ""  # how the unit was told when --time-unit did not say (the column name, an epoch)
    frame_rate: float | None = None
    time_shift: float = 0.0  # seconds subtracted from every time
    invalid_rows: dict[str, int] = field(default_factory=dict)  # {"dropped"|"held"|"filled": rows}
    invalid_channels: tuple[
        str, ...
    ] = ()  # the channels that had invalid rows (rotation, translation, scale)
    bodies: list[str] = field(default_factory=list)  # a wide layout's bodies, a node each (io/csv/bodies.py)
    file_rows: int = 0  # the file's keyframe rows (rows counts a wide layout's rows once per body)
    length_unit: str = "m"  # the translations' unit in the file (core.units.LENGTH_UNITS)
    length_why: str = "default"  # "given", "default", or what the format said (a Motive header's words)
    format: str | None = None  # a recognised format's name ("motive"), None for a plain CSV
    format_description: str = ""  # what the read line says of it
    # keep_stored, quaternion input: per node, qx qy qz qw as written (length and signs untouched)
    stored_quaternions: dict[str, np.ndarray] = field(default_factory=dict)
    app: str | None = None  # the app whose export this is (apps.App.title)
    app_forced: bool = False  # named by the caller rather than recognised from the header
    negated: list[str] = field(default_factory=list)  # canonical columns read negated (--columns rz=-yaw)
    placed: dict[str, str] = field(
        default_factory=dict
    )  # rx/ry/rz -> the yaw/pitch/roll cell the sequence put there
    unused: list[str] = field(
        default_factory=list
    )  # cells of another representation of the rotation, not read
    agreement: str = ""  # what the app's Euler columns checked against its quaternion said
    unit_from_names: bool = False  # the angle unit came from the columns' names
    skipped_rows: int = 0  # rows without a cell of the rotation (other series' rows of an app export)
    # per node and column, steps of about a full turn the output follows as turns (W-FULL-TURN-STEP)
    full_turns: list[FullTurns] = field(default_factory=list)
    format_recognised: bool = False  # a log format told from the file's first lines rather than named
    format_standalone: bool = False  # format_description is the read line's whole phrase (FormatRead)
    files: list[str] = field(default_factory=list)  # other files read (KITTI's times)


def _warn_default(code: str, message: str) -> None:
    # stacklevel 2: the warning is this module's (Notes.__call__), as it was before the reader was split
    # into modules, so a filter by module still finds it.
    warnings.warn(QuatconvWarning(code, message), stacklevel=2)


class Notes:
    """The warnings and notes of one read: each goes to the handler and is kept for CsvInfo."""

    def __init__(self, on_warning: WarningHandler | None):
        self.handler = on_warning or _warn_default
        self.collected: list[tuple[str, str]] = []

    def __call__(self, code: str, message: str) -> None:
        self.collected.append((code, message))
        self.handler(code, message)


@dataclass(frozen=True)
class Lengths:
    """The unit of a file's translations, and how it was told: "given" (length_unit), "default" (metres),
    or the words of a format that says (a Motive header's `Length Units,Millimeters`)."""

    unit: str = "m"
    why: str = "default"

    @classmethod
    def given_or_default(cls, unit: str | None) -> Lengths:
        return cls() if unit is None else cls(unit, "given")

    @property
    def metres_per_unit(self) -> float:
        if self.unit not in LENGTH_UNITS:
            raise ValueError(f"length_unit must be one of {', '.join(LENGTH_UNITS)}, got {self.unit!r}")
        return LENGTH_UNITS[self.unit]


def negate(table: RowTable, layout: Layout) -> None:
    """The columns --columns reads negated (`rz=-yaw`), negated in place."""
    for name in layout.negated:
        column = layout.numeric_names.index(name)
        table.values[:, column] = -table.values[:, column]


def _read(
    source: str | os.PathLike[str] | BinaryIO,
    reading: CsvReading | None,
    time: TimeOptions | None,
    motion: MotionOptions | None,
    limits: Limits | None,
    on_warning: WarningHandler | None,
    parallel: bool,
    keep_stored: bool,
    length_unit: str | None = None,
    app: str | None = None,
) -> tuple[Clip, CsvInfo]:
    """The bytes, the log format they are read in (formats/), then read_source on them."""
    reading, time = reading or CsvReading(), time or TimeOptions()
    motion, limits = motion or MotionOptions(), limits or Limits()
    source_name, data, _ = read_input(source, "a CSV file", limits.get("max_input_size"))
    notes = Notes(on_warning)
    src, chosen, hint = _format(CsvSource(source_name, data), reading, time, limits, length_unit)
    if chosen is not None and chosen.app is not None:
        app, chosen = chosen.app, None  # an app export named: its header says the rest (io/csv/apps)
    lengths = Lengths.given_or_default(length_unit)
    if chosen is not None:
        reading, time = chosen.reading, chosen.time
        for code, message in chosen.notes:
            notes(code, message)
        if chosen.lengths is not None:
            lengths = Lengths(*chosen.lengths)
        elif length_unit is None:  # TUM, EuRoC, KITTI and ROS (REP 103) are in metres
            lengths = Lengths("m", f"format {chosen.name}")
    return read_source(
        src, reading, time, motion, limits, notes, parallel, keep_stored, lengths, app, chosen, hint
    )


def _format(
    src: CsvSource, reading: CsvReading, time: TimeOptions, limits: Limits, length_unit: str | None
) -> tuple[CsvSource, FormatRead | None, str]:
    """The log format the file is read in, if any (formats.base.choose), with the source to read (a
    format may give each row its time, or a header in place of a Motive export's header rows); without
    one, what the formats suggest for a headerless file."""
    peek = Peek.of(src)
    chosen = choose(src, peek, reading, time, limits, length_unit)
    if chosen is None:
        return src, None, headerless_hint(peek)
    return (CsvSource(src.name, chosen.data) if chosen.data is not None else src), chosen, ""


def _header_decisions(layout: Layout) -> dict[str, Any]:
    """The CsvInfo fields of what the header decided: the app export, negated, placed and unread columns."""
    return {
        "app": layout.app.title if layout.app is not None else None,
        "app_forced": layout.app_forced,
        "negated": sorted(layout.negated),
        "placed": dict(layout.placed),
        "unused": [layout.headers[i] for i in layout.unused],
    }


def _body_and_length_decisions(layout: Layout, lengths: Lengths, file_rows: int) -> dict[str, Any]:
    """The CsvInfo fields of a wide layout's bodies and of the translations' unit."""
    return {
        "bodies": [body.name for body in layout.bodies],
        "file_rows": file_rows,
        "length_unit": lengths.unit,
        "length_why": lengths.why,
    }


def _format_decisions(chosen: FormatRead | None) -> dict[str, Any]:
    """The CsvInfo fields of the log format the file was read in, if any."""
    if chosen is None:
        return {}
    return {
        "format": chosen.name,
        "format_description": chosen.description,
        "format_recognised": chosen.recognised,
        "format_standalone": chosen.standalone,
        "files": list(chosen.files),
    }


def _times(
    src: CsvSource,
    table: RowTable,
    layout: Layout,
    time: TimeOptions,
    degrees: bool | None,
    notes: Callable[[str, str], None],
    chosen: FormatRead | None,
) -> tuple[float, str, str]:
    """apply_time with the units the file fixes (a seconds + nanoseconds pair, an app's or a log format's
    time column), and the note of a shift."""
    told = combine_stamp(src, table, layout, time) or (layout.app.time_unit if layout.app else None)
    known = chosen.unit if chosen is not None else None
    shift, unit, why = apply_time(src, table, layout, time, degrees, notes, told, known)
    note_time_shift(src, shift, time.get("time_offset"), notes)
    return shift, unit, why


def read_source(
    src: CsvSource,
    reading: CsvReading,
    time: TimeOptions,
    motion: MotionOptions,
    limits: Limits,
    notes: Callable[[str, str], None],
    parallel: bool,
    keep_stored: bool,
    lengths: Lengths,
    app: str | None = None,
    chosen: FormatRead | None = None,
    hint: str = "",
) -> tuple[Clip, CsvInfo]:
    """The steps in order: header, columns, rows, the row policies, quaternions, tracks. notes gets each
    note and warning; app: an app format the header must be (apps.APP_NAMES), None to recognise one;
    chosen: the log format the rows are read in; hint: the formats' word for a headerless file."""
    header = locate_header(src, reading.get("delimiter"), reading.get("header"), hint)
    layout = read_layout(src, header, reading.get("columns"), reading.get("euler"), app)
    node = reading.get("node")
    angles = read_angles(src, layout, node, reading.get("euler"), reading.get("degrees"))
    check_row_count(src, header, limits.get("max_keys"), layout.channels * max(1, len(layout.bodies)))
    table = read_table(
        src, header, layout, reading.get("on_invalid"), node or default_node(src.name), parallel
    )
    parser, file_rows = table.parser, table.file_rows or table.rows
    for step in chosen.rows if chosen is not None else ():
        step(src, header, layout, table)
    scale_lengths(table, layout, lengths.metres_per_unit)
    negate(table, layout)
    agreement = check_angles(src, table, layout, notes)
    time_shift, time_unit, time_unit_why = _times(src, table, layout, time, angles.degrees, notes, chosen)
    invalid_rows, invalid_channels = apply_invalid(src, table, layout, reading, angles.degrees, notes)
    check_times_not_negative(src, table, layout)
    unit_warnings(src, layout, table.values, angles, notes, table.group_ids)
    quats, matrix_deviation = table_quaternions(src, table, layout, angles, reading.get("matrix_tolerance"))
    settings = TrackSettings(
        reading.get("interpolation"),
        motion.get("max_step"),
        motion.get("unwrap"),
        limits.get("max_keys"),
        keep_stored,
    )
    built = build_tracks(src, table, layout, angles, quats, settings)
    note_motion(src, table, built, layout.representation, settings, notes)
    clip = Clip(reading.get("name") or default_name(src.name), built.tracks)
    euler, euler_preset, degrees = angles.for_info(layout)
    info = CsvInfo(
        source=src.name,
        representation=layout.representation,
        delimiter=layout.delimiter,
        columns={n: layout.headers[i] for n, i in layout.found.items()},
        rows=file_rows if layout.bodies else table.rows,
        **_header_decisions(layout),
        agreement=agreement,
        unit_from_names=angles.unit_from_names and degrees is not None,
        skipped_rows=table.skipped,
        nodes=clip.nodes,
        euler=euler,
        euler_preset=euler_preset,
        degrees=degrees,
        matrix_deviation=matrix_deviation,
        warnings=notes.collected if isinstance(notes, Notes) else [],
        parser=parser,
        unwrapped=built.unwrapped,
        inserted_keys=built.inserted,
        ambiguous_steps=len(built.ambiguous),
        max_step=settings.max_step,
        time_unit=time_unit,
        time_unit_why="" if time_unit_why == "given" else time_unit_why,
        frame_rate=time.get("frame_rate"),
        time_shift=time_shift,
        invalid_rows=invalid_rows,
        stored_quaternions=built.stored,
        invalid_channels=invalid_channels,
        **_body_and_length_decisions(layout, lengths, file_rows),
        full_turns=built.full_turns,
        **_format_decisions(chosen),
    )
    return clip, info


def read_csv(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    reading: CsvReading | None = None,
    time: TimeOptions | None = None,
    motion: MotionOptions | None = None,
    limits: Limits | None = None,
    on_warning: WarningHandler | None = None,
    parallel: bool = False,
    length_unit: str | None = None,
) -> Clip:
    """Read rotation keyframes from a CSV file into a Clip of unit, sign-continuous tracks.

    The first non-comment row is the header (or a `#` comment line naming the columns, or the names
    reading.header gives); its column names are matched case-insensitively (this module's docstring
    lists them; docs/csv-format.md has the whole format). Every error names the file and line, and the
    column where one is at fault.

    Parameters
    ----------
    source : str, path-like or binary file
        The file's path, "-" for stdin, or an open binary stream.
    reading, time, motion, limits : CsvReading, TimeOptions, MotionOptions, Limits, optional
        The option groups of quatconv.options: how the columns are read (Euler sequence, angle unit,
        columns, delimiter, header, invalid rows), how a time column becomes seconds, the motion a
        source meant between keys (slerp, unwrapping), and the resource limits. A field left None takes
        its default; docs/api.md lists every field.
    on_warning : callable, optional
        ``on_warning(code, message)`` receives warnings and notes (default: `warnings.warn` with a
        QuatconvWarning).
    parallel : bool, default False
        Let the fast parser fork a child process for a large body (Linux with two or more usable CPUs
        only); a library call never forks unless asked to.
    length_unit : {"mm", "cm", "m", "in", "ft"}, optional
        The unit of the translation columns (core.units.LENGTH_UNITS); they are made metres, glTF's unit.
        Default: metres, or what the file's format says (a Motive export's Length Units).

    Returns
    -------
    Clip
        Per node (or body of a wide layout: `Hand:qx`, `head_quat_w`, a Motive export's rigid bodies),
        in first-seen order, its rotation track and then its translation and scale tracks where the file
        has tx ty tz and sx sy sz columns. Rotations are unit quaternions (x, y, z, w),
        sign-continuous; times are in seconds.

    Raises
    ------
    InputDataError
        The file is missing or unreadable, over a limit, or holds bad data (a bad header, a bad cell,
        unsorted or duplicate times as refused, an invalid rotation with on_invalid "error").
    UsageError
        The file needs an option that was not given (the Euler sequence, the angle unit), or
        reading.node was given for a file with a node column.
    ValueError
        An option's value is invalid: an unknown Euler sequence or preset, delimiter, column name or
        length unit.

    See Also
    --------
    read_csv_with_info : Also tells how the file was read.

    Examples
    --------
    >>> import io
    >>> from quatconv.options import CsvReading
    >>> data = io.BytesIO(b"time,qx,qy,qz,qw\\n0,0,0,0,1\\n1,0,0,0.6,0.8\\n")
    >>> clip = read_csv(data, reading=CsvReading(node="door"))
    >>> clip.tracks[0].node, clip.tracks[0].values[1].tolist()
    ('door', [0.0, 0.0, 0.6, 0.8])
    """
    clip, _ = _read(source, reading, time, motion, limits, on_warning, parallel, False, length_unit)
    return clip


def read_csv_with_info(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    reading: CsvReading | None = None,
    time: TimeOptions | None = None,
    motion: MotionOptions | None = None,
    limits: Limits | None = None,
    on_warning: WarningHandler | None = None,
    parallel: bool = False,
    keep_stored: bool = False,
    length_unit: str | None = None,
    app: str | None = None,
) -> tuple[Clip, CsvInfo]:
    """Read a CSV file as `read_csv` does, and tell how it was read.

    Parameters
    ----------
    source : str, path-like or binary file
        As for `read_csv`.
    reading, time, motion, limits, on_warning : optional
        As for `read_csv`.
    parallel, length_unit : optional
        As for `read_csv`.
    keep_stored : bool, default False
        For quaternion input, keep each node's keys as written, before they are normalized and made
        sign-continuous, in CsvInfo.stored_quaternions (what `quatconv inspect` checks).
    app : str, optional
        Read the file as the export of this app (quatconv.io.csv.apps.APP_NAMES: "sensorlogger",
        "sensorlog", "phyphox", "plotjuggler"); its header must be that app's. Default: recognised from
        the header, or none.

    Returns
    -------
    clip : Clip
        As `read_csv` returns it.
    info : CsvInfo
        How the file was read: representation, delimiter, columns (canonical name -> header), rows,
        nodes, the Euler sequence and unit, the parser ("fast" or "careful"), the warnings, keys
        inserted for turns (or max_step), the time unit and shift, rows dropped, held or filled, the
        bodies of a wide layout, the length unit, and a recognised format (Motive).

    Raises
    ------
    InputDataError, UsageError, ValueError
        As for `read_csv`.

    Examples
    --------
    >>> import io
    >>> from quatconv.options import CsvReading, MotionOptions
    >>> data = io.BytesIO(b"t;rx;ry;rz\\n0;0;0;0\\n1;0;0;120\\n")
    >>> clip, info = read_csv_with_info(data, reading=CsvReading(euler="XYZ", degrees=True),
    ...                                 motion=MotionOptions(max_step=45))
    >>> info.representation, info.delimiter, info.inserted_keys, clip.tracks[0].key_count
    ('euler', ';', 2, 4)
    """
    return _read(source, reading, time, motion, limits, on_warning, parallel, keep_stored, length_unit, app)
