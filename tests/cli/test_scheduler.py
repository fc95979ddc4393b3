"""convert --scheduler and QUATCONV_SCHEDULER: when they apply, in process (no cluster is reached: every
case here is refused or runs here; the cluster itself is tests/e2e/test_dask.py's)."""

from __future__ import annotations

import pytest

from tests.cli.runner import convert
from tests.paths import FIXTURES

ARM = FIXTURES / "arm_quat.csv"
TUMBLE = FIXTURES / "tumble_matrix.csv"
NOWHERE = "tcp://127.0.0.1:1"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([ARM, "-o", "a.glb", "--scheduler", NOWHERE], "sends the files of a batch (-d DIR) to a cluster"),
        ([ARM, TUMBLE, "-d", "out", "-j", "2", "--scheduler", NOWHERE], "give -j or --scheduler, not both"),
        (
            [ARM, TUMBLE, "-d", "out", "--scheduler", "8786"],
            "expected a scheduler address like tcp://HOST:8786",
        ),
        ([ARM, TUMBLE, "-d", "out", "--scheduler", "local:0"], "local:N needs a number of workers N >= 1"),
    ],
)
def test_scheduler_usage_errors(tmp_path, args, message):
    result = convert(*args, cwd=tmp_path)
    assert result.exit_code == 2, result.output
    assert "--scheduler" in result.stderr and message in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_variable_gives_way_to_o_and_to_j(tmp_path):
    env = {"QUATCONV_SCHEDULER": NOWHERE}  # nothing listens there: reaching for it would fail
    one = convert(ARM, "-o", "a.glb", "-q", cwd=tmp_path, env=env)
    assert one.exit_code == 0, one.output
    batch = convert(ARM, TUMBLE, "-d", "out", "-j", "1", "-q", cwd=tmp_path, env=env)
    assert batch.exit_code == 0, batch.output
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["arm_quat.glb", "tumble_matrix.glb"]


def test_a_fifo_input_is_refused_before_any_cluster_is_reached(tmp_path):
    """The workers open inputs by path; a FIFO is one stream, and the path check would wait on it."""
    import os

    os.mkfifo(tmp_path / "live.csv")
    result = convert("live.csv", ARM, "-d", "out", "--scheduler", NOWHERE, cwd=tmp_path)
    assert result.exit_code == 2, result.output
    assert (
        "--scheduler: live.csv: is a FIFO; the cluster's workers open each input by its path" in result.stderr
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["live.csv"]
