"""Where the tests find the repository's files, whichever folder of tests/ a test module sits in."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "fixtures"
TESTS = ROOT / "tests"
REAL_GLTF = TESTS / "data" / "real-gltf"
CORPUS = TESTS / "corpus"
