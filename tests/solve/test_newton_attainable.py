"""Newton on a prescribed-displacement step whose relative target lies below the
residual's round-off: it stops at the attainable level (1e-10 of the problem's
force scale, reactions included) and says so, instead of stalling and having the
step cut; an absolute tolerance scaled from the problem (``atol_scale``)."""

import numpy as np
import pytest
import skfem

from deafem.fem.problem import Loads, Problem, Region
from deafem.fem.space import HexSpace
from deafem.materials import Material, NeoHookean
from deafem.solve.linear import make_solver
from deafem.solve.newton_iteration import NewtonOptions, force_scale, newton


def stretched_block(free_rotation=False):
    mesh = skfem.MeshHex.init_tensor(*(np.linspace(0, 1e-2, 3),) * 3)
    space = HexSpace(mesh, "hex20")
    left = space.nodes_where(lambda x, y, z: x < 1e-12)
    right = space.nodes_where(lambda x, y, z: np.abs(x - 1e-2) < 1e-12)
    origin = space.nodes_where(lambda x, y, z: (x < 1e-12) & (y < 1e-12) & (z < 1e-12))
    # u_y of the node above the origin: no rigid rotation about x is left (a singular
    # tangent would turn residual noise into rotations and a zig-zagging residual)
    above = space.nodes_where(lambda x, y, z: (x < 1e-12) & (y < 1e-12) & (np.abs(z - 1e-2) < 1e-12))
    fixed = np.concatenate(
        [space.dofs_of(left, (0,)), space.dofs_of(right, (0,)), space.dofs_of(origin)]
        + ([] if free_rotation else [space.dofs_of(above, (1,))])
    )
    # the NumPy kernel: with a free rotation the iteration follows the round-off of the singular
    # tangent, and this scenario was built on that kernel's round-off (with the compiled kernel,
    # equal to 1e-16, the zig-zag of the free-rotation case diverges instead)
    problem = Problem(
        space, [Region("all", np.arange(space.nel), Material(NeoHookean(3e4, 3e7)), "hybrid")], fixed, kernel="numpy"
    )
    moving = np.searchsorted(problem.fixed, space.dofs_of(right, (0,)))

    def loads(stretch):
        g = np.zeros(len(problem.fixed))
        g[moving] = (stretch - 1.0) * 1e-2
        return Loads(prescribed=g)

    return problem, loads


def with_residual_noise(problem, level, rng):
    """The problem with noise of norm ``level`` x its force scale added to every residual
    (a residual whose round-off lies well above 1e-13 of the stress terms)."""
    evaluate = problem.evaluate

    def noisy(x, loads, tangent=True):
        ev = evaluate(x, loads, tangent=tangent)
        S = force_scale(problem, loads, ev)
        n = problem.n_u  # the force rows (N)
        ev.residual = ev.residual.copy()
        ev.residual[:n] += level * S * rng.standard_normal(n) / np.sqrt(n)
        return ev

    problem.evaluate = noisy
    return problem


@pytest.fixture
def short_step(rng):
    problem, loads = stretched_block()
    solver = make_solver("pardiso")
    x = newton(problem, loads(1.3), np.zeros(problem.n), solver).x
    problem = with_residual_noise(problem, 1e-11, rng)
    r_ref = problem.norm(problem.evaluate(x, loads(1.3 + 1e-9), tangent=False).residual)
    return problem, loads(1.3 + 1e-9), x, solver, r_ref


def test_short_prescribed_step_converges_to_the_attainable_level(short_step):
    problem, loads, x, solver, r_ref = short_step
    res = newton(problem, loads, x, solver, options=NewtonOptions(line_search="off", rtol=1e-8), r_ref=r_ref)
    assert res.converged, res.reason
    assert res.reason.startswith("converged to the attainable level")
    assert res.iterations <= 6  # measured 4: the residual sits on the noise plateau at once
    S = force_scale(problem, loads, res.evaluation)
    assert res.records[-1].residual_norm <= 1e-10 * S
    assert 1e-8 * r_ref < 1e-11 * S  # the relative target was below the noise


def test_without_the_attainable_level_the_step_stalls(short_step):
    problem, loads, x, solver, r_ref = short_step
    res = newton(
        problem, loads, x, solver, options=NewtonOptions(line_search="off", rtol=1e-8, attainable=0.0), r_ref=r_ref
    )
    assert not res.converged and res.reason.startswith("stalled")


def test_scaled_absolute_tolerance(short_step):
    problem, loads, x, solver, r_ref = short_step
    res = newton(
        problem, loads, x, solver, options=NewtonOptions(line_search="off", rtol=1e-8, atol_scale=1e-9), r_ref=r_ref
    )
    assert res.converged and res.reason == "converged"


def test_an_accepted_stagnating_iterate_holds_its_own_factorization(rng):
    """A singular tangent (here the block's free rigid rotation about x) turns the
    residual noise into large steps along the zero mode, and the residual zig-zags
    over orders of magnitude below 1e-10 of the force scale. Newton accepts it at the
    attainable level, and then factorizes the tangent of the accepted iterate: the
    inertia the caller reads belongs to that state, not to an earlier iterate (next
    to the wrinkling plate's critical point an earlier iterate's inertia hid two
    negative eigenvalues of the accepted state)."""
    problem, loads = stretched_block(free_rotation=True)
    solver = make_solver("pardiso")
    x = newton(problem, loads(1.3), np.zeros(problem.n), solver).x
    problem = with_residual_noise(problem, 1e-11, rng)
    step = loads(1.3 + 1e-9)
    r_ref = problem.norm(problem.evaluate(x, step, tangent=False).residual)
    res = newton(problem, step, x, solver, options=NewtonOptions(line_search="off", rtol=1e-8), r_ref=r_ref)
    norms = res.residual_norms
    assert max(norms) > 1e3 * min(norms)  # the zig-zag this test is about
    assert res.converged and res.reason.startswith("converged to the attainable level"), res.reason
    K = problem.evaluate(res.x, step, tangent=True).tangent
    held = solver.matrix
    assert abs(held - K).max() <= 1e-12 * abs(K).max()
