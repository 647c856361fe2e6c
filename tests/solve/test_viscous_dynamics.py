"""Viscoelastic (Maxwell) dissipation in the generalized-alpha integrator (docs/dynamics.md
§5.6), on a one-element incompressible cube whose homogeneous motion is a one-DOF standard
linear solid: the massless limit is the quasi-static creep solver's curve, the free vibration
decays with the logarithmic decrement of the closed form, and the decrement converges in the
time step at first order (backward Euler internal variables)."""

import math

import numpy as np
from viscous_block import A, homogeneous_velocity, viscous_block

from deafem.fem.mass import mass_matrix
from deafem.fem.problem import Loads
from deafem.solve.linear import make_solver
from deafem.solve.quasistatic_time import QuasiStaticTimeStepper, TimeStepOptions
from deafem.solve.time_integration import GeneralizedAlpha, integrate

RHO, MU, MU1 = 960.0, 3.0e4, 1.5e3  # kg/m^3, Pa: a light branch, 5 % of the equilibrium spring
CASE = "incompressible viscoelastic cube, 1 mm, mu_inf 30 kPa + one Maxwell branch"


def sls_decrement(mu_inf, mu_1, tau, rho):
    """Logarithmic decrement and damped period (s) of the 1-DOF standard linear solid.

    The cube's isochoric homogeneous motion (axial strain e, lateral -e/2) has kinetic energy
    ``rho A^5 / 2 * de^2 / 2`` and stiffness ``3 mu A^3`` per spring, so with
    ``m = rho A^2 / 2``, ``k = 3 mu_inf``, ``k1 = 3 mu_1`` (per A^3) and the branch's internal
    strain q (``k1 (e - q) = k1 tau dq/dt``) the characteristic equation is
    ``(m s^2 + k)(1 + s tau) + k1 s tau = 0``: ``delta = 2 pi |Re s| / Im s`` of its
    oscillatory pair."""
    m, k, k1 = rho * A**2 / 2, 3 * mu_inf, 3 * mu_1
    s = next(r for r in np.roots([m * tau, m, (k + k1) * tau, k]) if r.imag > 0)
    return 2 * math.pi * -s.real / s.imag, 2 * math.pi / s.imag


def _peaks(t, y):
    """(time, value) of the local maxima of a sampled curve, by a parabola through three samples."""
    out = []
    for i in range(1, len(y) - 1):
        if y[i] > y[i - 1] and y[i] >= y[i + 1]:
            c = np.polyfit(t[i - 1 : i + 2] - t[i], y[i - 1 : i + 2], 2)
            tp = -c[1] / (2 * c[0])
            out.append((t[i] + tp, np.polyval(c, tp)))
    return np.array(out)


def test_massless_limit_is_the_quasi_static_creep_curve(verification):
    tau = 2.0
    problem, space, dof = viscous_block(MU, ((3 * MU, tau),), load=2.0e3)  # 2 kPa: strain 0.6 % to 1.6 %
    steps = TimeStepOptions(t_end=8.0, dt=0.25)
    stepper = QuasiStaticTimeStepper(
        problem, {}, make_solver("pardiso", saddle_point=True), steps, base=Loads(traction=1.0)
    )
    qs = list(stepper.run())
    creep = {round(s.t, 9): problem.displacement(s.x, Loads(traction=1.0))[dof] for s in qs if s.dt > 0}
    problem.reset_history()
    M = mass_matrix(problem, 1e-9)  # no inertia to speak of
    x0 = next(s.x for s in qs if s.t == 0 and s.step > 0)  # the instantaneous response to the load (dt = 0)
    # rho_inf = 0 puts the forces at the step's end, where backward Euler puts the internal variables
    dyn = list(
        integrate(problem, M, lambda t: Loads(traction=1.0), x0, t_end=8.0, dt=0.25, scheme=GeneralizedAlpha(0.0))
    )
    u = {round(s.t, 9): problem.displacement(s.x, s.loads)[dof] for s in dyn[1:]}
    assert sorted(u) == sorted(creep)
    diff = max(abs(u[t] - creep[t]) for t in u) / max(abs(v) for v in creep.values())
    verification(
        CASE + ", 2 kPa step, tau = 2 s",
        "massless dynamic run vs quasi-static creep curve (max over 32 steps, relative)",
        diff,
        tolerance=1e-8,
        mode="bound",
        doc="dynamics.md §5.6",
    )
    assert diff < 1e-8
    assert creep[8.0] > 1.5 * creep[0.25]  # it creeps: the branch relaxes over tau


def test_free_vibration_decrement_against_the_standard_linear_solid(verification):
    w0 = math.sqrt(6 * (MU + MU1) / (RHO * A**2))
    tau = 1 / w0  # the branch's loss peaks near the vibration frequency
    delta, Td = sls_decrement(MU, MU1, tau, RHO)
    problem, space, dof = viscous_block(MU, ((MU1, tau),))
    M = mass_matrix(problem, RHO)
    v0 = homogeneous_velocity(problem, space, 1e-5 * w0)  # axial strain amplitude ~1e-5: linear
    measured = {}
    for n in (50, 100):  # steps per damped period
        problem.reset_history()
        st = list(integrate(problem, M, lambda t: Loads(), np.zeros(problem.n), t_end=12 * Td, dt=Td / n, v0=v0))
        t = np.array([s.t for s in st])
        y = np.array([problem.displacement(s.x, Loads())[dof] for s in st])
        p = _peaks(t, y)
        p = p[p[:, 0] > 3 * Td]  # after the branch's non-oscillatory transient (rate ~ 1/tau)
        assert len(p) >= 8
        measured[n] = -np.polyfit(np.arange(len(p)), np.log(p[:, 1]), 1)[0]
        period = np.diff(p[:, 0]).mean()
        assert abs(period / Td - 1) < 2e-3
    for n in (50, 100):
        verification(
            CASE + ", tau = 1/omega",
            f"logarithmic decrement, {n} steps per period, vs the standard linear solid",
            measured[n],
            reference=delta,
            tolerance=0.07 if n == 50 else 0.035,
            doc="dynamics.md §5.6",
        )
    assert abs(measured[100] / delta - 1) < 0.035
    order = math.log2((measured[50] - delta) / (measured[100] - delta))
    verification(
        CASE + ", tau = 1/omega",
        "observed order of the decrement in the time step (50 -> 100 steps per period)",
        order,
        reference=1.0,
        tolerance=0.1,
        mode="absolute",
        doc="dynamics.md §5.6",
    )
    assert abs(order - 1.0) < 0.1  # backward Euler internal variables: first order
    extrapolated = 2 * measured[100] - measured[50]
    verification(
        CASE + ", tau = 1/omega",
        "decrement extrapolated to zero step (first order) vs the standard linear solid",
        extrapolated,
        reference=delta,
        tolerance=2e-3,
        doc="dynamics.md §5.6",
    )
    assert abs(extrapolated / delta - 1) < 2e-3
