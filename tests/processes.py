"""Run the real quatconv CLI in a child process and measure it: exit code, output, peak memory, CPU time.

Peak memory is the child's own (ru_maxrss from os.wait4), not the test process's. An address-space limit
(RLIMIT_AS) is set in the child as a safety net, so a reader that believed a hostile count fails there
with MemoryError instead of swapping the machine; the measured peak is what the tests bound.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

QUATCONV = [sys.executable, "-m", "quatconv"]
ADDRESS_SPACE = 2 * 1024**3


@dataclass
class Finished:
    returncode: int
    stdout: bytes
    stderr: str
    peak_rss_mb: float
    cpu_seconds: float
    wall_seconds: float
    timed_out: bool


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_quatconv(
    args: list[str], *, cwd: Path | None = None, stdin: bytes | None = None, timeout: float = 60.0
) -> Finished:
    """`python -m quatconv ARGS` with a timeout (the child is killed then, and timed_out is True)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err, tempfile.TemporaryFile() as inp:
        if stdin is not None:
            inp.write(stdin)
            inp.seek(0)
        start = time.monotonic()
        proc = subprocess.Popen(
            [*QUATCONV, *(str(a) for a in args)],
            cwd=cwd,
            stdin=inp if stdin is not None else subprocess.DEVNULL,
            stdout=out,
            stderr=err,
            preexec_fn=_limits,
            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
        )
        killed = threading.Event()

        def kill() -> None:
            killed.set()
            proc.kill()

        timer = threading.Timer(timeout, kill)
        timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            timer.cancel()
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait again
        wall = time.monotonic() - start
        out.seek(0)
        err.seek(0)
        return Finished(
            returncode=proc.returncode,
            stdout=out.read(),
            stderr=err.read().decode("utf-8", "replace"),
            peak_rss_mb=usage.ru_maxrss / 1024,  # Linux reports kilobytes
            cpu_seconds=usage.ru_utime + usage.ru_stime,
            wall_seconds=wall,
            timed_out=killed.is_set(),
        )
