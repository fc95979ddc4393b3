"""`quatconv convert` on OptiTrack Motive CSV exports and wide CSVs of several bodies (tests/data/formats,
sources in its SOURCES.md): one command each, no reshaping; every output read back and checked against
an independent reading of the same file (tests/oracle.py: the csv module and scipy) at every source key,
rotations within 1e-4 degrees, positions within 1e-6 m.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests import gltf_readback, oracle
from tests.cli.runner import convert, invoke

FORMATS = Path(__file__).resolve().parents[1] / "data" / "formats"
BODIES = ("Wand", "Helmet")


def _channels(out: Path) -> dict:
    (channels,) = gltf_readback.animations(out).values()
    return channels


def _expected_rotations(name: str, rotation: np.ndarray) -> Rotation:
    if name == "motive_quaternion.csv":
        return Rotation.from_quat(rotation)  # X Y Z W as written; scipy normalizes
    return Rotation.from_euler("XYZ", rotation, degrees=True)  # Rotation Type XYZ: relative, intrinsic


def oracle_keys(name: str, times: np.ndarray, rotation: np.ndarray, position: np.ndarray, policy: str):
    """The keys an --on-invalid policy should leave, from the valid rows: those rows (drop); at every
    time the previous valid row (hold); or between the valid neighbours (interpolate: scipy's slerp of
    quaternions, Euler angles interpolated as angles, positions linearly)."""
    valid = ~np.isnan(rotation).any(axis=1) & ~np.isnan(position).any(axis=1)
    assert 0 < valid.sum() < times.size  # the fixture has an occluded stretch for each body
    known = times[valid]
    positions = position[valid] / 1000  # Length Units Millimeters
    if policy == "drop":
        return known, _expected_rotations(name, rotation[valid]), positions
    if policy == "hold":
        before = np.maximum(np.searchsorted(known, times, side="right") - 1, 0)
        return times, _expected_rotations(name, rotation[valid][before]), positions[before]
    filled = np.stack([np.interp(times, known, positions[:, c]) for c in range(3)], axis=-1)
    if name == "motive_quaternion.csv":
        return times, oracle.slerp_at(known, _expected_rotations(name, rotation[valid]), times), filled
    angles = np.stack([np.interp(times, known, rotation[valid][:, c]) for c in range(3)], axis=-1)
    return times, _expected_rotations(name, angles), filled


def assert_bodies_as_read(channels: dict, name: str, times: np.ndarray, bodies: dict, policy: str) -> None:
    """Each body's written rotation and translation keys are the oracle's reading of the export under
    the --on-invalid policy: times within 1e-6 s, rotations within 1e-4 degrees, positions within 1e-6 m."""
    for body in BODIES:
        key_times, rotations, positions = oracle_keys(
            name, times, bodies[body]["rotation"], bodies[body]["position"], policy
        )
        written_times, keys, _ = channels[(body, "rotation")]
        np.testing.assert_allclose(written_times, key_times, atol=1e-6)
        assert oracle.max_angle_deg(keys, rotations) < 1e-4
        np.testing.assert_allclose(channels[(body, "translation")][0], key_times, atol=1e-6)
        np.testing.assert_allclose(channels[(body, "translation")][1], positions, atol=1e-6)


@pytest.mark.parametrize("policy", ["drop", "hold", "interpolate"])
@pytest.mark.parametrize("name", ["motive_quaternion.csv", "motive_euler_xyz.csv"])
def test_a_motive_export_converts_in_one_command_and_matches_scipy(tmp_path, name, policy):
    src = shutil.copy(FORMATS / name, tmp_path / name)
    out = tmp_path / "take.glb"
    result = convert(src, "-o", out, "--on-invalid", policy)
    assert result.exit_code == 0, result.output
    preamble, times, bodies = oracle.read_motive(FORMATS / name)
    assert preamble["Length Units"] == "Millimeters"
    channels = _channels(out)
    assert sorted(channels) == sorted((b, path) for b in BODIES for path in ("rotation", "translation"))
    assert_bodies_as_read(channels, name, times, bodies, policy)


def test_the_read_line_names_the_format_its_units_and_what_was_dropped(tmp_path):
    src = shutil.copy(FORMATS / "motive_quaternion.csv", tmp_path / "take.csv")
    result = convert(src, "-o", tmp_path / "take.glb", "--on-invalid", "drop")
    assert result.exit_code == 0, result.output
    read_as = next(line for line in result.stderr.splitlines() if " read as " in line)
    assert (
        "read as Motive CSV export (Format Version 1.23, take 'wand_and_helmet', 120 fps, Rotation Type "
        "Quaternion, Length Units Millimeters, Coordinate Space Global)" in read_as
    )
    assert "quaternion (columns Wand:qx Wand:qy Wand:qz Wand:qw as x y z w)" in read_as
    assert "time column 'Time (Seconds)' in s (from its name)" in read_as
    assert "rigid bodies ('Wand', 'Helmet'), a node each; 2 nodes, 30 rows" in read_as
    assert "translations in mm (Length Units Millimeters) x 0.001 to metres" in read_as
    # The wand is occluded on 4 frames, the helmet on 2: each body's row of blank cells is one dropout.
    assert "6 invalid row(s) dropped (blank or invalid rotation or translation, a row per body)" in read_as
    assert (
        "take.csv: the columns of 3 Motive asset(s) that are not rigid bodies are not read (Rigid Body Marker "
        "'Wand:Marker1'; Marker 'Wand:Marker1', 'Unlabeled 2005'); each rigid body is a node [I-COLUMNS-IGNORED]"
    ) in result.stderr


def test_an_occluded_frame_without_on_invalid_is_an_error_naming_the_line_and_the_option(tmp_path):
    src = shutil.copy(FORMATS / "motive_quaternion.csv", tmp_path / "take.csv")
    result = convert(src, "-o", tmp_path / "take.glb")
    assert result.exit_code == 3
    assert (
        "take.csv:19: column 'Wand:qx': empty cell, expected a number (a dropout, such as an occluded frame? "
        "--on-invalid drop|hold|interpolate takes such rows)"
    ) in result.stderr
    assert not (tmp_path / "take.glb").exists()


def test_length_unit_given_wins_over_the_header_with_a_warning(tmp_path):
    src = shutil.copy(FORMATS / "motive_quaternion.csv", tmp_path / "take.csv")
    out = tmp_path / "take.glb"
    result = convert(src, "-o", out, "--on-invalid", "drop", "--length-unit", "m")
    assert result.exit_code == 0, result.output
    assert (
        "take.csv: --length-unit m reads the translations as m; the Motive header says Length Units "
        "Millimeters [W-FORMAT-OVERRIDDEN]"
    ) in result.stderr
    assert "translations in m (given)" in result.stderr
    _, _, bodies = oracle.read_motive(FORMATS / "motive_quaternion.csv")
    position = bodies["Wand"]["position"]
    np.testing.assert_allclose(
        _channels(out)[("Wand", "translation")][1], position[~np.isnan(position).any(axis=1)], rtol=1e-6
    )


def test_a_wide_csv_of_two_bodies_is_a_node_per_body(tmp_path):
    src = shutil.copy(FORMATS / "wide_two_bodies.csv", tmp_path / "bodies.csv")
    out = tmp_path / "bodies.glb"
    result = convert(src, "-o", out)
    assert result.exit_code == 0, result.output
    assert "bodies side by side ('Wand', 'Helmet'), a node each; 2 nodes, 30 rows" in result.stderr
    assert "translations in m (default)" in result.stderr
    rows = oracle.read_table(FORMATS / "wide_two_bodies.csv")
    times = np.array([float(r["time"]) for r in rows])
    channels = _channels(out)
    for body in BODIES:
        lower = body.lower()
        expected = Rotation.from_quat([[float(r[f"{lower}:q{a}"]) for a in "xyzw"] for r in rows])
        key_times, keys, _ = channels[(body, "rotation")]
        np.testing.assert_allclose(key_times, times, atol=1e-6)
        assert oracle.max_angle_deg(keys, expected) < 1e-4
        positions = [[float(r[f"{lower}:t{a}"]) for a in "xyz"] for r in rows]
        np.testing.assert_allclose(channels[(body, "translation")][1], positions, atol=1e-6)


@pytest.mark.parametrize(
    "header",
    [
        "time,Hand:qx,Hand:qy,Hand:qz,Hand:qw,Head:qx,Head:qy,Head:qz,Head:qw",
        "time,hand.qx,hand.qy,hand.qz,hand.qw,head.qx,head.qy,head.qz,head.qw",
        "time,left_hand_qx,left_hand_qy,left_hand_qz,left_hand_qw,head_qx,head_qy,head_qz,head_qw",
        "time,hand_quat_x,hand_quat_y,hand_quat_z,hand_quat_w,head_quat_x,head_quat_y,head_quat_z,head_quat_w",
    ],
    ids=["colon", "dot", "underscore", "decorated"],
)
def test_each_prefix_style_names_the_nodes(tmp_path, header):
    src = tmp_path / "two.csv"
    src.write_text(f"{header}\n0,0,0,0,1,0,0,0.6,0.8\n1,0,0,0.6,0.8,0,0,0,1\n")
    out = tmp_path / "two.glb"
    result = convert(src, "-o", out)
    assert result.exit_code == 0, result.output
    names = [
        cell.rpartition(":" if ":" in cell else ("." if "." in cell else "_"))[0]
        for cell in header.split(",")[1::4]
    ]
    names = [n.removesuffix("_quat") for n in names]
    channels = _channels(out)
    assert [node for node, _ in channels] == names
    first, second = (channels[(n, "rotation")][1] for n in names)
    np.testing.assert_allclose(first, [[0, 0, 0, 1], [0, 0, 0.6, 0.8]], atol=1e-6)
    np.testing.assert_allclose(second, [[0, 0, 0.6, 0.8], [0, 0, 0, 1]], atol=1e-6)


def test_a_dropout_in_the_second_body_is_named_by_its_own_column(tmp_path):
    src = tmp_path / "two.csv"
    src.write_text(
        "time,Hand:qx,Hand:qy,Hand:qz,Hand:qw,Head:qx,Head:qy,Head:qz,Head:qw\n0,0,0,0,1,0,0,0,1\n1,0,0,0,1,0,0,0,0\n"
    )
    result = convert(src, "-o", tmp_path / "two.glb")
    assert result.exit_code == 3
    assert (
        "two.csv:3: quaternion has zero length, which is no rotation (Head:qx=0, Head:qy=0, Head:qz=0, Head:qw=0)"
        in result.stderr
    )


def test_length_unit_scales_the_translations_of_a_plain_csv(tmp_path):
    src = tmp_path / "arm.csv"
    src.write_text("time,qx,qy,qz,qw,tx,ty,tz\n0,0,0,0,1,10,20,-30\n1,0,0,0,1,12.5,20,-30\n")
    out = tmp_path / "arm.glb"
    result = convert(src, "-o", out, "--length-unit", "cm")
    assert result.exit_code == 0, result.output
    assert "translations in cm (given) x 0.01 to metres" in result.stderr
    np.testing.assert_allclose(
        _channels(out)[("arm", "translation")][1], [[0.1, 0.2, -0.3], [0.125, 0.2, -0.3]]
    )
    inches = convert(src, "-o", out, "--length-unit", "in")
    assert inches.exit_code == 0, inches.output
    np.testing.assert_allclose(_channels(out)[("arm", "translation")][1][0], [0.254, 0.508, -0.762])


def test_length_unit_does_not_apply_to_gltf_input(tmp_path):
    src = tmp_path / "arm.csv"
    src.write_text("time,qx,qy,qz,qw,tx,ty,tz\n0,0,0,0,1,10,20,-30\n1,0,0,0,1,12.5,20,-30\n")
    assert convert(src, "-o", tmp_path / "arm.glb").exit_code == 0
    result = convert(tmp_path / "arm.glb", "-o", tmp_path / "again.glb", "--length-unit", "mm")
    assert result.exit_code == 2
    assert "--length-unit applies to CSV input; this input is glTF" in result.stderr


def _example(page: str, heading: str) -> tuple[str, str]:
    """The first `$ quatconv ...` block under a heading of a docs page: the command and what it prints."""
    text = (Path(__file__).resolve().parents[2] / "docs" / page).read_text()
    section = text.split(f"## {heading}\n", 1)[1]
    block = re.search(r"```\n\$ quatconv (convert [^\n]*)\n(.*?)\n```", section, re.S)
    assert block, f"docs/{page} lacks its example under {heading!r}"
    return block.group(1), block.group(2)


def test_the_motive_example_of_your_data_is_what_quatconv_prints(tmp_path):
    command, printed = _example("your-data.md", "OptiTrack Motive CSV export")
    shutil.copy(FORMATS / "motive_quaternion.csv", tmp_path / "take.csv")
    result = invoke(*command.split(), cwd=tmp_path)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == printed


def test_the_bodies_example_of_your_data_is_what_quatconv_prints(tmp_path):
    text = (Path(__file__).resolve().parents[2] / "docs" / "your-data.md").read_text()
    section = text.split("## Several bodies in one row\n", 1)[1]
    (tmp_path / "bodies.csv").write_text(re.search(r"```\n(time,.*?)```", section, re.S).group(1))
    command, printed = _example("your-data.md", "Several bodies in one row")
    result = invoke(*command.split(), cwd=tmp_path)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == printed
