"""Read back the animations of a glTF/GLB file independently of quatconv's own code.

Test-only: handles what quatconv writes (float32 and normalized integer accessors, one buffer, GLB or
.gltf with a .bin or data: URI), so tests can check the file on disk against an oracle. document()
reads the JSON with the standard library and a GLB's chunks as glTF 2.0 lays them out (a 12-byte header
"glTF", version 2, the file's length; a JSON chunk, then at most one BIN chunk); accessor() decodes an
accessor's data as the spec says (offsets, stride, normalized integers).

load() is pygltflib's reading of the file, for tests that look at a document through its objects. The
animation readers do not go through it: pygltflib's dataclass decoding took about 14 ms a file, most
of the fast tier's reading back (435 files, 6 s).
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib

_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = b"glTF", b"JSON", b"BIN\x00"


def load(path: Path) -> pygltflib.GLTF2:
    return pygltflib.GLTF2().load(str(path))


@dataclass
class Document:
    """A glTF file's JSON, and its GLB's BIN chunk (None for a .gltf, or a GLB without one)."""

    path: Path
    json: dict[str, Any]
    glb_bin: bytes | None
    buffers: dict[int, bytes] = field(default_factory=dict)

    def buffer(self, index: int) -> bytes:
        """The bytes of buffer `index`, read once per document (hundreds of accessors share a .bin)."""
        if index not in self.buffers:
            uri = self.json["buffers"][index].get("uri")
            if uri is None:
                assert self.glb_bin is not None, f"{self.path}: buffer {index} has no uri and no BIN chunk"
                self.buffers[index] = self.glb_bin
            elif uri.startswith("data:"):
                self.buffers[index] = base64.b64decode(uri.split(",", 1)[1])
            else:
                self.buffers[index] = (self.path.parent / uri).read_bytes()
        return self.buffers[index]


def _glb_chunks(path: Path, data: bytes) -> tuple[bytes, bytes | None]:
    """(JSON chunk, BIN chunk or None) of a GLB, with its header and chunk layout checked."""
    assert data[:4] == _GLB_MAGIC, f"{path}: not a GLB (magic {data[:4]!r})"
    version, length = int.from_bytes(data[4:8], "little"), int.from_bytes(data[8:12], "little")
    assert version == 2 and length == len(data), f"{path}: GLB version {version}, length {length}"
    chunks = []
    at = 12
    while at < length:
        size, kind = int.from_bytes(data[at : at + 4], "little"), data[at + 4 : at + 8]
        chunks.append((kind, data[at + 8 : at + 8 + size]))
        at += 8 + size
    assert at == length, f"{path}: the last chunk runs past the file's end"
    kinds = [kind for kind, _ in chunks]
    assert kinds in ([_JSON_CHUNK], [_JSON_CHUNK, _BIN_CHUNK]), f"{path}: chunks {kinds}"
    return chunks[0][1], chunks[1][1] if len(chunks) > 1 else None


def document(path: Path) -> Document:
    path = Path(path)
    data = path.read_bytes()
    if path.suffix.lower() == ".glb":
        text, glb_bin = _glb_chunks(path, data)
        return Document(path, json.loads(text.decode("utf-8")), glb_bin)
    return Document(path, json.loads(data.decode("utf-8")), None)


def accessor(doc: Document, index: int) -> np.ndarray:
    acc = doc.json["accessors"][index]
    view = doc.json["bufferViews"][acc["bufferView"]]
    data = doc.buffer(view["buffer"])
    width = _WIDTH[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    dtype = np.dtype(_DTYPES[acc["componentType"]])
    stride = view.get("byteStride") or dtype.itemsize * width
    arr = np.ndarray(
        (acc["count"], width), dtype=dtype, buffer=data, offset=start, strides=(stride, dtype.itemsize)
    )
    arr = arr.copy() if width > 1 else arr[:, 0].copy()
    if acc.get("normalized", False):
        info = np.iinfo(arr.dtype)
        arr = np.maximum(arr.astype(np.float64) / info.max, -1.0)
    return arr.astype(np.float64)


def _sampled(
    doc: Document, anim: dict[str, Any], channel: dict[str, Any]
) -> tuple[np.ndarray, np.ndarray, str]:
    sampler = anim["samplers"][channel["sampler"]]
    return (
        accessor(doc, sampler["input"]),
        accessor(doc, sampler["output"]),
        sampler.get("interpolation", "LINEAR"),
    )


def animations(path: Path) -> dict[str, dict[tuple[str, str], tuple[np.ndarray, np.ndarray, str]]]:
    """{animation name: {(node name, path): (times, values, interpolation)}}"""
    doc = document(path)
    nodes = doc.json.get("nodes", [])
    out = {}
    for anim in doc.json.get("animations", []):
        channels = {}
        for ch in anim["channels"]:
            target = ch["target"]
            channels[(nodes[target["node"]].get("name"), target["path"])] = _sampled(doc, anim, ch)
        out[anim.get("name")] = channels
    return out


def animations_by_index(path: Path) -> list[dict[tuple[int, str], tuple[np.ndarray, np.ndarray, str]]]:
    """Per animation: {(node index, path): (times, raw outputs as stored, interpolation)}."""
    doc = document(path)
    out = []
    for anim in doc.json.get("animations", []):
        channels = {}
        for ch in anim["channels"]:
            target = ch["target"]
            if target.get("node") is not None:
                channels[(target["node"], target["path"])] = _sampled(doc, anim, ch)
        out.append(channels)
    return out
