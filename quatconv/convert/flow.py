"""One conversion, as `quatconv convert` runs it: read (CSV or glTF), resample, write; and what happened.

The CLI parses options into ConvertOptions and prints ConvertReport.summary(); library users call
convert() the same way.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, BinaryIO

from quatconv.defaults import MATRIX_TOLERANCE, MAX_INPUT_SIZE, MAX_KEYS
from quatconv.errors import InputDataError, UsageError

WarningHandler = Callable[[str, str], None]
CSV_ONLY_OPTIONS = (
    "euler", "degrees", "node", "name", "columns", "delimiter", "interpolation", "mesh", "time_unit",
    "frame_rate", "time_offset", "sort", "duplicates", "on_invalid", "source_frame", "allow_mirror",
    "relative_to", "loop", "max_step", "unwrap", "matrix_tolerance",
)  # fmt: skip
"""Options that shape how a CSV is read or a new document is built: an error with glTF input, not ignored."""


@dataclass
class ConvertOptions:
    """Everything `quatconv convert` can be told. Defaults match the CLI's."""

    fps: float | None = None
    interpolation: str = "LINEAR"  # of new (CSV) tracks
    embed: bool = False
    mesh: str = "triad"  # "triad", "none", or a mesh file (new documents only)
    rotation_storage: str = "float"
    # CSV reading
    euler: str | None = None
    degrees: bool | None = None
    matrix_tolerance: float = MATRIX_TOLERANCE
    node: str | None = None
    name: str | None = None
    columns: dict[str, str] = field(default_factory=dict)
    delimiter: str | None = None
    # time
    time_unit: str = "s"
    frame_rate: float | None = None
    time_offset: str | float = "auto"
    sort: bool = False
    duplicates: str = "error"
    on_invalid: str = "error"
    # frames and poses
    source_frame: str | None = None  # a preset (gltf, z-up, blender, ros) or an axis map "x,z,-y"
    allow_mirror: bool = False
    relative_to: str | None = None  # first, frame:N or quat:x,y,z,w
    loop: bool = False
    # intended motion
    max_step: float = 90.0
    unwrap: str = "auto"
    # keyframe reduction: bounds in degrees (rotation) and file units (translation, scale)
    max_error: float | None = None
    max_error_translation: float | None = None
    max_error_scale: float | None = None
    drop_constant: bool = False
    verify: bool = False
    # run
    dry_run: bool = False
    # limits, checked before anything is allocated (a hostile file fails at once)
    max_keys: int = MAX_KEYS
    max_input_size: int | None = MAX_INPUT_SIZE
    # glTF input and --model
    animations: tuple[str, ...] = ()
    model: str | None = None
    node_map: dict[str, str] = field(default_factory=dict)
    append: bool = False
    # CSV output (an output path ending in .csv, or "-" with to="csv")
    to: str | None = None  # the output format for "-": glb (default) or csv
    rotation: str = "quat"  # quat, euler, axis-angle, rotvec or matrix
    out_euler: str | None = None  # default: --euler (glTF input has no angles of its own; CSV input's)
    out_degrees: bool | None = None  # default: --degrees/--radians, as out_euler


GLTF_OUTPUT_OPTIONS = ("embed", "mesh", "rotation_storage", "model", "node_map", "append")
"""Options that shape a glTF output: an error with CSV output, not ignored."""
CSV_OUTPUT_OPTIONS = ("rotation", "out_euler", "out_degrees")
"""Options that shape a CSV output: an error with glTF output."""


@dataclass(frozen=True)
class ChannelReduction:
    """One channel's keyframe reduction: keys in and out, the error reached (degrees, or file units)."""

    animation: str
    node: str
    path: str
    interpolation: str
    keys_in: int
    keys_out: int
    max_error: float
    rms_error: float
    dropped: bool = False  # --drop-constant removed it (its value is the node's)
    bound: float | None = None  # the bound its path was held to; None: not reduced


@dataclass
class ConvertReport:
    """What a conversion read and wrote, for the summary line and for reports."""

    input: str
    output: str
    read_as: str
    animations: int
    channels: int
    keys_in: int
    keys_out: int
    format: str
    files: list[tuple[str, int]]
    fps: float | None = None
    rotation_error_deg: float = 0.0
    warnings: list[tuple[str, str]] = field(default_factory=list)
    # dry runs: each node's first rotation key
    first_frames: list[tuple[str, tuple[float, ...]]] = field(default_factory=list)
    duration: float = 0.0
    rotation_storage: str = "float"
    bounds: dict[str, float] = field(default_factory=dict)  # the reduction bounds given, by path
    reduction: list[ChannelReduction] = field(default_factory=list)
    verified: list[Any] | None = None  # verify.VerifiedChannel per channel, when --verify ran
    read_back: str = ""  # CSV output: the options that read it back as written
    # Every file the conversion read: the input, its external buffers and images, --model and its
    # resources, the --mesh file (for --depfile). stdin is not a file and is left out.
    files_read: list[str] = field(default_factory=list)

    def summary(self) -> str:
        """What was written, in one line (or, for a dry run, each node's first key)."""
        from quatconv.io.gltf.writer import format_size

        if not self.files:
            frames = "; ".join(
                f"{node} ({', '.join(f'{c:.7g}' for c in q)})" for node, q in self.first_frames
            )
            return f"quatconv: {self.input}: dry run, nothing written; frame 0 as (x, y, z, w): {frames}"
        rate = f" at {self.fps:g} fps" if self.fps is not None else ""
        written = ", ".join(path for path, _ in self.files)
        size = format_size(sum(s for _, s in self.files))
        quantized = ""
        if self.rotation_error_deg:
            quantized = f"; rotations quantized, worst error {self.rotation_error_deg:.3g} deg"
        out = "rows" if self.format == "csv" else "keys"
        read_back = f"; read it back with {self.read_back}" if self.read_back else ""
        return (
            f"quatconv: {self.input}: {self.keys_in} keys in -> {self.keys_out} {out} out{rate}"
            f"{quantized}; wrote {written} ({self.format.upper()}, {size}){read_back}"
        )

    def reduction_table(self, max_rows: int = 20) -> str:
        """Keyframe reduction per channel, as a table; one summary line when there are more than max_rows."""
        rows = self.reduction
        unit = {"rotation": "deg", "translation": "units", "scale": "", "weights": ""}
        bounds = ", ".join(f"{self.bounds[p]:g} {unit[p]} {p}".replace("  ", " ") for p in self.bounds)
        head = f"quatconv: {self.input}: reduction ({bounds or 'no bound: exact constants only'})"
        if len(rows) > max_rows:
            keys_in = sum(r.keys_in for r in rows)
            keys_out = sum(r.keys_out for r in rows)
            worst = []
            for path in ("rotation", "translation", "scale"):
                of_path = [r for r in rows if r.path == path]
                if of_path:
                    w = max(of_path, key=lambda r: r.max_error)
                    worst.append(f"{path} {w.max_error:.3g} {unit[path]} ({w.node})".replace("  ", " "))
            dropped = sum(r.dropped for r in rows)
            return (
                f"{head}: {len(rows)} channels, {keys_in:,} -> {keys_out:,} keys "
                f"({100 * keys_out / max(keys_in, 1):.1f}%){f', {dropped} dropped as constant' if dropped else ''}; "
                f"worst {', '.join(worst)}; --report json lists every channel"
            )
        table = [("animation", "node", "path", "keys in", "keys out", "max error", "rms error")]
        for r in rows:
            u = f" {unit[r.path]}" if unit[r.path] else ""
            errors = (f"{r.max_error:.3g}{u}", f"{r.rms_error:.3g}{u}") if r.bound is not None else ("-", "-")
            table.append(
                (
                    r.animation, r.node, r.path, f"{r.keys_in:,}",
                    "dropped" if r.dropped else f"{r.keys_out:,}", *errors,
                )
            )  # fmt: skip
        widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
        right = {3, 4}
        lines = [head + ":"]
        for row in table:
            cells = [
                c.rjust(w) if i in right else c.ljust(w)
                for i, (c, w) in enumerate(zip(row, widths, strict=True))
            ]
            lines.append("  " + "  ".join(cells).rstrip())
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        """The report as JSON-ready data (README "Reports" documents the fields)."""
        record: dict[str, Any] = {
            "input": self.input,
            "output": self.output if self.files else None,
            "read_as": self.read_as,
            "format": self.format or None,
            "files": [{"path": path, "bytes": size} for path, size in self.files],
            "animations": self.animations,
            "channels": self.channels,
            "keys_in": self.keys_in,
            "keys_out": self.keys_out,
            "duration_s": self.duration,
            "fps": self.fps,
            "rotation_storage": self.rotation_storage,
            "quantization_error_deg": self.rotation_error_deg,
            "reduction": None,
            "verify": None,
            "warnings": [{"code": code, "message": message} for code, message in self.warnings],
            "exit_code": 0,
        }
        if self.reduction:
            record["reduction"] = {
                "bounds": {
                    {"rotation": "max_error_deg"}.get(p, f"max_error_{p}"): b for p, b in self.bounds.items()
                },
                "max_error_deg": max(
                    (r.max_error for r in self.reduction if r.path == "rotation"), default=None
                ),
                "channels": [dataclasses.asdict(r) for r in self.reduction],
            }
        if self.verified is not None:
            record["verify"] = {
                "passed": True,
                "channels": [dataclasses.asdict(v) for v in self.verified],
            }
        return record

    def conventions(self) -> str:
        """How the input was read, in one line (printed before anything is written)."""
        return f"quatconv: {self.input}: read as {self.read_as}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def input_kind(name: str, head: bytes) -> str:
    """'gltf' or 'csv', from the file name or, for stdin and unknown endings, the first bytes.

    >>> input_kind("walk.csv", b""), input_kind("-", b"glTF\\x02"), input_kind("-", b'  {"asset"')
    ('csv', 'gltf', 'gltf')
    """
    ext = os.path.splitext(name)[1].lower()
    if ext in (".gltf", ".glb"):
        return "gltf"
    if ext in (".csv", ".tsv", ".txt"):
        return "csv"
    stripped = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    return "gltf" if head[:4] == b"glTF" or stripped[:1] == b"{" else "csv"


def output_kind(output: str, to: str | None = None) -> str:
    """'csv', 'glb' or 'gltf': from the output's extension, or for "-" (stdout) from to (GLB by default).

    >>> output_kind("walk.CSV"), output_kind("-"), output_kind("-", "csv")
    ('csv', 'glb', 'csv')
    """
    from quatconv.io.gltf.writer import output_format

    to = to.lower() if to else None
    if output == "-":
        if to == "gltf":
            raise UsageError(
                "-o -: a .gltf needs a .bin file beside it; write GLB or CSV to stdout (--to glb|csv)"
            )
        return to or "glb"
    kind = "csv" if output.lower().endswith(".csv") else output_format(output)
    if to is not None and to != kind:
        raise UsageError(f"{output}: --to {to} does not match the output's extension (.{kind})")
    return kind


def _check_output_options(options: ConvertOptions, csv_output: bool) -> None:
    defaults = ConvertOptions()
    wrong = GLTF_OUTPUT_OPTIONS if csv_output else CSV_OUTPUT_OPTIONS
    given = [opt for opt in wrong if getattr(options, opt) != getattr(defaults, opt)]
    if given:
        listed = ", ".join("--" + opt.replace("_", "-") for opt in given)
        raise UsageError(
            f"{listed} appl{'y' if len(given) > 1 else 'ies'} to {'glTF' if csv_output else 'CSV'} output; "
            f"this output is {'CSV' if csv_output else 'glTF'}"
        )


def _open_input(path: str, max_size: int | None) -> tuple[str, bytes | None]:
    """stdin is read once here (to sniff its kind); files are read by their readers."""
    if path == "-":
        from quatconv.io.source import read_input

        return "<stdin>", read_input("-", "input", max_size)[1]
    return path, None


def _stream(name: str, data: bytes) -> BinaryIO:
    stream = io.BytesIO(data)
    stream.name = name  # type: ignore[attr-defined]
    return stream


def convert(
    input: str,
    output: str,
    options: ConvertOptions | None = None,
    on_warning: WarningHandler | None = None,
    on_read: Callable[[str], None] | None = None,
) -> ConvertReport:
    """Convert one input (CSV or glTF, "-" for stdin) into a glTF output ("-" for GLB on stdout).

    on_warning(code, message) gets warnings and notes; on_read(line) gets the one line saying how the
    input was read, as soon as it is known (before anything is written). With options.dry_run nothing
    is written and the report holds each node's first rotation key.
    """
    from quatconv.io.gltf.writer import ROTATION_STORAGES

    options = options or ConvertOptions()
    if options.dry_run:
        csv_output = (options.to or "").lower() == "csv" or output.lower().endswith(".csv")
    else:
        csv_output = output_kind(output, options.to) == "csv"
    _check_output_options(options, csv_output)
    if options.rotation_storage not in ROTATION_STORAGES:
        raise ValueError(f"rotation_storage must be one of {', '.join(ROTATION_STORAGES)}")
    name, data = _open_input(input, options.max_input_size)
    head = data[:64] if data is not None else _head(input)
    source: Any = _stream(name, data) if data is not None else input
    if input_kind(name, head) == "gltf":
        defaults = ConvertOptions()
        # For CSV output --euler and --degrees describe the output's angles (glTF input has none).
        allowed = ("euler", "degrees") if csv_output else ()
        given = [
            opt
            for opt in CSV_ONLY_OPTIONS
            if getattr(options, opt) != getattr(defaults, opt) and opt not in allowed
        ]
        if given or options.model:
            listed = ", ".join(
                "--" + opt.replace("_", "-") for opt in [*given, *(["model"] if options.model else [])]
            )
            raise UsageError(f"{name}: {listed} apply to CSV input; this input is glTF")
        return _convert_gltf(name, source, output, options, on_warning, on_read, csv_output)
    if options.animations:
        raise UsageError(f"{name}: --animation applies to glTF input; this input is CSV")
    return _convert_csv(name, source, output, options, on_warning, on_read, csv_output)


def _head(path: str) -> bytes:
    try:
        with open(path, "rb") as handle:
            return handle.read(64)
    except OSError:
        return b""  # the reader reports the problem with its own message


def _convert_csv(
    name: str,
    source: Any,
    output: str,
    options: ConvertOptions,
    on_warning: WarningHandler | None,
    on_read: Callable[[str], None] | None,
    csv_output: bool = False,
) -> ConvertReport:
    from quatconv.convert.csv_export import csv_angles, export_csv
    from quatconv.io.csv.reader import read_csv
    from quatconv.io.gltf.writer import build_document, write_document

    clip, info = read_csv(
        source,
        euler=options.euler,
        degrees=options.degrees,
        matrix_tolerance=options.matrix_tolerance,
        node=options.node,
        columns=options.columns,
        delimiter=options.delimiter,
        name=options.name,
        interpolation=options.interpolation,
        max_step=options.max_step,
        unwrap=options.unwrap,
        time_unit=options.time_unit,
        frame_rate=options.frame_rate,
        time_offset=options.time_offset,
        sort=options.sort,
        duplicates=options.duplicates,
        on_invalid=options.on_invalid,
        on_warning=on_warning,
        return_info=True,
        max_keys=options.max_keys,
        max_input_size=options.max_input_size,
    )
    keys_in = clip.key_count - info.inserted_keys
    report = ConvertReport(
        name, output, describe_csv(info), 1, len(clip.tracks), keys_in, clip.key_count, "", [],
        options.fps, 0.0, list(info.warnings),
    )  # fmt: skip
    report.files_read = [] if name == "<stdin>" else [name]
    clip = _clip_options(clip, options, report)
    reduction = _Reduction(options, report, on_warning, output, csv_output)
    if on_read:
        on_read(report.conventions())
    # CSV output takes the input's angle convention unless told another one.
    angles = csv_angles(options, info.euler, info.degrees) if csv_output else None
    if options.dry_run:
        report.first_frames = [
            (t.node, tuple(float(c) for c in t.values[0])) for t in clip.tracks if t.path == "rotation"
        ]
        return report
    if options.fps is not None:
        clip = _resample(name, clip, options)
    report.duration = clip.end - clip.start
    from quatconv.core.reduce import MAX_KEY_ANGLE_DEG

    # --max-step 0 turns the step limit off: kept pairs then only stay under 180 degrees.
    clip, source = reduction.reduce(clip, options.max_step or MAX_KEY_ANGLE_DEG)
    if angles is not None:
        return export_csv(clip, output, options, angles, report, on_warning)
    if options.model:
        doc, blob, extra, error, clip = _attach(clip, source, output, options, reduction)
    else:
        from quatconv.convert.verify import REST_VALUES

        mesh: Any = {"triad": "triad", "none": None}.get(options.mesh.lower())
        if options.mesh.lower() not in ("triad", "none"):
            from quatconv.io.gltf.meshes import load_mesh

            mesh = load_mesh(options.mesh)
            report.files_read.append(options.mesh)
        clip = reduction.drop_constant(clip, source, lambda t: REST_VALUES.get(t.path), lambda t: True)
        for node in source.nodes:
            if node not in clip.nodes:
                reduction.node_values.setdefault(node, {})  # every channel dropped: the node stays
        reduction.expected = [(0, source)]
        doc, blob, error = build_document(
            clip, mesh=mesh, rotation_storage=options.rotation_storage, node_values=reduction.node_values
        )
        extra = []
    report.format, report.files = write_document(doc, blob, output, embed=options.embed, extra_files=extra)
    report.keys_out, report.rotation_error_deg = clip.key_count, error
    reduction.verify(output)
    return report


def _resample(name: str, clip: Any, options: ConvertOptions) -> Any:
    from quatconv.core.interpolate import resample_clip

    assert options.fps is not None
    try:
        return resample_clip(clip, options.fps, options.max_keys)
    except InputDataError as exc:
        raise InputDataError(f"{name}: {exc}") from None


def _clip_options(clip: Any, options: ConvertOptions, report: ConvertReport) -> Any:
    """--relative-to, --source-frame/--axes and --loop, in that order, noted in the read line."""
    from quatconv.core.basis import axis_map, format_axes
    from quatconv.core.clip_ops import change_clip_basis, close_loop, parse_reference, relative_to

    if options.relative_to:
        try:
            parse_reference(options.relative_to)
        except ValueError as exc:
            raise UsageError(f"--relative-to: {exc}") from None
        clip = relative_to(clip, options.relative_to)  # a frame beyond a node's keys is a data error
        report.read_as += f"; rotations relative to {options.relative_to}"
    if options.source_frame and options.source_frame.strip().lower() != "gltf":
        try:
            basis = axis_map(options.source_frame)
        except ValueError as exc:
            raise UsageError(f"--source-frame: {exc}") from None
        clip = change_clip_basis(clip, basis, allow_mirror=options.allow_mirror)
        report.read_as += f"; source frame {options.source_frame} (glTF x,y,z = source {format_axes(basis)})"
    if options.loop:
        clip = close_loop(clip)
        report.read_as += "; loop closed on the first pose"
    report.keys_out = clip.key_count
    return clip


def _attach(
    clip: Any, source: Any, output: str, options: ConvertOptions, reduction: _Reduction
) -> tuple[dict[str, Any], bytes, list[tuple[str, bytes]], float, Any]:
    """Put a CSV clip into the --model document, on the nodes its names (or --node-map) name.

    source: the clip before reduction (same tracks), for --drop-constant and --verify. Returns the
    document, buffer, extra files, quantization error and the clip as attached."""
    from quatconv.core.model import Clip, Track
    from quatconv.io.gltf.edit import edit_document
    from quatconv.io.gltf.reader import read_gltf_document

    doc, animations = read_gltf_document(
        options.model,
        max_keys=options.max_keys,
        max_input_size=options.max_input_size,
    )
    nodes = doc.items("nodes")
    by_name: dict[str, list[int]] = {}
    for index, node in enumerate(nodes):
        if isinstance(node, dict) and isinstance(node.get("name"), str):
            by_name.setdefault(node["name"], []).append(index)
    names = ", ".join(sorted(by_name)) or "(none named)"
    unknown_maps = [k for k in options.node_map if k not in clip.nodes]
    if unknown_maps:
        raise UsageError(
            f"--node-map names {', '.join(unknown_maps)}, which the CSV does not have ({', '.join(clip.nodes)})"
        )
    tracks, source_tracks = [], []
    for track, source_track in zip(clip.tracks, source.tracks, strict=True):
        wanted = options.node_map.get(track.node, track.node)
        matches = by_name.get(wanted, [])
        if not matches:
            raise InputDataError(
                f"{options.model}: no node named {wanted!r} (for CSV node {track.node!r}); the model's nodes: {names}"
            )
        if len(matches) > 1:
            raise InputDataError(
                f"{options.model}: {len(matches)} nodes are named {wanted!r} (/nodes/{', /nodes/'.join(map(str, matches))}); "
                "rename one, or map the CSV node to a unique name with --node-map"
            )
        for out, t in ((tracks, track), (source_tracks, source_track)):
            out.append(Track.trusted(wanted, t.path, t.times, t.values, t.interpolation, target=matches[0]))
    attached = Clip(clip.name, tracks)
    attached_source = Clip(clip.name, source_tracks)
    same_name = [
        a.index
        for a in animations
        if a.clip.name == clip.name and doc.json["animations"][a.index].get("name") == clip.name
    ]
    index = same_name[0] if same_name and not options.append else len(doc.items("animations"))
    animated = _animated_by(animations)
    attached = reduction.drop_constant(
        attached,
        attached_source,
        _rest_of_node(doc),
        lambda t: all((t.target, t.path) in tracks for a, tracks in animated.items() if a != index),
    )
    reduction.expected = [(index, attached_source)]
    if same_name and not options.append:
        replacements, additions = {index: attached}, []
    else:
        replacements, additions = {}, [attached]
    edited = edit_document(
        doc, animations, replacements, additions, output, rotation_storage=options.rotation_storage,
        node_values=reduction.node_values,
    )  # fmt: skip
    # After the edit: it reads the images it embeds.
    reduction.report.files_read += [options.model, *map(str, doc.resources)]
    return (*edited, attached)


def _convert_gltf(
    name: str,
    source: Any,
    output: str,
    options: ConvertOptions,
    on_warning: WarningHandler | None,
    on_read: Callable[[str], None] | None,
    csv_output: bool = False,
) -> ConvertReport:
    from quatconv.convert.csv_export import csv_angles, export_csv, rest_values
    from quatconv.io.gltf.edit import edit_document
    from quatconv.io.gltf.reader import read_gltf_document
    from quatconv.io.gltf.writer import write_document

    doc, animations = read_gltf_document(
        source, max_keys=options.max_keys, max_input_size=options.max_input_size
    )
    if not animations:
        raise InputDataError(f"{name}: the file has no animations to convert")
    selected = animations
    if options.animations:
        names = [a.clip.name for a in animations]
        missing = [n for n in options.animations if n not in names]
        if missing:
            raise UsageError(
                f"{name}: no animation named {', '.join(map(repr, missing))}; the file has {', '.join(names)}"
            )
        selected = [a for a in animations if a.clip.name in options.animations]
    if csv_output and len(selected) > 1:
        raise UsageError(
            f"{name}: a CSV holds one animation and {len(selected)} are selected "
            f"({', '.join(a.clip.name for a in selected)}); pick one with --animation NAME"
        )
    channels = sum(len(a.clip.tracks) for a in selected)
    keys_in = sum(a.clip.key_count for a in selected)
    nodes = len({t.target for a in selected for t in a.clip.tracks})
    read_as = (
        f"glTF{' (GLB)' if doc.binary else ''}, {_plural(len(selected), 'animation')}, "
        f"{_plural(channels, 'channel')} on {_plural(nodes, 'node')}"
    )
    report = ConvertReport(
        name, output, read_as, len(selected), channels, keys_in, keys_in, "", [], options.fps
    )
    report.files_read = [] if name == "<stdin>" else [name]
    reduction = _Reduction(options, report, on_warning, output, csv_output)
    if on_read:
        on_read(report.conventions())
    angles = csv_angles(options, options.euler, options.degrees) if csv_output else None
    if options.dry_run:
        report.first_frames = [
            (t.node, tuple(float(c) for c in t.key_values[0]))
            for a in selected
            for t in a.clip.tracks
            if t.path == "rotation"
        ]
        return report
    from quatconv.core.reduce import MAX_KEY_ANGLE_DEG
    from quatconv.core.static import is_constant

    if angles is not None:
        clip = selected[0].clip
        clip = _resample(name, clip, options) if options.fps is not None else clip
        clip, _ = reduction.reduce(clip, MAX_KEY_ANGLE_DEG)
        report.files_read += map(str, doc.resources)
        return export_csv(clip, output, options, angles, report, on_warning, rest_values(doc, clip))
    reduced: dict[int, tuple[Any, Any]] = {}
    for animation in selected:
        clip = _resample(name, animation.clip, options) if options.fps is not None else animation.clip
        reduced[animation.index] = reduction.reduce(clip, MAX_KEY_ANGLE_DEG)
    spans = [(clip.start, clip.end) for clip, _ in reduced.values() if clip.tracks]
    report.duration = max(e for _, e in spans) - min(s for s, _ in spans) if spans else 0.0
    # A node property may take a dropped channel's value only if every other animation animates it (so
    # none of them sees the change) and no other animation wants to drop it too.
    animated = _animated_by(animations)
    constant = Counter(
        (t.target, t.path) for clip, _ in reduced.values() for t in clip.tracks if is_constant(t)
    )
    rest_of = _rest_of_node(doc)
    replacements = {}
    for index, (clip, source) in reduced.items():

        def may_set_static(t: Any, index: int = index) -> bool:
            key = (t.target, t.path)
            return constant[key] == 1 and all(key in tracks for a, tracks in animated.items() if a != index)

        replacements[index] = reduction.drop_constant(clip, source, rest_of, may_set_static)
        reduction.expected.append((index, source))
    edited, blob, extra, error = edit_document(
        doc, animations, replacements, [], output, rotation_storage=options.rotation_storage,
        node_values=reduction.node_values,
    )  # fmt: skip
    report.files_read += map(str, doc.resources)  # after the edit: it reads the images it embeds
    report.format, report.files = write_document(edited, blob, output, embed=options.embed, extra_files=extra)
    report.keys_out = sum(c.key_count for c in replacements.values())
    report.rotation_error_deg = error
    reduction.verify(output)
    return report


BOUND_OPTIONS = {"rotation": "max_error", "translation": "max_error_translation", "scale": "max_error_scale"}
VERIFY_ROTATION_DEG = 1e-4
"""--verify without a rotation bound (or with 0): degrees allowed against the curve as stored."""
VERIFY_RELATIVE = 1e-6
"""--verify without a translation/scale bound: times the largest |component| (at least 1), for float32."""
VERIFY_SLACK = 1e-7
"""Added to a stated bound: the reduction and the reader's sampler differ in the last bits of float64."""


def _bounds(options: ConvertOptions) -> dict[str, float]:
    bounds = {path: getattr(options, name) for path, name in BOUND_OPTIONS.items()}
    for path, value in bounds.items():
        if value is not None and not (math.isfinite(value) and value >= 0):
            option = "--" + BOUND_OPTIONS[path].replace("_", "-")
            raise UsageError(f"{option}: expected a number >= 0, got {value!r}")
    return {path: value for path, value in bounds.items() if value is not None}


def _float32_times(clip: Any) -> Any:
    """Key times as glTF stores them, so the reduction and --verify judge the timing the file has
    (a player evaluates at float32 times). Times that float32 would merge stay, for the writer to report."""
    import numpy as np

    from quatconv.core.model import Clip, Track

    tracks = []
    for t in clip.tracks:
        times = t.times.astype(np.float32).astype(np.float64)
        if not (np.diff(times) > 0).all():
            times = t.times
        tracks.append(Track.trusted(t.node, t.path, times, t.values, t.interpolation, t.target))
    return Clip(clip.name, tracks)


class _Reduction:
    """--max-error*, --drop-constant and --verify for one conversion: reduces clips, keeps what --verify
    compares against, and fills the report."""

    def __init__(
        self,
        options: ConvertOptions,
        report: ConvertReport,
        on_warning: WarningHandler | None,
        output: str,
        csv_output: bool,
    ):
        self.options = options
        self.report = report
        self.on_warning = on_warning
        self.bounds = _bounds(options)
        report.bounds = dict(self.bounds)
        report.rotation_storage = options.rotation_storage
        self.active = bool(self.bounds) or options.drop_constant
        self.expected: list[tuple[int, Any]] = []
        self.node_values: dict[Any, dict[str, list[float]]] = {}
        if options.verify and options.dry_run:
            raise UsageError("--verify checks the written file; --dry-run writes none")
        for flag in ("verify", "drop_constant"):
            if getattr(options, flag) and csv_output:
                option = "--" + flag.replace("_", "-")
                raise UsageError(f"{option} applies to glTF output; CSV has no node values to check or set")
        if options.verify and output == "-":
            raise UsageError("--verify reads the written file back; it needs -o FILE, not stdout")

    def reduce(self, clip: Any, max_step_deg: float) -> tuple[Any, Any]:
        """(the reduced clip, the source clip as stored) -- both with float32 key times."""
        from quatconv.core.reduce import reduce_clip_with_stats
        from quatconv.io.gltf.writer import stored_values

        if self.options.verify or self.active:
            clip = _float32_times(clip)
        if not self.active:
            return clip, clip

        def store(path: str, values: Any) -> Any:
            return stored_values(path, values, self.options.rotation_storage)

        reduced, stats = reduce_clip_with_stats(
            clip,
            max_error_deg=self.bounds.get("rotation"),
            max_error_translation=self.bounds.get("translation"),
            max_error_scale=self.bounds.get("scale"),
            max_step_deg=max_step_deg,
            store=store,
        )
        for out, stat in zip(reduced.tracks, stats, strict=True):
            self.report.reduction.append(
                ChannelReduction(
                    clip.name, stat.node, stat.path, out.interpolation, stat.keys_in, stat.keys_out,
                    stat.max_error, stat.rms_error, bound=self.bounds.get(stat.path),
                )
            )  # fmt: skip
        return reduced, clip

    def drop_constant(
        self, reduced: Any, source: Any, rest_of: Callable[[Any], Any], may_set_static: Callable[[Any], bool]
    ) -> Any:
        """--drop-constant on one reduced clip; node values to set are collected by node key."""
        from quatconv.core.static import drop_constant_tracks

        if not self.options.drop_constant:
            return reduced
        drops = drop_constant_tracks(reduced, self.bounds.get, rest_of, may_set_static, source.tracks)
        for track, value in drops.static_values:
            key = track.target if track.target is not None else track.node
            self.node_values.setdefault(key, {})[track.path] = value
        dropped = {(t.node, t.path) for t in drops.dropped}
        entries = self.report.reduction
        for i, entry in enumerate(entries):
            if entry.animation == reduced.name and (entry.node, entry.path) in dropped:
                entries[i] = dataclasses.replace(entry, keys_out=0, dropped=True)
        for track in drops.kept:
            note = (
                f"{reduced.name}: node {track.node!r} {track.path} is constant but not its rest value, "
                "and another animation in the file leaves it unanimated (or drops it too); kept as one key"
            )
            self.report.warnings.append(("I-CONSTANT-KEPT", note))
            if self.on_warning:
                self.on_warning("I-CONSTANT-KEPT", note)
        return drops.clip

    def verify(self, path: str) -> None:
        """Read the written file back: paths with a bound are held to it against the source; the others
        (and a bound of 0) to VERIFY_ROTATION_DEG / VERIFY_RELATIVE against the source as the file should
        store it (float32, or the integer codes of --rotation-storage), which is what a corrupted or
        truncated write would break."""
        from quatconv.convert.verify import verify_file
        from quatconv.core.model import Clip, Track
        from quatconv.io.gltf.writer import stored_values

        if not self.options.verify:
            return
        storage = self.options.rotation_storage
        expected = []
        for index, clip in self.expected:
            tracks = []
            for t in clip.tracks:
                if self.bounds.get(t.path) or t.interpolation == "CUBICSPLINE":
                    tracks.append(t)
                else:
                    values = stored_values(t.path, t.values, storage)
                    tracks.append(Track.trusted(t.node, t.path, t.times, values, t.interpolation, t.target))
            expected.append((index, Clip(clip.name, tracks)))
        bounds = {}
        for track_path in ("rotation", "translation", "scale", "weights"):
            given = self.bounds.get(track_path)
            if given:
                bounds[track_path] = given + VERIFY_SLACK
            elif track_path == "rotation":
                bounds[track_path] = VERIFY_ROTATION_DEG
            else:
                scale = max(
                    [1.0] + [float(abs(t.values).max()) for _, c in self.expected for t in c.tracks
                             if t.path == track_path]
                )  # fmt: skip
                bounds[track_path] = VERIFY_RELATIVE * scale
        self.report.verified = verify_file(path, expected, bounds)


def _rest_of_node(doc: Any) -> Callable[[Any], Any]:
    """A track's node's static value in a source document (None when it cannot be told)."""
    from quatconv.convert.verify import REST_VALUES
    from quatconv.io.gltf.edit import decompose_matrix

    def rest_of(track: Any) -> Any:
        node = doc.items("nodes")[track.target]
        if "matrix" in node:
            try:
                return decompose_matrix(node["matrix"], doc.at(f"/nodes/{track.target}"))[track.path]
            except InputDataError:
                return None
        return node.get(track.path, REST_VALUES.get(track.path))

    return rest_of


def _animated_by(animations: Any) -> dict[int, set[tuple[int, str]]]:
    return {a.index: {(t.target, t.path) for t in a.clip.tracks} for a in animations}


def _describe_rotation(info: Any) -> str:
    """The rotation part of how a CSV was read: representation, Euler sequence and kind, unit."""
    unit = {True: "degrees", False: "radians", None: ""}[info.degrees]
    if info.representation in ("euler", "euler-sequence"):
        kind = "intrinsic" if info.euler.isupper() else "extrinsic"
        columns = " ".join(info.columns[c] for c in ("rx", "ry", "rz", "e1", "e2", "e3") if c in info.columns)
        preset = f"{info.euler_preset} = " if info.euler_preset else ""
        return f"euler {preset}{info.euler} ({kind}, {unit}; columns {columns})"
    if info.representation == "matrix":
        return f"matrix (worst |M^T M - I| {info.matrix_deviation:.2g})"
    if info.representation == "quat":
        return (
            f"quaternion (columns {' '.join(info.columns[c] for c in ('qx', 'qy', 'qz', 'qw'))} as x y z w)"
        )
    return f"{info.representation} ({unit or 'radians'})"


def describe_csv(info: Any) -> str:
    """How a CSV was read: representation and units, then time, node column and counts."""
    node = (
        f"node column {info.columns['node']!r}"
        if "node" in info.columns
        else f"no node column (node {info.nodes[0]!r})"
    )
    shift = f", shifted by {-info.time_shift:+.10g} s" if info.time_shift else ""
    unit = f"frames at {info.frame_rate:g} fps" if info.time_unit == "frame" else info.time_unit
    extra = ""
    if info.unwrapped:
        extra += f"; unwrapped {', '.join(info.unwrapped)}"
    if info.inserted_keys:
        extra += f"; {info.inserted_keys} keys added so no step exceeds the maximum"
    for done, rows in info.invalid_rows.items():
        extra += f"; {rows} invalid rotation row(s) {done}"
    return (
        f"{_describe_rotation(info)}; time column {info.columns['time']!r} in {unit}{shift}; {node}; "
        f"{_plural(len(info.nodes), 'node')}, {info.rows} rows{extra}"
    )
