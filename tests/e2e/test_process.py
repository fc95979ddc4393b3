"""Behaviour that only a real process shows: signals, start-up imports, stdin that never ends, I/O faults.

Signals are sent to real subprocesses. A child inherits an ignored SIGINT from a shell that started the
test run in the background (and Python then leaves Ctrl-C ignored, as it should), so the children here
get SIGINT's default disposition back before they start.
"""

from __future__ import annotations

import os
import resource
import shlex
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from tests.paths import FIXTURES
from tests.processes import QUATCONV, run, run_process


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _started_waiting_on_stdin(tmp_path: Path) -> subprocess.Popen:
    proc = subprocess.Popen(
        [*QUATCONV, "convert", "-", "-o", str(tmp_path / "out.glb")],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_default_sigint,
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
from quatconv.cli.main import main
sys.argv = ["quatconv", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
print(sorted(m for m in ("numpy", "pygltflib", "trimesh", "scipy", "pandas") if m in sys.modules), file=sys.stderr)
"""


def _loaded_modules(*args: str) -> str:
    proc = run(*args, code=_IMPORTS)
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


# Interrupts during a write, full disks, closed pipes ----------------------------------------------------

LARGE_ROWS = 1_000_000


@pytest.fixture(scope="module")
def large_csv(tmp_path_factory) -> Path:
    """A 1,000,000-row quaternion CSV that resampled at 2000 fps makes a GLB of about 30 MB: its write
    takes long enough to be caught in the middle."""
    folder = tmp_path_factory.mktemp("large")
    t = np.arange(LARGE_ROWS) / 1000.0
    half = np.radians(t * 90.0) / 2
    table = np.column_stack([t, np.zeros_like(t), np.sin(half), np.zeros_like(t), np.cos(half)])
    path = folder / "large.csv"
    np.savetxt(path, table, fmt="%.6f", delimiter=",", header="time,qx,qy,qz,qw", comments="")
    return path


def _temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_the_write_leaves_no_output_and_no_temporary(tmp_path, large_csv, sig, code):
    out = tmp_path / "big.glb"
    proc = subprocess.Popen(
        [*QUATCONV, "convert", str(large_csv), "-o", str(out), "--fps", "2000", "--max-step", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_default_sigint,
    )
    deadline = time.monotonic() + 120
    while not _temporaries(tmp_path) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.002)
    assert _temporaries(tmp_path), "the temporary output file never appeared"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err.decode()
    assert b"Traceback" not in err
    assert list(tmp_path.iterdir()) == [], "an output or a temporary file was left behind"


def _file_size_limit(limit: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_full_disk_is_exit_5_with_the_os_error_and_no_partial_output(tmp_path, large_csv):
    """RLIMIT_FSIZE makes a write past 1 MB fail with EFBIG, as a full disk fails with ENOSPC (Python
    ignores SIGXFSZ, so the write returns the error rather than killing the process)."""
    out = tmp_path / "big.glb"
    run(
        "convert",
        FIXTURES / "door_euler.csv",
        "-o",
        out,
        "--euler",
        "XYZ",
        "--degrees",
        check=True,
        text=False,
    )
    existing = out.read_bytes()  # an earlier good build output
    proc = run(
        "convert", large_csv, "-o", out, "--fps", "2000", "--max-step", "0", timeout=120,
        preexec_fn=_file_size_limit(1_000_000),
    )  # fmt: skip
    assert proc.returncode == 5, proc.stderr
    error = proc.stderr.splitlines()[-1]
    assert error.startswith(f"Error: {out}: cannot write: ") and os.strerror(27) in error, error
    assert "Traceback" not in proc.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["big.glb"], "a temporary file was left behind"
    assert out.read_bytes() == existing


def test_stdout_on_a_full_device_is_exit_5_with_the_os_error():
    with open("/dev/full", "wb") as full:
        proc = run(
            "convert",
            FIXTURES / "door_euler.csv",
            "-o",
            "-",
            "--euler",
            "XYZ",
            "--degrees",
            stdout=full,
            timeout=60,
        )
    assert proc.returncode == 5, proc.stderr
    assert proc.stderr.splitlines()[-1] == f"Error: -: cannot write to stdout: {os.strerror(28)}"


def test_closed_pipe_in_a_shell_pipeline_exits_quietly(large_csv):
    """`quatconv ... -o - | head -c 10`: head takes 10 bytes and leaves; quatconv says nothing, exit 141."""
    command = " ".join(shlex.quote(a) for a in [*QUATCONV, "convert", str(large_csv), "-o", "-", "-q"])
    proc = run_process(
        ["bash", "-c", f'{command} | head -c 10; echo "status ${{PIPESTATUS[0]}}" >&2'],
        text=False,
        timeout=120,
    )
    assert proc.stdout == b"glTF\x02\x00\x00\x00" + proc.stdout[8:10] and len(proc.stdout) == 10
    assert proc.stderr.decode() == "status 141\n"
