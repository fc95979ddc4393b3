"""quatconv.system: the CPU count every part of quatconv asks, on Linux and where the OS has no affinity."""

from __future__ import annotations

import os

from quatconv.system import usable_cpus


def test_usable_cpus_is_the_affinity_mask_where_there_is_one(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 2, 5}, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 64)
    assert usable_cpus() == 3


def test_usable_cpus_falls_back_to_the_machine_count_without_sched_getaffinity(monkeypatch):
    # macOS and Windows have no os.sched_getaffinity.
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert usable_cpus() == 6
    monkeypatch.setattr(os, "cpu_count", lambda: None)  # "undetermined"
    assert usable_cpus() == 1


def test_usable_cpus_falls_back_when_the_affinity_call_is_refused(monkeypatch):
    def refused(pid):
        raise OSError("not permitted")

    monkeypatch.setattr(os, "sched_getaffinity", refused, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    assert usable_cpus() == 2


def test_system_imports_no_numpy():
    import subprocess
    import sys

    code = "import quatconv.system, sys; print('numpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "False", done.stderr
