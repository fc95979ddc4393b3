"""Keyframe reduction with a stated error bound: the fewest keys that keep a channel within the bound.

The bound is checked against the whole source curve, at every source key time and at the midpoint of every
source segment (the source evaluated there with interpolate.sample), with the kept keys interpolated the
way the track declares: slerp for LINEAR rotation, linear for LINEAR translation and scale, held values for
STEP. Errors: rotation, the angle of the relative rotation in degrees; translation and scale, the largest
absolute component difference, in the file's units.

Method: a greedy forward walk that grows each segment by exponential then binary search of its end, every
candidate checked vectorized against all source points inside it (O(N log N)). To keep Python overhead off
tracks that keep almost every key, the walk runs in blocks of BLOCK_KEYS keys, all blocks advanced together
in one numpy batch per step; a second greedy walk over the kept keys then drops the forced block ends
wherever the segment over them still meets the bound (exponential search over block ends, so a straight
million-key track still comes out as its two end keys after O(N) checked points).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import UsageError
from .interpolate import NLERP_ANGLE, sample, slerp
from .model import Clip, Track
from .rotations import angle_between, make_continuous

Store = Callable[[str, np.ndarray], np.ndarray]
"""store(path, values) -> the values as the output file will decode them (float32 rounding, or normalized
integers for rotations). The kept keys are judged by those values, so the bound holds in the file."""

MAX_SPLINE_SUBDIVISIONS = 64
"""A CUBICSPLINE segment becomes at most this many LINEAR segments before reduction picks keys from them."""

ZERO_TOLERANCE_DEG = 1e-5
"""Rotation bound used for max_error 0: well above float64 round-off, far below float32 storage error."""

ZERO_TOLERANCE_RELATIVE = 1e-7
"""Translation/scale bound for max_error 0, times the largest |component| of the track (at least 1 unit)."""

MAX_KEY_ANGLE_DEG = 179.99
"""Consecutive kept rotations stay below this: at 180 degrees slerp's short arc is undefined, and near it
float32 storage could flip which way a player turns."""

BLOCK_KEYS = 1024
"""Keys per block of the batched greedy walk: few numpy calls per block step, yet many blocks per batch."""


@dataclass(frozen=True)
class ReductionStats:
    """Keys in and out and the error reached over the check points (degrees, or file units).

    >>> ReductionStats("hips", "rotation", 600, 40, 0.049, 0.02).keys_out
    40
    """

    node: str
    path: str
    keys_in: int
    keys_out: int
    max_error: float
    rms_error: float


def _bound_for(
    track: Track,
    max_error_deg: float | None,
    max_error_translation: float | None,
    max_error_scale: float | None,
) -> float | None:
    """The bound for this track's path, raised to the round-off tolerance (so 0 means 'exact')."""
    bound = {"rotation": max_error_deg, "translation": max_error_translation, "scale": max_error_scale}.get(
        track.path
    )
    if bound is None:
        return None
    if not (math.isfinite(bound) and bound >= 0):
        raise ValueError(f"track {track.node!r} {track.path}: max error must be >= 0, got {bound!r}")
    if track.path == "rotation":
        return max(bound, ZERO_TOLERANCE_DEG)
    scale = max(1.0, float(np.abs(track.values).max()))
    return max(bound, ZERO_TOLERANCE_RELATIVE * scale)


def _check_points(track: Track, source: Track | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Key times and segment midpoints of track interleaved (key k at 2k, midpoint k at 2k+1), with the
    values of source there (source defaults to track itself, whose key values are then taken as stored)."""
    times = track.times
    n = times.size
    mids = 0.5 * (times[:-1] + times[1:])
    points = np.empty(2 * n - 1)
    points[0::2] = times
    points[1::2] = mids
    if source is None:
        ref = np.empty((2 * n - 1, track.values.shape[1]))
        ref[0::2] = track.values
        ref[1::2] = sample(track, mids)
    else:
        ref = sample(source, points)
    return points, ref


def _errors(path: str, got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Error per point in the bound's unit: degrees for rotation, max |component difference| otherwise."""
    if path == "rotation":
        return angle_between(ref, got, degrees=True)
    return np.abs(got - ref).max(axis=1)


class _Checker:
    """Batched test of candidate segments [s, e] of one track against the source points strictly inside."""

    def __init__(
        self, track: Track, points: np.ndarray, ref: np.ndarray, bound: float, max_step_deg: float
    ) -> None:
        self.times = track.times
        self.values = track.values
        self.rotation = track.path == "rotation"
        self.step = track.interpolation == "STEP"
        self.points = points
        self.ref = ref
        if self.rotation:
            # For sign-aligned unit quaternions the chord |a - b| is 2 sin(angle / 4): exact for tiny angles,
            # where comparing 1 - |dot| against cos(bound / 2) would drown in round-off.
            self.limit = 2.0 * math.sin(math.radians(bound) / 4.0)
            self.min_dot = math.cos(math.radians(min(max_step_deg, MAX_KEY_ANGLE_DEG)) / 2.0)
        else:
            self.limit = bound

    def _slerp(self, s: np.ndarray, e: np.ndarray, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
        # interpolate.slerp's arithmetic, but the angle and weights' denominators once per segment rather
        # than once per point: the check runs over every point several times, so this is most of the cost.
        q0, q1 = self.values[s], self.values[e]
        q1 = q1 * np.where(np.einsum("ij,ij->i", q0, q1) < 0, -1.0, 1.0)[:, None]
        phi = 2.0 * np.arctan2(np.linalg.norm(q1 - q0, axis=1), np.linalg.norm(q1 + q0, axis=1))
        small = phi < NLERP_ANGLE
        if small.any():
            return slerp(q0[seg], q1[seg], u)
        phi_p = phi[seg]
        inv = (1.0 / np.sin(phi))[seg]
        return (np.sin((1.0 - u) * phi_p) * inv)[:, None] * q0[seg] + (np.sin(u * phi_p) * inv)[:, None] * q1[
            seg
        ]

    def _long(self, s: int, e: int) -> bool:
        """One long rotation segment checked on slices of the source points (no index gathers)."""
        q0, q1 = self.values[s], self.values[e]
        if q0 @ q1 < 0:
            q1 = -q1
        if not abs(q0 @ q1) > self.min_dot:
            return False
        sl = slice(2 * s + 1, 2 * e)
        t0 = self.times[s]
        u = (self.points[sl] - t0) / (self.times[e] - t0)
        ref = self.ref[sl]
        phi = 2.0 * math.atan2(float(np.linalg.norm(q1 - q0)), float(np.linalg.norm(q1 + q0)))
        if phi < NLERP_ANGLE:
            got = slerp(np.broadcast_to(q0, (u.size, 4)), np.broadcast_to(q1, (u.size, 4)), u)
        else:
            inv = 1.0 / math.sin(phi)
            a = np.sin((1.0 - u) * phi)
            a *= inv
            b = np.sin(u * phi)
            b *= inv
            got = np.multiply.outer(a, q0)
            got += np.multiply.outer(b, q1)
        sign = np.where(np.einsum("ij,ij->i", got, ref) < 0, -1.0, 1.0)
        got *= sign[:, None]
        got -= ref
        return math.sqrt(float(np.einsum("ij,ij->i", got, got).max())) <= self.limit

    def __call__(self, s: np.ndarray, e: np.ndarray) -> np.ndarray:
        if self.rotation and not self.step and s.size <= 64 and int((e - s).min()) >= 4096:
            return np.array([self._long(int(a), int(b)) for a, b in zip(s, e, strict=True)], dtype=bool)
        counts = 2 * (e - s) - 1  # midpoints and keys strictly between keys s and e
        offsets = np.cumsum(counts) - counts
        idx = np.arange(int(counts.sum())) - np.repeat(offsets - (2 * s + 1), counts)
        seg = np.repeat(np.arange(s.size), counts)
        ref = self.ref[idx]
        if self.step:
            got = self.values[s][seg]
        else:
            t0 = self.times[s][seg]
            u = (self.points[idx] - t0) / (self.times[e][seg] - t0)
            if self.rotation:
                got = self._slerp(s, e, seg, u)
            else:
                v0, v1 = self.values[s][seg], self.values[e][seg]
                got = v0 + u[:, None] * (v1 - v0)
        if self.rotation:
            sign = np.where(np.einsum("ij,ij->i", got, ref) < 0, -1.0, 1.0)
            diff = got - sign[:, None] * ref
            err2 = np.einsum("ij,ij->i", diff, diff)
            ok = np.sqrt(np.maximum.reduceat(err2, offsets)) <= self.limit
        else:
            err = np.abs(got - ref).max(axis=1)
            ok = np.maximum.reduceat(err, offsets) <= self.limit
        if self.rotation and not self.step:
            ok &= np.abs(np.einsum("ij,ij->i", self.values[s], self.values[e])) > self.min_dot
        return ok


def _walk(keep: np.ndarray, cur: np.ndarray, limit: np.ndarray, check) -> None:
    """Greedy walk of each run [cur, limit] (indices into keep), all runs advanced in one batch per step.

    check(s, e) tells which candidate segments between indices s and e meet the bound; kept indices are
    set in keep (run ends always)."""
    cur = cur.copy()
    keep[cur] = True
    keep[limit] = True
    lo = cur + 1  # [i, i + 1] reproduces the source exactly: always a valid segment
    hi = limit + 1  # smallest end known to fail; limit + 1 while none is known
    step = np.full(cur.size, 2)
    expo = np.ones(cur.size, dtype=bool)
    active = np.ones(cur.size, dtype=bool)
    while True:
        # Finish segments whose end is decided; a chain can finish several in a row only at its run end.
        decided = active & ((lo == limit) | (hi - lo == 1))
        while decided.any():
            cur[decided] = lo[decided]
            keep[cur[decided]] = True
            ended = decided & (cur == limit)
            active &= ~ended
            restart = decided & ~ended
            lo[restart] = cur[restart] + 1
            hi[restart] = limit[restart] + 1
            step[restart] = 2
            expo[restart] = True
            decided = active & (lo == limit)
        if not active.any():
            return
        a = np.flatnonzero(active)
        cand = np.where(expo[a], np.minimum(cur[a] + step[a], limit[a]), (lo[a] + hi[a]) // 2)
        ok = check(cur[a], cand)
        lo[a[ok]] = cand[ok]
        hi[a[~ok]] = cand[~ok]
        grow = a[ok & expo[a]]
        step[grow] *= 2
        expo[a[~ok]] = False


def _greedy_blocks(n: int, check: _Checker, block: int) -> np.ndarray:
    """Kept-key mask: greedy walk per block of keys, then a greedy walk over the forced block ends.

    The second walk runs over the kept keys, where only block ends may be dropped: a kept key that is no
    block end splits it into independent runs (batched as the blocks are), so a straight track is one run
    searched exponentially (O(N) points), a noisy one many runs of one check each."""
    keep = np.zeros(n, dtype=bool)
    starts = np.arange(0, n - 1, block)
    _walk(keep, starts, np.minimum(starts + block, n - 1), check)
    kept = np.flatnonzero(keep)
    seam = np.zeros(kept.size, dtype=bool)
    seam[np.searchsorted(kept, starts[1:])] = True  # block ends are block starts, always kept
    fixed = np.flatnonzero(~seam)
    runs = np.flatnonzero(np.diff(fixed) > 1)
    if runs.size:
        sub = ~seam
        _walk(sub, fixed[runs], fixed[runs + 1], lambda s, e: check(kept[s], kept[e]))
        keep[kept[~sub]] = False
    return keep


def _stored(track: Track, store: Store | None) -> Track:
    if store is None:
        return track
    return Track.trusted(
        track.node,
        track.path,
        track.times,
        store(track.path, track.values),
        track.interpolation,
        track.target,
    )


def _spline_as_linear(track: Track, bound: float, store: Store | None) -> Track:
    """A LINEAR track on a subdivision of the CUBICSPLINE's segments that follows the spline within bound.

    Each segment is split in m equal parts (m = 2, 4, ... up to MAX_SPLINE_SUBDIVISIONS) until every new
    segment meets the bound at its ends and midpoint; source key times and midpoints stay on the grid."""
    times = track.times
    m = 2
    while True:
        u = np.arange(m) / m
        grid = np.append((times[:-1, None] + np.diff(times)[:, None] * u).ravel(), times[-1])
        values = sample(track, grid)
        if track.path == "rotation":
            values = make_continuous(values)
        dense = Track.trusted(track.node, track.path, grid, values, "LINEAR", track.target)
        points, ref = _check_points(dense, track)
        worst = float(_errors(track.path, sample(_stored(dense, store), points), ref).max())
        if worst <= bound:
            return dense
        if m >= MAX_SPLINE_SUBDIVISIONS:
            raise UsageError(
                f"track {track.node!r} {track.path}: even {m} LINEAR segments per CUBICSPLINE segment are "
                f"{worst:.3g} off the spline, over the bound {bound:.3g}; give a larger bound"
            )
        m *= 2


def _reduce(
    track: Track, bound: float, exact: bool, max_step_deg: float, store: Store | None
) -> tuple[Track, np.ndarray]:
    """(the reduced track, with the source's values; its error at every check point as the file stores it)."""
    candidates = _spline_as_linear(track, bound, store) if track.interpolation == "CUBICSPLINE" else track
    stored = _stored(candidates, store)
    points, ref = _check_points(candidates, track if candidates is not track else None)
    # For a bound of 0 the stored curve is the reference: "exact" means exact as the file can store it.
    target = _check_points(stored)[1] if exact else ref
    n = candidates.key_count
    key_error = _errors(track.path, stored.values, target[0::2])
    if key_error.max() > bound:
        k = int(np.argmax(key_error))
        raise UsageError(
            f"track {track.node!r} {track.path}: the file's value storage alone is {key_error[k]:.3g} off at "
            f"the key at t={candidates.times[k]:.9g}, over the bound {bound:.3g}; give a larger bound or a "
            "finer storage"
        )
    spread = _errors(track.path, np.broadcast_to(stored.values[:1], target.shape), target)
    if spread.max() <= bound:
        # Constant within the bound: glTF allows a one-key sampler, and the writer handles it.
        keep = np.zeros(n, dtype=bool)
        keep[0] = True
    else:
        check = _Checker(stored, points, target, bound, max_step_deg)
        keep = _greedy_blocks(n, check, BLOCK_KEYS)
    interpolation = "LINEAR" if track.interpolation == "CUBICSPLINE" else track.interpolation
    out = Track.trusted(
        track.node, track.path, candidates.times[keep], candidates.values[keep], interpolation, track.target
    )
    stored_out = Track.trusted(out.node, out.path, out.times, stored.values[keep], interpolation, out.target)
    return out, _errors(track.path, sample(stored_out, points), ref)


def _reducible(track: Track, bound: float | None) -> bool:
    return bound is not None and track.key_count >= 2 and track.path != "weights"


def reduce_track(
    track: Track,
    *,
    max_error_deg: float | None = None,
    max_error_translation: float | None = None,
    max_error_scale: float | None = None,
    max_step_deg: float = MAX_KEY_ANGLE_DEG,
    store: Store | None = None,
) -> Track:
    """The fewest keys (greedy) that reproduce the track within the bound for its path.

    Checked at every source key time and segment midpoint, interpolated as the output declares (a
    CUBICSPLINE track comes out LINEAR, its keys picked from a subdivision of the spline). First and last
    keys are kept; a channel constant within the bound becomes one key. Consecutive kept rotations are less
    than max_step_deg (at most MAX_KEY_ANGLE_DEG) apart. Bounds: degrees (relative rotation angle) for
    rotation, absolute component difference in the file's units for translation and scale; 0 means exact
    within ZERO_TOLERANCE_DEG or ZERO_TOLERANCE_RELATIVE (of the stored values, with store). No bound for
    the track's path, or a weights track: the track is returned unchanged.

    >>> t = Track("n", "translation", [0.0, 1.0, 2.0, 3.0], [[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0]])
    >>> reduce_track(t, max_error_translation=0).times
    array([0., 2., 3.])
    """
    bound = _bound_for(track, max_error_deg, max_error_translation, max_error_scale)
    if not _reducible(track, bound):
        return track
    exact = {"rotation": max_error_deg, "translation": max_error_translation, "scale": max_error_scale}[
        track.path
    ] == 0
    return _reduce(track, bound, exact, max_step_deg, store)[0]  # type: ignore[arg-type]


def reduce_clip_with_stats(
    clip: Clip,
    *,
    max_error_deg: float | None = None,
    max_error_translation: float | None = None,
    max_error_scale: float | None = None,
    max_step_deg: float = MAX_KEY_ANGLE_DEG,
    store: Store | None = None,
) -> tuple[Clip, list[ReductionStats]]:
    """reduce_track() every track, with keys in/out and max/RMS error over the check points per track.

    The errors are those of the values as stored (with store), against the source. Tracks left unchanged
    report their error as 0.

    >>> c = Clip("c", [Track("n", "scale", [0.0, 1.0, 2.0], [[1, 1, 1], [2, 2, 2], [3, 3, 3]])])
    >>> reduced, stats = reduce_clip_with_stats(c, max_error_scale=0.001)
    >>> stats[0].keys_in, stats[0].keys_out, stats[0].max_error < 1e-12
    (3, 2, True)
    """
    bounds = {"rotation": max_error_deg, "translation": max_error_translation, "scale": max_error_scale}
    tracks: list[Track] = []
    stats: list[ReductionStats] = []
    for track in clip.tracks:
        bound = _bound_for(track, max_error_deg, max_error_translation, max_error_scale)
        if not _reducible(track, bound):
            out, worst, rms = track, 0.0, 0.0
        else:
            exact = bounds[track.path] == 0
            out, err = _reduce(track, bound, exact, max_step_deg, store)  # type: ignore[arg-type]
            worst, rms = float(err.max()), float(np.sqrt(np.mean(err * err)))
        tracks.append(out)
        stats.append(ReductionStats(track.node, track.path, track.key_count, out.key_count, worst, rms))
    _keep_clip_span(clip, tracks, stats)
    return Clip(clip.name, tracks), stats


def _keep_clip_span(clip: Clip, tracks: list[Track], stats: list[ReductionStats]) -> None:
    """A clip's length is its tracks' key range: when one-key channels shortened it, the longest source
    track that spans the clip keeps its last key too (a held pose stays as long as it was)."""
    if not tracks or (min(t.times[0] for t in tracks), max(t.times[-1] for t in tracks)) == (
        clip.start,
        clip.end,
    ):
        return
    spanning = [i for i, t in enumerate(clip.tracks) if t.times[-1] == clip.end and tracks[i].key_count == 1]
    if not spanning:
        return
    i = max(spanning, key=lambda j: clip.tracks[j].duration)
    one = tracks[i]
    tracks[i] = Track.trusted(
        one.node, one.path, np.append(one.times, clip.end), np.repeat(one.values, 2, axis=0),
        one.interpolation, one.target,
    )  # fmt: skip
    s = stats[i]
    stats[i] = ReductionStats(s.node, s.path, s.keys_in, 2, s.max_error, s.rms_error)


def reduce_clip(
    clip: Clip,
    *,
    max_error_deg: float | None = None,
    max_error_translation: float | None = None,
    max_error_scale: float | None = None,
    max_step_deg: float = MAX_KEY_ANGLE_DEG,
    store: Store | None = None,
) -> Clip:
    """reduce_clip_with_stats() without the statistics.

    >>> c = Clip("c", [Track("n", "scale", [0.0, 1.0, 2.0], [[1, 1, 1], [1, 1, 1], [1, 1, 1]])])
    >>> reduce_clip(c, max_error_scale=0).tracks[0].times  # constant; the clip keeps its length
    array([0., 2.])
    """
    return reduce_clip_with_stats(
        clip,
        max_error_deg=max_error_deg,
        max_error_translation=max_error_translation,
        max_error_scale=max_error_scale,
        max_step_deg=max_step_deg,
        store=store,
    )[0]
