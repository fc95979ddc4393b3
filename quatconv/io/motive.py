"""OptiTrack Motive's CSV export: its header rows read, each rigid body is a node.

The layout (OptiTrack, "Data Export: CSV", docs.optitrack.com; tests/data/formats/SOURCES.md quotes it):

1. a preamble line of name,value pairs: `Format Version,1.23,Take Name,...,Capture Frame Rate,120,Export
   Frame Rate,120,...,Rotation Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global`;
2. a blank line;
3. header rows labelled in their second cell: `Type` (Rigid Body, Rigid Body Marker, Marker, Bone, ...),
   `Name`, `ID`; an unlabelled row of quantities (Rotation, Position, Mean Marker Error); and the axis row
   `Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,...`;
4. a row per frame, an occluded asset's cells blank.

`read_export` makes the header rows the one header of a wide layout (io/csv/bodies.py) on the axis row's
line: a rigid body's Rotation X/Y/Z/W and Position X/Y/Z columns become `NAME:qx` ... `NAME:tz` (`NAME:rx`
`ry` `rz` for an Euler Rotation Type), every other column gets no name (ignored), and the lines above
become blank, so every line keeps its number; the CSV reader then reads the file, its time column
`Time (Seconds)`. Euler angles are degrees in Motive's relative (intrinsic) order: Rotation Type XYZ turns
about X, then the new Y, then the new Z, the sequence `XYZ`. Length Units give the translations' unit.

The format registry's entry (io/csv/formats/motive.py) recognises an export by `detect` and reads it
with `prepare`; `read_csv_with_info(reading=CsvReading(format="motive"))` reads a file as one.
"""

from __future__ import annotations

import csv
import dataclasses
import io
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from quatconv.core.units import LENGTH_UNITS
from quatconv.errors import InputDataError, UsageError, quoted
from quatconv.io.csv.text import CsvSource, cells, shown
from quatconv.options import CsvReading

if TYPE_CHECKING:
    from quatconv.io.csv.reader import WarningHandler

NAME = "motive"
MAGIC = b"Format Version,"
"""How a Motive export starts (after a UTF-8 BOM, if any): its preamble's first pair."""
HEADER_LINES = 32
"""Lines searched for the axis row (`Frame,Time (Seconds),...`): Motive writes it on line 7."""
OLDEST_FORMAT = 1.2
"""The oldest Format Version of this layout (1.1 was laid out otherwise)."""

QUATERNION_AXES = {"X": "qx", "Y": "qy", "Z": "qz", "W": "qw"}
EULER_AXES = {"X": "rx", "Y": "ry", "Z": "rz"}
POSITION_AXES = {"X": "tx", "Y": "ty", "Z": "tz"}
LENGTH_WORDS = {
    "meters": "m", "meter": "m", "metres": "m", "metre": "m",
    "centimeters": "cm", "centimeter": "cm", "centimetres": "cm", "centimetre": "cm",
    "millimeters": "mm", "millimeter": "mm", "millimetres": "mm", "millimetre": "mm",
    "inches": "in", "inch": "in", "feet": "ft", "foot": "ft",
}  # fmt: skip
"""A preamble's Length Units -> the unit's name in core.units.LENGTH_UNITS."""


def detect(data: bytes) -> bool:
    """Whether the bytes are a Motive CSV export: the first line starts with `Format Version,`.

    >>> detect(b"Format Version,1.23,Take Name,walk\\n"), detect(b"time,qx,qy,qz,qw\\n")
    (True, False)
    """
    return data.removeprefix(b"\xef\xbb\xbf").startswith(MAGIC)


@dataclass
class MotiveExport:
    """What a Motive export's header rows say, and the source the CSV reader reads in their place."""

    source: CsvSource
    preamble: dict[str, str]
    euler: str | None  # None: quaternions
    length_unit: str | None  # None: the preamble has no Length Units
    bodies: list[str]
    ignored: dict[str, list[str]] = field(default_factory=dict)  # asset type -> names, not read
    has_positions: bool = False

    @property
    def frame_rate(self) -> float | None:
        for key in ("Export Frame Rate", "Capture Frame Rate"):
            try:
                return float(self.preamble[key])
            except (KeyError, ValueError):
                continue
        return None

    def describe(self) -> str:
        """What the read line says of the export."""
        said = [f"Format Version {self.preamble.get('Format Version', '?')}"]
        if self.preamble.get("Take Name"):
            said.append(f"take {quoted(self.preamble['Take Name'])}")
        if self.frame_rate is not None:
            said.append(f"{self.frame_rate:g} fps")
        for key in ("Rotation Type", "Length Units", "Coordinate Space"):
            if key in self.preamble:
                said.append(f"{key} {self.preamble[key]}")
        return f"Motive CSV export ({', '.join(said)})"


def _lines(src: CsvSource) -> list[tuple[str, int]]:
    """The text of each line up to the axis row (its first cell `Frame`), and the offset past each."""
    data, start = src.data, 3 if src.data.startswith(b"\xef\xbb\xbf") else 0
    found: list[tuple[str, int]] = []
    while start < len(data) and len(found) < HEADER_LINES:
        end = data.find(b"\n", start)
        end = len(data) if end < 0 else end
        try:
            text = data[start:end].decode("utf-8").rstrip("\r")
        except UnicodeDecodeError:
            raise InputDataError(
                f"{src.at(len(found) + 1)}: not valid UTF-8; save the export as UTF-8"
            ) from None
        found.append((text, end + 1))
        if text.split(",", 1)[0].strip().strip('"') == "Frame":
            return found
        start = end + 1
    raise InputDataError(
        f"{src.at(None)}: a Motive export (its first line starts `Format Version,`) has the row "
        f"`Frame,Time (Seconds),...` under its header rows; none in the first {len(found)} lines"
    )


def _preamble(src: CsvSource, text: str) -> dict[str, str]:
    row = [c.strip() for c in cells(src, 1, text, ",")]
    preamble = {row[i]: row[i + 1] for i in range(0, len(row) - 1, 2) if row[i]}
    try:
        version = float(preamble.get("Format Version", ""))
    except ValueError:
        version = None
    if version is not None and version < OLDEST_FORMAT:
        raise InputDataError(
            f"{src.at(1)}: Motive CSV Format Version {preamble['Format Version']}: quatconv reads the layout "
            f"of Format Version {OLDEST_FORMAT} and later; export again from a newer Motive"
        )
    return preamble


def _header_rows(src: CsvSource, lines: list[tuple[str, int]]) -> dict[str, list[str]]:
    """The labelled header rows (Type, Name, ID), the quantity row (label ""), the axis row ("Frame")."""
    rows: dict[str, list[str]] = {}
    for index, (text, _) in enumerate(lines[1:], start=2):
        row = [c.strip() for c in cells(src, index, text, ",")]
        if not any(row):
            continue
        label = row[0] if row[0] == "Frame" else (row[1] if len(row) > 1 else "")
        rows.setdefault(label, row)
    missing = [
        label or "the quantity row (Rotation, Position)"
        for label in ("Type", "Name", "")
        if label not in rows
    ]
    if missing:
        raise InputDataError(
            f"{src.at(len(lines))}: a Motive export has header rows Type, Name, ID and a quantity row above "
            f"`Frame,Time (Seconds),...`; missing: {', '.join(missing)}"
        )
    return rows


def _rotation_axes(src: CsvSource, preamble: dict[str, str]) -> tuple[dict[str, str], str | None]:
    """The Rotation columns' names by axis, and the Euler sequence (None for quaternions)."""
    kind = preamble.get("Rotation Type", "Quaternion").strip()
    if kind.lower() == "quaternion":
        return QUATERNION_AXES, None
    letters = "".join(c for c in kind.upper() if c in "XYZ")
    if len(letters) != 3 or set(letters) != set("XYZ"):
        raise InputDataError(
            f"{src.at(1)}: Rotation Type {quoted(kind)}: expected Quaternion or an Euler order (XYZ, XZY, YXZ, "
            "YZX, ZXY, ZYX)"
        )
    return EULER_AXES, letters  # Motive's Euler angles are relative: an intrinsic sequence


def _column_names(
    src: CsvSource, rows: dict[str, list[str]], rotation: dict[str, str]
) -> tuple[list[str], dict[str, list[str]]]:
    """The name each column gets in the wide header, and the assets left out by type."""
    axes = rows["Frame"]
    types, names, quantities = rows["Type"], rows["Name"], rows[""]
    names_out = axes[:2]
    ignored: dict[str, list[str]] = {}
    for j in range(2, len(axes)):
        kind, name, quantity = (r[j] if j < len(r) else "" for r in (types, names, quantities))
        if kind != "Rigid Body":
            if kind and name not in ignored.setdefault(kind, []):
                ignored[kind].append(name)
            names_out.append("")
            continue
        if not name:
            raise InputDataError(f"{src.at(None)}: column {j + 1}: a Rigid Body column without a Name")
        axis = axes[j].upper()
        column = (
            rotation if quantity == "Rotation" else POSITION_AXES if quantity == "Position" else {}
        ).get(axis)
        names_out.append(f"{name}:{column}" if column else "")
    return names_out, ignored


def adapt(src: CsvSource) -> MotiveExport:
    """The export's header rows read, and the source with its axis row made a wide header."""
    lines = _lines(src)
    preamble = _preamble(src, lines[0][0])
    rotation, euler = _rotation_axes(src, preamble)
    rows = _header_rows(src, lines)
    names, ignored = _column_names(src, rows, rotation)
    header = io.StringIO()
    csv.writer(header, lineterminator="").writerow(names)
    past = lines[-1][1]
    data = b"\n" * (len(lines) - 1) + header.getvalue().encode("utf-8") + b"\n" + src.data[past:]
    bodies = list(dict.fromkeys(n.rpartition(":")[0] for n in names[2:] if n))
    if not bodies:
        assets = "; ".join(
            f"{kind} {', '.join(quoted(n) for n in found[:5])}" for kind, found in ignored.items()
        )
        raise InputDataError(
            f"{src.at(len(lines))}: the Motive export holds no Rigid Body columns ({assets or 'no assets'}); "
            "quatconv reads rigid bodies' rotations: export them (Rigid Bodies on in the CSV export options)"
        )
    said = preamble.get("Length Units", "").strip().lower()
    unit = LENGTH_WORDS.get(said, said if said in LENGTH_UNITS else None)
    return MotiveExport(
        CsvSource(src.name, data),
        preamble,
        euler,
        unit,
        bodies,
        ignored,
        any(n.endswith(":tx") for n in names),
    )


def _lengths(
    src: CsvSource, export: MotiveExport, given: str | None, notes: WarningHandler
) -> tuple[str, str]:
    """(unit, why) of the translations: --length-unit, else the preamble's Length Units."""
    words = export.preamble.get("Length Units")
    if given is not None:
        if export.length_unit is not None and export.length_unit != given:
            notes(
                "W-FORMAT-OVERRIDDEN",
                f"{src.name}: --length-unit {given} reads the translations as {given}; the Motive header says "
                f"Length Units {words}",
            )
        return given, "given"
    if export.length_unit is not None:
        return export.length_unit, f"Length Units {words}"
    if export.has_positions:
        raise InputDataError(
            f"{src.at(1)}: the Motive header has "
            + (
                f"Length Units {quoted(words)}, not a unit quatconv knows"
                if words is not None
                else "no Length Units"
            )
            + f"; give the positions' unit with --length-unit {'|'.join(LENGTH_UNITS)}"
        )
    return "m", "default"


def _reading(src: CsvSource, export: MotiveExport, reading: CsvReading, notes: WarningHandler) -> CsvReading:
    """The reading options with the export's Euler sequence and unit; --header and another delimiter refused."""
    if reading.header is not None:
        raise UsageError(
            f"{src.name}: --header is for files without a header; a Motive export has its header rows"
        )
    if reading.delimiter not in (None, ","):
        raise UsageError(f"{src.name}: a Motive export is comma-separated; --delimiter does not apply")
    if export.euler is None:
        return reading
    if reading.euler is not None and reading.euler != export.euler:
        notes(
            "W-FORMAT-OVERRIDDEN",
            f"{src.name}: --euler {reading.euler} reads the angles in that sequence; the Motive header says "
            f"Rotation Type {export.preamble.get('Rotation Type')} (intrinsic {export.euler})",
        )
    euler = reading.euler if reading.euler is not None else export.euler
    degrees = True if reading.degrees is None else reading.degrees  # Motive writes degrees
    return dataclasses.replace(reading, euler=euler, degrees=degrees)


def prepare(
    src: CsvSource, reading: CsvReading, length_unit: str | None, notes: WarningHandler
) -> tuple[MotiveExport, CsvReading, tuple[str, str]]:
    """A Motive export's header rows read: the export (its source a wide layout for the CSV reader), the
    reading options with its Euler sequence, and the translations' (unit, why); notes gets what they say
    against the options given and the assets not read. What formats/motive.py gives the reader."""
    export = adapt(src)
    adapted = _reading(src, export, reading, notes)
    lengths = _lengths(src, export, length_unit, notes)
    if export.ignored:
        listed = "; ".join(
            f"{kind} {', '.join(quoted(n) for n in names[:5])}"
            + (f" and {len(names) - 5} more" if len(names) > 5 else "")
            for kind, names in export.ignored.items()
        )
        notes(
            "I-COLUMNS-IGNORED",
            f"{src.name}: the columns of {sum(map(len, export.ignored.values()))} Motive asset(s) that are not "
            f"rigid bodies are not read ({listed}); each rigid body is a node",
        )
    return export, adapted, lengths


def not_an_export(src: CsvSource) -> InputDataError | None:
    """The error for a file named a Motive export that does not start as one, None for one that does."""
    if detect(src.data):
        return None
    first = src.data.removeprefix(b"\xef\xbb\xbf").split(b"\n", 1)[0].decode("utf-8", "replace").rstrip("\r")
    return InputDataError(
        f"{src.at(1)}: not an OptiTrack Motive CSV export: its first line starts `Format Version,`, "
        f"this one is {shown(first)}"
    )
