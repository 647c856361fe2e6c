"""The coupled studies: DEA actuators (maps from FE run folders) in the loop of
the beam PDE controllers.

* ``bending_tracking``: the tip-force law (74) and the tracking DPO design
  ``H = LP/G_c(0)`` (root slope) on a host beam, with the DEA in the loop and
  with the ideal actuator; tracking errors, field and voltage histories,
  saturation time, margins; optionally a sweep of the actuator time constant.
* ``twist_tip``: tip twist control (33)/(41') through a DEA moment actuator
  (an antagonistic pair of force actuators at a lever arm).
* ``amplitude``: the largest sinusoidal reference amplitude each actuator can
  track within the rms error target (bracketing and bisection).
* ``chain``: a chain of DEA cells as a distributed actuator against boundary
  actuation by one end cell (:mod:`deafem.coupled.chain`).

Every study writes data.csv (units in the column names), summary.json and
plots. Units: SI (m, s, N, rad, V/m, V).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..config.base import Length, StrictModel, Time
from ..control.bending_loop import DPOLoop
from ..control.bending_planners import tip_force_planner
from ..control.bending_study_tools import sinusoid_exo, tracking_metrics
from ..control.bending_tf import lowpass_dpo_controller
from ..control.plotting import plot_time_histories
from ..control.study_tools import Discretization
from ..control.twist_plant import Reference, TwistOperator
from ..control.twist_tip import AdaptiveLaw, TipLoop, TipTrackingLaw
from ..errors import ConfigError
from .actuator import Layout, saturation_statistics
from .bending import CoupledDPOLoop, actuator_summary
from .chain import CONFIGURATIONS, CellChain, ChainLoop, ChainLQR
from .sources import ActuatorSource, ActuatorSpec, resolve
from .specs import DynamicsSpec, LayoutSpec, ObserverGains, PhysicalBeam, SearchSpec, largest_amplitude
from .twist import CoupledTipLoop

UNIT_OF_INPUT = {"tip_force": ("per_m2", "tip input u = xi_yyy(L) (1/m^2)"),
                 "root_slope": ("rad", "root slope u (rad)")}


# =========================================================================== bending designs
class TipDesignSpec(StrictModel):
    """Tip-force law (74): DPO gain ``p`` (1/m^4; p L^4 = 1 for L = 0.1 m) and output map."""

    p: float = 1.0e4
    output_map: Literal["consistent", "as_published"] = "consistent"


class RootDesignSpec(StrictModel):
    """Tracking DPO design ``H = LP/G_c(0)`` (root slope): gain ``p`` (1/m^4), low-pass
    cut-off ``omega_f`` (rad/s), order and kind (controllers issue, control_fig7_tracking)."""

    p: float = 0.0
    omega_f: float = Field(24.5, gt=0)
    order: Literal[2, 3] = 3
    kind: Literal["butterworth", "type2"] = "type2"


class BendingDesigns(StrictModel):
    """The designs to run (a table left out, or set to None, is skipped)."""

    tip74: TipDesignSpec | None = TipDesignSpec()
    tf_root_slope: RootDesignSpec | None = RootDesignSpec()

    def build(self, beam: PhysicalBeam) -> list[tuple]:
        """``(name, controller, p, input)`` of each design."""
        out = []
        if self.tip74 is not None:
            out.append(("tip74", tip_force_planner(beam.L, beam.a_b, beam.b_b, self.tip74.p, self.tip74.output_map),
                        self.tip74.p, "tip_force"))
        if self.tf_root_slope is not None:
            r = self.tf_root_slope
            out.append(("tf_root_slope", lowpass_dpo_controller(beam.L, beam.a_b, beam.b_b, r.p, r.omega_f, r.order,
                                                                "root_slope", r.kind), r.p, "root_slope"))
        if not out:
            raise ConfigError("designs: no design selected")
        return out


class BendingReference(StrictModel):
    """Reference ``R0 sin(omega t)`` (m, rad/s) at the tip, uniform load per unit mass
    ``load`` (m/s^2; the beam starts at rest in its loaded equilibrium), horizon,
    output step and the steady window (last ``steady_periods`` periods)."""

    R0: Length = Field(2.0e-3, gt=0)
    omega: float = Field(2.45, gt=0)
    load: float = 0.0
    t_end: Time = Field(30.0, gt=0)
    dt_out: Time = Field(0.01, gt=0)
    steady_periods: float = Field(2.0, gt=0)
    diverge_factor: float = Field(100.0, gt=1)

    def horizon(self):
        """Output times (s) and start of the steady window (s)."""
        t = np.arange(0.0, self.t_end + 0.5 * self.dt_out, self.dt_out)
        return t, self.t_end - self.steady_periods * 2 * np.pi / self.omega


def bending_actuator(source: ActuatorSource, input: str, beam: PhysicalBeam, layout: LayoutSpec,
                     dynamics: DynamicsSpec, time_constant: float | None = None):
    """The actuator model driving ``input``: the blocking-force line (tip force,
    ``u = -F/EI``) or the end rotation of the plate (root slope, ``u = angle``)."""
    if input == "tip_force":
        amap = source.map("blocking_force")
        lay = layout.make(amap, gain=-1.0 / beam.EI, stiffness=amap.source["stiffness_N_per_m"])
    else:
        lay = layout.make(source.map("angle"), gain=1.0, stiffness=0.0)
    return dynamics.make(lay, time_constant)


def static_authority(layout: Layout, input: str, beam: PhysicalBeam) -> float:
    """Static tip amplitude (m) the layout can hold: ``F/(3EI/L^3 + k_eff)`` for the tip
    force (the passive stiffness of the actuators loads the beam) or ``L theta`` for
    the root slope, with the smaller side of the two-sided range."""
    lo, hi = layout.input_range(0.0)
    half = min(abs(lo), abs(hi)) if lo < 0 < hi else max(abs(lo), abs(hi))
    if input == "tip_force":
        F = half * beam.EI                       # |u| EI = force (N)
        return F / (beam.tip_stiffness + layout.k_eff)
    return beam.L * half


def run_bending(beam: PhysicalBeam, observer: ObserverGains, ref: BendingReference, design: tuple,
                actuator=None, observer_input: str = "realized", R0: float | None = None) -> dict:
    """Simulate one design with ``actuator`` (None: the ideal actuator, the controller-only
    loop); returns the time series with ``tracking_metrics`` as ``metrics``."""
    name, ct, p, input = design
    R0 = ref.R0 if R0 is None else R0
    bs = beam.spec()
    loop = DPOLoop(bs.make(input), ct, observer.spec(beam).make(bs, p, input))
    t, t_ss = ref.horizon()
    exo = sinusoid_exo(R0, ref.omega, ref.load)
    if actuator is None:
        res = loop.simulate(t, exo, loop.initial_state(ref.load), diverge_at=ref.diverge_factor * R0)
        res["u_c"] = res["u_r"] = res["u"]
    else:
        cl = CoupledDPOLoop(loop, actuator, observer_input)
        try:
            res = cl.simulate(t, exo, cl.initial_state(ref.load), diverge_at=ref.diverge_factor * R0)
        except RuntimeError as exc:
            return {"failed": str(exc), "metrics": {"rms_error_over_R0_steady": None, "completed": False}}
        res["loop"] = cl
    res["metrics"] = tracking_metrics(res, R0, ref.omega, t_ss, ref.t_end)
    res["plant_loop"] = loop
    return res


def _pad(n, v):
    out = np.full(n, np.nan)
    out[: len(v)] = v
    return out


def _root_extras(res, source: ActuatorSource, actuator, beam: PhysicalBeam, R0: float, t_ss: float) -> dict:
    """Checks of the kinematic root-slope model: the root moment ``EI xi_yy(0)`` the beam
    asks of the DEA, the rotation it would cost a compliant DEA (``M L_a / (n D)``, ``D``
    the bilayer bending stiffness of one laminate, ``n`` laminates) relative to the root
    slope, and the DEA end translation the model leaves out."""
    loop = res["plant_loop"]
    out = {}
    plant = loop.plant
    ss = res["t"] >= t_ss
    lay = actuator.layout
    if hasattr(plant, "modes"):
        curv0 = res["X"][:, loop.sl["q"]] @ plant.modes.eval([0.0], 2)[:, 0]
        M = beam.EI * curv0
        D = source.bilayer()["bending_stiffness_N_m2"]
        n_lam = 2 if lay.kind == "pair" else 1
        La = source.plate_length()
        k_rot = n_lam * D / La
        theta = float(np.max(np.abs(res["u_r"][ss]))) if np.any(ss) else float(np.max(np.abs(res["u_r"])))
        Mss = float(np.max(np.abs(M[ss]))) if np.any(ss) else float(np.max(np.abs(M)))
        out.update({"root_moment_demand_max_N_m": float(np.max(np.abs(M))), "root_moment_demand_steady_max_N_m": Mss,
                    "dea_rotational_stiffness_N_m_per_rad": k_rot,
                    "compliance_rotation_steady_rad": Mss / k_rot,
                    "compliance_rotation_over_root_slope_amplitude": (Mss / k_rot) / theta if theta > 0 else None,
                    "compliance_note": "a DEA of bending stiffness n D over its length L_a gives way by M L_a/(n D) "
                                       "under the root moment M; the kinematic model assumes this is small"})
    wmap = source.map("free_stroke")
    bias = min(lay.bias_field, wmap.valid_field_max)
    wl = Layout(wmap, lay.kind, 1.0, bias, 0.0, True, lay.pair_factor)
    E = np.clip(res["fields_applied"], 0.0, wmap.valid_field_max)
    trans = np.array([wl.net(wmap.g(Ek)) for Ek in E])
    out.update({"neglected_end_translation_max_m": float(np.max(np.abs(trans))),
                "neglected_end_translation_over_R0": float(np.max(np.abs(trans)) / R0),
                "translation_note": "the DEA's end also translates (its free stroke); the root-slope model leaves it out"})
    return out


def _history_plot(folder, name, title, res_ideal, res, amap, unit_label):
    t = res_ideal["t"] if len(res_ideal["t"]) >= len(res["t"]) else res["t"]
    n = len(t)
    P = lambda v: _pad(n, v)  # noqa: E731  (NaN after a run stopped)
    longest = res_ideal if len(res_ideal["t"]) >= len(res["t"]) else res
    series = {"tip xi(L) (mm)": {"reference": 1e3 * P(longest["R"]),
                                 "ideal actuator": 1e3 * P(res_ideal["y"]), "DEA in the loop": 1e3 * P(res["y"])},
              "error y - R (mm)": {"ideal": 1e3 * P(res_ideal["y"] - res_ideal["R"]), "DEA": 1e3 * P(res["y"] - res["R"])},
              unit_label: {"commanded": P(res["u_c"]), "realized": P(res["u_r"])}}
    labels = ["A", "B"]
    series["field (kV/mm)"] = {f"DEA {labels[i]}": P(res["fields_applied"][:, i] / 1e6)
                               for i in range(res["fields_applied"].shape[1])}
    series["field (kV/mm)"]["valid max"] = np.full(n, amap.valid_field_max / 1e6)
    series["voltage (V)"] = {f"DEA {labels[i]}": P(res["voltages"][:, i]) for i in range(res["voltages"].shape[1])}
    plot_time_histories(t, series, folder.plots / f"{name}.png", title=title)


# =========================================================================== (a) bending tracking
class BendingTrackingStudy(StrictModel):
    """(a) Bending tracking with the DEA in the loop vs the ideal actuator."""

    type: Literal["bending_tracking"]
    beam: PhysicalBeam = PhysicalBeam()
    observer: ObserverGains = ObserverGains()
    reference: BendingReference = BendingReference()
    designs: BendingDesigns = BendingDesigns()
    actuator: ActuatorSpec
    layout: LayoutSpec = LayoutSpec()
    dynamics: DynamicsSpec = DynamicsSpec(time_constant=0.02)
    observer_input: Literal["realized", "commanded"] = "realized"
    time_constant_sweep: list[Time] = []
    target_rms: float = Field(0.05, gt=0)

    @model_validator(mode="after")
    def _root_needs_lag(self):
        if self.designs.tf_root_slope is not None:
            if self.dynamics.time_constant <= 0 or any(t <= 0 for t in self.time_constant_sweep):
                raise ValueError("the root-slope design needs dynamics.time_constant > 0 (and positive sweep values): "
                                 "the lifted plant takes u'' of the realized slope, which a clipped command without "
                                 "a lag cannot provide")
        return self


def run_bending_tracking(cfg: BendingTrackingStudy, folder, progress: bool) -> dict:
    """Run study (a); see :class:`BendingTrackingStudy`."""
    ref, beam = cfg.reference, cfg.beam
    source = resolve(cfg.actuator, folder, "actuator", progress)
    t, t_ss = ref.horizon()
    cols = {"t_s": t, "R_m": ref.R0 * np.sin(ref.omega * t)}
    designs, maps, findings = {}, {}, []
    from tqdm import tqdm

    built = cfg.designs.build(beam)
    bar = tqdm(total=len(built) * (2 + len(cfg.time_constant_sweep)), desc="bending tracking", unit="run",
               disable=not progress, dynamic_ncols=True)
    for design in built:
        name, ct, p, input = design
        uu, ulabel = UNIT_OF_INPUT[input]
        bar.set_postfix_str(f"{name}: ideal actuator")
        ideal = run_bending(beam, cfg.observer, ref, design)
        bar.update(1)
        act = bending_actuator(source, input, beam, cfg.layout, cfg.dynamics)
        bar.set_postfix_str(f"{name}: DEA in the loop")
        res = run_bending(beam, cfg.observer, ref, design, act, cfg.observer_input)
        bar.update(1)
        amap = act.layout.map
        maps[amap.quantity] = amap.describe()
        ev = ideal["plant_loop"].eigenvalues()
        entry = {"input": input, "p_per_m4": p,
                 "ideal": {**ideal["metrics"], "diverged": bool(ideal["diverged"]),
                           "closed_loop_max_real_eigenvalue_per_s": float(ev[0].real),
                           "closed_loop_rightmost_eigenvalue_per_s": [float(ev[0].real), float(ev[0].imag)],
                           "loop_stable": bool(ev[0].real < 0)}}
        if "failed" in res:
            entry["dea"] = {"failed": res["failed"]}
            designs[name] = entry
            findings.append(f"{name}: DEA loop integration failed: {res['failed']}")
            continue
        dea = {**res["metrics"], "diverged": bool(res["diverged"]), **actuator_summary(res, act),
               "actuator": act.describe(), "static_authority_m": static_authority(act.layout, input, beam)}
        if input == "root_slope":
            dea.update(_root_extras(res, source, act, beam, ref.R0, t_ss))
        else:
            F = res["u_r"] * (-beam.EI)
            dea["peak_tip_force_N"] = float(np.max(np.abs(F)))
            cols[f"force_{name}_dea_N"] = _pad(t.size, F)
        entry["dea"] = dea
        n = t.size
        cols[f"y_{name}_ideal_m"] = _pad(n, ideal["y"])
        cols[f"u_{name}_ideal_{uu}"] = _pad(n, ideal["u"])
        cols[f"y_{name}_dea_m"] = _pad(n, res["y"])
        cols[f"u_command_{name}_dea_{uu}"] = _pad(n, res["u_c"])
        cols[f"u_realized_{name}_dea_{uu}"] = _pad(n, res["u_r"])
        for i, lab in enumerate("AB"[: act.layout.n_actuators]):
            cols[f"field_command_{lab}_{name}_dea_V_per_m"] = _pad(n, res["fields_commanded"][:, i])
            cols[f"field_{lab}_{name}_dea_V_per_m"] = _pad(n, res["fields_applied"][:, i])
            cols[f"voltage_{lab}_{name}_dea_V"] = _pad(n, res["voltages"][:, i])
        cols[f"clipped_{name}_dea"] = _pad(n, res["clipped"].astype(float))
        _history_plot(folder, f"{name}_tracking", f"{name}: DEA ({amap.name}, {act.layout.kind}) vs ideal actuator",
                      ideal, res, amap, ulabel)
        sweep = []
        for tau in cfg.time_constant_sweep:
            a2 = bending_actuator(source, input, beam, cfg.layout, cfg.dynamics, tau)
            bar.set_postfix_str(f"{name}: DEA, tau = {tau:g} s")
            r2 = run_bending(beam, cfg.observer, ref, design, a2, cfg.observer_input)
            bar.update(1)
            if "failed" in r2:
                sweep.append({"time_constant_s": tau, "failed": r2["failed"]})
                continue
            s2 = actuator_summary(r2, a2)
            sweep.append({"time_constant_s": tau, **r2["metrics"], "diverged": bool(r2["diverged"]),
                          "peak_field_V_per_m": s2["peak_field_V_per_m"],
                          "saturated_fraction": s2["saturation"]["fraction"]})
            cols[f"y_{name}_dea_tau{tau:g}_m"] = _pad(n, r2["y"])
        entry["time_constant_sweep"] = sweep
        designs[name] = entry
        e_i, e_d = ideal["metrics"]["rms_error_over_R0_steady"], dea["rms_error_over_R0_steady"]
        sat = dea["saturation"]
        findings.append(
            f"{name}: steady rms error {_fmt(e_i)} R0 ideal, {_fmt(e_d)} R0 with the DEA ({amap.name}, "
            f"{act.layout.kind}, tau = {act.time_constant:g} s); peak field {dea['peak_field_V_per_m'] / 1e6:.4g} kV/mm "
            f"({dea['peak_voltage_V']:.4g} V) of {amap.valid_field_max / 1e6:.4g} kV/mm valid, homogeneous pull-in "
            f"{_fmt_kv(amap.pullin_field)}; clipped {sat['time_s']:.3g} s ({100 * sat['fraction']:.3g} %) in "
            f"{sat['episodes']} episodes")
    bar.close()
    folder.write_table("data.csv", cols)
    return {"stop_reason": "horizon reached in every run" if all(not d["ideal"]["diverged"] and not
                                                                 d.get("dea", {}).get("diverged", False)
                                                                 and "failed" not in d.get("dea", {})
                                                                 for d in designs.values())
            else "a run diverged or failed (see designs)",
            "units": "SI: m, s, N, rad, V/m, V; u = xi_yyy(L) in 1/m^2 (tip force F = -EI u) or root slope in rad",
            "beam": beam.describe(), "reference": {"R0_m": ref.R0, "omega_rad_per_s": ref.omega, "load_m_per_s2": ref.load,
                                                   "t_end_s": ref.t_end, "steady_window_s": [t_ss, ref.t_end]},
            "target_rms_error_over_R0": cfg.target_rms, "observer_input": cfg.observer_input,
            "actuator_maps": maps, "designs": designs, "findings": findings,
            "assumptions": _BENDING_ASSUMPTIONS}


_BENDING_ASSUMPTIONS = [
    "host beam linear Euler-Bernoulli (modal scheme (70)), clamped-free; the DEA acts at its boundary",
    "tip force: each DEA pushes on the beam tip along the blocking-force line F = F_b(E) - k delta "
    "(F_b(E) = k s_free(E), k = F_b/s_free), bonded so it can also pull; the stroke is the beam tip deflection",
    "root slope: the DEA's end rotation is imposed on the beam root (kinematic input); its end translation and "
    "the finite blocked moment are reported, not modelled",
    "pair of root-slope DEAs: two laminates back to back, rotation c (a_A - a_B) with c = pair_factor",
    "actuator dynamics: first-order lag of the active output (VHB viscoelasticity, time constant assumed), "
    "optional amplifier slew limit; the map is the quasi-static FE map",
    "observer homogeneous half driven by the realized input computed from the applied fields and the map "
    "(observer_input = 'realized') unless stated otherwise",
]


def _fmt(v):
    return "n/a" if v is None else f"{v:.3g}"


def _fmt_kv(v):
    return "n/a" if v is None else f"{v / 1e6:.4g} kV/mm"


# =========================================================================== (b) twist tip
class TwistReferenceSpec(StrictModel):
    """Target of ``int theta dy`` (rad m): ``"step"`` (smooth step of height ``H``,
    time scale ``tau``), ``"constant"`` or ``"sine"`` (``H sin(omega t)``)."""

    kind: Literal["step", "constant", "sine"] = "step"
    H: float = 0.05
    tau: Time = Field(1.0, gt=0)
    omega: float = Field(1.0, gt=0)

    def make(self) -> Reference:
        """The reference object of the twist loops."""
        return Reference(self.kind, self.H, tau=self.tau, omega=self.omega)


class TwistTipStudy(StrictModel):
    """(b) Tip twist control through a DEA moment actuator (pair of force DEAs at
    ``lever`` from the twist axis). Twist beam: ``a`` (m^2/s^2), ``b`` (m^2/s),
    ``L`` (m) and the torsional stiffness ``GJ`` (N m^2/rad) that turns the flux
    into a moment; ``M_over_a_cases`` (1/m^2)."""

    type: Literal["twist_tip"]
    a: float = Field(1.0, gt=0)
    b: float = Field(0.1, gt=0)
    L: Length = Field(1.0, gt=0)
    GJ: float = Field(1.0e-5, gt=0)
    M_over_a_cases: list[float] = [1.0, 10.0]
    adaptive: bool = False
    gamma: float = Field(1.0e4, gt=0)
    B1: float = Field(20.0, gt=0)
    k: float = Field(4.0, gt=0)
    kc: float = Field(4.0, gt=0)
    reference: TwistReferenceSpec = TwistReferenceSpec()
    lever: Length = Field(25.0e-3, gt=0)
    actuator: ActuatorSpec
    layout: LayoutSpec = LayoutSpec()
    dynamics: DynamicsSpec = DynamicsSpec(time_constant=0.02)
    discretization: Discretization = Discretization(kind="fe", n=16, order=2)
    t_end: Time = Field(15.0, gt=0)
    n_out: int = Field(601, ge=11)


def run_twist_tip(cfg: TwistTipStudy, folder, progress: bool) -> dict:
    """Run study (b); see :class:`TwistTipStudy`."""
    source = resolve(cfg.actuator, folder, "actuator", progress)
    amap = source.map("blocking_force")
    lay = cfg.layout.make(amap, gain=cfg.a * cfg.lever / cfg.GJ, stiffness=amap.source["stiffness_N_per_m"])
    act = cfg.dynamics.make(lay)
    t = np.linspace(0.0, cfg.t_end, cfg.n_out)
    basis = cfg.discretization.make(cfg.L)
    ref = cfg.reference.make()
    cols = {"t_s": t, "H_rad_m": np.array([ref.derivs(tt)[0] for tt in t])}
    cases, findings = {}, []
    last = t >= 2 * cfg.t_end / 3
    moment = lambda f: f * cfg.GJ / cfg.a  # noqa: E731  flux (rad m/s^2) -> tip moment (N m)
    for Mr in cfg.M_over_a_cases:
        name = f"M{Mr:g}"
        M = Mr * cfg.a
        op = TwistOperator(basis, cfg.a, cfg.b, M)
        adaptive = AdaptiveLaw(cfg.gamma, cfg.B1, cfg.k, cfg.kc) if cfg.adaptive else None
        law = TipTrackingLaw(0.0 if cfg.adaptive else M, cfg.k, cfg.kc)
        loop = TipLoop(op, law, ref, measurement="pointwise", adaptive=adaptive)
        Xi = loop.simulate(t)
        n = op.n
        e_i = Xi[:, :n] @ loop.c - cols["H_rad_m"]
        f_i = np.array([float(loop.flux(tk, x[:, None])[0]) for tk, x in zip(t, Xi)])
        cl = CoupledTipLoop(loop, act, cfg.lever)
        r = cl.simulate(t)
        scale = max(abs(cfg.reference.H), 1e-300)
        theta_L = r["X"][:, :n] @ op.e_tip
        passive = -lay.k_eff * cfg.lever**2 * theta_L       # the actuators' own stiffness against the twist (N m)
        s = actuator_summary({**r, "u_c": moment(r["f_c"]), "u_r": moment(r["f_r"])}, act)
        ol = float(np.max(op.eigenvalues().real))
        entry = {"M_per_s2": M, "open_loop_max_real_eigenvalue_per_s": ol,
                 "ideal": {"e_final_rad_m": float(e_i[-1]), "max_abs_e_last_third_over_H": float(np.max(np.abs(e_i[last])) / scale),
                           "rms_e_last_third_over_H": float(np.sqrt(np.mean(e_i[last] ** 2)) / scale),
                           "peak_moment_N_m": float(np.max(np.abs(moment(f_i))))},
                 "dea": {"e_final_rad_m": float(r["e"][-1]),
                         "max_abs_e_last_third_over_H": float(np.max(np.abs(r["e"][last])) / scale),
                         "rms_e_last_third_over_H": float(np.sqrt(np.mean(r["e"][last] ** 2)) / scale),
                         "peak_moment_command_N_m": float(np.max(np.abs(moment(r["f_c"])))),
                         "peak_moment_realized_N_m": float(np.max(np.abs(moment(r["f_r"])))),
                         "peak_active_moment_realized_N_m": float(np.max(np.abs(moment(r["f_r"]) - passive))),
                         "peak_passive_moment_N_m": float(np.max(np.abs(passive))),
                         "max_abs_twist_tip_rad": float(np.max(np.abs(theta_L))), **s}}
        entry["dea"]["moment_authority_N_m"] = [moment(v) for v in lay.input_range(0.0)]
        cases[name] = entry
        cols[f"e_{name}_ideal_rad_m"] = e_i
        cols[f"moment_{name}_ideal_N_m"] = moment(f_i)
        cols[f"e_{name}_dea_rad_m"] = r["e"]
        cols[f"moment_command_{name}_dea_N_m"] = moment(r["f_c"])
        cols[f"moment_realized_{name}_dea_N_m"] = moment(r["f_r"])
        for i, lab in enumerate("AB"[: lay.n_actuators]):
            cols[f"field_{lab}_{name}_dea_V_per_m"] = r["fields_applied"][:, i]
            cols[f"voltage_{lab}_{name}_dea_V"] = r["voltages"][:, i]
        cols[f"clipped_{name}_dea"] = r["clipped"].astype(float)
        series = {"int theta dy (rad m)": {"target H": cols["H_rad_m"], "ideal": e_i + cols["H_rad_m"], "DEA": r["lift"]},
                  "tip moment (uN m)": {"ideal": 1e6 * moment(f_i), "DEA command": 1e6 * moment(r["f_c"]),
                                        "DEA realized": 1e6 * moment(r["f_r"])},
                  "field (kV/mm)": {f"DEA {lab}": r["fields_applied"][:, i] / 1e6 for i, lab in enumerate("AB"[: lay.n_actuators])},
                  "voltage (V)": {f"DEA {lab}": r["voltages"][:, i] for i, lab in enumerate("AB"[: lay.n_actuators])}}
        plot_time_histories(t, series, folder.plots / f"twist_{name}.png",
                            title=f"tip twist control, M/a = {Mr:g} 1/m^2: DEA moment pair vs ideal")
        d = entry["dea"]
        findings.append(f"{name}: rms error over the last third {entry['ideal']['rms_e_last_third_over_H']:.3g} H ideal, "
                        f"{d['rms_e_last_third_over_H']:.3g} H with the DEA pair; peak field {d['peak_field_V_per_m'] / 1e6:.4g} "
                        f"kV/mm of {amap.valid_field_max / 1e6:.4g} valid (pull-in {_fmt_kv(amap.pullin_field)}); "
                        f"clipped {d['saturation']['time_s']:.3g} s; peak moment {d['peak_moment_realized_N_m']:.3g} N m "
                        f"of the authority {max(abs(v) for v in d['moment_authority_N_m']):.3g} N m")
    folder.write_table("data.csv", cols)
    return {"stop_reason": f"simulated {len(cases)} cases to t_end = {cfg.t_end:g} s",
            "units": "SI: theta rad, e rad m, moment N m, field V/m, voltage V, t s",
            "twist_beam": {"a_m2_per_s2": cfg.a, "b_m2_per_s": cfg.b, "L_m": cfg.L, "GJ_N_m2_per_rad": cfg.GJ,
                           "I_p_kg_m": cfg.GJ / cfg.a, "lever_m": cfg.lever, "discretization": cfg.discretization.label()},
            "law": "adaptive (41') + (43)" if cfg.adaptive else "known-M tip law (33)", "measurement": "pointwise",
            "reference": cfg.reference.model_dump(), "actuator": act.describe(), "cases": cases, "findings": findings,
            "assumptions": ["tip moment M = d (F_A - F_B) of two DEA force actuators pushing on the section at the lever "
                            "arm d on either side of the twist axis; strokes +-d theta(L); blocking-force line per DEA",
                            "tip flux f = a M / GJ (Kelvin-Voigt tip condition); root flux measured pointwise",
                            "the normalised twist beam of [W] Fig. 6 given a torsional stiffness GJ so that moments are in N m"]}


# =========================================================================== (c) amplitude
class AmplitudeStudy(StrictModel):
    """(c) The largest sinusoidal reference amplitude each actuator can track within
    ``target_rms`` (steady rms error over R0), per design."""

    type: Literal["amplitude"]
    beam: PhysicalBeam = PhysicalBeam()
    observer: ObserverGains = ObserverGains()
    reference: BendingReference = BendingReference()
    designs: BendingDesigns = BendingDesigns(tf_root_slope=None)
    actuators: list[ActuatorSpec] = Field(min_length=1)
    layout: LayoutSpec = LayoutSpec()
    dynamics: DynamicsSpec = DynamicsSpec(time_constant=0.02)
    observer_input: Literal["realized", "commanded"] = "realized"
    target_rms: float = Field(0.05, gt=0)
    search: SearchSpec = SearchSpec()

    @model_validator(mode="after")
    def _root_needs_lag(self):
        if self.designs.tf_root_slope is not None and self.dynamics.time_constant <= 0:
            raise ValueError("the root-slope design needs dynamics.time_constant > 0")
        return self


def run_amplitude(cfg: AmplitudeStudy, folder, progress: bool) -> dict:
    """Run study (c); see :class:`AmplitudeStudy`."""
    ref, beam = cfg.reference, cfg.beam
    rows = {k: [] for k in ("actuator", "design", "R0_m", "rms_error_over_R0_steady", "meets_target",
                            "saturated_fraction", "peak_field_V_per_m", "peak_voltage_V")}
    results, findings = {}, []
    curves = {}
    for ia, spec in enumerate(cfg.actuators):
        source = resolve(spec, folder, f"actuator{ia}", progress)
        for design in cfg.designs.build(beam):
            name, ct, p, input = design
            act = bending_actuator(source, input, beam, cfg.layout, cfg.dynamics)
            label = act.layout.map.name
            guess = static_authority(act.layout, input, beam)
            detail = {}

            def error(R0, act=act, design=design, label=label, name=name, detail=detail):
                res = run_bending(beam, cfg.observer, ref, design, act, cfg.observer_input, R0=R0)
                e = res["metrics"]["rms_error_over_R0_steady"]
                if "failed" in res or res.get("diverged"):
                    summ = {"saturation": {"fraction": None}, "peak_field_V_per_m": None, "peak_voltage_V": None}
                else:
                    summ = actuator_summary(res, act)
                detail[R0] = summ
                rows["actuator"].append(label)
                rows["design"].append(name)
                rows["R0_m"].append(R0)
                rows["rms_error_over_R0_steady"].append(np.nan if e is None else e)
                rows["meets_target"].append(int(e is not None and e <= cfg.target_rms))
                rows["saturated_fraction"].append(np.nan if summ["saturation"]["fraction"] is None
                                                  else summ["saturation"]["fraction"])
                rows["peak_field_V_per_m"].append(np.nan if summ["peak_field_V_per_m"] is None else summ["peak_field_V_per_m"])
                rows["peak_voltage_V"].append(np.nan if summ["peak_voltage_V"] is None else summ["peak_voltage_V"])
                return e

            ideal = run_bending(beam, cfg.observer, ref, design, None, R0=ref.R0)
            found = largest_amplitude(error, guess, cfg.target_rms, cfg.search, label=f"{label} / {name}",
                                      progress=progress)
            A = found["trackable_amplitude_m"]
            at = detail.get(A) if A is not None else None
            entry = {"design": name, "input": input, "static_authority_m": guess,
                     "ideal_rms_error_over_R0_steady": ideal["metrics"]["rms_error_over_R0_steady"],
                     **found, "map": act.layout.map.describe(), "layout": act.layout.describe(),
                     "time_constant_s": act.time_constant}
            if at is not None:
                entry["at_trackable_amplitude"] = {"peak_field_V_per_m": at["peak_field_V_per_m"],
                                                   "peak_voltage_V": at["peak_voltage_V"], "margins": at["margins"],
                                                   "saturation": at["saturation"]}
                entry["trackable_over_static_authority"] = A / guess
            results[f"{label} / {name}"] = entry
            curves.setdefault(name, {})[label] = sorted((r["R0_m"], r["rms_error_over_R0"]) for r in found["runs"])
            pk = entry.get("at_trackable_amplitude", {}).get("peak_field_V_per_m")
            findings.append(f"{label}, {name}: trackable amplitude {_fmt(A)} m ({found['status']}); static authority "
                            f"{guess:.3g} m; peak field there {_fmt_kv(pk)} of {act.layout.field_max / 1e6:.4g} kV/mm "
                            f"(pull-in {_fmt_kv(act.layout.map.pullin_field)})")
    folder.write_table("data.csv", rows)
    _amplitude_plot(folder, curves, cfg.target_rms)
    return {"stop_reason": f"amplitude search done for {len(results)} actuator/design pairs",
            "units": "SI: amplitudes m, fields V/m, voltages V",
            "beam": beam.describe(), "omega_rad_per_s": ref.omega, "target_rms_error_over_R0": cfg.target_rms,
            "results": results, "findings": findings}


def _amplitude_plot(folder, curves, target):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(curves), figsize=(5.5 * len(curves), 4.0), squeeze=False)
    for ax, (design, per) in zip(axes[0], curves.items()):
        for label, pts in per.items():
            R, e = zip(*pts)
            ax.plot(np.array(R) * 1e3, np.minimum(e, 10.0), "o-", ms=3, label=label)
        ax.axhline(target, color="k", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("reference amplitude R0 (mm)")
        ax.set_ylabel("steady rms error / R0")
        ax.set_title(design)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder.plots / "amplitude_search.png", dpi=130)
    plt.close(fig)


# =========================================================================== (d) chain
class ChainLQRSpec(StrictModel):
    """LQR weights: tip deflection (1/m^2), modal velocities (s^2/m), commands (m^2)."""

    q_y: float = Field(1.0e4, gt=0)
    q_v: float = Field(1.0, ge=0)
    r: float = Field(1.0e-6, gt=0)


class ChainStudy(StrictModel):
    """(d) ``n_cells`` DEA cells along the arm (distributed actuator) against one end
    cell (boundary actuation); see :mod:`deafem.coupled.chain` for the model.

    ``cell_length`` (None: the plate length of the curvature run); ``EI`` (None: the
    bilayer bending stiffness D of one laminate times ``laminates_per_cell``, by
    default 2 for the pair layout and 1 otherwise); ``laminate_mass_per_length``
    (kg/m) per laminate."""

    type: Literal["chain"]
    actuator: ActuatorSpec
    quantity: Literal["curvature", "curvature_fit"] = "curvature"
    n_cells: int = Field(4, ge=2, le=40)
    cell_length: Length | None = Field(None, gt=0)
    EI: float | None = Field(None, gt=0)
    laminates_per_cell: int | None = Field(None, ge=1, le=4)
    laminate_mass_per_length: float = Field(9.8e-3, gt=0)
    damping_ratio: float = Field(0.01, gt=0, lt=1)
    n_modes: int = Field(10, ge=2, le=40)
    layout: LayoutSpec = LayoutSpec()
    dynamics: DynamicsSpec = DynamicsSpec(time_constant=0.02)
    configurations: list[Literal["independent", "uniform", "tip_cell", "root_cell"]] = list(CONFIGURATIONS)
    lqr: ChainLQRSpec = ChainLQRSpec()
    R0: Length = Field(2.0e-3, gt=0)
    omega: float = Field(0.5, gt=0)
    t_end: Time = Field(60.0, gt=0)
    dt_out: Time = Field(0.02, gt=0)
    steady_periods: float = Field(2.0, gt=0)
    max_slope: float = Field(0.2, gt=0, description="small-deflection validity bound on |xi_y| (rad)")
    target_rms: float = Field(0.05, gt=0)
    search: SearchSpec = SearchSpec()
    search_amplitude: bool = True


def _chain_run(chain, cfg, conf, layout, R0):
    S = chain.selection(conf)
    design = ChainLQR(chain, S, cfg.dynamics.time_constant, cfg.lqr.q_y, cfg.lqr.q_v, cfg.lqr.r, cfg.omega)
    acts = [cfg.dynamics.make(layout) for _ in range(chain.n_cells)]
    loop = ChainLoop(chain, design, acts)
    t = np.arange(0.0, cfg.t_end + 0.5 * cfg.dt_out, cfg.dt_out)
    w = cfg.omega
    res = loop.simulate(t, lambda tt: (R0 * np.sin(w * tt), R0 * w * np.cos(w * tt)))
    ss = t >= cfg.t_end - cfg.steady_periods * 2 * np.pi / w
    e = res["y"] - res["R"]
    res["rms_steady"] = float(np.sqrt(np.mean(e[ss] ** 2)) / R0)
    res["rms_full"] = float(np.sqrt(np.mean(e**2)) / R0)
    res["design"] = design
    res["acts"] = acts
    return res


def run_chain(cfg: ChainStudy, folder, progress: bool) -> dict:
    """Run study (d); see :class:`ChainStudy`."""
    source = resolve(cfg.actuator, folder, "actuator", progress)
    amap = source.map(cfg.quantity)
    layout = cfg.layout.make(amap, gain=1.0, stiffness=0.0)
    n_lam = cfg.laminates_per_cell or (2 if layout.kind == "pair" else 1)
    bil = source.bilayer()
    EI = cfg.EI if cfg.EI is not None else n_lam * bil["bending_stiffness_N_m2"]
    ell = cfg.cell_length or source.plate_length()
    chain = CellChain(cfg.n_cells, ell, EI, n_lam * cfg.laminate_mass_per_length, cfg.damping_ratio, cfg.n_modes)
    lo, hi = layout.input_range()
    kmax = min(abs(lo), abs(hi)) if lo < 0 < hi else max(abs(lo), abs(hi))
    tip_per_k = chain.static_tip_per_curvature()
    t = np.arange(0.0, cfg.t_end + 0.5 * cfg.dt_out, cfg.dt_out)
    cols = {"t_s": t, "R_m": cfg.R0 * np.sin(cfg.omega * t)}
    out, findings = {}, []
    series_y, series_E = {"reference": 1e3 * cols["R_m"]}, {}
    for conf in cfg.configurations:
        S = chain.selection(conf)
        authority = float(kmax * np.abs(tip_per_k @ S).sum())
        res = _chain_run(chain, cfg, conf, layout, cfg.R0)
        Ea = np.concatenate(res["fields_applied"], axis=1)
        peak = float(Ea.max())
        sat = saturation_statistics(res["t"], res["clipped"].any(axis=1))
        entry = {"cells_driven": int(np.count_nonzero(np.any(S != 0, axis=1))), "inputs": int(S.shape[1]),
                 "static_authority_m": authority,
                 "design_rightmost_eigenvalue_per_s": [float(res["design"].eigenvalues()[0].real),
                                                       float(res["design"].eigenvalues()[0].imag)],
                 "rms_error_over_R0_steady": res["rms_steady"], "rms_error_over_R0_full": res["rms_full"],
                 "peak_field_V_per_m": peak, "peak_voltage_V": float(amap.voltage(peak)),
                 "peak_field_per_cell_V_per_m": [float(E.max()) for E in res["fields_applied"]],
                 "margins": amap.margins(peak), "saturation": {**sat, "rhs_evaluations_clipped": res["rhs_counts"]["clipped"]},
                 "max_abs_slope_rad": res["max_abs_slope_rad"],
                 "small_slope_amplitude_limit_m": cfg.R0 * cfg.max_slope / res["max_abs_slope_rad"]
                 if res["max_abs_slope_rad"] > 0 else None}
        if cfg.search_amplitude:
            def error(R0, conf=conf):
                return _chain_run(chain, cfg, conf, layout, R0)["rms_steady"]
            found = largest_amplitude(error, authority, cfg.target_rms, cfg.search, label=f"chain {conf}",
                                      progress=progress)
            entry.update({"trackable_amplitude_m": found["trackable_amplitude_m"], "search_status": found["status"],
                          "search_runs": found["runs"]})
        out[conf] = entry
        cols[f"y_{conf}_m"] = res["y"]
        for i in range(chain.n_cells):
            cols[f"curvature_cell{i + 1}_{conf}_per_m"] = res["curvature_realized"][:, i]
            for j, lab in enumerate("AB"[: layout.n_actuators]):
                cols[f"field_{lab}_cell{i + 1}_{conf}_V_per_m"] = res["fields_applied"][i][:, j]
                cols[f"voltage_{lab}_cell{i + 1}_{conf}_V"] = res["voltages"][i][:, j]
        cols[f"clipped_{conf}"] = res["clipped"].any(axis=1).astype(float)
        series_y[conf] = 1e3 * res["y"]
        series_E[conf] = Ea.max(axis=1) / 1e6
        findings.append(f"{conf}: {entry['cells_driven']} cell(s) driven; static authority {authority:.3g} m; rms error "
                        f"{res['rms_steady']:.3g} R0 at R0 = {cfg.R0:g} m; peak field {peak / 1e6:.4g} kV/mm of "
                        f"{layout.field_max / 1e6:.4g}; clipped {sat['time_s']:.3g} s; max slope "
                        f"{res['max_abs_slope_rad']:.3g} rad" + (f"; trackable amplitude {_fmt(entry['trackable_amplitude_m'])} m"
                                                                 if cfg.search_amplitude else ""))
    folder.write_table("data.csv", cols)
    plot_time_histories(t, {"tip xi(L) (mm)": series_y, "largest applied field (kV/mm)": series_E},
                        folder.plots / "chain_comparison.png",
                        title=f"{cfg.n_cells}-cell chain: distributed vs end-cell actuation, R0 = {cfg.R0 * 1e3:g} mm")
    return {"stop_reason": f"simulated {len(out)} configurations to t_end = {cfg.t_end:g} s",
            "units": "SI: m, s, 1/m, V/m, V",
            "chain": {"n_cells": chain.n_cells, "cell_length_m": ell, "L_m": chain.L, "EI_N_m2": EI,
                      "laminates_per_cell": n_lam, "mass_per_length_kg_per_m": chain.mass_per_length,
                      "a_b_m4_per_s2": chain.a_b, "first_mode_rad_per_s": chain.omega1, "b_b_m4_per_s": chain.b_b,
                      "n_modes": chain.n_modes, "bilayer": bil},
            "curvature_range_per_cell_per_m": [lo, hi], "map": amap.describe(), "layout": layout.describe(),
            "time_constant_s": cfg.dynamics.time_constant, "lqr": cfg.lqr.model_dump(), "omega_rad_per_s": cfg.omega,
            "configurations": out, "findings": findings,
            "assumptions": ["linear small-deflection Euler-Bernoulli arm; cells' free curvature uniform per cell from the "
                            "FE curvature map; moments act as couples at the cell ends",
                            "same LQR weights and a frequency-inverting feed-forward for every configuration; full-state "
                            "measurement (perfect observer)",
                            "bending stiffness and mass per length of the arm independent of the field",
                            f"small-deflection validity bound |xi_y| <= {cfg.max_slope:g} rad (reported, not enforced)"]}


STUDIES = {"bending_tracking": (BendingTrackingStudy, run_bending_tracking),
           "twist_tip": (TwistTipStudy, run_twist_tip),
           "amplitude": (AmplitudeStudy, run_amplitude),
           "chain": (ChainStudy, run_chain)}
