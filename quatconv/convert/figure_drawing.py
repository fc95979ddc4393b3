"""Draw a posed figure (convert/posing.py) with matplotlib: one panel per time, bones as lines.

Each panel is an orthographic view along one of the axes (VIEWS), lengths to scale and equal in every
panel: the vertical range is shared, and each panel's horizontal window, of one width for all, is
centred on its pose, so a figure that walks stays in view and its steps are read off the axis. Bones
nearer the viewer are darker and drawn over the farther ones (a left and a right leg tell apart). With y
up, a dashed line marks the lowest any joint reaches over the poses: the ground a walk stands on.

Like convert/plotting.py: no pyplot, the same bytes for the same figure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quatconv.convert.plotting import require_matplotlib, save_image
from quatconv.convert.posing import Figure


@dataclass(frozen=True)
class View:
    right: int  # the axis drawn to the right
    up: int  # the axis drawn up (down, for the top view)
    toward: tuple[int, float]  # (axis, sign): the axis that points at the viewer
    words: str


VIEWS = {
    "xy": View(0, 1, (2, 1.0), "x to the right, y up"),
    "zy": View(2, 1, (0, -1.0), "z to the right, y up"),
    "xz": View(0, 2, (1, 1.0), "x to the right, z down (from above)"),
}
"""Right-handed: the axis toward the viewer is right x up (for xz, the screen's up is -z)."""
PANEL_HEIGHT = 3.2  # inches
PANELS_PER_ROW = 6
DEPTH_SHADE_SPAN = 0.2
"""The least depth (a fraction of the figure's size) that shades a bone from the nearest to the lightest."""
FAR_COLOR, NEAR_COLOR = np.array([0.72, 0.79, 0.88]), np.array([0.03, 0.19, 0.42])


@dataclass
class FigureImage:
    data: bytes
    view: str


def choose_view(figure: Figure, view: str | None) -> str:
    """The view given, else "xy" or "zy": the one whose horizontal axis, x or z, the joints spread
    along most over the poses (a walk is drawn from its side).

    >>> import numpy as np
    >>> f = Figure("f", "a", 1, ["a", "b"], [(0, 1)], np.zeros(1), np.array([[[0, 0, 0], [0.1, 1, 2.0]]]))
    >>> choose_view(f, None), choose_view(f, "xz")
    ('zy', 'xz')
    """
    if view is not None:
        return view
    spread = np.ptp(figure.positions.reshape(-1, 3), axis=0)
    return "zy" if spread[2] > spread[0] else "xy"


def _bone_shades(figure: Figure, toward: tuple[int, float]) -> np.ndarray:
    """(F, bones) in [0, 1]: in each pose, 1 for the bone nearest the viewer, lighter with the distance
    behind it: the pose's own depth range (a figure walking toward the viewer keeps its contrast), but
    at least DEPTH_SHADE_SPAN of the figure's size, so a figure seen flat on is not shaded by its
    rounding."""
    axis, sign = toward
    depth = sign * figure.positions[:, :, axis]
    bones = np.array(figure.bones)
    middle = (depth[:, bones[:, 0]] + depth[:, bones[:, 1]]) / 2
    size = float(np.ptp(figure.positions.reshape(-1, 3), axis=0).max())
    span = np.maximum(np.ptp(middle, axis=1, keepdims=True), DEPTH_SHADE_SPAN * size)
    if not size > 0:
        return np.ones_like(middle)
    return 1.0 - (middle.max(axis=1, keepdims=True) - middle) / span


def draw_figure(
    figure: Figure, *, title: str, view: str | None = None, image_format: str = "png"
) -> FigureImage:
    """One panel per pose in rows of PANELS_PER_ROW, seen from `view` (a VIEWS key; None: choose_view)."""
    from matplotlib.collections import LineCollection

    matplotlib, figure_class = require_matplotlib()
    chosen = choose_view(figure, view)
    seen = VIEWS[chosen]
    across, upward = figure.positions[..., seen.right], figure.positions[..., seen.up]
    # Upright views share the vertical range (the ground); the top view follows each pose both ways.
    lows = np.full(upward.shape[0], upward.min()) if seen.up == 1 else upward.min(axis=1)
    highs = np.full(upward.shape[0], upward.max()) if seen.up == 1 else upward.max(axis=1)
    height = max(float((highs - lows).max()), 1e-9)
    width = max(float((across.max(axis=1) - across.min(axis=1)).max()), 0.4 * height)
    height = max(height, 0.4 * width)  # a figure flat in the view (an arm on a table) is no sliver
    if seen.up != 1:
        width = height = max(width, height)  # from above a figure is as wide as deep, or near it
    pad = 0.06 * max(width, height)
    count = figure.times.size
    columns, rows = min(count, PANELS_PER_ROW), -(-count // PANELS_PER_ROW)
    panel_width = PANEL_HEIGHT * (width + 2 * pad) / (height + 2 * pad)
    canvas = figure_class(
        figsize=(max(panel_width, 1.4) * columns + 0.4, PANEL_HEIGHT * rows + 0.7),
        dpi=100,
        layout="constrained",
    )
    axes = canvas.subplots(rows, columns, squeeze=False, sharey=seen.up == 1)
    canvas.suptitle(title, fontsize="medium")
    shades = _bone_shades(figure, seen.toward)
    bones = np.array(figure.bones)
    for k in range(rows * columns):
        ax = axes[k // columns][k % columns]
        if k >= count:
            ax.set_axis_off()
            continue
        points = np.column_stack([across[k], upward[k]])
        order = np.argsort(shades[k], kind="stable")  # the far bones first, the near ones over them
        colors = FAR_COLOR + np.outer(shades[k][order], NEAR_COLOR - FAR_COLOR)
        segments = points[bones[order]]
        ax.add_collection(LineCollection(segments, colors=colors, linewidths=2.2, capstyle="round"))
        ax.plot(points[:, 0], points[:, 1], "o", color=NEAR_COLOR, markersize=2.2)
        middle = (float(across[k].min()) + float(across[k].max())) / 2
        ax.set_xlim(middle - width / 2 - pad, middle + width / 2 + pad)
        vertical = (float(lows[k]) + float(highs[k])) / 2
        if seen.up == 1:
            ax.set_ylim(vertical - height / 2 - pad, vertical + height / 2 + pad)
            ax.axhline(float(lows[k]), color="#999999", linestyle="--", linewidth=0.8)
        else:
            ax.set_ylim(vertical + height / 2 + pad, vertical - height / 2 - pad)  # from above: -z at the top
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"{figure.times[k]:.4g} s", fontsize="small")
        ax.set_xlabel(f"{'xyz'[seen.right]} (m)", fontsize="small")
        ax.tick_params(labelsize="x-small")
        if k % columns == 0:
            ax.set_ylabel(f"{'xyz'[seen.up]} (m)", fontsize="small")
    return FigureImage(save_image(canvas, matplotlib, image_format), chosen)
