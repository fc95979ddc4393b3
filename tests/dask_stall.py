"""Preloaded into the test cluster's workers (tests/dask_cluster.py): a write that stops half-way.

The first temporary file made for an output named stall.* (io/atomic.py names it .stall.<ext>.<random>.tmp)
gets a few bytes, then its worker sleeps until it is killed, so a test can kill a worker in the middle of a
write and see what is left. "First" is decided by a marker file, stalled-pid, made next to the output
folder with O_EXCL; it holds the stalled worker's pid. Once it exists every write goes through normally,
so the task, rerun on another worker, completes. Every other file is untouched.
"""

from __future__ import annotations

import os
import tempfile
import time

from quatconv.io import atomic


class _StallingTempfile:
    """tempfile as io/atomic.py sees it, with mkstemp stalling once for stall.* outputs."""

    def __getattr__(self, name: str):
        return getattr(tempfile, name)

    @staticmethod
    def mkstemp(*args, **kwargs):
        fd, path = tempfile.mkstemp(*args, **kwargs)
        if not os.path.basename(path).startswith(".stall."):
            return fd, path
        marker = os.path.join(os.path.dirname(os.path.dirname(path)), "stalled-pid")
        try:
            handle = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return fd, path
        os.write(fd, b"glTF\x02\x00")  # a partial output
        os.write(handle, str(os.getpid()).encode())
        os.close(handle)
        while True:  # until the test kills this worker
            time.sleep(1)


atomic.tempfile = _StallingTempfile()  # type: ignore[assignment]
