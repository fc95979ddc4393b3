"""Where the tests find the repository's files, whichever folder of tests/ a test module sits in."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "fixtures"
TESTS = ROOT / "tests"
REAL_GLTF = TESTS / "data" / "real-gltf"
CORPUS = TESTS / "corpus"

# The Node packages the e2e tier runs (npm ci in each folder; `make test` does it).
VALIDATOR_SCRIPT = ROOT / "tools" / "validator" / "validate.js"
VALIDATOR_PACKAGE = ROOT / "tools" / "validator" / "node_modules" / "gltf-validator" / "package.json"
PLAYER_SCRIPT = TESTS / "consumers" / "play.js"
THREE_PACKAGE = TESTS / "consumers" / "node_modules" / "three" / "package.json"
NODE_HELP = (
    "run `make test` (it runs npm ci in {folder}), or run npm ci there yourself; without Node, "
    "`make test-fast` runs the unit and cli tiers"
)
