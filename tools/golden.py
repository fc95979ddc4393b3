"""Golden-output harness: record what the quatconv command line does, and check that it still does.

Why: the package gets restructured (modules moved, code shared differently) and such a change must not
change behaviour. This tool runs a fixed, deterministic list of `python -m quatconv ...` commands over
every CSV fixture (fixtures/*.csv) and every real glTF/GLB file (tests/data/real-gltf, recursively), plus
a few error cases, and records per command its exit code, the sha256 of stdout and stderr, stderr's text
when it is short, and the sha256 and size of every file the command created. `check` runs the same
commands again and prints every difference. A difference is not necessarily a bug, but it must be
explained in the commit that makes it (and that commit re-records the manifest).

It drives quatconv only through its command line, in subprocesses, and never imports it, so it works
unchanged whatever the package's internal layout.

Each command runs in a fresh temporary working folder (outside the repository and outside any pytest
tmp_path, so the test suite's validator does not see outputs of deliberately bad commands), with its
input copied in (a glTF/GLB input with the whole folder it lies in, for the buffers and images it
references) and named by its base name, so that paths in messages are relative and stable. The
environment is PATH, HOME (an empty folder per command), PYTHONPATH when set, LANG=C.UTF-8, PYTHONHASHSEED=0 and
NPY_DISABLE_CPU_FEATURES (numpy's code paths beyond the x86-64-v2 baseline off: with AVX-512 numpy takes
float64 arctan2, arcsin and the like from SVML, whose last bits differ from the other paths', and a CSV
of Euler angles prints all 17 digits; numpy itself is pinned by constraints.txt); stdin is
/dev/null (or the named input file) and there is no terminal. The manifest names each input relative to
the repository in its `argv`. Nothing is normalised: every recorded field is compared byte for byte.
The only run-dependent output quatconv has, the time taken that `convert -v` prints, is why no command
uses -v. Results do not depend on --jobs, on PYTHONHASHSEED or on the temporary folder's path.

Usage:
    python tools/golden.py record [--manifest PATH] [--jobs N]   # writes tests/golden/manifest.json
    python tools/golden.py check [--manifest PATH] [--jobs N]    # exit 1 and a diff on any difference
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "fixtures"
REAL_GLTF = ROOT / "tests" / "data" / "real-gltf"
DEFAULT_MANIFEST = ROOT / "tests" / "golden" / "manifest.json"
MANIFEST_FORMAT = 1
STDERR_TEXT_LIMIT = 400
TIMEOUT_S = 120.0
TRACEBACK = "Traceback (most recent call last)"
HASH_SEED = "0"
NUMPY_BASELINE_ONLY = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"
"""numpy 2.4's dispatched x86 features (numpy._core._multiarray_umath.__cpu_dispatch__), all turned off."""

# The reading options each fixture needs (see fixtures/make_fixtures.py and README "The CSV format").
FIXTURE_OPTIONS: dict[str, list[str]] = {
    "arm_quat.csv": [],
    "door_euler.csv": ["--euler", "XYZ", "--degrees"],
    "hinge_axis_angle.csv": ["--degrees"],
    "imu_rotvec.csv": ["--columns", "time=timestamp"],
    "tumble_matrix.csv": [],
}


@dataclass(frozen=True)
class Command:
    """One quatconv invocation. `inputs` are repository-relative paths copied into the working folder;
    `args` name them by base name. `stdin` is a repository-relative file fed on standard input."""

    id: str
    args: tuple[str, ...]
    inputs: tuple[str, ...] = ()
    stdin: str | None = None

    def argv(self) -> list[str]:
        """The command line as recorded: inputs named relative to the repository."""
        names = {Path(p).name: p for p in self.inputs}
        return ["python", "-m", "quatconv", *(names.get(a, a) for a in self.args)]


@dataclass
class Result:
    entry: dict[str, Any]
    stderr_text: str = field(default="")


def _cmd(key: str, *args: str, inputs: Sequence[str] = (), stdin: str | None = None) -> Command:
    return Command(id=key, args=tuple(args), inputs=tuple(inputs), stdin=stdin)


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def fixture_files() -> list[Path]:
    return sorted(FIXTURES.glob("*.csv"))


def real_gltf_files() -> list[Path]:
    return sorted(
        (p for p in REAL_GLTF.rglob("*") if p.is_file() and p.suffix.lower() in (".gltf", ".glb")),
        key=lambda p: p.relative_to(REAL_GLTF).as_posix(),
    )


def animation_names(path: Path) -> list[str]:
    """Names of the animations in a glTF/GLB file, read from its JSON (not with quatconv)."""
    data = path.read_bytes()
    if data[:4] == b"glTF":
        length, kind = struct.unpack_from("<II", data, 12)
        if kind != 0x4E4F534A:  # "JSON"
            return []
        data = data[20 : 20 + length]
    doc = json.loads(data.decode("utf-8"))
    return [a.get("name", f"animation{i}") for i, a in enumerate(doc.get("animations", []))]


def csv_commands(path: Path) -> list[Command]:
    rel = _rel(path)
    name = path.name
    opts = FIXTURE_OPTIONS.get(name, [])
    base = f"csv/{path.stem}"

    def conv(key: str, *args: str) -> Command:
        return _cmd(f"{base}/{key}", "convert", name, *args, *opts, inputs=[rel])

    return [
        conv("glb", "-o", "out.glb"),
        conv("gltf", "-o", "out.gltf"),
        conv("glb-stdout", "-o", "-"),
        conv("fps30", "-o", "out.glb", "--fps", "30"),
        conv("max-error", "-o", "out.glb", "--max-error", "0.05"),
        conv("short", "-o", "out.glb", "--rotation-storage", "short"),
        conv("csv", "-o", "out.csv"),
        conv("csv-euler", "-o", "out.csv", "--rotation", "euler", "--out-euler", "XYZ", "--out-degrees"),
        conv("csv-matrix", "-o", "out.csv", "--rotation", "matrix"),
        conv("report-file", "-o", "out.glb", "--report", "report.json"),
        conv("report-stdout", "-o", "out.glb", "--report", "json"),
        conv("dry-run", "--dry-run"),
        _cmd(f"{base}/inspect", "inspect", name, *opts, inputs=[rel]),
        _cmd(f"{base}/inspect-json", "inspect", "--json", name, *opts, inputs=[rel]),
    ]


def gltf_commands(path: Path) -> list[Command]:
    rel = _rel(path)
    name = path.name
    base = f"gltf/{path.relative_to(REAL_GLTF).as_posix()}"

    def conv(key: str, *args: str) -> Command:
        return _cmd(f"{base}/{key}", "convert", name, *args, inputs=[rel])

    commands = [
        conv("glb", "-o", "out.glb"),
        conv("fps30", "-o", "out.glb", "--fps", "30"),
        conv("max-error", "-o", "out.glb", "--max-error", "0.05"),
        conv("short", "-o", "out.glb", "--rotation-storage", "short"),
        conv("csv", "-o", "out.csv"),
    ]
    animations = animation_names(path)
    if len(animations) > 1:
        commands.append(conv("csv-first-animation", "-o", "out.csv", "--animation", animations[0]))
    commands += [
        conv("report-stdout", "-o", "out.glb", "--report", "json"),
        _cmd(f"{base}/inspect-json", "inspect", "--json", name, inputs=[rel]),
    ]
    return commands


def error_commands() -> list[Command]:
    triangle = "tests/data/real-gltf/khronos/AnimatedTriangle.gltf"
    door = "fixtures/door_euler.csv"
    hinge = "fixtures/hinge_axis_angle.csv"
    arm = "fixtures/arm_quat.csv"
    imu = "fixtures/imu_rotvec.csv"
    tumble = "fixtures/tumble_matrix.csv"
    euler = ("--euler", "XYZ", "--degrees")
    return [
        # --max-step is a CSV option; 90 is its default value.
        _cmd("error/gltf-max-step-45", "convert", "AnimatedTriangle.gltf", "-o", "out.glb", "--max-step", "45", inputs=[triangle]),
        _cmd("error/gltf-max-step-90", "convert", "AnimatedTriangle.gltf", "-o", "out.glb", "--max-step", "90", inputs=[triangle]),
        _cmd("error/gltf-max-step-0", "convert", "AnimatedTriangle.gltf", "-o", "out.glb", "--max-step", "0", inputs=[triangle]),
        _cmd("error/gltf-euler", "convert", "AnimatedTriangle.gltf", "-o", "out.glb", *euler, inputs=[triangle]),
        _cmd("error/csv-animation", "convert", "door_euler.csv", "-o", "out.glb", "--animation", "x", *euler, inputs=[door]),
        _cmd("error/csv-out-rotation-storage", "convert", "door_euler.csv", "-o", "out.csv", "--rotation-storage", "short", *euler, inputs=[door]),
        _cmd("error/glb-out-rotation", "convert", "door_euler.csv", "-o", "out.glb", "--rotation", "euler", *euler, inputs=[door]),
        _cmd("error/byte-max-error", "convert", "arm_quat.csv", "-o", "out.glb", "--rotation-storage", "byte", "--max-error", "0.05", inputs=[arm]),
        _cmd("error/missing-file", "convert", "missing.csv", "-o", "out.glb"),
        _cmd("error/inspect-missing-file", "inspect", "missing.csv"),
        _cmd("error/euler-missing", "convert", "door_euler.csv", "-o", "out.glb", "--degrees", inputs=[door]),
        _cmd("error/euler-unit-missing", "convert", "door_euler.csv", "-o", "out.glb", "--euler", "XYZ", inputs=[door]),
        _cmd("error/inspect-euler-missing", "inspect", "door_euler.csv", inputs=[door]),
        _cmd("error/axis-angle-unit-missing", "convert", "hinge_axis_angle.csv", "-o", "out.glb", inputs=[hinge]),
        _cmd("misc/imu-timestamp-is-the-time-column", "convert", "imu_rotvec.csv", "-o", "out.glb", inputs=[imu]),
        _cmd("misc/stdin-to-stdout", "convert", "-", "-o", "-", *euler, stdin=door),
        _cmd("misc/batch-jobs-2", "convert", "arm_quat.csv", "tumble_matrix.csv", "-d", "anim", "-j", "2", inputs=[arm, tumble]),
    ]  # fmt: skip


def all_commands() -> list[Command]:
    commands: list[Command] = []
    for path in fixture_files():
        commands += csv_commands(path)
    for path in real_gltf_files():
        commands += gltf_commands(path)
    commands += error_commands()
    ids = [c.id for c in commands]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise SystemExit(f"golden: duplicate command ids: {duplicates}")
    return commands


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _snapshot(folder: Path) -> dict[str, tuple[str, int]]:
    files = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not p.is_symlink():
            data = p.read_bytes()
            files[p.relative_to(folder).as_posix()] = (_sha256(data), len(data))
    return files


def _copy_inputs(command: Command, work: Path) -> None:
    for rel in command.inputs:
        source = ROOT / rel
        if source.suffix.lower() in (".gltf", ".glb"):
            shutil.copytree(source.parent, work, dirs_exist_ok=True)
        else:
            shutil.copy2(source, work / source.name)


def run_command(command: Command, python: str) -> Result:
    scratch = Path(tempfile.mkdtemp(prefix="quatconv-golden-"))
    try:
        work = scratch / "work"
        home = scratch / "home"
        work.mkdir()
        home.mkdir()
        _copy_inputs(command, work)
        before = _snapshot(work)
        env = command_env(home)
        feed: dict[str, Any] = (
            {"input": (ROOT / command.stdin).read_bytes()} if command.stdin else {"stdin": subprocess.DEVNULL}
        )
        try:
            proc = subprocess.run(
                [python, "-m", "quatconv", *command.args],
                cwd=work,
                env=env,
                **feed,
                capture_output=True,
                timeout=TIMEOUT_S,
                start_new_session=True,
            )
            exit_code: int | str = proc.returncode
            stdout, stderr = proc.stdout, proc.stderr
        except subprocess.TimeoutExpired as exc:
            exit_code = "timeout"
            stdout, stderr = exc.stdout or b"", exc.stderr or b""
        after = _snapshot(work)
        text = stderr.decode("utf-8", errors="backslashreplace")
        entry: dict[str, Any] = {
            "id": command.id,
            "argv": command.argv(),
            "exit_code": exit_code,
            "stdout_sha256": _sha256(stdout),
            "stderr_sha256": _sha256(stderr),
            "stderr": text if len(text) < STDERR_TEXT_LIMIT else None,
            "traceback": TRACEBACK in text,
            "files": {
                name: {"sha256": sha, "size": size}
                for name, (sha, size) in after.items()
                if before.get(name) != (sha, size)
            },
        }
        removed = sorted(set(before) - set(after))
        if removed:
            entry["removed"] = removed
        if command.stdin:
            entry["stdin"] = command.stdin
        return Result(entry=entry, stderr_text=text)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def command_env(home: Path) -> dict[str, str]:
    """The commands' environment (the module docstring); PYTHONPATH, when set, is kept, so a checkout
    run with another checkout's interpreter (PYTHONPATH=$PWD .../python tools/golden.py) checks its own
    code, as check_interpreter makes sure."""
    env = {
        "PATH": os.environ.get("PATH", os.defpath),
        "HOME": str(home),
        "LANG": "C.UTF-8",
        "PYTHONHASHSEED": HASH_SEED,
        "NPY_DISABLE_CPU_FEATURES": NUMPY_BASELINE_ONLY,
    }
    if os.environ.get("PYTHONPATH"):
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    return env


def check_interpreter(python: str) -> None:
    """Refuse to record or check a quatconv that is not this repository's (a stale install elsewhere),
    probed in the environment the commands run in."""
    probe = subprocess.run(
        [python, "-c", "import quatconv, sys; sys.stdout.write(quatconv.__file__)"],
        capture_output=True,
        text=True,
        cwd=tempfile.gettempdir(),
        env=command_env(Path(tempfile.gettempdir())),
    )
    location = Path(probe.stdout).resolve() if probe.returncode == 0 else None
    if location is None or ROOT not in location.parents:
        raise SystemExit(
            f"golden: {python} does not import quatconv from {ROOT} (found: {location or probe.stderr.strip()});"
            " run `make .venv/.installed-test` and use .venv/bin/python"
        )


def run_all(commands: Sequence[Command], python: str, jobs: int) -> list[Result]:
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(lambda c: run_command(c, python), commands))


def _compact(value: Any) -> str:
    return json.dumps(value, sort_keys=True, ensure_ascii=False)


def dump_manifest(entries: Iterable[dict[str, Any]]) -> str:
    """JSON with sorted keys: one object per command, one field per line (a diff names the field)."""
    blocks = [
        "  {\n" + ",\n".join(f"   {_compact(k)}: {_compact(entry[k])}" for k in sorted(entry)) + "\n  }"
        for entry in entries
    ]
    return '{\n "commands": [\n' + ",\n".join(blocks) + f'\n ],\n "format": {MANIFEST_FORMAT}\n}}\n'


def load_manifest(path: Path) -> list[dict[str, Any]]:
    doc = json.loads(path.read_text(encoding="utf-8"))
    if doc.get("format") != MANIFEST_FORMAT:
        raise SystemExit(f"golden: {path}: manifest format {doc.get('format')!r}, expected {MANIFEST_FORMAT}")
    return doc["commands"]


def _indent(text: str | None) -> str:
    if text is None:
        return "    (not kept: 400 characters or more)"
    if text == "":
        return "    (empty)"
    return "\n".join("    | " + line for line in text.splitlines())


def diff_entry(old: dict[str, Any], new: dict[str, Any], new_stderr: str) -> list[str]:
    """Readable lines for every field of one command that differs; empty when they agree."""
    lines: list[str] = []
    for key in sorted(set(old) | set(new)):
        if key in ("id", "stderr", "files") or old.get(key) == new.get(key):
            continue
        lines.append(f"  {key}: {_compact(old.get(key))} -> {_compact(new.get(key))}")
    old_files, new_files = old.get("files", {}), new.get("files", {})
    for name in sorted(set(old_files) | set(new_files)):
        a, b = old_files.get(name), new_files.get(name)
        if a == b:
            continue
        if a is None:
            lines.append(f"  files[{name}]: new file ({b['size']} bytes, sha256 {b['sha256'][:12]})")
        elif b is None:
            lines.append(f"  files[{name}]: no longer written (was {a['size']} bytes)")
        else:
            lines.append(
                f"  files[{name}]: {a['size']} bytes sha256 {a['sha256'][:12]}"
                f" -> {b['size']} bytes sha256 {b['sha256'][:12]}"
            )
    if old.get("stderr_sha256") != new.get("stderr_sha256"):
        lines.append("  stderr was:")
        lines.append(_indent(old.get("stderr")))
        lines.append("  stderr now:")
        lines.append(_indent(new_stderr))
    return lines


def compare(old_entries: Sequence[dict[str, Any]], results: Sequence[Result]) -> list[str]:
    old_by_id = {e["id"]: e for e in old_entries}
    new_ids = {r.entry["id"] for r in results}
    report: list[str] = []
    for result in results:
        entry = result.entry
        old = old_by_id.get(entry["id"])
        if old is None:
            report.append(f"{entry['id']}: not in the manifest\n  argv: {_compact(entry['argv'])}")
            continue
        lines = diff_entry(old, entry, result.stderr_text)
        if lines:
            report.append(f"{entry['id']}: differs\n  argv: {_compact(entry['argv'])}\n" + "\n".join(lines))
    for old in old_entries:
        if old["id"] not in new_ids:
            report.append(f"{old['id']}: in the manifest but no longer run\n  argv: {_compact(old['argv'])}")
    return report


def _summary(results: Sequence[Result], seconds: float) -> str:
    crashed = [r.entry["id"] for r in results if r.entry["traceback"]]
    text = f"golden: {len(results)} commands in {seconds:.1f} s"
    if crashed:
        text += f"; {len(crashed)} with a traceback:\n" + "\n".join(f"  {c}" for c in crashed)
    return text


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=["record", "check"])
    parser.add_argument("--manifest", type=Path, default=DEFAULT_MANIFEST, help="default: %(default)s")
    parser.add_argument("--jobs", type=int, default=2, help="commands run at once (default: 2)")
    parser.add_argument("--python", default=sys.executable, help="interpreter that runs quatconv")
    args = parser.parse_args(argv)

    check_interpreter(args.python)
    commands = all_commands()
    start = time.monotonic()
    results = run_all(commands, args.python, max(1, args.jobs))
    seconds = time.monotonic() - start

    if args.action == "record":
        args.manifest.parent.mkdir(parents=True, exist_ok=True)
        args.manifest.write_text(dump_manifest(r.entry for r in results), encoding="utf-8")
        print(f"{_summary(results, seconds)}\nwrote {args.manifest}")
        return 0

    if not args.manifest.exists():
        print(f"golden: {args.manifest} does not exist: run `python tools/golden.py record` first")
        return 1
    report = compare(load_manifest(args.manifest), results)
    print(_summary(results, seconds))
    if report:
        print(f"{len(report)} command(s) differ from {args.manifest}:\n")
        print("\n\n".join(report))
        return 1
    print(f"all match {args.manifest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
