"""Reading an input reserves memory for the data that came, not for --max-input-size: under an address
space limit of 1 GB (`ulimit -v 1000000`) a small conversion with the default 1 GB input limit works."""

from __future__ import annotations

import resource
import subprocess
import sys

import pytest

from tests.paths import FIXTURES

LIMIT_BYTES = 1_000_000 * 1024  # ulimit -v 1000000 (kilobytes)


def limit_address_space() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_BYTES, LIMIT_BYTES))


@pytest.mark.parametrize("from_stdin", [False, True])
def test_a_small_conversion_fits_a_one_gigabyte_address_space(tmp_path, from_stdin):
    source = FIXTURES / "arm_quat.csv"
    command = [sys.executable, "-m", "quatconv", "convert", "-" if from_stdin else str(source)]
    result = subprocess.run(
        [*command, "-o", str(tmp_path / "arm.glb")],
        input=source.read_bytes() if from_stdin else None,
        capture_output=True,
        timeout=120,
        preexec_fn=limit_address_space,
        check=False,
    )
    assert result.returncode == 0, result.stderr.decode()
    assert (tmp_path / "arm.glb").stat().st_size > 0
