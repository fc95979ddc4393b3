"""Batch throughput: -j 1, -j 2 and a two-worker Dask cluster on many small files (docs/scale.md).

    .venv/bin/python bench/scale.py [--files 1000] [--repeat 3]

Makes FILES small inputs in a temporary folder (half quaternion CSVs of two nodes x 12 rows, half GLBs
converted from such CSVs), then times `quatconv convert IN... -d OUT -q` as a real process, wall clock
from spawn to exit, in three ways: -j 1, -j 2, and --scheduler on a `dask scheduler` with two
`dask worker --nthreads 1 --no-nanny` processes on 127.0.0.1 (started once, before the timings, as a
standing cluster would be). Each way also runs on 10 files, so a batch's fixed cost (start-up, pool or
cluster connection, the path check) and its cost per file can be told apart:
per file = (t(FILES) - t(10)) / (FILES - 10). Medians of --repeat runs, in alternation. The outputs of
the three ways are compared byte for byte. Timings are printed, never asserted: the machine may be
shared and noisy. Needs the dask extra (pip install -e '.[dask]').
"""

from __future__ import annotations

import argparse
import filecmp
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

QUATCONV = [sys.executable, "-m", "quatconv", "convert"]
SMALL = 10


def motion_csv(path: Path, seed: int) -> None:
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


def make_inputs(root: Path, count: int) -> list[Path]:
    from quatconv import convert_file

    folder, sources = root / "in", root / "sources"
    folder.mkdir()
    sources.mkdir()
    inputs = []
    for i in range(count // 2):
        motion_csv(folder / f"c{i:04d}.csv", i)
        motion_csv(sources / f"g{i:04d}.csv", 100_000 + i)
        convert_file(str(sources / f"g{i:04d}.csv"), str(folder / f"g{i:04d}.glb"))
        inputs += [folder / f"c{i:04d}.csv", folder / f"g{i:04d}.glb"]
    return inputs


class Cluster:
    """A dask scheduler and two single-threaded workers on 127.0.0.1."""

    def __init__(self, root: Path):
        self.file = root / "scheduler.json"
        dask = [sys.executable, "-m", "dask"]
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self.procs = [
            subprocess.Popen(
                [*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"]
                + ["--scheduler-file", str(self.file)],
                **quiet,
            )
        ]
        while not self.file.exists():
            time.sleep(0.05)
        time.sleep(0.1)
        self.address = json.loads(self.file.read_text())["address"]
        for i in range(2):
            self.procs.append(
                subprocess.Popen(
                    [*dask, "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard"]
                    + ["--name", f"w{i}", "--local-directory", str(root / f"w{i}")],
                    cwd=root,
                    **quiet,
                )
            )
        import distributed

        with distributed.Client(self.address, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=60)

    def close(self) -> None:
        # Workers first: a worker whose scheduler has gone waits for it before it exits.
        for proc in [*self.procs[1:], self.procs[0]]:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def timed(inputs: list[Path], out: Path, extra: list[str]) -> float:
    if out.exists():
        shutil.rmtree(out)
    start = time.perf_counter()
    result = subprocess.run([*QUATCONV, *map(str, inputs), "-d", str(out), "-q", *extra], capture_output=True)
    elapsed = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"{extra}: exit {result.returncode}\n{result.stderr.decode()}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--files", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="quatconv-scale-"))
    try:
        inputs = make_inputs(root, args.files)
        cluster = Cluster(root)
        ways = {"-j 1": ["-j", "1"], "-j 2": ["-j", "2"], "Dask, 2 workers": ["--scheduler", cluster.address]}
        times: dict[tuple[str, int], list[float]] = {}
        try:
            for _ in range(args.repeat):
                for name, extra in ways.items():
                    for batch in (inputs[:SMALL], inputs):
                        out = root / f"out-{len(batch)}-{extra[-1].replace('/', '_').replace(':', '_')}"
                        times.setdefault((name, len(batch)), []).append(timed(batch, out, extra))
        finally:
            cluster.close()
        outs = sorted(p for p in root.iterdir() if p.name.startswith(f"out-{len(inputs)}-"))
        names = sorted(os.listdir(outs[0]))
        assert len(names) == len(inputs)
        for other in outs[1:]:
            _, mismatch, errors = filecmp.cmpfiles(outs[0], other, names, shallow=False)
            assert not mismatch and not errors, (other, mismatch, errors)
        report(times, args.files, args.repeat)
    finally:
        shutil.rmtree(root, ignore_errors=True)


def report(times: dict[tuple[str, int], list[float]], files: int, repeat: int) -> None:
    import distributed

    import quatconv

    print(
        f"{files} small files (half CSV, half GLB); {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs, Python {platform.python_version()}, quatconv {quatconv.__version__}, "
        f"distributed {distributed.__version__}; medians of {repeat} runs\n"
    )
    print(f"| how | {files} files, s | files/s | {SMALL} files, s | per file, ms |")
    print("|---|---|---|---|---|")
    per_file = {}
    for name in ("-j 1", "-j 2", "Dask, 2 workers"):
        big = statistics.median(times[(name, files)])
        small = statistics.median(times[(name, SMALL)])
        per_file[name] = (big - small) / (files - SMALL)
        print(f"| {name} | {big:.2f} | {files / big:.0f} | {small:.2f} | {1000 * per_file[name]:.2f} |")
    extra = per_file["Dask, 2 workers"] - per_file["-j 2"]
    print(f"\nDask adds {1000 * extra:.2f} ms per file over -j 2 on the same two cores (per-file columns).")


if __name__ == "__main__":
    main()
