"""A layered plate mesh as a finite-element problem.

:class:`PlateSetup` gathers, as plain values, what turns a tagged
:class:`~deafem.mesh.PlateMesh` into a :class:`~deafem.fem.problem.Problem`:
the two materials, the element and formulation, the lateral supports, the
linear solver, optional viscous stabilization and the continuation
controls. The study kinds build one from their TOML configuration; scripts
build one directly.

Constraints of every plate problem (docs/protocols.md §7.1): the ``clamp``
boundary fixed in all components, ``u_y = 0`` on the ``symmetry`` plane of
a half model, and with ``lateral = "rollers"`` on the ``side`` faces
(plane strain across the plate). The ``active`` region carries the field
channel ``"field"``; the tape regions use the displacement formulation
(small strains, compressible), the elastomer regions the chosen one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import MeshError
from ..fem.problem import Problem, Region
from ..fem.space import HexSpace
from ..materials import Material, elastomer, tape
from ..mesh import PlateMesh
from ..solve.continuation import ContinuationOptions
from ..solve.linear import make_solver, solver_storage_is_upper
from ..solve.newton_iteration import NewtonOptions

__all__ = ["PlateSetup", "Stabilization", "plate_problem", "strip_tie", "FIELD_CHANNEL"]

#: name of the field channel that drives the ``active`` region of a plate
FIELD_CHANNEL = "field"


@dataclass(frozen=True)
class Stabilization:
    """Viscous stabilization settings (see :class:`~deafem.solve.stabilization.ViscousStabilization`).

    Attributes
    ----------
    fraction : float
        Dissipated-energy fraction of the first step that sets the damping factor.
    factor : float or None
        Damping factor (Pa) given directly instead.
    warn_fraction : float
        Cumulative dissipated / strain energy above which the run is flagged.
    """

    fraction: float = 2e-4
    factor: float | None = None
    warn_fraction: float = 0.05


@dataclass
class PlateSetup:
    """How a plate mesh becomes a problem, and how its paths are followed.

    Attributes
    ----------
    elastomer, tape : Material
        Materials of the elastomer regions (active, cover, border) and of the
        stiffener strips.
    element : str
        ``"hex20"`` (default) or ``"hex27"``.
    formulation : str
        ``"hybrid"`` (mixed u-p, default) or ``"displacement"`` for the elastomer.
    lateral : str
        ``"free"`` side faces, or ``"rollers"`` (``u_y = 0`` on them).
    linear_solver : str
        ``"auto"``, ``"pardiso"`` or ``"scipy"``.
    kernel : str or None
        Element kernel: ``"numba"``, ``"numpy"`` or None (numba when it imports);
        see :class:`~deafem.fem.kernel.RegionKernel`.
    stabilization : Stabilization or None
        Viscous stabilization added to every problem built.
    continuation : ContinuationOptions
        Step control (and the Newton settings in ``continuation.newton``).
    """

    elastomer: Material = field(default_factory=elastomer)
    tape: Material = field(default_factory=tape)
    element: str = "hex20"
    formulation: str = "hybrid"
    lateral: str = "free"
    linear_solver: str = "auto"
    kernel: str | None = None
    stabilization: Stabilization | None = None
    continuation: ContinuationOptions = field(default_factory=ContinuationOptions)

    def __post_init__(self):
        if self.element not in ("hex20", "hex27"):
            raise MeshError(
                f"plates need a quadratic element (hex20 or hex27), got {self.element!r}: "
                "hex8 locks in bending of the thin tape (docs/formulation.md §9)"
            )
        if self.lateral not in ("free", "rollers"):
            raise ValueError(f"lateral must be 'free' or 'rollers', got {self.lateral!r}")

    @property
    def newton(self) -> NewtonOptions:
        """The Newton settings of the continuation."""
        return self.continuation.newton

    @property
    def upper_storage(self) -> bool:
        """Whether the linear solver takes the upper triangle (PARDISO)."""
        return solver_storage_is_upper(self.linear_solver)

    def problem(self, plate: PlateMesh, extra_fixed: Callable[[HexSpace], np.ndarray] | None = None) -> Problem:
        """The plate's problem (with stabilization when configured).

        Parameters
        ----------
        plate : PlateMesh
            Tagged plate mesh.
        extra_fixed : callable, optional
            ``extra_fixed(space)`` returns more DOFs to constrain (e.g. a tied far edge).

        Returns
        -------
        Problem
        """
        problem = plate_problem(
            plate,
            self.elastomer,
            self.tape,
            element=self.element,
            formulation=self.formulation,
            lateral=self.lateral,
            symmetric=self.upper_storage,
            extra_fixed=extra_fixed,
            kernel=self.kernel,
        )
        if self.stabilization is not None:
            from ..solve.stabilization import ViscousStabilization

            s = self.stabilization
            problem.extra_terms.append(
                ViscousStabilization(problem, fraction=s.fraction, factor=s.factor, warn_fraction=s.warn_fraction)
            )
        return problem

    def solver(self, problem: Problem):
        """A new linear solver for a problem built by this setup.

        Parameters
        ----------
        problem : Problem
            The problem (its storage and pressure unknowns choose the solver).

        Returns
        -------
        object
            A linear solver of :func:`~deafem.solve.make_solver`, its storage
            matching the problem's.
        """
        solver = make_solver(self.linear_solver, saddle_point=problem.n_p > 0)
        if (solver.storage == "upper") != problem.symmetric:
            raise RuntimeError("problem storage does not match the linear solver")
        return solver


def plate_problem(
    plate: PlateMesh,
    elastomer: Material,
    tape: Material,
    *,
    element: str = "hex20",
    formulation: str = "hybrid",
    lateral: str = "free",
    symmetric: bool = True,
    channel: str = FIELD_CHANNEL,
    extra_fixed: Callable[[HexSpace], np.ndarray] | None = None,
    kernel: str | None = None,
) -> Problem:
    """The FE problem of a plate clamped on its ``clamp`` boundary (module docstring).

    Parameters
    ----------
    plate : PlateMesh
        Tagged mesh: regions ``active``, ``cover``, ``border``, ``stiffener_k``;
        boundaries ``clamp`` (and ``symmetry`` for a half model, ``side`` for rollers).
    elastomer, tape : Material
        Materials of the elastomer and of the strips.
    element : str
        ``"hex20"`` or ``"hex27"``.
    formulation : str
        Formulation of the elastomer regions: ``"hybrid"`` or ``"displacement"``.
    lateral : str
        ``"free"`` or ``"rollers"``.
    symmetric : bool
        Upper-triangular storage (PARDISO).
    channel : str
        Name of the field channel of the ``active`` region (segmented
        electrodes, ``plate.electrode_channels``, name their own channels).
    extra_fixed : callable, optional
        ``extra_fixed(space)`` returns more DOFs to constrain.
    kernel : str or None, optional
        Element kernel (``"numba"``, ``"numpy"``; None: numba when it imports).

    Returns
    -------
    Problem
        Its ``space`` and ``regions`` attributes hold the space and regions.
    """
    space = HexSpace(plate.mesh, element)
    regions: list[Region] = []
    # segmented electrodes: one region per electrode, driven by its own channel
    driven = plate.electrode_channels or {"active": channel}
    for name in (*driven, "cover", "border"):
        idx = plate.regions.get(name)
        if idx is not None and len(idx):
            regions.append(
                Region(
                    name, idx, elastomer, formulation, channel=driven.get(name), direction=tuple(plate.field_direction)
                )
            )
    for name in sorted(k for k in plate.regions if k.startswith("stiffener_")):
        if len(plate.regions[name]):
            regions.append(Region(name, plate.regions[name], tape, "displacement"))
    if not any(r.channel is not None for r in regions):
        raise MeshError("the plate has no 'active' region: nothing carries the field")
    if "clamp" not in plate.boundaries or not len(plate.boundaries["clamp"]):
        raise MeshError("the plate has no 'clamp' boundary")
    fixed = [space.dofs_of(space.facet_nodes(plate.boundaries["clamp"]))]
    if plate.half:
        if "symmetry" not in plate.boundaries:
            raise MeshError("a half model needs a 'symmetry' boundary")
        fixed.append(space.dofs_of(space.facet_nodes(plate.boundaries["symmetry"]), [1]))
    if lateral == "rollers":
        if "side" not in plate.boundaries:
            raise MeshError("lateral rollers need a 'side' boundary")
        fixed.append(space.dofs_of(space.facet_nodes(plate.boundaries["side"]), [1]))
    if extra_fixed is not None:
        fixed.append(np.asarray(extra_fixed(space), dtype=np.int64))
    return Problem(
        space,
        regions,
        np.unique(np.concatenate(fixed)),
        ties=strip_tie(plate, space),
        symmetric=symmetric,
        kernel=kernel,
    )


def strip_tie(plate: PlateMesh, space: HexSpace):
    """The multipoint-constraint matrix tying independently meshed strips to
    the face below them (``None`` for conforming meshes).

    Strips of ``plate_with_independent_strips`` are tied to the elastomer's
    top face; free-form stiffeners (``plate.stiffener_ties``) to the face of
    the region each names (the elastomer, or the tapes of the layer below,
    whose own ties are substituted: every tied DOF ends up on DOFs of its own,
    docs/design-3d.md §1.3).

    Parameters
    ----------
    plate : PlateMesh
    space : HexSpace

    Returns
    -------
    scipy.sparse.csr_matrix or None
        ``(ndof, ndof)`` tie matrix ``W`` (see :class:`~deafem.fem.problem.Problem`).
    """
    from ..fem.tie import surface_tie

    if plate.source == "independent_strips":
        el = plate.regions["elastomer"]
        top_z = plate.mesh.p[2, plate.mesh.t[:, el]].max(axis=0)
        z_if = float(top_z.max())
        masters = el[np.abs(top_z - z_if) <= 1e-9 * z_if]
        strip_nodes = np.unique(space.basis.element_dofs[:, plate.regions["stiffener"]].ravel())
        slaves = strip_nodes[np.abs(space.node_coords[2, strip_nodes] - z_if) <= 1e-9 * z_if]
        return surface_tie(space, slaves, masters)
    if not plate.stiffener_ties:
        return None
    import scipy.sparse as sp

    m = plate.mesh
    ztol = 1e-9 * plate.thickness
    W = sp.csr_matrix((space.ndof, space.ndof))
    tied_dof = np.zeros(space.ndof, dtype=bool)
    # lower layers first: their ties are complete when a layer above refers to them
    order = sorted(plate.stiffener_ties, key=lambda k: (plate.stiffener_ties[k][0] != "elastomer", k))
    done: set[str] = set()
    while order:
        ready = [k for k in order if all(b in done or b == "elastomer" for b in plate.stiffener_ties[k][0].split("+"))]
        if not ready:
            raise MeshError(f"stiffener ties refer to each other in a circle: {order}")
        for name in ready:
            target, z = plate.stiffener_ties[name]
            cand = np.concatenate([plate.regions[b] for b in target.split("+")])
            vz = m.p[2, m.t[:, cand]]
            masters = cand[np.any(np.abs(vz - z) <= ztol, axis=0)]
            nodes = np.unique(space.basis.element_dofs[:, plate.regions[name]].ravel())
            slaves = nodes[np.abs(space.node_coords[2, nodes] - z) <= ztol]
            Wk = surface_tie(space, slaves, masters)
            if tied_dof.any():
                # masters that are tied themselves: substitute their rows
                keep = sp.diags((~tied_dof).astype(float))
                Wk = (Wk @ keep + Wk @ sp.diags(tied_dof.astype(float)) @ W).tocsr()
            W = (W + Wk).tocsr()
            tied_dof[np.diff(Wk.indptr) > 0] = True
            done.add(name)
        order = [k for k in order if k not in done]
    W.eliminate_zeros()
    return W
