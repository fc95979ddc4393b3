"""Defaults and names shared by the library and the CLI.

This module imports nothing, so the CLI can read it without loading numpy (start-up time).
"""

MATRIX_TOLERANCE = 1e-3
"""Largest accepted |M^T M - I| element (dimensionless) before a matrix is refused as not a rotation."""

TIME_NAMES = ("time", "t")
FRAME_NAMES = ("frame", "frames")
"""A time column by one of these names, when none of TIME_NAMES is there, holds frame numbers."""
NODE_NAMES = ("node", "joint", "bone")
REPRESENTATIONS: dict[str, tuple[str, ...]] = {
    # rx ry rz: the angle about x, about y, about z, applied in the order --euler names.
    "euler": ("rx", "ry", "rz"),
    # e1 e2 e3: the angles in the order of the --euler letters (needed for proper Euler like ZXZ).
    "euler-sequence": ("e1", "e2", "e3"),
    "axis-angle": ("ax", "ay", "az", "angle"),
    "rotvec": ("rvx", "rvy", "rvz"),
    "matrix": tuple(f"m{r}{c}" for r in range(3) for c in range(3)),
    "quat": ("qx", "qy", "qz", "qw"),
}
CSV_ROTATIONS = ("quat", "euler", "axis-angle", "rotvec", "matrix")
"""Rotation representations CSV output can hold (convert --rotation)."""
VECTOR_COLUMNS = {"translation": ("tx", "ty", "tz"), "scale": ("sx", "sy", "sz")}
COLUMN_NAMES = (
    ("time", "nanosec", "node")
    + tuple(c for cols in REPRESENTATIONS.values() for c in cols)
    + tuple(c for cols in VECTOR_COLUMNS.values() for c in cols)
)
"""The canonical column names that --columns NAME=HEADER accepts ("nanosec": the nanoseconds of a time whose
whole seconds are the time column, as ROS stamps split it)."""

# --euler presets: what a tool's rotation mode means as a sequence name (angles still come from rx ry rz,
# the angle about each axis). Checked facts in docs/conventions.md ("Which `--euler` sequence?"): Blender's mode 'ZXY' is extrinsic 'zxy';
# Maya's rotateOrder behaves like Blender's; ROS roll-pitch-yaw is extrinsic 'xyz'; aerospace
# yaw-pitch-roll is intrinsic 'ZYX' (the same rotation).
_TAIT_BRYAN = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")
EULER_PRESETS: dict[str, str] = {
    **{f"blender:{s.upper()}": s for s in _TAIT_BRYAN},
    **{f"maya:{s}": s for s in _TAIT_BRYAN},
    "ros-rpy": "xyz",
    "aerospace-ypr": "ZYX",
}


def resolve_euler(name: str) -> str:
    """A preset's sequence, or the name itself (checked later as a sequence).

    >>> resolve_euler("blender:zxy"), resolve_euler("aerospace-ypr"), resolve_euler("XYZ")
    ('zxy', 'ZYX', 'XYZ')
    """
    if ":" in name:
        tool, _, mode = name.partition(":")
        key = f"{tool.lower()}:{mode.upper() if tool.lower() == 'blender' else mode.lower()}"
        if key not in EULER_PRESETS:
            known = ", ".join(EULER_PRESETS)
            raise ValueError(f"{name!r} is not a known preset; presets: {known}")
        return EULER_PRESETS[key]
    return EULER_PRESETS.get(name.lower(), name)


# Resource limits (--max-keys, --max-input-size): generous for real data, so that only a hostile or
# mistaken file meets them, and meets them at once, before anything is allocated for it.
MAX_KEYS = 20_000_000
"""Most keys one conversion's animations may hold, every track together: each CSV row is a key of each
channel it has, every channel of every animation of a glTF input (and of --model) counts, and so do the
keys --max-step adds and --fps makes (20 million quaternions are 640 MB of float64; a 1 kHz log of 5.5
hours)."""

MAX_INPUT_SIZE = 1_000_000_000
"""Most bytes quatconv reads from one input file: the CSV, the glTF/GLB, each buffer file it names."""

BVH_LENGTH_UNIT = "cm"
"""The length unit of a BVH file's OFFSETs and positions when --length-unit does not say: centimetres,
the unit most BVH files are written in (glTF's metres are 100 of them)."""

FIGURE_POSES = 6
"""plot --figure's poses without --at: enough to see a stride or a turn, few enough to read each one."""
BVH_EULER = "ZXY"
"""The order of the rotation channels quatconv writes in a BVH when --euler does not say: Zrotation
Xrotation Yrotation, the most common order in motion capture files."""

TIME_UNIT = "s"
"""Unit of a time column when none is given (--time-unit)."""
TIME_OFFSET = "auto"
"""--time-offset: shift a clip to start at 0 when its times are negative or too large for float32."""
DUPLICATES = "error"
"""--duplicates: rows of one node at equal times are an error unless told how to merge them."""
TURN_KEY_STEP_DEGREES = 90.0
"""Without --max-step: where the source's own step between two keys of Euler, axis-angle or rotation-vector
input turns 180 degrees or more, keys are added that follow the source's parameters, at most this many
degrees apart (every other step is slerped, the short arc). Quaternion and matrix steps over it get
W-AMBIGUOUS-STEP."""
RESAMPLING_WARNING_DEG = 0.1
"""--fps: a resampled rotation that departs more than this many degrees from its source at a source key
gets W-RESAMPLING-ERROR (the rate misses the source's motion between its frames)."""
