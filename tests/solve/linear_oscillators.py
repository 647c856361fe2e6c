"""Linear oscillators with the interface :func:`deafem.solve.time_integration.integrate` uses
of a Problem (``M a + C v + K x = F u(t)``, ``u`` carried by ``Loads.traction``), and their
exact response to a piecewise-constant load by the matrix exponential of the first-order
system (from its eigenvalues)."""

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from deafem.fem.problem import Loads


@dataclass
class _Evaluation:
    residual: np.ndarray
    tangent: object
    energy: float
    force_scale: float = 0.0
    history: dict = field(default_factory=dict)


class LinearSystem:
    """``R(x) = K x - traction F`` on ``n`` displacement unknowns (N, m), no pressures.

    ``fail_above``: steps longer than it (s, read from ``Loads.dt``) return a NaN residual,
    a Newton failure on demand."""

    symmetric = False
    n_p = 0

    def __init__(self, K, F, fail_above=None):
        self.K = np.atleast_2d(np.asarray(K, dtype=float))
        self.F = np.atleast_1d(np.asarray(F, dtype=float))
        self.n = self.n_u = self.n_sys = len(self.F)
        self.fail_above = fail_above

    def evaluate(self, x, loads, tangent=True):
        r = self.K @ x - loads.traction * self.F
        if self.fail_above is not None and loads.dt > self.fail_above:
            r = np.full_like(r, np.nan)
        energy = 0.5 * x @ self.K @ x - loads.traction * self.F @ x
        return _Evaluation(r, sp.csr_matrix(self.K) if tangent else None, energy)

    def norm(self, r):
        return float(np.linalg.norm(r))

    def solve_increment(self, ev, solver, rhs):
        return solver.solve(rhs)

    def displacement(self, x, loads):
        return x


def exact_response(M, C, K, F, pieces, times):
    """Exact ``x(t)`` at ``times`` from rest at ``t = 0`` under ``u(t)`` constant on pieces.

    Parameters
    ----------
    pieces : list of (t_start, value)
        ``u = value`` from ``t_start`` to the next piece's start (``u = 0`` before the first).
    """
    n = len(F)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    b = np.concatenate([np.zeros(n), Mi @ F])
    lam, V = np.linalg.eig(A)  # distinct eigenvalues: expm(A t) = V exp(lam t) V^-1
    Vi = np.linalg.inv(V)

    def expm(t):
        return ((V * np.exp(lam * t)) @ Vi).real

    starts = [0.0] + [p[0] for p in pieces]
    values = [0.0] + [p[1] for p in pieces]
    out = []
    for t in times:
        z = np.zeros(2 * n)
        t0 = 0.0
        for s, u in zip(starts[1:] + [np.inf], values):
            t1 = min(s, t)
            if t1 > t0:
                zs = -np.linalg.solve(A, b * u)  # the static state of this piece
                z = expm(t1 - t0) @ (z - zs) + zs
            t0 = max(t0, t1)
            if s >= t:
                break
        out.append(z[:n])
    return np.array(out)


def pulse_loads(t_on, t_off, value=1.0):
    """(loads, loads_before, pieces) of a rectangular pulse ``u = value`` on ``[t_on, t_off)``."""

    def u(t):
        return value if t_on <= t < t_off else 0.0

    def u_before(t):
        return value if t_on < t <= t_off else 0.0

    return (lambda t: Loads(traction=u(t))), (lambda t: Loads(traction=u_before(t))), [(t_on, value), (t_off, 0.0)]
