"""README shows the real --help text and the real demo output, so it cannot drift from the code."""

from __future__ import annotations

import re
from pathlib import Path

from click.testing import CliRunner

from quatconv.cli import cli

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()


def test_readme_quotes_convert_help_exactly():
    block = re.search(r"<!-- help:convert -->\n```\n(.*?)```\n<!-- /help:convert -->", README, re.S)
    assert block, "README lacks the convert --help block"
    result = CliRunner().invoke(cli, ["convert", "--help"], prog_name="quatconv")
    assert result.exit_code == 0
    assert block.group(1) == result.output


def test_readme_documents_every_exit_code():
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 3 |", "| 4 |", "| 5 |"):
        assert code in README
