"""The tied far edge of a plate (physics.md 7.2): its u_z DOFs, the stroke
at which the tie force vanishes, and the release of a tied state onto the
free plate."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..fem.problem import Loads
from ..solve.newton import NewtonOptions, newton
from ..solve.path import follow_path
from ..solve.stability import negative_eigenvalues_or_unknown
from .fe_common import add_stabilization, make_linear_solver, storage_is_upper
from .plate import plate_problem

_log = logging.getLogger(__name__)


def edge_dofs(plate, space, which: str = "face") -> np.ndarray:
    """The u_z DOFs of the tied far edge: all nodes of the x = L face, or the
    nodes of its line at the laminate mid-thickness ``z_mid`` (``"midline"``)."""
    nodes = space.facet_nodes(plate.boundaries["far_edge"])
    if which == "midline":
        z = space.node_coords[2, nodes]
        nodes = nodes[np.abs(z - plate.z_mid) <= 1e-9 * max(plate.z_mid, 1e-12)]
        if not len(nodes):
            raise ValueError("no far-edge nodes at the laminate mid-thickness")
    return space.dofs_of(nodes, [2])


@dataclass
class TiedPlate:
    """A plate study's plate with the u_z of its far edge (``edge`` DOFs) tied to
    one prescribed stroke: space, problem and linear solver. ``mult`` doubles
    the force of a half model."""

    space: object
    problem: object
    solver: object
    edge: np.ndarray
    on_edge: np.ndarray     # which of problem.fixed are tied
    mult: float

    def prescribed(self, stroke: float) -> np.ndarray:
        """Prescribed values (m): ``stroke`` on the tied DOFs, 0 on the others."""
        return np.where(self.on_edge, stroke, 0.0)

    def loads(self, E: float, stroke: float) -> Loads:
        """Nominal field ``E`` (V/m) and the tie at ``stroke`` (m)."""
        return Loads(s={"field": E**2}, prescribed=self.prescribed(stroke))

    def force(self, ev) -> float:
        """Summed tie reaction of an evaluation (N, whole plate, toward the tape side)."""
        return -self.mult * float(ev.internal_force[self.edge].sum())


def tied_plate(cfg, plate, which: str = "midline") -> TiedPlate:
    """The :class:`TiedPlate` of a plate study ``cfg`` (materials, solver,
    supports; viscous stabilization added when configured), the edge tied as
    ``which`` (:func:`edge_dofs`)."""
    space, _, problem = plate_problem(plate, cfg.materials, cfg.solver, symmetric=storage_is_upper(cfg.solver),
                                      supports=cfg.supports, extra_fixed=lambda sp_: edge_dofs(plate, sp_, which))
    add_stabilization(cfg.solver, problem)
    edge = edge_dofs(plate, space, which)
    return TiedPlate(space, problem, make_linear_solver(cfg.solver, problem), edge, np.isin(problem.fixed, edge),
                     2.0 if plate.half else 1.0)


def release_tie(free, free_solver, tied, x, loads: Loads, edge: np.ndarray, nopt):
    """Release the tied state ``x`` (of problem ``tied`` under ``loads``): the
    edge reactions become dead loads on the ``free`` plate (same mesh and DOF
    numbering), scaled from 1 to 0 at the field of ``loads``. Returns
    ``(x_free, info)``: the free equilibrium reached (None if the unloading
    stopped) and ``info`` with the largest nodal edge load (N), the negative
    eigenvalues of the tangent there and why the unloading stopped."""
    ev = tied.evaluate(x, loads, tangent=False)
    dead = np.zeros_like(ev.internal_force)
    dead[edge] = ev.internal_force[edge]
    u, pr = tied.expand(x, loads.prescribed)
    zero = np.zeros(len(free.fixed))
    unload = lambda t: Loads(s=dict(loads.s), traction=t, prescribed=zero)
    saved = free.dead_load
    free.dead_load = dead
    try:
        xe, t, why = follow_path(free, free_solver, unload, free.compose(u, pr), 1.0, 0.0, 0.01, 0.1, nopt)
    finally:
        free.dead_load = saved
    info = {"largest_edge_load_N": float(np.abs(dead[edge]).max()),
            "stop_reason": "reached zero edge load" if why is None else f"unloading stopped at load factor {t:.4g}: {why}"}
    if why is not None:
        return None, info
    info["negative_eigenvalues"] = negative_eigenvalues_or_unknown(free_solver, free)
    return xe, info


def zero_force_stroke(problem, solver, at, force, s, f, xs, cfg, tol=1e-7):
    """The free stroke: root of the tie force F(delta) (``force(evaluation)``,
    N) by regula falsi on re-solved states (``at(delta)`` are the loads,
    ``cfg.solver`` the Newton settings), from the first bracketing pair of the solved curve (``s``
    ascending, states ``xs``); each solve starts from the linear interpolation
    of the bracket's states. Returns the stroke (m) and the state there, or
    (None, None) if F keeps its sign; the state is None if its solve failed."""
    idx = np.nonzero((f[:-1] > 0) & (f[1:] <= 0))[0]
    if not len(idx):
        return None, None
    i = int(idx[0])
    lo = (s[i], f[i], xs[i])
    hi = (s[i + 1], f[i + 1], xs[i + 1])
    if hi[1] == 0.0:
        return float(hi[0]), hi[2]
    d, x = lo[0], None
    for _ in range(40):
        d = lo[0] - lo[1] * (hi[0] - lo[0]) / (hi[1] - lo[1])
        t = (d - lo[0]) / (hi[0] - lo[0])
        res = newton(problem, at(d), (1 - t) * lo[2] + t * hi[2], solver,
                     options=NewtonOptions(rtol=cfg.solver.rtol, max_iter=cfg.solver.max_iterations))
        if not res.converged:
            _log.warning("free-stroke solve at %.6g m did not converge (%s)", d, res.reason)
            return float(d), None
        Fd, x = force(res.evaluation), res.x
        if abs(Fd) <= tol * max(abs(f[0]), 1e-30) or hi[0] - lo[0] <= 1e-12:
            return float(d), x
        if Fd > 0:
            lo = (d, Fd, res.x)
        else:
            hi = (d, Fd, res.x)
    return float(d), x
