"""--scheduler's quiet Dask: the loggers dask.distributed's configuration gives levels of their own
(each with its own handler, so a parent's level does not reach them) are raised to critical too."""

from __future__ import annotations

import logging

import pytest

from quatconv.cli.cluster import _import_distributed

DASK_LOGGERS = ("distributed", "tornado", "asyncio", "bokeh")


def test_every_dask_logger_with_a_level_of_its_own_is_at_critical():
    pytest.importorskip("distributed")
    _import_distributed("local:1")
    own = {
        name: logger.level
        for name, logger in logging.root.manager.loggerDict.items()
        if name.split(".")[0] in DASK_LOGGERS and isinstance(logger, logging.Logger) and logger.level
    }
    # tornado.application logged a closed comm's traceback at error after --fail-fast (a flaky e2e test).
    assert "tornado.application" in own
    assert {name for name, level in own.items() if level < logging.CRITICAL} == set()


def test_the_workers_path_check_names_a_fifo_without_opening_it(tmp_path):
    """Opening a FIFO to read waits for a writer: the check would hang the batch before its first file."""
    import os
    import threading

    from quatconv.cli.cluster import probe_paths

    fifo = tmp_path / "take.csv"
    os.mkfifo(fifo)
    found: list = []
    probe = threading.Thread(
        target=lambda: found.append(probe_paths([str(fifo)], [str(tmp_path)])), daemon=True
    )
    probe.start()
    probe.join(timeout=10)
    if probe.is_alive():  # let the blocked open return, so the thread ends with the test
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
    assert not probe.is_alive() and found, "probe_paths blocked on the FIFO"
    assert found[0][1] == [f"{fifo}: is a FIFO, not a regular file"]
