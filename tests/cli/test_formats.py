"""`quatconv convert` on robot and SLAM logs as their tools write them (tests/data/formats and
tests/data/layouts, layouts quoted in tests/data/formats/SOURCES.md): one command each, no reshaping,
every rotation key within 1e-4 degrees of an independent scipy reading (tests/log_oracle.py), and the
read line naming the format; and the errors that name the option a format needs.
"""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests import gltf_readback, log_oracle, oracle
from tests.cli.runner import convert, invoke
from tests.log_oracle import FORMATS, LAYOUTS
from tests.paths import ROOT

# (fixture, extra options, the oracle's reading, what the read line says)
COMMANDS = {
    "tum groundtruth": (
        LAYOUTS / "tum_groundtruth.txt", (), lambda: log_oracle.tum(LAYOUTS / "tum_groundtruth.txt"),
        "format tum (TUM RGB-D trajectory: 'timestamp tx ty tz qx qy qz qw', recognised from its first lines)",
    ),
    "tum estimate": (
        LAYOUTS / "tum_estimate.txt", ("--format", "tum"), lambda: log_oracle.tum(LAYOUTS / "tum_estimate.txt"),
        "time column 'timestamp' in s (format tum)",
    ),
    "euroc ground truth": (
        LAYOUTS / "euroc_state_groundtruth_estimate0_data.csv", (),
        lambda: log_oracle.euroc(LAYOUTS / "euroc_state_groundtruth_estimate0_data.csv"),
        "time column 'timestamp' in ns (format euroc)",
    ),
    "euroc vicon": (
        LAYOUTS / "euroc_vicon0_data.csv", ("--format", "euroc"),
        lambda: log_oracle.euroc(LAYOUTS / "euroc_vicon0_data.csv"), "read as format euroc (EuRoC/ASL",
    ),
    "kitti times": (
        FORMATS / "kitti_00.txt", ("--times", FORMATS / "kitti_00_times.txt"),
        lambda: log_oracle.kitti(FORMATS / "kitti_00.txt", FORMATS / "kitti_00_times.txt"),
        "time column 'time' in s (format kitti: times from ",
    ),
    "kitti frame rate": (
        FORMATS / "kitti_00.txt", ("--frame-rate", "10"),
        lambda: log_oracle.kitti(FORMATS / "kitti_00.txt", frame_rate=10.0),
        "time column 'time' in frames at 10 fps (format kitti: row numbers)",
    ),
    **{
        f"ros1 {kind}": (
            FORMATS / f"ros1_{kind}.csv", (), (lambda kind=kind: log_oracle.ros1(FORMATS / f"ros1_{kind}.csv", kind)),
            f"rostopic echo -p CSV of {message}, recognised from its first lines",
        )
        for kind, message in (
            ("imu", "sensor_msgs/Imu"), ("pose", "geometry_msgs/PoseStamped"), ("odom", "nav_msgs/Odometry"),
            ("tf", "geometry_msgs/TransformStamped"),
        )
    },
    **{
        f"ros2 {kind}": (
            FORMATS / f"ros2_{kind}.csv", ("--message", message),
            (lambda kind=kind: log_oracle.ros2(FORMATS / f"ros2_{kind}.csv", kind.removesuffix("_no_arr"))),
            f"format ros2 (ros2 topic echo --csv of {message})",
        )
        for kind, message in (
            ("imu", "sensor_msgs/msg/Imu"), ("imu_no_arr", "sensor_msgs/msg/Imu"),
            ("pose", "geometry_msgs/msg/PoseStamped"), ("odom", "nav_msgs/msg/Odometry"),
            ("tf", "geometry_msgs/msg/TransformStamped"),
        )
    },
}  # fmt: skip


@pytest.mark.parametrize("case", COMMANDS)
def test_each_format_converts_in_one_command_as_scipy_reads_it(tmp_path, case):
    fixture, extra, expected, said = COMMANDS[case]
    src = shutil.copy(fixture, tmp_path / fixture.name)
    out = tmp_path / "out.glb"
    result = convert(src, "-o", out, *extra)
    assert result.exit_code == 0, result.output
    assert said in result.stderr
    log_oracle.check_output(out, expected())


def test_ros1_reads_the_bags_record_time_on_request(tmp_path):
    src = shutil.copy(FORMATS / "ros1_pose.csv", tmp_path / "pose.csv")
    out = tmp_path / "out.glb"
    result = convert(src, "-o", out, "--columns", "time=%time")
    assert result.exit_code == 0, result.output
    assert "time column '%time' in ns (from its name)" in result.stderr
    assert "read as format ros1 (rostopic echo -p CSV of geometry_msgs/PoseStamped" in result.stderr
    expected = log_oracle.ros1(FORMATS / "ros1_pose.csv", "pose", time_column="%time")
    log_oracle.check_output(out, expected)
    stamps = log_oracle.ros1(FORMATS / "ros1_pose.csv", "pose").times
    assert not np.allclose(expected.times, stamps, atol=1e-6), "the fixture's two times must differ"


def test_ros1_in_simulated_time_is_read_in_nanoseconds_not_taken_for_seconds(tmp_path):
    # header.stamp counts from the simulator's start (12 s in): no epoch tells the unit, the format does.
    src = shutil.copy(FORMATS / "ros1_pose_simtime.csv", tmp_path / "sim.csv")
    out = tmp_path / "out.glb"
    result = convert(src, "-o", out)
    assert result.exit_code == 0, result.output
    expected = log_oracle.ros1(FORMATS / "ros1_pose_simtime.csv", "pose")
    log_oracle.check_output(out, expected, start=expected.first_ns / 1e9)


def test_ros2_stamps_split_in_sec_and_nanosec_are_one_exact_time(tmp_path):
    # Rows cross a second: 1700000000,990... then 1700000001,00...; the nanoseconds are not a fraction.
    src = tmp_path / "imu.csv"
    src.write_text(
        "1700000000,990000000,imu,0,0,0,1,0,0,0\n"
        "1700000001,5000000,imu,0,0,0.6,0.8,0,0,0\n"
        "1700000001,20000000,imu,0.6,0,0,0.8,0,0,0\n"
    )
    out = tmp_path / "out.glb"
    result = convert(src, "-o", out, "--message", "geometry_msgs/msg/PoseStamped", "--time-offset", "none")
    assert result.exit_code == 3, "absolute epoch times are beyond float32: the offset is needed"
    result = convert(src, "-o", out, "--message", "geometry_msgs/msg/PoseStamped")
    assert result.exit_code == 0, result.output
    (channels,) = gltf_readback.animations(out).values()
    times = channels[("imu", "translation")][0]
    np.testing.assert_allclose(times, [0.0, 0.015, 0.030], atol=1e-7)


def test_body_frame_turns_kitti_camera_poses_into_a_glTF_camera_node(tmp_path):
    # docs/your-data.md's KITTI command: camera 0 (x right, y down, z forward) on both sides.
    out = tmp_path / "kitti.glb"
    result = convert(
        FORMATS / "kitti_00.txt", "-o", out, "--times", FORMATS / "kitti_00_times.txt",
        "--source-frame", "x,-y,-z", "--body-frame", "x,-y,-z",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "; source frame x,-y,-z (glTF x,y,z = source x,-y,-z)" in result.stderr
    assert "; body frame x,-y,-z (node x,y,z = sensor x,-y,-z)" in result.stderr
    poses = log_oracle.kitti(FORMATS / "kitti_00.txt", FORMATS / "kitti_00_times.txt")
    flip = Rotation.from_matrix(np.diag([1.0, -1.0, -1.0]))  # B, its own inverse and transpose
    expected = flip * poses.rotations * flip  # B R B^T
    (channels,) = gltf_readback.animations(out).values()
    rotations, translations = channels[("kitti_00", "rotation")][1], channels[("kitti_00", "translation")][1]
    assert oracle.max_angle_deg(rotations, expected) < 1e-4
    assert oracle.max_angle_deg(rotations[:1], Rotation.identity(1)) < 1e-4, (
        "the first pose is the camera at rest"
    )
    np.testing.assert_allclose(translations, poses.positions * [1, -1, -1], atol=1e-6)


def test_body_frame_with_a_source_frame_gives_W_R_B_transposed(tmp_path):
    # docs/your-data.md: a model facing +Z that flies the KITTI trajectory, looking where the camera looks.
    out = tmp_path / "car.glb"
    result = convert(
        FORMATS / "kitti_00.txt", "-o", out, "--frame-rate", "10", "--source-frame", "x,-y,-z",
        "--body-frame", "-x,-y,z",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    poses = log_oracle.kitti(FORMATS / "kitti_00.txt", frame_rate=10.0)
    world = Rotation.from_matrix(np.diag([1.0, -1.0, -1.0]))
    body = Rotation.from_matrix(np.diag([-1.0, -1.0, 1.0]))
    (channels,) = gltf_readback.animations(out).values()
    rotations = channels[("kitti_00", "rotation")][1]
    assert oracle.max_angle_deg(rotations, world * poses.rotations * body.inv()) < 1e-4
    front = Rotation.from_quat(rotations[0]).apply([0, 0, 1])
    np.testing.assert_allclose(front, [0, 0, -1], atol=1e-6)  # along the camera's view, glTF -Z


def test_body_frame_alone_is_q_times_c(tmp_path):
    out = tmp_path / "tum.glb"
    result = convert(LAYOUTS / "tum_groundtruth.txt", "-o", out, "--body-frame", "y,z,x")
    assert result.exit_code == 0, result.output
    c = Rotation.from_matrix([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]]).inv()  # node -> sensor, B^T
    expected = log_oracle.tum(LAYOUTS / "tum_groundtruth.txt")
    (channels,) = gltf_readback.animations(out).values()
    assert oracle.max_angle_deg(channels[("tum_groundtruth", "rotation")][1], expected.rotations * c) < 1e-4
    np.testing.assert_allclose(channels[("tum_groundtruth", "translation")][1], expected.positions, atol=1e-6)


def test_a_left_handed_body_frame_is_refused_naming_the_world_side_option(tmp_path):
    result = convert(LAYOUTS / "tum_groundtruth.txt", "-o", tmp_path / "o.glb", "--body-frame", "x,y,-z")
    assert result.exit_code == 2
    assert (
        "body frame map x,y,-z is left-handed (determinant -1) and the source frame is not" in result.stderr
    )
    assert "--source-frame with --allow-mirror" in result.stderr
    assert not (tmp_path / "o.glb").exists()


def test_kitti_without_times_is_an_error_naming_both_options(tmp_path):
    result = convert(FORMATS / "kitti_00.txt", "-o", tmp_path / "o.glb")
    assert result.exit_code == 2
    assert "kitti_00.txt: KITTI poses hold no times: give them with --times FILE" in result.stderr
    assert "or give their rate with --frame-rate FPS" in result.stderr
    assert not (tmp_path / "o.glb").exists()


def test_kitti_times_must_match_the_poses_and_increase(tmp_path):
    short = tmp_path / "times.txt"
    short.write_text("0.0\n0.1\n")
    result = convert(FORMATS / "kitti_00.txt", "-o", tmp_path / "o.glb", "--times", short)
    assert result.exit_code == 3
    assert f"{short}: 2 times for the 8 poses of " in result.stderr
    short.write_text("0.0\n0.1\n0.1\n")
    result = convert(FORMATS / "kitti_00.txt", "-o", tmp_path / "o.glb", "--times", short)
    assert f"{short}:3: time 0.1 is not after the one before it (0.1, line 2)" in result.stderr
    assert not (tmp_path / "o.glb").exists()


def test_kitti_times_are_a_file_the_conversion_read(tmp_path):
    depfile = tmp_path / "out.d"
    times = shutil.copy(FORMATS / "kitti_00_times.txt", tmp_path / "times.txt")
    result = convert(
        FORMATS / "kitti_00.txt", "-o", tmp_path / "o.glb", "--times", times, "--depfile", depfile
    )
    assert result.exit_code == 0, result.output
    assert str(times) in depfile.read_text()
    refused = convert(FORMATS / "kitti_00.txt", "-o", tmp_path / "o.glb", "--times", tmp_path / "o.glb")
    assert refused.exit_code != 0


def test_ros2_without_its_message_type_is_an_error_naming_message(tmp_path):
    result = convert(FORMATS / "ros2_imu.csv", "-o", tmp_path / "o.glb")
    assert result.exit_code == 2
    assert "ros2_imu.csv: `ros2 topic echo --csv` does not write the message type" in result.stderr
    assert (
        "its rows have 40 cells, as sensor_msgs/msg/Imu has: name the type with --message TYPE"
        in result.stderr
    )
    wrong = convert(
        FORMATS / "ros2_tf.csv", "-o", tmp_path / "o.glb", "--message", "geometry_msgs/msg/PoseStamped"
    )
    assert wrong.exit_code == 3
    assert (
        "ros2_tf.csv:1: a `ros2 topic echo --csv` row of geometry_msgs/msg/PoseStamped has 10 cells"
        in wrong.stderr
    )


def test_ros2_nanoseconds_out_of_range_name_the_line(tmp_path):
    src = tmp_path / "pose.csv"
    src.write_text("5,0,map,0,0,0,0,0,0,1\n5,1000000000,map,0,0,0,0,0,0,1\n")
    result = convert(
        src, "-o", tmp_path / "o.glb", "--format", "ros2", "--message", "geometry_msgs/PoseStamped"
    )
    assert result.exit_code == 3
    assert (
        "pose.csv:2: column 'header.stamp.nanosec': 1000000000 is not in [0, 1,000,000,000)" in result.stderr
    )
    src.write_text("5,0,map,0,0,0,0,0,0,1\n5,0.5,map,0,0,0,0,0,0,1\n")
    result = convert(src, "-o", tmp_path / "o.glb", "--message", "geometry_msgs/PoseStamped")
    assert "pose.csv:2: column 'header.stamp.nanosec': '0.5' is not a whole number" in result.stderr


@pytest.mark.parametrize(
    "args, said",
    [
        (("--format", "tumm"), "'tumm' is not a format quatconv knows; known: tum, euroc, kitti, ros1, ros2"),
        (("--message", "std_msgs/msg/String"), "'std_msgs/msg/String' is not a message quatconv reads; known:"),
        (("--format", "tum", "--message", "sensor_msgs/msg/Imu"), "--message is for --format ros2; this is --format tum"),
        (("--format", "ros1", "--times", FORMATS / "kitti_00_times.txt"), "--times is for --format kitti"),
        (("--times", FORMATS / "kitti_00_times.txt", "--frame-rate", "10"), "give one"),
    ],
)  # fmt: skip
def test_format_options_that_do_not_fit_are_usage_errors(tmp_path, args, said):
    result = convert(FORMATS / "kitti_00.txt", "-o", tmp_path / "o.glb", *args)
    assert result.exit_code == 2
    assert said in result.stderr


def test_a_forced_format_checks_the_file_is_its_layout(tmp_path):
    for name, fixture, said in (
        ("tum", FORMATS / "kitti_00.txt", "kitti_00.txt:1: a TUM trajectory has 8 numbers a row"),
        (
            "euroc",
            LAYOUTS / "tum_groundtruth.txt",
            "an ASL data.csv with a pose starts with a comment header",
        ),
        (
            "kitti",
            LAYOUTS / "tum_estimate.txt",
            "tum_estimate.txt:1: a KITTI pose is 12 numbers separated by blanks",
        ),
        ("ros1", FORMATS / "ros2_pose.csv", "ros2_pose.csv:1: `rostopic echo -p` of sensor_msgs/Imu"),
    ):
        result = convert(fixture, "-o", tmp_path / "o.glb", "--format", name, "--frame-rate", "10")
        assert result.exit_code == 3, (name, result.output)
        assert said in result.stderr, name


def test_a_headerless_tum_estimate_suggests_the_format(tmp_path):
    result = convert(LAYOUTS / "tum_estimate.txt", "-o", tmp_path / "o.glb")
    assert result.exit_code == 3
    assert "or, for a TUM or evo trajectory (timestamp tx ty tz qx qy qz qw), --format tum" in result.stderr


def test_inspect_takes_the_format_options(tmp_path):
    result = invoke("inspect", FORMATS / "ros2_pose.csv", "--message", "geometry_msgs/msg/PoseStamped")
    assert result.exit_code == 0, result.output
    assert "format ros2 (ros2 topic echo --csv of geometry_msgs/msg/PoseStamped)" in result.stdout
    result = invoke(
        "inspect", FORMATS / "kitti_00.txt", "--format", "kitti", "--times", FORMATS / "kitti_00_times.txt"
    )
    assert result.exit_code == 0, result.output
    assert "format kitti (KITTI odometry poses" in result.stdout
    refused = invoke("inspect", FORMATS / "kitti_00.txt", "--format", "nope")
    assert refused.exit_code == 2 and "known: tum, euroc, kitti, ros1, ros2" in refused.stderr


def _your_data_commands() -> list[tuple[list[str], str]]:
    """Each `$ quatconv ...` command of docs/your-data.md that reads a log format, and the lines it is
    shown to print (the other sections' commands are checked by their own tests: test_motive.py...)."""
    text = (ROOT / "docs" / "your-data.md").read_text()
    found = []
    for block in re.findall(r"```\n(\$ quatconv .*?)\n```", text, re.S):
        for command, output in re.findall(r"\$ quatconv ([^\n]*)\n(.*?)(?=\n\$ |\Z)", block, re.S):
            if "read as format " in output:
                found.append((command.split(), output))
    return found


def test_your_data_page_shows_what_each_command_prints(tmp_path):
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "data").symlink_to(ROOT / "tests" / "data")
    commands = _your_data_commands()
    named = {name for _, output in commands for name in re.findall(r"read as format (\w+)", output)}
    assert named == {"tum", "euroc", "kitti", "ros1", "ros2"}
    for command, output in commands:
        result = invoke(*command, cwd=tmp_path)
        assert result.exit_code == 0, result.output
        assert result.stderr.strip() == output, " ".join(command)


def test_inspect_reads_the_time_unit_the_file_gives_unless_one_is_typed():
    # The default --time-unit s was passed on as typed: a `[ns]` column and a format's ns read as seconds.
    for fixture, said in (
        (LAYOUTS / "euroc_vicon0_data.csv", "time column 'timestamp [ns]' in ns (from its name)"),
        (
            FORMATS / "ros1_tf.csv",
            "time column 'field.header.stamp' in ns (format ros1: the message's header.stamp)",
        ),
    ):
        result = invoke("inspect", fixture)
        assert result.exit_code == 0, result.output
        assert said in result.stdout
    typed = invoke("inspect", FORMATS / "ros1_tf.csv", "--time-unit", "us")
    assert "time column 'field.header.stamp' in us" in typed.stdout


def test_a_format_named_or_implied_on_another_formats_file_says_which_it_is(tmp_path):
    """--message implies ros2; a ROS 1 log given it fails ros2's cell count, and the message says what
    the file is and which option to drop, rather than only that a row has 41 cells."""
    result = convert(FORMATS / "ros1_imu.csv", "-o", tmp_path / "o.glb", "--message", "sensor_msgs/msg/Imu")
    assert result.exit_code == 3, result.output
    assert (
        "ros1_imu.csv:1: a `ros2 topic echo --csv` row of sensor_msgs/msg/Imu has 40 or 16" in result.stderr
    )
    assert (
        "; the file's first lines are those of another format, ros1 (rostopic echo -p CSV of Imu, PoseStamped, "
        "Odometry or TransformStamped messages): say --format ros1 without --message sensor_msgs/msg/Imu, or "
        "leave the format out to have it recognised"
    ) in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_named_format_missing_an_option_on_another_formats_file_says_which_it_is(tmp_path):
    """--format ros2 on a ROS 1 log first lacks --message: saying only that would send the user to add
    one and meet the cell count next; the file is a ROS 1 log, and the message says so (still exit 2)."""
    result = convert(FORMATS / "ros1_imu.csv", "-o", tmp_path / "o.glb", "--format", "ros2")
    assert result.exit_code == 2, result.output
    assert "ros1_imu.csv: `ros2 topic echo --csv` does not write the message type" in result.stderr
    assert (
        "; the file's first lines are those of another format, ros1 (rostopic echo -p CSV of Imu, PoseStamped, "
        "Odometry or TransformStamped messages): say --format ros1, or leave the format out to have it recognised"
    ) in result.stderr
    assert list(tmp_path.iterdir()) == []
