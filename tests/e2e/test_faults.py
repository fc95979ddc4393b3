"""Stream and process faults, with real processes: closed and broken standard streams, a TMPDIR too long
for a socket, signals to the whole process group, and referenced files that are not regular files.

Each run has a timeout, so a fault that makes quatconv hang fails the test instead of the suite.
Inputs whose references are FIFOs live outside tmp_path: the validator reads every glTF left there.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tests import gltf_readback
from tests.paths import FIXTURES, REAL_GLTF
from tests.processes import QUATCONV, run, run_process

ARM = FIXTURES / "arm_quat.csv"
TIMEOUT = 120.0
STDOUT_CLOSED = "Error: -: cannot write to stdout: it is closed or not open for writing"


def shell(command: str, cwd: Path, timeout: float = TIMEOUT) -> subprocess.CompletedProcess[bytes]:
    """command in bash (so `>&-`, `<&-`, `2>&-` and pipelines mean what they mean in a Makefile)."""
    return run_process(["bash", "-c", command], cwd=cwd, text=False, timeout=timeout)


def quatconv(*args: object) -> str:
    return " ".join(shlex.quote(str(a)) for a in [*QUATCONV, *args])


def run_into_closed_pipes(*args: object, stdout: bool = True, stderr: bool = False) -> tuple[int, bytes]:
    """quatconv ARGS with stdout (and/or stderr) a pipe whose reader has already gone: every write
    there fails with EPIPE, as after `| head -c 10` has read its bytes. Returns (exit code, what the
    other stream got)."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(
            [*QUATCONV, *map(str, args)],
            stdout=write_end if stdout else subprocess.PIPE,
            stderr=write_end if stderr else subprocess.PIPE,
            timeout=TIMEOUT,
        )
    finally:
        os.close(write_end)
    return proc.returncode, proc.stderr if stdout else proc.stdout


def assert_no_traceback(text: bytes | str) -> None:
    text = text.decode("utf-8", "replace") if isinstance(text, bytes) else text
    assert "Traceback" not in text and "Exception ignored" not in text, text


def temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp"))


# Closed and broken standard streams -----------------------------------------------------------------


def test_closed_stdout_for_the_output_is_exit_5_before_converting(tmp_path):
    result = shell(f"{quatconv('convert', ARM, '-o', '-')} >&-", tmp_path)
    assert result.returncode == 5, result.stderr
    assert result.stderr.decode().splitlines() == [STDOUT_CLOSED]
    assert list(tmp_path.iterdir()) == []


def test_closed_stdout_for_the_report_is_exit_5_and_nothing_is_written(tmp_path):
    result = shell(f"{quatconv('convert', ARM, '-o', 'arm.glb', '--report', 'json')} >&-", tmp_path)
    assert result.returncode == 5, result.stderr
    assert result.stderr.decode().splitlines() == [STDOUT_CLOSED]
    assert list(tmp_path.iterdir()) == []


def test_closed_stdout_that_is_not_used_changes_nothing(tmp_path):
    result = shell(f"{quatconv('convert', ARM, '-o', 'arm.glb')} >&-", tmp_path)
    assert result.returncode == 0, result.stderr
    assert gltf_readback.animations(tmp_path / "arm.glb")


@pytest.mark.parametrize("command", [["inspect", ARM], ["--version"]])
def test_closed_stdout_for_inspect_and_version_is_exit_5(tmp_path, command):
    result = shell(f"{quatconv(*command)} >&-", tmp_path)
    assert result.returncode == 5, result.stderr
    assert result.stderr.decode().splitlines() == [STDOUT_CLOSED]


def test_closed_stdin_as_the_input_is_exit_3(tmp_path):
    result = shell(f"{quatconv('convert', '-', '-o', 'out.glb')} <&-", tmp_path)
    assert result.returncode == 3, result.stderr
    assert result.stderr.decode().splitlines() == [
        "Error: <stdin>: cannot read: it is closed or not open for reading"
    ]
    assert list(tmp_path.iterdir()) == []


def test_closed_stdin_that_is_not_used_changes_nothing(tmp_path):
    result = shell(f"{quatconv('convert', ARM, '-o', 'arm.glb', '-q')} <&-", tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stderr == b""


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_closed_stderr_drops_the_messages_and_keeps_the_exit_code(tmp_path, jobs):
    (tmp_path / "bad.csv").write_text("time,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,zero,1\n")
    (tmp_path / "arm.csv").write_bytes(ARM.read_bytes())
    good = shell(f"{quatconv('convert', 'arm.csv', '-o', 'arm.glb')} 2>&-", tmp_path)
    assert good.returncode == 0 and good.stdout == b""
    assert gltf_readback.animations(tmp_path / "arm.glb")
    bad = shell(f"{quatconv('convert', 'bad.csv', '-o', 'bad.glb')} 2>&-", tmp_path)
    assert bad.returncode == 3 and bad.stdout == b""
    batch = shell(f"{quatconv('convert', 'arm.csv', 'bad.csv', '-d', 'out', '-j', jobs)} 2>&-", tmp_path)
    assert batch.returncode == 3 and batch.stdout == b""
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["arm.glb"]


def test_stderr_into_a_closed_pipe_drops_the_messages(tmp_path):
    code, stdout = run_into_closed_pipes(
        "convert", ARM, "-o", tmp_path / "arm.glb", stdout=False, stderr=True
    )
    assert code == 0 and stdout == b""
    assert gltf_readback.animations(tmp_path / "arm.glb")
    code, _ = run_into_closed_pipes(
        "convert", tmp_path / "missing.csv", "-o", tmp_path / "m.glb", stdout=False, stderr=True
    )
    assert code == 2  # click's usage error: INPUT does not exist


def test_report_json_into_a_closed_pipe_is_a_quiet_141(tmp_path):
    code, stderr = run_into_closed_pipes("convert", ARM, "-o", tmp_path / "arm.glb", "--report", "json", "-q")
    assert (code, stderr) == (141, b"")


def test_batch_report_json_into_a_closed_pipe_is_a_quiet_141_without_temporaries(tmp_path):
    inputs = []
    for index in range(4):
        inputs.append(tmp_path / f"arm{index}.csv")
        inputs[-1].write_bytes(ARM.read_bytes())
    out = tmp_path / "out"
    code, stderr = run_into_closed_pipes("convert", *inputs, "-d", out, "-j", "2", "--report", "json", "-q")
    assert (code, stderr) == (141, b"")
    assert temporaries(out) == []


def test_report_json_piped_to_true_in_a_shell(tmp_path):
    """`--report json | true`: true may leave before or after the report is written, so the exit code
    is 141 or 0; either way no traceback, and the output is written."""
    result = shell(
        f"{quatconv('convert', ARM, '-o', 'arm.glb', '--report', 'json', '-q')} | true;"
        ' echo "status ${PIPESTATUS[0]}" >&2',
        tmp_path,
    )
    assert result.stderr.decode() in ("status 141\n", "status 0\n")
    assert gltf_readback.animations(tmp_path / "arm.glb")


@pytest.fixture(scope="module")
def big_glb(tmp_path_factory) -> Path:
    """A GLB with 3,000 nodes: `inspect` prints well over a pipe's 64 kB buffer about it."""
    folder = tmp_path_factory.mktemp("big")
    nodes = 3000
    lines = ["node,time,qx,qy,qz,qw"]
    for n in range(nodes):
        lines += [f"n{n},0,0,0,0,1", f"n{n},1,0,0.7071068,0,0.7071068"]
    (folder / "big.csv").write_text("\n".join(lines) + "\n")
    run(
        "convert",
        folder / "big.csv",
        "-o",
        folder / "big.glb",
        "-q",
        "--mesh",
        "none",
        check=True,
        timeout=TIMEOUT,
    )
    return folder / "big.glb"


@pytest.mark.parametrize("as_json", [False, True])
def test_inspect_into_head_is_a_quiet_141(tmp_path, big_glb, as_json):
    flags = ["--json"] if as_json else []
    result = shell(
        f'{quatconv("inspect", big_glb, *flags)} | head -c 10; echo "status ${{PIPESTATUS[0]}}" >&2', tmp_path
    )
    assert len(result.stdout) == 10
    assert result.stderr.decode() == "status 141\n"


@pytest.mark.parametrize("command", [["--help"], ["convert", "--help"], ["--version"]])
def test_help_and_version_into_a_closed_pipe_are_a_quiet_141(command):
    assert run_into_closed_pipes(*command) == (141, b"")


def test_plot_with_stdout_and_stderr_closed_still_writes_its_image(tmp_path):
    """plot writes only its image (-o must name a .png or .svg file); its messages go to stderr."""
    result = shell(f"{quatconv('plot', ARM, '-o', 'arm.svg')} >&- 2>&-", tmp_path)
    assert result.returncode == 0
    assert (tmp_path / "arm.svg").read_bytes().startswith(b"<?xml")


# A TMPDIR too long for a socket ---------------------------------------------------------------------


@pytest.fixture
def long_tmpdir(tmp_path_factory) -> dict[str, str]:
    """The environment with TMPDIR ~120 characters long, as in Bazel sandboxes and CI runners: more
    than an AF_UNIX socket path may hold once multiprocessing adds its own folder and name."""
    base = tmp_path_factory.mktemp("t")
    folder = base / ("sandbox-" + "x" * max(1, 120 - len(str(base)) - 9))
    folder.mkdir()
    assert len(str(folder)) >= 120
    return {**os.environ, "TMPDIR": str(folder)}


def test_jobs_under_a_long_tmpdir(tmp_path, long_tmpdir):
    inputs = [FIXTURES / "arm_quat.csv", FIXTURES / "tumble_matrix.csv"]
    result = run("convert", *inputs, "-d", tmp_path / "j2", "-j", "2", "-q", env=long_tmpdir, timeout=TIMEOUT)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    reference = run("convert", *inputs, "-d", tmp_path / "j1", "-q", timeout=TIMEOUT)
    assert reference.returncode == 0, reference.stderr
    for name in ("arm_quat.glb", "tumble_matrix.glb"):
        assert (tmp_path / "j2" / name).read_bytes() == (tmp_path / "j1" / name).read_bytes()
    assert list(Path(long_tmpdir["TMPDIR"]).iterdir()) == []  # multiprocessing's folder went elsewhere


def test_convert_many_under_a_long_tmpdir(tmp_path, long_tmpdir):
    code = (
        "import sys; from quatconv import convert_many\n"
        "results = list(convert_many([(sys.argv[1], sys.argv[2]), (sys.argv[3], sys.argv[4])]))\n"
        "print([r.exit_code for r in results], [r.error for r in results])\n"
    )
    pairs = [ARM, tmp_path / "a.glb", FIXTURES / "tumble_matrix.csv", tmp_path / "t.glb"]
    result = run(*pairs, code=code, env=long_tmpdir, timeout=TIMEOUT)
    assert result.returncode == 0, result.stderr
    assert result.stdout == "[0, 0] ['', '']\n"


def test_local_scheduler_under_a_long_tmpdir(tmp_path, long_tmpdir):
    inputs = [FIXTURES / "arm_quat.csv", FIXTURES / "tumble_matrix.csv"]
    result = run(
        "convert",
        *inputs,
        "-d",
        tmp_path / "out",
        "-q",
        "--scheduler",
        "local:2",
        env=long_tmpdir,
        timeout=TIMEOUT,
    )
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["arm_quat.glb", "tumble_matrix.glb"]


# Signals to the whole process group -----------------------------------------------------------------

LONG_CLIP_FPS = "1000"


@pytest.fixture(scope="module")
def long_clips(tmp_path_factory) -> list[Path]:
    """Four two-key CSVs 1,000 s long: at --fps 1000 each makes a GLB of about 20 MB, read at once and
    written long enough to be caught in the middle."""
    folder = tmp_path_factory.mktemp("long")
    paths = []
    for index in range(4):
        path = folder / f"clip{index}.csv"
        path.write_text("time,qx,qy,qz,qw\n0,0,0,0,1\n1000,0,0.7071068,0,0.7071068\n")
        paths.append(path)
    return paths


def _live_members(group: int) -> list[int]:
    """The processes of a process group that still run (zombies waiting to be reaped are not)."""
    members = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == group and fields[0] != "Z":
            members.append(int(entry))
    return members


def _stopped_while_writing(
    args: list[object],
    out: Path,
    sig: int,
    preexec_fn: Callable[[], None] | None = None,
    *,
    group: bool = True,
) -> tuple[subprocess.Popen, str, list[str]]:
    """Start quatconv ARGS in a process group of its own, send sig to the whole group (or, group False,
    to quatconv's process alone) once a temporary output appears in out, and wait for it. Returns the
    process, its stderr and the outputs that were complete when the signal was sent."""
    out.mkdir(exist_ok=True)
    proc = subprocess.Popen(
        [*QUATCONV, *map(str, args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=preexec_fn,
    )
    try:
        deadline = time.monotonic() + TIMEOUT
        while not temporaries(out) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.002)
        assert temporaries(out), "no temporary output appeared"
        complete = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
        if group:
            os.killpg(proc.pid, sig)
        else:
            os.kill(proc.pid, sig)
        _, stderr = proc.communicate(timeout=TIMEOUT)
        deadline = time.monotonic() + TIMEOUT
        while _live_members(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _live_members(proc.pid) == [], "a process of the run outlived it"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc, stderr.decode("utf-8", "replace"), complete


def _default_sigint() -> None:
    # A test run started in the background inherits an ignored SIGINT; quatconv gets the default back.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


STOPS = [(signal.SIGTERM, 143, ""), (signal.SIGINT, 130, "Error: interrupted\n"), (signal.SIGHUP, 129, "")]


@pytest.mark.parametrize(("sig", "code", "message"), STOPS, ids=["SIGTERM", "SIGINT", "SIGHUP"])
def test_a_signal_to_the_group_stops_a_batch_at_once_with_nothing_left(
    tmp_path, long_clips, sig, code, message
):
    """The parent and its workers all get the signal: the run ends with 128 + N, each worker removes its
    temporary file, and no file is started or finished after the signal."""
    out = tmp_path / "out"
    args = ["convert", *long_clips, "-d", out, "-j", "2", "--fps", LONG_CLIP_FPS, "-q"]
    proc, stderr, complete = _stopped_while_writing(args, out, sig, _default_sigint)
    assert proc.returncode == code, stderr
    assert stderr == message
    assert temporaries(out) == []
    assert sorted(p.name for p in out.iterdir()) == complete


@pytest.mark.parametrize(("sig", "code", "message"), STOPS[:2], ids=["SIGTERM", "SIGINT"])
def test_a_signal_to_quatconv_alone_stops_its_workers_too(tmp_path, long_clips, sig, code, message):
    """`kill PID` or `docker stop` signal the parent only: it stops its workers, which remove their
    temporary files, instead of waiting for them to finish their files."""
    out = tmp_path / "out"
    args = ["convert", *long_clips, "-d", out, "-j", "2", "--fps", LONG_CLIP_FPS, "-q"]
    proc, stderr, complete = _stopped_while_writing(args, out, sig, _default_sigint, group=False)
    assert proc.returncode == code, stderr
    assert stderr == message
    assert temporaries(out) == []
    assert sorted(p.name for p in out.iterdir()) == complete


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_signal_to_the_group_stops_one_conversion_with_nothing_left(tmp_path, long_clips, sig):
    out = tmp_path / "out"
    args = ["convert", long_clips[0], "-o", out / "clip.glb", "--fps", LONG_CLIP_FPS, "-q"]
    proc, stderr, _ = _stopped_while_writing(args, out, sig)
    assert proc.returncode == 128 + sig, stderr
    assert stderr == ""
    assert list(out.iterdir()) == []


def test_a_hangup_ignored_at_start_stays_ignored(tmp_path, long_clips):
    """Under nohup (SIGHUP ignored before quatconv starts) a hang-up does not stop the conversion."""
    proc = subprocess.Popen(
        [*QUATCONV, "convert", long_clips[0], "-o", tmp_path / "clip.glb", "--fps", "50"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN),
    )
    assert proc.stderr is not None
    first = proc.stderr.readline()  # "read as ...": it has started and is converting
    os.killpg(proc.pid, signal.SIGHUP)
    _, rest = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0, first + rest
    assert b"read as" in first and b"wrote" in rest
    assert gltf_readback.animations(tmp_path / "clip.glb")


# A worker killed outright ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def eight_clips(tmp_path_factory) -> tuple[list[Path], Path]:
    """Eight two-key CSVs like long_clips (about 20 MB of GLB each at --fps 1000), and the folder of
    their -j 1 outputs (outside every test's tmp_path: the reference, not a test's output)."""
    folder = tmp_path_factory.mktemp("eight")
    paths = []
    for index in range(8):
        path = folder / f"walk{index}.csv"
        path.write_text(f"time,qx,qy,qz,qw\n0,0,0,0,1\n1000,0,{0.5 + index / 100:.2f},0,0.8\n")
        paths.append(path)
    reference = folder / "j1"
    result = run("convert", *paths, "-d", reference, "--fps", LONG_CLIP_FPS, "-q", timeout=TIMEOUT * 3)
    assert result.returncode == 0, result.stderr
    return paths, reference


def _writer_of_a_temporary(group: int, out: Path, proc: subprocess.Popen) -> tuple[int, str]:
    """A process of the group with a temporary output in out open (a worker writing it), and the name
    of that output."""
    deadline = time.monotonic() + TIMEOUT
    while proc.poll() is None and time.monotonic() < deadline:
        for pid in _live_members(group):
            try:
                targets = [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
            except OSError:
                continue  # it ended, or closed a descriptor while being looked at
            for target in targets:
                name = os.path.basename(target)
                if os.path.dirname(target) == str(out) and name.startswith(".") and name.endswith(".tmp"):
                    return pid, name[1:].rsplit(".", 2)[0]  # .walk3.glb.RANDOM.tmp: walk3.glb
        time.sleep(0.002)
    raise AssertionError("no worker was seen writing a temporary output")


def _run_killing_a_writer(command: list, out: Path) -> tuple[subprocess.Popen, str, bytes, bytes]:
    """Run command in a session of its own, SIGKILL the worker seen writing a temporary output in out,
    and wait for the run: (the process, the killed worker's output name, stdout, stderr). The group is
    killed if the run outlives a failure here."""
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        worker, killed = _writer_of_a_temporary(proc.pid, out, proc)
        assert worker != proc.pid
        os.kill(worker, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=TIMEOUT)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc, killed, stdout, stderr


def test_a_killed_worker_fails_its_own_file_and_the_batch_goes_on(tmp_path, eight_clips):
    """SIGKILL (the OOM killer, kill -9) to a -j 2 worker while it writes: that file alone fails, with a
    one-line reason; every other file is converted as -j 1 converts it, and nothing is left behind."""
    clips, reference = eight_clips
    out = tmp_path / "out"
    out.mkdir()
    command = [*QUATCONV, "convert", *map(str, clips), "-d", str(out), "-j", "2", "--fps", LONG_CLIP_FPS]
    proc, killed, _, stderr_bytes = _run_killing_a_writer(command, out)
    deadline = time.monotonic() + TIMEOUT
    while _live_members(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _live_members(proc.pid) == [], "a process of the run outlived it"
    stderr = stderr_bytes.decode("utf-8", "replace")
    assert_no_traceback(stderr)
    assert proc.returncode == 1, stderr
    source = next(path for path in clips if path.stem == Path(killed).stem)
    errors = [line for line in stderr.splitlines() if line.startswith("Error:")]
    assert errors == [f"Error: {source}: not converted: its worker process was killed (signal 9, SIGKILL)"]
    assert stderr.splitlines()[-1] == "quatconv: 8 files: 7 converted, 1 failed (exit 1)"
    assert temporaries(out) == []
    expected = sorted(f"{path.stem}.glb" for path in clips if path != source)
    assert sorted(p.name for p in out.iterdir()) == expected
    for name in expected:
        assert (out / name).read_bytes() == (reference / name).read_bytes(), name


# Referenced files that are not regular files --------------------------------------------------------


@pytest.fixture
def outside(tmp_path_factory) -> Path:
    """A folder outside tmp_path (the validator must not open a glTF whose buffer is a FIFO)."""
    return tmp_path_factory.mktemp("refs")


def _gltf_with_a_bin(folder: Path) -> Path:
    result = run("convert", ARM, "-o", folder / "arm.gltf", "-q", timeout=TIMEOUT)
    assert result.returncode == 0, result.stderr
    return folder / "arm.gltf"


def _replace_with(path: Path, kind: str) -> None:
    path.unlink()
    if kind == "FIFO":
        os.mkfifo(path)
    elif kind == "directory":
        path.mkdir()
    else:
        try:
            os.mknod(path, 0o600 | stat.S_IFCHR, os.makedev(1, 5))  # what /dev/zero is
        except PermissionError:
            pytest.skip("making a device node needs CAP_MKNOD")


@pytest.mark.parametrize("kind", ["FIFO", "directory", "character device"])
def test_a_buffer_that_is_not_a_regular_file_is_exit_3_and_never_opened(tmp_path, outside, kind):
    gltf = _gltf_with_a_bin(outside)
    _replace_with(outside / "arm.bin", kind)
    result = run("convert", gltf, "-o", tmp_path / "out.glb", timeout=60)
    assert result.returncode == 3, result.stderr
    assert result.stderr.splitlines()[-1] == (
        f"Error: {gltf}: /buffers/0/uri: 'arm.bin' names {outside / 'arm.bin'}, which is a {kind}; "
        "buffers and images must be regular files"
    )
    assert list(tmp_path.iterdir()) == []


def test_an_image_that_is_a_fifo_is_exit_3_and_never_opened(tmp_path, outside):
    source = REAL_GLTF / "assimp" / "MorphStressTest"
    folder = outside / "model"
    shutil.copytree(source, folder)
    (folder / "TinyGrid.png").unlink()
    os.mkfifo(folder / "TinyGrid.png")
    images = json.loads((folder / "MorphStressTest.gltf").read_text())["images"]
    index = next(i for i, image in enumerate(images) if image.get("uri") == "TinyGrid.png")
    for output in ("out.glb", "out.gltf"):
        result = run("convert", folder / "MorphStressTest.gltf", "-o", tmp_path / output, timeout=60)
        assert result.returncode == 3, result.stderr
        assert result.stderr.splitlines()[-1] == (
            f"Error: {folder / 'MorphStressTest.gltf'}: /images/{index}/uri: 'TinyGrid.png' names "
            f"{folder / 'TinyGrid.png'}, which is a FIFO; buffers and images must be regular files"
        )
    assert list(tmp_path.iterdir()) == []


def _feed_fifo(fifo: Path, data: bytes) -> threading.Thread:
    def feed() -> None:
        try:
            with open(fifo, "wb") as handle:  # blocks until quatconv opens it
                handle.write(data)
        except BrokenPipeError:
            pass

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    return writer


def test_model_as_a_fifo_is_read_once(tmp_path, outside):
    model = outside / "arm.glb"
    assert run("convert", ARM, "-o", model, "-q", timeout=TIMEOUT).returncode == 0
    fifo = outside / "model-pipe"
    os.mkfifo(fifo)
    writer = _feed_fifo(fifo, model.read_bytes())
    result = run("convert", ARM, "--model", fifo, "-o", tmp_path / "attached.glb", timeout=60)
    writer.join(timeout=5)
    assert result.returncode == 0, result.stderr
    assert (
        gltf_readback.animations(tmp_path / "attached.glb").keys() == gltf_readback.animations(model).keys()
    )


def test_model_as_a_fifo_in_a_batch_is_a_usage_error(tmp_path, outside):
    """Each input of a batch reads --model again: a FIFO would be empty (or block) for the second one."""
    fifo = outside / "model-pipe"
    os.mkfifo(fifo)
    second = outside / "arm2.csv"
    second.write_bytes(ARM.read_bytes())
    result = run("convert", ARM, second, "-d", tmp_path / "out", "--model", fifo, timeout=60)
    assert result.returncode == 2, result.stderr
    assert (
        f"Error: Invalid value for '--model': '{fifo}': is a FIFO; a batch reads --model once for each "
        "input, so it must be a regular file"
    ) in result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", ["FIFO", "directory"])
def test_mesh_that_is_not_a_regular_file_is_a_usage_error(tmp_path, outside, kind):
    mesh = outside / "mesh.stl"
    if kind == "FIFO":
        os.mkfifo(mesh)
    else:
        mesh.mkdir()
    result = run("convert", ARM, "-o", tmp_path / "out.glb", "--mesh", mesh, timeout=60)
    assert result.returncode == 2, result.stderr
    assert f"Error: Invalid value for '--mesh': '{mesh}': is a {kind}; expected a mesh file" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_live_members_sees_a_running_group_and_not_an_ended_one():
    """The check above cannot pass by seeing nothing: a sleeping group is seen until it ends."""
    proc = subprocess.Popen(["sleep", "60"], start_new_session=True)
    try:
        assert _live_members(proc.pid) == [proc.pid]
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert _live_members(proc.pid) == []


def test_a_killed_worker_of_convert_many_fails_its_own_pair_and_leaves_no_temporary(tmp_path, eight_clips):
    """The library's default pool as the -j pool: SIGKILL to a worker while it writes fails that pair
    alone (exit code 1, the reason), the others convert, and the killed worker's temporary file is
    removed once the pool has ended."""
    clips, reference = eight_clips
    out = tmp_path / "out"
    out.mkdir()
    code = (
        "import sys; from quatconv import ConvertOptions, convert_many\n"
        "pairs = [(p, sys.argv[1] + '/' + p.rsplit('/', 1)[1][:-4] + '.glb') for p in sys.argv[2:]]\n"
        f"options = ConvertOptions.from_flat(fps={float(LONG_CLIP_FPS)})\n"
        "for r in convert_many(pairs, options):\n"
        "    print(r.exit_code, r.error)\n"
    )
    proc, killed, stdout_bytes, stderr_bytes = _run_killing_a_writer(
        [sys.executable, "-c", code, str(out), *map(str, clips)], out
    )
    assert proc.returncode == 0, stderr_bytes.decode("utf-8", "replace")
    source = next(path for path in clips if path.stem == Path(killed).stem)
    lines = stdout_bytes.decode().splitlines()
    assert sorted(lines) == sorted(
        ["0 "] * 7 + [f"1 {source}: not converted: its worker process was killed (signal 9, SIGKILL)"]
    )
    assert temporaries(out) == []
    expected = sorted(f"{path.stem}.glb" for path in clips if path != source)
    assert sorted(p.name for p in out.iterdir()) == expected
    for name in expected:
        assert (out / name).read_bytes() == (reference / name).read_bytes(), name
