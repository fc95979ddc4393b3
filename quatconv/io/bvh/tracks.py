"""A BVH file's numbers -> a Skeleton and a Clip: per joint, its rotation channels in file order as an
intrinsic Euler sequence in degrees (Zrotation Xrotation Yrotation: R = Rz Rx Ry), its position channels
added to its OFFSET, every length times the length unit's metres.

A joint's local transform is its translation (OFFSET, plus its position channels when it has them) then
its rotation, as Biovision's format and three.js's BVHLoader read it. Wrapped angles (179.9 -> -179.8) are
unwrapped and steps that turn half a turn or more get keys, by the same rules as CSV Euler columns
(core.wraps, core.motion).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quatconv.core import rotations
from quatconv.core.model import Track
from quatconv.core.motion import NodeMotion, StepNotes
from quatconv.core.skeleton import Skeleton
from quatconv.core.timebase import Float32TimeError, check_float32
from quatconv.core.wraps import NO_WRAPS, find_wraps
from quatconv.errors import InputDataError, quoted
from quatconv.io.bvh.model import BvhFile, BvhNode
from quatconv.io.bvh.text import BvhSource

FLOAT32_MAX = float(np.finfo(np.float32).max)
END_SITE_SUFFIX = "_End"
"""An End Site's node is named after its joint: LeftToeBase -> LeftToeBase_End (LeftToeBase_End.2 if
a joint already has that name)."""
QUATERNION_ROWS = 1 << 16
"""Frames of Euler angles one from_euler call takes at most, over the joints it takes (euler_batches)."""


@dataclass(frozen=True)
class MotionSettings:
    """What the motion rules take: max_step (None: keys only for turns), unwrap, max_keys, interpolation."""

    max_step: float | None
    unwrap: str
    max_keys: int
    interpolation: str = "LINEAR"


@dataclass
class Built:
    """The tracks of a BVH file and what building them did."""

    tracks: list[Track] = field(default_factory=list)
    # channel label -> its steps the unwrap rule takes for wraps (179 -> -179), whether or not keys were
    # added (inspect adds none, and reports them all the same)
    unwrapped: dict[str, int] = field(default_factory=dict)
    undecided: dict[str, StepNotes] = field(default_factory=dict)  # channel label -> steps left as written
    inserted: int = 0
    clip_keys: int = 0  # the keys of every track before any is added (frames times tracks)


def node_names(bvh: BvhFile) -> list[str]:
    """Each node's name: a joint's own, an End Site's its joint's with END_SITE_SUFFIX (made unique)."""
    used = {node.name for node in bvh.nodes if node.name is not None}
    names: list[str] = []
    for node in bvh.nodes:
        if node.name is not None:
            names.append(node.name)
            continue
        base = names[node.parent] + END_SITE_SUFFIX
        name, n = base, 1
        while name in used:
            n += 1
            name = f"{base}.{n}"
        used.add(name)
        names.append(name)
    return names


def channel_labels(nodes: tuple[BvhNode, ...]) -> list[str]:
    """How a message names each motion column: "'Hips' Zrotation"."""
    return [f"{quoted(node.name)} {channel}" for node in nodes for channel in node.channels]


def track_count(nodes: tuple[BvhNode, ...]) -> int:
    """Tracks the clip will have: one per joint with rotation channels, one per joint with positions."""
    return sum(bool(node.axes("rotation")) + bool(node.axes("position")) for node in nodes)


def skeleton_of(src: BvhSource, bvh: BvhFile, metres: float) -> Skeleton:
    """The hierarchy with its OFFSETs in metres."""
    rest = np.array([node.offset for node in bvh.nodes], dtype=np.float64) * metres
    too_large = np.flatnonzero((np.abs(rest) > FLOAT32_MAX).any(axis=1))
    if too_large.size:
        node = bvh.nodes[int(too_large[0])]
        raise InputDataError(
            f"{src.at(node.line)}: OFFSET {list(node.offset)} is too large for glTF's float32"
        )
    return Skeleton(
        tuple(node_names(bvh)),
        tuple(node.parent for node in bvh.nodes),
        rest,
        tuple(node.kind == "End Site" for node in bvh.nodes),
    )


def frame_times(src: BvhSource, bvh: BvhFile) -> np.ndarray:
    """Frame k at k * Frame Time, checked against glTF's float32 times."""
    times = np.arange(bvh.frames, dtype=np.float64) * bvh.frame_time
    try:
        check_float32(times)
    except Float32TimeError as exc:
        row = exc.rows[0] + (0 if exc.kind in ("not-finite", "overflow") else 1)
        raise InputDataError(
            f"{src.at(int(bvh.row_lines[row]))}: frame {row + 1} at {times[row]:.9g} s does not fit glTF's "
            f"float32 times (Frame Time {bvh.frame_time:g} s): frames this close or this late cannot be told apart"
        ) from None
    return times


@dataclass(frozen=True)
class JointAngles:
    """One joint's rotation channels as its Euler sequence takes them: (frames, 3) angles in the order of
    `euler`'s letters (a missing axis at 0), and how a message names each column."""

    euler: str
    angles: np.ndarray
    labels: list[str]
    present: list[bool]  # which columns the file has (the others are the padding at 0)


def joint_angles(bvh: BvhFile, index: int, column: int) -> JointAngles:
    node = bvh.nodes[index]
    euler = node.euler
    by_letter = {"XYZ"[axis]: column + i for i, axis in node.axes("rotation")}
    angles = np.zeros((bvh.frames, 3))
    labels = []
    for k, letter in enumerate(euler):
        if letter in by_letter:
            angles[:, k] = bvh.motion[:, by_letter[letter]]
            labels.append(f"{quoted(node.name)} {node.channels[by_letter[letter] - column]}")
        else:
            labels.append(f"{quoted(node.name)} (no {letter}rotation)")
    return JointAngles(euler, angles, labels, [letter in by_letter for letter in euler])


def euler_batches(bvh: BvhFile) -> dict[int, list[int]]:
    """Rotating joint -> the joints whose quaternions one from_euler call makes with its own: joints of
    the same Euler sequence, in file order, QUATERNION_ROWS frames in all (at least one joint). One call
    per joint would be thousands of calls on a file of thousands of short joints; one call for all would
    hold every joint's angles and the call's temporaries at once on a long take."""
    per_call = max(1, QUATERNION_ROWS // max(bvh.frames, 1))
    by_sequence: dict[str, list[int]] = {}
    for index, node in enumerate(bvh.nodes):
        if node.axes("rotation"):
            by_sequence.setdefault(node.euler, []).append(index)
    batch_of = {}
    for indices in by_sequence.values():
        for k in range(0, len(indices), per_call):
            batch = indices[k : k + per_call]
            batch_of.update(dict.fromkeys(batch, batch))
    return batch_of


def joint_quaternions(
    bvh: BvhFile, batch: list[int], columns: list[int]
) -> dict[int, tuple[JointAngles, np.ndarray]]:
    """The angles and quaternions of a batch of joints of one Euler sequence, with one from_euler call."""
    joints = [joint_angles(bvh, i, columns[i]) for i in batch]
    stacked = np.concatenate([joint.angles for joint in joints])
    quats = rotations.from_euler(joints[0].euler, stacked, degrees=True)
    del stacked
    return {
        i: (joint, part) for i, joint, part in zip(batch, joints, np.split(quats, len(batch)), strict=True)
    }


def _count_wraps(joint: JointAngles, unwrap: str, built: Built) -> None:
    """The unwrap rule's wraps in each of the joint's channels, for the read line and the note."""
    for k, present in enumerate(joint.present):
        wraps = find_wraps(joint.angles[:, k], 180.0, unwrap) if present else NO_WRAPS
        if wraps.steps.size:
            built.unwrapped[joint.labels[k]] = int(wraps.steps.size)


def _rotation_track(
    bvh: BvhFile,
    joint: JointAngles,
    quats: np.ndarray,
    times: np.ndarray,
    settings: MotionSettings,
    built: Built,
    name: str,
) -> Track:
    """The joint's rotation track: its quaternions, keys added for turns of half a turn or more (or of
    more than max_step), wrapped angles unwrapped to tell them (core.motion)."""
    steps = np.abs(np.diff(joint.angles, axis=0))
    key_times = times
    # A step of one channel over half a turn can be a wrap; a step whose channels add up to less than
    # the limit needs no key (core.motion's own bound): most joints have neither, and skip the rules.
    if steps.max(initial=0.0) > 180.0:
        _count_wraps(joint, settings.unwrap, built)
    limit = 180.0 if settings.max_step is None else min(settings.max_step, 180.0)
    if settings.max_step != 0 and steps.sum(axis=1).max(initial=0.0) >= limit * (1 - 1e-9):
        motion = NodeMotion(
            "euler-sequence", joint.angles, joint.euler, True, settings.unwrap, settings.max_step,
            joint.labels, settings.max_keys, built.clip_keys + built.inserted,
        )  # fmt: skip
        try:
            key_times, quats = motion.apply(name, slice(None), times, quats)
        except InputDataError as exc:
            raise InputDataError(f"{bvh.name}: {exc}", params=exc.params) from None
        built.inserted += motion.inserted
        built.undecided.update(motion.undecided)
    quats = rotations.make_continuous(quats, copy=False)
    # from_euler's quaternions are unit and the frame times checked: no second pass over every key.
    return Track.trusted(name, "rotation", key_times, quats, settings.interpolation)  # type: ignore[arg-type]


def _translation_track(
    src: BvhSource, bvh: BvhFile, index: int, column: int, times: np.ndarray, metres: float, name: str,
    interpolation: str,
) -> Track:  # fmt: skip
    """The joint's translation track: OFFSET plus its position channels (missing axes add 0), in metres."""
    node = bvh.nodes[index]
    values = np.tile(np.asarray(node.offset, dtype=np.float64), (bvh.frames, 1))
    for i, axis in node.axes("position"):
        values[:, axis] += bvh.motion[:, column + i]
    values *= metres
    too_large = np.flatnonzero((np.abs(values) > FLOAT32_MAX).any(axis=1))
    if too_large.size:
        row = int(too_large[0])
        raise InputDataError(
            f"{src.at(int(bvh.row_lines[row]))}: the position of joint {quoted(node.name)} is too large for "
            "glTF's float32"
        )
    return Track(name, "translation", times, values, interpolation)  # type: ignore[arg-type]


def build_tracks(src: BvhSource, bvh: BvhFile, metres: float, settings: MotionSettings) -> Built:
    """Per joint in hierarchy order: its rotation track (if it has rotation channels), then its
    translation track (if it has position channels). A joint's angles are gathered when its batch's
    quaternions are made (euler_batches) and let go once its track is built."""
    times = frame_times(src, bvh)
    names = node_names(bvh)
    built = Built(clip_keys=bvh.frames * track_count(bvh.nodes))
    columns = bvh.columns()
    batch_of = euler_batches(bvh)
    ready: dict[int, tuple[JointAngles, np.ndarray]] = {}
    for index, (node, column) in enumerate(zip(bvh.nodes, columns, strict=True)):
        if index in batch_of:
            if index not in ready:
                ready.update(joint_quaternions(bvh, batch_of[index], columns))
            joint, quats = ready.pop(index)
            built.tracks.append(_rotation_track(bvh, joint, quats, times, settings, built, names[index]))
        if node.axes("position"):
            built.tracks.append(
                _translation_track(
                    src, bvh, index, column, times, metres, names[index], settings.interpolation
                )
            )
    return built
