"""Behaviour that only a real process shows: signals, start-up imports, stdin that never ends."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"
QUATCONV = [sys.executable, "-m", "quatconv"]


def _started_waiting_on_stdin(tmp_path: Path) -> subprocess.Popen:
    proc = subprocess.Popen(
        [*QUATCONV, "convert", "-", "-o", str(tmp_path / "out.glb")],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdin is not None
    proc.stdin.write(b"time,qx,qy,qz,qw\n0,0,0,0,1\n")
    proc.stdin.flush()
    time.sleep(1.0)  # let it start and block reading the rest of stdin
    assert proc.poll() is None
    return proc


@pytest.mark.parametrize(
    ("sig", "code", "message"), [(signal.SIGTERM, 143, ""), (signal.SIGINT, 130, "interrupted")]
)
def test_signal_stops_cleanly_with_nothing_written(tmp_path, sig, code, message):
    proc = _started_waiting_on_stdin(tmp_path)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == code, err
    assert out == b"" and b"Traceback" not in err
    assert message.encode() in err
    assert list(tmp_path.iterdir()) == []


_IMPORTS = """
import sys
from quatconv.cli import main
sys.argv = ["quatconv", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
print(sorted(m for m in ("numpy", "pygltflib", "trimesh", "scipy", "pandas") if m in sys.modules), file=sys.stderr)
"""


def _loaded_modules(*args: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-c", _IMPORTS, *args], capture_output=True, text=True, check=False
    )
    return proc.stderr.strip().splitlines()[-1]


def test_help_loads_nothing_heavy():
    assert _loaded_modules("--help") == "[]"
    assert _loaded_modules("convert", "--help") == "[]"


def test_small_conversion_loads_numpy_only(tmp_path):
    loaded = _loaded_modules(
        "convert",
        str(FIXTURES / "door_euler.csv"),
        "-o",
        str(tmp_path / "d.glb"),
        "--euler",
        "XYZ",
        "--degrees",
    )
    assert loaded == "['numpy']"
