"""convert --scheduler and convert_many on a real dask.distributed cluster (docs/scale.md).

A scheduler and two worker processes on 127.0.0.1 (tests/dask_cluster.py), started once for the module
and stopped after it. 200 small inputs, quaternion CSVs and GLBs of different motions, are converted
with -j 1 once (the reference) and then on the cluster. The reference outputs stay outside the tests'
tmp_path; each test compares its own outputs (validated and played by the conftest hook, as every glTF
in a tmp_path is) with them byte for byte.
"""

from __future__ import annotations

import json
import os
import pickle
import re
import subprocess
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pytest

from tests.dask_cluster import Cluster, require_distributed
from tests.processes import QUATCONV, run

FILES = 200
KILL_FILES = 60
OPTIONS = ["--max-error", "0.05"]
BAD_ROW = "time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,nope,0,1\n"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    require_distributed()
    started = Cluster(tmp_path_factory.mktemp("cluster"))
    yield started
    started.close()


def _motion_csv(path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    rows = ["time,node,qx,qy,qz,qw"]
    for node in ("hips", "knee"):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        for i, t in enumerate(np.arange(12) / 10):
            half = np.radians(15.0 * i + rng.uniform(-3, 3)) / 2
            x, y, z = np.sin(half) * axis
            rows.append(f"{t:.1f},{node},{x:.6f},{y:.6f},{z:.6f},{np.cos(half):.6f}")
    path.write_text("\n".join(rows) + "\n")


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """tmp/in: 100 CSVs and 100 GLBs (converted from other CSVs), names in a mixed order."""
    from quatconv import convert_file

    root = tmp_path_factory.mktemp("corpus")
    folder = root / "in"
    sources = root / "sources"
    folder.mkdir()
    sources.mkdir()
    inputs = []
    for i in range(FILES // 2):
        _motion_csv(folder / f"c{i:03d}.csv", i)
        _motion_csv(sources / f"g{i:03d}.csv", 1000 + i)
        convert_file(str(sources / f"g{i:03d}.csv"), str(folder / f"g{i:03d}.glb"))
        inputs += [folder / f"c{i:03d}.csv", folder / f"g{i:03d}.glb"]
    return root, inputs


@pytest.fixture(scope="module")
def reference(corpus):
    """The 200 inputs, a bad CSV and one whose output cannot be written, converted with -j 1."""
    root, inputs = corpus
    bad = root / "in" / "bad.csv"
    bad.write_text(BAD_ROW)
    blocked = root / "in" / "blocked.csv"
    _motion_csv(blocked, 7)
    files = [*inputs[:50], bad, *inputs[50:150], blocked, *inputs[150:]]
    out = root / "ref"
    (out / "blocked.glb").mkdir(parents=True)  # a folder where the output goes: exit 5
    result = run("convert", *files, "-d", out, *OPTIONS, "--report", root / "ref.jsonl", timeout=300)
    assert result.returncode == 5, result.stderr
    return files, out, result.stderr, (root / "ref.jsonl").read_text()


def _same_outputs(out: Path, ref: Path, names: list[str]) -> None:
    for name in names:
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name


def test_scheduler_batch_matches_j1(cluster, reference, tmp_path):
    files, ref, ref_stderr, ref_report = reference
    out = tmp_path / "out"
    (out / "blocked.glb").mkdir(parents=True)
    start = time.monotonic()
    result = run(
        "convert",
        *files,
        "-d",
        out,
        *OPTIONS,
        "--scheduler",
        cluster.address,
        "--report",
        tmp_path / "r.jsonl",
    )
    elapsed = time.monotonic() - start
    assert result.returncode == 5, result.stderr
    # The same messages, in the same (input) order, as -j 1: only the output folder differs.
    assert result.stderr == ref_stderr.replace(str(ref), str(out))
    assert (tmp_path / "r.jsonl").read_text() == ref_report.replace(str(ref), str(out))
    lines = result.stderr.splitlines()
    assert lines[-1] == f"quatconv: {FILES + 2} files: {FILES} converted, 2 failed (exit 5)"
    errors = [line for line in lines if line.startswith("Error: ")]
    assert len(errors) == 2
    assert re.match(rf"Error: {re.escape(str(files[50]))}:3: .*'nope'", errors[0]), errors[0]
    assert errors[1].startswith(f"Error: {out / 'blocked.glb'}: cannot write"), errors[1]
    names = [Path(f).with_suffix(".glb").name for f in files if Path(f).stem not in ("bad", "blocked")]
    _same_outputs(out, ref, names)
    assert sorted(p.name for p in out.iterdir()) == sorted([*names, "blocked.glb"])
    print(f"{FILES + 2} files on 2 Dask workers: {elapsed:.1f} s")


def test_a_worker_killed_mid_write_is_survived(cluster, reference, tmp_path, tmp_path_factory):
    """SIGKILL a worker while it writes an output: the scheduler runs its task on the other worker, the
    batch succeeds, and neither a partial nor a temporary file is left."""
    files, ref, _, _ = reference
    inputs = tmp_path / "in"
    inputs.mkdir()
    picked = [Path(f) for f in files if Path(f).stem not in ("bad", "blocked")][:KILL_FILES]
    for path in picked:
        os.symlink(path, inputs / path.name)
    (inputs / "stall.csv").symlink_to(picked[0])  # its write stalls (tests/dask_stall.py)
    batch = sorted(inputs.iterdir())
    out = tmp_path / "out"
    env = {**os.environ, "QUATCONV_SCHEDULER": cluster.address}  # the variable, not the flag
    proc = subprocess.Popen(
        [*QUATCONV, "convert", *map(str, batch), "-d", str(out), *OPTIONS, "-q"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        marker = tmp_path / "stalled-pid"
        deadline = time.monotonic() + 60
        while not (marker.exists() and marker.read_text()):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.02)
        stalled = int(marker.read_text())
        assert [p.name for p in out.glob(".stall.glb.*.tmp")], "the write did not start"
        cluster.kill(stalled)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        cluster.keep_workers(2)
    assert proc.returncode == 0, stderr
    assert stdout == "" and stderr == ""
    assert sorted(p.name for p in out.iterdir()) == sorted(p.with_suffix(".glb").name for p in batch)
    _same_outputs(out, ref, [p.with_suffix(".glb").name for p in picked])
    from quatconv import ConvertOptions, convert_file

    alone = tmp_path_factory.mktemp("stall") / "stall.glb"
    convert_file(str(inputs / "stall.csv"), str(alone), ConvertOptions.from_flat(max_error=0.05))
    assert (out / "stall.glb").read_bytes() == alone.read_bytes()


def test_fail_fast_on_the_cluster(cluster, reference, tmp_path):
    files, _, _, _ = reference
    batch = [files[50], *files[:20]]  # bad.csv first
    result = run(
        "convert",
        *batch,
        "-d",
        tmp_path / "out",
        *OPTIONS,
        "-q",
        "--fail-fast",
        "--scheduler",
        cluster.address,
    )
    assert result.returncode == 3, result.stderr
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"Error: {files[50]}:3:") and len(lines) == 2
    summary = re.fullmatch(
        r"quatconv: 21 files: (\d+) converted, 1 failed, (\d+) skipped \(--fail-fast\) \(exit 3\)", lines[1]
    )
    assert summary, lines[1]
    converted = int(summary.group(1))
    assert converted + int(summary.group(2)) == 20
    assert len(list((tmp_path / "out").glob("*.glb"))) >= converted


def test_workers_that_cannot_see_the_paths_are_exit_2(cluster, corpus, tmp_path):
    """/proc/self/cwd/... names the client's folder here and each worker's own folder there: the paths of a
    file system the workers do not share."""
    _, inputs = corpus
    client = tmp_path / "client"
    client.mkdir()
    (client / "a.csv").write_bytes(inputs[0].read_bytes())
    result = run(
        "convert",
        "/proc/self/cwd/a.csv",
        "-d",
        "/proc/self/cwd/out",
        "--scheduler",
        cluster.address,
        cwd=client,
    )
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [
        f"Error: --scheduler {cluster.address}: on a worker, /proc/self/cwd/out: no such output folder (and 1 "
        "more); the workers need these paths, under the same names, on a file system they share"
    ]
    assert list((client / "out").iterdir()) == []


def test_unreachable_scheduler_is_exit_2_in_seconds(corpus, tmp_path):
    import socket

    _, inputs = corpus
    with socket.socket() as sock:  # a port nobody listens on
        sock.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
    start = time.monotonic()
    result = run("convert", *inputs[:3], "-d", tmp_path / "out", "--scheduler", address, timeout=60)
    elapsed = time.monotonic() - start
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [
        f"Error: --scheduler {address}: no scheduler answered within 5 s; is `dask scheduler` running there, "
        "and its port open to this machine?"
    ]
    assert elapsed < 10, elapsed


def test_local_cluster(reference, tmp_path):
    files, ref, _, _ = reference
    batch = files[:4]
    result = run("convert", *batch, "-d", tmp_path / "out", *OPTIONS, "-q", "--scheduler", "local:2")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    _same_outputs(tmp_path / "out", ref, [Path(f).with_suffix(".glb").name for f in batch])


_PROBE = """
import sys
from quatconv.cli.main import main
sys.argv = ["quatconv", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
print(sorted(m for m in ("dask", "distributed") if m in sys.modules), file=sys.stderr)
"""


def test_without_scheduler_dask_is_not_imported(corpus, tmp_path):
    _, inputs = corpus
    result = run("convert", *inputs[:2], "-d", tmp_path / "out", "-j", "2", "-q", code=_PROBE)
    assert result.stderr.strip().splitlines()[-1] == "[]", result.stderr


# convert_many: the same results whatever the executor ---------------------------------------------------


def test_convert_many_gives_the_same_results_with_every_executor(cluster, corpus, tmp_path):
    import quatconv

    distributed = require_distributed()
    _, inputs = corpus
    bad = tmp_path / "bad.csv"
    bad.write_text(BAD_ROW)
    picked = [*inputs[:3], bad, *inputs[3:6]]
    out = tmp_path / "out"
    out.mkdir()
    jobs = [(str(path), str(out / Path(path).with_suffix(".glb").name)) for path in picked]
    options = quatconv.ConvertOptions.from_flat(max_error=0.05, verify=True, fps=30.0)

    def outcome(executor):
        results = list(quatconv.convert_many(jobs, options, executor))
        return results, {name: (out / name).read_bytes() for name in sorted(os.listdir(out))}

    with ThreadPoolExecutor(2) as threads:
        expected, expected_bytes = outcome(threads)
    with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as processes:
        assert outcome(processes) == (expected, expected_bytes)
    assert outcome(None) == (expected, expected_bytes)  # the default: the CLI's process pool
    with distributed.Client(cluster.address, set_as_default=False) as client:
        assert outcome(client.get_executor()) == (expected, expected_bytes)
    assert [r.exit_code for r in expected] == [0, 0, 0, 3, 0, 0, 0]
    failed = expected[3]
    assert failed.report is None and failed.error.startswith(f"{bad}:3: ") and not failed.ok
    assert failed.read_line == "" and failed.warnings == []
    assert all(r.report.verified for r in expected if r.ok)
    assert expected[0].read_line == f"quatconv: {picked[0]}: read as {expected[0].report.read_as}"


def test_convert_many_fail_fast(tmp_path, corpus):
    import quatconv

    _, inputs = corpus
    bad = tmp_path / "bad.csv"
    bad.write_text(BAD_ROW)
    jobs = [
        (str(bad), str(tmp_path / "bad.glb")),
        *((str(p), str(tmp_path / f"{i}.glb")) for i, p in enumerate(inputs[:5])),
    ]
    results = list(quatconv.convert_many(jobs, None, None, fail_fast=True))
    assert [r.input for r in results] == [j[0] for j in jobs]
    assert results[0].exit_code == 3
    # Cancelled unless a worker had already taken it; either way, one result each, in order.
    assert all(r.skipped or r.ok for r in results[1:])


# Pickling: what travels between the client and the workers ---------------------------------------------


def test_options_reports_and_results_round_trip_through_pickle_and_cloudpickle(corpus, tmp_path):
    import cloudpickle

    import quatconv
    from quatconv.convert.many import convert_one
    from tests.paths import FIXTURES

    require_distributed()
    options = quatconv.ConvertOptions.from_flat(
        euler="XYZ", degrees=True, columns={"time": "t"}, node_map={"a": "b"}, fps=30.0, max_error=0.05,
        max_error_translation=0.01, rotation_storage="short", max_step=45.0, time_offset="none",
        animations=["Walk"], dry_run=False, max_keys=1000,
    )  # fmt: skip
    _, inputs = corpus
    reports = [
        quatconv.convert_file(str(inputs[0]), str(tmp_path / "a.glb"), quatconv.ConvertOptions.from_flat(
            max_error=0.05, verify=True, drop_constant=True)),
        quatconv.convert_file(str(inputs[1]), str(tmp_path / "b.csv")),
        quatconv.convert_file(str(FIXTURES / "door_euler.csv"), "-", quatconv.ConvertOptions.from_flat(
            euler="XYZ", degrees=True, dry_run=True)),
    ]  # fmt: skip
    results = [
        convert_one(str(inputs[0]), str(tmp_path / "c.glb")),
        convert_one(str(FIXTURES / "door_euler.csv"), str(tmp_path / "d.glb")),  # exit 2: no --euler
    ]
    assert reports[0].verified and reports[0].reduction and reports[2].first_frames
    assert results[1].exit_code == 2 and results[1].error
    for value in [options, *reports, *results]:
        for dumps, loads in ((pickle.dumps, pickle.loads), (cloudpickle.dumps, cloudpickle.loads)):
            copy = loads(dumps(value))
            assert copy == value and type(copy) is type(value)
    assert json.dumps(pickle.loads(pickle.dumps(reports[0])).to_json()) == json.dumps(reports[0].to_json())
