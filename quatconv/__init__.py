"""quatconv: rotation keyframes (Euler, axis-angle, rotation vectors, matrices, quaternions) to glTF 2.0.

Everything below is loaded on first use: `import quatconv` costs nothing, and the core (rotations,
interpolation, Track/Clip) and the readers and writers need only numpy.

>>> import quatconv
>>> quatconv.from_euler("xyz", [0, 0, 90], degrees=True).round(4)
array([0.    , 0.    , 0.7071, 0.7071])
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "errors": (
        "InputDataError",
        "OutputError",
        "QuatconvError",
        "QuatconvWarning",
        "RotationValueError",
        "UnsupportedError",
        "UsageError",
    ),
    "core.model": ("Clip", "Track"),
    "core.rotations": (
        "EULER_SEQUENCES",
        "angle_between",
        "as_axis_angle",
        "as_euler",
        "as_matrix",
        "as_quat",
        "as_rotvec",
        "conjugate",
        "from_axis_angle",
        "from_euler",
        "from_matrix",
        "from_quat",
        "from_rotvec",
        "make_continuous",
        "multiply",
        "normalize",
        "orthonormality_deviation",
        "rotate_vectors",
    ),
    "core.interpolate": ("frame_times", "resample", "resample_clip", "sample", "slerp"),
    "io.csv.reader": ("read_csv", "read_csv_with_info"),
    "io.gltf.reader": ("load_gltf", "read_gltf"),
    "io.gltf.writer": ("write_gltf",),
    "convert.flow": ("ConvertOptions", "convert"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted(_MODULE_OF) + ["__version__"]

if TYPE_CHECKING:  # for type checkers and IDEs; at run time __getattr__ imports on demand
    from quatconv.convert.flow import ConvertOptions, convert
    from quatconv.core.interpolate import frame_times, resample, resample_clip, sample, slerp
    from quatconv.core.model import Clip, Track
    from quatconv.core.rotations import (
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
    from quatconv.errors import (
        InputDataError,
        OutputError,
        QuatconvError,
        QuatconvWarning,
        RotationValueError,
        UnsupportedError,
        UsageError,
    )
    from quatconv.io.csv.reader import read_csv, read_csv_with_info
    from quatconv.io.gltf.reader import load_gltf, read_gltf
    from quatconv.io.gltf.writer import write_gltf


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'quatconv' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
