"""ROS 1 `rostopic echo -p TOPIC > file.csv` of sensor_msgs/Imu, geometry_msgs/PoseStamped, nav_msgs/Odometry
or geometry_msgs/TransformStamped messages.

rostopic's CSV writer (ros/ros_comm, tools/rostopic/src/rostopic/__init__.py): the header is
`"%" + _str_plot_fields(msg, 'field')`, that is `%time,` and every field's path below `field`, nested
fields joined with "." and array elements numbered (`field.orientation_covariance0`); each row starts with
`current_time.to_nsec()` when echoing a bag (-b: the time the bag recorded the message), else the
message's `header.stamp.to_nsec()` when it has a header; a `time` field is written as `str(t)`, which
genpy makes `str(self.to_nsec())`. So `%time` and `field.header.stamp` are both integer nanoseconds, and
`field.header.stamp` is the message's own time in either case.

Times come from `field.header.stamp`; `--columns time=%time` takes the time rostopic wrote instead (with
-b, when the bag recorded each message). The columns are mapped by the message's field paths
(io/csv/formats/messages.py), so no other column competes. An Imu row whose
`field.orientation_covariance0` is -1 has no orientation (io/csv/formats/imu.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from quatconv.errors import InputDataError
from quatconv.io.csv.formats.base import Format, FormatRead, Peek, Request, filled
from quatconv.io.csv.formats.imu import no_orientation_rows
from quatconv.io.csv.formats.messages import MESSAGES, message_columns
from quatconv.io.csv.text import listed, shown

if TYPE_CHECKING:
    from quatconv.io.csv.formats.base import RowsHook

STAMP = "field.header.stamp"
RECEIVE_TIME = "%time"
IMU_COVARIANCE = "field.orientation_covariance0"  # -1: no orientation estimate (formats/imu.py)


def _message(names: list[str]) -> str | None:
    """The message whose quaternion fields the header names (by ROS 1 name), or None."""
    present = set(names)
    return next(
        (
            message
            for message, fields in MESSAGES.items()
            if all(f"field.{fields.rotation}.{axis}" in present for axis in "xyzw")
        ),
        None,
    )


class Ros1(Format):
    name = "ros1"

    def recognises(self, peek: Peek) -> bool:
        names = peek.cells(",")
        return bool(names) and names[0] == RECEIVE_TIME and STAMP in names and _message(names) is not None

    def prepare(self, request: Request) -> FormatRead:
        src, peek = request.src, request.peek
        names = peek.cells(",")
        message = _message(names)
        if not names or names[0] != RECEIVE_TIME or message is None:
            kinds = ", ".join(MESSAGES)
            raise InputDataError(
                f"{src.at(peek.line or None)}: `rostopic echo -p` of {kinds} starts with a header "
                f"'%time,field.header.seq,field.header.stamp,...'; found {shown(peek.row or '')}"
            )
        columns = message_columns(message, STAMP, "field.")
        given = request.reading.columns or {}
        if STAMP not in names and "time" not in given:
            raise InputDataError(
                f"{src.at(peek.line)}: the header has no {STAMP} column (it has {listed(names, len(names))}); "
                f"read the times rostopic wrote with --columns time={RECEIVE_TIME}"
            )
        stamp = given.get("time", STAMP)
        why = ": the message's header.stamp" if stamp == STAMP else ""
        rows: tuple[RowsHook, ...] = ()
        if message == "sensor_msgs/Imu" and IMU_COVARIANCE in names:
            policy = request.reading.get("on_invalid")
            rows = (no_orientation_rows(names.index(IMU_COVARIANCE), IMU_COVARIANCE, policy),)
        return FormatRead(
            self.name,
            f"rostopic echo -p CSV of {message}",
            filled(request.reading, delimiter=",", columns=columns),
            request.time,
            unit=("ns", f"format ros1{why}"),
            rows=rows,
        )


FORMAT = Ros1()
