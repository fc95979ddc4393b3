"""convert/bvh_export.py: which glTF nodes become BVH joints and End Sites, the channel order from
--euler, angles continuous across frames, the frame grid, the ROOT's parents folded in, and the glTF
documents that cannot be a BVH (animated scale, keys off a uniform grid without --fps, nothing animated)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quatconv.convert.bvh_export import bvh_euler, bvh_from_gltf, frame_times
from quatconv.convert.report import Events
from quatconv.core.model import Clip, Track
from quatconv.errors import InputDataError, UnsupportedError, UsageError
from quatconv.io.gltf.document import GltfDocument
from quatconv.options import ConvertOptions

TIMES = np.arange(5) / 30.0


def document(nodes: list[dict], top: list[int]) -> GltfDocument:
    return GltfDocument(
        "t.gltf", {"asset": {"version": "2.0"}, "nodes": nodes, "scenes": [{"nodes": top}]}, [], None, False
    )


def turn(node: int, name: str, degrees: np.ndarray, axis: str = "z", times: np.ndarray = TIMES) -> Track:
    q = Rotation.from_euler(axis, np.asarray(degrees)[:, None], degrees=True).as_quat()
    return Track(name, "rotation", times, q, target=node)


def convert(doc: GltfDocument, tracks: list[Track], **options) -> tuple:
    warnings: list[tuple[str, str]] = []
    events = Events(lambda code, message: warnings.append((code, message)), None)
    bvh = bvh_from_gltf(doc, Clip("take", tracks), ConvertOptions.from_flat(**options), events)
    return bvh, warnings


def arm() -> GltfDocument:
    """hips (0) > chest (1, not animated) > head (2) > head_End (3); hips > prop (4) > gem (5)."""
    return document(
        [
            {"name": "hips", "translation": [0, 1, 0], "children": [1, 4]},
            {"name": "chest", "translation": [0, 0.25, 0], "rotation": [0, 0, 0.6, 0.8], "children": [2]},
            {"name": "head", "translation": [0, 0.5, 0], "children": [3]},
            {"name": "head_End", "translation": [0, 0.125, 0]},
            {"name": "prop", "children": [5]},
            {"name": "gem"},
        ],
        [0],
    )


def test_animated_nodes_and_those_between_them_are_joints_and_leaves_end_sites():
    bvh, _ = convert(arm(), [turn(0, "hips", np.zeros(5)), turn(2, "head", np.linspace(0, 40, 5))])
    assert [(n.kind, n.name, n.parent) for n in bvh.nodes] == [
        ("ROOT", "hips", -1), ("JOINT", "chest", 0), ("JOINT", "head", 1), ("End Site", None, 2),
    ]  # fmt: skip
    assert [n.offset for n in bvh.nodes] == [(0, 100, 0), (0, 25, 0), (0, 50, 0), (0, 12.5, 0)]  # cm
    assert bvh.nodes[0].channels == (
        "Xposition",
        "Yposition",
        "Zposition",
        "Zrotation",
        "Xrotation",
        "Yrotation",
    )
    assert bvh.nodes[1].channels == ("Zrotation", "Xrotation", "Yrotation")
    assert bvh.motion.shape == (5, 12)
    np.testing.assert_allclose(bvh.motion[:, 3 + 3], 73.739795, atol=1e-5)  # chest's rest turn, held
    np.testing.assert_allclose(bvh.motion[:, 9], np.linspace(0, 40, 5), atol=1e-9)
    assert bvh.frame_time == pytest.approx(1 / 30)


@pytest.mark.parametrize(("euler", "channels"), [("XYZ", "XYZ"), ("yxz", "ZXY"), ("aerospace-ypr", "ZYX")])
def test_the_rotation_channels_follow_euler_intrinsic(euler, channels):
    angles = np.array([10.0, -20.0, 30.0])
    q = np.tile(Rotation.from_euler(channels, angles, degrees=True).as_quat(), (5, 1))
    bvh, _ = convert(arm(), [Track("hips", "rotation", TIMES, q, target=0)], euler=euler)
    assert bvh.nodes[0].channels[3:] == tuple(f"{c}rotation" for c in channels)
    np.testing.assert_allclose(bvh.motion[:, 3:], np.tile(angles, (5, 1)), atol=1e-9)


def test_euler_must_name_each_axis_once():
    with pytest.raises(UsageError, match="ZXZ names Z twice"):
        bvh_euler("ZXZ")


def test_angles_are_continuous_across_frames_past_a_half_turn():
    degrees = np.arange(0.0, 400.0, 20.0)  # 0 .. 380: past +-180 and a whole turn
    times = np.arange(degrees.size) / 30.0
    bvh, _ = convert(arm(), [turn(0, "hips", degrees, "z", times)])
    np.testing.assert_allclose(bvh.motion[:, 3], degrees, atol=1e-9)  # Zrotation, never wrapped
    assert np.abs(bvh.motion[:, 4:6]).max() < 1e-9


def test_several_roots_are_several_roots_and_a_root_s_parent_is_folded_in():
    doc = document(
        [
            {
                "name": "rig",
                "translation": [2, 0, 0],
                "rotation": [0.7071067811865476, 0, 0, 0.7071067811865476],
                "children": [1],
            },
            {"name": "a", "translation": [0, 1, 0]},
            {"name": "b", "translation": [0, 0, 3]},
        ],
        [0, 2],
    )
    bvh, _ = convert(doc, [turn(1, "a", np.zeros(5)), turn(2, "b", np.zeros(5))], length_unit="m")
    assert [(n.kind, n.name) for n in bvh.nodes] == [("ROOT", "a"), ("ROOT", "b")]
    np.testing.assert_allclose(bvh.nodes[0].offset, (2, 0, 1), atol=1e-12)  # the rig's turn about x
    np.testing.assert_allclose(
        bvh.motion[:, 3:6], np.tile([0.0, 90.0, 0.0], (5, 1)), atol=1e-9
    )  # Xrotation 90


def test_a_joint_with_animated_translation_gets_positions_less_its_offset():
    moves = Track(
        "head", "translation", TIMES, np.column_stack([TIMES, np.full(5, 0.5), np.zeros(5)]), target=2
    )
    bvh, _ = convert(arm(), [turn(0, "hips", np.zeros(5)), moves])
    assert bvh.nodes[2].channels[:3] == ("Xposition", "Yposition", "Zposition")
    np.testing.assert_allclose(
        bvh.motion[:, 9:12], np.column_stack([TIMES * 100, np.zeros(5), np.zeros(5)]), atol=1e-9
    )


def test_keys_off_a_uniform_grid_need_fps():
    times = np.array([0.0, 0.1, 0.23, 0.3, 0.4])
    with pytest.raises(UsageError, match=r"not evenly spaced.*--fps") as caught:
        convert(arm(), [turn(0, "hips", np.zeros(5), times=times)])
    assert caught.value.param == "fps"
    bvh, _ = convert(arm(), [turn(0, "hips", np.linspace(0, 40, 5), times=times)], fps=20.0)
    assert bvh.frames == 9 and bvh.frame_time == pytest.approx(0.05)


def test_a_track_keyed_at_some_frames_only_is_sampled_at_every_frame():
    sparse = turn(2, "head", np.array([0.0, 40.0]), times=TIMES[[0, 4]])
    bvh, _ = convert(arm(), [turn(0, "hips", np.zeros(5)), sparse])
    np.testing.assert_allclose(bvh.motion[:, 9], np.linspace(0, 40, 5), atol=1e-9)  # slerp between


def test_scale_other_than_one_is_an_error_naming_the_node():
    grows = Track("head", "scale", TIMES, np.tile([1.0, 1.5, 1.0], (5, 1)), target=2)
    with pytest.raises(
        UnsupportedError, match=r"t.gltf: /nodes/2: node 'head' .*scale is animated.*no scale channels"
    ):
        convert(arm(), [turn(0, "hips", np.zeros(5)), grows])
    unit = Track("head", "scale", TIMES, np.ones((5, 3)), target=2)
    convert(arm(), [turn(0, "hips", np.zeros(5)), unit])  # scale 1 throughout loses nothing
    doc = arm()
    doc.json["nodes"][1]["scale"] = [2, 2, 2]
    with pytest.raises(UnsupportedError, match=r"/nodes/1: node 'chest' .*its scale is \[2.0, 2.0, 2.0\]"):
        convert(doc, [turn(0, "hips", np.zeros(5)), turn(2, "head", np.zeros(5))])


def test_a_clip_that_animates_no_node_transform_has_no_hierarchy():
    weights = Track("hips", "weights", TIMES, np.zeros((5, 1)), target=0)
    with pytest.raises(
        InputDataError, match=r"t.gltf: /animations/0: animation 'take' animates no node's rotation"
    ):
        convert(arm(), [weights])


def test_names_a_bvh_cannot_hold_are_made_one_word_and_unique():
    doc = document([{"name": "left arm", "children": [1]}, {"name": "left arm"}, {}], [0, 2])
    bvh, warnings = convert(
        doc, [turn(0, "", np.zeros(5)), turn(1, "", np.zeros(5)), turn(2, "", np.zeros(5))]
    )
    assert [n.name for n in bvh.nodes] == ["left_arm_0", "left_arm_1", "node2"]
    assert [code for code, _ in warnings] == ["W-BVH-NODES-RENAMED"]


def test_a_long_take_s_float32_key_times_are_still_its_frames():
    # 100,000 frames of CMU's 0.0083333 s: late keys are float32 times 6e-5 s apart, the shortest step
    # between keys 0.0083008 s, not the rate.
    times = (np.arange(100_000) * 0.0083333).astype(np.float32).astype(np.float64)
    frames, step = frame_times(
        [Track("hips", "rotation", times, np.tile([0.0, 0, 0, 1], (times.size, 1)))], None, "x"
    )
    assert frames.size == 100_000 and step == pytest.approx(0.0083333, rel=1e-6)
    np.testing.assert_array_equal(frames, times)  # sampled at the keys themselves


@pytest.mark.parametrize(
    ("nodes", "message"),
    [
        ([{"children": [1]}, {"children": [0]}], r"t.gltf: /nodes/0: the node is in a cycle of children"),
        (
            [{"children": [2]}, {"children": [2]}, {}],
            r"/nodes/1/children: node 2 is already a child of node 0",
        ),
        ([{"children": [0]}], r"/nodes/0/children: node 0 is already a child of node 0"),
    ],
)
def test_a_node_hierarchy_that_is_no_tree_is_an_error(nodes, message):
    with pytest.raises(InputDataError, match=message):
        convert(document(nodes, []), [turn(0, "a", np.zeros(5))])


def test_a_mesh_camera_or_light_a_joint_carries_is_no_end_site():
    """The head carries a hat (a mesh), a camera and a light besides its head_End: only head_End is a
    bone's end; written as End Sites, the others would be bones to a hat and a camera."""
    doc = arm()
    nodes = doc.json["nodes"]
    nodes += [
        {"name": "hat", "mesh": 0, "translation": [0, 0.2, 0]},
        {"name": "eye", "camera": 0},
        {"name": "lamp", "extensions": {"KHR_lights_punctual": {"light": 0}}},
    ]
    nodes[2]["children"] = [3, 6, 7, 8]
    bvh, _ = convert(doc, [turn(0, "hips", np.zeros(5)), turn(2, "head", np.linspace(0, 40, 5))])
    assert [(n.kind, n.name, n.parent) for n in bvh.nodes] == [
        ("ROOT", "hips", -1), ("JOINT", "chest", 0), ("JOINT", "head", 1), ("End Site", None, 2),
    ]  # fmt: skip
