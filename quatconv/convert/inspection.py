"""A CSV, glTF or BVH file as `quatconv inspect` sees it: its tracks, their rotation keys as stored, and
the report (a text table or JSON) of their timing and rotation health, and of what convert would write.

The readers normalize quaternions and (CSV) make their signs continuous; inspect wants what the file
holds, so the stored keys come from the reader's raw columns (CSV) or the accessors themselves (glTF).
The implausible results (convert/plausibility.py) are judged on the clips as convert reads them: for CSV
with convert's motion options (keys added where a source step turns half a turn, angles unwrapped), read
a second time with no keys added when the first read added any, so the table keeps the file's keys.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quatconv.convert.plausibility import Finding, find_implausible, implausible_warnings
from quatconv.core.health import PROBLEMS, TrackHealth, track_health
from quatconv.core.model import Clip
from quatconv.errors import printable, quoted
from quatconv.options import ConvertOptions, MotionOptions

CSV_READING_OPTIONS = (
    "euler",
    "degrees",
    "node",
    "columns",
    "delimiter",
    "header",
    "format",
    "times",
    "message",
    "time_unit",
    "frame_rate",
    "on_invalid",
    "length_unit",
)
"""CSV reading options (by flat name) inspect and plot pass through; glTF input has no use for them."""


@dataclass
class KeyframeFile:
    """The clips of one input, with each track's rotation keys as the file stores them.

    stored[c][t] belongs to clips[c].tracks[t]: an (N, 4) array for a rotation track whose file holds
    quaternions, else None (other paths, and rotations given as Euler angles, matrices...).
    """

    name: str
    format: str  # "csv", "gltf", "glb" or "bvh"
    read_as: str
    clips: list[Clip]
    animation_indices: list[int | None]  # glTF animation index of each clip; None for CSV
    stored: list[list[np.ndarray | None]]
    warnings: list[tuple[str, str]] = field(default_factory=list)
    # read_keyframes(converted=...): the clips as convert reads them (CSV: with its motion options; the
    # same tracks in the same order, keys added for turns included), and a CSV's full-turn steps
    converted: list[Clip] = field(default_factory=list)
    full_turns: list[Any] = field(default_factory=list)  # core.motion.FullTurns
    references: list[str] = field(default_factory=list)  # glTF: the files its buffers and images name


def _source(path: str) -> tuple[str, Any, bytes]:
    """(name for messages, what the reader takes, the first bytes to tell CSV from glTF), read once."""
    from quatconv.io.source import open_once

    return open_once(path, None)


def read_keyframes(
    path: str,
    csv_options: Mapping[str, Any] | None = None,
    *,
    motion: MotionOptions | None = None,
    converted: MotionOptions | None = None,
) -> KeyframeFile:
    """Read a CSV, glTF/GLB or BVH file ("-" for stdin) with the stored rotation keys beside the tracks.

    csv_options: CSV reading options by flat name (CSV_READING_OPTIONS), ignored for glTF and BVH.
    motion: read_csv's and read_bvh's, for Euler, axis-angle and rotvec input; by default max_step 0,
    which keeps exactly the file's keys. converted: also read the clips as convert would with these
    motion options (CSV and BVH; glTF's are its clips), into KeyframeFile.converted; for CSV the warnings
    and the read line are then that read's, what convert says.
    """
    from quatconv.convert.sources import input_kind

    name, source, head = _source(path)
    kind = input_kind(name, head)
    options, stored_motion = dict(csv_options or {}), motion or MotionOptions(max_step=0.0)
    if kind == "bvh":
        data = _read_bvh(name, source, stored_motion)
        if converted is not None:
            if hasattr(source, "seek"):
                source.seek(0)  # stdin, a FIFO: the bytes read once, in memory
            data.converted = _read_bvh(name, source, converted).clips
        return data
    if kind != "csv":
        data = _read_gltf(name, source)
        data.converted = data.clips if converted is not None else []
        return data
    if converted is None:
        return _read_csv(name, source, options, stored_motion)[0]
    as_converted, info = _read_csv(name, source, options, converted)
    data = as_converted
    if info.inserted_keys or stored_motion != MotionOptions(max_step=0.0):
        if hasattr(source, "seek"):
            source.seek(0)  # stdin, a FIFO: the bytes read once, in memory
        data = _read_csv(name, source, options, stored_motion)[0]
        data.read_as, data.warnings = as_converted.read_as, as_converted.warnings
    data.converted, data.full_turns = as_converted.clips, info.full_turns
    return data


def _read_csv(
    name: str, source: Any, options: dict[str, Any], motion: MotionOptions
) -> tuple[KeyframeFile, Any]:
    from quatconv.convert.sources import describe_csv
    from quatconv.io.csv.reader import read_csv_with_info

    grouped = ConvertOptions.from_flat(**options)  # the reading and time groups (CSV_READING_OPTIONS)
    grouped.validate()  # the rules between them (--times with --frame-rate, --message with --format)
    warnings: list[tuple[str, str]] = []
    clip, info = read_csv_with_info(
        source,
        reading=grouped.read,
        time=grouped.time,
        motion=motion,
        on_warning=lambda code, message: warnings.append((code, message)),
        keep_stored=True,
        length_unit=grouped.length_unit,
    )
    stored = [info.stored_quaternions.get(t.node) if t.path == "rotation" else None for t in clip.tracks]
    return KeyframeFile(name, "csv", describe_csv(info), [clip], [None], [stored], warnings), info


def _read_bvh(name: str, source: Any, motion: MotionOptions) -> KeyframeFile:
    """A BVH file: Euler channels, so no stored quaternions; its read-as line names the wrapped channels."""
    from quatconv.convert.sources import describe_bvh
    from quatconv.io.bvh.reader import read_bvh

    warnings: list[tuple[str, str]] = []
    read = read_bvh(source, motion=motion, on_warning=lambda code, message: warnings.append((code, message)))
    stored: list[np.ndarray | None] = [None] * len(read.clip.tracks)
    return KeyframeFile(name, "bvh", describe_bvh(read.info), [read.clip], [None], [stored], warnings)


def _read_gltf(name: str, source: Any) -> KeyframeFile:
    from quatconv.io.gltf.accessors import read_accessor
    from quatconv.io.gltf.reader import read_gltf_document

    doc, animations = read_gltf_document(source)
    stored_all = []
    for animation in animations:
        channels = doc.json["animations"][animation.index]["channels"]
        samplers = doc.json["animations"][animation.index]["samplers"]
        # The reader makes one track per channel with a node, in channel order.
        read = [c for c in range(len(channels)) if c not in animation.passthrough_channels]
        stored: list[np.ndarray | None] = []
        for c, track in zip(read, animation.clip.tracks, strict=True):
            if track.path != "rotation":
                stored.append(None)
                continue
            sampler = samplers[channels[c]["sampler"]]
            values = read_accessor(
                doc, sampler["output"], f"/animations/{animation.index}/samplers/{channels[c]['sampler']}"
            )
            stored.append(values.reshape(-1, 3, 4)[:, 1] if track.interpolation == "CUBICSPLINE" else values)
        stored_all.append(stored)
    channels = sum(len(a.clip.tracks) for a in animations)
    nodes = len({t.target for a in animations for t in a.clip.tracks})
    read_as = (
        f"glTF{' (GLB)' if doc.binary else ''}, {_plural(len(animations), 'animation')}, "
        f"{_plural(channels, 'channel')} on {_plural(nodes, 'node')}"
    )
    return KeyframeFile(
        name,
        "glb" if doc.binary else "gltf",
        read_as,
        [a.clip for a in animations],
        [a.index for a in animations],
        stored_all,
        references=[str(path) for path in doc.referenced_files()],
    )


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


@dataclass
class AnimationHealth:
    name: str
    index: int | None
    tracks: list[TrackHealth]


@dataclass
class FileHealth:
    """What inspect reports for one file."""

    file: str
    format: str
    read_as: str
    warnings: list[tuple[str, str]]
    animations: list[AnimationHealth]
    # The implausible results of the clips as convert reads them, as problem entries (problems())
    implausible: list[dict[str, Any]] = field(default_factory=list)

    def problems(self) -> list[dict[str, Any]]:
        """One entry per finding (code in health.PROBLEMS): per rotation track in file order, then the
        implausible results (a long clip, dense keys, spins, full-turn steps)."""
        found = []
        for animation in self.animations:
            for track in animation.tracks:
                health = track.rotation
                if health is None:
                    continue
                counts = {
                    "non-unit": (health.non_unit, health.first_non_unit),
                    "sign-flip": (health.sign_flips, health.first_sign_flip),
                    "half-turn-step": (health.half_turn_steps, health.first_half_turn),
                }
                for code in health.problems:
                    keys, first = counts[code]
                    found.append(
                        {"code": code, "animation": animation.name, "node": track.node, "keys": keys,
                         "first_key": first}
                    )  # fmt: skip
        return found + self.implausible


def inspect_file(
    path: str, csv_options: Mapping[str, Any] | None = None, motion: MotionOptions | None = None
) -> FileHealth:
    """Read a file and measure every track (see health.track_health), and judge what convert would write
    (convert/plausibility.py) with these motion options (default convert's).

    >>> report = inspect_file("fixtures/arm_quat.csv")
    >>> [(t.node, t.path, t.timing.keys) for t in report.animations[0].tracks][:2]
    [('shoulder', 'rotation', 9), ('shoulder', 'translation', 9)]
    """
    data = read_keyframes(path, csv_options, converted=motion or MotionOptions())
    animations = [
        AnimationHealth(
            clip.name, index, [track_health(t, s) for t, s in zip(clip.tracks, stored, strict=True)]
        )
        for clip, index, stored in zip(data.clips, data.animation_indices, data.stored, strict=True)
    ]
    findings = find_implausible(data.converted)
    warnings = data.warnings + implausible_warnings(data.name, data.format, data.converted, findings)
    return FileHealth(
        data.name, data.format, data.read_as, warnings, animations, _implausible(data, findings)
    )


def _implausible(data: KeyframeFile, findings: list[Finding]) -> list[dict[str, Any]]:
    """Problem entries of the findings, their first key counted in the track as stored (a key added for a
    turn counts as the file's key that ends its step), and of the CSV reader's full-turn steps."""
    found = []
    for finding in findings:
        track = data.converted[finding.clip].tracks[finding.track]
        # A spin's first step ends one key after it starts; the others name the key itself.
        time = track.times[finding.key + (finding.code == "W-SPIN")]
        stored = data.clips[finding.clip].tracks[finding.track].times
        found.append(
            {"code": finding.code[2:].lower(), "animation": data.converted[finding.clip].name, "node": track.node,
             "keys": finding.count, "first_key": int(np.searchsorted(stored, time, side="left"))}
        )  # fmt: skip
    by_node: dict[str, list[Any]] = {}
    for turns in data.full_turns:
        by_node.setdefault(turns.node, []).append(turns)
    for node, turns in by_node.items():
        found.append(
            {"code": "full-turn-step", "animation": data.clips[0].name, "node": node,
             "keys": sum(t.count for t in turns), "first_key": min(t.first_key for t in turns)}
        )  # fmt: skip
    return found


def _number(value: float | None) -> float | None:
    # JSON has no inf or NaN; a finite float is kept to full precision.
    return None if value is None else float(value)


def health_as_json(report: FileHealth) -> dict[str, Any]:
    """The JSON object of one file (docs/inspect.md documents the schema)."""
    animations = []
    for animation in report.animations:
        channels = []
        for t in animation.tracks:
            rotation = None
            if t.rotation is not None:
                h = t.rotation
                rotation = {
                    "stored_quaternions": h.non_unit is not None,
                    "non_unit": h.non_unit,
                    "first_non_unit_key": h.first_non_unit,
                    "worst_length_error": _number(h.worst_length_error),
                    "sign_flips": h.sign_flips,
                    "first_sign_flip_key": h.first_sign_flip,
                    "largest_step_deg": h.largest_step_deg,
                    "largest_step_key": h.largest_step_key,
                    "half_turn_steps": h.half_turn_steps,
                    "first_half_turn_key": h.first_half_turn,
                    "peak_speed_deg_per_s": h.peak_speed_deg_s,
                    "peak_speed_key": h.peak_speed_key,
                }
            channels.append(
                {
                    "node": t.node,
                    "node_index": t.target,
                    "path": t.path,
                    "interpolation": t.interpolation,
                    "keys": t.timing.keys,
                    "start": t.timing.start,
                    "end": t.timing.end,
                    "duration": t.timing.duration,
                    "frame_rate": _number(t.timing.frame_rate),
                    "regular_spacing": t.timing.regular,
                    "rotation": rotation,
                }
            )
        animations.append({"name": animation.name, "index": animation.index, "channels": channels})
    return {
        "file": report.file,
        "format": report.format,
        "read_as": report.read_as,
        "warnings": [{"code": code, "message": message} for code, message in report.warnings],
        "animations": animations,
        "problems": report.problems(),
    }


def _table(rows: list[list[str]], right: set[int]) -> list[str]:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return [
        "  ".join(
            cell.rjust(w) if i in right else cell.ljust(w)
            for i, (cell, w) in enumerate(zip(row, widths, strict=True))
        ).rstrip()
        for row in rows
    ]


def _g(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}"


def format_health(report: FileHealth) -> str:
    """The text inspect prints for one file: how it was read, a table per animation, the findings."""
    lines = [f"{report.file}: read as {report.read_as}"]
    lines += [f"  {'Note' if c.startswith('I-') else 'Warning'}: {m} [{c}]" for c, m in report.warnings]
    if not report.animations:
        lines.append("  no animations")
    for animation in report.animations:
        lines.append(f"animation {quoted(animation.name)}: {_plural(len(animation.tracks), 'channel')}")
        rows = [
            ["node", "path", "interp", "keys", "duration s", "fps", "non-unit", "sign flips", "max step deg",
             "peak deg/s"]
        ]  # fmt: skip
        for t in animation.tracks:
            timing = t.timing
            fps = (
                "-"
                if timing.frame_rate is None
                else _g(timing.frame_rate, 5)
                if timing.regular
                else "irregular"
            )
            row = [printable(t.node), t.path, t.interpolation, str(timing.keys), _g(timing.duration, 6), fps]
            h = t.rotation
            if h is None:
                row += ["", "", "", ""]
            else:
                non_unit = "n/a" if h.non_unit is None else str(h.non_unit)
                if h.worst_length_error is not None and h.non_unit:
                    non_unit += f" (worst {_g(h.worst_length_error, 3)})"
                flips = "n/a" if h.sign_flips is None else str(h.sign_flips)
                if h.first_sign_flip is not None:
                    flips += f" (key {h.first_sign_flip})"
                row += [non_unit, flips, _g(h.largest_step_deg), _g(h.peak_speed_deg_s)]
            rows.append(row)
        lines += ["  " + line for line in _table(rows, right={3, 4, 5, 8, 9})]
    found = report.problems()
    if not found:
        lines.append("problems: none")
    for problem in found:
        first = f", first at key {problem['first_key']}" if problem["first_key"] is not None else ""
        lines.append(
            f"problem: animation {quoted(problem['animation'])} node {quoted(problem['node'])}: {problem['keys']} "
            f"{PROBLEMS[problem['code']]}{first} [{problem['code']}]"
        )
    return "\n".join(lines)
