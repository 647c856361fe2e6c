"""Adaptive time steps of the generalized-alpha integrator (docs/dynamics.md §5.5) on a
damped linear 2-DOF oscillator under a rectangular load pulse, against its exact response
(matrix exponential): the run meets its displacement tolerance, the error falls in
proportion to the tolerance, fewer steps than a constant step of the same accuracy, the
pulse's edges landed on exactly, and Newton failures cut the step."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from linear_oscillators import LinearSystem, exact_response, pulse_loads

from deafem.errors import ConvergenceError
from deafem.solve.linear import make_solver
from deafem.solve.time_integration import AdaptiveSteps, GeneralizedAlpha, error_estimate, integrate

M = np.diag([1.0, 0.5])  # kg
K = np.array([[4000.0, -100.0], [-100.0, 100.0]])  # N/m: 2.22 and 10.07 Hz
C = 0.2 * M + 0.016 * K  # damping ratios 0.12 and 0.51
F = np.array([0.0, 1.0])  # N per unit load
T_ON, T_OFF, T_END = 0.3, 0.8, 6.0  # s
CASE = "2-DOF oscillator (2.22 and 10.07 Hz, damping ratios 0.12 and 0.51), 1 N pulse 0.3-0.8 s, 6 s"


def run(problem=None, **kw):
    """(states, max displacement error against the exact response over the accepted steps, m)."""
    loads, before, pieces = pulse_loads(T_ON, T_OFF)
    states = list(
        integrate(
            problem or LinearSystem(K, F),
            sp.csr_matrix(M),
            loads,
            np.zeros(2),
            t_end=T_END,
            damping=sp.csr_matrix(C),
            solver=make_solver("scipy"),
            breakpoints=[T_ON, T_OFF],
            loads_before=before,
            **kw,
        )
    )
    t = np.array([s.t for s in states])
    x = np.array([s.x for s in states])
    return states, float(np.abs(x - exact_response(M, C, K, F, pieces, t)).max())


@pytest.mark.parametrize("rho", [1.0, 0.8])
def test_adaptive_run_meets_its_tolerance_and_lands_on_the_edges(rho, verification):
    errors = {}
    for tol in (1e-4, 1e-5):
        states, err = run(dt=1e-3, scheme=GeneralizedAlpha(rho), adaptive=AdaptiveSteps(tol, 1e-7, 0.5))
        errors[tol] = err
        verification(
            CASE,
            f"max displacement error over the run, tolerance {tol:g} m, rho_inf = {rho}",
            err,
            tolerance=tol,
            unit="m",
            mode="bound",
            doc="dynamics.md §5.5",
        )
        assert err <= tol
        times = [s.t for s in states]
        assert T_ON in times and T_OFF in times and times[-1] == T_END  # exactly, not nearly
        assert all(s.error <= tol * (s.t - p.t) / T_END * (1 + 1e-12) for p, s in zip(states, states[1:]))
    order = math.log10(errors[1e-4] / errors[1e-5])  # error proportional to the tolerance: 1
    verification(
        CASE,
        f"observed order of the error in the tolerance (1e-4 -> 1e-5 m), rho_inf = {rho}",
        order,
        reference=1.0,
        tolerance=0.2,
        mode="absolute",
        doc="dynamics.md §5.5",
    )
    assert abs(order - 1.0) < 0.2


def test_fewer_steps_than_a_constant_step_of_the_same_accuracy(verification):
    states, err = run(dt=1e-3, adaptive=AdaptiveSteps(1e-4, 1e-7, 0.5))
    attempts = len(states) - 1 + sum(s.rejected for s in states)
    steps = np.diff([s.t for s in states])
    assert steps.max() > 20 * steps.min()  # short after the edges, long in the decayed tail
    _, err_fixed = run(dt=T_END / attempts)
    verification(
        CASE,
        f"error of {attempts} constant steps over that of as many adaptive attempts (tolerance 1e-4 m)",
        err_fixed / err,
        tolerance=2.0,
        mode="at_least",
        doc="dynamics.md §5.5",
    )

    assert err_fixed > 2.0 * err
    _, err_fixed_2 = run(dt=T_END / (1.5 * attempts))
    assert err_fixed_2 > err  # even 1.5 times as many constant steps are less accurate


def test_constant_steps_land_on_breakpoints_too():
    states, err = run(dt=0.07)
    times = [s.t for s in states]
    assert T_ON in times and T_OFF in times and times[-1] == T_END
    assert np.allclose(np.diff([t for t in times if t < T_ON]), 0.07)


def test_newton_failure_cuts_the_step():
    failing = LinearSystem(K, F, fail_above=0.03)  # a NaN residual for any step longer than 30 ms
    states, err = run(failing, dt=0.05, adaptive=AdaptiveSteps(1e-4, 1e-5, 0.5))
    steps = np.diff([s.t for s in states])
    assert steps.max() <= 0.03 and sum(s.rejected for s in states) > 0 and err <= 1e-4
    with pytest.raises(ConvergenceError, match="smallest step"):
        run(failing, dt=0.05, adaptive=AdaptiveSteps(1e-4, 0.04, 0.5))
    with pytest.raises(ConvergenceError):  # constant steps: a failure ends the run
        run(failing, dt=0.05)


def test_error_estimate_and_controls():
    s = GeneralizedAlpha(1.0)
    assert error_estimate(s, 0.1, np.zeros(2), np.array([1.0, -3.0])) == pytest.approx((0.25 - 1 / 6) * 0.01 * 3)
    a = AdaptiveSteps(1e-4, 1e-6, 1.0)
    assert a.factor(0.0, 0.1, 1.0) == a.grow and a.factor(1.0, 0.1, 1.0) == a.shrink
    assert a.factor(1e-5 / 4, 0.1, 1.0) == pytest.approx(0.9 * 2)
    for bad in ((0.0, 1e-6, 1.0), (1e-4, 0.0, 1.0), (1e-4, 2.0, 1.0), (math.inf, 1e-6, 1.0)):
        with pytest.raises(ValueError):
            AdaptiveSteps(*bad)
