"""Tip twist control through a DEA moment actuator.

The twist plant ``theta_tt - b theta_tyy - a theta_yy = M theta`` with the tip
moment ``M_tip`` enters the weak form through the tip flux
``f = (a theta_y + b theta_ty)(t, L) = a M_tip / (G J)`` (rad m/s^2;
``a = GJ/I_p``, Kelvin-Voigt form of the tip condition, controllers.md §3).
The law (33)/(41') of :class:`~deafem.control.twist_tip.TipLoop` gives the
commanded flux ``f_c``; the moment actuator is an antagonistic pair of DEA
force actuators pushing on the section at the lever arm ``d`` on either side of
the twist axis (``M_tip = d (F_A - F_B)``, stroke of A ``d theta(L)``). So the
layout gain is ``a d / GJ`` (flux per newton) and the stroke is
``d theta(t, L)``. The realized flux ``f_r`` drives the plant; the controller
state ``u = theta_y(L)`` then obeys ``b u' + a u = f_r``.

The law's root-flux term is measured pointwise (``a theta_y(0) + b theta_ty(0)``
of the discrete profile); the "consistent" measurement of TipLoop solves an
algebraic loop through the plant's own input, which no longer holds once
the actuator sits between the law and the plant. Units: SI (rad, m, s, N).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..control.twist_tip import TipLoop
from .actuator import ActuatorModel


class CoupledTipLoop:
    """``TipLoop`` (pointwise measurement) with the moment actuator ``actuator``;
    state ``[q, q', u, (Mhat), x_actuator]``; ``lever`` (m): the arm ``d``."""

    def __init__(self, loop: TipLoop, actuator: ActuatorModel, lever: float):
        if loop.measurement != "pointwise":
            raise ValueError("the coupled tip loop needs TipLoop(measurement='pointwise')")
        if loop.output != "lift":
            raise ValueError("the coupled tip loop drives the lift output int theta dy")
        if not lever > 0:
            raise ValueError("lever arm must be positive (m)")
        self.loop, self.actuator, self.lever = loop, actuator, float(lever)
        self.nl = loop.n_state
        self.n_states = self.nl + actuator.n_states

    def initial_state(self, Mhat0: float = 0.0) -> np.ndarray:
        """Beam at rest, ``u = 0``, ``Mhat = Mhat0`` (adaptive), actuator at rest."""
        x = np.zeros(self.nl)
        if self.loop.adaptive is not None:
            x[-1] = Mhat0
        return np.concatenate([x, self.actuator.initial_state()])

    def _evaluate(self, t, x, count=True):
        lp, op = self.loop, self.loop.op
        n = op.n
        X = x[: self.nl, None]
        Mhat = X[2 * n + 1] if lp.adaptive is not None else None
        f_c = float(lp._flux(t, X, Mhat)[0])
        stroke = self.lever * float(op.e_tip @ x[:n])
        ev = self.actuator.evaluate(x[self.nl:], f_c, stroke=stroke, count=count)
        return f_c, ev, Mhat

    def rhs(self, t, x):
        """``x'`` at time ``t`` (s)."""
        lp, op = self.loop, self.loop.op
        n = op.n
        f_c, ev, Mhat = self._evaluate(t, x)
        q, v, u = x[:n], x[n:2 * n], x[2 * n]
        acc = op.accel(q, v) + lp.beta * ev.u
        parts = [v, acc, [(ev.u - op.a * u) / op.b]]
        if lp.adaptive is not None:
            e, ed = lp.error(t, x[: self.nl, None])
            H = lp.reference.derivs(t)[0]
            parts.append(lp.adaptive.rate(Mhat, e, ed, H))
        parts.append(ev.dx)
        return np.concatenate([np.ravel(p) for p in parts])

    def simulate(self, t_eval, x0=None, *, rtol: float = 1e-8, atol: float = 1e-11) -> dict:
        """Integrate with Radau (finite-difference Jacobian); returns ``t``, states ``X``,
        error ``e`` (rad m), commanded and realized flux (rad m/s^2), tip moment (N m),
        fields, voltages and the clipping / slewing flags."""
        self.actuator.reset_counts()
        t_eval = np.asarray(t_eval, dtype=float)
        x0 = self.initial_state() if x0 is None else np.asarray(x0, dtype=float)
        sol = solve_ivp(self.rhs, (t_eval[0], t_eval[-1]), x0, method="Radau", t_eval=t_eval, rtol=rtol, atol=atol)
        if sol.status != 0:
            raise RuntimeError(f"coupled twist integration failed: {sol.message}")
        counts = dict(self.actuator.counts)
        X = sol.y.T
        n_act = self.actuator.layout.n_actuators
        f_c, f_r = np.empty(t_eval.size), np.empty(t_eval.size)
        Ec, Ea = np.empty((t_eval.size, n_act)), np.empty((t_eval.size, n_act))
        clip, slew = np.zeros(t_eval.size, bool), np.zeros(t_eval.size, bool)
        for i, (tk, xk) in enumerate(zip(sol.t, X)):
            fc, ev, _ = self._evaluate(tk, xk, count=False)
            f_c[i], f_r[i], Ec[i], Ea[i], clip[i], slew[i] = fc, ev.u, ev.fields_commanded, ev.fields_applied, \
                ev.clipped, ev.slewing
        n = self.loop.op.n
        lift = X[:, :n] @ self.loop.c
        H = np.array([self.loop.reference.derivs(tk)[0] for tk in sol.t])
        return {"t": sol.t, "X": X, "lift": lift, "H": H, "e": lift - H, "f_c": f_c, "f_r": f_r,
                "fields_commanded": Ec, "fields_applied": Ea, "voltages": self.actuator.layout.map.voltage(Ea),
                "clipped": clip, "slewing": slew, "diverged": False, "rhs_counts": counts, "nfev": int(sol.nfev)}
