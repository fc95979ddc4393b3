"""Build glTF 2.0 files by hand for reader tests, independently of quatconv's writer.

Test-only. Views are raw bytes appended to one buffer (buffer 0) at 4-byte boundaries; accessors, nodes,
meshes and animations are plain JSON dicts, so a test can put anything in them, including what the spec
forbids. `json` is the document and can be edited freely before writing. Three ways out: a GLB (correct
container, JSON padded with spaces and BIN with zeros to 4 bytes), a .gltf with an external .bin, or a
.gltf with the buffer in a data: URI. `glb_container` assembles GLB bytes from parts for broken files.

    >>> b = GltfBuilder()
    >>> t = b.add_accessor(b.add_view(np.array([0, 1], "<f4").tobytes()), FLOAT, "SCALAR", 2, min=[0], max=[1])
    >>> b.json["accessors"][t]["count"], len(b.glb_bytes()) % 4
    (2, 0)
"""

from __future__ import annotations

import base64
import copy
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np

BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT, UNSIGNED_INT, FLOAT = 5120, 5121, 5122, 5123, 5125, 5126
DTYPES = {
    BYTE: "<i1",
    UNSIGNED_BYTE: "<u1",
    SHORT: "<i2",
    UNSIGNED_SHORT: "<u2",
    UNSIGNED_INT: "<u4",
    FLOAT: "<f4",
}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963

GLB_MAGIC = 0x46546C67
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942


def pad4(data: bytes, fill: bytes = b"\x00") -> bytes:
    return data + fill * (-len(data) % 4)


def glb_container(
    json_chunk: bytes,
    bin_chunk: bytes | None = None,
    *,
    magic: int = GLB_MAGIC,
    version: int = 2,
    length: int | None = None,
    pad: bool = True,
    extra_chunks: tuple[tuple[int, bytes], ...] = (),
) -> bytes:
    """GLB bytes from a JSON chunk and an optional BIN chunk; every header field can be overridden."""
    if pad:
        json_chunk = pad4(json_chunk, b" ")
        bin_chunk = None if bin_chunk is None else pad4(bin_chunk)
    chunks = [(CHUNK_JSON, json_chunk)]
    if bin_chunk is not None:
        chunks.append((CHUNK_BIN, bin_chunk))
    chunks.extend(extra_chunks)
    body = b"".join(struct.pack("<II", len(data), kind) + data for kind, data in chunks)
    total = 12 + len(body) if length is None else length
    return struct.pack("<III", magic, version, total) + body


def encode(values: Any, component: int, normalized: bool = False) -> np.ndarray:
    """Floats -> the raw components glTF stores: round(f * max) for normalized integers, per the spec."""
    values = np.asarray(values, dtype=np.float64)
    dtype = np.dtype(DTYPES[component])
    if normalized:
        return np.round(values * np.iinfo(dtype).max).astype(dtype)
    return values.astype(dtype)


class GltfBuilder:
    """A glTF document under construction: add views, accessors, nodes, meshes, animations; then write."""

    def __init__(self) -> None:
        self.json: dict[str, Any] = {"asset": {"version": "2.0", "generator": "tests/gltf_builder.py"}}
        self.blob = bytearray()

    def _add(self, key: str, item: dict[str, Any]) -> int:
        items = self.json.setdefault(key, [])
        items.append(item)
        return len(items) - 1

    # Binary data -------------------------------------------------------------------------------------

    def add_view(self, data: bytes, *, stride: int | None = None, target: int | None = None) -> int:
        """Append raw bytes (at a 4-byte boundary of buffer 0) as a bufferView; returns its index."""
        self.blob += b"\x00" * (-len(self.blob) % 4)
        view: dict[str, Any] = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if stride is not None:
            view["byteStride"] = stride
        if target is not None:
            view["target"] = target
        self.blob += data
        return self._add("bufferViews", view)

    def add_accessor(
        self,
        view: int | None,
        component: int,
        type: str,
        count: int,
        *,
        normalized: bool | None = None,
        byte_offset: int | None = None,
        min: list[float] | None = None,
        max: list[float] | None = None,
        sparse: dict[str, Any] | None = None,
    ) -> int:
        """A raw accessor; view None leaves out bufferView (zeros, then sparse). Returns its index."""
        accessor: dict[str, Any] = {"componentType": component, "type": type, "count": count}
        if view is not None:
            accessor["bufferView"] = view
        if byte_offset is not None:
            accessor["byteOffset"] = byte_offset
        if normalized is not None:
            accessor["normalized"] = normalized
        if min is not None:
            accessor["min"] = min
        if max is not None:
            accessor["max"] = max
        if sparse is not None:
            accessor["sparse"] = sparse
        return self._add("accessors", accessor)

    def add_array(
        self,
        raw: Any,
        component: int = FLOAT,
        type: str | None = None,
        *,
        normalized: bool | None = None,
        bounds: bool = False,
        target: int | None = None,
    ) -> int:
        """An accessor over its own tightly packed view of raw (already in the component type's values).

        raw is (count,) for SCALAR or (count, width); bounds adds exact min/max (raw values, as the spec
        wants for normalized accessors).
        """
        arr = np.asarray(raw).astype(DTYPES[component])
        if arr.ndim == 1:
            arr = arr[:, None]
        type = type or {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}[arr.shape[1]]
        view = self.add_view(arr.tobytes(), target=target)
        extra: dict[str, Any] = {}
        if bounds:
            as_json = float if component == FLOAT else int
            extra = {
                "min": [as_json(v) for v in arr.min(axis=0)],
                "max": [as_json(v) for v in arr.max(axis=0)],
            }
        return self.add_accessor(view, component, type, arr.shape[0], normalized=normalized, **extra)

    def add_times(self, times: Any) -> int:
        """An animation input accessor (SCALAR FLOAT with the min/max the spec requires)."""
        return self.add_array(np.asarray(times, dtype=np.float32), FLOAT, "SCALAR", bounds=True)

    def add_values(self, values: Any, component: int = FLOAT, type: str | None = None) -> int:
        """An animation output accessor from floats, encoded (normalized for integer types)."""
        normalized = True if component != FLOAT else None
        return self.add_array(
            encode(values, component, bool(normalized)), component, type, normalized=normalized
        )

    @staticmethod
    def sparse(count: int, indices_view: int, index_component: int, values_view: int, **offsets: int) -> dict:
        """A sparse object; offsets: indices_offset=, values_offset= (byteOffset of each part)."""
        indices: dict[str, Any] = {"bufferView": indices_view, "componentType": index_component}
        values: dict[str, Any] = {"bufferView": values_view}
        if "indices_offset" in offsets:
            indices["byteOffset"] = offsets["indices_offset"]
        if "values_offset" in offsets:
            values["byteOffset"] = offsets["values_offset"]
        return {"count": count, "indices": indices, "values": values}

    # Scene objects -----------------------------------------------------------------------------------

    def add_node(self, name: str | None = None, **props: Any) -> int:
        node = dict(props)
        if name is not None:
            node["name"] = name
        return self._add("nodes", node)

    def add_triangle_mesh(self, morph_targets: int = 0) -> int:
        """A one-triangle mesh, with morph_targets POSITION displacement targets when asked."""
        positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
        primitive: dict[str, Any] = {
            "attributes": {"POSITION": self.add_array(positions, bounds=True, target=ARRAY_BUFFER)}
        }
        if morph_targets:
            primitive["targets"] = [
                {"POSITION": self.add_array(positions * 0.1 * (i + 1), bounds=True, target=ARRAY_BUFFER)}
                for i in range(morph_targets)
            ]
        mesh: dict[str, Any] = {"primitives": [primitive]}
        if morph_targets:
            mesh["weights"] = [0.0] * morph_targets
        return self._add("meshes", mesh)

    def add_animation(
        self, channels: list[tuple[int | None, str, int, int, str | None]], name: str | None = None
    ) -> int:
        """One sampler per channel: (node or None, path, input accessor, output accessor, interpolation).

        node None leaves target.node out (KHR_animation_pointer style); interpolation None leaves it out.
        """
        samplers, chans = [], []
        for node, path, input_accessor, output_accessor, interpolation in channels:
            sampler: dict[str, Any] = {"input": input_accessor, "output": output_accessor}
            if interpolation is not None:
                sampler["interpolation"] = interpolation
            target: dict[str, Any] = {"path": path}
            if node is not None:
                target["node"] = node
            chans.append({"sampler": len(samplers), "target": target})
            samplers.append(sampler)
        animation: dict[str, Any] = {"channels": chans, "samplers": samplers}
        if name is not None:
            animation["name"] = name
        return self._add("animations", animation)

    # Output ------------------------------------------------------------------------------------------

    def document(self, uri: str | None) -> dict[str, Any]:
        """The JSON with buffer 0 (if there is data) pointing at uri, or at the GLB BIN chunk for None."""
        doc = copy.deepcopy(self.json)
        if "nodes" in doc and "scenes" not in doc:
            children = {c for node in doc["nodes"] for c in node.get("children", [])}
            doc["scenes"] = [{"nodes": [i for i in range(len(doc["nodes"])) if i not in children]}]
            doc["scene"] = 0
        if self.blob and "buffers" not in doc:
            buffer: dict[str, Any] = {"byteLength": len(self.blob)}
            if uri is not None:
                buffer["uri"] = uri
            doc["buffers"] = [buffer]
        return doc

    def json_bytes(self, uri: str | None) -> bytes:
        return json.dumps(self.document(uri), separators=(",", ":")).encode()

    def glb_bytes(self) -> bytes:
        return glb_container(self.json_bytes(None), bytes(self.blob) if self.blob else None)

    def data_uri(self) -> str:
        return "data:application/octet-stream;base64," + base64.b64encode(bytes(self.blob)).decode()

    def write_glb(self, path: Path) -> Path:
        path.write_bytes(self.glb_bytes())
        return path

    def write_gltf(self, path: Path, bin_name: str | None = None) -> Path:
        """A .gltf with its buffer in bin_name beside it (default: the .gltf's stem + .bin)."""
        bin_name = bin_name or path.with_suffix(".bin").name
        (path.parent / bin_name).write_bytes(bytes(self.blob))
        path.write_bytes(self.json_bytes(bin_name))
        return path

    def write_embedded(self, path: Path) -> Path:
        """A .gltf with its buffer in a base64 data: URI."""
        path.write_bytes(self.json_bytes(self.data_uri()))
        return path


def door_builder() -> GltfBuilder:
    """One node, one LINEAR rotation channel: accessor 0 = 3 times, accessor 1 = 3 rotation keys (the
    valid starting point that error, limit and corpus cases break one thing in)."""
    b = GltfBuilder()
    node = b.add_node("door")
    times = b.add_times([0.0, 0.5, 1.0])
    keys = b.add_values([[0, 0, 0, 1], [0, 0, 0.38268343, 0.9238795], [0, 0, 0.70710677, 0.70710677]])
    b.add_animation([(node, "rotation", times, keys, "LINEAR")], name="open")
    return b


def pointer_arm_builder() -> GltfBuilder:
    """shoulder (2) > elbow (1) > tip (0): the elbow bends a quarter turn by a channel, the shoulder by a
    KHR_animation_pointer channel (/nodes/2/rotation) that quatconv's reader passes through unread."""
    b = GltfBuilder()
    site = b.add_node("tip", translation=[0.0, 1.0, 0.0])
    elbow = b.add_node("elbow", translation=[0.0, 1.0, 0.0], children=[site])
    b.add_node("shoulder", children=[elbow])
    times = b.add_times([0.0, 1.0])
    turns = b.add_values([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.70710677, 0.70710677]])
    b.add_animation([(elbow, "rotation", times, turns, None), (None, "pointer", times, turns, None)], "bend")
    b.json["animations"][0]["channels"][1]["target"]["extensions"] = {
        "KHR_animation_pointer": {"pointer": "/nodes/2/rotation"}
    }
    b.json["extensionsUsed"] = ["KHR_animation_pointer"]
    return b
