"""health.py: key timing and rotation health on plain key data, against scipy as the oracle of angles."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from quatconv.convert import inspection
from quatconv.core import health
from quatconv.core.health import (
    HALF_TURN_MARGIN_DEG,
    NON_UNIT_TOLERANCE,
    key_timing,
    rotation_health,
    track_health,
)
from quatconv.core.model import Track
from tests.fast_tier import examples
from tests.paths import ROOT


@pytest.mark.parametrize("module", [health, inspection])
def test_docstring_examples(module, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_frame_rate_from_the_median_spacing_and_regularity():
    times = np.arange(31, dtype=np.float32) / np.float32(30) + np.float32(
        1000.0
    )  # float32 rounding at t=1000
    timing = key_timing(times.astype(np.float64))
    assert timing.regular
    assert timing.frame_rate == pytest.approx(30.0, rel=1e-3)
    gap = key_timing([0.0, 1 / 30, 2 / 30, 3 / 30, 0.2, 0.2 + 1 / 30])
    assert not gap.regular
    assert gap.frame_rate == pytest.approx(30.0)  # the median ignores the one long gap
    single = key_timing([2.5])
    assert (single.keys, single.duration, single.frame_rate, single.regular) == (1, 0.0, None, True)


def test_non_unit_keys_are_counted_with_the_worst_length_error():
    keys = np.tile([0.0, 0.0, 0.0, 1.0], (5, 1))
    keys[2] *= 1.0 + NON_UNIT_TOLERANCE * 0.9  # within the validator's limit: not reported
    keys[3] *= 0.5
    keys[4] *= 1.02
    h = rotation_health(np.arange(5.0), keys)
    assert (h.non_unit, h.first_non_unit) == (2, 3)
    assert h.worst_length_error == pytest.approx(0.5)
    assert h.largest_step_deg == pytest.approx(0.0, abs=1e-9)  # a scaled identity is still the identity
    assert h.problems == ["non-unit"]


def test_sign_flips_are_found_and_do_not_count_as_motion():
    rng = np.random.default_rng(7)
    rotations = Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.1, size=(50, 3)), axis=0))
    keys = rotations.as_quat()
    keys[1:] *= np.sign(np.einsum("ij,ij->i", keys[1:], keys[:-1]))[:, None]  # continuous first
    signs = np.ones(50)
    signs[[10, 11, 30]] = -1.0  # flips at keys 10, 12, 30 and 31
    h = rotation_health(np.arange(50.0) / 10, keys * signs[:, None])
    assert (h.sign_flips, h.first_sign_flip) == (4, 10)
    oracle = (rotations[1:] * rotations[:-1].inv()).magnitude()
    assert h.largest_step_deg == pytest.approx(math.degrees(oracle.max()), abs=1e-9)
    assert h.largest_step_key == int(np.argmax(oracle)) + 1
    assert h.peak_speed_deg_s == pytest.approx(math.degrees(oracle.max()) * 10, abs=1e-7)
    assert h.problems == ["sign-flip"]


def test_speed_uses_the_key_spacing():
    # 10 degrees in 0.1 s (100 deg/s) beats 30 degrees in 1 s.
    angles = np.radians([0.0, 30.0, 40.0])
    keys = Rotation.from_euler("z", angles[:, None]).as_quat()
    h = rotation_health([0.0, 1.0, 1.1], keys)
    assert h.largest_step_deg == pytest.approx(30.0) and h.largest_step_key == 1
    assert h.peak_speed_deg_s == pytest.approx(100.0) and h.peak_speed_key == 2


def test_a_half_turn_step_is_a_problem_and_a_smaller_one_is_not():
    turn = Rotation.from_euler("x", [[0.0], [180.0], [180.0 + 179.99]], degrees=True).as_quat()
    h = rotation_health([0.0, 1.0, 2.0], turn)
    assert h.half_turn_steps == 1 and h.first_half_turn == 1
    assert h.largest_step_deg == pytest.approx(180.0, abs=HALF_TURN_MARGIN_DEG)
    assert "half-turn-step" in h.problems


def test_converted_keys_report_no_length_or_sign_findings():
    # Euler input: the quaternions are quatconv's own, so a sign change between them is no finding.
    keys = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -0.6, -0.8]])
    h = rotation_health([0.0, 1.0], keys, stored=False)
    assert (h.non_unit, h.worst_length_error, h.sign_flips) == (None, None, None)
    assert h.problems == []
    assert h.largest_step_deg == pytest.approx(73.7397953, abs=1e-6)


def test_one_key_has_no_step():
    h = rotation_health([0.0], [[0.0, 0.0, 0.0, 2.0]])
    assert (h.non_unit, h.sign_flips, h.largest_step_deg, h.largest_step_key) == (1, 0, 0.0, None)


def test_track_health_of_other_paths_has_no_rotation_part():
    t = Track("n", "translation", [0.0, 0.5], [[0, 0, 0], [1, 0, 0]], "STEP")
    report = track_health(t)
    assert report.rotation is None
    assert (report.interpolation, report.timing.keys, report.timing.frame_rate) == ("STEP", 2, 2.0)


def test_cubicspline_rotation_uses_the_value_elements():
    values = np.zeros((2, 3, 4))
    values[:, 1] = [[0, 0, 0, 1], [0, 0, 1, 0]]
    report = track_health(Track("n", "rotation", [0.0, 1.0], values, "CUBICSPLINE"))
    assert report.rotation.largest_step_deg == pytest.approx(180.0)
    assert report.rotation.non_unit is None  # no stored keys given: nothing said about them


def test_wrong_shapes_are_refused():
    with pytest.raises(ValueError, match=r"shape \(2, 4\)"):
        rotation_health([0.0, 1.0], [[0, 0, 0, 1]])


quaternion = st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=4).filter(
    lambda q: sum(c * c for c in q) > 1e-3
)


@settings(max_examples=examples(60), deadline=None)
@given(st.lists(quaternion, min_size=2, max_size=12), st.data())
def test_signs_change_flips_but_not_steps(keys, data):
    keys = np.asarray(keys)
    signs = np.asarray(
        data.draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=len(keys), max_size=len(keys)))
    )
    times = np.arange(len(keys), dtype=np.float64)
    plain, signed = rotation_health(times, keys), rotation_health(times, keys * signs[:, None])
    assert signed.largest_step_deg == pytest.approx(plain.largest_step_deg, abs=1e-9)
    assert signed.non_unit == plain.non_unit
    dots = np.einsum("ij,ij->i", keys[1:] * signs[1:, None], keys[:-1] * signs[:-1, None])
    assert signed.sign_flips == int(np.count_nonzero(dots < 0))
