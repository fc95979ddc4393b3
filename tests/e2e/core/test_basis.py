"""quatconv.core.basis in a fresh interpreter: importing it loads no heavy library."""

from __future__ import annotations

import json

from tests.processes import run


def test_frames_is_core_and_loads_no_heavy_library():
    heavy = ("click", "pygltflib", "trimesh", "scipy", "pandas")
    code = f"import json, sys, quatconv.core.basis; print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))"
    done = run(code=code, timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == []
