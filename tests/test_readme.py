"""README and the docs quote what quatconv really prints, and README's examples run as written."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from quatconv.cli.main import cli

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_readme_documents_every_exit_code():
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 3 |", "| 4 |", "| 5 |", "| 141 |"):
        assert code in README
    errors = (ROOT / "docs" / "errors.md").read_text()
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 3 |", "| 4 |", "| 5 |", "| 130, 143 |", "| 141 |"):
        assert code in errors


def test_readme_shows_what_make_demo_prints(tmp_path, monkeypatch):
    block = re.search(r"`make demo` prints what it read and wrote:\n\n```\n(.*?)\n```", README, re.S)
    assert block, "README lacks the demo output"
    makefile = (ROOT / "Makefile").read_text()
    command = re.search(r"\$\(BIN\)/quatconv (convert .*)", makefile).group(1).split()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fixtures").mkdir()
    (tmp_path / "build").mkdir()
    (tmp_path / "fixtures" / "door_euler.csv").write_bytes(
        (ROOT / "fixtures" / "door_euler.csv").read_bytes()
    )
    result = CliRunner().invoke(cli, command)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == block.group(1)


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
    assert 5 <= len(lines) <= 8
    for line in lines:
        assert line.startswith(("quatconv ", "cat fixtures/")), line
        result = subprocess.run(
            ["bash", "-c", f"set -o pipefail; {line}"],
            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120, check=False,
        )  # fmt: skip
        assert result.returncode == 0, f"{line}\n{result.stderr}"


def test_reduction_example_is_what_quatconv_prints(tmp_path, monkeypatch):
    page = (ROOT / "docs" / "reduction.md").read_text()
    block = re.search(r"```\n\$ quatconv (convert [^\n]*)\n(.*?)\n```", page, re.S)
    assert block, "docs/reduction.md lacks its example"
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fixtures").mkdir()
    (tmp_path / "build").mkdir()
    (tmp_path / "fixtures" / "arm_quat.csv").write_bytes((ROOT / "fixtures" / "arm_quat.csv").read_bytes())
    result = CliRunner().invoke(cli, block.group(1).split())
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == block.group(2)
