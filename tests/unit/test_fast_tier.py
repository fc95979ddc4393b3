"""The fast tier (tests/fast_tier.py): a run that deselects the slow tests draws a share of each
hypothesis test's examples and walks shorter seeded tracks; any other run (`make test`) draws them all."""

from __future__ import annotations

import pytest

from tests import fast_tier
from tests.fast_tier import slow_tests_deselected


@pytest.mark.parametrize(
    ("markexpr", "fast"),
    [("", False), ("slow", False), ("not no_validate", False), ("slow or not slow", False),
     ("not slow", True), ("not slow and not no_validate", True), ("no_validate", True)],
)  # fmt: skip
def test_the_fast_tier_is_a_run_that_leaves_out_the_slow_tests(markexpr, fast):
    assert slow_tests_deselected(markexpr) is fast


def test_this_run_is_in_the_tier_its_marker_expression_says(pytestconfig):
    assert fast_tier.ON is slow_tests_deselected(pytestconfig.getoption("markexpr"))


def test_the_full_budget_outside_the_fast_tier_and_a_share_in_it(monkeypatch):
    monkeypatch.setattr(fast_tier, "ON", False)
    assert [fast_tier.examples(n) for n in (5, 40, 400)] == [5, 40, 400]
    assert fast_tier.keys(3000) == 3000
    monkeypatch.setattr(fast_tier, "ON", True)
    assert [fast_tier.examples(n) for n in (5, 40, 400)] == [5, 10, 100]
    assert fast_tier.keys(3000) == 1500
