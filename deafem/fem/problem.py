"""The discrete electro-mechanical problem: regions, constraints, loads.

Unknowns ``x`` are the free displacement DOFs (m) followed by the global
pressure coefficients (Pa) of the mixed hybrid regions, if any. Loads are
described by a :class:`Loads` value:

* ``s``: per field channel, the square of the nominal field ``E0^2``
  ((V/m)^2). The residual is affine in each ``s`` (physics.md 3.4), so
  ``dR/ds`` is the electric residual at unit field, returned by
  :meth:`Problem.evaluate` for arc-length continuation.
* ``traction``: scale factor of the dead nodal loads (dimensionless).
* ``prescribed``: values of the constrained DOFs (m).

One call of :meth:`Problem.evaluate` computes energy, residual and tangent
in a single pass over the elements.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..errors import MeshError
from ..materials import Material
from .assembly import SparsePattern
from .kernel import RegionKernel, pressure_dofs_per_element
from .space import HexSpace


@dataclass
class Region:
    """Elements sharing a material, formulation and field channel.

    ``channel`` names the field channel driving the region (``None``: no
    field); ``direction`` is the reference normal N of the layers (the nominal
    field is ``E0 = sqrt(s) N``)."""

    name: str
    elements: np.ndarray
    material: Material
    formulation: str = "hybrid"
    channel: str | None = None
    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)


@dataclass
class Loads:
    """Load state: field channels ``s`` ((V/m)^2), dead-load scale, prescribed DOF values (m)."""

    s: dict[str, float] = field(default_factory=dict)
    traction: float = 0.0
    prescribed: np.ndarray | None = None


@dataclass
class Evaluation:
    """Result of :meth:`Problem.evaluate` (reduced vectors over the unknowns)."""

    energy: float                      # total potential, J
    residual: np.ndarray               # (n,) N (u rows) and m^3 (pressure rows)
    tangent: sp.csr_matrix | None      # reduced, upper triangle if the pattern is symmetric
    dr_ds: dict[str, np.ndarray]       # per channel, N/(V/m)^2
    dr_dtraction: np.ndarray           # (n,) N
    internal_force: np.ndarray         # (ndof,) full internal force incl. constrained DOFs, N
    energy_parts: dict[str, float]     # 'mechanical', 'electric', 'external' (J)
    pressure: dict[str, np.ndarray]    # element pressure coefficients per hybrid region, Pa


class Problem:
    """Assembles the reduced system for :mod:`deafem.solve`.

    ``fixed`` are the constrained DOFs (global vector indices); their values
    come from ``Loads.prescribed``. ``dead_load`` is a full-length nodal force
    vector (N) scaled by ``Loads.traction``. ``symmetric`` selects upper
    triangular storage for symmetric solvers (PARDISO)."""

    def __init__(self, space: HexSpace, regions: list[Region], fixed: np.ndarray, *,
                 dead_load: np.ndarray | None = None, symmetric: bool = True):
        self.space = space
        self.regions = regions
        nel_covered = np.concatenate([np.asarray(r.elements) for r in regions]) if regions else np.array([])
        if len(nel_covered) != space.nel or len(np.unique(nel_covered)) != space.nel:
            raise MeshError(f"regions must cover each of the {space.nel} elements exactly once "
                            f"(got {len(nel_covered)} entries, {len(np.unique(nel_covered))} distinct)")
        self.kernels = [RegionKernel(space, r.elements, r.material, formulation=r.formulation,
                                     direction=r.direction) for r in regions]
        self.channels = sorted({r.channel for r in regions if r.channel is not None})
        for r, k in zip(regions, self.kernels):
            if r.channel is not None and not k.active:
                raise MeshError(f"region {r.name!r} is driven by channel {r.channel!r} but its material "
                                f"{r.material.name!r} has no dielectric part")
        self.fixed = np.unique(np.asarray(fixed, dtype=np.int64))
        ndof = space.ndof
        free_mask = np.ones(ndof, dtype=bool)
        free_mask[self.fixed] = False
        self.free = np.nonzero(free_mask)[0]
        self.n_u = len(self.free)
        # pressure unknowns of mixed regions
        self.p_offset = {}
        n_p = 0
        for r, k in zip(regions, self.kernels):
            if k.mixed:
                self.p_offset[r.name] = n_p
                n_p += len(r.elements) * pressure_dofs_per_element(space)
        self.n_p = n_p
        self.n = self.n_u + n_p
        self.dead_load = np.zeros(ndof) if dead_load is None else np.asarray(dead_load, dtype=float)
        self.symmetric = symmetric
        # global index space: [u dofs (ndof), p dofs]; reduced: free u then p
        reduce = -np.ones(ndof + n_p, dtype=np.int64)
        reduce[self.free] = np.arange(self.n_u)
        reduce[ndof:] = self.n_u + np.arange(n_p)
        self._reduce = reduce
        blocks = []
        self._block_kinds = []
        for r, k in zip(regions, self.kernels):
            ed = space.edofs[k.elems]                      # (ne, nloc)
            blocks.append(k.local_index())
            self._block_kinds.append(("uu", r.name))
            if k.mixed:
                npe = pressure_dofs_per_element(space)
                pd = ndof + self.p_offset[r.name] + np.arange(len(k.elems) * npe).reshape(-1, npe)
                # u-p coupling stored as (row = u, col = p) and its transpose for full storage
                blocks.append((np.broadcast_to(ed[:, None, :], (len(ed), npe, ed.shape[1])),
                               np.broadcast_to(pd[:, :, None], (len(ed), npe, ed.shape[1]))))
                self._block_kinds.append(("up", r.name))
                blocks.append((np.broadcast_to(pd[:, :, None], (len(ed), npe, ed.shape[1])),
                               np.broadcast_to(ed[:, None, :], (len(ed), npe, ed.shape[1]))))
                self._block_kinds.append(("pu", r.name))
                blocks.append((np.broadcast_to(pd[:, :, None], (len(pd), npe, npe)),
                               np.broadcast_to(pd[:, None, :], (len(pd), npe, npe))))
                self._block_kinds.append(("pp", r.name))
        self.pattern = SparsePattern(self.n, reduce, blocks, upper=symmetric)
        self.extra_terms: list[Callable] = []

    # ------------------------------------------------------------------
    def expand(self, x: np.ndarray, prescribed: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Full displacement vector (m) and pressure unknowns (Pa) from ``x``."""
        u = np.zeros(self.space.ndof)
        if prescribed is not None:
            u[self.fixed] = prescribed
        u[self.free] = x[: self.n_u]
        return u, x[self.n_u:]

    def reduce_vector(self, full_u: np.ndarray) -> np.ndarray:
        """Restrict a full u-vector to the reduced unknowns (zeros on pressure rows)."""
        out = np.zeros(self.n)
        out[: self.n_u] = full_u[self.free]
        return out

    def initial_state(self) -> np.ndarray:
        """The unknown vector of the undeformed, unloaded state (zeros)."""
        return np.zeros(self.n)

    def evaluate(self, x: np.ndarray, loads: Loads, *, tangent: bool = True) -> Evaluation:
        """Energy, reduced residual, reduced tangent (if ``tangent``) and the
        load derivatives at the state ``x`` under ``loads``."""
        sp_ = self.space
        u, p = self.expand(x, loads.prescribed)
        f_int = np.zeros(sp_.ndof)
        df = {c: np.zeros(sp_.ndof) for c in self.channels}
        r_p = np.zeros(self.n_p)
        values = []
        e_mech = e_el = 0.0
        pressures = {}
        for r, k in zip(self.regions, self.kernels):
            s = loads.s.get(r.channel, 0.0) if r.channel is not None else 0.0
            pk = None
            if k.mixed:
                npe = pressure_dofs_per_element(sp_)
                off = self.p_offset[r.name]
                pk = p[off: off + len(k.elems) * npe].reshape(-1, npe)
            out = k.evaluate(u, s, pk, tangent=tangent)
            ed = sp_.edofs[k.elems]
            _scatter_add(f_int, ed, out.residual)
            if r.channel is not None:
                _scatter_add(df[r.channel], ed, out.residual_field)
            e_mech += out.energy
            e_el += s * out.energy_field
            if k.mixed:
                pressures[r.name] = pk
                K = r.material.solid.K
                Mp = np.einsum("eab,eb->ea", k.M, pk)
                rp = out.g - (Mp / K if np.isfinite(K) else 0.0)
                r_p[off: off + len(k.elems) * npe] = rp.ravel()
                if tangent:
                    values.append(out.tangent)
                    Bt = out.Bp                                  # (ne, npe, nloc) rows p, cols u
                    values.append(Bt)                            # block "up": rows u (ed), cols p
                    values.append(Bt)                            # block "pu": rows p, cols u
                    values.append(-k.M / K if np.isfinite(K) else np.zeros_like(k.M))
            else:
                if out.pressure is not None:
                    pressures[r.name] = out.pressure
                if tangent:
                    values.append(out.tangent)
        f_ext = loads.traction * self.dead_load
        e_ext = -float(f_ext @ u)
        residual = np.concatenate([(f_int - f_ext)[self.free], r_p])
        K_red = self.pattern.assemble(values) if tangent else None
        energy = e_mech + e_el + e_ext
        for term in self.extra_terms:
            e_t, r_t, K_t = term(x, tangent)
            energy += e_t
            residual = residual + r_t
            if tangent and K_t is not None:
                K_red = (K_red + (sp.triu(K_t) if self.symmetric else K_t)).tocsr()
        dr_ds = {c: np.concatenate([v[self.free], np.zeros(self.n_p)]) for c, v in df.items()}
        dr_dt = np.concatenate([-self.dead_load[self.free], np.zeros(self.n_p)])
        return Evaluation(energy=energy, residual=residual, tangent=K_red, dr_ds=dr_ds,
                          dr_dtraction=dr_dt, internal_force=f_int,
                          energy_parts={"mechanical": e_mech, "electric": e_el, "external": e_ext},
                          pressure=pressures)


def _scatter_add(target: np.ndarray, edofs: np.ndarray, values: np.ndarray) -> None:
    """``target[edofs] += values`` with repeated indices summed (bincount)."""
    target += np.bincount(edofs.ravel(), weights=values.ravel(), minlength=target.size)
