"""With ``exact_stability`` every converged load step is refactorized at the converged state before its
stability is read (docs/formulation.md §3.7): the last Newton factorization, of the
iterate before it, can miss a sign change next to a critical point."""

import numpy as np
from column_helpers import P_EULER, column
from test_bifurcation import run

from deafem.fem.problem import Loads
from deafem.solve.continuation import POLISH_GAIN, Continuation, ContinuationOptions, LoadPath, State
from deafem.solve.linear import make_solver
from deafem.solve.newton_iteration import NewtonOptions, newton


def test_the_stability_of_a_step_comes_from_its_own_state():
    _, problem, _, cont, states = run(1.05 * P_EULER, 21, bifurcation="primary", exact_stability=True)
    assert cont.stop_reason.startswith("target reached")
    assert [c.kind for c in cont.critical_points] == ["bifurcation"]
    assert states[-1].n_negative == 1
    # one factorization per Newton iteration and one per converged state
    iterations = sum(s.iterations for s in states[1:])
    assert cont.solver.timings.n_factorization >= iterations + len(states) - 1


def column_state(P_frac: float, rtol: float):
    """The column's state at ``P_frac * P_Euler`` from the undeformed guess by Newton to
    ``rtol``, as a continuation state, with the continuation that owns it."""
    _, problem, _ = column(P_EULER)
    cont = Continuation(
        problem, LoadPath(Loads(traction=0.0), Loads(traction=1.0)), make_solver("pardiso"), ContinuationOptions()
    )
    loads = Loads(traction=P_frac)
    res = newton(problem, loads, problem.initial_state(), cont.solver, options=NewtonOptions(rtol=rtol))
    assert res.converged
    return problem, cont, State(1, P_frac, res.x, res.evaluation, loads, res.iterations, "load", None, res.records)


def test_a_converged_state_is_polished_by_its_own_factorization():
    """The polish (one Newton correction with the converged state's own tangent,
    docs/formulation.md §3.7) is kept where it lowers the residual tenfold: a state
    converged loosely moves onto the tightly converged one; a state at the noise level
    is left as it is (its correction would be amplified round-off)."""
    problem, cont, loose = column_state(0.95, 1e-3)
    _, _, tight = column_state(0.95, 1e-13)
    n_u = problem.n_u
    err = lambda st: np.linalg.norm(st.x[:n_u] - tight.x[:n_u]) / np.linalg.norm(tight.x[:n_u])
    r_newton, e_newton = problem.norm(loose.evaluation.residual), err(loose)
    cont._exact_state(loose)
    assert cont.polished_states == 1
    assert problem.norm(loose.evaluation.residual) < POLISH_GAIN * r_newton
    assert err(loose) < 1e-3 * e_newton
    assert loose.n_negative == 0  # its stability was read from its own factorization
    x_tight = tight.x.copy()
    cont._exact_state(tight)
    assert cont.polished_states == 1 and np.array_equal(tight.x, x_tight)
