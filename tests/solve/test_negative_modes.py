"""Negative eigenvalues classified into physical ones and spurious modes of the
hybrid element (docs/formulation.md §3.7): the Euler column above its critical
load (one physical mode the displacement cross-check reproduces), and a
plane-strain block compressed under a free face, meshed with one thick element
layer, where hybrid hex20 reports mesh-scale negative eigenvalues long before
the surface instability (stretch 0.544) while the displacement formulation
reports none."""

import numpy as np
import pytest
import skfem
from column_helpers import P_EULER, column

from deafem.fem.problem import Loads, Problem, Region
from deafem.fem.space import HexSpace
from deafem.materials import Material, NeoHookean
from deafem.solve import negative_modes
from deafem.solve.continuation import Continuation, ContinuationOptions, LoadPath
from deafem.solve.linear import PardisoSolver, make_solver, pardiso_available
from deafem.solve.negative_modes import classify_negative_modes
from deafem.solve.newton_iteration import NewtonOptions, newton
from deafem.solve.stability import trusted_negative_count

pytestmark = pytest.mark.skipif(not pardiso_available(), reason="needs PARDISO inertia")

MU = 1.0e4


def compressed_block(formulation, n=8, ratio=10.0):
    """(problem, loads(stretch)) of a unit square block (x, z) in plane strain
    (u_y = 0, one element of thickness 1 in y), compressed in x between sliding
    walls, on a sliding base, with its top z = 1 free; K/mu = ``ratio``."""
    mesh = skfem.MeshHex.init_tensor(np.linspace(0, 1, n + 1), np.linspace(0, 1, 2), np.linspace(0, 1, n + 1))
    space = HexSpace(mesh, "hex20")
    left = space.nodes_where(lambda x, y, z: x < 1e-12)
    right = space.nodes_where(lambda x, y, z: np.abs(x - 1) < 1e-12)
    base = space.nodes_where(lambda x, y, z: z < 1e-12)
    fixed = np.concatenate(
        [
            space.dofs_of(np.arange(space.nnodes), (1,)),
            space.dofs_of(left, (0,)),
            space.dofs_of(right, (0,)),
            space.dofs_of(base, (2,)),
        ]
    )
    problem = Problem(
        space, [Region("all", np.arange(space.nel), Material(NeoHookean(MU, ratio * MU)), formulation)], fixed
    )
    moving = np.searchsorted(problem.fixed, space.dofs_of(right, (0,)))

    def loads(stretch):
        g = np.zeros(len(problem.fixed))
        g[moving] = stretch - 1.0
        return Loads(prescribed=g)

    return problem, loads


def compressed_state(problem, loads, stretch, steps=8):
    """The block's state at ``stretch``, by Newton along a prescribed ramp, each
    step started from the volume-preserving homogeneous guess."""
    solver = make_solver("pardiso")
    X = problem.space.node_coords
    x = np.zeros(problem.n)
    for st in np.linspace(1.0, stretch, steps + 1)[1:]:
        u = np.zeros(problem.space.ndof)
        u[0::3], u[2::3] = (st - 1.0) * X[0], (1.0 / st - 1.0) * X[2]
        guess = problem.compose(u, x[problem.n_u :])
        res = newton(problem, loads(st), guess, solver, options=NewtonOptions(rtol=1e-10))
        assert res.converged, res.reason
        x = res.x
    return x


def test_column_mode_above_the_critical_load_is_physical():
    """Hybrid column at 1.05 P_Euler: one negative eigenvalue, reproduced by the
    displacement cross-check, counted physical."""
    _, problem, _ = column(P_EULER, formulation="hybrid")
    solver = make_solver("pardiso")
    x = np.zeros(problem.n)
    for lam in (0.5, 0.9, 1.05):
        x = newton(problem, Loads(traction=lam), x, solver, options=NewtonOptions(rtol=1e-10)).x
    v = classify_negative_modes(problem, x, Loads(traction=1.05), modes=True)
    assert (v.negative, v.physical, v.spurious, v.check_negative) == (1, 1, 0, 1)
    (m,) = v.modes
    assert m.overlap > 0.99  # the buckling mode is the cross-check's own
    assert not m.spurious
    assert m.wavelength_elements > 5  # a column-length mode, not a mesh-scale one


def test_spurious_modes_under_a_compressed_free_face():
    """At stretch 0.64 (the surface instability is at 0.544) the hybrid block has
    negative eigenvalues confined to the element layer under the free face; the
    displacement formulation at the same (homogeneous) state has none; all are
    counted spurious."""
    problem, loads = compressed_block("hybrid")
    x = compressed_state(problem, loads, 0.64)
    v = classify_negative_modes(problem, x, loads(0.64), modes=True)
    # measured: 6 negative eigenvalues, layer shares 0.90-0.99 (layer volume 0.125), overlap 0
    assert v.negative >= 3
    assert (v.physical, v.spurious, v.check_negative) == (0, v.negative, 0)
    assert all(m.layer_share > 0.8 and m.layer_volume == pytest.approx(1 / 8) for m in v.modes)
    assert all(m.overlap < 0.1 for m in v.modes)
    # independently: the displacement formulation's own tangent at that stretch
    dproblem, dloads = compressed_block("displacement")
    xd = compressed_state(dproblem, dloads, 0.64)
    s = PardisoSolver()
    s.factorize(dproblem.evaluate(xd, dloads(0.64), tangent=True).tangent)
    assert trusted_negative_count(s, dproblem).negative == 0
    # and the displacement formulation does reach the surface instability near 0.544
    xd = compressed_state(dproblem, dloads, 0.52)
    s.factorize(dproblem.evaluate(xd, dloads(0.52), tangent=True).tangent)
    assert trusted_negative_count(s, dproblem).negative > 0


def test_continuation_verdicts_use_the_physical_count():
    """Load control of the hybrid block to stretch 0.62 in steps of 0.019: the
    states past the spurious onset carry their spurious count (1, 3, 6), n_negative
    stays 0 and no bifurcation is reported; without the classification the same
    path stops at one. (With steps twice as long the step from 0.687 to 0.658
    leaves the homogeneous path along a spurious mode, where the cross-check
    reproduces two of the three negative eigenvalues: docs/verification.md.)"""
    problem, loads = compressed_block("hybrid")
    path = LoadPath(loads(1.0), loads(0.62))
    opt = ContinuationOptions(method="load", initial_step=0.05, max_step=0.05, adaptive=False, bifurcation="stop")
    cont = Continuation(problem, path, make_solver("pardiso"), opt)
    states = list(cont.run())
    assert cont.stop_reason.startswith("target reached"), cont.stop_reason
    assert all(s.n_negative == 0 for s in states)
    assert states[-1].n_spurious == states[-1].n_raw > 0
    summary = cont.stability_summary()
    assert summary["states_with_spurious"] >= 1 and summary["classified_states"] >= 1
    assert cont.critical_points == []
    raw = Continuation(
        problem,
        path,
        make_solver("pardiso"),
        ContinuationOptions(
            method="load", initial_step=0.05, max_step=0.05, adaptive=False, bifurcation="stop", classify_negative=False
        ),
    )
    list(raw.run())
    assert raw.stop_reason.startswith("bifurcation at load factor 0.8"), raw.stop_reason
    assert [c.kind for c in raw.critical_points] == ["bifurcation"]


def test_cross_check_bulk_modulus_is_capped():
    problem, _ = compressed_block("hybrid", n=2, ratio=1e4)
    assert negative_modes.check_bulk_moduli(problem) == {"all": pytest.approx(negative_modes.CHECK_BULK_RATIO * MU)}
    problem, _ = compressed_block("hybrid", n=2, ratio=3.0)
    assert negative_modes.check_bulk_moduli(problem) == {"all": pytest.approx(3.0 * MU)}


def test_negative_eigenpairs_reach_values_far_below_zero():
    """Three negative eigenvalues (-5, -3.7, -1.7) behind 30 small positive ones
    (0.1 .. 1.5) of a matrix whose diagonal median is 1e3: the first shift lies
    1e-5 below zero, and every shift-invert solve returns positive values nearest
    it. Moving the shift down by a fixed factor found only -1.7 (a bent hybrid
    block reported 2 of its 3 spurious modes physical that way); moving it past
    the reach of the values returned finds all three."""
    import scipy.sparse as sp

    from deafem.solve.negative_modes import negative_eigenpairs
    from deafem.solve.stability import lowest_eigenpairs

    diag = [-5.0, -3.7, -1.7] + list(np.linspace(0.1, 1.5, 30)) + [1e3] * 200
    K = sp.diags(diag).tocsr()
    vals, vecs = negative_eigenpairs(
        lambda kk, sh: lowest_eigenpairs(K, upper=False, k=kk, shift=sh), 3, 1e3, K.shape[0]
    )
    assert np.allclose(vals, [-5.0, -3.7, -1.7])
    assert np.allclose(np.abs(vecs[:3, :]), np.eye(3), atol=1e-8)


def test_state_stability_counts_spurious_modes_apart():
    """The report record of a state with spurious negative eigenvalues only: all counted
    spurious, none physical, none in the displacement cross-check (the column's stable and
    unstable records are in the two-mesh test below)."""
    block, loads = compressed_block("hybrid")
    xb = compressed_state(block, loads, 0.64)
    r = negative_modes.state_stability(block, xb, loads(0.64))
    assert r["negative"] >= 3 and r["physical"] == 0 and r["spurious"] == r["negative"]
    assert r["displacement_check_negative"] == 0


@pytest.mark.parametrize("nx", [21, 41])
def test_euler_column_verdicts_on_two_meshes(nx):
    """The hybrid column's stability on its mesh and one refinement along it: stable at
    0.95 P_Euler and one physical negative eigenvalue at 1.05 P_Euler (the discretized
    critical load is 0.74 % / 0.40 % above Euler's), each reproduced by the displacement
    cross-check."""
    _, problem, _ = column(P_EULER, formulation="hybrid", nx=nx)
    solver = make_solver("pardiso")
    x = np.zeros(problem.n)
    got = {}
    for lam in (0.5, 0.95, 1.05):
        x = newton(problem, Loads(traction=lam), x, solver, options=NewtonOptions(rtol=1e-10)).x
        got[lam] = negative_modes.state_stability(problem, x, Loads(traction=lam))
    assert got[0.95] == {"negative": 0, "physical": 0, "spurious": 0, "displacement_check_negative": 0}
    assert got[1.05] == {"negative": 1, "physical": 1, "spurious": 0, "displacement_check_negative": 1}
