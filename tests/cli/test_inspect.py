"""`quatconv inspect --help` in process (what inspect finds, its JSON and its exit codes: tests/e2e/test_inspect.py)."""

from __future__ import annotations

from tests.cli.runner import invoke


def test_help_has_examples_and_the_reading_options():
    result = invoke("inspect", "--help", prog_name="quatconv")
    assert result.exit_code == 0
    assert "Examples:\n    quatconv inspect door.glb" in result.output
    for option in ("--euler SEQ", "--degrees / --radians", "--columns", "--node NAME", "--delimiter",
                   "--time-unit", "--frame-rate", "--json", "--strict"):  # fmt: skip
        assert option in result.output
