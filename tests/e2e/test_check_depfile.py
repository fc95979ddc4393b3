"""convert --check (compare, write nothing), --depfile (make rules), and the example Makefile under make."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.paths import FIXTURES
from tests.processes import run, run_process

DOOR = ["convert", str(FIXTURES / "door_euler.csv"), "--euler", "XYZ", "--degrees"]


def snapshot(folder: Path) -> dict[str, tuple[int, bytes]]:
    return {
        str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.read_bytes())
        for p in folder.rglob("*")
        if p.is_file()
    }


def test_check_up_to_date_stale_and_missing(tmp_path):
    assert run(*DOOR, "-o", "door.glb", cwd=tmp_path).returncode == 0
    before = snapshot(tmp_path)
    same = run(*DOOR, "-o", "door.glb", "--check", cwd=tmp_path)
    assert same.returncode == 0, same.stderr
    assert same.stderr.splitlines()[-1].endswith(": door.glb up to date")
    stale = run(*DOOR, "-o", "door.glb", "--check", "--fps", "10", cwd=tmp_path)
    assert stale.returncode == 1
    assert "Error: door.glb: differs from what quatconv writes (first difference at byte " in stale.stderr
    missing = run(*DOOR, "-o", "other.glb", "--check", cwd=tmp_path)
    assert missing.returncode == 1 and "Error: other.glb: missing" in missing.stderr
    assert snapshot(tmp_path) == before  # --check wrote nothing


def test_check_compares_the_bin_of_a_gltf(tmp_path):
    assert run(*DOOR, "-o", "door.gltf", cwd=tmp_path).returncode == 0
    assert run(*DOOR, "-o", "door.gltf", "--check", "-q", cwd=tmp_path).returncode == 0
    data = bytearray((tmp_path / "door.bin").read_bytes())
    data[-1] ^= 1
    (tmp_path / "door.bin").write_bytes(bytes(data))
    result = run(*DOOR, "-o", "door.gltf", "--check", "-q", cwd=tmp_path)
    assert result.returncode == 1
    assert result.stderr == (
        f"Error: door.bin: differs from what quatconv writes (first difference at byte {len(data) - 1}; "
        f"{len(data)} bytes on disk, {len(data)} written now)\n"
    )
    data[-1] ^= 1  # back as written, so the file the validator sees is quatconv's
    (tmp_path / "door.bin").write_bytes(bytes(data))


def test_check_in_a_batch_writes_nothing_and_counts(tmp_path):
    for name in ("a", "b"):
        shutil.copy(FIXTURES / "door_euler.csv", tmp_path / f"{name}.csv")
    args = ["convert", "a.csv", "b.csv", "-d", "out", "--euler", "XYZ", "--degrees"]
    assert run(*args, cwd=tmp_path).returncode == 0
    (tmp_path / "out" / "b.glb").unlink()
    result = run(*args, "--check", "-j", "2", cwd=tmp_path)
    assert result.returncode == 1
    assert result.stderr.splitlines()[-1] == "quatconv: 2 files: 1 up to date, 1 failed (exit 1)"
    assert not (tmp_path / "out" / "b.glb").exists()


@pytest.mark.parametrize("extra", [["--verify"], ["--dry-run"], ["-o", "-"]])
def test_check_usage_errors(tmp_path, extra):
    args = [*DOOR, *(["-o", "door.glb"] if "-o" not in extra else []), "--check", *extra]
    assert run(*args, cwd=tmp_path).returncode == 2


def test_depfile_of_a_gltf_with_an_external_bin(tmp_path):
    assert run(*DOOR, "-o", "my door.gltf", cwd=tmp_path).returncode == 0
    result = run(
        "convert", "my door.gltf", "-o", "out.glb", "--fps", "10", "--depfile", "out.d", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out.d").read_text() == "out.glb: my\\ door.gltf my\\ door.bin\nmy\\ door.bin:\n"


def test_depfile_lists_the_mesh_file(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    shutil.copy(FIXTURES / "door_euler.csv", tmp_path / "door.csv")
    args = ["convert", "door.csv", "--euler", "XYZ", "--degrees", "--mesh", "tri.obj"]
    result = run(*args, "-o", "door.glb", "--depfile", "door.d", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "door.d").read_text() == "door.glb: door.csv tri.obj\ntri.obj:\n"


def test_depfile_of_a_batch_has_one_rule_per_output(tmp_path):
    for name in ("a", "b"):
        shutil.copy(FIXTURES / "door_euler.csv", tmp_path / f"{name}.csv")
    result = run(
        "convert", "a.csv", "b.csv", "-d", "out", "--euler", "XYZ", "--degrees", "--depfile", "out/all.d",
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out" / "all.d").read_text() == "out/a.glb: a.csv\nout/b.glb: b.csv\n"


def test_no_depfile_when_the_conversion_fails(tmp_path):
    (tmp_path / "bad.csv").write_text("time,qx,qy,qz,qw\n0,0,0,0,0\n")
    result = run("convert", "bad.csv", "-o", "bad.glb", "--depfile", "bad.d", cwd=tmp_path)
    assert result.returncode == 3
    assert not (tmp_path / "bad.d").exists()


def _make(folder: Path, *args: str) -> subprocess.CompletedProcess:
    quatconv = f"{sys.executable} -m quatconv"
    return run_process(["make", "-C", folder, f"QUATCONV={quatconv}", *args], timeout=600)


def test_the_example_makefile(tmp_path):
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    fixtures = tmp_path / "fixtures"
    (fixtures / "make").mkdir(parents=True)
    for csv in FIXTURES.glob("*.csv"):
        shutil.copy(csv, fixtures / csv.name)
    shutil.copy(FIXTURES / "make" / "Makefile", fixtures / "make" / "Makefile")
    folder = fixtures / "make"
    first = _make(folder, "-j2")
    assert first.returncode == 0, first.stdout + first.stderr
    build = folder / "build"
    names = sorted(p.stem for p in FIXTURES.glob("*.csv"))
    assert sorted(p.stem for p in build.glob("*.glb")) == names
    assert (build / "arm_quat.d").read_text() == (
        "build/arm_quat.glb: build/gltf/arm_quat.gltf build/gltf/arm_quat.bin\nbuild/gltf/arm_quat.bin:\n"
    )
    # Up to date: make -q says so, and a second run runs nothing.
    assert _make(folder, "-q").returncode == 0
    second = _make(folder)
    assert second.returncode == 0 and "quatconv" not in second.stdout.replace(str(folder), "")
    # Times in the past, not the future (make warns about clock skew): every file 100 s old, then one
    # dependency 50 s old is newer than what was made from it.
    past = time.time_ns() - 100 * 10**9
    for path in fixtures.rglob("*"):
        os.utime(path, ns=(past, past))
    # A newer .bin (known only from the depfile) rebuilds just that .glb.
    later = past + 50 * 10**9
    os.utime(build / "gltf" / "door_euler.bin", ns=(later, later))
    assert _make(folder, "-q").returncode == 1
    third = _make(folder)
    assert third.returncode == 0
    assert third.stdout.count(" convert ") == 1 and "door_euler.gltf -o build/door_euler.glb" in third.stdout
    # A newer input rebuilds both of its steps, and nothing else.
    os.utime(fixtures / "arm_quat.csv", ns=(later, later))
    fourth = _make(folder)
    assert fourth.returncode == 0 and fourth.stdout.count(" convert ") == 2, fourth.stdout
    assert "arm_quat.csv -o build/gltf/arm_quat.gltf" in fourth.stdout
    assert _make(folder, "-q").returncode == 0
