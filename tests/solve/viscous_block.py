"""A one-element incompressible viscoelastic cube with symmetry planes (hex8, global pressure):
its homogeneous motion is that of a one-degree-of-freedom standard linear solid."""

import numpy as np
import skfem

from deafem.fem.boundary import dead_traction_load, face_facets
from deafem.fem.problem import Problem, Region
from deafem.fem.space import HexSpace
from deafem.materials import viscoelastic_elastomer

A = 1e-3  # m, edge


def viscous_block(mu_inf, branches, *, load=0.0):
    """(problem, top vertex z-DOF) of the cube ``[0, A]^3`` (incompressible, ``mu_inf`` Pa and
    Maxwell ``branches`` ``(mu_k, tau_k)``), held on its three symmetry planes; ``load`` is the
    dead normal traction on the top face at ``Loads.traction = 1`` (Pa)."""
    mesh = skfem.MeshHex.init_tensor(*[np.linspace(0, A, 2)] * 3)
    space = HexSpace(mesh, "hex8")
    mat = viscoelastic_elastomer(mu_inf, branches, K=np.inf)
    fixed = np.unique(
        np.concatenate(
            [space.dofs_of(space.nodes_where(lambda x, y, z, i=i: np.abs([x, y, z][i]) < 1e-12), [i]) for i in range(3)]
        )
    )
    problem = Problem(space, [Region("all", np.arange(space.nel), mat, "hybrid")], fixed, symmetric=True)
    top = face_facets(space, lambda x, y, z: np.abs(z - A) < 1e-12)
    problem.dead_load = dead_traction_load(space, top, (0.0, 0.0, load))
    corner = int(space.nodes_where(lambda x, y, z: (np.abs(x - A) + np.abs(y - A) + np.abs(z - A)) < 1e-12)[0])
    return problem, space, 3 * corner + 2


def homogeneous_velocity(problem, space, rate):
    """Velocity of the unknowns for the isochoric homogeneous motion with axial strain rate ``rate`` (1/s)."""
    X = space.node_coords  # (3, nnodes), m
    v = np.zeros(3 * X.shape[1])
    v[0::3], v[1::3], v[2::3] = -0.5 * rate * X[0], -0.5 * rate * X[1], rate * X[2]
    return problem.compose(v, np.zeros(problem.n - problem.n_u))[: problem.n_u]
