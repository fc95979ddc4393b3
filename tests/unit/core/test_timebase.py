"""quatconv.core.timebase: time units, offsets, row order, duplicate times and the float32 check.

Expected values are written out by hand or computed independently (Python's exact int / int division,
a dict-based oracle for duplicates); the epoch-log tests follow issue 4 (1.7e9 s start, 100 Hz, 60 s).
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import quatconv.core.timebase as timebase
from quatconv.core.timebase import (
    TIME_UNITS,
    TimeError,
    apply_offset,
    apply_time_rules,
    check_float32,
    check_not_negative,
    choose_offset,
    convert_times,
    float32_holds_spacing,
    mean_quaternions,
    order_rows,
    parse_time_offset,
    resolve_duplicates,
    to_seconds,
)
from quatconv.errors import InputDataError, RotationValueError
from tests.fast_tier import examples

EPOCH_NS = 1_700_000_000_000_000_000
KEYS = 6000  # 60 s at 100 Hz
STEP_NS = 10_000_000


def epoch_log_ns() -> np.ndarray:
    return EPOCH_NS + np.arange(KEYS, dtype=np.int64) * STEP_NS


def spacing_error(times: np.ndarray, step: float = 0.01) -> float:
    return float(np.abs(np.diff(times.astype(np.float64)) - step).max())


# --- errors ------------------------------------------------------------------------------------------------


def test_time_error_carries_rows_and_a_reason_without_a_place():
    exc = TimeError("time 1 does not increase", [3, 4])
    assert isinstance(exc, InputDataError) and exc.exit_code == 3
    assert exc.rows == [3, 4] and exc.reason == "time 1 does not increase"
    assert str(exc) == "rows 3 and 4: time 1 does not increase"
    assert str(TimeError("too large", [7])) == "row 7: too large"


# --- units -------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("raw", "unit", "rate", "expected"),
    [
        ([0, 1.5, 2], "s", None, [0.0, 1.5, 2.0]),
        ([0, 1500, 20], "ms", None, [0.0, 1.5, 0.02]),
        ([2_500_000, 1], "us", None, [2.5, 1e-6]),
        ([3_000_000_000, 250], "ns", None, [3.0, 2.5e-7]),
        ([0, 15, 30, 45], "frame", 30, [0.0, 0.5, 1.0, 1.5]),
        ([0, 12, 24], "frame", 24.0, [0.0, 0.5, 1.0]),
    ],
)
def test_to_seconds_units(raw, unit, rate, expected):
    seconds = to_seconds(np.asarray(raw), unit, rate)
    assert seconds.dtype == np.float64
    assert seconds.tolist() == expected


def test_to_seconds_rounds_once_where_multiplying_by_the_factor_would_not():
    # Python's int / int is correctly rounded: the reference for k ms in seconds.
    k = np.arange(1, 20001)
    expected = [int(v) / 1000 for v in k]
    assert to_seconds(k, "ms").tolist() == expected
    # The factor 1e-3 is not exact in binary, so the product is off by an ulp for many k.
    assert (k * TIME_UNITS["ms"]).tolist() != expected


def test_to_seconds_frames_at_ntsc_rate():
    rate = 30000 / 1001
    assert to_seconds(np.arange(4), "frame", rate).tolist() == [k / rate for k in range(4)]


def test_to_seconds_keeps_float32_input_in_float64():
    seconds = to_seconds(np.array([1, 3], dtype=np.float32), "ms")
    assert seconds.dtype == np.float64 and seconds.tolist() == [0.001, 0.003]


@pytest.mark.parametrize(
    ("unit", "rate", "message"),
    [
        ("frame", None, "frame_rate=N"),
        ("frame", 0, "positive"),
        ("frame", float("nan"), "positive"),
        ("min", None, "s, ms, us, ns, frame"),
    ],
)
def test_to_seconds_refuses_bad_units(unit, rate, message):
    with pytest.raises(ValueError, match=message):
        to_seconds([0, 1], unit, rate)


def test_ns_epoch_log_keeps_its_spacing_only_when_the_origin_goes_first():
    raw = epoch_log_ns()
    shifted = to_seconds(raw, "ns", origin=int(raw[0]))
    assert shifted[0] == 0.0
    assert spacing_error(shifted) < 1e-9
    # Scaling first: 1.7e9 s in float64 is 2.4e-7 s coarse, far more than the 1e-9 above.
    scaled = to_seconds(raw, "ns")
    assert spacing_error(scaled) > 1e-8
    assert spacing_error(scaled - scaled[0]) > 1e-8


def test_ns_epoch_parsed_as_float64_loses_only_the_parse_rounding():
    # float64 holds 1.7e18 ns only to 256 ns; the origin path adds nothing to that loss.
    raw = epoch_log_ns().astype(np.float64)
    error = spacing_error(to_seconds(raw, "ns", origin=raw[0]))
    assert 1e-9 < error <= 256e-9


def test_to_seconds_integer_origin_does_not_overflow():
    # 2**62 + 10 - (-(2**62)) does not fit int64: the float path must take over, not wrap around.
    seconds = to_seconds(np.array([2**62 + 10], dtype=np.int64), "s", origin=-(2**62))
    assert seconds[0] == pytest.approx(2.0**63, rel=1e-15)


# --- offsets -----------------------------------------------------------------------------------------------


def test_auto_keeps_a_clip_starting_at_2_5_s_at_30_fps():
    times = 2.5 + np.arange(300) / 30
    assert choose_offset(times, "auto") == 0.0
    assert convert_times(times, "s")[1] == 0.0


def test_auto_shifts_an_epoch_log_in_seconds_to_start_at_0():
    times = 1.7e9 + np.arange(KEYS) / 100
    offset = choose_offset(times, "auto")
    assert offset == 1.7e9
    times32 = check_float32(apply_offset(times, offset))
    assert times32[0] == 0.0
    assert (np.diff(times32) > 0).all()
    assert spacing_error(times32) < 1e-5


def test_epoch_log_without_a_shift_collides_in_float32():
    # The shift above is needed: at 1.7e9 s float32 steps by 128 s.
    with pytest.raises(TimeError) as info:
        check_float32(1.7e9 + np.arange(KEYS) / 100)
    assert info.value.rows == [0, 1]


@pytest.mark.parametrize(
    ("raw", "unit"),
    [
        (1.7e9 + np.arange(KEYS) / 100, "s"),
        (1.7e12 + np.arange(KEYS) * 10.0, "ms"),
        (epoch_log_ns(), "ns"),
        (epoch_log_ns().astype(np.float64), "ns"),
    ],
    ids=["s", "ms", "ns-int64", "ns-float64"],
)
def test_convert_times_starts_an_epoch_log_at_0_in_every_unit(raw, unit):
    times, offset = convert_times(raw, unit)
    assert offset == 1.7e9
    times32 = check_float32(times)
    assert times32[0] == 0.0 and (np.diff(times32) > 0).all()
    assert spacing_error(times32) < 1e-5
    assert times[-1] == pytest.approx(59.99, abs=1e-6)


def test_auto_takes_the_smallest_integer_as_origin_among_times_equal_in_seconds():
    # 1403636579758555492 and ...392 ns are one float64 second value; the smaller comes second.
    raw = np.array([1_403_636_579_758_555_492, 1_403_636_579_758_555_392, 1_403_636_579_759_555_392])
    times, _ = convert_times(raw, "ns")
    assert times.tolist() == [1e-7, 0.0, 0.001]
    assert (times >= 0).all()


def test_auto_shifts_negative_times():
    times = np.array([-1.0, -0.5, 0.0, 0.5])
    offset = choose_offset(times, "auto")
    assert offset == -1.0
    assert apply_offset(times, offset).tolist() == [0.0, 0.5, 1.0, 1.5]
    shifted, offset = convert_times(times * 1000, "ms")
    assert shifted.tolist() == [0.0, 0.5, 1.0, 1.5] and offset == -1.0


def test_none_keeps_negative_times_and_the_float32_check_then_fails():
    times = np.array([-1.0, 0.0, 1.0])
    assert choose_offset(times, "none") == 0.0
    shifted, offset = convert_times(times, "s", offset="none")
    assert offset == 0.0 and shifted.tolist() == times.tolist()
    with pytest.raises(TimeError, match="negative") as info:
        check_float32(shifted)
    assert info.value.rows == [0]


@pytest.mark.parametrize("policy", [2.5, "2.5", " 2.5 "])
def test_a_number_is_subtracted_from_every_time(policy):
    times = np.array([2.5, 3.0, 10.0])
    assert choose_offset(times, policy) == 2.5
    assert apply_offset(times, 2.5).tolist() == [0.0, 0.5, 7.5]
    assert convert_times(times, "s", offset=policy)[0].tolist() == [0.0, 0.5, 7.5]


def test_a_number_is_subtracted_in_the_raw_unit():
    raw = epoch_log_ns()
    times, offset = convert_times(raw, "ns", offset=1.7e9)
    assert offset == 1.7e9 and times[0] == 0.0
    assert spacing_error(times) < 1e-9


def test_a_number_is_subtracted_even_when_auto_would_keep_the_times():
    assert choose_offset([0.0, 1.0], -3) == -3.0
    assert apply_offset([0.0, 1.0], -3).tolist() == [3.0, 4.0]


def test_auto_boundary_is_one_eighth_of_the_smallest_step():
    ulp = float(np.spacing(np.float32(1024.0)))  # 2**-13
    assert ulp == 2.0**-13
    at_limit = np.array([1024.0 - 8 * ulp, 1024.0])
    below = np.array([1024.0 - 7 * ulp, 1024.0])
    assert float32_holds_spacing(at_limit) and choose_offset(at_limit) == 0.0
    assert not float32_holds_spacing(below) and choose_offset(below) == 1024.0 - 7 * ulp


def test_auto_looks_at_the_steps_between_nodes_too():
    # Each node's own keys are 1 s apart, but the two nodes are 1 ms apart near 1e5 s (float32 ulp 7.8e-3).
    times = np.array([1e5, 1e5 + 1, 1e5 + 0.001, 1e5 + 1.001])
    assert choose_offset(times) == 1e5


def test_auto_keeps_a_single_time():
    assert choose_offset([1.7e9]) == 0.0
    assert choose_offset(np.empty(0)) == 0.0


def test_auto_refuses_non_finite_times():
    with pytest.raises(TimeError, match="not a finite") as info:
        choose_offset([0.0, np.inf, 1.0])
    assert info.value.rows == [1]


@pytest.mark.parametrize("text", ["soon", "nan", "inf", ""])
def test_parse_time_offset_refuses_other_text(text):
    with pytest.raises(ValueError, match="auto, none, first or a number"):
        parse_time_offset(text)


def test_parse_time_offset_words_and_numbers():
    assert [parse_time_offset(t) for t in ("auto", "None", "First", "-1.5", "1e3")] == [
        "auto",
        "none",
        "first",
        -1.5,
        1000.0,
    ]


def test_choose_offset_refuses_a_non_number_policy():
    with pytest.raises(ValueError):
        choose_offset([0.0], True)
    with pytest.raises(ValueError):
        choose_offset([0.0], float("nan"))


# --- ordering ----------------------------------------------------------------------------------------------


def test_unsorted_rows_name_the_first_out_of_order_pair():
    with pytest.raises(TimeError, match="`sort=True`") as info:
        order_rows([0.0, 1.0, 3.0, 2.0, 4.0, 0.5])
    assert info.value.rows == [2, 3] and info.value.params == ("sort",)


def test_unsorted_rows_within_interleaved_groups():
    # Node 0 (rows 0, 2, 4, 6) goes back at row 6; node 1 (rows 1, 3, 5) at row 3, which comes first.
    times = [0.0, 10.0, 1.0, 5.0, 2.0, 11.0, 1.5]
    groups = [0, 1, 0, 1, 0, 1, 0]
    with pytest.raises(TimeError, match="same node") as info:
        order_rows(times, groups)
    assert info.value.rows == [1, 3]
    # Across nodes times may go back and forth: only node 0's drop at row 6 remains.
    with pytest.raises(TimeError) as info:
        order_rows([0.0, 10.0, 1.0, 11.0, 2.0, 12.0, 1.5], groups)
    assert info.value.rows == [4, 6]


def test_sorted_rows_and_equal_times_pass_unchanged():
    assert order_rows([0.0, 1.0, 1.0, 2.0]).tolist() == [0, 1, 2, 3]
    assert order_rows([0.0, 9.0, 1.0, 0.0], [0, 1, 0, 2]).tolist() == [0, 1, 2, 3]
    assert order_rows(np.empty(0)).tolist() == []


def test_sort_is_stable_per_group_and_keeps_groups_interleaved():
    times = np.array([2.0, 5.0, 1.0, 4.0, 1.0, 4.0])
    groups = np.array([0, 1, 0, 1, 0, 1])
    order = order_rows(times, groups, sort=True)
    # Node 0: rows 0, 2, 4 (times 2, 1, 1) -> 2, 4, 0 in node 0's slots; node 1 likewise -> 3, 5, 1.
    assert order.tolist() == [2, 3, 4, 5, 0, 1]
    assert times[order].tolist() == [1.0, 4.0, 1.0, 4.0, 2.0, 5.0]
    assert (groups[order] == groups).all()


def test_sort_without_groups_is_a_stable_sort_by_time():
    assert order_rows([3.0, 1.0, 2.0, 1.0], sort=True).tolist() == [1, 3, 2, 0]


def test_sort_leaves_sorted_input_alone():
    groups = np.tile([0, 1, 2], 50)
    times = np.repeat(np.arange(50.0), 3)
    assert order_rows(times, groups, sort=True).tolist() == list(range(150))


@settings(derandomize=True, max_examples=examples(200), deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 5)), max_size=30))
def test_sort_property(rows):
    groups = np.array([g for g, _ in rows], dtype=np.int64)
    times = np.array([t for _, t in rows], dtype=np.float64)
    order = order_rows(times, groups, sort=True)
    assert sorted(order.tolist()) == list(range(len(rows)))
    assert (groups[order] == groups).all()
    for g in set(groups.tolist()):
        picked = order[groups[order] == g]
        # By time, and equal times in file order (stable).
        assert [(times[r], r) for r in picked] == sorted((times[r], r) for r in picked)
    order_rows(times[order], groups[order])  # now in order: no error


def test_order_rows_needs_one_group_per_row():
    with pytest.raises(ValueError, match="shape"):
        order_rows([0.0, 1.0], [0])


# --- duplicates --------------------------------------------------------------------------------------------

DUP_TIMES = np.array([0.0, 1.0, 1.0, 2.0, 2.0, 2.0])
DUP_VALUES = np.array([10.0, 20.0, 40.0, 1.0, 2.0, 6.0])
DUP_VECTORS = np.stack([DUP_VALUES, -DUP_VALUES], axis=1)


def test_duplicates_error_names_both_rows():
    with pytest.raises(TimeError, match="repeats the time") as info:
        resolve_duplicates(DUP_TIMES, [DUP_VALUES], None, "error")
    assert info.value.rows == [1, 2]
    assert "`duplicates='first'|'last'|'mean'`" in info.value.reason and info.value.params == ("duplicates",)


@pytest.mark.parametrize(
    ("policy", "kept", "values"),
    [
        ("first", [0, 1, 3], [10.0, 20.0, 1.0]),
        ("last", [0, 2, 5], [10.0, 40.0, 6.0]),
        ("mean", [0, 1, 3], [10.0, 30.0, 3.0]),
    ],
)
def test_duplicate_policies(policy, kept, values):
    rows, (v, vec) = resolve_duplicates(DUP_TIMES, [DUP_VALUES, DUP_VECTORS], None, policy)
    assert rows.tolist() == kept
    assert v.tolist() == values
    assert vec.tolist() == [[x, -x] for x in values]
    assert DUP_TIMES[rows].tolist() == [0.0, 1.0, 2.0]


def test_duplicates_are_per_group_and_need_not_be_adjacent():
    # Node 0: rows 0, 2, 4 at 0, 1, 1; node 1: rows 1, 3 at 0, 0. Rows 0 and 1 share a time but not a node.
    times = np.array([0.0, 0.0, 1.0, 0.0, 1.0])
    groups = np.array([0, 1, 0, 1, 0])
    values = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    with pytest.raises(TimeError) as info:
        resolve_duplicates(times, [values], groups, "error")
    assert info.value.rows == [1, 3]
    assert resolve_duplicates(times, [values], groups, "first")[0].tolist() == [0, 1, 2]
    assert resolve_duplicates(times, [values], groups, "last")[0].tolist() == [0, 3, 4]
    rows, (mean,) = resolve_duplicates(times, [values], groups, "mean")
    assert rows.tolist() == [0, 1, 2] and mean.tolist() == [1.0, 3.0, 4.0]


def test_no_duplicates_returns_the_arrays_as_given():
    times = np.array([0.0, 0.0, 1.0, 1.0])
    values = np.arange(4.0)
    rows, (same,) = resolve_duplicates(times, [values], [0, 1, 0, 1], "error")
    assert rows.tolist() == [0, 1, 2, 3] and same is values


def test_mean_of_quaternion_duplicates_is_sign_aligned_and_normalized():
    c = np.sqrt(0.5)
    quats = np.array([[0.0, 0.0, 0.0, 2.0], [0.0, 0.0, c, c], [0.0, 0.0, -c, -c], [0.0, 0.0, 0.0, 1.0]])
    times = np.array([0.0, 1.0, 1.0, 2.0])
    rows, (plain, aligned) = resolve_duplicates(times, [quats, quats], None, "mean", quaternions=[1])
    assert rows.tolist() == [0, 1, 3]
    assert plain[1].tolist() == [0.0, 0.0, 0.0, 0.0]  # why the alignment is needed
    np.testing.assert_allclose(aligned[1], [0.0, 0.0, c, c], atol=1e-15)
    # Rows without a duplicate are not touched, not even normalized.
    assert aligned[0].tolist() == [0.0, 0.0, 0.0, 2.0] and aligned[2].tolist() == [0.0, 0.0, 0.0, 1.0]


def test_mean_of_quaternion_duplicates_that_cancel_is_a_rotation_error():
    quats = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    with pytest.raises(RotationValueError) as info:
        resolve_duplicates([0.0, 0.0, 1.0], [quats], None, "mean", quaternions=[0])
    assert info.value.indices == [0, 1]


def test_resolve_duplicates_refuses_bad_arguments():
    with pytest.raises(ValueError, match="error, first, last, mean"):
        resolve_duplicates([0.0], [], None, "newest")
    with pytest.raises(ValueError, match="rows"):
        resolve_duplicates([0.0, 1.0], [np.zeros(3)], None, "first")
    with pytest.raises(ValueError, match="quaternions"):
        resolve_duplicates([0.0, 1.0], [np.zeros((2, 3))], None, "mean", quaternions=[0])


def duplicate_oracle(times, groups, values, policy):
    """Python dicts, one row at a time: (kept rows ascending, values)."""
    runs: dict[tuple[int, float], list[int]] = {}
    for row, key in enumerate(zip(groups, times, strict=True)):
        runs.setdefault(key, []).append(row)
    picked = {"first": lambda r: r[0], "last": lambda r: r[-1], "mean": lambda r: r[0]}[policy]
    result = sorted(
        (picked(r), sum(values[i] for i in r) / len(r) if policy == "mean" else None, r)
        for r in runs.values()
    )
    kept = [row for row, _, _ in result]
    out = [mean if policy == "mean" and len(r) > 1 else values[row] for row, mean, r in result]
    return kept, out


@settings(derandomize=True, max_examples=examples(200), deadline=None)
@given(
    st.lists(st.tuples(st.integers(0, 2), st.integers(0, 4), st.integers(-8, 8)), max_size=25),
    st.sampled_from(["first", "last", "mean"]),
)
def test_duplicates_property(rows, policy):
    groups = [g for g, _, _ in rows]
    times = [float(t) for _, t, _ in rows]
    values = [float(v) for _, _, v in rows]
    kept, (out,) = resolve_duplicates(
        np.array(times), [np.array(values)], np.array(groups, dtype=np.int64), policy
    )
    expected_kept, expected_values = duplicate_oracle(times, groups, values, policy)
    assert kept.tolist() == expected_kept
    np.testing.assert_allclose(out, expected_values, rtol=1e-15, atol=0)


def test_mean_quaternions_of_q_and_minus_q_is_q():
    q = np.array([0.1, -0.2, 0.3, 0.9])
    q /= np.linalg.norm(q)
    np.testing.assert_allclose(mean_quaternions([q, -q]), q, atol=1e-15)
    np.testing.assert_allclose(mean_quaternions([-q, q, q]), -q, atol=1e-15)  # the first one's hemisphere


def test_mean_quaternions_of_two_nearby_rotations():
    c10, s10 = np.cos(np.radians(5)), np.sin(np.radians(5))  # half of 10 degrees about z
    a = np.array([0.0, 0.0, 0.0, 1.0])
    b = -np.array([0.0, 0.0, s10, c10])  # 10 degrees about z, stored with the other sign
    mean = mean_quaternions([a, b])
    half = np.radians(2.5)  # the mean is the 5-degree rotation
    np.testing.assert_allclose(mean, [0.0, 0.0, np.sin(half), np.cos(half)], atol=1e-15)


def test_mean_quaternions_refuses_bad_input():
    with pytest.raises(ValueError, match="shape"):
        mean_quaternions(np.zeros((0, 4)))
    with pytest.raises(RotationValueError):
        mean_quaternions(np.zeros((2, 4)))


# --- the time rules together --------------------------------------------------------------------------------


def test_apply_time_rules_leaves_one_increasing_node_as_it_is():
    values = np.arange(6.0).reshape(3, 2)
    done = apply_time_rules([0.5, 1.0, 2.0], [values], offset="none")
    assert done.rows is None and done.merged == 0 and done.shift == 0.0
    assert done.values[0] is values  # no copy for the common case
    assert done.times.tolist() == [0.5, 1.0, 2.0]


def test_apply_time_rules_sorts_merges_and_says_where_each_row_came_from():
    # Two nodes interleaved; node 0 out of order, with a repeated time.
    raw = [3.0, 0.0, 1.0, 1.0, 3.0]
    groups = np.array([0, 1, 0, 1, 0])
    values = np.array([[30.0], [0.0], [10.0], [11.0], [31.0]])
    done = apply_time_rules(raw, [values], groups, offset="none", sort=True, duplicates="last")
    assert done.merged == 1
    # Sorted within node 0, nodes still interleaved; row 0 (time 3) merged into row 4, the last of its time.
    assert done.rows.tolist() == [2, 1, 3, 4]
    assert done.times.tolist() == [1.0, 0.0, 1.0, 3.0]
    assert done.groups.tolist() == [0, 1, 1, 0]
    assert done.values[0].ravel().tolist() == [10.0, 0.0, 11.0, 31.0]


def test_apply_time_rules_names_rows_as_passed_in_every_error():
    # The duplicate pair is found after sorting; its rows are still those of the input.
    with pytest.raises(TimeError) as info:
        apply_time_rules([2.0, 1.0, 2.0], [np.zeros((3, 1))], offset="none", sort=True)
    assert info.value.rows == [0, 2] and info.value.params == ("duplicates",)
    with pytest.raises(TimeError, match="pass `sort=True`") as info:
        apply_time_rules([0.0, 2.0, 1.0], [np.zeros((3, 1))], offset="none")
    assert info.value.rows == [1, 2]


def test_check_not_negative_names_the_first_negative_row():
    check_not_negative([0.0, 1.0])
    with pytest.raises(TimeError, match=r"time -2 s is negative .*\(or SECONDS\)$") as info:
        check_not_negative([0.0, -2.0, -3.0])
    assert info.value.rows == [1]


# --- float32 -----------------------------------------------------------------------------------------------


def test_check_float32_names_the_colliding_rows():
    times = np.array([999.0, 1000.0, 1000.00001, 1001.0, 1001.00001])
    with pytest.raises(TimeError) as info:
        check_float32(times)
    assert info.value.rows == [1, 2]
    assert "same in float32" in info.value.reason and "`time_offset='auto'`" in info.value.reason
    assert "6.1e-05" in info.value.reason


def test_check_float32_compares_within_each_group():
    # Rows 0 and 1 share a time but belong to different nodes; node 0's rows 0 and 2 collide.
    times = np.array([1000.0, 1000.0, 1000.00001, 1001.0])
    groups = np.array([0, 1, 0, 1])
    with pytest.raises(TimeError) as info:
        check_float32(times, groups)
    assert info.value.rows == [0, 2]
    assert check_float32(np.array([1000.0, 1000.0, 1001.0]), [0, 1, 0]).tolist() == [1000.0, 1000.0, 1001.0]


def test_check_float32_returns_the_float32_times():
    times = np.arange(10) / 30
    times32 = check_float32(times)
    assert times32.dtype == np.float32 and (times32 == times.astype(np.float32)).all()


@pytest.mark.parametrize(
    ("times", "row", "words"),
    [
        ([0.0, 1.0, 1e39], 2, "range of float32"),
        ([0.0, -0.5, 1.0], 1, "negative"),
        ([0.0, np.nan], 1, "not a finite"),
    ],
)
def test_check_float32_refuses_times_glTF_cannot_store(times, row, words):
    with pytest.raises(TimeError, match=words) as info:
        check_float32(times)
    assert info.value.rows == [row]


def test_check_float32_reports_times_that_do_not_increase_as_such():
    with pytest.raises(TimeError, match="does not increase") as info:
        check_float32([0.0, 1.0, 1.0])
    assert info.value.rows == [1, 2]


@pytest.mark.parametrize(
    ("times", "kind"),
    [
        ([0.0, 1.0, 2.0], None),
        ([1000.0, 1000.00001], "collision"),
        ([0.0, 1.0, 1e39], "overflow"),
        ([-0.5, 1.0], "negative"),
        ([-1e-50, 1.0], None),  # stored as -0.0: not below 0
        ([16777216.0, 16777217.0], "collision"),
    ],
)
def test_the_csv_reader_and_the_gltf_writer_follow_check_float32(times, kind, tmp_path):
    # One float32 time rule: what check_float32 refuses, the writer refuses; what it takes, the writer takes.
    from quatconv.core.model import Track
    from quatconv.core.timebase import Float32TimeError
    from quatconv.io.gltf.writer import DocumentBuilder

    if kind is None:
        check_float32(times)
    else:
        with pytest.raises(Float32TimeError) as info:
            check_float32(times)
        assert info.value.kind == kind
    track = Track("n", "translation", np.array(times), np.zeros((len(times), 3)))
    builder = DocumentBuilder()
    if kind is None:
        builder.times(track)
    else:
        with pytest.raises(InputDataError, match=r"^track 'n' translation: "):
            builder.times(track)


@pytest.mark.parametrize(
    ("times", "message"),
    [
        ("0\n1e39\n", r"^t\.csv:3: time 1e\+39 s is too large for glTF's float32 times$"),
        ("1000\n1000.00001\n", r"^t\.csv:3: time 1000\.00001 and line 2's 1000\.0 are the same in float32"),
    ],
)
def test_the_csv_reader_says_the_float32_rule_per_line(times, message):
    import io

    from quatconv.io.csv.reader import read_csv
    from quatconv.options import TimeOptions

    rows = "".join(f"{t},0,0,0,1\n" for t in times.split())
    stream = io.BytesIO(f"time,qx,qy,qz,qw\n{rows}".encode())
    stream.name = "t.csv"
    with pytest.raises(InputDataError, match=message):
        read_csv(stream, time=TimeOptions(time_offset="none"))


# --- scale and the module as a whole -------------------------------------------------------------------------


def test_a_million_rows_in_three_nodes():
    # Vectorized all the way: a pass per row would take seconds here.
    n = 1_000_000
    groups = np.tile(np.arange(3), n // 3 + 1)[:n]
    times = np.repeat(np.arange(n // 3 + 1) / 1000.0, 3)[:n]
    times[30::300] = times[27::300][: times[30::300].size]  # every 100th key of node 0 repeats the one before
    order = order_rows(times, groups)
    assert order.tolist() == list(range(n))
    kept, (values,) = resolve_duplicates(times, [times * 2], groups, "mean")
    assert kept.size == n - times[30::300].size
    assert (values == times[kept] * 2).all()
    check_float32(times[kept], groups[kept])


def test_docstring_examples():
    result = doctest.testmod(timebase, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 10
    assert result.failed == 0
