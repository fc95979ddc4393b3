"""What every log format shares: a look at a file's first lines (Peek), what a format asks of the CSV
reader (FormatRead), the Format class each format module instantiates, and the choice of a format for a
file: the one --format names (or that --message or --times imply), else the one whose layout the file
unmistakably has, else none (a plain CSV).
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from quatconv.errors import InputDataError, UsageError
from quatconv.io.csv import formats
from quatconv.io.csv.text import WHITESPACE, CsvSource
from quatconv.options import CsvReading, Limits, TimeOptions

if TYPE_CHECKING:
    from quatconv.io.csv.header import HeaderLine, Layout
    from quatconv.io.csv.table import RowTable

    RowsHook = Callable[[CsvSource, HeaderLine, Layout, RowTable], None]

PEEK_BYTES = 1 << 16
"""How much of a file its format is told from: the comment lines and the first row within it."""


def number(cell: str) -> float | None:
    """A cell's value if it is a finite number, else None."""
    try:
        value = float(cell)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def cells_of(text: str, delimiter: str) -> list[str]:
    """A line's cells, stripped: split at the delimiter, or at runs of blanks for WHITESPACE. No quotes:
    the formats here write none, and a format only looks at its own layout."""
    if delimiter == WHITESPACE:
        return text.split()
    return [cell.strip() for cell in text.split(delimiter)]


@dataclass(frozen=True)
class Peek:
    """A file's first lines, decoded once: the comment lines before its first row and that row."""

    name: str
    comments: tuple[str, ...]  # the text after '#' of each comment line before the first row
    row: str | None  # the first line neither blank nor a comment (None: none within PEEK_BYTES)
    line: int  # that row's line number (0 without a row)

    @classmethod
    def of(cls, src: CsvSource) -> Peek:
        head = src.data[:PEEK_BYTES]
        cut = len(src.data) > PEEK_BYTES
        text = head.removeprefix(b"\xef\xbb\xbf").decode("utf-8", errors="replace")
        lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        if cut:
            lines = lines[:-1]  # the last line may go on past PEEK_BYTES
        comments: list[str] = []
        for index, line in enumerate(lines):
            stripped = line.strip()
            if stripped.startswith("#"):
                comments.append(stripped[1:].strip())
            elif stripped:
                return cls(src.name, tuple(comments), stripped, index + 1)
        return cls(src.name, tuple(comments), None, 0)

    @property
    def last_comment(self) -> str | None:
        return self.comments[-1] if self.comments else None

    def cells(self, delimiter: str) -> list[str]:
        """The first row's cells (none without a row)."""
        return cells_of(self.row, delimiter) if self.row is not None else []

    def numbers(self, delimiter: str) -> list[float] | None:
        """The first row's values when every cell is a finite number, else None."""
        values = [number(cell) for cell in self.cells(delimiter)]
        return None if not values or None in values else [v for v in values if v is not None]


@dataclass(frozen=True)
class Request:
    """What a format prepares a read from: the source, its first lines, and the options given."""

    src: CsvSource
    peek: Peek
    reading: CsvReading
    time: TimeOptions
    limits: Limits
    length_unit: str | None = None  # the translations' unit given (a Motive export's header says its own)


@dataclass(frozen=True)
class FormatRead:
    """How the CSV reader reads a file of a format: the reading and time options with what the format
    fills in (where the command line did not say), the time unit the format defines and why (the read
    line shows it), and, where the file lacks them, its bytes with each row's time (KITTI), or steps on
    the rows as read, before the time and dropout rules: their times from two columns (ROS 2's sec +
    nanosec), rows the format says hold no rotation (an Imu's -1 covariance). An app export (io/csv/apps)
    names the app whose header the file must have; a format that states its length unit gives it, and
    the notes its header gave (a Motive export's assets that are not read)."""

    name: str
    description: str  # what the read line says of it, e.g. "TUM RGB-D trajectory: '...'"
    reading: CsvReading
    time: TimeOptions
    unit: tuple[str, str] | None = None  # (time unit, why) when the format defines the unit
    data: bytes | None = None  # the bytes to read instead of the file's (line for line the same rows)
    rows: tuple[RowsHook, ...] = ()  # each changes the table's values in place, in order
    files: tuple[str, ...] = ()  # other files read (KITTI's times)
    recognised: bool = False  # told from the file's own lines, not by --format
    app: str | None = None  # an app export's name (apps.APP_NAMES): its header is the app's, read so
    lengths: tuple[str, str] | None = None  # (unit, why) of the translations, when the format says
    notes: tuple[tuple[str, str], ...] = ()  # (code, message) of what the format's header said
    standalone: bool = False  # the description is the read line's whole phrase (a Motive export's says
    # its version, frame rate and rotation type), not a gloss after "format NAME"


class Format(ABC):
    """A log format: what it is called, how its files are recognised, and how they are read."""

    name: ClassVar[str]
    own_header: ClassVar[bool] = False
    """Whether its files' header cannot be replaced (Motive's header rows): recognised even when --header
    names the columns, so that prepare refuses it rather than the file being misread."""

    def recognises(self, peek: Peek) -> bool:
        """Whether the file's first lines are this format's layout beyond doubt (default: never; the
        format is then used only when named)."""
        return False

    def suggestion(self, peek: Peek) -> str | None:
        """For a file with no header whose first row might be this format's: a hint for the message."""
        return None

    @abstractmethod
    def prepare(self, request: Request) -> FormatRead:
        """How to read the file, checked against its first lines (InputDataError where they are not
        this format's layout; UsageError where an option it needs is missing)."""


def filled(reading: CsvReading, **values: object) -> CsvReading:
    """reading with each of values where the command line gave none; columns merged, the given win."""
    changes: dict[str, object] = {}
    for name, value in values.items():
        if name == "columns":
            assert isinstance(value, Mapping)
            changes[name] = {**value, **(reading.columns or {})}
        elif getattr(reading, name) is None:
            changes[name] = value
    return dataclasses.replace(reading, **changes)  # type: ignore[arg-type]


def choose(
    src: CsvSource,
    peek: Peek,
    reading: CsvReading,
    time: TimeOptions,
    limits: Limits,
    length_unit: str | None = None,
) -> FormatRead | None:
    """The format a file is read in: the one named (reading.format), or implied by an option only one
    format takes (message: ros2, times: kitti), else the one that recognises the file; None for none,
    and for a file whose columns reading.header names (the user said what they are), unless its format
    has its own header (Format.own_header). A named format checks the file is its layout, and a file
    another format recognises is not read as this one."""
    request = Request(src, peek, reading, time, limits, length_unit)
    name = reading.format or ("ros2" if reading.message else "kitti" if time.times else None)
    if name is not None:
        named = formats.load(name)
        said = (
            ("format", name)
            if reading.format
            else ("message", reading.message)
            if reading.message
            else ("times", time.times)
        )
        other = next(
            (fmt for fmt in formats.every() if fmt.name != named.name and fmt.recognises(peek)), None
        )
        try:
            prepared = named.prepare(request)
        except (InputDataError, UsageError) as exc:
            if other is None:
                raise
            # "A row has 41 cells" (or "name the type with --message") is true; that the file is a ROS 1
            # log is what helps. The error keeps its kind (and exit code).
            said_too = f"{exc}; {_other_format(other, said)}"
            if isinstance(exc, UsageError):
                raise UsageError(said_too, param=exc.param, params=_params(exc.params, said)) from None
            raise InputDataError(said_too, params=_params(exc.params, said)) from None
        if other is not None:  # its own checks passed (a TUM file may have any header); it would misread
            given = f"`{said[0]}={said[1]}`" + ("" if said[0] == "format" else f" (format {named.name})")
            raise InputDataError(
                f"{src.at(peek.line or None)}: {given} reads {formats.FORMATS[named.name]}; "
                f"{_other_format(other, said)}",
                params=_params((), said),
            )
        return prepared
    found = [
        fmt for fmt in formats.every() if (reading.header is None or fmt.own_header) and fmt.recognises(peek)
    ]
    if len(found) > 1:
        names = " and ".join(fmt.name for fmt in found)
        raise InputDataError(
            f"{src.at(peek.line or None)}: the file could be read as {names}: say which with `format=NAME`",
            params=("format",),
        )
    if not found:
        return None
    return dataclasses.replace(found[0].prepare(request), recognised=True)


def _other_format(other: Format, said: tuple[str, Any]) -> str:
    """What to say of a file whose first lines are beyond doubt another format's than the one the option
    `said` (name, value) names: format, or message for ros2 and times for kitti, which imply theirs."""
    option, value = said
    instead = f"say `format={other.name}`" + ("" if option == "format" else f" without `{option}={value}`")
    return (
        f"the file's first lines are those of another format, {other.name} ({formats.FORMATS[other.name]}): "
        f"{instead}, or leave the format out to have it recognised"
    )


def _params(params: tuple[str, ...], said: tuple[str, Any]) -> tuple[str, ...]:
    return tuple(dict.fromkeys((*params, said[0], "format")))


def headerless_hint(peek: Peek) -> str:
    """What the formats suggest for a file whose first row is numbers ("" when none does)."""
    hints = [hint for fmt in formats.every() if (hint := fmt.suggestion(peek))]
    return "".join(f"; {hint}" for hint in hints)
