"""read_csv as a library function: detection, formats, the fast and careful parsers agreeing, info."""

from __future__ import annotations

import io
import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quatconv import InputDataError, QuatconvWarning, UsageError, read_csv, read_csv_with_info
from quatconv.io.csv.header import locate_header, read_layout
from quatconv.io.csv.reader import CsvInfo
from quatconv.io.csv.table import read_table
from quatconv.io.csv.text import CsvSource
from quatconv.options import ConvertOptions, CsvReading, MotionOptions
from tests.fast_tier import examples


def read(text: str | bytes, on_warning=None, **kw):
    # These tests are about parsing; motion (max_step) has its own tests in test_motion.py.
    kw.setdefault("max_step", 0)
    data = text.encode() if isinstance(text, str) else text
    stream = io.BytesIO(data)
    stream.name = "t.csv"
    options = ConvertOptions.from_flat(**kw)  # the options by flat name, in their groups
    return read_csv_with_info(
        stream, reading=options.read, time=options.time, motion=options.motion, limits=options.limits,
        on_warning=on_warning,
    )  # fmt: skip


def test_read_csv_gives_a_clip_and_read_csv_with_info_a_clip_and_its_info():
    data = b"time,rx,ry,rz\n0,0,0,0\n1,0,0,120\n"
    reading, motion = CsvReading(euler="XYZ", degrees=True), MotionOptions(max_step=45)
    clip = read_csv(io.BytesIO(data), reading=reading, motion=motion)
    also, info = read_csv_with_info(io.BytesIO(data), reading=reading, motion=motion)
    assert isinstance(clip, type(also)) and isinstance(info, CsvInfo)
    np.testing.assert_array_equal(clip.tracks[0].values, also.tracks[0].values)
    assert info.inserted_keys == 2 and clip.tracks[0].key_count == 4


def test_options_come_in_their_groups_only():
    data = io.BytesIO(b"time,qx,qy,qz,qw\n0,0,0,0,1\n")
    with pytest.raises(TypeError):
        read_csv(data, node="door")  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        read_csv(data, CsvReading())  # type: ignore[misc]
    with pytest.raises(TypeError):
        read_csv(data, reading=CsvReading(), keep_stored=True)  # type: ignore[call-arg]


def test_header_names_are_case_insensitive_and_any_quaternion_column_order():
    clip, info = read("T,QW,Qz,qY,qx\n0,1,0,0,0\n1,0,1,0,0\n")
    assert info.representation == "quat"
    np.testing.assert_allclose(clip.tracks[0].values, [[0, 0, 0, 1], [0, 0, 1, 0]])


@pytest.mark.parametrize("delimiter", [",", ";", "\t"])
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
@pytest.mark.parametrize("bom", [b"", b"\xef\xbb\xbf"])
def test_delimiters_newlines_bom_and_comments(delimiter, newline, bom):
    lines = ["# exported by a tool", "", "time,qx,qy,qz,qw", "# a comment", "0,0,0,0,1", "", "1,0,0,1,0"]
    text = newline.join(line.replace(",", delimiter) for line in lines) + newline
    clip, info = read(bom + text.encode())
    assert info.delimiter == delimiter
    assert clip.tracks[0].key_count == 2
    np.testing.assert_array_equal(clip.tracks[0].times, [0.0, 1.0])


def test_error_lines_count_comment_and_blank_lines():
    with pytest.raises(InputDataError, match=r"^t\.csv:6: column 'qz': 'x' is not a number"):
        read("# c\ntime,qx,qy,qz,qw\n\n0,0,0,0,1\n# c\n1,0,0,x,1\n")


def test_time_error_after_fast_parse_names_both_lines_with_blank_lines():
    # The fast path parses this file; the locations come from the careful line scan.
    with pytest.raises(InputDataError, match=r"^t\.csv:5: column 'time': time 0\.5 repeats .* \(line 3\)$"):
        read("time,qx,qy,qz,qw\n0,0,0,0,1\n0.5,0,0,0,1\n\n0.5,0,0,0,1\n")


def test_multi_node_tracks_in_first_seen_order_with_interleaved_rows():
    text = "bone,time,qx,qy,qz,qw,tx,ty,tz\n"
    text += "hip,0,0,0,0,1,0,1,0\nknee,0,0,0,0,1,0,0.5,0\nhip,1,0,0,1,0,0,1,0\nknee,1,1,0,0,0,0,0.5,0\n"
    clip, info = read(text)
    assert info.nodes == ["hip", "knee"] and clip.nodes == ["hip", "knee"]
    assert [(t.node, t.path) for t in clip.tracks] == [
        ("hip", "rotation"),
        ("hip", "translation"),
        ("knee", "rotation"),
        ("knee", "translation"),
    ]
    knee_rotation = clip.tracks[2]
    np.testing.assert_allclose(knee_rotation.values, [[0, 0, 0, 1], [1, 0, 0, 0]])


def test_quoted_node_names_with_delimiters_and_unicode():
    clip, _ = read('node,time,qx,qy,qz,qw\n"arm, left",0,0,0,0,1\nbraço,0,0,0,0,1\n')
    assert clip.nodes == ["arm, left", "braço"]


def test_extra_columns_are_ignored_and_lone_angle_column_is_not_axis_angle():
    clip, info = read("time,frame,angle,qx,qy,qz,qw,label\n0,1,5,0,0,0,1,a\n")
    assert info.representation == "quat" and clip.tracks[0].key_count == 1


def test_rotations_come_out_sign_continuous():
    clip, _ = read("time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,0.1,-0.995\n2,0,0,-0.2,0.98\n")
    q = clip.tracks[0].values
    assert (np.einsum("ij,ij->i", q[1:], q[:-1]) > 0).all()


def test_quaternions_are_normalized_on_the_way_in():
    clip, _ = read("time,qx,qy,qz,qw\n0,0,0,0,2\n1,0,0,3,4\n")
    np.testing.assert_allclose(clip.tracks[0].values, [[0, 0, 0, 1], [0, 0, 0.6, 0.8]])


def test_matrix_tolerance_and_reported_deviation():
    noisy = "time,m00,m01,m02,m10,m11,m12,m20,m21,m22\n0,1.0004,0,0,0,1,0,0,0,1\n"
    _, info = read(noisy)
    assert info.matrix_deviation == pytest.approx(1.0004**2 - 1, rel=1e-6)
    with pytest.raises(InputDataError, match=r"exceeds the tolerance 0\.0001"):
        read(noisy, matrix_tolerance=1e-4)


def test_euler_and_unit_are_required_and_checked():
    text = "time,rx,ry,rz\n0,0,0,0\n"
    with pytest.raises(UsageError, match="--euler"):
        read(text, degrees=True)
    with pytest.raises(UsageError, match="--degrees or --radians"):
        read(text, euler="XYZ")
    with pytest.raises(ValueError, match="not an Euler sequence"):
        read(text, euler="XYZZ", degrees=True)
    with pytest.raises(UsageError, match="--degrees or --radians"):
        read("time,ax,ay,az,angle\n0,0,0,1,0\n", euler="XYZ")


def test_radians_warning_goes_to_the_handler_or_to_warnings():
    text = "time,rx,ry,rz\n0,0,0,0\n1,0,0,90\n"
    seen = []
    read(text, euler="XYZ", degrees=False, on_warning=lambda code, msg: seen.append((code, msg)))
    assert seen and seen[0][0] == "W-RADIANS-LOOK-LIKE-DEGREES" and "'rz'" in seen[0][1]
    with pytest.warns(QuatconvWarning, match="W-RADIANS-LOOK-LIKE-DEGREES"):
        _, info = read(text, euler="XYZ", degrees=False)
    assert info.warnings and info.warnings[0][0] == "W-RADIANS-LOOK-LIKE-DEGREES"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read("time,rx,ry,rz\n0,0,0,0\n1,0,0,6.2\n", euler="XYZ", degrees=False)


def test_columns_mapping_and_unknown_name():
    _clip, info = read("stamp,roll,pitch,yaw\n0,0,0,0\n", euler="xyz", degrees=True,
                      columns={"time": "stamp", "rx": "roll", "ry": "pitch", "rz": "yaw"})  # fmt: skip
    assert info.columns == {"time": "stamp", "rx": "roll", "ry": "pitch", "rz": "yaw"}
    with pytest.raises(ValueError, match="unknown column name 'roll'"):
        read("t,qx,qy,qz,qw\n0,0,0,0,1\n", columns={"roll": "t"})


def test_ambiguous_time_columns_are_an_error():
    with pytest.raises(InputDataError, match="two columns could be the time column"):
        read("t,time,qx,qy,qz,qw\n0,0,0,0,0,1\n")


def test_default_names_from_the_file_stem(tmp_path):
    path = tmp_path / "door_swing.csv"
    path.write_text("time,qx,qy,qz,qw\n0,0,0,0,1\n")
    clip = read_csv(path)
    assert clip.name == "door_swing" and clip.nodes == ["door_swing"]
    named = read_csv(path, reading=CsvReading(node="Door", name="Open"))
    assert named.name == "Open" and named.nodes == ["Door"]


def test_info_describes_what_was_read():
    _, info = read("time,rvx,rvy,rvz\n0,0,0,0\n1,0,0,1\n")
    assert isinstance(info, CsvInfo)
    assert (info.representation, info.rows, info.nodes, info.degrees) == ("rotvec", 2, ["t"], None)


def test_fixture_files_read(fixtures_dir):
    clip = read_csv(fixtures_dir / "imu_rotvec.csv", reading=CsvReading(columns={"time": "timestamp"}))
    assert clip.tracks[0].key_count == 101


# The fast path (numpy's parser on the raw bytes) and the careful line-by-line path must agree exactly.
number = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(
    max_examples=examples(60), deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    st.lists(st.tuples(number, number, number), min_size=1, max_size=30),
    st.sampled_from([",", ";", "\t", " ", "   ", " \t"]),  # the last three: whitespace-separated
    st.sampled_from(["\n", "\r\n"]),
    st.booleans(),
)
def test_fast_and_careful_parsers_agree(angles, delimiter, newline, add_comment):
    rows = [
        f"{k * 0.25!r}{delimiter}{a!r}{delimiter}{b!r}{delimiter}{c!r}" for k, (a, b, c) in enumerate(angles)
    ]
    header = delimiter.join(["time", "rx", "ry", "rz"])
    plain = newline.join([header, *rows]) + newline
    # A comment line sends the same data down the careful path.
    careful = newline.join([header, "# note", *rows]) + newline if add_comment else plain + "# end" + newline
    fast_clip, fast_info = read(plain, euler="ZYX", degrees=True)
    careful_clip, careful_info = read(careful, euler="ZYX", degrees=True)
    assert (fast_info.parser, careful_info.parser) == ("fast", "careful")
    np.testing.assert_array_equal(fast_clip.tracks[0].times, careful_clip.tracks[0].times)
    np.testing.assert_array_equal(fast_clip.tracks[0].values, careful_clip.tracks[0].values)


EPOCH_NS = 1_403_636_579_758_555_392  # beyond 2**53: float64 keeps it only to a multiple of 256 ns


@pytest.mark.parametrize(
    ("cells", "exact"),
    [
        ([str(EPOCH_NS + 1_000_000 * k) for k in range(4)], True),
        ([f" +{EPOCH_NS + 100 * k}\t" for k in range(4)], True),  # signs and blanks, as numpy reads them
        ([str(-EPOCH_NS + 100 * k) for k in range(4)], True),
        ([str(EPOCH_NS), f"{EPOCH_NS + 10**6}.0", str(EPOCH_NS + 2 * 10**6)], False),  # a fraction
        ([str(EPOCH_NS), "1.4036365797595554e18"], False),  # an exponent
        (["9223372036854775808", "9223372036864775808"], False),  # beyond int64
        (["0", "1000000"], False),  # below 2**53: float64 is exact already
    ],
    ids=["1kHz", "signs-blanks", "negative", "fraction", "exponent", "int64-overflow", "small"],
)
def test_integer_times_are_read_as_integers_by_both_parsers(cells, exact):
    rows = "".join(f"{t},0,0,0,1\n" for t in cells)
    plain = "time,qx,qy,qz,qw\n" + rows
    quiet = lambda code, message: None  # noqa: E731 (the I-TIME-SHIFTED note)
    results = [read(text, quiet, time_unit="ns", node="n") for text in (plain, plain + "# end\n")]
    (fast_clip, fast_info), (careful_clip, careful_info) = results
    assert (fast_info.parser, careful_info.parser) == ("fast", "careful")
    np.testing.assert_array_equal(fast_clip.tracks[0].times, careful_clip.tracks[0].times)
    # The reader's rule in one place: what both parsers handed the time rules.
    for text in (plain, plain + "# end\n"):
        src = CsvSource("t.csv", text.encode())
        header = locate_header(src)
        layout = read_layout(src, header, None)
        table = read_table(src, header, layout, "error", "n")
        if exact:
            assert table.integer_times is not None
            assert table.integer_times.tolist() == [int(c) for c in cells]
        else:
            assert table.integer_times is None


def test_an_integer_nanosecond_log_keeps_its_spacing():
    rows = "".join(f"{EPOCH_NS + 100 * k},0,0,0,1\n" for k in range(5))
    for text in ("time,qx,qy,qz,qw\n" + rows, "time,qx,qy,qz,qw\n# careful\n" + rows):
        clip, info = read(text, lambda code, message: None, time_unit="ns", node="n")
        assert clip.tracks[0].times.tolist() == [0.0, 1e-7, 2e-7, 3e-7, 4e-7]
        assert info.time_shift == EPOCH_NS / 1e9


node_name = st.sampled_from(["hips", "spine", "arm.L", "Joint 2", "a", "mixamorig:Head"])


@settings(
    max_examples=examples(60), deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    st.lists(
        st.tuples(
            node_name, st.sampled_from(["", " ", "  ", "\x0b", "\x0c", "\x1d"]), number, number, number
        ),
        min_size=1,
        max_size=40,
    ),
    st.integers(0, 4),
    st.sampled_from([",", ";", "\t"]),
    st.sampled_from(["\n", "\r\n"]),
)
def test_fast_and_careful_parsers_agree_with_a_node_column(rows, node_at, delimiter, newline):
    # Rows of nodes interleaved in any order, names with blanks around them (one node either way), the node
    # column anywhere: numpy reads the numbers and the names apart; the careful reader must agree.
    columns = ["time", "rx", "ry", "rz"]
    columns.insert(node_at, "node")
    lines = []
    for k, (name, pad, a, b, c) in enumerate(rows):
        cells = [f"{k * 0.25!r}", f"{a!r}", f"{b!r}", f"{c!r}"]
        cells.insert(node_at, pad + name + pad)
        lines.append(delimiter.join(cells))
    header = delimiter.join(columns)
    plain = newline.join([header, *lines]) + newline
    careful = plain + "# end" + newline  # a comment line sends the same data down the careful path
    fast_clip, fast_info = read(plain, euler="ZYX", degrees=True)
    careful_clip, careful_info = read(careful, euler="ZYX", degrees=True)
    # A separator byte (\x1c-\x1f) anywhere sends the file to the careful reader too (see csv_fast).
    expected = "careful" if any(chr(byte) in plain for byte in range(0x1C, 0x20)) else "fast"
    assert (fast_info.parser, careful_info.parser) == (expected, "careful")
    assert fast_clip.nodes == careful_clip.nodes == list(dict.fromkeys(name for name, *_ in rows))
    for fast_track, careful_track in zip(fast_clip.tracks, careful_clip.tracks, strict=True):
        assert fast_track.node == careful_track.node
        np.testing.assert_array_equal(fast_track.times, careful_track.times)
        np.testing.assert_array_equal(fast_track.values, careful_track.values)


extra_cell = st.one_of(number.map(repr), st.sampled_from(["ok", "status 3", "", "-", "1e5"]))


@settings(
    max_examples=examples(80), deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    st.lists(st.tuples(node_name, number, number, number, extra_cell, extra_cell), min_size=1, max_size=30),
    st.permutations(["time", "qx", "qy", "qz", "qw", "extra", "more", "node"]),
    st.booleans(),
    st.sampled_from([",", ";", "\t"]),
)
def test_fast_and_careful_parsers_agree_with_columns_quatconv_ignores(rows, columns, with_node, delimiter):
    # Columns quatconv does not know (IMU extras, frame counters, status text) anywhere, the last one
    # included; with or without a node column. Either both readers give the same clip or both refuse.
    columns = [c for c in columns if with_node or c != "node"]
    lines = []
    for k, (name, a, b, c, extra, more) in enumerate(rows):
        norm = max(abs(a) + abs(b) + abs(c), 1.0)
        cells = {"time": f"{k * 0.5!r}", "qx": repr(a / norm), "qy": repr(b / norm), "qz": repr(c / norm)}
        cells |= {"qw": "1.0", "extra": extra, "more": more, "node": name}
        lines.append(delimiter.join(cells[col] for col in columns))
    plain = "\n".join([delimiter.join(columns), *lines]) + "\n"
    outcomes = []
    for text in (plain, plain + "# end\n"):  # the comment line sends the second down the careful path
        try:
            clip, info = read(text)
            outcomes.append(
                (info.parser, [(t.node, t.times.tolist(), t.values.tolist()) for t in clip.tracks])
            )
        except InputDataError as exc:
            outcomes.append(("error", str(exc)))
    (fast_parser, fast), (careful_parser, careful) = outcomes
    assert careful_parser in ("careful", "error")
    assert fast == careful
    # The fast path reads the last column as numbers when quatconv ignores it (so numpy sees whole rows):
    # text there, or an empty cell, is for the careful reader.
    last_cells = [line.split(delimiter)[-1] for line in lines]
    last_numeric = columns[-1] not in ("extra", "more") or all(_is_number(cell) for cell in last_cells)
    if careful_parser == "careful":
        assert fast_parser == ("fast" if last_numeric else "careful")


def _is_number(cell: str) -> bool:
    try:
        return np.isfinite(float(cell))
    except ValueError:
        return False


@pytest.mark.parametrize(
    ("bad_line", "message"),
    [
        ("b,0.5,0,0,1,7", r":4: long row: expected 5 cells as in the header, got 6"),
        ("b,0.5,0,0", r":4: short row: expected 5 cells as in the header, got 4"),
        (" ,0.5,0,0,1", r":4: column 'node': empty node name"),
    ],
)
def test_node_files_the_fast_path_declines_get_the_careful_readers_message(bad_line, message):
    # numpy ignores extra cells when it reads some columns: the delimiter count catches them.
    text = f"node,time,rx,ry,rz\na,0,0,0,1\nb,0,0,0,1\n{bad_line}\na,1,0,0,2\n"
    with pytest.raises(InputDataError, match=message):
        read(text, euler="XYZ", degrees=True)


@pytest.mark.parametrize("node", ["", "node,"])
@pytest.mark.parametrize("separator", ["\x1c", "\x1f"])
def test_a_separator_byte_next_to_a_number_is_refused_on_either_path(node, separator):
    # numpy would take \x1c-\x1f for blanks around a number; the careful reader refuses the cell.
    name = "a," if node else ""
    text = f"{node}time,qx,qy,qz,qw\n{name}0,0,0,0,1{separator}\n{name}1,0,0,0,1\n"
    shown = re.escape(repr(f"1{separator}"))
    with pytest.raises(InputDataError, match=rf"^t\.csv:2: column 'qw': {shown} is not a number"):
        read(text)


@pytest.mark.parametrize(
    ("bad_line", "message"),
    [
        ("0.5,0,0,1,7,8", r":4: long row: expected 5 cells as in the header, got 6"),
        ("0.5,0,0,1", r":4: short row: expected 5 cells as in the header, got 4"),
    ],
)
def test_rows_of_the_wrong_width_are_found_when_an_ignored_column_is_skipped(bad_line, message):
    # quatconv ignores 'gyro'; the fast path reads it (the last column) only so that numpy fails a row
    # without it, and counts the delimiters for a row with a cell too many.
    text = f"time,rx,ry,rz,gyro\n0,0,0,1,5\n0.25,0,0,1,5\n{bad_line}\n1,0,0,2,5\n"
    with pytest.raises(InputDataError, match=message):
        read(text, euler="XYZ", degrees=True)
    _, info = read("time,rx,ry,rz,gyro\n0,0,0,1,5\n1,0,0,2,5\n", euler="XYZ", degrees=True)
    assert info.parser == "fast"


def test_a_node_name_too_long_for_the_fast_path_is_read_whole():
    from quatconv.io.csv import fast as csv_fast

    long_name = "n" * csv_fast.LABEL_BYTES
    clip, info = read(f"node,time,qx,qy,qz,qw\n{long_name},0,0,0,0,1\nshort,0,0,0,0,1\n")
    assert info.parser == "careful"
    assert clip.nodes == [long_name, "short"]
    clip, info = read(f"node,time,qx,qy,qz,qw\n{long_name[1:]},0,0,0,0,1\n")
    assert (info.parser, clip.nodes) == ("fast", [long_name[1:]])


def test_large_file_takes_the_fast_path_and_keeps_precision(tmp_path):
    n = 50_000
    t = np.arange(n) / 1000.0 + 1e-7
    angles = np.column_stack([np.zeros(n), np.zeros(n), np.linspace(0, 90, n)])
    path = tmp_path / "big.csv"
    with path.open("w") as f:
        f.write("time,rx,ry,rz\n")
        np.savetxt(f, np.column_stack([t, angles]), fmt="%.9f", delimiter=",")
    clip, info = read_csv_with_info(path, reading=CsvReading(euler="XYZ", degrees=True))
    assert info.parser == "fast"
    np.testing.assert_allclose(clip.tracks[0].times, np.round(t, 9), rtol=0, atol=1e-12)
    assert clip.tracks[0].key_count == n
