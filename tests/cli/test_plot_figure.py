"""`quatconv plot --figure` in process: the figure of a BVH and of the glTF convert writes from it, the
options that pose it, and the refusals (exit 2) that leave no file (real processes: tests/e2e/test_plot.py)."""

from __future__ import annotations

import re

import pytest

from tests.cli.runner import AsProcess, invoke
from tests.cli.test_plot import png_size
from tests.gltf_builder import GltfBuilder
from tests.paths import FIXTURES, ROOT

pytest.importorskip("matplotlib")  # the test extra installs it; only a bare environment skips

WALK = ROOT / "tests" / "data" / "bvh" / "pybvh_cmu_12_01_walk.bvh"
BOX = ROOT / "tests" / "data" / "real-gltf" / "khronos" / "BoxAnimated.gltf"


def test_the_walk_is_drawn_from_its_side_in_six_poses(tmp_path):
    result = AsProcess(invoke("plot", str(WALK), "--figure", "-o", "walk.png", cwd=tmp_path))
    assert result.returncode == 0, result.stderr
    assert re.fullmatch(
        r"quatconv: \S+pybvh_cmu_12_01_walk.bvh: drew the figure \(38 joints and End Sites, 37 bones\) at 6 times "
        r"from 0 to 4.358 s, z to the right, y up \(--view zy\); wrote walk.png \(PNG, [\d.]+ kB\)\n",
        result.stderr,
    )
    width, height = png_size((tmp_path / "walk.png").read_bytes())
    assert width > 2 * height  # one row of six panels
    assert [p.name for p in tmp_path.iterdir()] == ["walk.png"]


def test_the_converted_gltf_draws_the_figure_its_bvh_does(tmp_path):
    """Same joints, bones and times (their places: tests/unit/convert/test_posing.py, against scipy)."""
    converted = AsProcess(invoke("convert", str(WALK), "-o", "walk.glb", "-q", cwd=tmp_path))
    assert converted.returncode == 0, converted.stderr
    said = []
    for name, source in (("bvh.svg", str(WALK)), ("glb.svg", "walk.glb")):
        result = AsProcess(invoke("plot", source, "--figure", "--at", "0.5,1.25", "-o", name, cwd=tmp_path))
        assert result.returncode == 0, result.stderr
        said.append(result.stderr.split(": drew ")[1].split("; wrote")[0])
    assert said == ["the figure (38 joints and End Sites, 37 bones) at 2 times from 0.5 to 1.25 s, "
                    "z to the right, y up (--view zy)"] * 2  # fmt: skip
    assert (tmp_path / "glb.svg").read_bytes().startswith(b"<?xml")


@pytest.mark.parametrize("figure", [["--figure"], []])
def test_the_image_is_not_written_over_the_input(tmp_path, figure):
    """The path rule: a GLB named walk.png, plotted with -o walk.png, stays the GLB (exit 2)."""
    converted = AsProcess(invoke("convert", str(FIXTURES / "wave.bvh"), "-o", "walk.glb", "-q", cwd=tmp_path))
    assert converted.returncode == 0, converted.stderr
    glb = (tmp_path / "walk.glb").read_bytes()
    (tmp_path / "walk.glb").rename(tmp_path / "walk.png")
    result = AsProcess(invoke("plot", "walk.png", *figure, "-o", "walk.png", cwd=tmp_path))
    assert result.returncode == 2, result.stderr
    assert "walk.png: is the input; quatconv does not write over what it reads or writes" in result.stderr
    assert (tmp_path / "walk.png").read_bytes() == glb and [p.name for p in tmp_path.iterdir()] == [
        "walk.png"
    ]


@pytest.mark.parametrize("figure", [["--figure"], []])
def test_the_image_is_not_written_over_a_texture_the_model_names(tmp_path, allow_issues_of, figure):
    """The path rule: a .gltf's images are files it references, read or not; a plot named like one
    (walk.png beside walk.gltf) would replace the texture (exit 2, the texture as it was)."""
    b = GltfBuilder()
    site = b.add_node("tip", translation=[0.0, 1.0, 0.0])
    elbow = b.add_node("elbow", translation=[0.0, 1.0, 0.0], children=[site])
    b.add_node("shoulder", children=[elbow])
    quarter = [0.0, 0.0, 0.7071068, 0.7071068]
    b.add_animation(
        [(elbow, "rotation", b.add_times([0.0, 1.0]), b.add_values([[0, 0, 0, 1.0], quarter]), None)]
    )
    b.json["images"] = [{"uri": "walk.png"}]
    (tmp_path / "walk.png").write_bytes(b"the texture")
    model = b.write_gltf(tmp_path / "walk.gltf")
    allow_issues_of(model)  # an image no texture uses, of no format the validator knows
    result = AsProcess(invoke("plot", "walk.gltf", *figure, "-o", "walk.png", cwd=tmp_path))
    assert result.returncode == 2, result.stderr
    assert "walk.png: is a file walk.gltf references" in result.stderr, result.stderr
    assert (tmp_path / "walk.png").read_bytes() == b"the texture"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.bin", "walk.gltf", "walk.png"]


@pytest.mark.parametrize(
    ("at", "said"), [("1,0.5,1", "at 3 times from 0.5 to 1 s"), ("-0", "at 0 s"), ("2", "at 2 s")]
)
def test_the_summary_line_gives_the_times_drawn(tmp_path, at, said):
    """--at in any order is the range of its times, not its first and last; "-0" is 0 s; wave.bvh's last
    frame, 1.999998 s, is drawn for 2."""
    result = AsProcess(
        invoke("plot", str(FIXTURES / "wave.bvh"), "--figure", "--at", at, "-o", "w.png", cwd=tmp_path)
    )
    assert result.returncode == 0, result.stderr
    assert f"drew the figure (10 joints and End Sites, 9 bones) {said}, x to the right" in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--view", "xz"], "--view poses the figure: it applies with --figure"),
        (["--at", "1"], "--at poses the figure: it applies with --figure"),
        (["--figure", "--at", "9"], "--at: .*: 9 s outside the animation 'pybvh_cmu_12_01_walk', whose keys run from 0 s to 4.35832 s"),
        (["--figure", "--at", "one"], "'one': expected times in seconds separated by commas"),
        (["--figure", "--at", "1_0"], "'1_0': expected times in seconds separated by commas"),
        (["--figure", "--at", ",".join(["1"] * 25)], "25 times; at most 24 poses fit one picture"),
        (["--figure", "--only", "Hips"], "--only plots rotations; it does not apply with --figure"),
        (["--figure", "--animation", "take"], "--animation picks a glTF animation; a BVH file has one"),
    ],
)  # fmt: skip
def test_options_that_do_not_fit_are_usage_errors_and_write_nothing(tmp_path, args, message):
    result = AsProcess(invoke("plot", str(WALK), *args, "-o", "x.png", cwd=tmp_path))
    assert result.returncode == 2, result.stderr
    assert re.search(message, result.stderr), result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("source", "message"),
    [
        (FIXTURES / "arm_quat.csv", "a CSV file holds flat nodes, no skeleton"),
        (BOX, "the animation 'animation0' moves 'node2', with no joint or End Site below"),
    ],
)
def test_files_without_a_skeleton_are_refused_with_what_they_have(tmp_path, source, message):
    result = AsProcess(invoke("plot", str(source), "--figure", "-o", "x.png", cwd=tmp_path))
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and "--figure" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_help_names_the_figure_options():
    result = invoke("plot", "--help", prog_name="quatconv")
    assert result.exit_code == 0
    assert "--figure" in result.output and "--at SECONDS,..." in result.output
    assert "quatconv plot fixtures/wave.bvh --figure -o wave.png --at 0.5,1,1.5" in result.output
