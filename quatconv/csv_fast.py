"""The fast path for all-numeric CSV bodies: numpy's C parser on the raw bytes, in two processes when large.

It only ever says "here are the numbers" or "not me" (None): any irregularity (comments, quotes, blank
or short lines, anything numpy refuses) sends the file to csv_io's line-by-line reader, which is the
authority on what a file means and names the line of every problem. The two must agree on every file the
fast path accepts (tests/test_csv_io.py checks it).

Parsing dominates the run time of large files (about 0.35 s per million 4-column rows here), and numpy's
parser holds the GIL, so threads do not help. On Linux with two or more usable cores, a file over
PARALLEL_MIN_BYTES is split at a line end: a forked child parses the second half into shared memory while
the parent parses the first.
"""

from __future__ import annotations

import io
import mmap
import os
import signal
import struct
import sys
import warnings

import numpy as np

PARALLEL_MIN_BYTES = 4_000_000
"""Bodies smaller than this are parsed in one process: a fork costs more than it saves."""


def _loadtxt(data: bytes, delimiter: str, skip_lines: int, ncols: int) -> np.ndarray | None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data" and the like: the shape check decides
            values = np.loadtxt(
                io.BytesIO(data),
                delimiter=delimiter,
                skiprows=skip_lines,
                dtype=np.float64,
                ndmin=2,
            )
    except ValueError:
        return None
    if values.size == 0:
        return np.empty((0, ncols))
    if values.shape[1] != ncols or not np.isfinite(values).all():
        return None
    return values


def _can_fork() -> bool:
    if not sys.platform.startswith("linux") or not hasattr(os, "fork"):
        return False
    try:
        return len(os.sched_getaffinity(0)) >= 2
    except OSError:
        return False


def parse_numeric(
    data: bytes, body_start: int, skip_lines: int, delimiter: str, ncols: int
) -> np.ndarray | None:
    """All rows after the header as an (N, ncols) float64 array, or None to leave the file to the careful
    reader. data: the whole file (ASCII); body_start: offset of the first row; skip_lines: lines before it.
    """
    if data.find(b"#", body_start) >= 0 or data.find(b'"', body_start) >= 0:
        return None
    if data.find(b"\r", body_start) >= 0 and data.count(b"\r", body_start) != data.count(b"\r\n", body_start):
        return None  # lone CR line ends: leave them to the line-by-line reader
    if len(data) - body_start < PARALLEL_MIN_BYTES or not _can_fork():
        return _loadtxt(data, delimiter, skip_lines, ncols)
    return _parse_in_two_processes(data, body_start, skip_lines, delimiter, ncols)


def _parse_in_two_processes(
    data: bytes, body_start: int, skip_lines: int, delimiter: str, ncols: int
) -> np.ndarray | None:
    split = data.find(b"\n", body_start + (len(data) - body_start) // 2) + 1
    if split <= 0 or split >= len(data):
        return _loadtxt(data, delimiter, skip_lines, ncols)
    # A row holds at least one character and one separator per column, which bounds the row count;
    # pages of the shared map that are never written cost nothing.
    capacity = (len(data) - split) // (2 * ncols) + 1
    shared = mmap.mmap(-1, 8 + capacity * ncols * 8)  # anonymous and shared with the child
    with warnings.catch_warnings():
        # Python 3.12+ warns about fork in a process with threads (numpy's BLAS pool); the child only
        # parses numbers and leaves with os._exit, touching no lock another thread could hold.
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:  # the child: parse the second half, hand it over, leave without any clean-up
        status = 1
        try:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            part = _loadtxt(data[split:], delimiter, 0, ncols)
            if part is not None and part.shape[0] <= capacity:
                view = np.frombuffer(shared, dtype=np.float64, count=part.size, offset=8)
                view[:] = part.reshape(-1)
                del view
                struct.pack_into("<q", shared, 0, part.shape[0])
                status = 0
        finally:
            os._exit(status)
    try:
        first = _loadtxt(data[:split], delimiter, skip_lines, ncols)
        _, status = os.waitpid(pid, 0)
    except BaseException:
        # An interrupt (or an error) in the parent: stop and reap the child rather than orphan it.
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except ChildProcessError:
            pass  # the interrupt came after the child was reaped
        shared.close()
        raise
    try:
        if first is None or status != 0:
            return None
        (rows,) = struct.unpack_from("<q", shared, 0)
        tail = np.frombuffer(shared, dtype=np.float64, count=rows * ncols, offset=8).reshape(rows, ncols)
        values = np.concatenate([first, tail])
        del tail
        return values
    finally:
        shared.close()
