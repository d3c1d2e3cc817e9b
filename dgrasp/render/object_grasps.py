"""Each object of the object study seen from above with its synthesised grasp (pure: given the footprints)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from dgrasp.planning.grasp import Grasp, Ungraspable

COLUMNS = 6
FINGER = (0.012, 0.02)  # a finger pad drawn from above: its depth along the closing direction, its width (m)


def plot_object_grasps(items: Sequence[tuple[str, np.ndarray, Grasp | Ungraspable]], opening: float) -> Figure:
    """One panel per (name, footprint hull (N × 2, m, object frame), grasp): the hull, the grasp point and the two
    fingers where the open gripper waits (`opening` apart, m), the closing direction as a line between them."""
    rows = max(1, math.ceil(len(items) / COLUMNS))
    fig = Figure(figsize=(2.0 * COLUMNS, 2.1 * rows), layout="constrained")
    axes = fig.subplots(rows, COLUMNS, squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, (name, hull, grasp) in zip(axes.ravel(), items, strict=False):
        closed = np.vstack([hull, hull[:1]]) * 100
        ax.fill(closed[:, 0], closed[:, 1], color="tab:orange", alpha=0.5, lw=1, ec="tab:brown")
        ax.plot([0], [0], "k+")
        if isinstance(grasp, Grasp):
            u = np.array([math.cos(grasp.angle), math.sin(grasp.angle)])
            v = np.array([-u[1], u[0]])
            for side in (-1, 1):
                centre = side * (opening / 2 + FINGER[0] / 2) * u
                corners = [
                    centre + a * FINGER[0] / 2 * u + b * FINGER[1] / 2 * v
                    for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))
                ]
                pad = np.array(corners + corners[:1]) * 100
                ax.fill(pad[:, 0], pad[:, 1], color="0.3")
            ends = np.array([-u, u]) * grasp.width / 2 * 100
            ax.plot(ends[:, 0], ends[:, 1], "k-", lw=1)
            title = f"{name}\nwidth {grasp.width * 100:.1f} cm, z {grasp.z * 100:.1f} cm"
        else:
            title = f"{name}\nungraspable"
        ax.set_title(title, fontsize=7)
        ax.set_aspect("equal")
        lim = max(6.0, float(np.abs(closed).max()) + 1)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_axis_on()
        ax.tick_params(labelsize=6)
    return fig
