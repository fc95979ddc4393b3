"""glTF 2.0 / GLB -> Clips: every animation's channels read, checked and made Tracks.

Errors name the JSON pointer of the offending object. A channel's target, sampler, times and values are
checked as the spec requires (and the output's count against the input's before it is read), so the
Tracks need no further checks. load_gltf (container.py) reads the file and its buffers, read_accessor
(accessors.py) the binary data; channels without a node (KHR_animation_pointer) are passed through.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, BinaryIO

import numpy as np

from quatconv.core.model import CUBIC_UNIT_TOLERANCE, PATHS, Clip, Track
from quatconv.core.rotations import normalize
from quatconv.defaults import MAX_INPUT_SIZE, MAX_KEYS
from quatconv.errors import InputDataError, RotationValueError, UnsupportedError
from quatconv.io.gltf.accessors import COMPONENT_DTYPES, read_accessor
from quatconv.io.gltf.container import load_gltf  # public here too: quatconv.load_gltf comes from here
from quatconv.io.gltf.document import GltfDocument, is_key_of

OUTPUT_TYPES = {"translation": "VEC3", "rotation": "VEC4", "scale": "VEC3", "weights": "SCALAR"}


@dataclass
class GltfAnimation:
    """One source animation: the tracks quatconv understands, and the channels it passes through."""

    index: int
    clip: Clip
    passthrough_channels: list[int]  # channel indices without a node (KHR_animation_pointer)


def _node_name(doc: GltfDocument, index: int) -> str:
    name = doc.json["nodes"][index].get("name")
    return name if isinstance(name, str) and name else f"node{index}"


def _morph_target_count(doc: GltfDocument, node_index: int) -> int | None:
    # Anything malformed on the way (meshes and primitives are not checked here) means "unknown".
    mesh_index = doc.json["nodes"][node_index].get("mesh")
    meshes = doc.items("meshes")
    if isinstance(mesh_index, bool) or not isinstance(mesh_index, int) or not 0 <= mesh_index < len(meshes):
        return None
    mesh = meshes[mesh_index]
    primitives = mesh.get("primitives") if isinstance(mesh, dict) else None
    if not isinstance(primitives, list) or not primitives or not isinstance(primitives[0], dict):
        return None
    targets = primitives[0].get("targets")
    return len(targets) if isinstance(targets, list) else None


def _read_channel(
    doc: GltfDocument, a: int, c: int, channel: dict[str, Any], samplers: list[Any], max_keys: int
) -> Track:
    pointer = f"/animations/{a}/channels/{c}"
    target = channel["target"]
    node = target["node"]
    if isinstance(node, bool) or not isinstance(node, int) or not 0 <= node < len(doc.items("nodes")):
        raise InputDataError(
            f"{doc.at(pointer)}/target/node: refers to node {node!r}, but the file has {len(doc.items('nodes'))}"
        )
    doc.item("nodes", node, f"{pointer}/target/node")  # an object, not a string or a number
    path = target.get("path")
    if path not in PATHS:
        raise UnsupportedError(f"{doc.at(pointer)}/target/path: unknown animation path {path!r}")
    sampler_index = channel.get("sampler")
    if (
        isinstance(sampler_index, bool)
        or not isinstance(sampler_index, int)
        or not 0 <= sampler_index < len(samplers)
    ):
        raise InputDataError(
            f"{doc.at(pointer)}/sampler: refers to sampler {sampler_index!r}, the animation has {len(samplers)}"
        )
    sampler = samplers[sampler_index]
    spointer = f"/animations/{a}/samplers/{sampler_index}"
    if not isinstance(sampler, dict):
        raise InputDataError(f"{doc.at(spointer)}: expected an object")
    interpolation = sampler.get("interpolation", "LINEAR")
    if interpolation not in ("LINEAR", "STEP", "CUBICSPLINE"):
        raise InputDataError(
            f"{doc.at(spointer)}/interpolation: {interpolation!r}, expected LINEAR, STEP or CUBICSPLINE"
        )
    input_accessor = doc.item("accessors", sampler.get("input"), spointer + "/input")
    if input_accessor.get("componentType") != 5126 or input_accessor.get("type") != "SCALAR":
        raise InputDataError(f"{doc.at(spointer)}/input: times must be a SCALAR FLOAT accessor")
    keys = input_accessor.get("count")
    if isinstance(keys, int) and not isinstance(keys, bool) and keys > max_keys:
        raise InputDataError(
            f"{doc.at('/accessors/' + str(sampler['input']))}: count {keys} is more than the limit of "
            f"{max_keys:,} keys (raise it with --max-keys N)"
        )
    times = read_accessor(doc, sampler["input"], spointer + "/input")[:, 0]
    ipointer = f"/accessors/{sampler['input']}"
    if times[0] < 0:
        raise InputDataError(f"{doc.at(ipointer)}: time {times[0]:g} is negative")
    steps = np.diff(times)
    if (steps <= 0).any():
        k = int(np.flatnonzero(steps <= 0)[0])
        raise InputDataError(
            f"{doc.at(ipointer)}: times must strictly increase, element {k + 1} ({times[k + 1]:.9g}) "
            f"follows {times[k]:.9g}"
        )
    output_accessor = doc.item("accessors", sampler.get("output"), spointer + "/output")
    opointer = f"/accessors/{sampler['output']}"
    if output_accessor.get("type") != OUTPUT_TYPES[path]:
        raise InputDataError(
            f"{doc.at(opointer)}: {path} output must be {OUTPUT_TYPES[path]}, got {output_accessor.get('type')!r}"
        )
    if not is_key_of(output_accessor.get("componentType"), COMPONENT_DTYPES):
        raise InputDataError(
            f"{doc.at(opointer)}: unknown componentType {output_accessor.get('componentType')!r}"
        )
    if path in ("translation", "scale") and output_accessor.get("componentType") != 5126:
        raise InputDataError(f"{doc.at(opointer)}: {path} output must be FLOAT")
    if output_accessor.get("componentType") != 5126 and output_accessor.get("normalized") is not True:
        raise InputDataError(f"{doc.at(opointer)}: integer {path} output must be normalized")
    n = times.size
    cubic = interpolation == "CUBICSPLINE"
    # Check the count the output claims against the times before reading (and allocating) it.
    claimed = output_accessor.get("count")
    per = 3 * n if cubic else n
    if (
        isinstance(claimed, int)
        and not isinstance(claimed, bool)
        and claimed > 0
        and (claimed % per if path == "weights" else claimed != per)
    ):
        raise InputDataError(
            f"{doc.at(opointer)}: {claimed} output elements for {n} input times"
            + (" (CUBICSPLINE needs 3 per key)" if cubic else "")
            + (" (weights: a multiple of the keys)" if path == "weights" else "")
        )
    values = read_accessor(doc, sampler["output"], spointer + "/output")
    if cubic and n < 2:
        raise InputDataError(f"{doc.at(spointer)}: CUBICSPLINE needs at least 2 keys, got {n}")
    per_key = 3 if cubic else 1
    if path == "weights":
        weights = values.shape[0] // (n * per_key) if n else 0
        morphs = _morph_target_count(doc, node)
        if (
            weights * n * per_key != values.shape[0]
            or weights == 0
            or (morphs is not None and morphs != weights)
        ):
            raise InputDataError(
                f"{doc.at(opointer)}: {values.shape[0]} weights do not fit {n} keys"
                + (f" x {morphs} morph targets" if morphs is not None else "")
                + (" x 3 (CUBICSPLINE)" if cubic else "")
            )
        values = values.reshape(n, per_key, weights) if cubic else values.reshape(n, weights)
    else:
        if values.shape[0] != n * per_key:
            raise InputDataError(
                f"{doc.at(opointer)}: {values.shape[0]} output elements for {n} input times"
                + (" (CUBICSPLINE needs 3 per key)" if cubic else "")
            )
        if cubic:
            values = values.reshape(n, 3, values.shape[1])
    if path == "rotation":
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
    # Everything Track would check key by key was checked above (finite, increasing, normalized).
    return Track.trusted(_node_name(doc, node), path, times, values, interpolation, target=node)


def _animations(doc: GltfDocument, max_keys: int) -> Iterator[GltfAnimation]:
    for a, animation in enumerate(doc.items("animations")):
        pointer = f"/animations/{a}"
        if not isinstance(animation, dict):
            raise InputDataError(f"{doc.at(pointer)}: expected an object")
        channels = animation.get("channels")
        samplers = animation.get("samplers")
        if not isinstance(channels, list) or not channels or not isinstance(samplers, list) or not samplers:
            raise InputDataError(f"{doc.at(pointer)}: an animation needs non-empty 'channels' and 'samplers'")
        tracks, passthrough, seen = [], [], set()
        for c, channel in enumerate(channels):
            cpointer = f"{pointer}/channels/{c}"
            if not isinstance(channel, dict) or not isinstance(channel.get("target"), dict):
                raise InputDataError(f"{doc.at(cpointer)}: a channel needs a 'target' object")
            if "node" not in channel["target"]:
                passthrough.append(c)  # KHR_animation_pointer and the like: kept untouched
                continue
            track = _read_channel(doc, a, c, channel, samplers, max_keys)
            key = (track.target, track.path)
            if key in seen:
                raise InputDataError(
                    f"{doc.at(cpointer)}: node {track.target} {track.path} is animated twice in one animation"
                )
            seen.add(key)
            tracks.append(track)
        name = animation.get("name")
        yield GltfAnimation(
            a, Clip(name if isinstance(name, str) and name else f"animation{a}", tracks), passthrough
        )


def read_gltf(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    max_keys: int = MAX_KEYS,
    max_input_size: int | None = MAX_INPUT_SIZE,
) -> list[Clip]:
    """Read every animation of a .gltf or .glb file ("-" for stdin) as Clips, one per animation.

    Tracks carry the target node's index (Track.target) and its name (or "node<i>" when unnamed).
    Rotation keys are normalized; CUBICSPLINE tracks keep their tangents, shape (N, 3, width).
    max_keys: most keys of one channel (its input accessor's count), checked before reading it;
    max_input_size: most bytes of the file and of each buffer file (None: no limit).

    >>> clips = read_gltf("tests/data/real-gltf/khronos/AnimatedTriangle.gltf")
    >>> [(t.node, t.path, t.key_count, t.interpolation) for t in clips[0].tracks]
    [('node0', 'rotation', 5, 'LINEAR')]
    """
    return [a.clip for a in read_gltf_document(source, max_keys=max_keys, max_input_size=max_input_size)[1]]


def read_gltf_document(
    source: str | os.PathLike[str] | BinaryIO,
    *,
    max_keys: int = MAX_KEYS,
    max_input_size: int | None = MAX_INPUT_SIZE,
) -> tuple[GltfDocument, list[GltfAnimation]]:
    """The document (its JSON verbatim, its buffers) and its animations, for edits that keep the rest.

    >>> doc, animations = read_gltf_document("tests/data/real-gltf/khronos/AnimatedTriangle.gltf")
    >>> doc.binary, [(a.index, a.clip.name) for a in animations]
    (False, [(0, 'animation0')])
    """
    doc = load_gltf(source, max_input_size)
    return doc, list(_animations(doc, max_keys))
