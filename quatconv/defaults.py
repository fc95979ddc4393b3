"""Defaults and names shared by the library and the CLI.

This module imports nothing, so the CLI can read it without loading numpy (start-up time).
"""

MATRIX_TOLERANCE = 1e-3
"""Largest accepted |M^T M - I| element (dimensionless) before a matrix is refused as not a rotation."""

TIME_NAMES = ("time", "t")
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
VECTOR_COLUMNS = {"translation": ("tx", "ty", "tz"), "scale": ("sx", "sy", "sz")}
COLUMN_NAMES = (
    ("time", "node")
    + tuple(c for cols in REPRESENTATIONS.values() for c in cols)
    + tuple(c for cols in VECTOR_COLUMNS.values() for c in cols)
)
"""The canonical column names that --columns NAME=HEADER accepts."""
