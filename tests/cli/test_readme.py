"""README quotes the real --help text and what `make demo` prints, so it cannot drift from the code."""

from __future__ import annotations

import re

from tests.cli.runner import invoke
from tests.paths import ROOT

README = (ROOT / "README.md").read_text()


def test_readme_quotes_convert_help_exactly():
    block = re.search(r"<!-- help:convert -->\n```\n(.*?)```\n<!-- /help:convert -->", README, re.S)
    assert block, "README lacks the convert --help block"
    result = invoke("convert", "--help", prog_name="quatconv")
    assert result.exit_code == 0
    assert block.group(1) == result.output


def test_readme_documents_every_exit_code():
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 3 |", "| 4 |", "| 5 |"):
        assert code in README


def test_readme_shows_what_make_demo_prints(tmp_path, monkeypatch):
    block = re.search(r"`make demo` prints what it read and wrote:\n\n```\n(.*?)\n```", README, re.S)
    assert block, "README lacks the demo output"
    makefile = (ROOT / "Makefile").read_text()
    command = re.search(r"\$\(BIN\)/quatconv (convert .*)", makefile).group(1).split()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fixtures").mkdir()
    (tmp_path / "build").mkdir()
    fixture = ROOT / "fixtures" / "door_euler.csv"
    (tmp_path / "fixtures" / "door_euler.csv").write_bytes(fixture.read_bytes())
    result = invoke(*command)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == block.group(1)


def test_readme_reduction_example_is_what_quatconv_prints(tmp_path, monkeypatch):
    section = README[README.index("## Keyframe reduction") :]
    block = re.search(r"```\n\$ quatconv (convert [^\n]*)\n(.*?)\n```", section, re.S)
    assert block, "README's Keyframe reduction section lacks its example"
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fixtures").mkdir()
    (tmp_path / "build").mkdir()
    fixture = ROOT / "fixtures" / "arm_quat.csv"
    (tmp_path / "fixtures" / "arm_quat.csv").write_bytes(fixture.read_bytes())
    result = invoke(*block.group(1).split())
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == block.group(2)
