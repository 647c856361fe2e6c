"""The tied far edge of a plate (physics.md 7.2): its u_z DOFs, and the
release of a tied state onto the free plate."""

from __future__ import annotations

import numpy as np

from ..fem.problem import Loads
from ..solve.path import follow_path
from ..solve.stability import negative_eigenvalues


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
    n = negative_eigenvalues(free_solver, free)
    info["negative_eigenvalues"] = -1 if n is None else n
    return xe, info
