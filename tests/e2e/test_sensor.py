"""`quatconv convert --dry-run` in a real process: nothing on stdout, nothing written."""

from __future__ import annotations

from tests.cli.test_sensor import _two_node_file, assert_first_frames
from tests.processes import run


def test_dry_run_in_a_real_process(tmp_path):
    src, first = _two_node_file(tmp_path)
    proc = run(
        "convert", src.name, "--dry-run", "--euler", "ZXY", "--degrees", "--time-unit", "ms", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    assert [p.name for p in tmp_path.iterdir()] == ["walk.csv"]
    lines = proc.stderr.splitlines()
    assert " read as euler ZXY (intrinsic, degrees" in lines[-2]
    assert_first_frames(lines[-1], first)
