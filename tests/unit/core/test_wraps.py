"""quatconv.core.wraps: the unwrap rule on arrays of angles.

The truth is the curve a test generates before writing it wrapped (as atan2, a compass, a script or noise
would): unwrapping must give it back, up to one whole number of turns for the whole column. That
unwrapping keeps every key's rotation is checked with scipy.spatial.transform.Rotation.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import quatconv.core.wraps as wraps
from quatconv.core.wraps import (
    NEAR_TURN_DEGREES,
    WRAP_FLOOR_DEGREES,
    WRAP_JUMP,
    WRAP_REMAINDER,
    find_wraps,
    unwrap,
)
from tests.fast_tier import examples

HALF = {"degrees": 180.0, "radians": math.pi}


def wrap_into(angles: np.ndarray, low: float, turn: float = 360.0) -> np.ndarray:
    """Angles written into [low, low + turn), as a sensor or a script writes them."""
    return (angles - low) % turn + low


def unwrapped(column: np.ndarray, half_turn: float = 180.0) -> np.ndarray:
    return unwrap(column[:, None], half_turn)[0][:, 0]


def assert_same_curve(got: np.ndarray, truth: np.ndarray, turn: float = 360.0) -> None:
    """got is truth moved by one whole number of turns (the first key's), and nothing else."""
    shift = got[0] - truth[0]
    assert abs(shift / turn - round(shift / turn)) < 1e-9
    np.testing.assert_allclose(got - shift, truth, atol=1e-9)


def test_doctests():
    result = doctest.testmod(wraps, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 4
    assert result.failed == 0


def test_the_documented_numbers():
    # docs/time-and-motion.md states these.
    assert (NEAR_TURN_DEGREES, WRAP_REMAINDER, WRAP_JUMP, WRAP_FLOOR_DEGREES) == (60.0, 3.0, 4.0, 1.0)


# --- wraps the data shows --------------------------------------------------------------------------------


@pytest.mark.parametrize("unit", ["degrees", "radians"])
def test_wraps_at_plus_minus_180(unit):
    half = HALF[unit]
    rng = np.random.default_rng(1)
    # A yaw swinging back and forth over +-180 at up to a few degrees a sample, with a random walk on top.
    k = np.arange(2000)
    truth = 180.0 + 40.0 * np.sin(k / 50.0) + np.cumsum(rng.normal(0.0, 0.3, k.size))
    truth = truth * half / 180.0
    written = wrap_into(truth, -half, 2 * half)
    found = find_wraps(written, half)
    assert found.steps.size > 5 and found.undecided.size == 0
    assert_same_curve(unwrapped(written, half), truth, 2 * half)


def test_a_compass_heading_in_0_360():
    # 20 ms a sample, turning through north: 357.5 -> 0 is a 2.5-degree step, not a 357.5-degree spin.
    truth = np.concatenate([np.arange(340.0, 400.0, 2.5), np.arange(400.0, 330.0, -2.5)])
    written = wrap_into(truth, 0.0)
    assert 357.5 in written and 0.0 in written
    found = find_wraps(written, 180.0)
    assert found.steps.size == 2 and found.undecided.size == 0
    assert found.turns.tolist() == [-1.0, 1.0]
    assert_same_curve(unwrapped(written), truth)


def test_a_yaw_that_overshoots_180_through_noise():
    # A dense yaw hovering near +-180, written by atan2 and then noised: values reach 180.1 and -180.1.
    rng = np.random.default_rng(2)
    clean = 180.0 + 3.0 * np.sin(np.arange(20_000) / 500.0)
    truth = clean + rng.normal(0.0, 0.05, clean.size)
    written = wrap_into(clean, -180.0) + (truth - clean)
    assert np.abs(written).max() > 180.0, "the noise takes values past the edge"
    found = find_wraps(written, 180.0)
    assert found.steps.size == 12, "one crossing each time the yaw passes 180"
    assert found.undecided.size == 0
    assert_same_curve(unwrapped(written), truth)


def test_noise_flipping_over_the_seam_at_every_sample():
    # Consecutive steps back and forth over the seam: each neighbour is itself a crossing back.
    written = np.array([179.9, -179.95, 179.97, -179.9, 179.95, 179.9, 179.8, -179.9, 179.9])
    found = find_wraps(written, 180.0)
    assert found.undecided.size == 0
    out = unwrapped(written)
    assert np.abs(np.diff(out)).max() < 1.0


def test_a_single_wrap_in_a_curve_that_runs_past_360():
    # A DCC curve 0 -> 720 in 15-degree keys; the script that wrote it wrapped only the keys in (180, 300).
    truth = np.arange(0.0, 721.0, 15.0)
    written = truth.copy()
    inside = (truth > 180) & (truth < 300)
    written[inside] -= 360.0
    found = find_wraps(written, 180.0)
    assert found.steps.size == 2 and found.undecided.size == 0
    np.testing.assert_array_equal(unwrapped(written), truth)


@pytest.mark.parametrize("low", [-180.0, 0.0])
def test_dense_720_degree_spins_written_wrapped(low):
    truth = np.linspace(0.0, 720.0, 201)  # 3.6 degrees a sample
    written = wrap_into(truth, low)
    found = find_wraps(written, 180.0)
    assert found.steps.size in (2, 3) and found.undecided.size == 0
    assert_same_curve(unwrapped(written), truth)


def test_a_wrap_between_fast_sparse_keys():
    # 60 degrees a key and wrapped: the short way (+60) moves like its neighbours, the written way (-300)
    # does not.
    truth = np.arange(0.0, 600.0, 60.0)
    np.testing.assert_array_equal(unwrapped(wrap_into(truth, -180.0)), truth)


def test_quantized_headings_that_hold_still():
    # Whole degrees, flipping 359 <-> 0: held steps of 0, and the floor of 1 degree as the scale.
    written = np.array([359.0, 0.0, 0.0, 0.0, 359.0, 0.0, 1.0, 1.0, 0.0, 359.0])
    found = find_wraps(written, 180.0)
    assert found.undecided.size == 0
    assert np.abs(np.diff(unwrapped(written))).max() == 1.0


# --- turns the source means ------------------------------------------------------------------------------


def test_sparse_dcc_turns_are_kept():
    for keys in ([0.0, 270.0, 540.0, 720.0], [0.0, 270.0], [0.0, 540.0], [0.0, 720.0], [0.0, 0.0, 720.0]):
        column = np.array(keys)
        found = find_wraps(column, 180.0)
        assert found.steps.size == 0 and found.undecided.size == 0, keys
        np.testing.assert_array_equal(unwrapped(column), column)


def test_two_turns_in_one_step_are_never_a_wrap():
    # Values written into a window one turn wide cannot differ by two turns, whatever surrounds them.
    column = np.array([0.0, 1.0, 2.0, 722.0, 723.0, 724.0])
    found = find_wraps(column, 180.0)
    assert found.steps.size == 0 and found.undecided.size == 0


def test_a_step_far_from_a_whole_turn_is_taken_as_written():
    # 299 degrees is 61 from a turn: not "about a full turn", so no wrap and no warning.
    column = np.array([0.0, 10.0, 20.0, 319.0, 329.0])
    found = find_wraps(column, 180.0)
    assert found.steps.size == 0 and found.undecided.size == 0
    # 300 is 60 from a turn: about a full turn, and its short way (+60) moves like the 30-degree steps.
    column = np.array([0.0, 30.0, 60.0, 360.0, 390.0])
    assert find_wraps(column, 180.0).steps.tolist() == [2]


# --- what the data cannot tell ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("keys", "undecided"),
    [
        ([179.0, -179.0], [0]),  # a lone step: nothing to judge by
        ([0.0, 360.0], [0]),
        ([0.0, 360.0, 720.0, 1080.0], [0, 1, 2]),  # a turn a key, every step the same
        ([0.0, 0.0, 360.0, 720.0], [1, 2]),  # neighbours as large as the jump
        ([0.0, 200.0, 560.0, 700.0], [1]),  # sparse keys: 360 is not much more than 200
        ([0.0, 1.0, 2.0, 332.0, 333.0], [2]),  # the short way (-30) is no more like the 1-degree steps
    ],
)
def test_steps_the_data_cannot_decide(keys, undecided):
    column = np.array(keys)
    found = find_wraps(column, 180.0)
    assert found.undecided.tolist() == undecided
    assert found.steps.size == 0
    np.testing.assert_array_equal(unwrapped(column), column)


def test_undecided_steps_in_radians():
    found = find_wraps(np.radians([179.0, -179.0]), math.pi)
    assert found.undecided.tolist() == [0]


# --- modes, columns, the unchanged rotations -------------------------------------------------------------


def test_unwrap_only_changes_the_wrapped_columns():
    angles = np.array(
        [[170.0, 10.0, 0.0], [179.0, 20.0, 270.0], [-179.0, 30.0, 540.0], [-170.0, 40.0, 600.0]]
    )
    out, columns = unwrap(angles, 180.0)
    assert columns == [0]
    np.testing.assert_array_equal(out[:, 1:], angles[:, 1:])
    assert out[:, 0].tolist() == [170.0, 179.0, 181.0, 190.0]
    # The input is not changed in place; without wraps it comes back as it is.
    assert angles[:, 0].tolist() == [170.0, 179.0, -179.0, -170.0]
    calm = angles[:, 1:2]
    assert unwrap(calm, 180.0)[0] is calm


def test_unwrap_always_and_never():
    curve = np.array([[0.0], [270.0], [540.0]])
    always, columns = unwrap(curve, 180.0, "always")
    assert columns == [0]
    np.testing.assert_allclose(always.ravel(), np.unwrap(curve.ravel(), period=360.0))
    assert always.ravel().tolist() == [0.0, -90.0, -180.0]
    assert find_wraps(np.array([179.0, -179.0]), 180.0, "always").steps.tolist() == [0]
    yaw = np.array([[170.0], [179.0], [-179.0], [-170.0]])
    never, columns = unwrap(yaw, 180.0, "never")
    assert columns == [] and never is yaw
    assert find_wraps(np.array([179.0, -179.0]), 180.0, "never").undecided.size == 0


def test_always_matches_numpy_unwrap_at_half_turn_steps():
    column = np.array([0.0, 180.0, 0.0, -180.0, 181.0, -540.0, 900.0])
    always = unwrap(column[:, None], 180.0, "always")[0][:, 0]
    np.testing.assert_allclose(always, np.unwrap(column, period=360.0))


def test_one_row_and_unknown_mode():
    one = np.array([[179.0, -179.0, 0.0]])
    out, columns = unwrap(one, 180.0, "always")
    assert columns == [] and out is one
    with pytest.raises(ValueError, match="auto, always, never"):
        unwrap(one, 180.0, "sometimes")
    with pytest.raises(ValueError, match="auto, always, never"):
        find_wraps(one[0], 180.0, "sometimes")


def test_huge_and_non_finite_values_are_no_wraps():
    column = np.array([0.0, 1e308, -1e308, 5.0, np.inf, 6.0, np.nan, 7.0])
    found = find_wraps(column, 180.0)
    assert found.steps.size == 0


@settings(max_examples=examples(80), deadline=None)
@given(
    st.lists(st.floats(-2000, 2000, allow_nan=False), min_size=2, max_size=40),
    st.sampled_from(["auto", "always"]),
)
def test_unwrapping_keeps_every_rotation(values, mode):
    column = np.array(values)
    found = find_wraps(column, 180.0, mode)
    offsets = found.offsets(column.size, 180.0)
    turns = offsets / 360.0
    np.testing.assert_array_equal(turns, np.round(turns))
    assert set(found.steps.tolist()).isdisjoint(found.undecided.tolist())
    angles = np.column_stack([column, np.full(column.size, 20.0), np.full(column.size, -30.0)])
    out = angles.copy()
    out[:, 0] += offsets
    rel = Rotation.from_euler("zyx", angles, degrees=True).inv() * Rotation.from_euler(
        "zyx", out, degrees=True
    )
    assert np.degrees(rel.magnitude()).max() < 1e-6
