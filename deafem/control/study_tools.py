"""Helpers shared by the twist and DPO scenarios: parameter blocks, root finding
on eigenvalue curves, and profile output."""

from __future__ import annotations

from typing import Callable, Literal

import numpy as np
from pydantic import Field
from scipy.optimize import brentq

from ..config.base import StrictModel
from .plotting import plot_profile_snapshots
from .twist_plant import TwistBasis, make_basis


class Discretization(StrictModel):
    """Spatial discretization of a twist-type PDE: ``"fe"`` (``n`` Lagrange elements of
    ``order``) or ``"galerkin"`` (``n`` sine modes of the seed's scheme)."""

    kind: Literal["fe", "galerkin"] = "fe"
    n: int = Field(16, ge=2, le=400)
    order: Literal[1, 2] = 2

    def make(self, L: float) -> TwistBasis:
        """The basis on ``[0, L]`` (m)."""
        return make_basis(self.kind, L, self.n, self.order)

    def label(self) -> str:
        """Short name used in column names and summaries, e.g. ``fe_p2_n16``."""
        return f"{self.kind}_p{self.order}_n{self.n}" if self.kind == "fe" else f"galerkin_n{self.n}"


def crossings(f: Callable[[float], float], grid, values=None, xtol: float = 1e-10) -> list[float]:
    """All zeros of ``f`` located between sign changes of ``f`` on ``grid`` (refined by Brent's method).

    ``values`` may hold ``f(grid)`` already computed."""
    grid = np.asarray(grid, dtype=float)
    vals = np.array([f(x) for x in grid]) if values is None else np.asarray(values, dtype=float)
    out = []
    for i in range(len(grid) - 1):
        if vals[i] == 0.0:
            out.append(float(grid[i]))
        elif vals[i] * vals[i + 1] < 0:
            out.append(float(brentq(f, grid[i], grid[i + 1], xtol=xtol, rtol=1e-13)))
    return out


def stable_intervals(grid, values, edges: list[float]) -> list[list[float]]:
    """Intervals of ``grid`` where ``values < 0``, with ends replaced by the refined ``edges``."""
    grid = np.asarray(grid, dtype=float)
    stable = np.asarray(values) < 0
    out, start = [], None
    e = sorted(edges)

    def nearest_edge(x0, x1):
        inside = [x for x in e if x0 <= x <= x1]
        return inside[0] if inside else 0.5 * (x0 + x1)

    for i, s in enumerate(stable):
        if s and start is None:
            start = float(grid[0]) if i == 0 else nearest_edge(grid[i - 1], grid[i])
        if not s and start is not None:
            out.append([start, nearest_edge(grid[i - 1], grid[i])])
            start = None
    if start is not None:
        out.append([start, float(grid[-1])])
    return out


def write_profiles(folder, name: str, y, t, profiles, *, ylabel: str, title: str, n_snapshots: int = 12,
                   spacing: str = "quadratic"):
    """Plot span-wise snapshots (darkening with time) as ``plots/<name>.png``; return the path.

    ``spacing = "quadratic"`` takes snapshot times ``t_end (k/n)^2`` (dense in the
    transient), ``"linear"`` evenly spaced ones."""
    t = np.asarray(t)
    profiles = np.asarray(profiles)
    s = np.linspace(0.0, 1.0, n_snapshots)
    frac = s**2 if spacing == "quadratic" else s
    idx = np.unique(np.round(frac * (len(t) - 1)).astype(int))
    return plot_profile_snapshots(y, t[idx], profiles[idx], folder.plots / f"{name}.png", n_snapshots=len(idx),
                                  ylabel=ylabel, xlabel="span y (m)", title=title)


def growth_rate(t, norm, fraction: float = 1.0 / 3.0) -> float:
    """Exponential rate (1/s) of ``norm(t)`` over the last ``fraction`` of the record.

    A least-squares fit of ``log(norm)``; when the record oscillates (a complex
    mode pair), the fit uses its local maxima only, which removes the ripple."""
    t = np.asarray(t)
    norm = np.asarray(norm)
    k = t >= t[-1] - fraction * (t[-1] - t[0])
    tk, nk = t[k], norm[k]
    peaks = np.flatnonzero((nk[1:-1] > nk[:-2]) & (nk[1:-1] > nk[2:])) + 1
    if peaks.size >= 3:
        tk, nk = tk[peaks], nk[peaks]
    return float(np.polyfit(tk, np.log(nk), 1)[0])
