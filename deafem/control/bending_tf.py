"""A bending DPO design that tracks: transfer-function synthesis and the
closed-loop characteristic function (controllers.md §4.2, [D] (8), Theorem 3).

By linearity ``xi_p = xi - xi_h + e`` (``e`` the observer error), so the DPO
loop is the output feedback ``u = K(s)(R - y + G_c(s) u - e(L))`` and, with
``e -> 0``, its characteristic function is

    Delta(s) = 1 + K(s) (P(s) - G_c(s)),

``P`` the plant and ``G_c`` the homogeneous half (52) (input -> tip
deflection, :func:`~deafem.control.bending_modes.beam_tip_tf`). The loop is
stable iff the observer-error dynamics are and ``Delta`` has no zeros in
Re s >= 0; the zeros of ``Delta`` are the closed-loop eigenvalues of the
(plant, homogeneous half, controller) part. The steady error for a constant
reference ``R`` and load deflection ``x_F`` is
``(y - R)/(R - x_F) = (G_c(0) K(0) - 1)/(1 + (P(0) - G_c(0)) K(0))``, zero iff
``K(0) G_c(0) = 1``.

:func:`lowpass_dpo_controller` builds ``K(s) = H(s) = LP(s) / G_c(0)`` with a
Butterworth low-pass ``LP`` of order 2 or 3 (unit DC gain). Units: SI or
normalised; ``s`` in 1/s.
"""

from __future__ import annotations

import numpy as np

from .bending_modes import beam_tip_tf
from .bending_planners import LinearController


def plant_tf(s, L, a_b, b_b, input="root_slope"):
    """Exact plant transfer function ``P(s)``: input -> ``xi(t, L)`` (m/rad or m^3)."""
    return beam_tip_tf(s, L, a_b, b_b, 0.0, input)


def homogeneous_tf(s, L, a_b, b_b, p, input="root_slope"):
    """Exact homogeneous-half transfer function ``G_c(s)`` of (52) (m/rad or m^3)."""
    return beam_tip_tf(s, L, a_b, b_b, p, input)


def characteristic_function(s, controller: LinearController, L, a_b, b_b, p, plant=None):
    """``Delta(s) = 1 + K(s)(P(s) - G_c(s))`` from the exact (PDE) transfer
    functions; ``plant = (L, a_b, b_b)`` of the true plant when it differs
    from the model used by the observer (robustness checks)."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    K = controller.tf(s)
    P = plant_tf(s, *(plant or (L, a_b, b_b)), controller.input)
    G = homogeneous_tf(s, L, a_b, b_b, p, controller.input)
    return 1.0 + K * (P - G)


def tracking_tf(s, controller: LinearController, L, a_b, b_b, p):
    """Reference-to-tip transfer function with a converged observer,
    ``T(s) = P K / (1 + K (P - G_c))`` (dimensionless)."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    K = controller.tf(s)
    P = plant_tf(s, L, a_b, b_b, controller.input)
    G = homogeneous_tf(s, L, a_b, b_b, p, controller.input)
    return P * K / (1.0 + K * (P - G))


def steady_error(K0: float, Gc0: float, P0: float) -> float:
    """Static DPO tracking error ``(y - R)/(R - x_F)`` (dimensionless, §4.2)."""
    return (Gc0 * K0 - 1.0) / (1.0 + (P0 - Gc0) * K0)


def _butterworth(order: int, omega_f: float) -> np.ndarray:
    """Denominator coefficients (highest power first) of a unit-DC Butterworth low-pass."""
    if order == 2:
        return np.array([1.0, np.sqrt(2.0) * omega_f, omega_f**2])
    if order == 3:
        return np.array([1.0, 2.0 * omega_f, 2.0 * omega_f**2, omega_f**3])
    raise ValueError("low-pass order must be 2 or 3")


LOWPASS_KINDS = ("butterworth", "type2")


def lowpass_coefficients(order: int, omega_f: float, kind: str = "butterworth"):
    """``(num, den)`` (highest power first) of a unit-DC low-pass with the
    Butterworth denominator of cut-off ``omega_f`` (rad/s).

    ``kind = "butterworth"``: ``num = den[-1]`` (all-pole); ``"type2"``: the
    numerator also matches the ``s^1`` coefficient, ``num = den[-2] s + den[-1]``,
    so ``1 - LP(s) = O(s^2)`` (no first-order phase lag; relative degree
    ``order - 1``, so it needs ``order = 3`` for the root-slope input)."""
    den = _butterworth(order, omega_f)
    if kind == "butterworth":
        num = den[-1:].copy()
    elif kind == "type2":
        num = den[-2:].copy()
    else:
        raise ValueError(f"low-pass kind must be one of {LOWPASS_KINDS}")
    return num, den


def lowpass_dpo_controller(L, a_b, b_b, p, omega_f, order: int = 2, input: str = "root_slope",
                           kind: str = "butterworth") -> LinearController:
    """``K(s) = LP(s)/G_c(0)``: ``H(0) G_c(0) = 1`` ([D] (8)) with the low-pass
    of :func:`lowpass_coefficients` (cut-off ``omega_f`` rad/s), in
    controllable canonical form. Root slope: outputs ``[u, u', u'']`` (needs
    relative degree >= 2); tip force: output ``[u]``."""
    Gc0 = float(homogeneous_tf([0.0], L, a_b, b_b, p, input)[0].real)
    if abs(Gc0) < 1e-12:
        raise ValueError("G_c(0) = 0: no static inverse exists for this p")
    num, den = lowpass_coefficients(order, omega_f, kind)
    n = order
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1] = -den[:0:-1]
    B = np.zeros((n, 4))
    B[-1, 0] = 1.0
    C0 = np.zeros(n)
    C0[: len(num)] = num[::-1] / Gc0
    if input == "root_slope":
        if abs(C0 @ B[:, 0]) > 0:
            raise ValueError("the root-slope input needs a low-pass of relative degree >= 2 (u'' is a plant input)")
        C = np.vstack([C0, C0 @ A, C0 @ A @ A])
        D = np.zeros((3, 4))
        D[2] = C0 @ A @ B
        outputs = ("u", "du", "ddu")
    elif input == "tip_force":
        C = C0[None, :]
        D = np.zeros((1, 4))
        outputs = ("u",)
    else:
        raise ValueError("input must be 'root_slope' or 'tip_force'")
    info = {"p": p, "omega_f": omega_f, "order": order, "kind": kind, "Gc0": Gc0, "outputs": outputs}
    return LinearController(f"lowpass{order}_{kind}_dpo", input, A, B, C, D, outputs, info)


def refine_zero(fun, s0: complex, tol: float = 1e-12, maxiter: int = 60) -> tuple[complex, float]:
    """Zero of the analytic function ``fun`` near ``s0`` by the secant method;
    returns ``(s, |fun(s)|)``."""
    s_prev, s = complex(s0), complex(s0) * (1 + 1e-6) + 1e-6
    f_prev, f = fun(s_prev), fun(s)
    for _ in range(maxiter):
        if f == f_prev:
            break
        s_new = s - f * (s - s_prev) / (f - f_prev)
        s_prev, f_prev, s = s, f, s_new
        f = fun(s)
        if abs(s - s_prev) < tol * max(1.0, abs(s)):
            break
    return s, abs(f)


def delta_zero_check(loop, L, a_b, b_b, p, n_check: int = 6, match_tol: float = 1e-2) -> list[dict]:
    """Check the discretised loop against the exact ``Delta(s)``: for the
    ``n_check`` rightmost closed-loop eigenvalues (upper half plane) that are
    not eigenvalues of the observer-error subsystem, refine the nearest zero
    of the exact ``Delta`` by the secant method. Each entry holds the discrete
    eigenvalue, the PDE zero, ``|Delta|`` there and whether the two agree to
    ``match_tol`` (relative); units 1/s."""
    ct = loop.controller
    err_ev = observer_error_eigenvalues(loop.observer) if loop.observer is not None else np.zeros(0)
    f = lambda s: characteristic_function([s], ct, L, a_b, b_b, p)[0]  # noqa: E731
    out = []
    for lam in loop.eigenvalues():
        if lam.imag < 0:
            continue
        if err_ev.size and np.min(np.abs(err_ev - lam)) < 1e-6 * max(1.0, abs(lam)):
            continue
        z, res = refine_zero(f, lam)
        out.append({"discrete": complex(lam), "pde_zero": complex(z), "abs_delta": float(res),
                    "matched": bool(abs(z - lam) <= match_tol * max(1.0, abs(lam)) and res < 1e-8)})
        if len(out) >= n_check:
            break
    return out


def count_rhp_zeros(controller: LinearController, L, a_b, b_b, p, omega_max: float = 1e4,
                    n: int = 40000, plant=None) -> dict:
    """Number of zeros of the exact ``Delta(s)`` in Re s > 0 by the argument
    principle on the imaginary axis (Nyquist): ``Z = N_cw + P`` with ``P`` the
    unstable controller poles (plant and homogeneous half are stable for
    ``b_b > 0``, ``p > -beta_1^4``) and ``N_cw = -(arg Delta(j inf) - arg Delta(0))/pi``
    by conjugate symmetry (``Delta -> 1`` on the large semicircle, checked).
    ``plant``: see :func:`characteristic_function`. Returns ``Z``, ``P``, the largest phase step between samples (rad; small
    means the count is resolved), ``|Delta(j omega_max) - 1|`` and ``min |Delta|``."""
    w = np.concatenate([[0.0], np.geomspace(1e-4, omega_max, n)])
    D = characteristic_function(1j * w, controller, L, a_b, b_b, p, plant)
    ph = np.unwrap(np.angle(D))
    P = int(np.sum(controller.eigenvalues().real > 0)) if controller.n_states else 0
    N_cw = -(ph[-1] - ph[0]) / np.pi
    return {"Z": int(round(N_cw)) + P, "P_controller": P, "N_cw": float(N_cw),
            "max_phase_step_rad": float(np.max(np.abs(np.diff(ph)))),
            "tail_abs_delta_minus_1": float(abs(D[-1] - 1.0)), "min_abs_delta": float(np.min(np.abs(D)))}


def observer_error_eigenvalues(observer) -> np.ndarray:
    """Eigenvalues (1/s) of the autonomous observer-error subsystem
    ``e'' + (Lam + p)(b_b e' + a_b e) = g_b W~``, ``W~' = -gamma_a g_b^T (e' + delta e)``
    (projection inactive)."""
    ob = observer
    n, m = ob.n_modes, ob.n_W
    S = ob.Lam + ob.p * np.eye(n)
    A = np.zeros((2 * n + m, 2 * n + m))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -ob.a_b * S
    A[n:2 * n, n:2 * n] = -ob.b_b * S
    A[n:2 * n, 2 * n:] = ob.g_b
    A[2 * n:, :n] = -ob.gamma_a * ob.delta * ob.g_b.T
    A[2 * n:, n:2 * n] = -ob.gamma_a * ob.g_b.T
    return np.linalg.eigvals(A)
