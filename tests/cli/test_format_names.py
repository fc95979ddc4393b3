"""`--format NAME` for the formats recognised by their header or their first line: motive, plotjuggler,
sensorlogger, sensorlog, phyphox (fixtures in tests/data/formats and tests/data/apps, layouts quoted in
their SOURCES.md). Named on its own export, each gives the file that recognition gives; named on another
layout, each is exit 3 at the file's first line saying what it expected; and a file that another format
recognises beyond doubt (a Motive export, a TUM ground truth) is not read as the format named."""

from __future__ import annotations

import shutil

import pytest

from tests.cli.runner import convert, invoke
from tests.log_oracle import FORMATS, LAYOUTS
from tests.oracle_apps import APPS_DATA

# name -> (its own export, options it needs, what the read line says of it when named)
EXPORTS = {
    "motive": (
        FORMATS / "motive_quaternion.csv", ("--on-invalid", "drop"),
        "read as Motive CSV export (Format Version 1.23, take 'wand_and_helmet', 120 fps",
    ),
    "plotjuggler": (APPS_DATA / "plotjuggler.csv", (), "read as PlotJuggler export (as told): quaternion"),
    "sensorlogger": (
        APPS_DATA / "sensorlogger_Orientation.csv", (), "read as Sensor Logger export (as told): quaternion"
    ),
    "sensorlog": (APPS_DATA / "sensorlog.csv", (), "read as SensorLog export (as told): quaternion"),
    "phyphox": (APPS_DATA / "phyphox_Orientation.csv", (), "read as phyphox export (as told): quaternion"),
}  # fmt: skip


@pytest.mark.parametrize("name", EXPORTS)
def test_a_named_format_reads_its_export_as_recognition_does(tmp_path, name):
    fixture, extra, said = EXPORTS[name]
    src = shutil.copy(fixture, tmp_path / fixture.name)
    recognised = convert(src, "-o", tmp_path / "recognised.glb", *extra)
    named = convert(src, "-o", tmp_path / "named.glb", "--format", name, *extra)
    assert recognised.exit_code == 0, recognised.output
    assert named.exit_code == 0, named.output
    assert said in named.stderr
    assert (tmp_path / "named.glb").read_bytes() == (tmp_path / "recognised.glb").read_bytes()


# plot reads with read_keyframes and the reading options of inspect, whose run for every name is in the
# fast tier; plot then draws a matplotlib figure (0.3 to 0.8 s each). So one name checks plot's --format
# in `make test-fast`, and the other names' plots are marked slow: `make test` plots every name.
PLOT_IN_THE_FAST_TIER = "sensorlog"
COMMANDS_AND_NAMES = [
    pytest.param(
        command,
        name,
        id=f"{name}-{command}",
        marks=[pytest.mark.slow] if command == "plot" and name != PLOT_IN_THE_FAST_TIER else [],
    )
    for name in EXPORTS
    for command in ("inspect", "plot")
]


@pytest.mark.parametrize(("command", "name"), COMMANDS_AND_NAMES)
def test_inspect_and_plot_take_every_format_name(tmp_path, command, name):
    fixture, extra, said = EXPORTS[name]
    out = ("-o", tmp_path / "plot.png") if command == "plot" else ()
    result = invoke(command, fixture, "--format", name, *extra, *out)
    assert result.exit_code == 0, result.output
    if command == "inspect":
        assert said.removeprefix("read as ") in result.stdout


# (name, a file of another layout, where and what the error says)
WRONG = [
    (
        "motive", LAYOUTS / "tum_estimate.txt",
        "tum_estimate.txt:1: not an OptiTrack Motive CSV export: its first line starts `Format Version,`, "
        "this one is '1305031098.6659",
    ),
    (
        "motive", APPS_DATA / "phyphox_Orientation.csv",
        "phyphox_Orientation.csv:1: not an OptiTrack Motive CSV export: its first line starts `Format Version,`",
    ),
    (
        "plotjuggler", APPS_DATA / "sensorlog.csv",
        "sensorlog.csv:1: the header (loggingTime(txt), ",
    ),
    (
        "plotjuggler", LAYOUTS / "tum_estimate.txt",
        "is not that of a PlotJuggler export: expected a first column `__time`, or `time` beside series",
    ),
    (
        "sensorlogger", APPS_DATA / "phyphox_Orientation.csv",
        "phyphox_Orientation.csv:1: the header (Time (s), w, x, y, z, Direct (°), Yaw (°), Pitch (°), Roll (°)) "
        "is not that of a Sensor Logger export: expected the columns time, seconds_elapsed, qz, qy, qx, qw, "
        "roll, pitch, yaw, in any order",
    ),
    (
        "sensorlog", APPS_DATA / "plotjuggler.csv",
        "plotjuggler.csv:1: the header (__time, ",
    ),
    (
        "sensorlog", LAYOUTS / "tum_estimate.txt",
        "is not that of a SensorLog export: expected the columns loggingTime(txt), "
        "motionTimestamp_sinceReboot(s), motionQuaternionX(R)",
    ),
    (
        "phyphox", APPS_DATA / "sensorlogger_Orientation.csv",
        "sensorlogger_Orientation.csv:1: the header (time, seconds_elapsed, ",
    ),
    (
        "phyphox", LAYOUTS / "tum_estimate.txt",
        "is not that of a phyphox export: expected the columns Time (s), w, x, y, z, Direct (°), Yaw (°), "
        "Pitch (°), Roll (°), in this order",
    ),
    # The file's own checks would pass (a TUM file may have any header): the file is another format's.
    (
        "tum", FORMATS / "motive_quaternion.csv",
        "motive_quaternion.csv:1: --format tum reads TUM RGB-D and evo trajectories: timestamp tx ty tz qx qy qz qw, "
        "separated by blanks; the file's first lines are those of another format, motive (OptiTrack Motive CSV "
        "export: rigid bodies, quaternion or Euler, units from its header rows): say --format motive, or leave "
        "the format out to have it recognised",
    ),
    (
        "phyphox", FORMATS / "motive_euler_xyz.csv",
        "motive_euler_xyz.csv:1: the header (Format Version, ",
    ),
    (  # after its comment lines, the file's first row
        "plotjuggler", LAYOUTS / "tum_groundtruth.txt",
        "tum_groundtruth.txt:4: the header (1305031098.6659 1.3604 ",
    ),
]  # fmt: skip


@pytest.mark.parametrize("name, fixture, said", WRONG, ids=[f"{n}-{f.name}" for n, f, _ in WRONG])
def test_a_named_format_refuses_a_file_of_another_layout_at_its_first_line(tmp_path, name, fixture, said):
    out = tmp_path / "o.glb"
    result = convert(fixture, "-o", out, "--format", name)
    assert result.exit_code == 3, result.output
    assert said in result.stderr
    assert not out.exists()


def test_an_unknown_format_name_lists_all_ten(tmp_path):
    known = "tum, euroc, kitti, ros1, ros2, motive, plotjuggler, sensorlogger, sensorlog, phyphox"
    for command, out in (
        ("convert", ("-o", tmp_path / "o.glb")),
        ("inspect", ()),
        ("plot", ("-o", tmp_path / "o.png")),
    ):
        result = invoke(command, FORMATS / "kitti_00.txt", *out, "--format", "optitrack")
        assert result.exit_code == 2, (command, result.output)
        assert f"'optitrack' is not a format quatconv knows; known: {known}\n" in result.stderr, command


def test_the_help_lists_every_format_name():
    result = invoke("convert", "--help")
    flat = " ".join(result.output.split())
    assert "tum, euroc, kitti, ros1, ros2, motive, plotjuggler, sensorlogger, sensorlog, phyphox" in flat
