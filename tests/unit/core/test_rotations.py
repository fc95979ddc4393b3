"""quatconv.core.rotations against an independent oracle (scipy.spatial.transform.Rotation), plus properties.

Quaternions are compared as rotations (q and -q are the same one): |dot| = 1 within 1e-12, and the angle of
the relative rotation (scipy's magnitude, which is accurate near 0) within a tolerance in radians.
"""

from __future__ import annotations

import doctest
import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import quatconv.core.rotations as rotations
from quatconv.core.rotations import (
    EULER_SEQUENCES,
    angle_between,
    as_axis_angle,
    as_euler,
    as_matrix,
    as_quat,
    as_rotvec,
    conjugate,
    from_axis_angle,
    from_euler,
    from_matrix,
    from_quat,
    from_rotvec,
    make_continuous,
    multiply,
    orthonormality_deviation,
    rotate_vectors,
)
from quatconv.errors import InputDataError, RotationValueError
from tests.fast_tier import examples

PROPERTY = settings(max_examples=examples(200), deadline=None, derandomize=True, database=None)

TAIT_BRYAN = [s for s in EULER_SEQUENCES if s[0].lower() != s[2].lower()]
PROPER = [s for s in EULER_SEQUENCES if s[0].lower() == s[2].lower()]
SQRT_HALF = math.sqrt(0.5)


def is_proper(seq):
    return seq[0].lower() == seq[2].lower()


def assert_same_rotation(p, q, atol=1e-12):
    """p and q (..., 4) in (x, y, z, w) describe the same rotations, sign aside."""
    p = np.asarray(p, dtype=np.float64).reshape(-1, 4)
    q = np.asarray(q, dtype=np.float64).reshape(-1, 4)
    dots = np.abs(np.einsum("ij,ij->i", p, q) / (np.linalg.norm(p, axis=1) * np.linalg.norm(q, axis=1)))
    assert np.all(np.abs(dots - 1.0) <= 1e-12), f"worst |dot| {dots.min()!r}"
    angle = (Rotation.from_quat(p).inv() * Rotation.from_quat(q)).magnitude()
    assert angle.max() <= atol, f"worst relative rotation {angle.max()!r} rad at {int(angle.argmax())}"


def wrapped(a, period):
    """a reduced to [-period/2, period/2): angle differences modulo a full turn."""
    return (np.asarray(a) + period / 2) % period - period / 2


def random_euler_angles(rng, seq, n, *, degrees, margin=1e-3):
    """Angles in the canonical ranges of as_euler, the middle one at least `margin` rad from gimbal lock."""
    a = rng.uniform(-np.pi, np.pi, (n, 3))
    if is_proper(seq):
        a[:, 1] = rng.uniform(margin, np.pi - margin, n)
    else:
        a[:, 1] = rng.uniform(-np.pi / 2 + margin, np.pi / 2 - margin, n)
    return np.degrees(a) if degrees else a


def random_quats(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def polar_rotation(m):
    """Orthogonal polar factor U V^T from the SVD, for each matrix of a stack."""
    u, _, vt = np.linalg.svd(m)
    return u @ vt


# --- The smoke test and the conj(q) v q trap of docs/conventions.md -----------------------------------------


def test_z_90_degrees_is_the_documented_quaternion():
    q = from_axis_angle([0, 0, 1], 90, degrees=True)
    np.testing.assert_allclose(q, [0, 0, 0.7071068, 0.7071068], atol=1e-7)
    np.testing.assert_allclose(from_euler("xyz", [0, 0, 90], degrees=True), q, atol=1e-15)
    np.testing.assert_allclose(from_rotvec([0, 0, np.pi / 2]), q, atol=1e-15)


def test_z_90_degrees_takes_x_to_y():
    q = from_axis_angle([0, 0, 1], 90, degrees=True)
    np.testing.assert_allclose(rotate_vectors(q, [1, 0, 0]), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(as_matrix(q) @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_conj_q_v_q_turns_the_other_way_while_q_v_conj_q_turns_x_to_y():
    q = np.array([0, 0, SQRT_HALF, SQRT_HALF])
    v = np.array([1.0, 0, 0, 0])  # the x axis as a pure quaternion (x, y, z, w)
    trap = multiply(multiply(conjugate(q), v), q)
    active = multiply(multiply(q, v), conjugate(q))
    np.testing.assert_allclose(trap, [0, -1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(active, [0, 1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(rotate_vectors(q, v[:3]), active[:3], atol=1e-15)


# --- Euler angles ---------------------------------------------------------------------------------------


def test_euler_sequences_are_the_24_scipy_names():
    assert len(EULER_SEQUENCES) == len(set(EULER_SEQUENCES)) == 24
    assert len(TAIT_BRYAN) == len(PROPER) == 12
    assert sum(s.isupper() for s in EULER_SEQUENCES) == sum(s.islower() for s in EULER_SEQUENCES) == 12
    for seq in EULER_SEQUENCES:
        Rotation.from_euler(seq, [0.1, 0.2, 0.3])  # scipy accepts every name


@pytest.mark.parametrize("degrees", [False, True], ids=["radians", "degrees"])
@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_from_euler_matches_scipy_at_random_angles(seq, degrees):
    rng = np.random.default_rng(100 + EULER_SEQUENCES.index(seq))
    angles = rng.uniform(-1, 1, (400, 3)) * (360.0 if degrees else 2 * np.pi)
    q = from_euler(seq, angles, degrees=degrees)
    assert q.shape == (400, 4)
    assert_same_rotation(q, Rotation.from_euler(seq, angles, degrees=degrees).as_quat())


def edge_angles_deg(seq, rng):
    """Gimbal-lock middles (+-90 Tait-Bryan, 0/180 proper) and +-180 on each angle, mixed with random ones."""
    middles = [0.0, 180.0, -180.0] if is_proper(seq) else [90.0, -90.0]
    rows = []
    for mid in middles:
        for first in (-180.0, 0.0, 180.0, rng.uniform(-180, 180)):
            for last in (-180.0, 0.0, 180.0, rng.uniform(-180, 180)):
                rows.append([first, mid, last])
    for idx in range(3):
        for value in (180.0, -180.0):
            a = rng.uniform(-170, 170, (5, 3))
            a[:, idx] = value
            rows.extend(a.tolist())
    return np.array(rows)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_from_euler_matches_scipy_at_gimbal_lock_and_half_turn_angles(seq):
    rng = np.random.default_rng(200 + EULER_SEQUENCES.index(seq))
    angles = edge_angles_deg(seq, rng)
    assert_same_rotation(
        from_euler(seq, angles, degrees=True), Rotation.from_euler(seq, angles, degrees=True).as_quat()
    )
    assert_same_rotation(
        from_euler(seq, np.radians(angles)), Rotation.from_euler(seq, np.radians(angles)).as_quat()
    )


@pytest.mark.parametrize("degrees", [False, True], ids=["radians", "degrees"])
@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_as_euler_matches_scipy_away_from_gimbal_lock(seq, degrees):
    rng = np.random.default_rng(300 + EULER_SEQUENCES.index(seq))
    # Random rotations (not made with from_euler) and rotations made from known angles, both signs.
    q = np.concatenate(
        [
            random_quats(rng, 300),
            Rotation.from_euler(seq, random_euler_angles(rng, seq, 300, degrees=False)).as_quat(),
        ]
    )
    q[::2] *= -1
    got = as_euler(seq, q, degrees=degrees)
    expected = Rotation.from_quat(q).as_euler(seq, degrees=degrees)
    period = 360.0 if degrees else 2 * np.pi
    tol = 1e-10 if degrees else 1e-12
    assert np.abs(wrapped(got - expected, period)).max() <= tol
    # The documented ranges: middle in [-pi/2, pi/2] (Tait-Bryan) or [0, pi] (proper), others in [-pi, pi].
    half = period / 2
    assert np.all(np.abs(got[:, [0, 2]]) <= half)
    if is_proper(seq):
        assert np.all((got[:, 1] >= 0) & (got[:, 1] <= half))
    else:
        assert np.all(np.abs(got[:, 1]) <= half / 2)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_as_euler_matches_scipy_with_half_turn_angles(seq):
    rng = np.random.default_rng(400 + EULER_SEQUENCES.index(seq))
    rows = []
    # +-180 on the first and last angle always; on the middle only where that is no gimbal lock.
    for idx in (0, 2) if is_proper(seq) else (0, 1, 2):
        for value in (180.0, -180.0):
            a = rng.uniform(-170, 170, (10, 3))
            if is_proper(seq):
                a[:, 1] = rng.uniform(5, 175, 10)
            a[:, idx] = value
            rows.extend(a.tolist())
    q = from_euler(seq, np.array(rows), degrees=True)
    got = as_euler(seq, q, degrees=True)
    expected = Rotation.from_quat(q).as_euler(seq, degrees=True)
    assert np.abs(wrapped(got - expected, 360.0)).max() <= 1e-10
    assert_same_rotation(from_euler(seq, got, degrees=True), q)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_as_euler_at_gimbal_lock_round_trips_and_sets_last_angle_to_zero(seq):
    rng = np.random.default_rng(500 + EULER_SEQUENCES.index(seq))
    middles = [0.0, np.pi] if is_proper(seq) else [np.pi / 2, -np.pi / 2]
    for mid in middles:
        angles = rng.uniform(-np.pi, np.pi, (60, 3))
        angles[:, 1] = mid
        angles[:4, 0] = [np.pi, -np.pi, 0.0, np.pi]
        angles[:4, 2] = [np.pi, -np.pi, np.pi, 0.0]
        q = from_euler(seq, angles)
        with pytest.warns(UserWarning, match="Gimbal lock"):
            Rotation.from_quat(q).as_euler(seq)  # the oracle agrees these are at gimbal lock
        got = as_euler(seq, q)
        assert np.all(got[:, 2] == 0.0), "at gimbal lock the last angle is documented to be 0"
        if is_proper(seq):
            np.testing.assert_allclose(got[:, 1], abs(mid), atol=1e-7)
        else:
            np.testing.assert_allclose(got[:, 1], mid, atol=1e-7)
        assert np.all(np.abs(got[:, 0]) <= np.pi)
        assert_same_rotation(from_euler(seq, got), q)
        deg = as_euler(seq, q, degrees=True)
        assert np.all(deg[:, 2] == 0.0)
        assert_same_rotation(from_euler(seq, deg, degrees=True), q)


@pytest.mark.parametrize("seq", ["XYZ", "xyz", "ZXZ", "yzy"])
def test_as_euler_just_outside_gimbal_epsilon_round_trips(seq):
    rng = np.random.default_rng(600)
    lock = 0.0 if is_proper(seq) else np.pi / 2
    for offset in (1e-6, 1e-4):
        angles = rng.uniform(-np.pi, np.pi, (50, 3))
        angles[:, 1] = lock + offset
        q = from_euler(seq, angles)
        got = as_euler(seq, q)
        assert_same_rotation(from_euler(seq, got), q, atol=1e-11)
        assert np.abs(wrapped(got - Rotation.from_quat(q).as_euler(seq), 2 * np.pi)).max() <= 1e-9


def test_from_euler_keeps_leading_axes():
    rng = np.random.default_rng(650)
    angles = rng.uniform(-np.pi, np.pi, (5, 7, 3))
    q = from_euler("ZXY", angles)
    assert q.shape == (5, 7, 4)
    assert_same_rotation(q, Rotation.from_euler("ZXY", angles.reshape(-1, 3)).as_quat())
    assert from_euler("xyz", [0.1, 0.2, 0.3]).shape == (4,)
    assert from_euler("xyz", np.zeros((0, 3))).shape == (0, 4)


@pytest.mark.parametrize("seq", ["xyzx", "xy", "xYz", "xxy", "abc", "xyy", ""])
def test_euler_sequence_names_are_checked(seq):
    with pytest.raises(ValueError, match="not an Euler sequence"):
        from_euler(seq, [0, 0, 0])


def test_from_euler_refuses_nan_angles_with_indices():
    angles = np.zeros((5, 3))
    angles[1, 2] = np.nan
    angles[4, 0] = np.inf
    with pytest.raises(RotationValueError) as info:
        from_euler("xyz", angles)
    assert info.value.indices == [1, 4]
    assert isinstance(info.value, InputDataError)


# --- Matrices -------------------------------------------------------------------------------------------


def test_as_matrix_matches_scipy():
    rng = np.random.default_rng(700)
    q = random_quats(rng, 500)
    np.testing.assert_allclose(as_matrix(q), Rotation.from_quat(q).as_matrix(), atol=1e-15)
    np.testing.assert_allclose(as_matrix(-q), Rotation.from_quat(q).as_matrix(), atol=1e-15)


def test_from_matrix_matches_scipy_on_exact_rotations():
    rng = np.random.default_rng(701)
    r = Rotation.from_quat(random_quats(rng, 500))
    q = from_matrix(r.as_matrix())
    assert_same_rotation(q, r.as_quat())
    np.testing.assert_allclose(as_matrix(q), r.as_matrix(), atol=1e-15)


def test_from_matrix_with_float32_noise_gives_the_polar_factor():
    rng = np.random.default_rng(702)
    r = Rotation.from_quat(random_quats(rng, 500))
    m = r.as_matrix().astype(np.float32).astype(np.float64)
    q, deviation = from_matrix(m, return_deviation=True)
    assert 0 < deviation.max() < 1e-6
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    assert_same_rotation(q, Rotation.from_matrix(polar_rotation(m)).as_quat())
    np.testing.assert_allclose(as_matrix(q), polar_rotation(m), atol=1e-14)
    assert_same_rotation(q, Rotation.from_matrix(m).as_quat(), atol=1e-6)
    assert_same_rotation(q, r.as_quat(), atol=1e-6)


def test_from_matrix_with_gaussian_noise_gives_the_polar_factor():
    rng = np.random.default_rng(703)
    r = Rotation.from_quat(random_quats(rng, 300))
    m = r.as_matrix() + rng.normal(0.0, 1e-4, (300, 3, 3))
    q, deviation = from_matrix(m, return_deviation=True)
    assert 1e-5 < deviation.max() < 1e-3  # noisy, but inside the default tolerance
    polar = polar_rotation(m)
    assert np.all(np.linalg.det(polar) > 0)
    np.testing.assert_allclose(as_matrix(q), polar, atol=1e-14)
    assert_same_rotation(q, Rotation.from_matrix(polar).as_quat())
    # The noise moved the rotation measurably, so the polar factor, not the noiseless matrix, is the answer.
    assert (r.inv() * Rotation.from_quat(q)).magnitude().max() > 1e-6


@pytest.mark.parametrize("axis", [0, 1, 2], ids=["x", "y", "z"])
def test_from_matrix_half_turn_about_a_coordinate_axis(axis):
    m = -np.eye(3)
    m[axis, axis] = 1.0
    q = from_matrix(m)
    expected = np.zeros(4)
    expected[axis] = 1.0
    assert_same_rotation(q, expected)
    np.testing.assert_allclose(np.abs(q), expected, atol=1e-15)


def test_from_matrix_half_turns_about_random_axes():
    rng = np.random.default_rng(704)
    axes = rng.normal(size=(500, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    for angle in (np.pi, np.pi - 1e-7):
        r = Rotation.from_rotvec(angle * axes)
        q = from_matrix(r.as_matrix())
        assert_same_rotation(q, r.as_quat())
        np.testing.assert_allclose(as_matrix(q), r.as_matrix(), atol=1e-14)


def test_from_matrix_refuses_a_reflection_and_names_its_index():
    m = np.repeat(np.eye(3)[None], 6, axis=0)
    m[4] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(RotationValueError, match="reflection") as info:
        from_matrix(m)
    assert info.value.indices == [4]
    assert str(info.value).startswith("element 4: ")
    # Indices are flattened over the leading axes.
    stack = np.repeat(np.eye(3)[None], 6, axis=0).reshape(2, 3, 3, 3)
    stack[1, 2] = -np.eye(3)
    stack[0, 1] = Rotation.from_rotvec([0.3, 0.2, 0.1]).as_matrix() @ np.diag([-1.0, 1.0, 1.0])
    with pytest.raises(RotationValueError) as info:
        from_matrix(stack)
    assert info.value.indices == [1, 5]


def test_from_matrix_refuses_a_scaled_matrix():
    m = np.repeat(np.eye(3)[None], 3, axis=0)
    m[2] = np.diag([1.0, 1.0, 1.1])
    with pytest.raises(RotationValueError, match="not orthonormal") as info:
        from_matrix(m)
    assert info.value.indices == [2]


def test_from_matrix_refuses_a_rank_2_matrix():
    with pytest.raises(RotationValueError, match="degenerate") as info:
        from_matrix([np.eye(3), np.diag([1.0, 1.0, 0.0])])
    assert info.value.indices == [1]
    rotated = Rotation.from_rotvec([0.4, -0.2, 1.0]).as_matrix() @ np.diag([1.0, 0.0, 1.0])
    with pytest.raises(RotationValueError):
        from_matrix(rotated)


def test_from_matrix_refuses_nan_elements():
    m = np.repeat(np.eye(3)[None], 3, axis=0)
    m[1, 0, 2] = np.nan
    with pytest.raises(RotationValueError) as info:
        from_matrix(m)
    assert info.value.indices == [1]


def test_from_matrix_tolerance_option_is_respected():
    stretched = np.diag([1.0, 1.0, 1.0004])  # deviation 8.0016e-4
    assert_same_rotation(from_matrix(stretched), [0, 0, 0, 1])
    with pytest.raises(RotationValueError, match=r"tolerance 0\.0001"):
        from_matrix(stretched, tolerance=1e-4)
    scaled = np.diag([1.0, 1.0, 1.1])  # deviation 0.21
    with pytest.raises(RotationValueError):
        from_matrix(scaled)
    assert_same_rotation(from_matrix(scaled, tolerance=0.25), [0, 0, 0, 1])
    sheared = Rotation.from_rotvec([0.2, 0.5, -0.4]).as_matrix() @ np.array(
        [[1, 0.3, 0], [0, 1, 0], [0, 0, 1]]
    )
    q = from_matrix(sheared, tolerance=0.5)
    np.testing.assert_allclose(as_matrix(q), polar_rotation(sheared), atol=1e-13)


def test_from_matrix_return_deviation_is_the_worst_element_of_gram_minus_identity():
    rng = np.random.default_rng(705)
    m = Rotation.from_quat(random_quats(rng, 50)).as_matrix() + rng.normal(0, 1e-4, (50, 3, 3))
    q, deviation = from_matrix(m, return_deviation=True)
    expected = np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)).max(axis=(-2, -1))
    assert deviation.shape == (50,)
    np.testing.assert_allclose(deviation, expected, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(orthonormality_deviation(m), expected, rtol=1e-12, atol=1e-18)
    q_only = from_matrix(m)
    np.testing.assert_array_equal(q_only, q)


# --- Axis-angle and rotation vectors --------------------------------------------------------------------


@pytest.mark.parametrize("degrees", [False, True], ids=["radians", "degrees"])
def test_from_axis_angle_matches_scipy(degrees):
    rng = np.random.default_rng(800)
    axes = rng.normal(size=(300, 3)) * rng.uniform(0.01, 10, (300, 1))  # not unit: must be normalized
    angles = rng.uniform(-2 * np.pi, 2 * np.pi, 300)
    unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    expected = Rotation.from_rotvec(unit * angles[:, None]).as_quat()
    given_angles = np.degrees(angles) if degrees else angles
    assert_same_rotation(from_axis_angle(axes, given_angles, degrees=degrees), expected)


def test_from_axis_angle_normalizes_the_axis():
    rng = np.random.default_rng(801)
    unit = rng.normal(size=(20, 3))
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    angles = rng.uniform(-3, 3, 20)
    np.testing.assert_allclose(from_axis_angle(7.5 * unit, angles), from_axis_angle(unit, angles), atol=1e-15)
    np.testing.assert_allclose(
        from_axis_angle([0, 0, 2], np.pi / 2), [0, 0, SQRT_HALF, SQRT_HALF], atol=1e-15
    )


def test_zero_angle_is_the_identity_with_a_zero_axis_or_any_axis():
    axes = [[0, 0, 0], [1, 2, 3], [0, 0, -5], [0, 0, 0]]
    q = from_axis_angle(axes, [0.0, 0.0, 0.0, -0.0])
    np.testing.assert_array_equal(np.abs(q), np.tile([0, 0, 0, 1.0], (4, 1)))
    np.testing.assert_array_equal(from_axis_angle([0, 0, 0], 0, degrees=True), [0, 0, 0, 1.0])


def test_zero_axis_with_a_nonzero_angle_is_refused_with_indices():
    with pytest.raises(RotationValueError, match="axis is zero") as info:
        from_axis_angle([[1, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]], [1.0, 0.5, 0.0, 30.0], degrees=True)
    assert info.value.indices == [1, 3]


def test_as_axis_angle_gives_unit_axes_and_angles_in_0_pi():
    rng = np.random.default_rng(802)
    q = random_quats(rng, 400)
    axis, angle = as_axis_angle(q)
    np.testing.assert_allclose(np.linalg.norm(axis, axis=1), 1.0, atol=1e-15)
    assert np.all((angle >= 0) & (angle <= np.pi))
    np.testing.assert_allclose(angle, Rotation.from_quat(q).magnitude(), atol=1e-14)
    assert_same_rotation(from_axis_angle(axis, angle), q)
    _, degrees = as_axis_angle(q, degrees=True)
    np.testing.assert_allclose(degrees, np.degrees(angle), rtol=1e-15)
    axis, angle = as_axis_angle([0, 0, 0, -1])
    np.testing.assert_array_equal(axis, [1, 0, 0])
    assert angle == 0


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-9, 1e-5, 0.99e-4, 1.01e-4, 1e-3, 1.0, 3.0])
def test_from_rotvec_and_as_rotvec_match_scipy_including_tiny_angles(angle):
    rng = np.random.default_rng(803)
    axes = rng.normal(size=(200, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    r = axes * angle
    q = from_rotvec(r)
    expected = Rotation.from_rotvec(r).as_quat()
    np.testing.assert_allclose(q, expected, rtol=1e-12, atol=1e-15 * angle)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    back = as_rotvec(q)
    np.testing.assert_allclose(back, Rotation.from_quat(q).as_rotvec(), rtol=1e-12, atol=1e-15 * angle)
    np.testing.assert_allclose(back, r, rtol=1e-12, atol=1e-15 * angle)


def test_rotvec_of_angle_pi():
    rng = np.random.default_rng(804)
    axes = rng.normal(size=(100, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    q = from_rotvec(np.pi * axes)
    assert_same_rotation(q, Rotation.from_rotvec(np.pi * axes).as_quat())
    np.testing.assert_allclose(np.abs(q[:, 3]), 0.0, atol=1e-15)
    back = as_rotvec(q)
    np.testing.assert_allclose(np.linalg.norm(back, axis=1), np.pi, rtol=1e-15)
    assert_same_rotation(from_rotvec(back), q)


def test_rotvec_in_degrees_matches_scipy():
    rng = np.random.default_rng(805)
    r = rng.uniform(-200, 200, (200, 3))
    q = from_rotvec(r, degrees=True)
    assert_same_rotation(q, Rotation.from_rotvec(r, degrees=True).as_quat())
    np.testing.assert_allclose(
        as_rotvec(q, degrees=True), Rotation.from_quat(q).as_rotvec(degrees=True), atol=1e-12
    )


# --- Quaternions in and out -----------------------------------------------------------------------------


def test_from_quat_scalar_first_matches_scipy():
    rng = np.random.default_rng(900)
    wxyz = rng.normal(size=(100, 4))
    expected = Rotation.from_quat(wxyz, scalar_first=True).as_quat()
    np.testing.assert_allclose(from_quat(wxyz, scalar_first=True), expected, atol=1e-15)
    np.testing.assert_array_equal(from_quat([1, 0, 0, 0], scalar_first=True), [0, 0, 0, 1.0])
    q = random_quats(rng, 10)
    np.testing.assert_allclose(
        as_quat(q, scalar_first=True), Rotation.from_quat(q).as_quat(scalar_first=True)
    )
    np.testing.assert_allclose(from_quat(as_quat(q, scalar_first=True), scalar_first=True), q, atol=1e-15)


def test_from_quat_normalizes_on_the_way_in():
    rng = np.random.default_rng(901)
    q = random_quats(rng, 100)
    scales = rng.uniform(1e-6, 1e6, (100, 1))
    np.testing.assert_allclose(from_quat(q * scales), q, atol=2e-16 * 4)
    slightly_off = np.round(q, 4)  # as read from a 4-decimal CSV
    np.testing.assert_allclose(
        from_quat(slightly_off), Rotation.from_quat(slightly_off).as_quat(), atol=1e-15
    )


@pytest.mark.parametrize("bad", [[0.0, 0.0, 0.0, 0.0], [np.nan, 0.0, 0.0, 1.0], [0.0, np.inf, 0.0, 1.0]])
def test_from_quat_refuses_zero_and_nan_quaternions_with_indices(bad):
    q = np.tile([0.0, 0.0, 0.0, 1.0], (6, 1))
    q[2] = bad
    q[5] = bad
    with pytest.raises(RotationValueError) as info:
        from_quat(q)
    assert info.value.indices == [2, 5]
    assert str(info.value).startswith("element 2: ")
    with pytest.raises(RotationValueError):
        from_quat(np.roll(q, 1, axis=-1), scalar_first=True)


def test_from_quat_normalizes_huge_components_instead_of_returning_zero():
    """Lengths above ~1e154 overflow a plain sum of squares; from_quat([1e200, 0, 0, 0]) is still [1, 0, 0, 0]."""
    try:
        q = from_quat([1e200, 0.0, 0.0, 0.0])
    except RotationValueError:
        return
    np.testing.assert_allclose(q, [1.0, 0.0, 0.0, 0.0], atol=1e-15)


# --- Operations -----------------------------------------------------------------------------------------


def test_multiply_matches_scipy_composition():
    rng = np.random.default_rng(1000)
    p, q = random_quats(rng, 300), random_quats(rng, 300)
    expected = (Rotation.from_quat(p) * Rotation.from_quat(q)).as_quat()
    assert_same_rotation(multiply(p, q), expected)
    # q first, then p: applying the product equals applying q and then p.
    v = rng.normal(size=(300, 3))
    np.testing.assert_allclose(
        rotate_vectors(multiply(p, q), v), rotate_vectors(p, rotate_vectors(q, v)), atol=1e-13
    )
    np.testing.assert_allclose(np.linalg.norm(multiply(p, q), axis=1), 1.0, atol=1e-15)


def test_conjugate_is_the_inverse():
    rng = np.random.default_rng(1001)
    q = random_quats(rng, 100)
    c = conjugate(q)
    np.testing.assert_array_equal(c[:, :3], -q[:, :3])
    np.testing.assert_array_equal(c[:, 3], q[:, 3])
    assert_same_rotation(c, Rotation.from_quat(q).inv().as_quat())
    assert_same_rotation(multiply(q, c), np.tile([0, 0, 0, 1.0], (100, 1)))
    q_before = q.copy()
    conjugate(q)
    np.testing.assert_array_equal(q, q_before)  # the input is not modified


def test_rotate_vectors_matches_scipy_apply():
    rng = np.random.default_rng(1002)
    q = random_quats(rng, 300)
    v = rng.normal(size=(300, 3)) * 10
    np.testing.assert_allclose(rotate_vectors(q, v), Rotation.from_quat(q).apply(v), atol=1e-13)
    np.testing.assert_allclose(rotate_vectors(-q, v), Rotation.from_quat(q).apply(v), atol=1e-13)
    # One vector, many rotations (broadcast).
    np.testing.assert_allclose(
        rotate_vectors(q, [1, 2, 3]), Rotation.from_quat(q).apply([1, 2, 3]), atol=1e-13
    )


def test_angle_between_matches_scipy_magnitude_of_the_relative_rotation():
    rng = np.random.default_rng(1003)
    p = random_quats(rng, 300)
    q = random_quats(rng, 300)
    tiny = (Rotation.from_quat(p[:50]) * Rotation.from_rotvec(rng.normal(size=(50, 3)) * 1e-9)).as_quat()
    near_half_turn = (Rotation.from_quat(p[:50]) * Rotation.from_rotvec([np.pi - 1e-8, 0, 0])).as_quat()
    others = np.concatenate([q, tiny, near_half_turn])
    base = np.concatenate([p, p[:50], p[:50]])
    expected = (Rotation.from_quat(base).inv() * Rotation.from_quat(others)).magnitude()
    got = angle_between(base, others)
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-15)
    np.testing.assert_allclose(angle_between(base, -others), expected, rtol=1e-7, atol=1e-15)
    np.testing.assert_allclose(angle_between(base, others, degrees=True), np.degrees(got), rtol=1e-15)
    assert np.all((got >= 0) & (got <= np.pi))


def test_make_continuous_gives_nonnegative_consecutive_dots_and_the_same_rotations():
    rng = np.random.default_rng(1004)
    steps = Rotation.from_rotvec(rng.normal(size=(400, 3)) * 0.2)
    q = np.empty((400, 4))
    current = Rotation.identity()
    for i in range(400):
        current = steps[i] * current
        q[i] = current.as_quat()
    signs = rng.choice([-1.0, 1.0], size=400)
    flipped = q * signs[:, None]
    assert np.any(np.einsum("ij,ij->i", flipped[1:], flipped[:-1]) < 0)  # the test data does flip
    out = make_continuous(flipped)
    assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) >= 0)
    np.testing.assert_array_equal(out[0], flipped[0])
    assert np.all(np.all(out == flipped, axis=1) | np.all(out == -flipped, axis=1))  # only signs change
    assert_same_rotation(out, flipped)
    flipped_before = flipped.copy()
    make_continuous(flipped)
    np.testing.assert_array_equal(flipped, flipped_before)  # the input is not modified


def test_make_continuous_in_place_gives_the_same_result():
    rng = np.random.default_rng(1005)
    q = random_quats(rng, 50)
    expected = make_continuous(q)
    assert not np.array_equal(expected, q)  # random 4-vectors do flip
    out = make_continuous(q, copy=False)
    np.testing.assert_array_equal(out, expected)
    np.testing.assert_array_equal(q, expected)  # fixed in place


@pytest.mark.parametrize("flips", [1, 2, 3, 15, 16, 40])
def test_make_continuous_with_few_or_many_flips_matches_a_key_by_key_loop(flips):
    # Up to 1/64 of the keys flip: the runs are negated as slices; more: the cumulative sum. Both must be
    # what a plain loop over the keys gives.
    rng = np.random.default_rng(flips)
    q = np.abs(random_quats(rng, 1024))  # consecutive dots > 0
    for at in rng.choice(np.arange(1, 1024), size=flips, replace=False):
        q[at:] *= -1.0
    expected = q.copy()
    for i in range(1, len(expected)):
        if expected[i] @ expected[i - 1] < 0:
            expected[i] *= -1.0
    np.testing.assert_array_equal(make_continuous(q), expected)


# --- Properties -----------------------------------------------------------------------------------------

angle_values = st.floats(-4 * np.pi, 4 * np.pi, allow_nan=False)
components = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def unit_quaternions(draw):
    """Unit quaternions of either sign, from scipy (not from the code under test)."""
    rotvec = draw(st.tuples(*[st.floats(-np.pi, np.pi, allow_nan=False)] * 3))
    q = Rotation.from_rotvec(rotvec).as_quat()
    return -q if draw(st.booleans()) else q


@st.composite
def euler_away_from_lock(draw):
    seq = draw(st.sampled_from(EULER_SEQUENCES))
    first = draw(st.floats(-np.pi, np.pi))
    last = draw(st.floats(-np.pi, np.pi))
    if is_proper(seq):
        middle = draw(st.floats(1e-3, np.pi - 1e-3))
    else:
        middle = draw(st.floats(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3))
    return seq, np.array([first, middle, last])


@PROPERTY
@given(seq=st.sampled_from(EULER_SEQUENCES), angles=st.tuples(angle_values, angle_values, angle_values))
def test_property_from_euler_is_unit(seq, angles):
    q = from_euler(seq, angles)
    assert abs(np.linalg.norm(q) - 1.0) <= 1e-15
    assert_same_rotation(q, Rotation.from_euler(seq, angles).as_quat())


@PROPERTY
@given(q=unit_quaternions(), noise=st.floats(0.0, 1e-4))
def test_property_from_matrix_is_unit(q, noise):
    m = Rotation.from_quat(q).as_matrix() + noise * np.array([[1, -2, 0.5], [0.3, 1, -1], [2, 0, -0.7]])
    assume(orthonormality_deviation(m) <= rotations.MATRIX_TOLERANCE)
    out = from_matrix(m)
    assert abs(np.linalg.norm(out) - 1.0) <= 1e-15


@PROPERTY
@given(r=st.tuples(angle_values, angle_values, angle_values))
def test_property_from_rotvec_is_unit(r):
    assert abs(np.linalg.norm(from_rotvec(r)) - 1.0) <= 1e-15


@PROPERTY
@given(axis=st.tuples(components, components, components), angle=angle_values)
def test_property_from_axis_angle_is_unit(axis, angle):
    assume(np.linalg.norm(axis) > 1e-6)
    assert abs(np.linalg.norm(from_axis_angle(axis, angle)) - 1.0) <= 1e-15


@PROPERTY
@given(q=st.tuples(components, components, components, components), scalar_first=st.booleans())
def test_property_from_quat_is_unit(q, scalar_first):
    assume(np.linalg.norm(q) > 1e-6)
    out = from_quat(q, scalar_first=scalar_first)
    assert abs(np.linalg.norm(out) - 1.0) <= 1e-15


@PROPERTY
@given(case=euler_away_from_lock(), degrees=st.booleans())
def test_property_euler_round_trip_away_from_gimbal_lock(case, degrees):
    seq, angles = case
    given_angles = np.degrees(angles) if degrees else angles
    q = from_euler(seq, given_angles, degrees=degrees)
    back = as_euler(seq, q, degrees=degrees)
    period = 360.0 if degrees else 2 * np.pi
    tolerance = 1e-7 if degrees else 1e-9
    assert np.abs(wrapped(back - given_angles, period)).max() <= tolerance
    assert_same_rotation(from_euler(seq, back, degrees=degrees), q)


@PROPERTY
@given(q=unit_quaternions())
def test_property_matrix_round_trip(q):
    assert_same_rotation(from_matrix(as_matrix(q)), q)
    np.testing.assert_allclose(as_matrix(from_matrix(as_matrix(q))), as_matrix(q), atol=1e-14)


@PROPERTY
@given(r=st.tuples(*[st.floats(-1.8, 1.8)] * 3))
def test_property_rotvec_round_trip(r):
    assume(np.linalg.norm(r) < np.pi - 1e-6)
    np.testing.assert_allclose(as_rotvec(from_rotvec(r)), r, rtol=1e-12, atol=1e-15)


@PROPERTY
@given(axis=st.tuples(components, components, components), angle=st.floats(1e-6, np.pi - 1e-6))
def test_property_axis_angle_round_trip(axis, angle):
    norm = np.linalg.norm(axis)
    assume(norm > 1e-3)
    out_axis, out_angle = as_axis_angle(from_axis_angle(axis, angle))
    np.testing.assert_allclose(out_angle, angle, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out_axis, np.asarray(axis) / norm, atol=1e-9)


@PROPERTY
@given(
    seq=st.sampled_from(EULER_SEQUENCES),
    start=st.tuples(angle_values, angle_values, angle_values),
    rate=st.tuples(*[st.floats(-3.0, 3.0)] * 3),
)
def test_property_make_continuous_after_from_euler_of_a_smooth_sequence(seq, start, rate):
    steps = 200
    dt = 0.05
    # Turns of up to 3 rad/s per angle over 10 s: several full turns, so raw signs flip along the way.
    angles = np.asarray(start) + np.arange(steps)[:, None] * dt * np.asarray(rate)
    raw = from_euler(seq, angles)
    q = make_continuous(raw)
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    assert np.all(dots >= 0)
    # Each step turns by at most the sum of the three angle steps, so |dot| >= cos(that / 2).
    bound = math.cos(0.5 * dt * float(np.abs(rate).sum()))
    assert np.all(dots >= bound - 1e-12)
    assert_same_rotation(q, raw)


# --- Docstring examples ---------------------------------------------------------------------------------


def test_rotations_docstring_examples_pass():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = doctest.testmod(rotations, verbose=False)
    assert result.attempted > 0
    assert result.failed == 0, f"{result.failed} of {result.attempted} docstring examples fail (see stdout)"
