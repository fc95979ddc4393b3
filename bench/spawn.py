"""Run one command and print its wall seconds, peak RSS (KiB), exit code and CPU seconds (user +
system, its threads and reaped children included): `spawn.py CMD...`.

Why a separate small launcher: on Linux a process's peak RSS (ru_maxrss) survives exec, and a child
created by fork, vfork or posix_spawn starts with its parent's high-water mark. Spawned directly from the
benchmark (which holds large arrays) every child would report at least the benchmark's own peak. This
script is started with `python -S` and imports only the standard library, so the floor it passes on is
a few MB; it times spawn-to-wait4 itself, so its own start-up is not in the wall time.
"""

import os
import subprocess
import sys
import time


def main() -> int:
    cmd = sys.argv[1:]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)  # so Popen does not try to reap it again
    # ru_maxrss is KiB on Linux, bytes on macOS.
    kib = usage.ru_maxrss // 1024 if sys.platform == "darwin" else usage.ru_maxrss
    print(f"{wall:.6f} {kib} {proc.returncode} {usage.ru_utime + usage.ru_stime:.6f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
