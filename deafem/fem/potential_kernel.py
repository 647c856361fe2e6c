"""Element kernel of the coupled u-phi formulation (docs/formulation.md §3.10).

Unknowns per node: the displacement ``u`` (3 components, m) and the electric
potential ``phi`` (V), both interpolated with the same shape functions of the
:class:`~deafem.fem.space.HexSpace` (hex20 by default). The nominal field is
``E0 = -Grad0 phi`` and the energy density the electric enthalpy of the
displacement formulation,

    Psi(F, E0) = W(F) - (eps/2) J |F^-T E0|^2 ,

with ``W = W_iso + U(J)`` of the solid (finite bulk modulus) and the ideal
dielectric's term (:class:`~deafem.materials.IdealDielectric`). Derivatives at
a quadrature point:

* ``P = dPsi/dF``: the solid's stress plus the Maxwell term of the dielectric;
* ``dPsi/dE0 = -D0`` with the nominal displacement ``D0 = eps J C^-1 E0``;
* ``dP/dF``: the solid's and the dielectric's tangents;
* ``dP_iJ/dE0_K = -dD0_K/dF_iJ = eps J (H_iK g_J + e_i C^-1_JK - H_iJ g_K)``
  with ``e = F^-T E0`` (the true field) and ``g = C^-1 E0``;
* ``dD0/dE0 = eps J C^-1`` (positive definite).

Element residuals ``r_u[a, i] = int P_iJ dN_a/dX_J dV`` (N) and
``r_phi[a] = int D0 . Grad0 N_a dV`` (C); the tangent blocks are
``K_uu`` (N/m), ``K_uphi`` (N/V = C/m) and ``K_phiphi = -int eps J Grad0 N_a . C^-1 Grad0 N_b dV``
(C/V, negative definite: the enthalpy is a maximum in the potential). The
element matrix is symmetric and, where the body is mechanically stable, has as
many negative eigenvalues as potential unknowns (a saddle point).

Element-local layout: ``[u (node a, component i) -> 3 a + i, then phi (node a) -> 3 nb + a]``.

Evaluation: every contraction over (quadrature point, gradient component) is a batched
matrix product on the space's precomputed gradient layouts, as in :mod:`deafem.fem.kernel`,
over element chunks run on that module's threads. For a neo-Hookean solid with a constant
permittivity the displacement block is contracted from the half tangent ``S``
(:func:`half_tangent`, ``dP/dF = S + S^T``) and symmetrized per element; other solids use
their full tangents.

Hybrid form (``formulation="hybrid"``, docs/formulation.md §3.10.2): the
volumetric energy ``U(J)`` is replaced by the element-wise pressure of the
hybrid element of :mod:`deafem.fem.kernel` (linear ``[1, xi, eta, zeta]`` on
quadratic elements, constant on hex8), the stationary point of
``int W_iso + p (J - 1) - p^2/(2K) - (eps/2) J |F^-T E0|^2 dV``. The functional
is quadratic in the element pressure, so with a finite ``K`` the pressure is
eliminated exactly per element, ``p_e = K M^-1 g_e(u)`` with ``g_e = int q (J - 1) dV``
and ``M = int q q^T dV``: the reduced energy is
``int W_iso + Omega_el dV + K/2 g^T M^-1 g``, its displacement residual that of
the hybrid element with the pressure ``p = q . p_e`` and its tangent the hybrid
element's at fixed pressure plus ``K B^T M^-1 B`` (``B = dg/du``). The discrete
equations are those of the hybrid element at convergence (its carried pressure
then satisfies ``M p = K g``); ``K = inf`` is not supported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..materials import Material, NeoHookean
from ..materials.kinematics import det_and_inv_transpose, outer, outer_crossed
from ..materials.viscoelastic import ViscoelasticSolid
from ..threads import limit_blas_threads
from .kernel import _pool, pressure_basis, pressure_mass
from .space import HexSpace

FORMULATIONS = ("displacement", "hybrid")

CHUNK = 32  # elements per chunk: keeps the (chunk, nq, 81) tangent arrays small (evaluated on the kernel's threads)


@dataclass
class PotentialOutput:
    """What a set of elements contributes (arrays per element).

    Attributes
    ----------
    energy : float
        ``int Psi dV`` (J).
    residual : numpy.ndarray
        ``(ne, 4 nb)`` element residual ``[r_u (N), r_phi (C)]``.
    tangent : numpy.ndarray or None
        ``(ne, 4 nb, 4 nb)`` element tangent (blocks in N/m, C/m, C/V).
    """

    energy: float
    residual: np.ndarray
    tangent: np.ndarray | None


def coupling_tangent(
    F: np.ndarray, E0: np.ndarray, eps: float, J: np.ndarray | None = None, H: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nominal electric displacement and its derivatives for the ideal dielectric.

    Parameters
    ----------
    F : numpy.ndarray
        Deformation gradients, shape (3, 3, N).
    E0 : numpy.ndarray
        Nominal fields (V/m), shape (3, N).
    eps : float
        Permittivity (F/m).
    J : numpy.ndarray or None
        ``det F``, shape (N,) (computed with ``H`` if None).
    H : numpy.ndarray or None
        ``F^-T``, shape (3, 3, N).

    Returns
    -------
    D0 : numpy.ndarray
        ``eps J C^-1 E0`` (C/m^2), shape (3, N).
    dP_dE0 : numpy.ndarray
        ``dP_iJ / dE0_K`` (C/m^2 = Pa m/V), shape (3, 3, 3, N), index order (i, J, K).
    dD0_dE0 : numpy.ndarray
        ``eps J C^-1`` (F/m), shape (3, 3, N).
    """
    if J is None or H is None:
        J, H = det_and_inv_transpose(F)
    e = (H * E0[None, :]).sum(axis=1)  # true field F^-T E0
    Cinv = (H[:, :, None] * H[:, None, :]).sum(axis=0)
    g = (H * e[:, None]).sum(axis=0)  # C^-1 E0 = F^-1 e
    D0 = eps * J * g
    B = H[:, None, :] * g[None, :, None] + e[:, None, None] * Cinv[None, :, :] - H[:, :, None] * g[None, None, :]
    return D0, eps * J * B, eps * J * Cinv


def half_tangent(
    F: np.ndarray,
    J: np.ndarray,
    H: np.ndarray,
    mu: float,
    a_hh: np.ndarray,
    a_hx: np.ndarray,
    E0: np.ndarray | None,
    eps: float,
) -> np.ndarray:
    """Half tangent ``S`` of neo-Hookean + volumetric + ideal-dielectric terms, ``dP/dF = S + S^T``.

    ``S^T_iJkL = S_kLiJ`` (major transpose). The full tangent is the sum of
    ``mu J^(-2/3) [II - 2/3 (F x H + H x F) + 2/9 I1 H x H + 1/3 I1 H [x] H]`` (isochoric),
    ``a_hh H x H - a_hx H [x] H`` (volumetric) and
    ``eps J [e g x H + H x e g - e g [x] H - H [x] e g - e C^-1 e - ee/2 (H x H - H [x] H)]``
    (electric, ``e = F^-T E0``, ``g = C^-1 E0``; ``A [x] B`` is ``A_iL B_kJ``): every term is a
    pair ``X + X^T`` or major-symmetric, so ``S`` holds two outer products where the tangent
    needs ten. The tangent contraction is linear, so ``K(S + S^T) = K(S) + K(S)^T`` (element
    matrices). The reference is :mod:`deafem.materials` (``solid.tangent`` plus
    ``dielectric.tangent``); tests check ``S + S^T`` against it.

    Parameters
    ----------
    F : numpy.ndarray
        Deformation gradients, shape (3, 3, N).
    J : numpy.ndarray
        ``det F``, shape (N,).
    H : numpy.ndarray
        ``F^-T``, shape (3, 3, N).
    mu : float
        Shear modulus (Pa).
    a_hh, a_hx : numpy.ndarray
        Coefficients of ``H x H`` and (with a minus sign) of ``H [x] H`` of the volumetric term
        (Pa), shape (N,): ``U'' J^2 + U' J`` and ``U' J``, or ``p J`` and ``p J`` for a pressure ``p``.
    E0 : numpy.ndarray or None
        Nominal fields (V/m), shape (3, N); None: no electric term.
    eps : float
        Permittivity (F/m).

    Returns
    -------
    numpy.ndarray
        ``S`` in Pa, shape (3, 3, 3, 3, N), index order (i, J, k, L).
    """
    I1 = np.einsum("ij...,ij...->...", F, F)
    c = mu * J ** (-2.0 / 3.0)
    Z = (0.5 * (c * (2.0 / 9.0) * I1 + a_hh)) * H - (2.0 / 3.0) * c * F
    Zx = (0.5 * (c * (1.0 / 3.0) * I1 - a_hx)) * H
    kappa = None
    if E0 is not None and eps:
        e = (H * E0[None, :]).sum(axis=1)  # F^-T E0
        g = (H * e[:, None]).sum(axis=0)  # C^-1 E0
        ee = (e * e).sum(axis=0)
        eg = e[:, None] * g[None, :]
        kappa = eps * J
        Z += (-0.25 * kappa * ee) * H + kappa * eg
        Zx += (0.25 * kappa * ee) * H - kappa * eg
    S = outer(H, Z)
    S += outer_crossed(H, Zx)
    for i in range(3):
        for J_ in range(3):
            S[i, J_, i, J_] += 0.5 * c
    if kappa is not None:
        Cinv = (H[:, :, None] * H[:, None, :]).sum(axis=0)
        S -= (0.5 * kappa) * e[:, None, None, None] * Cinv[None, :, None, :] * e[None, None, :, None]
    return S


class PotentialKernel:
    """Evaluator of the u-phi formulation on elements ``elems`` of ``space``.

    Parameters
    ----------
    space : HexSpace
        The hexahedral space (both fields use its shape functions).
    elems : numpy.ndarray
        Element indices of the region.
    material : Material
        A solid with a finite bulk modulus (neo-Hookean or invariant-based; no
        internal variables) and, for a dielectric region, an ideal dielectric.
        A region without a dielectric contributes only to the displacement rows.
    formulation : str
        ``"displacement"`` (``W_iso + U(J)`` at every quadrature point, default)
        or ``"hybrid"`` (element-wise pressure eliminated exactly, module docstring).
    """

    def __init__(self, space: HexSpace, elems: np.ndarray, material: Material, formulation: str = "displacement"):
        solid = material.solid
        if isinstance(solid, ViscoelasticSolid):
            raise ValueError("the u-phi kernel does not carry internal variables (viscoelastic solids)")
        if not math.isfinite(solid.K):
            raise ValueError("the u-phi formulation needs a finite bulk modulus (the hybrid eliminates its pressure)")
        if formulation not in FORMULATIONS:
            raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        self.formulation = formulation
        self.hybrid = formulation == "hybrid"
        self.space = space
        self.elems = np.asarray(elems, dtype=np.int64)
        self.material = material
        self.eps = material.dielectric.eps if material.dielectric is not None else 0.0
        diel = material.dielectric
        #: neo-Hookean with a constant permittivity: the fused half tangent (:func:`half_tangent`)
        self.fused = type(solid) is NeoHookean and (diel is None or not diel.stretch_dependent)
        limit_blas_threads()
        # region-local copies of the gradient layouts (chunks are then views, not gathers)
        e = self.elems
        self.G, self.Gw, self.GT, self.GwT, self.GwTL = (
            np.ascontiguousarray(a[e]) for a in (space.G, space.Gw, space.GT, space.GwT, space.GwTL)
        )
        self.w = np.ascontiguousarray(space.w[e])  # (ne, q)
        nb = space.nb
        self.nloc = 4 * nb
        if self.hybrid:
            self.Q = pressure_basis(space)  # (nq, npe)
            self.Minv = np.linalg.inv(pressure_mass(space, self.elems))  # (ne, npe, npe), 1/m^3

    def local_dofs(self) -> np.ndarray:
        """Global indices of the element-local unknowns.

        Returns
        -------
        numpy.ndarray
            Shape (ne, 4 nb): the displacement DOFs ``3 n + i`` of the element's nodes,
            then their potential DOFs ``3 N + n`` (``N`` nodes in the space).
        """
        sp = self.space
        nodes = sp.element_nodes[self.elems]
        return np.concatenate([sp.edofs[self.elems], sp.ndof + nodes], axis=1)

    def fields(self, u: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Deformation gradient and nominal field at the quadrature points.

        Parameters
        ----------
        u : numpy.ndarray
            Full displacement vector (m), length ``3 N``.
        phi : numpy.ndarray
            Nodal potentials (V), length ``N``.

        Returns
        -------
        F : numpy.ndarray
            Shape (3, 3, ne, nq).
        E0 : numpy.ndarray
            ``-Grad0 phi`` (V/m), shape (3, ne, nq).
        """
        sp = self.space
        ne, nb = len(self.elems), sp.nb
        ue = u[sp.edofs[self.elems]].reshape(ne, nb, 3)
        F = np.einsum("eai,eqaJ->iJeq", ue, self.G)
        for i in range(3):
            F[i, i] += 1.0
        return F, -np.einsum("ea,eqaK->Keq", phi[sp.element_nodes[self.elems]], self.G)

    def evaluate(self, u: np.ndarray, phi: np.ndarray, *, tangent: bool = True) -> PotentialOutput:
        """Energy, residual and (optionally) tangent of the elements.

        Parameters
        ----------
        u : numpy.ndarray
            Full displacement vector (m), length ``3 N``.
        phi : numpy.ndarray
            Nodal potentials (V), length ``N``.
        tangent : bool
            Also compute the element tangents.

        Returns
        -------
        PotentialOutput
        """
        sp = self.space
        ne, nb = len(self.elems), sp.nb
        res = np.empty((ne, self.nloc))
        Kt = np.empty((ne, self.nloc, self.nloc)) if tangent else None
        ue_all = u[sp.edofs[self.elems]].reshape(ne, nb, 3)
        pe_all = phi[sp.element_nodes[self.elems]]
        chunks = [(c0, min(c0 + CHUNK, ne)) for c0 in range(0, ne, CHUNK)]
        work = lambda c: self._chunk(c[0], c[1], ue_all[c[0] : c[1]], pe_all[c[0] : c[1]], res, Kt)
        pool = _pool()
        parts = list(pool.map(work, chunks)) if pool is not None and len(chunks) > 1 else [work(c) for c in chunks]
        return PotentialOutput(energy=float(sum(parts)), residual=res, tangent=Kt)

    def _chunk(self, c0, c1, ue, pe, res, Kt) -> float:
        """Evaluate elements ``c0:c1`` into ``res`` and ``Kt``; return their energy (J).

        Every contraction over (quadrature point, gradient component) is a batched
        matrix product with the space's precomputed gradient layouts
        (``GwT[e, a, (q, J)]``, ``GT[e, a, (q, J)]``, ``GwTL[e, q, L, b]``).
        """
        solid = self.material.solid
        diel = self.material.dielectric
        n = c1 - c0
        nb, nq = self.space.nb, self.space.nq
        nu = 3 * nb
        G = self.G[c0:c1]  # (n, q, a, J)
        w = self.w[c0:c1]
        Fb = np.matmul(ue.transpose(0, 2, 1)[:, None], G)  # (n, q, i, J)
        Fb[..., 0, 0] += 1.0
        Fb[..., 1, 1] += 1.0
        Fb[..., 2, 2] += 1.0
        Ff = Fb.transpose(2, 3, 0, 1).reshape(3, 3, n * nq)
        E0f = -np.matmul(pe[:, None, None, :], G)[:, :, 0, :].transpose(2, 0, 1).reshape(3, n * nq)
        J, H = det_and_inv_transpose(Ff)
        if np.any(J <= 0.0):
            raise FloatingPointError("non-positive Jacobian det F at a quadrature point")
        fused = self.fused and Kt is not None
        if self.hybrid:
            psi, P, A, Kc, pv = self._hybrid_solid(c0, c1, Ff, J, H, Kt is not None and not fused, Kt is not None)
            a_hh = a_hx = pv * J
        else:
            psi = solid.energy(Ff)
            P = solid.stress(Ff)
            A = solid.tangent(Ff) if Kt is not None and not fused else None
            Kc = None
            if fused:
                pv = solid.dU(J)
                a_hh, a_hx = solid.d2U(J) * J * J + pv * J, pv * J
        if diel is not None:
            psi = psi + diel.energy(Ff, E0f)
            P = P + diel.stress(Ff, E0f, J, H)
            D0, dP_dE0, dD_dE0 = coupling_tangent(Ff, E0f, self.eps, J, H)
            if A is not None:
                A = A + diel.tangent(Ff, E0f, J, H)
        if fused:  # the half tangent S, dP/dF = S + S^T (major transpose)
            A = half_tangent(Ff, J, H, solid.mu, a_hh, a_hx, E0f if diel is not None else None, self.eps)
        energy = float(w.reshape(-1) @ psi)
        GwT = self.GwT[c0:c1]  # (n, a, q*J)
        # r_u[e, a, i] = sum_(q, J) Gw[e, q, a, J] P[i, J, e, q]
        Pb = P.reshape(3, 3, n, nq).transpose(2, 3, 1, 0).reshape(n, nq * 3, 3)
        res[c0:c1, :nu] = np.matmul(GwT, Pb).reshape(n, nu)
        if diel is None:
            res[c0:c1, nu:] = 0.0
        else:
            Db = D0.reshape(3, n, nq).transpose(1, 2, 0).reshape(n, nq * 3, 1)
            res[c0:c1, nu:] = np.matmul(GwT, Db)[:, :, 0]
        if Kt is None:
            return energy
        GT = self.GT[c0:c1]  # (n, a, q*J)
        GwTL = self.GwTL[c0:c1]  # (n, q, L, b)
        # K_uu[e, (a, i), (b, k)] = sum_(q, J, L) G[a, J] A[i, J, k, L] Gw[b, L]
        Ab = A.reshape(3, 3, 3, 3, n, nq).transpose(4, 5, 1, 0, 2, 3).reshape(n, nq, 27, 3)  # [(J, i, k), L]
        V = np.matmul(Ab, GwTL).reshape(n, nq * 3, 9 * nb)  # [(q, J), (i, k, b)]
        Kuu = np.matmul(GT, V).reshape(n, nb, 3, 3, nb).transpose(0, 1, 2, 4, 3).reshape(n, nu, nu)
        if fused:  # K(S) + K(S)^T
            Kuu = Kuu + Kuu.transpose(0, 2, 1)
        if Kc is not None:
            Kuu += Kc
        Kt[c0:c1, :nu, :nu] = Kuu
        if diel is None:
            Kt[c0:c1, :nu, nu:] = 0.0
            Kt[c0:c1, nu:, :] = 0.0
            return energy
        # K_uphi[e, (a, i), b] = -sum G[a, J] dP_iJ/dE0_K Gw[b, K]
        Bb = dP_dE0.reshape(3, 3, 3, n, nq).transpose(3, 4, 1, 0, 2).reshape(n, nq, 9, 3)  # [(J, i), K]
        V = np.matmul(Bb, GwTL).reshape(n, nq * 3, 3 * nb)  # [(q, J), (i, b)]
        Kup = -np.matmul(GT, V).reshape(n, nu, nb)
        Kt[c0:c1, :nu, nu:] = Kup
        Kt[c0:c1, nu:, :nu] = Kup.transpose(0, 2, 1)
        # K_phiphi[e, a, b] = -sum G[a, K] eps J C^-1_KL Gw[b, L]
        Cb = dD_dE0.reshape(3, 3, n, nq).transpose(2, 3, 0, 1)  # (n, q, K, L)
        V = np.matmul(Cb, GwTL).reshape(n, nq * 3, nb)
        Kt[c0:c1, nu:, nu:] = -np.matmul(GT, V)
        return energy

    def _hybrid_solid(self, c0, c1, F, J, H, tangent, condensed=None):
        """Solid part of the hybrid form on elements ``c0:c1`` (flattened quadrature points).

        Returns the energy density whose weighted sum is ``int W_iso + K/2 g^T M^-1 g``
        (the condensed volumetric energy spread over the element's points), the
        stress ``P_iso + p J F^-T`` (Pa), its tangent at fixed pressure (Pa; None unless
        ``tangent``), the condensed element matrices ``K B^T M^-1 B`` (ne, 3 nb, 3 nb) in
        N/m (None unless ``condensed``, default ``tangent``) and the pressure at the points (Pa).
        """
        condensed = tangent if condensed is None else condensed
        solid = self.material.solid
        n, nq, nb = c1 - c0, self.space.nq, self.space.nb
        w = self.w[c0:c1]
        Minv = self.Minv[c0:c1]
        g = ((J.reshape(n, nq) - 1.0) * w) @ self.Q  # (n, npe), m^3
        pe = solid.K * np.matmul(Minv, g[:, :, None])[:, :, 0]  # Pa
        pv = (pe @ self.Q.T).reshape(-1)  # pressure at the points
        vol = 0.5 * np.sum(pe * g, axis=1)  # K/2 g M^-1 g per element, J
        # the condensed energy as a density spread so that sum_q w psi adds ``vol`` per element
        psi = solid.iso_energy(F) + np.repeat(vol / w.sum(axis=1), nq)
        P = solid.iso_stress(F, J, H) + (pv * J) * H
        if not condensed:
            return psi, P, None, None, pv
        A = solid.iso_tangent(F, J, H) + (pv * J) * (outer(H, H) - outer_crossed(H, H)) if tangent else None
        JH = (J * H).reshape(3, 3, n, nq).transpose(2, 3, 1, 0)  # (n, q, J, i)
        D = np.matmul(self.Gw[c0:c1], JH).reshape(n, nq, 3 * nb)  # w J H : grad N, [(a, i)]
        B = np.matmul(self.Q.T, D)  # dg/du, (n, npe, 3 nb), m^2
        Kc = solid.K * np.matmul(B.transpose(0, 2, 1), np.matmul(Minv, B))
        return psi, P, A, Kc, pv
