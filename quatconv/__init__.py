"""quatconv: rotation keyframes (Euler, axis-angle, rotation vectors, matrices, quaternions) to glTF 2.0.

The public API, about twenty names (docs/api.md):

- the data model: Track, Clip;
- rotations: from_euler, as_euler, slerp, and the module `rotations` for the rest (matrices,
  axis-angle, rotation vectors, products, angles);
- files: read_csv, read_csv_with_info, read_gltf, read_bvh, write_gltf;
- operations on clips: resample_clip, reduce_clip;
- the whole `quatconv convert` job: convert_file, ConvertOptions, ConvertReport (the subpackage
  quatconv.convert holds the flow, so the function has the longer name);
- errors and warnings: QuatconvError, InputDataError, UsageError, UnsupportedError, OutputError,
  QuatconvWarning.

Everything is loaded on first use: `import quatconv` costs nothing, and the core (rotations,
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
    "quatconv.errors": (
        "InputDataError",
        "OutputError",
        "QuatconvError",
        "QuatconvWarning",
        "UnsupportedError",
        "UsageError",
    ),
    "quatconv.core.model": ("Clip", "Track"),
    "quatconv.core.rotations": ("as_euler", "from_euler"),
    "quatconv.core.interpolate": ("resample_clip", "slerp"),
    "quatconv.core.reduce": ("reduce_clip",),
    "quatconv.io.csv.reader": ("read_csv", "read_csv_with_info"),
    "quatconv.io.gltf.reader": ("read_gltf",),
    "quatconv.io.bvh.reader": ("read_bvh",),
    "quatconv.io.gltf.writer": ("write_gltf",),
    "quatconv.convert.flow": ("convert_file",),
    "quatconv.convert.many": ("ConvertResult", "convert_many"),
    "quatconv.convert.report": ("ConvertReport",),
    "quatconv.options": ("ConvertOptions",),
}
_SUBMODULES = {"rotations": "quatconv.core.rotations"}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted([*_MODULE_OF, *_SUBMODULES, "__version__"])

if TYPE_CHECKING:  # for type checkers and IDEs; at run time __getattr__ imports on demand
    from quatconv.convert.flow import convert_file
    from quatconv.convert.many import ConvertResult, convert_many
    from quatconv.convert.report import ConvertReport
    from quatconv.core import rotations
    from quatconv.core.interpolate import resample_clip, slerp
    from quatconv.core.model import Clip, Track
    from quatconv.core.reduce import reduce_clip
    from quatconv.core.rotations import as_euler, from_euler
    from quatconv.errors import (
        InputDataError,
        OutputError,
        QuatconvError,
        QuatconvWarning,
        UnsupportedError,
        UsageError,
    )
    from quatconv.io.bvh.reader import read_bvh
    from quatconv.io.csv.reader import read_csv, read_csv_with_info
    from quatconv.io.gltf.reader import read_gltf
    from quatconv.io.gltf.writer import write_gltf
    from quatconv.options import ConvertOptions


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        value = importlib.import_module(_SUBMODULES[name])
    elif name in _MODULE_OF:
        value = getattr(importlib.import_module(_MODULE_OF[name]), name)
    else:
        raise AttributeError(f"module 'quatconv' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
