"""An OptiTrack Motive export converted by a real quatconv process: one command, no reshaping; the
written files go through the Khronos validator and play in three.js (conftest.py, as for every e2e
output), and match scipy's reading of the export at every source key (tests/cli/test_motive.py's oracle).
"""

from __future__ import annotations

import shutil

import pytest

from tests import gltf_readback, oracle
from tests.cli.test_motive import BODIES, FORMATS, assert_bodies_as_read
from tests.processes import run


@pytest.mark.parametrize(
    ("name", "output", "policy"),
    [("motive_quaternion.csv", "take.glb", "interpolate"), ("motive_euler_xyz.csv", "take.gltf", "drop")],
)
def test_a_motive_export_converts_in_a_real_process(tmp_path, name, output, policy):
    src = shutil.copy(FORMATS / name, tmp_path / name)
    out = tmp_path / output
    proc = run("convert", src, "-o", out, "--on-invalid", policy, "--verify")
    assert proc.returncode == 0, proc.stderr
    assert "read as Motive CSV export (Format Version 1.23" in proc.stderr
    assert "translations in mm (Length Units Millimeters) x 0.001 to metres" in proc.stderr
    _, times, bodies = oracle.read_motive(FORMATS / name)
    (channels,) = gltf_readback.animations(out).values()
    assert_bodies_as_read(channels, name, times, bodies, policy)


def test_a_wide_csv_of_two_bodies_converts_in_a_real_process(tmp_path):
    src = shutil.copy(FORMATS / "wide_two_bodies.csv", tmp_path / "bodies.csv")
    proc = run("convert", src, "-o", tmp_path / "bodies.glb", "--fps", "60")
    assert proc.returncode == 0, proc.stderr
    assert "bodies side by side ('Wand', 'Helmet'), a node each" in proc.stderr
    (channels,) = gltf_readback.animations(tmp_path / "bodies.glb").values()
    assert sorted({node for node, _ in channels}) == sorted(BODIES)
