"""quatconv.io.gltf.reader on files built by hand (tests/gltf_builder.py) and on the real corpus.

Oracles written here from the spec, not taken from quatconv: the decode formulas of glTF 2.0 section 3.11
(BYTE max(c/127, -1), UNSIGNED_BYTE c/255, SHORT max(c/32767, -1), UNSIGNED_SHORT c/65535), an accessor
reader in numpy (strides, sparse substitution), and Appendix C evaluated one time at a time (clamping,
values on keys, slerp on the short arc, the Hermite spline with tangents scaled by the segment duration and
rotations normalized after it). scipy's Slerp is a second oracle for short-arc rotations.
"""

from __future__ import annotations

import base64
import io
import json
import math
import re
import struct
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from quatconv.core.interpolate import sample
from quatconv.errors import InputDataError
from quatconv.io.gltf.accessors import read_accessor
from quatconv.io.gltf.reader import load_gltf, read_gltf, read_gltf_document
from tests.gltf_builder import (
    ARRAY_BUFFER,
    BYTE,
    DTYPES,
    FLOAT,
    SHORT,
    UNSIGNED_BYTE,
    UNSIGNED_INT,
    UNSIGNED_SHORT,
    GltfBuilder,
    encode,
)
from tests.paths import REAL_GLTF

CORPUS = REAL_GLTF
NORMALIZED_TYPES = [BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT]
TYPE_NAMES = {
    FLOAT: "FLOAT",
    BYTE: "BYTE",
    UNSIGNED_BYTE: "UNSIGNED_BYTE",
    SHORT: "SHORT",
    UNSIGNED_SHORT: "UNSIGNED_SHORT",
}


# The independent oracle ------------------------------------------------------------------------------


def spec_decode(raw: np.ndarray, component: int) -> np.ndarray:
    """glTF 2.0 section 3.11, written out per type."""
    c = raw.astype(np.float64)
    if component == BYTE:
        return np.maximum(c / 127.0, -1.0)
    if component == UNSIGNED_BYTE:
        return c / 255.0
    if component == SHORT:
        return np.maximum(c / 32767.0, -1.0)
    if component == UNSIGNED_SHORT:
        return c / 65535.0
    assert component == FLOAT
    return c


def _unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q)


def spec_slerp(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    """Appendix C: d = q0.q1, a = acos(|d|), s = sign(d), [sin(a(1-t)) q0 + s sin(a t) q1] / sin(a)."""
    q0, q1 = _unit(q0), _unit(q1)
    d = float(np.dot(q0, q1))
    a = math.acos(min(abs(d), 1.0))
    s = 1.0 if d >= 0 else -1.0
    if a < 1e-9:
        return _unit((1 - t) * q0 + s * t * q1)
    return (math.sin(a * (1 - t)) * q0 + s * math.sin(a * t) * q1) / math.sin(a)


def spec_value(times: np.ndarray, values: np.ndarray, interpolation: str, path: str, tc: float) -> np.ndarray:
    """The animated value at time tc per glTF 2.0 Appendix C.

    values: (N, W), or (N, 3, W) = (in-tangent, value, out-tangent) per key for CUBICSPLINE.
    """
    cubic = interpolation == "CUBICSPLINE"
    key = values[:, 1] if cubic else values
    n = len(times)
    if tc <= times[0] or n == 1:
        out = key[0]
    elif tc >= times[-1]:
        out = key[-1]
    else:
        k = max(i for i in range(n) if times[i] <= tc)
        if times[k] == tc:
            out = key[k]
        else:
            td = float(times[k + 1] - times[k])
            t = (tc - float(times[k])) / td
            if interpolation == "STEP":
                out = key[k]
            elif interpolation == "LINEAR" and path == "rotation":
                out = spec_slerp(key[k], key[k + 1], t)
            elif interpolation == "LINEAR":
                out = (1 - t) * key[k] + t * key[k + 1]
            else:
                out = (
                    (2 * t**3 - 3 * t**2 + 1) * values[k, 1]
                    + td * (t**3 - 2 * t**2 + t) * values[k, 2]
                    + (-2 * t**3 + 3 * t**2) * values[k + 1, 1]
                    + td * (t**3 - t**2) * values[k + 1, 0]
                )
    out = np.asarray(out, dtype=np.float64)
    return _unit(out) if path == "rotation" else out


def spec_sample(times, values, interpolation, path, query) -> np.ndarray:
    return np.array(
        [spec_value(np.asarray(times), np.asarray(values), interpolation, path, tc) for tc in query]
    )


def rotation_angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (radians) between the rotations of quaternion arrays a and b; q and -q are the same."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    b = np.where(np.einsum("...i,...i->...", a, b)[..., None] < 0, -b, b)
    # From the chord lengths: exact for tiny angles, where arccos(dot) loses half the digits.
    return 4 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def query_times(times: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """On every key, halfway between keys, at random, before the first key and after the last."""
    t0, t1 = float(times[0]), float(times[-1])
    return np.concatenate(
        [
            times,
            (times[:-1] + times[1:]) / 2,
            times[:-1] + 0.1 * np.diff(times),
            rng.uniform(t0, t1, 150),
            [0.0, t0 - 1.0, t0 - 1e-3, t1 + 1e-3, t1 + 5.0],
        ]
    )


def assert_matches_spec(track, times, values, interpolation, path, rng, *, rad=1e-9, atol=1e-9) -> None:
    times = np.asarray(times, dtype=np.float64)
    query = query_times(times, rng)
    got = sample(track, query)
    expected = spec_sample(times, values, interpolation, path, query)
    assert got.shape == expected.shape
    if interpolation != "CUBICSPLINE":
        # On a key the key's own value, bit for bit, not a value recomputed from the segment.
        np.testing.assert_array_equal(sample(track, times), track.values)
    if path == "rotation":
        np.testing.assert_allclose(np.linalg.norm(got, axis=-1), 1.0, rtol=0, atol=1e-12)
        worst = rotation_angles(got, expected).max()
        assert worst < rad, f"worst rotation error {np.degrees(worst):.3g} degrees"
    else:
        np.testing.assert_allclose(got, expected, rtol=0, atol=atol)


# Data for the files ------------------------------------------------------------------------------------


def f32(x) -> np.ndarray:
    """Values as the file stores them (float32), back in float64 for the oracle."""
    return np.asarray(x, dtype=np.float32).astype(np.float64)


def uneven_times(rng: np.random.Generator, n: int, start: float = 0.25) -> np.ndarray:
    """Strictly increasing float32-exact times with very different gaps (0.02 s to 1.5 s)."""
    gaps = rng.choice([0.02, 0.1, 0.35, 1.5], size=n - 1) * rng.uniform(0.8, 1.2, n - 1)
    return f32(start + np.concatenate([[0.0], np.cumsum(gaps)]))


def rotation_walk(rng: np.random.Generator, n: int, step_deg: float = 50.0) -> np.ndarray:
    """Unit quaternions a random walk apart (steps below 180 degrees), with random signs."""
    steps = Rotation.from_rotvec(rng.normal(size=(n, 3)) * np.radians(step_deg) / math.sqrt(3))
    q = np.empty((n, 4))
    current = Rotation.identity()
    for i in range(n):
        current = steps[i] * current
        q[i] = current.as_quat()
    return q * rng.choice([-1.0, 1.0], size=(n, 1))


def simple_file(
    tmp_path: Path,
    path: str,
    times,
    output_raw: np.ndarray,
    *,
    component: int = FLOAT,
    interpolation: str | None = "LINEAR",
    morph_targets: int = 0,
) -> tuple[Path, int]:
    """A GLB with one node and one channel; output_raw already in the component type's values.

    Returns the file and the output accessor's index.
    """
    b = GltfBuilder()
    mesh = b.add_triangle_mesh(morph_targets) if morph_targets else None
    node = b.add_node("n", **({"mesh": mesh} if mesh is not None else {}))
    type_ = {"rotation": "VEC4", "translation": "VEC3", "scale": "VEC3", "weights": "SCALAR"}[path]
    raw = np.asarray(output_raw).reshape(-1, {"VEC4": 4, "VEC3": 3, "SCALAR": 1}[type_])
    output = b.add_array(raw, component, type_, normalized=True if component != FLOAT else None)
    b.add_animation([(node, path, b.add_times(times), output, interpolation)], name="a")
    return b.write_glb(tmp_path / "a.glb"), output


def only_track(file):
    (clip,) = read_gltf(file)
    (track,) = clip.tracks
    return track


# Component types and normalized decoding ---------------------------------------------------------------


def rotation_raw(component: int, rng: np.random.Generator, n: int = 12) -> np.ndarray:
    """n rotation keys as raw components, the type's extreme codes among them (-128 / -32768 decode to -1)."""
    q = rotation_walk(rng, n)
    if component in (UNSIGNED_BYTE, UNSIGNED_SHORT):
        q = np.abs(q)  # unsigned storage holds no negative component
    raw = encode(q, component, component != FLOAT)
    if component == BYTE:
        raw[3], raw[6] = [-128, 0, 0, 0], [0, 0, 0, 127]
    elif component == SHORT:
        raw[3], raw[6] = [-32768, 0, 0, 0], [0, 0, 0, 32767]
    elif component == UNSIGNED_BYTE:
        raw[3], raw[6] = [255, 0, 0, 0], [0, 0, 0, 255]
    elif component == UNSIGNED_SHORT:
        raw[3], raw[6] = [65535, 0, 0, 0], [0, 0, 0, 65535]
    return raw


@pytest.mark.parametrize("component", [FLOAT, *NORMALIZED_TYPES], ids=TYPE_NAMES.get)
def test_rotation_output_of_each_component_type_decodes_per_spec(tmp_path, component):
    rng = np.random.default_rng(component)
    raw = rotation_raw(component, rng)
    times = uneven_times(rng, len(raw))
    file, output = simple_file(tmp_path, "rotation", times, raw, component=component)
    decoded = read_accessor(load_gltf(file), output, "/test")
    np.testing.assert_array_equal(decoded, spec_decode(raw, component))
    if component == BYTE:
        np.testing.assert_array_equal(decoded[3], [-1.0, 0.0, 0.0, 0.0])  # -128 clamps to -1, not -1.0079
    if component == SHORT:
        np.testing.assert_array_equal(decoded[3], [-1.0, 0.0, 0.0, 0.0])
    track = only_track(file)
    assert (track.node, track.path, track.interpolation, track.target) == ("n", "rotation", "LINEAR", 0)
    np.testing.assert_array_equal(track.times, times)
    expected_keys = spec_decode(raw, component)
    expected_keys /= np.linalg.norm(expected_keys, axis=1, keepdims=True)
    np.testing.assert_allclose(track.values, expected_keys, rtol=0, atol=1e-12)
    assert_matches_spec(track, times, spec_decode(raw, component), "LINEAR", "rotation", rng)


@pytest.mark.parametrize("component", [FLOAT, *NORMALIZED_TYPES], ids=TYPE_NAMES.get)
def test_weights_output_of_each_component_type_decodes_per_spec(tmp_path, component):
    rng = np.random.default_rng(100 + component)
    n, w = 9, 3
    low = -1.0 if component in (FLOAT, BYTE, SHORT) else 0.0
    weights = rng.uniform(low, 1.0, size=(n, w))
    raw = encode(weights, component, component != FLOAT)
    if component == BYTE:
        raw[2] = [-128, 127, -127]
    elif component == SHORT:
        raw[2] = [-32768, 32767, -32767]
    elif component != FLOAT:
        raw[2] = [0, np.iinfo(raw.dtype).max, 1]
    times = uneven_times(rng, n)
    file, _ = simple_file(tmp_path, "weights", times, raw, component=component, morph_targets=w)
    track = only_track(file)
    expected = spec_decode(raw, component)
    assert track.values.shape == (n, w)
    np.testing.assert_array_equal(track.values, expected)  # weights are decoded, never renormalized
    if component in (BYTE, SHORT):
        np.testing.assert_array_equal(track.values[2, 0], -1.0)
    assert_matches_spec(track, times, expected, "LINEAR", "weights", rng)


@pytest.mark.parametrize("component", [BYTE, SHORT], ids=TYPE_NAMES.get)
def test_signed_decoding_clamps_only_the_most_negative_code(tmp_path, component):
    """Every raw code of an 8-bit accessor (a sample of the 16-bit ones) against the formula."""
    info = np.iinfo(DTYPES[component])
    codes = (
        np.arange(info.min, info.max + 1)
        if component == BYTE
        else np.array([info.min, info.min + 1, -1, 0, 1])
    )
    n = codes.size
    b = GltfBuilder()
    node = b.add_node("n", mesh=b.add_triangle_mesh(1))
    out = b.add_array(codes, component, "SCALAR", normalized=True)
    b.add_animation([(node, "weights", b.add_times(np.arange(n) / 8), out, "STEP")])
    file = b.write_glb(tmp_path / "codes.glb")
    decoded = read_accessor(load_gltf(file), out, "/test")[:, 0]
    np.testing.assert_array_equal(decoded, spec_decode(codes, component))
    assert decoded.min() == -1.0 and decoded[1] == -1.0  # the two lowest codes both decode to -1


# Interpolation: LINEAR, STEP, CUBICSPLINE for every path -----------------------------------------------


def cubic_values(rng: np.random.Generator, path: str, n: int, w: int) -> np.ndarray:
    """(N, 3, W) in-tangent, value, out-tangent; rotation value elements are unit."""
    values = rng.normal(size=(n, 3, w)) * 0.6
    if path == "rotation":
        values[:, 1] = rotation_walk(rng, n, 40.0)
        values[:, 1] *= np.sign(values[:, 1, 3:4])  # one hemisphere: no v_k+1 = -v_k through zero
    if path == "weights":
        values = np.clip(values, -1, 1)
    return values


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP", "CUBICSPLINE"])
@pytest.mark.parametrize("path", ["translation", "rotation", "scale", "weights"])
def test_sampling_matches_appendix_c(tmp_path, path, interpolation):
    rng = np.random.default_rng(
        ["translation", "rotation", "scale", "weights"].index(path) * 3 + len(interpolation)
    )
    n, w = 11, {"translation": 3, "rotation": 4, "scale": 3, "weights": 2}[path]
    times = uneven_times(rng, n)
    if interpolation == "CUBICSPLINE":
        values = f32(cubic_values(rng, path, n, w))
    elif path == "rotation":
        values = f32(rotation_walk(rng, n))
    else:
        values = f32(rng.normal(size=(n, w)))
    file, _ = simple_file(
        tmp_path,
        path,
        times,
        values.astype(np.float32),
        interpolation=interpolation,
        morph_targets=w if path == "weights" else 0,
    )
    track = only_track(file)
    assert track.interpolation == interpolation
    expected_shape = (n, 3, w) if interpolation == "CUBICSPLINE" else (n, w)
    assert track.values.shape == expected_shape
    np.testing.assert_array_equal(track.times, times)
    rad = 1e-6 if (path, interpolation) == ("rotation", "CUBICSPLINE") else 1e-9
    assert_matches_spec(track, times, values, interpolation, path, rng, rad=rad, atol=1e-9)


def test_sampler_without_interpolation_is_linear(tmp_path):
    file, _ = simple_file(
        tmp_path, "translation", [0.0, 2.0], np.array([[0, 0, 0], [4, 0, 0]], "f4"), interpolation=None
    )
    track = only_track(file)
    assert track.interpolation == "LINEAR"
    np.testing.assert_allclose(sample(track, [0.5]), [[1.0, 0.0, 0.0]])


def test_cubicspline_tangents_are_scaled_by_the_segment_duration(tmp_path):
    """v = 0 at both keys and an out-tangent of 1 per second: halfway through a 2 s segment the value is
    t_d (t^3 - 2t^2 + t) = 2 * 0.125 = 0.25; forgetting t_d (glTF issue #1055) gives 0.125."""
    values = np.zeros((3, 3, 3), dtype=np.float32)
    values[0, 2] = [1.0, 0.0, 0.0]  # out-tangent of key 0, segment 0 -> 2 s
    values[1, 2] = [0.0, 1.0, 0.0]  # out-tangent of key 1, segment 2 -> 2.5 s
    file, _ = simple_file(tmp_path, "translation", [0.0, 2.0, 2.5], values, interpolation="CUBICSPLINE")
    track = only_track(file)
    got = sample(track, [1.0, 2.25])
    np.testing.assert_allclose(got, [[0.25, 0.0, 0.0], [0.0, 0.5 * 0.125, 0.0]], rtol=0, atol=1e-12)


def test_cubicspline_rotation_is_normalized_after_the_spline_not_before(tmp_path):
    """Value elements may be off unit length by up to 0.00769 (the validator's tolerance, so this file is
    valid). The spec evaluates the spline on the stored values and normalizes the result; normalizing the
    value elements first gives another curve."""
    rng = np.random.default_rng(7)
    times = f32([0.0, 0.4, 1.7])
    values = np.zeros((3, 3, 4))
    values[:, 1] = Rotation.from_rotvec([[0, 0, 0], [0, 0, 1.2], [0.5, 0, 2.0]]).as_quat()
    values[:, 1] *= np.array([[1.006], [0.994], [1.006]])
    values[:, 0] = rng.normal(size=(3, 4)) * 0.5
    values[:, 2] = rng.normal(size=(3, 4)) * 0.5
    values = f32(values)
    file, _ = simple_file(tmp_path, "rotation", times, values.astype(np.float32), interpolation="CUBICSPLINE")
    track = only_track(file)
    assert_matches_spec(track, times, values, "CUBICSPLINE", "rotation", rng, rad=1e-6)


def test_linear_rotation_keys_with_flipped_signs_take_the_short_arc(tmp_path):
    """Keys q0, -q1, q2, -q3 ... (each 20-70 degrees from the last): scipy's Slerp is the oracle."""
    rng = np.random.default_rng(11)
    n = 10
    q = rotation_walk(rng, n, 45.0)
    q *= np.sign(q[:, 3:4])
    flipped = q * np.where(np.arange(n) % 2, -1.0, 1.0)[:, None]
    times = uneven_times(rng, n)
    file, _ = simple_file(tmp_path, "rotation", times, flipped.astype(np.float32))
    track = only_track(file)
    query = query_times(times, rng)
    got = sample(track, query)
    keys = f32(flipped)
    oracle = Slerp(times, Rotation.from_quat(keys))(np.clip(query, times[0], times[-1]))
    worst = rotation_angles(got, oracle.as_quat()).max()
    assert np.degrees(worst) < 1e-6
    assert rotation_angles(got, spec_sample(times, keys, "LINEAR", "rotation", query)).max() < 1e-9
    # The long way round would pass through rotations far from both keys of a segment.
    mid = sample(track, (times[:-1] + times[1:]) / 2)
    gaps = rotation_angles(keys[:-1], keys[1:])
    assert (rotation_angles(mid, keys[:-1]) <= gaps / 2 + 1e-9).all()


def test_180_degree_rotation_step_between_keys(tmp_path):
    """Keys 180 degrees apart as rotations (dot 0 as quaternions): any half-way rotation is 90 degrees
    from both keys."""
    keys = np.array([[0, 0, 0, 1], [0, 0, 1, 0]], dtype=np.float32)
    file, _ = simple_file(tmp_path, "rotation", [0.0, 1.0], keys)
    mid = sample(only_track(file), [0.5])
    np.testing.assert_allclose(np.degrees(rotation_angles(mid, keys.astype(float))), [90.0, 90.0], atol=1e-9)


def test_weights_cubicspline_are_shaped_keys_by_3_by_targets(tmp_path):
    rng = np.random.default_rng(5)
    n, w = 6, 4
    times = uneven_times(rng, n)
    values = f32(cubic_values(rng, "weights", n, w))
    # The file's order per key: w in-tangents, w values, w out-tangents.
    file, _ = simple_file(
        tmp_path,
        "weights",
        times,
        values.astype(np.float32).reshape(-1),
        interpolation="CUBICSPLINE",
        morph_targets=w,
    )
    track = only_track(file)
    assert track.values.shape == (n, 3, w)
    np.testing.assert_array_equal(track.values, values)
    assert_matches_spec(track, times, values, "CUBICSPLINE", "weights", rng)


def test_single_key_tracks_hold_their_value(tmp_path):
    file, _ = simple_file(tmp_path, "scale", [0.5], np.array([[1, 2, 3]], "f4"))
    track = only_track(file)
    np.testing.assert_array_equal(sample(track, [0.0, 0.5, 9.0]), [[1, 2, 3]] * 3)


# Sparse accessors ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("index_component", [UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT])
def test_sparse_rotation_output_over_a_base_view(tmp_path, index_component):
    rng = np.random.default_rng(index_component)
    n = 8
    base = rotation_walk(rng, n)
    replaced = [1, 4, 7]
    substitutes = rotation_walk(rng, len(replaced))
    b = GltfBuilder()
    node = b.add_node("n")
    base_view = b.add_view(encode(base, SHORT, True).tobytes())
    # A leading pad in each sparse view, skipped by byteOffset.
    index_view = b.add_view(b"\xff" * 4 + np.array(replaced, DTYPES[index_component]).tobytes())
    value_view = b.add_view(b"\x00" * 8 + encode(substitutes, SHORT, True).tobytes())
    sparse = b.sparse(3, index_view, index_component, value_view, indices_offset=4, values_offset=8)
    out = b.add_accessor(base_view, SHORT, "VEC4", n, normalized=True, sparse=sparse)
    times = uneven_times(rng, n)
    b.add_animation([(node, "rotation", b.add_times(times), out, "LINEAR")])
    file = b.write_glb(tmp_path / "sparse.glb")
    expected = spec_decode(encode(base, SHORT, True), SHORT)
    expected[replaced] = spec_decode(encode(substitutes, SHORT, True), SHORT)
    np.testing.assert_array_equal(read_accessor(load_gltf(file), out, "/test"), expected)
    track = only_track(file)
    assert_matches_spec(track, times, expected, "LINEAR", "rotation", rng)


def test_sparse_weights_without_a_base_view_start_from_zeros(tmp_path):
    """The spec's suggestion for morph weights: no bufferView, zeros, then the substitutions."""
    n, w = 5, 2
    b = GltfBuilder()
    node = b.add_node("n", mesh=b.add_triangle_mesh(w))
    index_view = b.add_view(np.array([3, 6, 7], "<u2").tobytes())
    value_view = b.add_view(np.array([0.5, 1.0, 0.25], "<f4").tobytes())
    out = b.add_accessor(
        None, FLOAT, "SCALAR", n * w, sparse=b.sparse(3, index_view, UNSIGNED_SHORT, value_view)
    )
    times = f32([0.0, 0.5, 0.6, 2.0, 3.0])
    b.add_animation([(node, "weights", b.add_times(times), out, "LINEAR")])
    file = b.write_glb(tmp_path / "sparse.glb")
    expected = np.zeros((n, w))
    expected.flat[[3, 6, 7]] = [0.5, 1.0, 0.25]
    track = only_track(file)
    np.testing.assert_array_equal(track.values, expected)
    assert_matches_spec(track, times, expected, "LINEAR", "weights", np.random.default_rng(0))


def test_sparse_normalized_byte_values_are_decoded_too(tmp_path):
    b = GltfBuilder()
    node = b.add_node("n", mesh=b.add_triangle_mesh(1))
    base = np.array([10, 20, 30, 40], "<i1")
    base_view = b.add_view(base.tobytes())
    index_view = b.add_view(np.array([0, 2], "<u1").tobytes())
    value_view = b.add_view(np.array([-128, 64], "<i1").tobytes())
    out = b.add_accessor(
        base_view,
        BYTE,
        "SCALAR",
        4,
        normalized=True,
        sparse=b.sparse(2, index_view, UNSIGNED_BYTE, value_view),
    )
    b.add_animation([(node, "weights", b.add_times([0, 1, 2, 3]), out, "STEP")])
    file = b.write_glb(tmp_path / "sparse.glb")
    np.testing.assert_array_equal(
        only_track(file).values[:, 0], spec_decode(np.array([-128, 20, 64, 40]), BYTE)
    )


# Strided and interleaved views -------------------------------------------------------------------------


def test_interleaved_vertex_attributes_with_byte_stride(tmp_path):
    """POSITION and NORMAL interleaved in one view (stride 28, 4 bytes of padding per vertex): valid glTF."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]], np.float32)
    normals = np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0], [0.6, 0, 0.8]], np.float32)
    rows = np.zeros((4, 7), np.float32)
    rows[:, 0:3], rows[:, 3:6], rows[:, 6] = positions, normals, np.nan  # the gap holds garbage
    b = GltfBuilder()
    view = b.add_view(rows.tobytes(), stride=28, target=ARRAY_BUFFER)
    pos = b.add_accessor(view, FLOAT, "VEC3", 4, min=positions.min(0).tolist(), max=positions.max(0).tolist())
    nor = b.add_accessor(view, FLOAT, "VEC3", 4, byte_offset=12)
    b.json["meshes"] = [{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nor}, "mode": 0}]}]
    rotation = b.add_values([[0, 0, 0, 1], [0, 0, 1, 0]])
    node = b.add_node("points", mesh=0)
    b.add_animation([(node, "rotation", b.add_times([0, 1]), rotation, "LINEAR")])
    doc = load_gltf(b.write_glb(tmp_path / "interleaved.glb"))
    np.testing.assert_array_equal(read_accessor(doc, pos, "/test"), positions)
    np.testing.assert_array_equal(read_accessor(doc, nor, "/test"), normals)


@pytest.mark.no_validate  # byteStride on animation data: ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE
@pytest.mark.parametrize("container", ["glb", "gltf"])
def test_animation_outputs_interleaved_in_one_strided_view(tmp_path, container):
    """Rotation (VEC4 SHORT, 8 bytes) and translation (VEC3 FLOAT, 12 bytes) keys interleaved with stride
    20: the validator refuses strides on animation data, but a reader that meets one must honour it."""
    rng = np.random.default_rng(3)
    n = 7
    q = rotation_walk(rng, n)
    t = f32(rng.normal(size=(n, 3)))
    rows = bytearray()
    for i in range(n):
        rows += encode(q[i], SHORT, True).tobytes() + t[i].astype("<f4").tobytes()
    b = GltfBuilder()
    view = b.add_view(bytes(rows), stride=20)
    rot = b.add_accessor(view, SHORT, "VEC4", n, normalized=True)
    trans = b.add_accessor(view, FLOAT, "VEC3", n, byte_offset=8)
    node = b.add_node("n")
    times = uneven_times(rng, n)
    inputs = b.add_times(times)
    b.add_animation([(node, "rotation", inputs, rot, "LINEAR"), (node, "translation", inputs, trans, "STEP")])
    file = b.write_glb(tmp_path / "s.glb") if container == "glb" else b.write_gltf(tmp_path / "s.gltf")
    (clip,) = read_gltf(file)
    rotation, translation = clip.tracks
    q_expected = spec_decode(encode(q, SHORT, True), SHORT)
    np.testing.assert_allclose(
        rotation.values, q_expected / np.linalg.norm(q_expected, axis=1, keepdims=True), atol=1e-12
    )
    np.testing.assert_array_equal(translation.values, t)
    assert_matches_spec(rotation, times, q_expected, "LINEAR", "rotation", rng)
    assert_matches_spec(translation, times, t, "STEP", "translation", rng)


# Containers and sources ---------------------------------------------------------------------------------


def two_track_builder() -> tuple[GltfBuilder, dict]:
    rng = np.random.default_rng(21)
    times = uneven_times(rng, 6)
    q = f32(rotation_walk(rng, 6))
    t = f32(rng.normal(size=(6, 3)))
    b = GltfBuilder()
    node = b.add_node("hips", mesh=b.add_triangle_mesh())
    inputs = b.add_times(times)
    b.add_animation(
        [
            (node, "rotation", inputs, b.add_values(q), "LINEAR"),
            (node, "translation", inputs, b.add_values(t), "STEP"),
        ],
        name="walk",
    )
    return b, {"times": times, "rotation": q, "translation": t}


def assert_two_tracks(clips, expected) -> None:
    (clip,) = clips
    assert clip.name == "walk"
    assert [(tr.node, tr.path, tr.interpolation) for tr in clip.tracks] == [
        ("hips", "rotation", "LINEAR"),
        ("hips", "translation", "STEP"),
    ]
    for track in clip.tracks:
        np.testing.assert_array_equal(track.times, expected["times"])
        np.testing.assert_allclose(track.values, expected[track.path], rtol=0, atol=1e-7)


def test_glb_file(tmp_path):
    b, expected = two_track_builder()
    file = b.write_glb(tmp_path / "walk.glb")
    doc, animations = read_gltf_document(file)
    clips = [a.clip for a in animations]
    assert doc.binary
    assert_two_tracks(clips, expected)


def test_gltf_with_external_bin(tmp_path):
    b, expected = two_track_builder()
    file = b.write_gltf(tmp_path / "walk.gltf")
    doc, animations = read_gltf_document(file)
    clips = [a.clip for a in animations]
    assert not doc.binary
    assert [p.resolve() for p in doc.resources] == [(tmp_path / "walk.bin").resolve()]
    assert_two_tracks(clips, expected)


def test_gltf_with_percent_encoded_bin_name_in_a_subfolder(tmp_path):
    b, expected = two_track_builder()
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "walk anim.bin").write_bytes(bytes(b.blob))
    file = tmp_path / "walk.gltf"
    file.write_bytes(b.json_bytes("data/walk%20anim.bin"))
    assert_two_tracks(read_gltf(file), expected)


@pytest.mark.parametrize("mime", ["application/octet-stream", "application/gltf-buffer"])
def test_gltf_with_data_uri(tmp_path, mime):
    b, expected = two_track_builder()
    file = tmp_path / "walk.gltf"
    file.write_bytes(b.json_bytes(f"data:{mime};base64," + base64.b64encode(bytes(b.blob)).decode()))
    doc, animations = read_gltf_document(file)
    clips = [a.clip for a in animations]
    assert doc.resources == []
    assert_two_tracks(clips, expected)


def test_glb_from_a_stream(tmp_path):
    b, expected = two_track_builder()
    stream = io.BytesIO(b.glb_bytes())
    stream.name = "<stdin>"
    assert_two_tracks(read_gltf(stream), expected)
    assert_two_tracks(read_gltf(io.BytesIO(b.glb_bytes())), expected)  # no name at all


def test_gltf_stream_with_a_name_finds_its_bin_beside_it(tmp_path):
    b, expected = two_track_builder()
    file = b.write_gltf(tmp_path / "walk.gltf")
    stream = io.BytesIO(file.read_bytes())
    stream.name = str(file)
    assert_two_tracks(read_gltf(stream), expected)


def test_gltf_stream_without_a_folder_cannot_use_an_external_bin(tmp_path):
    b, _ = two_track_builder()
    file = b.write_gltf(tmp_path / "walk.gltf")
    with pytest.raises(InputDataError, match=r"/buffers/0: .*stream with no folder"):
        read_gltf(io.BytesIO(file.read_bytes()))


def test_stdin_dash(tmp_path, monkeypatch):
    b, expected = two_track_builder()
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b.glb_bytes())))
    assert_two_tracks(read_gltf("-"), expected)


def test_glb_bin_chunk_may_be_padded_beyond_the_buffer_length(tmp_path):
    b = GltfBuilder()
    node = b.add_node("n")
    b.add_animation([(node, "scale", b.add_times([0.0]), b.add_values([[1, 2, 3]]), "STEP")])
    b.blob += b"\x00\x00"  # 38 bytes of data: the BIN chunk is padded to 40, byteLength stays 38
    data = b.glb_bytes()
    assert struct.unpack_from("<I", data, 8)[0] == len(data) and len(data) % 4 == 0
    file = tmp_path / "pad.glb"
    file.write_bytes(data)
    np.testing.assert_array_equal(only_track(file).values, [[1, 2, 3]])


# Nodes, names, channels passed through ------------------------------------------------------------------


def test_track_target_is_the_node_index_and_node_the_name(tmp_path):
    b = GltfBuilder()
    b.add_node("root", children=[1, 2, 3])
    bone_a = b.add_node("bone")
    bone_b = b.add_node("bone")  # duplicate names are legal glTF
    unnamed = b.add_node()
    inputs = b.add_times([0.0, 1.0])
    b.add_animation(
        [
            (bone_a, "translation", inputs, b.add_values([[0, 0, 0], [1, 0, 0]]), "LINEAR"),
            (bone_b, "translation", inputs, b.add_values([[0, 0, 0], [0, 2, 0]]), "LINEAR"),
            (unnamed, "rotation", inputs, b.add_values([[0, 0, 0, 1], [0, 1, 0, 0]]), "LINEAR"),
        ]
    )
    (clip,) = read_gltf(b.write_glb(tmp_path / "names.glb"))
    assert [(t.target, t.node, t.path) for t in clip.tracks] == [
        (1, "bone", "translation"),
        (2, "bone", "translation"),
        (3, "node3", "rotation"),
    ]
    assert clip.name == "animation0"
    np.testing.assert_array_equal(clip.tracks[1].values[-1], [0, 2, 0])


def test_several_animations_in_file_order(tmp_path):
    b = GltfBuilder()
    node = b.add_node("n")
    for name, end in [("idle", 1.0), ("run", 0.5), ("", 2.0)]:
        b.add_animation(
            [(node, "scale", b.add_times([0.0, end]), b.add_values([[1, 1, 1], [2, 2, 2]]), "LINEAR")],
            name=name,
        )
    clips = read_gltf(b.write_glb(tmp_path / "three.glb"))
    assert [(c.name, c.end) for c in clips] == [("idle", 1.0), ("run", 0.5), ("animation2", 2.0)]


# The real corpus ----------------------------------------------------------------------------------------


def corpus_table() -> dict[str, dict]:
    """The 'What is in them' table of tests/data/real-gltf/SOURCES.md, by file."""
    rows = {}
    for line in (CORPUS / "SOURCES.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 7 and cells[0].startswith("`") and cells[2].isdigit():
            paths = set() if cells[3] == "–" else set(re.sub(r"\s*\(.*?\)", "", cells[3]).split(", "))
            rows[cells[0].strip("`")] = {
                "animations": int(cells[2]),
                "paths": {p for p in paths if not p.startswith("`")},
                "interpolations": set() if cells[4] == "–" else set(cells[4].split(", ")),
                "notes": cells[6],
            }
    return rows


CORPUS_FILES = sorted(str(p.relative_to(CORPUS)) for p in CORPUS.rglob("*") if p.suffix in (".gltf", ".glb"))


def test_the_corpus_table_lists_every_file():
    assert sorted(corpus_table()) == CORPUS_FILES
    assert len(CORPUS_FILES) == 22


def independent_buffers(file: Path) -> tuple[dict, list[bytes]]:
    """The JSON and buffers of a corpus file, read without quatconv."""
    data = file.read_bytes()
    if data[:4] == b"glTF":
        json_length = struct.unpack_from("<I", data, 12)[0]
        doc = json.loads(data[20 : 20 + json_length])
        bin_chunk = data[28 + json_length :]
    else:
        doc, bin_chunk = json.loads(data.decode("utf-8")), b""
    buffers = []
    for buffer in doc.get("buffers", []):
        uri = buffer.get("uri")
        if uri is None:
            buffers.append(bin_chunk)
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            buffers.append((file.parent / uri).read_bytes())
    return doc, buffers


def independent_accessor(doc: dict, buffers: list[bytes], index: int) -> np.ndarray:
    acc = doc["accessors"][index]
    width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[acc["type"]]
    dtype = np.dtype(DTYPES[acc["componentType"]])
    out = np.zeros((acc["count"], width))
    if "bufferView" in acc:
        view = doc["bufferViews"][acc["bufferView"]]
        data = buffers[view["buffer"]]
        stride = view.get("byteStride") or dtype.itemsize * width
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        for i in range(acc["count"]):
            out[i] = np.frombuffer(data, dtype, width, start + i * stride)
    if acc.get("sparse"):
        sparse = acc["sparse"]
        iv, vv = (
            doc["bufferViews"][sparse["indices"]["bufferView"]],
            doc["bufferViews"][sparse["values"]["bufferView"]],
        )
        idx = np.frombuffer(
            buffers[iv["buffer"]], DTYPES[sparse["indices"]["componentType"]], sparse["count"],
            iv.get("byteOffset", 0) + sparse["indices"].get("byteOffset", 0),
        )  # fmt: skip
        vals = np.frombuffer(
            buffers[vv["buffer"]],
            dtype,
            sparse["count"] * width,
            vv.get("byteOffset", 0) + sparse["values"].get("byteOffset", 0),
        )
        out[idx.astype(int)] = vals.reshape(-1, width)
    return spec_decode(out, acc["componentType"]) if acc.get("normalized") else out


@pytest.mark.parametrize("name", CORPUS_FILES)
def test_real_corpus_file(name):
    file = CORPUS / name
    listed = corpus_table()[name]
    _, animations = read_gltf_document(file)
    clips = [a.clip for a in animations]
    raw, buffers = independent_buffers(file)
    assert len(clips) == listed["animations"] == len(raw.get("animations", []))
    tracks = [t for c in clips for t in c.tracks]
    assert {t.path for t in tracks} == listed["paths"]
    all_samplers = [s for a in raw.get("animations", []) for s in a["samplers"]]
    assert {s.get("interpolation", "LINEAR") for s in all_samplers} == listed["interpolations"]
    rng = np.random.default_rng(len(name))
    for clip, animation, source in zip(clips, animations, raw.get("animations", []), strict=True):
        with_node = [c for c in source["channels"] if "node" in c["target"]]
        assert len(clip.tracks) == len(with_node)
        assert animation.passthrough_channels == [
            i for i, c in enumerate(source["channels"]) if "node" not in c["target"]
        ]
        if "name" in source:
            assert clip.name == source["name"]
        for track, channel in zip(clip.tracks, with_node, strict=True):
            sampler = source["samplers"][channel["sampler"]]
            node = raw["nodes"][channel["target"]["node"]]
            assert (track.target, track.path) == (channel["target"]["node"], channel["target"]["path"])
            assert track.node == (node.get("name") or f"node{track.target}")
            assert track.interpolation == sampler.get("interpolation", "LINEAR") in listed["interpolations"]
            times = independent_accessor(raw, buffers, sampler["input"])[:, 0]
            values = independent_accessor(raw, buffers, sampler["output"])
            cubic = track.interpolation == "CUBICSPLINE"
            if track.path == "weights":
                values = values.reshape(len(times), 3, -1) if cubic else values.reshape(len(times), -1)
            elif cubic:
                values = values.reshape(len(times), 3, -1)
            np.testing.assert_array_equal(track.times, times)
            if track.path == "rotation":
                keys = track.values[:, 1] if cubic else track.values
                raw_keys = values[:, 1] if cubic else values
                assert rotation_angles(keys, raw_keys).max() < 1e-7
            else:
                np.testing.assert_array_equal(track.values, values)
            # Rotation splines: quatconv normalizes the value elements when reading (see the test above),
            # which moves these (unit within float32) curves by far less than 1e-5 rad.
            rad = 1e-5 if cubic else 1e-9
            assert_matches_spec(
                track, times, values, track.interpolation, track.path, rng, rad=rad, atol=1e-9
            )


def test_real_corpus_facts_from_sources_md():
    """The 'worth knowing' column, checked: key counts, start times, the pointer-only file."""

    def first(name):
        return read_gltf(CORPUS / name)

    (triangle,) = first("khronos/AnimatedTriangle.gltf")
    assert triangle.tracks[0].key_count == 5 and (triangle.start, triangle.end) == (0.0, 1.0)
    box = first("khronos/BoxAnimated.gltf")
    rotation = [t for c in box for t in c.tracks if t.path == "rotation"]
    assert [float(t.times[0]) for t in rotation] == [1.25]
    (rigged,) = first("khronos/RiggedSimple.gltf")
    assert rigged.start == pytest.approx(1 / 24, abs=1e-6)
    (cylinder,) = first("blender_io/03_skinned_cylinder/03_skinned_cylinder.gltf")
    assert {t.key_count for t in cylinder.tracks} == {49} and len({t.target for t in cylinder.tracks}) == 4
    stress = first("assimp/MorphStressTest/MorphStressTest.gltf")
    assert min(c.start for c in stress) == pytest.approx(1 / 30, abs=1e-6)
    _, animations = read_gltf_document(CORPUS / "blender_io/24_animation_pointer/24_animation_pointer.gltf")
    clips = [a.clip for a in animations]
    raw = json.loads((CORPUS / "blender_io/24_animation_pointer/24_animation_pointer.gltf").read_text())
    assert [len(c.tracks) for c in clips] == [0]
    assert len(animations[0].passthrough_channels) == len(raw["animations"][0]["channels"]) > 0
    # The 180-degree segments of 03_animated_cube: dot 0 between consecutive keys.
    (cube,) = first("blender_io/03_animated_cube/03_animated_cube.gltf")
    q = cube.tracks[0].values
    assert np.isclose(np.degrees(rotation_angles(q[:-1], q[1:])).max(), 180.0, atol=1e-3)


def test_corpus_table_parser_sees_the_rows():
    table = corpus_table()
    assert table["blender_io/03_all_animations/03_all_animations.gltf"]["interpolations"] == {
        "CUBICSPLINE",
        "LINEAR",
    }
    assert table["blender_io/24_animation_pointer/24_animation_pointer.gltf"]["paths"] == set()
    assert re.search(r"180", table["khronos/BoxAnimated.gltf"]["notes"])
