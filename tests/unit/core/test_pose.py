"""core.pose: local T * R * S matrices and their composition down a hierarchy, against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quatconv.core.pose import local_matrices, world_matrices, world_positions


def test_a_local_matrix_scales_then_rotates_then_translates():
    rng = np.random.default_rng(3)
    t, s = rng.normal(size=(5, 3)), rng.uniform(0.5, 2.0, size=(5, 3))
    r = Rotation.random(5, random_state=4)
    points = rng.normal(size=(5, 3))
    got = np.einsum("nij,nj->ni", local_matrices(t, r.as_quat(), s), np.column_stack([points, np.ones(5)]))
    np.testing.assert_allclose(got[:, :3], t + r.apply(s * points), atol=1e-12)
    np.testing.assert_allclose(got[:, 3], 1.0)


def test_without_scales_a_local_matrix_is_a_rigid_motion():
    m = local_matrices(np.array([1.0, 2.0, 3.0]), Rotation.from_euler("y", 30, degrees=True).as_quat())
    np.testing.assert_allclose(m[:3, :3] @ m[:3, :3].T, np.eye(3), atol=1e-12)
    assert m[:3, 3].tolist() == [1.0, 2.0, 3.0]


def test_world_positions_compose_rotations_down_a_chain_as_scipy_does():
    """A four-joint chain and a second root, at 7 frames: each joint's place is its parent's place plus
    its parent's world rotation applied to its translation (unit scales)."""
    rng = np.random.default_rng(5)
    parents = [-1, 0, 1, 1, -1]
    frames, count = 7, len(parents)
    t = rng.normal(size=(frames, count, 3))
    r = [Rotation.random(frames, random_state=10 + j) for j in range(count)]
    q = np.stack([rot.as_quat() for rot in r], axis=1)
    got = world_positions(parents, local_matrices(t, q))
    world_r: list[Rotation] = []
    want = np.zeros((frames, count, 3))
    for j, p in enumerate(parents):
        if p < 0:
            world_r.append(r[j])
            want[:, j] = t[:, j]
        else:
            world_r.append(world_r[p] * r[j])
            want[:, j] = want[:, p] + world_r[p].apply(t[:, j])
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_a_parents_scale_stretches_its_childs_translation_in_the_parents_axes():
    """Scale 2 along the parent's x, the parent turned 90 degrees about z: the child one unit along x
    lands 2 units along world y. A rotation-and-vector composition gets this wrong."""
    quarter = Rotation.from_euler("z", 90, degrees=True).as_quat()
    local = local_matrices(
        np.array([[0.0, 0, 0], [1.0, 0, 0]]),
        np.array([quarter, [0, 0, 0, 1.0]]),
        np.array([[2.0, 1, 1], [1.0, 1, 1]]),
    )
    np.testing.assert_allclose(world_positions([-1, 0], local)[1], [0.0, 2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(world_matrices([-1, 0], local)[1], local[0] @ local[1])


def test_parents_must_come_first_and_match_the_nodes():
    local = local_matrices(np.zeros((2, 3)), np.array([[0, 0, 0, 1.0]] * 2))
    with pytest.raises(ValueError, match="must come before"):
        world_matrices([1, -1], local)
    with pytest.raises(ValueError, match="parents 3"):
        world_matrices([-1, 0, 1], local)
