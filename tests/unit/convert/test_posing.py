"""convert.posing and convert.figure_drawing: the figure `plot --figure` draws, posed at given times.

The positions are held to tests/bvh_oracle.py (plain Python and scipy reading the BVH, no quatconv) at
every frame of both real files, for the BVH read directly and for the glTF convert writes from it; the
drawing is checked for what it promises: the same bytes for the same figure, and the views' axes.
"""

from __future__ import annotations

import functools
import struct
from pathlib import Path

import numpy as np
import pytest

from quatconv.convert.posing import Figure, bvh_figure, gltf_figure, pose_times
from quatconv.core.model import Clip, Track
from quatconv.errors import InputDataError, UnsupportedError, UsageError
from tests import bvh_oracle
from tests.gltf_builder import GltfBuilder, pointer_arm_builder
from tests.paths import ROOT

BVH = ROOT / "tests" / "data" / "bvh"
REAL = {"cmu walk": BVH / "pybvh_cmu_12_01_walk.bvh", "mocapbank": BVH / "20tab_test_mocapbank.bvh"}
IDENTITY = [0.0, 0.0, 0.0, 1.0]


@functools.cache
def _oracle(path: Path) -> tuple[bvh_oracle.Parsed, np.ndarray]:
    parsed = bvh_oracle.parse(path)
    return parsed, bvh_oracle.world_positions(parsed, 0.01)  # cm, the reader's default


@functools.cache
def _converted(path: Path, folder: Path) -> Path:
    from quatconv.convert.flow import convert_file

    out = folder / (path.stem + ".glb")
    convert_file(str(path), str(out), on_warning=lambda code, message: None)
    return out


@pytest.mark.parametrize("name", REAL)
def test_a_bvh_figure_stands_where_scipy_puts_every_joint_at_every_frame(name):
    parsed, want = _oracle(REAL[name])
    frames = np.arange(parsed.motion.shape[0])
    figure = bvh_figure(name, str(REAL[name]), None, list(frames * parsed.frame_time))
    assert figure.positions.shape == want.shape
    np.testing.assert_allclose(figure.positions, want, atol=1e-9)
    assert [(p, j) for j, joint in enumerate(parsed.joints) if (p := joint.parent) >= 0] == figure.bones


@pytest.mark.parametrize("name", REAL)
def test_the_written_gltf_poses_as_the_bvh_does(name, tmp_path_factory):
    """The glTF's hierarchy, evaluated by the document's own nodes and channels (the stick figure's mesh
    node not drawn), gives the same joints, bones and places: float32 keys, so within 1e-5 of the height."""
    parsed, want = _oracle(REAL[name])
    glb = _converted(REAL[name], tmp_path_factory.mktemp("posing"))
    frames = np.arange(0, parsed.motion.shape[0], 7)
    figure = gltf_figure("walk.glb", str(glb), None, list(frames * parsed.frame_time))
    direct = bvh_figure(name, str(REAL[name]), None, None)
    assert (figure.points, figure.bones) == (direct.points, direct.bones)
    np.testing.assert_allclose(figure.positions, want[frames], atol=1e-5 * bvh_oracle.height(parsed, 0.01))


def test_a_length_unit_scales_the_whole_figure():
    parsed, want = _oracle(REAL["mocapbank"])
    figure = bvh_figure("m", str(REAL["mocapbank"]), "m", [0.0, parsed.frame_time])
    np.testing.assert_allclose(figure.positions, want[:2] * 100, atol=1e-9)


def _chain(tmp_path: Path, top: dict) -> Path:
    """A top node (its transform given) over an animated two-joint chain with an End Site."""
    b = GltfBuilder()
    site = b.add_node("tip", translation=[0.0, 1.0, 0.0])
    elbow = b.add_node("elbow", translation=[0.0, 1.0, 0.0], children=[site])
    shoulder = b.add_node("shoulder", children=[elbow])
    b.add_node("rig", children=[shoulder], **top)
    quarter = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]
    b.add_animation(
        [(elbow, "rotation", b.add_times([0.0, 1.0]), b.add_values([IDENTITY, quarter]), None)], name="bend"
    )
    return b.write_glb(tmp_path / "chain.glb")


def test_a_gltf_figure_is_posed_through_its_unanimated_parents_matrix(tmp_path):
    """The rig's matrix moves the chain up 2 and scales it by 3 (a matrix node, which channels cannot
    target): at 1 s the elbow has turned a quarter about z, so the tip points along -x."""
    matrix = [3.0, 0, 0, 0, 0, 3.0, 0, 0, 0, 0, 3.0, 0, 0, 2.0, 0, 1.0]  # column-major
    figure = gltf_figure("chain.glb", str(_chain(tmp_path, {"matrix": matrix})), None, [0.0, 1.0])
    assert figure.points == ["elbow", "tip"] and figure.bones == [(0, 1)]
    np.testing.assert_allclose(figure.positions[0], [[0, 5, 0], [0, 8, 0]], atol=1e-6)
    np.testing.assert_allclose(figure.positions[1], [[0, 5, 0], [-3, 5, 0]], atol=1e-6)


def test_a_channel_on_a_node_with_a_matrix_moves_it_as_a_player_does(tmp_path, allow_issues_of):
    """glTF forbids it, but a file may animate a node that has a matrix: three.js splits the matrix into
    translation, rotation and scale and the channel replaces the rotation, so at 1 s the elbow (a matrix
    lifting it 1, scaling by 2) has turned a quarter about z and the tip points along -x."""
    b = GltfBuilder()
    site = b.add_node("tip", translation=[0.0, 1.0, 0.0])
    matrix = [2.0, 0, 0, 0, 0, 2.0, 0, 0, 0, 0, 2.0, 0, 0, 1.0, 0, 1.0]  # column-major
    elbow = b.add_node("elbow", matrix=matrix, children=[site])
    b.add_node("shoulder", children=[elbow])
    quarter = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]
    b.add_animation([(elbow, "rotation", b.add_times([0.0, 1.0]), b.add_values([IDENTITY, quarter]), None)])
    arm = b.write_glb(tmp_path / "arm.glb")
    allow_issues_of(arm)  # the validator's error for the channel on a matrix node
    figure = gltf_figure("arm.glb", str(arm), None, [0.0, 1.0])
    np.testing.assert_allclose(figure.positions[0], [[0, 1, 0], [0, 3, 0]], atol=1e-6)
    np.testing.assert_allclose(figure.positions[1], [[0, 1, 0], [-2, 1, 0]], atol=1e-6)


def test_a_zero_rest_rotation_is_an_error_at_its_node(tmp_path, allow_issues_of):
    """A zero quaternion turns nothing; the error names the file and node, not 'element 0'."""
    chain = _chain(tmp_path, {"rotation": [0.0, 0.0, 0.0, 0.0]})
    allow_issues_of(chain)
    with pytest.raises(
        InputDataError, match=r"^\S+chain.glb: /nodes/3/rotation: zero quaternion, no rotation$"
    ):
        gltf_figure("chain.glb", str(chain), None, None)


def test_a_gltf_figure_takes_a_parents_rotation_and_translation(tmp_path):
    turned = {"rotation": [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)], "translation": [1.0, 0.0, 0.0]}
    figure = gltf_figure("chain.glb", str(_chain(tmp_path, turned)), None, [0.0])
    # The shoulder sits at the rig's (1, 0, 0); each bone's +y turns to -x.
    np.testing.assert_allclose(figure.positions[0], [[0, 0, 0], [-1, 0, 0]], atol=1e-6)


def test_an_animation_of_single_nodes_has_no_figure_to_draw():
    door = ROOT / "tests" / "data" / "real-gltf" / "khronos" / "BoxAnimated.gltf"
    with pytest.raises(UsageError, match=r"no joint or End Site below.*without --figure"):
        gltf_figure("box", str(door), None, None)


def test_a_node_moved_through_khr_animation_pointer_is_refused_not_drawn_still(tmp_path, allow_issues_of):
    """The elbow bends by a channel, the shoulder turns by a KHR_animation_pointer channel the reader
    passes through unread: drawn without it the figure would not turn as a player turns it."""
    b = pointer_arm_builder()
    arm = b.write_glb(tmp_path / "arm.glb")
    allow_issues_of(arm)  # the validator's note that it does not check the extension in full
    with pytest.raises(UnsupportedError, match=r"/animations/0/channels/1: --figure: the channel moves node 2's "
                       r"rotation through KHR_animation_pointer \(/nodes/2/rotation\)"):  # fmt: skip
        gltf_figure("arm.glb", str(arm), None, None)


def test_a_real_file_animated_through_pointers_only_is_refused_for_that():
    """Blender's 24_animation_pointer moves its bones only through pointers: not 'moves no node'."""
    real = (
        ROOT
        / "tests"
        / "data"
        / "real-gltf"
        / "blender_io"
        / "24_animation_pointer"
        / "24_animation_pointer.gltf"
    )
    with pytest.raises(UnsupportedError, match=r"moves node 4's rotation through KHR_animation_pointer"):
        gltf_figure("p", str(real), None, None)


def test_an_unknown_animation_names_those_the_file_has(tmp_path):
    with pytest.raises(UsageError, match="no animation named 'walk'; the file has 'bend'"):
        gltf_figure("chain.glb", str(_chain(tmp_path, {})), "walk", None)


def test_times_default_to_evenly_spaced_poses_and_must_lie_within_the_keys():
    clip = Clip("c", [Track("n", "rotation", [1.0, 3.0], [IDENTITY] * 2)])
    assert pose_times(clip, None, "f").tolist() == [1.0, 1.4, 1.8, 2.2, 2.6, 3.0]
    assert pose_times(Clip("c", [Track("n", "rotation", [2.0], [IDENTITY])]), None, "f").tolist() == [2.0]
    with pytest.raises(
        UsageError, match=r"--at: f: 0.5 s, 4 s outside the animation 'c', whose keys run from 1 s to 3 s"
    ):
        pose_times(clip, [0.5, 2.0, 4.0], "f")


def test_a_time_a_rounding_past_an_end_key_is_that_key():
    """wave.bvh's last frame is 60 * 0.0333333 = 1.999998 s, which the summary line prints as 2 s, and a
    glTF key is a float32 (50/24 s is stored as 2.08333325...): --at 2 and --at 50/24 name those keys.
    A rounding (a 4-digit value's, at most half a frame) past an end is the end; beyond, it is refused."""
    bvh = Clip("b", [Track("n", "rotation", np.arange(61) * 0.0333333, [IDENTITY] * 61)])
    assert pose_times(bvh, [0.0, 2.0], "f").tolist() == [0.0, 60 * 0.0333333]
    keys = np.arange(1, 51, dtype=np.float32) / np.float32(24)
    gltf = Clip("g", [Track("n", "rotation", keys.astype(np.float64), [IDENTITY] * 50)])
    assert pose_times(gltf, [1 / 24, 50 / 24], "f").tolist() == [float(keys[0]), float(keys[-1])]
    assert pose_times(bvh, [2.0009], "f").tolist() == [60 * 0.0333333]
    with pytest.raises(UsageError, match=r"2.002 s outside the animation 'b'"):
        pose_times(bvh, [2.002], "f")


def _walker(axis: int) -> Figure:
    """Two points a bone apart, standing up y, walking 3 along the axis over two poses."""
    positions = np.zeros((2, 2, 3))
    positions[:, 1, 1] = 1.0
    positions[1, :, axis] += 3.0
    return Figure("w", "a", 1, ["hip", "head"], [(0, 1)], np.array([0.0, 1.0]), positions)


def test_the_view_is_chosen_from_the_side_of_the_walk():
    from quatconv.convert.figure_drawing import choose_view

    assert (choose_view(_walker(0), None), choose_view(_walker(2), None)) == ("xy", "zy")


def test_a_figure_flat_in_the_view_is_drawn_in_panels_of_a_readable_shape():
    """A two-bone arm lying along x, turning about y: no height in the xy view. Its panels were 9 times
    as wide as tall (six of them an image 18,000 pixels wide): now at most 2.5 times, as a tall figure's."""
    pytest.importorskip("matplotlib")
    from quatconv.convert.figure_drawing import draw_figure

    turn = np.radians(np.linspace(0, 30, 6))
    elbow = np.stack([np.cos(turn), np.zeros(6), -np.sin(turn)], axis=1)
    positions = np.stack([np.zeros((6, 3)), elbow, 2 * elbow], axis=1)
    arm = Figure("arm", "a", 1, ["shoulder", "elbow", "hand"], [(0, 1), (1, 2)], np.arange(6.0), positions)
    data = draw_figure(arm, title="arm", view="xy").data
    width, height = struct.unpack(">II", data[16:24])
    assert width < 6 * 2.6 * height / 1.1  # six panels side by side, under a title


@pytest.mark.parametrize("view", ["xy", "zy", "xz", None])
@pytest.mark.parametrize("image_format", ["png", "svg"])
def test_the_drawing_is_the_same_bytes_for_the_same_figure(view, image_format):
    pytest.importorskip("matplotlib")
    from quatconv.convert.figure_drawing import draw_figure

    first = draw_figure(_walker(2), title="w", view=view, image_format=image_format)
    again = draw_figure(_walker(2), title="w", view=view, image_format=image_format)
    assert first.data == again.data and first.view == (view or "zy")
    assert first.data.startswith(b"\x89PNG" if image_format == "png" else b"<?xml")
    if image_format == "svg":
        assert b"<dc:date>" not in first.data


def test_a_first_animation_without_a_figure_names_the_others_that_have_one(tmp_path):
    """The lid's animation comes first and moves one node; the arm's, second, bends a chain."""
    b = GltfBuilder()
    site = b.add_node("tip", translation=[0.0, 1.0, 0.0])
    elbow = b.add_node("elbow", translation=[0.0, 1.0, 0.0], children=[site])
    b.add_node("shoulder", children=[elbow])
    lid = b.add_node("lid")
    quarter = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]
    times, turns = b.add_times([0.0, 1.0]), b.add_values([IDENTITY, quarter])
    b.add_animation([(lid, "rotation", times, turns, None)], name="open")
    b.add_animation([(lid, "rotation", times, turns, None)], name="shut")
    b.add_animation([(elbow, "rotation", times, turns, None)], name="bend")
    path = b.write_glb(tmp_path / "two.glb")
    with pytest.raises(
        UsageError, match=r"'open' moves 'lid', .*pick another with `animation=NAME` \('bend'\), or"
    ):
        gltf_figure("two.glb", str(path), None, None)
    assert gltf_figure("two.glb", str(path), "bend", None).bones == [(0, 1)]
    with pytest.raises(UsageError, match=r"'shut' moves 'lid'.*: plot the rotations"):  # named: no advice
        gltf_figure("two.glb", str(path), "shut", None)


def test_a_figure_whose_joints_all_stand_at_one_place_is_refused(tmp_path):
    """Rest translations all zero: the elbow turns, but every pose is a dot (its root moving or not)."""
    b = GltfBuilder()
    site = b.add_node("tip")
    elbow = b.add_node("elbow", children=[site])
    shoulder = b.add_node("shoulder", children=[elbow])
    quarter = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]
    times = b.add_times([0.0, 1.0])
    b.add_animation(
        [
            (elbow, "rotation", times, b.add_values([IDENTITY, quarter]), None),
            (shoulder, "translation", times, b.add_values([[0.0, 0, 0], [3.0, 0, 0]]), None),
        ],
        name="bend",
    )
    path = b.write_glb(tmp_path / "dot.glb")
    with pytest.raises(UsageError, match=r"every joint stands at one place at every time drawn"):
        gltf_figure("dot.glb", str(path), None, None)
