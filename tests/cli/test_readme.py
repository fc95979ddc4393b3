"""README and the docs quote what quatconv really prints (in process); tests/e2e/test_readme.py runs
README's examples as a shell would."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.cli.runner import invoke
from tests.gltf_builder import GltfBuilder, door_builder
from tests.paths import ROOT

README = (ROOT / "README.md").read_text()


def test_readme_documents_every_exit_code():
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 3 |", "| 4 |", "| 5 |", "| 129, 130, 143 |", "| 141 |"):
        assert code in README
    errors = (ROOT / "docs" / "errors.md").read_text()
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 3 |", "| 4 |", "| 5 |", "| 129, 130, 143 |", "| 141 |"):
        assert code in errors


def test_readme_shows_what_make_demo_prints(tmp_path):
    block = re.search(r"`make demo` prints what it read and wrote:\n\n```\n(.*?)\n```", README, re.S)
    assert block, "README lacks the demo output"
    makefile = (ROOT / "Makefile").read_text()
    command = re.search(r"\$\(BIN\)/quatconv (convert .*)", makefile).group(1).split()
    (tmp_path / "fixtures").mkdir()
    (tmp_path / "build").mkdir()
    fixture = ROOT / "fixtures" / "door_euler.csv"
    (tmp_path / "fixtures" / "door_euler.csv").write_bytes(fixture.read_bytes())
    result = invoke(*command, cwd=tmp_path)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == block.group(1)


def test_reduction_example_is_what_quatconv_prints(tmp_path):
    page = (ROOT / "docs" / "reduction.md").read_text()
    block = re.search(r"```\n\$ quatconv (convert [^\n]*)\n(.*?)\n```", page, re.S)
    assert block, "docs/reduction.md lacks its example"
    (tmp_path / "fixtures").mkdir()
    (tmp_path / "build").mkdir()
    fixture = ROOT / "fixtures" / "arm_quat.csv"
    (tmp_path / "fixtures" / "arm_quat.csv").write_bytes(fixture.read_bytes())
    result = invoke(*block.group(1).split(), cwd=tmp_path)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == block.group(2)


def _blocks(page: str) -> list[tuple[list[str], str]]:
    """Each `$ quatconv ...` command of a page's shell blocks, and the lines it is shown to print."""
    text = (ROOT / "docs" / page).read_text()
    found = []
    for block in re.findall(r"```\n(\$ quatconv .*?)\n```", text, re.S):
        for command, output in re.findall(r"\$ quatconv ([^\n]*)\n(.*?)(?=\n\$ |\Z)", block, re.S):
            found.append((command.split(), output))
    return found


@pytest.mark.no_validate  # big.gltf is invalid on purpose
def test_hostile_names_example_is_what_quatconv_prints(tmp_path):
    # docs/errors.md: a 1 MB value cut short, a node name with LF and ESC escaped.
    b = GltfBuilder()
    node = b.add_node("hips\nError: forged\x1b[2K")
    t = np.linspace(0, 1, 50)
    keys = np.stack([0 * t, np.sin(t * np.pi / 4), 0 * t, np.cos(t * np.pi / 4)], axis=1)
    b.add_animation([(node, "rotation", b.add_times(t), b.add_values(keys), "LINEAR")], name="walk")
    b.write_glb(tmp_path / "walk.glb")
    door = door_builder()
    doc = door.document(None)
    doc["buffers"][0]["uri"] = door.data_uri()
    doc["animations"][0]["samplers"][0]["interpolation"] = "LINEAR " + "x" * (1_048_576 - 7)
    (tmp_path / "big.gltf").write_text(json.dumps(doc))
    blocks = _blocks("errors.md")
    assert len(blocks) == 2
    for command, output in blocks:
        result = invoke(*command, cwd=tmp_path)
        assert result.stderr.strip() == output


def test_frame_rate_example_is_what_quatconv_prints(tmp_path):
    # docs/time-and-motion.md: --fps too high for float32 late in a clip.
    (tmp_path / "late.csv").write_text("time,qx,qy,qz,qw\n16000,0,0,0,1\n16001,0,0,0.6,0.8\n16002,0,0,0,1\n")
    text = (ROOT / "docs" / "time-and-motion.md").read_text()
    (error,) = re.findall(r"^Error: late\.csv: .*$", text, re.M)
    result = invoke("convert", "late.csv", "-o", "late.glb", "--fps", "2000", cwd=tmp_path)
    assert result.exit_code == 3
    assert result.stderr.splitlines()[-1] == error


def test_bvh_examples_are_what_quatconv_prints(tmp_path):
    # docs/bvh.md: the CMU walk with no option, onto the figure it wrote as a model, back to BVH, drawn;
    # in order, as the page shows them.
    blocks = _blocks("bvh.md")
    assert [command[-1] for command, _ in blocks] == ["walk.glb", "walk-take.glb", "walk.bvh", "walk.png"]
    folder = tmp_path / "tests" / "data" / "bvh"
    folder.mkdir(parents=True)
    (folder / "pybvh_cmu_12_01_walk.bvh").write_bytes(
        (ROOT / "tests" / "data" / "bvh" / "pybvh_cmu_12_01_walk.bvh").read_bytes()
    )
    for command, output in blocks:
        result = invoke(*command, cwd=tmp_path)
        assert result.exit_code == 0, result.output
        said, shown = result.stderr.strip(), output.strip()
        if command[0] == "plot":  # a PNG's size moves with matplotlib's release; the rest may not
            said, shown = (re.sub(r"\(PNG, [\d.]+ kB\)", "(PNG)", text) for text in (said, shown))
        assert said == shown
