"""Shared test machinery: the Khronos glTF-Validator, run on every glTF/GLB file a test writes.

A single Node process (tools/validator/validate.js) serves the whole session. After each test that used
tmp_path, every .gltf/.glb below it is validated; the test fails on any error or warning, and on any
info or hint other than those docs/gltf.md explains (ALLOWED_INFOS, under "Validator results"). Mark a test `no_validate` only for files
that are deliberately invalid input, never for quatconv output.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import threading
import time
from collections import Counter
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parent.parent
VALIDATOR_SCRIPT = ROOT / "tools" / "validator" / "validate.js"
VALIDATOR_PACKAGE = ROOT / "tools" / "validator" / "node_modules" / "gltf-validator" / "package.json"

# Infos docs/gltf.md explains: NODE_EMPTY appears only with --mesh none (nodes without a mesh).
ALLOWED_INFOS = {"NODE_EMPTY"}


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "no_validate: the files this test writes are deliberately invalid")
    config.addinivalue_line(
        "markers", "walk_c_only: a walk_backend test that runs on the compiled walk only (the test says why)"
    )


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


class Validator:
    def __init__(self) -> None:
        node = shutil.which("node")
        if node is None or not VALIDATOR_PACKAGE.exists():
            raise RuntimeError(
                "the Khronos glTF-Validator is not installed: run `make test` (it runs npm ci in tools/validator)"
            )
        self._proc = subprocess.Popen(
            [node, str(VALIDATOR_SCRIPT)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
        )
        self._lock = threading.Lock()
        self.checked: list[Path] = []

    def report(self, path: Path) -> dict:
        with self._lock:
            assert self._proc.stdin is not None and self._proc.stdout is not None
            self._proc.stdin.write(f"{path}\n")
            self._proc.stdin.flush()
            line = self._proc.stdout.readline()
        if not line:
            raise RuntimeError("the validator process ended unexpectedly")
        result = json.loads(line)
        if "error" in result:
            raise RuntimeError(f"validator failed on {path}: {result['error']}")
        self.checked.append(path)
        return result["issues"]

    def assert_valid(self, path: Path, inherited: Counter | None = None) -> dict:
        issues = self.report(path)
        budget = Counter(inherited or {})
        bad = []
        for m in issues["messages"]:
            key = (m["code"], m["severity"])
            if budget[key] > 0:
                budget[key] -= 1
            elif m["severity"] < 2 or m["code"] not in ALLOWED_INFOS:
                bad.append(m)
        assert not bad, f"{path}: validator reported {json.dumps(bad, indent=1)}"
        return issues

    def issue_counts(self, path: Path) -> Counter:
        return Counter((m["code"], m["severity"]) for m in self.report(path)["messages"])

    def close(self) -> None:
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.close()
        self._proc.wait(timeout=10)
        self._proc.stdout.close()


@pytest.fixture(scope="session")
def validator():
    v = Validator()
    yield v
    v.close()


def gltf_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.suffix.lower() in (".gltf", ".glb") and p.is_file())


PLAYBACK = {"files": 0, "seconds": 0.0}


@pytest.fixture(scope="session")
def three_player():
    from tests.consumer import ThreePlayer

    player = ThreePlayer()
    yield player
    player.close()


def pytest_terminal_summary(terminalreporter) -> None:
    if PLAYBACK["files"]:
        terminalreporter.write_line(
            f"three.js playback of quatconv outputs (conftest hook): {PLAYBACK['files']} files, "
            f"{PLAYBACK['seconds']:.1f} s"
        )


@pytest.fixture
def allow_issues_of(validator: Validator, _inherited_issues: Counter):
    """allow_issues_of(path): outputs of this test may repeat the validator issues that input has."""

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
def _validate_written_gltf(
    request: pytest.FixtureRequest,
    tmp_path: Path,
    validator: Validator,
    _inherited_issues: Counter,
    three_player,
):
    """Every glTF/GLB a test leaves in its tmp_path goes through the real validator, and every one that
    quatconv wrote is played in three.js and compared with quatconv's sampler (tests/consumer.py).

    Requesting tmp_path here makes it outlive this fixture's teardown, which is where the check runs.
    """
    from tests.consumer import compare_with_three, written_by_quatconv

    yield
    if request.node.get_closest_marker("no_validate"):
        return
    for path in gltf_files(tmp_path):
        validator.assert_valid(path, _inherited_issues)
        if written_by_quatconv(path):
            start = time.monotonic()
            compare_with_three(three_player, path)
            PLAYBACK["files"] += 1
            PLAYBACK["seconds"] += time.monotonic() - start


@pytest.fixture
def fixtures_dir() -> Path:
    return ROOT / "fixtures"


@pytest.fixture
def rigged_model(tmp_path, allow_issues_of):
    """RiggedSimple (COLLADA2GLTF) with node names added: meshes, a skin, and a root node with a matrix."""
    doc = json.loads((ROOT / "tests" / "data" / "real-gltf" / "khronos" / "RiggedSimple.gltf").read_text())
    for index, name in enumerate(["Root", "Mesh", "Bone1", "Bone2", "Armature"]):
        doc["nodes"][index]["name"] = name
    doc["animations"][0]["name"] = "Wave"
    path = tmp_path / "model" / "rigged.gltf"
    path.parent.mkdir()
    path.write_text(json.dumps(doc))
    allow_issues_of(path)  # its own warning (NODE_SKINNED_MESH_NON_ROOT) comes from COLLADA2GLTF
    return path
