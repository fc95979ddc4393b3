"""A BVH source: its bytes as lines, how a message names a line, and the numbers of the hierarchy.

Lines end at LF, CRLF or a lone CR (bytes.splitlines: no other character ends a line); words are
separated by blanks (spaces, tabs) and a line may end in blanks. A UTF-8 byte order mark is skipped.
"""

from __future__ import annotations

import re

from quatconv.errors import InputDataError, quoted

NUMBER = re.compile(rb"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
"""A number as BVH files write it: decimal, optionally signed, with an optional exponent (1.5, -.25,
3e-05). Not nan, inf, hexadecimal or digits with underscores, which Python's float() would take."""
LINE_END = re.compile(rb"\r\n|\r|\n")
"""What ends a line, as bytes.splitlines takes it (CRLF before a lone CR)."""


class BvhSource:
    """The lines of a BVH file (line n is line(n)) and the place a message names.

    The lines are split as they are asked for, from the top: the hierarchy and the MOTION header are a
    few hundred lines of a file whose rows may be a hundred megabytes, which the motion reader parses
    from `data` without a list of their lines. `lines`, every line at once, is for the line-by-line
    reader and for messages that name the last line.
    """

    def __init__(self, name: str, data: bytes):
        self.name = name
        if data.startswith((b"\xff\xfe", b"\xfe\xff")):
            raise InputDataError(f"{name}:1: the file is UTF-16; save it as UTF-8 or ASCII text")
        if data.startswith(b"\xef\xbb\xbf"):
            data = data[3:]
        self.data = data
        self._top: list[bytes] = []  # the lines split so far, from line 1
        self._starts: list[int] = []  # where each of them starts in data
        self._next = 0  # where the first line not yet split starts
        self._lines: list[bytes] | None = None

    def line(self, line: int) -> bytes | None:
        """Line `line` as bytes, without its line end; None past the last line."""
        while len(self._top) < line and self._next < len(self.data):
            end = LINE_END.search(self.data, self._next)
            stop = len(self.data) if end is None else end.start()
            self._top.append(self.data[self._next : stop])
            self._starts.append(self._next)
            self._next = len(self.data) if end is None else end.end()
        return self._top[line - 1] if line <= len(self._top) else None

    def start(self, line: int) -> int:
        """Where line `line` (one that exists) starts in data."""
        self.line(line)
        return self._starts[line - 1]

    @property
    def lines(self) -> list[bytes]:
        """Every line (line n is lines[n - 1])."""
        if self._lines is None:
            self._lines = self.data.splitlines()
        return self._lines

    def release(self) -> None:
        """Let go of the bytes and the lines once the numbers are read: later messages name lines only."""
        self.data, self._top, self._starts, self._next, self._lines = b"", [], [], 0, None

    def at(self, line: int | None) -> str:
        """file:line for a message, or the file alone (line None)."""
        return self.name if line is None else f"{self.name}:{line}"

    def text(self, line: int) -> str:
        """Line `line` decoded (UTF-8), for the hierarchy's names and keywords."""
        raw = self.line(line)
        assert raw is not None, f"line {line} is past the end of {self.name}"
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputDataError(
                f"{self.at(line)}: not valid UTF-8 (byte 0x{raw[exc.start]:02x}); save the file as UTF-8"
            ) from None


def number(src: BvhSource, line: int, word: str, what: str) -> float:
    """One number of the hierarchy (an OFFSET component), or an error naming the line and the word."""
    if not NUMBER.fullmatch(word.encode("utf-8", "replace")):
        raise InputDataError(f"{src.at(line)}: {what}: {quoted(word)} is not a number")
    value = float(word)
    if value != value or value in (float("inf"), float("-inf")):
        raise InputDataError(f"{src.at(line)}: {what}: {quoted(word)} is too large")
    return value
