"""Charge-controlled pull-in of a plate stack with the potential solved (docs/protocols.md §7.13): a
1 x 1 mm one-cell plate (cover, two active tapes, cover; electrode over the whole plate), on symmetry
planes with its far faces held plane, so that it stretches equibiaxially. Voltage control stops at the
limit point of the stack, ``E0 = sqrt(H / H_a) sqrt(mu / eps) sqrt(2^(-2/3) - 2^(-8/3))`` (incompressible
layers, ``H / H_a = 2``); charge control passes it, its voltage peaks there and falls beyond, and the
states beyond the peak are unstable under voltage control in one more direction (the homogeneous
thinning) than under charge control."""

import math

import numpy as np
import pytest

from deafem.errors import ConvergenceError
from deafem.fem.space import HexSpace
from deafem.materials import elastomer, tape
from deafem.mesh import build_layered_plate
from deafem.plate.potential_plate import potential_plate_problem
from deafem.solve.linear import make_solver
from deafem.solve.potential_newton import _factorize_scaled, newton_potential

T = 50e-6  # tape
GAP = 2 * T
L = 1e-3
EL = elastomer()
EPS, MU = EL.dielectric.eps, EL.solid.mu


def _stack(control):
    geo = dict(length=L, width=L, active_length=L, active_width=L, cells=1, layers="resolved", active_elements=1,
               element_size=1e-3, edge_element_size=None, stiffeners={"kind": "none"}, model="full")  # fmt: skip
    plate = build_layered_plate(geo)
    space = HexSpace(plate.mesh, "hex20")
    X = space.node_coords
    fixed = np.concatenate([space.dofs_of(np.nonzero(np.abs(X[a]) < 1e-12)[0], [a]) for a in range(3)])
    ties = [space.dofs_of(np.nonzero(np.abs(X[a] - L) < 1e-12)[0], [a]) for a in range(2)]
    return potential_plate_problem(plate, EL, tape(), GAP, fixed=fixed, ties=ties, control=control)


def _unstable_under_voltage(pv, pc, st, solver):
    """Unstable directions of the charge-controlled state ``st`` seen as a voltage-controlled one."""
    u, phi = pc.problem.expand(st.x, st.loads)
    T_v = pv.problem.T
    xv = T_v.T @ np.concatenate([u, phi]) / np.maximum(np.asarray(T_v.sum(axis=0)).ravel(), 1)
    ev = pv.problem.evaluate(xv, {pv.channel: st.potentials[pc.channel]})
    _factorize_scaled(solver, ev.tangent)
    return int(solver.inertia()[1]) - int(pv.problem.is_potential.sum())


def _voltage_run(pv, step, cuts=4):
    """Equal voltage steps (nominal field ``step``), a failed step halved up to ``cuts`` times in a row
    (the step control of the ``curvature_vs_field`` solved model); the last converged field and the
    sub-step that failed."""
    E, x, dE = 0.0, None, step
    while True:
        try:
            x = newton_potential(pv.problem, pv.loads(E + dE), x, max_iterations=15, stability=False).x
            E += dE
        except ConvergenceError:
            if dE <= step / 2**cuts:
                return E, dE
            dE *= 0.5


def test_charge_control_passes_the_voltage_limit_point():
    pc, pv = _stack("charge"), _stack("voltage")
    assert pc.problem.electrodes[0].control == "charge" and pv.problem.electrodes[0].control == "voltage"
    solver = make_solver("auto", saddle_point=True)
    E_closed = math.sqrt(2.0 * MU / EPS * (2 ** (-2 / 3) - 2 ** (-8 / 3)))  # 31.57 MV/m
    # the charge path: parallel-plate charges of nominal fields 8, 16, ... 112 MV/m, secant predictor
    states, hist = [], []
    for k in range(1, 15):
        x0 = None if not hist else hist[-1] if len(hist) < 2 else 2 * hist[-1] - hist[-2]
        st = newton_potential(pc.problem, pc.charge_loads(8e6 * k, EPS), x0, max_iterations=15)
        hist.append(st.x)
        states.append(st)
    V = np.array([s.potentials[pc.channel] for s in states]) / GAP  # V / g, V/m
    q = np.array([s.charges[pc.channel] for s in states])
    assert np.all(np.diff(q) > 0.0)  # the charge is the load: it rises
    i = int(np.argmax(V))
    assert 2 <= i <= len(V) - 3  # an interior maximum: the path continues past it and the voltage falls
    assert np.all(np.diff(V[: i + 1]) > 0.0) and np.all(np.diff(V[i:]) < 0.0)
    # the peak: vertex of the parabola through the three samples around the largest
    a, b, _ = np.polyfit(np.arange(i - 1, i + 2), V[i - 1 : i + 2], 2)
    E_peak = float(np.polyval([a, b, _], -b / (2 * a)))
    # the incompressible closed form: K / mu = 1000 and the sampling are below 0.2 % (measured -0.034 %)
    assert E_peak == pytest.approx(E_closed, rel=2e-3)
    # voltage control stops there, within its last sub-step
    E_stop, dE = _voltage_run(pv, 4e6)
    assert E_peak - 2 * dE <= E_stop <= E_peak * (1 + 1e-3), (E_stop, E_peak, dE)
    # before the peak the charge and voltage controls see the same unstable directions; beyond it the
    # voltage-controlled state has one more (the homogeneous thinning the charge control holds)
    extra = [_unstable_under_voltage(pv, pc, s, solver) - s.unstable_directions for s in states]
    assert all(e == 0 for e in extra[: i - 1]) and all(e == 1 for e in extra[i + 1 :]), extra
