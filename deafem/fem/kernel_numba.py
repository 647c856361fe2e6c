"""Compiled (numba) fused neo-Hookean + ideal-dielectric element kernel.

The same quantities as the NumPy path of :class:`deafem.fem.kernel.RegionKernel`
for a :class:`~deafem.materials.NeoHookean` solid with no or a constant-permittivity
dielectric (docs/formulation.md §3.1-3.4, §3.6): energy, residual, its field
derivative, the round-off magnitudes, the hybrid constraint data and the
tangent, in one compiled loop over elements and quadrature points. The loop
releases the GIL: :class:`~deafem.fem.kernel.RegionKernel` runs it on element
chunks in its thread pool (dynamic scheduling, which a loaded machine needs:
numba's static ``prange`` split waited for the slowest thread and was slower
than the NumPy path there).

The tangent is built from the structure of the neo-Hookean + dielectric
tangent instead of the full 81-component ``dP/dF``: with, per node ``a`` and
quadrature point, ``h_a = F^-T grad N_a``, ``f_a = F grad N_a``,
``gamma_a = e . h_a`` (``e = F^-T N``, the unit-field spatial field) the
3 x 3 block of nodes ``a``, ``b`` of ``K = int G^T (dP/dF) G`` is

``w [2a' h_a (x) h_b + 2b' h_b (x) h_a - 2/3 c (h_a (x) f_b + f_a (x) h_b)
+ k (gamma_b (h_a (x) e - e (x) h_a) + gamma_a (e (x) h_b - h_b (x) e))
+ c (grad N_a . grad N_b) I - k (h_a . h_b) e (x) e]``

with ``c = mu J^(-2/3)``, ``a' = alpha/2 - k ee/4``, ``b' = beta/2 + k ee/4``,
``k = s eps J``, ``ee = e . e`` and ``alpha``, ``beta`` the coefficients of
:func:`deafem.fem.kernel._stress_tangent`. Only the blocks with ``b >= a`` are
computed; the others are their transposes.

This module imports numba: :mod:`deafem.fem.kernel` imports it only when the
compiled kernel is selected, never at the import of deafem. The compiled code
is cached on disk (``cache=True``).

Units: displacements m, stresses Pa, residuals N, tangents N/m, energies J.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

__all__ = ["fused_region", "compile_kernel"]

#: volumetric modes of :func:`fused_region`
DISPLACEMENT, HYBRID_LOCAL, HYBRID_MIXED = 0, 1, 2


@numba.njit(cache=True, nogil=True, fastmath={"contract"})
def _element_loop(ue, G, w, gnorm, Q, pe, Minv, M, mu, K, mode, eps, N, s, want_tangent, out_res, out_resf,
                   out_rnd, out_K, out_B, out_g, out_energy, out_energy_f, out_bad):  # fmt: skip
    """Element loop (see :func:`fused_region`); compiled by numba."""
    ne, nq, nb, _ = G.shape
    npe = Q.shape[1]
    finite_K = np.isfinite(K)
    for e in range(ne):
        F = np.empty((3, 3))
        cof = np.empty((3, 3))
        H = np.empty((3, 3))
        P = np.empty((3, 3))
        Pf = np.zeros((3, 3))
        ev = np.zeros(3)
        gv = np.zeros(3)
        h = np.empty((3, nb))
        f = np.empty((3, nb))
        gam = np.empty(nb)
        Gt = np.empty((3, nb))
        ga = np.zeros(npe)
        Bl = np.zeros((npe, nb, 3))
        nloc = 3 * nb
        unloc = np.uint64(nloc)
        Kl = np.zeros((nloc, nloc)) if want_tangent else np.zeros((1, 1))
        hv = np.empty(nloc)
        zw = np.empty(nloc)
        xwv = np.empty(nloc)
        hrep = np.empty((3, nloc))
        xrep = np.empty((3, nloc))
        htile = np.empty(nloc)
        xtile = np.empty(nloc)
        eetile = np.empty(nloc)
        en = 0.0
        en_f = 0.0
        for a in range(nb):
            out_rnd[e, a] = 0.0
            for i in range(3):
                out_res[e, 3 * a + i] = 0.0
                out_resf[e, 3 * a + i] = 0.0
        bad = False
        for q in range(nq):
            wq = w[e, q]
            # F = I + sum_a u_a (x) grad N_a
            for i in range(3):
                for J_ in range(3):
                    acc = 0.0
                    for a in range(nb):
                        acc += ue[e, a, i] * G[e, q, a, J_]
                    F[i, J_] = acc
            F[0, 0] += 1.0
            F[1, 1] += 1.0
            F[2, 2] += 1.0
            cof[0, 0] = F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1]
            cof[0, 1] = F[1, 2] * F[2, 0] - F[1, 0] * F[2, 2]
            cof[0, 2] = F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]
            cof[1, 0] = F[0, 2] * F[2, 1] - F[0, 1] * F[2, 2]
            cof[1, 1] = F[0, 0] * F[2, 2] - F[0, 2] * F[2, 0]
            cof[1, 2] = F[0, 1] * F[2, 0] - F[0, 0] * F[2, 1]
            cof[2, 0] = F[0, 1] * F[1, 2] - F[0, 2] * F[1, 1]
            cof[2, 1] = F[0, 2] * F[1, 0] - F[0, 0] * F[1, 2]
            cof[2, 2] = F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]
            J = F[0, 0] * cof[0, 0] + F[0, 1] * cof[0, 1] + F[0, 2] * cof[0, 2]
            if not J > 0.0:
                bad = True
                J = 1.0  # keep the arithmetic finite; the caller raises
            I1 = 0.0
            nH2 = 0.0
            for i in range(3):
                for J_ in range(3):
                    H[i, J_] = cof[i, J_] / J
                    I1 += F[i, J_] * F[i, J_]
                    nH2 += H[i, J_] * H[i, J_]
            c = mu * J ** (-2.0 / 3.0)
            en += wq * (0.5 * mu * (J ** (-2.0 / 3.0) * I1 - 3.0))
            # volumetric pressure pv and its tangent coefficient a_hh
            if mode == 0:
                pv = K * (J - 1.0)
                en += wq * (0.5 * K * (J - 1.0) ** 2)
                a_hh = K * J * J + pv * J
            else:
                pv = 0.0
                for m in range(npe):
                    pv += pe[e, m] * Q[q, m]
                    ga[m] += (J - 1.0) * wq * Q[q, m]
                a_hh = pv * J
            a_hx = pv * J
            for i in range(3):
                for J_ in range(3):
                    P[i, J_] = c * (F[i, J_] - (I1 / 3.0) * H[i, J_]) + (pv * J) * H[i, J_]
            ee = 0.0
            kap = 0.0
            nPf = 0.0
            if eps != 0.0:
                for i in range(3):
                    ev[i] = H[i, 0] * N[0] + H[i, 1] * N[1] + H[i, 2] * N[2]
                for J_ in range(3):
                    gv[J_] = H[0, J_] * ev[0] + H[1, J_] * ev[1] + H[2, J_] * ev[2]
                ee = ev[0] * ev[0] + ev[1] * ev[1] + ev[2] * ev[2]
                for i in range(3):
                    for J_ in range(3):
                        Pf[i, J_] = eps * J * (ev[i] * gv[J_] - 0.5 * ee * H[i, J_])
                        nPf += Pf[i, J_] * Pf[i, J_]
                        P[i, J_] += s * Pf[i, J_]
                en_f += wq * (-0.5 * eps * J * ee)
                kap = s * eps * J
            mag = c * (np.sqrt(I1) + I1 / 3.0 * np.sqrt(nH2)) + abs(pv * J) * np.sqrt(nH2)
            if eps != 0.0 and s != 0.0:
                mag += s * np.sqrt(nPf)
            # residual, its field derivative, round-off magnitude, h_a, f_a, gamma_a
            for a in range(nb):
                g0 = G[e, q, a, 0]
                g1 = G[e, q, a, 1]
                g2 = G[e, q, a, 2]
                out_rnd[e, a] += gnorm[e, q, a] * mag
                for i in range(3):
                    out_res[e, 3 * a + i] += wq * (g0 * P[i, 0] + g1 * P[i, 1] + g2 * P[i, 2])
                    h[i, a] = H[i, 0] * g0 + H[i, 1] * g1 + H[i, 2] * g2
                    f[i, a] = F[i, 0] * g0 + F[i, 1] * g1 + F[i, 2] * g2
                    Gt[i, a] = G[e, q, a, i]
                if eps != 0.0:
                    for i in range(3):
                        out_resf[e, 3 * a + i] += wq * (g0 * Pf[i, 0] + g1 * Pf[i, 1] + g2 * Pf[i, 2])
                gam[a] = ev[0] * h[0, a] + ev[1] * h[1, a] + ev[2] * h[2, a]
                if mode != 0:  # B[m, a, i] += Q[q, m] w J h_a,i
                    for m in range(npe):
                        for i in range(3):
                            Bl[m, a, i] += Q[q, m] * wq * J * h[i, a]
            if not want_tangent:
                continue
            alpha = c * (2.0 / 9.0) * I1 + a_hh
            beta = c * (1.0 / 3.0) * I1 - a_hx
            ap = 0.5 * alpha - 0.25 * kap * ee
            bp = 0.5 * beta + 0.25 * kap * ee
            c23 = (2.0 / 3.0) * c
            # column vectors over c = 3 b + k of the block-upper rows (see the module docstring):
            # z_b = a' h_b - 2/3 c f_b + k gamma_b e, x_b = b' h_b - k gamma_b e (both times w)
            for b in range(nb):
                for k in range(3):
                    col = 3 * b + k
                    hv[col] = h[k, b]
                    zw[col] = wq * (ap * h[k, b] - c23 * f[k, b] + kap * gam[b] * ev[k])
                    xwv[col] = wq * (bp * h[k, b] - kap * gam[b] * ev[k])
                for i in range(3):
                    hib = h[i, b]
                    xib = xwv[3 * b + i]
                    for k in range(3):
                        hrep[i, 3 * b + k] = hib
                        xrep[i, 3 * b + k] = xib
            electric = kap != 0.0
            for a in range(nb):
                c0 = 3 * a
                # unsigned bounds: numba then drops the negative-index wraparound and the loops vectorize
                uc0 = np.uint64(c0)
                ha0, ha1, ha2 = h[0, a], h[1, a], h[2, a]
                xa0, xa1, xa2 = xwv[c0], xwv[c0 + 1], xwv[c0 + 2]
                for b in range(a, nb):
                    htile[3 * b] = ha0
                    htile[3 * b + 1] = ha1
                    htile[3 * b + 2] = ha2
                    xtile[3 * b] = xa0
                    xtile[3 * b + 1] = xa1
                    xtile[3 * b + 2] = xa2
                if electric:
                    for b in range(a, nb):
                        hh = h[0, a] * h[0, b] + h[1, a] * h[1, b] + h[2, a] * h[2, b]
                        for k in range(3):
                            eetile[3 * b + k] = -wq * kap * ev[k] * hh
                # the three rows of node a in one pass: the column vectors are loaded once
                h0, h1, h2 = h[0, a], h[1, a], h[2, a]
                z0, z1, z2 = zw[c0], zw[c0 + 1], zw[c0 + 2]
                if electric:
                    e0, e1, e2 = ev[0], ev[1], ev[2]
                    for col in range(uc0, unloc):
                        zc = zw[col]
                        hc = hv[col]
                        ht = htile[col]
                        xt = xtile[col]
                        et = eetile[col]
                        Kl[c0, col] += h0 * zc + z0 * hc + ht * xrep[0, col] + xt * hrep[0, col] + e0 * et
                        Kl[c0 + 1, col] += h1 * zc + z1 * hc + ht * xrep[1, col] + xt * hrep[1, col] + e1 * et
                        Kl[c0 + 2, col] += h2 * zc + z2 * hc + ht * xrep[2, col] + xt * hrep[2, col] + e2 * et
                else:
                    for col in range(uc0, unloc):
                        zc = zw[col]
                        hc = hv[col]
                        ht = htile[col]
                        xt = xtile[col]
                        Kl[c0, col] += h0 * zc + z0 * hc + ht * xrep[0, col] + xt * hrep[0, col]
                        Kl[c0 + 1, col] += h1 * zc + z1 * hc + ht * xrep[1, col] + xt * hrep[1, col]
                        Kl[c0 + 2, col] += h2 * zc + z2 * hc + ht * xrep[2, col] + xt * hrep[2, col]
                # c (grad N_a . grad N_b) on the diagonal of each block
                ga0 = wq * c * Gt[0, a]
                ga1 = wq * c * Gt[1, a]
                ga2 = wq * c * Gt[2, a]
                for b in range(a, nb):
                    gg = ga0 * Gt[0, b] + ga1 * Gt[1, b] + ga2 * Gt[2, b]
                    for i in range(3):
                        Kl[c0 + i, 3 * b + i] += gg
        out_bad[e] = bad
        out_energy_f[e] = en_f
        if mode != 0:
            for m in range(npe):
                out_g[e, m] = ga[m]
                for a in range(nb):
                    for i in range(3):
                        out_B[e, m, 3 * a + i] = Bl[m, a, i]
            if mode == 1:  # reduced functional, pressure eliminated: K/2 g M^-1 g
                acc = 0.0
                for m in range(npe):
                    for n in range(npe):
                        acc += ga[m] * Minv[e, m, n] * ga[n]
                en += 0.5 * K * acc
            else:  # saddle functional
                acc = 0.0
                for m in range(npe):
                    acc += ga[m] * pe[e, m]
                en += acc
                if finite_K:
                    acc = 0.0
                    for m in range(npe):
                        for n in range(npe):
                            acc += M[e, m, n] * pe[e, n] * pe[e, m]
                    en -= 0.5 * acc / K
        out_energy[e] = en
        if not want_tangent:
            continue
        if mode == 1:  # condensation K B^T M^-1 B
            MB = np.zeros((npe, nloc))
            for m in range(npe):
                for n in range(npe):
                    cmn = K * Minv[e, m, n]
                    for b in range(nb):
                        for k in range(3):
                            MB[m, 3 * b + k] += cmn * Bl[n, b, k]
            for a in range(nb):
                for i in range(3):
                    r = 3 * a + i
                    for m in range(npe):
                        bm = Bl[m, a, i]
                        for col in range(np.uint64(3 * a), unloc):
                            Kl[r, col] += bm * MB[m, col]
        # layout (a, i, k, b); the blocks b < a are the transposes of the blocks a < b
        for a in range(nb):
            for i in range(3):
                for k in range(3):
                    for b in range(nb):
                        if b >= a:
                            out_K[e, a, i, k, b] = Kl[3 * a + i, 3 * b + k]
                        else:
                            out_K[e, a, i, k, b] = Kl[3 * b + k, 3 * a + i]


def fused_region(
    ue: np.ndarray,
    G: np.ndarray,
    w: np.ndarray,
    gnorm: np.ndarray,
    *,
    mu: float,
    K: float,
    mode: int,
    eps: float,
    direction: np.ndarray,
    s: float,
    tangent: bool,
    Q: np.ndarray | None = None,
    p: np.ndarray | None = None,
    Minv: np.ndarray | None = None,
    M: np.ndarray | None = None,
    pool=None,
    chunk: int = 128,
) -> dict:
    """Evaluate a fused neo-Hookean (+ constant-permittivity dielectric) region.

    Parameters
    ----------
    ue : numpy.ndarray, shape (ne, nb, 3)
        Element nodal displacements, m.
    G : numpy.ndarray, shape (ne, nq, nb, 3)
        Reference shape-function gradients at the quadrature points, 1/m.
    w : numpy.ndarray, shape (ne, nq)
        Quadrature weights times the reference Jacobian, m^3.
    gnorm : numpy.ndarray, shape (ne, nq, nb)
        ``|w grad N_a|``, m^2 (for the round-off magnitudes).
    mu, K : float
        Shear and bulk modulus, Pa (``K`` may be inf with ``mode = 2``).
    mode : int
        0 displacement formulation, 1 hybrid with the pressure condensed per
        element, 2 hybrid with global pressure unknowns.
    eps : float
        Permittivity, F/m (0: passive).
    direction : numpy.ndarray, shape (3,)
        Reference unit normal ``N`` of the field.
    s : float
        Field load ``E0^2``, (V/m)^2.
    tangent : bool
        Also compute the element tangents.
    Q : numpy.ndarray, shape (nq, npe), optional
        Hybrid only: pressure basis at the quadrature points.
    p : numpy.ndarray, shape (ne, npe), optional
        Hybrid only: carried pressure coefficients, Pa.
    Minv, M : numpy.ndarray, shape (ne, npe, npe), optional
        Hybrid only: inverse pressure mass (1/m^3) and pressure mass (m^3).
    pool : concurrent.futures.Executor or None, optional
        Runs element chunks of ``chunk`` elements concurrently (the compiled loop
        releases the GIL); None (default): one call in this thread.
    chunk : int, optional
        Elements per chunk given to ``pool``; default 128.

    Returns
    -------
    dict
        ``energy`` (J), ``energy_field`` (J/(V/m)^2), ``res`` (ne, 3 nb; N),
        ``res_f`` (N/(V/m)^2), ``rnd`` (ne, nb; N), ``Kt`` (ne, nb, 3, 3, nb;
        N/m, or None), ``Bp`` (ne, npe, 3 nb; m^2, or None), ``gv`` (ne, npe; m^3, or None).

    Raises
    ------
    FloatingPointError
        If ``det F <= 0`` at a quadrature point.
    """
    ne, nq, nb, _ = G.shape
    hybrid = mode != DISPLACEMENT
    npe = Q.shape[1] if hybrid else 1
    if not hybrid:
        Q = np.zeros((nq, 1))
        p = Minv = M = np.zeros((ne, 1, 1))
        p = np.zeros((ne, 1))
    elif M is None:
        M = np.zeros((ne, npe, npe))
    res = np.empty((ne, 3 * nb))
    res_f = np.empty((ne, 3 * nb))
    rnd = np.empty((ne, nb))
    Kt = np.empty((ne, nb, 3, 3, nb)) if tangent else np.empty((1, 1, 1, 1, 1))
    Bp = np.empty((ne, npe, 3 * nb))
    gv = np.empty((ne, npe))
    energy = np.empty(ne)
    energy_f = np.empty(ne)
    bad = np.zeros(ne, dtype=np.bool_)
    # one compiled signature: every array C-contiguous
    ue, G, w, gnorm, Q, p, Minv, M = (np.ascontiguousarray(a, dtype=float) for a in (ue, G, w, gnorm, Q, p, Minv, M))
    direction = np.ascontiguousarray(direction, dtype=float)

    def run(c):
        a, b = c
        Kc = Kt[a:b] if tangent else Kt
        _element_loop(
            ue[a:b], G[a:b], w[a:b], gnorm[a:b], Q, p[a:b], Minv[a:b], M[a:b], float(mu), float(K), int(mode),
            float(eps), direction, float(s), bool(tangent),
            res[a:b], res_f[a:b], rnd[a:b], Kc, Bp[a:b], gv[a:b], energy[a:b], energy_f[a:b], bad[a:b],
        )  # fmt: skip

    chunks = [(a, min(a + chunk, ne)) for a in range(0, ne, chunk)]
    if pool is not None and len(chunks) > 1:
        list(pool.map(run, chunks))
    else:
        run((0, ne))
    if bad.any():
        raise FloatingPointError("non-positive Jacobian det F at a quadrature point")
    return {
        "energy": float(energy.sum()),
        "energy_field": float(energy_f.sum()),
        "res": res,
        "res_f": res_f,
        "rnd": rnd,
        "Kt": Kt if tangent else None,
        "Bp": Bp if hybrid else None,
        "gv": gv if hybrid else None,
    }


@functools.lru_cache(maxsize=1)
def compile_kernel() -> float:
    """Compile the element loop (or load it from numba's disk cache) once per process.

    Called when a region that uses the compiled kernel is built, so that the
    compilation (about 15-100 s the first time on a 2-core machine, 1-3 s to
    load from the cache) is a set-up cost, not the first assembly's.

    Returns
    -------
    float
        Wall time this call took, s.
    """
    import time

    t0 = time.perf_counter()
    G = np.zeros((1, 1, 8, 3))
    fused_region(np.zeros((1, 8, 3)), G, np.ones((1, 1)), np.zeros((1, 1, 8)), mu=1.0, K=1.0, mode=DISPLACEMENT,
                 eps=0.0, direction=np.array([0.0, 0.0, 1.0]), s=0.0, tangent=True)  # fmt: skip
    return time.perf_counter() - t0
