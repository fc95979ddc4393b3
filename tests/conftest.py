"""Shared test machinery: the Khronos glTF-Validator and three.js, run on every glTF/GLB file a test writes.

After each test that used tmp_path, every .gltf/.glb below it is validated (tests/validator.py: a single
Node process serves the whole session); the test fails on any error or warning, and on any info or hint
other than those docs/gltf.md explains ("Validator results"). Every one of those files that quatconv wrote is also played in three.js
and compared with quatconv's own sampler (tests/consumer.py). Mark a test `no_validate` only for files
that are deliberately invalid input, never for quatconv output.

The tiers (tests/unit, tests/cli, tests/e2e) differ only in what happens without Node:
- tests/e2e always validates and plays; without the validator or three.js its tests error at set-up, with
  a message saying to run `make test` (npm ci), never skip.
- tests/unit and tests/cli validate when the validator is installed (node on PATH and npm ci done in
  tools/validator) and play when three.js is (tests/consumers), so `make test` checks every file it did
  before; without them they run unchecked (`make test-fast`). QUATCONV_REQUIRE_NODE=1 (`make test` sets
  it) makes the checks mandatory there too: a missing validator or three.js is then an error, not a pass.

Nothing here starts a process or imports a module that does unless a test needs the check
(tests/cli/test_tiers.py holds the fixture layer to that).
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import time
from collections import Counter
from pathlib import Path
from types import ModuleType

import pytest

from tests import fast_tier
from tests.paths import FIXTURES, REAL_GLTF, TESTS, THREE_PACKAGE, VALIDATOR_PACKAGE

REQUIRE_NODE = os.environ.get("QUATCONV_REQUIRE_NODE") == "1"
"""QUATCONV_REQUIRE_NODE=1: the unit and cli tiers need the validator and three.js as e2e does."""

STATS = {"files": 0, "seconds": 0.0, "unvalidated": 0, "unplayed": 0}


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "no_validate: the files this test writes are deliberately invalid")
    config.addinivalue_line(
        "markers", "walk_c_only: a walk_backend test that runs on the compiled walk only (the test says why)"
    )
    fast_tier.ON = fast_tier.slow_tests_deselected(config.getoption("markexpr"))


WALK_BACKENDS = ("c", "numpy")


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """A test that uses walk_backend runs once on each reduction walk (walk_c_only: the compiled one)."""
    if "walk_backend" in metafunc.fixturenames:
        names = ["c"] if metafunc.definition.get_closest_marker("walk_c_only") else list(WALK_BACKENDS)
        metafunc.parametrize("walk_backend", names, indirect=True)


@pytest.fixture
def walk_backend(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    """The reduction walk this run of the test uses, "c" or "numpy": quatconv.core.reduce calls it, and so
    do quatconv processes the test starts (QUATCONV_WALK). The compiled walk is required, not skipped
    when missing: CI always builds it."""
    from quatconv.core import reduce
    from quatconv.core import walk_backend as _walk_backend

    module = _walk_backend.load(request.param)
    monkeypatch.setattr(reduce, "_walk", module)
    monkeypatch.setenv(_walk_backend.ENV_VAR, request.param)
    return module


def tier(node: pytest.Item) -> str:
    """unit, cli or e2e: the folder of tests/ the test sits in (anything else counts as e2e)."""
    try:
        first = Path(node.path).resolve().relative_to(TESTS).parts[0]
    except ValueError:
        return "e2e"
    return first if first in ("unit", "cli") else "e2e"


@functools.cache
def validator_installed() -> bool:
    return shutil.which("node") is not None and VALIDATOR_PACKAGE.exists()


@functools.cache
def three_installed() -> bool:
    return shutil.which("node") is not None and THREE_PACKAGE.exists()


def checks(node: pytest.Item) -> tuple[bool, bool]:
    """(validate, play): whether this test's glTF outputs go through the validator, and through three.js."""
    if tier(node) == "e2e" or REQUIRE_NODE:
        return True, True
    return validator_installed(), three_installed()


def _started(factory):
    """A Node helper started, or the test failed (set-up error) with what to install: never skipped."""
    try:
        return factory()
    except RuntimeError as exc:
        message = str(exc)
    pytest.fail(message, pytrace=False)


@pytest.fixture(scope="session")
def validator():
    from tests.validator import Validator

    v = _started(Validator)
    yield v
    v.close()


@pytest.fixture(scope="session")
def three_player():
    from tests.consumer import ThreePlayer

    player = _started(ThreePlayer)
    yield player
    player.close()


def gltf_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.suffix.lower() in (".gltf", ".glb") and p.is_file())


def pytest_terminal_summary(terminalreporter) -> None:
    if STATS["files"]:
        terminalreporter.write_line(
            f"three.js playback of quatconv outputs (conftest hook): {STATS['files']} files, "
            f"{STATS['seconds']:.1f} s"
        )
    for key, what in (("unvalidated", "the Khronos validator"), ("unplayed", "three.js")):
        if STATS[key]:
            terminalreporter.write_line(
                f"{STATS[key]} unit/cli tests ran without {what} (not installed); `make test` includes it"
            )


@pytest.fixture
def allow_issues_of(request: pytest.FixtureRequest, _inherited_issues: Counter):
    """allow_issues_of(path): outputs of this test may repeat the validator issues that input has."""
    validate, _ = checks(request.node)
    if not validate:
        return lambda path: Counter()  # nothing validates this test's outputs: nothing to allow
    validator = request.getfixturevalue("validator")

    def allow(path: Path) -> Counter:
        counts = validator.issue_counts(Path(path).resolve())
        for key, n in counts.items():
            _inherited_issues[key] = max(_inherited_issues[key], n)
        return counts

    return allow


@pytest.fixture
def _inherited_issues() -> Counter:
    return Counter()


@pytest.fixture(autouse=True)
def _validate_written_gltf(request: pytest.FixtureRequest, _inherited_issues: Counter):
    """Every glTF/GLB a test leaves in its tmp_path goes through the real validator, and every one that
    quatconv wrote is played in three.js and compared with quatconv's sampler (tests/consumer.py), as
    checks() says for the test's tier.

    Only a test that uses tmp_path (itself or through its fixtures) can leave a file there. For it, and
    when a validator runs, tmp_path is asked for here, which makes it outlive this fixture's teardown,
    where the check runs; the others get no folder made for them (about 0.6 ms each, thousands of times).
    """
    validate, play = checks(request.node)
    validator = request.getfixturevalue("validator") if validate else None
    three_player = request.getfixturevalue("three_player") if play else None
    STATS["unvalidated"] += not validate
    STATS["unplayed"] += not play
    wrote_there = validator is not None and "tmp_path" in request.fixturenames
    tmp_path = request.getfixturevalue("tmp_path") if wrote_there else None
    yield
    if request.node.get_closest_marker("no_validate") or tmp_path is None:
        return
    for path in gltf_files(tmp_path):
        validator.assert_valid(path, _inherited_issues)
        if three_player is not None:
            from tests.consumer import compare_with_three, written_by_quatconv

            if written_by_quatconv(path):
                start = time.monotonic()
                compare_with_three(three_player, path)
                STATS["files"] += 1
                STATS["seconds"] += time.monotonic() - start


@pytest.fixture
def fixtures_dir() -> Path:
    return FIXTURES


@pytest.fixture
def rigged_model(tmp_path, allow_issues_of):
    """RiggedSimple (COLLADA2GLTF) with node names added: meshes, a skin, and a root node with a matrix."""
    doc = json.loads((REAL_GLTF / "khronos" / "RiggedSimple.gltf").read_text())
    for index, name in enumerate(["Root", "Mesh", "Bone1", "Bone2", "Armature"]):
        doc["nodes"][index]["name"] = name
    doc["animations"][0]["name"] = "Wave"
    path = tmp_path / "model" / "rigged.gltf"
    path.parent.mkdir()
    path.write_text(json.dumps(doc))
    allow_issues_of(path)  # its own warning (NODE_SKINNED_MESH_NON_ROOT) comes from COLLADA2GLTF
    return path
