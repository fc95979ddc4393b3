"""In-process timing driver for bench/ab.py, run by each install's own python: `ab_inproc.py CASE IN OUT`.

Imports quatconv (not timed), makes one warm-up call, then times REPEATS calls with perf_counter (wall)
and getrusage (CPU, user + system, of this process's threads and of the children it reaped: a forked
parser) and writes {"seconds": [...], "cpu": [...], "api": ...} as JSON to OUT. Which API it calls is chosen by probing the import:
before the restructure (a3c1ff7) read_csv was quatconv.csv_io.read_csv(path, euler=..., degrees=...) and
read_gltf quatconv.gltf_read.read_gltf; after it, quatconv.io.csv.reader.read_csv(path,
reading=CsvReading(...), parallel=...) and quatconv.io.gltf.reader.read_gltf.

Cases:
  read_csv          the 1M-row Euler CSV as the CLI reads it: before, read_csv's default (its fast parser
                    forks a second parser for a large body on Linux with 2+ CPUs); after, parallel=True
                    (a library call forks only when asked to since the restructure)
  read_csv_default  the same file with each version's library default (after: parallel=False, no fork)
  read_gltf         the 40 MB GLB
"""

from __future__ import annotations

import json
import resource
import sys
import time
from collections.abc import Callable
from pathlib import Path

REPEATS = 3


def _old(case: str, path: str) -> tuple[str, Callable[[], object]]:
    if case == "read_gltf":
        from quatconv.gltf_read import read_gltf

        return "quatconv.gltf_read.read_gltf(path)", lambda: read_gltf(path)
    from quatconv.csv_io import read_csv

    return "quatconv.csv_io.read_csv(path, euler='XYZ', degrees=True)", lambda: read_csv(
        path, euler="XYZ", degrees=True
    )


def _new(case: str, path: str) -> tuple[str, Callable[[], object]]:
    if case == "read_gltf":
        from quatconv.io.gltf.reader import read_gltf

        return "quatconv.io.gltf.reader.read_gltf(path)", lambda: read_gltf(path)
    from quatconv.io.csv.reader import read_csv
    from quatconv.options import CsvReading

    reading = CsvReading(euler="XYZ", degrees=True)
    parallel = case == "read_csv"
    api = f"quatconv.read_csv(path, reading=CsvReading(euler='XYZ', degrees=True), parallel={parallel})"
    return api, lambda: read_csv(path, reading=reading, parallel=parallel)


def _cpu() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> int:
    case, path, out = sys.argv[1:4]
    if case not in ("read_csv", "read_csv_default", "read_gltf"):
        raise SystemExit(f"unknown case {case!r}")
    try:
        import quatconv.options  # noqa: F401  (only the restructured package has it)
    except ImportError:
        api, call = _old(case, path)
    else:
        api, call = _new(case, path)
    call()  # warm-up: lazy imports, page cache
    seconds, cpu = [], []
    for _ in range(REPEATS):
        cpu0 = _cpu()
        start = time.perf_counter()
        call()
        seconds.append(time.perf_counter() - start)
        cpu.append(_cpu() - cpu0)
    Path(out).write_text(json.dumps({"seconds": seconds, "cpu": cpu, "api": api}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
