"""docs/cli.md is the --help of every command as tools/cli_reference.py renders it: it cannot go stale."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_spec = importlib.util.spec_from_file_location("cli_reference", ROOT / "tools" / "cli_reference.py")
cli_reference = importlib.util.module_from_spec(_spec)
sys.modules["cli_reference"] = cli_reference
_spec.loader.exec_module(cli_reference)


def test_cli_reference_is_current():
    committed = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert committed == cli_reference.render(), (
        "docs/cli.md differs from the --help of the commands: "
        f"regenerate it with `{cli_reference.REGENERATE}` and commit it"
    )


def test_cli_reference_covers_every_command():
    committed = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert "## quatconv\n" in committed
    for name in cli_reference.cli.commands:
        assert f"## quatconv {name}\n" in committed, name


def test_check_mode_reports_a_stale_file(tmp_path, monkeypatch, capsys):
    stale = tmp_path / "cli.md"
    stale.write_text("# Command-line reference\n", encoding="utf-8")
    monkeypatch.setattr(cli_reference, "TARGET", stale)
    assert cli_reference.main(["--check"]) == 1
    out, err = capsys.readouterr()
    assert out.startswith("--- docs/cli.md (committed)")
    assert "python tools/cli_reference.py" in err
    assert cli_reference.main([]) == 0
    assert cli_reference.main(["--check"]) == 0
