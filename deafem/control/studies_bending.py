"""Bending scenarios of the ``control`` study kind (Euler-Bernoulli beam,
dyadic perturbation observer, planners, tip-force law, finite-state baseline).

``SCENARIOS`` maps a scenario name to a :class:`~deafem.control.scenario.Scenario`:

* ``bending_fig7``: [W] Fig. 7, finite-state baseline vs the DPO with the
  root-slope planners (N = 7 as in Fig. 7b, N = 5 printed and corrected) for
  a sinusoidal tip reference under an unknown uniform load, plus a p sweep
  of the planners (planner stability, loop stability from Delta(s), steady error);
* ``bending_fig7_tracking``: the designs that track on the same scenario:
  the transfer-function synthesis ``H = LP/G_c(0)`` and the tip-force law (74),
  with eigenvalues, Nyquist counts of Delta(s), robustness and stability maps;
* ``bending_fig9``: [W] Fig. 9, tip-force law (74) at p = 500 with an
  impulse at t = 17 s, open loop (static feed-forward (71)) vs closed loop.

Units: SI; the Fig. 7 beam is the normalised one (L = 1 m, a_b = 1 m^4/s^2),
so its lengths are in units of L and times in units of L^2/sqrt(a_b).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..config.base import Length, StrictModel, Time
from .bending_loop import DPOLoop
from .bending_modes import beam_tip_tf, natural_frequencies
from .bending_planners import root_planner, root_planner_threshold, static_tip_feedforward, tip_force_planner
from .bending_plant import static_uniform_load_tip
from .bending_study_tools import (BeamSpec, ObserverSpec, clist, envelope_decay_rate, half_sine_pulse, pad,
                                  sinusoid_exo, tracking_metrics, write_run_plots)
from .bending_tf import (count_rhp_zeros, delta_zero_check, lowpass_dpo_controller, observer_error_eigenvalues,
                         steady_error, tracking_tf)
from .finite_state import FiniteStateDesign, FiniteStateLoop
from .plotting import plot_time_histories
from .scenario import Scenario

UNITS_NORMALISED = ("SI with the normalised beam L = 1 m, a_b = 1 m^4/s^2: lengths in units of L, "
                    "time in units of L^2/sqrt(a_b) (s), p in 1/m^4, u in rad (root slope) or 1/m^2 (tip force "
                    "u = xi_yyy(L)), loads per unit mass in m/s^2")


# --------------------------------------------------------------------- params
class Fig7Scenario(StrictModel):
    """The Fig. 7 scenario (controllers.md §10): beam, unknown uniform load
    ``load`` (per unit mass, m/s^2; the beam rests in its loaded equilibrium at
    t = 0), reference ``R0 sin(omega t)`` (m, rad/s), horizon and steady window."""

    beam: BeamSpec = BeamSpec()
    observer: ObserverSpec = ObserverSpec()
    load: float = 0.8
    R0: Length = 0.1
    omega: float = Field(0.5, gt=0)
    t_end: Time = 120.0
    dt_out: Time = 0.05
    steady_periods: float = Field(2.0, gt=0)
    diverge_factor: float = Field(100.0, gt=1)


class BaselineSpec(StrictModel):
    """Finite-state LQR baseline (§5): design modes and weights, reference low-pass cut-off (rad/s)."""

    n_modes: int = Field(4, ge=1, le=20)
    q_y: float = 1.0e6
    q_v: float = 1.0e2
    q_u: float = 1.0
    omega_r: float = Field(5.0, gt=0)


class PlannerSpec(StrictModel):
    """A root-slope planner: degree ``N`` and the (63)/(65) coefficient set."""

    N: Literal[5, 6, 7] = 7
    coefficients: Literal["corrected", "as_published"] = "corrected"


class Fig7Params(Fig7Scenario):
    """``bending_fig7``: baseline and the DPO with the planners at gain ``p`` (1/m^4),
    and a sweep ``p_sweep`` of the planners."""

    baseline: BaselineSpec = BaselineSpec()
    p: float = 500.0
    planners: list[PlannerSpec] = [PlannerSpec(N=7), PlannerSpec(N=5), PlannerSpec(N=5, coefficients="as_published")]
    p_sweep: list[float] = [11.0, 12.5, 15.0, 20.0, 30.0, 50.0, 55.0, 70.0, 100.0, 200.0, 500.0, 1000.0, 2000.0]


class TFSpec(StrictModel):
    """``H = LP/G_c(0)``: DPO gain ``p`` (1/m^4), low-pass cut-off ``omega_f`` (rad/s), order, kind."""

    p: float = 0.0
    omega_f: float = Field(5.0, gt=0)
    order: Literal[2, 3] = 3
    kind: Literal["butterworth", "type2"] = "type2"


class TipSpec(StrictModel):
    """Tip-force law (74): DPO gain ``p`` (1/m^4) and output maps to run."""

    p: float = 1.0
    output_maps: list[Literal["consistent", "as_published"]] = ["consistent", "as_published"]


class Fig7TrackingParams(Fig7Scenario):
    """``bending_fig7_tracking``: the tracking designs on the Fig. 7 scenario."""

    tf: TFSpec = TFSpec()
    tip: TipSpec = TipSpec()
    target_rms: float = 0.05
    robustness_factors: list[float] = [0.9, 0.95, 0.99, 1.01, 1.05, 1.1]
    tf_map_p: list[float] = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0]
    tf_map_omega_f: list[float] = [0.5, 1.0, 2.0, 3.0, 5.0, 10.0]
    tip_map_p: list[float] = [0.1, 0.5, 1.0, 2.0, 5.0, 8.0, 10.0, 20.0, 50.0, 100.0, 200.0, 300.0, 400.0, 500.0, 1000.0]


class Fig9Params(StrictModel):
    """``bending_fig9``: the experiment of Section VII (beam not given; here a
    1 m x 25 mm x 1 mm steel strip, a_b = EI/m = 2.123 m^4/s^2, first-mode
    damping 1 %: b_b = 8.3e-3 m^4/s), p = 500 1/m^4, reference
    ``R0 sin(omega t)``, tip impulse (per unit mass, m^2/s) at ``impulse_time``."""

    beam: BeamSpec = BeamSpec(L=1.0, a_b=2.123, b_b=8.3e-3)
    observer: ObserverSpec = ObserverSpec()
    p: float = 500.0
    output_maps: list[Literal["consistent", "as_published"]] = ["consistent", "as_published"]
    R0: Length = 0.02
    omega: float = Field(0.628, gt=0)
    t_end: Time = 35.0
    dt_out: Time = 0.01
    impulse_time: Time = 17.0
    impulse: float = 0.05
    impulse_width: Time = 0.01
    zeta_sweep: list[float] = [0.0025, 0.005, 0.0075, 0.01, 0.02, 0.05]


# ------------------------------------------------------------------ helpers
def _horizon(prm):
    t = np.arange(0.0, prm.t_end + 0.5 * prm.dt_out, prm.dt_out)
    t_ss = prm.t_end - prm.steady_periods * 2 * np.pi / prm.omega
    return t, t_ss


def _dpo_summary(loop: DPOLoop, beam: BeamSpec, p: float, n_ev: int = 8) -> dict:
    """Closed-loop eigenvalues, Nyquist count of Delta, observer-error spectrum, Theorem 4 condition."""
    ct, ob = loop.controller, loop.observer
    ev = loop.eigenvalues()
    nyq = count_rhp_zeros(ct, beam.L, beam.a_b, beam.b_b, p)
    out = {"controller": ct.name, "p_per_m4": p, "planner_stable": ct.is_stable(),
           "closed_loop_max_real_eigenvalue_per_s": float(ev[0].real),
           "closed_loop_rightmost_eigenvalues_per_s": clist(ev[:n_ev]),
           "delta_rhp_zeros_nyquist": nyq["Z"], "nyquist": nyq,
           "loop_stable": bool(ev[0].real < 0 and nyq["Z"] == 0)}
    if ob is not None:
        err = observer_error_eigenvalues(ob)
        out["observer_error_max_real_eigenvalue_per_s"] = float(np.max(err.real))
        out["theorem4_condition_b_b_p_gt_delta"] = bool(beam.b_b * p > ob.delta)
    return out


def _profiles(loop, res, y):
    u = res["u"] if loop.plant.input == "root_slope" else None
    return loop.profile(y, res["X"], u) if isinstance(loop, DPOLoop) else loop.profile(y, res["X"])


def _u_label(input):
    return "root slope u (rad)" if input == "root_slope" else "tip input u = xi_yyy(L) (1/m^2)"


def _u_unit(input):
    return "rad" if input == "root_slope" else "per_m2"


def _run_dpo(prm, ct, p, input, exo, t, t_ss, folder, name, title, columns):
    """Simulate one DPO loop of the Fig. 7 scenario; add columns; return its summary."""
    beam = prm.beam
    loop = DPOLoop(beam.make(input), ct, prm.observer.make(beam, p, input))
    res = loop.simulate(t, exo, loop.initial_state(prm.load), diverge_at=prm.diverge_factor * prm.R0)
    summ = {**_dpo_summary(loop, beam, p), **tracking_metrics(res, prm.R0, prm.omega, t_ss, prm.t_end)}
    summ["diverged"] = bool(res["diverged"])
    summ["final_load_estimate_m_per_s2"] = float(res["W"][-1, 0])
    columns[f"y_{name}_m"] = pad(t, res["t"], res["y"])
    columns[f"u_{name}_{_u_unit(input)}"] = pad(t, res["t"], res["u"])
    y_grid = np.linspace(0.0, beam.L, 81)
    write_run_plots(folder, name, title, res, _profiles(loop, res, y_grid), y_grid, _u_label(input))
    return summ, res


def _run_baseline(prm, exo, t, t_ss, folder, columns):
    beam, bs = prm.beam, prm.baseline
    design = FiniteStateDesign(beam.L, beam.a_b, beam.b_b, bs.n_modes, bs.q_y, bs.q_v, bs.q_u, bs.omega_r)
    loop = FiniteStateLoop(beam.make("root_slope"), design)
    res = loop.simulate(t, exo, loop.initial_state(prm.load), diverge_at=prm.diverge_factor * prm.R0)
    ev = loop.eigenvalues()
    d = np.array([0.0, 0.0, prm.load, 0.0])
    X = -np.linalg.solve(loop.A, loop.E @ d)
    row, col = loop.output_rows()["y"]
    T = loop.reference_tf([1j * prm.omega])[0]
    summ = {"controller": "finite_state_lqr", "design_modes": bs.n_modes,
            "lqr_weights": {"q_y": bs.q_y, "q_v": bs.q_v, "q_u": bs.q_u, "r": 1.0},
            "reference_lowpass_cutoff_rad_per_s": bs.omega_r, "k_r": float(design.k_r),
            "design_max_real_eigenvalue_per_s": float(design.design_eigenvalues()[0].real),
            "closed_loop_max_real_eigenvalue_per_s": float(ev[0].real),
            "closed_loop_rightmost_eigenvalues_per_s": clist(ev[:8]),
            "loop_stable": bool(ev[0].real < 0),
            "steady_load_offset_m": float(row @ X + col @ d),
            "design_model_reference_gain_at_omega": float(abs(T)),
            "design_model_phase_lag_deg_at_omega": float(-np.degrees(np.angle(T))),
            **tracking_metrics(res, prm.R0, prm.omega, t_ss, prm.t_end), "diverged": bool(res["diverged"])}
    columns["y_finite_state_m"] = pad(t, res["t"], res["y"])
    columns["u_finite_state_rad"] = pad(t, res["t"], res["u"])
    y_grid = np.linspace(0.0, beam.L, 81)
    write_run_plots(folder, "fig7a_finite_state", "Fig. 7a: finite-state LQR baseline", res,
                    loop.profile(y_grid, res["X"]), y_grid, _u_label("root_slope"))
    return summ, res


def _scenario_numbers(prm) -> dict:
    beam = prm.beam
    return {"L_m": beam.L, "a_b_m4_per_s2": beam.a_b, "b_b_m4_per_s": beam.b_b,
            "first_mode_rad_per_s": float(natural_frequencies(1, beam.L, beam.a_b)[0]),
            "first_mode_damping_ratio": float(beam.b_b * natural_frequencies(1, beam.L, beam.a_b)[0] / (2 * beam.a_b)),
            "uniform_load_per_mass_m_per_s2": prm.load,
            "load_only_tip_deflection_m": static_uniform_load_tip(beam.L, beam.a_b, prm.load),
            "reference": f"R0 sin(omega t), R0 = {prm.R0} m, omega = {prm.omega} rad/s",
            "R0_m": prm.R0, "omega_rad_per_s": prm.omega, "t_end_s": prm.t_end,
            "steady_window_s": [prm.t_end - prm.steady_periods * 2 * np.pi / prm.omega, prm.t_end],
            "plant": f"{beam.plant} n = {beam.n}", "observer_modes": prm.observer.n_modes,
            "initial_state": "beam at rest in its loaded equilibrium; particular half = measured deflection; "
                             "load estimate 0; homogeneous half and controllers at 0"}


def _planner_sweep(prm, spec: PlannerSpec) -> list[dict]:
    beam = prm.beam
    rows = []
    thr = root_planner_threshold(spec.N, beam.L, spec.coefficients, beam.a_b, beam.b_b)
    for p in prm.p_sweep:
        ct = root_planner(spec.N, beam.L, beam.a_b, beam.b_b, p, spec.coefficients)
        Gc0 = float(beam_tip_tf([0.0], beam.L, beam.a_b, beam.b_b, p)[0].real)
        row = {"N": spec.N, "coefficients": spec.coefficients, "p_per_m4": p, "planner_threshold_per_m4": thr,
               "planner_stable": ct.is_stable(), "K0_rad_per_m": ct.static_gain(), "Gc0_m_per_rad": Gc0,
               "K0_Gc0": ct.static_gain() * Gc0,
               "steady_error": steady_error(ct.static_gain(), Gc0, beam.L),
               "abs_T_minus_1_at_omega": float(abs(tracking_tf([1j * prm.omega], ct, beam.L, beam.a_b, beam.b_b, p)[0] - 1))}
        row["delta_rhp_zeros"] = count_rhp_zeros(ct, beam.L, beam.a_b, beam.b_b, p)["Z"]
        row["loop_stable"] = bool(row["planner_stable"] and row["delta_rhp_zeros"] == 0)
        rows.append(row)
    return rows


def _verdict(s: dict, target: float) -> str:
    if s.get("diverged") or not s.get("loop_stable", True):
        return "unstable loop"
    rms = s.get("rms_error_over_R0_steady")
    if rms is None:
        return "did not complete"
    return "tracks" if rms < target else "does not track (steady rms error %.3g R0)" % rms


# ---------------------------------------------------------------- scenarios
def run_fig7(prm: Fig7Params, folder, progress: bool = True) -> dict:
    """[W] Fig. 7: baseline vs DPO + root-slope planning; planner p sweep."""
    t, t_ss = _horizon(prm)
    exo = sinusoid_exo(prm.R0, prm.omega, prm.load)
    columns = {"t_s": t, "R_m": prm.R0 * np.sin(prm.omega * t)}
    controllers = {}
    controllers["finite_state"], res_fs = _run_baseline(prm, exo, t, t_ss, folder, columns)
    beam = prm.beam
    results = {"finite_state": res_fs}
    for spec in prm.planners:
        name = f"dpo_N{spec.N}_{spec.coefficients}"
        ct = root_planner(spec.N, beam.L, beam.a_b, beam.b_b, prm.p, spec.coefficients)
        title = f"DPO + N = {spec.N} root planner ({spec.coefficients}), p = {prm.p:g}"
        s, res = _run_dpo(prm, ct, prm.p, "root_slope", exo, t, t_ss, folder, name, title, columns)
        Gc0 = float(beam_tip_tf([0.0], beam.L, beam.a_b, beam.b_b, prm.p)[0].real)
        s.update({"planner_threshold_per_m4": root_planner_threshold(spec.N, beam.L, spec.coefficients, beam.a_b, beam.b_b),
                  "K0_rad_per_m": ct.static_gain(), "Gc0_m_per_rad": Gc0,
                  "steady_error_formula": steady_error(ct.static_gain(), Gc0, beam.L)})
        controllers[name], results[name] = s, res
    for name in controllers:
        controllers[name]["verdict"] = _verdict(controllers[name], 0.05)
    folder.write_table("data.csv", columns)
    sweep = [row for spec in prm.planners for row in _planner_sweep(prm, spec)]
    folder.write_table("p_sweep.csv", {k: [r[k] for r in sweep] for k in sweep[0]})
    _plot_comparison(folder, "fig7_comparison", "Fig. 7: tip output vs reference", results, prm.R0)
    findings = [f"{n}: {c['verdict']}" for n, c in controllers.items()]
    stable_any = {f"N{s.N}_{s.coefficients}": [r["p_per_m4"] for r in sweep
                                                if r["N"] == s.N and r["coefficients"] == s.coefficients and r["loop_stable"]]
                  for s in prm.planners}
    findings.append("root-slope planners over the p sweep: loop stable (planner stable and Delta(s) without "
                    "right-half-plane zeros) only at p = " + "; ".join(f"{k}: {v}" for k, v in stable_any.items())
                    + "; |K(0) G_c(0) - 1| >= %.3g over the sweep wherever the planner is stable"
                    % min(abs(r["K0_Gc0"] - 1) for r in sweep if r["planner_stable"]))
    fs = controllers["finite_state"]
    return {"stop_reason": "horizon reached for every stable loop; unstable loops stopped when |y| exceeded "
                           f"{prm.diverge_factor:g} R0",
            "units": UNITS_NORMALISED, "scenario_numbers": _scenario_numbers(prm),
            "controllers": controllers, "p_sweep": sweep, "findings": findings,
            "paper_claim": "Fig. 7b (DPO + 7th-degree planning) tracks better than the baseline with almost no "
                           "phase lag; Fig. 7a baseline error below 5 % of the amplitude with a phase lag",
            "reproduced": {
                "fig7a_baseline_below_5_percent": bool((fs.get("rms_error_over_R0_steady") or np.inf) < 0.05),
                "fig7b_planner_tracks": any(c["verdict"] == "tracks" for n, c in controllers.items() if n.startswith("dpo"))}}


def _plot_comparison(folder, name, title, results: dict, R0: float):
    """Overlay of the tip output and error of several runs (NaN after a run stopped)."""
    first = max(results.values(), key=lambda r: len(r["t"]))
    t_ref = first["t"]
    series_y = {"reference R": first["R"]}
    series_e = {}
    window = 5.0 * R0 + np.max(np.abs(first["y"][: max(1, len(first["y"]) // 20)]))
    for n, r in results.items():
        y, e = pad(t_ref, r["t"], r["y"]), pad(t_ref, r["t"], r["y"] - r["R"])
        label = n
        if r.get("diverged"):
            label = f"{n} (diverged; cut at |y| > {window:.2g} m)"
            cut = np.abs(y) > window
            y[cut], e[cut] = np.nan, np.nan
        series_y[label], series_e[label] = y, e
    plot_time_histories(t_ref, {"tip xi(L) (m)": series_y, "error y - R (m)": series_e},
                        folder.plots / f"{name}.png", title=title)


def run_fig7_tracking(prm: Fig7TrackingParams, folder, progress: bool = True) -> dict:
    """Designs that track on the Fig. 7 scenario: H = LP/G_c(0) (root slope) and (74) (tip force)."""
    t, t_ss = _horizon(prm)
    exo = sinusoid_exo(prm.R0, prm.omega, prm.load)
    beam = prm.beam
    columns = {"t_s": t, "R_m": prm.R0 * np.sin(prm.omega * t)}
    designs, results = {}, {}
    tf = prm.tf
    cts = [("tf_root_slope", lowpass_dpo_controller(beam.L, beam.a_b, beam.b_b, tf.p, tf.omega_f, tf.order,
                                                    "root_slope", tf.kind), tf.p, "root_slope",
            f"H = LP/G_c(0), {tf.kind} order {tf.order}, omega_f = {tf.omega_f:g}, p = {tf.p:g}")]
    for m in prm.tip.output_maps:
        cts.append((f"tip74_{m}", tip_force_planner(beam.L, beam.a_b, beam.b_b, prm.tip.p, m), prm.tip.p,
                    "tip_force", f"tip-force law (74), {m} map, p = {prm.tip.p:g}"))
    for name, ct, p, input, title in cts:
        s, res = _run_dpo(prm, ct, p, input, exo, t, t_ss, folder, name, title, columns)
        loop = DPOLoop(beam.make(input), ct, prm.observer.make(beam, p, input))
        s["delta_zero_check"] = [{"discrete": clist(c["discrete"])[0], "pde_zero": clist(c["pde_zero"])[0],
                                  "abs_delta": c["abs_delta"], "matched": c["matched"]}
                                 for c in delta_zero_check(loop, beam.L, beam.a_b, beam.b_b, p, n_check=4)]
        Gc0 = float(beam_tip_tf([0.0], beam.L, beam.a_b, beam.b_b, p, input)[0].real)
        P0 = beam.L if input == "root_slope" else -beam.L**3 / 3
        T = tracking_tf([1j * prm.omega], ct, beam.L, beam.a_b, beam.b_b, p)[0]
        s.update({"K0": ct.static_gain(), "Gc0": Gc0, "K0_Gc0": ct.static_gain() * Gc0,
                  "steady_error_formula": steady_error(ct.static_gain(), Gc0, P0),
                  "T_at_omega_abs": float(abs(T)), "T_at_omega_phase_lag_deg": float(-np.degrees(np.angle(T))),
                  "robustness_delta_rhp_zeros": {f"{f:g}": count_rhp_zeros(ct, beam.L, beam.a_b, beam.b_b, p,
                                                                          plant=(beam.L, f * beam.a_b, f * beam.b_b))["Z"]
                                                 for f in prm.robustness_factors}})
        if p == 0.0:
            s["delta_note"] = ("p = 0: G_c = P for the nominal plant, so Delta(s) = 1 has no zeros; the closed-loop "
                               "eigenvalues are those of the plant, the homogeneous half (the same), the controller and "
                               "the observer error (pole-zero cancellations), hence no match in delta_zero_check; see "
                               "robustness_delta_rhp_zeros for a perturbed plant")
        s["verdict"] = _verdict(s, prm.target_rms)
        s["meets_target"] = s["verdict"] == "tracks"
        designs[name], results[name] = s, res
    folder.write_table("data.csv", columns)
    _plot_comparison(folder, "fig7_tracking_comparison", "Fig. 7 scenario: tracking designs", results, prm.R0)
    tf_map = []
    for p in prm.tf_map_p:
        for wf in prm.tf_map_omega_f:
            ct = lowpass_dpo_controller(beam.L, beam.a_b, beam.b_b, p, wf, tf.order, "root_slope", tf.kind)
            T = tracking_tf([1j * prm.omega], ct, beam.L, beam.a_b, beam.b_b, p)[0]
            tf_map.append({"p_per_m4": p, "omega_f_rad_per_s": wf,
                           "delta_rhp_zeros": count_rhp_zeros(ct, beam.L, beam.a_b, beam.b_b, p)["Z"],
                           "abs_T_minus_1_at_omega": float(abs(T - 1))})
    tip_map = []
    for m in prm.tip.output_maps:
        for p in prm.tip_map_p:
            ct = tip_force_planner(beam.L, beam.a_b, beam.b_b, p, m)
            Gc0 = float(beam_tip_tf([0.0], beam.L, beam.a_b, beam.b_b, p, "tip_force")[0].real)
            T = tracking_tf([1j * prm.omega], ct, beam.L, beam.a_b, beam.b_b, p)[0]
            tip_map.append({"output_map": m, "p_per_m4": p,
                            "delta_rhp_zeros": count_rhp_zeros(ct, beam.L, beam.a_b, beam.b_b, p)["Z"],
                            "steady_error": steady_error(ct.static_gain(), Gc0, -beam.L**3 / 3),
                            "abs_T_minus_1_at_omega": float(abs(T - 1))})
    folder.write_table("tf_map.csv", {k: [r[k] for r in tf_map] for k in tf_map[0]})
    folder.write_table("tip_map.csv", {k: [r[k] for r in tip_map] for k in tip_map[0]})
    stable_fast = [r for r in tf_map if r["p_per_m4"] > 0 and r["delta_rhp_zeros"] == 0]
    sigma1 = -beam.b_b * natural_frequencies(1, beam.L, beam.a_b)[0] ** 2 / (2 * beam.a_b)
    findings = [f"{n}: {d['verdict']}; rms error {d['rms_error_over_R0_steady']:.3g} R0 on the steady window, "
                f"{d['rms_error_over_R0_full']:.3g} R0 over the whole run (start transient); phase lag "
                f"{d['phase_lag_deg']:.3g} deg; rightmost closed-loop eigenvalue real part "
                f"{d['closed_loop_max_real_eigenvalue_per_s']:.3g} 1/s vs {sigma1:.3g} 1/s for the open-loop first mode; "
                f"Delta(s) RHP zeros {d['delta_rhp_zeros_nyquist']}; plant-error robustness "
                f"(factor on a_b, b_b: RHP zeros) {d['robustness_delta_rhp_zeros']}"
                if d["rms_error_over_R0_steady"] is not None else f"{n}: {d['verdict']}" for n, d in designs.items()]
    findings.append("root-slope H = LP/G_c(0) with p > 0: stable (no RHP zeros of Delta) only for "
                    + (", ".join(f"(p={r['p_per_m4']:g}, omega_f={r['omega_f_rad_per_s']:g}: |T-1|={r['abs_T_minus_1_at_omega']:.3g})"
                                 for r in stable_fast) or "none of the mapped (p, omega_f)")
                    + "; with p = 0, G_c = P and Delta = 1 for the nominal plant only")
    return {"stop_reason": "horizon reached for every stable loop", "units": UNITS_NORMALISED,
            "scenario_numbers": _scenario_numbers(prm), "target_rms_error_over_R0_steady": prm.target_rms,
            "target_note": "the target is evaluated on the steady window (last steady_periods periods): no design "
                           "adds damping to the first bending mode, so the start transient (unknown load, "
                           "reference start) rings with the open-loop decay rate",
            "designs": designs, "tf_map": tf_map, "tip_map": tip_map, "findings": findings,
            "any_design_meets_target": any(d["meets_target"] for d in designs.values())}


def run_fig9(prm: Fig9Params, folder, progress: bool = True) -> dict:
    """[W] Fig. 9: tip-force law (74), p = 500, impulse at t = 17 s; open vs closed loop."""
    beam = prm.beam
    t = np.arange(0.0, prm.t_end + 0.5 * prm.dt_out, prm.dt_out)
    pulse = half_sine_pulse(prm.impulse_time, prm.impulse_width, prm.impulse)
    exo = sinusoid_exo(prm.R0, prm.omega, 0.0, pulse)
    exo_quiet = sinusoid_exo(prm.R0, prm.omega, 0.0)
    breaks = (prm.impulse_time, prm.impulse_time + prm.impulse_width)
    period = 2 * np.pi / prm.omega
    pre = (t >= prm.impulse_time - period) & (t < prm.impulse_time)
    columns = {"t_s": t, "R_m": prm.R0 * np.sin(prm.omega * t), "impulse_force_per_mass_m2_per_s2": [pulse(x) for x in t]}
    runs, results = {}, {}
    cases = [("open_loop", static_tip_feedforward(beam.L), None, "open loop: u = -3 R / L^3 (71)")]
    cases += [(f"closed_loop_{m}", tip_force_planner(beam.L, beam.a_b, beam.b_b, prm.p, m), prm.p,
               f"DPO + tip-force law (74), {m} map, p = {prm.p:g}") for m in prm.output_maps]
    y_grid = np.linspace(0.0, beam.L, 81)
    for name, ct, p, title in cases:
        ob = prm.observer.make(beam, p, "tip_force") if p is not None else None
        loop = DPOLoop(beam.make("tip_force"), ct, ob)
        X0 = loop.initial_state(0.0)
        res = loop.simulate(t, exo, X0, breaks=breaks, diverge_at=1e3 * prm.R0)
        quiet = loop.simulate(t, exo_quiet, X0, diverge_at=1e3 * prm.R0)
        n = min(len(res["t"]), len(quiet["t"]))
        dev = res["y"][:n] - quiet["y"][:n]
        after = res["t"][:n] >= prm.impulse_time
        t_after = res["t"][:n][after]
        peak = float(np.max(np.abs(dev[after]))) if np.any(after) else float("nan")
        rate = envelope_decay_rate(t_after, dev[after])
        last_above = t_after[np.abs(dev[after]) > 0.1 * peak]
        recovered = bool(last_above.size and last_above[-1] < t_after[-1] - 2 * np.pi / prm.omega)
        e = res["y"] - res["R"]
        s = {"title": title, "diverged": bool(res["diverged"]),
             "rms_error_over_R0_before_impulse": float(np.sqrt(np.mean(e[pre[: len(e)]] ** 2)) / prm.R0),
             "impulse_peak_deviation_m": peak,
             "impulse_deviation_decay_rate_per_s": rate,
             "time_to_10pct_of_peak_s": float(last_above[-1] - prm.impulse_time) if recovered else None,
             "time_to_10pct_of_peak_note": "reached" if recovered else "not reached within the horizon",
             "deviation_envelope_at_end_m": float(np.max(np.abs(dev[-int(round(2 * np.pi / prm.omega / prm.dt_out)):])))}
        if p is not None:
            s.update(_dpo_summary(loop, beam, p))
            Gc0 = float(beam_tip_tf([0.0], beam.L, beam.a_b, beam.b_b, p, "tip_force")[0].real)
            s["steady_error_formula"] = steady_error(ct.static_gain(), Gc0, -beam.L**3 / 3)
            s["static_gain_K0_per_m3"] = ct.static_gain()
        else:
            ev = loop.eigenvalues()
            s.update({"open_loop_max_real_eigenvalue_per_s": float(ev[0].real),
                      "open_loop_rightmost_eigenvalues_per_s": clist(ev[:4])})
        runs[name], results[name] = s, res
        columns[f"y_{name}_m"] = pad(t, res["t"], res["y"])
        columns[f"u_{name}_per_m2"] = pad(t, res["t"], res["u"])
        write_run_plots(folder, f"fig9_{name}", f"Fig. 9: {title}", res,
                        loop.profile(y_grid, res["X"]), y_grid, _u_label("tip_force"))
    folder.write_table("data.csv", columns)
    _plot_comparison(folder, "fig9_comparison", "Fig. 9: tip displacement, impulse at t = %g s" % prm.impulse_time,
                     results, prm.R0)
    w1 = float(natural_frequencies(1, beam.L, beam.a_b)[0])
    sweep = []
    for zeta in prm.zeta_sweep:
        b = 2 * zeta * beam.a_b / w1
        for m in prm.output_maps:
            ct = tip_force_planner(beam.L, beam.a_b, b, prm.p, m)
            sweep.append({"first_mode_damping_ratio": zeta, "b_b_m4_per_s": b, "output_map": m,
                          "delta_rhp_zeros": count_rhp_zeros(ct, beam.L, beam.a_b, b, prm.p)["Z"]})
    ol = runs["open_loop"]
    findings = []
    for name, s in runs.items():
        if name == "open_loop":
            continue
        findings.append(
            f"{name}: loop stable {s['loop_stable']}; tracking rms before the impulse {s['rms_error_over_R0_before_impulse']:.3g} R0 "
            f"(steady static error formula {s['steady_error_formula']:.3g}); impulse peak deviation "
            f"{s['impulse_peak_deviation_m']:.3g} m vs {ol['impulse_peak_deviation_m']:.3g} m open loop; envelope decay rate "
            f"{s['impulse_deviation_decay_rate_per_s']:.3g} 1/s vs {ol['impulse_deviation_decay_rate_per_s']:.3g} 1/s open loop "
            f"(rightmost eigenvalue real parts {s['closed_loop_max_real_eigenvalue_per_s']:.3g} vs "
            f"{ol['open_loop_max_real_eigenvalue_per_s']:.3g} 1/s)")
    findings.append("Delta(s) right-half-plane zeros vs first-mode damping ratio: "
                    + "; ".join(f"zeta={r['first_mode_damping_ratio']:g} {r['output_map']}: {r['delta_rhp_zeros']}" for r in sweep))
    return {"stop_reason": "horizon reached" if not any(s["diverged"] for s in runs.values())
            else "a loop diverged (|y| > 1000 R0) and was stopped",
            "units": "SI (m, s; a_b m^4/s^2, b_b m^4/s, p 1/m^4, u = xi_yyy(L) in 1/m^2, impulse per unit mass m^2/s)",
            "scenario_numbers": {"L_m": beam.L, "a_b_m4_per_s2": beam.a_b, "b_b_m4_per_s": beam.b_b,
                                 "first_mode_rad_per_s": w1, "first_mode_damping_ratio": beam.b_b * w1 / (2 * beam.a_b),
                                 "p_per_m4": prm.p, "p_L4": prm.p * beam.L**4, "R0_m": prm.R0, "omega_rad_per_s": prm.omega,
                                 "impulse_time_s": prm.impulse_time, "impulse_per_mass_m2_per_s": prm.impulse,
                                 "impulse_width_s": prm.impulse_width, "plant": f"{beam.plant} n = {beam.n}",
                                 "not_modelled": "breeze disturbances of the experiment; actuator map (73)"},
            "runs": runs, "damping_sweep": sweep, "findings": findings,
            "paper_claim": "closed loop: negligible tracking error and rapid convergence after the impulse; "
                           "open loop: very long ringing"}


SCENARIOS: dict = {
    "bending_fig7": Scenario(Fig7Params, run_fig7, "[W] Fig. 7: finite-state baseline vs DPO + root-slope "
                             "trajectory planning (N = 7, N = 5) under an unknown uniform load"),
    "bending_fig7_tracking": Scenario(Fig7TrackingParams, run_fig7_tracking, "Fig. 7 scenario: bending DPO "
                                      "designs that track (H = LP/G_c(0) and the tip-force law (74))"),
    "bending_fig9": Scenario(Fig9Params, run_fig9, "[W] Fig. 9: tip-force DPO law (74), p = 500, impulse at "
                             "t = 17 s, open vs closed loop"),
}
