"""The command line still does what tests/golden/manifest.json recorded (tools/golden.py check).

An end-to-end test: it runs a few hundred `python -m quatconv` subprocesses and imports nothing of
quatconv. A difference fails with the harness's diff; a change of behaviour that is meant must be
explained in its commit, which re-records the manifest with `python tools/golden.py record`.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tools" / "golden.py"
MANIFEST = ROOT / "tests" / "golden" / "manifest.json"


@pytest.mark.slow
def test_cli_matches_golden_manifest() -> None:
    proc = subprocess.run(
        [sys.executable, str(GOLDEN), "check", "--manifest", str(MANIFEST)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, (
        f"tools/golden.py check (exit {proc.returncode}):\n{proc.stdout}{proc.stderr}"
    )


def _golden_module(monkeypatch):
    spec = importlib.util.spec_from_file_location("golden", GOLDEN)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "golden", module)  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_a_checkout_on_pythonpath_is_the_code_the_commands_run(tmp_path, monkeypatch) -> None:
    """PYTHONPATH=<another quatconv> with this checkout's interpreter: the commands import that one, and
    the probe, run as they are, sees it too and refuses. It did not: the probe kept PYTHONPATH and the
    commands dropped it, so a worktree's check passed against the installed code it never ran."""
    golden = _golden_module(monkeypatch)
    elsewhere = tmp_path / "elsewhere"
    (elsewhere / "quatconv").mkdir(parents=True)
    (elsewhere / "quatconv" / "__init__.py").write_text("")
    monkeypatch.setenv("PYTHONPATH", str(elsewhere))
    probe = [sys.executable, "-c", "import quatconv, sys; sys.stdout.write(quatconv.__file__)"]
    ran = subprocess.run(
        probe, env=golden.command_env(tmp_path), capture_output=True, text=True, cwd=tmp_path
    )
    assert Path(ran.stdout).parent == elsewhere / "quatconv"
    with pytest.raises(SystemExit, match="does not import quatconv from"):
        golden.check_interpreter(sys.executable)
