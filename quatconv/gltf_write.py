"""Clip -> glTF 2.0 (.gltf + .bin, .gltf with an embedded buffer, or .glb), written atomically.

What the Khronos validator and players need, and this writer guarantees: float32 data, animation data in
tightly packed buffer views with no target or stride, time accessors with exact float32 min/max and
strictly increasing values, unit and sign-continuous quaternions, one node per animated node, one scene.
"""

from __future__ import annotations

import base64
import math
import os
from dataclasses import dataclass
from urllib.parse import quote

import numpy as np
import pygltflib as g

from . import __version__
from .errors import InputDataError, UnsupportedError
from .meshes import MeshData, axis_triad
from .model import Clip, Track
from .output import write_files_atomically, write_stdout
from .rotations import make_continuous

GENERATOR = f"quatconv {__version__}"
FORMATS = ("glb", "gltf")
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
_ACCESSOR_TYPE = {1: g.SCALAR, 3: g.VEC3, 4: g.VEC4}


@dataclass(frozen=True)
class WriteResult:
    """What write_gltf wrote: the format and each file with its size in bytes."""

    format: str
    files: list[tuple[str, int]]

    @property
    def size(self) -> int:
        return sum(size for _, size in self.files)


def output_format(path: str) -> str:
    """'glb' or 'gltf' from the output path ('-' is GLB on stdout).

    >>> output_format("out/walk.GLB"), output_format("-")
    ('glb', 'glb')
    """
    if path == "-":
        return "glb"
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    if ext not in FORMATS:
        raise ValueError(f"{path}: the output must end in .glb or .gltf (or be - for GLB on stdout)")
    return ext


class _Builder:
    """Collects binary data into one buffer with 4-byte aligned views, and accessors over them."""

    def __init__(self) -> None:
        self.doc = g.GLTF2(asset=g.Asset(version="2.0", generator=GENERATOR))
        self.chunks: list[bytes] = []
        self.length = 0
        self._times: dict[bytes, int] = {}

    def view(self, data: bytes, target: int | None = None) -> int:
        pad = -self.length % 4
        if pad:
            self.chunks.append(b"\x00" * pad)
            self.length += pad
        self.doc.bufferViews.append(
            g.BufferView(buffer=0, byteOffset=self.length, byteLength=len(data), target=target)
        )
        self.chunks.append(data)
        self.length += len(data)
        return len(self.doc.bufferViews) - 1

    def accessor(
        self,
        array: np.ndarray,
        component: int = g.FLOAT,
        target: int | None = None,
        bounds: bool = False,
        accessor_type: str | None = None,
    ) -> int:
        width = 1 if array.ndim == 1 else array.shape[1]
        kw = {}
        if bounds:
            # Python floats of float32 values print as decimals that round back to the same float32,
            # which is what the validator compares min/max against.
            kw = {
                "min": [float(v) for v in np.atleast_1d(array.min(axis=0))],
                "max": [float(v) for v in np.atleast_1d(array.max(axis=0))],
            }
        self.doc.accessors.append(
            g.Accessor(
                bufferView=self.view(np.ascontiguousarray(array).tobytes(), target),
                componentType=component,
                count=int(array.shape[0]),
                type=accessor_type or _ACCESSOR_TYPE[width],
                **kw,
            )
        )
        return len(self.doc.accessors) - 1

    def times(self, track: Track) -> int:
        times32 = track.times.astype("<f4")
        _check_times(track, times32)
        key = times32.tobytes()
        # Tracks with the same keys share one input accessor (glTF allows it; files get smaller).
        if key not in self._times:
            self._times[key] = self.accessor(times32, bounds=True)
        return self._times[key]

    def mesh(self, mesh: MeshData) -> int:
        attributes = g.Attributes(
            POSITION=self.accessor(mesh.positions.astype("<f4"), target=ARRAY_BUFFER, bounds=True),
            NORMAL=self.accessor(mesh.normals.astype("<f4"), target=ARRAY_BUFFER),
        )
        material = None
        if mesh.colors is not None:
            attributes.COLOR_0 = self.accessor(mesh.colors.astype("<f4"), target=ARRAY_BUFFER)
            self.doc.materials.append(
                g.Material(
                    name=mesh.name,
                    pbrMetallicRoughness=g.PbrMetallicRoughness(
                        baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.0, roughnessFactor=0.8
                    ),
                )
            )
            material = len(self.doc.materials) - 1
        small = int(mesh.indices.max(initial=0)) < 65536
        indices = mesh.indices.astype("<u2" if small else "<u4")
        index_accessor = self.accessor(
            indices,
            component=g.UNSIGNED_SHORT if small else g.UNSIGNED_INT,
            target=ELEMENT_ARRAY_BUFFER,
            accessor_type=g.SCALAR,
        )
        primitive = g.Primitive(
            attributes=attributes, indices=index_accessor, material=material, mode=g.TRIANGLES
        )
        self.doc.meshes.append(g.Mesh(name=mesh.name, primitives=[primitive]))
        return len(self.doc.meshes) - 1


def _check_times(track: Track, times32: np.ndarray) -> None:
    where = f"track {track.node!r} {track.path}"
    if times32[0] < 0:
        raise InputDataError(f"{where}: time {track.times[0]:g} is negative; glTF animation times start at 0")
    if not np.isfinite(times32).all():
        raise InputDataError(f"{where}: time {track.times.max():g} s is too large for glTF's float32 times")
    steps = np.diff(times32)
    if steps.size and not (steps > 0).all():
        k = int(np.flatnonzero(steps <= 0)[0])
        a, b = track.times[k], track.times[k + 1]
        resolution = float(np.spacing(np.float32(b)))
        raise InputDataError(
            f"{where}: keys {k} and {k + 1} at {a:.9g} s and {b:.9g} s fall on the same float32 time "
            f"(glTF stores times as float32, resolution {resolution:.2g} s there); resample with --fps or "
            "shift the times to start near 0"
        )


def _output_values(track: Track) -> np.ndarray:
    values = track.values
    if track.path == "rotation":
        if track.interpolation == "CUBICSPLINE":
            v = values.copy()
            v[:, 1] = make_continuous(values[:, 1])
            # Keep tangents consistent with a value whose sign flipped, so the curve is the same.
            flipped = np.einsum("ij,ij->i", v[:, 1], values[:, 1]) < 0
            v[flipped, 0] *= -1.0
            v[flipped, 2] *= -1.0
            values = v
        else:
            values = make_continuous(values)
    if track.interpolation == "CUBICSPLINE":
        values = values.reshape(-1, values.shape[-1])
    out = values.astype("<f4")
    if not np.isfinite(out).all():
        raise InputDataError(f"track {track.node!r} {track.path}: a value is too large for float32")
    return out


def build_document(
    clips: Clip | list[Clip], *, mesh: MeshData | str | None = "triad"
) -> tuple[g.GLTF2, bytes]:
    """The glTF document and its binary buffer for one or more clips sharing one set of nodes.

    mesh: "triad" (an axis triad on every animated node), None (nodes only) or a MeshData.
    """
    clips = [clips] if isinstance(clips, Clip) else list(clips)
    if not clips or not any(clip.tracks for clip in clips):
        raise InputDataError("nothing to write: no animation tracks")
    b = _Builder()
    mesh_data = axis_triad() if mesh == "triad" else mesh
    if isinstance(mesh_data, str):
        raise ValueError(f"mesh must be 'triad', None or a MeshData, got {mesh!r}")
    mesh_index = b.mesh(mesh_data) if mesh_data is not None else None
    node_names = list(dict.fromkeys(n for clip in clips for n in clip.nodes))
    node_index = {name: i for i, name in enumerate(node_names)}
    for name in node_names:
        b.doc.nodes.append(g.Node(name=name, mesh=mesh_index))
    b.doc.scenes.append(g.Scene(name="Scene", nodes=list(range(len(node_names)))))
    b.doc.scene = 0
    used_names: set[str] = set()
    for clip in clips:
        animation = g.Animation(name=_unique(clip.name, used_names))
        for track in clip.tracks:
            if track.path == "weights":
                raise UnsupportedError(
                    f"track {track.node!r} weights: morph target weights need the node's mesh with morph "
                    "targets, which CSV input does not give"
                )
            sampler = g.AnimationSampler(
                input=b.times(track),
                output=b.accessor(_output_values(track)),
                interpolation=track.interpolation,
            )
            animation.samplers.append(sampler)
            animation.channels.append(
                g.AnimationChannel(
                    sampler=len(animation.samplers) - 1,
                    target=g.AnimationChannelTarget(node=node_index[track.node], path=track.path),
                )
            )
        if animation.channels:
            b.doc.animations.append(animation)
    blob = b"".join(b.chunks)
    blob += b"\x00" * (-len(blob) % 4)
    b.doc.buffers.append(g.Buffer(byteLength=len(blob)))
    return b.doc, blob


def _unique(name: str, used: set[str]) -> str:
    candidate, n = name, 1
    while candidate in used:
        n += 1
        candidate = f"{name}.{n}"
    used.add(candidate)
    return candidate


def glb_bytes(doc: g.GLTF2, blob: bytes) -> bytes:
    """The GLB container: header, JSON chunk padded with spaces, BIN chunk padded with zeros."""
    doc.buffers[0].uri = None
    doc.set_binary_blob(blob)
    try:
        return b"".join(doc.save_to_bytes())
    finally:
        doc.set_binary_blob(None)


def write_gltf(
    clips: Clip | list[Clip],
    path: str | os.PathLike[str],
    *,
    mesh: MeshData | str | None = "triad",
    embed: bool = False,
) -> WriteResult:
    """Write clips as glTF: .glb, .gltf with a .bin beside it (or embedded with embed=True), "-" = GLB stdout.

    Atomic: on any failure nothing is left at the path, and an existing file there stays as it was.

    >>> import tempfile, os
    >>> clip = Clip("spin", [Track("box", "rotation", [0.0, 1.0], [[0, 0, 0, 1], [0, 0, 1, 0]])])
    >>> out = os.path.join(tempfile.mkdtemp(), "spin.glb")
    >>> write_gltf(clip, out).format
    'glb'
    """
    path = os.fspath(path)
    fmt = output_format(path)
    doc, blob = build_document(clips, mesh=mesh)
    if fmt == "glb":
        data = glb_bytes(doc, blob)
        if path == "-":
            return WriteResult("glb", [("-", write_stdout([data]))])
        return WriteResult("glb", write_files_atomically([(path, [data])]))
    if embed:
        doc.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")
        files = [(path, [_json_bytes(doc)])]
    else:
        bin_name = os.path.splitext(os.path.basename(path))[0] + ".bin"
        doc.buffers[0].uri = quote(bin_name)
        bin_path = os.path.join(os.path.dirname(path), bin_name)
        # The .bin goes first, so the .gltf that names it never appears without it.
        files = [(bin_path, [blob]), (path, [_json_bytes(doc)])]
    return WriteResult("gltf" if not embed else "gltf-embedded", write_files_atomically(files))


def _json_bytes(doc: g.GLTF2) -> bytes:
    return (doc.gltf_to_json(indent=2) + "\n").encode("utf-8")


def format_size(size: int) -> str:
    """Human-readable byte count for messages.

    >>> format_size(999), format_size(12345)
    ('999 B', '12.3 kB')
    """
    if size < 1000:
        return f"{size} B"
    exponent = min(int(math.log10(size) // 3), 3)
    return f"{size / 1000**exponent:.1f} {['B', 'kB', 'MB', 'GB'][exponent]}"
