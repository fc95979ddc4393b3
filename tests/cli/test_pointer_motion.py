"""Node motion through KHR_animation_pointer, which the reader passes through unread: glTF output keeps
the channel as it is; CSV and BVH output, made from the clip alone, would hold that node still, so they
refuse (exit 4) and write nothing."""

from __future__ import annotations

import json

import pytest

from tests.cli.runner import convert
from tests.gltf_builder import pointer_arm_builder


@pytest.fixture
def arm(tmp_path, allow_issues_of):
    """An elbow bent by a channel, its shoulder turned by a KHR_animation_pointer channel."""
    b = pointer_arm_builder()
    path = b.write_glb(tmp_path / "arm.glb")
    allow_issues_of(path)  # the validator's note that it does not check the extension in full
    return path


@pytest.mark.parametrize(("output", "what"), [("arm.csv", "CSV output"), ("arm.bvh", "BVH output")])
def test_csv_and_bvh_output_refuse_node_motion_they_would_leave_out(tmp_path, arm, output, what):
    result = convert(arm, "-o", tmp_path / output)
    assert result.exit_code == 4, result.output
    assert (
        f"arm.glb: /animations/0/channels/1: {what}: the channel moves node 2's rotation through "
        f"KHR_animation_pointer (/nodes/2/rotation), which quatconv does not read: {what} would hold that "
        "node still"
    ) in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.glb"]


def test_gltf_output_keeps_the_pointer_channel(tmp_path, arm):
    out = tmp_path / "out.glb"
    result = convert(arm, "-o", out, "-q")
    assert result.exit_code == 0, result.output
    data = out.read_bytes()
    doc = json.loads(data[20 : 20 + int.from_bytes(data[12:16], "little")])
    pointers = [c["target"].get("extensions") for c in doc["animations"][0]["channels"]]
    assert {"KHR_animation_pointer": {"pointer": "/nodes/2/rotation"}} in pointers
