"""Which reduction walk quatconv chooses at import (QUATCONV_WALK, a missing compiled module), in fresh
interpreters; tests/unit/core/test_walk_backends.py compares the two walks function by function."""

from __future__ import annotations

import subprocess
import sys

import pytest

from quatconv.core import walk_backend as _walk_backend

# ----------------------------------------------------------------------------------------------------
# The choice of backend


def run_python(code: str, walk: str | None, hide_c: bool = False) -> subprocess.CompletedProcess[str]:
    """code in a fresh interpreter, with QUATCONV_WALK=walk (None: unset) and, with hide_c, as if the C
    module had not been built (an import of quatconv.core._walk fails)."""
    import os

    env = {k: v for k, v in os.environ.items() if k != _walk_backend.ENV_VAR}
    if walk is not None:
        env[_walk_backend.ENV_VAR] = walk
    prefix = "import sys; sys.modules['quatconv.core._walk'] = None\n" if hide_c else ""
    return subprocess.run(
        [sys.executable, "-c", prefix + code], capture_output=True, text=True, env=env, check=False
    )


BACKEND = "from quatconv.core import reduce; print(reduce.WALK_BACKEND, reduce._walk.__name__)"


@pytest.mark.parametrize(
    ("walk", "hide_c", "expected"),
    [
        (None, False, "c quatconv.core._walk"),
        ("", False, "c quatconv.core._walk"),
        ("numpy", False, "numpy quatconv.core._walk_numpy"),
        ("c", False, "c quatconv.core._walk"),
        (None, True, "numpy quatconv.core._walk_numpy"),
        ("numpy", True, "numpy quatconv.core._walk_numpy"),
    ],
)
def test_the_backend_chosen_at_import(walk, hide_c, expected):
    result = run_python(BACKEND, walk, hide_c)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == expected


def test_forcing_a_missing_or_unknown_backend_says_so():
    result = run_python(BACKEND, "c", hide_c=True)
    assert result.returncode != 0
    assert (
        "WalkBackendError: QUATCONV_WALK=c: the compiled walk (quatconv/core/_walk.c) is not built"
        in result.stderr
    )
    result = run_python(
        "from quatconv.core import walk_backend as b\n"
        "try:\n    b.load('c')\nexcept ImportError as exc:\n    print('ImportError', type(exc).__name__)",
        "numpy",
        hide_c=True,
    )
    assert result.stdout.strip() == "ImportError WalkBackendError"
    result = run_python(BACKEND, "fortran")
    assert "QUATCONV_WALK='fortran': the walk is 'c' or 'numpy'" in result.stderr


def test_the_cli_without_the_compiled_walk(tmp_path, fixtures_dir):
    # No C module: convert --max-error works on the numpy walk; QUATCONV_WALK=c is an error, exit 2.
    convert = (
        "import sys\nfrom quatconv.cli.main import main\n"
        f"sys.argv = ['quatconv', 'convert', {str(fixtures_dir / 'arm_quat.csv')!r}, '-o', "
        f"{str(tmp_path / 'x.glb')!r}, '--max-error', '0.05']\nmain()"
    )
    result = run_python(convert, None, hide_c=True)
    assert result.returncode == 0, result.stderr
    assert "reduction (0.05 deg rotation)" in result.stderr
    result = run_python(convert, "c", hide_c=True)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith("Error: QUATCONV_WALK=c: the compiled walk")


@pytest.mark.parametrize(
    ("walk", "hide_c", "expected"), [(None, False, "c"), (None, True, "numpy"), ("numpy", False, "numpy")]
)
def test_version_names_the_walk_in_use(walk, hide_c, expected):
    version = "import sys\nfrom quatconv.cli.main import main\nsys.argv = ['quatconv', '--version']\nmain()"
    result = run_python(version, walk, hide_c)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"quatconv 0.1.0 (reduction walk: {expected})"
