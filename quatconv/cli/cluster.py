"""`convert --scheduler`: a batch on a dask.distributed cluster, one task per file (docs/scale.md).

The batch is the one of -j (cli/batch.py run_batch, work); only the executor differs: the cluster's
Client.get_executor() instead of the process pool. Dask is imported here, and only when --scheduler is
used, so the command starts as fast without it and the extra stays optional.

Workers open the paths themselves, so the paths must name the same files on every worker (a shared file
system); run.py makes them absolute first. Before submitting anything, one task checks from a worker
that the output folders are there and writable and the inputs readable, so a cluster that cannot see
the files is one message (exit 2), not one failure per file.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor
from concurrent.futures import TimeoutError as FutureTimeout
from contextlib import contextmanager
from typing import Any

from quatconv.errors import ClusterError, UsageError

CONNECT_TIMEOUT_S = 5.0
"""How long to try to reach a scheduler: an unreachable one fails in seconds (Dask's default is 30 s)."""
CHECK_TIMEOUT_S = 120.0
"""How long the path check may wait for a worker (an adaptive cluster starts one on demand)."""
EXTRA = "pip install 'quatconv[dask]'"


def parse_scheduler(value: str) -> str:
    """--scheduler: a scheduler address (tcp://HOST:PORT, tls://..., any Dask address) or local:N.

    >>> parse_scheduler("tcp://10.0.0.5:8786"), parse_scheduler("local:2")
    ('tcp://10.0.0.5:8786', 'local:2')
    """
    text = value.strip()
    if text.lower().startswith("local:"):
        count = text.partition(":")[2]
        if not count.isdigit() or int(count) < 1:
            raise UsageError(f"--scheduler {value}: local:N needs a number of workers N >= 1")
        return f"local:{int(count)}"
    scheme, sep, rest = text.partition("://")
    if not sep or not scheme or not rest:
        raise UsageError(
            f"--scheduler {value}: expected a scheduler address like tcp://HOST:8786, or local:N"
        )
    return text


@contextmanager
def cluster_executor(address: str, inputs: Sequence[str], folders: Sequence[str]) -> Iterator[Executor]:
    """An executor on the cluster at address (local:N starts one here), once a worker has checked that it
    can read the inputs and write in the folders; the client (and a local cluster) closes at the end."""
    distributed = _import_distributed(address)
    cluster: Any = None
    if address.startswith("local:"):
        # One thread per worker process, as -j N: a conversion holds the GIL for most of its time. Only
        # this machine can reach it; its HTTP server (health checks, even without a dashboard) takes a
        # free port rather than 8787, which another cluster may hold.
        cluster = distributed.LocalCluster(
            n_workers=int(address.partition(":")[2]),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        )
        client = distributed.Client(cluster, set_as_default=False)
    else:
        try:
            client = distributed.Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            why = "" if "timed out" in str(exc).lower() else f" ({exc})"
            raise ClusterError(
                f"--scheduler {address}: no scheduler answered within {CONNECT_TIMEOUT_S:g} s{why}; is "
                "`dask scheduler` running there, and its port open to this machine?"
            ) from None
    try:
        # pure=False: every file runs, even one converted before in the cluster's life.
        executor = client.get_executor(pure=False)
        _check_paths(executor, address, inputs, folders)
        yield executor
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _import_distributed(address: str) -> Any:
    # The cluster's log lines would mix with quatconv's messages; Dask's own errors still show.
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "error")
    try:
        import distributed
    except ImportError:
        raise ClusterError(f"--scheduler {address}: dask.distributed is not installed; {EXTRA}") from None
    import logging

    # Dask's configuration gives some loggers levels of their own, each with its own handler: a task
    # rerun after a lost worker ("Couldn't gather 1 keys, rescheduling", distributed.client at warning)
    # is the scheduler doing its job, and a comm closed under the client's shutdown after --fail-fast
    # cancelled tasks is logged with its traceback by tornado.application (at error). What failed reaches
    # the user through the tasks' results, as quatconv's own one-line errors; critical records still show.
    for name in _DASK_LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL)
    for name, logger in list(logging.root.manager.loggerDict.items()):
        if name.split(".")[0] in _DASK_LOGGERS and isinstance(logger, logging.Logger) and logger.level:
            logger.setLevel(logging.CRITICAL)
    return distributed


_DASK_LOGGERS = ("distributed", "tornado", "asyncio", "bokeh")
"""The loggers of dask.distributed and what it runs on, each with every logger under it."""


def _check_paths(executor: Executor, address: str, inputs: Sequence[str], folders: Sequence[str]) -> None:
    from quatconv import __version__

    future = executor.submit(probe_paths, list(inputs), list(folders))
    try:
        version, problems = future.result(timeout=CHECK_TIMEOUT_S)
    except FutureTimeout:
        future.cancel()
        raise ClusterError(
            f"--scheduler {address}: no worker ran the path check within {CHECK_TIMEOUT_S:g} s; "
            "does the cluster have workers?"
        ) from None
    except Exception as exc:  # the worker could not run quatconv at all (not installed there)
        raise ClusterError(
            f"--scheduler {address}: a worker failed to run quatconv's path check: "
            f"{type(exc).__name__}: {exc}; the workers need quatconv installed ({EXTRA})"
        ) from None
    if version != __version__:
        raise ClusterError(
            f"--scheduler {address}: the workers run quatconv {version}, this is {__version__}; install "
            "the same version on both sides"
        )
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise ClusterError(
            f"--scheduler {address}: on a worker, {problems[0]}{more}; the workers need these paths, "
            "under the same names, on a file system they share"
        )


def refuse_unshared_inputs(inputs: Sequence[str]) -> None:
    """The workers open each input by its path, so each must be a regular file: a FIFO, a process
    substitution (/dev/fd/63) or a device is one stream, read once by one process (and opening one
    for the path check would wait for its writer, or cut its stream short)."""
    from quatconv.io.source import file_kind

    for path in inputs:
        try:
            mode = os.stat(path).st_mode
        except OSError:
            continue  # the workers' path check says what they find there
        if not stat.S_ISREG(mode):
            raise UsageError(
                f"--scheduler: {path}: is {file_kind(mode)}; the cluster's workers open each input by its "
                "path, and a stream can be read once, by one process: convert it without --scheduler (-j), "
                "or save it to a file the workers share",
                param="scheduler",
            )


def probe_paths(inputs: Sequence[str], folders: Sequence[str]) -> tuple[str, list[str]]:
    """Run on a worker: (its quatconv version, what it cannot do), each problem starting with the path.

    It writes and removes a file in each folder, and opens each input, rather than asking os.access,
    which answers for the local permission bits, not what a network file system will allow. An input
    that is not a regular file there is not opened: a FIFO would wait for a writer.
    """
    from quatconv import __version__
    from quatconv.io.source import file_kind

    problems: list[str] = []
    for folder in folders:
        if not os.path.isdir(folder):
            problems.append(f"{folder}: no such output folder")
            continue
        try:
            fd, path = tempfile.mkstemp(dir=folder, prefix=".quatconv-check.", suffix=".tmp")
            os.close(fd)
            os.unlink(path)
        except OSError as exc:
            problems.append(f"{folder}: cannot write in the output folder: {exc.strerror or exc}")
    for path in inputs:
        try:
            mode = os.stat(path).st_mode
            if not stat.S_ISREG(mode):
                problems.append(f"{path}: is {file_kind(mode)}, not a regular file")
                continue
            with open(path, "rb"):
                pass
        except OSError as exc:
            problems.append(f"{path}: cannot read: {exc.strerror or exc}")
    return __version__, problems
