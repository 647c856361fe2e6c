"""Boundary data: nodal forces of dead tractions and DOF sets of faces."""

from __future__ import annotations

import numpy as np
import skfem

from .space import ELEMENTS, HexSpace


def dead_traction_load(space: HexSpace, facets: np.ndarray, traction) -> np.ndarray:
    """Full nodal force vector (N) of a uniform nominal (reference-area)
    traction ``traction`` (3 components, Pa) on the given boundary facets."""
    fb = skfem.FacetBasis(space.mesh, ELEMENTS[space.element](), facets=np.asarray(facets),
                          intorder=2 * 3)
    ones = skfem.LinearForm(lambda v, w: v).assemble(fb)     # int N_a dA (m^2)
    if ones.shape[0] != space.nnodes:
        raise RuntimeError("facet basis numbering differs from the displacement space")
    f = np.zeros(space.ndof)
    t = np.asarray(traction, dtype=float)
    for i in range(3):
        f[i::3] = ones * t[i]
    return f


def face_facets(space: HexSpace, predicate) -> np.ndarray:
    """Boundary facet indices whose midpoints ``(x, y, z)`` satisfy ``predicate``."""
    m = space.mesh
    return m.facets_satisfying(lambda x: predicate(x[0], x[1], x[2]), boundaries_only=True)
