"""Rotation curves for plotting: a track sampled as a glTF player plays it, its angular speed, and the
angle between two tracks over time. Numbers only; quatconv.convert.plotting draws them.
"""

from __future__ import annotations

import numpy as np

from quatconv.core.interpolate import sample
from quatconv.core.model import Track
from quatconv.core.rotations import angle_between, make_continuous

PLOT_SAMPLES = 1200
"""Evenly spaced samples over the clip, besides the key times: smooth curves at any figure width."""


def sample_times(*key_times: np.ndarray, samples: int = PLOT_SAMPLES) -> np.ndarray:
    """The union of all key times and an even grid of `samples` times over their whole range.

    Keys are in the set, so every interval between two samples lies within one segment of each track.

    >>> sample_times(np.array([0.0, 1.0]), np.array([0.25]), samples=3).tolist()
    [0.0, 0.25, 0.5, 1.0]
    """
    keys = np.concatenate([np.asarray(t, dtype=np.float64) for t in key_times])
    grid = np.linspace(keys.min(), keys.max(), samples) if keys.max() > keys.min() else keys[:1]
    return np.unique(np.concatenate([keys, grid]))


def rotation_curve(track: Track, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(quaternions at the times, sign-continuous so the components do not jump at a q/-q key;
    angular speed in degrees per second over each interval between consecutive times, one fewer).

    >>> q, speed = rotation_curve(Track("n", "rotation", [0.0, 2.0], [[0, 0, 0, 1], [0, 0, 1, 0]]),
    ...                           np.array([0.0, 1.0, 2.0]))
    >>> speed.round(6).tolist()
    [90.0, 90.0]
    """
    quats = make_continuous(sample(track, times), copy=False)
    speed = angle_between(quats[:-1], quats[1:], degrees=True) / np.diff(times)
    return quats, speed


def angular_error(a: Track, b: Track, times: np.ndarray) -> np.ndarray:
    """Degrees between the rotations two tracks play at each time (0 to 180).

    >>> one = Track("n", "rotation", [0.0, 1.0], [[0, 0, 0, 1], [0, 0, 1, 0]])
    >>> still = Track("n", "rotation", [0.0], [[0, 0, 0, 1]])
    >>> angular_error(one, still, np.array([0.0, 0.5, 1.0])).round(6).tolist()
    [0.0, 90.0, 180.0]
    """
    return angle_between(sample(a, times), sample(b, times), degrees=True)
