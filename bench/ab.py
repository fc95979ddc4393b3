"""A/B benchmark of two quatconv installs: `python bench/ab.py --a OLD/.venv/bin/python --b NEW/.venv/bin/python`.

Runs one fixed set of measurements against both installs, alternating A B A B within each measurement
(one unrecorded warm-up pair first, then --rounds pairs), and reports for each figure the median of A,
the median of B, B/A, the run-to-run spread of each side and a verdict. Written for the question "did
a change make quatconv slower?": both installs run the same command on the same generated input in the
same sitting, so machine load that drifts over minutes hits both alike.

Measurements (the CLI ones are real subprocesses, the venv's `quatconv` script, run through
bench/spawn.py for wall time, peak RSS and CPU time, with the work folder as the current directory so no
checkout's package shadows the install):

1. csv-euler: `convert IN.csv -o OUT.glb --euler XYZ --degrees --fps 30 -q` on bench/run.py's seeded
   1,000,000-row Euler CSV (bench/run.py write_euler_csv, as its part 1).
2. csv-node-quat: `convert IN.csv -o OUT.glb -q` on a seeded 1,000,000-row quaternion CSV with a node
   column (node,time,qx,qy,qz,qw; 20 nodes x 50,000 keys at 1 kHz, rows interleaved by node; bench/glb.py
   smooth_motion, %.6f), every key kept.
3. glb-fps30: `convert IN.glb -o OUT.glb --fps 30 -q` on bench/run.py part 4's GLB (bench/glb.py, 100
   nodes x 20,000 LINEAR keys at 60 fps, 40 MB).
4. glb-reduce: `convert IN.glb -o OUT.glb --max-error 0.05 -q` on the same GLB.
5. start-up: `quatconv --help` and a 10-row convert (bench/run.py's generator, 10 rows), each with
   3 x --rounds pairs (they are short and noisy).
6. in process (bench/ab_inproc.py in each install's python: import, one warm-up call, 3 timed calls;
   a child's figure is the median of its 3): read_csv of the 1M-row Euler CSV as the CLI reads it (the
   new API with parallel=True, as the old default did), read_csv with each version's library default, and
   read_gltf of the 40 MB GLB.

Spread of one side: (max - min) / median of its runs (the full range, not an interquartile range: with 5-7
runs the IQR is two points apart). A figure's spread is the larger of its two sides'. Verdict: "slower
(larger, for RSS) by more than its spread" when median B > median A x (1 + spread), else "within spread".
"B>A" counts the rounds in which B's run was worse than the A run just before it. "B/A of min" is the
ratio of the best runs (on a shared machine load only ever adds time, so the minimum is the least
disturbed run). CPU rows (user + system seconds of the child, its threads and the children it reaped;
for in-process cases, of the timed calls) are supplementary: less sensitive than wall time to other
work on the machine, but they count both processes of a forked parse and every thread, so they can
rise where the wall time falls; their verdicts are shown in parentheses.

The outputs of A and B are compared byte for byte (a restructure should change no output).
The report (machine, date, commits, table, notes) is printed and written to --report (bench/AB.md).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

BENCH = Path(__file__).resolve().parent
SPAWN = BENCH / "spawn.py"
INPROC = BENCH / "ab_inproc.py"
NODE_ROWS = 1_000_000
NODE_COUNT = 20
NODE_RATE = 1000.0
MAX_ERROR = 0.05
STARTUP_FACTOR = 3  # start-up commands run 3 x --rounds pairs


# --- inputs (run in the B install's python: they need numpy) ------------------------------------------


def generate(work: Path) -> None:
    """Write every input into work: in.csv, node_quat.csv, in.glb, ten.csv (all seeded)."""
    import glb
    import numpy as np
    import run

    run.write_euler_csv(work / "in.csv", run.ROWS)
    run.write_euler_csv(work / "ten.csv", 10)
    glb.write_rotation_glb(work / "in.glb", run.GLB_NODES, run.GLB_KEYS, run.GLB_RATE, run.SEED + 3)
    keys = NODE_ROWS // NODE_COUNT
    quats = glb.smooth_motion(NODE_COUNT, keys, NODE_RATE, run.SEED + 11)  # (nodes, keys, 4)
    names = np.array([f"joint{k:02d}" for k in range(NODE_COUNT)])
    with (work / "node_quat.csv").open("w") as f:
        f.write("node,time,qx,qy,qz,qw\n")
        for start in range(0, keys, 5000):  # rows interleaved: every node at one time, then the next time
            k = np.arange(start, min(start + 5000, keys))
            block = quats[:, k].transpose(1, 0, 2).reshape(-1, 4)
            cells = np.column_stack(
                [
                    np.tile(names, k.size),
                    np.repeat(np.char.mod("%.3f", k / NODE_RATE), NODE_COUNT),
                    np.char.mod("%.6f", block),
                ]
            )
            np.savetxt(f, cells, fmt="%s", delimiter=",")


# --- one install ---------------------------------------------------------------------------------------


@dataclass
class Install:
    label: str
    python: str
    quatconv: list[str]
    package: str = ""
    commit: str = ""
    dirty: bool = False
    version: str = ""


def probe(label: str, python: str) -> Install:
    """Where the install's quatconv lives, its git commit, and the command that runs its CLI."""
    script = Path(python).parent / "quatconv"
    cmd = [str(script)] if script.exists() else [python, "-m", "quatconv"]
    code = "import quatconv, os; print(os.path.dirname(os.path.abspath(quatconv.__file__)))"
    package = subprocess.run(
        [python, "-c", code], capture_output=True, text=True, check=True, cwd=tempfile.gettempdir()
    ).stdout.strip()
    inst = Install(label, python, cmd, package)

    def git(*args: str) -> str:
        done = subprocess.run(["git", "-C", package, *args], capture_output=True, text=True, check=False)
        return done.stdout.strip()

    inst.commit = git("rev-parse", "HEAD") or "unknown"
    inst.dirty = bool(git("status", "--porcelain", "--untracked-files=no", "--", "quatconv", "setup.py"))
    done = subprocess.run([*cmd, "--version"], capture_output=True, text=True, check=False)
    inst.version = done.stdout.strip() or done.stderr.strip().splitlines()[-1]
    return inst


# --- running children ----------------------------------------------------------------------------------


@dataclass
class Run:
    wall_s: float  # the child's wall time, or for in-process cases the median of its timed calls
    rss_mb: float
    cpu_s: float  # user + system CPU of the child, its threads and reaped children (or of the calls)


def spawn(cmd: Sequence[str], work: Path) -> Run:
    """Wall s, peak RSS MB and CPU s of cmd through bench/spawn.py, run in work; RuntimeError if it fails."""
    env = {k: v for k, v in os.environ.items() if k not in ("QUATCONV_WALK", "PYTHONPATH")}
    with tempfile.TemporaryFile() as err:
        launcher = subprocess.run(
            [sys.executable, "-S", str(SPAWN), *cmd], stdout=subprocess.PIPE, stderr=err, cwd=work, env=env
        )
        err.seek(0)
        message = err.read().decode(errors="replace").strip()
    fields = launcher.stdout.split()
    if launcher.returncode != 0 or len(fields) != 4 or fields[2] != b"0":
        raise RuntimeError(f"command failed: {' '.join(cmd)}\n{message}")
    return Run(float(fields[0]), int(fields[1]) * 1024 / 1e6, float(fields[3]))


@dataclass
class Measurement:
    name: str
    unit: str  # "s" or "ms"
    command: Callable[[Install, Path], list[str]]  # the child to run for one install in work
    output: Callable[[Install, Path], Path] | None = None  # its output file, compared A vs B
    inproc: bool = False  # the figure is the child's own timing (bench/ab_inproc.py), not its wall time
    factor: int = 1  # pairs = factor x rounds
    rss: bool = True  # also report peak RSS
    runs: dict[str, list[Run]] = field(default_factory=dict)
    api: dict[str, str] = field(default_factory=dict)
    load: tuple[float, float] = (0.0, 0.0)


def run_once(m: Measurement, inst: Install, work: Path) -> Run:
    cmd = m.command(inst, work)
    run = spawn(cmd, work)
    if m.inproc:
        result = json.loads(Path(cmd[-1]).read_text())
        m.api[inst.label] = result["api"]
        run.wall_s = statistics.median(result["seconds"])
        run.cpu_s = statistics.median(result["cpu"])
    return run


def measure(m: Measurement, a: Install, b: Install, rounds: int, work: Path) -> None:
    """One warm-up pair, then rounds x factor alternating pairs A B A B ..."""
    load0 = os.getloadavg()[0]
    run_once(m, a, work)
    run_once(m, b, work)
    m.runs = {a.label: [], b.label: []}
    for _ in range(rounds * m.factor):
        for inst in (a, b):
            m.runs[inst.label].append(run_once(m, inst, work))
    m.load = (load0, os.getloadavg()[0])
    med = {k: statistics.median(r.wall_s for r in v) for k, v in m.runs.items()}
    scale = 1e3 if m.unit == "ms" else 1.0
    print(
        f"{m.name}: A {med[a.label] * scale:.3f} {m.unit}, B {med[b.label] * scale:.3f} {m.unit} "
        f"(load {m.load[0]:.2f} -> {m.load[1]:.2f})",
        flush=True,
    )


def measurements() -> list[Measurement]:
    def cli(*args: str) -> Callable[[Install, Path], list[str]]:
        def command(inst: Install, work: Path) -> list[str]:
            filled = [
                a.replace("{OUT}", str(work / f"{inst.label}_")).replace("{W}", str(work)) for a in args
            ]
            return [*inst.quatconv, *filled]

        return command

    def out(name: str) -> Callable[[Install, Path], Path]:
        return lambda inst, work: work / f"{inst.label}_{name}"

    def inproc(case: str, source: str) -> Callable[[Install, Path], list[str]]:
        def command(inst: Install, work: Path) -> list[str]:
            return [
                inst.python,
                str(INPROC),
                case,
                str(work / source),
                str(work / f"{inst.label}_{case}.json"),
            ]

        return command

    e2e = ("--euler", "XYZ", "--degrees", "--fps", "30", "-q")
    return [
        Measurement(
            "csv-euler", "s", cli("convert", "{W}/in.csv", "-o", "{OUT}e2e.glb", *e2e), out("e2e.glb")
        ),
        Measurement(
            "csv-node-quat",
            "s",
            cli("convert", "{W}/node_quat.csv", "-o", "{OUT}node.glb", "-q"),
            out("node.glb"),
        ),
        Measurement(
            "glb-fps30",
            "s",
            cli("convert", "{W}/in.glb", "-o", "{OUT}fps30.glb", "--fps", "30", "-q"),
            out("fps30.glb"),
        ),
        Measurement(
            "glb-reduce",
            "s",
            cli("convert", "{W}/in.glb", "-o", "{OUT}reduce.glb", "--max-error", str(MAX_ERROR), "-q"),
            out("reduce.glb"),
        ),
        Measurement("startup-help", "ms", cli("--help"), factor=STARTUP_FACTOR, rss=False),
        Measurement(
            "startup-10-rows",
            "ms",
            cli("convert", "{W}/ten.csv", "-o", "{OUT}ten.glb", "--euler", "XYZ", "--degrees", "-q"),
            out("ten.glb"),
            factor=STARTUP_FACTOR,
            rss=False,
        ),
        Measurement("inproc-read_csv", "s", inproc("read_csv", "in.csv"), inproc=True),
        Measurement("inproc-read_csv-default", "s", inproc("read_csv_default", "in.csv"), inproc=True),
        Measurement("inproc-read_gltf", "ms", inproc("read_gltf", "in.glb"), inproc=True),
    ]


# --- the report ----------------------------------------------------------------------------------------


@dataclass
class Figure:
    name: str
    unit: str
    a: list[float]
    b: list[float]
    kind: str  # "time" or "rss"
    main: bool = True  # a figure of the brief (wall, RSS) rather than a supplementary one (CPU)

    @property
    def med_a(self) -> float:
        return statistics.median(self.a)

    @property
    def med_b(self) -> float:
        return statistics.median(self.b)

    @staticmethod
    def spread_of(values: Sequence[float]) -> float:
        return (max(values) - min(values)) / statistics.median(values)

    @property
    def spread(self) -> float:
        return max(self.spread_of(self.a), self.spread_of(self.b))

    @property
    def worse(self) -> bool:
        return self.med_b > self.med_a * (1.0 + self.spread)

    def verdict(self) -> str:
        if not self.worse:
            return "within spread"
        return ("slower" if self.kind == "time" else "larger") + " by more than its spread"


def figures(ms: Sequence[Measurement], a: Install, b: Install) -> list[Figure]:
    out = []
    for m in ms:
        scale = 1e3 if m.unit == "ms" else 1.0
        ra, rb = m.runs[a.label], m.runs[b.label]

        def values(runs: list[Run], attr: str, scale: float = scale) -> list[float]:
            return [getattr(r, attr) * scale for r in runs]

        wall = f"{m.name}, {'call' if m.inproc else 'wall'} {m.unit}"
        out.append(Figure(wall, m.unit, values(ra, "wall_s"), values(rb, "wall_s"), "time"))
        out.append(
            Figure(f"{m.name}, CPU {m.unit}", m.unit, values(ra, "cpu_s"), values(rb, "cpu_s"), "time", False)
        )
        if m.rss:
            out.append(
                Figure(
                    f"{m.name}, peak RSS MB", "MB", values(ra, "rss_mb", 1), values(rb, "rss_mb", 1), "rss"
                )
            )
    return out


def table(figs: Sequence[Figure]) -> list[str]:
    header = ["figure", "A median", "B median", "B/A", "spread A", "spread B", "B>A", "B/A of min", "verdict"]
    rows = [header]
    for f in figs:
        digits = ".3f" if f.unit == "s" else ".1f" if f.unit == "ms" else ".0f"
        worse = sum(y > x for x, y in zip(f.a, f.b, strict=True))
        rows.append(
            [
                f.name,
                f"{f.med_a:{digits}}",
                f"{f.med_b:{digits}}",
                f"{f.med_b / f.med_a:.3f}",
                f"{f.spread_of(f.a):.1%}",
                f"{f.spread_of(f.b):.1%}",
                f"{worse}/{len(f.a)}",
                f"{min(f.b) / min(f.a):.3f}",
                f.verdict() if f.main else f"({f.verdict()})",
            ]
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    right = set(range(1, 8))

    def line(row: Sequence[str]) -> str:
        cells = [
            c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True))
        ]
        return "| " + " | ".join(cells) + " |"

    rules = ["-" * (w + 1) + ":" if i in right else "-" * (w + 2) for i, w in enumerate(widths)]
    return [line(header), "|" + "|".join(rules) + "|", *(line(r) for r in rows[1:])]


def machine(load: Sequence[float]) -> list[str]:
    cpu = platform.processor() or "unknown"
    try:
        for text in Path("/proc/cpuinfo").read_text().splitlines():
            if text.startswith("model name"):
                cpu = text.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    u = platform.uname()
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return [
        f"- machine: {u.system} {u.release} {u.machine}; CPU: {cpu}; {usable} usable of {os.cpu_count()} CPUs; "
        f"shared with other work",
        "- load average (1, 5, 15 min) at start: " + " ".join(f"{x:.2f}" for x in load),
    ]


def outputs_note(ms: Sequence[Measurement], a: Install, b: Install, work: Path) -> str:
    same: list[str] = []
    differ: list[str] = []
    for m in ms:
        if m.output is None:
            continue
        pa, pb = m.output(a, work), m.output(b, work)
        digest = [hashlib.sha256(p.read_bytes()).hexdigest() for p in (pa, pb)]
        (same if digest[0] == digest[1] else differ).append(m.name)
    text = f"outputs of A and B byte-identical: {', '.join(same) or 'none'}"
    return text + (f"; differ: {', '.join(differ)}" if differ else "")


def report(args: argparse.Namespace, a: Install, b: Install, ms: Sequence[Measurement], extra: dict) -> str:
    figs = figures(ms, a, b)
    commits = [
        f"- {i.label}: {i.commit}{' (with uncommitted changes in quatconv/)' if i.dirty else ''}; {i.version}; "
        f"python {i.python}; package {i.package}"
        for i in (a, b)
    ]
    loads = "; ".join(f"{m.name} {m.load[0]:.2f}->{m.load[1]:.2f}" for m in ms)
    apis = "; ".join(f"{m.name}: A {m.api.get(a.label)}, B {m.api.get(b.label)}" for m in ms if m.inproc)
    notes = [
        f"{args.rounds} alternating pairs (A then B) per measurement after one unrecorded warm-up pair; "
        f"start-up commands {STARTUP_FACTOR * args.rounds} pairs",
        "spread of one side: (max - min) / median of its runs; a figure's spread is the larger of A's and "
        "B's; verdict 'slower (larger) by more than its spread' when median B > median A x (1 + spread); "
        "B>A: rounds in which B's run was worse than the A run just before it; B/A of min: the ratio "
        "of the best runs; CPU rows (user + system of the child with its threads and reaped children) are "
        "supplementary, their verdicts in parentheses",
        "in-process figures: each child imports quatconv, makes one warm-up call and 3 timed calls "
        "(perf_counter); a child's figure is the median of its 3; peak RSS is the child's (import and "
        "4 calls)",
        f"in-process APIs: {apis}",
        "inproc-read_csv is the like-for-like read (both fork the second parser of a large body, as the "
        "CLI does); inproc-read_csv-default shows the library default, which the restructure changed "
        "to never fork unless asked (parallel=False): an API change, not a slower code path",
        "inputs: " + extra["inputs"],
        outputs_note(ms, a, b, work=extra["work"]),
        f"load average (1 min) before -> after each measurement: {loads}",
        f"total time {extra['total']:.0f} s; load average at end: "
        + " ".join(f"{x:.2f}" for x in os.getloadavg()),
    ]
    when = time.strftime("%Y-%m-%d %H:%M %Z")
    return "\n".join(
        [
            "# quatconv A/B benchmark",
            "",
            f"One run of bench/ab.py, {when}: A = {a.commit[:7]}, B = {b.commit[:7]}. What is measured: "
            "the docstring of [ab.py](ab.py).",
            "",
            *machine(extra["load"]),
            f"- Python {platform.python_version()} (the harness)",
            *commits,
            "",
            *table(figs),
            "",
            *(f"- {n}" for n in notes),
            "",
        ]
    )


def describe_inputs(work: Path) -> str:
    sizes = {p: (work / p).stat().st_size / 1e6 for p in ("in.csv", "node_quat.csv", "in.glb")}
    return (
        f"in.csv 1,000,000 rows Euler XYZ degrees at 1 kHz ({sizes['in.csv']:.1f} MB, bench/run.py "
        f"write_euler_csv); node_quat.csv 1,000,000 rows, {NODE_COUNT} nodes x {NODE_ROWS // NODE_COUNT:,} "
        f"quaternion keys ({sizes['node_quat.csv']:.1f} MB); in.glb 100 nodes x 20,000 LINEAR keys "
        f"({sizes['in.glb']:.1f} MB, bench/glb.py with part 4's seed); ten.csv 10 rows"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--a", help="python executable of install A (the reference)")
    parser.add_argument("--b", help="python executable of install B (the candidate)")
    parser.add_argument("--rounds", type=int, default=7, help="alternating pairs per measurement (default 7)")
    parser.add_argument("--only", help="comma-separated measurement names (default: all)")
    parser.add_argument("--work", type=Path, help="keep inputs and outputs here (default: a temp folder)")
    parser.add_argument("--report", type=Path, default=BENCH / "AB.md", help="Markdown report (bench/AB.md)")
    parser.add_argument("--generate", type=Path, help=argparse.SUPPRESS)  # internal: write the inputs
    args = parser.parse_args(argv)
    if args.generate is not None:
        generate(args.generate)
        return 0
    if args.a is None or args.b is None:
        parser.error("--a and --b are required")
    ms = measurements()
    if args.only:
        wanted = set(args.only.split(","))
        if wanted - {m.name for m in ms}:
            parser.error(f"--only: choose from {','.join(m.name for m in ms)}")
        ms = [m for m in ms if m.name in wanted]
    started, load = time.perf_counter(), os.getloadavg()
    a, b = probe("A", args.a), probe("B", args.b)
    for inst in (a, b):
        print(f"{inst.label}: {inst.commit} {inst.version} ({inst.package})", flush=True)
    with tempfile.TemporaryDirectory(prefix="quatconv-ab-") as tmp:
        work = Path(tmp) if args.work is None else args.work.resolve()
        work.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        subprocess.run([args.b, str(Path(__file__).resolve()), "--generate", str(work)], check=True, cwd=work)
        print(f"inputs written in {time.perf_counter() - t0:.0f} s", flush=True)
        for m in ms:
            measure(m, a, b, args.rounds, work)
        extra = {
            "inputs": describe_inputs(work),
            "work": work,
            "load": load,
            "total": time.perf_counter() - started,
        }
        text = report(args, a, b, ms, extra)
    print("\n" + text, end="")
    args.report.write_text(text, encoding="utf-8")
    print(f"(written to {args.report})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
