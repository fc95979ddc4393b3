"""Run one command and print its wall seconds, peak RSS (KiB), exit code and CPU seconds (user + system):
`ab_spawn.py CMD...`. bench/spawn.py (whose output bench/run.py parses) plus the CPU time, for bench/ab.py.

Started with `python -S` and the standard library only, for the reason bench/spawn.py gives: a child
starts with its parent's peak RSS, so the launcher must stay small. CPU time comes from the same os.wait4
and counts the child's own reaped children (a forked parser) and all its threads.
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
    kib = usage.ru_maxrss // 1024 if sys.platform == "darwin" else usage.ru_maxrss
    print(f"{wall:.6f} {kib} {proc.returncode} {usage.ru_utime + usage.ru_stime:.6f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
