"""`quatconv convert` with glTF input and with --model: real files from other tools, round trips,
resampling against the spec's own formulas, attaching CSV clips, rotation storage."""

from __future__ import annotations

import functools
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests import gltf_readback, spec_eval
from tests.cli.runner import convert
from tests.paths import FIXTURES, REAL_GLTF

REAL = REAL_GLTF
ANIMATED = sorted(
    p for p in REAL.rglob("*.gl*") if p.suffix in (".gltf", ".glb") and p.name != "quad_skin.glb"
)
LARGE = {"24_animation_pointer.gltf"}  # a 1 MB buffer of hundreds of accessors: `make test` only
CASES = [pytest.param(p, id=p.name, marks=[pytest.mark.slow] if p.name in LARGE else []) for p in ANIMATED]
# What passes through untouched, compared as JSON after accessor references are resolved to their data.
PASS_THROUGH = ("materials", "textures", "samplers", "cameras", "scenes", "scene", "extensions", "extras")


def _json(path: Path) -> dict:
    if path.suffix == ".glb":
        data = path.read_bytes()
        length = int.from_bytes(data[12:16], "little")
        return json.loads(data[20 : 20 + length])
    return json.loads(path.read_text(encoding="utf-8"))


def _resolved(path: Path) -> tuple[list, list]:
    """Meshes and skins with each accessor index replaced by (type, componentType, data rounded to 6
    decimals): renumbering-proof."""
    doc = gltf_readback.document(path)
    document = _json(path)
    meshes, skins = document.get("meshes", []), document.get("skins", [])

    def resolve(index: int):
        acc = doc.json["accessors"][index]
        data = gltf_readback.accessor(doc, index).round(6) + 0.0  # + 0.0: -0.0 becomes 0.0
        return (acc["type"], acc["componentType"], data.shape, data.tobytes())

    for mesh in meshes:
        for primitive in mesh["primitives"]:
            primitive["attributes"] = {k: resolve(v) for k, v in primitive["attributes"].items()}
            if "indices" in primitive:
                primitive["indices"] = resolve(primitive["indices"])
            primitive["targets"] = [
                {k: resolve(v) for k, v in t.items()} for t in primitive.get("targets", [])
            ]
    for skin in skins:
        if "inverseBindMatrices" in skin:
            skin["inverseBindMatrices"] = resolve(skin["inverseBindMatrices"])
    return meshes, skins


@functools.cache
def _resolved_source(path: Path) -> tuple[list, list]:
    """_resolved of a file the tests only read, once per session."""
    return _resolved(path)


def _resolved_meshes(path: Path) -> list:
    return _resolved(path)[0]


def _resolved_skins(path: Path) -> list:
    return _resolved(path)[1]


@functools.cache
def _source_animations(path: Path) -> list:
    """gltf_readback.animations_by_index of a file the tests only read, once per session."""
    return gltf_readback.animations_by_index(path)


def _max_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Largest rotation angle between quaternion rows, accurate near 0 (acos(dot) is not)."""
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    b = np.where((np.einsum("ij,ij->i", a, b) < 0)[:, None], -b, b)
    half = np.arctan2(np.linalg.norm(a - b, axis=1), np.linalg.norm(a + b, axis=1))
    return float(np.degrees(4 * half).max())


def _nodes_without_trs(doc: dict) -> list:
    return [
        {k: v for k, v in n.items() if k not in ("matrix", "translation", "rotation", "scale")}
        for n in doc.get("nodes", [])
    ]


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
@pytest.mark.parametrize("fps", [None, "30"])
@pytest.mark.parametrize("source", CASES)
def test_real_files_convert_and_keep_everything_else(tmp_path, allow_issues_of, source, fps, suffix):
    allow_issues_of(source)
    out = tmp_path / "out" / f"{source.stem}{suffix}"
    out.parent.mkdir()
    result = convert(str(source), "-o", str(out), *(["--fps", fps] if fps else []))
    assert result.exit_code == 0, result.output
    before, after = _json(source), _json(out)
    for key in PASS_THROUGH:
        assert after.get(key) == before.get(key), key
    assert _nodes_without_trs(after) == _nodes_without_trs(before)
    assert _resolved(out) == _resolved_source(source)
    assert len(after.get("images", [])) == len(before.get("images", []))
    assert after["asset"]["generator"].startswith("quatconv ")
    assert [a.get("name") for a in after["animations"]] == [a.get("name") for a in before["animations"]]


@pytest.mark.parametrize("source", CASES)
def test_resampled_output_follows_the_input_curve(tmp_path, allow_issues_of, source):
    """Each output key equals the input evaluated at that time with the spec's formulas."""
    allow_issues_of(source)
    out = tmp_path / "r.glb"
    assert convert(str(source), "-o", str(out), "--fps", "30").exit_code == 0
    inputs = _source_animations(source)
    outputs = gltf_readback.animations_by_index(out)
    assert len(outputs) == len(inputs)
    for before, after in zip(inputs, outputs, strict=True):
        assert before.keys() == after.keys()
        for key, (times, values, interpolation) in before.items():
            out_times, out_values, out_interpolation = after[key]
            assert out_interpolation == ("STEP" if interpolation == "STEP" else "LINEAR")
            assert out_times[0] == times[0] and out_times[-1] == times[-1]
            path = key[1]
            src = values
            if path == "weights":  # SCALAR accessors: key by key, one weight per morph target
                width = values.size // (len(times) * (3 if interpolation == "CUBICSPLINE" else 1))
                src = values.reshape(-1, width)
                out_values = out_values.reshape(len(out_times), width)
            if path == "rotation" and interpolation != "CUBICSPLINE":
                src = src / np.linalg.norm(src, axis=1, keepdims=True)  # glTF rotations are unit
            expected = spec_eval.evaluate_many(times, src, interpolation, path, out_times)
            if path == "rotation":
                assert _max_angle_deg(expected, out_values) < 1e-4
            else:
                scale = max(1.0, float(np.abs(expected).max()))
                assert np.abs(out_values - expected).max() <= 1e-6 * scale


def test_csv_to_glb_to_glb_keeps_the_keys(tmp_path):
    first = tmp_path / "arm.glb"
    assert convert(str(FIXTURES / "arm_quat.csv"), "-o", str(first)).exit_code == 0
    second = tmp_path / "again.glb"
    assert convert(str(first), "-o", str(second)).exit_code == 0
    a, b = gltf_readback.animations(first), gltf_readback.animations(second)
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].keys() == b[name].keys()
        for key in a[name]:
            np.testing.assert_array_equal(a[name][key][0], b[name][key][0])
            np.testing.assert_allclose(a[name][key][1], b[name][key][1], atol=1e-7)


def test_glb_to_gltf_to_glb_keeps_meshes_materials_names_and_extras(tmp_path, allow_issues_of):
    source = REAL / "blender_io" / "01_morphed_cube" / "01_morphed_cube.gltf"
    allow_issues_of(source)
    glb = tmp_path / "a.glb"
    gltf = tmp_path / "b" / "b.gltf"
    gltf.parent.mkdir()
    back = tmp_path / "c.glb"
    assert convert(str(source), "-o", str(glb)).exit_code == 0
    assert convert(str(glb), "-o", str(gltf)).exit_code == 0
    assert (gltf.parent / "b.bin").exists()
    assert convert(str(gltf), "-o", str(back)).exit_code == 0
    for key in ("materials", "extras", "scenes"):
        assert _json(back).get(key) == _json(source).get(key)
    assert _nodes_without_trs(_json(back)) == _nodes_without_trs(_json(source))
    assert _resolved_meshes(back) == _resolved_meshes(source)


def test_gltf_with_images_to_another_folder_carries_them(tmp_path, allow_issues_of):
    source = REAL / "assimp" / "MorphStressTest" / "MorphStressTest.gltf"
    allow_issues_of(source)
    out = tmp_path / "elsewhere" / "stress.gltf"
    out.parent.mkdir()
    assert convert(str(source), "-o", str(out), "--fps", "10").exit_code == 0
    source_images = _json(source)["images"]
    for image, original in zip(_json(out)["images"], source_images, strict=True):
        # Copied under the output's stem, so another output in the same folder cannot take the name.
        assert image["uri"].startswith("stress.") and image["uri"] != original["uri"]
        assert (out.parent / image["uri"]).read_bytes() == (source.parent / original["uri"]).read_bytes()
    glb = tmp_path / "stress.glb"
    assert convert(str(source), "-o", str(glb)).exit_code == 0
    images = _json(glb)["images"]
    assert all(
        "uri" not in image and "bufferView" in image and image["mimeType"] == "image/png" for image in images
    )


@pytest.mark.slow
def test_animation_pointer_channels_pass_through(tmp_path, allow_issues_of):
    source = REAL / "blender_io" / "24_animation_pointer" / "24_animation_pointer.gltf"
    allow_issues_of(source)
    out = tmp_path / "p.glb"
    assert convert(str(source), "-o", str(out), "--fps", "30").exit_code == 0
    before, after = _json(source)["animations"][0], _json(out)["animations"][0]
    assert [c["target"] for c in after["channels"]] == [c["target"] for c in before["channels"]]
    src_doc, out_doc = gltf_readback.document(source), gltf_readback.document(out)
    for c_before, c_after in zip(before["channels"], after["channels"], strict=True):
        s_before, s_after = before["samplers"][c_before["sampler"]], after["samplers"][c_after["sampler"]]
        for key in ("input", "output"):
            np.testing.assert_array_equal(
                gltf_readback.accessor(src_doc, s_before[key]), gltf_readback.accessor(out_doc, s_after[key])
            )


def test_animation_option_converts_only_the_named_ones(tmp_path, allow_issues_of):
    source = REAL / "khronos" / "BoxAnimated.gltf"
    allow_issues_of(source)
    whole = _json(source)
    name = "only"
    # BoxAnimated's animations are unnamed ("animation0", "animation1" to quatconv).
    out = tmp_path / f"{name}.glb"
    assert convert(str(source), "-o", str(out), "--fps", "10", "--animation", "animation1").exit_code == 0
    before, after = gltf_readback.animations_by_index(source), gltf_readback.animations_by_index(out)
    key0 = next(iter(before[0]))
    np.testing.assert_array_equal(after[0][key0][0], before[0][key0][0])  # untouched: the original keys
    key1 = next(iter(before[1]))
    assert len(after[1][key1][0]) > len(before[1][key1][0])  # resampled at 10 fps
    assert len(_json(out)["animations"]) == len(whole["animations"])
    wrong = convert(str(source), "-o", str(tmp_path / "x.glb"), "--animation", "Walk")
    assert wrong.exit_code == 2 and "animation0, animation1" in wrong.stderr


def test_csv_options_with_gltf_input_are_a_usage_error(tmp_path):
    result = convert(
        str(REAL / "khronos" / "BoxAnimated.gltf"), "-o", str(tmp_path / "x.glb"), "--euler", "XYZ"
    )
    assert result.exit_code == 2 and "--euler" in result.stderr
    assert not (tmp_path / "x.glb").exists()


def test_a_static_model_converts_to_itself_with_a_note(tmp_path, allow_issues_of):
    source = REAL / "assimp" / "simple_skin" / "quad_skin.glb"
    allow_issues_of(source)
    result = convert(str(source), "-o", str(tmp_path / "q.glb"), "--fps", "30")
    assert result.exit_code == 0, result.output
    assert "no animations; it is written with none [I-NO-ANIMATIONS]" in result.stderr
    before, after = _json(source), _json(tmp_path / "q.glb")
    for key in ("nodes", "meshes", "skins", "materials", "scenes"):
        assert after.get(key) == before.get(key), key
    assert _resolved_meshes(tmp_path / "q.glb") == _resolved_meshes(source)
    # A batch over a folder of assets treats it as converted; --error-on makes it fatal.
    fatal = convert(str(source), "-o", str(tmp_path / "r.glb"), "--error-on", "I-NO-ANIMATIONS")
    assert fatal.exit_code == 3 and not (tmp_path / "r.glb").exists()
    to_csv = convert(str(source), "-o", str(tmp_path / "q.csv"))
    assert to_csv.exit_code == 3 and "no animations to export to CSV" in to_csv.stderr
    assert not (tmp_path / "q.csv").exists()


# --- rotation storage ------------------------------------------------------------------------------------


@pytest.mark.parametrize(("storage", "component", "scale"), [("short", 5122, 32767), ("byte", 5120, 127)])
def test_rotation_storage_as_normalized_integers(tmp_path, storage, component, scale):
    out = tmp_path / f"{storage}.glb"
    result = convert(
        str(FIXTURES / "tumble_matrix.csv"), "-o", str(out), "--fps", "30", "--rotation-storage", storage
    )
    assert result.exit_code == 0, result.output
    assert "rotations quantized, worst error" in result.stderr
    doc = _json(out)
    sampler = doc["animations"][0]["samplers"][0]
    accessor = doc["accessors"][sampler["output"]]
    assert accessor["componentType"] == component and accessor["normalized"] is True
    raw = gltf_readback.load(out)
    data = raw.binary_blob()
    view = doc["bufferViews"][accessor["bufferView"]]
    codes = np.frombuffer(data, dtype="<i2" if storage == "short" else "<i1", count=accessor["count"] * 4,
                          offset=view["byteOffset"]).reshape(-1, 4)  # fmt: skip
    assert codes.min() >= -scale, "never -32768 or -128"
    decoded = codes / scale
    assert (np.einsum("ij,ij->i", decoded[1:], decoded[:-1]) >= 0).all()
    worst = float(result.stderr.split("worst error ")[1].split(" deg")[0])
    assert 0 < worst < (0.01 if storage == "short" else 1.0)


def test_rotation_storage_refuses_cubicspline_without_resampling(tmp_path, allow_issues_of):
    source = REAL / "blender_io" / "01_cs_rotate" / "01_cs_rotate.gltf"
    result = convert(str(source), "-o", str(tmp_path / "x.glb"), "--rotation-storage", "short")
    assert result.exit_code == 2 and "CUBICSPLINE" in result.stderr
    allow_issues_of(source)
    ok = convert(str(source), "-o", str(tmp_path / "y.glb"), "--rotation-storage", "short", "--fps", "30")
    assert ok.exit_code == 0, ok.output


# --- attaching a CSV clip to a model ---------------------------------------------------------------------


def _csv(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "walk.csv"
    path.write_text(text)
    return path


def test_attach_targets_nodes_by_name_and_decomposes_a_matrix(tmp_path, rigged_model, allow_issues_of):
    allow_issues_of(rigged_model)
    csv_path = _csv(
        tmp_path, "time,node,qx,qy,qz,qw\n0,Root,0,0,0,1\n1,Root,0,0,1,0\n0,hand,0,0,0,1\n1,hand,1,0,0,0\n"
    )
    out = tmp_path / "out.glb"
    result = convert(str(csv_path), "--model", str(rigged_model), "-o", str(out), "--node-map", "hand=Bone2")
    assert result.exit_code == 0, result.output
    doc = _json(out)
    assert [a["name"] for a in doc["animations"]] == ["Wave", "walk"]
    walk = doc["animations"][1]
    assert sorted(c["target"]["node"] for c in walk["channels"]) == [0, 3]
    root = doc["nodes"][0]
    source_root = json.loads(rigged_model.read_text())["nodes"][0]
    assert "matrix" not in root and {"translation", "rotation", "scale"} <= root.keys()
    m = np.array(source_root["matrix"]).reshape(4, 4).T
    from scipy.spatial.transform import Rotation

    rebuilt = np.eye(4)
    rebuilt[:3, :3] = Rotation.from_quat(root["rotation"]).as_matrix() * root["scale"]
    rebuilt[:3, 3] = root["translation"]
    np.testing.assert_allclose(rebuilt, m, atol=1e-6)
    assert _resolved_skins(out) == _resolved_skins(rigged_model)


def test_attach_replaces_an_animation_of_the_same_name_unless_append(tmp_path, rigged_model, allow_issues_of):
    allow_issues_of(rigged_model)
    csv_path = _csv(tmp_path, "time,node,qx,qy,qz,qw\n0,Bone1,0,0,0,1\n1,Bone1,0,0,1,0\n")
    replaced = tmp_path / "replaced.glb"
    assert (
        convert(str(csv_path), "--model", str(rigged_model), "-o", str(replaced), "--name", "Wave").exit_code
        == 0
    )
    animations = _json(replaced)["animations"]
    assert [a["name"] for a in animations] == ["Wave"] and len(animations[0]["channels"]) == 1
    appended = tmp_path / "appended.glb"
    result = convert(
        str(csv_path), "--model", str(rigged_model), "-o", str(appended), "--name", "Wave", "--append"
    )
    assert result.exit_code == 0, result.output
    assert [a["name"] for a in _json(appended)["animations"]] == ["Wave", "Wave.2"]


def test_attach_missing_or_ambiguous_node_names(tmp_path, rigged_model):
    csv_path = _csv(tmp_path, "time,node,qx,qy,qz,qw\n0,Spine,0,0,0,1\n")
    result = convert(str(csv_path), "--model", str(rigged_model), "-o", str(tmp_path / "x.glb"))
    assert result.exit_code == 3
    assert "no node named 'Spine'" in result.stderr and "Armature, Bone1, Bone2, Mesh, Root" in result.stderr
    doc = json.loads(rigged_model.read_text())
    doc["nodes"][4]["name"] = "Bone1"
    twin = rigged_model.with_name("twin.gltf")
    twin.write_text(json.dumps(doc))
    ambiguous = convert(
        str(_csv(tmp_path, "time,node,qx,qy,qz,qw\n0,Bone1,0,0,0,1\n")),
        "--model",
        str(twin),
        "-o",
        str(tmp_path / "y.glb"),
    )
    assert ambiguous.exit_code == 3 and "2 nodes are named 'Bone1'" in ambiguous.stderr
    assert not (tmp_path / "x.glb").exists() and not (tmp_path / "y.glb").exists()


@pytest.mark.no_validate  # the sheared model is invalid on purpose
def test_attach_refuses_a_sheared_matrix_naming_the_node(tmp_path, rigged_model):
    doc = json.loads(rigged_model.read_text())
    doc["nodes"][0]["matrix"] = [1, 0, 0, 0, 0.5, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    sheared = rigged_model.with_name("sheared.gltf")
    sheared.write_text(json.dumps(doc))
    csv_path = _csv(tmp_path, "time,node,qx,qy,qz,qw\n0,Root,0,0,0,1\n")
    result = convert(str(csv_path), "--model", str(sheared), "-o", str(tmp_path / "x.glb"))
    assert result.exit_code == 3 and "/nodes/0" in result.stderr and "shear" in result.stderr
    assert not (tmp_path / "x.glb").exists()


def test_model_with_external_buffers_and_images_attaches(tmp_path, allow_issues_of):
    folder = tmp_path / "model"
    shutil.copytree(REAL / "assimp" / "MorphStressTest", folder)
    model = folder / "MorphStressTest.gltf"
    allow_issues_of(model)
    names = [n.get("name") for n in _json(model)["nodes"]]
    node = next(n for n in names if n)
    csv_path = _csv(tmp_path, f"time,node,qx,qy,qz,qw\n0,{node},0,0,0,1\n1,{node},0,1,0,0\n")
    out = tmp_path / "attached.glb"
    result = convert(str(csv_path), "--model", str(model), "-o", str(out), "--fps", "10")
    assert result.exit_code == 0, result.output
    assert len(_json(out)["animations"]) == len(_json(model)["animations"]) + 1


def test_options_for_csv_are_refused_with_gltf_input(tmp_path):
    source = str(REAL / "khronos" / "BoxAnimated.gltf")
    for option in (
        ["--loop"],
        ["--interpolation", "step"],
        ["--name", "X"],
        ["--sort"],
        ["--max-step", "30"],
        # Given with the default value is still given: refused the same way, not silently accepted.
        ["--max-step", "90"],
        ["--interpolation", "linear"],
        ["--time-unit", "s"],
        ["--unwrap", "auto"],
        ["--mesh", "triad"],
        ["--duplicates", "error"],
    ):
        result = convert(source, "-o", str(tmp_path / "x.glb"), *option)
        assert result.exit_code == 2, option
        assert f"{option[0]} applies to CSV input; this input is glTF" in result.stderr, option
    result = convert(source, "-o", str(tmp_path / "x.glb"), "--max-step", "90", "--sort")
    assert result.exit_code == 2 and "--sort, --max-step apply to CSV input" in result.stderr
    assert not (tmp_path / "x.glb").exists()


@pytest.mark.no_validate  # the input is broken on purpose
def test_broken_reference_outside_the_animations_is_a_data_error(tmp_path):
    doc = json.loads((REAL / "khronos" / "BoxAnimated.gltf").read_text())
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99
    broken = tmp_path / "broken.gltf"
    broken.write_text(json.dumps(doc))
    result = convert(str(broken), "-o", str(tmp_path / "out.glb"), "--fps", "10")
    assert result.exit_code == 3 and "Traceback" not in result.output
    assert result.stderr.splitlines()[-1] == (
        f"Error: {broken}: /meshes/0/primitives/0/attributes/POSITION: refers to accessor 99, but the file has "
        f"{len(doc['accessors'])}"
    )
    assert not (tmp_path / "out.glb").exists()


def test_stray_buffer_view_keys_are_data_not_references(tmp_path, allow_issues_of):
    # Found by fuzzing: a "bufferView" key where no spec puts one (a scene, extras) kept the view it
    # named alive after its accessor was replaced, and the output gained UNUSED_OBJECT infos.
    made = tmp_path / "made.gltf"
    assert convert(str(FIXTURES / "arm_quat.csv"), "-o", str(made), "--embed").exit_code == 0
    doc = json.loads(made.read_text())
    output_view = doc["accessors"][doc["animations"][0]["samplers"][0]["output"]]["bufferView"]
    doc["scenes"][0]["bufferView"] = output_view
    doc["scenes"][0]["extras"] = {"bufferView": output_view}
    source = tmp_path / "stray.gltf"
    source.write_text(json.dumps(doc))
    allow_issues_of(source)
    out = tmp_path / "out.glb"
    assert convert(str(source), "-o", str(out), "--fps", "10").exit_code == 0
    written = _json(out)
    assert written["scenes"][0]["extras"] == {"bufferView": output_view}  # passed through as it was
    views_used = {a["bufferView"] for a in written["accessors"]}
    assert views_used == set(range(len(written["bufferViews"])))
