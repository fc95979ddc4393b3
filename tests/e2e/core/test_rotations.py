"""quatconv.core.rotations in a fresh interpreter: a call that once looped forever, under a timeout."""

from __future__ import annotations

import json
import subprocess

import pytest

from tests.processes import run
from tests.unit.core.test_rotations import assert_same_rotation


def test_from_matrix_with_a_large_tolerance_returns_the_polar_factor():
    """A loose tolerance still ends with the polar factor (a fixed bug: Newton-Schulz used to loop forever).

    diag(1, 1, 1.3) has |M^T M - I| = 0.69 <= tolerance 1.0; its polar factor is the identity. Run in a
    subprocess so a hang cannot stall the suite.
    """
    code = (
        "import numpy as np\n"
        "from quatconv.core.rotations import from_matrix\n"
        "print(from_matrix(np.diag([1.0, 1.0, 1.3]), tolerance=1.0).tolist())\n"
    )
    try:
        done = run(code=code, timeout=5)
    except subprocess.TimeoutExpired:
        pytest.fail("from_matrix(np.diag([1, 1, 1.3]), tolerance=1.0) did not return within 5 s")
    assert done.returncode == 0, done.stderr
    assert_same_rotation(json.loads(done.stdout), [0, 0, 0, 1])
