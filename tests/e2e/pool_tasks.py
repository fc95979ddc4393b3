"""Tasks for the process-pool tests of tests/e2e/test_faults.py: module level, so a worker process finds
them by name. Some end the worker that runs them, as the OOM killer or a crash in native code would."""

from __future__ import annotations

import os
import signal
import time
from typing import Any

PAUSE = 0.05
"""Long enough that the other worker is busy with a task when one is killed."""


def value(number: int) -> int:
    time.sleep(PAUSE)
    return number


def sleep_then(seconds: float, number: int) -> int:
    """number, after a while: a task still running when the pool is told to shut down."""
    time.sleep(seconds)
    return number


def kill_own_worker(sig: int) -> int:
    time.sleep(PAUSE)
    os.kill(os.getpid(), sig)
    time.sleep(60)  # a caught signal (SIGTERM: the worker's handler) ends the worker from here
    return -1


def kill_own_worker_later(delay: float, sig: int) -> int:
    """kill_own_worker after delay seconds: time for the test to cancel the tasks queued behind it."""
    time.sleep(delay)
    return kill_own_worker(sig)


def exit_own_worker(code: int) -> int:
    time.sleep(PAUSE)
    os._exit(code)


def _die_on_arrival() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


class KillsTheWorkerThatReadsIt:
    """An argument whose unpickling kills the worker: it dies before its task starts (or says so)."""

    def __reduce__(self) -> tuple[Any, ...]:
        return (_die_on_arrival, ())


def first(argument: Any) -> Any:
    return argument
