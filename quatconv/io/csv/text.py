"""A CSV source: its bytes, its lines a block at a time, and how a message names a line or shows a cell."""

from __future__ import annotations

import csv
import re
from collections.abc import Iterator, Sequence
from pathlib import Path

from quatconv.errors import SHOWN_ITEMS, InputDataError, printable, quoted

SHOWN_HEADERS = SHOWN_ITEMS
RUN_CHARS = 1 << 16
"""A line longer than this is split into cells about this many characters at a time (cell_runs), so a
header or row of 50 million cells never becomes 50 million strings at once."""
BLOCK_CHARS = 1 << 18
"""The careful reader takes the body about this many characters at a time, in whole lines (keyframe_blocks),
so a file of millions of short rows never becomes millions of strings at once: a Python string is about 50
bytes before its first character, more than such a row has."""


WHITESPACE = " "
"""The delimiter of a whitespace-separated file (TUM, KITTI): a run of blanks (spaces, tabs) is one
separator, and blanks before the first cell or after the last are none."""
_BLANK_RUN = re.compile(r"[ \t]+")


def normalized(text: str, delimiter: str) -> str:
    """A line as the csv rules read it: in a whitespace-separated file, runs of blanks made one space and
    blanks at either end dropped; any other line as it is.

    >>> normalized("  1.5   0 \t 2 ", WHITESPACE), normalized(" 1, 2", ",")
    ('1.5 0 2', ' 1, 2')
    """
    if delimiter != WHITESPACE:
        return text
    return _BLANK_RUN.sub(" ", text.strip(" \t"))


class CsvSource:
    """The bytes of a CSV source, and how to name a line in a message."""

    def __init__(self, name: str, data: bytes):
        self.name = name
        self.data = data

    def at(self, line: int | None) -> str:
        """The place for a message: file:line, the file, or (line 0) the header --header gave."""
        if line == 0:
            return f"{self.name} (--header)"
        return f"{self.name}:{line}" if line is not None else self.name


def decode(src: CsvSource) -> str:
    """The source as text: UTF-8 (a BOM is skipped), line ends as LF; a located error otherwise."""
    data = src.data
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise InputDataError(f"{src.at(1)}: the file is UTF-16; save it as UTF-8 (quatconv reads UTF-8 CSV)")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputDataError(
            f"{src.at(line)}: not valid UTF-8 (byte 0x{data[exc.start]:02x}); "
            "save the file as UTF-8 (a Latin-1 or Windows-1252 export needs converting)"
        ) from None
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise InputDataError(f"{src.at(line)}: NUL byte in the file: not a text CSV (UTF-16 without a BOM?)")
    # CRLF and lone CR line ends are read as LF.
    return text.replace("\r\n", "\n").replace("\r", "\n")


def decoded_lines(src: CsvSource) -> Iterator[str]:
    """The decoded text's lines, one at a time (line n of the file is the n-th; the text after the last
    line end is a line, maybe empty)."""
    text = decode(src)
    start = 0
    while (end := text.find("\n", start)) >= 0:
        yield text[start:end]
        start = end + 1
    yield text[start:]


def line_ends(src: CsvSource, start: int = 0) -> int:
    """How many line ends (LF, CRLF or a lone CR) the bytes from start hold: one less than the lines the
    careful reader can find there, whatever they decode to."""
    data = src.data
    return data.count(b"\n", start) + data.count(b"\r", start) - data.count(b"\r\n", start)


def _text_blocks(src: CsvSource, skip_lines: int, body_start: int, block: int) -> Iterator[str]:
    """The text after the first skip_lines lines, in blocks of whole lines of about `block` characters (a
    longer line is a block of its own), line ends as LF: straight from the bytes when body_start (the
    body's offset in them) is known, the file being plain ASCII without lone CRs; else from the decoded
    text, which is then held until the last block."""
    if body_start >= 0:
        data, view, start = src.data, memoryview(src.data), body_start
        while start < len(data):
            end = data.find(b"\n", start + block)
            end = len(data) if end < 0 else end + 1
            text = str(view[start:end], "ascii")
            yield text.replace("\r\n", "\n") if "\r" in text else text
            start = end
        return
    decoded, start = decode(src), 0
    for _ in range(skip_lines):
        start = decoded.find("\n", start) + 1
        if start == 0:
            return
    while start < len(decoded):
        end = decoded.find("\n", start + block)
        end = len(decoded) if end < 0 else end + 1
        yield decoded[start:end]
        start = end


def keyframe_blocks(
    src: CsvSource, skip_lines: int, body_start: int, block: int | None = None
) -> Iterator[tuple[list[str], list[int]]]:
    """The keyframe lines after the first skip_lines lines (the lines neither blank nor comments) and
    their line numbers, a block of lines at a time (about `block` characters, BLOCK_CHARS by default).
    body_start: the offset of line skip_lines + 1 in the bytes, or -1 when the file has to be decoded
    (HeaderLine.body_start)."""
    line = skip_lines + 1
    for text in _text_blocks(src, skip_lines, body_start, block or BLOCK_CHARS):
        lines = text.split("\n")
        if text.endswith("\n"):
            lines.pop()  # the block ends a line: what follows its last LF is the next block's
        kept: list[str] = []
        numbers: list[int] = []
        for offset, row in enumerate(lines):
            stripped = row.strip()
            if stripped and not stripped.startswith("#"):
                kept.append(row)
                numbers.append(line + offset)
        line += len(lines)
        if kept:
            yield kept, numbers


def cells(src: CsvSource, line: int, text: str, delimiter: str) -> list[str]:
    """One line's cells by the csv module (quotes), with its errors (a cell over its size limit) located."""
    try:
        return next(csv.reader([normalized(text, delimiter)], delimiter=delimiter))
    except csv.Error as exc:
        raise InputDataError(f"{src.at(line)}: cannot split the line into cells: {exc}") from None


def _pieces(text: str, delimiter: str) -> Iterator[tuple[str, bool]]:
    """text in consecutive pieces of about RUN_CHARS characters, each but the last ending with a
    delimiter (the last is never empty), and whether each is the last."""
    start = 0
    while True:
        cut = text.find(delimiter, start + RUN_CHARS, len(text) - 1)
        if cut < 0:
            yield text[start:], True
            return
        yield text[start : cut + 1], False
        start = cut + 1


def cell_runs(src: CsvSource, line: int, text: str, delimiter: str, *, quotes: bool) -> Iterator[list[str]]:
    """One line's cells in consecutive runs, the runs joined being the line's cells: by the csv module's
    rules (`cells`) with quotes, else split at every delimiter.

    csv.reader is given the pieces of `_pieces` as lines: a piece that ends outside quotes ends a record
    (whose last cell, after the piece's closing delimiter, is the empty cell dropped here), and one that
    ends inside a quoted cell is continued by the next piece as the same line would be, the delimiter
    kept in the cell. So the cells, and the errors (a cell over csv's size limit), are those of `cells`.
    """
    text = normalized(text, delimiter)
    if not quotes:
        for piece, last in _pieces(text, delimiter):
            run = piece.split(delimiter)
            yield run if last else run[:-1]
        return
    ended_last = False

    def lines() -> Iterator[str]:
        nonlocal ended_last
        for piece, last in _pieces(text, delimiter):
            ended_last = last
            yield piece

    try:
        for record in csv.reader(lines(), delimiter=delimiter):
            yield record if ended_last else record[:-1]
    except csv.Error as exc:
        raise InputDataError(f"{src.at(line)}: cannot split the line into cells: {exc}") from None


def picked_cells(
    src: CsvSource, line: int, text: str, delimiter: str, positions: Sequence[int]
) -> tuple[int, dict[int, str]]:
    """How many cells a long line has, and its cells at positions (those it has), a run at a time:
    `cells` (with quotes) or a split (without), without holding every cell."""
    wanted = sorted(set(positions))
    text = normalized(text, delimiter)
    picked: dict[int, str] = {}
    offset = k = 0
    for run in cell_runs(src, line, text, delimiter, quotes='"' in text):
        end = offset + len(run)
        while k < len(wanted) and wanted[k] < end:
            picked[wanted[k]] = run[wanted[k] - offset]
            k += 1
        offset = end
    return offset, picked


def shown(cell: str) -> str:
    """A cell for a message: quoted and cut short (errors.quoted: a 10 MB cell must not become a 10 MB
    message). Only the blanks float() ignores are stripped, so a separator byte (\x1c-\x1f) that made
    it fail shows."""
    return quoted(cell.strip(" \t\n\r\x0b\x0c"))


def listed(first: list[str], count: int) -> str:
    """Header names for a message, unquoted as the header line has them (escaped and cut short): the
    first few (first) of a header of count cells, and how many more."""
    names = [printable(h) for h in first[:SHOWN_HEADERS]]
    more = f", ... ({count - SHOWN_HEADERS:,} more)" if count > SHOWN_HEADERS else ""
    return ", ".join(names) + more


def _stem(source_name: str) -> str | None:
    if source_name.startswith("<"):
        return None
    return Path(source_name).stem or None


def default_node(source_name: str) -> str:
    """The node of a file without a node column (and without --node): the file's stem."""
    return _stem(source_name) or "node"


def default_name(source_name: str) -> str:
    """The animation's name without --name: the file's stem."""
    return _stem(source_name) or "animation"
