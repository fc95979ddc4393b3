"""The reduction walk's two backends, compiled (quatconv/_walk.c) and numpy (quatconv/_walk_numpy.py),
compared function by function: the same kept keys, the same errors bit for bit (NaN payloads aside),
the same exceptions with the same messages for bad arguments.

The compiled module is required (loading it fails the collection without it, by design): CI always
builds it, and a comparison skipped without it would pass while comparing nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from types import ModuleType

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.typing import ArrayLike

from quatconv.core import _walk_numpy
from quatconv.core import walk_backend as _walk_backend
from quatconv.core.interpolate import NLERP_ANGLE
from quatconv.core.reduce import MAX_KEY_ANGLE_DEG
from quatconv.core.rotations import from_rotvec, make_continuous
from tests.fast_tier import examples, keys

C = _walk_backend.load("c")
NUMPY = _walk_backend.load("numpy")

STEP_LIMIT = math.cos(math.radians(MAX_KEY_ANGLE_DEG) / 2.0)  # reduce.py's min_dot without --max-step


def chord(deg: float) -> float:
    """reduce.py's rotation limit for a bound in degrees: the chord 2 sin(angle / 4)."""
    return 2.0 * math.sin(math.radians(deg) / 4.0)


@dataclass(frozen=True)
class Case:
    """One walk's arguments (check points: key k at 2k, the midpoint after it at 2k + 1)."""

    times: np.ndarray
    values: np.ndarray
    ref: np.ndarray
    rotation: bool
    step: bool
    limit: float
    min_dot: float = STEP_LIMIT
    nlerp_phi: float = NLERP_ANGLE

    @property
    def n(self) -> int:
        return self.times.size

    @property
    def points(self) -> np.ndarray:
        points = np.empty(2 * self.n - 1)
        points[0::2], points[1::2] = self.times, 0.5 * (self.times[:-1] + self.times[1:])
        return points


def case(
    times: ArrayLike,
    values: ArrayLike,
    rotation: bool,
    step: bool = False,
    limit: float = 1e-3,
    noise: float = 0.0,
    seed: int = 0,
    **kw: float,
) -> Case:
    """A Case whose reference is the track's own curve at its check points (as reduce.py builds it
    for a LINEAR or STEP source), moved by noise (a source that is not this curve)."""
    times = np.ascontiguousarray(times, dtype=np.float64)
    values = np.ascontiguousarray(values, dtype=np.float64)
    ref = np.empty((2 * times.size - 1, values.shape[1]))
    C.check_values(values, ref, times.size, rotation, step)
    if noise:
        ref += np.random.default_rng(seed).normal(0, noise, ref.shape)
    return Case(times, values, ref, rotation, step, limit, **kw)


def assert_identical(got: np.ndarray, want: np.ndarray) -> None:
    """Bit for bit (so -0.0 is not 0.0), except that any NaN equals any NaN (a payload is no value)."""
    assert got.shape == want.shape and got.dtype == want.dtype
    nan = np.isnan(want)
    np.testing.assert_array_equal(np.isnan(got), nan)
    differ = np.flatnonzero((got.view(np.uint64) != want.view(np.uint64)) & ~nan)
    assert differ.size == 0, (
        f"{differ.size} of {got.size} differ; first at {differ[0]}: {got[differ[0]]!r} != {want[differ[0]]!r}"
    )


def walk_with(
    module: ModuleType, c: Case, with_errors: bool = True
) -> tuple[int, np.ndarray, np.ndarray | None]:
    keep = np.full(c.n, 7, dtype=np.uint8)  # the walk must clear what it does not keep
    err = np.full(2 * c.n - 1, -1.0) if with_errors else None
    args = (c.times, c.values, c.points, c.ref, keep, c.rotation, c.step, c.limit, c.min_dot, c.nlerp_phi)
    count = module.walk(*args, err) if with_errors else module.walk(*args)
    return count, keep, err


def assert_same_walk(c: Case, thorough: bool = True) -> np.ndarray:
    """Both walks on c: the same count, keys and errors; thorough: also the keys without errors, and
    errors() on the kept keys gives the errors the walk reported. Returns the kept keys."""
    count, keep, err = walk_with(C, c)
    got_count, got_keep, got_err = walk_with(NUMPY, c)
    assert got_count == count == int(keep.sum())
    np.testing.assert_array_equal(got_keep, keep)
    assert err is not None and got_err is not None
    assert_identical(got_err, err)
    kept = np.flatnonzero(keep).astype(np.int64)
    if thorough:
        np.testing.assert_array_equal(walk_with(NUMPY, c, with_errors=False)[1], keep)
        assert_same_errors(c, kept, err)
    return kept


def assert_same_errors(c: Case, kept: np.ndarray, want: np.ndarray | None = None) -> None:
    outputs = []
    for module in (C, NUMPY):
        out = np.full(2 * c.n - 1, -1.0)
        module.errors(c.times, c.values, c.points, c.ref, kept, out, c.rotation, c.step, c.nlerp_phi)
        outputs.append(out)
    assert_identical(outputs[1], outputs[0])
    if want is not None:
        assert_identical(outputs[0], want)


# ----------------------------------------------------------------------------------------------------
# Tracks


def rotations(rotvecs: np.ndarray) -> np.ndarray:
    return make_continuous(from_rotvec(rotvecs))


def smooth_rotvecs(t: np.ndarray) -> np.ndarray:
    return np.stack([0.4 * np.sin(0.6 * t), 0.3 * np.sin(0.5 * t + 1), 0.25 * np.sin(0.8 * t + 2)], 1)


def track(kind: str, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, bool, bool]:
    """times, values, rotation, step of a named kind of track."""
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.5, 1.5, n)) / 120.0  # uneven gaps
    if kind == "smooth":
        return times, rotations(smooth_rotvecs(times)), True, False
    if kind == "jitter":  # smooth plus noise near the bound: segments of a few keys
        return times, rotations(smooth_rotvecs(times) + rng.normal(0, 4e-4, (n, 3))), True, False
    if kind == "noisy":  # every key must stay
        return times, rotations(rng.normal(0, 0.01, (n, 3))), True, False
    if kind == "straight":  # constant velocity: one segment, the longest candidates
        return times, rotations(np.outer(np.linspace(0, math.radians(170), n), [0, 0, 1])), True, False
    if kind == "holds":  # constant stretches (equal keys: normalized lerp) between turns
        q = rotations(np.cumsum(rng.normal(0, 0.3, (n // 20 + 1, 3)), axis=0))
        return times, np.repeat(q, 20, axis=0)[:n], True, False
    if kind == "half-turns":  # steps near 180 degrees, both sides: the step limit and the sign flip
        angles = np.cumsum(rng.choice([math.radians(179.5), math.radians(180.5), 0.01], n))
        axis = np.array([0.3, 0.9, 0.1]) / np.linalg.norm([0.3, 0.9, 0.1])
        return times, from_rotvec(np.outer(angles, axis)), True, False
    if kind == "step-rotation":
        q = rotations(rng.normal(0, 0.6, (n // 7 + 1, 3)))
        return times, np.repeat(q, 7, axis=0)[:n], True, True
    if kind == "translation":
        return times, np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0), False, False
    if kind == "step-translation":
        return times, np.repeat(rng.normal(0, 1, (n // 5 + 1, 3)), 5, axis=0)[:n], False, True
    if kind == "scale":
        return times, 1 + 0.1 * np.sin(np.outer(times, [1.0, 2.0, 3.0])), False, False
    if kind.startswith("weights"):  # 1, 2 or 4 components
        dim = int(kind[-1])
        return times, np.cumsum(rng.normal(0, 0.01, (n, dim)), axis=0), False, False
    raise ValueError(kind)


KINDS = [
    "smooth", "jitter", "noisy", "straight", "holds", "half-turns", "step-rotation", "translation",
    "step-translation", "scale", "weights1", "weights2", "weights4",
]  # fmt: skip

ROTATION_LIMITS = {"zero": 0.0, "tiny": chord(1e-5), "fine": chord(0.05), "coarse": chord(2.0), "huge": 2.0}
VECTOR_LIMITS = {"zero": 0.0, "tiny": 1e-12, "fine": 1e-3, "coarse": 0.05, "huge": 1e9}


# keys(): the fast tier walks half as many keys (tests/fast_tier.py), `make test` all of them. The size
# is not the point of these tests: either way candidates run from 3 points to thousands, past
# PRESCREEN_MIN_POINTS and PYTHON_MAX_POINTS (the numpy walk's ways for long candidates) and under
# CHUNK_POINTS, whose chunks the 40,000 keys below and the CHUNK_POINTS knob reach.
@pytest.mark.parametrize("bound", sorted(ROTATION_LIMITS))
@pytest.mark.parametrize("kind", KINDS)
def test_seeded_tracks_keep_the_same_keys_with_the_same_errors(kind, bound):
    times, values, rotation, step = track(kind, keys(3000), seed=len(kind))
    limit = (ROTATION_LIMITS if rotation else VECTOR_LIMITS)[bound]
    kept = assert_same_walk(case(times, values, rotation, step, limit))
    if bound == "zero" and kind == "noisy":
        assert kept.size == times.size
    if bound == "huge" and kind in ("smooth", "straight", "translation", "scale"):
        assert kept.size < times.size / 10


@pytest.mark.parametrize(
    ("min_dot", "nlerp_phi"),
    [(STEP_LIMIT, NLERP_ANGLE), (math.cos(math.radians(45) / 2), NLERP_ANGLE), (-1.0, NLERP_ANGLE),
     (STEP_LIMIT, 0.0), (STEP_LIMIT, 0.05), (STEP_LIMIT, 10.0)],
)  # fmt: skip
@pytest.mark.parametrize("kind", ["smooth", "jitter", "holds", "half-turns"])
def test_step_limits_and_nlerp_thresholds(kind, min_dot, nlerp_phi):
    # nlerp_phi 0.05 mixes slerp and normalized lerp among the segments of one batch; 10 is lerp only.
    times, values, rotation, step = track(kind, keys(2000), seed=3)
    for limit in (chord(0.05), chord(5.0), 2.0):
        assert_same_walk(case(times, values, rotation, step, limit, min_dot=min_dot, nlerp_phi=nlerp_phi))


@pytest.mark.parametrize("kind", ["smooth", "jitter", "translation", "step-rotation"])
def test_a_reference_off_the_curve(kind):
    # A CUBICSPLINE source, or stored values for a bound of 0: the reference is not the keys' curve.
    times, values, rotation, step = track(kind, 3000, seed=5)
    for noise, limit in ((1e-4, chord(0.05) if rotation else 1e-3), (1e-2, chord(2.0) if rotation else 0.05)):
        assert_same_walk(case(times, values, rotation, step, limit, noise=noise, seed=1))


def test_long_candidates_many_chunks_and_the_prescreen():
    # 40,000 keys at constant velocity: candidates of up to 80,000 points (numpy checks them a chunk at
    # a time, the C's prescreen looks at every 8th point first); one bump far inside keeps a few keys.
    times = np.arange(40_000) / 1000.0
    values = rotations(np.outer(np.linspace(0, math.radians(170), 40_000), [0, 0, 1]))
    values[25_000] = rotations(np.array([[0.0, 0.0, math.radians(170) * 25_000 / 39_999 + 1e-3]]))[0]
    kept = assert_same_walk(case(times, values, True, limit=chord(0.05)))
    assert 3 <= kept.size <= 6


@pytest.mark.parametrize(
    "knobs",
    [
        {"PYTHON_MAX_POINTS": 0},  # every candidate in numpy
        {"PYTHON_MAX_POINTS": 10**9},  # every candidate in Python floats
        {"PRESCREEN_MIN_POINTS": 1, "PYTHON_MAX_POINTS": 0},  # every numpy candidate prescreened
        {"PRESCREEN_MIN_POINTS": 10**9},  # none
        {"CHUNK_POINTS": 5, "PYTHON_MAX_POINTS": 0},  # tiny chunks
        {"RUN_BLOCK": 3},  # tiny blocks of first tries (and of the errors' segments)
    ],
    ids=lambda knobs: ",".join(f"{k}={v}" for k, v in knobs.items()),
)
def test_how_the_numpy_walk_works_does_not_change_what_it_keeps(monkeypatch, knobs):
    # Python or numpy checks, the prescreen, chunk and block sizes: speed choices only, the C's keys
    # and errors whatever they are (as the C's own prescreen only makes a failing candidate fail sooner).
    for name, value in knobs.items():
        monkeypatch.setattr(_walk_numpy, name, value)
    for kind in ("jitter", "holds", "half-turns", "step-rotation", "translation", "weights2"):
        times, values, rotation, step = track(kind, keys(600), seed=7)
        for limit in (chord(0.05), 2.0) if rotation else (1e-3, 1e9):
            assert_same_walk(case(times, values, rotation, step, limit, nlerp_phi=0.02))
    for c in ieee_cases():
        assert_same_walk(c)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["noisy", "smooth"])
def test_a_million_keys(kind):
    # reduce.py's million-key tests run on the compiled walk only; here the numpy walk keeps the same
    # keys on tracks like theirs (1 kHz), with the same errors.
    n = 1_000_000
    t = np.arange(n) / 1000.0
    rng = np.random.default_rng(11)
    values = rotations(rng.normal(0, 0.01, (n, 3)) if kind == "noisy" else smooth_rotvecs(t))
    kept = assert_same_walk(case(t, values, True, limit=chord(0.05)), thorough=False)
    assert (kept.size > 0.8 * n) if kind == "noisy" else (kept.size * 100 <= n)


def ieee_cases() -> list[Case]:
    """Equal key times (a zero time step), times that go back (an infinite u: math.sin(inf) raises in
    Python where C's sin gives NaN), NaN and infinite references and values."""
    rng = np.random.default_rng(2)
    cases = []
    for rotation in (True, False):
        times, values, _, _ = track("smooth" if rotation else "translation", 300, seed=2)
        times = times.copy()
        times[[50, 51, 52, 120]] = times[49]
        times[[83, 84]] = times[80]  # [80, 83] and [80, 84] have a zero time step, points inside do not
        c = case(times, values, rotation, limit=chord(0.5) if rotation else 0.01)
        for index in (rng.integers(0, c.ref.shape[0] - 1, 5), np.array([], dtype=int)):
            ref = c.ref.copy()
            ref[index, 0] = np.nan
            ref[index + 1, -1] = np.inf
            cases.append(replace(c, ref=ref))
        bad = c.values.copy()
        bad[200] = np.nan
        bad[210] = np.inf
        cases.append(replace(c, values=bad))
    # [0, 2] fits, so the walk tries [0, 3], whose ends are at one time: u is infinite inside.
    line = rotations(np.outer(np.arange(6) * 1e-3, [0, 1, 0]))
    cases.append(case([0.0, 1, 2, 0, 4, 5], line, True, limit=chord(0.05)))
    return cases


def test_ieee_special_values():
    for c in ieee_cases():
        assert_same_walk(c)


def test_any_buffers_as_the_c_reads_them():
    # The C reads any C-contiguous buffer as raw bytes (y*, w*): bytes in, bytearrays out.
    times, values, rotation, step = track("jitter", 500, seed=4)
    c = case(times, values, rotation, step, chord(0.05))
    results = []
    for module in (C, NUMPY):
        keep, err = bytearray(c.n), bytearray(8 * (2 * c.n - 1))
        raw = [x.tobytes() for x in (c.times, c.values, c.points, c.ref)]
        count = module.walk(*raw, keep, 1, 0, c.limit, c.min_dot, np.float64(c.nlerp_phi), err)
        results.append((count, bytes(keep), np.frombuffer(err)))
    assert results[0][:2] == results[1][:2]
    assert_identical(results[1][2], results[0][2])


def test_errors_of_any_kept_keys():
    # errors() for kept keys that are not a walk's: a subset not starting at 0 nor ending at n - 1,
    # one key, every key (points outside the kept keys' span stay 0).
    for kind in ("smooth", "half-turns", "step-rotation", "translation", "weights1"):
        times, values, rotation, step = track(kind, 400, seed=6)
        c = case(times, values, rotation, step, noise=1e-3)
        rng = np.random.default_rng(9)
        for kept in (np.sort(rng.choice(400, 30, replace=False)), [17], [0, 399], np.arange(400), [3, 4]):
            assert_same_errors(c, np.asarray(kept, dtype=np.int64))


@pytest.mark.parametrize("kind", ["smooth", "half-turns", "step-rotation", "translation", "weights4"])
def test_check_values_and_curve_errors(kind):
    _, values, rotation, step = track(kind, 500, seed=8)
    outputs = []
    for module in (C, NUMPY):
        ref = np.full((999, values.shape[1]), -1.0)
        module.check_values(values, ref, 500, rotation, step)
        target = ref + np.random.default_rng(1).normal(0, 1e-3, ref.shape)
        err = np.full(999, -1.0)
        module.curve_errors(values, target, err, 500, rotation, step)
        outputs.append((ref, err))
    for got, want in zip(outputs[1], outputs[0], strict=True):
        assert_identical(got, want)


# ----------------------------------------------------------------------------------------------------
# Random tracks from hypothesis


@st.composite
def random_cases(draw: st.DrawFn) -> Case:
    n = draw(st.integers(2, 70))
    rotation = draw(st.booleans())
    step = draw(st.booleans())
    dim = 4 if rotation else draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.001, 1.0, n - 1)
    if draw(st.booleans()):
        gaps[rng.random(n - 1) < 0.1] = 0.0  # equal key times
    times = np.concatenate([[draw(st.sampled_from([0.0, -3.5, 1e6]))], np.cumsum(gaps)])
    if rotation:
        scale = draw(st.sampled_from([1e-4, 0.01, 0.3, 2.0, 3.1]))  # up to near half turns per key
        values = from_rotvec(np.cumsum(rng.normal(0, scale, (n, 3)), axis=0))
        if draw(st.booleans()):
            values = make_continuous(values)
    else:
        values = np.cumsum(rng.normal(0, draw(st.sampled_from([1e-6, 0.01, 1.0, 1e3])), (n, dim)), axis=0)
    if draw(st.booleans()):  # repeated keys
        values[rng.random(n) < 0.3] = values[0]
    limits = ROTATION_LIMITS if rotation else VECTOR_LIMITS
    limit = draw(st.one_of(st.sampled_from(sorted(limits.values())), st.floats(0.0, 0.1)))
    c = case(times, values, rotation, step, limit, noise=draw(st.sampled_from([0.0, 1e-5, 1e-3])), seed=seed)
    if draw(st.integers(0, 9)) == 0:
        ref = c.ref.copy()
        ref[rng.integers(0, ref.shape[0]), rng.integers(0, dim)] = draw(st.sampled_from([np.nan, np.inf]))
        c = replace(c, ref=ref)
    min_dot = draw(st.sampled_from([STEP_LIMIT, 0.9, -1.0]))
    nlerp_phi = draw(st.sampled_from([NLERP_ANGLE, 0.0, 0.05, 10.0]))
    return replace(c, min_dot=min_dot, nlerp_phi=nlerp_phi)


@settings(
    max_examples=examples(400), deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(c=random_cases())
def test_hypothesis_tracks(c):
    assert_same_walk(c)


# ----------------------------------------------------------------------------------------------------
# Arguments


def args_of(n: int = 4) -> dict[str, object]:
    """A valid walk's arguments, by name."""
    times = np.arange(float(n))
    points = np.arange(2.0 * n - 1) / 2
    return {
        "times": times,
        "values": np.tile([0.0, 0, 0, 1], (n, 1)),
        "points": points,
        "ref": np.tile([0.0, 0, 0, 1], (2 * n - 1, 1)),
        "keep": np.zeros(n, dtype=np.uint8),
        "rotation": True,
        "step": False,
        "limit": 1e-3,
        "min_dot": 0.0,
        "nlerp_phi": 1e-6,
    }


WALK_ORDER = ["times", "values", "points", "ref", "keep", "rotation", "step", "limit", "min_dot", "nlerp_phi"]


def walk_call(**changes: object) -> Callable[[ModuleType], object]:
    named = args_of() | changes
    extra = [named.pop("err")] if "err" in named else []
    return lambda module: module.walk(*(named[k] for k in WALK_ORDER), *extra)


def errors_call(kept: object = None, out: object = None, **changes: object) -> Callable[[ModuleType], object]:
    a = args_of() | changes
    kept = np.array([0, 3]) if kept is None else kept
    out = np.zeros(7) if out is None else out
    return lambda module: module.errors(
        a["times"], a["values"], a["points"], a["ref"], kept, out, a["rotation"], a["step"], a["nlerp_phi"]
    )


def layout_call(
    function: str,
    values: object = None,
    out: object = None,
    n: object = 4,
    target: object = None,
    rotation: object = True,
) -> Callable[[ModuleType], object]:
    values = np.tile([0.0, 0, 0, 1], (4, 1)) if values is None else values
    if function == "check_values":
        out = np.zeros((7, 4)) if out is None else out
        return lambda module: module.check_values(values, out, n, rotation, False)
    out = np.zeros(7) if out is None else out
    target = np.zeros((7, 4)) if target is None else target
    return lambda module: module.curve_errors(values, target, out, n, rotation, False)


def read_only(x: np.ndarray) -> np.ndarray:
    x = x.copy()
    x.flags.writeable = False
    return x


class Truthless:
    def __bool__(self) -> bool:
        raise RuntimeError("no truth value")


class Floaty:
    def __float__(self) -> float:
        return 0.5


class Indexy:
    def __index__(self) -> int:
        return 4


BAD_CALLS: dict[str, Callable[[ModuleType], object]] = {
    "walk: times a list": walk_call(times=[0.0, 1.0, 2.0, 3.0]),
    "walk: values a str": walk_call(values="abc"),
    "walk: points not contiguous": walk_call(points=np.arange(14.0)[::2]),
    "walk: keep read-only": walk_call(keep=read_only(np.zeros(4, np.uint8))),
    "walk: keep bytes": walk_call(keep=bytes(4)),
    "walk: keep None": walk_call(keep=None),
    "walk: keep not contiguous": walk_call(keep=np.zeros(8, np.uint8)[::2]),
    "walk: limit a str": walk_call(limit="0.1"),
    "walk: min_dot None": walk_call(min_dot=None),
    "walk: rotation an array": walk_call(rotation=np.array([1, 2])),
    "walk: step raises": walk_call(step=Truthless()),
    "walk: err read-only": walk_call(err=read_only(np.zeros(7))),
    "walk: err a list": walk_call(err=[0.0] * 7),
    "walk: err not contiguous": walk_call(err=np.zeros(14)[::2]),
    "walk: err bytes": walk_call(err=bytes(56)),
    "walk: err too short": walk_call(err=np.zeros(6)),
    "walk: one key": walk_call(times=np.zeros(1)),
    "walk: 3 components for a rotation": walk_call(values=np.zeros((4, 3))),
    "walk: 5 components": walk_call(values=np.zeros((4, 5)), rotation=False),
    "walk: values not rows": walk_call(values=np.zeros(15)),
    "walk: too few points": walk_call(points=np.zeros(6)),
    "walk: too few reference rows": walk_call(ref=np.zeros((6, 4))),
    "walk: keep too short": walk_call(keep=np.zeros(3, np.uint8)),
    "walk: first error wins": walk_call(times=[0.0], keep=bytes(4), limit="x"),
    "errors: out too short": errors_call(out=np.zeros(6)),
    "errors: no kept key": errors_call(kept=np.array([], dtype=np.int64)),
    "errors: kept decreasing": errors_call(kept=np.array([0, 3, 2])),
    "errors: kept repeated": errors_call(kept=np.array([1, 1])),
    "errors: kept negative": errors_call(kept=np.array([-1, 2])),
    "errors: kept past the end": errors_call(kept=np.array([0, 4])),
    "errors: kept int32 (read as int64)": errors_call(kept=np.array([0, 3], dtype=np.int32)),
    "errors: out read-only": errors_call(out=read_only(np.zeros(7))),
    "errors: nlerp_phi a str": errors_call(nlerp_phi="1e-6"),
    "errors: one key": errors_call(times=np.zeros(1)),
    "check_values: n a float": layout_call("check_values", n=4.0),
    "check_values: n huge": layout_call("check_values", n=2**70),
    "check_values: n negative": layout_call("check_values", n=-1),
    "check_values: n one": layout_call("check_values", n=1),
    "check_values: n past the values": layout_call("check_values", n=9),
    "check_values: out too short": layout_call("check_values", out=np.zeros((6, 4))),
    "check_values: out read-only": layout_call("check_values", out=read_only(np.zeros((7, 4)))),
    "check_values: 3 components for a rotation": layout_call("check_values", values=np.zeros((4, 3))),
    "check_values: 5 components": layout_call("check_values", values=np.zeros((4, 5)), rotation=False),
    "curve_errors: target too short": layout_call("curve_errors", target=np.zeros((6, 4))),
    "curve_errors: out one row per component": layout_call("curve_errors", out=np.zeros((7, 4))),
    "curve_errors: values a list": layout_call("curve_errors", values=[0.0] * 16),
}


@pytest.mark.parametrize("name", list(BAD_CALLS))
def test_bad_arguments_fail_alike(name):
    call = BAD_CALLS[name]
    with pytest.raises(Exception) as compiled:
        call(C)
    with pytest.raises(Exception) as numpy:
        call(NUMPY)
    assert type(numpy.value) is type(compiled.value)
    assert str(numpy.value) == str(compiled.value)


def test_unusual_but_valid_arguments_work_alike():
    # What PyArg_ParseTuple accepts: __float__ and __index__ for numbers, any truth value for flags.
    calls = [
        walk_call(limit=Floaty(), min_dot=0, nlerp_phi=np.float32(1e-6), rotation=2, step=[]),
        layout_call("check_values", n=Indexy()),
        layout_call("check_values", n=np.int64(4), rotation=np.bool_(True)),
    ]
    for call in calls:
        assert call(C) == call(NUMPY)


def test_a_wrong_argument_count_is_a_type_error_in_both():
    # The one difference in wording: CPython's parser says "function takes at least 10 arguments (9
    # given)", Python "walk() missing 1 required positional argument"; both are TypeErrors.
    a = args_of()
    for module in (C, NUMPY):
        with pytest.raises(TypeError):
            module.walk(*(a[k] for k in WALK_ORDER[:-1]))
        with pytest.raises(TypeError):
            module.walk(*(a[k] for k in WALK_ORDER), None, None)
        with pytest.raises(TypeError):
            module.walk(*(a[k] for k in WALK_ORDER), err=None)


def test_the_numpy_walks_sine_is_the_c_librarys():
    # The bit-for-bit claim rests on this: the numpy walk's sine is math.sin's, the C library's sin
    # that quatconv/_walk.c calls (np.sin itself in numpy >= 1.25, which turned its SIMD float64 sin off;
    # math.sin value by value where a numpy vectorises it again).
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(0, math.pi, 200_000), rng.uniform(0, 1e-3, 50_000), [0.0, 1e-300]])
    want = np.array([math.sin(v) for v in x.tolist()])
    np.testing.assert_array_equal(_walk_numpy._sin(x), want)
    out = np.empty_like(x)
    assert _walk_numpy._libm_sin(x, out=out) is out
    np.testing.assert_array_equal(out, want)
    assert np.isnan(_walk_numpy._libm_sin(np.array([np.inf, -np.inf, np.nan]))).all()


def test_the_walk_with_math_sin_in_place_of_numpys(monkeypatch):
    # What the numpy walk falls back to if np.sin is not the C library's: the same keys and errors.
    monkeypatch.setattr(_walk_numpy, "_sin", _walk_numpy._libm_sin)
    for kind in ("jitter", "holds", "half-turns"):
        times, values, rotation, step = track(kind, 400, seed=12)
        assert_same_walk(case(times, values, rotation, step, chord(0.05), nlerp_phi=0.02))
    for c in ieee_cases():
        assert_same_walk(c)
