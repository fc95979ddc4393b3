"""The Khronos glTF-Validator (npm gltf-validator, tools/validator/validate.js), one Node process a session.

tests/conftest.py starts it (only for the tests whose outputs it validates) and runs it on every
.gltf/.glb a test leaves in its tmp_path: a test fails on any error or warning, and on any info or hint
other than those docs/gltf.md explains under "Validator results" (ALLOWED_INFOS).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import threading
from collections import Counter
from pathlib import Path

from tests.paths import NODE_HELP, VALIDATOR_PACKAGE, VALIDATOR_SCRIPT

# Infos docs/gltf.md explains: NODE_EMPTY appears only with --mesh none (nodes without a mesh).
ALLOWED_INFOS = {"NODE_EMPTY"}


class Validator:
    def __init__(self) -> None:
        node = shutil.which("node")
        if node is None or not VALIDATOR_PACKAGE.exists():
            missing = "no node on PATH" if node is None else f"no {VALIDATOR_PACKAGE}"
            raise RuntimeError(
                f"the Khronos glTF-Validator is not installed ({missing}): "
                f"{NODE_HELP.format(folder='tools/validator')}"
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
