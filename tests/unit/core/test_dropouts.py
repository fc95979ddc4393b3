"""core.dropouts: the --on-invalid policies on arrays (rows in, rows out; the CLI tests are in
test_cli_dropouts.py)."""

from __future__ import annotations

import numpy as np
import pytest

from quatconv.core.dropouts import DropoutError, apply_on_invalid

QUATS = np.array([[0, 0, 0, 1.0], [0, 0, 0, 0], [0, 0, 1.0, 0], [np.nan, 0, 0, 1]])


def test_error_policy_and_valid_rows_leave_nothing_to_do():
    assert apply_on_invalid("quat", QUATS, np.arange(4.0), None, "error", 1e-3) is None
    assert apply_on_invalid("quat", QUATS[[0, 2]], np.arange(2.0), None, "drop", 1e-3) is None


def test_drop_keeps_the_valid_rows():
    done = apply_on_invalid("quat", QUATS, np.arange(4.0), None, "drop", 1e-3)
    assert done.kept.tolist() == [0, 2] and done.filled is None and done.count == 2


def test_hold_fills_from_the_previous_valid_row_of_the_same_node():
    groups = np.array([0, 0, 1, 1])
    done = apply_on_invalid("quat", QUATS, np.arange(4.0), groups, "hold", 1e-3)
    assert done.kept is None and done.bad.tolist() == [False, True, False, True]
    np.testing.assert_array_equal(done.filled, QUATS[[0, 0, 2, 2]])


@pytest.mark.parametrize(
    ("policy", "message"),
    [("drop", "every row has an invalid rotation; nothing is left"),
     ("hold", "`on_invalid='hold'`: a node has no valid rotation at all")],
)  # fmt: skip
def test_a_policy_that_cannot_work_says_why(policy, message):
    groups = np.array([0, 1]) if policy == "hold" else None
    rows = QUATS[[1, 3]] if policy == "drop" else QUATS[[0, 1]]
    with pytest.raises(DropoutError, match=f"^{message}$"):
        apply_on_invalid("quat", rows, np.arange(2.0), groups if policy == "hold" else None, policy, 1e-3)
