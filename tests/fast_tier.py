"""The fast tier, `make test-fast`: a run whose -m expression leaves out the tests marked slow. It checks
the same properties as `make test` on less: each hypothesis test draws a quarter of its examples
(examples()), and the walk comparison's seeded tracks have half their keys (keys()). Any other run
(`make test`, plain `pytest`) draws the full counts at the full sizes.

tests/conftest.py sets ON in pytest_configure, before any test module is imported: the settings
decorators and module constants that call examples() and keys() run at import time.
"""

from __future__ import annotations

from _pytest.mark.expression import Expression

EXAMPLES_SHARE = 4
MINIMUM_EXAMPLES = 10
KEYS_SHARE = 2

ON = False
"""True in a run that deselects the slow tests (tests/conftest.py sets it with slow_tests_deselected)."""


def slow_tests_deselected(markexpr: str) -> bool:
    """Whether a -m expression leaves out a test marked slow, as `make test-fast`'s "not slow" does."""
    if not markexpr:
        return False
    return not Expression.compile(markexpr).evaluate(lambda name, /, **kwargs: name == "slow")


def examples(full: int) -> int:
    """max_examples for a hypothesis test whose full count is `full`: all of it, or its fast-tier share."""
    return min(full, max(MINIMUM_EXAMPLES, full // EXAMPLES_SHARE)) if ON else full


def keys(full: int) -> int:
    """The length of a seeded track whose full length is `full` keys: all of it, or its fast-tier share."""
    return full // KEYS_SHARE if ON else full
