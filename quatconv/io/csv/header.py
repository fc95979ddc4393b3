"""The header of a CSV: where it is, its delimiter, which column is which, and the rotation representation
(with the --euler and unit options it needs).

The first non-comment row is the header, unless the last `#` comment line before it names its columns or
--header gives them; column names are matched case-insensitively with their decorations stripped
(names.py). Every error names the header's line (or --header).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

from quatconv.core import rotations
from quatconv.defaults import COLUMN_NAMES, REPRESENTATIONS, VECTOR_COLUMNS, resolve_euler
from quatconv.errors import InputDataError, UsageError, quoted
from quatconv.io.csv import apps
from quatconv.io.csv.agreement import Convention
from quatconv.io.csv.angle_names import tait_bryan_axes
from quatconv.io.csv.bodies import BODY_COLUMNS, Body, group_bodies, split_body
from quatconv.io.csv.names import TAIT_BRYAN_WORDS, angle_unit, canonical, resolve
from quatconv.io.csv.text import (
    RUN_CHARS,
    SHOWN_HEADERS,
    WHITESPACE,
    CsvSource,
    cell_runs,
    cells,
    decoded_lines,
    listed,
    shown,
)

DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab", WHITESPACE: "space"}


@dataclass(frozen=True)
class HeaderLine:
    """The header row: lines before it, its text, its delimiter, and where the body starts in the raw bytes.

    A header in a `#` comment line has its text after the `#`; a header --header gave (given) is the
    names joined by the delimiter, and stands just before the first row, which is data."""

    index: int  # lines before the header (comments and blank lines); -1 before line 1 for a given header
    text: str
    body_start: int  # byte offset of the first row after the header; -1 when the file had to be decoded
    delimiter: str = ","
    given: bool = False

    @property
    def line(self) -> int:
        return self.index + 1

    @property
    def place(self) -> int:
        """The line messages about the header name: 0 for one --header gave (CsvSource.at says so)."""
        return 0 if self.given else self.line


def _lines_with_offsets(src: CsvSource) -> Iterator[tuple[int, str, int]]:
    """(index, text, offset just past the line) of each line; offsets are of the raw bytes when they are
    plain ASCII (what the fast parser reads), else -1."""
    data = src.data
    # Lone CR line ends and NUL bytes (UTF-16 without a BOM) are for the careful reader, which decodes.
    lone_cr = b"\r" in data and data.count(b"\r") != data.count(b"\r\n")
    if data.isascii() and not lone_cr and b"\x00" not in data:
        start, index = 0, 0
        while start < len(data):
            end = data.find(b"\n", start)
            end = len(data) if end < 0 else end
            yield index, data[start:end].decode("ascii").rstrip("\r"), end + 1
            start, index = end + 1, index + 1
        return
    for index, text in enumerate(decoded_lines(src)):
        yield index, text, -1


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _comment_header(src: CsvSource, comment: str, row: str, delimiter: str, line: int) -> bool:
    """Whether a comment line (its text after the `#`) is the header of the row after it: the row holds
    a number and no column name, and the comment splits into as many cells, names all, one of them a
    column quatconv knows. A comment of prose stays a comment."""
    if len(row) > RUN_CHARS or len(comment) > RUN_CHARS:
        return False
    row_cells = [_clean(c) for c in cells(src, line + 1, row, delimiter)]
    names = [_clean(c) for c in cells(src, line, comment, delimiter)]
    if len(names) != len(row_cells) or any(canonical(c) is not None for c in row_cells):
        return False
    if not any(_is_number(c) for c in row_cells):
        return False
    return all(n and not _is_number(n) for n in names) and any(canonical(n) is not None for n in names)


def _all_numbers(src: CsvSource, row: str, delimiter: str, line: int) -> bool:
    """Whether a row is all numbers: a first row like that is data, and the file has no header."""
    if len(row) > RUN_CHARS:
        return False
    return all(c and _is_number(c) for c in (_clean(c) for c in cells(src, line, row, delimiter)))


def _headerless(src: CsvSource, row: str, delimiter: str, line: int, hint: str = "") -> InputDataError:
    """The error for a file whose first row is all numbers: it has no header, and --header names one (a
    log format may fit it too: the hint says which)."""
    count = len(cells(src, line, row, delimiter))
    return InputDataError(
        f"{src.at(line)}: the first row {shown(row)} is all numbers, so the file has no header; name its "
        f"{count} columns with --header NAME,NAME,... (e.g. --header time,tx,ty,tz,qx,qy,qz,qw){hint}"
    )


def locate_header(
    src: CsvSource, delimiter: str | None = None, given: Sequence[str] | None = None, hint: str = ""
) -> HeaderLine:
    """The header row and the delimiter (given, else detected from the first row that is not blank or a
    comment). That row is the header, unless --header gave the names (it is then data) or the last
    comment line before it is its header (_comment_header). A first row of numbers without --header is
    an error that suggests it (and what hint adds)."""
    found = _find_header(src, delimiter, given)
    if isinstance(found, HeaderLine):
        return found
    raise _headerless(src, *found, hint)


def has_header(src: CsvSource, delimiter: str) -> bool:
    """Whether the file names its columns (a header row, or a `#` comment line naming them), rather than
    starting with a row of numbers."""
    return isinstance(_find_header(src, delimiter, None), HeaderLine)


def _find_header(
    src: CsvSource, delimiter: str | None, given: Sequence[str] | None
) -> HeaderLine | tuple[str, str, int]:
    """locate_header's search: the header, or (row, delimiter, line) of a first row of numbers."""
    last_comment: tuple[int, str, int] | None = None
    starts = 0  # the offset of the line after the previous one
    for index, text, end in _lines_with_offsets(src):
        stripped = text.strip()
        if stripped.startswith("#"):
            last_comment = (index, stripped[1:], end)
        if not stripped or stripped.startswith("#"):
            starts = end
            continue
        line = index + 1
        if delimiter is None:
            delimiter = detect_delimiter(src, text, line)
        elif delimiter not in DELIMITERS:
            raise ValueError(f"delimiter must be one of comma, semicolon, tab, space, got {delimiter!r}")
        if given:
            names = [name.strip() for name in given]
            return HeaderLine(index - 1, delimiter.join(names), starts if end >= 0 else -1, delimiter, True)
        if last_comment is not None and _comment_header(src, last_comment[1], text, delimiter, line - 1):
            at, comment, past = last_comment
            return HeaderLine(at, comment, past, delimiter)
        if _all_numbers(src, text, delimiter, line):
            return text, delimiter, line
        return HeaderLine(index, text, end, delimiter)
    raise InputDataError(f"{src.at(None)}: empty file: expected a header row and keyframe rows")


def detect_delimiter(src: CsvSource, header: str, line: int) -> str:
    """The delimiter of a line: the commonest of comma, semicolon and tab; else runs of blanks between
    cells (TUM, KITTI); else an error."""
    counts = {d: header.count(d) for d in (",", ";", "\t")}
    best = max(counts, key=lambda d: counts[d])
    if counts[best] > 0:
        return best
    if WHITESPACE in header.strip():
        return WHITESPACE
    raise InputDataError(
        f"{src.at(line)}: the header {shown(header)} has a single column; expected columns separated "
        "by commas, semicolons, tabs or spaces (or say which with --delimiter)"
    )


def _clean(cell: str) -> str:
    """A header cell as quatconv reads the name: blanks and quotes around it stripped."""
    return cell.strip().strip('"').strip()


@dataclass
class HeaderCells:
    """What quatconv keeps of a header's cells: how many there are, the first few (for messages), and
    the cells whose names it looks for, by position. Never a list of every cell: a header may hold 50
    million, and the columns quatconv does not know are only counted.

    `cells[i]` is the cell at a position `positions` lists (blanks and quotes stripped).
    """

    count: int = 0
    first: list[str] = field(default_factory=list)  # the first SHOWN_HEADERS cells
    positions: dict[str, list[int]] = field(default_factory=dict)  # lowered name -> its first positions
    counts: Counter[str] = field(default_factory=Counter)  # lowered name -> cells of that name
    cells: dict[int, str] = field(default_factory=dict)
    meaning: dict[str, str | None] = field(default_factory=dict)  # lowered name -> canonical column
    splits: set[str] = field(default_factory=set)  # lowered names that name a column of a body (bodies.py)
    partner: dict[str, str] = field(default_factory=dict)  # lowered nanoseconds half -> its seconds half

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, position: int) -> str:
        return self.cells[position]

    def listed(self) -> str:
        """The names for a message: the first few, and how many more."""
        return listed(self.first, self.count)


def split_header(
    src: CsvSource, line: int, text: str, delimiter: str, names: set[str], keep: int
) -> HeaderCells:
    """The header's cells (csv module rules, `text.cells`) a run at a time, keeping the first `keep`
    positions of each lowered name that is in names or names a canonical column (names.canonical) or a
    column of a body (bodies.split_body), and what each such name means; in C loops but for the distinct
    cells of each run."""
    header = HeaderCells()
    for run in cell_runs(src, line, text, delimiter, quotes=True):
        if len(header.first) < SHOWN_HEADERS:
            header.first += [_clean(cell) for cell in run[: SHOWN_HEADERS - len(header.first)]]
        found: dict[str, list[int]] = {}  # this run's positions of each name, of all its spellings
        for raw in set(run):
            cleaned = _clean(raw)
            name = cleaned.lower()
            if name not in header.meaning:
                meaning = canonical(cleaned)
                of_body = split_body(cleaned) is not None
                if meaning is None and name not in names and not of_body:
                    continue
                header.meaning[name] = meaning
                if of_body:
                    header.splits.add(name)
            header.counts[name] += run.count(raw)
            at = found.setdefault(name, [])
            i = -1
            for _ in range(keep - len(header.positions.get(name, ()))):
                try:
                    i = run.index(raw, i + 1)
                except ValueError:
                    break
                at.append(header.count + i)
                header.cells[header.count + i] = cleaned
        for name, at in found.items():
            kept = header.positions.setdefault(name, [])
            kept += sorted(at)[: keep - len(kept)]  # later runs only add later positions
        header.count += len(run)
    return header


EULER_COLUMNS = frozenset((*REPRESENTATIONS["euler"], *REPRESENTATIONS["euler-sequence"]))
NEGATABLE = frozenset(c for c in COLUMN_NAMES if c not in ("time", "node", "nanosec"))
"""Columns --columns may read negated (`rz=-yaw`): a rotation's, translation's or scale's."""


def _negations(columns: Mapping[str, str] | None) -> tuple[dict[str, str], frozenset[str]]:
    """--columns NAME=HEADER with a leading `-` on the header: that column is read negated (`rz=-yaw`).

    >>> _negations({"rz": "-yaw", "time": "t"})
    ({'rz': 'yaw', 'time': 't'}, frozenset({'rz'}))
    """
    plain: dict[str, str] = {}
    negated = set()
    for name, header in (columns or {}).items():
        text = header.strip()
        if text.startswith("-") and text[1:].strip():
            if name not in NEGATABLE:
                raise ValueError(
                    f"--columns: {name}={text}: only rotation, translation and scale columns can be negated"
                )
            text = text[1:].strip()
            negated.add(name)
        plain[name] = text
    return plain, frozenset(negated)


def _told_columns(
    src: CsvSource, headers: HeaderCells, line: int, told: dict[str, str], by: dict[str, str]
) -> dict[str, int]:
    """The columns --columns or an app names: canonical name -> index, each header found and used once;
    by: canonical name -> who named it ("--columns", or the app)."""
    found: dict[str, int] = {}
    for name, header in told.items():
        if name not in COLUMN_NAMES:
            raise ValueError(
                f"--columns: unknown column name {name!r}; known names: {', '.join(COLUMN_NAMES)}"
            )
        matches = headers.positions.get(header.strip().lower(), [])
        if not matches:
            raise InputDataError(
                f"{src.at(line)}: {by[name]} maps {name} to {shown(header)}, but the header has no such "
                f"column; it has: {headers.listed()}"
            )
        found[name] = matches[0]
    shared = [h for h in sorted(set(found.values())) if list(found.values()).count(h) > 1]
    if shared:
        names = [n for n, i in found.items() if i == shared[0]]
        raise ValueError(
            f"--columns: {' and '.join(names)} both map to the column {quoted(headers[shared[0]])}"
        )
    return found


def _candidates(headers: HeaderCells, name: str, claimed: set[int], placed: Mapping[str, str]) -> list[int]:
    """The positions of the cells whose names mean the canonical column name (names.canonical), a yaw,
    pitch or roll the Euler sequence placed on its axis (placed: word -> canonical column) among them."""
    meanings = {name, *(word for word, column in placed.items() if column == name)}
    return sorted(
        i
        for lowered, meaning in headers.meaning.items()
        if meaning in meanings
        for i in headers.positions.get(lowered, [])
        if i not in claimed
    )


def _resolve_meanings(headers: HeaderCells) -> None:
    """The meanings that depend on the cells beside them (names.resolve: rotation quaternions, stamps)."""
    cells = {
        lowered: (headers[positions[0]], headers.meaning.get(lowered))
        for lowered, positions in headers.positions.items()
        if positions
    }
    changed, headers.partner = resolve(cells)
    headers.meaning.update(changed)


def _names_of(headers: HeaderCells) -> apps.HeaderNames:
    written = {
        lowered: headers[positions[0]] for lowered, positions in headers.positions.items() if positions
    }
    return apps.HeaderNames(headers.first, written)


def _app(src: CsvSource, headers: HeaderCells, line: int, name: str | None) -> apps.App | None:
    """The app format named (it must match the header), or the one the header is recognised as."""
    names = _names_of(headers)
    if name is None:
        return apps.recognize(names)
    app = apps.by_name(name)
    if not app.recognizes(names):
        raise InputDataError(app.not_its_header(src.at(line), headers.listed()))
    return app


@dataclass
class Mapped:
    """Which cell is which canonical column, and what decided it."""

    headers: HeaderCells
    found: dict[str, int]
    given: frozenset[str]  # the canonical names --columns gave
    negated: frozenset[str]
    app: apps.App | None
    unplaced: list[int]  # positions of yaw, pitch, roll cells whose axis nothing decided
    ambiguous: dict[str, list[int]] = field(default_factory=dict)  # a column two or more cells could be


def _map_columns(
    src: CsvSource,
    text: str,
    delimiter: str,
    line: int,
    columns: Mapping[str, str] | None,
    euler: str | None = None,
    app_name: str | None = None,
) -> Mapped:
    """The header's cells, and canonical column name -> index in the row: the columns --columns gives,
    those of the app format the header is (its quaternion left out when --columns picks Euler angles),
    then every other canonical name found by the names rule. The columns that two or more cells could be
    are left in Mapped.ambiguous: an error, unless the cells are bodies' columns."""
    explicit, negated = _negations(columns)
    names = {h.strip().lower() for h in explicit.values()} | apps.KEEP
    # Enough positions of each name to find two that --columns did not claim, and to list a few.
    headers = split_header(src, line, text, delimiter, names, len(explicit) + SHOWN_HEADERS)
    _resolve_meanings(headers)
    app = _app(src, headers, line, app_name)
    told = app.columns(_names_of(headers)) if app is not None else {}
    if EULER_COLUMNS & set(explicit):  # --columns picks the angles: the app's quaternion is not read
        told = {n: h for n, h in told.items() if n not in REPRESENTATIONS["quat"]}
    by = {
        **dict.fromkeys(told, f"the {app.title} layout" if app else ""),
        **dict.fromkeys(explicit, "--columns"),
    }
    found = _told_columns(src, headers, line, {**told, **explicit}, by)
    axes = tait_bryan_axes(euler) if euler is not None else None
    placed = {word: f"r{axes[word]}" for word in TAIT_BRYAN_WORDS} if axes else {}
    claimed = set(found.values())
    ambiguous: dict[str, list[int]] = {}
    for name in COLUMN_NAMES:
        if name in found:
            continue
        matches = _candidates(headers, name, claimed, placed)
        if name == "time" and not matches:  # a frame-number column, read in frames (io/csv/timeunit.py)
            matches = _candidates(headers, "frame", claimed, placed)
        if len(matches) > 1:
            ambiguous[name] = matches
        elif matches:
            found[name] = matches[0]
    _keep_paired_nanoseconds(headers, found, explicit)
    unplaced = (
        [] if placed else _candidates(headers, "", set(found.values()), dict.fromkeys(TAIT_BRYAN_WORDS, ""))
    )
    return Mapped(headers, found, frozenset(explicit), negated, app, unplaced, ambiguous)


def _ambiguity(
    src: CsvSource, line: int, headers: HeaderCells, name: str, matches: list[int]
) -> InputDataError:
    return InputDataError(
        f"{src.at(line)}: two columns could be the {name} column: "
        f"{', '.join(quoted(headers[i]) for i in matches)}; rename one or pick one with --columns {name}=HEADER"
    )


def _check_named_once(src: CsvSource, line: int, headers: HeaderCells, used: list[int]) -> None:
    duplicate = sorted(headers[i].lower() for i in used if headers.counts[headers[i].lower()] > 1)
    if duplicate:
        raise InputDataError(f"{src.at(line)}: the header names the column {quoted(duplicate[0])} twice")


def _keep_paired_nanoseconds(headers: HeaderCells, found: dict[str, int], given: Mapping[str, str]) -> None:
    """A nanoseconds column the names rule found counts only beside its own seconds as the time column
    (one --columns names is kept as given)."""
    if "nanosec" not in found or "nanosec" in given:
        return
    seconds = headers.partner.get(headers[found["nanosec"]].lower())
    if "time" not in found or headers[found["time"]].lower() != seconds:
        del found["nanosec"]


def _representation(
    src: CsvSource, mapped: Mapped, line: int, euler: str | None, whose: str = ""
) -> tuple[str, list[int]]:
    """The rotation representation, and the positions of another one's columns left unread: a file with a
    quaternion and Euler angles of the same rotation is read from the quaternion, which needs no
    convention, unless --columns picks the angles. whose: "body 'X': ", to say whose columns they are."""
    found, headers = mapped.found, mapped.headers
    complete = [rep for rep, cols in REPRESENTATIONS.items() if all(c in found for c in cols)]
    unused: list[int] = []
    euler_found = [c for c in REPRESENTATIONS["euler"] if c in found]
    if "quat" in complete and euler_found:
        drop = "quat" if EULER_COLUMNS & mapped.given else "euler"
        unused = [found.pop(c) for c in REPRESENTATIONS[drop] if c in found]
        complete = [rep for rep in complete if rep != drop]
    partial = {
        rep: [c for c in cols if c not in found]
        for rep, cols in REPRESENTATIONS.items()
        if rep not in complete and any(c in found for c in cols)
    }
    if complete and set(found) & set(REPRESENTATIONS["axis-angle"]) == {"angle"}:
        # A lone 'angle' column beside a complete representation is some other data, not half an axis-angle.
        partial.pop("axis-angle", None)
    if partial:
        rep, missing = next(iter(partial.items()))
        raise InputDataError(
            f"{src.at(line)}: {whose}{rep} columns are incomplete: missing {', '.join(missing)} "
            f"(the header has: {headers.listed()})"
        )
    if len(complete) > 1:
        shown_reps = "; ".join(f"{rep} ({' '.join(REPRESENTATIONS[rep])})" for rep in complete)
        raise InputDataError(
            f"{src.at(line)}: {whose}the header holds more than one rotation representation: {shown_reps}; "
            "keep one, or map the columns to use with --columns"
        )
    if not complete:
        _no_representation(src, mapped, line, euler, whose)
    _check_time_and_vectors(src, found, headers, line, whose)
    return complete[0], sorted(unused + mapped.unplaced)


def _no_representation(src: CsvSource, mapped: Mapped, line: int, euler: str | None, whose: str) -> None:
    """The error for a header with no complete rotation: yaw, pitch and roll whose axes want --euler, or
    no rotation columns at all."""
    headers = mapped.headers
    if mapped.unplaced:
        cells = ", ".join(quoted(headers[i]) for i in mapped.unplaced)
        why = (
            f"--euler {euler} turns about {euler[0].lower()} twice and names no yaw, pitch and roll"
            if euler is not None
            else "which axis each turns about depends on the Euler sequence"
        )
        raise UsageError(
            f"{src.at(line)}: the header has Euler angles {cells}, and {why}: pass --euler SEQ with a "
            "Tait-Bryan sequence (e.g. ZYX: yaw about z first, or xyz: roll about x first), or name the "
            "axes with --columns rx=HEADER,ry=HEADER,rz=HEADER"
        )
    expected = "; ".join(f"{rep}: {' '.join(cols)}" for rep, cols in REPRESENTATIONS.items())
    raise InputDataError(
        f"{src.at(line)}: {whose}no rotation columns found in the header ({headers.listed()}); expected one "
        f"of {expected}"
    )


def _check_time_and_vectors(
    src: CsvSource, found: dict[str, int], headers: HeaderCells, line: int, whose: str = ""
) -> None:
    if "time" not in found:
        raise InputDataError(
            f"{src.at(line)}: no time column (named time, t, timestamp or stamp, units and prefixes aside; map another with --columns time=HEADER); "
            f"the header has: {headers.listed()}"
        )
    for path, cols in VECTOR_COLUMNS.items():
        present = [c for c in cols if c in found]
        if present and len(present) != len(cols):
            missing = [c for c in cols if c not in found]
            raise InputDataError(
                f"{src.at(line)}: {whose}{path} columns are incomplete: missing {', '.join(missing)}"
            )


@dataclass(frozen=True)
class Layout:
    """Which column is which: the header's cells, canonical name -> index, the representation; how the
    header decided it (the app it is from, negated and placed columns, unread columns, the angle unit the
    names give); and in a wide layout, each body's columns."""

    line: int  # the header's line
    delimiter: str
    headers: HeaderCells
    found: dict[str, int]
    representation: str
    negated: frozenset[str] = frozenset()  # canonical columns read negated (--columns rz=-yaw)
    app: apps.App | None = None
    app_forced: bool = False  # named by the caller, not recognised from the header
    placed: dict[str, str] = field(default_factory=dict)  # canonical column -> the yaw/pitch/roll cell in it
    unused: tuple[int, ...] = ()  # positions of another representation's cells, not read
    conventions: tuple[Convention, ...] = ()  # the app's conventions for those cells (agreement.py)
    named_unit: tuple[bool, tuple[str, ...]] | None = None  # (degrees, the cells that say so)
    # A wide layout's bodies side by side (bodies.py), one node each; found then holds the time column and
    # the first body's columns, the names every body has. Empty: one node, or a node column.
    bodies: tuple[Body, ...] = ()

    @property
    def rep_columns(self) -> tuple[str, ...]:
        return REPRESENTATIONS[self.representation]

    @property
    def node_index(self) -> int | None:
        return self.found.get("node")

    @property
    def ncols(self) -> int:
        return len(self.headers)

    @property
    def channels(self) -> int:
        """The tracks each node gets: its rotation, and translation and scale where the header has them."""
        return 1 + sum(cols[0] in self.found for cols in VECTOR_COLUMNS.values())

    @cached_property
    def checked(self) -> dict[str, int]:
        """The cells the conventions compare with the quaternion: header as written -> index."""
        cells = dict.fromkeys(header for c in self.conventions for header, _ in c.angles)
        return {h: self.headers.positions[h.lower()][0] for h in cells}

    @cached_property
    def numeric_names(self) -> list[str]:
        """The columns read as numbers, in the order of the row table's columns: time, the rotation's, the
        vectors', the checked angle cells' (`check0` ..) and a stamp's nanoseconds."""
        vectors = [c for cols in VECTOR_COLUMNS.values() for c in cols if c in self.found]
        checks = [f"check{k}" for k in range(len(self.checked))]
        return [
            "time",
            *self.rep_columns,
            *vectors,
            *checks,
            *(["nanosec"] if "nanosec" in self.found else []),
        ]

    @cached_property
    def numeric(self) -> dict[str, int]:
        """numeric_names -> index in the row."""
        columns = {**self.found, **{f"check{k}": i for k, i in enumerate(self.checked.values())}}
        return {n: columns[n] for n in self.numeric_names}

    @cached_property
    def parse_columns(self) -> list[int]:
        """The row's columns the parsers read as numbers, in the order of their table: numeric_names, or
        in a wide layout the time column and then each body's numeric_names after it (io/csv/table.py
        makes that one row per body)."""
        if not self.bodies:
            return list(self.numeric.values())
        names = self.numeric_names[1:]
        return [self.found["time"], *(body.found[n] for body in self.bodies for n in names)]

    @property
    def channel_columns(self) -> list[int]:
        """The row's columns of rotations, translations and scales: where a blank cell is a dropout (not a
        checked angle cell's, nor a stamp's nanoseconds)."""
        names = [n for n in self.numeric_names[1:] if not n.startswith("check") and n != "nanosec"]
        if not self.bodies:
            return [self.found[n] for n in names]
        return [body.found[n] for body in self.bodies for n in names]

    def header_of(self, name: str, body: int | None = None) -> str:
        """The header cell of a canonical column (of the body of that index, in a wide layout)."""
        if body is not None and self.bodies and name != "time":
            return self.headers[self.bodies[body].found[name]]
        return self.headers[self.found[name]]

    def column_of(self, header: str) -> int:
        """The row table's column of a checked angle cell."""
        return self.numeric_names.index(f"check{list(self.checked).index(header)}")


def _named_unit(
    src: CsvSource, headers: HeaderCells, found: dict[str, int], representation: str, line: int
) -> tuple[bool, tuple[str, ...]] | None:
    """The angle unit the rotation columns' names give (`roll_deg`, `yaw [deg]`, `motionYaw(rad)`): (degrees,
    the cells that say it), None when none does; names that disagree are an error."""
    angles = {"axis-angle": ("angle",)}.get(representation, REPRESENTATIONS[representation])
    if representation in ("quat", "matrix"):
        return None
    said = {headers[found[c]]: angle_unit(headers[found[c]]) for c in angles}
    units = {u for u in said.values() if u is not None}
    if len(units) > 1:
        raise InputDataError(
            f"{src.at(line)}: the rotation columns' names give different angle units: "
            + ", ".join(f"{quoted(h)} ({u})" for h, u in said.items() if u)
        )
    if not units:
        return None
    return units.pop() == "deg", tuple(h for h, u in said.items() if u)


def read_layout(
    src: CsvSource,
    header: HeaderLine,
    columns: Mapping[str, str] | None,
    euler: str | None = None,
    app: str | None = None,
) -> Layout:
    """The header's cells, columns and representation: one node's, or a wide layout's bodies (bodies.py).
    euler: the --euler sequence or preset, which places yaw, pitch and roll columns; app: an app format's name (apps.APP_NAMES) the header must be, None
    to recognise one from the header."""
    line = header.place
    sequence = resolve_euler(euler) if euler is not None else None
    if sequence is not None:
        rotations.parse_euler_seq(sequence)
    mapped = _map_columns(src, header.text, header.delimiter, line, columns, sequence, app)
    wide = _wide_layout(src, header.delimiter, line, mapped, columns or {})
    if wide is not None:
        return wide
    if mapped.ambiguous:
        raise _ambiguity(src, line, mapped.headers, *next(iter(mapped.ambiguous.items())))
    _check_named_once(src, line, mapped.headers, list(mapped.found.values()))
    representation, unused = _representation(src, mapped, line, sequence)
    headers, found = mapped.headers, mapped.found
    conventions: tuple[Convention, ...] = ()
    if mapped.app is not None and representation == "quat":
        conventions = mapped.app.conventions(_names_of(headers), {n: headers[i] for n, i in found.items()})
    placed: dict[str, str] = {
        c: headers[found[c]]
        for c in ("rx", "ry", "rz")
        if c in found
        and c not in mapped.given  # --columns put it there, not the sequence
        and headers.meaning.get(headers[found[c]].lower()) in TAIT_BRYAN_WORDS
    }
    return Layout(
        line,
        header.delimiter,
        headers,
        found,
        representation,
        mapped.negated,
        mapped.app,
        app is not None,
        placed,
        tuple(unused),
        conventions,
        _named_unit(src, headers, found, representation, line),
    )


def _wide_layout(
    src: CsvSource, delimiter: str, line: int, mapped: Mapped, explicit: Mapping[str, str]
) -> Layout | None:
    """The layout of a header whose cells name bodies' columns (bodies.py), or None for one node: no cell
    names a column only with its body, and no column's candidates are told apart by their bodies; or no
    body has a whole rotation (`target_tx` or `steering_angle` beside the file's quaternion are other
    data); or --columns mapped a rotation column (the file is then read as one node)."""
    headers, found, ambiguous = mapped.headers, mapped.found, mapped.ambiguous
    splits = {i: headers[i] for name in headers.splits for i in headers.positions[name]}
    plain = any(headers.meaning[headers[i].lower()] is None for i in splits)
    resolved = bool(ambiguous) and all(
        name in BODY_COLUMNS and all(i in splits for i in at) for name, at in ambiguous.items()
    )
    if not (plain or resolved) or any(name in BODY_COLUMNS for name in explicit):
        return None
    bodies, clashes = group_bodies(splits)
    if not any(body.turns for body in bodies):
        return None
    for name, at in ambiguous.items():
        if name not in BODY_COLUMNS:
            raise _ambiguity(src, line, headers, name, at)
    shared = [name for name, i in found.items() if name != "time" and i not in splits]
    if shared:
        raise InputDataError(
            f"{src.at(line)}: column(s) {', '.join(quoted(headers[found[n]]) for n in shared)} name no body, "
            f"beside the columns of bodies {', '.join(quoted(b.name) for b in bodies[:5])}: a wide layout "
            "(one node per body) names each body in each of its columns, and a node column does not go with it; "
            "to read the file as one node, pick its rotation with --columns (e.g. --columns qw=HEADER)"
        )
    _check_named_once(src, line, headers, [i for b in bodies for i in b.found.values()])
    if clashes:
        owner, column, at = clashes[0]
        raise InputDataError(
            f"{src.at(line)}: two columns could be the {column} column of body {quoted(owner)}: "
            f"{', '.join(quoted(headers[i]) for i in at)}; rename one"
        )
    if "time" not in found:
        _check_time_and_vectors(src, found, headers, line)  # the error: no time column
    time = {"time": found["time"]}
    reps = [
        _representation(
            src,
            replace(mapped, found={**time, **b.found}, unplaced=[]),
            line,
            None,
            f"body {quoted(b.name)}: ",
        )[0]
        for b in bodies
    ]
    first = bodies[0]
    for body, rep in zip(bodies, reps, strict=True):
        if rep != reps[0] or set(body.found) != set(first.found):
            raise InputDataError(
                f"{src.at(line)}: body {quoted(body.name)} has columns {body.header_names(headers.cells, COLUMN_NAMES)}"
                f" and body {quoted(first.name)} {first.header_names(headers.cells, COLUMN_NAMES)}: every body of a "
                "wide layout needs the same columns (the same rotation, and translation or scale in all or none)"
            )
    layout = Layout(line, delimiter, headers, {**time, **first.found}, reps[0], bodies=tuple(bodies))
    _check_named_once(src, line, headers, layout.parse_columns)
    return layout


@dataclass(frozen=True)
class Angles:
    """How the rotation columns' angles read: the Euler sequence (and the preset it came from), the unit
    (and whether the column names gave it)."""

    euler: str | None
    euler_preset: str | None
    degrees: bool | None  # as given, or as the names say: None when nothing did
    unit_from_names: bool = False

    def for_info(self, layout: Layout) -> tuple[str | None, str | None, bool | None]:
        """(euler, euler_preset, degrees) as CsvInfo reports them: only where the representation has them."""
        euler_input = layout.representation in ("euler", "euler-sequence")
        has_unit = euler_input or layout.representation in ("axis-angle", "rotvec")
        return (
            self.euler if euler_input else None,
            self.euler_preset if euler_input else None,
            self.degrees if has_unit else None,
        )


def _angle_unit(src: CsvSource, layout: Layout, degrees: bool | None) -> tuple[bool | None, bool]:
    """(the unit in effect, whether the column names gave it): --degrees/--radians contradicting the
    names is an error."""
    if layout.named_unit is None:
        return degrees, False
    named, cells = layout.named_unit
    if degrees is not None and degrees != named:
        raise UsageError(
            f"{src.at(layout.line)}: --{'degrees' if degrees else 'radians'} contradicts the column names, "
            f"which say {'degrees' if named else 'radians'} ({', '.join(quoted(c) for c in cells)}); drop "
            "the option, or map other columns with --columns"
        )
    return named, degrees is None


def read_angles(
    src: CsvSource, layout: Layout, node: str | None, euler: str | None, degrees: bool | None
) -> Angles:
    """The --node, --euler and unit options checked against the header: what each representation needs."""
    line, representation = layout.line, layout.representation
    if layout.node_index is not None and node is not None:
        raise UsageError(f"{src.at(line)}: --node is for files without a node column, and this one has one")
    if layout.bodies and node is not None:
        raise UsageError(
            f"{src.at(line)}: --node names the one node of a file, and this one has {len(layout.bodies)} bodies side "
            "by side, a node each"
        )
    euler_preset = None
    if euler is not None:
        sequence = resolve_euler(euler)
        euler_preset, euler = (euler, sequence) if sequence != euler else (None, euler)
        rotations.parse_euler_seq(euler)
    euler_input = representation in ("euler", "euler-sequence")
    if euler_input and euler is None:
        raise UsageError(
            f"{src.at(line)}: Euler columns {', '.join(layout.rep_columns)} need their order: pass --euler SEQ "
            "(e.g. XYZ intrinsic, xyz extrinsic; README lists what Blender, Maya and ROS use)"
        )
    if representation == "euler" and euler is not None and euler[0].lower() == euler[2].lower():
        raise UsageError(
            f"{src.at(line)}: --euler {euler} turns about {euler[0].lower()} twice, so columns rx, ry, rz "
            "(one angle per axis) cannot say which angle is which; name the columns e1, e2, e3 "
            "(the angles in the order of the letters)"
        )
    degrees, from_names = _angle_unit(src, layout, degrees)
    if (euler_input or representation == "axis-angle") and degrees is None:
        raise UsageError(f"{src.at(line)}: {representation} angles need a unit: pass --degrees or --radians")
    return Angles(euler, euler_preset, degrees, from_names)
