"""`quatconv plot`: PNG and SVG output, --compare, byte-identical reruns, and life without matplotlib."""

from __future__ import annotations

import re
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.spatial.transform import Rotation

from quatconv.cli.main import cli
from tests.gltf_builder import GltfBuilder
from tests.paths import FIXTURES

pytest.importorskip("matplotlib")  # the test extra installs it; only a bare environment skips

QUATCONV = [sys.executable, "-m", "quatconv"]


def run(*args: str, cwd: Path | None = None, code: str | None = None) -> subprocess.CompletedProcess:
    command = [sys.executable, "-c", code, "plot", *args] if code else [*QUATCONV, "plot", *args]
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=300)


class InProcess:
    """The command in this process (matplotlib imported once): for what the output holds. Exit codes are
    checked with real processes (run)."""

    def __init__(self, result):
        self.returncode, self.stderr = result.exit_code, result.stderr


def invoke(*args: str, cwd: Path, monkeypatch: pytest.MonkeyPatch) -> InProcess:
    monkeypatch.chdir(cwd)
    return InProcess(CliRunner().invoke(cli, ["plot", *args], catch_exceptions=False))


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


def test_png_of_a_csv_is_written_with_one_row_per_node(tmp_path, monkeypatch):
    result = invoke(str(FIXTURES / "arm_quat.csv"), "-o", "arm.png", cwd=tmp_path, monkeypatch=monkeypatch)
    assert result.returncode == 0, result.stderr
    data = (tmp_path / "arm.png").read_bytes()
    width, height = png_size(data)
    one_node = invoke(
        str(FIXTURES / "arm_quat.csv"),
        "-o",
        "one.png",
        "--only",
        "elbow",
        cwd=tmp_path,
        monkeypatch=monkeypatch,
    )
    assert one_node.returncode == 0, one_node.stderr
    one_width, one_height = png_size((tmp_path / "one.png").read_bytes())
    assert width == one_width and height > 2 * one_height  # three rows against one
    assert re.fullmatch(
        r"quatconv: \S+arm_quat.csv: plotted 3 node\(s\); wrote arm.png \(PNG, [\d.]+ kB\)\n", result.stderr
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.png", "one.png"]  # no temporary left


def test_svg_is_xml_and_the_same_bytes_on_every_run(tmp_path):
    for name in ("a.svg", "b.svg", "a.png", "b.png"):
        args = [str(FIXTURES / "door_euler.csv"), "--euler", "XYZ", "--degrees", "-o", name]
        result = run(*args, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
    svg = (tmp_path / "a.svg").read_bytes()
    assert ET.fromstring(svg).tag == "{http://www.w3.org/2000/svg}svg"
    assert svg == (tmp_path / "b.svg").read_bytes()
    assert b"<dc:date>" not in svg and b"Matplotlib v" not in svg
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_compare_reports_the_largest_angle_between_the_files(tmp_path, monkeypatch):
    _turn_csv(tmp_path / "exact.csv", 0.0)
    _turn_csv(tmp_path / "off.csv", 10.0)
    result = invoke(
        "exact.csv", "--compare", "off.csv", "-o", "cmp.png", cwd=tmp_path, monkeypatch=monkeypatch
    )
    assert result.returncode == 0, result.stderr
    # The middle key is 10 degrees off, and slerp carries that linearly to the neighbouring keys.
    assert "largest angle between them 10 deg (node 'hinge' at 0.5 s)" in result.stderr
    three_columns, _ = png_size((tmp_path / "cmp.png").read_bytes())
    alone = invoke("exact.csv", "-o", "alone.png", cwd=tmp_path, monkeypatch=monkeypatch)
    assert alone.returncode == 0, alone.stderr
    assert three_columns > png_size((tmp_path / "alone.png").read_bytes())[0] * 1.3


def test_compare_a_csv_with_its_own_conversion(tmp_path, monkeypatch):
    glb = tmp_path / "arm.glb"
    done = subprocess.run(
        [*QUATCONV, "convert", str(FIXTURES / "arm_quat.csv"), "-o", str(glb), "-q"], capture_output=True
    )
    assert done.returncode == 0, done.stderr
    result = invoke(
        str(FIXTURES / "arm_quat.csv"),
        "--compare",
        str(glb),
        "-o",
        "same.svg",
        cwd=tmp_path,
        monkeypatch=monkeypatch,
    )
    assert result.returncode == 0, result.stderr
    degrees = float(re.search(r"largest angle between them (\S+) deg", result.stderr).group(1))
    assert degrees < 1e-4  # float32 storage only


def test_gltf_animation_is_picked_by_name(tmp_path, monkeypatch):
    b = GltfBuilder()
    b.add_node("lid", mesh=b.add_triangle_mesh())
    half = np.sqrt(0.5)
    times = b.add_times([0, 1])
    b.add_animation([(0, "rotation", times, b.add_values([[0, 0, 0, 1], [0, half, 0, half]]), None)], "open")
    b.add_animation([(0, "rotation", times, b.add_values([[0, half, 0, half], [0, 0, 0, 1]]), None)], "shut")
    (tmp_path / "lid.glb").write_bytes(b.glb_bytes())
    first = invoke("lid.glb", "-o", "first.png", cwd=tmp_path, monkeypatch=monkeypatch)
    assert first.returncode == 0, first.stderr
    assert "plotting animation 'open', the first of 2; choose with --animation" in first.stderr
    shut = invoke("lid.glb", "-o", "shut.png", "--animation", "shut", cwd=tmp_path, monkeypatch=monkeypatch)
    assert shut.returncode == 0 and "Note" not in shut.stderr
    missing = run("lid.glb", "-o", "x.png", "--animation", "close", cwd=tmp_path)
    assert missing.returncode == 2
    assert "lid.glb: no animation named 'close'; the file has 'open', 'shut'" in missing.stderr


def test_usage_and_data_errors(tmp_path):
    arm = str(FIXTURES / "arm_quat.csv")
    wrong = run(arm, "-o", "arm.jpg", cwd=tmp_path)
    assert wrong.returncode == 2 and "the output must end in .png or .svg" in wrong.stderr
    no_node = run(arm, "-o", "arm.png", "--only", "knee", cwd=tmp_path)
    assert no_node.returncode == 2 and "--only: no rotation channel on node 'knee'" in no_node.stderr
    no_folder = run(arm, "-o", str(tmp_path / "missing" / "arm.png"))
    assert no_folder.returncode == 5 and "does not exist" in no_folder.stderr
    b = GltfBuilder()
    b.add_node("box", mesh=b.add_triangle_mesh())
    b.add_animation([(0, "translation", b.add_times([0, 1]), b.add_values(np.zeros((2, 3))), None)])
    (tmp_path / "slide.glb").write_bytes(b.glb_bytes())
    slide = run("slide.glb", "-o", "slide.png", cwd=tmp_path)
    assert slide.returncode == 3 and "no rotation channels to plot" in slide.stderr
    assert not list(tmp_path.glob("*.png"))


BLOCK_MATPLOTLIB = (
    "import sys; sys.modules['matplotlib'] = None; "  # a None entry makes `import matplotlib` fail
    "from quatconv.cli.main import main; sys.argv = ['quatconv', *sys.argv[1:]]; main()"
)


def test_without_matplotlib_it_says_how_to_install_it(tmp_path):
    result = run(str(FIXTURES / "arm_quat.csv"), "-o", "arm.png", cwd=tmp_path, code=BLOCK_MATPLOTLIB)
    assert result.returncode == 4
    assert result.stderr == (
        "Error: quatconv plot needs matplotlib, which is not installed: pip install 'quatconv[plot]'\n"
    )
    assert list(tmp_path.iterdir()) == []
    # The rest of quatconv does not need it.
    inspect = subprocess.run(
        [sys.executable, "-c", BLOCK_MATPLOTLIB, "inspect", str(FIXTURES / "arm_quat.csv")],
        capture_output=True,
        text=True,
    )
    assert inspect.returncode == 0, inspect.stderr


def test_help_has_examples():
    result = CliRunner().invoke(cli, ["plot", "--help"], prog_name="quatconv")
    assert result.exit_code == 0
    assert "Examples:\n    quatconv plot door.glb -o door.png" in result.output
    assert "--compare OTHER" in result.output and "--euler SEQ" in result.output
