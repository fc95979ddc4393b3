"""Where a conversion's clips come from: a CSV file, a glTF/GLB file or a BVH file, each read once.

A source reads its input and emits the Read event (what it holds, how it was read); the flow then treats
every source alike. A new input format is one more reader under quatconv/io and one more Source here,
picked by `open_source`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from quatconv.convert.report import Events, FilesRead, FirstFrames, Read
from quatconv.core.model import Clip
from quatconv.core.reduce import MAX_KEY_ANGLE_DEG
from quatconv.core.timebase import format_shift
from quatconv.errors import UsageError, listed, printable, quoted
from quatconv.options import ConvertOptions, InputKind


@dataclass
class SourceRead:
    """What a source read: its clips (with their animation index in a glTF document), and for glTF the
    document the sinks edit; for BVH the skeleton the clip animates; for CSV (and BVH) the angle
    convention a CSV output takes by default."""

    kind: InputKind
    name: str
    clips: list[tuple[int, Clip]]
    document: Any = None  # io.gltf.reader.GltfDocument for glTF input
    animations: list[Any] = field(default_factory=list)  # every GltfAnimation of the document
    euler: str | None = None
    degrees: bool | None = None
    # The largest step between kept keys that the reduction may leave: a CSV's --max-step (0: off),
    # a half turn for glTF, whose keys already are what a player slerps between.
    max_step_deg: float = MAX_KEY_ANGLE_DEG
    skeleton: Any = None  # core.skeleton.Skeleton for BVH input

    @property
    def unselected_keys(self) -> int:
        """Keys of the document's animations that are not converted (they pass through as they are)."""
        selected = {index for index, _ in self.clips}
        return sum(a.clip.key_count for a in self.animations if a.index not in selected)


def input_kind(name: str, head: bytes) -> InputKind:
    """'gltf', 'bvh' or 'csv', from the file name or, for stdin and unknown endings, the first bytes
    (the GLB magic, a JSON brace, BVH's HIERARCHY).

    >>> input_kind("walk.csv", b""), input_kind("-", b"glTF\\x02"), input_kind("-", b'  {"asset"')
    ('csv', 'gltf', 'gltf')
    >>> input_kind("walk.bvh", b""), input_kind("-", b"HIERARCHY\\r\\nROOT Hips")
    ('bvh', 'bvh')
    """
    ext = os.path.splitext(name)[1].lower()
    if ext in (".gltf", ".glb"):
        return "gltf"
    if ext == ".bvh":
        return "bvh"
    if ext in (".csv", ".tsv"):
        return "csv"
    stripped = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if stripped[:9].upper() == b"HIERARCHY" and stripped[9:10] in (b"", b" ", b"\t", b"\r", b"\n"):
        return "bvh"  # also a .txt: a text file that starts with HIERARCHY is no CSV
    if ext == ".txt":
        return "csv"
    return "gltf" if head[:4] == b"glTF" or stripped[:1] == b"{" else "csv"


def open_input(path: str, max_size: int | None) -> tuple[str, Any, InputKind]:
    """(display name, what the reader takes, kind): the input read once (io.source.open_once)."""
    from quatconv.io.source import open_once

    name, source, head = open_once(path, max_size)
    return name, source, input_kind(name, head)


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def read_source(
    name: str, source: Any, kind: InputKind, options: ConvertOptions, events: Events
) -> SourceRead:
    """Read the input; emits Read, FilesRead and the reader's warnings."""
    readers = {"csv": _read_csv, "gltf": _read_gltf, "bvh": _read_bvh}
    read = readers[kind](name, source, options, events)
    if name != "<stdin>":
        events.emit(FilesRead((name,)))
    return read


def first_frames(read: SourceRead, events: Events) -> None:
    """A dry run's result: each node's first rotation key."""
    frames = tuple(
        (t.node, tuple(float(c) for c in t.key_values[0]))
        for _, clip in read.clips
        for t in clip.tracks
        if t.path == "rotation"
    )
    events.emit(FirstFrames(frames))


def _read_csv(name: str, source: Any, options: ConvertOptions, events: Events) -> SourceRead:
    from quatconv.io.csv.reader import read_csv_with_info

    clip, info = read_csv_with_info(
        source,
        reading=options.read,
        time=options.time,
        motion=options.motion,
        limits=options.limits,
        on_warning=events.on_warning,
        parallel=options.parallel,
        length_unit=options.length_unit,
    )
    events.emit(
        Read(
            name, describe_csv(info), 1, len(clip.tracks), clip.key_count - info.inserted_keys, clip.key_count
        )
    )
    if info.files:
        events.emit(
            FilesRead(tuple(info.files))
        )  # a format's other files (KITTI's times): a depfile lists them
    for code, message in info.warnings:
        events.warn(code, message, forward=False)  # the reader told on_warning as it read
    # No max_step (keys only for turns) or 0: kept pairs only stay under a half turn, slerp's short arc.
    max_step = options.motion.get("max_step") or MAX_KEY_ANGLE_DEG
    return SourceRead("csv", name, [(0, clip)], euler=info.euler, degrees=info.degrees, max_step_deg=max_step)


def _read_gltf(name: str, source: Any, options: ConvertOptions, events: Events) -> SourceRead:
    from quatconv.io.gltf.reader import read_gltf_document

    doc, animations = read_gltf_document(
        source, max_keys=options.limits.get("max_keys"), max_input_size=options.limits.get("max_input_size")
    )
    if not animations:
        # A static model (a prop in a folder of assets) is not an error: it passes through as it is.
        events.warn("I-NO-ANIMATIONS", f"{name}: the file has no animations; it is written with none")
    selected = animations
    if options.animations:
        names = [a.clip.name for a in animations]
        known, wanted = set(names), set(options.animations)
        missing = [n for n in options.animations if n not in known]
        if missing:
            raise UsageError(
                f"{name}: no animation named {listed(missing)}; the file has {listed(names, quote=False)}"
            )
        selected = [a for a in animations if a.clip.name in wanted]
    channels = sum(len(a.clip.tracks) for a in selected)
    keys_in = sum(a.clip.key_count for a in selected)
    nodes = len({t.target for a in selected for t in a.clip.tracks})
    read_as = (
        f"glTF{' (GLB)' if doc.binary else ''}, {_plural(len(selected), 'animation')}, "
        f"{_plural(channels, 'channel')} on {_plural(nodes, 'node')}"
    )
    events.emit(Read(name, read_as, len(selected), channels, keys_in, keys_in))
    return SourceRead(
        "gltf",
        name,
        [(a.index, a.clip) for a in selected],
        doc,
        animations,
        options.read.euler,
        options.read.degrees,
    )


def _column(info: Any, name: str) -> str:
    """A rotation column for the read line: its header, with a `-` when read negated."""
    return ("-" if name in info.negated else "") + printable(info.columns[name])


def _read_bvh(name: str, source: Any, options: ConvertOptions, events: Events) -> SourceRead:
    from quatconv.io.bvh.reader import read_bvh

    read = read_bvh(
        source,
        length_unit=options.length_unit,
        motion=options.motion,
        limits=options.limits,
        name=options.read.name,
        interpolation=options.read.get("interpolation"),
        on_warning=events.on_warning,
    )
    for code, message in read.info.warnings:
        events.warn(code, message, forward=False)  # the reader told on_warning as it read
    clip = read.clip
    keys_in = clip.key_count - read.info.inserted_keys
    events.emit(Read(name, describe_bvh(read.info), 1, len(clip.tracks), keys_in, clip.key_count))
    max_step = options.motion.get("max_step") or MAX_KEY_ANGLE_DEG
    sequences = list(read.info.sequences)
    # CSV output's default sequence, when every joint rotates by the same three channels
    euler = sequences[0] if len(sequences) == 1 and len(sequences[0]) == 3 else None
    return SourceRead(
        "bvh", name, [(0, clip)], euler=euler, degrees=True, max_step_deg=max_step, skeleton=read.skeleton
    )


def describe_bvh(info: Any) -> str:
    """How a BVH file was read: joints, frames and rate, each Euler sequence and its joints, positions,
    the length unit."""
    from quatconv.core.units import LENGTH_UNITS

    sequences = "; ".join(
        f"{_channels_of(seq)} = intrinsic {seq} on {_joints(joints)}"
        for seq, joints in info.sequences.items()
    )
    positions = f"; positions on {_joints(info.positioned)}" if info.positioned else ""
    unit = "--length-unit" if info.length_unit_given else "BVH's usual unit; --length-unit to change"
    metres = LENGTH_UNITS[info.length_unit]
    wrapped = ", ".join(f"{printable(label)} ({count})" for label, count in info.unwrapped.items())
    extra = f"; unwrapped (steps): {wrapped}" if wrapped else ""
    if info.inserted_keys:
        extra += f"; {info.inserted_keys} keys added where a step turns 180 degrees or more"
    return (
        f"BVH, {_plural(info.joints, 'joint')} ({_plural(info.roots, 'root')}, {_plural(info.end_sites, 'End Site')}), "
        f"{_plural(info.frames, 'frame')} at {1 / info.frame_time:.6g} fps (Frame Time {info.frame_time:g} s); "
        f"rotations in degrees, {sequences}{positions}; lengths in {info.length_unit} ({unit}), "
        f"written as metres (x {metres:g}){extra}"
    )


def _channels_of(sequence: str) -> str:
    return " ".join(f"{axis}rotation" for axis in sequence)


def _joints(names: list[str]) -> str:
    if len(names) <= 3:
        return f"{_plural(len(names), 'joint')} {listed(names)}"
    return _plural(len(names), "joint")


def _describe_rotation(info: Any) -> str:
    """The rotation part of how a CSV was read: representation, Euler sequence and kind, unit, where yaw,
    pitch and roll went; the other representation's columns left unread and what their check said."""
    from quatconv.io.csv.angle_names import describe

    unit = {True: "degrees", False: "radians", None: ""}[info.degrees]
    if unit and info.unit_from_names:
        unit += " from the column names"
    if info.representation in ("euler", "euler-sequence"):
        kind = "intrinsic" if info.euler.isupper() else "extrinsic"
        columns = " ".join(
            _column(info, c) for c in ("rx", "ry", "rz", "e1", "e2", "e3") if c in info.columns
        )
        preset = f"{info.euler_preset} = " if info.euler_preset else ""
        placed = f"; {describe(info.euler)}" if info.placed else ""
        unused = ", ".join(map(printable, info.unused))
        beside = f"; {unused} beside them not read (--columns picked the angles)" if unused else ""
        return f"euler {preset}{info.euler} ({kind}, {unit}; columns {columns}{placed}){beside}"
    if info.representation == "matrix":
        return f"matrix (worst |M^T M - I| {info.matrix_deviation:.2g})"
    if info.representation == "quat":
        text = (
            f"quaternion (columns {' '.join(_column(info, c) for c in ('qx', 'qy', 'qz', 'qw'))} as x y z w)"
        )
        if info.unused:
            picks = "" if info.app else " (--columns rx=HEADER,ry=HEADER,rz=HEADER reads them instead)"
            cells = ", ".join(map(printable, info.unused))
            text += f"; Euler angles {cells} beside it not read (the quaternion needs no convention){picks}"
        return text + info.agreement
    return f"{info.representation} ({unit or 'radians'})"


def _describe_rows(info: Any) -> str:
    """What the read line says of translations' unit and of invalid rows."""
    said = ""
    if "tx" in info.columns:
        from quatconv.core.units import LENGTH_UNITS

        factor = LENGTH_UNITS[info.length_unit]
        said += f"; translations in {info.length_unit} ({info.length_why})"
        said += f" x {factor:g} to metres" if factor != 1 else ""
    for done, rows in info.invalid_rows.items():
        if tuple(info.invalid_channels) in ((), ("rotation",)):
            said += f"; {rows} invalid rotation row(s) {done}"
        else:
            each = ", a row per body" if info.bodies else ""
            said += f"; {rows} invalid row(s) {done} (blank or invalid {' or '.join(info.invalid_channels)}{each})"
    return said


def _describe_time(info: Any) -> str:
    """The time part: its column (or seconds + nanoseconds pair), unit and why, shift."""
    shift = f", shifted by {format_shift(-info.time_shift)} s" if info.time_shift else ""
    unit = f"frames at {info.frame_rate:g} fps" if info.time_unit == "frame" else info.time_unit
    if info.time_unit_why:
        unit += f" ({info.time_unit_why})"
    if "nanosec" in info.columns:
        return f"time columns {quoted(info.columns['time'])} + {quoted(info.columns['nanosec'])} in {unit}{shift}"
    return f"time column {quoted(info.columns['time'])} in {unit}{shift}"


def describe_csv(info: Any) -> str:
    """How a CSV was read: a recognised format or app export, representation and units, then time, node
    column or bodies, counts, translations' unit and what was done to invalid rows."""
    if info.bodies:
        more = f" and {len(info.bodies) - 5} more" if len(info.bodies) > 5 else ""
        kind = "rigid bodies" if info.format == "motive" else "bodies side by side"
        node = f"{kind} ({', '.join(quoted(b) for b in info.bodies[:5])}{more}), a node each"
    elif "node" in info.columns:
        node = f"node column {quoted(info.columns['node'])}"
    else:
        node = f"no node column (node {quoted(info.nodes[0])})"
    extra = ""
    if info.skipped_rows:
        extra += f"; {info.skipped_rows} row(s) without a cell of the rotation skipped (other series' rows)"
    if info.unwrapped:
        extra += f"; unwrapped {', '.join(map(printable, info.unwrapped))}"
    if info.inserted_keys and (info.max_step is None or info.max_step >= 180):
        extra += f"; {info.inserted_keys} keys added where a step turns 180 degrees or more"
    elif info.inserted_keys:
        extra += f"; {info.inserted_keys} keys added so no step exceeds {info.max_step:g} degrees"
    extra += _describe_rows(info)
    return (
        f"{_describe_format(info)}{_describe_rotation(info)}; {_describe_time(info)}; {node}; "
        f"{_plural(len(info.nodes), 'node')}, {info.rows} rows{extra}"
    )


def _describe_format(info: Any) -> str:
    """The log format a CSV was read in, and whether the file's own lines told it (empty for none); an app
    export's name. A format whose description stands alone (a Motive export's) is said as it is."""
    said = ""
    if info.app:
        said = f"{info.app} export ({'as told' if info.app_forced else 'recognised from its header'}): "
    if info.format is None:
        return said
    if info.format_standalone:
        return f"{info.format_description}; {said}"
    how = ", recognised from its first lines" if info.format_recognised else ""
    return f"format {info.format} ({info.format_description}{how}); "
