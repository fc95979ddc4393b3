"""quatconv.core.interpolate: slerp, sample() with glTF semantics, frame_times, resample.

Oracles: scipy's Slerp for LINEAR rotation, numpy's interp for LINEAR translation, and a Hermite spline
written here from the formula of glTF 2.0 Appendix C (tangents scaled by the segment duration).
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

import quatconv.core.interpolate as interpolate
from quatconv.core.interpolate import GRID_MARGIN_FRAMES, frame_times, resample, resample_clip, sample, slerp
from quatconv.core.model import Clip, Track
from quatconv.core.rotations import angle_between
from tests.fast_tier import examples

PROPERTY = settings(max_examples=examples(200), deadline=None, derandomize=True, database=None)


def random_quats(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rotation_error_deg(a, b):
    """Largest angle (degrees) between quaternions a and b, computed by scipy."""
    return float(np.degrees((Rotation.from_quat(a).inv() * Rotation.from_quat(b)).magnitude()).max())


def key_times(rng, n, start=0.0):
    return start + np.cumsum(rng.uniform(0.05, 1.5, n))


def hermite_oracle(times, a, v, b, t, *, rotation=False):
    """glTF Appendix C cubic spline, one sample at a time, written from the formula."""
    out = []
    for tc in np.atleast_1d(t):
        if tc <= times[0]:
            value = v[0].copy()
        elif tc >= times[-1]:
            value = v[-1].copy()
        else:
            k = int(np.flatnonzero(times <= tc)[-1])
            td = times[k + 1] - times[k]
            s = (tc - times[k]) / td
            value = (
                (2 * s**3 - 3 * s**2 + 1) * v[k]
                + td * (s**3 - 2 * s**2 + s) * b[k]
                + (-2 * s**3 + 3 * s**2) * v[k + 1]
                + td * (s**3 - s**2) * a[k + 1]
            )
        if rotation:
            value = value / np.linalg.norm(value)
        out.append(value)
    return np.array(out)


def continuous_unit_keys(rng, n):
    """Rotation keys a moderate turn apart, signs agreeing (safe for CUBICSPLINE)."""
    steps = Rotation.from_rotvec(rng.normal(size=(n, 3)) * 0.4)
    q = np.empty((n, 4))
    current = Rotation.from_quat(random_quats(rng, 1)[0])
    for i in range(n):
        current = steps[i] * current
        q[i] = current.as_quat()
        if i and np.dot(q[i], q[i - 1]) < 0:
            q[i] *= -1
    return q


# --- slerp ----------------------------------------------------------------------------------------------


def test_slerp_matches_scipy_slerp():
    rng = np.random.default_rng(10)
    q0, q1 = random_quats(rng, 300), random_quats(rng, 300)
    u = rng.uniform(0, 1, 300)
    expected = np.array(
        [
            Slerp([0.0, 1.0], Rotation.from_quat([a, b]))([s]).as_quat()[0]
            for a, b, s in zip(q0, q1, u, strict=True)
        ]
    )
    assert rotation_error_deg(slerp(q0, q1, u), expected) < 1e-9
    np.testing.assert_allclose(np.linalg.norm(slerp(q0, q1, u), axis=1), 1.0, atol=1e-15)


def test_slerp_between_nearly_equal_quaternions_keeps_constant_speed():
    rng = np.random.default_rng(11)
    q0 = random_quats(rng, 200)
    for size in (1e-12, 1e-7, 1e-5):
        q1 = (Rotation.from_quat(q0) * Rotation.from_rotvec(rng.normal(size=(200, 3)) * size)).as_quat()
        u = rng.uniform(0, 1, 200)
        out = slerp(q0, q1, u)
        assert np.all(np.isfinite(out))
        np.testing.assert_allclose(angle_between(q0, out), u * angle_between(q0, q1), rtol=0, atol=1e-15)


def test_slerp_of_a_quaternion_with_its_negative_stays_put():
    q = np.array([0.1, 0.2, 0.3, 0.9])
    q /= np.linalg.norm(q)
    for u in (0.0, 0.3, 1.0):
        np.testing.assert_allclose(slerp(q, -q, u), q, atol=1e-15)


@st.composite
def unit_quaternions(draw):
    rotvec = draw(st.tuples(*[st.floats(-np.pi, np.pi, allow_nan=False)] * 3))
    q = Rotation.from_rotvec(rotvec).as_quat()
    return -q if draw(st.booleans()) else q


fractions = st.floats(0.0, 1.0)


@PROPERTY
@given(q0=unit_quaternions(), q1=unit_quaternions())
def test_property_slerp_endpoints(q0, q1):
    np.testing.assert_allclose(slerp(q0, q1, 0.0), q0, atol=1e-15)
    end = slerp(q0, q1, 1.0)
    assert min(np.abs(end - q1).max(), np.abs(end + q1).max()) <= 1e-15


@PROPERTY
@given(q0=unit_quaternions(), q1=unit_quaternions(), u=fractions)
def test_property_slerp_has_constant_angular_speed(q0, q1, u):
    out = slerp(q0, q1, u)
    assert abs(np.linalg.norm(out) - 1.0) <= 1e-15
    assert abs(float(angle_between(q0, out)) - u * float(angle_between(q0, q1))) <= 1e-9


@PROPERTY
@given(q0=unit_quaternions(), q1=unit_quaternions())
def test_property_slerp_takes_the_short_arc(q0, q1):
    u = np.linspace(0.0, 1.0, 33)
    path = slerp(np.tile(q0, (33, 1)), np.tile(q1, (33, 1)), u)
    # Every point stays in q0's hemisphere, and the path is a geodesic of at most 180 degrees.
    assert np.all(path @ q0 >= -1e-15)
    steps = (Rotation.from_quat(path[:-1]).inv() * Rotation.from_quat(path[1:])).magnitude()
    total = float(steps.sum())
    assert total <= np.pi + 1e-9
    assert abs(total - float(angle_between(q0, q1))) <= 1e-9


@PROPERTY
@given(q0=unit_quaternions(), q1=unit_quaternions(), u=fractions)
def test_property_slerp_ignores_the_sign_of_q1(q0, q1, u):
    # At dot exactly 0 both arcs are 180 degrees long and either is right: no rotation to compare.
    assume(abs(float(np.dot(q0, q1))) > 1e-9)
    assert rotation_error_deg(slerp(q0, -q1, u), slerp(q0, q1, u)) <= 1e-9


# --- sample: LINEAR, STEP, clamping ---------------------------------------------------------------------


def test_sample_linear_rotation_matches_scipy_slerp_at_random_times():
    rng = np.random.default_rng(20)
    times = key_times(rng, 30, start=0.25)
    keys = random_quats(rng, 30)
    track = Track("n", "rotation", times, keys)
    t = rng.uniform(times[0], times[-1], 3000)
    expected = Slerp(times, Rotation.from_quat(keys))(t).as_quat()
    assert rotation_error_deg(sample(track, t), expected) < 1e-9


def test_sample_linear_rotation_with_sign_flipped_keys_takes_the_short_arc():
    rng = np.random.default_rng(21)
    times = key_times(rng, 20)
    keys = continuous_unit_keys(rng, 20)
    keys[1::2] *= -1  # q, then -q': each pair far apart as 4-vectors but close as rotations
    assert np.all(np.einsum("ij,ij->i", keys[1:], keys[:-1]) < 0)
    track = Track("n", "rotation", times, keys)
    t = rng.uniform(times[0], times[-1], 2000)
    got = sample(track, t)
    assert rotation_error_deg(got, Slerp(times, Rotation.from_quat(keys))(t).as_quat()) < 1e-9
    # Short arc: a sample never lies farther from the segment's first key than the segment's end does.
    k = np.searchsorted(times, t, side="right") - 1
    assert np.all(angle_between(keys[k], got) <= angle_between(keys[k], keys[k + 1]) + 1e-12)


def test_sample_linear_translation_matches_numpy_interp():
    rng = np.random.default_rng(22)
    times = key_times(rng, 25, start=-0.5)
    values = rng.normal(size=(25, 3)) * 3
    track = Track("n", "translation", times, values)
    t = np.concatenate([rng.uniform(times[0] - 1, times[-1] + 1, 2000), times])
    expected = np.stack([np.interp(t, times, values[:, i]) for i in range(3)], axis=-1)
    np.testing.assert_allclose(sample(track, t), expected, rtol=1e-13, atol=1e-13)
    scale = Track("n", "scale", times, np.abs(values) + 0.1)
    expected = np.stack([np.interp(t, times, np.abs(values[:, i]) + 0.1) for i in range(3)], axis=-1)
    np.testing.assert_allclose(sample(scale, t), expected, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP", "CUBICSPLINE"])
@pytest.mark.parametrize("path", ["translation", "rotation", "weights"])
def test_sample_on_a_key_gives_that_key_value_exactly(path, interpolation):
    rng = np.random.default_rng(23)
    n = 12
    times = key_times(rng, n)
    if path == "rotation":
        values = continuous_unit_keys(rng, n)
        values[3] *= -1
    else:
        values = rng.normal(size=(n, 3 if path == "translation" else 5))
    if interpolation == "CUBICSPLINE":
        tangents = rng.normal(size=(n, 2) + values.shape[1:])
        stored = np.stack([tangents[:, 0], values, tangents[:, 1]], axis=1)
    else:
        stored = values
    track = Track("n", path, times, stored, interpolation)
    got = sample(track, times)
    if interpolation == "CUBICSPLINE" and path == "rotation":
        np.testing.assert_allclose(got, values, rtol=0, atol=1e-15)  # normalized after interpolating
    else:
        np.testing.assert_array_equal(got, values)


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP", "CUBICSPLINE"])
def test_sample_clamps_before_the_first_and_after_the_last_key(interpolation):
    rng = np.random.default_rng(24)
    times = key_times(rng, 6, start=1.0)
    values = rng.normal(size=(6, 3))
    stored = values
    if interpolation == "CUBICSPLINE":
        stored = np.stack([rng.normal(size=(6, 3)) * 50, values, rng.normal(size=(6, 3)) * 50], axis=1)
    track = Track("n", "translation", times, stored, interpolation)
    before = np.array([-1e9, 0.0, times[0] - 1e-9, np.nextafter(times[0], -np.inf)])
    after = np.array([np.nextafter(times[-1], np.inf), times[-1] + 1e-9, times[-1] + 5, 1e9])
    np.testing.assert_array_equal(sample(track, before), np.tile(values[0], (4, 1)))
    np.testing.assert_array_equal(sample(track, after), np.tile(values[-1], (4, 1)))


def test_sample_step_holds_each_value_until_the_next_key():
    rng = np.random.default_rng(25)
    times = key_times(rng, 15)
    values = rng.normal(size=(15, 3))
    track = Track("n", "translation", times, values, "STEP")
    t = rng.uniform(times[0], times[-1], 3000)
    expected = np.array([values[np.flatnonzero(times <= tc)[-1]] for tc in t])
    np.testing.assert_array_equal(sample(track, t), expected)
    # Just before a key still the previous value; exactly on it the new one; the last key gives the last value.
    just_before = np.nextafter(times[1:], -np.inf)
    np.testing.assert_array_equal(sample(track, just_before), values[:-1])
    np.testing.assert_array_equal(sample(track, times[1:]), values[1:])
    np.testing.assert_array_equal(sample(track, times[-1]), values[-1])


def test_sample_step_rotation_holds_quaternions():
    rng = np.random.default_rng(26)
    times = key_times(rng, 5)
    keys = random_quats(rng, 5)
    track = Track("n", "rotation", times, keys, "STEP")
    mid = 0.5 * (times[:-1] + times[1:])
    np.testing.assert_array_equal(sample(track, mid), keys[:-1])


# --- sample: CUBICSPLINE --------------------------------------------------------------------------------


@pytest.mark.parametrize("path,width", [("translation", 3), ("scale", 3), ("weights", 4)])
def test_sample_cubicspline_matches_the_appendix_c_formula(path, width):
    rng = np.random.default_rng(30)
    times = key_times(rng, 10)  # segment durations far from 1, so a missing t_d would show
    a, v, b = (rng.normal(size=(10, width)) for _ in range(3))
    track = Track("n", path, times, np.stack([a, v, b], axis=1), "CUBICSPLINE")
    t = np.concatenate([rng.uniform(times[0] - 0.5, times[-1] + 0.5, 1000), times])
    np.testing.assert_allclose(sample(track, t), hermite_oracle(times, a, v, b, t), rtol=1e-12, atol=1e-12)


def test_sample_cubicspline_scales_tangents_by_the_segment_duration():
    # v(t) = p + c t is reproduced exactly only if the per-second tangent c is multiplied by t_d.
    p, c = np.array([1.0, -2.0, 0.5]), np.array([3.0, 0.25, -1.0])
    times = np.array([0.0, 0.5, 2.5, 6.0])
    v = p + c * times[:, None]
    tangents = np.tile(c, (4, 1))
    track = Track("n", "translation", times, np.stack([tangents, v, tangents], axis=1), "CUBICSPLINE")
    t = np.linspace(0.0, 6.0, 241)
    np.testing.assert_allclose(sample(track, t), p + c * t[:, None], rtol=1e-13, atol=1e-13)


def test_sample_cubicspline_with_zero_tangents_passes_through_values():
    rng = np.random.default_rng(31)
    times = key_times(rng, 8)
    v = rng.normal(size=(8, 3))
    zero = np.zeros_like(v)
    track = Track("n", "translation", times, np.stack([zero, v, zero], axis=1), "CUBICSPLINE")
    np.testing.assert_array_equal(sample(track, times), v)
    mid = 0.5 * (times[:-1] + times[1:])
    np.testing.assert_allclose(sample(track, mid), 0.5 * (v[:-1] + v[1:]), rtol=1e-13, atol=1e-13)
    quarter = times[:-1] + 0.25 * np.diff(times)
    smooth = 3 * 0.25**2 - 2 * 0.25**3  # the Hermite basis with zero tangents is smoothstep
    np.testing.assert_allclose(
        sample(track, quarter), v[:-1] + smooth * (v[1:] - v[:-1]), rtol=1e-13, atol=1e-13
    )


def test_sample_cubicspline_rotation_is_normalized():
    rng = np.random.default_rng(32)
    times = key_times(rng, 10)
    v = continuous_unit_keys(rng, 10)
    a, b = rng.normal(size=(10, 4)) * 0.3, rng.normal(size=(10, 4)) * 0.3
    track = Track("n", "rotation", times, np.stack([a, v, b], axis=1), "CUBICSPLINE")
    t = rng.uniform(times[0], times[-1], 1000)
    got = sample(track, t)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(got, hermite_oracle(times, a, v, b, t, rotation=True), rtol=1e-12, atol=1e-12)


# --- sample: single keys, shapes ------------------------------------------------------------------------


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP"])
@pytest.mark.parametrize(
    "path,value",
    [("translation", [1.0, 2.0, 3.0]), ("rotation", [0.0, 0.6, 0.0, 0.8]), ("weights", [0.25, 0.75])],
)
def test_sample_single_key_track_is_constant(path, value, interpolation):
    track = Track("n", path, [2.0], [value], interpolation)
    t = np.array([-5.0, 0.0, 2.0, 2.5, 100.0])
    np.testing.assert_array_equal(sample(track, t), np.tile(value, (5, 1)))
    np.testing.assert_array_equal(sample(track, 7.0), value)


def test_sample_keeps_the_shape_of_the_times():
    track = Track("n", "translation", [0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0], [1, 1, 0]])
    assert sample(track, 0.5).shape == (3,)
    assert sample(track, [[0.5, 1.5], [0.0, 3.0]]).shape == (2, 2, 3)
    np.testing.assert_array_equal(sample(track, [[0.5, 1.5]])[0, 1], [1.0, 0.5, 0.0])


# --- frame_times ----------------------------------------------------------------------------------------

FPS = [24, 29.97, 30, 60, 1000]
RANGES = [
    (0.0, 1.0),
    (1 / 30, 1.0),
    (1 / 24, 2.5),
    (1 / 30, 1 / 24),
    (0.1, 0.7),
    (1 / 3, 7 / 3),
    (0.0, 1000.0001),
    (999.9, 1000.0001),
]


@pytest.mark.parametrize("start,end", RANGES)
@pytest.mark.parametrize("fps", FPS)
def test_frame_times_grid(fps, start, end):
    t = frame_times(start, end, fps)
    assert t.dtype == np.float64
    assert t[0] == start and t[-1] == end  # exactly, bit for bit
    assert np.all(np.diff(t) > 0)
    inner = t[1:-1]
    n = np.rint(inner * fps)
    # Interior points are frame numbers divided by the rate, not accumulated steps.
    np.testing.assert_array_equal(inner, n / fps)
    if inner.size:
        assert inner[0] == n[0] / fps and inner[-1] == float(int(n[-1]) / fps)
        assert np.all(np.diff(n) == 1)
        assert (inner[0] - start) * fps >= GRID_MARGIN_FRAMES * (1 - 1e-6)
        assert (end - inner[-1]) * fps >= GRID_MARGIN_FRAMES * (1 - 1e-6)
        first, last = int(n[0]), int(n[-1])
    else:
        first, last = math.floor(start * fps) + 1, math.floor(start * fps)
    # No frame is missing: the frames just outside the interior are before start or within the margin of it.
    assert ((first - 1) / fps - start) * fps < GRID_MARGIN_FRAMES * (1 + 1e-6)
    assert (end - (last + 1) / fps) * fps < GRID_MARGIN_FRAMES * (1 + 1e-6)


def test_frame_times_drops_a_frame_within_the_margin_of_an_end():
    near = frame_times(0.0, 1.0 + 1e-4 / 30, 30)  # frame 30 lies 1e-4 frames before the end
    assert near[-1] == 1.0 + 1e-4 / 30
    assert near[-2] == 29 / 30
    assert near.size == 31
    kept = frame_times(0.0, 1.0 + 2e-3 / 30, 30)  # 2e-3 frames away: kept
    assert kept[-2] == 30 / 30 and kept.size == 32
    start_near = frame_times(1.0 / 30 - 1e-4 / 30, 0.2, 30)
    assert start_near[1] == 2 / 30


def test_frame_times_of_an_empty_range_is_the_single_time():
    np.testing.assert_array_equal(frame_times(1.5, 1.5, 30), [1.5])


@pytest.mark.parametrize("fps", [0, -30, float("nan"), float("inf")])
def test_frame_times_refuses_a_bad_rate(fps):
    with pytest.raises(ValueError, match="fps"):
        frame_times(0.0, 1.0, fps)


def test_frame_times_refuses_end_before_start():
    with pytest.raises(ValueError, match="before start"):
        frame_times(2.0, 1.0, 30)


# --- resample -------------------------------------------------------------------------------------------


LATE = Track("n", "rotation", [16000.0, 16001.0, 16002.0], [[0, 0, 0, 1], [0, 0, 0.6, 0.8], [0, 0, 0, 1]])
"""A clip late on the time line: float32 resolves 2**-10 s (0.00098) at 16000 s."""


def test_a_rate_too_high_for_float32_is_said_to_be_one():
    # Frames 0.5 ms apart: float32 stores some pairs at one time. The data is fine; the rate is not.
    with pytest.raises(interpolate.FrameRateError) as info:
        resample(LATE, 2000)
    error = info.value
    assert error.highest_fps == 1024.0 and error.params == ("fps",)
    assert 16000 <= error.time < 16000.001
    message = str(error)
    assert message.startswith("track 'n' rotation: `fps` 2000 is too high for float32, glTF's time type")
    assert "float32 resolves only 0.00098 s" in message
    assert "below 1,024 fps every frame stays apart up to the track's end (16002 s)" in message


@pytest.mark.parametrize("fps", [1000, 1023, 1024])
def test_every_rate_below_the_float32_bound_works(fps):
    out = resample(LATE, fps)
    stored = out.times.astype(np.float32)
    assert (np.diff(stored) > 0).all() and out.times[0] == 16000.0 and out.times[-1] == 16002.0


def test_a_frame_float32_puts_on_an_end_gives_way_to_the_end():
    # 1e6 is a frame and 1e6 + 0.01 the last key: 0.01 s apart in float64, one time in float32
    # (spacing 0.0625 there). The end's key stands for the frame, as for one within the grid margin.
    track = Track("n", "rotation", [999_990.0, 1_000_000.01], [[0, 0, 0, 1], [0, 0, 0.6, 0.8]])
    out = resample(track, 1)
    assert out.times[-2] == 999_999.0 and out.times[-1] == 1_000_000.01
    assert (np.diff(out.times.astype(np.float32)) > 0).all()


def test_a_step_frame_on_a_keys_float32_time_gives_way_to_the_key():
    # The key at 1e6 + 0.01 is switched to; the frame at 1e6 is the same float32 time.
    times = [999_990.0, 1_000_000.01, 1_000_005.0]
    track = Track("n", "translation", times, [[0, 0, 0], [1, 1, 1], [2, 2, 2]], "STEP")
    out = resample(track, 1)
    assert 1_000_000.01 in out.times and 1_000_000.0 not in out.times
    assert (np.diff(out.times.astype(np.float32)) > 0).all()


def test_resample_step_stays_step_with_exact_held_values():
    rng = np.random.default_rng(40)
    times = np.array([0.0, 0.3, 0.31, 1.1, 2.0])
    values = rng.normal(size=(5, 3))
    track = Track("n", "translation", times, values, "STEP")
    out = resample(track, 30)
    assert out.interpolation == "STEP"
    assert (out.node, out.path) == ("n", "translation")
    grid = frame_times(0.0, 2.0, 30).astype(np.float32).astype(np.float64)
    assert set(times) <= set(out.times), "switch times are kept"
    frames = {g for g in grid[1:-1] if np.abs(times - g).min() > 1e-6}  # 0.3 and 1.1 are keys themselves
    assert frames <= set(out.times), "and every other frame"
    expected = np.array([values[np.flatnonzero(times <= tc)[-1]] for tc in out.times])
    np.testing.assert_array_equal(out.values, expected)


def test_resample_linear_translation_samples_the_track():
    rng = np.random.default_rng(41)
    times = key_times(rng, 7, start=0.1)
    track = Track("n", "translation", times, rng.normal(size=(7, 3)))
    out = resample(track, 24)
    assert out.interpolation == "LINEAR"
    grid = frame_times(times[0], times[-1], 24)
    np.testing.assert_array_equal(out.times[[0, -1]], grid[[0, -1]])
    np.testing.assert_array_equal(out.times[1:-1], grid[1:-1].astype(np.float32).astype(np.float64))
    np.testing.assert_array_equal(out.values, sample(track, out.times))


def test_resample_cubicspline_becomes_linear():
    rng = np.random.default_rng(42)
    times = key_times(rng, 6)
    a, v, b = (rng.normal(size=(6, 3)) for _ in range(3))
    track = Track("n", "translation", times, np.stack([a, v, b], axis=1), "CUBICSPLINE")
    out = resample(track, 30)
    assert out.interpolation == "LINEAR"
    assert out.values.shape == (out.times.size, 3)
    np.testing.assert_allclose(out.values, hermite_oracle(times, a, v, b, out.times), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP", "CUBICSPLINE"])
def test_resample_rotation_comes_out_sign_continuous(interpolation):
    rng = np.random.default_rng(43)
    times = key_times(rng, 12)
    keys = continuous_unit_keys(rng, 12)
    if interpolation == "CUBICSPLINE":
        stored = np.stack([np.zeros_like(keys), keys, np.zeros_like(keys)], axis=1)
        stored[5] *= -1  # a whole key (tangents and value) of the other sign
    else:
        stored = keys.copy()
        stored[1::2] *= -1
    track = Track("n", "rotation", times, stored, interpolation)
    out = resample(track, 30)
    assert out.interpolation == ("LINEAR" if interpolation == "CUBICSPLINE" else interpolation)
    q = out.values
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) >= 0)
    assert rotation_error_deg(q, sample(track, out.times)) < 1e-12


def test_resample_clip_keeps_all_tracks():
    rng = np.random.default_rng(44)
    tracks = [
        Track("hips", "translation", key_times(rng, 4), rng.normal(size=(4, 3))),
        Track("hips", "rotation", key_times(rng, 5, start=0.5), random_quats(rng, 5), "STEP"),
        Track("arm", "scale", [0.2], [[1.0, 1.0, 1.0]]),
        Track("face", "weights", key_times(rng, 3), rng.uniform(0, 1, (3, 3, 2)), "CUBICSPLINE"),
    ]
    clip = Clip("walk", tracks)
    out = resample_clip(clip, 30)
    assert out.name == "walk"
    assert [(t.node, t.path) for t in out.tracks] == [(t.node, t.path) for t in tracks]
    for before, after in zip(tracks, out.tracks, strict=True):
        alone = resample(before, 30)
        np.testing.assert_array_equal(after.times, alone.times)
        np.testing.assert_array_equal(after.values, alone.values)
        assert after.times[0] == before.times[0] and after.times[-1] == before.times[-1]
    assert [t.interpolation for t in out.tracks] == ["LINEAR", "STEP", "LINEAR", "LINEAR"]


# --- Docstring examples ---------------------------------------------------------------------------------


def test_interpolate_docstring_examples_pass():
    result = doctest.testmod(interpolate, verbose=False)
    assert result.attempted > 0
    assert result.failed == 0, f"{result.failed} of {result.attempted} docstring examples fail (see stdout)"


# --- memory and chunks ------------------------------------------------------------------------------------


def test_resampling_a_long_track_holds_little_more_than_its_keys():
    # 40 bytes a key are the result (a time and a quaternion); sampling all times at once held 290.
    import tracemalloc

    clip = Clip("c", [Track("n", "rotation", [0.0, 500.0], [[0, 0, 0, 1], [0, 0, 0.6, 0.8]])])
    tracemalloc.start()
    try:
        out = resample_clip(clip, 1000)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert out.key_count == 500_001 and peak / out.key_count < 120


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP", "CUBICSPLINE"])
@pytest.mark.parametrize("path", ["rotation", "translation"])
def test_sampling_in_pieces_gives_what_sampling_at_once_gives(monkeypatch, interpolation, path):
    from quatconv.core import interpolate

    rng = np.random.default_rng(7)
    times = np.sort(rng.uniform(0, 10, 40))
    width = 4 if path == "rotation" else 3
    keys = rng.normal(size=(40, width))
    if path == "rotation":
        keys /= np.linalg.norm(keys, axis=1, keepdims=True)
    values = np.stack([keys * 0.1, keys, keys * 0.2], axis=1) if interpolation == "CUBICSPLINE" else keys
    if interpolation == "CUBICSPLINE" and path == "rotation":
        values[:, 1] = keys
    track = Track("n", path, times, values, interpolation)
    at = np.concatenate([[-1.0, 11.0], times, rng.uniform(-1, 11, 500)])
    whole = sample(track, at)
    monkeypatch.setattr(interpolate, "SAMPLE_CHUNK", 7)
    np.testing.assert_array_equal(sample(track, at), whole)
