"""Twist plant ``theta_tt - b theta_tyy - a theta_yy = M(y) theta`` on ``0 <= y <= L``.

Two independent spatial discretizations share one interface (a basis of
``n + 1`` functions whose function 0 carries the root value ``theta(t, 0) = s``
and whose functions 1..n vanish at the root):

* :class:`GalerkinBasis` -- the seed's scheme (66)-(69): ``psi = 1`` and
  ``phi_i = sin((2i - 1) pi y / (2L))``, integrals by Gauss-Legendre quadrature;
* :class:`FEBasis` -- Lagrange P1/P2 elements on a scikit-fem ``MeshLine``,
  mass and stiffness assembled with ``BilinearForm``.

Both use the weak form (controllers.md §5): testing with ``v`` (``v(0) = 0``)

    int v theta_tt + int v' (b theta_ty + a theta_y) - int M v theta = v(L) f(t),

where ``f = (b theta_ty + a theta_y)(t, L)`` is the tip flux. With the tip
input ``theta_y(t, L) = u`` the flux is ``f = b u' + a u`` (no derivative of
the input is needed); with the root input ``theta(t, 0) = s`` the lifting adds
``s''``, ``s'`` and ``s`` terms. The adjoint term ``p (b theta_t + a theta)`` of
the backstepping target system and of the DPO halves is included through
:class:`TwistOperator`.

Units: SI with ``y``, ``L`` in m, ``t`` in s, ``theta`` in rad, ``a`` in m^2/s^2,
``b`` in m^2/s, ``M`` in 1/s^2, ``p`` in 1/m^2, tip flux ``f`` in rad m/s^2.
The seed's normalised case is ``a = 1 m^2/s^2``, ``L = 1 m``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable, Union

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp

Coefficient = Union[float, Callable[[np.ndarray], np.ndarray]]


def as_function(c: Coefficient) -> Callable[[np.ndarray], np.ndarray]:
    """Turn a constant or a callable of ``y`` (m) into a vectorized callable."""
    if callable(c):
        return lambda y: np.broadcast_to(np.asarray(c(np.asarray(y, dtype=float)), dtype=float), np.shape(y))
    val = float(c)
    return lambda y: np.full(np.shape(y), val)


# ---------------------------------------------------------------------------
# analytic reference
# ---------------------------------------------------------------------------
def analytic_eigenvalues(a: float, b: float, M: float, L: float, p: float = 0.0, n_modes: int = 10) -> np.ndarray:
    """Roots (1/s) of (15), ``lam^2 + b(nu^2 + p) lam + a(nu^2 + p) - M = 0`` with
    ``nu_n = (2n + 1) pi / (2L)``, ``n = 0..n_modes-1``; shape ``(n_modes, 2)``.

    With ``p = 0`` these are the open-loop eigenvalues of the clamped-free
    twist beam (``theta(0) = 0``, ``theta_y(L) = 0``) with constant ``M``."""
    nu2 = ((2 * np.arange(n_modes) + 1) * np.pi / (2 * L)) ** 2
    c1 = b * (nu2 + p)
    c0 = a * (nu2 + p) - M
    disc = np.sqrt((c1**2 - 4 * c0).astype(complex))
    return np.stack([(-c1 + disc) / 2, (-c1 - disc) / 2], axis=1)


# ---------------------------------------------------------------------------
# discretizations
# ---------------------------------------------------------------------------
class TwistBasis(ABC):
    """Interface of a twist discretization: ``n + 1`` functions on ``[0, L]``.

    Function 0 equals 1 at the root; functions ``1..n`` vanish there. All
    matrices are over the full set; :class:`TwistOperator` partitions them."""

    L: float
    n: int
    name: str

    def mass(self) -> np.ndarray:
        """``int_0^L psi_i psi_j dy`` (m)."""
        return self.weighted_mass(1.0)

    @abstractmethod
    def stiffness(self) -> np.ndarray:
        """``int_0^L psi_i' psi_j' dy`` (1/m)."""

    @abstractmethod
    def weighted_mass(self, c: Coefficient) -> np.ndarray:
        """``int_0^L c(y) psi_i psi_j dy`` (m times the units of ``c``)."""

    @abstractmethod
    def load(self, c: Coefficient) -> np.ndarray:
        """``int_0^L c(y) psi_i dy`` (m times the units of ``c``); shape ``(n + 1,)``."""

    @abstractmethod
    def values(self, y) -> np.ndarray:
        """Matrix ``(len(y), n + 1)`` of ``psi_j(y_k)``."""

    @abstractmethod
    def slopes(self, y) -> np.ndarray:
        """Matrix ``(len(y), n + 1)`` of ``psi_j'(y_k)`` (1/m)."""

    def fit(self, theta0: Callable[[np.ndarray], np.ndarray], root_value: float | None = None) -> np.ndarray:
        """Coefficients (rad) of the L2 projection of ``theta0(y)`` onto the basis.

        With ``root_value`` given, coefficient 0 is fixed to it and only
        functions ``1..n`` are fitted (the usual Dirichlet projection)."""
        Mf = self.mass()
        rhs = self.load(theta0)
        if root_value is None:
            return np.linalg.solve(Mf, rhs)
        z = np.zeros(self.n + 1)
        z[0] = root_value
        z[1:] = np.linalg.solve(Mf[1:, 1:], rhs[1:] - Mf[1:, 0] * root_value)
        return z


class GalerkinBasis(TwistBasis):
    """The seed's Galerkin basis (66): ``psi = 1`` and ``phi_i = sin((2i-1) pi y/(2L))``.

    ``phi_i(0) = phi_i'(L) = 0``. Integrals use ``n_quad`` Gauss-Legendre
    points (default ``4 n + 64``), exact to round-off for these integrands."""

    def __init__(self, L: float, n: int, n_quad: int | None = None):
        self.L = float(L)
        self.n = int(n)
        self.name = f"galerkin_n{n}"
        nq = n_quad or 4 * self.n + 64
        xg, wg = np.polynomial.legendre.leggauss(nq)
        self._y = 0.5 * self.L * (xg + 1.0)
        self._w = 0.5 * self.L * wg
        self._kappa = (2 * np.arange(1, self.n + 1) - 1) * np.pi / (2 * self.L)
        self._V = self.values(self._y)
        self._D = self.slopes(self._y)

    def values(self, y) -> np.ndarray:
        """Values of ``psi = 1`` and of the sines at ``y`` (m)."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        return np.hstack([np.ones((y.size, 1)), np.sin(np.outer(y, self._kappa))])

    def slopes(self, y) -> np.ndarray:
        """Derivatives (1/m) of ``psi = 1`` and of the sines at ``y`` (m)."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        return np.hstack([np.zeros((y.size, 1)), self._kappa * np.cos(np.outer(y, self._kappa))])

    def stiffness(self) -> np.ndarray:
        """``int psi_i' psi_j'`` (1/m) by Gauss-Legendre quadrature."""
        return (self._D * self._w[:, None]).T @ self._D

    def weighted_mass(self, c: Coefficient) -> np.ndarray:
        """``int c psi_i psi_j`` (m times the units of ``c``) by quadrature."""
        cw = as_function(c)(self._y) * self._w
        return (self._V * cw[:, None]).T @ self._V

    def load(self, c: Coefficient) -> np.ndarray:
        """``int c psi_i`` (m times the units of ``c``) by quadrature."""
        return self._V.T @ (as_function(c)(self._y) * self._w)


class FEBasis(TwistBasis):
    """Lagrange finite elements (``order`` 1 or 2) on a uniform scikit-fem ``MeshLine``.

    Degrees of freedom are reordered so that the root node comes first;
    ``n = ndofs - 1``. Weighted forms use quadrature of order ``intorder``."""

    def __init__(self, L: float, n_elements: int, order: int = 2, intorder: int | None = None):
        from skfem import Basis, BilinearForm, ElementLineP1, ElementLineP2, LinearForm, MeshLine

        self._BilinearForm, self._LinearForm = BilinearForm, LinearForm
        self.L = float(L)
        elem = {1: ElementLineP1, 2: ElementLineP2}[order]()
        mesh = MeshLine(np.linspace(0.0, self.L, n_elements + 1))
        self._basis = Basis(mesh, elem, intorder=intorder or 2 * order + 6)
        locs = self._basis.doflocs[0]
        root = int(np.argmin(np.abs(locs)))
        others = np.array([i for i in range(self._basis.N) if i != root])
        self._perm = np.concatenate([[root], others[np.argsort(locs[others])]])
        self.n = self._basis.N - 1
        self.name = f"fe_p{order}_ne{n_elements}"
        self.nodes = locs[self._perm]

    def _perm2(self, A) -> np.ndarray:
        A = A.toarray() if hasattr(A, "toarray") else np.asarray(A)
        return A[np.ix_(self._perm, self._perm)]

    def stiffness(self) -> np.ndarray:
        """``int psi_i' psi_j'`` (1/m) assembled by scikit-fem."""
        form = self._BilinearForm(lambda u, v, w: u.grad[0] * v.grad[0])
        return self._perm2(form.assemble(self._basis))

    def weighted_mass(self, c: Coefficient) -> np.ndarray:
        """``int c psi_i psi_j`` (m times the units of ``c``) assembled by scikit-fem."""
        f = as_function(c)
        form = self._BilinearForm(lambda u, v, w: f(w.x[0]) * u * v)
        return self._perm2(form.assemble(self._basis))

    def load(self, c: Coefficient) -> np.ndarray:
        """``int c psi_i`` (m times the units of ``c``) assembled by scikit-fem."""
        f = as_function(c)
        form = self._LinearForm(lambda v, w: f(w.x[0]) * v)
        return np.asarray(form.assemble(self._basis))[self._perm]

    def _probe(self, y, derivative: bool) -> np.ndarray:
        from scipy.sparse import coo_matrix

        b = self._basis
        x = np.clip(np.atleast_1d(np.asarray(y, dtype=float)), 0.0, self.L)[None, :]
        cells = b.mesh.element_finder(mapping=b.mapping)(*x)
        pts = b.mapping.invF(x[:, :, np.newaxis], tind=cells)
        vals = []
        for k in range(b.Nbfun):
            field = b.elem.gbasis(b.mapping, pts, k, tind=cells)[0]
            vals.append(np.asarray(field.grad[0] if derivative else field).ravel())
        rows = np.tile(np.arange(x.shape[1]), b.Nbfun)
        cols = b.element_dofs[:, cells].ravel()
        P = coo_matrix((np.concatenate(vals), (rows, cols)), shape=(x.shape[1], b.N)).toarray()
        return P[:, self._perm]

    def values(self, y) -> np.ndarray:
        """Nodal basis values at ``y`` (m) (the scikit-fem probe matrix, root dof first)."""
        return self._probe(y, derivative=False)

    def slopes(self, y) -> np.ndarray:
        """Nodal basis derivatives (1/m) at ``y`` (m), evaluated in the element containing ``y``."""
        return self._probe(y, derivative=True)


def make_basis(kind: str, L: float, n: int, order: int = 2) -> TwistBasis:
    """``kind = "galerkin"`` (``n`` sine modes) or ``"fe"`` (``n`` elements of ``order``)."""
    if kind == "galerkin":
        return GalerkinBasis(L, n)
    if kind == "fe":
        return FEBasis(L, n, order=order)
    raise ValueError(f"unknown discretization {kind!r}; allowed: galerkin, fe")


# ---------------------------------------------------------------------------
# semi-discrete operator
# ---------------------------------------------------------------------------
@dataclass
class TwistOperator:
    """Semi-discrete form of ``theta_tt - b theta_tyy - a theta_yy - M theta + p (b theta_t + a theta)``.

    With full coefficients ``z = [s, q]`` (``s = theta(0)``) the rows that test
    with functions vanishing at the root read

        Mqq q'' + mqs s'' + Dqq q' + dqs s' + Kqq q + kqs s = e_tip f,

    ``Mf = int psi psi``, ``Df = b (S + p Mf)``, ``Kf = a (S + p Mf) - int M psi psi``.
    Functionals (row vectors on ``z``): ``lift = int theta dy`` (rad m),
    ``roll = int y theta dy`` (rad m^2), ``lift_M = int M theta`` (rad m/s^2),
    ``roll_M = int M y theta``, ``tip = theta(L)`` (rad), ``root_slope = theta_y(0)`` (rad/m).
    """

    basis: TwistBasis
    a: float
    b: float
    M: Coefficient = 0.0
    p: float = 0.0

    def __post_init__(self):
        B = self.basis
        S = B.stiffness()
        Mf = B.mass()
        MM = B.weighted_mass(self.M)
        self.Mf, self.Sf, self.MMf = Mf, S, MM
        self.Df = self.b * (S + self.p * Mf)
        self.Kf = self.a * (S + self.p * Mf) - MM
        self.n = B.n
        self.Mqq, self.mqs = Mf[1:, 1:], Mf[1:, 0]
        self.Dqq, self.dqs = self.Df[1:, 1:], self.Df[1:, 0]
        self.Kqq, self.kqs = self.Kf[1:, 1:], self.Kf[1:, 0]
        Mfun = as_function(self.M)
        self.lift = B.load(1.0)
        self.roll = B.load(lambda y: y)
        self.lift_M = B.load(Mfun)
        self.roll_M = B.load(lambda y: Mfun(y) * y)
        self.tip = B.values([B.L])[0]
        self.root_slope = B.slopes([0.0])[0]
        self.e_tip = self.tip[1:]
        self.Mqq_lu = sla.lu_factor(self.Mqq)
        # pre-multiplied blocks: accel() is then a few small matrix products
        Minv = np.linalg.inv(self.Mqq)
        self._MD, self._MK = Minv @ self.Dqq, Minv @ self.Kqq
        self._Mm, self._Md, self._Mk, self._Me = Minv @ self.mqs, Minv @ self.dqs, Minv @ self.kqs, Minv @ self.e_tip

    @property
    def L(self) -> float:
        """Span (m)."""
        return self.basis.L

    def accel(self, q, v, s=0.0, sd=0.0, sdd=0.0, f=0.0):
        """``q''`` (rad/s^2) from the plant rows; columns of ``q``, ``v`` are independent states."""
        acc = -(self._MD @ v + self._MK @ q)
        for vec, c, sign in ((self._Mm, sdd, -1.0), (self._Md, sd, -1.0), (self._Mk, s, -1.0), (self._Me, f, 1.0)):
            c = np.asarray(c, dtype=float)
            if np.any(c):  # skip the inputs that are identically zero
                acc += sign * (np.multiply.outer(vec, c) if c.ndim else (vec[:, None] if acc.ndim == 2 else vec) * c)
        return acc

    def open_loop_matrix(self) -> np.ndarray:
        """First-order matrix (1/s) of ``x = [q, q']`` with homogeneous inputs (``s = 0``, ``f = 0``)."""
        n = self.n
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = -sla.lu_solve(self.Mqq_lu, self.Kqq)
        J[n:, n:] = -sla.lu_solve(self.Mqq_lu, self.Dqq)
        return J

    def eigenvalues(self) -> np.ndarray:
        """Open-loop eigenvalues (1/s), sorted by decreasing real part."""
        lam = np.linalg.eigvals(self.open_loop_matrix())
        return lam[np.argsort(-lam.real)]


def full_coefficients(s, q) -> np.ndarray:
    """Stack root value(s) ``s`` and homogeneous coefficients ``q`` into ``z = [s, q]``."""
    q = np.asarray(q, dtype=float)
    s = np.broadcast_to(np.asarray(s, dtype=float), q.shape[1:])
    return np.concatenate([s[None, ...], q], axis=0)


# ---------------------------------------------------------------------------
# generic linear / nonlinear closed loops
# ---------------------------------------------------------------------------
def extract_linear(rhs: Callable[[float, np.ndarray], np.ndarray], n_state: int, t: float = 0.0):
    """Matrix ``J`` and offset ``g(t)`` of an affine right-hand side ``rhs(t, x) = J x + g(t)``.

    ``rhs`` must accept a matrix of column states; one call evaluates the
    ``n_state + 1`` columns ``[0, e_1, ..., e_n]`` (exact for affine maps)."""
    X = np.hstack([np.zeros((n_state, 1)), np.eye(n_state)])
    F = rhs(t, X)
    g = F[:, 0]
    return F[:, 1:] - g[:, None], g


def fd_jacobian(rhs, t: float, x, rel: float = 1e-7) -> np.ndarray:
    """Forward-difference Jacobian of a vectorized ``rhs`` at ``x`` (one call with ``n + 1`` columns).

    Exact up to rounding on the parts of ``rhs`` that are affine in ``x``."""
    x = np.asarray(x, dtype=float)
    h = rel * np.maximum(1.0, np.abs(x))
    X = np.tile(x[:, None], (1, x.size + 1))
    X[np.arange(x.size), np.arange(1, x.size + 1)] += h
    F = rhs(t, X)
    return (F[:, 1:] - F[:, :1]) / h[None, :]


def integrate(rhs, x0, t_eval, jac=None, method: str = "Radau", rtol: float = 1e-8, atol: float = 1e-11,
              max_step: float = np.inf):
    """Integrate ``x' = rhs(t, x)`` with a stiff scipy integrator; returns ``X`` of shape ``(len(t_eval), n)``.

    ``rhs`` receives a column state ``x[:, None]`` (vectorized form) and must
    return an array of the same shape. ``jac`` is a constant matrix or a callable."""
    t_eval = np.asarray(t_eval, dtype=float)

    def f(t, x):
        return rhs(t, x[:, None])[:, 0]

    sol = solve_ivp(f, (t_eval[0], t_eval[-1]), np.asarray(x0, dtype=float), method=method, t_eval=t_eval,
                    jac=jac, rtol=rtol, atol=atol, max_step=max_step)
    if sol.status != 0:
        raise RuntimeError(f"time integration failed: {sol.message}")
    return sol.y.T


def propagate_exact(J: np.ndarray, x0, t_eval) -> np.ndarray:
    """Exact solution ``x(t) = expm(J t) x0`` on a uniform ``t_eval`` (one ``expm`` of the step)."""
    t_eval = np.asarray(t_eval, dtype=float)
    dt = np.diff(t_eval)
    if dt.size and not np.allclose(dt, dt[0], rtol=1e-9, atol=0.0):
        raise ValueError("propagate_exact needs uniformly spaced times")
    Phi = sla.expm(J * (dt[0] if dt.size else 0.0))
    out = np.empty((t_eval.size, len(x0)))
    x = np.asarray(x0, dtype=float)
    for k in range(t_eval.size):
        out[k] = x
        x = Phi @ x
    return out


def propagate_affine(J: np.ndarray, g, x0, t_eval) -> np.ndarray:
    """Exact solution of ``x' = J x + g`` (constant ``g``) on a uniform ``t_eval``,
    from the matrix exponential of the augmented matrix ``[[J, g], [0, 0]]``."""
    n = J.shape[0]
    Aug = np.zeros((n + 1, n + 1))
    Aug[:n, :n], Aug[:n, n] = J, g
    x0a = np.concatenate([np.asarray(x0, dtype=float), [1.0]])
    return propagate_exact(Aug, x0a, t_eval)[:, :n]


def simulate_linear(rhs, n_state: int, x0, t_eval, time_invariant: bool) -> np.ndarray:
    """Simulate an affine loop ``x' = J x + g(t)``: exactly when ``g`` is constant and the
    grid uniform, otherwise by Radau with the exact Jacobian ``J``."""
    t_eval = np.asarray(t_eval, dtype=float)
    J, g = extract_linear(rhs, n_state, t=float(t_eval[0]))
    dt = np.diff(t_eval)
    if time_invariant and dt.size and np.allclose(dt, dt[0], rtol=1e-9, atol=0.0):
        return propagate_affine(J, g, x0, t_eval)
    return integrate(rhs, x0, t_eval, jac=J)


def spectral_abscissa(J: np.ndarray) -> float:
    """Largest real part (1/s) of the eigenvalues of ``J``."""
    return float(np.max(np.linalg.eigvals(J).real))


# ---------------------------------------------------------------------------
# open-loop simulation with prescribed inputs
# ---------------------------------------------------------------------------
class OpenLoop:
    """The twist plant with a prescribed input: ``input = "tip"`` (flux ``f(t) = b u' + a u``
    in rad m/s^2) or ``"root"`` (``s(t), s'(t), s''(t)`` in rad, rad/s, rad/s^2).

    ``signal(t)`` returns ``f`` for the tip, or the tuple ``(s, s', s'')`` for the root.
    State ``x = [q, q']``."""

    def __init__(self, op: TwistOperator, input: str, signal: Callable[[float], object]):
        if input not in ("tip", "root"):
            raise ValueError("input must be 'tip' or 'root'")
        self.op, self.input, self.signal = op, input, signal
        self.n_state = 2 * op.n

    def root_value(self, t, X):
        """Root twist ``theta(t, 0)`` (rad) for the column states ``X``."""
        if self.input == "tip":
            return np.zeros(X.shape[1])
        return np.full(X.shape[1], self.signal(t)[0])

    def rhs(self, t, X):
        """``x'`` for column states ``X`` at time ``t`` (s)."""
        n = self.op.n
        q, v = X[:n], X[n:]
        if self.input == "tip":
            acc = self.op.accel(q, v, f=np.full(X.shape[1], self.signal(t)))
        else:
            s, sd, sdd = (np.full(X.shape[1], c) for c in self.signal(t))
            acc = self.op.accel(q, v, s, sd, sdd)
        return np.vstack([v, acc])

    def simulate(self, t_eval, x0=None):
        """States ``(len(t_eval), 2n)`` from ``x0`` (default zero) with Radau and the exact Jacobian."""
        J, _ = extract_linear(self.rhs, self.n_state)
        x0 = np.zeros(self.n_state) if x0 is None else x0
        return integrate(self.rhs, x0, t_eval, jac=J)

    def full(self, t_eval, X) -> np.ndarray:
        """Full coefficients ``z`` (rows = times) of simulated states ``X``."""
        n = self.op.n
        s = np.array([self.root_value(t, X[k][:, None])[0] for k, t in enumerate(t_eval)])
        return np.column_stack([s, X[:, :n]])


# ---------------------------------------------------------------------------
# reference signals
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Reference:
    """A reference ``H(t)`` with its first three time derivatives.

    ``kind``: ``"constant"`` (``H = amplitude``), ``"step"`` (the smooth step
    ``amplitude (1 - (1 + x + x^2/2) e^{-x})``, ``x = t / tau``, whose value and
    first two derivatives vanish at ``t = 0``) or ``"sine"``
    (``amplitude sin(omega t)``). Units: those of the output (rad m for the
    lift, rad m^2 for the rolling moment); ``tau`` in s, ``omega`` in rad/s."""

    kind: str = "constant"
    amplitude: float = 0.0
    tau: float = 1.0
    omega: float = 1.0

    def __post_init__(self):
        if self.kind not in ("constant", "step", "sine"):
            raise ValueError(f"unknown reference kind {self.kind!r}; allowed: constant, step, sine")

    def derivs(self, t: float) -> tuple[float, float, float, float]:
        """``(H, H', H'', H''')`` at time ``t`` (s)."""
        A = self.amplitude
        if self.kind == "constant":
            return A, 0.0, 0.0, 0.0
        if self.kind == "sine":
            w = self.omega
            return A * np.sin(w * t), A * w * np.cos(w * t), -A * w**2 * np.sin(w * t), -A * w**3 * np.cos(w * t)
        x, tau = t / self.tau, self.tau
        ex = np.exp(-x)
        return (A * (1.0 - (1.0 + x + 0.5 * x * x) * ex), A * 0.5 * x * x * ex / tau,
                A * (x - 0.5 * x * x) * ex / tau**2, A * (1.0 - 2.0 * x + 0.5 * x * x) * ex / tau**3)
