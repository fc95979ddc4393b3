"""quatconv: rotation keyframes (Euler, axis-angle, rotation vectors, matrices, quaternions) to glTF 2.0.

The core (rotations, interpolation, the Track/Clip model) needs only numpy. The readers and writers
(read_csv, write_gltf) are imported on first use, so `import quatconv` stays light.

>>> import quatconv
>>> quatconv.from_euler("xyz", [0, 0, 90], degrees=True).round(4)
array([0.    , 0.    , 0.7071, 0.7071])
"""

from __future__ import annotations

from typing import Any

from .errors import (
    InputDataError,
    OutputError,
    QuatconvError,
    QuatconvWarning,
    RotationValueError,
    UnsupportedError,
)
from .interpolate import frame_times, resample, resample_clip, sample, slerp
from .model import Clip, Track
from .rotations import (
    EULER_SEQUENCES,
    angle_between,
    as_axis_angle,
    as_euler,
    as_matrix,
    as_quat,
    as_rotvec,
    conjugate,
    from_axis_angle,
    from_euler,
    from_matrix,
    from_quat,
    from_rotvec,
    make_continuous,
    multiply,
    normalize,
    orthonormality_deviation,
    rotate_vectors,
)

__version__ = "0.1.0"

# I/O entry points load pygltflib and friends only when first used.
_LAZY = {"read_csv": "csv_io", "write_gltf": "gltf_write"}

__all__ = [
    "EULER_SEQUENCES",
    "Clip",
    "InputDataError",
    "OutputError",
    "QuatconvError",
    "QuatconvWarning",
    "RotationValueError",
    "Track",
    "UnsupportedError",
    "__version__",
    "angle_between",
    "as_axis_angle",
    "as_euler",
    "as_matrix",
    "as_quat",
    "as_rotvec",
    "conjugate",
    "frame_times",
    "from_axis_angle",
    "from_euler",
    "from_matrix",
    "from_quat",
    "from_rotvec",
    "make_continuous",
    "multiply",
    "normalize",
    "orthonormality_deviation",
    "read_csv",
    "resample",
    "resample_clip",
    "rotate_vectors",
    "sample",
    "slerp",
    "write_gltf",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        return getattr(module, name)
    raise AttributeError(f"module 'quatconv' has no attribute {name!r}")
