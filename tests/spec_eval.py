"""glTF 2.0 Appendix C, written out literally: an evaluator independent of quatconv.core.interpolate.

Takes the arrays as a file stores them (times; outputs with CUBICSPLINE's [in-tangent, value,
out-tangent] triplets) and evaluates one time at a time, the way the specification text reads.
"""

from __future__ import annotations

import math

import numpy as np


def _slerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    d = float(np.dot(a, b))
    s = 1.0 if d >= 0 else -1.0
    angle = math.acos(min(abs(d), 1.0))
    if angle < 1e-9:
        out = (1 - t) * a + t * s * b
    else:
        out = (math.sin(angle * (1 - t)) * a + s * math.sin(angle * t) * b) / math.sin(angle)
    return out / np.linalg.norm(out)


def evaluate(times: np.ndarray, outputs: np.ndarray, interpolation: str, path: str, tc: float) -> np.ndarray:
    """The value of a sampler at time tc. outputs: (N, width) or, for CUBICSPLINE, (3N, width)."""
    n = len(times)
    cubic = interpolation == "CUBICSPLINE"
    values = outputs[1::3] if cubic else outputs
    if tc <= times[0]:
        return values[0].copy()
    if tc >= times[-1]:
        return values[-1].copy()
    k = int(np.searchsorted(times, tc, side="right")) - 1
    if times[k] == tc:
        return values[k].copy()
    td = times[k + 1] - times[k]
    t = (tc - times[k]) / td
    if interpolation == "STEP":
        return values[k].copy()
    if interpolation == "LINEAR":
        if path == "rotation":
            return _slerp(values[k], values[k + 1], t)
        return (1 - t) * values[k] + t * values[k + 1]
    assert cubic and n >= 2
    vk, bk = outputs[3 * k + 1], outputs[3 * k + 2]
    vk1, ak1 = outputs[3 * (k + 1) + 1], outputs[3 * (k + 1)]
    out = (
        (2 * t**3 - 3 * t**2 + 1) * vk
        + td * (t**3 - 2 * t**2 + t) * bk
        + (-2 * t**3 + 3 * t**2) * vk1
        + td * (t**3 - t**2) * ak1
    )
    return out / np.linalg.norm(out) if path == "rotation" else out


def evaluate_many(times, outputs, interpolation, path, sample_times) -> np.ndarray:
    return np.array([evaluate(times, outputs, interpolation, path, float(tc)) for tc in sample_times])
