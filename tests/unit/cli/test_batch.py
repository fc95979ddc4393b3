"""quatconv.cli.batch: the warning codes --error-on accepts are those the sources use (batches run in real
processes in tests/e2e/test_batch.py)."""

from __future__ import annotations

import re

from quatconv.cli.batch import WARNING_CODES
from tests.paths import ROOT


def test_every_warning_code_in_the_sources_is_known():
    found = set()
    for path in (ROOT / "quatconv").rglob("*.py"):
        found |= set(re.findall(r"""["']([WI]-[A-Z0-9]+(?:-[A-Z0-9]+)*)["']""", path.read_text()))
    assert found == set(WARNING_CODES)
