"""Reading an input's bytes: a path, "-" for stdin, or an open binary stream, with one-line errors."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import BinaryIO

from .errors import InputDataError


def read_input(source: str | os.PathLike[str] | BinaryIO, kind: str) -> tuple[str, bytes, Path | None]:
    """(name for messages, bytes, folder that relative references resolve against, or None).

    kind names what was expected, for the message when the path is a directory ("a CSV file").
    """
    if isinstance(source, (str, os.PathLike)):
        if os.fspath(source) == "-":
            return "<stdin>", sys.stdin.buffer.read(), None
        path = Path(source)
        try:
            return str(source), path.read_bytes(), path.resolve().parent
        except FileNotFoundError:
            raise InputDataError(f"{source}: no such file") from None
        except IsADirectoryError:
            raise InputDataError(f"{source}: is a directory, expected {kind}") from None
        except OSError as exc:
            raise InputDataError(f"{source}: cannot read: {exc.strerror or exc}") from None
    name = getattr(source, "name", "<stream>")
    folder = Path(name).resolve().parent if isinstance(name, str) and not name.startswith("<") else None
    return str(name), source.read(), folder
