"""Implicit time integration of ``M a + C v + R(x, t) = 0``: generalized-alpha.

``R`` is the static residual of a :class:`~deafem.fem.problem.Problem`
(internal minus external forces, with the field and dead loads of
``loads(t)``), ``M`` the consistent mass (:func:`~deafem.fem.mass.mass_matrix`)
and ``C`` an optional damping matrix (:func:`rayleigh_damping`). The
Chung-Hulbert generalized-alpha method with the forces averaged between the
step's ends (docs/dynamics.md §5):

    (1 - a_m) M a1 + a_m M a0 + (1 - a_f) (C v1 + R(x1, t1)) + a_f (C v0 + R(x0, t0)) = 0,
    x1 = x0 + h v0 + h^2 ((1/2 - beta) a0 + beta a1),
    v1 = v0 + h ((1 - gamma) a0 + gamma a1),

with ``a_m = (2 rho - 1)/(rho + 1)``, ``a_f = rho/(rho + 1)``, ``gamma = 1/2 -
a_m + a_f``, ``beta = (1 - a_m + a_f)^2 / 4`` from the spectral radius at
infinite frequency ``rho`` (``rho_inf``): second order for every ``rho`` in
[0, 1]; ``rho = 1`` is Newmark's average acceleration (trapezoidal rule, no
numerical damping, energy conserved exactly for a linear undamped system),
smaller ``rho`` damps the high frequencies (``rho = 0``: annihilated in one step).

The equation is divided by ``1 - a_f`` so that its Newton matrix is the
symmetric ``K_T(x1) + (1 - a_m)/((1 - a_f) beta h^2) M + gamma/(beta h) C``;
the pressure rows of a hybrid problem (no inertia) are enforced at the end of
the step, ``r_p(x1) = 0``, locally condensed ones through
:meth:`~deafem.fem.problem.Problem.solve_increment` as in the static solves.
Velocities and accelerations live on the displacement unknowns (``n_u``).
Units: s, m, m/s, m/s^2, N, J.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError
from ..fem.assembly import full_from_upper
from .linear import make_solver
from .newton_iteration import ROUNDOFF

__all__ = [
    "GeneralizedAlpha",
    "AdaptiveSteps",
    "DynamicState",
    "error_estimate",
    "integrate",
    "rayleigh_damping",
    "rayleigh_coefficients",
]


@dataclass(frozen=True)
class GeneralizedAlpha:
    """Parameters of the generalized-alpha method.

    Attributes
    ----------
    rho_inf : float
        Spectral radius at infinite frequency, in [0, 1] (1: Newmark's average
        acceleration, no numerical damping).
    """

    rho_inf: float = 1.0

    def __post_init__(self):
        if not 0.0 <= self.rho_inf <= 1.0:
            raise ValueError(f"rho_inf must lie in [0, 1], got {self.rho_inf!r}")

    @property
    def alpha_m(self) -> float:
        """Weight of the old acceleration, ``(2 rho - 1)/(rho + 1)``."""
        return (2 * self.rho_inf - 1) / (self.rho_inf + 1)

    @property
    def alpha_f(self) -> float:
        """Weight of the old forces, ``rho/(rho + 1)``."""
        return self.rho_inf / (self.rho_inf + 1)

    @property
    def gamma(self) -> float:
        """Newmark's gamma, ``1/2 - alpha_m + alpha_f``."""
        return 0.5 - self.alpha_m + self.alpha_f

    @property
    def beta(self) -> float:
        """Newmark's beta, ``(1 - alpha_m + alpha_f)^2 / 4``."""
        return 0.25 * (1 - self.alpha_m + self.alpha_f) ** 2


@dataclass
class DynamicState:
    """A converged time step.

    Attributes
    ----------
    step : int
        Step number (0: the initial state).
    t : float
        Time, s.
    x : numpy.ndarray
        State vector of the problem (m on displacement unknowns, Pa on pressures).
    v, a : numpy.ndarray
        Velocity (m/s) and acceleration (m/s^2) of the displacement unknowns.
    kinetic : float
        ``1/2 v^T M v``, J.
    potential : float
        Total potential of the problem at ``x`` under the step's loads, J.
    dissipated : float
        Energy the damping matrix took out since the start, the sum over the
        steps of ``dx^T C ((1 - a_f) v1 + a_f v0)``, J: the exact energy
        balance of the average-acceleration rule; for ``rho_inf < 1`` an
        estimate (the weighted velocity of an unresolved mode need not follow ``dx``).
    iterations : int
        Newton iterations of the step.
    loads : object
        The :class:`~deafem.fem.problem.Loads` at ``t`` (after a breakpoint's jump).
    error : float
        The step's local displacement error estimate, m (:func:`error_estimate`).
    rejected : int
        Attempts rejected before this step was accepted (adaptive steps).
    """

    step: int
    t: float
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    kinetic: float
    potential: float
    dissipated: float
    iterations: int
    loads: object = field(repr=False, default=None)
    #: the step's local displacement error estimate (:func:`error_estimate`), m
    error: float = 0.0
    #: steps rejected (error or Newton failure) before this one was accepted
    rejected: int = 0


def rayleigh_coefficients(zeta: float, omega_1: float, omega_2: float) -> tuple[float, float]:
    """Rayleigh coefficients giving the damping ratio ``zeta`` at two circular frequencies.

    Parameters
    ----------
    zeta : float
        Damping ratio (dimensionless) at ``omega_1`` and ``omega_2``.
    omega_1, omega_2 : float
        Circular frequencies, rad/s (distinct, positive).

    Returns
    -------
    alpha : float
        Mass coefficient, 1/s.
    beta : float
        Stiffness coefficient, s (``zeta(w) = alpha/(2 w) + beta w / 2``).
    """
    if not (omega_1 > 0 and omega_2 > 0 and omega_1 != omega_2):
        raise ValueError("omega_1 and omega_2 must be distinct positive frequencies")
    s = omega_1 + omega_2
    return 2 * zeta * omega_1 * omega_2 / s, 2 * zeta / s


def rayleigh_damping(mass: sp.spmatrix, stiffness: sp.spmatrix, alpha: float, beta: float) -> sp.csr_matrix:
    """Rayleigh damping ``C = alpha M + beta K`` (N s/m), in the storage of its arguments.

    Parameters
    ----------
    mass : scipy.sparse matrix
        Mass matrix, kg.
    stiffness : scipy.sparse matrix
        A stiffness (e.g. the tangent of the initial state), N/m, same storage and shape.
    alpha : float
        Mass coefficient, 1/s.
    beta : float
        Stiffness coefficient, s.

    Returns
    -------
    scipy.sparse.csr_matrix
        Damping matrix (its pressure rows: those of ``beta K``; only the
        displacement block is used by :func:`integrate`).
    """
    return sp.csr_matrix(alpha * mass + beta * stiffness)


def _full_uu(A: sp.spmatrix | None, problem) -> sp.csr_matrix | None:
    if A is None:
        return None
    A = sp.csr_matrix(A)
    full = full_from_upper(A) if problem.symmetric and sp.tril(A, -1).nnz == 0 else A
    return full[: problem.n_u, : problem.n_u].tocsr()


def _system_block(A_uu: sp.csr_matrix, problem) -> sp.csr_matrix:
    """An ``n_u x n_u`` matrix as an ``n_sys`` matrix in the problem's storage."""
    big = sp.block_diag([A_uu, sp.csr_matrix((problem.n_p, problem.n_p))], format="csr") if problem.n_p else A_uu
    return sp.triu(big, format="csr") if problem.symmetric else sp.csr_matrix(big)


@dataclass(frozen=True)
class AdaptiveSteps:
    """Controls of adaptive time steps (docs/dynamics.md §5.5).

    Each step's local displacement error is estimated as
    ``e = (beta - 1/6) h^2 (a1 - a0)`` (Zienkiewicz and Xie: the difference between the
    scheme's displacement and the third-order Taylor predictor of the same step). A step
    is accepted when ``max |e| <= tolerance * h / t_end`` (error per unit step: the run as
    a whole may commit about ``tolerance``), else it is repeated shorter; the next step is
    ``h * clip(safety * (tolerance h / t_end / max|e|)^(1/2), shrink, grow)``, within
    ``[min_step, max_step]`` (no growth on the step after a rejection). A step whose
    Newton iteration fails is halved.

    Attributes
    ----------
    tolerance : float
        Displacement error allowed over the run, m (max-norm over the displacement unknowns).
    min_step : float
        Smallest step, s: a step that must be shorter to meet the tolerance or to converge
        ends the run with :class:`~deafem.errors.ConvergenceError` (breakpoints closer
        together than ``min_step`` are still landed on).
    max_step : float
        Largest step, s.
    safety : float
        Safety factor of the step-size rule (< 1).
    grow : float
        Largest growth factor from one step to the next.
    shrink : float
        Smallest reduction factor after a rejected step.
    """

    tolerance: float
    min_step: float
    max_step: float
    safety: float = 0.9
    grow: float = 2.0
    shrink: float = 0.2

    def __post_init__(self):
        if not (self.tolerance > 0 and math.isfinite(self.tolerance)):
            raise ValueError(f"tolerance must be positive and finite (m), got {self.tolerance!r}")
        if not (0 < self.min_step <= self.max_step and math.isfinite(self.max_step)):
            raise ValueError("need 0 < min_step <= max_step (s, finite)")
        if not (0 < self.safety < 1 and self.grow > 1 and 0 < self.shrink < 1):
            raise ValueError("need 0 < safety < 1, grow > 1 and 0 < shrink < 1")

    def factor(self, error: float, h: float, t_end: float) -> float:
        """Step-size factor after a step of length ``h`` (s) with error estimate ``error`` (m).

        Parameters
        ----------
        error : float
            The step's error estimate, m.
        h : float
            The step's length, s.
        t_end : float
            End of the run, s.

        Returns
        -------
        float
            The factor, in ``[shrink, grow]``.
        """
        allowed = self.tolerance * h / t_end
        if error <= 0:
            return self.grow
        return min(self.grow, max(self.shrink, self.safety * math.sqrt(allowed / error)))


def error_estimate(scheme: GeneralizedAlpha, h: float, a0: np.ndarray, a1: np.ndarray) -> float:
    """Local displacement error estimate of one step, ``max |(beta - 1/6) h^2 (a1 - a0)|`` (m).

    Parameters
    ----------
    scheme : GeneralizedAlpha
        The method (its ``beta``).
    h : float
        Step length, s.
    a0, a1 : numpy.ndarray
        Accelerations at the step's start and end, m/s^2.

    Returns
    -------
    float
        The estimate, m.
    """
    if a0.size == 0:
        return 0.0
    return float(abs(scheme.beta - 1.0 / 6.0) * h * h * np.max(np.abs(a1 - a0)))


def _with_dt(L, h):
    """``L`` with the step length ``h`` (s) for the internal variables of viscous regions."""
    return dataclasses.replace(L, dt=h) if hasattr(L, "dt") else L


def integrate(
    problem,
    mass: sp.spmatrix,
    loads: Callable[[float], object],
    x0: np.ndarray,
    *,
    t_end: float,
    dt: float,
    scheme: GeneralizedAlpha = GeneralizedAlpha(),
    damping: sp.spmatrix | None = None,
    v0: np.ndarray | None = None,
    solver=None,
    rtol: float = 1e-10,
    max_iter: int = 20,
    adaptive: AdaptiveSteps | None = None,
    breakpoints=(),
    loads_before: Callable[[float], object] | None = None,
) -> Iterator[DynamicState]:
    """Integrate ``M a + C v + R(x, t) = 0`` from ``x0`` at ``t = 0`` to ``t_end``.

    Parameters
    ----------
    problem : Problem
        The discrete problem. Viscoelastic regions start from its committed internal
        variables (:attr:`~deafem.fem.problem.Problem.history`); every step evaluates them
        by backward Euler over the step (``Loads.dt = h``, at the step's end) and commits
        them once the step is accepted (docs/dynamics.md §5.6).
    mass : scipy.sparse matrix
        :func:`~deafem.fem.mass.mass_matrix` of the problem (kg).
    loads : callable
        ``loads(t)`` returns the :class:`~deafem.fem.problem.Loads` at time ``t`` (s)
        (at a breakpoint: the value just after it).
    x0 : numpy.ndarray
        Initial state (``problem.n``), m and Pa.
    t_end : float
        Final time, s.
    dt : float
        Time step, s (the last step lands on ``t_end``); with ``adaptive`` the first step.
    scheme : GeneralizedAlpha
        Method parameters (default: average acceleration).
    damping : scipy.sparse matrix, optional
        Damping matrix ``C`` (N s/m) on the linear-system unknowns.
    v0 : numpy.ndarray, optional
        Initial velocity of the displacement unknowns (m/s); default zero.
    solver : object, optional
        Linear solver (default :func:`~deafem.solve.make_solver` for the problem).
    rtol : float
        Newton tolerance: the step's residual norm relative to the largest force
        norm met so far (inertial, damping or static), or the round-off floor of
        the static solves (``ROUNDOFF`` times the stress-term scale).
    max_iter : int
        Newton iterations per step (then: :class:`~deafem.errors.ConvergenceError`,
        or with ``adaptive`` a halved step).
    adaptive : AdaptiveSteps, optional
        Adaptive steps by the local error estimate (:func:`error_estimate`); default: the
        constant step ``dt``.
    breakpoints : sequence of float
        Times (s) in ``(0, t_end)`` where the loads are not smooth (a step's onset, the
        edges of a square wave, the end of a ramp): steps end exactly on them; the step
        to a breakpoint uses ``loads_before`` there, and the next one starts from the
        acceleration of the equation of motion under ``loads`` (the load's jump).
    loads_before : callable, optional
        ``loads_before(t)``: the left limit of the loads at a breakpoint (default ``loads``).

    Yields
    ------
    DynamicState
        The initial state, then every accepted step.

    Raises
    ------
    ConvergenceError
        When a step's Newton iteration does not converge (fixed steps), or a step shorter
        than ``adaptive.min_step`` would be needed.
    """
    if not (dt > 0 and t_end > 0):
        raise ValueError("dt and t_end must be positive")
    nu = problem.n_u
    Muu = _full_uu(mass, problem)
    Cuu = _full_uu(damping, problem)
    if solver is None:
        solver = make_solver("pardiso" if problem.symmetric else "scipy", saddle_point=problem.n_p > 0)
    if loads_before is None:
        loads_before = loads
    viscous = bool(getattr(problem, "history", None))
    am, af, beta, gamma = scheme.alpha_m, scheme.alpha_f, scheme.beta, scheme.gamma
    x = np.array(x0, dtype=float)
    v = np.zeros(nu) if v0 is None else np.array(v0, dtype=float)
    t = 0.0

    def acceleration(R, v):
        """The acceleration of the equation of motion, ``M a = -(R + C v)``."""
        rhs = -(R + (Cuu @ v if Cuu is not None else 0.0))
        return spla.spsolve(Muu.tocsc(), rhs) if np.any(rhs != 0) else np.zeros(nu)

    L0 = loads(t)
    ev = problem.evaluate(x, L0, tangent=False)
    R = ev.residual[:nu].copy()
    f_damp = Cuu @ v if Cuu is not None else np.zeros(nu)
    a = acceleration(R, v)
    kinetic = 0.5 * float(v @ (Muu @ v))
    dissipated = 0.0
    yield DynamicState(0, t, x.copy(), v.copy(), a.copy(), kinetic, ev.energy, 0.0, 0, L0)
    force_ref = max(float(np.linalg.norm(R)), float(np.linalg.norm(Muu @ a)), float(np.linalg.norm(f_damp)))

    def attempt(t1, L1):
        """Newton on the step from ``t`` to ``t1``: (x1, ev1, iterations, converged, residual)."""
        nonlocal force_ref
        h = t1 - t
        cM = (1 - am) / ((1 - af) * beta * h**2)
        cC = gamma / (beta * h)
        dyn = cM * Muu + (cC * Cuu if Cuu is not None else 0 * Muu)
        dyn_sys = _system_block(sp.csr_matrix(dyn), problem)
        # predictor: the same state (a1 from the Newmark relations)
        x1 = x.copy()
        old_u = af / (1 - af) * (R + (Cuu @ v if Cuu is not None else 0.0)) + am / (1 - af) * (Muu @ a)
        norm = math.inf
        for it in range(1, max_iter + 1):
            du = x1[:nu] - x[:nu]
            a1 = (du - h * v - h**2 * (0.5 - beta) * a) / (beta * h**2)
            v1 = v + h * ((1 - gamma) * a + gamma * a1)
            ev1 = problem.evaluate(x1, L1, tangent=True)
            res = ev1.residual.copy()
            inertia = (1 - am) / (1 - af) * (Muu @ a1)
            damp = Cuu @ v1 if Cuu is not None else 0.0
            res[:nu] += inertia + damp + old_u
            norm = problem.norm(res)
            if not math.isfinite(norm):
                return x1, ev1, it, False, norm
            force_ref = max(
                force_ref,
                float(np.linalg.norm(ev1.residual[:nu])),
                float(np.linalg.norm(inertia)),
                float(np.linalg.norm(damp)) if Cuu is not None else 0.0,
            )
            if it > 1 and (norm <= rtol * force_ref or norm <= ROUNDOFF * ev1.force_scale):
                return x1, ev1, it, True, norm
            jac = dataclasses.replace(ev1, tangent=(ev1.tangent + dyn_sys).tocsr())
            solver.factorize(jac.tangent)
            dx = problem.solve_increment(jac, solver, -res)
            x1 = x1 + dx
            if it > 1 and np.linalg.norm(dx[:nu]) <= 1e-14 * max(np.linalg.norm(x1[:nu]), 1e-300):
                ev1 = problem.evaluate(x1, L1, tangent=False)
                return x1, ev1, it, True, norm
        return x1, ev1, max_iter, False, norm

    marks = sorted({float(b) for b in breakpoints if 0 < b < t_end})
    tol_t = 1e-12 * t_end if adaptive is not None else 1e-9 * dt  # fixed steps: as many as ceil(t_end/dt - 1e-9)
    step = 0
    k = 1  # fixed steps: the grid point k dt is the next step's end
    h_next = min(dt, adaptive.max_step) if adaptive is not None else dt
    rejected = 0
    while t < t_end - tol_t:
        mark = next((m for m in marks if m > t + tol_t), t_end)
        if adaptive is None:
            t1 = min(k * dt, t_end, mark)
        else:
            t1 = t + h_next
            if t1 > mark - 0.25 * h_next:  # land on the mark (stretching at most a quarter step)
                t1 = mark
        at_mark = abs(t1 - mark) <= tol_t
        if at_mark:
            t1 = mark
        h = t1 - t
        L1 = _with_dt(loads_before(t1) if at_mark and mark < t_end else loads(t1), h)
        ref_before = force_ref
        x1, ev1, it, converged, norm = attempt(t1, L1)
        if not converged:
            if adaptive is None:
                raise ConvergenceError(
                    f"time step {step + 1} (t = {t1:.6g} s) did not converge in {max_iter} iterations "
                    f"(residual {norm:.3e}, reference {force_ref:.3e})"
                )
            force_ref = ref_before
            h_next = 0.5 * h
            rejected += 1
            if h_next < adaptive.min_step:
                raise ConvergenceError(
                    f"time step at t = {t:.9g} s did not converge down to the smallest step "
                    f"{adaptive.min_step:.3g} s (residual {norm:.3e}, reference {force_ref:.3e})"
                )
            continue
        du = x1[:nu] - x[:nu]
        a1 = (du - h * v - h**2 * (0.5 - beta) * a) / (beta * h**2)
        v1 = v + h * ((1 - gamma) * a + gamma * a1)
        err = error_estimate(scheme, h, a, a1)
        if adaptive is not None:
            fac = adaptive.factor(err, h, t_end)
            if err > adaptive.tolerance * h / t_end:
                force_ref = ref_before
                rejected += 1
                h_next = fac * h
                if h_next < adaptive.min_step:
                    raise ConvergenceError(
                        f"the error tolerance {adaptive.tolerance:.3g} m needs a step below min_step "
                        f"{adaptive.min_step:.3g} s at t = {t:.9g} s (estimate {err:.3e} m over {h:.3g} s)"
                    )
                continue
            if rejected:  # no growth right after a rejection (the estimate just proved optimistic)
                fac = min(fac, 1.0)
            h_new = min(adaptive.max_step, max(adaptive.min_step, fac * h))
            # a step shortened to land on a mark keeps the controller's proposal
            h_next = max(h_new, h_next) if at_mark and h < h_next else h_new
            h_next = min(h_next, adaptive.max_step)
        if Cuu is not None:  # the damping force's work along the step, as the scheme weights it
            dissipated += float(du @ (Cuu @ ((1 - af) * v1 + af * v)))
        if viscous:
            problem.commit_history(ev1)
        x, v, a, t, R = x1, v1, a1, t1, ev1.residual[:nu].copy()
        step += 1
        if adaptive is None and not (at_mark and t1 < k * dt - tol_t):
            k += 1
        L_out = L1
        if at_mark and mark < t_end:  # restart from the equation of motion under the loads after the mark
            L_out = loads(t1)
            ev_after = problem.evaluate(x, L_out, tangent=False)
            R = ev_after.residual[:nu].copy()
            a = acceleration(R, v)
        yield DynamicState(
            step,
            t,
            x.copy(),
            v.copy(),
            a.copy(),
            0.5 * float(v @ (Muu @ v)),
            ev1.energy,
            dissipated,
            it,
            L_out,
            error=err,
            rejected=rejected,
        )
        rejected = 0
