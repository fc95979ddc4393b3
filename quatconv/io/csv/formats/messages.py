"""The ROS messages the ros1 and ros2 formats read: their fields in definition order, as the .msg files
define them (ros2/common_interfaces, and ros/common_msgs and ros/std_msgs for ROS 1), and where each
holds its rotation and translation. Standard library only: the command line checks --message with it.

ROS 1 and ROS 2 define these messages alike but for the header: ROS 1's std_msgs/Header is `uint32 seq,
time stamp, string frame_id` (rostopic writes a `time` as one count of nanoseconds), ROS 2's is
`builtin_interfaces/Time stamp` (`int32 sec`, `uint32 nanosec`) and `string frame_id`.
"""

from __future__ import annotations

from dataclasses import dataclass

DEFINITIONS: dict[str, tuple[tuple[str, str], ...]] = {
    "builtin_interfaces/Time": (("sec", "int32"), ("nanosec", "uint32")),
    "std_msgs/Header": (("stamp", "builtin_interfaces/Time"), ("frame_id", "string")),  # ROS 2
    "geometry_msgs/Point": (("x", "float64"), ("y", "float64"), ("z", "float64")),
    "geometry_msgs/Vector3": (("x", "float64"), ("y", "float64"), ("z", "float64")),
    "geometry_msgs/Quaternion": (("x", "float64"), ("y", "float64"), ("z", "float64"), ("w", "float64")),
    "geometry_msgs/Pose": (("position", "geometry_msgs/Point"), ("orientation", "geometry_msgs/Quaternion")),
    "geometry_msgs/PoseWithCovariance": (("pose", "geometry_msgs/Pose"), ("covariance", "float64[36]")),
    "geometry_msgs/Twist": (("linear", "geometry_msgs/Vector3"), ("angular", "geometry_msgs/Vector3")),
    "geometry_msgs/TwistWithCovariance": (("twist", "geometry_msgs/Twist"), ("covariance", "float64[36]")),
    "geometry_msgs/Transform": (
        ("translation", "geometry_msgs/Vector3"),
        ("rotation", "geometry_msgs/Quaternion"),
    ),
    "sensor_msgs/Imu": (
        ("header", "std_msgs/Header"),
        ("orientation", "geometry_msgs/Quaternion"),
        ("orientation_covariance", "float64[9]"),
        ("angular_velocity", "geometry_msgs/Vector3"),
        ("angular_velocity_covariance", "float64[9]"),
        ("linear_acceleration", "geometry_msgs/Vector3"),
        ("linear_acceleration_covariance", "float64[9]"),
    ),
    "geometry_msgs/PoseStamped": (("header", "std_msgs/Header"), ("pose", "geometry_msgs/Pose")),
    "nav_msgs/Odometry": (
        ("header", "std_msgs/Header"),
        ("child_frame_id", "string"),
        ("pose", "geometry_msgs/PoseWithCovariance"),
        ("twist", "geometry_msgs/TwistWithCovariance"),
    ),
    "geometry_msgs/TransformStamped": (
        ("header", "std_msgs/Header"),
        ("child_frame_id", "string"),
        ("transform", "geometry_msgs/Transform"),
    ),
}
"""Message type (package/Type) -> its fields (name, type) in the order of its .msg file."""


@dataclass(frozen=True)
class Message:
    """A message quatconv reads a pose from: the field paths of its quaternion and of its position."""

    rotation: str
    translation: str | None


MESSAGES: dict[str, Message] = {
    "sensor_msgs/Imu": Message("orientation", None),
    "geometry_msgs/PoseStamped": Message("pose.orientation", "pose.position"),
    "nav_msgs/Odometry": Message("pose.pose.orientation", "pose.pose.position"),
    "geometry_msgs/TransformStamped": Message("transform.rotation", "transform.translation"),
}
"""The messages the ros1 and ros2 formats read, by ROS 1 name (package/Type)."""


def ros2_name(message: str) -> str:
    """A message's ROS 2 name: package/msg/Type.

    >>> ros2_name("sensor_msgs/Imu")
    'sensor_msgs/msg/Imu'
    """
    package, _, name = message.partition("/")
    return f"{package}/msg/{name}"


def resolve(name: str) -> str | None:
    """The message a --message value names (package/msg/Type or package/Type, any case), by its ROS 1
    name; None when it is none of MESSAGES.

    >>> resolve("sensor_msgs/msg/Imu"), resolve("nav_msgs/odometry"), resolve("std_msgs/String")
    ('sensor_msgs/Imu', 'nav_msgs/Odometry', None)
    """
    parts = [part for part in name.strip().lower().split("/") if part]
    if len(parts) == 3 and parts[1] == "msg":
        parts = [parts[0], parts[2]]
    wanted = "/".join(parts)
    return next((message for message in MESSAGES if message.lower() == wanted), None)


def flattened(message: str, arrays_whole: bool = False) -> list[str]:
    """The field paths of a ROS 2 message as `ros2 topic echo --csv` writes its cells
    (rosidl_runtime_py's message_to_csv): every field in definition order, nested messages flattened,
    an array as one cell per element ("orientation_covariance[0]" ...), or as one cell with `--no-arr`
    (arrays_whole), which writes "<array type: double[9]>" in its place.

    >>> flattened("geometry_msgs/PoseStamped")
    ['header.stamp.sec', 'header.stamp.nanosec', 'header.frame_id', 'pose.position.x', 'pose.position.y', \
'pose.position.z', 'pose.orientation.x', 'pose.orientation.y', 'pose.orientation.z', 'pose.orientation.w']
    >>> len(flattened("sensor_msgs/Imu")), len(flattened("sensor_msgs/Imu", arrays_whole=True))
    (40, 16)
    """
    out: list[str] = []
    for field, kind in DEFINITIONS[message]:
        if kind in DEFINITIONS:
            out += [f"{field}.{inner}" for inner in flattened(kind, arrays_whole)]
        elif kind.endswith("]") and not arrays_whole:
            size = int(kind[kind.index("[") + 1 : -1])
            out += [f"{field}[{i}]" for i in range(size)]
        else:
            out.append(field)
    return out


def message_columns(message: str, stamp: str, prefix: str = "") -> dict[str, str]:
    """The canonical columns of a message's CSV: time from the stamp column, qx..qw from its rotation
    field, tx..tz from its translation field when it has one; each field's column named prefix + path
    (ROS 1's rostopic writes `field.pose.orientation.x`, ROS 2's `pose.orientation.x`)."""
    fields = MESSAGES[message]
    columns = {"time": stamp, **{f"q{axis}": f"{prefix}{fields.rotation}.{axis}" for axis in "xyzw"}}
    if fields.translation is not None:
        columns.update({f"t{axis}": f"{prefix}{fields.translation}.{axis}" for axis in "xyz"})
    return columns
