"""curves.py: rotation curves for plots, against scipy (tests/e2e/core/test_curves.py: it loads no heavy
library)."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from quatconv.core import curves
from quatconv.core.curves import angular_error, rotation_curve, sample_times
from quatconv.core.model import Track


def test_docstring_examples():
    result = doctest.testmod(curves, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_sample_times_hold_every_key_and_the_grid():
    a, b = np.array([0.0, 0.3, 2.0]), np.array([0.5, 1.7])
    times = sample_times(a, b, samples=50)
    assert np.all(np.diff(times) > 0)
    assert set(a) | set(b) <= set(times.tolist())
    assert times[0] == 0.0 and times[-1] == 2.0 and times.size == 50 + 3  # 0 and 2 are grid points too
    assert sample_times(np.array([1.5])).tolist() == [1.5]


def test_speed_is_each_segment_s_step_over_its_duration_and_the_curve_has_no_sign_jump():
    rng = np.random.default_rng(3)
    key_rotations = Rotation.from_rotvec(rng.normal(scale=0.8, size=(6, 3)))
    keys = key_rotations.as_quat()
    keys[[2, 4]] *= -1  # stored with flipped signs: the curve must still be continuous
    key_times = np.array([0.0, 0.4, 0.5, 1.3, 2.0, 2.2])
    track = Track("n", "rotation", key_times, keys)
    times = sample_times(key_times, samples=300)
    quats, speed = rotation_curve(track, times)
    assert np.all(np.einsum("ij,ij->i", quats[1:], quats[:-1]) > 0)
    steps = np.degrees((key_rotations[1:] * key_rotations[:-1].inv()).magnitude())
    segment = np.searchsorted(key_times, times[:-1], side="right") - 1
    assert speed == pytest.approx((steps / np.diff(key_times))[segment], rel=1e-6)


def test_angular_error_matches_scipy():
    rng = np.random.default_rng(5)
    a_keys, b_keys = Rotation.random(4, random_state=rng), Rotation.random(3, random_state=rng)
    a = Track("n", "rotation", [0.0, 1.0, 2.0, 3.0], a_keys.as_quat())
    b = Track("n", "rotation", [0.5, 1.5, 2.5], b_keys.as_quat())
    times = sample_times(a.times, b.times, samples=40)
    error = angular_error(a, b, times)
    # The oracle: scipy's Slerp inside each track's keys, and each end key held outside (glTF clamps).
    a_at = Slerp(a.times, a_keys)(times)
    b_at = Slerp(b.times, b_keys)(np.clip(times, 0.5, 2.5))
    expected = np.degrees((a_at * b_at.inv()).magnitude())
    assert error == pytest.approx(expected, abs=1e-6)
    assert float(angular_error(a, a, times).max()) == pytest.approx(0.0, abs=1e-6)
