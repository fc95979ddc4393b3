"""The MOTION section of a BVH file -> Frame Time and the (frames, channels) numbers, every error naming
its line.

    MOTION
    Frames: 524                  a whole number >= 1
    Frame Time: .0083333         seconds per frame, > 0
    0.0265 16.2134 ...           one row per frame, one number per channel in hierarchy order

The rows must be exactly as many as Frames says (blank lines between them are skipped). --max-keys is
checked from Frames before any row is parsed. numpy's parser reads a well-formed body straight from the
file's bytes, a megabyte of lines at a time into one table (its copies are of a chunk, not of the body,
and no list of lines is made); anything it refuses goes to the line-by-line reader, which names the
first line at fault.
"""

from __future__ import annotations

import io
import re
import warnings
from collections.abc import Sequence

import numpy as np

from quatconv.errors import InputDataError, printable, quoted
from quatconv.io.bvh.text import LINE_END, NUMBER, BvhSource

FRAMES = re.compile(r"frames\s*:\s*(\S*)", re.IGNORECASE)
FRAME_TIME = re.compile(r"frame\s+time\s*:\s*(\S*)", re.IGNORECASE)
ROW = re.compile(rb"[ \t]*(?:" + NUMBER.pattern + rb"[ \t]+)*" + NUMBER.pattern + rb"[ \t]*")
NOT_NUMERIC = re.compile(rb"[^0-9eE+\-. \t\n]")
LONG_LINE = 1 << 16
"""A row longer than this is counted with numpy, not split into words (a hostile 10 MB line)."""
CHUNK_BYTES = 1 << 20
"""The fast path hands numpy's parser this much of the rows at a time (up to the end of a line)."""
ROWS_AT_ONCE = 4096
"""The line-by-line reader's rows go to numpy's parser this many at a time."""


def _header_line(src: BvhSource, after: int, pattern: re.Pattern[str], expected: str) -> tuple[int, str]:
    """(line, value) of the header line after line `after` (blank lines skipped) that pattern matches."""
    line = after + 1
    while (raw := src.line(line)) is not None and not raw.strip():
        line += 1
    if raw is None:
        raise InputDataError(f"{src.at(line - 1)}: the file ends after MOTION: expected {expected!r}")
    text = src.text(line).strip()
    found = pattern.fullmatch(text)
    if found is None:
        raise InputDataError(f"{src.at(line)}: expected {expected!r}, found {quoted(text)}")
    return line, found.group(1)


def read_header(src: BvhSource, motion_line: int, tracks: int, max_keys: int) -> tuple[int, float, int, int]:
    """(frames, frame time, line of Frames, line of Frame Time) after MOTION; --max-keys checked from
    Frames."""
    frames_line, frames_text = _header_line(src, motion_line, FRAMES, "Frames: N")
    if not frames_text.isascii() or not frames_text.isdigit() or int(frames_text[:30]) < 1:
        raise InputDataError(
            f"{src.at(frames_line)}: Frames: expected a whole number of frames >= 1, found {quoted(frames_text)}"
        )
    # int() refuses 4,300 digits; no file holds 10**30 frames, and the limit refuses them all the same.
    frames = int(frames_text) if len(frames_text) <= 30 else 10**30
    if frames * tracks > max_keys:
        raise InputDataError(
            f"{src.at(frames_line)}: Frames: {printable(frames_text, 30)} frames of {tracks} channel(s) make "
            f"{frames * tracks:.3g} keys, "
            f"more than the limit of {max_keys:,} keys (raise it with --max-keys N)"
        )
    time_line, time_text = _header_line(src, frames_line, FRAME_TIME, "Frame Time: SECONDS")
    if not NUMBER.fullmatch(time_text.encode("utf-8", "replace")) or not 0 < float(time_text) < float("inf"):
        raise InputDataError(
            f"{src.at(time_line)}: Frame Time: expected seconds per frame > 0, found {quoted(time_text)}"
        )
    return frames, float(time_text), frames_line, time_line


def _token_count(raw: bytes) -> int:
    """Words of a row, separated by blanks; a very long row is counted without splitting it."""
    if len(raw) < LONG_LINE:
        return len(raw.split())
    blank = np.isin(np.frombuffer(raw, dtype=np.uint8), np.frombuffer(b" \t\x0b\x0c", dtype=np.uint8))
    starts = ~blank & np.concatenate(([True], blank[:-1]))
    return int(np.count_nonzero(starts))


def _bad_word(src: BvhSource, line: int, raw: bytes, labels: Sequence[str]) -> InputDataError:
    """The error for a row that is not all numbers: the first word that is not one, and its channel."""
    for column, word in enumerate(raw.split()):
        if not NUMBER.fullmatch(word):
            text = word.decode("utf-8", "replace")
            try:
                finite = float(text) not in (float("inf"), float("-inf")) and float(text) == float(text)
                kind = "a finite number" if not finite else "a number as BVH writes it"
            except ValueError:
                kind = "a number"
            return InputDataError(f"{src.at(line)}: channel {labels[column]}: {quoted(text)} is not {kind}")
    return InputDataError(f"{src.at(line)}: the numbers of a row are separated by spaces or tabs")


def _rows_line_by_line(
    src: BvhSource, first: int, frames: int, frames_line: int, labels: Sequence[str]
) -> tuple[list[bytes], np.ndarray]:
    """The rows, each checked (count, numbers), and their lines: the authority on what is wrong."""
    rows: list[bytes] = []
    lines: list[int] = []
    for line in range(first, len(src.lines) + 1):
        raw = src.lines[line - 1]
        if not raw.strip():
            continue
        if len(rows) == frames:
            raise InputDataError(
                f"{src.at(line)}: a row after the {frames:,} frames that Frames says (line {frames_line}); "
                "the file has more rows than Frames"
            )
        count = _token_count(raw)
        if count != len(labels):
            raise InputDataError(
                f"{src.at(line)}: frame {len(rows) + 1}: expected {len(labels)} numbers (one per channel), "
                f"found {count:,}"
            )
        if not ROW.fullmatch(raw):
            raise _bad_word(src, line, raw, labels)
        rows.append(raw)
        lines.append(line)
    if len(rows) < frames:
        raise InputDataError(
            f"{src.at(len(src.lines))}: the file has {len(rows):,} rows, Frames says {frames:,} (line {frames_line}): "
            "a truncated file, or a wrong Frames"
        )
    return rows, np.asarray(lines, dtype=np.int64)


def _loadtxt(body: bytes, width: int) -> np.ndarray | None:
    """numpy's parser on rows of numbers, or None where it refuses them (the careful reader then says why)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            values = np.loadtxt(io.BytesIO(body), dtype=np.float64, ndmin=2)
    except ValueError:
        return None
    return values if values.shape[1:] == (width,) else None


def _body_end(data: bytes, start: int) -> int:
    """Where the rows from `start` end: before the blanks and line ends that close the file."""
    end = len(data)
    while end > start:
        # A piece at a time: a file may end in megabytes of blanks, and data[start:].rstrip() is a copy.
        piece_start = max(start, end - 4096)
        kept = data[piece_start:end].rstrip()
        if kept:
            return piece_start + len(kept)
        end = piece_start
    return start


def _rows_at_once(data: bytes, start: int, frames: int, width: int) -> np.ndarray | None:
    """The rows from `start` on, parsed by numpy a chunk of lines at a time, when they are `frames` lines
    of `width` numbers (blanks between, no blank line); None for anything else, which the line-by-line
    reader then tells. numpy's parser makes copies of what it is given: a chunk's worth, not the body's."""
    end = _body_end(data, start)
    # Each row takes two bytes a number at least ("0 0 0\n"): a Frames that the bytes cannot hold is
    # refused before the table is reserved, so that the table stays in proportion to the file.
    if end - start < frames * 2 * width - 1:
        return None
    values = np.empty((frames, width))
    done = 0
    while start < end:
        cut = LINE_END.search(data, min(start + CHUNK_BYTES, end), end)
        stop = end if cut is None else cut.end()
        chunk = data[start:stop]
        if b"\r" in chunk:
            chunk = b"\n".join(chunk.splitlines())
        rows = chunk.count(b"\n") + (not chunk.endswith(b"\n"))
        if done + rows > frames or NOT_NUMERIC.search(chunk) is not None:
            return None
        part = _loadtxt(chunk, width)
        # numpy skips a blank line: fewer rows than lines is a blank line, for the careful reader
        if part is None or len(part) != rows:
            return None
        values[done : done + rows] = part
        done += rows
        start = stop
    return values if done == frames else None


def _checked_rows(rows: list[bytes], width: int) -> np.ndarray:
    """The careful reader's rows (each checked) parsed by numpy, ROWS_AT_ONCE rows at a time."""
    values = np.empty((len(rows), width))
    for done in range(0, len(rows), ROWS_AT_ONCE):
        part = _loadtxt(b"\n".join(rows[done : done + ROWS_AT_ONCE]), width)
        assert part is not None, "the careful reader passed rows numpy refuses"
        values[done : done + len(part)] = part
    return values


def read_rows(
    src: BvhSource, time_line: int, frames: int, frames_line: int, labels: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """The (frames, channels) numbers after Frame Time, and the line of each row. labels: how a message
    names each column's channel ("'Hips' Zrotation")."""
    first = time_line + 1
    while (raw := src.line(first)) is not None and not raw.strip():
        first += 1
    values = None if raw is None else _rows_at_once(src.data, src.start(first), frames, len(labels))
    if values is not None:
        row_lines = np.arange(first, first + frames, dtype=np.int64)
    else:
        rows, row_lines = _rows_line_by_line(src, first, frames, frames_line, labels)
        values = _checked_rows(rows, len(labels))
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        row = int(np.flatnonzero(~finite)[0])
        column = int(np.flatnonzero(~np.isfinite(values[row]))[0])
        word = src.lines[row_lines[row] - 1].split()[column].decode("ascii")
        raise InputDataError(
            f"{src.at(int(row_lines[row]))}: channel {labels[column]}: {quoted(word)} is too large"
        )
    return values, row_lines
