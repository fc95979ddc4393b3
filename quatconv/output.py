"""Atomic output: write to a temporary file in the target folder, then rename over the target.

Make and other build tools treat a file that exists as up to date, so a half-written output is worse than
none. On any failure the temporary files are removed and an existing file at the target stays untouched.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar

from .errors import OutputError

_captured: ContextVar[list[tuple[str, bytes]] | None] = ContextVar("captured", default=None)


@contextmanager
def capture_writes() -> Iterator[list[tuple[str, bytes]]]:
    """Within the block write_files_atomically collects [(path, bytes)] instead of writing anything.

    `convert --check` runs the whole conversion this way and compares the bytes with the files on disk,
    so every writer (GLB, .gltf + .bin, CSV) is covered without each growing a "don't write" flag.
    """
    files: list[tuple[str, bytes]] = []
    token = _captured.set(files)
    try:
        yield files
    finally:
        _captured.reset(token)


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def write_files_atomically(files: Sequence[tuple[str, Iterable[bytes]]]) -> list[tuple[str, int]]:
    """Write each (path, chunks) to a temporary file beside it, then rename them all into place.

    Returns [(path, bytes written)]. The renames run in the given order, so list a file that refers to
    another (a .gltf naming its .bin) last. Inside capture_writes() nothing is written.
    """
    captured = _captured.get()
    if captured is not None:
        collected = [(path, b"".join(chunks)) for path, chunks in files]
        captured.extend(collected)
        return [(path, len(data)) for path, data in collected]
    temporaries: list[tuple[str, str]] = []
    sizes: list[tuple[str, int]] = []
    umask = os.umask(0)
    os.umask(umask)
    try:
        for path, chunks in files:
            folder = os.path.dirname(os.path.abspath(path))
            if not os.path.isdir(folder):
                raise OutputError(f"{path}: cannot write: the folder {folder} does not exist")
            if os.path.isdir(path):
                raise OutputError(f"{path}: cannot write: it is a directory")
            try:
                fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {_reason(exc)}") from None
            temporaries.append((tmp, path))
            size = 0
            try:
                with os.fdopen(fd, "wb") as handle:
                    for chunk in chunks:
                        handle.write(chunk)
                        size += len(chunk)
                # mkstemp makes the file private (0600); an output should get the usual permissions.
                os.chmod(tmp, 0o666 & ~umask)
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {_reason(exc)}") from None
            sizes.append((path, size))
        for tmp, path in temporaries:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise OutputError(f"{path}: cannot write: {_reason(exc)}") from None
        temporaries.clear()
        return sizes
    finally:
        for tmp, _ in temporaries:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass


def write_stdout(chunks: Iterable[bytes]) -> int:
    """Write binary data to stdout; a closed pipe is an OutputError, not a traceback."""
    out = sys.stdout.buffer
    size = 0
    try:
        for chunk in chunks:
            out.write(chunk)
            size += len(chunk)
        out.flush()
    except BrokenPipeError:
        # Python would report the failed flush again at exit: point stdout at /dev/null first.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        raise OutputError("-: cannot write to stdout: the reading end of the pipe was closed") from None
    except OSError as exc:
        raise OutputError(f"-: cannot write to stdout: {_reason(exc)}") from None
    return size
