"""Core errors as the command line says them: their parameters as flags wherever an error is printed or
recorded (the group's Error line, a batch's per-file lines and report records, inspect)."""

from __future__ import annotations

import json

from tests.cli.runner import convert, invoke

UNSORTED = b"time,qx,qy,qz,qw\n0,0,0,0,1\n2,0,0,0,1\n1,0,0,0,1\n"
GOOD = b"time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,0,1\n"
SORT = (
    "bad.csv:4: column 'time': time 1 comes after 2 in the previous row: rows must be in time order; "
    "sort them, or pass --sort (line 3)"
)


def test_one_input_prints_and_records_the_flag(tmp_path):
    (tmp_path / "bad.csv").write_bytes(UNSORTED)
    result = convert("bad.csv", "-o", "out.glb", "--report", "report.jsonl", cwd=tmp_path)
    assert (result.exit_code, result.stderr) == (3, f"Error: {SORT}\n")
    (record,) = map(json.loads, (tmp_path / "report.jsonl").read_text().splitlines())
    assert record["error"] == SORT


def test_a_batch_prints_and_records_the_flag(tmp_path):
    (tmp_path / "bad.csv").write_bytes(UNSORTED)
    (tmp_path / "good.csv").write_bytes(GOOD)
    result = convert("good.csv", "bad.csv", "-d", "out", "-j", "1", "-q", "--report", "json", cwd=tmp_path)
    assert result.exit_code == 3
    assert f"Error: {SORT}\n" in result.stderr
    records = [json.loads(line) for line in result.stdout.splitlines()]
    assert [r.get("error") for r in records] == [None, SORT]


def test_a_core_usage_error_names_the_flag(tmp_path):
    (tmp_path / "good.csv").write_bytes(GOOD)
    result = convert("good.csv", "-o", "out.glb", "--axes", "x,y,-z", cwd=tmp_path)
    assert result.exit_code == 2
    assert "Pass --allow-mirror to accept the mirroring" in result.stderr and "`" not in result.stderr
    assert result.stderr.endswith(" convert --help' for help.\n")


def test_inspect_prints_and_records_the_flag(tmp_path):
    (tmp_path / "bad.csv").write_bytes(UNSORTED)
    result = invoke("inspect", "bad.csv", "--json", cwd=tmp_path)
    assert (result.exit_code, result.stderr) == (3, f"Error: {SORT}\n")
    assert json.loads(result.stdout)["files"][0]["error"]["message"] == SORT
