"""`quatconv plot` in real processes: exit codes, byte-identical reruns, and life without matplotlib."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from tests.cli.runner import AsProcess, invoke
from tests.gltf_builder import GltfBuilder
from tests.paths import FIXTURES, ROOT
from tests.processes import run

pytest.importorskip("matplotlib")  # the test extra installs it; only a bare environment skips


def test_svg_is_xml_and_the_same_bytes_on_every_run(tmp_path):
    for name in ("a.svg", "b.svg", "a.png", "b.png"):
        args = [str(FIXTURES / "door_euler.csv"), "--euler", "XYZ", "--degrees", "-o", name]
        result = run("plot", *args, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
    svg = (tmp_path / "a.svg").read_bytes()
    assert ET.fromstring(svg).tag == "{http://www.w3.org/2000/svg}svg"
    assert svg == (tmp_path / "b.svg").read_bytes()
    assert b"<dc:date>" not in svg and b"Matplotlib v" not in svg
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_the_figure_is_the_same_bytes_on_every_run_and_a_piped_bvh_is_told_by_its_first_bytes(tmp_path):
    walk = ROOT / "tests" / "data" / "bvh" / "pybvh_cmu_12_01_walk.bvh"
    for name in ("a.png", "b.png"):
        result = run("plot", walk, "--figure", "--at", "1,2", "-o", name, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    piped = run("plot", "-", "--figure", "-o", "pipe.svg", cwd=tmp_path, stdin=walk.read_bytes(), text=False)
    assert piped.returncode == 0, piped.stderr
    assert b"quatconv: <stdin>: drew the figure (38 joints and End Sites, 37 bones)" in piped.stderr
    assert ET.fromstring((tmp_path / "pipe.svg").read_bytes()).tag == "{http://www.w3.org/2000/svg}svg"


def test_compare_a_csv_with_its_own_conversion(tmp_path):
    glb = tmp_path / "arm.glb"
    done = run("convert", FIXTURES / "arm_quat.csv", "-o", glb, "-q", text=False)
    assert done.returncode == 0, done.stderr
    result = AsProcess(
        invoke(
            "plot",
            str(FIXTURES / "arm_quat.csv"),
            "--compare",
            str(glb),
            "-o",
            "same.svg",
            cwd=tmp_path,
        )
    )
    assert result.returncode == 0, result.stderr
    degrees = float(re.search(r"largest angle between them (\S+) deg", result.stderr).group(1))
    assert degrees < 1e-4  # float32 storage only


def test_gltf_animation_is_picked_by_name(tmp_path):
    b = GltfBuilder()
    b.add_node("lid", mesh=b.add_triangle_mesh())
    half = np.sqrt(0.5)
    times = b.add_times([0, 1])
    b.add_animation([(0, "rotation", times, b.add_values([[0, 0, 0, 1], [0, half, 0, half]]), None)], "open")
    b.add_animation([(0, "rotation", times, b.add_values([[0, half, 0, half], [0, 0, 0, 1]]), None)], "shut")
    (tmp_path / "lid.glb").write_bytes(b.glb_bytes())
    first = AsProcess(invoke("plot", "lid.glb", "-o", "first.png", cwd=tmp_path))
    assert first.returncode == 0, first.stderr
    assert "plotting animation 'open', the first of 2; choose with --animation" in first.stderr
    shut = AsProcess(invoke("plot", "lid.glb", "-o", "shut.png", "--animation", "shut", cwd=tmp_path))
    assert shut.returncode == 0 and "Note" not in shut.stderr
    missing = run("plot", "lid.glb", "-o", "x.png", "--animation", "close", cwd=tmp_path)
    assert missing.returncode == 2
    assert "lid.glb: no animation named 'close'; the file has 'open', 'shut'" in missing.stderr


def test_usage_and_data_errors(tmp_path):
    arm = str(FIXTURES / "arm_quat.csv")
    wrong = run("plot", arm, "-o", "arm.jpg", cwd=tmp_path)
    assert wrong.returncode == 2 and "the output must end in .png or .svg" in wrong.stderr
    no_node = run("plot", arm, "-o", "arm.png", "--only", "knee", cwd=tmp_path)
    assert no_node.returncode == 2 and "--only: no rotation channel on node 'knee'" in no_node.stderr
    no_folder = run("plot", arm, "-o", str(tmp_path / "missing" / "arm.png"))
    assert no_folder.returncode == 5 and "does not exist" in no_folder.stderr
    b = GltfBuilder()
    b.add_node("box", mesh=b.add_triangle_mesh())
    b.add_animation([(0, "translation", b.add_times([0, 1]), b.add_values(np.zeros((2, 3))), None)])
    (tmp_path / "slide.glb").write_bytes(b.glb_bytes())
    slide = run("plot", "slide.glb", "-o", "slide.png", cwd=tmp_path)
    assert slide.returncode == 3 and "no rotation channels to plot" in slide.stderr
    assert not list(tmp_path.glob("*.png"))


BLOCK_MATPLOTLIB = (
    "import sys; sys.modules['matplotlib'] = None; "  # a None entry makes `import matplotlib` fail
    "from quatconv.cli.main import main; sys.argv = ['quatconv', *sys.argv[1:]]; main()"
)


def test_without_matplotlib_it_says_how_to_install_it(tmp_path):
    result = run("plot", str(FIXTURES / "arm_quat.csv"), "-o", "arm.png", cwd=tmp_path, code=BLOCK_MATPLOTLIB)
    assert result.returncode == 4
    assert result.stderr == (
        "Error: quatconv plot needs matplotlib, which is not installed: pip install 'quatconv[plot]'\n"
    )
    assert list(tmp_path.iterdir()) == []
    # The rest of quatconv does not need it.
    inspect = run("inspect", FIXTURES / "arm_quat.csv", code=BLOCK_MATPLOTLIB)
    assert inspect.returncode == 0, inspect.stderr
