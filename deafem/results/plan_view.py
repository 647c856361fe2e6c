"""Plan-view maps of plate quantities (contours over x, y with the strip edges)."""

from __future__ import annotations

import numpy as np


def mirror_half(plate, x, y, *values):
    """Points (m) and values of a half model mirrored about its symmetry plane
    y = ``plate.centre_y`` for a picture of the whole plate; unchanged for a full model."""
    if not plate.half:
        return (x, y, *values)
    return (np.concatenate([x, x]), np.concatenate([y, 2.0 * plate.centre_y - y]),
            *(np.concatenate([v, v]) for v in values))


def plan_map(fig, ax, plate, x, y, values, *, label: str, title: str, cmap: str = "viridis",
             strip_color: str = "w", strip_width: float = 0.6) -> None:
    """Filled contours of ``values`` at the points ``x``, ``y`` (m; drawn in mm)
    on ``ax`` with a colour bar labelled ``label``, the strip edges dashed."""
    tc = ax.tricontourf(x * 1e3, y * 1e3, values, levels=21, cmap=cmap)
    fig.colorbar(tc, ax=ax, label=label)
    for y0, y1 in plate.strips:
        for yy in (y0, y1):
            ax.axhline(yy * 1e3, color=strip_color, lw=strip_width, ls="--")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
