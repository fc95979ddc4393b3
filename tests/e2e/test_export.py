"""`quatconv convert IN -o - --to csv` in a real process: stdout gets the bytes a file gets, run after run."""

from __future__ import annotations

from tests.cli.runner import convert
from tests.paths import REAL_GLTF
from tests.processes import run


def test_stdout_gets_the_same_bytes_as_a_file(tmp_path):
    source = REAL_GLTF / "khronos" / "BoxAnimated.gltf"
    args = ["--animation", "animation0", "--rotation", "euler", "--euler", "YXZ", "--degrees"]
    assert convert(source, "-o", tmp_path / "box.csv", *args).exit_code == 0
    piped = run("convert", source, "-o", "-", "--to", "csv", *args, text=False, timeout=120)
    assert piped.returncode == 0, piped.stderr
    assert piped.stdout == (tmp_path / "box.csv").read_bytes()
    assert piped.stdout.startswith(b"time,node,rx,ry,rz\n1.25,node2,")
    assert b"\r" not in piped.stdout
    again = run("convert", source, "-o", "-", "--to", "csv", *args, text=False, timeout=120)
    assert again.stdout == piped.stdout
