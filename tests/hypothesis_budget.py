"""How many examples a hypothesis test in tests/unit or tests/cli draws: `examples(full)`.

A run that selects the tests marked slow (`make test`, plain `pytest`) draws each test's full count; the fast
tier (`make test-fast`, which deselects them with -m "not slow") draws a quarter of it, at least
FAST_MINIMUM. The properties are the same in both, only the number of examples drawn differs, so
`make test` keeps the search the counts were chosen for and the fast tier stays a quick check.
tests/conftest.py sets FAST_TIER in pytest_configure, before any test module is imported (the settings
decorators call examples() at import time).
"""

from __future__ import annotations

from _pytest.mark.expression import Expression

FAST_SHARE = 4
FAST_MINIMUM = 10

FAST_TIER = False
"""True in a run that deselects the slow tests (tests/conftest.py sets it with slow_tests_deselected)."""


def slow_tests_deselected(markexpr: str) -> bool:
    """Whether a -m expression leaves out a test marked slow, as `make test-fast`'s "not slow" does."""
    if not markexpr:
        return False
    return not Expression.compile(markexpr).evaluate(lambda name, /, **kwargs: name == "slow")


def examples(full: int) -> int:
    """max_examples for a test whose full count is `full`: all of it, or its fast-tier share."""
    return min(full, max(FAST_MINIMUM, full // FAST_SHARE)) if FAST_TIER else full
