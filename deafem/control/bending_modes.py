"""Clamped-free Euler-Bernoulli beam: mode shapes, modal integrals and the exact
(PDE) transfer functions used to check the bending controllers.

Model (controllers.md §1, §4): ``xi_tt + b_b xi_tyyyy + a_b xi_yyyy = F`` on
``0 <= y <= L`` with ``xi(0) = 0``, clamped or root-slope ``xi_y(0) = u``, a
moment-free tip and either a free tip or a tip-force input in the Remark-2
form ``(b_b d/dt + a_b) xi_yyy(L) = a_b u``. Units: lengths in m, ``a_b`` in
m^4/s^2, ``b_b`` in m^4/s, time in s (or the normalised units a_b = 1, L = 1).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.linalg import expm
from scipy.optimize import brentq


def clamped_free_beta_L(n: int) -> np.ndarray:
    """The first ``n`` roots ``beta_k L`` of ``1 + cos(x) cosh(x) = 0``
    (1.8751, 4.6941, 7.8548, ...), dimensionless.

    Solved as ``cos x + 1/cosh x = 0`` (no overflow) in the bracket
    ``(k - 1/2) pi -+ 1`` that contains exactly one root."""
    f = lambda x: np.cos(x) + 1.0 / np.cosh(x)  # noqa: E731
    out = np.empty(n)
    for k in range(1, n + 1):
        c = (k - 0.5) * np.pi
        out[k - 1] = brentq(f, c - 1.0, c + 1.0, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return out


class ClampedFreeModes:
    """The first ``n`` clamped-free modes ``phi_k``, L2-orthonormal on [0, L]
    (``int phi_j phi_k dy = delta_jk``, so phi has units m^-1/2).

    Evaluated in the cancellation-free form
    ``e^{-beta y} - cos(beta y) + sigma sin(beta y) + (1 - sigma) sinh(beta y)``
    with ``(1 - sigma) sinh(beta y)`` written in decaying exponentials, so high
    modes keep full relative accuracy."""

    def __init__(self, n: int, L: float = 1.0):
        self.n = int(n)
        self.L = float(L)
        self.betaL = clamped_free_beta_L(self.n)
        self.beta = self.betaL / self.L
        bl = self.betaL
        den = 1.0 - np.exp(-2 * bl) + 2 * np.sin(bl) * np.exp(-bl)
        # (1 - sigma) = (sin bL - cos bL - e^{-bL}) / (sinh bL + sin bL)
        self._one_minus_sigma_num = (np.sin(bl) - np.cos(bl) - np.exp(-bl)) / den
        self.sigma = 1.0 - 2.0 * np.exp(-bl) * self._one_minus_sigma_num
        self._quad = None

    def eval(self, y, deriv: int = 0) -> np.ndarray:
        """``d^deriv phi_k / dy^deriv`` at the points ``y`` (m): array of shape
        ``(n, len(y))``, units m^(-1/2 - deriv)."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        b = self.beta[:, None]
        by = b * y[None, :]
        ph = deriv * np.pi / 2
        # sinh(by)/(sinh bL + sin bL) and cosh(by)/(...) written with exponentials
        e1 = np.exp(b * (y[None, :] - self.L))
        e2 = np.exp(-b * (y[None, :] + self.L))
        hyp = (e1 - e2) if deriv % 2 == 0 else (e1 + e2)
        val = ((-1.0) ** deriv * np.exp(-by) - np.cos(by + ph)
               + self.sigma[:, None] * np.sin(by + ph)
               + self._one_minus_sigma_num[:, None] * hyp)
        return b**deriv * val / np.sqrt(self.L)

    # -- quadrature ------------------------------------------------------
    def quadrature(self, panels: int | None = None, order: int = 10):
        """Composite Gauss-Legendre nodes and weights on [0, L] fine enough for
        the highest mode (about 8 panels per half wavelength)."""
        if panels is None:
            panels = max(16, int(np.ceil(8 * self.betaL[-1] / np.pi)))
        if self._quad is None or self._quad[2] != (panels, order):
            xg, wg = leggauss(order)
            edges = np.linspace(0.0, self.L, panels + 1)
            h = np.diff(edges)
            yq = (edges[:-1, None] + 0.5 * h[:, None] * (xg[None, :] + 1)).ravel()
            wq = (0.5 * h[:, None] * wg[None, :]).ravel()
            self._quad = (yq, wq, (panels, order))
        return self._quad[0], self._quad[1]

    def integrate(self, g) -> np.ndarray:
        """``int_0^L g(y) phi_k(y) dy`` for each mode, ``g`` a vectorised
        function of y (units of g times m^(1/2))."""
        yq, wq = self.quadrature()
        return self.eval(yq) @ (wq * np.asarray(g(yq), dtype=float))

    def mass_matrix(self) -> np.ndarray:
        """``int phi_j phi_k dy`` by quadrature (the identity up to round-off)."""
        yq, wq = self.quadrature()
        P = self.eval(yq)
        return (P * wq) @ P.T

    def stiffness_matrix(self) -> np.ndarray:
        """``int phi_j'' phi_k'' dy`` by quadrature (``diag(beta_k^4)``, m^-4)."""
        yq, wq = self.quadrature()
        P2 = self.eval(yq, 2)
        return (P2 * wq) @ P2.T

    def tip(self, deriv: int = 0) -> np.ndarray:
        """``phi_k^(deriv)(L)``."""
        return self.eval([self.L], deriv)[:, 0]


def natural_frequencies(n: int, L: float, a_b: float) -> np.ndarray:
    """Undamped clamped-free natural frequencies ``omega_k = (beta_k L)^2
    sqrt(a_b) / L^2`` in rad/s."""
    return clamped_free_beta_L(n) ** 2 * np.sqrt(a_b) / L**2


def _bvp_tip(kappa: complex, L: float, z0_fixed, z0_free_idx, end_rows, end_rhs) -> complex:
    """Solve ``X'''' = kappa X`` on [0, L] with ``Z = [X, X', X'', X''']``,
    ``Z(0)`` given except the two entries ``z0_free_idx``, and two conditions
    ``Z(L)[end_rows] = end_rhs``; return ``X(L)``."""
    A = np.zeros((4, 4), dtype=complex)
    A[0, 1] = A[1, 2] = A[2, 3] = 1.0
    A[3, 0] = kappa
    E = expm(A * L)
    z0 = np.array(z0_fixed, dtype=complex)
    rhs = np.asarray(end_rhs, dtype=complex) - E[end_rows] @ z0
    S = E[np.ix_(end_rows, z0_free_idx)]
    z0[list(z0_free_idx)] = np.linalg.solve(S, rhs)
    return (E @ z0)[0]


def _tip_response_series(kappa, L, rs, ts):
    """:func:`_tip_response` from the power series of the fundamental matrix,
    ``E_ij(L) = S_{j-i}``, ``S_d = sum_m kappa^m L^(4m+d) / (4m+d)!`` over
    ``4m + d >= 0`` (accurate for small ``|kappa| L^4``; Horner in ``kappa L^4``)."""
    from math import factorial

    x = kappa * L**4
    S = {}
    for d in range(-3, 4):
        m0 = 0 if d >= 0 else 1
        coef = [0.0] * m0 + [1.0 / factorial(4 * m + d) for m in range(m0, 24)]
        S[d] = L**d * np.polynomial.polynomial.polyval(x, coef)
    E = lambda i, j: S[j - i]  # noqa: E731
    det = E(2, 2) * E(3, 3) - E(2, 3) * E(3, 2)
    r2, r3 = -E(2, 1) * rs, ts - E(3, 1) * rs
    alpha = (r2 * E(3, 3) - E(2, 3) * r3) / det
    beta = (E(2, 2) * r3 - E(3, 2) * r2) / det
    return E(0, 1) * rs + E(0, 2) * alpha + E(0, 3) * beta


def _tip_response(kappa, L: float, root_slope, tip_shear) -> np.ndarray:
    """Tip value ``X(L)`` of ``X'''' = kappa X`` on [0, L] with ``X(0) = 0``,
    ``X'(0) = root_slope``, ``X''(L) = 0``, ``X'''(L) = tip_shear`` (arrays over ``kappa``).

    Uses the exponentials ``exp(r_k (y - y_k))`` of the four roots
    ``r_k = kappa^(1/4) i^k`` anchored at the end where each decays
    (``y_k = L`` if Re r_k > 0 else 0), so the 4x4 systems stay well
    conditioned for large ``|kappa| L^4``; for ``|kappa| L^4 < 4`` (where the
    roots nearly coincide) the power series of the fundamental matrix is used."""
    kappa = np.asarray(kappa, dtype=complex).ravel()
    rs = np.broadcast_to(np.asarray(root_slope, dtype=complex), kappa.shape)
    ts = np.broadcast_to(np.asarray(tip_shear, dtype=complex), kappa.shape)
    out = np.empty(kappa.shape, dtype=complex)
    small = np.abs(kappa) * L**4 < 4.0
    if np.any(small):
        out[small] = _tip_response_series(kappa[small], L, rs[small], ts[small])
    big = ~small
    if np.any(big):
        lam = kappa[big] ** 0.25
        r = lam[:, None] * np.array([1.0, 1j, -1.0, -1j])[None, :]
        yk = np.where(r.real > 0, L, 0.0)
        e0 = np.exp(-r * yk)
        eL = np.exp(r * (L - yk))
        M = np.stack([e0, r * e0, r**2 * eL, r**3 * eL], axis=1)
        rhs = np.stack([np.zeros_like(lam), rs[big], np.zeros_like(lam), ts[big]], axis=1)
        c = np.linalg.solve(M, rhs[..., None])[..., 0]
        out[big] = np.sum(c * eL, axis=1)
    return out


def beam_tip_tf(s, L: float, a_b: float, b_b: float, p: float = 0.0,
                input: str = "root_slope") -> np.ndarray:
    """Exact transfer function from the boundary input to the tip deflection
    ``xi(L)`` of ``xi_tt + (b_b d/dt + a_b)(xi_yyyy + p xi) = 0`` with
    ``xi(0) = 0``, ``xi_yy(L) = 0`` and

    * ``input = "root_slope"``: ``xi_y(0) = u`` (rad), ``xi_yyy(L) = 0``;
      units m/rad; ``P(0) = L`` for ``p = 0``;
    * ``input = "tip_force"``: ``xi_y(0) = 0``, ``(b_b s + a_b) xi_yyy(L) = a_b u``
      (``u`` in m^-2, the Remark-2 form); units m^3; ``P(0) = -L^3/3`` for ``p = 0``.

    ``p = 0`` is the plant ``P(s)``; ``p > 0`` the homogeneous observer half
    ``G_c(s)`` (52). Vectorised over complex ``s`` (1/s)."""
    s = np.asarray(s, dtype=complex)
    shape = np.atleast_1d(s).shape
    s = np.atleast_1d(s).ravel()
    kappa = -(s**2 / (b_b * s + a_b) + p)
    if input == "root_slope":
        out = _tip_response(kappa, L, 1.0, 0.0)
    elif input == "tip_force":
        out = _tip_response(kappa, L, 0.0, a_b / (b_b * s + a_b))
    else:
        raise ValueError(f"input must be 'root_slope' or 'tip_force', not {input!r}")
    return out.reshape(shape)
