"""Keyframe reduction with a stated error bound: the fewest keys that keep a channel within the bound.

The bound is checked against the whole source curve, at every source key time and at the midpoint of every
source segment (the source evaluated there with interpolate.sample), with the kept keys interpolated the
way the track declares: slerp for LINEAR rotation, linear for LINEAR translation and scale, held values for
STEP. Errors: rotation, the angle of the relative rotation in degrees; translation and scale, the largest
absolute component difference, in the file's units.

Method: a greedy forward walk: from each kept key, the furthest end whose segment meets the bound, every
candidate checked vectorized against all source points inside it. The walk runs in blocks of BLOCK_KEYS
keys, all blocks of all tracks of one kind advanced together in one numpy batch per step (Python overhead
per step, not per key). Per block: the whole block is probed first (a straight stretch is one check); a
skip table says where every key must stay (runs of noise cost no steps); the end of each segment is found
by interpolation search on the error (chord error grows with the square of a smooth segment's length),
doubling and bisection; long candidates are prescreened at every 8th point, so failing probes are cheap.
A second greedy walk over the kept keys then drops the forced block ends wherever the segment over them
still meets the bound, so a straight million-key track comes out as its two end keys.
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

PRESCREEN_STRIDE = 8
"""Long candidate segments are first checked at every 8th point inside them (see _Checker.__call__)."""

PRESCREEN_MIN_KEYS = 16
"""Average candidate length (keys) from which the prescreen pays for itself."""

GUESSES = 4
"""Interpolation-search guesses per segment end before the walk bisects (see _walk)."""

GUESS_MARGIN = 0.97
"""Guesses aim at this fraction of the bound, so most land just inside it."""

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
        values = track.values
        ref[0::2] = values
        if track.interpolation == "STEP":
            ref[1::2] = values[:-1]
        elif track.interpolation == "LINEAR" and track.path == "rotation":
            ref[1::2] = slerp(values[:-1], values[1:], 0.5)
        elif track.interpolation == "LINEAR":
            ref[1::2] = 0.5 * (values[:-1] + values[1:])
        else:
            ref[1::2] = sample(track, mids)
    else:
        ref = sample(source, points)
    return points, ref


def _fast_errors(path: str, got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """_errors through the chord between sign-aligned unit quaternions (a few passes, not a product):
    the same angles to rounding, for the O(N) checks over every point."""
    if path != "rotation":
        return np.abs(got - ref).max(axis=1)
    dot = np.einsum("ij,ij->i", got, ref)
    diff = got - np.where(dot < 0, -1.0, 1.0)[:, None] * ref
    chord = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    return np.degrees(4.0 * np.arcsin(np.minimum(chord / 2.0, 1.0)))


def channel_error(path: str, got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Error per row in the bound's unit: degrees of the relative rotation for rotation, the largest
    |component difference| otherwise (translation, scale, weights).

    >>> channel_error("scale", np.array([[1.0, 2, 3]]), np.array([[1.0, 2.5, 3]])).tolist()
    [0.5]
    """
    if path == "rotation":
        return angle_between(ref, got, degrees=True)
    return np.abs(got - ref).reshape(got.shape[0], -1).max(axis=1)


class _Checker:
    """Batched test of candidate segments [s, e] of one track against the source points strictly inside."""

    def __init__(
        self, track: Track, points: np.ndarray, ref: np.ndarray, bound: np.ndarray, max_step_deg: float
    ) -> None:
        """track: the candidate keys (several tracks' keys may be concatenated: segments never cross one's
        end); points/ref: key k at 2k, the midpoint after it at 2k + 1; bound: per key, for segments
        starting there."""
        self.times = track.times
        self.values = track.values
        self.rotation = track.path == "rotation"
        self.step = track.interpolation == "STEP"
        self.points = points
        self.ref = ref
        if self.rotation:
            # For sign-aligned unit quaternions the chord |a - b| is 2 sin(angle / 4): exact for tiny angles,
            # where comparing 1 - |dot| against cos(bound / 2) would drown in round-off.
            self.limit = 2.0 * np.sin(np.radians(bound) / 4.0)
            self.min_dot = math.cos(math.radians(min(max_step_deg, MAX_KEY_ANGLE_DEG)) / 2.0)
        else:
            self.limit = np.asarray(bound, dtype=np.float64)

    def _slerp(self, s: np.ndarray, e: np.ndarray, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
        # interpolate.slerp's arithmetic, but the angle and weights' denominators once per segment rather
        # than once per point: the check runs over every point several times, so this is most of the cost.
        # Segments too short to divide by sin(phi) take normalized lerp, as interpolate.slerp does, without
        # sending the whole batch down the slower general path.
        q0, q1 = self.values[s], self.values[e]
        q1 = q1 * np.where(np.einsum("ij,ij->i", q0, q1) < 0, -1.0, 1.0)[:, None]
        phi = 2.0 * np.arctan2(np.linalg.norm(q1 - q0, axis=1), np.linalg.norm(q1 + q0, axis=1))
        small = phi < NLERP_ANGLE
        any_small = bool(small.any())
        if any_small:
            phi = np.where(small, 0.0, phi)
            inv = np.where(small, 1.0, 1.0 / np.sin(np.where(small, 1.0, phi)))
        else:
            inv = 1.0 / np.sin(phi)
        phi_p = phi[seg]
        inv_p = inv[seg]
        a = np.sin((1.0 - u) * phi_p) * inv_p
        b = np.sin(u * phi_p) * inv_p
        if any_small:
            lerp = small[seg]
            a = np.where(lerp, 1.0 - u, a)
            b = np.where(lerp, u, b)
        got = a[:, None] * q0[seg] + b[:, None] * q1[seg]
        if any_small:
            rows = np.flatnonzero(lerp)
            got[rows] /= np.linalg.norm(got[rows], axis=1, keepdims=True)
        return got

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
        return math.sqrt(float(np.einsum("ij,ij->i", got, got).max())) <= self.limit[s]

    def __call__(self, s: np.ndarray, e: np.ndarray) -> np.ndarray:
        """Which segments [s, e] meet the bound; self.ratio then holds each one's worst error over the
        bound (exact where met, at least 1 where not; NaN when not measured), for the walk's guesses."""
        if self.rotation and not self.step and s.size <= 64 and int((e - s).min()) >= 4096:
            self.ratio = np.full(s.size, np.nan)
            return np.array([self._long(int(a), int(b)) for a, b in zip(s, e, strict=True)], dtype=bool)
        if int((e - s).sum()) < PRESCREEN_MIN_KEYS * s.size:
            ok, self.ratio = self._within(s, e, 1)
            return ok
        # Long candidates fail far more often than they pass (the binary search probes past the answer):
        # every PRESCREEN_STRIDE-th point rejects most of them at a fraction of the cost, and only the
        # survivors are checked at every point.
        ok, ratio = self._within(s, e, PRESCREEN_STRIDE)
        survivors = np.flatnonzero(ok)
        if survivors.size:
            ok[survivors], ratio[survivors] = self._within(s[survivors], e[survivors], 1)
        self.ratio = ratio
        return ok

    def middle_key_fits(self, j: np.ndarray) -> np.ndarray:
        """Whether [j, j + 2] meets the bound at key j + 1 (the point it most often fails at): a superset of
        the segments that meet it everywhere, for _next_free, in one gather-free pass."""
        v0, v2 = self.values[j], self.values[j + 2]
        ref = self.ref[2 * j + 2]
        t0 = self.times[j]
        u = (self.times[j + 1] - t0) / (self.times[j + 2] - t0)
        if self.step:
            got = v0
        elif self.rotation:
            got = slerp(v0, v2, u)
        else:
            got = v0 + u[:, None] * (v2 - v0)
        if self.rotation:
            got = got * np.where(np.einsum("ij,ij->i", got, ref) < 0, -1.0, 1.0)[:, None]
            diff = got - ref
            return np.sqrt(np.einsum("ij,ij->i", diff, diff)) <= self.limit[j]
        return np.abs(got - ref).max(axis=1) <= self.limit[j]

    def _within(self, s: np.ndarray, e: np.ndarray, stride: int) -> tuple[np.ndarray, np.ndarray]:
        """Which segments meet the bound at every stride-th point strictly inside them, and their worst
        error there over the bound (inf for a turn past the step limit)."""
        err, offsets = self._inside(s, e, stride, self.ref)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.maximum.reduceat(err, offsets) / self.limit[s]
        ok = ratio <= 1.0
        if self.rotation and not self.step:
            turn = np.abs(np.einsum("ij,ij->i", self.values[s], self.values[e])) > self.min_dot
            ratio[~turn] = np.inf
            ok &= turn
        return ok, ratio

    def _inside(
        self, s: np.ndarray, e: np.ndarray, stride: int, ref_all: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Error (chord for rotations, largest |component difference| otherwise) at every stride-th point
        strictly inside each segment, segment after segment, and where each segment's points start."""
        counts = (2 * (e - s) - 2) // stride + 1  # of the 2(e - s) - 1 midpoints and keys inside
        offsets = np.cumsum(counts) - counts
        idx = (np.arange(int(counts.sum())) - np.repeat(offsets, counts)) * stride + np.repeat(
            2 * s + 1, counts
        )
        seg = np.repeat(np.arange(s.size), counts)
        ref = ref_all[idx]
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
            return np.sqrt(np.einsum("ij,ij->i", diff, diff)), offsets
        return np.abs(got - ref).max(axis=1), offsets

    def errors(self, keep: np.ndarray, starts: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Error at every point (key 2k, midpoint 2k + 1) of the kept keys interpolated, in degrees or
        units; starts: each laid-end-to-end track's first key, where no segment crosses."""
        kept = np.flatnonzero(keep)
        s, e = kept[:-1], kept[1:]
        inside = ~np.isin(e, starts)
        s, e = s[inside], e[inside]
        err = np.zeros(self.points.size)
        if s.size:
            chord, _ = self._inside(s, e, 1, ref)
            counts = 2 * (e - s) - 1
            idx = (
                np.arange(int(counts.sum()))
                - np.repeat(np.cumsum(counts) - counts, counts)
                + np.repeat(2 * s + 1, counts)
            )
            err[idx] = chord
        key_ref = ref[2 * kept]
        if self.rotation:
            sign = np.where(np.einsum("ij,ij->i", self.values[kept], key_ref) < 0, -1.0, 1.0)
            diff = self.values[kept] - sign[:, None] * key_ref
            err[2 * kept] = np.sqrt(np.einsum("ij,ij->i", diff, diff))
            # chord c between unit quaternions <-> rotation angle 4 asin(c / 2)
            return np.degrees(4.0 * np.arcsin(np.minimum(err / 2.0, 1.0)))
        err[2 * kept] = np.abs(self.values[kept] - key_ref).max(axis=1)
        return err


def _mark_ranges(keep: np.ndarray, first: np.ndarray, last: np.ndarray) -> None:
    lengths = last - first + 1
    if lengths.size:
        keep[np.arange(int(lengths.sum())) - np.repeat(np.cumsum(lengths) - lengths - first, lengths)] = True


def _walk(
    keep: np.ndarray,
    cur: np.ndarray,
    limit: np.ndarray,
    check,
    next_free: np.ndarray | None = None,
    whole_first: bool = False,
) -> None:
    """Greedy walk of each run [cur, limit] (indices into keep), all runs advanced in one batch per step.

    check(s, e) tells which candidate segments between indices s and e meet the bound; kept indices are
    set in keep (run ends always). next_free[i]: the first j >= i whose [j, j + 2] meets the bound; the
    walk would keep every key from i to there one check at a time, so it jumps (the same keys kept).
    whole_first: probe each run's end first: a straight run is then one check instead of a doubling
    search (twice the points), and a failing probe costs only its prescreen."""
    cur = cur.copy()
    if next_free is not None:
        jump = np.minimum(next_free[cur], limit)
        _mark_ranges(keep, cur, jump)
        cur = jump
    keep[cur] = True
    keep[limit] = True
    lo = cur + 1  # [i, i + 1] reproduces the source exactly: always a valid segment
    hi = limit + 1  # smallest end known to fail; limit + 1 while none is known
    step = np.full(cur.size, 2)
    expo = np.ones(cur.size, dtype=bool)
    active = cur < limit
    # How far the last good segment of each run was from the bound: a guess for the next probe (below).
    ratio = np.full(cur.size, np.nan) if isinstance(check, _Checker) else None
    tries = np.zeros(cur.size, dtype=np.int64)
    if whole_first and active.any():
        a = np.flatnonzero(active)
        ok = check(cur[a], limit[a])
        lo[a[ok]] = limit[a[ok]]
        hi[a[~ok]] = limit[a[~ok]]
    while True:
        # Finish segments whose end is decided; a chain can finish several in a row only at its run end.
        decided = active & ((lo == limit) | (hi - lo == 1))
        while decided.any():
            cur[decided] = lo[decided]
            keep[cur[decided]] = True
            ended = decided & (cur == limit)
            active &= ~ended
            restart = decided & ~ended
            if next_free is not None:
                r = np.flatnonzero(restart)
                jump = np.minimum(next_free[cur[r]], limit[r])
                moved = jump > cur[r]
                if moved.any():
                    _mark_ranges(keep, cur[r[moved]], jump[moved])
                    cur[r] = jump
                    done = r[cur[r] == limit[r]]
                    active[done] = False
                    restart[done] = False
            lo[restart] = cur[restart] + 1
            hi[restart] = limit[restart] + 1
            step[restart] = 2
            expo[restart] = True
            if ratio is not None:
                ratio[restart] = np.nan
                tries[restart] = 0
            decided = active & (lo == limit)
        if not active.any():
            return
        a = np.flatnonzero(active)
        doubling = np.minimum(np.maximum(cur[a] + step[a], lo[a] + 1), hi[a] - 1)
        cand = np.where(expo[a], doubling, (lo[a] + hi[a]) // 2)
        if ratio is not None:
            # Interpolation search: a smooth curve's chord error grows with the square of the segment's
            # length, so the last good segment's error says about where the bound is reached. At most
            # GUESSES guesses per segment, each inside (lo, hi) so every probe narrows it; then bisection,
            # so the worst case stays logarithmic.
            r = ratio[a]
            guessed = np.isfinite(r) & (r > 0) & (tries[a] < GUESSES)
            span = (lo[a] - cur[a]).astype(np.float64)
            # The first guess aims just inside the bound, the next just outside it, so the two bracket
            # the end closely; later guesses aim at the bound itself.
            aim = np.choose(np.minimum(tries[a], 2), [GUESS_MARGIN, 2.0 - GUESS_MARGIN, 1.0])
            with np.errstate(divide="ignore", invalid="ignore"):
                reach = np.nan_to_num(np.minimum(span * np.sqrt(aim / r), 1e12))
            guess = np.minimum(np.clip(cur[a] + reach.astype(np.int64), lo[a] + 1, hi[a] - 1), limit[a])
            cand = np.where(guessed, guess, cand)
            tries[a[guessed]] += 1
        ok = check(cur[a], cand)
        if ratio is not None:
            ratio[a[ok]] = check.ratio[ok]
        lo[a[ok]] = cand[ok]
        hi[a[~ok]] = cand[~ok]
        grow = a[ok & expo[a]]
        step[grow] *= 2
        expo[a[~ok]] = False


def _next_free(
    n: int, starts: np.ndarray, limits: np.ndarray, check: _Checker, chunk: int = 262144
) -> np.ndarray:
    """next_free for _walk over the runs [starts, limits] of n keys: for each key the first key j at or
    after it whose [j, j + 2] may meet the bound (its middle key fits; the walk checks the rest, so a false
    "may" only shortens a jump, never changes what is kept). A run's last two keys count as free: the walk
    decides there without a check. One gather-free pass over the runs' keys, in chunks to bound memory."""
    free = np.ones(n + 1, dtype=bool)  # free[n]: a sentinel
    lengths = np.maximum(limits - starts - 1, 0)  # j from start to limit - 2
    j = np.arange(int(lengths.sum())) - np.repeat(np.cumsum(lengths) - lengths - starts, lengths)
    for a in range(0, j.size, chunk):
        part = j[a : a + chunk]
        free[part] = check.middle_key_fits(part)
    # The first free index at or after each i: a running minimum from the end.
    index = np.where(free, np.arange(n + 1), n)
    return np.minimum.accumulate(index[::-1])[::-1][:n]


def _greedy_blocks(sizes: list[int], check: _Checker, block: int) -> np.ndarray:
    """Kept-key mask over tracks of these key counts laid end to end: a greedy walk per block of keys
    (every block of every track advanced in one batch per step), then a greedy walk over the forced block
    ends.

    The second walk runs over the kept keys, where only block ends may be dropped: a kept key that is no
    block end (a track's ends among them) splits it into independent runs (batched as the blocks are), so a
    straight track is one run searched exponentially (O(N) points), a noisy one many runs of one check each."""
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    keep = np.zeros(int(offsets[-1]), dtype=bool)
    starts = np.concatenate(
        [o + np.arange(0, n - 1, block) for o, n in zip(offsets[:-1], sizes, strict=True)]
    )
    ends = np.repeat(offsets[1:] - 1, [len(range(0, n - 1, block)) for n in sizes])
    limits = np.minimum(starts + block, ends)
    # A whole block that meets the bound (a straight stretch) is settled by one check; the others get the
    # skip table and the walk.
    whole = check(starts, limits)
    keep[starts] = keep[limits] = True
    rest = np.flatnonzero(~whole)
    if rest.size:
        s, e = starts[rest], limits[rest]
        _walk(keep, s, e, check, _next_free(keep.size, s, e, check))
    kept = np.flatnonzero(keep)
    seams = np.setdiff1d(starts, offsets[:-1])  # block starts inside a track: always kept, maybe needless
    seam = np.zeros(kept.size, dtype=bool)
    seam[np.searchsorted(kept, seams)] = True
    fixed = np.flatnonzero(~seam)
    runs = np.flatnonzero(np.diff(fixed) > 1)
    if runs.size:
        sub = ~seam
        _walk(sub, fixed[runs], fixed[runs + 1], lambda s, e: check(kept[s], kept[e]), whole_first=True)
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
        worst = float(channel_error(track.path, sample(_stored(dense, store), points), ref).max())
        if worst <= bound:
            return dense
        if m >= MAX_SPLINE_SUBDIVISIONS:
            raise UsageError(
                f"track {track.node!r} {track.path}: even {m} LINEAR segments per CUBICSPLINE segment are "
                f"{worst:.3g} off the spline, over the bound {bound:.3g}; give a larger bound"
            )
        m *= 2


@dataclass
class _Prepared:
    """One track made ready for the walk: the keys to choose from and what they must reproduce."""

    track: Track  # the source
    candidates: Track  # the source, or a LINEAR subdivision of a CUBICSPLINE source
    stored: Track  # the candidates as the file will store them
    points: np.ndarray  # candidate key times and midpoints interleaved
    ref: np.ndarray  # the source there
    target: np.ndarray  # what the walk holds the kept keys to: ref, or the stored curve for a bound of 0
    bound: float
    constant: bool


def _check_storage(track: Track, stored: Track, points: np.ndarray, target: np.ndarray, bound: float) -> None:
    """The walk takes every [i, i + 1] as meeting the bound. As stored it may not: rounding moves the keys
    (and can tip a step near 180 degrees the other way). Checked at the keys, and at every midpoint unless
    the keys are well inside the bound and no step is near a half turn (then the midpoints are too: slerp
    of keys moved by e strays at most e / cos(44.4 deg) = 1.4 e for steps up to 177.7 degrees)."""
    key_error = _fast_errors(track.path, stored.values, target[0::2])
    error = np.zeros(points.size)
    error[0::2] = key_error
    far = True
    if 2.0 * key_error.max() <= bound:
        far = False
        if track.path == "rotation" and track.interpolation != "STEP" and stored.key_count > 1:
            far = bool(np.abs(np.einsum("ij,ij->i", stored.values[:-1], stored.values[1:])).min() < 0.02)
    if far:
        error = _fast_errors(track.path, _check_points(stored)[1], target)
    if error.max() > bound:
        k = int(np.argmax(error))
        unit = " deg" if track.path == "rotation" else ""
        where = f"the key at t={points[k]:.9g} s" if k % 2 == 0 else f"t={points[k]:.9g} s between two keys"
        raise UsageError(
            f"track {track.node!r} {track.path}: the values as the file stores them are already "
            f"{error[k]:.3g}{unit} off at {where}, over the bound {bound:.3g}{unit}; raise the bound or "
            "store finer values (--rotation-storage)"
        )


def _prepare(track: Track, bound: float, exact: bool, store: Store | None) -> _Prepared:
    candidates = _spline_as_linear(track, bound, store) if track.interpolation == "CUBICSPLINE" else track
    stored = _stored(candidates, store)
    points, ref = _check_points(candidates, track if candidates is not track else None)
    # For a bound of 0 the stored curve is the reference: "exact" means exact as the file can store it.
    target = _check_points(stored)[1] if exact else ref
    if not exact:
        _check_storage(track, stored, points, target, bound)
    # Constant within the bound? Most tracks are not, and a sparse look says so without a full pass.
    first = stored.values[:1]
    constant = bool(
        channel_error(track.path, np.broadcast_to(first, target[::64].shape), target[::64]).max() <= bound
    )
    if constant:
        constant = bool(_fast_errors(track.path, np.broadcast_to(first, target.shape), target).max() <= bound)
    return _Prepared(track, candidates, stored, points, ref, target, bound, constant)


def _select(prepared: list[_Prepared], max_step_deg: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(kept-key mask, error at every check point as stored) per prepared track. Tracks of one kind (path
    and interpolation) are walked together, their keys laid end to end, so a clip of many short tracks
    costs as few numpy steps as one long track."""
    out: list[tuple[np.ndarray, np.ndarray]] = [(np.zeros(0, dtype=bool), np.zeros(0))] * len(prepared)
    groups: dict[tuple[str, str], list[int]] = {}
    for i, p in enumerate(prepared):
        if p.constant:
            # Constant within the bound: glTF allows a one-key sampler, and the writer handles it.
            keep = np.zeros(p.candidates.key_count, dtype=bool)
            keep[0] = True
            first = np.broadcast_to(p.stored.values[:1], p.ref.shape)
            out[i] = keep, channel_error(p.track.path, first, p.ref)
        else:
            groups.setdefault((p.track.path, p.stored.interpolation), []).append(i)
    for (path, interpolation), members in groups.items():
        parts = [prepared[i] for i in members]
        sizes = [p.candidates.key_count for p in parts]
        # Between two tracks' keys sits one unused point (never inside a segment), so key k stays at 2k.
        filler = np.zeros((1, parts[0].target.shape[1]))
        points = np.concatenate([x for p in parts for x in (p.points, np.zeros(1))][:-1])
        target = np.concatenate([x for p in parts for x in (p.target, filler)][:-1])
        laid = Track.trusted(
            "", path, np.concatenate([p.candidates.times for p in parts]),
            np.concatenate([p.stored.values for p in parts]), interpolation,
        )  # fmt: skip
        bound = np.repeat([p.bound for p in parts], sizes)
        check = _Checker(laid, points, target, bound, max_step_deg)
        keep = _greedy_blocks(sizes, check, BLOCK_KEYS)
        ref = (
            target
            if all(p.target is p.ref for p in parts)
            else np.concatenate([x for p in parts for x in (p.ref, filler)][:-1])
        )
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        errors = check.errors(keep, offsets[1:-1], ref)
        for k, i in enumerate(members):
            a, b = offsets[k], offsets[k + 1]
            out[i] = keep[a:b], errors[2 * a : 2 * b - 1]
    return out


def _finish(p: _Prepared, keep: np.ndarray) -> Track:
    """The reduced track, with the source's values (the writer stores them as the walk judged them)."""
    track, candidates = p.track, p.candidates
    interpolation = "LINEAR" if track.interpolation == "CUBICSPLINE" else track.interpolation
    return Track.trusted(
        track.node, track.path, candidates.times[keep], candidates.values[keep], interpolation, track.target
    )


def _prepared_for(track: Track, bounds: dict[str, float | None], store: Store | None) -> _Prepared | None:
    """The track made ready for the walk, or None when it stays as it is: no bound for its path, fewer
    than two keys, weights, or a spline under a bound of 0 (no LINEAR track is an exact copy of one)."""
    bound = _bound_for(track, bounds["rotation"], bounds["translation"], bounds["scale"])
    if bound is None or track.key_count < 2 or track.path == "weights":
        return None
    exact = bounds[track.path] == 0
    if exact and track.interpolation == "CUBICSPLINE":
        return None
    return _prepare(track, bound, exact, store)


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
    bounds = {"rotation": max_error_deg, "translation": max_error_translation, "scale": max_error_scale}
    prepared = _prepared_for(track, bounds, store)
    if prepared is None:
        return track
    return _finish(prepared, _select([prepared], max_step_deg)[0][0])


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
    prepared: dict[int, _Prepared] = {}
    for i, track in enumerate(clip.tracks):
        ready = _prepared_for(track, bounds, store)
        if ready is not None:
            prepared[i] = ready
    selected = dict(zip(prepared, _select(list(prepared.values()), max_step_deg), strict=True))
    tracks: list[Track] = []
    stats: list[ReductionStats] = []
    for i, track in enumerate(clip.tracks):
        if i in prepared:
            keep, err = selected[i]
            out = _finish(prepared[i], keep)
            worst, rms = float(err.max()), float(np.sqrt(np.mean(err * err)))
        else:
            out, worst, rms = track, 0.0, 0.0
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
