"""quatconv.io.gltf.reader on a file whose validator report the test checks itself (the Khronos validator)."""

from __future__ import annotations

import pytest

from quatconv.io.gltf.reader import read_gltf_document
from tests.gltf_builder import GltfBuilder


@pytest.mark.no_validate  # validated below: the validator adds an info for this extension
def test_channels_without_a_node_are_passed_through(tmp_path, validator):
    """KHR_animation_pointer channels have no target.node: reported, not read as tracks, not dropped."""
    b = GltfBuilder()
    b.json["extensionsUsed"] = ["KHR_animation_pointer"]
    a = b.add_node("a")
    b.add_node("b")
    inputs = b.add_times([0.0, 1.0])
    b.add_animation(
        [
            (None, "pointer", inputs, b.add_values([[0, 0, 0], [0, 1, 0]]), "LINEAR"),
            (a, "rotation", inputs, b.add_values([[0, 0, 0, 1], [0, 0, 1, 0]]), "LINEAR"),
            (None, "pointer", inputs, b.add_values([[1, 1, 1], [2, 2, 2]]), "STEP"),
        ],
        name="mixed",
    )
    channels = b.json["animations"][0]["channels"]
    channels[0]["target"]["extensions"] = {"KHR_animation_pointer": {"pointer": "/nodes/1/translation"}}
    channels[2]["target"]["extensions"] = {"KHR_animation_pointer": {"pointer": "/nodes/1/scale"}}
    file = b.write_glb(tmp_path / "pointer.glb")
    issues = validator.issue_counts(file)
    issues.pop(("NODE_EMPTY", 2))
    assert issues == {("INCOMPLETE_EXTENSION_SUPPORT", 2): 2}
    doc, animations = read_gltf_document(file)
    clips = [a.clip for a in animations]
    (animation,) = animations
    assert animation.passthrough_channels == [0, 2]
    assert [(t.target, t.path) for t in clips[0].tracks] == [(0, "rotation")]
    assert doc.json["animations"][0]["channels"][2]["target"]["extensions"]["KHR_animation_pointer"] == {
        "pointer": "/nodes/1/scale"
    }
