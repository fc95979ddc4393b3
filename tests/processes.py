"""The e2e tier's one way to start a child process: run() and run_process() to the end with the output
captured, and run_quatconv() measured (exit code, output, peak memory, CPU time).

run_quatconv's peak memory is the child's own (ru_maxrss from os.wait4, through a small launcher), not
the test process's. An address-space limit (RLIMIT_AS) is set for the child as a safety net, so a reader
that believed a hostile count fails there with MemoryError instead of swapping the machine; the measured
peak is what the tests bound.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO

QUATCONV = [sys.executable, "-m", "quatconv"]
ADDRESS_SPACE = 2 * 1024**3


def run_process(
    command: list[str | Path],
    *,
    cwd: Path | str | None = None,
    stdin: bytes | str | None = None,
    env: dict[str, str] | None = None,
    text: bool = True,
    timeout: float | None = 300.0,
    check: bool = False,
    stdout: IO | None = None,
    preexec_fn: Callable[[], None] | None = None,
) -> subprocess.CompletedProcess:
    """command in a child process, to the end; stdout and stderr captured (stdout=FILE sends stdout there).

    stdin: fed to the child (str with text, bytes without); None leaves it this process's. env: the
    child's whole environment (None: this one's). text: decode the output (and encode stdin) as text.
    timeout raises subprocess.TimeoutExpired; check=True raises CalledProcessError on a non-zero exit.
    preexec_fn runs in the child before it starts the command (resource limits, signal dispositions).
    """
    return subprocess.run(
        [str(part) for part in command],
        cwd=cwd,
        input=stdin,
        env=env,
        text=text,
        timeout=timeout,
        check=check,
        stdout=subprocess.PIPE if stdout is None else stdout,
        stderr=subprocess.PIPE,
        preexec_fn=preexec_fn,
    )


def run(*args: object, code: str | None = None, **options) -> subprocess.CompletedProcess:
    """`python -m quatconv ARGS` in a child process (see run_process for the options). With code,
    `python -c CODE ARGS` instead: a script standing in for quatconv's entry point, or any probe."""
    command = [sys.executable, "-c", code] if code is not None else QUATCONV
    return run_process([*command, *(str(a) for a in args)], **options)


@dataclass
class Finished:
    returncode: int
    stdout: bytes
    stderr: str
    peak_rss_mb: float
    cpu_seconds: float
    wall_seconds: float
    timed_out: bool


# A small launcher between the test and quatconv: on Linux a child created by fork (or vfork, or
# posix_spawn) starts with its parent's peak RSS, which survives exec, so measured straight from pytest
# (hundreds of MB late in a run) every child would report at least that. `python -S` with the standard
# library only passes on a few MB; it sets the limits, runs quatconv, and reports what wait4 says.
LAUNCHER = """
import os, resource, signal, subprocess, sys
report, limit, cmd = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
signal.signal(signal.SIGINT, signal.SIG_DFL)
proc = subprocess.Popen(cmd)
_, status, usage = os.wait4(proc.pid, 0)
proc.returncode = os.waitstatus_to_exitcode(status)
with open(report, "w") as out:
    out.write(f"{proc.returncode} {usage.ru_maxrss} {usage.ru_utime + usage.ru_stime}")
"""


def run_quatconv(
    args: list[str], *, cwd: Path | None = None, stdin: bytes | None = None, timeout: float = 60.0
) -> Finished:
    """`python -m quatconv ARGS` with a timeout (the child is killed then, and timed_out is True)."""
    with (
        tempfile.TemporaryFile() as out,
        tempfile.TemporaryFile() as err,
        tempfile.TemporaryFile() as inp,
        tempfile.NamedTemporaryFile("r") as report,
    ):
        if stdin is not None:
            inp.write(stdin)
            inp.seek(0)
        start = time.monotonic()
        proc = subprocess.Popen(
            [sys.executable, "-S", "-c", LAUNCHER, report.name, str(ADDRESS_SPACE), *QUATCONV]
            + [str(a) for a in args],
            cwd=cwd,
            stdin=inp if stdin is not None else subprocess.DEVNULL,
            stdout=out,
            stderr=err,
            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
            start_new_session=True,  # its own process group, so a timeout stops quatconv too
        )
        try:
            proc.wait(timeout=timeout)
            timed_out = False
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            timed_out = True
        wall = time.monotonic() - start
        fields = report.read().split()
        out.seek(0)
        err.seek(0)
        return Finished(
            returncode=int(fields[0]) if fields else proc.returncode,
            stdout=out.read(),
            stderr=err.read().decode("utf-8", "replace"),
            peak_rss_mb=int(fields[1]) / 1024 if fields else 0.0,  # Linux reports kilobytes
            cpu_seconds=float(fields[2]) if fields else 0.0,
            wall_seconds=wall,
            timed_out=timed_out,
        )
