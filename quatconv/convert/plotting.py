"""Draw rotation tracks with matplotlib (the optional extra quatconv[plot]): per node the quaternion
components and the angular speed over time, keys marked; with a second clip, its curves overlaid and the
angle between the two.

matplotlib is imported only here, inside plot_rotations, and draws through its Agg/SVG canvases without
pyplot, so no display or global backend is involved. The output is the same bytes for the same input:
the SVG ids are hashed with a fixed salt, and neither format records a date or matplotlib's version.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quatconv.core.curves import angular_error, rotation_curve, sample_times
from quatconv.core.model import Clip, Track
from quatconv.errors import InputDataError, UnsupportedError, UsageError, listed, quoted

IMAGE_FORMATS = ("png", "svg")
INSTALL_HINT = "pip install 'quatconv[plot]'"
COMPONENT_COLORS = {"x": "#d62728", "y": "#2ca02c", "z": "#1f77b4", "w": "#555555"}
PNG_DPI = 100
SVG_SALT = "quatconv"


@dataclass
class PlotResult:
    data: bytes
    nodes: list[str]
    worst_error: tuple[str, float, float] | None  # (node, time s, degrees) with a second clip


def require_matplotlib() -> tuple[Any, Any]:
    """(the matplotlib module, its Figure class), or an UnsupportedError saying how to install it."""
    try:
        import matplotlib
        from matplotlib.figure import Figure
    except ImportError:
        raise UnsupportedError(
            f"quatconv plot needs matplotlib, which is not installed: {INSTALL_HINT}"
        ) from None
    return matplotlib, Figure


def rotation_tracks(clip: Clip, nodes: Sequence[str] | None = None) -> list[Track]:
    """The clip's rotation tracks, in order, or only those of the named nodes (each must exist)."""
    tracks = [t for t in clip.tracks if t.path == "rotation"]
    if nodes:
        have = {t.node for t in tracks}
        missing = [n for n in nodes if n not in have]
        if missing:
            raise UsageError(
                f"--only: no rotation channel on node {listed(missing)}; "
                f"the clip {quoted(clip.name)} has {listed(t.node for t in tracks) or 'none'}"
            )
        tracks = [t for t in tracks if t.node in nodes]
    if not tracks:
        raise InputDataError(f"clip {quoted(clip.name)}: no rotation channels to plot")
    return tracks


def plot_rotations(
    tracks: Sequence[Track],
    *,
    title: str,
    image_format: str = "png",
    others: Sequence[Track] = (),
    labels: tuple[str, str] = ("input", "other"),
) -> PlotResult:
    """Draw the tracks (one row each) and return the image; others: tracks of a second clip, matched
    to these by node name, drawn dashed, with the angle between the two in a third column."""
    if image_format not in IMAGE_FORMATS:
        raise ValueError(f"image_format must be one of {', '.join(IMAGE_FORMATS)}, got {image_format!r}")
    matplotlib, figure_class = require_matplotlib()
    by_node = {t.node: t for t in others}
    compare = bool(others)
    columns = 3 if compare else 2
    figure = figure_class(figsize=(4.3 * columns, 0.9 + 2.2 * len(tracks)), dpi=PNG_DPI, layout="constrained")
    axes = figure.subplots(len(tracks), columns, squeeze=False, sharex=True)
    figure.suptitle(title, fontsize="medium")
    worst: tuple[str, float, float] | None = None
    for row, track in enumerate(tracks):
        match = by_node.get(track.node)
        times = sample_times(track.times, *([match.times] if match is not None else []))
        quats, speed = rotation_curve(track, times)
        on_keys = np.searchsorted(times, track.times)
        comp_ax, speed_ax = axes[row][0], axes[row][1]
        for c, name in enumerate("xyzw"):
            color = COMPONENT_COLORS[name]
            comp_ax.plot(times, quats[:, c], color=color, linewidth=1.2, label=name)
            comp_ax.plot(track.times, quats[on_keys, c], "o", color=color, markersize=3)
        comp_ax.set_ylim(-1.08, 1.08)
        comp_ax.set_ylabel(track.node)
        if speed.size:
            speed_ax.stairs(speed, times, baseline=None, color="#333333", linewidth=1.2, label=labels[0])
        speed_ax.plot(track.times, np.zeros(track.key_count), "|", color="#333333", markersize=8)
        if match is not None:
            other_quats, other_speed = rotation_curve(match, times)
            # The same rotation may be stored with the other sign: overlay it on this curve's side.
            other_quats *= np.where(np.einsum("ij,ij->i", other_quats, quats) < 0, -1.0, 1.0)[:, None]
            other_keys = np.searchsorted(times, match.times)
            for c, name in enumerate("xyzw"):
                color = COMPONENT_COLORS[name]
                comp_ax.plot(times, other_quats[:, c], "--", color=color, linewidth=1.0, alpha=0.8)
                comp_ax.plot(match.times, other_quats[other_keys, c], "x", color=color, markersize=4)
            if other_speed.size:
                speed_ax.stairs(
                    other_speed, times, baseline=None, color="#e377c2", linestyle="--", label=labels[1]
                )
            error = angular_error(track, match, times)
            k = int(np.argmax(error))
            if worst is None or error[k] > worst[2]:
                worst = (track.node, float(times[k]), float(error[k]))
            error_ax = axes[row][2]
            error_ax.plot(times, error, color="#9467bd", linewidth=1.2)
            error_ax.set_title(f"max {error[k]:.3g} deg at {times[k]:.4g} s", fontsize="small")
            error_ax.set_ylim(bottom=0)
        elif compare:
            axes[row][2].text(0.5, 0.5, f"no {quoted(track.node)} in {labels[1]}", ha="center", va="center",
                              transform=axes[row][2].transAxes)  # fmt: skip
        speed_ax.set_ylim(bottom=0)
    headings = ["quaternion (x y z w); o = keys", "angular speed (deg/s); | = keys", "angle between (deg)"]
    if compare:
        headings[0] += ", dashed = " + labels[1]
    for c in range(columns):
        top = axes[0][c]
        top.set_title(headings[c] + ("\n" + top.get_title() if top.get_title() else ""), fontsize="small")
        axes[-1][c].set_xlabel("time (s)")
    axes[0][0].legend(loc="lower left", ncols=4, fontsize="x-small")
    if compare:
        axes[0][1].legend(loc="upper right", fontsize="x-small")
    return PlotResult(save_image(figure, matplotlib, image_format), [t.node for t in tracks], worst)


def save_image(figure: Any, matplotlib: Any, image_format: str) -> bytes:
    """The figure as PNG or SVG bytes that depend on the drawing alone: no date, no software version,
    SVG ids hashed with a fixed salt."""
    if image_format not in IMAGE_FORMATS:
        raise ValueError(f"image_format must be one of {', '.join(IMAGE_FORMATS)}, got {image_format!r}")
    buffer = io.BytesIO()
    metadata = {"Date": None, "Creator": None} if image_format == "svg" else {"Software": None}
    with matplotlib.rc_context({"svg.hashsalt": SVG_SALT}):
        figure.savefig(buffer, format=image_format, metadata=metadata)
    return buffer.getvalue()
