"""`quatconv convert --max-error ...`: keyframe reduction from the CLI, read back from the file on disk and
judged by independent evaluators (scipy's Slerp, glTF's Appendix C in spec_eval), plus the report,
--drop-constant and --verify (tests/e2e/test_reduce.py provokes its failure by corrupting the written file
in a real process).

Every test runs on both reduction walks, compiled and numpy (the walk_backend fixture)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial.transform import Rotation, Slerp

from tests import gltf_readback, spec_eval
from tests.cli.runner import convert
from tests.fast_tier import examples
from tests.paths import REAL_GLTF

pytestmark = pytest.mark.usefixtures("walk_backend")

REAL = REAL_GLTF


def piecewise_quats(segments: int, keys_each: int, seed: int) -> np.ndarray:
    """Constant angular velocity per segment: each piece is exactly one slerp."""
    rng = np.random.default_rng(seed)
    rot, out = Rotation.identity(), []
    for _ in range(segments):
        omega = rng.normal(size=3)
        omega *= np.radians(40) / np.linalg.norm(omega) / keys_each
        out.append((Rotation.from_rotvec(np.outer(np.arange(keys_each), omega)) * rot).as_quat())
        rot = Rotation.from_rotvec(omega * keys_each) * rot
    out.append(rot.as_quat()[None])
    return np.concatenate(out)


def smooth_quats(n: int, fps: float) -> np.ndarray:
    t = np.arange(n) / fps
    rotvec = np.stack([0.4 * np.sin(0.6 * t), 0.3 * np.sin(0.5 * t + 1), 0.25 * np.sin(0.8 * t + 2)], 1)
    return Rotation.from_rotvec(rotvec).as_quat()


def write_quat_csv(path: Path, tracks: dict[str, np.ndarray], fps: float = 60.0, extra=None) -> Path:
    """One CSV with a node column; extra: {node: {column: values}} for translation/scale columns."""
    extra = extra or {}
    columns = sorted({c for cols in extra.values() for c in cols})
    lines = [",".join(["time", "node", "qx", "qy", "qz", "qw", *columns])]
    for node, quats in tracks.items():
        for i, q in enumerate(quats):
            cells = [repr(i / fps), node, *(repr(float(c)) for c in q)]
            cells += [repr(float(extra[node][c][i])) for c in columns]
            lines.append(",".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def slerp_error_deg(src_t, src_q, out_t, out_q) -> np.ndarray:
    """Error of the output curve against the source at every source key and midpoint (scipy)."""
    points = np.sort(np.concatenate([src_t, 0.5 * (src_t[:-1] + src_t[1:])]))
    ref = Slerp(src_t, Rotation.from_quat(src_q))(points)
    if len(out_t) == 1:
        got = Rotation.from_quat(np.repeat(out_q, len(points), axis=0))
    else:
        got = Slerp(out_t, Rotation.from_quat(out_q))(np.clip(points, out_t[0], out_t[-1]))
    return np.degrees((ref.inv() * got).magnitude())


def test_csv_reduction_meets_the_bound_in_the_written_file(tmp_path):
    tracks = {"spin": piecewise_quats(4, 150, seed=1), "sway": smooth_quats(601, 60.0)}
    src = write_quat_csv(tmp_path / "in.csv", tracks)
    out = tmp_path / "out.glb"
    result = convert(str(src), "-o", str(out), "--max-error", "0.05")
    assert result.exit_code == 0, result.output
    channels = gltf_readback.animations(out)["in"]
    for node, quats in tracks.items():
        times, values, interpolation = channels[(node, "rotation")]
        assert interpolation == "LINEAR"
        src_t = (np.arange(len(quats)) / 60.0).astype(np.float32).astype(np.float64)
        assert times[0] == src_t[0] and times[-1] == src_t[-1]
        assert slerp_error_deg(src_t, quats, times, values).max() <= 0.05 + 1e-7
    spin_keys = len(channels[("spin", "rotation")][0])
    sway_keys = len(channels[("sway", "rotation")][0])
    assert 5 <= spin_keys <= 6  # four constant-velocity segments
    assert sway_keys * 5 <= 601
    # The table on stderr: one row per channel, keys in and out, errors with their unit.
    assert "reduction (0.05 deg rotation):" in result.output
    row = next(line for line in result.output.splitlines() if " spin " in line)
    assert row.split()[3:5] == ["601", str(spin_keys)]
    assert row.rstrip().endswith("deg")


@pytest.mark.parametrize("fps", [None, "30"])
def test_gltf_input_reduction_with_and_without_fps(tmp_path, fps):
    src_csv = write_quat_csv(tmp_path / "baked.csv", {"arm": smooth_quats(1201, 120.0)}, fps=120.0)
    baked = tmp_path / "baked.glb"
    assert convert(str(src_csv), "-o", str(baked)).exit_code == 0
    out = tmp_path / "out.glb"
    extra = ["--fps", fps] if fps else []
    result = convert(str(baked), "-o", str(out), "--max-error", "0.02", "--verify", *extra)
    assert result.exit_code == 0, result.output
    t0, q0, _ = gltf_readback.animations(baked)["baked"][("arm", "rotation")]
    t1, q1, _ = gltf_readback.animations(out)["baked"][("arm", "rotation")]
    assert len(t1) * 4 < len(t0)
    if fps is None:
        # Against the source file's own curve at its keys and midpoints.
        assert slerp_error_deg(t0, q0, t1, q1).max() <= 0.02 + 1e-7
        assert np.isin(t1, t0).all()
    else:
        # With --fps the kept keys lie on the 30 fps grid (the resampled curve is what is reduced).
        frames = np.round(t1 * 30.0)
        assert np.abs(t1 - (frames / 30.0).astype(np.float32)).max() < 1e-6


def test_max_error_zero_is_lossless(tmp_path):
    straight = piecewise_quats(1, 300, seed=4)
    rng = np.random.default_rng(5)
    noisy = Rotation.from_rotvec(rng.normal(0, 0.2, (300, 3))).as_quat()
    src = write_quat_csv(tmp_path / "in.csv", {"straight": straight, "noisy": noisy})
    out = tmp_path / "out.glb"
    result = convert(str(src), "-o", str(out), "--max-error", "0", "--verify")
    assert result.exit_code == 0, result.output
    channels = gltf_readback.animations(out)["in"]
    assert len(channels[("straight", "rotation")][0]) == 2
    t, q, _ = channels[("noisy", "rotation")]
    assert len(t) == 300
    src_t = (np.arange(300) / 60.0).astype(np.float32).astype(np.float64)
    assert slerp_error_deg(src_t, noisy, t, q).max() < 1e-4  # float32 storage only


def test_step_tracks_keep_their_switch_times(tmp_path):
    quats = np.repeat(piecewise_quats(3, 1, seed=2), [5, 7, 3, 6], axis=0)
    src = write_quat_csv(tmp_path / "in.csv", {"lamp": quats}, fps=10.0)
    out = tmp_path / "out.glb"
    result = convert(str(src), "-o", str(out), "--interpolation", "step", "--max-error", "0.01", "--verify")
    assert result.exit_code == 0, result.output
    times, values, interpolation = gltf_readback.animations(out)["in"][("lamp", "rotation")]
    assert interpolation == "STEP"
    want = np.array([0, 5, 12, 15, 20]) / 10.0  # each switch, and the last key (the clip's end)
    assert np.array_equal(times, want.astype(np.float32).astype(np.float64))
    held = piecewise_quats(3, 1, seed=2)[[0, 1, 2, 3, 3]]
    assert np.allclose(np.abs(np.einsum("ij,ij->i", values, held)), 1, atol=1e-6)


def test_cubicspline_input_becomes_linear_within_the_bound(tmp_path, allow_issues_of):
    source = REAL / "blender_io" / "01_cs_translate" / "01_cs_translate.gltf"
    allow_issues_of(source)
    out = tmp_path / "out.glb"
    result = convert(str(source), "-o", str(out), "--max-error-translation", "0.001", "--verify")
    assert result.exit_code == 0, result.output
    ((t0, v0, interp0),) = gltf_readback.animations_by_index(source)[0].values()
    ((t1, v1, interp1),) = gltf_readback.animations_by_index(out)[0].values()
    assert (interp0, interp1) == ("CUBICSPLINE", "LINEAR")
    points = np.concatenate([t0, 0.5 * (t0[:-1] + t0[1:])])
    want = spec_eval.evaluate_many(t0, v0, "CUBICSPLINE", "translation", points)
    got = spec_eval.evaluate_many(t1, v1, "LINEAR", "translation", points)
    assert np.abs(want - got).max() <= 0.001 + 1e-7


def test_integer_rotation_storage_is_part_of_the_bound(tmp_path):
    src = write_quat_csv(tmp_path / "in.csv", {"arm": smooth_quats(601, 60.0)})
    out = tmp_path / "out.glb"
    result = convert(
        str(src), "-o", str(out), "--max-error", "0.05", "--rotation-storage", "short", "--verify"
    )
    assert result.exit_code == 0, result.output
    t, q, _ = gltf_readback.animations(out)["in"][("arm", "rotation")]
    src_t = (np.arange(601) / 60.0).astype(np.float32).astype(np.float64)
    assert slerp_error_deg(src_t, smooth_quats(601, 60.0), t, q).max() <= 0.05 + 1e-7
    # 8-bit storage is about a degree off on its own: a bound below that cannot be met, and says why.
    result = convert(
        str(src), "-o", str(tmp_path / "b.glb"), "--max-error", "0.05", "--rotation-storage", "byte"
    )
    assert result.exit_code == 2
    assert "as the file stores them are already" in result.output and "'arm' rotation" in result.output
    assert not (tmp_path / "b.glb").exists()


def test_drop_constant_moves_the_value_onto_the_node(tmp_path):
    n = 120
    extra = {
        "arm": {
            "tx": np.full(n, 0.5), "ty": np.full(n, 1.25), "tz": np.zeros(n),
            "sx": np.ones(n), "sy": np.ones(n), "sz": np.ones(n),
        }
    }  # fmt: skip
    src = write_quat_csv(tmp_path / "in.csv", {"arm": smooth_quats(n, 60.0)}, extra=extra)
    kept = tmp_path / "kept.glb"
    assert (
        convert(str(src), "-o", str(kept), "--max-error", "0.05", "--max-error-translation", "1e-4").exit_code
        == 0
    )
    channels = gltf_readback.animations(kept)["in"]
    assert len(channels[("arm", "translation")][0]) == 1  # constant within the bound: one key
    assert len(channels[("arm", "scale")][0]) == n  # no scale bound: not reduced
    out = tmp_path / "out.glb"
    result = convert(
        str(src), "-o", str(out), "--max-error", "0.05", "--max-error-translation", "1e-4", "--drop-constant",
        "--verify", "--report", str(tmp_path / "r.json"),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    channels = gltf_readback.animations(out)["in"]
    assert set(channels) == {("arm", "rotation")}
    node = gltf_readback.load(out).nodes[0]
    assert node.translation == [0.5, 1.25, 0.0]
    assert node.scale is None or node.scale == [1, 1, 1]
    report = json.loads((tmp_path / "r.json").read_text())
    dropped = {(c["path"], c["dropped"]) for c in report["reduction"]["channels"]}
    assert dropped == {("rotation", False), ("translation", True), ("scale", True)}
    assert report["verify"]["passed"] is True


def test_drop_constant_keeps_a_channel_another_animation_would_lose(tmp_path):
    # Two clips on one model: "idle" holds the arm raised, "wave" does not animate its translation.
    # Moving idle's constant translation onto the node would change wave: it stays, with a note.
    n = 60
    raised = {"arm": {"tx": np.zeros(n), "ty": np.full(n, 2.0), "tz": np.zeros(n)}}
    idle = write_quat_csv(tmp_path / "idle.csv", {"arm": piecewise_quats(1, n - 1, 3)}, extra=raised)
    wave = write_quat_csv(tmp_path / "wave.csv", {"arm": smooth_quats(n, 60.0)})
    model = tmp_path / "model.glb"
    assert convert(str(wave), "-o", str(model)).exit_code == 0
    both = tmp_path / "both.glb"
    assert convert(str(idle), "--model", str(model), "-o", str(both)).exit_code == 0
    out = tmp_path / "out.glb"
    result = convert(
        str(both), "-o", str(out), "--max-error", "0.01", "--max-error-translation", "1e-4", "--drop-constant",
        "--verify",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "[I-CONSTANT-KEPT]" in result.output and "'arm' translation" in result.output
    anims = gltf_readback.animations(out)
    assert len(anims["idle"][("arm", "translation")][0]) == 1
    assert gltf_readback.load(out).nodes[0].translation in (None, [0, 0, 0])


def test_many_channels_give_one_summary_line(tmp_path):
    tracks = {f"bone{i:02d}": smooth_quats(121, 60.0) for i in range(25)}
    src = write_quat_csv(tmp_path / "in.csv", tracks)
    result = convert(str(src), "-o", str(tmp_path / "o.glb"), "--max-error", "0.05")
    assert result.exit_code == 0, result.output
    line = next(x for x in result.output.splitlines() if "reduction" in x)
    assert "25 channels, 3,025 ->" in line and "worst rotation" in line and "--report json" in line
    assert not any(" bone03 " in x for x in result.output.splitlines())


def test_verify_needs_a_file(tmp_path):
    src = write_quat_csv(tmp_path / "in.csv", {"arm": smooth_quats(31, 60.0)})
    result = convert(str(src), "-o", "-", "--verify")
    assert result.exit_code == 2 and "needs -o FILE" in result.output


# Found by a review pass: each was a real defect.


def test_max_step_zero_turns_the_step_limit_off_not_the_reduction(tmp_path):
    src = write_quat_csv(tmp_path / "in.csv", {"arm": smooth_quats(601, 60.0)})
    result = convert(str(src), "-o", str(tmp_path / "o.glb"), "--max-error", "0.05", "--max-step", "0")
    assert result.exit_code == 0, result.output
    times, _, _ = gltf_readback.animations(tmp_path / "o.glb")["in"][("arm", "rotation")]
    assert len(times) * 5 <= 601


def test_storage_that_tips_a_near_half_turn_is_refused(tmp_path):
    # Two keys 179.2 degrees apart: 8-bit codes turn the step past 180, so slerp would go the other way.
    src = tmp_path / "tip.csv"
    src.write_text(
        "time,qx,qy,qz,qw\n0,0.24905164083009138,0.8365028053275126,0.36898036981550925,-0.3195149817611857\n"
        "1,-0.33493125465779794,0.4428207563605285,-0.03952193144615264,0.8307640154246021\n"
    )
    out = tmp_path / "t.glb"
    result = convert(str(src), "-o", str(out), "--rotation-storage", "byte", "--max-error", "5")
    assert result.exit_code == 2
    assert "180 deg off at t=0.5 s between two keys, over the bound 5 deg" in result.output
    assert not out.exists()


def test_verify_holds_integer_storage_to_the_stored_curve(tmp_path):
    # The curve between the 8-bit keys is further from the source than the keys are (0.64 against 0.60
    # degrees on the review's case); --verify must hold the file to that curve, not to the keys' error.
    src = tmp_path / "in.csv"
    src.write_text(
        "time,qx,qy,qz,qw,tx,ty,tz,sx,sy,sz\n"
        "0.0,0.06561212621727606,-0.11636863002007164,-0.9651200665446543,0.22515916146882,-0.18027880377778704,-0.9619914265535399,0.8137729226226187,1.0008323439291116,1.0011820119298,1.0011241216976317\n"
        "0.041340652022659484,-0.7625100151467239,0.01056336742389919,-0.5151342379604438,0.39128456262741007,0.2322442331247762,-0.6103539359318735,1.2194643760378403,1.0018340372208976,0.9987772576306833,1.0008121739306606\n"
    )
    for storage in ("byte", "short"):
        for bound in ([], ["--max-error", "0"]):
            out = tmp_path / f"{storage}{len(bound)}.glb"
            result = convert(
                str(src), "-o", str(out), "--rotation-storage", storage, "--verify", "--time-offset", "none",
                *bound,
            )  # fmt: skip
            assert result.exit_code == 0, result.output


def test_drop_constant_and_verify_on_a_model_node_with_a_matrix(tmp_path, rigged_model):
    model = rigged_model
    assert "matrix" in json.loads(model.read_text())["nodes"][0]
    # Root's rotation held at its matrix's own rotation (-90 degrees about x): dropped, the matrix stays.
    csv = tmp_path / "pose.csv"
    rows = ["node,time,qx,qy,qz,qw"]
    rows += [f"Root,{t},-0.70710678,0,0,0.70710678" for t in (0, 1, 2)]
    rows += [f"Bone1,{t},0,0,{np.sin(t / 4):.8f},{np.cos(t / 4):.8f}" for t in (0, 1, 2)]
    csv.write_text("\n".join(rows) + "\n")
    out = tmp_path / "out.gltf"
    result = convert(
        str(csv), "--model", str(model), "-o", str(out), "--append", "--drop-constant", "--verify"
    )
    assert result.exit_code == 0, result.output
    written = json.loads(out.read_text())
    channels = written["animations"][-1]["channels"]
    assert [(c["target"]["node"], c["target"]["path"]) for c in channels] == [(2, "rotation")]


def test_drop_constant_needs_one_value_not_keys_within_a_huge_bound(tmp_path):
    src = write_quat_csv(tmp_path / "in.csv", {"arm": smooth_quats(601, 60.0)})
    out = tmp_path / "o.glb"
    result = convert(str(src), "-o", str(out), "--max-error", "100", "--drop-constant", "--verify")
    assert result.exit_code == 0, result.output
    assert ("arm", "rotation") in gltf_readback.animations(out)["in"]


def test_max_error_zero_keeps_a_spline_as_it_is(tmp_path, allow_issues_of):
    source = REAL / "blender_io" / "01_cs_rotate" / "01_cs_rotate.gltf"
    allow_issues_of(source)
    out = tmp_path / "out.glb"
    result = convert(str(source), "-o", str(out), "--max-error", "0", "--verify")
    assert result.exit_code == 0, result.output
    ((t0, v0, i0),) = gltf_readback.animations_by_index(source)[0].values()
    ((t1, v1, i1),) = gltf_readback.animations_by_index(out)[0].values()
    assert (i0, i1) == ("CUBICSPLINE", "CUBICSPLINE") and np.array_equal(t0, t1)
    assert np.allclose(v0, v1, atol=1e-7)


@settings(max_examples=examples(60), deadline=None, derandomize=True)
@given(
    steps=hnp.arrays(np.float64, st.tuples(st.integers(2, 60), st.just(3)), elements=st.floats(-0.6, 0.6)),
    gaps=st.lists(st.floats(0.005, 0.5), min_size=59, max_size=59),
    bound=st.sampled_from([0.0, 0.01, 0.3, 5.0, 90.0]),
    storage=st.sampled_from(["float", "short", "byte"]),
    interpolation=st.sampled_from(["LINEAR", "STEP"]),
    drop=st.booleans(),
    fps=st.sampled_from([None, 7.0]),
)
def test_reduce_and_verify_from_the_library_on_random_tracks(
    tmp_path_factory, steps, gaps, bound, storage, interpolation, drop, fps
):
    # End to end through pipeline.convert: either the file passes --verify (read back from disk), or
    # the storage cannot meet the bound and says so (exit 2). Nothing else: no other error, no traceback.
    from quatconv.convert.flow import convert_file as convert
    from quatconv.errors import InputDataError, UsageError
    from quatconv.options import ConvertOptions

    folder = tmp_path_factory.mktemp("random")
    quats = Rotation.from_rotvec(np.cumsum(steps, axis=0)).as_quat()
    times = np.concatenate([[0.0], np.cumsum(gaps[: len(quats) - 1])])
    src = folder / "in.csv"
    src.write_text(
        "time,qx,qy,qz,qw\n"
        + "".join(
            f"{float(t)!r},{','.join(repr(float(c)) for c in q)}\n" for t, q in zip(times, quats, strict=True)
        )
    )
    options = ConvertOptions.from_flat(
        max_error=bound, rotation_storage=storage, interpolation=interpolation, drop_constant=drop, fps=fps,
        verify=True, mesh="none",
    )  # fmt: skip
    try:
        report = convert(str(src), str(folder / "out.glb"), options)
    except UsageError as exc:
        assert "as the file stores them are already" in str(exc), exc
        assert not (folder / "out.glb").exists()
        return
    except InputDataError as exc:  # the bound holds against the source: --fps alone may exceed it
        assert fps is not None and "already departs" in str(exc), exc
        assert not (folder / "out.glb").exists()
        return
    assert report.verified is not None
    assert all(v.error <= v.bound for v in report.verified)
