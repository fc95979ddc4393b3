"""A node hierarchy posed: local transforms composed down from the roots into world transforms.

glTF's rule (and BVH's, which has no scale): a node's local transform is T * R * S, its translation,
then its rotation, then its scale, applied to column vectors; a child's world transform is its parent's
world transform times its own local one. Matrices, not quaternion-and-vector pairs, because a scale
that is not uniform under a rotation is no longer a scale.

Core module: numpy only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from quatconv.core.rotations import as_matrix


def local_matrices(
    translations: np.ndarray, rotations: np.ndarray, scales: np.ndarray | None = None
) -> np.ndarray:
    """(..., 4, 4) matrices T * R * S from (..., 3) translations, (..., 4) unit quaternions (x, y, z, w)
    and (..., 3) scales (None: 1).

    >>> m = local_matrices(np.array([1.0, 2, 3]), np.array([0, 0, 0.7071068, 0.7071068]), np.array([2.0, 1, 1]))
    >>> (m @ [1, 0, 0, 1]).round(6).tolist()
    [1.0, 4.0, 3.0, 1.0]
    """
    translations = np.asarray(translations, dtype=np.float64)
    matrices = np.zeros(translations.shape[:-1] + (4, 4))
    turn = as_matrix(rotations)
    if scales is not None:
        turn = turn * np.asarray(scales, dtype=np.float64)[..., None, :]  # R @ diag(S): scale each column
    matrices[..., :3, :3] = turn
    matrices[..., :3, 3] = translations
    matrices[..., 3, 3] = 1.0
    return matrices


def world_matrices(parents: Sequence[int], local: np.ndarray) -> np.ndarray:
    """(..., N, 4, 4) world matrices of N nodes from their local ones; parents[j] is node j's parent,
    smaller than j, or -1 for a root (whose world matrix is its local one).

    >>> step = local_matrices(np.array([[0.0, 1, 0], [1.0, 0, 0]]), np.array([[0, 0, 0.7071068, 0.7071068]] * 2))
    >>> world_matrices([-1, 0], step)[1, :3, 3].round(6).tolist()
    [0.0, 2.0, 0.0]
    """
    local = np.asarray(local, dtype=np.float64)
    if local.shape[-3] != len(parents):
        raise ValueError(f"local has {local.shape[-3]} nodes, parents {len(parents)}")
    world = np.empty_like(local)
    for j, p in enumerate(parents):
        if p >= j:
            raise ValueError(f"node {j}'s parent {p} must come before it (or be -1 for a root)")
        world[..., j, :, :] = local[..., j, :, :] if p < 0 else world[..., p, :, :] @ local[..., j, :, :]
    return world


def world_positions(parents: Sequence[int], local: np.ndarray) -> np.ndarray:
    """(..., N, 3): where each node's origin is in the world (world_matrices' translations)."""
    return world_matrices(parents, local)[..., :3, 3]
