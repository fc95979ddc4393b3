"""The reduction walk of quatconv/core/_walk.c in numpy, for installs where the C module could not be built.

quatconv/core/walk_backend.py picks this module when the compiled one is missing (or QUATCONV_WALK=numpy),
so an install without a C compiler still reduces keyframes, only more slowly. It has the C module's four
functions with the same positional arguments, the same checks and messages (only a wrong argument count
is worded by Python instead of CPython's argument parser), and the same results: the same kept keys and
the same errors, bit for bit.

Why bit for bit and not merely close: the walk decides every key by comparing an error with the bound,
so an error one rounding away can keep another key, and a file would then depend on whether a compiler
was present. Every value is therefore computed with the C code's operations in the C code's order: no
fused multiply-adds (the C is built with -ffp-contract=off), sums from left to right, a reciprocal
multiplied wherever the C multiplies by one. numpy's + - * / and sqrt round as C's do. np.sin on float64
calls the C library's sin in numpy 1.25 and later, the sin math.sin and the C module call; a numpy whose
sin is vectorised (older ones on AVX-512 machines, maybe later ones) rounds some values differently, so
at import _sin is checked against math.sin on a sample and, should they differ, replaced by math.sin
value by value (slow but exact). np.arctan2 does differ (on AVX-512 machines it is a vectorised
approximation), so each segment's angle comes from math.atan2, once per segment.

The walk itself is the C one (see its comments): from each kept key, the end of the next segment is
searched from the previous segment's length, galloping away from it, then bisecting; a candidate fits
when every check point strictly inside it is within the bound. Which candidates the search tries decides
the keys (a segment that fails can be followed by a longer one that fits), so the search is mirrored
step for step. The C looks at every 8th point of a long candidate first; that only makes a failing
candidate fail sooner (a candidate fits only if all its points do, in whatever order they are looked
at), so here it is a speed choice too. How the work is done differs, not what comes out:

- A short candidate is checked in Python floats, point by point, stopping at the first point over the
  bound as the C does (numpy's cost per call would be more than the whole check); a longer one in numpy,
  a chunk of points per pass, stopping after the first chunk with a point over, and one comparison per
  chunk: its worst point's (see _Walker.within).
- Where the search would try [s, s + 2] first and that fails, the C keeps s + 1 and starts again there:
  a run of keys that must all stay. Those first tries are made for a block of keys at once, in one numpy
  pass, and the walk jumps to the end of the run.
- The errors walk(err=...) reports are computed once the keys are chosen, for all kept segments in one
  pass; the C records each point's error as it checks it. Both are point_error of the same segments.
"""

from __future__ import annotations

import math
import operator
import sys
from dataclasses import dataclass
from typing import SupportsFloat, SupportsIndex, TypeGuard, cast

import numpy as np

PRESCREEN_MIN_POINTS = 256
"""Candidates with at least this many points inside are looked at every PRESCREEN_STRIDE-th point first
(the C from 33: here a look costs a numpy pass, which pays only on longer candidates)."""

PRESCREEN_STRIDE = 8
"""The C's prescreen stride; its first point is the 5th inside the candidate (offset 4)."""

CHUNK_POINTS = 8192
"""Points of one candidate evaluated per numpy pass: a failing candidate stops after the chunk where it
fails, and the temporaries stay in cache."""

PYTHON_MAX_POINTS = 48
"""Candidates with at most this many points inside are checked in Python floats, one point at a time:
below about that, numpy's cost per call is more than Python's per point."""

RUN_BLOCK = 8192
"""Keys whose [s, s + 2] is tried in one numpy pass, when the walk meets a run of keys that must stay."""

_HEAPTYPE = 1 << 9  # Py_TPFLAGS_HEAPTYPE: a class defined in Python; its C name has no module prefix

Value = float | np.ndarray  # one segment's quantity, or one per point when many segments are evaluated


def _libm_sin(x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """math.sin of every value (the C library's sin; NaN for an infinity, as C's sin gives)."""
    values = [math.sin(v) if math.isfinite(v) else math.nan for v in x.ravel().tolist()]
    result = np.array(values, dtype=np.float64).reshape(x.shape)
    if out is None:
        return result
    out[...] = result
    return out


def _numpy_sin_is_libm() -> bool:
    """Whether np.sin gives math.sin's value for a spread of the angles the walk takes sines of."""
    x = np.concatenate([np.linspace(0.0, math.pi, 3001), np.geomspace(1e-12, 1.0, 1001)])
    return bool(np.array_equal(np.sin(x), _libm_sin(x)))


_sin = np.sin if _numpy_sin_is_libm() else _libm_sin
"""The sine of the per-point weights and of each segment's angle: np.sin, or math.sin where they differ."""


# ----------------------------------------------------------------------------------------------------
# Arguments, read the way PyArg_ParseTuple reads them in quatconv/core/_walk.c


def _type_name(obj: object) -> str:
    """The type's name as CPython's argument parser prints it (tp_name: numpy.ndarray, bytes)."""
    kind = type(obj)
    if kind.__module__ == "builtins" or kind.__flags__ & _HEAPTYPE:
        return kind.__name__
    return f"{kind.__module__}.{kind.__qualname__}"


def _read_bytes(obj: object) -> np.ndarray:
    """'y*': any C-contiguous buffer, as its bytes. np.frombuffer asks for the buffer as y* does
    (PyBUF_SIMPLE), so a list or a non-contiguous array fails with the very same exception."""
    return np.frombuffer(obj, dtype=np.uint8)  # type: ignore[call-overload]


def _write_bytes(obj: object, position: int) -> np.ndarray:
    """'w*': a writable C-contiguous buffer, as its bytes; anything else is CPython's TypeError."""
    try:
        raw = np.frombuffer(obj, dtype=np.uint8)  # type: ignore[call-overload]
    except (TypeError, ValueError, BufferError):
        raw = None
    if raw is None or not raw.flags.writeable:
        name = "None" if obj is None else _type_name(obj)
        raise TypeError(f"argument {position} must be read-write bytes-like object, not {name}")
    return raw


def _error_output(obj: object) -> np.ndarray:
    """walk's err: PyObject_GetBuffer(PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS), whose own errors pass."""
    raw = np.frombuffer(obj, dtype=np.uint8)  # type: ignore[call-overload]
    if not raw.flags.writeable:
        if isinstance(obj, np.ndarray):
            raise ValueError("buffer source array is read-only")
        raise BufferError("Object is not writable.")
    return raw


def _has_float(obj: object) -> TypeGuard[SupportsFloat]:
    """obj's type has __float__ (looked up on the type, as C's nb_float slot is)."""
    return hasattr(type(obj), "__float__")


def _has_index(obj: object) -> TypeGuard[SupportsIndex]:
    """obj's type has __index__ (looked up on the type, as C's nb_index slot is)."""
    return hasattr(type(obj), "__index__")


def _real(obj: object) -> float:
    """'d': PyFloat_AsDouble, a float, or anything with __float__ or __index__ (not a str, unlike float())."""
    if isinstance(obj, float):
        return float.__float__(obj)  # a float subclass's own __float__ is not asked
    if _has_float(obj):
        return float(obj)
    if _has_index(obj):
        return float(operator.index(obj))
    raise TypeError(f"must be real number, not {_type_name(obj)}")


def _ssize(obj: object) -> int:
    """'n': __index__, within Py_ssize_t."""
    # operator.index raises CPython's own TypeError for an object without __index__, as the C's 'n' does.
    value = operator.index(cast("SupportsIndex", obj))
    if not -sys.maxsize - 1 <= value <= sys.maxsize:
        raise OverflowError("Python int too large to convert to C ssize_t")
    return value


def _doubles(raw: np.ndarray) -> np.ndarray:
    """The whole float64 values in a buffer's bytes (as the C divides its length by 8)."""
    return raw[: raw.size // 8 * 8].view(np.float64)


# ----------------------------------------------------------------------------------------------------
# Scalar arithmetic as C does it: Python floats are C doubles, but x / 0.0 raises instead of giving inf.


def _inverse(x: float) -> float:
    """1.0 / x with IEEE semantics: +-inf for +-0, NaN for NaN."""
    return 1.0 / x if x else math.copysign(math.inf, x)


def _sum_columns(x: np.ndarray) -> np.ndarray:
    """x[:, 0] + x[:, 1] + ... from left to right, as the C's loops add components."""
    if x.shape[1] == 1:
        return x[:, 0].copy()
    total = x[:, 0] + x[:, 1]
    for c in range(2, x.shape[1]):
        total += x[:, c]
    return total


def _atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The C library's atan2 for every pair (np.arctan2 may round differently)."""
    return np.fromiter(map(math.atan2, y.tolist(), x.tolist()), dtype=np.float64, count=y.size)


def _slerp_setup(a: list[float], b: list[float], nlerp_phi: float) -> tuple[list[float], float, float, bool]:
    """segment_init's rotation part in Python floats: b in a's hemisphere, the angle between them (from
    the two chords, the C library's atan2), 1 / sin of it, and whether normalized lerp replaces slerp."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    if a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3 < 0:
        b0, b1, b2, b3 = -b0, -b1, -b2, -b3  # the C's sign * b[i], exactly
    m0, m1, m2, m3 = b0 - a0, b1 - a1, b2 - a2, b3 - a3
    p0, p1, p2, p3 = b0 + a0, b1 + a1, b2 + a2, b3 + a3
    phi = 2.0 * math.atan2(
        math.sqrt(m0 * m0 + m1 * m1 + m2 * m2 + m3 * m3), math.sqrt(p0 * p0 + p1 * p1 + p2 * p2 + p3 * p3)
    )
    nlerp = phi < nlerp_phi
    return [b0, b1, b2, b3], phi, 1.0 if nlerp else _inverse(math.sin(phi)), nlerp


# ----------------------------------------------------------------------------------------------------
# The track and its segments


@dataclass
class _Track:
    """One call's arrays (views of the caller's buffers) and settings, as the C's Track holds them."""

    n: int
    dim: int
    rotation: bool
    step: bool
    times: np.ndarray  # (n,)
    values: np.ndarray  # (n, dim)
    points: np.ndarray  # (2n - 1,): key k at 2k, the midpoint after it at 2k + 1
    ref: np.ndarray  # (2n - 1, dim): the source at the points
    nlerp_phi: float = 0.0


def _parse_track(
    times: np.ndarray, values: np.ndarray, points: np.ndarray, ref: np.ndarray, rotation: bool, step: bool
) -> _Track:
    """The C's parse_track: the same checks in the same order, on the buffers' lengths in bytes."""
    n = times.size // 8
    if n < 2:
        raise ValueError("_walk: a track needs at least 2 keys")
    if values.size % (n * 8):
        raise ValueError("_walk: values do not divide into one row per key")
    dim = values.size // (n * 8)
    if dim < 1 or dim > 4 or (rotation and dim != 4):
        raise ValueError(f"_walk: expected 1-4 components per key (4 for rotations), got {dim}")
    if points.size != (2 * n - 1) * 8 or ref.size != (2 * n - 1) * dim * 8:
        raise ValueError("_walk: expected 2n - 1 check points and reference rows")
    return _Track(
        n,
        dim,
        rotation,
        step,
        _doubles(times),
        _doubles(values).reshape(n, dim),
        _doubles(points),
        _doubles(ref).reshape(2 * n - 1, dim),
    )


@dataclass
class _Segment:
    """The C's Segment, the interpolation of [s, e] computed once per candidate: for one segment, floats
    and rows of shape (dim,); for the points of many segments, one value or row per point."""

    t0: Value
    inv_dt: Value
    v0: np.ndarray  # the start key
    delta: np.ndarray | None = None  # vectors, LINEAR: v1 - v0
    q1: np.ndarray | None = None  # rotations, LINEAR: the end key in the start key's hemisphere
    phi: Value = 0.0
    inv_sin: Value = 1.0
    nlerp: bool | np.ndarray = False

    def take(self, which: np.ndarray) -> _Segment:
        """One value per point from one per segment (which: each point's segment)."""

        def at(x: Value | np.ndarray | None) -> Value | np.ndarray | None:
            return x[which] if isinstance(x, np.ndarray) else x

        return _Segment(
            at(self.t0), at(self.inv_dt), at(self.v0), at(self.delta), at(self.q1),  # type: ignore[arg-type]
            at(self.phi), at(self.inv_sin), at(self.nlerp),  # type: ignore[arg-type]
        )  # fmt: skip


def _segment(tr: _Track, s: int, e: int) -> _Segment:
    """segment_init for one segment, in Python floats."""
    t0 = tr.times.item(s)
    inv_dt = _inverse(tr.times.item(e) - t0)
    v0, v1 = tr.values[s], tr.values[e]
    if not tr.rotation or tr.step:
        return _Segment(t0, inv_dt, v0, v1 - v0)
    q1, phi, inv_sin, nlerp = _slerp_setup(v0.tolist(), v1.tolist(), tr.nlerp_phi)
    return _Segment(t0, inv_dt, v0, None, np.array(q1), phi, inv_sin, nlerp)


def _segments(tr: _Track, s: np.ndarray, e: np.ndarray) -> _Segment:
    """segment_init for many segments at once: one value or row per segment."""
    t0 = tr.times[s]
    inv_dt = 1.0 / (tr.times[e] - t0)
    v0, v1 = tr.values[s], tr.values[e]
    if not tr.rotation or tr.step:
        return _Segment(t0, inv_dt, v0, v1 - v0)
    q1 = v1 * np.where(_sum_columns(v0 * v1) < 0, -1.0, 1.0)[:, None]
    chord_minus, chord_plus = q1 - v0, q1 + v0
    phi = 2.0 * _atan2(
        np.sqrt(_sum_columns(chord_minus * chord_minus)), np.sqrt(_sum_columns(chord_plus * chord_plus))
    )
    nlerp = phi < tr.nlerp_phi
    return _Segment(t0, inv_dt, v0, None, q1, phi, np.where(nlerp, 1.0, 1.0 / _sin(phi)), nlerp)


def _column(x: Value) -> Value:
    """A per-point array as a column, to scale the rows of a (points, components) array."""
    return x[:, None] if isinstance(x, np.ndarray) else x


def _distance(got: np.ndarray, ref: np.ndarray, rotation: bool, squared: bool = False) -> np.ndarray:
    """The C's distance for every row: the chord between sign-aligned quaternions (its square before
    the square root, with squared), else the largest |component difference| (NaN if any is NaN, as the
    C keeps a NaN once it has one; np.max does too)."""
    if not rotation:
        return np.abs(got - ref).max(axis=1)
    sign = np.where(_sum_columns(got * ref) < 0, -1.0, 1.0)
    diff = ref * sign[:, None]
    np.subtract(got, diff, out=diff)
    diff *= diff
    total = _sum_columns(diff)
    return total if squared else np.sqrt(total, out=total)


def _point_errors(tr: _Track, sg: _Segment, at: slice | np.ndarray, squared: bool = False) -> np.ndarray:
    """The C's point_error at the points `at` (a slice or index array) of sg, which holds one segment or
    one value per point of `at` (for rotations with squared, the chords' squares before the root)."""
    ref = tr.ref[at]
    if tr.step:
        return _distance(sg.v0, ref, tr.rotation, squared)
    if not tr.rotation:
        assert sg.delta is not None
        u = tr.points[at] - sg.t0
        u *= sg.inv_dt
        return _distance(sg.v0 + u[:, None] * sg.delta, ref, False)
    assert sg.q1 is not None
    nlerp = sg.nlerp
    mixed = isinstance(nlerp, np.ndarray) and bool(nlerp.any())
    weights = np.empty((ref.shape[0], 2))  # the weights of the start and end keys, per point
    u = weights[:, 1]
    np.subtract(tr.points[at], sg.t0, out=u)
    u *= sg.inv_dt
    np.subtract(1.0, u, out=weights[:, 0])
    if nlerp is not True:
        lerp = weights.copy() if mixed else None
        weights *= _column(sg.phi)
        _sin(weights, out=weights)
        weights *= _column(sg.inv_sin)
        if lerp is not None:
            weights = np.where(nlerp[:, None], lerp, weights)  # type: ignore[index]
    got = weights[:, :1] * sg.v0
    got += weights[:, 1:] * sg.q1
    if nlerp is True or mixed:
        scale = 1.0 / np.sqrt(_sum_columns(got * got))
        if mixed:
            scale = np.where(nlerp, scale, 1.0)  # x * 1.0 is x: the slerp points stay as they are
        got *= scale[:, None]
    return _distance(got, ref, True, squared)


def _short_fits(tr: _Track, s: int, e: int, limit: float, limit_sq: float, min_dot: float) -> bool:
    """fits() for a short candidate, in Python floats and the math module (the C library's sin, atan2
    and sqrt): the C's operations one point at a time, stopping at the first point over the bound.
    Raises ValueError where math.sin is given an infinity (C's sin gives NaN)."""
    a = tr.values[s].tolist()
    b = tr.values[e].tolist()
    t0 = tr.times.item(s)
    inv_dt = _inverse(tr.times.item(e) - t0)
    points = tr.points[2 * s + 1 : 2 * e].tolist()
    refs = tr.ref[2 * s + 1 : 2 * e].tolist()
    if not tr.rotation:
        return _short_vector(points, refs, a, b, t0, inv_dt, tr.step, limit)
    sqrt = math.sqrt
    a0, a1, a2, a3 = a
    if tr.step:
        for r0, r1, r2, r3 in refs:
            if a0 * r0 + a1 * r1 + a2 * r2 + a3 * r3 < 0:  # g - (-1.0 * r) is exactly g + r
                d0, d1, d2, d3 = a0 + r0, a1 + r1, a2 + r2, a3 + r3
            else:
                d0, d1, d2, d3 = a0 - r0, a1 - r1, a2 - r2, a3 - r3
            err = sqrt(d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3)
            if not err * err <= limit_sq:
                return False
        return True
    if not abs(a0 * b[0] + a1 * b[1] + a2 * b[2] + a3 * b[3]) > min_dot:
        return False
    (b0, b1, b2, b3), phi, inv_sin, nlerp = _slerp_setup(a, b, tr.nlerp_phi)
    sin = math.sin
    for p, (r0, r1, r2, r3) in zip(points, refs, strict=True):
        u = (p - t0) * inv_dt
        if nlerp:
            wa, wb = 1.0 - u, u
        else:
            wa = sin((1.0 - u) * phi) * inv_sin
            wb = sin(u * phi) * inv_sin
        g0, g1, g2, g3 = wa * a0 + wb * b0, wa * a1 + wb * b1, wa * a2 + wb * b2, wa * a3 + wb * b3
        if nlerp:
            norm = _inverse(sqrt(g0 * g0 + g1 * g1 + g2 * g2 + g3 * g3))
            g0, g1, g2, g3 = g0 * norm, g1 * norm, g2 * norm, g3 * norm
        if g0 * r0 + g1 * r1 + g2 * r2 + g3 * r3 < 0:
            d0, d1, d2, d3 = g0 + r0, g1 + r1, g2 + r2, g3 + r3
        else:
            d0, d1, d2, d3 = g0 - r0, g1 - r1, g2 - r2, g3 - r3
        err = sqrt(d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3)
        if not err * err <= limit_sq:
            return False
    return True


def _short_vector(
    points: list[float],
    refs: list[list[float]],
    v0: list[float],
    v1: list[float],
    t0: float,
    inv_dt: float,
    step: bool,
    limit: float,
) -> bool:
    """_short_fits for translations, scales and weights. The C takes the largest |component difference|
    (NaN if any is NaN) and compares it with the limit: the same as every component within it."""
    if step:
        return all(abs(v - r) <= limit for ref in refs for v, r in zip(v0, ref, strict=True))
    delta = [y - x for x, y in zip(v0, v1, strict=True)]
    if len(v0) == 3:  # translation and scale, written out
        a0, a1, a2 = v0
        d0, d1, d2 = delta
        for p, (r0, r1, r2) in zip(points, refs, strict=True):
            u = (p - t0) * inv_dt
            if not abs(a0 + u * d0 - r0) <= limit or not abs(a1 + u * d1 - r1) <= limit:
                return False
            if not abs(a2 + u * d2 - r2) <= limit:
                return False
        return True
    for p, ref in zip(points, refs, strict=True):
        u = (p - t0) * inv_dt
        for v, d, r in zip(v0, delta, ref, strict=True):
            if not abs(v + u * d - r) <= limit:
                return False
    return True


# ----------------------------------------------------------------------------------------------------
# The walk


class _Walker:
    """One walk: the C's Track with its limit, fits() and reach()."""

    def __init__(self, tr: _Track, limit: float, min_dot: float) -> None:
        self.tr = tr
        self.limit = limit
        self.limit_sq = limit * limit
        self.min_dot = min_dot
        self.linear_rotation = tr.rotation and not tr.step
        # fits(s, s + 2) for the keys of each block of RUN_BLOCK keys, filled when the walk meets one.
        self.run_fits = np.zeros(tr.n, dtype=bool)
        self.run_filled = np.zeros(tr.n // RUN_BLOCK + 1, dtype=bool)

    def within(self, worst: np.ndarray | float) -> np.ndarray | bool:
        """The C's point_fits for the worst point of a set (or of each of many sets): chord squared
        against the limit squared, else |difference| <= limit. worst: the largest squared chord before
        its square root (rotations) or |difference|. The worst point decides: sqrt, squaring and their
        rounding are monotonic, so sqrt(x) ** 2 <= limit_sq holds at every point iff it holds at the
        largest x; and a NaN anywhere is the largest (np.max) and fails, as it does in the C."""
        if not self.tr.rotation:
            return worst <= self.limit
        if isinstance(worst, float):
            err = math.sqrt(worst)
        else:
            err = np.sqrt(worst)
        return err * err <= self.limit_sq

    def all_within(self, sg: _Segment, start: int, stop: int, stride: int) -> bool:
        span = CHUNK_POINTS * stride
        for first in range(start, stop, span):
            at = slice(first, min(first + span, stop), stride)
            if not self.within(float(_point_errors(self.tr, sg, at, squared=True).max())):
                return False
        return True

    def fits(self, s: int, e: int) -> bool:
        """Whether [s, e] meets the bound at every point strictly inside it (the C's fits)."""
        if e == s + 2 and self.run_filled[s // RUN_BLOCK]:
            return bool(self.run_fits[s])
        count = 2 * (e - s) - 1
        if count <= PYTHON_MAX_POINTS:
            try:
                return _short_fits(self.tr, s, e, self.limit, self.limit_sq, self.min_dot)
            except ValueError:  # an infinite time step: numpy's sin has C's semantics there
                pass
        if self.linear_rotation:
            a, b = self.tr.values[s].tolist(), self.tr.values[e].tolist()
            if not abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]) > self.min_dot:
                return False
        sg = _segment(self.tr, s, e)
        first, last = 2 * s + 1, 2 * e - 1
        if count >= PRESCREEN_MIN_POINTS and not self.all_within(sg, first + 4, last + 1, PRESCREEN_STRIDE):
            return False
        return self.all_within(sg, first, last + 1, 1)

    def reach(self, s: int, last: int, guess: int) -> int:
        """The C's reach: the end of the segment from s, searched from guess (the previous length)."""
        if s + 1 >= last:
            return last
        lo, hi = s + 1, last + 1  # lo fits; hi fails (last + 1: none known)
        g = min(s + max(guess, 2), last)
        if self.fits(s, g):
            lo = g
            inc = 1
            while lo < last:
                e = min(lo + inc, last)
                if not self.fits(s, e):
                    hi = e
                    break
                lo = e
                inc *= 2
            if lo == last:
                return last
        else:
            hi = g
            inc = 1
            while hi - inc > lo:
                e = hi - inc
                if self.fits(s, e):
                    lo = e
                    break
                hi = e
                inc *= 2
        while hi - lo > 1:
            m = lo + (hi - lo) // 2
            if self.fits(s, m):
                lo = m
            else:
                hi = m
        return lo

    def fill_run_block(self, block: int) -> None:
        """fits(s, s + 2) for every s of one block, in one numpy pass."""
        tr = self.tr
        s = np.arange(block * RUN_BLOCK, min((block + 1) * RUN_BLOCK, tr.n - 2))
        ok = np.ones(s.size, dtype=bool)
        if self.linear_rotation:
            ok = np.abs(_sum_columns(tr.values[s] * tr.values[s + 2])) > self.min_dot
        sg = _segments(tr, s, s + 2).take(np.repeat(np.arange(s.size), 3))
        at = (2 * s[:, None] + np.arange(1, 4)).ravel()  # the three points inside each [s, s + 2]
        ok &= self.within(_point_errors(tr, sg, at, squared=True).reshape(-1, 3).max(axis=1))
        self.run_fits[s] = ok
        self.run_filled[block] = True

    def run_end(self, s: int) -> int:
        """The first j >= s whose [j, j + 2] fits (n - 2 if none does): every key up to j must stay."""
        end = self.tr.n - 2
        while s < end:
            block = s // RUN_BLOCK
            if not self.run_filled[block]:
                self.fill_run_block(block)
            if self.run_fits[s]:
                return s
            stop = min((block + 1) * RUN_BLOCK, end)
            # Runs are often a few keys long: a short look first, the rest of the block if it finds none.
            for look in (min(s + 64, stop), stop):
                hits = np.flatnonzero(self.run_fits[s:look])
                if hits.size:
                    return s + int(hits[0])
            s = stop
        return end

    def walk(self) -> np.ndarray:
        """The C's greedy walk: which keys are kept (first and last always)."""
        n = self.tr.n
        kept = np.zeros(n, dtype=bool)
        kept[0] = True
        s, guess = 0, 2
        while s < n - 1:
            if guess <= 2 and s + 2 < n:
                # reach would try [s, s + 2] first; where that fails it keeps s + 1 and starts again
                # there with guess 1: up to the first key whose [j, j + 2] fits, every key stays.
                j = self.run_end(s)
                if j > s:
                    kept[s + 1 : j + 1] = True
                    s, guess = j, 1
                    continue
            e = self.reach(s, n - 1, guess)
            kept[e] = True
            guess = e - s
            s = e
        return kept


def _record(tr: _Track, kept: np.ndarray, out: np.ndarray) -> None:
    """The C's errors(): out = 0, then each kept key's error (record_key) and the error at every point
    strictly inside each segment between kept keys (record_segment)."""
    out[:] = 0.0
    keys = 2 * kept
    out[keys] = _distance(tr.values[kept], tr.ref[keys], tr.rotation)
    # Segments a group at a time and their points a chunk at a time: the temporaries stay small.
    for first_segment in range(0, kept.size - 1, RUN_BLOCK):
        group = slice(first_segment, min(first_segment + RUN_BLOCK, kept.size - 1) + 1)
        ends = keys[group]
        sg = _segments(tr, kept[group][:-1], kept[group][1:])
        for first in range(int(ends[0]) + 1, int(ends[-1]), CHUNK_POINTS):
            at = np.arange(first, min(first + CHUNK_POINTS, int(ends[-1])))
            which = np.searchsorted(ends, at, side="right") - 1
            inside = at != ends[which]
            at, which = at[inside], which[inside]
            if at.size:
                out[at] = _point_errors(tr, sg.take(which), at)


def _kept_indices(raw: np.ndarray, n: int) -> np.ndarray:
    """errors()' kept: the buffer's int64 values, in range and increasing as the C requires."""
    kept = raw[: raw.size // 8 * 8].view(np.int64)
    if ((kept < 0) | (kept >= n)).any() or (np.diff(kept) <= 0).any():
        raise ValueError("_walk.errors: kept keys must be increasing key indices")
    return kept.astype(np.intp)


# ----------------------------------------------------------------------------------------------------
# The module's functions


def walk(
    times: object,
    values: object,
    points: object,
    ref: object,
    keep: object,
    rotation: object,
    step: object,
    limit: object,
    min_dot: object,
    nlerp_phi: object,
    err: object = None,
    /,
) -> int:
    """walk(times, values, points, ref, keep, rotation, step, limit, min_dot, nlerp_phi, err=None) -> keys kept

    Greedy reduction of one track: sets keep[k] = 1 for the kept keys (first and last always); with err
    (float64, 2n - 1), also the error at every check point of the result, as errors() gives it."""
    times_raw, values_raw, points_raw, ref_raw = (_read_bytes(x) for x in (times, values, points, ref))
    keep_raw = _write_bytes(keep, 5)
    rotation, step = bool(rotation), bool(step)
    limit_f, min_dot_f, nlerp_f = _real(limit), _real(min_dot), _real(nlerp_phi)
    err_raw = None if err is None else _error_output(err)
    tr = _parse_track(times_raw, values_raw, points_raw, ref_raw, rotation, step)
    if keep_raw.size != tr.n:
        raise ValueError("_walk.walk: keep must have one byte per key")
    if err_raw is not None and err_raw.size != (2 * tr.n - 1) * 8:
        raise ValueError("_walk.walk: expected 2n - 1 error outputs")
    tr.nlerp_phi = nlerp_f
    with np.errstate(all="ignore"):  # IEEE results, as in C: inf and NaN are values, not warnings
        kept = _Walker(tr, limit_f, min_dot_f).walk()
        keep_raw[:] = kept
        indices = np.flatnonzero(kept)
        if err_raw is not None:
            _record(tr, indices, _doubles(err_raw))
    return int(indices.size)


def errors(
    times: object,
    values: object,
    points: object,
    ref: object,
    kept: object,
    out: object,
    rotation: object,
    step: object,
    nlerp_phi: object,
    /,
) -> None:
    """errors(times, values, points, ref, kept, out, rotation, step, nlerp_phi) -> None

    Error at every check point of the kept keys (int64 indices) interpolated: chord or abs difference."""
    times_raw, values_raw, points_raw, ref_raw = (_read_bytes(x) for x in (times, values, points, ref))
    kept_raw = _read_bytes(kept)
    out_raw = _write_bytes(out, 6)
    rotation, step = bool(rotation), bool(step)
    nlerp_f = _real(nlerp_phi)
    tr = _parse_track(times_raw, values_raw, points_raw, ref_raw, rotation, step)
    if out_raw.size != (2 * tr.n - 1) * 8 or kept_raw.size < 8:
        raise ValueError("_walk.errors: expected 2n - 1 outputs and at least one kept key")
    indices = _kept_indices(kept_raw, tr.n)
    tr.nlerp_phi = nlerp_f
    with np.errstate(all="ignore"):
        _record(tr, indices, _doubles(out_raw))


def _check_layout(values: np.ndarray, n: int, rotation: bool, out_size: int, row: bool) -> int:
    """The C's check_layout: the components per key, or ValueError."""
    dim = values.size // (n * 8) if 1 < n <= values.size // 8 else 0
    if (
        n < 2
        or dim < 1
        or dim > 4
        or (rotation and dim != 4)
        or values.size != n * dim * 8
        or out_size != (2 * n - 1) * (dim if row else 1) * 8
    ):
        raise ValueError("_walk: expected n >= 2 keys of 1-4 components and 2n - 1 rows")
    return dim


def _halfway(a: np.ndarray, b: np.ndarray, rotation: bool, step: bool) -> np.ndarray:
    """The C's halfway for every pair of rows: held, (a + b) / |a + b| aligned, or the mean."""
    if step:
        return a
    if rotation:
        mid = b * np.where(_sum_columns(a * b) < 0, -1.0, 1.0)[:, None]
        mid += a  # a + sign * b: addition commutes exactly
        return mid / np.sqrt(_sum_columns(mid * mid))[:, None]
    return 0.5 * a + 0.5 * b


def check_values(values: object, out: object, n: object, rotation: object, step: object, /) -> None:
    """check_values(values, out, n, rotation, step) -> None

    A LINEAR or STEP track's values at its keys (rows 2k) and halfway between them (rows 2k + 1)."""
    values_raw = _read_bytes(values)
    out_raw = _write_bytes(out, 2)
    n_i = _ssize(n)
    rotation, step = bool(rotation), bool(step)
    dim = _check_layout(values_raw, n_i, rotation, out_raw.size, True)
    v = _doubles(values_raw).reshape(n_i, dim)
    ref = _doubles(out_raw).reshape(2 * n_i - 1, dim)
    with np.errstate(all="ignore"):
        ref[0::2] = v
        ref[1::2] = _halfway(v[:-1], v[1:], rotation, step)


def curve_errors(
    values: object, target: object, out: object, n: object, rotation: object, step: object, /
) -> None:
    """curve_errors(values, target, out, n, rotation, step) -> None

    Chord or abs difference of a LINEAR or STEP track's curve from target at its keys and midpoints."""
    values_raw = _read_bytes(values)
    target_raw = _read_bytes(target)
    out_raw = _write_bytes(out, 3)
    n_i = _ssize(n)
    rotation, step = bool(rotation), bool(step)
    dim = _check_layout(values_raw, n_i, rotation, out_raw.size, False)
    if target_raw.size != (2 * n_i - 1) * dim * 8:
        raise ValueError("_walk.curve_errors: expected 2n - 1 target rows")
    v = _doubles(values_raw).reshape(n_i, dim)
    t = _doubles(target_raw).reshape(2 * n_i - 1, dim)
    err = _doubles(out_raw)
    with np.errstate(all="ignore"):
        err[0::2] = _distance(v, t[0::2], rotation)
        err[1::2] = _distance(_halfway(v[:-1], v[1:], rotation, step), t[1::2], rotation)
