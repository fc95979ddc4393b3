"""io/motive.py: an OptiTrack Motive CSV export's header rows, read into the CSV reader's wide layout."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quatconv import InputDataError, UsageError, read_csv_with_info
from quatconv.io import motive
from quatconv.io.csv.text import CsvSource
from quatconv.options import CsvReading

FORMATS = Path(__file__).resolve().parents[2] / "data" / "formats"


def export(
    rows: list[str],
    rotation_type: str = "Quaternion",
    units: str | None = "Millimeters",
    version: str = "1.23",
    names: tuple[str, ...] = ("Wand",),
) -> str:
    """A Motive export of rigid bodies (Rotation, Position, Mean Marker Error each) and one marker."""
    axes = ["X", "Y", "Z"] if rotation_type != "Quaternion" else ["X", "Y", "Z", "W"]
    preamble = (
        f"Format Version,{version},Take Name,t,Export Frame Rate,100.000000,Rotation Type,{rotation_type}"
    )
    preamble += f",Length Units,{units}" if units is not None else ""
    per = len(axes) + 4
    header = [
        ",Type," + ",".join(["Rigid Body"] * per * len(names) + ["Marker"] * 3),
        ",Name," + ",".join([n for n in names for _ in range(per)] + ["Wand:Marker1"] * 3),
        ",ID," + ",".join([str(k + 1) for k in range(len(names)) for _ in range(per)] + ['"1:1"'] * 3),
        ",,"
        + ",".join(
            (["Rotation"] * len(axes) + ["Position"] * 3 + ["Mean Marker Error"]) * len(names)
            + ["Position"] * 3
        ),
        "Frame,Time (Seconds)," + ",".join((axes + ["X", "Y", "Z", ""]) * len(names) + ["X", "Y", "Z"]),
    ]
    return "\n".join([preamble, "", *header, *rows]) + "\n"


def read(text: str, **reading):
    notes: list[tuple[str, str]] = []
    stream = io.BytesIO(text.encode())
    stream.name = "take.csv"
    length_unit = reading.pop("length_unit", None)
    clip, info = read_csv_with_info(
        stream,
        reading=CsvReading(**reading),
        on_warning=lambda c, m: notes.append((c, m)),
        length_unit=length_unit,
    )
    return clip, info, notes


def test_detect_reads_the_first_line_only():
    assert motive.detect(b"Format Version,1.23,Take Name,x\n")
    assert motive.detect(b"\xef\xbb\xbfFormat Version,1.24\r\n")
    assert not motive.detect(b"time,qx,qy,qz,qw\n") and not motive.detect(b"# Format Version,1.23\n")


def test_the_axis_row_becomes_a_wide_header_on_its_own_line():
    text = export(["0,0.000000,0,0,0,1,1000,2000,3000,0.0001,1,2,3"])
    adapted = motive.adapt(CsvSource("take.csv", text.encode()))
    lines = adapted.source.data.decode().split("\n")
    assert lines[:6] == [""] * 6  # the preamble, the blank line and the header rows: blank, line numbers kept
    assert lines[6] == "Frame,Time (Seconds),Wand:qx,Wand:qy,Wand:qz,Wand:qw,Wand:tx,Wand:ty,Wand:tz,,,,"
    assert lines[7] == "0,0.000000,0,0,0,1,1000,2000,3000,0.0001,1,2,3"
    assert adapted.bodies == ["Wand"] and adapted.ignored == {"Marker": ["Wand:Marker1"]}
    assert adapted.length_unit == "mm" and adapted.frame_rate == 100.0 and adapted.euler is None


def test_a_quaternion_export_reads_as_one_node_per_rigid_body_in_metres():
    rows = ["0,0.00,0,0,0,1,1000,2000,3000,0.0001,0,0,0.6,0.8,5,5,5,0.0001,1,2,3",
            "1,0.01,0,0,0.6,0.8,1000,2000,3500,0.0001,0,0,0,-1,5,5,5,0.0001,1,2,3"]  # fmt: skip
    clip, info, notes = read(export(rows, names=("Wand", "Head")))
    assert clip.nodes == ["Wand", "Head"] and info.format == "motive" and info.length_unit == "mm"
    tracks = {(t.node, t.path): t for t in clip.tracks}
    np.testing.assert_allclose(tracks[("Wand", "translation")].values, [[1, 2, 3], [1, 2, 3.5]])
    np.testing.assert_allclose(tracks[("Head", "rotation")].values, [[0, 0, 0.6, 0.8], [0, 0, 0, 1]])
    assert [code for code, _ in notes] == ["I-COLUMNS-IGNORED"]


@pytest.mark.parametrize("order", ["XYZ", "ZXY", "YZX"])
def test_euler_angles_are_degrees_in_motives_relative_order(order):
    angles = np.array([[10.0, -20.0, 30.0], [95.0, 40.0, -120.0]])  # about X, Y, Z
    rows = [f"{k},{k / 100},{a[0]},{a[1]},{a[2]},0,0,0,0.0001,1,2,3" for k, a in enumerate(angles)]
    clip, info, _ = read(export(rows, rotation_type=order))
    assert info.euler == order and info.degrees is True
    # Relative (intrinsic): scipy's upper-case sequence, with the angles in the order of its letters.
    expected = Rotation.from_euler(order, angles[:, ["XYZ".index(c) for c in order]], degrees=True)
    got = Rotation.from_quat(clip.tracks[0].values)
    assert np.degrees((got.inv() * expected).magnitude()).max() < 1e-9


def test_euler_given_wins_over_the_header_with_a_warning():
    rows = ["0,0,10,0,0,0,0,0,0.0001,1,2,3"]
    _, info, notes = read(export(rows, rotation_type="XYZ"), euler="xyz")
    assert info.euler == "xyz"
    assert ("W-FORMAT-OVERRIDDEN", "take.csv: --euler xyz reads the angles in that sequence; the Motive header "
            "says Rotation Type XYZ (intrinsic XYZ)") in notes  # fmt: skip


@pytest.mark.parametrize(
    ("text", "error", "message"),
    [
        (export(["0,0,0,0,0,1,0,0,0,0,1,2,3"], units="Furlongs"), InputDataError,
         "take.csv:1: the Motive header has Length Units 'Furlongs', not a unit quatconv knows; give the "
         "positions' unit with --length-unit mm|cm|m|in|ft"),
        (export(["0,0,0,0,0,1,0,0,0,0,1,2,3"], units=None), InputDataError,
         "take.csv:1: the Motive header has no Length Units; give the positions' unit with --length-unit"),
        (export(["0,0,0,0,0,0,0,0,1,2,3"], rotation_type="Euler"), InputDataError,
         "take.csv:1: Rotation Type 'Euler': expected Quaternion or an Euler order (XYZ, XZY"),
        (export(["0,0,0,0,0,1,0,0,0,0,1,2,3"], version="1.1"), InputDataError,
         "take.csv:1: Motive CSV Format Version 1.1: quatconv reads the layout of Format Version 1.2 and later"),
        ("Format Version,1.23\n\n,Type,Rigid Body\n,Name,Wand\nFrame,Time (Seconds),X\n0,0,0\n", InputDataError,
         "take.csv:5: a Motive export has header rows Type, Name, ID and a quantity row above `Frame,Time "
         "(Seconds),...`; missing: the quantity row"),
        ("Format Version,1.23\n\n,Type,Marker,Marker,Marker\n,Name,M1,M1,M1\n,ID,1,1,1\n,,Position,Position,Position\n"
         "Frame,Time (Seconds),X,Y,Z\n0,0,1,2,3\n", InputDataError,
         "take.csv:7: the Motive export holds no Rigid Body columns (Marker 'M1'); quatconv reads rigid bodies'"),
        ("Format Version,1.23\n" + "\n" * 40, InputDataError,
         "take.csv: a Motive export (its first line starts `Format Version,`) has the row `Frame,Time (Seconds),...`"),
    ],
)  # fmt: skip
def test_a_header_that_cannot_be_read_says_why(text, error, message):
    with pytest.raises(error) as caught:
        read(text)
    assert str(caught.value).startswith(message)


def test_a_length_unit_given_reads_an_export_whose_header_has_none():
    clip, info, _ = read(export(["0,0,0,0,0,1,10,20,30,0,1,2,3"], units=None), length_unit="cm")
    assert info.length_unit == "cm" and info.length_why == "given"
    np.testing.assert_allclose(clip.tracks[1].values, [[0.1, 0.2, 0.3]])


def test_header_and_delimiter_do_not_apply():
    text = export(["0,0,0,0,0,1,0,0,0,0,1,2,3"])
    with pytest.raises(UsageError, match=r"take\.csv: --header is for files without a header"):
        read(text, header=("time", "qx"))
    with pytest.raises(UsageError, match=r"take\.csv: a Motive export is comma-separated"):
        read(text, delimiter=";")


def test_a_body_name_with_a_comma_is_kept_whole():
    text = export(["0,0,0,0,0,1,0,0,0,0,1,2,3"]).replace(
        ",Wand,Wand,Wand,Wand,Wand,Wand,Wand,Wand,",
        ',"Wand, left","Wand, left","Wand, left","Wand, left","Wand, left","Wand, left","Wand, left","Wand, left",',
    )
    clip, _, _ = read(text)
    assert clip.nodes == ["Wand, left"]


def test_an_error_in_the_rows_names_the_files_own_line():
    text = export(["0,0,0,0,0,1,0,0,0,0,1,2,3", "1,abc,0,0,0,1,0,0,0,0,1,2,3"])
    with pytest.raises(
        InputDataError, match=r"^take.csv:9: column 'Time \(Seconds\)': 'abc' is not a number"
    ):
        read(text)


def test_read_forces_the_format_and_refuses_another_file():
    clip, info = read_csv_with_info(
        FORMATS / "motive_quaternion.csv",
        reading=CsvReading(on_invalid="drop", format="motive"),
        on_warning=lambda c, m: None,
    )
    assert info.format == "motive" and clip.nodes == ["Wand", "Helmet"]
    with pytest.raises(
        InputDataError, match=r":1: not an OptiTrack Motive CSV export: its first line starts"
    ):
        read_csv_with_info(io.BytesIO(b"time,qx,qy,qz,qw\n0,0,0,0,1\n"), reading=CsvReading(format="motive"))


def test_crlf_and_a_bom_read_as_the_same_export():
    text = export(["0,0,0,0,0,1,1000,0,0,0,1,2,3", "1,0.01,0,0,0.6,0.8,2000,0,0,0,1,2,3"])
    plain, _, _ = read(text)
    windows, _, _ = read("\ufeff" + text.replace("\n", "\r\n"))
    for one, other in zip(plain.tracks, windows.tracks, strict=True):
        np.testing.assert_array_equal(one.values, other.values)
