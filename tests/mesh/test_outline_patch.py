"""Patch test on the outline-following mesh (docs/design-3d.md §1.2): a plate with angled and
polygonal stiffeners meshed conforming on an unstructured quadrilateral plan, the in-plane
displacement of every lateral face prescribed as one homogeneous in-plane deformation, the
thickness free. The exact solution is piecewise homogeneous (each material its own stretch
through the thickness), which the hex20 elements of a distorted plan mesh hold exactly: the FE
solution must reproduce it to round-off."""

import numpy as np
import pytest

from deafem.fem.problem import Loads, Problem, Region
from deafem.fem.space import HexSpace
from deafem.materials import elastomer, tape
from deafem.mesh import build_layered_plate
from deafem.solve.linear import make_solver
from deafem.solve.newton_iteration import NewtonOptions, newton

GEOMETRY = {
    "length": "10 mm",
    "width": "8 mm",
    "active_length": "10 mm",  # no border: fewer close outlines, a small fast mesh
    "active_width": "8 mm",
    "cells": 1,
    "element_size": "3 mm",
    "active_elements": 1,  # one element layer per layer: the exact state is linear through each
    "stiffener_elements": 1,
    "edge_element_size": None,
    "plan": "outline",
}
H = np.array([[0.03, 0.01], [-0.005, -0.02]])  # in-plane displacement gradient (finite strain)


def lateral_nodes(space, plate):
    m = plate.mesh
    facets = m.boundary_facets()
    fp = m.p[:, m.facets[:, facets]]
    return space.facet_nodes(facets[np.ptp(fp[2], axis=0) > 0])


@pytest.mark.parametrize(
    "shape",
    [
        {"name": "diagonal", "centre": ["5 mm", "4 mm"], "length": "7 mm", "width": "2 mm", "angle": "30 deg"},
        # the other two take minutes each with the direct solver on a shared machine: slow
        pytest.param({"name": "crossing", "width": "2 mm", "angle": "-40 deg", "clip": True}, marks=pytest.mark.slow),
        pytest.param(
            {"name": "polygon", "vertices": [["2 mm", "1 mm"], ["8 mm", "2 mm"], ["6 mm", "6 mm"], ["3 mm", "5 mm"]]},
            marks=pytest.mark.slow,
        ),
    ],
)
def test_outline_mesh_reproduces_the_homogeneous_in_plane_state(shape, verification):
    plate = build_layered_plate({**GEOMETRY, "stiffeners": {"kind": "shapes", "shapes": [shape]}})
    assert plate.source == "outline_plan" and not plate.stiffener_ties
    space = HexSpace(plate.mesh, "hex20")
    regions = [
        Region("elastomer", plate.regions["elastomer"], elastomer(), "hybrid"),
        Region("tape", plate.regions["stiffener"], tape(2e9, 0.35), "displacement"),
    ]
    X = space.node_coords
    corner = np.nonzero(np.all(np.abs(X) < 1e-12, axis=0))[0]
    fixed = np.sort(np.concatenate([space.dofs_of(lateral_nodes(space, plate), [0, 1]), space.dofs_of(corner, [2])]))
    values = np.zeros(space.ndof)
    affine = H @ X[:2]
    values[0::3], values[1::3] = affine[0], affine[1]
    problem = Problem(space, regions, fixed, symmetric=False)
    x0 = problem.compose(values, np.zeros(problem.n - problem.n_u))
    res = newton(
        problem,
        Loads(prescribed=values[problem.fixed]),
        x0,
        make_solver("scipy"),
        options=NewtonOptions(rtol=1e-15, max_iter=40, stall_iterations=0),
    )
    assert res.converged, res.reason
    u, _ = problem.expand(res.x, values[problem.fixed])
    U = u.reshape(-1, 3)
    scale = np.abs(U).max()
    err_plane = np.abs(U[:, :2].T - affine).max() / scale
    errs = []
    for name in ("elastomer", "stiffener"):
        nodes = np.unique(space.element_nodes[plate.regions[name]])
        z, w = X[2, nodes], U[nodes, 2]
        A = np.column_stack([np.ones_like(z), z])
        coef, *_ = np.linalg.lstsq(A, w, rcond=None)
        errs.append(np.abs(A @ coef - w).max() / scale)
    what = f"outline-mesh patch test ({shape['name']}), stiffener conforming"
    verification(
        what,
        "in-plane displacement vs homogeneous field (max error / max |u|)",
        err_plane,
        tolerance=1e-9,
        doc="design-3d.md §1.2",
    )
    verification(
        what,
        "through-thickness displacement vs piecewise linear (max error / max |u|)",
        max(errs),
        tolerance=1e-9,
        doc="design-3d.md §1.2",
    )
    print(shape["name"], space.ndof, err_plane, errs)
    assert err_plane < 1e-9
    assert max(errs) < 1e-9
    assert np.abs(U[:, 2]).max() > 1e-8  # the plate did thin: a real through-thickness state
