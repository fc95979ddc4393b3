"""The command line still does what tests/golden/manifest.json recorded (tools/golden.py check).

An end-to-end test: it runs a few hundred `python -m quatconv` subprocesses and imports nothing of
quatconv. A difference fails with the harness's diff; a change of behaviour that is meant must be
explained in its commit, which re-records the manifest with `python tools/golden.py record`.
"""

from __future__ import annotations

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
