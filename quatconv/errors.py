"""Exceptions that reach the user, each with the exit code the CLI returns for it.

Exit codes: 0 success, 1 unexpected failure (a bug), 2 usage error (click), 3 bad input data,
4 input uses something quatconv does not support, 5 the output cannot be written (141: stdout's pipe
was closed by its reader, quietly).
"""

from __future__ import annotations

from typing import ClassVar


class QuatconvError(Exception):
    """A failure reported to the user; the CLI exits with exit_code."""

    exit_code: ClassVar[int] = 1


class UsageError(QuatconvError):
    """The options lack something the input turned out to need, e.g. an Euler sequence (exit code 2).

    param: the option at fault (its API name, e.g. "time_unit"), when one is; the CLI names its flag.
    """

    exit_code = 2

    def __init__(self, message: str, *, param: str | None = None):
        self.param = param
        super().__init__(message)


class ClusterError(QuatconvError):
    """convert --scheduler: the cluster cannot be reached, or its workers cannot run the batch (they lack
    quatconv, or cannot read the inputs or write the outputs); nothing was converted (exit code 2)."""

    exit_code = 2


class InputDataError(QuatconvError, ValueError):
    """The input holds bad values or a bad structure (exit code 3)."""

    exit_code = 3


class UnsupportedError(QuatconvError):
    """The input uses something quatconv does not support (exit code 4)."""

    exit_code = 4


class OutputError(QuatconvError, OSError):
    """The output cannot be written (exit code 5)."""

    exit_code = 5


class VerifyError(QuatconvError):
    """--verify: the written file does not reproduce the source within the bound (exit code 1)."""

    exit_code = 1


class ClosedPipeError(OutputError):
    """stdout is a pipe whose reader went away (`quatconv ... -o - | head -c 10`).

    The CLI exits quietly with 141 = 128 + SIGPIPE, what a shell reports for a command that a closed pipe
    stopped (as `yes | head -1` does to yes), so `set -o pipefail` sees the output was cut short.
    """

    exit_code = 141


class RotationValueError(InputDataError):
    """Some elements of an array are not valid rotations.

    The core knows array indices, not file lines: `indices` lists the offending elements (first ones
    first) so a reader can translate them into locations, and `reason` says what is wrong without a place.
    """

    def __init__(self, reason: str, indices: list[int]):
        self.reason = reason
        self.indices = indices
        where = f"element {indices[0]}" if indices else "input"
        super().__init__(f"{where}: {reason}")


class QuatconvWarning(UserWarning):
    """A warning with a stable code such as W-RADIANS-LOOK-LIKE-DEGREES."""

    def __init__(self, code: str, message: str):
        self.code = code
        self.message = message
        super().__init__(f"{code}: {message}")


class WarningAsError(QuatconvError):
    """--error-on: a warning with a listed code, a data problem for this pipeline (exit code 3).

    Not an InputDataError: readers catch ValueError around code that warns, and this must pass through."""

    exit_code = 3


class CheckError(QuatconvError):
    """--check: the file at the output path is missing or differs from what quatconv writes (exit code 1)."""

    exit_code = 1
