"""`quatconv convert take.bvh --model rig.gltf`: a BVH animation put on a model's nodes of the same names.

The model is built here from the BVH's hierarchy as parsed by the independent oracle (tests/bvh_oracle.py:
plain Python, scipy rotations), with other rest translations than the BVH's OFFSETs and a rest rotation
on one joint. The written file is posed by the project's glTF reader (tests/gltf_pose.py) at every frame:
local rotations within 1e-4 degrees of the oracle's, world positions within 1e-4 of the figure's size of
the oracle's pose of the model's offsets (or, with --bvh-offsets, of the BVH's own). The conftest hook
validates every file written here.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests import bvh_oracle, gltf_pose
from tests.cli.runner import convert
from tests.paths import TESTS

BVH = TESTS / "data" / "bvh"
REAL = [BVH / "pybvh_cmu_12_01_walk.bvh", BVH / "20tab_test_mocapbank.bvh"]
LAYOUTS = BVH / "rules" / "channel_layouts.bvh"
CM = 0.01
TURNED = 2  # the joint the model gives a rest rotation of its own
REST_TURN = Rotation.from_euler("y", 30, degrees=True).as_quat().tolist()


def node_names(parsed: bvh_oracle.Parsed) -> list[str]:
    """The names quatconv gives the BVH's nodes: a joint's own, an End Site its joint's with `_End`."""
    names: list[str] = []
    for joint in parsed.joints:
        name = joint.name or names[joint.parent] + "_End"
        base, n = name, 1
        while name in names:
            n += 1
            name = f"{base}.{n}"
        names.append(name)
    return names


def model_offsets(parsed: bvh_oracle.Parsed) -> np.ndarray:
    """The model's rest translations (metres): each OFFSET scaled and shifted, so none is the BVH's."""
    return np.array([j.offset * CM * 1.3 + [0.01, -0.005, 0.02] for j in parsed.joints])


def write_model(parsed: bvh_oracle.Parsed, path: Path, rename: dict[str, str] | None = None) -> Path:
    """A glTF of bare nodes with the BVH's hierarchy and names (renamed by `rename`), model_offsets as
    their translations, and a rest rotation on joint TURNED."""
    names = node_names(parsed)
    offsets = model_offsets(parsed)
    nodes = [
        {"name": (rename or {}).get(n, n), "translation": offsets[j].tolist()} for j, n in enumerate(names)
    ]
    nodes[TURNED]["rotation"] = REST_TURN
    for j, joint in enumerate(parsed.joints):
        if joint.parent >= 0:
            nodes[joint.parent].setdefault("children", []).append(j)
    roots = [j for j, joint in enumerate(parsed.joints) if joint.parent < 0]
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": roots}], "nodes": nodes}
    path.write_text(json.dumps(doc))
    return path


def document(out: Path) -> dict:
    data = out.read_bytes()
    return json.loads(data[20 : 20 + int.from_bytes(data[12:16], "little")])


def frame_times(parsed: bvh_oracle.Parsed) -> np.ndarray:
    return (np.arange(parsed.motion.shape[0]) * parsed.frame_time).astype(np.float32).astype(np.float64)


def assert_pose(
    parsed: bvh_oracle.Parsed, out: Path, offsets: np.ndarray, rename: dict[str, str] | None = None
) -> None:
    """Every node's local rotation at every frame within 1e-4 degrees of the BVH's (the oracle's), and
    every world position within 1e-4 of the figure's size of the oracle's pose of the skeleton with
    these rest translations (metres; a root's translation stays the BVH's OFFSET plus its positions)."""
    moved = bvh_oracle.Parsed(
        [
            dataclasses.replace(j, offset=j.offset if j.parent < 0 else offsets[i] / CM)
            for i, j in enumerate(parsed.joints)
        ],
        parsed.frame_time,
        parsed.motion,
    )
    names, positions, rotations = gltf_pose.pose(out, frame_times(parsed))
    assert names == [(rename or {}).get(n, n) for n in node_names(parsed)]
    quats = bvh_oracle.local_quaternions(parsed)
    angles = bvh_oracle.angles_deg(rotations.reshape(-1, 4), quats.reshape(-1, 4))
    assert angles.max() < 1e-4, f"{out}: a local rotation is {angles.max():.3g} degrees off"
    expected = bvh_oracle.world_positions(moved, CM)
    size = bvh_oracle.height(moved, CM)
    error = np.abs(positions - expected).max()
    assert error < 1e-4 * size, f"{out}: a joint is {error:.3g} m off ({error / size:.3g} of the figure)"


@pytest.mark.parametrize("bvh", REAL, ids=lambda p: p.stem)
def test_a_real_bvh_animates_the_models_nodes_which_keep_their_rest_translations(tmp_path, bvh):
    parsed = bvh_oracle.parse(bvh)
    model = write_model(parsed, tmp_path / "rig.gltf")
    out = tmp_path / "out.glb"
    result = convert(bvh, "--model", model, "-o", out, "--verify")
    assert result.exit_code == 0, result.stderr
    joints = sum(bool(j.name) for j in parsed.joints)
    assert (
        f"; onto model {model}: {joints} joints on its nodes of the same names, rotations only (the nodes keep "
        "the model's rest translations; 'Hips' takes the BVH's positions)"
    ) in next(line for line in result.stderr.splitlines() if "read as" in line)
    doc = document(out)
    offsets = model_offsets(parsed)
    for j, node in enumerate(doc["nodes"]):
        np.testing.assert_allclose(node["translation"], offsets[j], atol=1e-12)
    (animation,) = doc["animations"]
    translated = [c["target"]["node"] for c in animation["channels"] if c["target"]["path"] == "translation"]
    assert translated == [0]  # the root's positions; every other node keeps its rest translation
    assert_pose(parsed, out, offsets)
    assert doc["nodes"][TURNED]["rotation"] == pytest.approx(
        REST_TURN
    )  # the rest stays; the animation turns it


@pytest.mark.parametrize("bvh", REAL, ids=lambda p: p.stem)
def test_bvh_offsets_gives_the_nodes_the_bvhs_offsets(tmp_path, bvh):
    parsed = bvh_oracle.parse(bvh)
    model = write_model(parsed, tmp_path / "rig.gltf")
    out = tmp_path / "out.glb"
    result = convert(bvh, "--model", model, "-o", out, "--bvh-offsets")
    assert result.exit_code == 0, result.stderr
    assert f"the BVH's OFFSETs as the rest translations of {len(parsed.joints)} nodes" in result.stderr
    bvh_offsets = np.array([j.offset * CM for j in parsed.joints])
    for j, node in enumerate(document(out)["nodes"]):
        np.testing.assert_allclose(node["translation"], bvh_offsets[j], atol=1e-12)
    assert_pose(parsed, out, bvh_offsets)


def test_positions_of_other_joints_are_left_out_unless_bvh_offsets(tmp_path):
    parsed = bvh_oracle.parse(LAYOUTS)
    model = write_model(parsed, tmp_path / "rig.gltf")
    head = node_names(parsed).index("Head")
    kept = tmp_path / "kept.glb"
    result = convert(LAYOUTS, "--model", model, "-o", kept)
    assert result.exit_code == 0, result.stderr
    assert (
        "'Pelvis' takes the BVH's positions); positions of 'Head' left out (--bvh-offsets writes them)"
        in (result.stderr)
    )
    doc = document(kept)
    targets = {(c["target"]["node"], c["target"]["path"]) for c in doc["animations"][0]["channels"]}
    assert (0, "translation") in targets and (head, "translation") not in targets
    np.testing.assert_allclose(doc["nodes"][head]["translation"], model_offsets(parsed)[head], atol=1e-12)
    with_offsets = tmp_path / "offsets.glb"
    result = convert(LAYOUTS, "--model", model, "-o", with_offsets, "--bvh-offsets")
    assert result.exit_code == 0, result.stderr
    assert "left out" not in result.stderr
    _, positions, _ = gltf_pose.pose(with_offsets, frame_times(parsed))
    expected = bvh_oracle.world_positions(parsed, CM)
    assert np.abs(positions - expected).max() < 1e-4 * bvh_oracle.height(parsed, CM)


def test_joints_without_a_node_are_an_error_naming_them_and_node_map(tmp_path):
    bvh = REAL[0]
    parsed = bvh_oracle.parse(bvh)
    rename = {"LeftLeg": "mixamorig:LeftLeg", "Head": "head"}
    model = write_model(parsed, tmp_path / "rig.gltf", rename)
    out = tmp_path / "out.glb"
    result = convert(bvh, "--model", model, "-o", out)
    assert result.exit_code == 3
    message = result.stderr
    assert (
        f"{model}: no node for BVH joints 'LeftLeg', 'Head'; name the model's node for each with " in message
    )
    assert "--node-map JOINT=NODE; the model's nodes: Head_End, Hips, LHipJoint, " in message
    assert not out.exists()
    result = convert(bvh, "--model", model, "-o", out, "--node-map", "LeftLeg=mixamorig:LeftLeg,Head=head")
    assert result.exit_code == 0, result.stderr
    assert "31 joints on its nodes of the same names (2 by --node-map), rotations only" in result.stderr
    assert_pose(parsed, out, model_offsets(parsed), rename)


def test_an_end_site_or_a_joint_without_channels_needs_no_node(tmp_path):
    parsed = bvh_oracle.parse(LAYOUTS)
    model = write_model(parsed, tmp_path / "rig.gltf", {"RightArm": "Shoulder", "Head_End": "Top"})
    out = tmp_path / "out.glb"
    result = convert(LAYOUTS, "--model", model, "-o", out, "--bvh-offsets")
    assert result.exit_code == 0, result.stderr
    assert "; no node for 'Head_End', 'RightArm' (no channels: nothing to write)" in result.stderr
    nodes = document(out)["nodes"]
    names = node_names(parsed)
    for name in ("RightArm", "Head_End"):  # no BVH node placed on them: they keep the model's
        j = names.index(name)
        np.testing.assert_allclose(nodes[j]["translation"], model_offsets(parsed)[j], atol=1e-12)


@pytest.mark.parametrize(
    ("node_map", "exit_code", "message"),
    [
        (
            "Hip=Hips",
            2,
            "--node-map names 'Hip', which the BVH does not have (its joints and End Sites: Hips, ",
        ),
        ("LeftLeg=RightLeg", 2, "--node-map puts BVH joints 'LeftLeg', 'RightLeg' on one node of the model"),
        ("LeftLeg=NoSuchNode", 3, "no node for BVH joint 'LeftLeg' (as 'NoSuchNode'); name the model's node"),
        ("LeftLeg", 2, "'LeftLeg': expected CSVNAME=GLTFNAME"),
    ],
)
def test_a_bad_node_map_is_an_error_naming_it(tmp_path, node_map, exit_code, message):
    bvh = REAL[0]
    model = write_model(bvh_oracle.parse(bvh), tmp_path / "rig.gltf")
    out = tmp_path / "out.glb"
    result = convert(bvh, "--model", model, "-o", out, "--node-map", node_map)
    assert result.exit_code == exit_code
    assert message in result.stderr
    assert not out.exists()


def test_a_name_on_two_nodes_is_an_error(tmp_path):
    bvh = REAL[0]
    parsed = bvh_oracle.parse(bvh)
    model = write_model(parsed, tmp_path / "rig.gltf", {"LeftToeBase_End": "LeftFoot"})
    result = convert(bvh, "--model", model, "-o", tmp_path / "out.glb")
    assert result.exit_code == 3
    assert "2 nodes are named 'LeftFoot' (/nodes/4, /nodes/6); rename one, or map BVH joint 'LeftFoot'" in (
        result.stderr
    )


def test_bvh_offsets_needs_model_and_bvh_input(tmp_path):
    bvh = REAL[0]
    result = convert(bvh, "-o", tmp_path / "out.glb", "--bvh-offsets")
    assert result.exit_code == 2 and "--bvh-offsets goes with --model" in result.stderr
    model = write_model(bvh_oracle.parse(bvh), tmp_path / "rig.gltf")
    csv = tmp_path / "walk.csv"
    csv.write_text("time,node,qx,qy,qz,qw\n0,Hips,0,0,0,1\n1,Hips,0,0,1,0\n")
    result = convert(csv, "--model", model, "-o", tmp_path / "out.glb", "--bvh-offsets")
    assert result.exit_code == 2 and "--bvh-offsets applies to BVH input; this input is CSV" in result.stderr


def test_dry_run_says_the_attach_and_fps_counts_the_models_keys(tmp_path):
    bvh = REAL[1]
    model = write_model(bvh_oracle.parse(bvh), tmp_path / "rig.gltf")
    out = tmp_path / "out.glb"
    dry = convert(bvh, "--model", model, "-o", out, "--dry-run")
    assert dry.exit_code == 0, dry.stderr
    assert "onto model" in dry.stderr and not out.exists()
    first = convert(bvh, "--model", model, "-o", out)
    assert first.exit_code == 0, first.stderr
    # Onto out again under another name at twice the rate: the model's keys (K) and the clip's (K, read;
    # 2K resampled) fit a limit of 2.5K until --fps makes the clip's 2K, which with the model's is 3K.
    doc = document(out)
    (animation,) = doc["animations"]
    keys = sum(
        doc["accessors"][animation["samplers"][c["sampler"]]["input"]]["count"] for c in animation["channels"]
    )
    again = convert(
        bvh,
        "--model",
        out,
        "-o",
        tmp_path / "again.glb",
        "--name",
        "second",
        "--fps",
        "60",
        "--max-keys",
        str(keys * 5 // 2),
    )
    assert again.exit_code == 3, again.stderr
    assert "--max-keys" in again.stderr and not (tmp_path / "again.glb").exists()


def test_mesh_is_refused_with_model(tmp_path):
    bvh = REAL[0]
    model = write_model(bvh_oracle.parse(bvh), tmp_path / "rig.gltf")
    result = convert(bvh, "--model", model, "-o", tmp_path / "out.glb", "--mesh", "triad")
    assert result.exit_code == 2 and "--model keeps the model's own meshes" in result.stderr
    csv = tmp_path / "walk.csv"  # the same for CSV input, which ignored --mesh with --model
    csv.write_text("time,node,qx,qy,qz,qw\n0,Hips,0,0,0,1\n1,Hips,0,0,1,0\n")
    result = convert(csv, "--model", model, "-o", tmp_path / "csv.glb", "--mesh", "triad")
    assert result.exit_code == 2 and "--model keeps the model's own meshes" in result.stderr
    assert not (tmp_path / "out.glb").exists() and not (tmp_path / "csv.glb").exists()


def _reparent(model: Path, child: str, new_parent: str | None, between: str | None = None) -> None:
    """Move node `child` under `new_parent`, or (between) put a new node named so between it and its parent."""
    doc = json.loads(model.read_text())
    nodes = doc["nodes"]
    index = {node["name"]: n for n, node in enumerate(nodes)}
    old = next(n for n, node in enumerate(nodes) if index[child] in node.get("children", []))
    nodes[old]["children"].remove(index[child])
    if between is not None:
        nodes.append({"name": between, "children": [index[child]]})
        nodes[old]["children"].append(len(nodes) - 1)
    else:
        nodes[index[new_parent]]["children"].append(index[child])
    if not nodes[old]["children"]:
        del nodes[old]["children"]  # glTF allows no empty array
    model.write_text(json.dumps(doc))


def test_a_model_whose_hierarchy_is_not_the_bvhs_is_an_error(tmp_path):
    """LeftLeg's node under RightUpLeg's: the BVH's knee rotation would bend the right thigh's child."""
    bvh = REAL[0]
    model = write_model(bvh_oracle.parse(bvh), tmp_path / "rig.gltf")
    _reparent(model, "LeftLeg", "RightUpLeg")
    out = tmp_path / "out.glb"
    result = convert(bvh, "--model", model, "-o", out)
    assert result.exit_code == 3, result.stderr
    assert (
        f"{model}: the model's hierarchy is not the BVH's: 'LeftLeg' (/nodes/3) is under the node of "
        "'RightUpLeg', in the BVH under 'LeftUpLeg'; a BVH rotation is local to its parent joint"
    ) in result.stderr
    assert "--node-map JOINT=NODE" in result.stderr and not out.exists()


def test_a_node_no_joint_is_on_may_stand_between_two_joints(tmp_path):
    """A model's extra bone (a twist bone with no rotation) between thigh and knee changes no pose."""
    bvh = REAL[0]
    parsed = bvh_oracle.parse(bvh)
    model = write_model(parsed, tmp_path / "rig.gltf")
    _reparent(model, "LeftLeg", None, between="LeftUpLeg_twist")
    out = tmp_path / "out.glb"
    result = convert(bvh, "--model", model, "-o", out)
    assert result.exit_code == 0, result.stderr
    _, positions, _ = gltf_pose.pose(out, frame_times(parsed)[:50])
    moved = bvh_oracle.Parsed(
        [
            dataclasses.replace(j, offset=j.offset if j.parent < 0 else model_offsets(parsed)[i] / CM)
            for i, j in enumerate(parsed.joints)
        ],
        parsed.frame_time,
        parsed.motion[:50],
    )
    expected = bvh_oracle.world_positions(moved, CM)
    np.testing.assert_allclose(
        positions[:, : len(parsed.joints)], expected, atol=1e-4 * bvh_oracle.height(moved, CM)
    )


def test_a_node_between_two_joints_that_turns_is_warned_about_by_name(tmp_path):
    """A twist node with a rest rotation of its own stays in the pose: the shin and foot turn by it."""
    bvh = REAL[0]
    model = write_model(bvh_oracle.parse(bvh), tmp_path / "rig.gltf")
    _reparent(model, "LeftLeg", None, between="LeftUpLeg_twist")
    doc = json.loads(model.read_text())
    doc["nodes"][-1]["rotation"] = Rotation.from_euler("x", 20, degrees=True).as_quat().tolist()
    model.write_text(json.dumps(doc))
    out = tmp_path / "out.glb"
    result = convert(bvh, "--model", model, "-o", out)
    assert result.exit_code == 0, result.stderr
    twist = len(doc["nodes"]) - 1
    assert (
        f"Warning: {model}: /nodes/{twist} ('LeftUpLeg_twist'), between the nodes of 'LeftUpLeg' and "
        "'LeftLeg', has a rest rotation of 20 degrees, which the BVH's skeleton does not: 'LeftLeg' and the "
        "bones below it move as the BVH's turned by it"
    ) in result.stderr
    strict = convert(bvh, "--model", model, "-o", tmp_path / "strict.glb", "--error-on", "W-BVH-REST-TURN")
    assert strict.exit_code == 3, strict.stderr  # the warning as an error about the input
    assert not (tmp_path / "strict.glb").exists()
