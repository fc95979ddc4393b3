"""A real dask.distributed cluster for the e2e tier: a `dask scheduler` and `dask worker` processes on
127.0.0.1, started and stopped by the tests (tests/e2e/test_dask.py), so a worker can be killed.

Each worker is a process of its own (--no-nanny: killed, it stays dead, as a lost machine does) with one
thread, runs in a folder of its own (so a relative path or /proc/self/cwd names another place there than
in the test), and preloads tests/dask_stall.py (a write that stops half-way, on request).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.paths import TESTS

STALL_PRELOAD = TESTS / "dask_stall.py"
DASK_HELP = "dask.distributed is not installed: `make test` installs it (pip install -e '.[dask]')"


def require_distributed():
    """The distributed module; without it the test fails at set-up, never skips (as the e2e tier does
    for Node)."""
    try:
        import distributed
    except ImportError:
        pytest.fail(DASK_HELP, pytrace=False)
    return distributed


class Cluster:
    """A scheduler and `workers` worker processes; address is where clients connect."""

    def __init__(self, root: Path, workers: int = 2, timeout: float = 60.0):
        self.root = root
        self.timeout = timeout
        self.logs = root / "logs"
        self.logs.mkdir(parents=True)
        self.scheduler_file = root / "scheduler.json"
        self.workers: dict[int, subprocess.Popen] = {}
        self._names = 0
        self.scheduler = self._start(
            "scheduler",
            ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
            root,
        )
        deadline = time.monotonic() + timeout
        while not self.scheduler_file.exists():
            if self.scheduler.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"the dask scheduler did not start:\n{self.log('scheduler')}")
            time.sleep(0.05)
        time.sleep(0.05)  # the file is written whole once it exists, but give its write a moment
        self.address = json.loads(self.scheduler_file.read_text())["address"]
        for _ in range(workers):
            self.add_worker()
        self.wait_for_workers(workers)

    def _start(self, name: str, args: list[str], cwd: Path) -> subprocess.Popen:
        scheduler_file = ["--scheduler-file", str(self.scheduler_file)]
        with open(self.logs / f"{name}.log", "w") as log:
            return subprocess.Popen(
                [sys.executable, "-m", "dask", *args, *scheduler_file],
                cwd=cwd,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
            )

    def add_worker(self) -> int:
        """Start one more worker (in its own folder); returns its pid."""
        self._names += 1
        name = f"worker{self._names}"
        folder = self.root / name
        folder.mkdir()
        proc = self._start(
            name,
            ["worker", "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", name]
            + ["--local-directory", str(folder / "scratch"), "--preload", str(STALL_PRELOAD)],
            folder,
        )
        self.workers[proc.pid] = proc
        return proc.pid

    def alive(self) -> int:
        return sum(proc.poll() is None for proc in self.workers.values())

    def wait_for_workers(self, count: int) -> None:
        """Until the scheduler has `count` workers (asked through the dask CLI's own client)."""
        distributed = require_distributed()
        with distributed.Client(self.address, timeout=self.timeout, set_as_default=False) as client:
            client.wait_for_workers(count, timeout=self.timeout)

    def kill(self, pid: int) -> None:
        """SIGKILL one worker: no clean-up, no goodbye to the scheduler, as when a machine is lost."""
        assert pid in self.workers, f"{pid} is not a worker of this cluster"
        os.kill(pid, signal.SIGKILL)
        self.workers[pid].wait(timeout=10)

    def keep_workers(self, count: int) -> None:
        """Replace killed workers until `count` are alive again."""
        while self.alive() < count:
            self.add_worker()
        self.wait_for_workers(count)

    def log(self, name: str) -> str:
        path = self.logs / f"{name}.log"
        return path.read_text() if path.exists() else ""

    def close(self) -> None:
        for proc in [*self.workers.values(), self.scheduler]:
            if proc.poll() is None:
                proc.terminate()
        for proc in [*self.workers.values(), self.scheduler]:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
