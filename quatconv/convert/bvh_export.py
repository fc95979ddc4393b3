"""BVH output of a conversion: a glTF document's animated node hierarchy as BVH joints (docs/bvh.md,
"Back to BVH"); io/bvh/writer.py does the text.

- The joints: every node the clip animates, and every node between one and an animated ancestor. A
  joint without an animated ancestor is a ROOT (several roots are several ROOTs). They are written in
  the document's hierarchy order: depth first, children in their order, top nodes in the scene's order.
- End Sites: a joint's children that are not joints and have no children (the BVH reader's
  `<joint>_End` nodes), each with its translation as OFFSET; a mesh, camera, skin or light is an
  object the joint carries, not a bone's end. Other nodes are not written.
- A ROOT's parents (nodes no channel animates) are folded into it: its OFFSET, positions and rotations
  are the ones in the top node's frame, so the figure stands where the glTF puts it.
- Channels: Xposition Yposition Zposition on every ROOT and on each joint whose translation is animated
  (the translation less the OFFSET, as the reader adds them), then the three rotation channels in
  --euler's order, intrinsic (ZXY: Zrotation Xrotation Yrotation, R = Rz Rx Ry), continuous from frame
  to frame (core.rotations.as_euler_continuous: no jump of a turn or to the other branch).
- Scale: BVH has none. A node that keeps scale 1 (within 1e-6) loses nothing; any other scale, animated
  or at rest, on a joint or a ROOT's parent is an error naming the node: written without it the figure
  would move wrongly, and quatconv does not exit 0 with a wrong animation.
- Frames: the keys' times when they are a uniform grid (the BVH reader writes frame * Frame Time); else
  --fps's grid. Every channel is sampled there as a glTF player does (slerp for rotations).
- Lengths: metres made --length-unit (default cm, the BVH reader's default: a round trip is the
  identity).
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from quatconv.convert.csv_export import node_vector
from quatconv.core import rotations
from quatconv.core.interpolate import sample
from quatconv.core.units import LENGTH_UNITS
from quatconv.defaults import BVH_EULER, BVH_LENGTH_UNIT, resolve_euler
from quatconv.errors import InputDataError, UnsupportedError, UsageError, listed, quoted
from quatconv.io.bvh.model import BvhFile, BvhNode

if TYPE_CHECKING:
    from quatconv.convert.report import Events
    from quatconv.core.model import Clip, Track

UNIT_SCALE_TOLERANCE = 1e-6
GRID_TOLERANCE = 1e-3
"""How far (a fraction of the frame time) a key may be from the uniform grid and still be a frame: glTF
key times are float32, so frame * Frame Time is never exact."""
DEFAULT_FPS = 30.0
"""The Frame Time of a one-frame clip (a pose), when --fps does not say."""


@dataclass(frozen=True)
class Rest:
    """A node's static transform: translation, rotation (x, y, z, w), scale."""

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray


def bvh_euler(given: str | None) -> str:
    """The intrinsic sequence of every joint's rotation channels: --euler (an extrinsic sequence is the
    reverse intrinsic one: xyz is ZYX), default ZXY. A proper Euler sequence (ZXZ) would name an axis
    twice in one CHANNELS line, which BVH does not allow.

    >>> bvh_euler(None), bvh_euler("XYZ"), bvh_euler("zxy")
    ('ZXY', 'XYZ', 'YXZ')
    """
    try:
        seq = resolve_euler(given or BVH_EULER)
        rotations.parse_euler_seq(seq)
    except ValueError as exc:
        raise UsageError(f"--euler: {exc}", param="euler") from None
    if seq.lower()[0] == seq.lower()[2]:
        raise UsageError(
            f"--euler {seq}: a BVH joint rotates about each of x, y and z once (e.g. ZXY); "
            f"{seq} names {seq[0]} twice",
            param="euler",
        )
    return seq if seq.isupper() else seq[::-1].upper()


def rest_transform(doc: Any, index: int) -> Rest:
    from quatconv.io.gltf.edit import decompose_matrix

    node = doc.items("nodes")[index]
    values: dict[str, Any] = {"translation": [0.0] * 3, "rotation": [0.0, 0.0, 0.0, 1.0], "scale": [1.0] * 3}
    if "matrix" in node:
        values.update(decompose_matrix(node["matrix"], doc.at(f"/nodes/{index}/matrix")))
    for path, size in (("translation", 3), ("rotation", 4), ("scale", 3)):
        values[path] = node_vector(doc, index, path, node.get(path, values[path]), size)
    if not np.linalg.norm(values["rotation"]) > 1e-12:
        raise InputDataError(f"{doc.at(f'/nodes/{index}/rotation')}: zero quaternion, no rotation")
    return Rest(values["translation"], rotations.normalize(values["rotation"]), values["scale"])


@dataclass(frozen=True)
class Hierarchy:
    """The joints (glTF node indices, in BVH order) with their parent joint (-1 for a ROOT), the End
    Sites of each joint, and each ROOT's unanimated parents, top first."""

    joints: list[int]
    parents: list[int]
    end_sites: dict[int, list[int]]
    above: dict[int, list[int]]


OBJECT_KEYS = ("mesh", "camera", "skin")
"""A node with one of these (or a KHR_lights_punctual light) is an object a joint carries (a hat on the
head, a camera in the hand), not the end of a bone."""


def _bone_end(doc: Any, index: int) -> bool:
    node = doc.items("nodes")[index]
    if not isinstance(node, dict):
        return False
    extensions = node.get("extensions")
    light = isinstance(extensions, dict) and "KHR_lights_punctual" in extensions
    return not light and not any(key in node for key in OBJECT_KEYS)


def joint_hierarchy(doc: Any, animated: set[int]) -> Hierarchy:
    """The BVH joints of a document whose nodes in `animated` have channels (the module's rules)."""
    from quatconv.io.gltf.document import node_tree

    parent, children, top = node_tree(doc)
    is_joint = set(animated)
    for node in animated:
        path, up = [], parent[node]
        while up != -1 and up not in animated:
            path.append(up)
            up = parent[up]
        if up != -1:
            is_joint.update(path)  # between the node and an animated ancestor
    joints: list[int] = []
    joint_parent: dict[int, int] = {}
    end_sites: dict[int, list[int]] = {}
    stack = [(n, -1) for n in reversed(top)]
    while stack:
        node, enclosing = stack.pop()
        if node in is_joint:
            joint_parent[node] = enclosing
            joints.append(node)
            end_sites[node] = [
                c for c in children[node] if c not in is_joint and not children[c] and _bone_end(doc, c)
            ]
            enclosing = node
        stack += [(c, enclosing) for c in reversed(children[node])]
    above: dict[int, list[int]] = {}
    for joint in joints:
        if joint_parent[joint] == -1:
            chain, up = [], parent[joint]
            while up != -1:
                chain.append(up)
                up = parent[up]
            above[joint] = chain[::-1]
    place = {joint: k for k, joint in enumerate(joints)}
    parents = [place[joint_parent[j]] if joint_parent[j] != -1 else -1 for j in joints]
    return Hierarchy(joints, parents, end_sites, above)


def frame_times(tracks: Sequence[Track], fps: float | None, where: str) -> tuple[np.ndarray, float]:
    """The frames' times and the Frame Time: --fps's grid from the first key to the last (a last key a
    float32 rounding short of a frame still makes it), else the keys' times, which must be a uniform
    grid (each track's keys some of its frames).

    >>> from quatconv.core.model import Track
    >>> times, step = frame_times([Track("n", "rotation", [0.0, 0.5, 1.0], [[0, 0, 0, 1]] * 3)], None, "x")
    >>> times.tolist(), step
    ([0.0, 0.5, 1.0], 0.5)
    """
    keys = np.unique(np.concatenate([t.times for t in tracks]))
    start, end = float(keys[0]), float(keys[-1])
    if fps is None and keys.size == 1:
        fps = DEFAULT_FPS
    if fps is not None:
        count = int(np.floor((end - start) * fps + GRID_TOLERANCE)) + 1  # the last key is float32
        return start + np.arange(count) / fps, 1.0 / fps
    # float32 key times late in a long take are 1e-4 s apart, so one step between keys says little: try
    # every key a frame first, then steps from the typical and the shortest step between keys.
    steps = np.diff(keys)
    tolerance = np.maximum(
        GRID_TOLERANCE * float(np.median(steps)),
        4 * np.spacing(np.abs(keys).astype(np.float32)).astype(np.float64),
    )
    for frames in dict.fromkeys(
        (
            keys.size - 1,
            round((end - start) / float(np.median(steps))),
            round((end - start) / float(steps.min())),
        )
    ):
        step = (end - start) / frames
        grid = np.rint((keys - start) / step)
        if (np.abs(keys - (start + grid * step)) <= tolerance).all():
            times = start + np.arange(frames + 1) * step
            times[grid.astype(np.int64)] = keys  # a frame with keys is sampled at them, not beside them
            return times, step
    step = float(steps.min())
    off = np.abs(keys - (start + np.rint((keys - start) / step) * step)) > tolerance
    bad = float(keys[np.argmax(off)]) if off.any() else end
    raise UsageError(
        f"{where}: a BVH holds frames at one rate, and these keys are not evenly spaced: the key at "
        f"{bad:.9g} s is no whole number of steps of {step:.6g} s (the shortest) after the first at "
        f"{start:.9g} s; give the frame rate to resample at with --fps",
        param="fps",
    )


def _names(doc: Any, hierarchy: Hierarchy, events: Events) -> list[str]:
    """Each joint's BVH name: its glTF name with whitespace made "_" (a BVH name is one word), or
    node<i>; a name used twice gets _<index>, said in a warning."""
    nodes = doc.items("nodes")
    names = []
    for index in hierarchy.joints:
        name = nodes[index].get("name")
        names.append(
            re.sub(r"\s+", "_", name.strip()) if isinstance(name, str) and name.strip() else f"node{index}"
        )
    renamed = []
    seen = Counter(names)
    for k, (index, name) in enumerate(zip(hierarchy.joints, names, strict=True)):
        if seen[name] > 1:
            names[k] = f"{name}_{index}"
            renamed.append(names[k])
    if renamed:
        events.warn(
            "W-BVH-NODES-RENAMED",
            f"{doc.name}: several joints share a name, so each is written as NAME_INDEX: {listed(renamed, quote=False)}",
        )
    return names


def _tracks_by_node(doc: Any, clip: Clip, index: int, events: Events) -> dict[int, dict[str, Track]]:
    by_node: dict[int, dict[str, Track]] = {}
    for track in clip.tracks:
        if track.path in ("rotation", "translation", "scale") and track.target is not None:
            by_node.setdefault(track.target, {})[track.path] = track
    weights = [t.node for t in clip.tracks if t.path == "weights"]
    if weights:
        events.warn(
            "W-BVH-CHANNELS-LEFT-OUT",
            f"{doc.name}: BVH has no channels for morph target weights; left out the weights of "
            f"{listed(dict.fromkeys(weights), quote=False)}",
        )
    if not by_node:
        raise InputDataError(
            f"{doc.at(f'/animations/{index}')}: animation {quoted(clip.name)} animates no node's rotation, "
            "translation or scale: "
            "there is no joint hierarchy to write as BVH"
        )
    return by_node


def _check_scale(doc: Any, node: int, rest: Rest, track: Track | None) -> None:
    """A joint (or a ROOT's parent) must keep scale 1: BVH cannot hold any other."""
    values = track.key_values if track is not None else rest.scale[None, :]
    values = np.asarray(values, dtype=np.float64)
    if float(np.abs(values - 1.0).max()) > UNIT_SCALE_TOLERANCE:
        low, high = float(values.min()), float(values.max())
        what = (
            f"its scale is animated ({low:.6g} to {high:.6g})"
            if track is not None
            else f"its scale is {rest.scale.tolist()}"
        )
        name = doc.items("nodes")[node].get("name")
        raise UnsupportedError(
            f"{doc.at(f'/nodes/{node}')}: node {quoted(name) if isinstance(name, str) else node} is a joint "
            f"of the BVH and {what}; BVH has no scale channels, and without "
            "the scale the figure would move differently: remove the scale from the glTF first"
        )


def _above(doc: Any, chain: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The transform (translation, rotation) of a ROOT's unanimated parents, top first; no scale."""
    translation, rotation = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
    for node in chain:
        rest = rest_transform(doc, node)
        _check_scale(doc, node, rest, None)
        translation = translation + rotations.rotate_vectors(rotation, rest.translation)
        rotation = rotations.multiply(rotation, rest.rotation)
    return translation, rotation


def _joint_motion(
    doc: Any, node: int, tracks: dict[str, Track], times: np.ndarray, above: list[int] | None
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """(OFFSET, translation at each frame or None when it is the OFFSET throughout, rotations) in metres,
    a ROOT's in its top parent's frame."""
    rest = rest_transform(doc, node)
    _check_scale(doc, node, rest, tracks.get("scale"))
    n = times.size
    q = sample(tracks["rotation"], times) if "rotation" in tracks else np.tile(rest.rotation, (n, 1))
    t = sample(tracks["translation"], times) if "translation" in tracks else None
    offset = rest.translation
    if above is not None:
        shift, turn = _above(doc, above)
        offset = shift + rotations.rotate_vectors(turn, offset)
        q = rotations.multiply(np.tile(turn, (n, 1)), q)
        t = shift + rotations.rotate_vectors(
            np.tile(turn, (n, 1)), t if t is not None else np.tile(rest.translation, (n, 1))
        )
    return offset, t, rotations.normalize(q)


def bvh_from_gltf(doc: Any, clip: Clip, options: Any, events: Events, index: int = 0) -> BvhFile:
    """The BVH of a glTF document's clip, animation `index` (the module's rules); options: ConvertOptions."""
    by_node = _tracks_by_node(doc, clip, index, events)
    hierarchy = joint_hierarchy(doc, set(by_node))
    names = _names(doc, hierarchy, events)
    seq = bvh_euler(options.read.euler)
    metres = LENGTH_UNITS[options.length_unit or BVH_LENGTH_UNIT]
    joint_tracks = [t for node in hierarchy.joints for t in by_node.get(node, {}).values()]
    times, frame_time = frame_times(joint_tracks, options.fps, doc.name)
    nodes: list[BvhNode] = []
    columns: list[np.ndarray] = []
    placed: dict[int, int] = {}  # joint k -> its place in nodes (End Sites come between joints)
    for k, node in enumerate(hierarchy.joints):
        tracks = by_node.get(node, {})
        root = hierarchy.parents[k] == -1
        offset, translation, q = _joint_motion(doc, node, tracks, times, hierarchy.above.get(node))
        channels: tuple[str, ...] = ()
        if root or translation is not None:
            positions = (
                translation if translation is not None else np.tile(offset, (times.size, 1))
            ) - offset
            columns.append(positions / metres)
            channels = ("Xposition", "Yposition", "Zposition")
        columns.append(rotations.as_euler_continuous(seq, q, degrees=True))
        channels += tuple(f"{axis}rotation" for axis in seq)
        parent = -1 if root else placed[hierarchy.parents[k]]
        position = placed[k] = len(nodes)
        nodes.append(
            BvhNode("ROOT" if root else "JOINT", names[k], parent, _written(offset / metres), channels, 0)
        )
        for site in hierarchy.end_sites[node]:
            nodes.append(
                BvhNode(
                    "End Site",
                    None,
                    position,
                    _written(rest_transform(doc, site).translation / metres),
                    (),
                    0,
                )
            )
    motion = np.concatenate(columns, axis=1)
    return BvhFile(clip.name, tuple(nodes), frame_time, motion, np.zeros(times.size, dtype=np.int64))


def _written(offset: np.ndarray) -> tuple[float, float, float]:
    return (float(offset[0]), float(offset[1]), float(offset[2]))
