"""One conversion, as `quatconv convert` runs it: read (CSV or glTF), resample, write; and what happened.

The CLI parses options into ConvertOptions and prints ConvertReport.summary(); library users call
convert() the same way.
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, BinaryIO

from .defaults import MATRIX_TOLERANCE, MAX_INPUT_SIZE, MAX_KEYS
from .errors import InputDataError, UsageError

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

    def summary(self) -> str:
        """What was written, in one line (or, for a dry run, each node's first key)."""
        from .gltf_write import format_size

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
        return (
            f"quatconv: {self.input}: {self.keys_in} keys in -> {self.keys_out} keys out{rate}"
            f"{quantized}; wrote {written} ({self.format.upper()}, {size})"
        )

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


def _open_input(path: str, max_size: int | None) -> tuple[str, bytes | None]:
    """stdin is read once here (to sniff its kind); files are read by their readers."""
    if path == "-":
        from .inputs import read_input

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
    from .gltf_write import ROTATION_STORAGES, output_format

    options = options or ConvertOptions()
    if not options.dry_run:
        output_format(output)
    if options.rotation_storage not in ROTATION_STORAGES:
        raise ValueError(f"rotation_storage must be one of {', '.join(ROTATION_STORAGES)}")
    name, data = _open_input(input, options.max_input_size)
    head = data[:64] if data is not None else _head(input)
    source: Any = _stream(name, data) if data is not None else input
    if input_kind(name, head) == "gltf":
        defaults = ConvertOptions()
        given = [opt for opt in CSV_ONLY_OPTIONS if getattr(options, opt) != getattr(defaults, opt)]
        if given or options.model:
            listed = ", ".join(
                "--" + opt.replace("_", "-") for opt in [*given, *(["model"] if options.model else [])]
            )
            raise UsageError(f"{name}: {listed} apply to CSV input; this input is glTF")
        return _convert_gltf(name, source, output, options, on_read)
    if options.animations:
        raise UsageError(f"{name}: --animation applies to glTF input; this input is CSV")
    return _convert_csv(name, source, output, options, on_warning, on_read)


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
) -> ConvertReport:
    from .csv_io import read_csv
    from .gltf_write import build_document, write_document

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
    clip = _clip_options(clip, options, report)
    if on_read:
        on_read(report.conventions())
    if options.dry_run:
        report.first_frames = [
            (t.node, tuple(float(c) for c in t.values[0])) for t in clip.tracks if t.path == "rotation"
        ]
        return report
    if options.fps is not None:
        clip = _resample(name, clip, options)
    if options.model:
        doc, blob, extra, error = _attach(clip, output, options)
    else:
        mesh: Any = {"triad": "triad", "none": None}.get(options.mesh.lower())
        if options.mesh.lower() not in ("triad", "none"):
            from .meshes import load_mesh

            mesh = load_mesh(options.mesh)
        doc, blob, error = build_document(clip, mesh=mesh, rotation_storage=options.rotation_storage)
        extra = []
    report.format, report.files = write_document(doc, blob, output, embed=options.embed, extra_files=extra)
    report.keys_out, report.rotation_error_deg = clip.key_count, error
    return report


def _resample(name: str, clip: Any, options: ConvertOptions) -> Any:
    from .interpolate import resample_clip

    assert options.fps is not None
    try:
        return resample_clip(clip, options.fps, options.max_keys)
    except InputDataError as exc:
        raise InputDataError(f"{name}: {exc}") from None


def _clip_options(clip: Any, options: ConvertOptions, report: ConvertReport) -> Any:
    """--relative-to, --source-frame/--axes and --loop, in that order, noted in the read line."""
    from .clip_ops import change_clip_basis, close_loop, parse_reference, relative_to
    from .frames import axis_map, format_axes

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
    clip: Any, output: str, options: ConvertOptions
) -> tuple[dict[str, Any], bytes, list[tuple[str, bytes]], float]:
    """Put a CSV clip into the --model document, on the nodes its names (or --node-map) name."""
    from .gltf_edit import edit_document
    from .gltf_read import read_gltf
    from .model import Clip, Track

    _, doc, animations = read_gltf(
        options.model,
        return_document=True,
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
    tracks = []
    for track in clip.tracks:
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
        tracks.append(
            Track(wanted, track.path, track.times, track.values, track.interpolation, target=matches[0])
        )
    attached = Clip(clip.name, tracks)
    same_name = [
        a.index
        for a in animations
        if a.clip.name == clip.name and doc.json["animations"][a.index].get("name") == clip.name
    ]
    if same_name and not options.append:
        replacements, additions = {same_name[0]: attached}, []
    else:
        replacements, additions = {}, [attached]
    return edit_document(
        doc, animations, replacements, additions, output, rotation_storage=options.rotation_storage
    )


def _convert_gltf(
    name: str, source: Any, output: str, options: ConvertOptions, on_read: Callable[[str], None] | None
) -> ConvertReport:
    from .gltf_edit import edit_document
    from .gltf_read import read_gltf
    from .gltf_write import write_document

    _, doc, animations = read_gltf(
        source, return_document=True, max_keys=options.max_keys, max_input_size=options.max_input_size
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
    if on_read:
        on_read(report.conventions())
    if options.dry_run:
        report.first_frames = [
            (t.node, tuple(float(c) for c in t.key_values[0]))
            for a in selected
            for t in a.clip.tracks
            if t.path == "rotation"
        ]
        return report
    replacements = {}
    for animation in selected:
        clip = _resample(name, animation.clip, options) if options.fps is not None else animation.clip
        replacements[animation.index] = clip
    edited, blob, extra, error = edit_document(
        doc, animations, replacements, [], output, rotation_storage=options.rotation_storage
    )
    report.format, report.files = write_document(edited, blob, output, embed=options.embed, extra_files=extra)
    report.keys_out = sum(c.key_count for c in replacements.values())
    report.rotation_error_deg = error
    return report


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
