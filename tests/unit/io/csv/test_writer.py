"""csv_write and as_euler_continuous: what is written reads back (read_csv) to the same rotations,
times, translations and scales, for every representation and Euler sequence; scipy is the oracle."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from quatconv.core.interpolate import sample
from quatconv.core.model import Clip, Track
from quatconv.core.rotations import (
    EULER_SEQUENCES,
    angle_between,
    as_euler_continuous,
    from_axis_angle,
    from_euler,
)
from quatconv.errors import UnsupportedError
from quatconv.io.csv.reader import read_csv
from quatconv.io.csv.writer import format_csv, format_numbers, rotation_columns, tabulate
from quatconv.options import CsvReading, MotionOptions
from tests.fast_tier import examples

ROUND_TRIP_DEG = 1e-6
"""Bound on the angle between a written and a read-back rotation (float64 text); measured ~1e-12."""
OUTPUTS = [
    ("quat", None, False),
    ("matrix", None, False),
    ("rotvec", None, False),
    ("rotvec", None, True),
    ("axis-angle", None, True),
    ("axis-angle", None, False),
    *(("euler", seq, degrees) for seq in EULER_SEQUENCES for degrees in (True, False)),
]


def csv_bytes(clip: Clip, rotation: str = "quat", euler: str | None = None, degrees: bool = False) -> bytes:
    tables, _ = tabulate(clip)
    return b"".join(format_csv(tables, rotation, euler=euler, degrees=degrees))


def read_back(data: bytes, rotation: str, euler: str | None, degrees: bool) -> Clip:
    unit = degrees if rotation in ("euler", "axis-angle", "rotvec") else None
    return read_csv(
        io.BytesIO(data),
        reading=CsvReading(euler=euler, degrees=unit),
        motion=MotionOptions(max_step=0),
        on_warning=lambda c, m: None,
    )


def track(clip: Clip, node: str, path: str) -> Track:
    return next(t for t in clip.tracks if t.node == node and t.path == path)


def random_quats(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@pytest.mark.parametrize(("rotation", "euler", "degrees"), OUTPUTS)
def test_every_representation_reads_back_to_the_same_clip(rotation, euler, degrees):
    rng = np.random.default_rng(7)
    times = np.cumsum(rng.uniform(0.01, 0.5, 40))
    # Two nodes; node b's translation is keyed at other times than its rotation, and it has no scale.
    clip = Clip(
        "c",
        [
            Track("a", "rotation", times, random_quats(rng, 40)),
            Track("a", "scale", times[::4], rng.uniform(0.5, 2, (10, 3))),
            Track("b", "rotation", times[:20], random_quats(rng, 20)),
            Track("b", "translation", times[5::3] + 0.003, rng.normal(size=(12, 3))),
        ],
    )
    data = csv_bytes(clip, rotation, euler, degrees)
    header = data.split(b"\n", 1)[0].decode().split(",")
    assert header == ["time", "node", *rotation_columns(rotation, euler), "tx", "ty", "tz", "sx", "sy", "sz"]
    back = read_back(data, rotation, euler, degrees)
    for node in ("a", "b"):
        union = np.unique(np.concatenate([t.times for t in clip.tracks if t.node == node]))
        got = track(back, node, "rotation")
        np.testing.assert_array_equal(got.times, union)
        expected = sample(track(clip, node, "rotation"), union)
        assert angle_between(got.values, expected, degrees=True).max() < ROUND_TRIP_DEG
    a_scale = track(back, "a", "scale")
    np.testing.assert_array_equal(a_scale.values, sample(track(clip, "a", "scale"), a_scale.times))
    b_move = track(back, "b", "translation")
    np.testing.assert_array_equal(b_move.values, sample(track(clip, "b", "translation"), b_move.times))
    # Channels a node lacks hold glTF's rest values.
    np.testing.assert_array_equal(track(back, "a", "translation").values, 0.0)
    np.testing.assert_array_equal(track(back, "b", "scale").values, 1.0)


@settings(max_examples=examples(60), deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 30),
    output=st.sampled_from(OUTPUTS),
    float32=st.booleans(),
)
def test_random_tracks_round_trip(seed, n, output, float32):
    rotation, euler, degrees = output
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(1e-3, 3.0, n))
    q = random_quats(rng, n)
    moves = rng.normal(scale=100, size=(n, 3))
    if float32:  # glTF data: float32 times and translations
        times = np.unique(times.astype(np.float32)).astype(np.float64)
        q, moves = q[: times.size], moves[: times.size].astype(np.float32).astype(np.float64)
    clip = Clip("c", [Track("n", "rotation", times, q), Track("n", "translation", times, moves)])
    back = read_back(csv_bytes(clip, rotation, euler, degrees), rotation, euler, degrees)
    rot, move = track(back, "n", "rotation"), track(back, "n", "translation")
    if float32:
        np.testing.assert_array_equal(rot.times.astype(np.float32), times.astype(np.float32))
        np.testing.assert_array_equal(move.values.astype(np.float32), moves.astype(np.float32))
    else:
        np.testing.assert_array_equal(rot.times, times)
        np.testing.assert_array_equal(move.values, moves)
    assert angle_between(rot.values, q, degrees=True).max() < ROUND_TRIP_DEG


def digits(text: str) -> int:
    """Significant digits of a decimal, whatever its notation."""
    mantissa = text.lower().split("e")[0].lstrip("-").replace(".", "")
    return len(mantissa.strip("0")) or 1


def test_numbers_are_shortest_and_exact_in_their_precision():
    rng = np.random.default_rng(3)
    wide = np.concatenate([rng.normal(size=2000) * 10.0 ** rng.integers(-30, 30, 2000), [0.0, -0.0, 1e300]])
    narrow = wide[:-1].astype(np.float32)
    for value, text in zip(wide, format_numbers(wide), strict=True):
        assert float(text) == value
        assert text == repr(float(value) + 0.0) or np.float32(value) == value
    for value, text in zip(narrow, format_numbers(narrow), strict=True):
        assert np.float32(float(text)) == value
        assert digits(text) <= min(digits(repr(float(value))), 9)
    assert format_numbers([np.float32(0.1), 0.1, np.float32(1 / 3)]) == ["0.1", "0.1", "0.33333334"]


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_as_euler_continuous_converts_back_and_matches_scipy_rotation(seq):
    q = Rotation.random(500, random_state=11).as_quat()
    angles = as_euler_continuous(seq, q)
    # scipy, not quatconv, turns the angles back into rotations.
    back = Rotation.from_euler(seq, angles).as_quat()
    assert angle_between(back, q, degrees=True).max() < 1e-9


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_a_720_degree_turn_has_no_jump_over_180_degrees(seq):
    turn = np.linspace(0.0, 720.0, 241)
    axis = np.tile([0.3, -0.5, 0.8], (turn.size, 1))
    angles = as_euler_continuous(seq, from_axis_angle(axis, turn, degrees=True), degrees=True)
    assert np.abs(np.diff(angles, axis=0)).max() < 180.0
    # About a main axis the turn lands on one angle, unwrapped to the full 720 degrees.
    single = as_euler_continuous(seq, from_axis_angle(np.tile([0, 0, 1.0], (73, 1)), np.linspace(0, 720, 73),
                                                      degrees=True), degrees=True)  # fmt: skip
    assert np.abs(np.diff(single, axis=0)).max() < 10.0 + 1e-9
    if "z" in seq.lower():
        np.testing.assert_allclose(np.abs(single[-1]).max(), 720.0, atol=1e-9)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_through_gimbal_lock_the_angles_stay_those_of_the_motion(seq):
    # The middle angle sweeps through lock (90 degrees Tait-Bryan, 0 and 180 proper) with the other two
    # fixed: canonical angles switch branch and, at lock, fold the last angle into the first.
    proper = seq[0].lower() == seq[2].lower()
    middle = np.linspace(5.0, 175.0, 35) if not proper else np.linspace(0.0, 180.0, 37)
    motion = np.column_stack([np.full(middle.size, 30.0), middle, np.full(middle.size, 20.0)])
    q = from_euler(seq, motion, degrees=True)
    got = as_euler_continuous(seq, q, degrees=True)
    np.testing.assert_allclose(got, motion, atol=1e-9)
    back = read_back(
        csv_bytes(Clip("c", [Track("n", "rotation", np.arange(len(q)) * 0.1, q)]), "euler", seq, True),
        "euler",
        seq,
        True,
    )
    assert angle_between(track(back, "n", "rotation").values, q, degrees=True).max() < ROUND_TRIP_DEG


def test_output_is_deterministic_with_lf_line_ends():
    rng = np.random.default_rng(5)
    clip = Clip("c", [Track("n,1", "rotation", np.arange(50) / 30, random_quats(rng, 50))])
    first = csv_bytes(clip, "euler", "ZYX", True)
    assert first == csv_bytes(clip, "euler", "ZYX", True)
    assert b"\r" not in first and first.endswith(b"\n")
    assert first.split(b"\n")[1].split(b",", 1)[1].startswith(b'"n,1",')  # quoted: it holds the delimiter
    assert track(read_back(first, "euler", "ZYX", True), "n,1", "rotation").key_count == 50


def test_node_names_that_cannot_read_back_are_refused():
    clip = Clip("c", [Track("hips ", "rotation", [0.0], [[0, 0, 0, 1]])])
    with pytest.raises(
        UnsupportedError, match="'hips ': a node name with a line break or leading or trailing"
    ):
        csv_bytes(clip)


def test_nodes_sharing_a_name_are_written_apart():
    clip = Clip(
        "c",
        [
            Track("Bone", "rotation", [0.0], [[0, 0, 0, 1]], target=2),
            Track("Bone", "rotation", [0.0], [[0, 0, 1, 0]], target=5),
        ],
    )
    tables, renamed = tabulate(clip)
    assert [t.node for t in tables] == ["Bone#2", "Bone#5"]
    assert renamed == [("Bone", "Bone#2"), ("Bone", "Bone#5")]
