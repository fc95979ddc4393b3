"""The figure `quatconv plot --figure` draws: a file's joints and the bones between them, posed at times.

- BVH: every ROOT, JOINT and End Site (the skeleton the reader builds, lengths through --length-unit);
  a joint's translation is its OFFSET plus its positions, its rotation its channels (io/bvh).
- glTF: the joints BVH output would write (convert/bvh_export.joint_hierarchy: the nodes the animation
  moves and those between them, with their End Sites), posed with every node's transform down from the
  scene's roots, as a player does: its translation, rotation and scale, or its matrix, with the
  animation's channels sampled (slerp) at each time. A node's mesh, skin and other children are not
  drawn: the figure is the animation, whatever the file shows with it.
- Times: --at's seconds, each within the animation's keys (a player holds the first and last key outside
  them, which would draw a pose no key gives; a rounding past an end, END_SLACK, is that end's key),
  else FIGURE_POSES times evenly spaced from the first key to the last.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quatconv.core import pose
from quatconv.core.interpolate import sample
from quatconv.core.model import Clip, Track
from quatconv.defaults import FIGURE_POSES
from quatconv.errors import InputDataError, UsageError, listed, quoted

END_SLACK = 5e-4
"""How far past an end key (a fraction of its time) an --at time still names it: the summary line gives
times to 4 digits (wave.bvh's last frame, 60 * 0.0333333 = 1.999998 s, is "2 s"), a glTF key is a
float32 (50/24 s is 2.08333325...), and the value copied from either must draw that key."""


@dataclass(frozen=True, eq=False)
class Figure:
    """Points (joints and End Sites) and bones between them, at each time: positions (F, P, 3), metres."""

    name: str  # the file, for messages
    animation: str
    animations: int  # how many the file has
    points: list[str]
    bones: list[tuple[int, int]]  # (from point, to point)
    times: np.ndarray
    positions: np.ndarray
    references: tuple[str, ...] = ()  # the files a glTF's buffers and images name (not to be drawn over)


def pose_times(clip: Clip, at: Sequence[float] | None, where: str) -> np.ndarray:
    """--at's times, checked against the clip's keys, or FIGURE_POSES from the first key to the last.

    >>> clip = Clip("c", [Track("n", "rotation", [0.0, 2.0], [[0, 0, 0, 1]] * 2)])
    >>> pose_times(clip, None, "f").tolist(), pose_times(clip, [0.5], "f").tolist()
    ([0.0, 0.4, 0.8, 1.2, 1.6, 2.0], [0.5])
    """
    keys = np.unique(np.concatenate([t.times for t in clip.tracks]))
    first, last = float(keys[0]), float(keys[-1])
    if at is None:
        return np.linspace(first, last, FIGURE_POSES) if last > first else np.array([first])
    # A time an END_SLACK rounding past an end key names that key (the pose a player holds there; the
    # panel says the key's time), never more than half a frame.
    half = float(np.diff(keys).min()) / 2 if keys.size > 1 else 0.0
    below, above = (min(half, END_SLACK * abs(end)) for end in (first, last))
    outside = [t for t in at if not first - below <= t <= last + above]
    if outside:
        raise UsageError(
            f"--at: {where}: {', '.join(f'{t:g} s' for t in outside)} outside the animation "
            f"{quoted(clip.name)}, whose keys run from {first:g} s to {last:g} s",
            param="at",
        )
    return np.clip(np.asarray(at, dtype=np.float64), first, last)


def _no_bones(name: str, clip: Clip, moved: Sequence[str], others: Sequence[str] = ()) -> UsageError:
    """others: the file's other animations, when this one was taken as the first (one may have bones)."""
    what = (
        f"moves {listed(moved)}, with no joint or End Site below"
        if moved
        else "moves no node's translation, rotation or scale"
    )
    instead = f"pick another with `animation=NAME` ({listed(others)}), or " if others else ""
    return UsageError(
        f"--figure: {name}: the animation {quoted(clip.name)} {what}; a figure needs bones between joints: "
        f"{instead}plot the rotations without --figure",
        param="figure",
        params=("animation",) if others else (),
    )


def _refuse_a_point(name: str, clip: Clip, positions: np.ndarray) -> None:
    """A figure whose joints all stand at one place at every time drawn (every bone of length 0, as
    in a rig whose rest translations are all zero) has nothing to draw but a dot."""
    if not float(np.ptp(positions, axis=1).max()) > 0.0:  # each pose's own extent: a dot may move
        raise UsageError(
            f"--figure: {name}: in the animation {quoted(clip.name)} every joint stands at one place at "
            "every time drawn (its bones have no length): there is no figure to draw; plot the rotations "
            "without --figure",
            param="figure",
        )


def bvh_figure(name: str, source: Any, length_unit: str | None, at: Sequence[float] | None) -> Figure:
    """The figure of a BVH file: its skeleton posed by its channels."""
    from quatconv.io.bvh.reader import read_bvh

    read = read_bvh(source, length_unit=length_unit, on_warning=lambda code, message: None)
    skeleton, clip = read.skeleton, read.clip
    times = pose_times(clip, at, name)
    count = len(skeleton)
    translations = np.broadcast_to(skeleton.rest, (times.size, count, 3)).copy()
    rotations = np.tile([0.0, 0.0, 0.0, 1.0], (times.size, count, 1))
    for track in clip.tracks:
        target = translations if track.path == "translation" else rotations
        target[:, skeleton.index(track.node)] = sample(track, times)
    positions = pose.world_positions(skeleton.parents, pose.local_matrices(translations, rotations))
    bones = [(p, j) for j, p in enumerate(skeleton.parents) if p >= 0]
    if not bones:
        raise _no_bones(name, clip, skeleton.names)
    _refuse_a_point(name, clip, positions)
    return Figure(name, clip.name, 1, list(skeleton.names), bones, times, positions)


def _pick(name: str, animations: list[Any], animation: str | None) -> Any:
    if not animations:
        raise UsageError(f"--figure: {name}: the file has no animations to pose", param="figure")
    if animation is None:
        return animations[0]
    for candidate in animations:
        if candidate.clip.name == animation:
            return candidate
    raise UsageError(
        f"{name}: no animation named {quoted(animation)}; the file has {listed(a.clip.name for a in animations)}",
        param="animation",
    )


def _node_order(parent: list[int], children: list[list[int]], top: list[int]) -> list[int]:
    """The nodes parents first (depth first from the top nodes), as world_matrices needs them."""
    order: list[int] = []
    stack = list(reversed(top))
    while stack:
        node = stack.pop()
        order.append(node)
        stack += reversed(children[node])
    return order


def _gltf_local(doc: Any, tracks: dict[tuple[int, str], Track], times: np.ndarray) -> np.ndarray:
    """(F, nodes, 4, 4): every node's local matrix at the times; a channel's sampled values replace the
    node's own. glTF forbids channels on a node with a matrix; given them, a player (three.js) and BVH
    output split the matrix into translation, rotation and scale for the channels to replace, and so
    does this."""
    from quatconv.convert.csv_export import node_vector
    from quatconv.io.gltf.edit import decompose_matrix

    nodes = doc.items("nodes")
    local = np.empty((times.size, len(nodes), 4, 4))
    for n, node in enumerate(nodes):
        rest = {"translation": [0.0] * 3, "rotation": [0.0, 0.0, 0.0, 1.0], "scale": [1.0] * 3}
        if "matrix" in node:
            if not any((n, path) in tracks for path in rest):
                matrix = node_vector(doc, n, "matrix", node["matrix"], 16)
                local[:, n] = matrix.reshape(4, 4).T  # column-major
                continue
            rest.update(decompose_matrix(node["matrix"], doc.at(f"/nodes/{n}/matrix")))
        values = {}
        for path, default in rest.items():
            track = tracks.get((n, path))
            if track is not None:
                values[path] = sample(track, times)
                continue
            own = node_vector(doc, n, path, node.get(path, default), len(default))
            if path == "rotation" and not np.linalg.norm(own) > 1e-12:
                raise InputDataError(f"{doc.at(f'/nodes/{n}/rotation')}: zero quaternion, no rotation")
            values[path] = np.tile(own, (times.size, 1))
        local[:, n] = pose.local_matrices(values["translation"], values["rotation"], values["scale"])
    return local


def _has_bones(doc: Any, animation: Any) -> bool:
    """Whether the animation's moved nodes make a figure: a joint below another, or with an End Site."""
    from quatconv.convert.bvh_export import joint_hierarchy

    moved = {t.target for t in animation.clip.tracks if t.target is not None and t.path != "weights"}
    hierarchy = joint_hierarchy(doc, moved)
    return any(p >= 0 for p in hierarchy.parents) or any(hierarchy.end_sites.values())


def _node_name(doc: Any, index: int) -> str:
    name = doc.items("nodes")[index].get("name")
    return name if isinstance(name, str) and name else f"node{index}"


def gltf_figure(name: str, source: Any, animation: str | None, at: Sequence[float] | None) -> Figure:
    """The figure of a glTF/GLB file's animation (the first, or the one named)."""
    from quatconv.convert.bvh_export import joint_hierarchy
    from quatconv.io.gltf.document import node_tree
    from quatconv.io.gltf.reader import read_gltf_document, refuse_pointer_motion

    doc, animations = read_gltf_document(source)
    chosen = _pick(name, animations, animation)
    refuse_pointer_motion(doc, chosen, "--figure", "the figure would stand still where a player moves it")
    clip = chosen.clip
    others = (
        [a.clip.name for a in animations if a is not chosen and _has_bones(doc, a)]
        if animation is None
        else []
    )
    tracks = {(t.target, t.path): t for t in clip.tracks if t.target is not None and t.path != "weights"}
    if not tracks:
        raise _no_bones(name, clip, [], others)
    times = pose_times(Clip(clip.name, list(tracks.values())), at, name)
    parent, children, top = node_tree(doc)
    order = _node_order(parent, children, top)
    place = {node: k for k, node in enumerate(order)}
    local = _gltf_local(doc, tracks, times)[:, order]
    world = pose.world_positions([place[parent[n]] if parent[n] >= 0 else -1 for n in order], local)
    hierarchy = joint_hierarchy(doc, {node for node, _ in tracks})
    points: list[int] = []
    bones: list[tuple[int, int]] = []
    drawn_at: dict[int, int] = {}  # node -> its point
    for k, joint in enumerate(hierarchy.joints):
        drawn_at[joint] = len(points)
        points.append(joint)
        if hierarchy.parents[k] >= 0:
            bones.append((drawn_at[hierarchy.joints[hierarchy.parents[k]]], drawn_at[joint]))
        for site in hierarchy.end_sites[joint]:
            bones.append((drawn_at[joint], len(points)))
            points.append(site)
    names = [_node_name(doc, n) for n in points]
    if not bones:
        raise _no_bones(name, clip, names, others)
    positions = world[:, [place[n] for n in points]]
    _refuse_a_point(name, clip, positions)
    references = tuple(map(str, doc.referenced_files()))
    return Figure(name, clip.name, len(animations), names, bones, times, positions, references)
