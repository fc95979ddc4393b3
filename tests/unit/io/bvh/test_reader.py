"""read_bvh as a library function: each rule of the format (hierarchy, channels, motion, whitespace and
numbers), the Euler sequence of each joint, lengths, limits, and an error naming the line for each fault."""

from __future__ import annotations

import io
import math
import tracemalloc

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quatconv import InputDataError
from quatconv.io.bvh import motion, tracks
from quatconv.io.bvh.reader import read_bvh
from quatconv.options import Limits, MotionOptions
from tests.paths import TESTS

BVH = TESTS / "data" / "bvh"


def read(text: str | bytes, **kw):
    data = text.encode() if isinstance(text, str) else text
    stream = io.BytesIO(data)
    stream.name = "t.bvh"
    kw.setdefault("on_warning", lambda code, message: None)
    return read_bvh(stream, **kw)


def error(text: str | bytes, **kw) -> str:
    with pytest.raises(InputDataError) as info:
        read(text, **kw)
    return str(info.value)


def one_joint(channels: str, rows: list[str], offset: str = "0 0 0", frames: int | None = None) -> str:
    count = len(channels.split())
    return (
        f"HIERARCHY\nROOT A\n{{\n  OFFSET {offset}\n  CHANNELS {count} {channels}\n  End Site\n  {{\n"
        f"    OFFSET 0 10 0\n  }}\n}}\nMOTION\nFrames: {len(rows) if frames is None else frames}\n"
        f"Frame Time: 0.5\n" + "".join(row + "\n" for row in rows)
    )


def quaternion(read_result, node: str, key: int = 0) -> np.ndarray:
    (track,) = [t for t in read_result.clip.tracks if t.node == node and t.path == "rotation"]
    return track.values[key]


def angle_deg(q: np.ndarray, r: Rotation) -> float:
    return float(np.degrees((Rotation.from_quat(q).inv() * r).magnitude()))


# The rotation channels in file order are the Euler sequence, intrinsic, in degrees --------------------


@pytest.mark.parametrize("order", ["ZXY", "ZYX", "XYZ", "XZY", "YXZ", "YZX"])
def test_the_rotation_channels_in_file_order_are_an_intrinsic_sequence(order):
    channels = " ".join(f"{axis}rotation" for axis in order)
    angles = [30.0, -50.0, 70.0]
    result = read(one_joint(channels, [" ".join(map(str, angles))]))
    # Zrotation Xrotation Yrotation: R = Rz Rx Ry, the rotations about the rotating axes in that order.
    expected = Rotation.from_euler(order, angles, degrees=True)
    matrix = np.eye(3)
    for axis, angle in zip(order, angles, strict=True):
        matrix = matrix @ Rotation.from_euler(axis, angle, degrees=True).as_matrix()
    assert angle_deg(quaternion(result, "A"), Rotation.from_matrix(matrix)) < 1e-9
    assert angle_deg(quaternion(result, "A"), expected) < 1e-9
    assert result.info.sequences == {order: ["A"]}


def test_fewer_than_three_rotation_channels_rotate_about_those_axes_only():
    result = read(one_joint("Zrotation Xrotation", ["40 -25"]))
    expected = Rotation.from_euler("ZX", [40, -25], degrees=True)
    assert angle_deg(quaternion(result, "A"), expected) < 1e-9
    assert read(one_joint("Yrotation", ["33"])).clip.tracks[0].values[0] == pytest.approx(
        Rotation.from_euler("Y", 33, degrees=True).as_quat()
    )


def test_position_channels_add_to_the_offset_by_axis_name_in_any_order():
    # Rotation channels before position channels, positions named out of order.
    result = read(one_joint("Yrotation Zposition Xposition Yposition", ["10 3 1 2"], offset="100 200 300"))
    translation = next(t for t in result.clip.tracks if t.path == "translation")
    assert translation.values[0] == pytest.approx([1.01, 2.02, 3.03])  # (OFFSET + channel) cm in m


def test_a_joint_with_no_channels_is_a_node_without_tracks():
    text = (
        "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
        " JOINT B\n {\n  OFFSET 0 5 0\n  CHANNELS 0\n  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\n"
        "MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n10 0 0\n"
    )
    result = read(text)
    assert result.clip.nodes == ["A"]
    assert result.skeleton.names == ("A", "B", "B_End")
    assert result.skeleton.parents == (-1, 0, 1)


def test_positions_on_a_joint_below_the_root():
    text = (
        "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
        " JOINT B\n {\n  OFFSET 0 50 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        "  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 1 2 3 0 0 0\n"
    )
    result = read(text)
    assert [(t.node, t.path) for t in result.clip.tracks] == [
        ("A", "rotation"),
        ("B", "rotation"),
        ("B", "translation"),
    ]
    assert result.clip.tracks[2].values[0] == pytest.approx([0.01, 0.52, 0.03])
    assert result.info.positioned == ["B"]


# The hierarchy ----------------------------------------------------------------------------------------


def test_several_roots_each_start_a_tree():
    result = read_bvh(BVH / "rules" / "two_roots.bvh")
    assert result.skeleton.roots() == [0, 3]
    assert result.skeleton.names == ("Pendulum", "Bob", "Bob_End", "Spinner", "Blade", "Blade_End")
    assert result.info.roots == 2


def test_offset_and_channels_come_in_any_order_around_the_children():
    result = read_bvh(BVH / "rules" / "any_order.bvh")
    assert result.skeleton.names == ("Base", "Arm", "Forearm", "Forearm_End")
    assert result.file.nodes[1].channels == ("Yrotation", "Xrotation", "Zrotation")
    assert result.file.nodes[1].offset == (0.0, 25.0, 0.0)
    assert result.skeleton.rest[1] == pytest.approx([0.0, 0.25, 0.0])
    # The motion columns follow the hierarchy's order of the joints (Base, Arm, Forearm), however the
    # lines inside a joint are ordered.
    first = result.file.motion[0]
    arm = next(t for t in result.clip.tracks if t.node == "Arm")
    expected = Rotation.from_euler("YXZ", first[6:9], degrees=True)
    assert angle_deg(arm.values[0], expected) < 1e-9


def test_tabs_crlf_trailing_blanks_blank_lines_and_scientific_notation():
    path = BVH / "rules" / "whitespace.bvh"
    assert b"\r\n" in path.read_bytes() and b"\t" in path.read_bytes()
    result = read_bvh(path)
    assert result.file.nodes[0].offset == (0.0, 95.0, 0.0)
    assert result.file.nodes[1].offset == (0.5, 12.0, -0.25)
    assert result.file.frame_time == pytest.approx(8.333333e-3)
    assert result.file.motion[0].tolist() == [1.0, 95.0, -0.25, 10.0, 0.5, -5.0, 15.0, -0.25, 3.0]
    assert result.file.frames == 6
    # Row lines skip the blank line between rows.
    assert result.file.row_lines.tolist() == [20, 21, 23, 24, 25, 26]


def test_lone_cr_line_ends_and_a_byte_order_mark():
    text = one_joint("Zrotation Xrotation Yrotation", ["1 2 3", "4 5 6"]).replace("\n", "\r")
    result = read(b"\xef\xbb\xbf" + text.encode())
    assert result.file.motion.tolist() == [[1, 2, 3], [4, 5, 6]]


def test_the_data_model_keeps_what_a_writer_needs_to_give_the_file_back():
    result = read_bvh(BVH / "pybvh_cmu_12_01_walk.bvh")
    root = result.file.nodes[0]
    assert (root.kind, root.name, root.parent, root.offset) == ("ROOT", "Hips", -1, (0.0, 0.0, 0.0))
    assert root.channels == ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")
    end = result.file.nodes[6]
    assert (end.kind, end.name, end.parent, end.channels) == ("End Site", None, 5, ())
    assert end.offset == (0.0, -0.0, 1.0171)
    assert result.file.motion.shape == (524, 96) and result.file.motion[0, :3].tolist() == [
        0.0265,
        16.2134,
        -25.4911,
    ]
    assert result.file.frame_time == 0.0083333


def test_joint_names_may_hold_blanks_and_end_site_names_stay_unique():
    text = (
        "HIERARCHY\nROOT Left Hip\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n"
        " JOINT Left Hip_End\n {\n  OFFSET 0 1 0\n  CHANNELS 1 Zrotation\n }\n"
        " End Site\n {\n  OFFSET 0 2 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0 0\n"
    )
    assert read(text).skeleton.names == ("Left Hip", "Left Hip_End", "Left Hip_End.2")


# Lengths and times ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("unit", "metres"), [("mm", 0.001), ("cm", 0.01), ("m", 1.0), ("in", 0.0254), ("ft", 0.3048)]
)
def test_every_length_is_scaled_to_metres(unit, metres):
    result = read(one_joint("Xposition Yposition Zposition", ["1 2 3"], offset="10 20 30"), length_unit=unit)
    assert result.skeleton.rest[1] == pytest.approx([0, 10 * metres, 0])
    assert result.clip.tracks[0].values[0] == pytest.approx([11 * metres, 22 * metres, 33 * metres])
    assert (result.info.length_unit, result.info.length_unit_given) == (unit, True)


def test_the_default_length_unit_is_centimetres():
    result = read(one_joint("Xposition Yposition Zposition", ["0 0 0"], offset="0 100 0"))
    assert result.skeleton.rest[0] == pytest.approx([0, 1, 0])
    assert (result.info.length_unit, result.info.length_unit_given) == ("cm", False)


def test_an_unknown_length_unit_is_a_value_error():
    with pytest.raises(ValueError, match="length_unit must be one of mm, cm, m, in, ft, got 'yd'"):
        read(one_joint("Zrotation", ["0"]), length_unit="yd")


def test_frame_k_is_at_k_times_the_frame_time():
    result = read(one_joint("Zrotation", ["0", "1", "2", "3"]))
    assert result.clip.tracks[0].times.tolist() == [0.0, 0.5, 1.0, 1.5]


# Wrapped angles and turns: the CSV path's rules ------------------------------------------------------


def test_a_wrapped_angle_is_unwrapped_and_noted_without_keys():
    yaw = [170 + 2 * k for k in range(5)] + [-178 + 2 * k for k in range(5)]  # 178 -> -178: a 4-degree step
    notes = []
    result = read(one_joint("Yrotation", [str(a) for a in yaw]), on_warning=lambda c, m: notes.append((c, m)))
    assert result.clip.tracks[0].key_count == 10
    assert result.info.unwrapped == {"'A' Yrotation": 1}
    assert [c for c, _ in notes] == ["I-UNWRAPPED"]
    assert "channel(s) 'A' Yrotation" in notes[0][1]


def test_a_step_of_half_a_turn_or_more_gets_keys_that_follow_the_angles():
    result = read(one_joint("Yrotation", ["0", "270"]))
    track = result.clip.tracks[0]
    assert track.key_count > 2 and result.info.inserted_keys == track.key_count - 2
    angles = Rotation.from_quat(track.values).as_euler("YXZ", degrees=True)[:, 0] % 360
    assert np.all(np.diff(np.unwrap(np.radians(angles))) > 0)  # turns one way all along, to 270


def test_max_step_zero_keeps_the_frames_as_they_are():
    result = read(one_joint("Yrotation", ["0", "270"]), motion=MotionOptions(max_step=0))
    assert result.clip.tracks[0].key_count == 2


def test_an_undecidable_full_turn_is_a_warning_naming_the_line():
    notes = []
    read(one_joint("Yrotation", ["179", "-179"]), on_warning=lambda c, m: notes.append((c, m)))
    ((code, message),) = notes
    assert code == "W-AMBIGUOUS-WRAP"
    assert message.startswith("t.bvh:15: channel 'A' Yrotation steps by -358 degrees from line 14")


# Limits -----------------------------------------------------------------------------------------------


def test_max_keys_is_checked_from_frames_before_any_row_is_read():
    # A trillion frames claimed: refused at the Frames line, before anything is allocated for them.
    message = error(one_joint("Zrotation", ["0"], frames=10**12))
    assert message.startswith("t.bvh:12: Frames: 1000000000000 frames of 1 channel(s) make 1e+12 keys")
    assert "more than the limit of 20,000,000 keys (raise it with --max-keys N)" in message
    assert "t.bvh:12: Frames:" in error(one_joint("Zrotation", ["0"] * 5), limits=Limits(max_keys=4))


def test_max_input_size():
    text = one_joint("Zrotation", ["0"])
    with pytest.raises(InputDataError, match="the limit of 10 bytes"):
        read(text, limits=Limits(max_input_size=10))


# Errors name the line ---------------------------------------------------------------------------------

GOOD = one_joint("Zrotation Xrotation Yrotation", ["1 2 3", "4 5 6"])


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "t.bvh: empty file; a BVH file starts with HIERARCHY"),
        ("ROOT A\n", "t.bvh:1: expected HIERARCHY, found 'ROOT A'"),
        (GOOD.replace("Zrotation Xrotation", "Zrotation Xrot"), "t.bvh:5: CHANNELS of root 'A': unknown channel 'Xrot'; BVH channels are Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation"),
        (GOOD.replace("CHANNELS 3", "CHANNELS 4"), "t.bvh:5: CHANNELS of root 'A': the count says 4 channels, the line names 3"),
        (GOOD.replace("CHANNELS 3", "CHANNELS three"), "t.bvh:5: CHANNELS of root 'A': expected the channel count, found 'three'"),
        (GOOD.replace("Xrotation Yrotation", "Xrotation Xrotation"), "t.bvh:5: CHANNELS of root 'A': channel 'Xrotation' appears twice"),
        (GOOD.replace("OFFSET 0 0 0", "OFFSET 0 0"), "t.bvh:4: OFFSET of root 'A': expected 3 numbers, found 2"),
        (GOOD.replace("OFFSET 0 0 0", "OFFSET 0 x 0"), "t.bvh:4: OFFSET of root 'A': 'x' is not a number"),
        (GOOD.replace("OFFSET 0 0 0", "OFFSET 0 nan 0"), "t.bvh:4: OFFSET of root 'A': 'nan' is not a number"),
        (GOOD.replace("OFFSET 0 0 0", "OFFSET 0 1e999 0"), "t.bvh:4: OFFSET of root 'A': '1e999' is too large"),
        (GOOD.replace("  OFFSET 0 0 0\n", ""), "t.bvh:9: root 'A' (line 2) has no OFFSET"),
        (GOOD.replace("  CHANNELS 3 Zrotation Xrotation Yrotation\n", ""), "t.bvh:9: root 'A' (line 2) has no CHANNELS"),
        (GOOD.replace("    OFFSET 0 10 0\n", ""), "t.bvh:8: the End Site of joint 'A' (line 6) has no OFFSET"),
        (GOOD.replace("ROOT A\n{", "ROOT A\nOFFSET 1 2 3"), "t.bvh:3: expected '{' to open root 'A' (line 2), found OFFSET"),
        (GOOD.replace("}\n}\n", "}\n"), "t.bvh:10: MOTION inside the hierarchy: root 'A' (line 2) is not closed ('}' missing)"),
        (GOOD.replace("}\n}\n", "}\n}\n}\n"), "t.bvh:11: unbalanced '}': no ROOT, JOINT or End Site is open"),
        (GOOD.split("  End Site")[0], "t.bvh:5: the file ends inside the hierarchy: root 'A' (line 2) is not closed (a truncated file?)"),
        (GOOD.split("MOTION")[0], "t.bvh:10: the file ends after the hierarchy: no MOTION section"),
        (GOOD.replace("ROOT A", "JOINT A"), "t.bvh:2: JOINT outside any ROOT { ... }"),
        (GOOD.replace("  End Site", "  ROOT B"), "t.bvh:6: ROOT inside root 'A' (line 2): a '}' is missing before it"),
        (GOOD.replace("  End Site", "  JOINT A"), "t.bvh:6: joint name 'A' is used twice (first at line 2); joint names must be unique"),
        (GOOD.replace("    OFFSET 0 10 0\n", "    OFFSET 0 10 0\n    CHANNELS 1 Zrotation\n"), "t.bvh:9: an End Site has no CHANNELS"),
        (GOOD.replace("  End Site", "  Bone B"), "t.bvh:6: expected ROOT, JOINT, End Site, OFFSET, CHANNELS, '{', '}' or MOTION, found 'Bone B'"),
        (GOOD.replace("ROOT A", "ROOT"), "t.bvh:2: ROOT without a name"),
        (GOOD.replace("MOTION", "MOTION 2"), "t.bvh:11: expected MOTION alone on its line"),
        (GOOD.replace("Frames: 2", "Frame: 2"), "t.bvh:12: expected 'Frames: N', found 'Frame: 2'"),
        (GOOD.replace("Frames: 2", "Frames: 0"), "t.bvh:12: Frames: expected a whole number of frames >= 1, found '0'"),
        (GOOD.replace("Frames: 2", "Frames: -2"), "t.bvh:12: Frames: expected a whole number of frames >= 1, found '-2'"),
        (GOOD.replace("Frame Time: 0.5", "Frame Time: 0"), "t.bvh:13: Frame Time: expected seconds per frame > 0, found '0'"),
        (GOOD.replace("Frame Time: 0.5", "Frame Time: nan"), "t.bvh:13: Frame Time: expected seconds per frame > 0, found 'nan'"),
        (GOOD.replace("Frame Time: 0.5\n", ""), "t.bvh:13: expected 'Frame Time: SECONDS', found '1 2 3'"),
        (GOOD.split("Frames")[0], "t.bvh:11: the file ends after MOTION: expected 'Frames: N'"),
        (GOOD.replace("4 5 6", "4 5"), "t.bvh:15: frame 2: expected 3 numbers (one per channel), found 2"),
        (GOOD.replace("4 5 6", "4 5 6 7"), "t.bvh:15: frame 2: expected 3 numbers (one per channel), found 4"),
        (GOOD.replace("4 5 6", "4 five 6"), "t.bvh:15: channel 'A' Xrotation: 'five' is not a number"),
        (GOOD.replace("4 5 6", "4 nan 6"), "t.bvh:15: channel 'A' Xrotation: 'nan' is not a finite number"),
        (GOOD.replace("4 5 6", "4 -inf 6"), "t.bvh:15: channel 'A' Xrotation: '-inf' is not a finite number"),
        (GOOD.replace("4 5 6", "4 5_0 6"), "t.bvh:15: channel 'A' Xrotation: '5_0' is not a number as BVH writes it"),
        (GOOD.replace("4 5 6", "4 5 1e400"), "t.bvh:15: channel 'A' Yrotation: '1e400' is too large"),
        (GOOD.replace("4 5 6", "4 5.5.5 6"), "t.bvh:15: channel 'A' Xrotation: '5.5.5' is not a number"),
        (GOOD.replace("4 5 6\n", ""), "t.bvh:14: the file has 1 rows, Frames says 2 (line 12): a truncated file, or a wrong Frames"),
        (GOOD + "7 8 9\n", "t.bvh:16: a row after the 2 frames that Frames says (line 12); the file has more rows than Frames"),
        (GOOD.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 0"), "t.bvh:11: no joint has CHANNELS: the hierarchy has nothing that moves"),
        (GOOD.replace("ROOT A", "ROOT \xe9").encode("latin-1"), "t.bvh:2: not valid UTF-8 (byte 0xe9); save the file as UTF-8"),
        ("\ufeffHIERARCHY".encode("utf-16"), "t.bvh:1: the file is UTF-16; save it as UTF-8 or ASCII text"),
    ],
)  # fmt: skip
def test_each_fault_is_an_error_naming_its_line(text, expected):
    assert error(text) == expected


def test_frames_disagreeing_with_the_rows_names_the_frames_line_across_blank_lines():
    text = GOOD.replace("Frames: 2\n", "Frames: 3\n\n")
    assert (
        error(text)
        == "t.bvh:16: the file has 2 rows, Frames says 3 (line 12): a truncated file, or a wrong Frames"
    )


def test_a_10_mb_row_is_counted_not_split():
    row = "0 " * 5_000_000
    assert (
        error(GOOD.replace("4 5 6", row))
        == "t.bvh:15: frame 2: expected 3 numbers (one per channel), found 5,000,000"
    )


def test_frames_beyond_float32_times():
    text = one_joint("Zrotation", ["0"] * 5).replace("Frame Time: 0.5", "Frame Time: 1e38")
    message = error(text)
    assert message.startswith("t.bvh:18: frame 5 at 4e+38 s does not fit glTF's float32 times")


def test_the_fast_and_the_careful_parser_agree():
    # Blank lines between rows send the body to the line-by-line reader; the numbers are the same.
    rows = [" ".join(f"{math.sin(k + c):.6g}" for c in range(3)) for k in range(50)]
    fast = read(one_joint("Zrotation Xrotation Yrotation", rows))
    careful = read(one_joint("Zrotation Xrotation Yrotation", [r + "\n" for r in rows]))
    assert np.array_equal(fast.file.motion, careful.file.motion)
    assert careful.file.row_lines[:2].tolist() == [14, 16]


def _take(frames: int, line_end: str = "\n") -> str:
    rows = [" ".join(f"{40 * math.sin(0.05 * k + c):.4f}" for c in range(3)) for k in range(frames)]
    return one_joint("Zrotation Xrotation Yrotation", rows).replace("\n", line_end)


@pytest.mark.parametrize("line_end", ["\n", "\r\n", "\r"])
@pytest.mark.parametrize("chunk", [1, 7, 64])
def test_rows_parsed_a_chunk_at_a_time_are_the_rows_parsed_at_once(monkeypatch, line_end, chunk):
    # Chunks end at a line end past CHUNK_BYTES (a CRLF never split): the numbers and their lines are the
    # same as with the whole body in one chunk, and a fault is named at the same line.
    whole = read(_take(200, line_end))
    monkeypatch.setattr(motion, "CHUNK_BYTES", chunk)
    monkeypatch.setattr(motion, "ROWS_AT_ONCE", 3)
    careful = motion._rows_line_by_line
    monkeypatch.setattr(motion, "_rows_line_by_line", None)  # good rows never need it
    chunked = read(_take(200, line_end))
    monkeypatch.setattr(motion, "_rows_line_by_line", careful)
    assert np.array_equal(chunked.file.motion, whole.file.motion)
    assert chunked.file.row_lines.tolist() == whole.file.row_lines.tolist() == list(range(14, 214))
    lines = _take(200, line_end).split(line_end)
    # a blank line 150, between rows 136 and 137: the careful reader takes the rows, skipping it
    blank = read(line_end.join([*lines[:149], "  ", *lines[149:]]))
    assert blank.file.row_lines[135:137].tolist() == [149, 151]
    assert np.array_equal(blank.file.motion, whole.file.motion)
    lines[179] += " 1"
    assert (
        error(line_end.join(lines)) == "t.bvh:180: frame 167: expected 3 numbers (one per channel), found 4"
    )


def test_a_frames_the_bytes_cannot_hold_reserves_no_table():
    # Ten million frames of three numbers would be a 240 MB table; two rows of bytes cannot hold them,
    # and the count is refused before anything that size is reserved.
    tracemalloc.start()
    try:
        message = error(GOOD.replace("Frames: 2", "Frames: 10000000"))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert message.startswith("t.bvh:15: the file has 2 rows, Frames says 10,000,000 (line 12)")
    assert peak < 10_000_000, f"{peak:,} bytes"


@pytest.mark.parametrize("rows", [1, 524 * 3, 10**9])
def test_the_quaternions_are_the_same_whatever_the_joints_one_call_makes(monkeypatch, rows):
    # euler_batches: one from_euler call a joint on a long take, many joints a call on a short one.
    walk = read_bvh(BVH / "pybvh_cmu_12_01_walk.bvh")
    monkeypatch.setattr(tracks, "QUATERNION_ROWS", rows)
    again = read_bvh(BVH / "pybvh_cmu_12_01_walk.bvh")
    assert [t.node for t in again.clip.tracks] == [t.node for t in walk.clip.tracks]
    for mine, theirs in zip(again.clip.tracks, walk.clip.tracks, strict=True):
        assert np.array_equal(mine.values, theirs.values) and np.array_equal(mine.times, theirs.times)
