"""ROS 2 `ros2 topic echo --csv TOPIC > file.csv` of sensor_msgs/msg/Imu, geometry_msgs/msg/PoseStamped,
nav_msgs/msg/Odometry or geometry_msgs/msg/TransformStamped messages.

ros2cli's echo verb prints `message_to_csv(msg, ...)` (ros2/rosidl_runtime_py, convert.py) for each
message: "We rely on the get_fields_and_field_types() method to retrieve the fields in the .msg file",
each field's value after a ',' (`result += ','`), a nested message flattened in place, an array's elements
one cell each (or, with --no-arr, one cell `<array type: double[9]>`), numbers and strings as `str(val)`.
No header, and the message type is not in the file: --message names it, and its definition gives the
columns (io/csv/formats/messages.py). The stamp is builtin_interfaces/Time, `int32 sec` and `uint32
nanosec` "to be added to the seconds component": the first two cells, combined here into one exact
count of nanoseconds (io/csv/timeunit.combine_stamps), the column `header.stamp`. An Imu row whose
`orientation_covariance[0]` is -1 has no orientation (io/csv/formats/imu.py; not told with --no-arr).

Recognised by its first row: whole seconds, nanoseconds under 1e9, a frame id that is not a number, and
as many cells as one of the messages has; the type must still be named.
"""

from __future__ import annotations

import re
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from quatconv.errors import InputDataError, UsageError, quoted
from quatconv.io.csv.careful import body_blocks
from quatconv.io.csv.formats.base import Format, FormatRead, Peek, Request, filled, number
from quatconv.io.csv.formats.imu import no_orientation_rows
from quatconv.io.csv.formats.messages import MESSAGES, flattened, message_columns, resolve, ros2_name
from quatconv.io.csv.header import HeaderLine, Layout
from quatconv.io.csv.table import RowTable, integer_column
from quatconv.io.csv.text import CsvSource, cells, shown
from quatconv.io.csv.timeunit import INT32, NANOSECONDS_PER_SECOND, combine_stamps
from quatconv.options import CsvReading

if TYPE_CHECKING:
    from quatconv.io.csv.formats.base import RowsHook

STAMP = "header.stamp"  # the sec cell: once combined with the nanosec cell, it holds the whole stamp
NANOSEC = "header.stamp.nanosec"
IMU_COVARIANCE = "orientation_covariance[0]"  # -1: no orientation estimate (formats/imu.py)
_INTEGER = re.compile(r"\s*[+-]?[0-9]+\s*")


def _layouts() -> dict[int, tuple[str, bool]]:
    """Cells a row -> (message, arrays whole): every message, with and without --no-arr."""
    found: dict[int, tuple[str, bool]] = {}
    for message in MESSAGES:
        for whole in (False, True):
            found.setdefault(len(flattened(message, whole)), (message, whole))
    return found


LAYOUTS = _layouts()


def _names(message: str, whole: bool) -> tuple[str, ...]:
    return tuple(STAMP if name == f"{STAMP}.sec" else name for name in flattened(message, whole))


def _not_integer(
    src: CsvSource, header: HeaderLine, layout: Layout, column: int, name: str
) -> InputDataError:
    """The error for the first row whose cell in column (named name) is not a whole number."""
    for texts, lines in body_blocks(src, header):
        for text, line in zip(texts, lines, strict=True):
            cell = cells(src, line, text, layout.delimiter)[column]
            if not _INTEGER.fullmatch(cell):
                return InputDataError(
                    f"{src.at(line)}: column {quoted(name)}: {shown(cell)} is not a whole "
                    "number (a ROS 2 stamp is int32 sec and uint32 nanosec)"
                )
    return InputDataError(f"{src.at(None)}: column {quoted(name)}: a cell is beyond int64")


def stamp_times(
    nanosec_column: int, src: CsvSource, header: HeaderLine, layout: Layout, table: RowTable
) -> None:
    """The rows' times: sec (the time column) and nanosec combined into exact int64 nanoseconds."""
    sec_column = layout.found["time"]
    sec, nanosec = integer_column(table, layout, sec_column), integer_column(table, layout, nanosec_column)
    for values, column, name in ((sec, sec_column, STAMP), (nanosec, nanosec_column, NANOSEC)):
        if values is None:
            raise _not_integer(src, header, layout, column, name)
    assert sec is not None and nanosec is not None
    combined, bad = combine_stamps(sec, nanosec)
    if bad is not None:
        where = src.at(table.file_line(bad))
        if not INT32[0] <= int(sec[bad]) < INT32[1]:
            raise InputDataError(
                f"{where}: column {quoted(STAMP)}: {int(sec[bad])} is not an int32 count of seconds"
            )
        raise InputDataError(
            f"{where}: column {quoted(NANOSEC)}: {int(nanosec[bad])} is not in "
            f"[0, {NANOSECONDS_PER_SECOND:,}): nanoseconds are added to whole seconds"
        )
    table.integer_times = combined
    table.values[:, 0] = combined.astype(np.float64)


def _imu_rows(names: tuple[str, ...], reading: CsvReading) -> tuple[RowsHook, ...]:
    """An Imu's rows without an orientation (formats/imu.py), where its covariance is in the file."""
    if IMU_COVARIANCE not in names:
        return ()
    return (no_orientation_rows(names.index(IMU_COVARIANCE), IMU_COVARIANCE, reading.get("on_invalid")),)


class Ros2(Format):
    name = "ros2"

    def recognises(self, peek: Peek) -> bool:
        row = peek.cells(",")
        if len(row) not in LAYOUTS or not all(_INTEGER.fullmatch(cell) for cell in row[:2]):
            return False
        return 0 <= int(row[1]) < NANOSECONDS_PER_SECOND and number(row[2]) is None

    def prepare(self, request: Request) -> FormatRead:
        src, reading = request.src, request.reading
        known = ", ".join(ros2_name(m) for m in MESSAGES)
        count = len(request.peek.cells(","))
        if reading.message is None:
            like = f", as {ros2_name(LAYOUTS[count][0])} has" if count in LAYOUTS else ""
            raise UsageError(
                f"{src.name}: `ros2 topic echo --csv` does not write the message type; its rows have "
                f"{count} cells{like}: name the type with `message=TYPE` (one of {known})",
                params=("message",),
            )
        message = resolve(reading.message)
        if message is None:
            raise UsageError(f"unknown message {reading.message!r}; known: {known}", params=("message",))
        if reading.header is not None:
            raise UsageError(
                f"{src.name}: the columns of {ros2_name(message)} come from its definition: `header` does not apply",
                params=("header",),
            )
        whole: dict[int, bool] = {}
        for arrays_whole in (False, True):
            whole.setdefault(len(flattened(message, arrays_whole)), arrays_whole)
        if count not in whole:
            counts = " or ".join(f"{n}{' (with --no-arr)' if w else ''}" for n, w in whole.items())
            raise InputDataError(
                f"{src.at(request.peek.line or None)}: a `ros2 topic echo --csv` row of {ros2_name(message)} has "
                f"{counts} cells; this one has {count}: {shown(request.peek.row or '')}"
            )
        names = _names(message, whole[count])
        return FormatRead(
            self.name,
            f"ros2 topic echo --csv of {ros2_name(message)}",
            filled(reading, delimiter=",", header=names, columns=message_columns(message, STAMP)),
            request.time,
            unit=("ns", "format ros2: header.stamp sec + nanosec"),
            rows=(partial(stamp_times, names.index(NANOSEC)), *_imu_rows(names, reading)),
        )


FORMAT = Ros2()
