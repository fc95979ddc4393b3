"""The core needs numpy and the standard library only: importing it loads none of the I/O or test libraries.

Each import runs in a fresh interpreter, since this test process has long since loaded scipy and friends.
"""

from __future__ import annotations

import json

import pytest

from tests.processes import run

CORE_MODULES = [
    "quatconv",
    "quatconv.errors",
    "quatconv.core.model",
    "quatconv.core.rotations",
    "quatconv.core.interpolate",
    "quatconv.core.motion",
    "quatconv.core.timebase",
    "quatconv.core.basis",
    "quatconv.core.clip_ops",
    "quatconv.core.dropouts",
    "quatconv.core.reduce",
]
HEAVY = ("click", "pygltflib", "trimesh", "scipy", "pandas")
IO_MODULES = ("quatconv.io.csv.reader", "quatconv.io.gltf.writer", "quatconv.cli.main")


def run_python(code: str) -> str:
    done = run(code=code, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.parametrize("module", CORE_MODULES)
def test_core_module_imports_no_heavy_library(module):
    code = f"import {module}, sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    assert run_python(code).strip() == "[]"


def test_the_check_would_see_a_heavy_import():
    # The same probe after importing scipy reports it: an empty list above means something.
    code = f"import scipy, sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    assert run_python(code).strip() == "['scipy']"


def test_import_quatconv_does_not_load_the_io_modules_or_the_cli():
    code = (
        "import json, sys\n"
        "import quatconv\n"
        f"print(json.dumps(sorted(m for m in {IO_MODULES!r} if m in sys.modules)))\n"
        "quatconv.from_euler, quatconv.Track, quatconv.resample_clip  # the core API, loaded on use or not\n"
        f"print(json.dumps(sorted(m for m in {IO_MODULES + HEAVY!r} if m in sys.modules)))\n"
    )
    after_import, after_core_use = (json.loads(line) for line in run_python(code).splitlines())
    assert after_import == []
    assert after_core_use == []


@pytest.mark.parametrize(
    "module",
    [
        "quatconv.io.csv.reader",
        "quatconv.io.gltf.reader",
        "quatconv.io.gltf.writer",
        "quatconv.io.gltf.edit",
        "quatconv.convert.flow",
    ],
)
def test_readers_and_writers_need_numpy_only(module):
    # pygltflib is the tests' independent reader, trimesh is loaded only for --mesh FILE.
    code = f"import {module}, sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    assert run_python(code).strip() == "[]"
