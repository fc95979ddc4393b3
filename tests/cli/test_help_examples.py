"""Every command's --help has examples (tests/e2e/test_help_examples.py runs each one)."""

from __future__ import annotations

from quatconv.cli.main import cli
from tests.cli.runner import COMMANDS, help_examples


def test_every_command_has_examples():
    assert set(cli.commands) == {"convert", "inspect", "plot"}
    for command in COMMANDS:
        assert help_examples(*command), f"quatconv {' '.join(command)} --help has no example"
