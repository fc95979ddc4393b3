"""`quatconv convert IN -o OUT.csv`: real glTF files -> CSV -> quatconv's CSV reader gives back the same
rotations, times, translations and scales; option rules; what CSV cannot hold (stdout in a real process:
tests/e2e/test_export.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from quatconv.core.interpolate import sample
from quatconv.core.model import Clip, Track
from quatconv.core.rotations import angle_between, from_axis_angle
from quatconv.io.csv.reader import read_csv
from quatconv.io.gltf.reader import read_gltf, read_gltf_document
from quatconv.io.gltf.writer import write_gltf
from quatconv.options import CsvReading, MotionOptions
from tests.cli.runner import convert
from tests.paths import FIXTURES, REAL_GLTF

REAL = REAL_GLTF
ROUND_TRIP_DEG = 1e-6
OUTPUTS = [
    ("quat", []),
    ("euler", ["--euler", "ZYX", "--degrees"]),
    ("euler", ["--euler", "zxz", "--radians"]),
    ("axis-angle", ["--degrees"]),
    ("rotvec", []),
    ("matrix", []),
]
REST = {"rotation": [0.0, 0.0, 0.0, 1.0], "translation": [0.0, 0.0, 0.0], "scale": [1.0, 1.0, 1.0]}


def exportable(path: Path) -> list[str]:
    """Names of the file's animations with a rotation, translation or scale channel."""
    return [c.name for c in read_gltf(path) if any(t.path != "weights" for t in c.tracks)]


CASES = [
    (path, name)
    for path in sorted(REAL.rglob("*.gl*"))
    if path.suffix in (".gltf", ".glb")
    for name in exportable(path)[:1]
]


def read_back(path: Path, rotation: str, flags: list[str]) -> Clip:
    euler = flags[flags.index("--euler") + 1] if "--euler" in flags else None
    degrees = None
    if rotation in ("euler", "axis-angle", "rotvec"):
        degrees = "--degrees" in flags
    reading = CsvReading(euler=euler, degrees=degrees)
    return read_csv(
        str(path), reading=reading, motion=MotionOptions(max_step=0), on_warning=lambda c, m: None
    )


@pytest.mark.parametrize(("rotation", "flags"), OUTPUTS, ids=[" ".join([r, *f]) for r, f in OUTPUTS])
@pytest.mark.parametrize(("source", "animation"), CASES, ids=[f"{p.parent.name}/{p.name}" for p, _ in CASES])
def test_real_gltf_round_trips_through_csv(tmp_path, source, animation, rotation, flags):
    out = tmp_path / "out.csv"
    result = convert(source, "-o", out, "--animation", animation, "--rotation", rotation, *flags)
    assert result.exit_code == 0, result.output
    assert "read it back with" in result.stderr or rotation in ("quat", "matrix")
    doc, animations = read_gltf_document(source)
    clip = next(a.clip for a in animations if a.clip.name == animation)
    back = read_back(out, rotation, flags)
    tracks = [t for t in clip.tracks if t.path != "weights"]
    names = [t.node for t in {t.target: t for t in tracks}.values()]
    paths = {t.path for t in tracks} | {"rotation"}
    worst = 0.0
    for target in dict.fromkeys(t.target for t in tracks):
        own = {t.path: t for t in tracks if t.target == target}
        name = next(iter(own.values())).node
        written = name if names.count(name) == 1 else f"{name}#{target}"
        union = np.unique(np.concatenate([t.times for t in own.values()]))
        for path in paths:
            got = next(t for t in back.tracks if t.node == written and t.path == path)
            np.testing.assert_array_equal(got.times.astype(np.float32), union.astype(np.float32))
            if path in own:
                expected = sample(own[path], union)
            else:
                expected = np.tile(doc.json["nodes"][target].get(path, REST[path]), (union.size, 1))
            if path == "rotation":
                expected = expected / np.linalg.norm(expected, axis=1, keepdims=True)
                worst = max(worst, float(angle_between(got.values, expected, degrees=True).max()))
            else:
                np.testing.assert_allclose(
                    got.values, expected, rtol=6e-8, atol=1e-300
                )  # float32 data: half an ulp
                np.testing.assert_array_equal(got.values.astype(np.float32), expected.astype(np.float32))
    assert worst < ROUND_TRIP_DEG


def test_euler_csv_rewritten_keeps_its_convention_and_rotations(tmp_path):
    src = FIXTURES / "door_euler.csv"
    out = tmp_path / "door.csv"
    result = convert(src, "-o", out, "--euler", "XYZ", "--degrees", "--rotation", "euler")
    assert result.exit_code == 0, result.output
    assert "read it back with --euler XYZ --degrees --max-step 0" in result.stderr
    original = read_csv(str(src), reading=CsvReading(euler="XYZ", degrees=True))
    back = read_csv(str(out), reading=CsvReading(euler="XYZ", degrees=True), motion=MotionOptions(max_step=0))
    np.testing.assert_array_equal(back.tracks[0].times, original.tracks[0].times)
    assert (
        angle_between(back.tracks[0].values, original.tracks[0].values, degrees=True).max() < ROUND_TRIP_DEG
    )
    # Other conventions for the output: --out-euler and --out-radians.
    other = tmp_path / "door_zyx.csv"
    result = convert(src, "-o", other, "--euler", "XYZ", "--degrees", "--rotation", "euler", "--out-euler", "zyx",
                 "--out-radians")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert other.read_text().startswith("time,node,rx,ry,rz\n")
    zyx = read_csv(
        str(other), reading=CsvReading(euler="zyx", degrees=False), motion=MotionOptions(max_step=0)
    )
    assert angle_between(zyx.tracks[0].values, original.tracks[0].values, degrees=True).max() < ROUND_TRIP_DEG


def test_a_720_degree_turn_exports_as_continuous_angles(tmp_path):
    times = np.linspace(0.0, 4.0, 17)
    q = from_axis_angle(np.tile([0.0, 1.0, 0.0], (17, 1)), np.linspace(0.0, 720.0, 17), degrees=True)
    write_gltf(Clip("spin", [Track("top", "rotation", times, q)]), tmp_path / "spin.glb")
    out = tmp_path / "spin.csv"
    assert (
        convert(
            tmp_path / "spin.glb", "-o", out, "--rotation", "euler", "--euler", "XYZ", "--degrees"
        ).exit_code
        == 0
    )
    rows = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(2, 3, 4))
    assert np.abs(np.diff(rows, axis=0)).max() <= 45.0 + 1e-4
    np.testing.assert_allclose(rows[-1], [0.0, 720.0, 0.0], atol=1e-4)


def test_step_input_is_noted_in_the_read_back_options(tmp_path):
    clip = Clip("c", [Track("n", "rotation", [0.0, 1.0], [[0, 0, 0, 1], [0, 0, 0.5, 0.75**0.5]], "STEP")])
    write_gltf(clip, tmp_path / "step.glb")
    result = convert(tmp_path / "step.glb", "-o", tmp_path / "step.csv")
    assert result.exit_code == 0, result.output
    assert "read it back with --interpolation step" in result.stderr
    back = read_csv(str(tmp_path / "step.csv"), reading=CsvReading(interpolation="STEP"))
    assert back.tracks[0].interpolation == "STEP"
    stored = read_gltf(tmp_path / "step.glb")[0].tracks[0].values  # float32, as the CSV had it
    assert angle_between(back.tracks[0].values, stored, degrees=True).max() < ROUND_TRIP_DEG


def test_cubicspline_and_weights_get_warnings(tmp_path):
    source = REAL / "khronos" / "AnimatedTriangle.gltf"
    clip = read_gltf(source)[0]
    q = clip.tracks[0].values
    cubic = np.stack([np.zeros_like(q), q, np.zeros_like(q)], axis=1)
    write_gltf(
        Clip("c", [Track("n", "rotation", clip.tracks[0].times, cubic, "CUBICSPLINE")]), tmp_path / "c.glb"
    )
    result = convert(tmp_path / "c.glb", "-o", tmp_path / "c.csv")
    assert result.exit_code == 0, result.output
    assert "[W-CSV-INTERPOLATION]" in result.stderr
    morph = REAL / "assimp" / "AnimatedMorphCube" / "AnimatedMorphCube.gltf"
    result = convert(morph, "-o", tmp_path / "m.csv")
    assert result.exit_code == 3
    assert "[W-CSV-CHANNELS-LEFT-OUT]" in result.stderr
    assert "has no rotation, translation or scale channel to write as CSV" in result.stderr
    assert not (tmp_path / "m.csv").exists()


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["-o", "OUT.csv"], "a CSV holds one animation and 2 are selected (animation0, animation1)"),
        (["-o", "OUT.csv", "--animation", "animation0", "--rotation", "euler"], "--rotation euler needs the output's sequence"),
        (["-o", "OUT.csv", "--animation", "animation0", "--rotation", "euler", "--euler", "XYZ"], "needs the output's unit"),
        (["-o", "OUT.csv", "--animation", "animation0", "--rotation-storage", "short"], "--rotation-storage applies to glTF output"),
        (["-o", "OUT.glb", "--rotation", "matrix"], "--rotation applies to CSV output"),
        (["-o", "OUT.glb", "--euler", "XYZ"], "--euler applies to CSV input"),
        (["-o", "OUT.glb", "--to", "csv"], "--to csv does not match the output's extension (.glb)"),
        (["-o", "-", "--to", "gltf"], "a .gltf needs a .bin file beside it"),
    ],
)  # fmt: skip
def test_usage_errors_write_nothing(tmp_path, args, fragment):
    args = [str(tmp_path / a) if a.startswith("OUT.") else a for a in args]
    result = convert(REAL / "khronos" / "BoxAnimated.gltf", *args)
    assert result.exit_code == 2, result.output
    assert fragment in result.stderr
    assert result.stdout == ""
    assert list(tmp_path.iterdir()) == []


def test_a_node_name_csv_cannot_hold_is_unsupported(tmp_path):
    write_gltf(Clip("c", [Track(" hips", "rotation", [0.0], [[0, 0, 0, 1]])]), tmp_path / "n.glb")
    result = convert(tmp_path / "n.glb", "-o", tmp_path / "n.csv")
    assert result.exit_code == 4, result.output
    assert "node ' hips': a node name with a line break or leading or trailing space" in result.stderr
    assert not (tmp_path / "n.csv").exists()
