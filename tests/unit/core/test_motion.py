"""quatconv.core.motion: the step bound, densify (with its refine loop), turning_segments, large_steps,
and NodeMotion (which steps get keys, with and without max_step). The unwrap rule is in test_wraps.py.

The oracle for rotations is scipy.spatial.transform.Rotation.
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
    TURN_KEY_STEP_DEGREES,
    NodeMotion,
    densify,
    large_steps,
    step_bound_deg,
    turning_segments,
)
from quatconv.core.rotations import from_euler, from_rotvec
from tests.fast_tier import examples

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


def test_keys_for_a_turn_are_at_most_90_degrees_apart():
    assert TURN_KEY_STEP_DEGREES == 90.0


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


@settings(max_examples=examples(60), deadline=None)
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


def test_densify_only_the_segments_given():
    times = np.array([0.0, 1.0, 2.0, 3.0])
    params = np.array([[0.0, 0, 0], [0, 0, 150], [0, 0, 300], [0, 0, 310]])
    quats = from_euler("xyz", params, degrees=True)
    t, p, q, n = densify(
        times, params, euler_deg("xyz"), np.array([150.0]), 90.0, segments=np.array([1]), quats=quats
    )
    # Segment 0 (150 degrees) is over the limit too, but only segment 1 may be split.
    assert n == 1 and t.tolist() == [0.0, 1.0, 1.5, 2.0, 3.0]
    np.testing.assert_array_equal(q[[0, 1, 3, 4]], quats)
    np.testing.assert_allclose(p[2], [0, 0, 225])
    assert oracle_angle_deg(q[2], Rotation.from_euler("xyz", [0, 0, 225], degrees=True)) < 1e-9


def oracle_angle_deg(q: np.ndarray, expected: Rotation) -> float:
    return float(np.degrees((Rotation.from_quat(q).inv() * expected).magnitude()))


# --- turning_segments ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("end", "turns"),
    [
        ((0, 0, 179.9), False),
        ((0, 0, 180), True),  # half a turn: the short arc is not unique, the source's direction is kept
        ((0, 0, -270), True),
        ((120, 120, 0), False),  # bound 240, but the path turns about 170 degrees
        ((90, 90, 90), True),  # bound 270, path about 186 degrees
    ],
)
def test_turning_segments_measure_the_path(end, turns):
    keys = np.array([[0.0, 0, 0], end], dtype=float)
    bound = step_bound_deg(keys, "euler", True)
    u = np.linspace(0, 1, 4001)[:, None]
    path = Rotation.from_euler("XYZ", keys[0] + (keys[1] - keys[0]) * u, degrees=True)
    length = np.degrees((path[:-1].inv() * path[1:]).magnitude()).sum()
    assert (length >= 180 - 1e-6) == turns  # scipy's measure of the same path
    to_quat = euler_deg("XYZ")
    got = turning_segments(np.arange(2.0), keys, to_quat(keys), to_quat, np.array([0]), bound)
    assert got.tolist() == [turns]


def test_turning_segments_of_a_path_that_cancels_itself():
    # ZXZ with the middle angle 0: the first and last angles cancel, so the path stays at the identity
    # however large the bound.
    keys = np.array([[0.0, 0, 0], [1e6, 0, -1e6]])
    to_quat = euler_deg("ZXZ")
    got = turning_segments(np.arange(2.0), keys, to_quat(keys), to_quat, np.array([0]), np.array([2e6]))
    assert got.tolist() == [False]


# --- NodeMotion: which steps get keys -------------------------------------------------------------------


def node_motion(representation, columns, euler=None, degrees=True, unwrap="auto", max_step=None, names=None):
    columns = np.asarray(columns, dtype=float)
    names = names or ["rx", "ry", "rz"][: columns.shape[1]]
    return NodeMotion(representation, columns, euler, degrees, unwrap, max_step, names)


def apply_all(motion: NodeMotion, quats: np.ndarray, times: np.ndarray | None = None):
    times = np.arange(float(quats.shape[0])) if times is None else times
    return motion.apply("n", slice(None), times, quats)


def rotvecs_149_degrees_apart() -> np.ndarray:
    # 118 degrees about x, then 118 degrees about y: 149 degrees apart.
    rv = np.radians([[118.0, 0.0, 0.0], [0.0, 118.0, 0.0]])
    r = Rotation.from_rotvec(rv)
    assert np.degrees((r[0].inv() * r[1]).magnitude()) == pytest.approx(149.2, abs=0.1)
    return rv


def test_default_leaves_a_149_degree_step_to_slerp():
    rv = rotvecs_149_degrees_apart()
    quats = from_rotvec(rv)
    motion = node_motion("rotvec", rv, degrees=False, names=["rvx", "rvy", "rvz"])
    times, out = apply_all(motion, quats)
    assert times.tolist() == [0.0, 1.0] and out is quats and motion.inserted == 0


def test_max_step_given_follows_the_source_parameters():
    rv = rotvecs_149_degrees_apart()
    quats = from_rotvec(rv)
    motion = node_motion("rotvec", rv, degrees=False, max_step=45.0, names=["rvx", "rvy", "rvz"])
    times, out = apply_all(motion, quats)
    # |change| = 166.9 degrees: four parts; the inserted keys lie on the rotation-vector line.
    assert motion.inserted == 3
    np.testing.assert_allclose(times, [0, 0.25, 0.5, 0.75, 1.0])
    expected = Rotation.from_rotvec(rv[0] + (rv[1] - rv[0]) * times[:, None])
    assert np.degrees((Rotation.from_quat(out).inv() * expected).magnitude()).max() < 1e-9
    assert scipy_steps_deg(out).max() <= 45.0


@pytest.mark.parametrize("max_step", [None, 180.0, 400.0])
@pytest.mark.parametrize(("end", "inserted"), [(170.0, 0), (180.0, 1), (270.0, 2), (720.0, 7)])
def test_default_keys_only_for_turns_of_half_a_turn(end, inserted, max_step):
    angles = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, end]])
    quats = from_euler("XYZ", angles, degrees=True)
    motion = node_motion("euler", angles, euler="XYZ", max_step=max_step)
    times, out = apply_all(motion, quats)
    assert motion.inserted == inserted and times.size == inserted + 2
    expected = Rotation.from_euler("XYZ", np.outer(times, [0, 0, end]), degrees=True)
    assert np.degrees((Rotation.from_quat(out).inv() * expected).magnitude()).max() < 1e-9
    assert scipy_steps_deg(out).max() <= (90.0 if inserted else 180.0) + 1e-9


def test_max_step_zero_adds_nothing_and_unwraps_nothing():
    angles = np.array([[0.0, 0.0, 179.0], [0.0, 0.0, -179.0], [0.0, 0.0, 540.0]])
    quats = from_euler("xyz", angles, degrees=True)
    motion = node_motion("euler", angles, euler="xyz", max_step=0.0)
    _times, out = apply_all(motion, quats)
    assert out is quats and motion.inserted == 0
    assert motion.unwrapped == {} and motion.undecided == {}


def test_wraps_are_counted_and_undecided_steps_noted_by_table_row():
    # rx wraps once; rz turns a full turn a key, which the data cannot tell from a wrap.
    rx = np.array([170.0, 179.0, -179.0, -170.0, -160.0])
    rz = np.array([0.0, 360.0, 720.0, 1080.0, 1440.0])
    angles = np.column_stack([rx, np.zeros(5), rz])
    quats = from_euler("zyx", angles[:, ::-1], degrees=True)
    # This node's keys are rows 1, 3, 4, 6 and 7 of the table.
    rows = np.array([1, 3, 4, 6, 7])
    table = np.zeros((8, 3))
    table[rows] = angles
    motion = node_motion("euler", table, euler="zyx", max_step=45.0)
    times, out = motion.apply("n", rows, np.arange(5.0), quats)
    assert motion.unwrapped == {"rx": 1}
    assert list(motion.undecided) == ["rz"]
    notes = motion.undecided["rz"]
    assert notes.count == 4 and notes.first[:2] == [(1, 3, 360.0), (3, 4, 360.0)]
    # Taken as written: each step's bound is 360 about z plus rx's change (unwrapped: 2 to 10 degrees),
    # so 9 parts of at most 45.
    assert motion.inserted == 4 * 8 and times.size == 5 + 32
    assert scipy_steps_deg(out).max() <= 45.0 + 1e-9


def test_undecided_steps_are_taken_as_written():
    angles = np.array([[0.0, 0.0, 179.0], [0.0, 0.0, -179.0]])
    quats = from_euler("xyz", angles, degrees=True)
    motion = node_motion("euler", angles, euler="xyz")
    times, _out = apply_all(motion, quats)
    assert motion.undecided["rz"].first == [(0, 1, -358.0)] and motion.unwrapped == {}
    # As written, 358 degrees back: four parts of 89.5.
    assert motion.inserted == 3
    np.testing.assert_allclose(np.diff(times), 0.25)
    always = node_motion("euler", angles, euler="xyz", unwrap="always")
    assert apply_all(always, quats)[1] is quats and always.unwrapped == {"rz": 1}
    assert always.undecided == {}


def test_an_unwrapped_curve_still_gets_keys_for_its_turns():
    # 50 degrees a key, written wrapped into [-180, 180): unwrapped first, then keys for max_step.
    truth = np.arange(0.0, 401.0, 50.0)
    written = (truth + 180.0) % 360.0 - 180.0
    angles = np.column_stack([np.zeros(9), np.zeros(9), written])
    quats = from_euler("xyz", angles, degrees=True)
    motion = node_motion("euler", angles, euler="xyz", max_step=45.0)
    times, out = apply_all(motion, quats)
    assert motion.unwrapped == {"rz": 1}
    # Every 50-degree step follows the unwrapped curve in 2 parts.
    assert motion.inserted == 8
    expected = Rotation.from_euler("z", np.interp(times, np.arange(9.0), truth)[:, None], degrees=True)
    assert np.degrees((Rotation.from_quat(out).inv() * expected).magnitude()).max() < 1e-9
