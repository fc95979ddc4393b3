"""Keyframe reduction: key counts, the bound checked with scipy's Slerp as an independent oracle.

Every test runs on both reduction walks, compiled and numpy (the walk_backend fixture), but for two
million-key ones marked walk_c_only: tests/test_walk_backends.py checks on tracks like theirs that the
numpy walk keeps the very keys the compiled one does, in a fraction of their time (scipy's oracle here)."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial.transform import Rotation, Slerp

from quatconv.core import reduce as reduce_module
from quatconv.core.model import Clip, Track
from quatconv.core.reduce import reduce_clip, reduce_clip_with_stats, reduce_track
from quatconv.core.rotations import from_rotvec, make_continuous
from quatconv.errors import UsageError
from tests import spec_eval
from tests.fast_tier import examples

pytestmark = pytest.mark.usefixtures("walk_backend")


def rotation_track(rotvecs: np.ndarray, fps: float = 60.0) -> Track:
    times = np.arange(len(rotvecs)) / fps
    return Track("n", "rotation", times, make_continuous(from_rotvec(rotvecs)))


def piecewise(rng: np.random.Generator, segments: int, keys_each: int) -> np.ndarray:
    """Rotation vectors of constant angular velocity per segment (composed, so each piece is a slerp)."""
    rot = Rotation.identity()
    out = []
    for _ in range(segments):
        omega = rng.normal(size=3)
        omega *= np.radians(rng.uniform(20, 60)) / np.linalg.norm(omega) / keys_each
        steps = Rotation.from_rotvec(np.outer(np.arange(keys_each), omega)) * rot
        out.append(steps.as_rotvec())
        rot = Rotation.from_rotvec(omega * keys_each) * rot
    out.append(rot.as_rotvec()[None])
    return np.concatenate(out)


def smooth(seconds: float = 10.0, fps: float = 60.0) -> np.ndarray:
    t = np.arange(int(seconds * fps) + 1) / fps
    # Gentle motion (angular acceleration up to about 30 deg/s^2), as a slow body sway at 60 fps.
    return np.stack(
        [
            0.4 * np.sin(0.6 * t) + 0.1 * np.sin(1.1 * t),
            0.3 * np.sin(0.5 * t + 1),
            0.25 * np.sin(0.8 * t + 2),
        ],
        1,
    )


def oracle_error_deg(source: Track, reduced: Track) -> np.ndarray:
    """Error at every source key and midpoint, both curves evaluated by scipy."""
    t = source.times
    points = np.sort(np.concatenate([t, 0.5 * (t[:-1] + t[1:])]))
    ref = Slerp(t, Rotation.from_quat(source.values))(points)
    if reduced.key_count == 1:
        got = Rotation.from_quat(np.repeat(reduced.values, points.size, axis=0))
    else:
        got = Slerp(reduced.times, Rotation.from_quat(reduced.values))(points)
    return np.degrees((ref.inv() * got).magnitude())


def keys_and_midpoints(times: np.ndarray) -> np.ndarray:
    """The walk's check points: key k at 2k, the midpoint after it at 2k + 1."""
    points = np.empty(2 * times.size - 1)
    points[0::2], points[1::2] = times, 0.5 * (times[:-1] + times[1:])
    return points


def kept_angles_deg(track: Track) -> np.ndarray:
    r = Rotation.from_quat(track.values)
    return np.degrees((r[:-1].inv() * r[1:]).magnitude())


def assert_reduction_ok(source: Track, reduced: Track, bound: float) -> None:
    assert reduced.times[0] == source.times[0]
    # A channel constant within the bound is one key (the clip keeps its length: see the clip tests).
    assert reduced.times[-1] == source.times[-1] or reduced.key_count == 1
    assert np.isin(reduced.times, source.times).all()
    assert oracle_error_deg(source, reduced).max() <= bound + 1e-9
    assert (kept_angles_deg(reduced) < 180.0).all()


@pytest.mark.parametrize("segments", [3, 4, 5])
def test_piecewise_constant_velocity_reduces_to_the_segment_count(segments):
    rng = np.random.default_rng(segments)
    source = rotation_track(piecewise(rng, segments, 200))
    reduced = reduce_track(source, max_error_deg=0.01)
    assert segments + 1 <= reduced.key_count <= segments + 2
    assert_reduction_ok(source, reduced, 0.01)


def test_smooth_curve_reduces_fivefold_within_the_bound():
    source = rotation_track(smooth())
    reduced = reduce_track(source, max_error_deg=0.05)
    assert reduced.key_count * 5 <= source.key_count
    assert_reduction_ok(source, reduced, 0.05)


@pytest.mark.parametrize("seed", range(5))
def test_bound_holds_on_random_tracks(seed):
    rng = np.random.default_rng(seed)
    source = rotation_track(np.cumsum(rng.normal(0, 0.05, (500, 3)), axis=0))
    bound = float(rng.uniform(0.01, 2.0))
    assert_reduction_ok(source, reduce_track(source, max_error_deg=bound), bound)


def test_fast_turns_keep_kept_pairs_under_180_degrees():
    # 720 degrees about one axis at constant speed: a loose bound would like two keys, slerp forbids it.
    source = rotation_track(np.outer(np.linspace(0, 4 * np.pi, 1000), [0, 1, 0]))
    reduced = reduce_track(source, max_error_deg=0.01)
    assert_reduction_ok(source, reduced, 0.01)
    assert 5 <= reduced.key_count <= 7


def test_max_error_zero_drops_only_exactly_reproduced_keys():
    straight = rotation_track(np.outer(np.linspace(0, 2.0, 300), [1, 2, 3]) / np.sqrt(14))
    assert reduce_track(straight, max_error_deg=0).key_count == 2
    rng = np.random.default_rng(7)
    noisy = rotation_track(np.outer(np.linspace(0, 2.0, 300), [1, 0, 0]) + rng.normal(0, 1e-3, (300, 3)))
    assert reduce_track(noisy, max_error_deg=0).key_count == 300


def test_step_tracks_keep_their_step_times_and_values():
    times = np.arange(10.0)
    values = np.repeat([[0.0, 0, 0], [1, 0, 0], [1.001, 0, 0], [3, 0, 0]], [3, 2, 3, 2], axis=0)
    track = Track("n", "translation", times, values, "STEP")
    exact = reduce_track(track, max_error_translation=0)
    assert exact.interpolation == "STEP"
    assert exact.times.tolist() == [0, 3, 5, 8, 9]
    loose = reduce_track(track, max_error_translation=0.01)
    assert loose.times.tolist() == [0, 3, 8, 9]
    assert loose.values[:, 0].tolist() == [0, 1, 3, 3]


def test_translation_and_scale_bounds_are_absolute_component_differences():
    t = np.linspace(0, 1, 101)
    bump = np.stack([t, 0.5 * np.sin(6 * t), np.zeros_like(t)], 1)
    for path, key in (("translation", "max_error_translation"), ("scale", "max_error_scale")):
        source = Track("n", path, t, bump + (1.0 if path == "scale" else 0.0))
        reduced = reduce_track(source, **{key: 0.002})
        assert 2 < reduced.key_count < 40
        points = np.concatenate([t, 0.5 * (t[:-1] + t[1:])])
        for axis in range(3):
            want = np.interp(points, t, source.values[:, axis])
            got = np.interp(points, reduced.times, reduced.values[:, axis])
            assert np.abs(got - want).max() <= 0.002 + 1e-12


def test_constant_channel_collapses_to_one_key_and_no_bound_means_no_change():
    t = np.linspace(0, 1, 50)
    track = Track("n", "scale", t, np.ones((50, 3)) + np.linspace(0, 1e-4, 50)[:, None])
    assert reduce_track(track, max_error_scale=1e-3).key_count == 1
    assert reduce_track(track, max_error_scale=0).key_count == 2
    assert reduce_track(track, max_error_deg=1.0) is track


def test_cubicspline_input_comes_out_linear_within_the_bound():
    # A CUBICSPLINE rotation (tangents from a smooth motion): judged by glTF's Appendix C (spec_eval).
    t = np.linspace(0.0, 4.0, 9)
    rotvecs = np.stack([0.8 * np.sin(t), 0.5 * np.cos(0.7 * t), 0.3 * t], 1)
    q = make_continuous(from_rotvec(rotvecs))
    tangents = np.gradient(q, t, axis=0)
    values = np.stack([tangents, q, tangents], axis=1)
    source = Track("n", "rotation", t, values, "CUBICSPLINE")
    reduced = reduce_track(source, max_error_deg=0.05)
    assert reduced.interpolation == "LINEAR"
    assert reduced.times[0] == t[0] and reduced.times[-1] == t[-1]
    points = np.sort(np.concatenate([t, 0.5 * (t[:-1] + t[1:]), np.linspace(0, 4, 401)]))
    want = spec_eval.evaluate_many(t, values.reshape(-1, 4), "CUBICSPLINE", "rotation", points)
    got = spec_eval.evaluate_many(reduced.times, reduced.values, "LINEAR", "rotation", points)
    # Checked at the source keys and midpoints; the dense grid shows the bound is not met by luck there.
    error = np.degrees(2 * np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", want, got)), 0, 1)))
    assert error[np.isin(points, np.concatenate([t, 0.5 * (t[:-1] + t[1:])]))].max() <= 0.05 + 1e-9
    assert error.max() < 0.1
    assert 9 < reduced.key_count < 200


def test_a_179_degree_turn_between_far_apart_keys_keeps_no_pair_at_180():
    # Two keys 179 degrees apart, then a long hold: slerp may not be asked to cross 180 degrees.
    angles = np.concatenate(
        [[0.0], np.full(50, np.radians(179.0)), np.radians(179.0) + np.linspace(0, 3, 50)]
    )
    source = rotation_track(np.outer(angles, [0, 0, 1]))
    for bound in (0.01, 1.0, 30.0):
        reduced = reduce_track(source, max_error_deg=bound)
        assert_reduction_ok(source, reduced, bound)
        assert kept_angles_deg(reduced).max() < 180.0


def test_max_step_limits_kept_pairs():
    source = rotation_track(np.outer(np.linspace(0, np.radians(170), 200), [0, 1, 0]))
    assert reduce_track(source, max_error_deg=0.01).key_count == 2
    stepped = reduce_track(source, max_error_deg=0.01, max_step_deg=45.0)
    assert kept_angles_deg(stepped).max() <= 45.0 + 1e-9
    assert 4 <= stepped.key_count <= 6


def short_storage(path: str, values: np.ndarray) -> np.ndarray:
    """16-bit normalized rotations, decoded as a reader does (an independent copy of the writer's rounding)."""
    if path != "rotation":
        return values.astype(np.float32).astype(np.float64)
    codes = np.clip(np.rint(values * 32767), -32767, 32767)
    return codes / np.linalg.norm(codes, axis=1, keepdims=True)


def test_the_bound_holds_for_the_stored_values():
    rng = np.random.default_rng(3)
    source = rotation_track(np.cumsum(rng.normal(0, 0.02, (400, 3)), axis=0))
    bound = 0.01
    _, stats = reduce_clip_with_stats(Clip("c", [source]), max_error_deg=bound, store=short_storage)
    reduced = reduce_track(source, max_error_deg=bound, store=short_storage)
    stored = Track("n", "rotation", reduced.times, short_storage("rotation", reduced.values))
    assert oracle_error_deg(source, stored).max() <= bound + 1e-9
    assert stats[0].max_error == pytest.approx(oracle_error_deg(source, stored).max(), abs=1e-9)
    with pytest.raises(UsageError, match="as the file stores them are already"):
        reduce_track(source, max_error_deg=1e-4, store=short_storage)


@settings(max_examples=examples(40), deadline=None, derandomize=True)
@given(
    steps=hnp.arrays(np.float64, st.tuples(st.integers(2, 120), st.just(3)), elements=st.floats(-0.3, 0.3)),
    gaps=st.lists(st.floats(0.001, 2.0), min_size=119, max_size=119),
    bound=st.floats(0.0, 5.0),
)
def test_bound_holds_for_hypothesis_tracks(steps, gaps, bound):
    rotvecs = np.cumsum(steps, axis=0)
    times = np.concatenate([[0.0], np.cumsum(gaps[: len(rotvecs) - 1])])
    source = Track("n", "rotation", times, make_continuous(from_rotvec(rotvecs)))
    reduced = reduce_track(source, max_error_deg=bound)
    assert_reduction_ok(source, reduced, max(bound, 1e-5))


def test_clip_stats_report_keys_and_errors():
    source = rotation_track(smooth(2.0))
    clip = Clip("c", [source, Track("n", "translation", [0.0, 1.0], [[0, 0, 0], [1, 0, 0]])])
    reduced, stats = reduce_clip_with_stats(clip, max_error_deg=0.05)
    assert [s.keys_in for s in stats] == [source.key_count, 2]
    assert stats[0].keys_out == reduced.tracks[0].key_count < source.key_count
    worst = oracle_error_deg(source, reduced.tracks[0]).max()
    assert stats[0].max_error == pytest.approx(worst, abs=1e-9)
    assert 0 < stats[0].rms_error <= stats[0].max_error <= 0.05
    assert reduce_clip(clip, max_error_deg=0.05).key_count == reduced.key_count


def test_a_clip_of_constant_channels_keeps_its_duration():
    t = np.linspace(0, 2, 30)
    clip = Clip(
        "pose",
        [
            Track("a", "scale", t, np.ones((30, 3))),
            Track("a", "translation", t[:10], np.zeros((10, 3))),
            Track("b", "rotation", t[5:], np.tile([0.0, 0, 0, 1], (25, 1))),
        ],
    )
    reduced = reduce_clip(clip, max_error_deg=0.1, max_error_translation=0.01, max_error_scale=0.01)
    assert [tr.key_count for tr in reduced.tracks] == [2, 1, 1]
    assert (reduced.start, reduced.end) == (0.0, 2.0)


@pytest.mark.slow
def test_a_large_clip_reduced_in_threads_matches_its_tracks_reduced_one_by_one(monkeypatch):
    # Above PARALLEL_MIN_KEYS the tracks go to a thread pool: the result must not depend on it. Four CPUs
    # claimed, so a one-CPU runner uses the pool too; the threads that ran a walk are counted.
    monkeypatch.setattr(reduce_module, "_usable_cpus", lambda: 4)
    walkers = set()
    select_one = reduce_module._select_one

    def counted(*args):
        walkers.add(threading.get_ident())
        return select_one(*args)

    monkeypatch.setattr(reduce_module, "_select_one", counted)
    rng = np.random.default_rng(5)
    n = 9_000
    t = np.arange(n) / 120.0
    tracks = []
    for k in range(6):
        tracks.append(
            Track(
                f"r{k}",
                "rotation",
                t,
                make_continuous(
                    from_rotvec(rng.normal(0, 0.02, 3) * t[:, None] + 0.01 * np.sin(t * (k + 1))[:, None])
                ),
            )
        )
        tracks.append(Track(f"t{k}", "translation", t, np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0)))
    tracks.append(Track("s", "scale", t, 1 + 0.1 * np.sin(np.outer(t, [1, 2, 3]))))
    tracks.append(
        Track(
            "step",
            "rotation",
            t,
            np.repeat(make_continuous(from_rotvec(rng.normal(0, 0.5, (n // 300, 3)))), 300, axis=0),
            "STEP",
        )
    )
    clip = Clip("c", tracks)
    bounds = {"max_error_deg": 0.05, "max_error_translation": 0.02, "max_error_scale": 1e-3}
    assert sum(tr.key_count for tr in tracks) >= reduce_module.PARALLEL_MIN_KEYS
    reduced, stats = reduce_clip_with_stats(clip, **bounds)
    assert len(walkers) > 1
    walkers.clear()
    for source, got, stat in zip(tracks, reduced.tracks, stats, strict=True):
        alone, (alone_stat,) = reduce_clip_with_stats(Clip("one", [source]), **bounds)
        np.testing.assert_array_equal(got.times, alone.tracks[0].times)
        np.testing.assert_array_equal(got.values, alone.tracks[0].values)
        assert stat == alone_stat
        assert 1 < got.key_count < source.key_count
    assert walkers == {threading.get_ident()}  # one track alone: the calling thread


def test_the_walk_refuses_arrays_of_the_wrong_shape(walk_backend):
    walk = walk_backend
    times, values = np.arange(4.0), np.tile([0.0, 0, 0, 1], (4, 1))
    points, keep = np.arange(7.0) / 2, np.zeros(4, dtype=np.uint8)
    walk.walk(times, values, points, np.tile([0.0, 0, 0, 1], (7, 1)), keep, True, False, 1e-3, 0.0, 1e-6)
    assert keep.tolist() == [1, 0, 0, 1]
    with pytest.raises(ValueError, match="2n - 1"):
        walk.walk(
            times, values, points[:-1], np.tile([0.0, 0, 0, 1], (6, 1)), keep, True, False, 1e-3, 0.0, 1e-6
        )
    with pytest.raises(ValueError, match="one byte per key"):
        walk.walk(
            times, values, points, np.tile([0.0, 0, 0, 1], (7, 1)), keep[:3], True, False, 1e-3, 0.0, 1e-6
        )
    with pytest.raises(ValueError, match="increasing"):
        walk.errors(
            times,
            values,
            points,
            np.tile([0.0, 0, 0, 1], (7, 1)),
            np.array([0, 3, 2]),
            np.zeros(7),
            True,
            False,
            1e-6,
        )


@pytest.mark.parametrize(
    ("path", "interpolation"), [("rotation", "LINEAR"), ("rotation", "STEP"), ("translation", "LINEAR")]
)
def test_the_errors_the_walk_records_are_those_of_the_kept_keys(path, interpolation, walk_backend):
    walk = walk_backend
    rng = np.random.default_rng(3)
    n = 3_000
    times = np.cumsum(rng.uniform(0.005, 0.02, n))
    if path == "rotation":
        values = make_continuous(
            from_rotvec(np.cumsum(np.cumsum(rng.normal(0, 3e-4, (n, 3)), axis=0), axis=0))
        )
    else:
        values = np.cumsum(np.cumsum(rng.normal(0, 3e-4, (n, 3)), axis=0), axis=0)
    if interpolation == "STEP":
        values = np.repeat(values[::10], 10, axis=0)  # held values: runs of repeats to drop
    points = keys_and_midpoints(times)
    ref = spec_eval.evaluate_many(times, values, interpolation, path, points)
    keep, recorded, recomputed = np.zeros(n, dtype=np.uint8), np.full(2 * n - 1, np.nan), np.empty(2 * n - 1)
    args = (path == "rotation", interpolation == "STEP")
    kept = walk.walk(times, values, points, ref, keep, *args, 0.004, 0.0, 1e-6, recorded)
    assert 2 < kept == keep.sum() < n / 2
    walk.errors(times, values, points, ref, np.flatnonzero(keep), recomputed, *args, 1e-6)
    np.testing.assert_array_equal(recorded, recomputed)
    assert recorded.max() <= 0.004


@pytest.mark.parametrize(
    ("path", "interpolation"), [("rotation", "LINEAR"), ("rotation", "STEP"), ("scale", "LINEAR")]
)
def test_check_values_and_curve_errors_follow_the_glTF_sampler(path, interpolation, walk_backend):
    walk = walk_backend
    rng = np.random.default_rng(8)
    n = 200
    times = np.cumsum(rng.uniform(0.01, 0.1, n))
    if path == "rotation":
        values = make_continuous(from_rotvec(rng.normal(0, 1.0, (n, 3))))  # steps up to ~170 degrees
    else:
        values = rng.normal(1, 0.2, (n, 3))
    points = keys_and_midpoints(times)
    oracle = spec_eval.evaluate_many(times, values, interpolation, path, points)
    got = np.empty_like(oracle)
    args = (path == "rotation", interpolation == "STEP")
    walk.check_values(values, got, n, *args)
    sign = np.where(np.einsum("ij,ij->i", got, oracle) < 0, -1.0, 1.0)[:, None] if path == "rotation" else 1.0
    np.testing.assert_allclose(got * sign, oracle, atol=1e-12)
    # The curve's distance from a moved target: exactly how far the target was moved, point by point.
    moved = oracle.copy()
    moved[:, 0] += np.linspace(0, 1e-3, 2 * n - 1)
    errors = np.empty(2 * n - 1)
    walk.curve_errors(values, moved, errors, n, *args)
    expected = (
        np.linalg.norm(got * sign - moved, axis=1) if path == "rotation" else np.abs(got - moved).max(axis=1)
    )
    np.testing.assert_allclose(errors, expected, atol=1e-12)
    with pytest.raises(ValueError, match="2n - 1"):
        walk.curve_errors(values, moved[:-1], errors, n, *args)
