"""quatconv.core.timebase in a fresh interpreter: importing it loads no heavy library."""

from __future__ import annotations

from tests.processes import run


def test_timebase_is_core_and_loads_no_heavy_library():
    code = (
        "import sys, quatconv.core.timebase\n"
        "print(sorted(m for m in ('click', 'pygltflib', 'trimesh', 'scipy', 'pandas', 'quatconv.io.csv.reader')"
        " if m in sys.modules))"
    )
    done = run(code=code, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
