"""Plots in the style of the seed's control figures: span-wise profile
snapshots that darken with time, and stacked time histories."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_profile_snapshots(y, t, profiles, path: str | Path, *, n_snapshots: int = 12,
                           ylabel: str = "theta (rad)", xlabel: str = "span y (m)",
                           title: str | None = None) -> Path:
    """Draw ``profiles[k, :]`` (the state along ``y`` at time ``t[k]``) for
    ``n_snapshots`` times spread over ``t``, light grey early to black late;
    write a PNG to ``path`` and return it. Units are given by the labels."""
    y = np.asarray(y)
    t = np.asarray(t)
    profiles = np.asarray(profiles)
    idx = np.unique(np.linspace(0, len(t) - 1, n_snapshots).round().astype(int))
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for j, k in enumerate(idx):
        shade = 0.85 * (1.0 - j / max(len(idx) - 1, 1))
        ax.plot(y, profiles[k], color=str(shade), lw=1.2, label=f"t = {t[k]:.3g} s" if j in (0, len(idx) - 1) else None)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_time_histories(t, series: Mapping[str, Sequence[float] | Mapping[str, Sequence[float]]],
                        path: str | Path, *, xlabel: str = "time t (s)", title: str | None = None) -> Path:
    """Stack one axis per entry of ``series`` (axis label -> values, or axis
    label -> {legend label -> values} to overlay several curves) over the common
    time vector ``t``; write a PNG and return its path."""
    n = len(series)
    fig, axes = plt.subplots(n, 1, figsize=(6.0, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for ax, (label, vals) in zip(axes[:, 0], series.items()):
        if isinstance(vals, Mapping):
            for name, v in vals.items():
                ax.plot(t, v, lw=1.1, label=name)
            ax.legend(loc="best", fontsize=8)
        else:
            ax.plot(t, vals, lw=1.1, color="k")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(xlabel)
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
