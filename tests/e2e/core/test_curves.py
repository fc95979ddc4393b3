"""quatconv.core.health and quatconv.core.curves in a fresh interpreter: they load no CLI, I/O or plotting."""

from __future__ import annotations

import json

import pytest

from tests.processes import run


@pytest.mark.parametrize("module", ["quatconv.core.health", "quatconv.core.curves"])
def test_core_module_loads_no_cli_io_or_plotting(module):
    code = (
        f"import {module}, sys, json; "
        "print(json.dumps(sorted(m for m in ('click', 'matplotlib', 'scipy', 'quatconv.io.csv.reader', "
        "'quatconv.io.gltf.reader', 'quatconv.cli.main') if m in sys.modules)))"
    )
    done = run(code=code, timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == []
