"""`quatconv plot` in process: PNG output, --compare and --help (real processes: tests/e2e/test_plot.py)."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.cli.runner import AsProcess, invoke
from tests.paths import FIXTURES

pytest.importorskip("matplotlib")  # the test extra installs it; only a bare environment skips


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def _turn_csv(path: Path, middle_offset_deg: float) -> Path:
    """A quarter turn about z in 1 s, keyed at 0, 0.5 and 1 s; the middle key turned by an extra offset."""
    angles = [0.0, 45.0 + middle_offset_deg, 90.0]
    q = Rotation.from_euler("z", np.array(angles)[:, None], degrees=True).as_quat()
    rows = [
        f"hinge,{t},{x:.12f},{y:.12f},{z:.12f},{w:.12f}\n"
        for t, (x, y, z, w) in zip([0, 0.5, 1], q, strict=True)
    ]
    path.write_text("node,time,qx,qy,qz,qw\n" + "".join(rows))
    return path


def test_png_of_a_csv_is_written_with_one_row_per_node(tmp_path):
    result = AsProcess(invoke("plot", str(FIXTURES / "arm_quat.csv"), "-o", "arm.png", cwd=tmp_path))
    assert result.returncode == 0, result.stderr
    data = (tmp_path / "arm.png").read_bytes()
    width, height = png_size(data)
    one_node = AsProcess(
        invoke(
            "plot",
            str(FIXTURES / "arm_quat.csv"),
            "-o",
            "one.png",
            "--only",
            "elbow",
            cwd=tmp_path,
        )
    )
    assert one_node.returncode == 0, one_node.stderr
    one_width, one_height = png_size((tmp_path / "one.png").read_bytes())
    assert width == one_width and height > 2 * one_height  # three rows against one
    assert re.fullmatch(
        r"quatconv: \S+arm_quat.csv: plotted 3 node\(s\); wrote arm.png \(PNG, [\d.]+ kB\)\n", result.stderr
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.png", "one.png"]  # no temporary left


def test_compare_reports_the_largest_angle_between_the_files(tmp_path):
    _turn_csv(tmp_path / "exact.csv", 0.0)
    _turn_csv(tmp_path / "off.csv", 10.0)
    result = AsProcess(
        invoke(
            "plot",
            "exact.csv",
            "--compare",
            "off.csv",
            "-o",
            "cmp.png",
            cwd=tmp_path,
        )
    )
    assert result.returncode == 0, result.stderr
    # The middle key is 10 degrees off, and slerp carries that linearly to the neighbouring keys.
    assert "largest angle between them 10 deg (node 'hinge' at 0.5 s)" in result.stderr
    three_columns, _ = png_size((tmp_path / "cmp.png").read_bytes())
    alone = AsProcess(invoke("plot", "exact.csv", "-o", "alone.png", cwd=tmp_path))
    assert alone.returncode == 0, alone.stderr
    assert three_columns > png_size((tmp_path / "alone.png").read_bytes())[0] * 1.3


def test_help_has_examples():
    result = invoke("plot", "--help", prog_name="quatconv")
    assert result.exit_code == 0
    assert "Examples:\n    quatconv plot door.glb -o door.png" in result.output
    assert "--compare OTHER" in result.output and "--euler SEQ" in result.output
