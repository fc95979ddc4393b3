"""The fast tier's hypothesis budget (tests/hypothesis_budget.py): a run that deselects the slow tests
draws a share of each test's examples, any other run (`make test`) draws them all."""

from __future__ import annotations

import pytest

from tests import hypothesis_budget
from tests.hypothesis_budget import slow_tests_deselected


@pytest.mark.parametrize(
    ("markexpr", "fast"),
    [("", False), ("slow", False), ("not no_validate", False), ("slow or not slow", False),
     ("not slow", True), ("not slow and not no_validate", True), ("no_validate", True)],
)  # fmt: skip
def test_the_fast_tier_is_a_run_that_leaves_out_the_slow_tests(markexpr, fast):
    assert slow_tests_deselected(markexpr) is fast


def test_this_run_draws_the_budget_of_its_tier(pytestconfig):
    assert hypothesis_budget.FAST_TIER is slow_tests_deselected(pytestconfig.getoption("markexpr"))


def test_the_full_count_outside_the_fast_tier_and_a_share_in_it(monkeypatch):
    monkeypatch.setattr(hypothesis_budget, "FAST_TIER", False)
    assert [hypothesis_budget.examples(n) for n in (5, 40, 400)] == [5, 40, 400]
    monkeypatch.setattr(hypothesis_budget, "FAST_TIER", True)
    assert [hypothesis_budget.examples(n) for n in (5, 40, 400)] == [5, 10, 100]
