"""The discrete electro-mechanical problem: regions, constraints, loads.

State vector ``x = [u_free, p_global, p_local]``: the free displacement DOFs
(m), then the pressure coefficients (Pa) of hybrid regions whose pressure is
a global unknown (``K = inf``: saddle-point matrix), then those condensed
element by element (finite ``K``). The linear system (:attr:`Problem.n_sys`
unknowns) holds only ``u_free`` and ``p_global``; :meth:`Problem.solve_increment`
condenses the local pressures out of a right-hand side and recovers their
increments after the solve.

Loads are described by a :class:`Loads` value:

* ``s``: per field channel, the square of the nominal field ``E0^2``
  ((V/m)^2). The residual is affine in each ``s`` (docs/formulation.md §3.4), so
  ``dR/ds`` is the electric residual at unit field, returned by
  :meth:`Problem.evaluate` for arc-length continuation.
* ``traction``: scale factor of the dead nodal loads (dimensionless).
* ``prescribed``: values of the constrained DOFs (m).
* ``dt``: the time step (s) since the internal variables were committed, for
  regions whose solid carries them (viscoelastic branches; docs/formulation.md
  §3.9): 0 is the instantaneous response, ``inf`` the relaxed one. The
  committed internal variables live in :attr:`Problem.history`; an evaluation
  returns the updated ones and :meth:`Problem.commit_history` stores them after
  a converged step.

One call of :meth:`Problem.evaluate` computes energy, residual and tangent
in a single pass over the elements.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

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
    field is ``E0 = sqrt(s) N``). ``pressure`` selects, for hybrid regions,
    ``"local"`` (condensed per element, finite K), ``"global"`` (unknowns of
    the linear system) or ``"auto"`` (local unless K = inf).

    Attributes
    ----------
    name : str
        Region name (keys of :attr:`Problem.history`, :meth:`Problem.pressure`).
    elements : numpy.ndarray of int
        Indices of the region's elements in the space.
    material : Material
        Solid and (for a region driven by a channel) dielectric.
    formulation : str, optional
        ``"hybrid"`` (default) or ``"displacement"``.
    channel : str or None, optional
        Field channel driving the region; None (default): passive.
    direction : tuple of 3 floats, optional
        Reference unit normal ``N`` of the layers; default ``(0, 0, 1)``.
    pressure : str, optional
        ``"auto"`` (default), ``"local"`` or ``"global"`` (hybrid only).
    """

    name: str
    elements: np.ndarray
    material: Material
    formulation: str = "hybrid"
    channel: str | None = None
    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    pressure: str = "auto"


@dataclass
class Loads:
    """Load state: field channels ``s`` ((V/m)^2), the scale of the dead and follower
    loads (dimensionless), prescribed DOF values (m) and the offsets of inhomogeneous
    multipoint constraints (``tie_offset``: a full-length vector, m, read on the tied
    DOFs only: ``u[s] = W[s, :] @ u + tie_offset[s]``) and the time step ``dt`` (s)
    over which viscoelastic regions update their internal variables (0: instantaneous).

    Attributes
    ----------
    s : dict of str to float, optional
        Per field channel, the squared nominal field ``E0^2``, (V/m)^2;
        channels absent carry no field.
    traction : float, optional
        Scale of the dead load and the follower loads, dimensionless; default 0.
    prescribed : numpy.ndarray or None, shape (n_fixed,)
        Values of the fixed DOFs (in the sorted order of ``Problem.fixed``), m;
        None: all zero.
    tie_offset : numpy.ndarray or None, shape (ndof,)
        Offsets of inhomogeneous ties, m, read on the tied DOFs only; None: no
        offsets.
    dt : float, optional
        Time step since the internal variables were committed, s; default 0
        (instantaneous response), ``inf`` for the relaxed one.
    """

    s: dict[str, float] = field(default_factory=dict)
    traction: float = 0.0
    prescribed: np.ndarray | None = None
    tie_offset: np.ndarray | None = None
    dt: float = 0.0


@dataclass
class _Condensed:
    """Data of one locally condensed hybrid region at an evaluated state."""

    edofs: np.ndarray  # (ne, nloc) global u DOFs
    B: np.ndarray  # (ne, npe, nloc)
    KMinv: np.ndarray  # (ne, npe, npe)  K M^-1
    offset: int  # start of the region's coefficients in x


@dataclass
class Evaluation:
    """Result of :meth:`Problem.evaluate` (vectors over the state ``x``).

    Attributes
    ----------
    energy : float
        Total potential (pressure eliminated where condensed), J.
    residual : numpy.ndarray, shape (n,)
        Residual over the state ``x``: N on displacement rows, m^3 (volume
        mismatch) on pressure rows.
    tangent : scipy.sparse.csr_matrix or None, shape (n_sys, n_sys)
        Matrix of the linear system (upper triangle if symmetric storage);
        N/m on displacement rows and columns; None if not requested.
    dr_ds : dict of str to numpy.ndarray
        Per field channel, ``dR/ds``, shape (n,), N/(V/m)^2.
    dr_dtraction : numpy.ndarray, shape (n,)
        ``dR/d traction`` (minus the reduced dead and follower loads), N.
    internal_force : numpy.ndarray, shape (ndof,)
        Full internal nodal force including the constrained DOFs, N.
    energy_parts : dict of str to float
        ``"mechanical"``, ``"electric"`` and ``"external"`` (dead-load)
        energies, J.
    force_scale : float, optional
        Norm of the nodal sums of stress-term magnitudes, N (the scale of the
        residual's round-off).
    condensed : list, optional
        Internal: data of the locally condensed hybrid regions, used by
        :meth:`Problem.solve_increment`.
    history : dict of str to numpy.ndarray, optional
        Per viscoelastic region, the internal variables updated over
        ``Loads.dt``, shape (ne, nq, nbranch, 3, 3).
    """

    energy: float  # total potential (pressure eliminated where condensed), J
    residual: np.ndarray  # (n,) N on u rows, m^3 on pressure rows
    tangent: sp.csr_matrix | None  # linear system (n_sys), upper triangle if symmetric storage
    dr_ds: dict[str, np.ndarray]  # per channel, N/(V/m)^2
    dr_dtraction: np.ndarray  # (n,) N
    internal_force: np.ndarray  # (ndof,) full internal force incl. constrained DOFs, N
    energy_parts: dict[str, float]  # 'mechanical', 'electric', 'external' (J)
    force_scale: float = 0.0  # norm of the nodal sums of stress-term magnitudes, N (round-off scale)
    condensed: list = field(default_factory=list, repr=False)
    #: per viscoelastic region, the internal variables updated over ``Loads.dt``
    history: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


class Problem:
    """Assembles the system for :mod:`deafem.solve`.

    ``fixed`` are the constrained DOFs (global vector indices); their values
    come from ``Loads.prescribed``. ``couplings`` are groups of DOFs that
    share one unknown (e.g. the normal displacement of a face kept plane and
    free to move); a group must not contain fixed DOFs. ``ties`` is a sparse
    ``(ndof, ndof)`` matrix ``W`` of multipoint constraints: every DOF ``s``
    with a nonzero row follows ``u[s] = W[s, :] @ u`` (e.g. a strip meshed on
    its own, tied to the elastomer face it sits on); its masters must not be
    tied themselves; a tied DOF that is also fixed stays fixed. A tie is
    inhomogeneous when ``Loads.tie_offset`` gives it an offset,
    ``u[s] = W[s, :] @ u + c[s]`` (a face kept on a plane of any orientation,
    a face turned rigidly: :mod:`deafem.fem.constraint`); :meth:`set_ties`
    replaces ``W`` (e.g. a plane that turns with the load).
    ``dead_load`` is a full-length nodal force vector (N) scaled by
    ``Loads.traction``; so are the ``follower_loads`` (objects with the
    interface of :class:`~deafem.fem.boundary.FollowerPressure`: forces that
    follow the deformed surface). ``symmetric`` selects upper triangular
    storage for symmetric solvers (PARDISO); the load stiffness of a follower
    load is then symmetrized (exact for a conservative load).

    Internally ``u = T x_u + T_g g + c`` with ``g`` the prescribed values and
    ``c`` the tie offsets: ``T`` maps the unknowns to all DOFs (identity rows,
    coupled and tied rows), ``T_g`` carries the prescribed values (and tied
    rows' fixed masters).

    Parameters
    ----------
    space : HexSpace
        The displacement space.
    regions : list of Region
        Regions covering every element of ``space`` exactly once.
    fixed : numpy.ndarray of int
        Constrained global DOF indices (values from ``Loads.prescribed``).
    couplings : list of numpy.ndarray of int, optional
        Groups of DOFs that share one unknown (no fixed DOFs in a group).
    ties : scipy.sparse matrix or None, shape (ndof, ndof)
        Multipoint-constraint matrix ``W`` (:func:`~deafem.fem.tie.surface_tie`).
    dead_load : numpy.ndarray or None, shape (ndof,)
        Full nodal force vector, N, scaled by ``Loads.traction``.
    symmetric : bool, optional
        Upper-triangular storage for symmetric solvers (default True).
    follower_loads : list, optional
        Follower loads (:class:`~deafem.fem.boundary.FollowerPressure`),
        scaled by ``Loads.traction``.
    kernel : str or None, optional
        Element kernel of the regions: ``"numpy"`` or ``"numba"`` (None, default:
        numba when it imports; :class:`~deafem.fem.kernel.RegionKernel`).

    Raises
    ------
    MeshError
        If the regions do not cover the elements exactly once, a region is
        driven by a channel without a dielectric material, or the couplings and
        ties are inconsistent.
    """

    def __init__(
        self,
        space: HexSpace,
        regions: list[Region],
        fixed: np.ndarray,
        *,
        couplings: list[np.ndarray] | None = None,
        ties: sp.spmatrix | None = None,
        dead_load: np.ndarray | None = None,
        symmetric: bool = True,
        follower_loads: list | None = None,
        kernel: str | None = None,
    ):
        self.space = space
        self.regions = regions
        covered = np.concatenate([np.asarray(r.elements) for r in regions]) if regions else np.array([])
        if len(covered) != space.nel or len(np.unique(covered)) != space.nel:
            raise MeshError(
                f"regions must cover each of the {space.nel} elements exactly once "
                f"(got {len(covered)} entries, {len(np.unique(covered))} distinct)"
            )
        self.kernels = [
            RegionKernel(
                space,
                r.elements,
                r.material,
                formulation=r.formulation,
                direction=r.direction,
                pressure=r.pressure,
                kernel=kernel,
            )
            for r in regions
        ]
        self.channels = sorted({r.channel for r in regions if r.channel is not None})
        for r, k in zip(regions, self.kernels):
            if r.channel is not None and not k.active:
                raise MeshError(
                    f"region {r.name!r} is driven by channel {r.channel!r} but its material "
                    f"{r.material.name!r} has no dielectric part"
                )
        self.fixed = np.unique(np.asarray(fixed, dtype=np.int64))
        self.dead_load = np.zeros(space.ndof) if dead_load is None else np.asarray(dead_load, dtype=float)
        self.symmetric = symmetric
        self.follower_loads = list(follower_loads or [])
        self._couplings = couplings
        #: committed internal variables per region with a viscoelastic solid,
        #: (ne, nq, nbranch, 3, 3) each (``Cv^-1`` per branch and quadrature point)
        self.history: dict[str, np.ndarray] = {
            r.name: k.initial_history() for r, k in zip(regions, self.kernels) if k.viscous
        }
        self._build_structure(ties)
        #: hook for extra terms (perturbations, damping): f(x, tangent) -> (energy J,
        #: residual (n,) N, matrix (n_sys x n_sys) or None)
        self.extra_terms: list[Callable] = []

    def commit_history(self, ev: Evaluation) -> None:
        """Store the internal variables updated in ``ev`` (a converged state) as the
        committed ones: the start of the next time step.

        Parameters
        ----------
        ev : Evaluation
            Evaluation of a converged state (its ``history`` is copied).
        """
        for name, h in ev.history.items():
            self.history[name] = h.copy()

    def reset_history(self) -> None:
        """Return every viscoelastic region to the virgin material (``Cv^-1 = I``)."""
        for r, k in zip(self.regions, self.kernels):
            if k.viscous:
                self.history[r.name] = k.initial_history()

    def set_ties(self, ties: sp.spmatrix | None) -> None:
        """Replace the tie matrix ``W`` (the couplings stay) and rebuild the DOF maps
        and the sparse pattern. When the set of tied DOFs changes, so does the
        meaning of the state vector: carry a state over with
        ``compose(*expand(x, ...))`` taken before and after.

        Parameters
        ----------
        ties : scipy.sparse matrix or None, shape (ndof, ndof)
            The new multipoint-constraint matrix ``W`` (None: no ties).
        """
        self._build_structure(ties)

    def _build_structure(self, ties) -> None:
        """DOF maps, unknown layout, norm weights and sparse pattern for ``ties``."""
        space, regions = self.space, self.regions
        ndof = space.ndof
        self._build_dof_maps(ndof, self._couplings, ties)
        npe = pressure_dofs_per_element(space)
        self.p_offset: dict[str, int] = {}
        off = self.n_u
        for r, k in zip(regions, self.kernels):  # global pressures first
            if k.mixed:
                self.p_offset[r.name] = off
                off += len(r.elements) * npe
        self.n_sys = off
        self.n_p = off - self.n_u  # global pressure unknowns (saddle point)
        for r, k in zip(regions, self.kernels):  # then the condensed ones
            if k.local:
                self.p_offset[r.name] = off
                off += len(r.elements) * npe
        self.n = off
        symmetric = self.symmetric
        # norm weights: pressure rows (m^3 of volume mismatch) scaled to force units
        # by mu / V_e^(1/3): the force the mismatch causes at shear stiffness
        self._weights = np.ones(self.n)
        for r, k in zip(regions, self.kernels):
            if k.mixed or k.local:
                kref = r.material.solid.mu
                vol = space.w[k.elems].sum(axis=1)
                o = self.p_offset[r.name]
                self._weights[o : o + len(k.elems) * npe] = np.repeat(kref / np.cbrt(vol), npe)
        # the linear system's unknowns from [u dofs (ndof) | global p]: T and the identity
        reduce = sp.block_diag([self._T, sp.identity(self.n_p, format="csr")], format="csr") if self.n_p else self._T
        blocks = []
        for r, k in zip(regions, self.kernels):
            blocks.append(k.local_index())
            if k.mixed:
                ed = space.edofs[k.elems]
                pd = ndof + (self.p_offset[r.name] - self.n_u) + np.arange(len(k.elems) * npe).reshape(-1, npe)
                shape = (len(ed), npe, ed.shape[1])
                blocks.append((np.broadcast_to(ed[:, None, :], shape), np.broadcast_to(pd[:, :, None], shape)))
                blocks.append((np.broadcast_to(pd[:, :, None], shape), np.broadcast_to(ed[:, None, :], shape)))
                blocks.append(
                    (
                        np.broadcast_to(pd[:, :, None], (len(pd), npe, npe)),
                        np.broadcast_to(pd[:, None, :], (len(pd), npe, npe)),
                    )
                )
        for load in self.follower_loads:  # load stiffness on the faces' elements
            ed = space.edofs[load.elements]
            shape = (len(ed), ed.shape[1], ed.shape[1])
            blocks.append((np.broadcast_to(ed[:, :, None], shape), np.broadcast_to(ed[:, None, :], shape)))
        self.pattern = SparsePattern(self.n_sys, reduce, blocks, upper=symmetric)

    def _build_dof_maps(self, ndof: int, couplings, ties) -> None:
        """``self.free`` (DOFs with an unknown of their own), ``n_u``, and the
        maps ``_T`` (ndof x n_u) and ``_Tg`` (ndof x n_fixed)."""
        free_mask = np.ones(ndof, dtype=bool)
        free_mask[self.fixed] = False
        rows, cols, vals = [], [], []  # W: DOF -> master DOFs
        for grp in couplings or []:
            grp = np.unique(np.asarray(grp, dtype=np.int64))
            if np.any(~free_mask[grp]):
                raise MeshError("a coupled DOF group contains fixed DOFs; prescribe the whole group instead")
            rows.append(grp[1:])
            cols.append(np.full(len(grp) - 1, grp[0]))
            vals.append(np.ones(len(grp) - 1))
        W = sp.csr_matrix(
            (
                np.concatenate(vals) if vals else np.zeros(0),
                (
                    np.concatenate(rows) if rows else np.zeros(0, int),
                    np.concatenate(cols) if cols else np.zeros(0, int),
                ),
            ),
            shape=(ndof, ndof),
        )
        if ties is not None:
            W = (W + sp.csr_matrix(ties)).tocsr()
        W.eliminate_zeros()
        slave = (np.diff(W.indptr) > 0) & free_mask  # a fixed DOF stays fixed
        masters = np.unique(W[np.nonzero(slave)[0]].indices)
        if np.any(slave[masters]):
            raise MeshError("a tied or coupled DOF is itself the master of another constraint")
        independent = free_mask & ~slave
        #: DOFs that follow a tie (read ``Loads.tie_offset`` there)
        self.tied = np.nonzero(slave)[0]
        self.free = np.nonzero(independent)[0]  # DOFs carrying an unknown of their own
        self.n_u = len(self.free)
        unknown = -np.ones(ndof, dtype=np.int64)
        unknown[self.free] = np.arange(self.n_u)
        fixed_pos = -np.ones(ndof, dtype=np.int64)
        fixed_pos[self.fixed] = np.arange(len(self.fixed))
        # T: identity on independent DOFs, W rows on tied DOFs (free masters)
        Ws = W[np.nonzero(slave)[0]].tocoo()
        s_rows = np.nonzero(slave)[0][Ws.row]
        m = Ws.col
        on_free = unknown[m] >= 0
        on_fixed = fixed_pos[m] >= 0
        self._T = sp.csr_matrix(
            (
                np.concatenate([np.ones(self.n_u), Ws.data[on_free]]),
                (
                    np.concatenate([self.free, s_rows[on_free]]),
                    np.concatenate([np.arange(self.n_u), unknown[m[on_free]]]),
                ),
            ),
            shape=(ndof, self.n_u),
        )
        self._Tg = sp.csr_matrix(
            (
                np.concatenate([np.ones(len(self.fixed)), Ws.data[on_fixed]]),
                (
                    np.concatenate([self.fixed, s_rows[on_fixed]]),
                    np.concatenate([np.arange(len(self.fixed)), fixed_pos[m[on_fixed]]]),
                ),
            ),
            shape=(ndof, len(self.fixed)),
        )
        self._TT = self._T.T.tocsr()

    # ------------------------------------------------------------------
    def expand(
        self, x: np.ndarray, prescribed: np.ndarray | None, tie_offset: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Full displacement vector (m) and all pressure coefficients (Pa) from ``x``
        (``prescribed``: values of the fixed DOFs, m; ``tie_offset``: offsets of
        the tied DOFs, a full-length vector, m).

        Parameters
        ----------
        x : numpy.ndarray, shape (n,)
            State vector.
        prescribed : numpy.ndarray or None, shape (n_fixed,)
            Values of the fixed DOFs, m (None: zero).
        tie_offset : numpy.ndarray or None, shape (ndof,)
            Offsets of the tied DOFs, m (None: none).

        Returns
        -------
        u : numpy.ndarray, shape (ndof,)
            Full displacement vector, m.
        pressures : numpy.ndarray, shape (n - n_u,)
            The pressure part of ``x`` (global, then condensed coefficients), Pa
            (a view of ``x``).

        Raises
        ------
        ValueError
            If ``tie_offset`` is not one value per DOF.
        """
        u = self._T @ x[: self.n_u]
        if prescribed is not None:
            u += self._Tg @ np.asarray(prescribed, dtype=float)
        if tie_offset is not None and len(self.tied):
            c = np.asarray(tie_offset, dtype=float)
            if c.shape != (self.space.ndof,):
                raise ValueError(f"tie_offset must have one value per DOF ({self.space.ndof}), got shape {c.shape}")
            u[self.tied] += c[self.tied]
        return u, x[self.n_u :]

    def displacement(self, x: np.ndarray, loads: Loads) -> np.ndarray:
        """Full displacement vector (m) of the state ``x`` under ``loads``
        (prescribed values and tie offsets included).

        Parameters
        ----------
        x : numpy.ndarray, shape (n,)
            State vector.
        loads : Loads
            Load state (its ``prescribed`` and ``tie_offset`` are used).

        Returns
        -------
        numpy.ndarray, shape (ndof,)
            Full displacement vector, m.
        """
        return self.expand(x, loads.prescribed, loads.tie_offset)[0]

    def compose(self, u: np.ndarray, pressures: np.ndarray) -> np.ndarray:
        """State vector from a full displacement vector (m; values on fixed
        DOFs ignored, coupled groups take their first DOF's value) and the
        pressure part (Pa).

        Parameters
        ----------
        u : numpy.ndarray, shape (ndof,)
            Full displacement vector, m (only the free DOFs are read).
        pressures : numpy.ndarray, shape (n - n_u,)
            Pressure coefficients, Pa, in the layout of :meth:`expand`.

        Returns
        -------
        numpy.ndarray, shape (n,)
            State vector ``[u_free, p_global, p_local]``.
        """
        return np.concatenate([u[self.free], pressures])

    def reduce_force(self, f: np.ndarray) -> np.ndarray:
        """``T^T f``: a full nodal vector (N) on the displacement unknowns
        (coupled and tied DOFs distributed to their masters), shape (n_u,) or (n_u, m).

        Parameters
        ----------
        f : numpy.ndarray, shape (ndof,) or (ndof, m)
            Full nodal vector(s), N.

        Returns
        -------
        numpy.ndarray, shape (n_u,) or (n_u, m)
            The vector(s) on the displacement unknowns, N.
        """
        return self._TT @ f

    def reduce_matrix(self, A: sp.spmatrix) -> sp.csr_matrix:
        """``T^T A T``: a full ``(ndof, ndof)`` matrix (N/m) on the displacement unknowns.

        Parameters
        ----------
        A : scipy.sparse matrix, shape (ndof, ndof)
            Full matrix over all DOFs: a stiffness, N/m (or a mass, kg).

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n_u, n_u)
            The matrix on the displacement unknowns, in the units of ``A``.
        """
        return (self._TT @ A @ self._T).tocsr()

    def expand_increment(self, du: np.ndarray) -> np.ndarray:
        """``T du``: full nodal increment (zero on fixed DOFs) from unknown increments.

        Parameters
        ----------
        du : numpy.ndarray, shape (n_u,) or (n_u, m)
            Increments of the displacement unknowns, m.

        Returns
        -------
        numpy.ndarray, shape (ndof,) or (ndof, m)
            Full nodal increment(s), m (no prescribed values or tie offsets).
        """
        return self._T @ du

    def pressure(self, x: np.ndarray, region: str) -> np.ndarray:
        """Pressure coefficients (Pa) of a hybrid region, shape (ne, npe).

        Parameters
        ----------
        x : numpy.ndarray, shape (n,)
            State vector.
        region : str
            Name of a hybrid region.

        Returns
        -------
        numpy.ndarray, shape (ne, npe)
            The region's element pressure coefficients, Pa (a view of ``x``).
        """
        k = self.kernels[[r.name for r in self.regions].index(region)]
        npe = pressure_dofs_per_element(self.space)
        o = self.p_offset[region]
        return x[o : o + len(k.elems) * npe].reshape(-1, npe)

    def initial_state(self) -> np.ndarray:
        """The state of the undeformed, unloaded body (zeros).

        Returns
        -------
        numpy.ndarray, shape (n,)
            Zero state vector.
        """
        return np.zeros(self.n)

    def norm(self, v: np.ndarray) -> float:
        """Norm of a residual-like vector with pressure rows (volume mismatch,
        m^3) scaled to force units (N) by ``mu / V_e^(1/3)``.

        Parameters
        ----------
        v : numpy.ndarray, shape (n,)
            Residual-like vector over the state (N on displacement rows, m^3 on
            pressure rows).

        Returns
        -------
        float
            Weighted Euclidean norm, N.
        """
        return float(np.linalg.norm(v * self._weights))

    # ------------------------------------------------------------------
    def evaluate(self, x: np.ndarray, loads: Loads, *, tangent: bool = True) -> Evaluation:
        """Energy, residual, linear-system tangent (if ``tangent``) and the
        load derivatives at the state ``x`` under ``loads``.

        Parameters
        ----------
        x : numpy.ndarray, shape (n,)
            State vector.
        loads : Loads
            Field channels, load scale, prescribed values, tie offsets and time
            step.
        tangent : bool, optional
            Assemble the linear-system matrix (default True).

        Returns
        -------
        Evaluation
            Energy (J), residual, tangent, load derivatives and the updated
            internal variables.
        """
        sp_ = self.space
        u, _ = self.expand(x, loads.prescribed, loads.tie_offset)
        f_int = np.zeros(sp_.ndof)
        f_abs = np.zeros(sp_.nnodes)
        df = {c: np.zeros(sp_.ndof) for c in self.channels}
        r_p = np.zeros(self.n - self.n_u)
        values = []
        condensed = []
        histories = {}
        e_mech = e_el = 0.0
        npe = pressure_dofs_per_element(sp_)
        for r, k in zip(self.regions, self.kernels):
            s = loads.s.get(r.channel, 0.0) if r.channel is not None else 0.0
            pk = self.pressure(x, r.name) if (k.mixed or k.local) else None
            if k.viscous:
                out = k.evaluate(u, s, pk, tangent=tangent, history=self.history[r.name], dt=loads.dt)
                histories[r.name] = out.history
            else:
                out = k.evaluate(u, s, pk, tangent=tangent)
            ed = sp_.edofs[k.elems]
            _scatter_add(f_int, ed, out.residual)
            _scatter_add(f_abs, sp_.element_nodes[k.elems], out.roundoff)
            if r.channel is not None:
                _scatter_add(df[r.channel], ed, out.residual_field)
            e_mech += out.energy
            e_el += s * out.energy_field
            if tangent:
                values.append(out.tangent)
            if k.mixed or k.local:
                K = r.material.solid.K
                Mp = np.einsum("eab,eb->ea", k.M, pk)
                rp = out.g - (Mp / K if np.isfinite(K) else 0.0)
                o = self.p_offset[r.name] - self.n_u
                r_p[o : o + len(k.elems) * npe] = rp.ravel()
                if k.mixed and tangent:
                    values += [out.Bp, out.Bp, -k.M / K if np.isfinite(K) else np.zeros_like(k.M)]
                if k.local:
                    condensed.append(_Condensed(ed, out.Bp, K * k.Minv, self.p_offset[r.name]))
        f_ext = loads.traction * self.dead_load
        e_ext = -float(f_ext @ u)
        f_follow = None
        for load in self.follower_loads:
            f_l, K_l = load.evaluate(u, tangent=tangent)
            f_follow = f_l if f_follow is None else f_follow + f_l
            if tangent:  # residual f_int - t f_ext: its derivative is -t dF/du
                K_l = -loads.traction * K_l
                values.append(0.5 * (K_l + K_l.transpose(0, 2, 1)) if self.symmetric else K_l)
        if f_follow is not None:
            f_ext = f_ext + loads.traction * f_follow  # (no potential energy: e_ext holds the dead loads only)
        residual = np.concatenate([self.reduce_force(f_int - f_ext), r_p])
        K_sys = self.pattern.assemble(values) if tangent else None
        energy = e_mech + e_el + e_ext
        for term in self.extra_terms:
            e_t, r_t, K_t = term(x, tangent)
            energy += e_t
            residual = residual + r_t
            if tangent and K_t is not None:
                K_sys = (K_sys + (sp.triu(K_t) if self.symmetric else K_t)).tocsr()
        zeros_p = np.zeros(self.n - self.n_u)
        dr_ds = {c: np.concatenate([self.reduce_force(v), zeros_p]) for c, v in df.items()}
        dead = self.dead_load if f_follow is None else self.dead_load + f_follow
        dr_dt = np.concatenate([-self.reduce_force(dead), zeros_p])
        return Evaluation(
            energy=energy,
            residual=residual,
            tangent=K_sys,
            dr_ds=dr_ds,
            dr_dtraction=dr_dt,
            internal_force=f_int,
            energy_parts={"mechanical": e_mech, "electric": e_el, "external": e_ext},
            force_scale=float(np.linalg.norm(f_abs)),
            condensed=condensed,
            history=histories,
        )

    def solve_increment(self, ev: Evaluation, solver, rhs: np.ndarray) -> np.ndarray:
        """Solve ``J dx = rhs`` for the full state increment, given ``solver``
        factorized with ``ev.tangent``. ``rhs`` has shape (n,) or (n, m).

        Locally condensed pressures: with ``[K_uu B^T; B -M/K] [du; dp] =
        [f_u; f_p]``, the system matrix is ``K_uu + K B^T M^-1 B``, the
        right-hand side ``f_u + B^T K M^-1 f_p`` and ``dp = K M^-1 (B du - f_p)``.

        Parameters
        ----------
        ev : Evaluation
            The evaluation whose tangent ``solver`` has factorized (its
            condensed-region data are used).
        solver : object
            A factorized linear solver with ``solve(b)`` (:mod:`deafem.solve.linear`).
        rhs : numpy.ndarray, shape (n,) or (n, m)
            Right-hand side(s) over the state (N on displacement rows, m^3 on
            pressure rows).

        Returns
        -------
        numpy.ndarray, shape (n,) or (n, m)
            State increment(s) ``dx`` (m on displacement rows, Pa on pressure
            rows), the shape of ``rhs``.
        """
        one = rhs.ndim == 1
        f = rhs[:, None] if one else rhs
        m = f.shape[1]
        ndof = self.space.ndof
        f_sys = f[: self.n_sys].copy()
        if ev.condensed:
            extra = np.zeros((ndof, m))
            for c in ev.condensed:
                ne, npe = c.B.shape[0], c.B.shape[1]
                fp = f[c.offset : c.offset + ne * npe].reshape(ne, npe, m)
                t = np.einsum("eab,ebm->eam", c.KMinv, fp)
                contrib = np.einsum("eax,eam->exm", c.B, t)
                for j in range(m):
                    extra[:, j] += np.bincount(c.edofs.ravel(), weights=contrib[:, :, j].ravel(), minlength=ndof)
            f_sys[: self.n_u] += self.reduce_force(extra)
        d_sys = solver.solve(f_sys[:, 0] if m == 1 else f_sys)
        d_sys = d_sys.reshape(self.n_sys, m)
        out = np.zeros((self.n, m))
        out[: self.n_sys] = d_sys
        if ev.condensed:
            du = self.expand_increment(d_sys[: self.n_u])
            for c in ev.condensed:
                ne, npe = c.B.shape[0], c.B.shape[1]
                fp = f[c.offset : c.offset + ne * npe].reshape(ne, npe, m)
                Bdu = np.einsum("eax,exm->eam", c.B, du[c.edofs])
                out[c.offset : c.offset + ne * npe] = np.einsum("eab,ebm->eam", c.KMinv, Bdu - fp).reshape(-1, m)
        return out[:, 0] if one else out


def _scatter_add(target: np.ndarray, edofs: np.ndarray, values: np.ndarray) -> None:
    """``target[edofs] += values`` with repeated indices summed (bincount)."""
    target += np.bincount(edofs.ravel(), weights=values.ravel(), minlength=target.size)
