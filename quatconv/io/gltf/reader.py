"""glTF 2.0 / GLB -> Clips: every animation's channels read, checked and made Tracks.

Errors name the JSON pointer of the offending object. A channel's target, sampler, times and values are
checked as the spec requires (and the output's count against the input's before it is read), so the
Tracks need no further checks. load_gltf (container.py) reads the file and its buffers, read_accessor
(accessors.py) the binary data; channels without a node (KHR_animation_pointer) are passed through.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray

from quatconv.core.model import CUBIC_UNIT_TOLERANCE, INTERPOLATIONS, PATHS, Clip, Interpolation, Track
from quatconv.core.rotations import normalize
from quatconv.defaults import MAX_INPUT_SIZE, MAX_KEYS
from quatconv.errors import InputDataError, RotationValueError, UnsupportedError, quoted
from quatconv.io.gltf.accessors import COMPONENT_DTYPES, read_accessor
from quatconv.io.gltf.container import load_gltf  # importable from here too (tests do)
from quatconv.io.gltf.document import GltfDocument, is_index, is_integer, is_key_of

OUTPUT_TYPES = {"translation": "VEC3", "rotation": "VEC4", "scale": "VEC3", "weights": "SCALAR"}


@dataclass
class GltfAnimation:
    """One source animation: the tracks quatconv understands, and the channels it passes through."""

    index: int
    clip: Clip
    passthrough_channels: list[int]  # channel indices without a node (KHR_animation_pointer)


NODE_POINTER = re.compile(r"/nodes/(\d+)/(translation|rotation|scale)")
"""A KHR_animation_pointer target that moves a node as a channel's target.path would."""


def refuse_pointer_motion(doc: GltfDocument, animation: GltfAnimation, what: str, why: str) -> None:
    """UnsupportedError for the first passed-through channel that moves a node through
    KHR_animation_pointer: the reader does not read it, so output made from the clip alone (`what`:
    "--figure", "BVH output") would leave that motion out (`why`). glTF output keeps such channels."""
    channels = doc.json["animations"][animation.index]["channels"]
    for c in animation.passthrough_channels:
        target = channels[c].get("target") if isinstance(channels[c], dict) else None
        extension = (target.get("extensions") or {}) if isinstance(target, dict) else {}
        pointer = (
            (extension.get("KHR_animation_pointer") or {}).get("pointer")
            if isinstance(extension, dict)
            else None
        )
        moves = NODE_POINTER.fullmatch(pointer) if isinstance(pointer, str) else None
        if moves:
            raise UnsupportedError(
                f"{doc.at(f'/animations/{animation.index}/channels/{c}')}: {what}: the channel moves node "
                f"{moves[1]}'s {moves[2]} through KHR_animation_pointer ({pointer}), which quatconv does not "
                f"read: {why}"
            )


@dataclass(frozen=True)
class _Sampler:
    """A channel's sampler, once its index, its object and its interpolation are checked."""

    pointer: str  # /animations/a/samplers/s
    json: dict[str, Any]
    interpolation: Interpolation

    @property
    def cubic(self) -> bool:
        return self.interpolation == "CUBICSPLINE"


def _node_name(doc: GltfDocument, index: int) -> str:
    name = doc.json["nodes"][index].get("name")
    return name if isinstance(name, str) and name else f"node{index}"


def _morph_target_count(doc: GltfDocument, node_index: int) -> int | None:
    # Anything malformed on the way (meshes and primitives are not checked here) means "unknown".
    mesh_index = doc.json["nodes"][node_index].get("mesh")
    meshes = doc.items("meshes")
    if not is_index(mesh_index, len(meshes)):
        return None
    mesh = meshes[mesh_index]
    primitives = mesh.get("primitives") if isinstance(mesh, dict) else None
    if not isinstance(primitives, list) or not primitives or not isinstance(primitives[0], dict):
        return None
    targets = primitives[0].get("targets")
    return len(targets) if isinstance(targets, list) else None


def _read_channel(
    doc: GltfDocument, a: int, c: int, channel: dict[str, Any], samplers: list[Any], keys: _KeyCount
) -> Track:
    """Channel c of animation a, which targets a node, as a Track.

    The checks run in a fixed order (target, sampler, times, the output's declaration, its values):
    of several faults in one channel, the first in that order is the one reported.
    """
    pointer = f"/animations/{a}/channels/{c}"
    target = channel["target"]
    node = _target_node(doc, pointer, target["node"])
    path = target.get("path")
    if path not in PATHS:
        raise UnsupportedError(f"{doc.at(pointer)}/target/path: unknown animation path {quoted(path)}")
    sampler = _channel_sampler(doc, a, pointer, channel.get("sampler"), samplers)
    times = _read_times(doc, sampler, keys)
    _check_output(doc, sampler, path, times.size)
    values = read_accessor(doc, sampler.json["output"], sampler.pointer + "/output")
    if sampler.cubic and times.size < 2:
        raise InputDataError(
            f"{doc.at(sampler.pointer)}: CUBICSPLINE needs at least 2 keys, got {times.size}"
        )
    values = _key_values(doc, sampler, path, node, values, times.size)
    # Everything Track would check key by key was checked above (finite, increasing, normalized).
    return Track.trusted(_node_name(doc, node), path, times, values, sampler.interpolation, target=node)


def _target_node(doc: GltfDocument, pointer: str, node: Any) -> int:
    """The channel's target node index, checked to name an object in /nodes."""
    if not is_index(node, len(doc.items("nodes"))):
        raise InputDataError(
            f"{doc.at(pointer)}/target/node: refers to node {quoted(node)}, but the file has {len(doc.items('nodes'))}"
        )
    doc.item("nodes", node, f"{pointer}/target/node")  # an object, not a string or a number
    return node


def _channel_sampler(doc: GltfDocument, a: int, pointer: str, index: Any, samplers: list[Any]) -> _Sampler:
    """The sampler the channel at pointer names, with a known interpolation."""
    if not is_index(index, len(samplers)):
        raise InputDataError(
            f"{doc.at(pointer)}/sampler: refers to sampler {quoted(index)}, the animation has {len(samplers)}"
        )
    sampler = samplers[index]
    spointer = f"/animations/{a}/samplers/{index}"
    if not isinstance(sampler, dict):
        raise InputDataError(f"{doc.at(spointer)}: expected an object")
    interpolation = sampler.get("interpolation", "LINEAR")
    if interpolation not in INTERPOLATIONS:
        raise InputDataError(
            f"{doc.at(spointer)}/interpolation: {quoted(interpolation)}, expected LINEAR, STEP or CUBICSPLINE"
        )
    return _Sampler(spointer, sampler, interpolation)


@dataclass
class _KeyCount:
    """The keys of the animations read so far (with those the conversion held before: a --model's reader
    counts the CSV clip's), against --max-keys: the limit is on all of them together."""

    limit: int
    count: int = 0

    def take(self, doc: GltfDocument, pointer: str, keys: Any) -> None:
        """One channel's keys (its input accessor's count, at pointer), before they are read."""
        if not is_integer(keys):
            return  # read_accessor refuses it, naming the field
        if keys > self.limit:
            raise InputDataError(
                f"{doc.at(pointer)}: count {keys} is more than the limit of "
                f"{self.limit:,} keys (raise it with --max-keys N)"
            )
        if self.count + keys > self.limit:
            raise InputDataError(
                f"{doc.at(pointer)}: its {keys:,} keys make {self.count + keys:,} keys in the animations "
                f"read, more than the limit of {self.limit:,} keys in all (raise it with --max-keys N)"
            )
        self.count += keys


def _read_times(doc: GltfDocument, sampler: _Sampler, keys: _KeyCount) -> NDArray[np.float64]:
    """The sampler's input: SCALAR FLOAT times, counted against --max-keys before they are read, from 0
    on and strictly increasing."""
    input_accessor = doc.item("accessors", sampler.json.get("input"), sampler.pointer + "/input")
    if input_accessor.get("componentType") != 5126 or input_accessor.get("type") != "SCALAR":
        raise InputDataError(f"{doc.at(sampler.pointer)}/input: times must be a SCALAR FLOAT accessor")
    ipointer = f"/accessors/{sampler.json['input']}"
    keys.take(doc, ipointer, input_accessor.get("count"))
    times = read_accessor(doc, sampler.json["input"], sampler.pointer + "/input")[:, 0]
    if times[0] < 0:
        raise InputDataError(f"{doc.at(ipointer)}: time {times[0]:g} is negative")
    steps = np.diff(times)
    if (steps <= 0).any():
        k = int(np.flatnonzero(steps <= 0)[0])
        raise InputDataError(
            f"{doc.at(ipointer)}: times must strictly increase, element {k + 1} ({times[k + 1]:.9g}) "
            f"follows {times[k]:.9g}"
        )
    return times


def _check_output(doc: GltfDocument, sampler: _Sampler, path: str, n: int) -> None:
    """The sampler's output accessor fits the path (type, component type) and the n times, before its
    data is read."""
    output_accessor = doc.item("accessors", sampler.json.get("output"), sampler.pointer + "/output")
    opointer = f"/accessors/{sampler.json['output']}"
    if output_accessor.get("type") != OUTPUT_TYPES[path]:
        raise InputDataError(
            f"{doc.at(opointer)}: {path} output must be {OUTPUT_TYPES[path]}, got {quoted(output_accessor.get('type'))}"
        )
    if not is_key_of(output_accessor.get("componentType"), COMPONENT_DTYPES):
        raise InputDataError(
            f"{doc.at(opointer)}: unknown componentType {quoted(output_accessor.get('componentType'))}"
        )
    if path in ("translation", "scale") and output_accessor.get("componentType") != 5126:
        raise InputDataError(f"{doc.at(opointer)}: {path} output must be FLOAT")
    if output_accessor.get("componentType") != 5126 and output_accessor.get("normalized") is not True:
        raise InputDataError(f"{doc.at(opointer)}: integer {path} output must be normalized")
    # The count the output claims, checked against the times before reading (and allocating) it.
    claimed = output_accessor.get("count")
    per = 3 * n if sampler.cubic else n
    if is_integer(claimed) and claimed > 0 and (claimed % per if path == "weights" else claimed != per):
        raise InputDataError(
            f"{doc.at(opointer)}: {claimed} output elements for {n} input times"
            + (" (CUBICSPLINE needs 3 per key)" if sampler.cubic else "")
            + (" (weights: a multiple of the keys)" if path == "weights" else "")
        )


def _key_values(
    doc: GltfDocument, sampler: _Sampler, path: str, node: int, values: NDArray[np.float64], n: int
) -> NDArray[np.float64]:
    """The output's elements shaped per key, (n, width) or (n, 3, width) for CUBICSPLINE, with
    rotations normalized."""
    opointer = f"/accessors/{sampler.json['output']}"
    cubic = sampler.cubic
    if path == "weights":
        values = _shape_weights(doc, opointer, values, n, node, cubic)
    else:
        if values.shape[0] != n * (3 if cubic else 1):
            raise InputDataError(
                f"{doc.at(opointer)}: {values.shape[0]} output elements for {n} input times"
                + (" (CUBICSPLINE needs 3 per key)" if cubic else "")
            )
        if cubic:
            values = values.reshape(n, 3, values.shape[1])
    if path == "rotation":
        values = _unit_rotations(doc, opointer, values, cubic)
    return values


def _shape_weights(
    doc: GltfDocument, opointer: str, values: NDArray[np.float64], n: int, node: int, cubic: bool
) -> NDArray[np.float64]:
    """Morph target weights (SCALAR, key by key) as (n, W) or (n, 3, W), W the node's morph targets
    when its mesh tells."""
    per_key = 3 if cubic else 1
    weights = values.shape[0] // (n * per_key) if n else 0
    morphs = _morph_target_count(doc, node)
    if weights * n * per_key != values.shape[0] or weights == 0 or (morphs is not None and morphs != weights):
        raise InputDataError(
            f"{doc.at(opointer)}: {values.shape[0]} weights do not fit {n} keys"
            + (f" x {morphs} morph targets" if morphs is not None else "")
            + (" x 3 (CUBICSPLINE)" if cubic else "")
        )
    return values.reshape(n, per_key, weights) if cubic else values.reshape(n, weights)


def _unit_rotations(
    doc: GltfDocument, opointer: str, values: NDArray[np.float64], cubic: bool
) -> NDArray[np.float64]:
    """Rotation keys normalized; a zero or non-finite quaternion is a data error naming its key."""
    try:
        if cubic:
            # Kept as stored: the spline is evaluated with them and normalized afterwards.
            normalized = normalize(values[:, 1])
            off = np.abs(np.linalg.norm(values[:, 1], axis=1) - 1) > CUBIC_UNIT_TOLERANCE
            if off.any():
                values[:, 1] = normalized
        else:
            values = normalize(values)
    except RotationValueError as exc:
        raise InputDataError(f"{doc.at(opointer)}: key {exc.indices[0]}: {exc.reason}") from None
    return values


def _animations(doc: GltfDocument, keys: _KeyCount) -> Iterator[GltfAnimation]:
    for a, animation in enumerate(doc.items("animations")):
        yield _read_animation(doc, a, animation, keys)


def _read_animation(doc: GltfDocument, a: int, animation: Any, keys: _KeyCount) -> GltfAnimation:
    """Animation a: a Track per channel with a node, each (node, path) once; the others pass through."""
    pointer = f"/animations/{a}"
    if not isinstance(animation, dict):
        raise InputDataError(f"{doc.at(pointer)}: expected an object")
    channels = animation.get("channels")
    samplers = animation.get("samplers")
    if not isinstance(channels, list) or not channels or not isinstance(samplers, list) or not samplers:
        raise InputDataError(f"{doc.at(pointer)}: an animation needs non-empty 'channels' and 'samplers'")
    tracks: list[Track] = []
    passthrough: list[int] = []
    seen: set[tuple[int | None, str]] = set()
    for c, channel in enumerate(channels):
        cpointer = f"{pointer}/channels/{c}"
        if not isinstance(channel, dict) or not isinstance(channel.get("target"), dict):
            raise InputDataError(f"{doc.at(cpointer)}: a channel needs a 'target' object")
        if "node" not in channel["target"]:
            passthrough.append(c)  # KHR_animation_pointer and the like: kept untouched
            continue
        track = _read_channel(doc, a, c, channel, samplers, keys)
        key = (track.target, track.path)
        if key in seen:
            raise InputDataError(
                f"{doc.at(cpointer)}: node {track.target} {track.path} is animated twice in one animation"
            )
        seen.add(key)
        tracks.append(track)
    name = animation.get("name")
    return GltfAnimation(
        a, Clip(name if isinstance(name, str) and name else f"animation{a}", tracks), passthrough
    )


def read_gltf(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    max_keys: int = MAX_KEYS,
    max_input_size: int | None = MAX_INPUT_SIZE,
) -> list[Clip]:
    """Read every animation of a glTF 2.0 file (.gltf or .glb) as Clips, one per animation.

    Every channel is checked as the spec requires (its target, sampler, times and values) and errors
    name the JSON pointer of the offending object. Channels without a node (KHR_animation_pointer) are
    not read; editing a file keeps them.

    Parameters
    ----------
    source : str, path-like or binary file
        The file's path, "-" for stdin, or an open binary stream. The buffer and image files it names
        must lie inside its folder.
    max_keys : int, default 20_000_000
        Most keys of all the animations together (the input accessors' counts of every channel),
        each channel's checked before it is read.
    max_input_size : int or None, default 1_000_000_000
        Most bytes of the file and of each buffer file (None: no limit).

    Returns
    -------
    list of Clip
        One per animation, in the file's order, named as the file names it (else "animation<i>").
        Tracks carry the target node's index (Track.target) and its name (or "node<i>" when unnamed).
        Rotation keys are normalized; CUBICSPLINE tracks keep their tangents, shape (N, 3, width).

    Raises
    ------
    InputDataError
        The file is missing, unreadable, over a limit, or not valid glTF: bad JSON, structure, accessor
        or buffer, times that are negative or do not strictly increase, a zero or non-finite
        quaternion.
    UnsupportedError
        The file is not glTF 2.0, requires an extension quatconv does not support, or a channel has an
        unknown animation path.

    Examples
    --------
    >>> clips = read_gltf("tests/data/real-gltf/khronos/AnimatedTriangle.gltf")
    >>> [(t.node, t.path, t.key_count, t.interpolation) for t in clips[0].tracks]
    [('node0', 'rotation', 5, 'LINEAR')]
    >>> [(c.name, c.tracks[0].path) for c in read_gltf("tests/data/real-gltf/khronos/BoxAnimated.gltf")]
    [('animation0', 'rotation'), ('animation1', 'translation')]
    """
    return [a.clip for a in read_gltf_document(source, max_keys=max_keys, max_input_size=max_input_size)[1]]


def read_gltf_document(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    max_keys: int = MAX_KEYS,
    max_input_size: int | None = MAX_INPUT_SIZE,
    held_keys: int = 0,
) -> tuple[GltfDocument, list[GltfAnimation]]:
    """The document (its JSON verbatim, its buffers) and its animations, for edits that keep the rest.

    max_keys counts held_keys too: the keys the caller holds already (the clip a --model receives).

    >>> doc, animations = read_gltf_document("tests/data/real-gltf/khronos/AnimatedTriangle.gltf")
    >>> doc.binary, [(a.index, a.clip.name) for a in animations]
    (False, [(0, 'animation0')])
    """
    doc = load_gltf(source, max_input_size)
    return doc, list(_animations(doc, _KeyCount(max_keys, held_keys)))
