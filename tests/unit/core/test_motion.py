"""quatconv.core.motion: unwrapping wrapped angles, the step bound, densify (with its refine loop), large_steps.

The oracle for rotations is scipy.spatial.transform.Rotation; unwrapping is checked against hand-written
expectations and numpy's unwrap on the columns that should change.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import quatconv.core.motion as motion
from quatconv.core.motion import (
    MAX_REFINE_ROUNDS,
    MAX_STEP_DEGREES,
    densify,
    large_steps,
    step_bound_deg,
    unwrap,
    wrapped_columns,
)
from quatconv.core.rotations import from_euler, from_rotvec

TAIT_BRYAN = ["xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


def euler_deg(seq: str):
    return lambda a: from_euler(seq, a, degrees=True)


def scipy_steps_deg(quats: np.ndarray) -> np.ndarray:
    """Rotation angle between consecutive quaternions (x, y, z, w), by scipy."""
    r = Rotation.from_quat(quats)
    return np.degrees((r[:-1].inv() * r[1:]).magnitude())


def test_doctests():
    result = doctest.testmod(motion, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 4
    assert result.failed == 0


def test_default_max_step_is_90_degrees():
    assert MAX_STEP_DEGREES == 90.0


# --- wrapped_columns and unwrap -----------------------------------------------------------------------------


def test_wrapped_columns_finds_only_the_wrapped_column():
    angles = np.array(
        [
            [170.0, 10.0, 0.0],
            [179.0, 20.0, 270.0],
            [-179.0, 30.0, 540.0],
            [-170.0, 40.0, 600.0],
        ]
    )
    # Column 2 jumps by more than 180 but has values outside [-180, 180]: a DCC curve, not wrapped.
    assert wrapped_columns(angles, 180.0) == [0]


def test_wrapped_columns_boundaries():
    # Exactly +-180 counts as inside; a jump of exactly half a turn is not a wrap.
    assert wrapped_columns(np.array([[180.0], [-179.0]]), 180.0) == [0]
    assert wrapped_columns(np.array([[90.0], [-90.0]]), 180.0) == []
    assert wrapped_columns(np.array([[90.0], [-90.0001]]), 180.0) == [0]
    assert wrapped_columns(np.array([[180.5], [-179.0]]), 180.0) == []
    assert wrapped_columns(np.array([[179.0]]), 180.0) == []


def test_wrapped_columns_in_radians():
    yaw = np.radians([[170.0], [179.0], [-179.0], [-170.0]])
    assert wrapped_columns(yaw, math.pi) == [0]
    # The same numbers read with a degree half-turn are small steps: nothing wrapped.
    assert wrapped_columns(yaw, 180.0) == []
    # pi itself, written with a few digits, is still inside [-pi, pi].
    assert wrapped_columns(np.array([[3.14159265359], [-3.0]]), math.pi) == [0]


def test_unwrap_auto_takes_the_short_way():
    yaw = np.array([[170.0], [179.0], [-179.0], [-170.0]])
    out, columns = unwrap(yaw, 180.0)
    assert columns == [0]
    assert out.ravel().tolist() == [170.0, 179.0, 181.0, 190.0]
    # The input is not changed in place.
    assert yaw.ravel().tolist() == [170.0, 179.0, -179.0, -170.0]


def test_unwrap_auto_radians():
    yaw = np.radians([[170.0], [179.0], [-179.0], [-170.0]])
    out, columns = unwrap(yaw, math.pi)
    assert columns == [0]
    np.testing.assert_allclose(np.degrees(out.ravel()), [170, 179, 181, 190], atol=1e-9)


def test_unwrap_auto_keeps_curves_beyond_half_a_turn():
    curve = np.array([[0.0], [270.0], [540.0]])
    out, columns = unwrap(curve, 180.0)
    assert columns == []
    assert out.ravel().tolist() == [0.0, 270.0, 540.0]


def test_unwrap_only_changes_the_wrapped_columns():
    angles = np.array([[10.0, 170.0, 0.0], [20.0, -170.0, 300.0], [30.0, 175.0, 600.0]])
    out, columns = unwrap(angles, 180.0)
    assert columns == [1]
    np.testing.assert_array_equal(out[:, [0, 2]], angles[:, [0, 2]])
    np.testing.assert_array_equal(out[:, 1], [170.0, 190.0, 175.0])


def test_unwrap_always_and_never():
    curve = np.array([[0.0], [270.0], [540.0]])
    always, columns = unwrap(curve, 180.0, "always")
    assert columns == [0]
    np.testing.assert_allclose(always.ravel(), np.unwrap(curve.ravel(), period=360.0))
    assert always.ravel().tolist() == [0.0, -90.0, -180.0]
    yaw = np.array([[170.0], [179.0], [-179.0], [-170.0]])
    never, columns = unwrap(yaw, 180.0, "never")
    assert columns == []
    np.testing.assert_array_equal(never, yaw)


def test_unwrap_one_row_and_unknown_mode():
    one = np.array([[179.0, -179.0, 0.0]])
    out, columns = unwrap(one, 180.0, "always")
    assert columns == [] and out.tolist() == one.tolist()
    with pytest.raises(ValueError, match="auto, always, never"):
        unwrap(one, 180.0, "sometimes")


def test_unwrapped_angles_are_the_same_rotations():
    rng = np.random.default_rng(7)
    angles = rng.uniform(-180, 180, size=(50, 3))
    out, columns = unwrap(angles, 180.0, "always")
    assert columns == [0, 1, 2]
    assert (np.abs(np.diff(out, axis=0)) <= 180.0 + 1e-9).all()
    # Unwrapping adds whole turns: the rotations stay the same.
    rel = Rotation.from_euler("xyz", angles, degrees=True).inv() * Rotation.from_euler(
        "xyz", out, degrees=True
    )
    assert np.degrees(rel.magnitude()).max() < 1e-9


# --- step_bound_deg ---------------------------------------------------------------------------------------


def test_step_bound_euler_is_the_sum_of_angle_changes():
    params = np.array([[0.0, 0.0, 0.0], [10.0, -20.0, 30.0], [10.0, -20.0, 750.0]])
    np.testing.assert_allclose(step_bound_deg(params, "euler", True), [60.0, 720.0])
    np.testing.assert_allclose(step_bound_deg(np.radians(params), "euler", False), [60.0, 720.0])
    np.testing.assert_allclose(step_bound_deg(params, "euler-sequence", True), [60.0, 720.0])


def test_step_bound_rotvec_is_the_length_of_the_change():
    params = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [3.0, 4.0, 12.0]])
    np.testing.assert_allclose(step_bound_deg(params, "rotvec", True), [5.0, 12.0])
    np.testing.assert_allclose(step_bound_deg(params, "rotvec", False), np.degrees([5.0, 12.0]))


def test_step_bound_axis_angle():
    # Same axis: the angle change. Axis swing: plus twice the larger angle (radians) times the chord.
    params = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 2.0, 270.0], [0.0, 1.0, 0.0, 270.0]])
    bound = step_bound_deg(params, "axis-angle", True)
    assert bound[0] == pytest.approx(270.0)
    assert bound[1] == pytest.approx(2 * 270.0 * math.sqrt(2))


def test_step_bound_axis_angle_in_radians_is_still_degrees():
    # The same keys with the angle in radians must give the same bound in degrees.
    params = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 2.0, 1.5 * math.pi], [0.0, 1.0, 0.0, 1.5 * math.pi]])
    np.testing.assert_allclose(step_bound_deg(params, "axis-angle", False), [270.0, 2 * 270.0 * math.sqrt(2)])


@pytest.mark.parametrize("seq", TAIT_BRYAN)
def test_step_bound_euler_bounds_the_rotation_of_every_sub_step(seq):
    # Along the linear interpolation between two keys, no sub-step turns more than its share of the bound.
    rng = np.random.default_rng(sum(map(ord, seq)))
    a, b = rng.uniform(-400, 400, size=(2, 3))
    bound = step_bound_deg(np.array([a, b]), "euler", True)[0]
    u = np.linspace(0, 1, 201)[:, None]
    path = Rotation.from_euler(seq, a + (b - a) * u, degrees=True)
    steps = np.degrees((path[:-1].inv() * path[1:]).magnitude())
    assert steps.max() <= bound / 200 * (1 + 1e-6)
    assert np.degrees((path[0].inv() * path[-1]).magnitude()) <= bound + 1e-9


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-20, 20, allow_nan=False), min_size=6, max_size=6),
)
def test_step_bound_rotvec_bounds_the_rotation(values):
    params = np.array(values).reshape(2, 3)
    bound = step_bound_deg(params, "rotvec", False)[0]
    actual = np.degrees((Rotation.from_rotvec(params[0]).inv() * Rotation.from_rotvec(params[1])).magnitude())
    assert actual <= bound + 1e-7


@pytest.mark.parametrize("degrees", [True, False])
def test_step_bound_axis_angle_bounds_the_rotation(degrees):
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(200, 3))
    angles = rng.uniform(-360, 360, size=(200, 1))
    params = np.hstack([axes, angles if degrees else np.radians(angles)])
    bound = step_bound_deg(params, "axis-angle", degrees)
    unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    r = Rotation.from_rotvec(unit * np.radians(angles))
    actual = np.degrees((r[:-1].inv() * r[1:]).magnitude())
    assert (actual <= bound + 1e-7).all()


# --- densify ----------------------------------------------------------------------------------------------


def test_densify_720_about_z():
    times = np.array([0.0, 2.0])
    params = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 720.0]])
    t, p, q, n = densify(times, params, euler_deg("xyz"), step_bound_deg(params, "euler", True), 90.0)
    assert n == 7 and t.size == 9
    np.testing.assert_allclose(t, np.linspace(0, 2, 9))
    np.testing.assert_allclose(p[:, 2], np.arange(0, 721, 90))
    np.testing.assert_allclose(q, from_euler("xyz", p, degrees=True))
    assert scipy_steps_deg(q).max() == pytest.approx(90.0)


@pytest.mark.parametrize(
    ("total", "max_step", "inserted"), [(270, 90, 2), (270, 30, 8), (720, 30, 23), (100, 90, 1)]
)
def test_densify_parts_are_ceil_of_bound_over_max_step(total, max_step, inserted):
    times = np.array([0.0, 2.0])
    params = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, float(total)]])
    t, p, q, n = densify(times, params, euler_deg("ZYX"), step_bound_deg(params, "euler", True), max_step)
    assert n == inserted and t.size == inserted + 2
    assert (np.diff(t) > 0).all()
    assert scipy_steps_deg(q).max() <= max_step + 1e-9
    # Equal steps in time and parameters.
    np.testing.assert_allclose(np.diff(t), 2.0 / (inserted + 1))
    np.testing.assert_allclose(np.diff(p[:, 2]), total / (inserted + 1))


def test_densify_keeps_original_keys_exactly_and_splits_only_large_segments():
    times = np.array([0.1, 0.7, 1.3, 5.0])
    params = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 13.0], [1.0, 2.0, 313.0], [1.0, 2.0, 320.0]])
    bound = step_bound_deg(params, "euler", True)
    t, p, q, n = densify(times, params, euler_deg("XYZ"), bound, 90.0)
    assert n == 3
    # Every source key is still there, bit for bit, in order.
    positions = np.searchsorted(t, times)
    np.testing.assert_array_equal(t[positions], times)
    np.testing.assert_array_equal(p[positions], params)
    assert positions.tolist() == [0, 1, 5, 6]
    assert scipy_steps_deg(q).max() <= 90.0 + 1e-9


def test_densify_does_nothing_when_off_or_within_the_limit():
    times = np.array([0.0, 1.0, 2.0])
    params = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 720.0], [0.0, 0.0, 730.0]])
    bound = step_bound_deg(params, "euler", True)
    t, p, q, n = densify(times, params, euler_deg("xyz"), bound, 0.0)
    assert n == 0 and t is times and p is params
    np.testing.assert_allclose(q, from_euler("xyz", params, degrees=True))
    small = params / 100
    t, p, q, n = densify(times, small, euler_deg("xyz"), step_bound_deg(small, "euler", True), 90.0)
    assert n == 0 and t.tolist() == times.tolist()


def test_densify_rotvec_tilted_axis():
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    times = np.array([0.0, 2.0])
    params = np.array([np.zeros(3), axis * 4 * math.pi])  # 720 degrees, radians
    bound = step_bound_deg(params, "rotvec", False)
    assert bound[0] == pytest.approx(720.0)
    _, p, q, n = densify(times, params, from_rotvec, bound, 45.0)
    assert n == 15
    assert scipy_steps_deg(q).max() <= 45.0 + 1e-9
    # Every key lies on the tilted axis.
    np.testing.assert_allclose(np.cross(p, axis), 0.0, atol=1e-12)


def test_densify_refine_loop_splits_a_segment_whose_bound_was_too_small():
    # bound 100 says two parts, but the step really is 270: two parts of 135 are still over the limit, so
    # the refine loop doubles the parts to four (67.5 degrees each).
    times = np.array([0.0, 1.0, 2.0])
    params = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 270.0], [0.0, 0.0, 280.0]])
    bound = np.array([100.0, 10.0])
    t, p, q, n = densify(times, params, euler_deg("xyz"), bound, 90.0)
    assert n == 3
    np.testing.assert_allclose(p[:, 2], [0.0, 67.5, 135.0, 202.5, 270.0, 280.0])
    np.testing.assert_allclose(t, [0.0, 0.25, 0.5, 0.75, 1.0, 2.0])
    assert scipy_steps_deg(q).max() <= 90.0 + 1e-9
    # The caller's bound array is not changed.
    assert bound.tolist() == [100.0, 10.0]


def test_densify_refine_loop_doubles_until_the_limit_holds():
    # 720 with a bound of 200: 3 parts of 240 (measured 120) -> 6 parts of 120 -> 12 parts of 60.
    times = np.array([0.0, 3.0])
    params = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 720.0]])
    t, p, q, n = densify(times, params, euler_deg("zyx"), np.array([200.0]), 90.0)
    assert n == 11
    np.testing.assert_allclose(np.diff(p[:, 2]), 60.0)
    np.testing.assert_allclose(np.diff(t), 0.25)
    assert scipy_steps_deg(q).max() <= 90.0 + 1e-9


def test_densify_refine_loop_stops_after_max_rounds():
    # A to_quat whose keys alternate between identity and a half turn can never satisfy the limit:
    # densify must stop after MAX_REFINE_ROUNDS rounds and still return consistent arrays.
    def alternating(a: np.ndarray) -> np.ndarray:
        odd = (np.arange(len(a)) % 2 == 1)[:, None]
        return np.where(odd, [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])

    times = np.array([0.0, 1.0])
    params = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    t, p, q, n = densify(times, params, alternating, np.array([100.0]), 90.0)
    assert t.size == p.shape[0] == q.shape[0] == n + 2
    # Two parts to start with, doubled after each of the first MAX_REFINE_ROUNDS - 1 rounds.
    assert n + 1 == 2 * 2 ** (MAX_REFINE_ROUNDS - 1)
    assert t[0] == 0.0 and t[-1] == 1.0 and (np.diff(t) > 0).all()


# --- large_steps ------------------------------------------------------------------------------------------


def test_large_steps():
    q = Rotation.from_euler("z", [[0], [150], [160], [300], [300]], degrees=True).as_quat()
    assert large_steps(q, 90.0).tolist() == [0, 2]
    assert large_steps(q, 145.0).tolist() == [0]
    assert large_steps(q, 151.0).tolist() == []
    assert large_steps(q, 0.0).tolist() == []
    assert large_steps(q[:1], 1.0).tolist() == []
    assert large_steps(q, 5.0).dtype == np.int64


def test_large_steps_sees_q_and_minus_q_as_one_rotation():
    q = np.array([[0, 0, 0, 1.0], [0, 0, 0, -1.0], [0, 0, 0.7071068, -0.7071068]])
    assert large_steps(q, 45.0).tolist() == [1]
