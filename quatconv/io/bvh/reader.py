"""BVH motion capture -> a Skeleton and a Clip, with file:line in every error.

The steps, each in its module: text.py (the bytes as lines, numbers), hierarchy.py (HIERARCHY: the
nodes), motion.py (MOTION: Frames, Frame Time, the rows), tracks.py (Euler channels to quaternions,
positions to translations, lengths to metres). This module runs them in order and says how it read the
file (BvhInfo).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import BinaryIO

from quatconv.core.model import Clip
from quatconv.core.skeleton import Skeleton
from quatconv.core.units import LENGTH_UNITS
from quatconv.defaults import BVH_LENGTH_UNIT
from quatconv.errors import InputDataError, QuatconvWarning, printable
from quatconv.io.bvh.hierarchy import read_hierarchy
from quatconv.io.bvh.model import BvhFile
from quatconv.io.bvh.motion import read_header, read_rows
from quatconv.io.bvh.text import BvhSource
from quatconv.io.bvh.tracks import (
    Built,
    MotionSettings,
    build_tracks,
    channel_labels,
    skeleton_of,
    track_count,
)
from quatconv.io.csv.text import default_name
from quatconv.io.source import read_input
from quatconv.options import Limits, MotionOptions

WarningHandler = Callable[[str, str], None]


@dataclass
class BvhInfo:
    """How a BVH file was read: what the "read as" line says and tests check."""

    source: str
    joints: int  # ROOT and JOINT nodes
    roots: int
    end_sites: int
    frames: int
    frame_time: float
    # the axes of the rotation channels in file order ("ZXY", or "ZX" for two) -> the joints with them
    sequences: dict[str, list[str]]
    positioned: list[str]  # joints with position channels
    length_unit: str
    length_unit_given: bool
    unwrapped: dict[str, int] = field(default_factory=dict)  # channel -> its steps the unwrap rule unwraps
    inserted_keys: int = 0
    warnings: list[tuple[str, str]] = field(default_factory=list)


@dataclass(frozen=True, eq=False)
class BvhRead:
    """Everything one read gives: the clip, the skeleton it animates, the file as written, and how."""

    clip: Clip
    skeleton: Skeleton
    file: BvhFile
    info: BvhInfo


def metres_per(unit: str) -> float:
    """The metres of one `length_unit`; ValueError for a name LENGTH_UNITS does not have."""
    if unit not in LENGTH_UNITS:
        raise ValueError(f"length_unit must be one of {', '.join(LENGTH_UNITS)}, got {unit!r}")
    return LENGTH_UNITS[unit]


def parse_bvh(src: BvhSource, max_keys: int) -> BvhFile:
    """The file as written: its hierarchy and its motion numbers (no conversion)."""
    nodes, motion_line = read_hierarchy(src)
    labels = channel_labels(nodes)
    if not labels:
        raise InputDataError(
            f"{src.at(motion_line)}: no joint has CHANNELS: the hierarchy has nothing that moves"
        )
    frames, frame_time, frames_line, time_line = read_header(src, motion_line, track_count(nodes), max_keys)
    values, row_lines = read_rows(src, time_line, frames, frames_line, labels)
    return BvhFile(src.name, nodes, frame_time, values, row_lines)


def _notes(src: BvhSource, bvh: BvhFile, built: Built, emit: WarningHandler) -> None:
    """I-UNWRAPPED for unwrapped steps, W-AMBIGUOUS-WRAP for steps of about a full turn the unwrap rule
    could not decide."""
    if built.unwrapped:
        count = sum(built.unwrapped.values())
        emit(
            "I-UNWRAPPED",
            f"{src.at(None)}: unwrapped {count} step(s) of about a full turn in channel(s) "
            f"{', '.join(map(printable, built.unwrapped))}: wrapped angles, such as 179 -> -179 degrees for a "
            "2-degree step; pass --unwrap never to take every step as written",
        )
    if built.undecided:
        label = min(built.undecided, key=lambda n: built.undecided[n].first[0][1])
        before, row, written = built.undecided[label].first[0]
        short = written - round(written / 360.0) * 360.0
        count = sum(n.count for n in built.undecided.values())
        more = f" ({count} such steps)" if count > 1 else ""
        emit(
            "W-AMBIGUOUS-WRAP",
            f"{src.at(int(bvh.row_lines[row]))}: channel {printable(label)} steps by {written:+.6g} degrees from "
            f"line {int(bvh.row_lines[before])}, about a full turn, and the data cannot tell a wrap (a "
            f"{short:+.6g}-degree step) from a turn{more}: it is taken as written; --unwrap always takes such "
            "steps the short way, --unwrap never takes every step as written",
        )


def read_bvh(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    length_unit: str | None = None,
    motion: MotionOptions | None = None,
    limits: Limits | None = None,
    name: str | None = None,
    interpolation: str = "LINEAR",
    on_warning: WarningHandler | None = None,
) -> BvhRead:
    """Read a BVH motion capture file: its skeleton, and a Clip with a rotation track per joint that has
    rotation channels and a translation track per joint that has position channels.

    Parameters
    ----------
    source : str, path-like or binary file
        The file's path, "-" for stdin, or an open binary stream.
    length_unit : {"mm", "cm", "m", "in", "ft"} or None
        The unit of the file's OFFSETs and positions; they become metres. None: centimetres, BVH's
        usual unit (defaults.BVH_LENGTH_UNIT).
    motion : MotionOptions, optional
        max_step and unwrap, as for CSV Euler columns (read_csv): wrapped angles are unwrapped, and steps
        that turn half a turn or more get keys.
    limits : Limits, optional
        max_keys (every track's keys together, checked from Frames before any row is parsed) and
        max_input_size (bytes).
    name : str, optional
        The animation's name (default: the file's stem).
    interpolation : {"LINEAR", "STEP"}, default "LINEAR"
        The tracks' interpolation.
    on_warning : callable, optional
        ``on_warning(code, message)`` receives warnings and notes (default: `warnings.warn`).

    Returns
    -------
    BvhRead
        clip, skeleton (joints and End Sites in file order, rest translations in metres), file (the
        BvhFile as written: channels in their order, OFFSETs and numbers in the file's unit) and info.

    Raises
    ------
    InputDataError
        The file is missing or unreadable, over a limit, or not a well-formed BVH file; the message
        names the line.
    ValueError
        length_unit is not one of the names above.

    Examples
    --------
    >>> read = read_bvh("tests/data/bvh/pybvh_cmu_12_01_walk.bvh")
    >>> read.info.frames, 1 / read.info.frame_time, read.info.sequences.keys(), read.skeleton.names[:2]
    (524, 120.00048000192001, dict_keys(['ZYX']), ('Hips', 'LHipJoint'))
    """
    unit = length_unit or BVH_LENGTH_UNIT
    metres = metres_per(unit)
    motion, limits = motion or MotionOptions(), limits or Limits()
    src = BvhSource(*read_input(source, "a BVH file", limits.get("max_input_size"))[:2])
    bvh = parse_bvh(src, limits.get("max_keys"))
    src.release()  # the bytes are the size of the numbers: not held while the tracks are built
    skeleton = skeleton_of(src, bvh, metres)
    settings = MotionSettings(
        motion.get("max_step"), motion.get("unwrap"), limits.get("max_keys"), interpolation
    )
    built = build_tracks(src, bvh, metres, settings)
    collected: list[tuple[str, str]] = []

    def emit(code: str, message: str) -> None:
        collected.append((code, message))
        if on_warning is not None:
            on_warning(code, message)
        else:
            warnings.warn(QuatconvWarning(code, message), stacklevel=3)

    _notes(src, bvh, built, emit)
    info = describe(bvh, unit, length_unit is not None, built, collected)
    return BvhRead(Clip(name or default_name(src.name), built.tracks), skeleton, bvh, info)


def describe(bvh: BvhFile, unit: str, given: bool, built: Built, collected: list[tuple[str, str]]) -> BvhInfo:
    sequences: dict[str, list[str]] = {}
    for node in bvh.nodes:
        if node.rotation_order:
            sequences.setdefault(node.rotation_order, []).append(str(node.name))
    return BvhInfo(
        source=bvh.name,
        joints=sum(node.kind != "End Site" for node in bvh.nodes),
        roots=sum(node.kind == "ROOT" for node in bvh.nodes),
        end_sites=sum(node.kind == "End Site" for node in bvh.nodes),
        frames=bvh.frames,
        frame_time=bvh.frame_time,
        sequences=sequences,
        positioned=[str(node.name) for node in bvh.nodes if node.axes("position")],
        length_unit=unit,
        length_unit_given=given,
        unwrapped=dict(built.unwrapped),
        inserted_keys=built.inserted,
        warnings=collected,
    )
