"""write_gltf as a library function: what the validator and players need, and atomic writes."""

from __future__ import annotations

import json
import os
import struct

import numpy as np
import pytest

from quatconv import Clip, InputDataError, OutputError, Track, UnsupportedError, write_gltf
from quatconv.io.atomic import write_files_atomically
from quatconv.io.gltf.writer import build_document, output_format
from tests import gltf_readback


def spin_clip(times=(0.0, 0.5, 1.0), name="spin") -> Clip:
    half = np.radians([0.0, 90.0, 180.0][: len(times)]) / 2
    q = np.column_stack([np.zeros_like(half), np.zeros_like(half), np.sin(half), np.cos(half)])
    return Clip(name, [Track("box", "rotation", list(times), q)])


def glb_json(path) -> dict:
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<III", data, 0)
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
    assert chunk_type == 0x4E4F534A and chunk_length % 4 == 0
    return json.loads(data[20 : 20 + chunk_length])


def test_time_accessor_min_max_are_exact_float32_values(tmp_path):
    times = (1 / 3, 0.7, 1.1)
    out = tmp_path / "t.glb"
    write_gltf(spin_clip(times), out)
    doc = glb_json(out)
    sampler = doc["animations"][0]["samplers"][0]
    accessor = doc["accessors"][sampler["input"]]
    assert accessor["min"] == [float(np.float32(1 / 3))]
    assert accessor["max"] == [float(np.float32(1.1))]
    stored, _, _ = gltf_readback.animations(out)["spin"][("box", "rotation")]
    np.testing.assert_array_equal(stored, np.array(times, dtype=np.float32))


def test_animation_views_have_no_target_or_stride_and_are_aligned(tmp_path):
    out = tmp_path / "t.glb"
    write_gltf(spin_clip(), out)
    doc = glb_json(out)
    anim_accessors = {s["input"] for s in doc["animations"][0]["samplers"]} | {
        s["output"] for s in doc["animations"][0]["samplers"]
    }
    for index in anim_accessors:
        view = doc["bufferViews"][doc["accessors"][index]["bufferView"]]
        assert "target" not in view and "byteStride" not in view
        assert view["byteOffset"] % 4 == 0


def test_shared_time_accessor_for_tracks_with_equal_times(tmp_path):
    q = [[0, 0, 0, 1], [0, 0, 1, 0]]
    clip = Clip(
        "c",
        [
            Track("a", "rotation", [0, 1], q),
            Track("a", "translation", [0, 1], [[0, 0, 0], [1, 0, 0]]),
            Track("b", "rotation", [0, 2], q),
        ],
    )
    out = tmp_path / "c.gltf"
    write_gltf(clip, out)
    doc = json.loads(out.read_text())
    inputs = [s["input"] for s in doc["animations"][0]["samplers"]]
    assert inputs[0] == inputs[1] != inputs[2]


def test_writer_makes_keys_sign_continuous(tmp_path):
    clip = Clip("c", [Track("a", "rotation", [0, 1, 2], [[0, 0, 0, 1], [0, 0, -0.6, -0.8], [0, 0, 0, -1]])])
    out = tmp_path / "c.glb"
    write_gltf(clip, out)
    _, values, _ = gltf_readback.animations(out)["c"][("a", "rotation")]
    assert (np.einsum("ij,ij->i", values[1:], values[:-1]) >= 0).all()
    np.testing.assert_allclose(np.abs(values), np.abs(clip.tracks[0].values), atol=1e-7)


def test_cubicspline_and_step_tracks_are_written_as_declared(tmp_path):
    values = np.zeros((2, 3, 4))
    values[:, 1] = [[0, 0, 0, 1], [0, 0, 0.6, 0.8]]
    cubic = Track("a", "rotation", [0, 1], values, "CUBICSPLINE")
    step = Track("b", "scale", [0, 1], [[1, 1, 1], [2, 2, 2]], "STEP")
    out = tmp_path / "i.glb"
    write_gltf(Clip("i", [cubic, step]), out)
    anim = gltf_readback.animations(out)["i"]
    _times, data, interpolation = anim[("a", "rotation")]
    assert interpolation == "CUBICSPLINE" and data.shape == (6, 4)
    assert anim[("b", "scale")][2] == "STEP"


def test_float32_time_collision_is_a_data_error(tmp_path):
    clip = spin_clip(times=(5000.0, 5000.0001))
    with pytest.raises(InputDataError, match="same float32 time"):
        write_gltf(clip, tmp_path / "x.glb")
    assert list(tmp_path.iterdir()) == []


def test_weights_tracks_are_refused_without_morph_targets(tmp_path):
    clip = Clip("w", [Track("a", "weights", [0, 1], [[0.0], [1.0]])])
    with pytest.raises(UnsupportedError, match="morph"):
        write_gltf(clip, tmp_path / "w.glb")


def test_output_format_from_extension():
    assert output_format("a.GLTF") == "gltf" and output_format("a.glb") == "glb"
    with pytest.raises(ValueError, match=r"\.glb or \.gltf"):
        output_format("a.obj")


def test_several_clips_share_nodes_and_get_unique_names(tmp_path):
    out = tmp_path / "two.glb"
    write_gltf([spin_clip(name="a"), spin_clip(name="a")], out)
    doc = glb_json(out)
    assert [a["name"] for a in doc["animations"]] == ["a", "a.2"]
    assert len(doc["nodes"]) == 1


def test_bin_file_name_with_spaces_is_percent_encoded(tmp_path):
    out = tmp_path / "my anim.gltf"
    write_gltf(spin_clip(), out)
    doc = json.loads(out.read_text())
    assert doc["buffers"][0]["uri"] == "my%20anim.bin"
    assert (tmp_path / "my anim.bin").exists()


def test_document_is_deterministic():
    a = build_document(spin_clip())
    b = build_document(spin_clip())
    assert json.dumps(a[0]) == json.dumps(b[0]) and a[1] == b[1]


def test_atomic_writer_keeps_the_old_file_when_writing_fails(tmp_path):
    target = tmp_path / "out.bin"
    target.write_bytes(b"old")

    def chunks():
        yield b"new data "
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError, match="No space left on device"):
        write_files_atomically([(str(target), chunks())])
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_atomic_writer_gives_normal_permissions(tmp_path):
    target = tmp_path / "out.bin"
    old = os.umask(0o022)
    try:
        write_files_atomically([(str(target), [b"x"])])
    finally:
        os.umask(old)
    assert target.stat().st_mode & 0o777 == 0o644


@pytest.mark.parametrize("storage", ["byte", "short"])
def test_quantized_rotations_stay_within_the_validator_length_limit(storage, tmp_path):
    rng = np.random.default_rng(12)
    q = rng.normal(size=(20000, 4))
    q = np.concatenate(
        [[[0.5, 0.5, 0.5, 0.5], [0.5, -0.5, 0.5, 0.5]], q / np.linalg.norm(q, axis=1, keepdims=True)]
    )
    from quatconv.io.gltf.writer import quantize_rotations

    codes, error = quantize_rotations(q, storage)
    scale = 127 if storage == "byte" else 32767
    lengths = np.linalg.norm(codes / scale, axis=1)
    assert np.abs(lengths - 1).max() < 0.00769
    assert codes.min() >= -scale
    assert error < (2.0 if storage == "byte" else 0.01)
    # The case the review found, through the writer and the validator (autouse fixture).
    clip = Clip(
        "q",
        [
            Track(
                "n", "rotation", [0.0, 1.0, 2.0], [[0, 0, 0, 1], [0.5, 0.5, 0.5, 0.5], [0.5, -0.5, 0.5, 0.5]]
            )
        ],
    )
    write_gltf(clip, tmp_path / "q.glb", rotation_storage=storage)
