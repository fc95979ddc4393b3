"""`quatconv convert` with a GLB on stdin, in a real process."""

from __future__ import annotations

from tests.cli.runner import convert
from tests.paths import REAL_GLTF
from tests.processes import run


def test_glb_from_stdin(tmp_path, allow_issues_of):
    source = REAL_GLTF / "assimp" / "simple_skin" / "simple_skin.gltf"
    allow_issues_of(source)
    glb = tmp_path / "s.glb"
    assert convert(str(source), "-o", str(glb)).exit_code == 0
    proc = run("convert", "-", "-o", "-", "--fps", "24", stdin=glb.read_bytes(), text=False)
    assert proc.returncode == 0, proc.stderr.decode()
    (tmp_path / "from_stdin.glb").write_bytes(proc.stdout)
    assert b"<stdin>" in proc.stderr
