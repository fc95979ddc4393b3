"""Which implementation of keyframe reduction's walk quatconv uses, chosen once, at import.

The compiled quatconv/core/_walk.c when it was built; otherwise its numpy twin, quatconv/core/_walk_numpy.py (same
functions, same kept keys, same errors; slower). setup.py builds the C module as an optional extension,
so an install without a C compiler still works. QUATCONV_WALK=c or QUATCONV_WALK=numpy forces one; "c"
where the C module is missing is an error rather than a silent fallback, for whoever needs the speed.
"""

from __future__ import annotations

import os
from types import ModuleType

from quatconv.errors import QuatconvError

ENV_VAR = "QUATCONV_WALK"
BACKENDS = ("c", "numpy")


class WalkBackendError(QuatconvError, ImportError):
    """The walk asked for (QUATCONV_WALK) cannot be imported; the CLI exits with 2, as for bad usage."""

    exit_code = 2


def load(name: str) -> ModuleType:
    """The walk module of one backend: "c" (quatconv.core._walk) or "numpy" (quatconv.core._walk_numpy)."""
    if name == "numpy":
        from quatconv.core import _walk_numpy

        return _walk_numpy
    if name != "c":
        raise WalkBackendError(f"{ENV_VAR}={name!r}: the walk is 'c' or 'numpy' (unset: c if it was built)")
    try:
        from quatconv.core import _walk  # type: ignore[attr-defined]
    except ImportError as exc:
        raise WalkBackendError(
            f"{ENV_VAR}=c: the compiled walk (quatconv/core/_walk.c) is not built or does not load ({exc}); "
            "reinstall quatconv where a C compiler and the Python headers are present, or unset "
            f"{ENV_VAR} to use the numpy walk"
        ) from exc
    return _walk


def _choose() -> tuple[str, ModuleType]:
    forced = os.environ.get(ENV_VAR, "").strip().lower()
    if forced:
        return forced, load(forced)
    try:
        return "c", load("c")
    except WalkBackendError:
        return "numpy", load("numpy")


# The backend in use ("c" or "numpy") and its module.
WALK_BACKEND, walk_module = _choose()
