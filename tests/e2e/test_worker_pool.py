"""process_pool (the -j pool, convert_many's default) when a worker dies under a task: only that task
fails, with WorkerDied; every other task still runs, in a new pool. Real worker processes, with the tasks
of tests/e2e/pool_tasks.py, some of which end their own worker. Every wait has a timeout, so a pool that
hangs fails the test instead of the suite."""

from __future__ import annotations

import signal
import threading
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import pytest

from quatconv.convert.many import WorkerDied, in_order, lost_message, process_pool
from tests.e2e import pool_tasks

TIMEOUT = 60.0


def outcomes(futures: list[Future[Any]]) -> list[Any]:
    """Each future's result, or its exception's type and message."""
    found: list[Any] = []
    for future in futures:
        error = future.exception(timeout=TIMEOUT)
        found.append(future.result() if error is None else (type(error).__name__, str(error)))
    return found


def test_a_task_that_kills_its_worker_fails_alone_as_in_a_batch():
    """in_order over the pool, as convert_many and the CLI use it: the killed task is a lost job with
    the reason; the others, running or waiting when the pool broke, come back."""
    jobs = list(range(8))
    with process_pool(2) as pool:

        def submit(job: int) -> Future[Any]:
            if job == 3:
                return pool.submit(pool_tasks.kill_own_worker, signal.SIGKILL)
            return pool.submit(pool_tasks.value, job)

        results = list(
            in_order(
                pool,
                submit,
                jobs,
                fail_fast=False,
                failed=lambda result: isinstance(result, str),
                skipped=lambda job: "skipped",
                lost=lambda job, exc: lost_message(f"walk{job}.csv", exc),
            )
        )
    assert results == [0, 1, 2, "walk3.csv: not converted: its worker process was killed (signal 9, SIGKILL)",
                       4, 5, 6, 7]  # fmt: skip


def test_two_killed_workers_and_a_worker_that_exits():
    with process_pool(2) as pool:
        futures = [pool.submit(pool_tasks.value, n) for n in range(3)]
        futures.append(pool.submit(pool_tasks.kill_own_worker, signal.SIGKILL))
        futures += [pool.submit(pool_tasks.value, n) for n in range(4, 6)]
        futures.append(pool.submit(pool_tasks.exit_own_worker, 3))
        futures.append(pool.submit(pool_tasks.kill_own_worker, signal.SIGSEGV))
        futures += [pool.submit(pool_tasks.value, n) for n in range(8, 10)]
        found = outcomes(futures)
    assert found == [
        0, 1, 2, ("WorkerDied", "its worker process was killed (signal 9, SIGKILL)"),
        4, 5, ("WorkerDied", "its worker process exited with code 3"),
        ("WorkerDied", "its worker process was killed (signal 11, SIGSEGV)"), 8, 9,
    ]  # fmt: skip
    assert isinstance(futures[3].exception(), WorkerDied) and futures[3].exception().exitcode == -9


def test_a_task_submitted_after_a_recovery_runs_in_the_new_pool():
    with process_pool(2) as pool:
        killed = pool.submit(pool_tasks.kill_own_worker, signal.SIGKILL)
        with pytest.raises(WorkerDied):
            killed.result(timeout=TIMEOUT)
        assert pool.submit(pool_tasks.value, 42).result(timeout=TIMEOUT) == 42


def test_a_death_no_task_is_told_at_fault_for_runs_each_task_once_more_then_fails_it():
    """An argument that kills the worker as it is unpickled, before the task starts and says so: no task
    can be told at fault, so each is run once more; the one the pool breaks under again fails, with the
    pool's error, instead of breaking pools for ever. The tasks finished before it are not touched."""
    with process_pool(1) as pool:
        before = pool.submit(pool_tasks.value, 1)
        assert before.result(timeout=TIMEOUT) == 1
        deadly = pool.submit(pool_tasks.first, pool_tasks.KillsTheWorkerThatReadsIt())
        found = outcomes([before, deadly])
    assert found[0] == 1
    assert found[1][0] == "BrokenProcessPool"


def test_a_worker_ended_by_a_stop_signal_stops_the_pool_instead_of_recovering():
    """A stop signal (here SIGTERM to one worker; in a batch the whole group gets it) is a stop: the
    tasks not finished fail with BrokenProcessPool and no new pool is started."""
    with process_pool(2) as pool:
        futures = [pool.submit(pool_tasks.kill_own_worker, signal.SIGTERM)]
        futures += [pool.submit(pool_tasks.value, n) for n in range(1, 6)]
        for future in futures:
            future.exception(timeout=TIMEOUT)
        assert pool._generation is None  # nothing was started again
    errors = [future.exception() for future in futures]
    assert isinstance(errors[0], BrokenProcessPool)
    assert sum(isinstance(error, BrokenProcessPool) for error in errors) >= 2  # more than the signalled one


def test_cancel_before_a_worker_takes_it_and_keyword_arguments_refused():
    with process_pool(1) as pool:
        running = pool.submit(pool_tasks.value, 1)
        queued = [pool.submit(pool_tasks.value, n) for n in range(2, 6)]
        assert queued[-1].cancel()
        assert queued[-1].cancelled()
        with pytest.raises(TypeError, match="positional arguments only"):
            pool.submit(pool_tasks.value, number=1)
        assert running.result(timeout=TIMEOUT) == 1
        assert [f.result(timeout=TIMEOUT) for f in queued[:-1]] == [2, 3, 4]
    with pytest.raises(RuntimeError, match="after shutdown"):
        pool.submit(pool_tasks.value, 1)


def test_tasks_cancelled_before_the_pool_breaks_leave_its_manager_thread_working(monkeypatch):
    """Queued tasks cancelled (a stop signal, --fail-fast), then a worker dies: the executor's manager
    thread fails the tasks of the broken pool, and a future cancelled under it made CPython's raise
    InvalidStateError (a traceback on stderr after a SIGTERM to the group, and tasks never settled).
    Here nothing is left to a thread's excepthook, and every task ends as it should."""
    thread_errors: list[BaseException | None] = []
    monkeypatch.setattr(threading, "excepthook", lambda args: thread_errors.append(args.exc_value))
    with process_pool(1) as pool:
        killed = pool.submit(pool_tasks.kill_own_worker_later, 0.5, signal.SIGKILL)
        next_one = pool.submit(pool_tasks.value, 1)
        queued = [pool.submit(pool_tasks.value, n) for n in range(2, 8)]
        assert all(future.cancel() for future in queued)
        found = outcomes([killed, next_one])
    assert found == [("WorkerDied", "its worker process was killed (signal 9, SIGKILL)"), 1]
    assert all(future.cancelled() for future in queued)
    assert thread_errors == []


def test_a_shutdown_that_waits_after_one_that_did_not_joins_the_pools_manager_thread():
    """shutdown(wait=False) then shutdown(wait=True), as a batch does when a report write fails: CPython
    forgets the pool's manager thread at the first, so the second returned with it still closing its
    wake-up pipe, and the interpreter's exit raced it ("Exception ignored ... Bad file descriptor")."""
    from concurrent.futures.process import _ExecutorManagerThread

    pool = process_pool(2)
    futures = [pool.submit(pool_tasks.sleep_then, 0.3, n) for n in range(2)]
    pool.shutdown(wait=False)
    pool.shutdown(wait=True)
    assert outcomes(futures) == [0, 1]
    alive = [t for t in threading.enumerate() if isinstance(t, _ExecutorManagerThread)]
    assert alive == [], "the pool's manager thread outlived shutdown(wait=True)"
