"""Vectorized element kernels: energy, residual and tangent of a region.

One call evaluates a set of elements that share a material, formulation and
field channel. Everything is array arithmetic over (element, quadrature
point); the tangent contraction ``K_e = sum_q G^T A G w`` runs as two batched
matrix products (BLAS), processed in element chunks that fit in cache.

Formulations (docs/formulation.md §3.1):

* ``displacement``: ``W_iso + U(J)`` at every quadrature point.
* ``hybrid`` (mixed u-p with an element-wise discontinuous pressure, linear
  ``[1, xi, eta, zeta]`` on quadratic elements, constant on hex8), the
  stationary point of ``int W_iso + p (J - 1) - p^2/(2K) + Omega_el``. The
  pressure coefficients are state variables carried from iteration to
  iteration (as in ABAQUS hybrid bricks), not re-evaluated from ``J(u)``:
  Newton then converges independently of ``K/mu``. With a finite bulk
  modulus they are condensed element by element at the linearized level
  (``local``), so the global matrix stays displacement-only and symmetric;
  with ``K = inf`` (or on request, ``global``) they are global unknowns and
  the matrix is a symmetric saddle point.

Units: displacements m, stresses Pa, element residuals N, tangents N/m,
energies J.
"""

from __future__ import annotations

import importlib.util
import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..materials import Material, NeoHookean
from ..materials.kinematics import det_and_inv_transpose, outer, outer_crossed
from ..materials.viscoelastic import ViscoelasticSolid
from ..threads import limit_blas_threads
from .space import HexSpace

#: element kernels: the NumPy batched products, or the compiled loop of the fused material
KERNELS = ("numpy", "numba")


def default_kernel() -> str:
    """The element kernel used when none is named: ``"numba"`` when numba imports, else ``"numpy"``.

    Returns
    -------
    str
        ``"numba"`` or ``"numpy"``.
    """
    return "numba" if importlib.util.find_spec("numba") is not None else "numpy"


CHUNK = 48  # elements per chunk: keeps the (chunk, nq, 81) tangent in cache


def _default_threads() -> int:
    """Kernel threads: ``DEAFEM_THREADS`` or ``OMP_NUM_THREADS`` if set (Dask
    workers set the latter to 1), else the CPUs this process may use, at most 2."""
    for var in ("DEAFEM_THREADS", "OMP_NUM_THREADS"):
        v = os.environ.get(var)
        if v and v.isdigit() and int(v) > 0:
            return int(v)
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    return max(1, min(2, n))


#: threads evaluating element chunks concurrently (numpy releases the GIL in the
#: heavy operations); OpenBLAS itself runs single-threaded (see deafem/__init__.py)
THREADS = _default_threads()
_POOL: ThreadPoolExecutor | None = None


def _pool() -> ThreadPoolExecutor | None:
    global _POOL
    if THREADS <= 1:
        return None
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=THREADS, thread_name_prefix="deafem-kernel")
    return _POOL


@dataclass
class RegionOutput:
    """What one region contributes; arrays are per element of the region.

    Attributes
    ----------
    energy : float
        Stored energy of the region at the current state, J (for ``local``
        pressure the reduced functional with the pressure eliminated).
    residual : numpy.ndarray, shape (ne, nloc)
        Element internal-force vectors at the current field, N, element-local
        DOF order (node, component).
    residual_field : numpy.ndarray, shape (ne, nloc)
        Derivative of ``residual`` with respect to the field load
        ``s = E0^2``, N/(V/m)^2 (zero for passive regions).
    tangent : numpy.ndarray or None, shape (ne, nb, 3, 3, nb)
        Element tangents ``d residual / d u`` in the layout (element, node a,
        component i, component k, node b), N/m; None if not requested.
    energy_field : float, optional
        ``d energy / d s``, J/(V/m)^2.
    roundoff : numpy.ndarray or None, shape (ne, nb)
        Magnitude of the stress terms whose sum forms each nodal residual, N
        (it bounds the residual's round-off).
    Bp : numpy.ndarray or None, shape (ne, npe, nloc)
        Hybrid only: ``dg/du``, the derivative of the element volume
        constraints, m^2.
    g : numpy.ndarray or None, shape (ne, npe)
        Hybrid only: ``int q (J - 1) dV`` per pressure mode, m^3.
    history : numpy.ndarray or None, shape (ne, nq, nbranch, 3, 3)
        Materials with internal variables only: the updated internal variables
        (``Cv^-1`` per viscous branch, dimensionless) at the end of the step.
    """

    energy: float
    residual: np.ndarray  # (ne, nloc) internal force at the current field, N
    residual_field: np.ndarray  # (ne, nloc) d residual / d s (s = field^2), N/(V/m)^2
    tangent: np.ndarray | None  # (ne, nloc, nloc) N/m
    energy_field: float = 0.0  # d energy / d s, J/(V/m)^2
    roundoff: np.ndarray | None = None  # (ne, nb) magnitude of the summed stress terms per node, N
    # hybrid only
    Bp: np.ndarray | None = None  # (ne, npe, nloc): d g / d u
    g: np.ndarray | None = None  # (ne, npe): int q (J - 1), m^3
    # materials with internal variables only
    history: np.ndarray | None = None  # (ne, nq, nbranch, 3, 3): updated internal variables


def pressure_dofs_per_element(space: HexSpace) -> int:
    """Number of pressure coefficients per element (4 on quadratic, 1 on hex8).

    Parameters
    ----------
    space : HexSpace
        The displacement space.

    Returns
    -------
    int
        ``npe``: 1 for hex8 (constant pressure), 4 otherwise (linear pressure).
    """
    return 1 if space.element == "hex8" else 4


def pressure_basis(space: HexSpace) -> np.ndarray:
    """Pressure basis at the quadrature points, shape (nq, npe)."""
    Q = space.pressure_basis()
    return Q[:, : pressure_dofs_per_element(space)]


def pressure_mass(space: HexSpace, elems: np.ndarray) -> np.ndarray:
    """Element pressure mass matrices ``M = int q q^T dV``, shape (ne, npe, npe), m^3."""
    Q = pressure_basis(space)
    return np.einsum("eq,qa,qb->eab", space.w[elems], Q, Q)


class RegionKernel:
    """Evaluator for one region (elements ``elems`` of ``space``).

    ``direction`` is the reference unit normal N of the active layers; the
    nominal field is ``E0 = sqrt(s) N`` with the load parameter ``s`` (V/m)^2
    supplied per call (0 for passive regions).

    Parameters
    ----------
    space : HexSpace
        The displacement space.
    elems : numpy.ndarray of int, shape (ne,)
        Indices of the region's elements in ``space``.
    material : Material
        Solid (with bulk modulus ``K``, Pa) and, for an active region, its
        dielectric.
    formulation : str, optional
        ``"hybrid"`` (mixed u-p, default) or ``"displacement"`` (needs a finite
        ``K``).
    direction : sequence of 3 floats, optional
        Reference unit normal ``N`` of the active layers (the nominal field's
        direction); default ``(0, 0, 1)``.
    pressure : str, optional
        Hybrid only: ``"local"`` (condensed per element; needs a finite ``K``),
        ``"global"`` (pressure coefficients are unknowns of a saddle-point
        system) or ``"auto"`` (default: local if ``K`` is finite, else global).
    kernel : str or None, optional
        ``"numpy"`` or ``"numba"`` (None, default: :func:`default_kernel`): the compiled loop of
        :mod:`deafem.fem.kernel_numba` for a neo-Hookean solid with no or a
        constant-permittivity dielectric (other materials keep the NumPy path;
        :attr:`compiled` says which one a region takes).

    Raises
    ------
    ValueError
        For an unknown formulation, pressure mode or kernel, or an infinite ``K``
        with the displacement formulation or local pressure.
    ImportError
        For ``kernel="numba"`` without numba installed.
    """

    def __init__(
        self,
        space: HexSpace,
        elems: np.ndarray,
        material: Material,
        *,
        formulation: str = "hybrid",
        direction=(0.0, 0.0, 1.0),
        pressure: str = "auto",
        kernel: str | None = None,
    ):
        if formulation not in ("hybrid", "displacement"):
            raise ValueError(f"formulation must be 'hybrid' or 'displacement', got {formulation!r}")
        self.space = space
        self.elems = np.asarray(elems, dtype=np.int64)
        self.material = material
        self.formulation = formulation
        self.direction = np.asarray(direction, dtype=float)
        K = material.solid.K
        if formulation == "displacement" and not math.isfinite(K):
            raise ValueError("the displacement formulation needs a finite bulk modulus; use 'hybrid' for K = inf")
        if pressure not in ("auto", "local", "global"):
            raise ValueError(f"pressure must be auto, local or global, got {pressure!r}")
        if pressure == "local" and not math.isfinite(K):
            raise ValueError("a pressure condensed element by element needs a finite bulk modulus")
        limit_blas_threads()
        hybrid = formulation == "hybrid"
        #: pressure coefficients are global unknowns of the linear system (saddle point)
        self.mixed = hybrid and (pressure == "global" or (pressure == "auto" and not math.isfinite(K)))
        #: pressure coefficients are condensed per element at the linearized level
        self.local = hybrid and not self.mixed
        if hybrid:
            self.Q = pressure_basis(space)
            self.M = pressure_mass(space, self.elems)
            self.Minv = np.linalg.inv(self.M)
        self.active = material.dielectric is not None
        #: the dielectric gives its own stress and tangent (a stretch-dependent permittivity);
        #: a constant one stays in the fused formula
        self.generic_dielectric = self.active and material.dielectric.stretch_dependent
        #: the solid carries internal variables per quadrature point (viscoelastic branches)
        self.viscous = isinstance(material.solid, ViscoelasticSolid)
        kernel = default_kernel() if kernel is None else kernel
        if kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {KERNELS}, got {kernel!r}")
        #: the kernel asked for (``"numpy"`` or ``"numba"``)
        self.kernel_name = kernel
        #: the region runs the compiled fused loop (``kernel="numba"`` and a fused material)
        self.compiled = (
            kernel == "numba"
            and isinstance(material.solid, NeoHookean)
            and not self.viscous
            and not self.generic_dielectric
        )
        if self.compiled:  # numba imported, and the loop compiled or loaded from its cache, here only
            from .kernel_numba import compile_kernel

            compile_kernel()
        nb = space.nb
        self.nloc = 3 * nb
        # region-local copies of the gradient layouts: chunks are then views, not gathers
        e = self.elems
        self.G, self.Gw, self.GT, self.GwT, self.GwTL = (
            np.ascontiguousarray(a[e]) for a in (space.G, space.Gw, space.GT, space.GwT, space.GwTL)
        )
        self.w = np.ascontiguousarray(space.w[e])
        self.gnorm = np.sqrt(np.einsum("eqaj,eqaj->eqa", self.Gw, self.Gw))  # |w grad N_a| (m^2)

    # ------------------------------------------------------------------
    def initial_history(self) -> np.ndarray | None:
        """Internal variables of the virgin region, shape (ne, nq, nbranch, 3, 3)
        (``Cv^-1 = I``), or None for a solid without internal variables.

        Returns
        -------
        numpy.ndarray or None, shape (ne, nq, nbranch, 3, 3)
            Identity tensors (dimensionless) for a viscoelastic solid, else None.
        """
        if not self.viscous:
            return None
        h = np.zeros((len(self.elems), self.space.nq, self.material.solid.n_branches, 3, 3))
        for i in range(3):
            h[..., i, i] = 1.0
        return h

    def evaluate(
        self,
        u: np.ndarray,
        s: float = 0.0,
        p: np.ndarray | None = None,
        *,
        tangent: bool = True,
        history: np.ndarray | None = None,
        dt: float = 0.0,
    ) -> RegionOutput:
        """Energy, residual (and tangent) of the region at displacement ``u``
        (full vector, m), field load ``s = E0^2`` ((V/m)^2) and, for the
        hybrid form, the carried element pressure coefficients ``p`` (ne, npe) in Pa.

        A viscoelastic solid also takes its committed internal variables
        ``history`` (ne, nq, nbranch, 3, 3; None: virgin) and the time step ``dt``
        (s) since they were committed: stress and tangent are the algorithmic
        ones of the step, and the output carries the updated internal variables.

        For ``local`` pressure the tangent returned is the condensed one,
        ``K_uu + K B^T M^-1 B``; the energy is the reduced functional with the
        pressure eliminated exactly, ``int W_iso + K/2 g M^-1 g + Omega_el``.

        The tangent is returned in the local layout (element, node a,
        component i, component k, node b), shape (ne, nb, 3, 3, nb): the
        layout the batched products produce without a transpose; the sparse
        pattern is built for it (see :meth:`local_index`).

        Parameters
        ----------
        u : numpy.ndarray, shape (ndof,)
            Full nodal displacement vector, m.
        s : float, optional
            Field load ``E0^2``, (V/m)^2; default 0 (ignored on passive regions).
        p : numpy.ndarray or None, shape (ne, npe)
            Hybrid only: the carried element pressure coefficients, Pa.
        tangent : bool, optional
            Also compute the element tangents (default True).
        history : numpy.ndarray or None, shape (ne, nq, nbranch, 3, 3)
            Viscoelastic solids only: committed internal variables (None:
            virgin, :meth:`initial_history`).
        dt : float, optional
            Time since ``history`` was committed, s; default 0.

        Returns
        -------
        RegionOutput
            Energy (J), element residuals (N), their field derivative
            (N/(V/m)^2), tangents (N/m), the hybrid constraint data and the
            updated internal variables.

        Raises
        ------
        FloatingPointError
            If ``det F <= 0`` at a quadrature point.
        """
        if self.compiled:
            return self._evaluate_compiled(u, s, p, tangent)
        sp = self.space
        ne = len(self.elems)
        nb, nloc = sp.nb, self.nloc
        hybrid = self.formulation == "hybrid"
        npe = self.Q.shape[1] if hybrid else 0
        out = {
            "res": np.empty((ne, nloc)),
            "res_f": np.zeros((ne, nloc)),
            "rnd": np.empty((ne, nb)),
            "Kt": np.empty((ne, nb, 3, 3, nb)) if tangent else None,
            "Bp": np.empty((ne, npe, nloc)) if hybrid else None,
            "gv": np.empty((ne, npe)) if hybrid else None,
        }
        if self.viscous:
            out["hist_in"] = self.initial_history() if history is None else history
            out["hist"] = np.empty_like(out["hist_in"])
            out["dt"] = dt
        ue_all = u[sp.edofs[self.elems]].reshape(ne, nb, 3)
        chunks = [(c0, min(c0 + CHUNK, ne)) for c0 in range(0, ne, CHUNK)]
        work = lambda c: self._chunk(c[0], c[1], ue_all, s, p, tangent, out)
        pool = _pool()
        parts = list(pool.map(work, chunks)) if pool is not None and len(chunks) > 1 else [work(c) for c in chunks]
        energy = sum(e for e, _ in parts)
        energy_f = sum(f for _, f in parts)
        res, res_f, rnd, Kt, Bp, gv = (out[k] for k in ("res", "res_f", "rnd", "Kt", "Bp", "gv"))
        return RegionOutput(
            energy=energy,
            residual=res,
            residual_field=res_f,
            tangent=Kt,
            roundoff=rnd,
            energy_field=energy_f,
            Bp=Bp,
            g=gv,
            history=out.get("hist"),
        )

    def _evaluate_compiled(self, u, s, p, tangent) -> RegionOutput:
        """:meth:`evaluate` by the compiled loop of :mod:`deafem.fem.kernel_numba`."""
        from .kernel_numba import fused_region

        sp = self.space
        ne = len(self.elems)
        ue = u[sp.edofs[self.elems]].reshape(ne, sp.nb, 3)
        solid = self.material.solid
        hybrid = self.formulation == "hybrid"
        out = fused_region(
            ue,
            self.G,
            self.w,
            self.gnorm,
            mu=solid.mu,
            K=solid.K,
            mode=0 if not hybrid else (1 if self.local else 2),
            eps=self.material.dielectric.eps if self.active else 0.0,
            direction=self.direction,
            s=s if self.active else 0.0,
            tangent=tangent,
            Q=self.Q if hybrid else None,
            p=p if hybrid else None,
            Minv=self.Minv if hybrid else None,
            M=self.M if hybrid else None,
            pool=_pool(),
        )
        return RegionOutput(
            energy=out["energy"],
            residual=out["res"],
            residual_field=out["res_f"],
            tangent=out["Kt"],
            roundoff=out["rnd"],
            energy_field=out["energy_field"],
            Bp=out["Bp"],
            g=out["gv"],
        )

    def _chunk(self, c0: int, c1: int, ue_all, s, p, tangent, out) -> tuple[float, float]:
        """Evaluate elements ``c0:c1`` of the region into the arrays of ``out``;
        return their (energy, d energy / d s)."""
        sp = self.space
        nb, nq, nloc = sp.nb, sp.nq, self.nloc
        hybrid = self.formulation == "hybrid"
        npe = self.Q.shape[1] if hybrid else 0
        res, res_f, rnd, Kt, Bp, gv = (out[k] for k in ("res", "res_f", "rnd", "Kt", "Bp", "gv"))
        solid = self.material.solid
        diel = self.material.dielectric
        energy = 0.0
        energy_f = 0.0
        n = c1 - c0
        G = self.G[c0:c1]  # (n, q, a, J)
        Gw = self.Gw[c0:c1]
        w = self.w[c0:c1]  # (n, q)
        Fb = np.matmul(ue_all[c0:c1].transpose(0, 2, 1)[:, None], G)  # (n, q, i, J)
        Fb[..., 0, 0] += 1.0
        Fb[..., 1, 1] += 1.0
        Fb[..., 2, 2] += 1.0
        F = Fb.transpose(2, 3, 0, 1).reshape(3, 3, n * nq)
        J, H = det_and_inv_transpose(F)
        if np.any(J <= 0.0):
            raise FloatingPointError("non-positive Jacobian det F at a quadrature point")
        wf = w.reshape(-1)
        fused = isinstance(solid, NeoHookean)  # the fused fast path; other solids give their own W, P, A
        if fused:
            energy += float(wf @ solid.iso_energy(F))
        elif self.viscous:  # algorithmic response of the step and the updated internal variables
            h = out["hist_in"][c0:c1]
            nbr = h.shape[2]
            h = h.reshape(n * nq, nbr, 3, 3).transpose(1, 2, 3, 0)
            W_iso, P_iso, A_iso, h_new = solid.iso_stress_tangent(F, J, H, tangent, history=h, dt=out["dt"])
            out["hist"][c0:c1] = h_new.transpose(3, 0, 1, 2).reshape(n, nq, nbr, 3, 3)
            energy += float(wf @ W_iso)
        else:
            W_iso, P_iso, A_iso = solid.iso_stress_tangent(F, J, H, tangent)
            energy += float(wf @ W_iso)
        # volumetric part: pressure-like scalar pv and its tangent coefficients
        if self.formulation == "displacement":
            pv = solid.dU(J)
            energy += float(wf @ solid.U(J))
            a_hh = solid.d2U(J) * J * J + pv * J
        else:
            Q = self.Q
            pe = p[c0:c1]
            g = np.einsum("eq,qa->ea", (J - 1.0).reshape(n, nq) * w, Q)
            gv[c0:c1] = g
            if self.local:  # reduced functional: pressure eliminated exactly
                energy += 0.5 * solid.K * float(np.sum(g * np.einsum("eab,eb->ea", self.Minv[c0:c1], g)))
            else:  # saddle functional
                energy += float(np.sum(g * pe))
                if math.isfinite(solid.K):
                    Mp = np.einsum("eab,eb->ea", self.M[c0:c1], pe)
                    energy -= 0.5 * float(np.sum(Mp * pe)) / solid.K
            pv = (pe @ Q.T).reshape(-1)
            a_hh = pv * J
        a_hx = pv * J
        P, A, Pf, ef = _stress_tangent(
            F,
            J,
            H,
            solid.mu if fused else 0.0,
            pv,
            a_hh,
            a_hx,
            diel.eps if self.active and not self.generic_dielectric else 0.0,
            self.direction,
            s,
            tangent,
        )
        if self.generic_dielectric:  # per unit field load s: the enthalpy is linear in s
            ef, Pf, Af = diel.energy_stress_tangent(F, self.direction, J, H, tangent and bool(s))
            if s:
                P = P + s * Pf
                if tangent:
                    A += (0.5 * s) * Af  # symmetric: half of it in S (dP/dF = S + S^T)
        if not fused:  # volumetric and electric terms above, the solid's isochoric part here
            P = P + P_iso
            if tangent:
                A += 0.5 * A_iso  # the kernel works with S, dP/dF = S + S^T, and A_iso is symmetric
        energy_f += float(wf @ ef) if ef is not None else 0.0
        # residual: r[e, a, i] = sum_q,J Gw[e,q,a,J] P[e,q,i,J]
        Pb = P.reshape(3, 3, n, nq).transpose(2, 3, 1, 0)  # (n, q, J, i)
        GwT = self.GwT[c0:c1]  # (n, a, q*J)
        res[c0:c1] = np.matmul(GwT, Pb.reshape(n, nq * 3, 3)).reshape(n, nloc)
        # size of the terms whose cancellation forms P (their round-off bounds the residual's)
        I1 = np.einsum("ij...,ij...->...", F, F)
        nF, nH = np.sqrt(I1), np.sqrt(np.einsum("ij...,ij...->...", H, H))
        mag = solid.mu * J ** (-2.0 / 3.0) * (nF + I1 / 3.0 * nH) + np.abs(pv * J) * nH
        if self.active and s:
            mag = mag + s * np.sqrt(np.einsum("ij...,ij...->...", Pf, Pf))
        rnd[c0:c1] = np.einsum("eqa,eq->ea", self.gnorm[c0:c1], mag.reshape(n, nq))
        if Pf is not None:
            Pfb = Pf.reshape(3, 3, n, nq).transpose(2, 3, 1, 0)
            res_f[c0:c1] = np.matmul(GwT, Pfb.reshape(n, nq * 3, 3)).reshape(n, nloc)
        if hybrid:
            # D[e,q,a,i] = sum_J Gw[e,q,a,J] (J H)[e,q,i,J];  B = sum_q Q[q,:] D
            JH = (J * H).reshape(3, 3, n, nq).transpose(2, 3, 1, 0)  # (n, q, J, i)
            D = np.matmul(Gw, JH).reshape(n, nq, nloc)  # (n, q, a*3+i)
            B = np.einsum("qa,eqx->eax", self.Q, D)
            Bp[c0:c1] = B
        if tangent:
            # V[e,q,(J,i,k),b] = sum_L S[i,J,k,L] Gw[e,q,b,L];  K[e,a,(i,k,b)] = sum_(q,J) G[e,q,a,J] V
            Ab = A.reshape(3, 3, 3, 3, n, nq).transpose(4, 5, 1, 0, 2, 3).reshape(n, nq, 27, 3)
            V = np.matmul(Ab, self.GwTL[c0:c1])  # (n, q, 27, b)
            Ks = np.matmul(self.GT[c0:c1], V.reshape(n, nq * 3, 9 * nb)).reshape(n, nb, 3, 3, nb)
            if self.local:
                # condensation K B^T M^-1 B, symmetric: half of it before symmetrizing,
                # its columns ordered (k, b) to match the [a, i, k, b] layout
                MB = np.matmul(self.Minv[c0:c1], B).reshape(n, npe, nb, 3).transpose(0, 1, 3, 2)
                Kc = np.matmul(B.transpose(0, 2, 1), MB.reshape(n, npe, 3 * nb))
                Ks += (0.5 * solid.K) * Kc.reshape(n, nb, 3, 3, nb)
            Kt[c0:c1] = Ks + Ks.transpose(0, 4, 3, 2, 1)  # K(S) + K(S)^T
        return energy, energy_f

    def local_index(self) -> tuple[np.ndarray, np.ndarray]:
        """Global (row, col) DOF indices of every tangent entry in the layout of
        :meth:`evaluate`, each of shape (ne, nb, 3, 3, nb).

        Returns
        -------
        rows, cols : numpy.ndarray of int, shape (ne, nb, 3, 3, nb)
            Global DOF index of the row (node a, component i) and of the
            column (node b, component k) of every tangent entry (read-only
            broadcast views).
        """
        sp = self.space
        nodes = sp.element_nodes[self.elems]  # (ne, nb)
        comp = np.arange(3)
        rows = 3 * nodes[:, :, None, None, None] + comp[None, None, :, None, None]
        cols = 3 * nodes[:, None, None, None, :] + comp[None, None, None, :, None]
        shape = (len(self.elems), sp.nb, 3, 3, sp.nb)
        return np.broadcast_to(rows, shape), np.broadcast_to(cols, shape)


def _stress_tangent(F, J, H, mu, pv, a_hh, a_hx, eps, direction, s, tangent):
    """Fused first Piola stress and *half* tangent of neo-Hookean +
    volumetric + electric terms at field load ``s``: the returned ``A`` is
    ``S`` with ``dP/dF = S + S^T`` (major transpose, ``S^T_iJkL = S_kLiJ``).
    The reference implementation is :mod:`deafem.materials`; tests check that
    ``S + S^T`` equals it.

    ``pv`` is the volumetric pressure (``U'(J)`` or the hybrid ``p``), with
    tangent coefficients ``a_hh`` (of ``H x H``) and ``a_hx`` (of ``H_iL H_kJ``,
    entering with a minus sign). Returns ``(P, A, P_el_unit, energy_el_unit)``."""
    I1 = np.einsum("ij...,ij...->...", F, F)
    c = mu * J ** (-2.0 / 3.0)
    P = c * (F - (I1 / 3.0) * H) + (pv * J) * H
    Pf = ef = None
    if eps:
        E0 = np.broadcast_to(np.asarray(direction, dtype=float)[:, None], (3, F.shape[-1]))
        e = np.einsum("ij...,j...->i...", H, E0)
        g = np.einsum("ij...,i...->j...", H, e)
        ee = np.einsum("i...,i...->...", e, e)
        eg = e[:, None] * g[None, :]
        Pf = eps * J * (eg - 0.5 * ee * H)
        ef = -0.5 * eps * J * ee
        if s:
            P += s * Pf
    if not tangent:
        return P, None, Pf, ef
    alpha = c * (2.0 / 9.0) * I1 + a_hh
    beta = c * (1.0 / 3.0) * I1 - a_hx
    Z = (0.5 * alpha) * H - (2.0 / 3.0) * c * F
    Zx = (0.5 * beta) * H
    kappa = None
    if eps and s:
        kappa = s * eps * J
        Z += (-0.25 * kappa * ee) * H + kappa * eg
        Zx += (0.25 * kappa * ee) * H - kappa * eg
    # A = S + S^T (major transpose) with S = H x Z + H [x] Zx + c/2 II + kappa/2 e Cinv e:
    # the tangent contraction is linear, so K(A) = K(S) + K(S)^T and S suffices
    A = outer(H, Z)
    A += outer_crossed(H, Zx)
    for i in range(3):
        for J_ in range(3):
            A[i, J_, i, J_] += 0.5 * c
    if kappa is not None:
        Cinv = np.einsum("mj...,ml...->jl...", H, H)
        A -= (0.5 * kappa) * e[:, None, None, None] * Cinv[None, :, None, :] * e[None, None, :, None]
    return P, A, Pf, ef
