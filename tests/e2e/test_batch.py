"""convert with several inputs: -d, -j, input order, exit codes, summary, --fail-fast, --error-on, reports.

Real subprocesses: exit codes, worker processes and what reaches stderr are what build tools see.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.paths import FIXTURES
from tests.processes import QUATCONV, run

EULER = ["--euler", "XYZ", "--degrees"]


@pytest.fixture
def inputs(tmp_path: Path) -> Path:
    """Three Euler CSVs (door_euler's rows) and a copy of the quaternion fixture, in tmp_path/in."""
    folder = tmp_path / "in"
    folder.mkdir()
    door = (FIXTURES / "door_euler.csv").read_text()
    for name in ("a", "b", "c"):
        (folder / f"{name}.csv").write_text(door)
    return folder


def test_j1_and_j2_write_identical_bytes_in_input_order(tmp_path, inputs):
    files = [str(inputs / f"{n}.csv") for n in "cab"]
    one = run("convert", *files, "-d", "j1", "-j", "1", *EULER, cwd=tmp_path)
    two = run("convert", *files, "-d", "j2", "-j", "2", *EULER, cwd=tmp_path)
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    for name in "abc":
        assert (tmp_path / "j1" / f"{name}.glb").read_bytes() == (
            tmp_path / "j2" / f"{name}.glb"
        ).read_bytes()
    # Same messages in the same (input) order, whatever -j is.
    assert one.stderr.replace("j1/", "j2/") == two.stderr
    wrote = re.findall(r"wrote (\S+)", two.stderr)
    assert wrote == [os.path.join("j2", f"{n}.glb") for n in "cab"]
    assert two.stderr.endswith("quatconv: 3 files: 3 converted, 0 failed\n")


def test_one_bad_file_among_three(tmp_path, inputs):
    (inputs / "b.csv").write_text("time,rx,ry,rz\n0,0,0,0\n1,0,nope,0\n")
    result = run(
        "convert", *(str(inputs / f"{n}.csv") for n in "abc"), "-d", "out", "-j", "2", *EULER, cwd=tmp_path
    )
    assert result.returncode == 3, result.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a.glb", "c.glb"]
    lines = result.stderr.splitlines()
    assert lines[-1] == "quatconv: 3 files: 2 converted, 1 failed (exit 3)"
    errors = [line for line in lines if line.startswith("Error: ")]
    assert len(errors) == 1 and "b.csv:3" in errors[0]
    # b's error comes between a's and c's messages.
    order = [i for i, line in enumerate(lines) if "a.csv" in line or "b.csv" in line or "c.csv" in line]
    names = [re.search(r"([abc])\.csv", lines[i]).group(1) for i in order]
    assert names == sorted(names)


def test_the_worst_exit_code_wins(tmp_path, inputs):
    (inputs / "b.csv").write_text("time,rx,ry,rz\n0,0,0,0\n1,0,nope,0\n")  # 3
    (inputs / "c.csv").write_text("time,qx,qy,qz,qw\n0,0,0,0,1\n")  # fine
    out = tmp_path / "out"
    out.mkdir()
    (out / "c.glb").mkdir()  # cannot be written: 5
    result = run("convert", *(str(inputs / f"{n}.csv") for n in "abc"), "-d", "out", *EULER, cwd=tmp_path)
    assert result.returncode == 5, result.stderr
    assert result.stderr.splitlines()[-1] == "quatconv: 3 files: 1 converted, 2 failed (exit 5)"


def test_fail_fast_stops_at_the_first_failure(tmp_path, inputs):
    (inputs / "a.csv").write_text("time,rx,ry,rz\n0,0,0,0\n1,0,nope,0\n")
    result = run(
        "convert",
        *(str(inputs / f"{n}.csv") for n in "abc"),
        "-d",
        "out",
        "--fail-fast",
        *EULER,
        cwd=tmp_path,
    )
    assert result.returncode == 3
    assert list((tmp_path / "out").iterdir()) == []
    assert (
        result.stderr.splitlines()[-1]
        == "quatconv: 3 files: 0 converted, 1 failed, 2 skipped (--fail-fast) (exit 3)"
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["in/a.csv", "other/a.csv", "-d", "out"], "in/a.csv and other/a.csv would both write out/a.glb"),
        (["in/a.csv", "in/b.csv", "-o", "x.glb"], "-o x.glb: -o names one output"),
        (["in/a.csv", "in/b.csv"], "2 inputs: give -d DIR"),
        (["in/a.csv", "-", "-d", "out"], "-: stdin has no name"),
        (["in/a.csv", "-d", "in", "--to", "csv"], "in/a.csv: its output in/a.csv would overwrite the input"),
    ],
)
def test_usage_errors_before_any_work(tmp_path, inputs, args, message):
    (tmp_path / "other").mkdir()
    shutil.copy(inputs / "a.csv", tmp_path / "other" / "A.CSV".lower())
    result = run("convert", *args, *EULER, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "x.glb").exists()
    assert sorted(p.name for p in inputs.iterdir()) == ["a.csv", "b.csv", "c.csv"]


def test_report_json_lines_in_input_order(tmp_path, inputs):
    (inputs / "b.csv").write_text("time,rx,ry,rz\n0,0,0,0\n1,0,nope,0\n")
    files = [str(inputs / f"{n}.csv") for n in "cba"]
    result = run("convert", *files, "-d", "out", "-j", "2", "--report", "json", "-q", *EULER, cwd=tmp_path)
    assert result.returncode == 3
    records = [json.loads(line) for line in result.stdout.splitlines()]
    assert [r["input"] for r in records] == files
    assert [r["exit_code"] for r in records] == [0, 3, 0]
    assert records[0]["output"] == os.path.join("out", "c.glb") and records[0]["keys_out"] == 5
    assert "error" in records[1] and records[1]["output"] == os.path.join("out", "b.glb")
    # -q: only the error and the summary (there was a failure).
    assert result.stderr.splitlines()[-1] == "quatconv: 3 files: 2 converted, 1 failed (exit 3)"
    assert len(result.stderr.splitlines()) == 2
    to_file = run("convert", *files, "-d", "out2", "--report", "r.jsonl", "-q", *EULER, cwd=tmp_path)
    assert to_file.stdout == ""
    assert [json.loads(line)["input"] for line in (tmp_path / "r.jsonl").read_text().splitlines()] == files


def test_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path, inputs):
    result = run("convert", *(str(inputs / f"{n}.csv") for n in "abc"), "-d", "out", *EULER, cwd=tmp_path)
    assert result.returncode == 0
    assert "\r" not in result.stderr and "\x1b" not in result.stderr and "%" not in result.stderr
    assert all(line.startswith("quatconv: ") for line in result.stderr.splitlines())


def test_progress_bar_on_a_terminal(tmp_path, inputs):
    pty = pytest.importorskip("pty")
    files = [str(inputs / f"{n}.csv") for n in "abc"]
    primary, secondary = pty.openpty()
    proc = subprocess.Popen(
        [*QUATCONV, "convert", *files, "-d", "out", *EULER],
        cwd=tmp_path,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=secondary,
    )
    os.close(secondary)
    seen = b""
    while True:
        try:
            chunk = os.read(primary, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    assert proc.wait(timeout=300) == 0
    os.close(primary)
    text = seen.decode()
    assert "100%" in text and "quatconv: 3 files: 3 converted, 0 failed" in text


def test_error_on_turns_a_warning_into_a_failure(tmp_path, inputs):
    arm = str(FIXTURES / "arm_quat.csv")
    # W-OPTION-IGNORED: --euler/--degrees given for quaternion input.
    result = run("convert", arm, "-o", "arm.glb", *EULER, "--error-on", "W-OPTION-IGNORED", cwd=tmp_path)
    assert result.returncode == 3, result.stderr
    assert "[W-OPTION-IGNORED, an error with --error-on]" in result.stderr
    assert not (tmp_path / "arm.glb").exists()
    result = run("convert", arm, "-o", "arm.glb", *EULER, "--error-on", "all-warnings", cwd=tmp_path)
    assert result.returncode == 3 and not (tmp_path / "arm.glb").exists()
    # Other codes stay warnings.
    result = run("convert", arm, "-o", "arm.glb", *EULER, "--error-on", "W-AMBIGUOUS-STEP", cwd=tmp_path)
    assert result.returncode == 0 and "Warning: " in result.stderr and (tmp_path / "arm.glb").exists()


def test_error_on_refuses_unknown_codes(tmp_path):
    result = run(
        "convert", str(FIXTURES / "arm_quat.csv"), "-o", "a.glb", "--error-on", "W-TYPO", cwd=tmp_path
    )
    assert result.returncode == 2
    assert "'W-TYPO' is not a warning code" in result.stderr


def test_verbose_adds_the_files_read_and_quiet_prints_nothing(tmp_path):
    gltf = str(FIXTURES / "door_euler.csv")
    verbose = run("convert", gltf, "-o", "d.glb", *EULER, "-v", "--max-error", "1", cwd=tmp_path)
    assert verbose.returncode == 0
    assert f"quatconv: {gltf}: read {gltf}\n" in verbose.stderr
    assert "reduction (1 deg rotation):" in verbose.stderr
    quiet = run("convert", gltf, "-o", "d.glb", *EULER, "-q", cwd=tmp_path)
    assert quiet.returncode == 0 and quiet.stderr == ""
    both = run("convert", gltf, "-o", "d.glb", *EULER, "-q", "-v", cwd=tmp_path)
    assert both.returncode == 2
