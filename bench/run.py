"""quatconv benchmark (`make bench`): end to end, in-process conversion throughput, and start-up.

What is measured, and how:

1. End to end. A seeded 1,000,000-row Euler CSV (time,rx,ry,rz in degrees at 1 kHz, %.6f, about 50 MB)
   is converted by `quatconv convert IN -o OUT.glb --euler XYZ --degrees --fps 30 -q` and by the
   hand-written pandas + scipy + pygltflib script bench/baseline.py, run as real subprocesses in
   alternation (a, b, a, b, ...) after one unrecorded warm-up pair. Per child: wall seconds
   (perf_counter around spawn and os.wait4) and peak RSS (wait4's ru_maxrss), both taken by the small
   launcher bench/spawn.py so that this process's own peak RSS does not leak into the children's. Medians
   are reported, and the two GLBs are read back and compared (max angle between rotation keys, degrees).
2. In process, N = 1,000,000 keys: Euler -> quaternion, matrix -> quaternion (matrices with float32
   noise; quatconv checks orthonormality and projects to the nearest rotation), and slerp sampling of a
   1,000,000-key track at 1,000,000 sorted random times (track / Slerp construction included). quatconv
   and scipy alternate in one loop after a warm-up call each; medians in ns per key.
3. Start-up: `quatconv --help` and a 10-row convert, alternating, wall milliseconds. For reference the
   baseline column shows a bare `python -c pass` and bench/baseline.py on the same 10 rows.

Timings are never asserted (the machine may be shared and noisy): the script exits 0 unless a command
fails. The Markdown summary is printed and written to bench/out/results.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
OUT = BENCH / "out"
BIN = Path(sys.executable).parent
QUATCONV = str(BIN / "quatconv")
PYTHON = sys.executable

ROWS = 1_000_000
RATE = 1000.0  # Hz of the generated CSV
FPS = 30
N_KEYS = 1_000_000
SEED = 20240613
E2E_BUDGET_S = 75.0  # 7 end-to-end pairs if the warm-up pair says they fit in this, else 5 (~3 min in all)
INPROC_REPEATS = 5
STARTUP_REPEATS = 7


# --- data --------------------------------------------------------------------------------------------


def euler_walk(n: int, seed: int = SEED) -> np.ndarray:
    """(n, 3) degrees: a seeded random walk whose steps are smoothed over 64 samples (smooth-ish motion)."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(0.0, 0.4, size=(n + 63, 3))
    kernel = np.ones(64) / 64.0
    smooth = np.stack([np.convolve(steps[:, i], kernel, mode="valid") for i in range(3)], axis=1)
    return np.array([20.0, -35.0, 60.0]) + np.cumsum(smooth, axis=0)


def write_euler_csv(path: Path, n: int, seed: int = SEED) -> int:
    """Write `time,rx,ry,rz` with time = k / 1000 and every value as %.6f; return the file size."""
    data = np.empty((n, 4))
    data[:, 0] = np.arange(n) / RATE
    data[:, 1:] = euler_walk(n, seed)
    np.savetxt(path, data, fmt="%.6f", delimiter=",", header="time,rx,ry,rz", comments="")
    return path.stat().st_size


# --- child processes ---------------------------------------------------------------------------------


@dataclass
class Child:
    wall_s: float
    rss_mb: float


def run_child(cmd: Sequence[str]) -> Child:
    """Run cmd through bench/spawn.py: wall time and peak RSS (MB = 10^6 bytes) from os.wait4.

    The launcher keeps this process's own peak RSS out of the child's figure (see spawn.py).
    Raises RuntimeError with the child's stderr when the command fails.
    """
    with tempfile.TemporaryFile() as err:
        launcher = subprocess.run(
            [PYTHON, "-S", str(BENCH / "spawn.py"), *cmd], stdout=subprocess.PIPE, stderr=err, check=False
        )
        err.seek(0)
        message = err.read().decode(errors="replace").strip()
    fields = launcher.stdout.split()
    if launcher.returncode != 0 or len(fields) != 3 or fields[2] != b"0":
        code = fields[2].decode() if len(fields) == 3 else f"launcher {launcher.returncode}"
        raise RuntimeError(f"command failed (exit code {code}): {' '.join(cmd)}\n{message}")
    return Child(float(fields[0]), int(fields[1]) * 1024 / 1e6)


def alternate(commands: Sequence[Sequence[str]], repeats: int) -> list[list[Child]]:
    """Run the commands in turn (a, b, a, b, ...) `repeats` times; results per command."""
    results: list[list[Child]] = [[] for _ in commands]
    for _ in range(repeats):
        for i, cmd in enumerate(commands):
            results[i].append(run_child(cmd))
    return results


# --- GLB read-back -----------------------------------------------------------------------------------


def read_rotation(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Times (n,) and quaternions (n, 4) of the first rotation channel of a GLB, as float64."""
    import pygltflib

    doc = pygltflib.GLTF2().load(str(path))
    blob = doc.binary_blob()

    def accessor(index: int, width: int) -> np.ndarray:
        acc = doc.accessors[index]
        view = doc.bufferViews[acc.bufferView]
        offset = (view.byteOffset or 0) + (acc.byteOffset or 0)
        flat = np.frombuffer(blob, dtype="<f4", count=acc.count * width, offset=offset)
        return flat.reshape(acc.count, width).astype(np.float64) if width > 1 else flat.astype(np.float64)

    for animation in doc.animations:
        for channel in animation.channels:
            if channel.target.path == "rotation":
                sampler = animation.samplers[channel.sampler]
                return accessor(sampler.input, 1), accessor(sampler.output, 4)
    raise RuntimeError(f"{path}: no rotation channel")


def max_angle_deg(p: np.ndarray, q: np.ndarray) -> float:
    """Largest angle between corresponding rotations, in degrees (sign-blind, accurate for tiny angles)."""
    p = p / np.linalg.norm(p, axis=1, keepdims=True)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    q = np.where((np.einsum("ij,ij->i", p, q) < 0)[:, None], -q, q)
    angle = 2.0 * np.arctan2(np.linalg.norm(p - q, axis=1), np.linalg.norm(p + q, axis=1))
    return float(np.degrees(angle.max()))


# --- the three parts ---------------------------------------------------------------------------------


@dataclass
class Row:
    name: str
    ours: str
    other: str
    ratio: str
    target: str
    result: str


def fmt_ratio(x: float) -> str:
    return f"{x:.2f}x"


def verdict(ok: bool) -> str:
    return "pass" if ok else "miss"


def spread(values: Sequence[float], unit: str, scale: float = 1.0, fmt: str = ".2f") -> str:
    """'min-max unit' of a list of measurements, to show how noisy the medians are."""
    return f"{min(values) * scale:{fmt}}-{max(values) * scale:{fmt}} {unit}"


def end_to_end(work: Path, runs: int | None, notes: list[str]) -> list[Row]:
    """Part 1: quatconv CLI vs bench/baseline.py on the 1M-row CSV, as alternating subprocesses."""
    csv_path = work / "in.csv"
    t0 = time.perf_counter()
    size = write_euler_csv(csv_path, ROWS)
    print(f"wrote {csv_path.name}: {ROWS:,} rows, {size / 1e6:.1f} MB ({time.perf_counter() - t0:.1f} s)")
    out_q, out_b = work / "quatconv.glb", work / "baseline.glb"
    cmd_q = [QUATCONV, "convert", str(csv_path), "-o", str(out_q), "--euler", "XYZ", "--degrees"]
    cmd_q += ["--fps", str(FPS), "-q"]
    cmd_b = [PYTHON, str(BENCH / "baseline.py"), str(csv_path), str(out_b), str(FPS)]
    warm_q, warm_b = run_child(cmd_q), run_child(cmd_b)
    if runs is None:
        runs = 7 if 7 * (warm_q.wall_s + warm_b.wall_s) < E2E_BUDGET_S else 5
    print(f"end to end: warm-up {warm_q.wall_s:.2f} s / {warm_b.wall_s:.2f} s; {runs} alternating runs each")
    res_q, res_b = alternate([cmd_q, cmd_b], runs)
    wall_q = statistics.median(c.wall_s for c in res_q)
    wall_b = statistics.median(c.wall_s for c in res_b)
    rss_q = statistics.median(c.rss_mb for c in res_q)
    rss_b = statistics.median(c.rss_mb for c in res_b)
    notes.append(f"input CSV: {ROWS:,} rows, {size / 1e6:.1f} MB; end to end {runs} runs each, alternating")
    notes.append(
        f"end-to-end wall spread: quatconv {spread([c.wall_s for c in res_q], 's')}, "
        f"baseline {spread([c.wall_s for c in res_b], 's')}"
    )

    times_q, quat_q = read_rotation(out_q)
    times_b, quat_b = read_rotation(out_b)
    if times_q.shape != times_b.shape:
        raise RuntimeError(f"the outputs have different key counts: {times_q.size} vs {times_b.size}")
    angle = max_angle_deg(quat_q, quat_b)
    dt = float(np.abs(times_q - times_b).max())
    notes.append(
        f"outputs: {times_q.size:,} keys each, max |time difference| {dt:.3g} s, "
        f"GLB sizes {out_q.stat().st_size / 1e6:.2f} / {out_b.stat().st_size / 1e6:.2f} MB"
    )
    ratio = wall_b / wall_q
    return [
        Row(
            "end to end, wall s",
            f"{wall_q:.3f}",
            f"{wall_b:.3f}",
            fmt_ratio(ratio),
            ">= 4x faster",
            verdict(ratio >= 4),
        ),
        Row("end to end, wall s (absolute)", f"{wall_q:.3f}", "", "", "< 0.8 s", verdict(wall_q < 0.8)),
        Row(
            "end to end, peak RSS MB",
            f"{rss_q:.0f}",
            f"{rss_b:.0f}",
            fmt_ratio(rss_b / rss_q),
            "< 200 MB",
            verdict(rss_q < 200),
        ),
        Row(
            "outputs agree, max angle deg",
            f"{angle:.2g}",
            "",
            "",
            "~1e-5 or below",
            verdict(angle <= 5e-5 and dt == 0.0),
        ),
    ]


def time_pair(
    ours: Callable[[], object], theirs: Callable[[], object], repeats: int
) -> tuple[list[float], list[float]]:
    """Seconds per call of ours and theirs, alternating in one loop after one warm-up call each."""
    ours()
    theirs()
    a: list[float] = []
    b: list[float] = []
    for _ in range(repeats):
        start = time.perf_counter()
        ours()
        a.append(time.perf_counter() - start)
        start = time.perf_counter()
        theirs()
        b.append(time.perf_counter() - start)
    return a, b


def in_process(notes: list[str]) -> list[Row]:
    """Part 2: quatconv vs scipy on N = 1,000,000 keys, ns per key."""
    from scipy.spatial.transform import Rotation, Slerp

    import quatconv
    from quatconv import interpolate, rotations

    n = N_KEYS
    angles = euler_walk(n, SEED + 1)
    rng = np.random.default_rng(SEED + 2)
    uniform = rng.normal(size=(n, 4))  # normalized 4-D Gaussians: uniformly random rotations
    matrices = Rotation.from_quat(uniform / np.linalg.norm(uniform, axis=1, keepdims=True)).as_matrix()
    matrices = matrices.astype(np.float32).astype(np.float64)
    key_times = np.arange(n) / RATE
    key_quats = rotations.make_continuous(Rotation.from_euler("XYZ", angles, degrees=True).as_quat())
    sample_times = np.sort(rng.uniform(key_times[0], key_times[-1], n))

    cases = [
        (
            "Euler -> quat",
            lambda: rotations.from_euler("XYZ", angles, degrees=True),
            lambda: Rotation.from_euler("XYZ", angles, degrees=True).as_quat(),
            ">= 5x (aim 8x)",
            5.0,
        ),
        (
            "matrix -> quat (float32 noise)",
            lambda: rotations.from_matrix(matrices),
            lambda: Rotation.from_matrix(matrices).as_quat(),
            ">= 1x",
            1.0,
        ),
        (
            "slerp sample, 1M keys at 1M times",
            lambda: interpolate.sample(quatconv.Track("n", "rotation", key_times, key_quats), sample_times),
            lambda: Slerp(key_times, Rotation.from_quat(key_quats))(sample_times).as_quat(),
            ">= 3x",
            3.0,
        ),
    ]
    rows = []
    for name, ours, theirs, target, needed in cases:
        a, b = time_pair(ours, theirs, INPROC_REPEATS)
        ns_a = statistics.median(a) / n * 1e9
        ns_b = statistics.median(b) / n * 1e9
        ratio = ns_b / ns_a
        result = verdict(ratio >= needed)
        if needed == 5.0 and ratio >= needed:
            result += " (8x aim met)" if ratio >= 8 else " (below 8x aim)"
        print(f"{name}: quatconv {ns_a:.1f} ns/key, scipy {ns_b:.1f} ns/key")
        notes.append(
            f"{name} spread: quatconv {spread(a, 'ns', 1e9 / n, '.0f')}, "
            f"scipy {spread(b, 'ns', 1e9 / n, '.0f')} per key"
        )
        rows.append(Row(f"{name}, ns/key", f"{ns_a:.1f}", f"{ns_b:.1f}", fmt_ratio(ratio), target, result))
    return rows


def startup(work: Path, notes: list[str]) -> list[Row]:
    """Part 3: `quatconv --help` and a 10-row convert, alternating with two reference commands."""
    ten = work / "ten.csv"
    write_euler_csv(ten, 10)
    commands = [
        [QUATCONV, "--help"],
        [QUATCONV, "convert", str(ten), "-o", str(work / "ten.glb"), "--euler", "XYZ", "--degrees", "-q"],
        [PYTHON, "-c", "pass"],
        [PYTHON, str(BENCH / "baseline.py"), str(ten), str(work / "ten_baseline.glb")],
    ]
    for cmd in commands:
        run_child(cmd)  # warm-up: file cache and .pyc
    help_q, ten_q, bare, ten_b = alternate(commands, STARTUP_REPEATS)
    ms = [statistics.median(c.wall_s for c in r) * 1e3 for r in (help_q, ten_q, bare, ten_b)]
    notes.append(f"start-up: {STARTUP_REPEATS} alternating runs each")
    notes.append(
        f"start-up spread: --help {spread([c.wall_s for c in help_q], 'ms', 1e3, '.0f')}, "
        f"10-row convert {spread([c.wall_s for c in ten_q], 'ms', 1e3, '.0f')}"
    )
    return [
        Row(
            "`quatconv --help`, wall ms (vs bare `python -c pass`)",
            f"{ms[0]:.0f}",
            f"{ms[2]:.0f}",
            "",
            "< 150 ms",
            verdict(ms[0] < 150),
        ),
        Row(
            "10-row convert, wall ms (vs baseline.py)",
            f"{ms[1]:.0f}",
            f"{ms[3]:.0f}",
            fmt_ratio(ms[3] / ms[1]),
            "< 350 ms",
            verdict(ms[1] < 350),
        ),
    ]


# --- report ------------------------------------------------------------------------------------------


def machine() -> list[str]:
    """Lines describing the machine and the software versions."""
    import pandas
    import pygltflib
    import scipy

    import quatconv

    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    u = platform.uname()
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return [
        f"- machine: {u.system} {u.release} {u.machine}; CPU: {cpu or 'unknown'}",
        f"- nproc: {usable} usable of {os.cpu_count()}; load average at start: "
        + " ".join(f"{x:.2f}" for x in os.getloadavg()),
        f"- Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"pandas {pandas.__version__}, pygltflib {pygltflib.__version__}, quatconv {quatconv.__version__}",
    ]


def table(rows: Sequence[Row]) -> list[str]:
    """The rows as a Markdown table, columns padded to line up; number columns right-aligned."""
    header = ["benchmark", "quatconv", "baseline/scipy", "ratio", "target", "result"]
    cells = [header] + [[r.name, r.ours, r.other, r.ratio, r.target, r.result] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    right = {1, 2, 3}

    def line(row: Sequence[str]) -> str:
        padded = [
            c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True))
        ]
        return "| " + " | ".join(padded) + " |"

    rules = ["-" * (w + 1) + ":" if i in right else "-" * (w + 2) for i, w in enumerate(widths)]
    return [line(header), "|" + "|".join(rules) + "|"] + [line(row) for row in cells[1:]]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--runs", type=int, help="end-to-end runs per command (default: 7 if time allows, else 5)"
    )
    parser.add_argument(
        "--keep", type=Path, help="write the generated data here and keep it (default: a temp folder)"
    )
    args = parser.parse_args(argv)
    started = time.perf_counter()
    header = machine()
    print("\n".join(header), flush=True)
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="quatconv-bench-") as tmp:
        work = Path(tmp)
        if args.keep is not None:
            work = args.keep.resolve()
            work.mkdir(parents=True, exist_ok=True)
        rows = end_to_end(work, args.runs, notes)
        rows += in_process(notes)
        rows += startup(work, notes)
    total = time.perf_counter() - started
    notes.append(
        f"total benchmark time {total:.0f} s; load average at end: "
        + " ".join(f"{x:.2f}" for x in os.getloadavg())
    )
    text = "\n".join(
        ["# quatconv benchmark", "", *header, "", *table(rows), "", *(f"- {n}" for n in notes), ""]
    )
    print("\n" + text, end="")
    OUT.mkdir(exist_ok=True)
    (OUT / "results.md").write_text(text)
    print(f"(also written to {OUT / 'results.md'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
