"""README's examples run as written, in a shell, from a folder holding the fixtures."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.paths import ROOT

README = (ROOT / "README.md").read_text()


def readme_examples() -> list[str]:
    section = README[README.index("## Examples") :]
    block = re.search(r"```sh\n(.*?)```", section, re.S)
    assert block, "README's Examples section lacks its sh block"
    return [line.split("  #")[0].strip() for line in block.group(1).splitlines() if line.strip()]


def test_readme_examples_run(tmp_path):
    pytest.importorskip("matplotlib")
    shutil.copytree(ROOT / "fixtures", tmp_path / "fixtures")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    env["MPLCONFIGDIR"] = str(tmp_path / ".mpl")
    lines = readme_examples()
    assert 5 <= len(lines) <= 10  # a screenful
    for line in lines:
        assert line.startswith(("quatconv ", "cat fixtures/")), line
        result = subprocess.run(
            ["bash", "-c", f"set -o pipefail; {line}"],
            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120, check=False,
        )  # fmt: skip
        assert result.returncode == 0, f"{line}\n{result.stderr}"
