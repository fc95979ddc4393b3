"""`quatconv convert` in real processes: a real pipe on stdin and stdout, the console script, the same
bytes from two interpreters, exit 5 for an unwritable output, and exit 141 when the reader of stdout leaves;
and at scale, 3000 interleaved nodes (in process, but about 8 s: pygltflib reads the 3000 channels back).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests import gltf_readback
from tests.cli.runner import convert
from tests.paths import FIXTURES
from tests.processes import QUATCONV, run, run_process


def test_stdin_to_stdout_in_a_real_pipe(tmp_path):
    data = (FIXTURES / "door_euler.csv").read_bytes()
    proc = run(
        "convert", "-", "-o", "-", "--euler", "XYZ", "--degrees", "--fps", "10", stdin=data, text=False
    )
    assert proc.returncode == 0, proc.stderr.decode()
    assert proc.stdout[:4] == b"glTF", "stdout must carry only GLB data"
    assert int.from_bytes(proc.stdout[8:12], "little") == len(proc.stdout)
    assert b"<stdin>" in proc.stderr and b"21 keys out" in proc.stderr
    (tmp_path / "from_stdout.glb").write_bytes(proc.stdout)
    anim = gltf_readback.animations(tmp_path / "from_stdout.glb")
    assert list(anim) == ["animation"] and ("node", "rotation") in anim["animation"]


def test_console_script_and_module_both_run(tmp_path):
    script = Path(sys.executable).with_name("quatconv")
    for command in ([str(script)], QUATCONV):
        proc = run_process([*command, "--version"])
        assert proc.returncode == 0 and "quatconv" in proc.stdout, proc.stderr


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_output_is_byte_identical_across_runs(tmp_path, suffix):
    outputs = []
    for attempt in ("a", "b"):
        folder = tmp_path / attempt
        folder.mkdir()
        out = folder / f"arm{suffix}"
        proc = run("convert", FIXTURES / "arm_quat.csv", "-o", out, "--fps", "30", text=False)
        assert proc.returncode == 0, proc.stderr
        outputs.append({p.name: p.read_bytes() for p in sorted(folder.iterdir())})
    assert outputs[0] == outputs[1]


def test_unwritable_output_is_exit_5_in_a_real_process(tmp_path):
    proc = run(
        "convert",
        FIXTURES / "door_euler.csv",
        "-o",
        tmp_path / "no" / "such" / "o.glb",
        "--euler",
        "XYZ",
        "--degrees",
    )
    assert proc.returncode == 5, proc.stderr
    assert proc.stderr.splitlines()[-1].startswith("Error: ") and "does not exist" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_closed_stdout_pipe_exits_quietly_with_141(tmp_path):
    """141 = 128 + SIGPIPE, what a shell shows for a command a closed pipe stopped; no Error: line."""
    rows = "\n".join(f"{k / 100:.2f},0,0,{np.sin(k / 50):.6f},{np.cos(k / 50):.6f}" for k in range(20000))
    src = tmp_path / "long.csv"
    src.write_text("time,qx,qy,qz,qw\n" + rows + "\n")
    proc = subprocess.Popen(
        [*QUATCONV, "convert", str(src), "-o", "-"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader goes away before quatconv writes its ~320 kB
    stderr = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=60) == 141, stderr
    assert "Error" not in stderr and "Traceback" not in stderr
    assert [line for line in stderr.splitlines() if "wrote" in line] == [], "no summary of a cut output"


def test_many_interleaved_nodes_group_correctly(tmp_path):
    nodes = 3000
    lines = ["time,node,qx,qy,qz,qw"]
    for k in range(2):
        lines += [
            f"{k},n{i},0,0,{np.sin(k * 0.1 + i * 1e-3):.9f},{np.cos(k * 0.1 + i * 1e-3):.9f}"
            for i in range(nodes)
        ]
    src = tmp_path / "crowd.csv"
    src.write_text("\n".join(lines) + "\n")
    out = tmp_path / "crowd.glb"
    result = convert(str(src), "-o", str(out), "--mesh", "none")
    assert result.exit_code == 0, result.output
    anim = gltf_readback.animations(out)["crowd"]
    assert len(anim) == nodes
    _, values, _ = anim[("n2999", "rotation")]
    np.testing.assert_allclose(values[1], [0, 0, np.sin(0.1 + 2.999), np.cos(0.1 + 2.999)], atol=1e-6)
