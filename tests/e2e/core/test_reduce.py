"""Keyframe reduction at scale: million-key tracks (about 10 s of CPU together, so not in the fast tiers)."""

from __future__ import annotations

import numpy as np

from quatconv.core.reduce import reduce_track
from tests.unit.core.test_reduce import assert_reduction_ok, rotation_track


def test_million_key_noisy_track_keeps_almost_every_key():
    rng = np.random.default_rng(11)
    n = 1_000_000
    source = rotation_track(rng.normal(0, 0.01, (n, 3)), fps=1000.0)
    reduced = reduce_track(source, max_error_deg=0.05)
    assert reduced.key_count > 0.8 * n


def test_million_key_constant_velocity_track_keeps_its_ends():
    n = 1_000_000
    source = rotation_track(np.outer(np.linspace(0, np.radians(170), n), [0, 0, 1]), fps=1000.0)
    assert reduce_track(source, max_error_deg=0.05).key_count == 2


def test_million_key_smooth_track_reduces_within_the_bound():
    n = 1_000_000
    t = np.arange(n) / 1000.0
    source = rotation_track(
        np.stack([0.4 * np.sin(0.6 * t), 0.3 * np.sin(0.5 * t + 1), 0.25 * np.sin(0.8 * t + 2)], 1),
        fps=1000.0,
    )
    reduced = reduce_track(source, max_error_deg=0.05)
    assert reduced.key_count * 100 <= n
    assert_reduction_ok(source, reduced, 0.05)
