"""`quatconv convert`: every representation against the scipy oracle, read back from the written file,
plus the behaviour a build pipeline depends on (stdout, exit codes, atomic writes), in process; real pipes,
exit 141 and the console script run in tests/e2e/test_convert.py."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests import gltf_readback, oracle
from tests.cli.runner import convert
from tests.paths import FIXTURES

# (fixture, extra CLI args, oracle kwargs, node names)
CASES = [
    ("door_euler.csv", ["--euler", "XYZ", "--degrees"], {"euler": "XYZ", "degrees": True}),
    ("arm_quat.csv", [], {}),
    ("imu_rotvec.csv", ["--columns", "time=timestamp"], {}),
    ("tumble_matrix.csv", [], {}),
    ("hinge_axis_angle.csv", ["--degrees"], {"degrees": True}),
]


def _rows_by_node(path: Path) -> dict[str, list[dict[str, str]]]:
    rows = oracle.read_table(path)
    groups: dict[str, list[dict[str, str]]] = {}
    for row in rows:
        groups.setdefault(row.get("node", path.stem), []).append(row)
    return groups


def _time(row: dict[str, str]) -> float:
    return float(row.get("time", row.get("timestamp")))


@pytest.mark.parametrize("fps", [None, 30.0, 29.97])
@pytest.mark.parametrize(("fixture", "args", "oracle_kw"), CASES, ids=[c[0] for c in CASES])
def test_conversion_matches_scipy_slerp_oracle(tmp_path, fixture, args, oracle_kw, fps):
    out = tmp_path / "out.glb"
    extra = ["--fps", str(fps)] if fps else []
    result = convert(str(FIXTURES / fixture), "-o", str(out), *args, *extra)
    assert result.exit_code == 0, result.output
    animation = gltf_readback.animations(out)[Path(fixture).stem]
    groups = _rows_by_node(FIXTURES / fixture)
    assert [node for node, path in animation if path == "rotation"] == list(groups)
    for node, rows in groups.items():
        key_times = np.array([_time(r) for r in rows])
        times, values, interpolation = animation[(node, "rotation")]
        assert interpolation == "LINEAR"
        if fps is None:
            np.testing.assert_array_equal(times, key_times.astype(np.float32))
        else:
            assert times[0] == np.float32(key_times[0]) and times[-1] == np.float32(key_times[-1])
            assert len(times) == pytest.approx((key_times[-1] - key_times[0]) * fps + 1, abs=2)
        expected = oracle.slerp_at(key_times, oracle.rotations(rows, **oracle_kw), times.astype(np.float64))
        # float32 storage of times and quaternions: well below 1e-4 degrees.
        assert oracle.max_angle_deg(values, expected) < 1e-4
        norms = np.linalg.norm(values, axis=1)
        assert np.abs(norms - 1).max() < 1e-6
        assert (np.einsum("ij,ij->i", values[1:], values[:-1]) >= 0).all(), "keys must be sign-continuous"


TAIT_BRYAN = [s for s in ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx") for s in (s, s.upper())]


@pytest.mark.parametrize("seq", TAIT_BRYAN)
def test_rx_ry_rz_are_angles_about_their_axes_in_every_order(tmp_path, seq):
    src = tmp_path / "e.csv"
    src.write_text("time,rz,rx,ry\n0,30,10,20\n1,-60,170,-80\n")
    out = tmp_path / "e.glb"
    # --max-step 0: only the keys themselves, no keys added for the large second step.
    assert convert(str(src), "-o", str(out), "--euler", seq, "--degrees", "--max-step", "0").exit_code == 0
    _, values, _ = gltf_readback.animations(out)["e"][("e", "rotation")]
    about = {"x": [10, 170], "y": [20, -80], "z": [30, -60]}
    expected = Rotation.from_euler(seq, np.array([about[a] for a in seq.lower()]).T, degrees=True)
    assert oracle.max_angle_deg(values, expected) < 1e-4


def test_ros_roll_pitch_yaw_equals_aerospace_yaw_pitch_roll(tmp_path):
    src = tmp_path / "rpy.csv"
    src.write_text("time,roll,pitch,yaw\n0,10,20,30\n1,-40,50,170\n")
    columns = ["--columns", "rx=roll,ry=pitch,rz=yaw", "--degrees"]
    ros, aero = tmp_path / "ros.glb", tmp_path / "aero.glb"
    assert convert(str(src), "-o", str(ros), "--euler", "xyz", *columns).exit_code == 0
    assert convert(str(src), "-o", str(aero), "--euler", "ZYX", *columns).exit_code == 0
    _, a, _ = gltf_readback.animations(ros)["rpy"][("rpy", "rotation")]
    _, b, _ = gltf_readback.animations(aero)["rpy"][("rpy", "rotation")]
    np.testing.assert_allclose(a, b, atol=1e-7)


@pytest.mark.parametrize("seq", ["zxz", "ZXZ", "yzy", "XYX"])
def test_proper_euler_takes_e1_e2_e3_and_refuses_rx_ry_rz(tmp_path, seq):
    src = tmp_path / "p.csv"
    src.write_text("time,e1,e2,e3\n0,10,20,30\n1,100,-50,-170\n")
    out = tmp_path / "p.glb"
    assert convert(str(src), "-o", str(out), "--euler", seq, "--degrees", "--max-step", "0").exit_code == 0
    _, values, _ = gltf_readback.animations(out)["p"][("p", "rotation")]
    expected = Rotation.from_euler(seq, [[10, 20, 30], [100, -50, -170]], degrees=True)
    assert oracle.max_angle_deg(values, expected) < 1e-4
    ambiguous = tmp_path / "a.csv"
    ambiguous.write_text("time,rx,ry,rz\n0,10,20,30\n")
    refused = convert(str(ambiguous), "-o", str(tmp_path / "a.glb"), "--euler", seq, "--degrees")
    assert refused.exit_code == 2 and "e1, e2, e3" in refused.stderr
    assert not (tmp_path / "a.glb").exists()


def test_translation_and_scale_channels_hold_the_csv_values(tmp_path):
    out = tmp_path / "arm.gltf"
    assert convert(str(FIXTURES / "arm_quat.csv"), "-o", str(out)).exit_code == 0
    anim = gltf_readback.animations(out)["arm_quat"]
    groups = _rows_by_node(FIXTURES / "arm_quat.csv")
    for node, rows in groups.items():
        _, values, _ = anim[(node, "translation")]
        expected = np.array([[float(r[c]) for c in ("tx", "ty", "tz")] for r in rows])
        np.testing.assert_allclose(values, expected, atol=1e-6)
    doc = gltf_readback.load(out)
    # Rotation and translation of a node share one time accessor.
    inputs = {s.input for s in doc.animations[0].samplers}
    assert len(inputs) == 1
    out2 = tmp_path / "hinge.glb"
    assert convert(str(FIXTURES / "hinge_axis_angle.csv"), "-o", str(out2), "--degrees").exit_code == 0
    _times, values, _ = gltf_readback.animations(out2)["hinge_axis_angle"][("hinge_axis_angle", "scale")]
    rows = oracle.read_table(FIXTURES / "hinge_axis_angle.csv")
    np.testing.assert_allclose(values[:, 0], [float(r["sx"]) for r in rows], atol=1e-6)


def test_step_interpolation_holds_key_values(tmp_path):
    out = tmp_path / "door.glb"
    result = convert(
        str(FIXTURES / "door_euler.csv"),
        "-o",
        str(out),
        "--euler",
        "XYZ",
        "--degrees",
        "--interpolation",
        "step",
    )
    assert result.exit_code == 0, result.output
    times, _values, interpolation = gltf_readback.animations(out)["door_euler"][("door_euler", "rotation")]
    assert interpolation == "STEP"
    assert len(times) == 5


def test_file_output_leaves_stdout_empty_and_quiet_silences_stderr(tmp_path):
    out = tmp_path / "door.glb"
    args = [str(FIXTURES / "door_euler.csv"), "-o", str(out), "--euler", "XYZ", "--degrees"]
    loud = convert(*args)
    assert loud.exit_code == 0 and loud.stdout == ""
    lines = loud.stderr.splitlines()
    assert len(lines) == 2 and "read as euler XYZ (intrinsic, degrees" in lines[0]
    assert "5 keys in -> 5 keys out" in lines[1]
    quiet = convert(*args, "-q")
    assert quiet.exit_code == 0 and quiet.stdout == "" and quiet.stderr == ""


def test_gltf_with_bin_and_embedded_buffer(tmp_path):
    src = str(FIXTURES / "tumble_matrix.csv")
    assert convert(src, "-o", str(tmp_path / "a.gltf")).exit_code == 0
    assert (tmp_path / "a.bin").exists()
    assert '"uri": "a.bin"' in (tmp_path / "a.gltf").read_text()
    embedded = tmp_path / "e" / "b.gltf"
    embedded.parent.mkdir()
    assert convert(src, "-o", str(embedded), "--embed").exit_code == 0
    assert sorted(p.name for p in embedded.parent.iterdir()) == ["b.gltf"]
    assert "data:application/octet-stream;base64," in embedded.read_text()
    misuse = convert(src, "-o", str(tmp_path / "c.glb"), "--embed")
    assert misuse.exit_code == 2 and not (tmp_path / "c.glb").exists()


def test_generator_and_single_scene(tmp_path):
    out = tmp_path / "door.glb"
    assert (
        convert(str(FIXTURES / "door_euler.csv"), "-o", str(out), "--euler", "XYZ", "--degrees").exit_code
        == 0
    )
    doc = gltf_readback.load(out)
    assert doc.asset.generator.startswith("quatconv ")
    assert len(doc.scenes) == 1 and doc.scene == 0 and doc.scenes[0].nodes == [0]
    assert doc.nodes[0].mesh == 0, "the default axis triad is on the animated node"


def test_mesh_none_and_mesh_file(tmp_path):
    src = str(FIXTURES / "door_euler.csv")
    bare = tmp_path / "bare.glb"
    assert convert(src, "-o", str(bare), "--euler", "XYZ", "--degrees", "--mesh", "none").exit_code == 0
    doc = gltf_readback.load(bare)
    assert doc.meshes == [] and doc.nodes[0].mesh is None
    obj = tmp_path / "tetra.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    with_mesh = tmp_path / "tetra.glb"
    result = convert(src, "-o", str(with_mesh), "--euler", "XYZ", "--degrees", "--mesh", str(obj))
    assert result.exit_code == 0, result.output
    doc = gltf_readback.document(with_mesh)
    positions = gltf_readback.accessor(doc, doc.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"])
    assert positions.shape == (4, 3)
    missing = convert(src, "-o", str(tmp_path / "x.glb"), "--euler", "XYZ", "--degrees", "--mesh", "nope.stl")
    assert missing.exit_code == 2 and "nope.stl" in missing.stderr
    textured = tmp_path / "uv.obj"  # texture coordinates, as most Blender exports have
    textured.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    uv = convert(src, "-o", str(tmp_path / "uv.glb"), "--euler", "XYZ", "--degrees", "--mesh", str(textured))
    assert uv.exit_code == 0, uv.output
    junk = tmp_path / "junk.stl"
    junk.write_bytes(bytes(range(84)))
    broken = convert(src, "-o", str(tmp_path / "j.glb"), "--euler", "XYZ", "--degrees", "--mesh", str(junk))
    assert (
        broken.exit_code == 3
        and broken.stderr.splitlines()[-1].startswith(f"Error: {junk}:")
        and "Traceback" not in broken.output
    )


def test_columns_and_delimiter_options(tmp_path):
    csv_path = tmp_path / "imu.csv"
    csv_path.write_text("stamp|roll|pitch|yaw\n0|0|0|0\n1|10|20|30\n".replace("|", ";"))
    out = tmp_path / "imu.glb"
    result = convert(
        str(csv_path), "-o", str(out), "--columns", "time=stamp,rx=roll,ry=pitch,rz=yaw",
        "--euler", "xyz", "--degrees", "--delimiter", "semicolon",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    _, values, _ = gltf_readback.animations(out)["imu"][("imu", "rotation")]
    expected = Rotation.from_euler("xyz", [[0, 0, 0], [10, 20, 30]], degrees=True)
    assert oracle.max_angle_deg(values, expected) < 1e-4


def test_lone_cr_line_ends_read(tmp_path):
    src = tmp_path / "mac.csv"
    src.write_bytes(b"time,qx,qy,qz,qw\r0,0,0,0,1\r1,0,0,1,0\r")
    result = convert(str(src), "-o", str(tmp_path / "mac.glb"))
    assert result.exit_code == 0, result.output
    assert "2 keys in" in result.stderr


def test_rotation_vectors_in_degrees_by_mistake_warn(tmp_path):
    src = tmp_path / "rv.csv"
    src.write_text("time,rvx,rvy,rvz\n0,0,0,0\n1,0,0,90\n")
    result = convert(str(src), "-o", str(tmp_path / "rv.glb"))
    assert result.exit_code == 0 and "W-RADIANS-LOOK-LIKE-DEGREES" in result.stderr
    quiet = convert(str(src), "-o", str(tmp_path / "rv2.glb"), "--degrees")
    assert "W-RADIANS" not in quiet.stderr


def test_options_that_do_nothing_for_the_input_warn(tmp_path):
    result = convert(
        str(FIXTURES / "arm_quat.csv"), "-o", str(tmp_path / "a.glb"), "--euler", "XYZ", "--degrees"
    )
    assert result.exit_code == 0
    assert "--euler and --degrees/--radians have no effect on quat input [W-OPTION-IGNORED]" in result.stderr


def test_radians_column_with_degree_values_warns(tmp_path):
    csv_path = tmp_path / "deg.csv"
    csv_path.write_text("time,rx,ry,rz\n0,0,0,0\n1,0,45,90\n")
    result = convert(str(csv_path), "-o", str(tmp_path / "deg.glb"), "--euler", "XYZ", "--radians")
    assert result.exit_code == 0
    assert "column 'ry'" in result.stderr and "--degrees" in result.stderr
    assert "W-RADIANS-LOOK-LIKE-DEGREES" in result.stderr


def test_node_and_name_options(tmp_path):
    out = tmp_path / "x.glb"
    args = [str(FIXTURES / "door_euler.csv"), "-o", str(out), "--euler", "XYZ", "--degrees"]
    assert convert(*args, "--node", "Door", "--name", "Open").exit_code == 0
    assert list(gltf_readback.animations(out)["Open"]) == [("Door", "rotation")]
    clash = convert(str(FIXTURES / "arm_quat.csv"), "-o", str(out), "--node", "X")
    assert clash.exit_code == 2 and "node column" in clash.stderr


# --- errors: exit code, one-line message with the location, no traceback, nothing written -----------

ERROR_CASES = [
    # (id, csv bytes, extra args, exit code, expected message fragment)
    ("not-a-number", b"time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,abc,1\n", [], 3, "in.csv:3: column 'qz': 'abc' is not a number"),
    ("time-not-increasing", b"time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,0,1\n1,0,0,0,1\n", [], 3, "in.csv:4: column 'time': time 1 repeats the time of an earlier row: times must strictly increase; remove one, or pass --duplicates first|last|mean (line 3)"),
    ("time-decreasing-multinode", b"time,node,qx,qy,qz,qw\n0,a,0,0,0,1\n0,b,0,0,0,1\n2,a,0,0,0,1\n1,a,0,0,0,1\n", [], 3, "in.csv:5: column 'time': time 1 comes after 2 in the previous row of the same node: rows must be in time order; sort them, or pass --sort (line 4)"),
    ("nan", b"time,qx,qy,qz,qw\n0,0,0,nan,1\n", [], 3, "in.csv:2: column 'qz': 'nan' is not a finite number"),
    ("inf", b"time,rx,ry,rz\n0,0,inf,0\n", ["--euler", "XYZ", "--degrees"], 3, "in.csv:2: column 'ry': 'inf' is not a finite number"),
    ("empty-cell", b"time,qx,qy,qz,qw\n0,0,0,,1\n", [], 3, "in.csv:2: column 'qz': empty cell"),
    ("short-row", b"time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0\n", [], 3, "in.csv:3: short row: expected 5 cells"),
    ("long-row", b"time,qx,qy,qz,qw\n0,0,0,0,1,7\n", [], 3, "in.csv:2: long row"),
    ("zero-quaternion", b"time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,0,0\n", [], 3, "in.csv:3: quaternion has zero length"),
    ("zero-axis", b"time,ax,ay,az,angle\n0,0,0,1,0\n1,0,0,0,30\n", ["--degrees"], 3, "in.csv:3: axis is zero but the angle is not"),
    ("reflection", b"time,m00,m01,m02,m10,m11,m12,m20,m21,m22\n0,1,0,0,0,1,0,0,0,1\n1,-1,0,0,0,1,0,0,0,1\n", [], 3, "in.csv:3: matrix has determinant -1 < 0: a reflection"),
    ("scaled-matrix", b"time,m00,m01,m02,m10,m11,m12,m20,m21,m22\n0,2,0,0,0,2,0,0,0,2\n", [], 3, "in.csv:2: matrix is not orthonormal"),
    ("degenerate-matrix", b"time,m00,m01,m02,m10,m11,m12,m20,m21,m22\n0,1,0,0,0,1,0,0,0,0\n", [], 3, "in.csv:2: matrix is degenerate"),
    ("two-representations", b"time,qx,qy,qz,qw,rvx,rvy,rvz\n0,0,0,0,1,0,0,0\n", [], 3, "in.csv:1: the header holds more than one rotation representation"),
    ("no-representation", b"time,a,b\n0,1,2\n", [], 3, "in.csv:1: no rotation columns found"),
    ("incomplete-representation", b"time,qx,qy,qw\n0,0,0,1\n", [], 3, "in.csv:1: quat columns are incomplete: missing qz"),
    ("no-time", b"qx,qy,qz,qw\n0,0,0,1\n", [], 3, "in.csv:1: no time column"),
    ("negative-time", b"time,qx,qy,qz,qw\n-1,0,0,0,1\n", ["--time-offset", "none"], 3, "in.csv:2: column 'time': time -1 s is negative"),
    ("empty-file", b"", [], 3, "in.csv: empty file"),
    ("header-only", b"time,qx,qy,qz,qw\n", [], 3, "in.csv:1: no keyframe rows"),
    ("utf16", "time,qx,qy,qz,qw\n0,0,0,0,1\n".encode("utf-16"), [], 3, "in.csv:1: the file is UTF-16"),
    ("latin1", "time,node,qx,qy,qz,qw\n0,caf\xe9,0,0,0,1\n".encode("latin-1"), [], 3, "in.csv:2: not valid UTF-8"),
    ("decimal-comma", b"time;qx;qy;qz;qw\n0;0;0;0,5;1\n", [], 3, "decimal comma"),
    ("float32-time-collision", b"time,qx,qy,qz,qw\n1000.00001,0,0,0,1\n1000.00002,0,0,1,0\n", ["--time-offset", "none"], 3, "in.csv:3: time 1000.00002 and line 2's 1000.00001 are the same in float32"),
    ("missing-euler", b"time,rx,ry,rz\n0,0,0,0\n", ["--degrees"], 2, "need their order: pass --euler SEQ"),
    ("missing-unit", b"time,rx,ry,rz\n0,0,0,0\n", ["--euler", "XYZ"], 2, "need a unit: pass --degrees or --radians"),
    ("unknown-euler", b"time,rx,ry,rz\n0,0,0,0\n", ["--euler", "XYW", "--degrees"], 2, "'XYW' is not an Euler sequence"),
    ("mixed-case-euler", b"time,rx,ry,rz\n0,0,0,0\n", ["--euler", "XyZ", "--degrees"], 2, "is not an Euler sequence"),
    ("repeated-axis-euler", b"time,rx,ry,rz\n0,0,0,0\n", ["--euler", "xxy", "--degrees"], 2, "consecutive axes must differ"),
    ("unknown-column-name", b"time,qx,qy,qz,qw\n0,0,0,0,1\n", ["--columns", "tim=time"], 2, "'tim' is not a column name"),
    ("huge-time", b"time,qx,qy,qz,qw\n0,0,0,0,1\n1e39,0,0,1,0\n", [], 3, "in.csv:3: time 1e+39 s is too large for glTF's float32 times"),
    ("underscore-number", b"time,qx,qy,qz,qw\n0,0,0,0,1_0\n", [], 3, "in.csv:2: column 'qw': '1_0' is not a number"),
    ("fps-too-many-keys", b"time,qx,qy,qz,qw\n0,0,0,0,1\n100000000,0,0,1,0\n", ["--fps", "100", "--time-unit", "s"], 3, "would make up to 1e+10 keys"),
    ("two-names-one-header", b"time,a,b,c\n0,0,0,0\n", ["--columns", "rx=a,ry=a,rz=c"], 2, "rx and ry both map to the column 'a'"),
    ("name-given-twice", b"time,a,b,c\n0,0,0,0\n", ["--columns", "rx=a,rx=b"], 2, "rx is given twice"),
    ("empty-node-option", b"time,qx,qy,qz,qw\n0,0,0,0,1\n", ["--node", ""], 2, "must not be empty"),
    ("mapped-header-missing", b"time,qx,qy,qz,qw\n0,0,0,0,1\n", ["--columns", "time=stamp"], 3, "in.csv:1: --columns maps time to 'stamp'"),
]  # fmt: skip


_PREVIOUS: list[bytes] = []


def _previous_build_output() -> bytes:
    """A real GLB from an earlier good run, as a build folder would hold."""
    if not _PREVIOUS:
        result = convert(str(FIXTURES / "door_euler.csv"), "-o", "-", "--euler", "XYZ", "--degrees")
        assert result.exit_code == 0, result.stderr
        _PREVIOUS.append(result.stdout_bytes)
    return _PREVIOUS[0]


@pytest.mark.parametrize(
    ("csv_bytes", "args", "code", "fragment"), [c[1:] for c in ERROR_CASES], ids=[c[0] for c in ERROR_CASES]
)
def test_errors_exit_code_message_and_nothing_written(tmp_path, monkeypatch, csv_bytes, args, code, fragment):
    src = tmp_path / "in.csv"
    src.write_bytes(csv_bytes)
    monkeypatch.chdir(tmp_path)
    fresh = convert("in.csv", "-o", "fresh.glb", *args)
    assert fresh.exit_code == code, fresh.output
    assert fragment in fresh.stderr, fresh.stderr
    assert "Traceback" not in fresh.output
    assert fresh.stdout == ""
    error_lines = [line for line in fresh.stderr.splitlines() if line.startswith("Error:")]
    assert len(error_lines) == 1, fresh.stderr
    assert not (tmp_path / "fresh.glb").exists()
    existing = tmp_path / "existing.glb"
    previous = _previous_build_output()
    existing.write_bytes(previous)
    again = convert("in.csv", "-o", "existing.glb", *args)
    assert again.exit_code == code
    assert existing.read_bytes() == previous
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing.glb", "in.csv"], "no temporary files left"


def test_usage_errors_before_reading(tmp_path):
    src = str(FIXTURES / "door_euler.csv")
    bad_ext = convert(src, "-o", str(tmp_path / "out.obj"), "--euler", "XYZ", "--degrees")
    assert bad_ext.exit_code == 2 and "must end in .glb, .gltf, .csv or .bvh" in bad_ext.stderr
    missing = convert(str(tmp_path / "nope.csv"), "-o", str(tmp_path / "o.glb"))
    assert missing.exit_code == 2 and "does not exist" in missing.stderr
    bad_fps = convert(src, "-o", str(tmp_path / "o.glb"), "--euler", "XYZ", "--degrees", "--fps", "0")
    assert bad_fps.exit_code == 2
    assert list(tmp_path.iterdir()) == []
