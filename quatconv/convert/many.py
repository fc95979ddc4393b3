"""Many conversions at once: convert_file mapped over (input, output) pairs with any Executor.

The unit of work is convert_file itself: a pure function of its input (and the files that input
refers to) and its options, writing only its output, atomically. The options (frozen dataclasses), the
job (two strings) and the result (plain dataclasses) pickle, so the same call runs in threads, in
worker processes, or on a cluster (dask.distributed's Client.get_executor(), docs/scale.md).

`in_order` is the scheduling both convert_many and the CLI's batches use: submit everything, yield in
input order, turn a lost task into a failed result of its own, and with fail_fast cancel what is left
after the first failure.
"""

from __future__ import annotations

import heapq
import itertools
import os
import signal
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, TypeVar

from quatconv.convert.report import ConvertReport
from quatconv.errors import QuatconvError
from quatconv.options import ConvertOptions
from quatconv.system import STOP_REQUESTED

Job = TypeVar("Job")
Result = TypeVar("Result")


@dataclass
class ConvertResult:
    """One file of convert_many: its report, or the exit code and one-line message of its failure.

    exit_code is the one `quatconv convert` exits with for this file (0: converted; docs/errors.md);
    error is the message the CLI prints after "Error: " ("walk.csv:14: ..."). read_line and warnings
    are what the CLI prints before it: the "read as" line once the input was read, and every
    (code, message) given to on_warning, also those emitted before a failure. skipped: never run,
    because an earlier file failed with fail_fast.

    Attributes
    ----------
    input, output : str
        The job, as given.
    exit_code : int
        0 when converted; else the code of the failure (2 usage, 3 bad data, 5 output, 1 a lost worker).
    error : str
        The one-line message of a failure ("" when converted).
    report : ConvertReport or None
        The report of a conversion; None for a failure or a skipped file.
    read_line, warnings
        What the CLI prints before the summary: the "read as" line and every (code, message) warning.
    skipped : bool
        Never run, because an earlier file failed with fail_fast.

    Examples
    --------
    >>> result = ConvertResult("walk.csv", "walk.glb", exit_code=3, error="walk.csv:2: expected a number")
    >>> result.ok, result.exit_code
    (False, 3)
    """

    input: str
    output: str
    exit_code: int = 0
    error: str = ""
    report: ConvertReport | None = None
    read_line: str = ""
    warnings: list[tuple[str, str]] = field(default_factory=list)
    skipped: bool = False

    @property
    def ok(self) -> bool:
        """Converted: a report and exit code 0."""
        return self.exit_code == 0 and not self.skipped


def convert_one(input: str, output: str, options: ConvertOptions | None = None) -> ConvertResult:
    """convert_file for one job of convert_many: never raises for a file, the failure is in the result.

    Module level, so every executor (threads, processes, a Dask cluster) finds it by name.
    """
    from quatconv.convert.flow import convert_file

    result = ConvertResult(input, output)

    def on_read(line: str) -> None:
        result.read_line = line

    try:
        result.report = convert_file(
            input, output, options, lambda code, message: result.warnings.append((code, message)), on_read
        )
    except QuatconvError as exc:
        result.exit_code, result.error = exc.exit_code, str(exc)
    except Exception as exc:  # a bug in quatconv: one file's, the others go on (exit 1, as the CLI)
        from quatconv import __version__

        result.exit_code = 1
        result.error = f"internal error (a bug in quatconv {__version__}, please report it): {exc!r}"
    return result


def convert_many(
    jobs: Iterable[tuple[str, str]],
    options: ConvertOptions | None = None,
    executor: Executor | None = None,
    *,
    fail_fast: bool = False,
) -> Iterator[ConvertResult]:
    """Convert each (input, output) pair with convert_file, and yield a ConvertResult per pair in input
    order, whichever finishes first.

    executor: any concurrent.futures.Executor (a ThreadPoolExecutor, a ProcessPoolExecutor, a Dask
    Client's get_executor()); it is used, not shut down. Default: a pool of worker processes, one per
    usable CPU, as `quatconv convert -j 0` uses, shut down at the end. A failed file is a result with
    its exit code and message; the other files go on, unless fail_fast: then the files after the first
    failure (in input order) that have not started are cancelled and yielded as skipped. In the default
    pool a worker killed outright (the OOM killer) fails only its own file, with exit code 1.

    Every job is submitted on the first next(); closing the iterator early cancels what has not run.

    Parameters
    ----------
    jobs : iterable of (str, str)
        (input, output) pairs, as convert_file takes them.
    options : ConvertOptions, optional
        The same options for every file (frozen and picklable, so they travel to any worker).
    executor : concurrent.futures.Executor, optional
        Where the files run; default: a process pool of one worker per usable CPU.
    fail_fast : bool
        Stop at the first failure (in input order); later files not started are skipped.

    Returns
    -------
    iterator of ConvertResult
        One per job, in input order.

    Examples
    --------
    >>> import tempfile, os
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> out = tempfile.mkdtemp()
    >>> jobs = [("fixtures/arm_quat.csv", os.path.join(out, "arm.glb")), ("missing.csv", os.path.join(out, "m.glb"))]
    >>> with ThreadPoolExecutor(2) as pool:
    ...     [(r.ok, r.exit_code) for r in convert_many(jobs, executor=pool)]
    [(True, 0), (False, 3)]
    """
    pairs = [(str(i), str(o)) for i, o in jobs]
    if executor is not None:
        yield from _convert_in_order(executor, pairs, options, fail_fast)
        return
    from quatconv.io.atomic import remove_stale_temporaries
    from quatconv.system import usable_cpus

    try:
        with process_pool(min(usable_cpus(), max(len(pairs), 1))) as pool:
            yield from _convert_in_order(pool, pairs, options, fail_fast)
    finally:
        remove_stale_temporaries(output for _, output in pairs)  # a killed worker's, once all have ended


def _convert_in_order(
    executor: Executor, pairs: Sequence[tuple[str, str]], options: ConvertOptions | None, fail_fast: bool
) -> Iterator[ConvertResult]:
    yield from in_order(
        executor,
        lambda pair: executor.submit(convert_one, pair[0], pair[1], options),
        pairs,
        fail_fast=fail_fast,
        failed=lambda result: result.exit_code != 0,
        skipped=lambda pair: ConvertResult(pair[0], pair[1], skipped=True),
        lost=lambda pair, exc: ConvertResult(pair[0], pair[1], 1, lost_message(pair[0], exc)),
    )


def lost_message(input: str, exc: BaseException) -> str:
    """The message of a job whose task failed outside quatconv (its worker died, the pool broke)."""
    if isinstance(exc, WorkerDied):
        return f"{input}: not converted: {exc}"
    return f"{input}: not converted: the task failed in the executor: {type(exc).__name__}: {exc}"


class WorkerDied(Exception):
    """A task of process_pool whose worker process died while running it: killed outright (SIGKILL, the
    OOM killer), or ended by a crash in native code. The pool's other tasks went on in new workers.

    >>> str(WorkerDied(-9)), str(WorkerDied(3))
    ('its worker process was killed (signal 9, SIGKILL)', 'its worker process exited with code 3')
    """

    def __init__(self, exitcode: int):
        super().__init__(_death(exitcode))
        self.exitcode = exitcode


def _death(exitcode: int) -> str:
    if exitcode >= 0:
        return f"its worker process exited with code {exitcode}"
    try:
        name = signal.Signals(-exitcode).name
    except ValueError:
        return f"its worker process was killed (signal {-exitcode})"
    return f"its worker process was killed (signal {-exitcode}, {name})"


def in_order(
    executor: Executor | None,
    submit: Callable[[Job], Future[Result]],
    jobs: Sequence[Job],
    *,
    fail_fast: bool,
    failed: Callable[[Result], bool],
    skipped: Callable[[Job], Result],
    lost: Callable[[Job, BaseException], Result],
    run_here: Callable[[Job], Result] | None = None,
) -> Iterator[Result]:
    """Each job's result in input order: submit(job) for every job at once, then wait for each in turn.

    A task that raises (its worker was killed: WorkerDied; an executor lost it) becomes lost(job, exc),
    so it stops nothing else. With fail_fast, the first failed result stops the rest: a job whose future can still be
    cancelled is yielded as skipped(job); one already running is waited for and yielded as it is. With
    executor None, run_here(job) runs each job in this process, one after the other.
    """
    if executor is None:
        assert run_here is not None
        for index, job in enumerate(jobs):
            result = run_here(job)
            yield result
            if fail_fast and failed(result):
                yield from (skipped(j) for j in jobs[index + 1 :])
                return
        return
    futures = [submit(job) for job in jobs]
    try:
        for index, (job, future) in enumerate(zip(jobs, futures, strict=True)):
            result = _result(job, future, lost)
            yield result
            if fail_fast and failed(result):
                for j, f in zip(jobs[index + 1 :], futures[index + 1 :], strict=True):
                    yield skipped(j) if f.cancel() else _result(j, f, lost)
                return
    finally:
        # An early close (the caller stopped iterating, Ctrl-C): what has not started never runs.
        for future in futures:
            future.cancel()


def _result(job: Job, future: Future[Result], lost: Callable[[Job, BaseException], Result]) -> Result:
    try:
        return future.result()
    except Exception as exc:
        return lost(job, exc)


_task_running = False
"""In a worker: whether a task is running (a stop signal then unwinds it) or the worker waits for one."""
_starts: Any = None
"""In a worker: the write end of the pipe on which it says which task it starts (_Generation)."""


class _Stopped(BaseException):
    """A stop signal in a worker's task. Not an Exception, so no handler in a conversion keeps it from
    unwinding the task (which removes its temporary files: io/atomic.py) up to _run_task."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _on_stop_signal(signum: int, frame: object) -> None:
    if _task_running:
        raise _Stopped(signum)
    os._exit(128 + signum)  # between tasks there is nothing to remove


def _start_worker(starts: Any) -> None:
    """The workers' initializer: a stop signal ends the worker promptly, its temporary files removed;
    each task's start is told on starts.

    The parent gets the same signal from the group and stops the batch; a worker that finished its file
    first would only delay the exit, and one that waited for a next task would start it."""
    global _starts
    from quatconv.system import STOP_SIGNALS

    _starts = starts
    for sig in STOP_SIGNALS:
        signal.signal(sig, _on_stop_signal)


def _run_task(task_id: int, fn: Callable[..., Result], *args: Any) -> Result:
    """A task in a worker of process_pool, told as started first (if this worker is killed outright, the
    parent knows whose task it was running); a stop signal ends the worker with 128 + N once the task
    has unwound (the pool is broken then, and the parent, stopped by the same signal, is going)."""
    global _task_running
    if _starts is not None:
        try:
            # One write of a few bytes to a pipe, with no lock: a worker killed at any moment leaves
            # neither half a message nor a lock the others would wait for.
            _starts.send((task_id, os.getpid()))
        except OSError:
            pass  # the parent is gone: nobody is left to tell
    _task_running = True
    try:
        return fn(*args)
    except _Stopped as stop:
        os._exit(128 + stop.signum)
    finally:
        _task_running = False


STOP_GRACE_S = 0.5
"""How long a pool that broke with no worker seen dead waits for this process's own stop signal."""


def _is_stop(exitcode: int) -> bool:
    """Whether a worker's exit code is that of a stop signal (the batch is being stopped)."""
    from quatconv.system import STOP_SIGNALS

    return any(exitcode in (128 + sig, -sig) for sig in STOP_SIGNALS)


class _Generation:
    """One ProcessPoolExecutor of a _RecoveringPool, with the pipe on which its workers tell the tasks
    they start, read here by a thread of its own (so the pipe never fills)."""

    def __init__(self, context: Any, workers: int):
        self._reader, self._writer = context.Pipe(duplex=False)
        self.pool = ProcessPoolExecutor(
            workers, mp_context=context, initializer=_start_worker, initargs=(self._writer,)
        )
        self.processes: dict[int, Any] = {}  # every worker it started, by pid (kept after they end)
        self.last_started: dict[int, int] = {}  # a worker's pid: the id of the task it started last
        self.died_first: dict[int, int] | None = None  # the workers dead before the pool stopped any
        self.broken = False
        self._manager: threading.Thread | None = None  # the pool's manager thread, kept by release()
        self._thread = threading.Thread(target=self._read, name="quatconv-task-starts", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        while True:
            try:
                message = self._reader.recv()
            except (EOFError, OSError):
                return
            if message is None:
                return
            task_id, pid = message
            self.last_started[pid] = task_id

    def note_workers(self) -> None:
        """Remember the pool's workers (it forgets them when it shuts down; they start on submit)."""
        self.processes.update(getattr(self.pool, "_processes", None) or {})

    def dead_workers(self) -> dict[int, int]:
        """The exit codes of the workers that have ended, by pid."""
        codes = {pid: process.exitcode for pid, process in self.processes.items()}
        return {pid: code for pid, code in codes.items() if code is not None}

    def stop_workers(self) -> None:
        """SIGTERM every worker, so each removes its temporary files and ends now: when only the parent
        was signalled (kill PID, `docker stop`), the workers would otherwise finish their files first."""
        self.note_workers()
        for process in list(self.processes.values()):
            if process.is_alive():
                process.terminate()

    def release(self) -> None:
        """The pool's shutdown(wait=False): it ends once its tasks have. CPython then forgets the pool's
        manager thread, so a later shutdown(wait=True) would not wait for it, and at exit its
        `_python_exit` would race the thread closing its wake-up pipe (an "Exception ignored ... Bad file
        descriptor" traceback after a quiet exit 141): ended() joins it."""
        self._manager = getattr(self.pool, "_executor_manager_thread", None) or self._manager
        self.pool.shutdown(wait=False)

    def ended(self) -> None:
        """The pool's shutdown(wait=True), its manager thread joined even after release()."""
        self.pool.shutdown(wait=True)
        if self._manager is not None:
            self._manager.join()

    def close(self) -> None:
        """After the pool has ended: every start its workers told has been read."""
        self._writer.send(None)  # behind every message of a worker, since they have all ended
        self._thread.join()
        self._reader.close()
        self._writer.close()


class _TaskFuture(Future[Any]):
    """A _RecoveringPool task's future: it outlives the pools that run it, and cancels as they would."""

    def __init__(self, owner: _RecoveringPool, task_id: int):
        super().__init__()
        self._owner, self._task_id = owner, task_id

    def cancel(self) -> bool:
        """Cancel what no worker has taken; like a ProcessPoolExecutor's, a task under way goes on."""
        return self._owner._cancel(self, self._task_id)

    def cancel_here(self) -> bool:
        return super().cancel()


@dataclass(eq=False)
class _Task:
    """One task of a _RecoveringPool: what to run, and where it is now."""

    id: int
    fn: Callable[..., Any]
    args: tuple[Any, ...]
    future: _TaskFuture
    inner: Future[Any] | None = None  # its future in a pool; None between pools
    generation: _Generation | None = None
    broken: BaseException | None = None  # the pool's BrokenProcessPool, once one broke under it
    unexplained: int = 0  # pools broken under it without telling whose worker died first


class _RecoveringPool(Executor):
    """The executor of process_pool: a ProcessPoolExecutor that loses only the task of a worker killed
    outright, not the whole batch.

    A worker killed (SIGKILL, the OOM killer) or crashed breaks a ProcessPoolExecutor: every task not
    finished fails with BrokenProcessPool. Here a supervisor thread waits for the broken pool to end,
    fails the task the dead worker was running with WorkerDied, and runs the others again in a new pool
    (an output they had started was never renamed into place: a stop signal unwound them). The workers
    already dead when the pool fails its tasks, before it stops the others, are the ones at fault; the
    task a worker told it started last is the one it was running. When no task can be told at fault,
    each runs once more, and one that a pool breaks under again fails: never a loop. A worker ended by
    a stop signal means the batch is being stopped: nothing runs again.

    The pool is given no more tasks than it sends its workers ahead (workers + 1: a worker that
    finishes one finds the next already sent); the others wait here. A future in a ProcessPoolExecutor is never cancelled: CPython's manager thread fails every
    future of a pool that breaks, and one cancelled meanwhile makes it raise InvalidStateError and die
    (a traceback on stderr, and the pool's other futures never settled). Cancelling a waiting task is
    this class's own business, so a stop signal or --fail-fast cancels everything no worker has taken.
    """

    def __init__(self, workers: int, context: Any):
        self._workers, self._context = workers, context
        self._lock = threading.RLock()  # re-entered: a future done at once calls back in the caller
        self._changed = threading.Condition(self._lock)  # a task ended, or the supervisor did
        self._ids = itertools.count()
        self._tasks: dict[int, _Task] = {}  # the tasks whose future is not done yet
        self._queue: list[int] = []  # a heap of the ids of tasks in no pool, first submitted first
        self._in_pool: set[int] = set()  # the ids of tasks given to the current pool
        self._generation: _Generation | None = None
        self._supervisor: threading.Thread | None = None
        self._shut = False  # shutdown() was called: no new task
        self._stopping = False  # a stop signal: nothing runs again
        # A stop signal this process got before (a handled Ctrl-C in a session, an earlier run in the
        # same process) is not this pool's: only one that comes while it runs stops it.
        STOP_REQUESTED.clear()

    def submit(self, fn: Callable[..., Result], /, *args: Any, **kwargs: Any) -> Future[Result]:
        if kwargs:
            raise TypeError("process_pool tasks take positional arguments only")
        with self._lock:
            if self._shut:
                raise RuntimeError("cannot schedule new futures after shutdown")
            task_id = next(self._ids)
            task = _Task(task_id, fn, args, _TaskFuture(self, task_id))
            self._tasks[task_id] = task
            heapq.heappush(self._queue, task_id)
            self._fill()
            return task.future

    def _fill(self) -> None:
        """Give the current pool the first waiting tasks, up to what it sends its workers; none while the
        pool is broken (the supervisor runs them in the next) or the batch is being stopped. Under the lock."""
        if self._stopping or STOP_REQUESTED.is_set():
            self._fail_waiting(BrokenProcessPool("the process pool was stopped by a signal"))
            return
        room = self._workers + 1  # what a ProcessPoolExecutor sends its workers ahead
        while self._queue and len(self._in_pool) < room:
            if self._generation is not None and self._generation.broken:
                return
            task = self._tasks.get(heapq.heappop(self._queue))
            if task is None or task.inner is not None:
                continue  # cancelled or failed while it waited
            try:
                self._run(task)
            except Exception as exc:  # the pool could not be made: this task fails, not the caller
                self._fail(task, exc)

    def _run(self, task: _Task) -> None:
        """Submit task to the current pool (a new one when there is none). Under the lock."""
        generation = self._generation
        if generation is None:
            generation = self._generation = _Generation(self._context, self._workers)
        try:
            inner = generation.pool.submit(_run_task, task.id, task.fn, *task.args)
        except BrokenProcessPool as exc:  # broken before any of its tasks said so
            task.generation, task.broken = generation, exc
            self._begin_recovery(generation, at_submit=True)
            return
        generation.note_workers()
        task.inner, task.generation = inner, generation
        self._in_pool.add(task.id)
        inner.add_done_callback(lambda done: self._on_done(task, done))

    def _on_done(self, task: _Task, inner: Future[Any]) -> None:
        """A task's future in a pool is done: its result is the task's, unless the pool broke under it.
        Called in the pool's manager thread."""
        with self._lock:
            if task.inner is not inner:
                return  # a pool's future given up
            self._in_pool.discard(task.id)
            error = inner.exception()
            if isinstance(error, BrokenProcessPool) and not self._stopping:
                task.inner, task.broken = None, error
                self._begin_recovery(task.generation)
                return
            self._fill()  # the next task starts before this one's caller is told
            self._forget(task)
            if error is None:
                task.future.set_result(inner.result())
            else:
                task.future.set_exception(error)
            self._release_pool_if_shut()

    def _begin_recovery(self, generation: _Generation | None, at_submit: bool = False) -> None:
        if generation is None or generation.broken or generation is not self._generation:
            return
        generation.broken = True
        # Called from the pool's manager thread as it fails the tasks, before it terminates the other
        # workers: the workers dead now are the ones that broke it. A pool found broken on submit has
        # already terminated them all: which died first cannot be told.
        generation.died_first = {} if at_submit else generation.dead_workers()
        if self._supervisor is None:
            self._supervisor = threading.Thread(target=self._supervise, name="quatconv-recovery", daemon=True)
            self._supervisor.start()

    def _supervise(self) -> None:
        """The supervisor thread: recover from each broken pool in turn (a new one may break too)."""
        while True:
            with self._lock:
                generation = self._generation
                if generation is None or not generation.broken:
                    self._supervisor = None
                    self._changed.notify_all()
                    return
            try:
                generation.ended()  # it has failed its tasks and ended its workers
                generation.close()
                if not generation.died_first:
                    # No worker was seen dead first: a stop signal to the whole group looks the same.
                    # The parent gets that signal too; give it a moment to say so before running again.
                    STOP_REQUESTED.wait(STOP_GRACE_S)
                with self._lock:
                    self._generation = None
                    self._in_pool.clear()
                    self._settle(generation)
            except Exception as exc:  # no task may wait for a pool that never comes
                with self._lock:
                    if self._generation is generation:
                        self._generation = None
                    self._fail_waiting(exc)

    def _settle(self, broken: _Generation) -> None:
        """Fail the tasks of the dead workers, and run every other task waiting for a pool. Under the lock."""
        died = broken.died_first or {}
        if any(_is_stop(code) for code in died.values()):
            self._stopping = True
        at_fault = {
            broken.last_started[pid]: code for pid, code in died.items() if pid in broken.last_started
        }
        waiting = self._waiting()
        explained = any(task.generation is broken and task.id in at_fault for task in waiting)
        again: list[int] = []
        for task in waiting:
            if self._stopping or STOP_REQUESTED.is_set():
                self._fail(task, task.broken or BrokenProcessPool("the process pool was stopped by a signal"))
            elif task.generation is broken and task.id in at_fault:
                self._fail(task, WorkerDied(at_fault[task.id]))
            elif task.generation is broken and not explained and task.unexplained >= 1:
                self._fail(task, task.broken or BrokenProcessPool("the process pool broke again"))
            else:
                task.unexplained += task.generation is broken and not explained
                again.append(task.id)
        self._queue = again  # sorted: a heap already
        self._fill()
        self._release_pool_if_shut()

    def _waiting(self) -> list[_Task]:
        """The tasks in no pool (a broken one failed them, or they wait for room), first submitted first."""
        return sorted((task for task in self._tasks.values() if task.inner is None), key=lambda task: task.id)

    def _forget(self, task: _Task) -> None:
        del self._tasks[task.id]
        self._changed.notify_all()

    def _fail(self, task: _Task, error: BaseException) -> None:
        self._forget(task)
        task.future.set_exception(error)

    def _fail_waiting(self, error: BaseException) -> None:
        """Fail every task in no pool with error (they will never run). Under the lock."""
        self._queue.clear()
        for task in self._waiting():
            self._fail(task, error)

    def _cancel(self, future: _TaskFuture, task_id: int) -> bool:
        with self._lock:
            task = self._tasks.get(task_id)
            if task is not None:
                if task.inner is not None:
                    return False  # given to a pool: a worker has it, or takes it next
                self._forget(task)
            return future.cancel_here()

    def _release_pool_if_shut(self) -> None:
        """After shutdown(wait=False): the current pool ends once no task waits for it. Under the lock."""
        if self._shut and self._generation is not None and not self._waiting():
            self._generation.release()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._lock:
            self._shut = True
            tasks = list(self._tasks.values()) if cancel_futures else []
        for task in tasks:
            task.future.cancel()
        with self._lock:
            if not wait:
                self._release_pool_if_shut()  # else the last task given to it does so
                return
            # Every task is given to a pool, the supervisor's included, before the pools shut down.
            self._changed.wait_for(lambda: not self._tasks and self._supervisor is None)
            generation, self._generation = self._generation, None
        if generation is not None:
            generation.ended()
            generation.close()

    def __exit__(self, exc_type: Any, exc: Any, traceback: Any) -> Any:
        if exc_type is not None and issubclass(exc_type, (KeyboardInterrupt, SystemExit)):
            self._stop_workers()
        self.shutdown(wait=True)
        return False

    def _stop_workers(self) -> None:
        """A stop signal: nothing runs again, and the current pool's workers stop now."""
        with self._lock:
            self._stopping = True
            self._fail_waiting(BrokenProcessPool("the process pool was stopped by a signal"))
            if self._generation is not None:
                self._generation.stop_workers()


SOCKET_PATH_MAX = 100
"""The longest socket path used, with room to spare: an AF_UNIX address holds 108 bytes on Linux, 104 on
macOS and the BSDs, the final NUL included."""


def _socket_path_fits(folder: str) -> bool:
    # multiprocessing names the forkserver's socket <folder>/pymp-XXXXXXXX/listener-XXXXXXXX.
    return len(os.fsencode(os.path.join(folder, "pymp-xxxxxxxx", "listener-xxxxxxxx"))) <= SOCKET_PATH_MAX


def _forkserver_socket_fits() -> bool:
    """Whether the forkserver's socket can be made, making it possible where it can.

    multiprocessing makes its private folder (mkdtemp: mode 0700, removed at exit) in TMPDIR and the
    socket in it; under a long TMPDIR (Bazel sandboxes, CI runners) the bind fails with "AF_UNIX path
    too long". Then the private folder is made in the first short standard temporary folder instead.
    Only multiprocessing's folder moves: outputs' temporary files go beside the outputs. False when
    there is none (or multiprocessing made its folder already): spawn, which needs no socket.
    """
    import tempfile
    from multiprocessing import util

    if _socket_path_fits(tempfile.gettempdir()):
        return True
    short = next(
        (
            folder
            for folder in ("/tmp", "/var/tmp", "/usr/tmp")
            if _socket_path_fits(folder) and os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK)
        ),
        None,
    )
    if short is None:
        return False
    saved, tempfile.tempdir = tempfile.tempdir, short
    try:
        made = util.get_temp_dir()  # made once per process, and kept
    finally:
        tempfile.tempdir = saved
    return _socket_path_fits(os.path.dirname(made))


def _start_resource_tracker() -> None:
    """Start multiprocessing's resource tracker (it removes the pool's semaphores if a process dies) with
    SIGHUP blocked, as it blocks SIGINT and SIGTERM itself: a hang-up reaches the whole process group, and
    a tracker it killed is started again at once, to complain on stderr about what it did not know."""
    if not hasattr(signal, "SIGHUP") or not hasattr(signal, "pthread_sigmask"):
        return
    from multiprocessing import resource_tracker

    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGHUP})
    try:
        resource_tracker.ensure_running()  # the mask is inherited: SIGHUP stays pending in the tracker
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def process_pool(workers: int, preload: Sequence[str] = ()) -> Executor:
    """The worker processes of `quatconv convert -j N` and convert_many's default: N processes that
    stop promptly on SIGINT, SIGTERM and SIGHUP with their temporary files removed, started without fork.
    A worker killed outright fails only the task it was running (WorkerDied); the others run again in a
    new pool (_RecoveringPool). Tasks take positional arguments only.

    Not fork: the parent may already hold numpy and its BLAS threads (the --euler check imports them),
    and forking a process with threads can deadlock a child. forkserver forks each worker from a small
    single-threaded server that imports quatconv and numpy once (and the modules in preload), so a
    worker still starts in milliseconds; spawn (a new interpreter per worker) where forkserver does not
    exist (Windows) or its socket cannot be made.
    """
    import multiprocessing

    _start_resource_tracker()
    forkserver = "forkserver" in multiprocessing.get_all_start_methods() and _forkserver_socket_fits()
    context = multiprocessing.get_context("forkserver" if forkserver else "spawn")
    if forkserver:
        context.set_forkserver_preload(["quatconv.convert.many", "quatconv.convert.flow", "numpy", *preload])
    return _RecoveringPool(workers, context)
