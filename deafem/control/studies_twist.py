"""Twist and DPO scenarios of the ``control`` study kind.

``SCENARIOS`` maps a scenario name to a :class:`~deafem.control.scenario.Scenario`.
Units: SI. The seed's normalised twist case is ``a = 1 m^2/s^2``, ``L = 1 m``
(time in s); the [D] example is in SI as printed (``L = 0.1 m``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..config.base import Length, StrictModel, Time
from .backstepping import BacksteppingController, BacksteppingLoop, TrajectoryPlanner
from .plotting import plot_time_histories
from .scenario import Scenario
from .study_tools import Discretization, crossings, growth_rate, write_profiles
from .studies_dpo import SCENARIOS as DPO_SCENARIOS
from .twist_plant import Reference, TwistOperator, analytic_eigenvalues, propagate_exact, spectral_abscissa
from .twist_tip import AdaptiveLaw, RollingMomentLaw, RootRollingLoop, TipLoop, TipTrackingLaw


class TwistBeam(StrictModel):
    """Twist beam coefficients: ``a`` (m^2/s^2), ``b`` (m^2/s), span ``L`` (m)."""

    a: float = Field(1.0, gt=0)
    b: float = Field(0.1, gt=0)
    L: Length = Field(1.0, gt=0)


def _profiles(op, Z, y):
    """``theta(t, y)`` (rad) rows = times, from full coefficients ``Z`` (rows = times)."""
    return Z @ op.basis.values(y).T


def _l2(op, Z):
    """L2 norm over the span (rad m^0.5) per time."""
    return np.sqrt(np.einsum("ki,ij,kj->k", Z, op.Mf, Z))


# ===========================================================================
# Fig. 5: backstepping regulation
# ===========================================================================
class Fig5Params(StrictModel):
    """[W] Fig. 5: root backstepping regulation (``H = 0``, ``v^r = 0``)."""

    beam: TwistBeam = TwistBeam()
    M_over_a: float = Field(8.0, description="M/a in 1/m^2")
    p_values: list[float] = Field([4.0, 8.0], min_length=1, description="gains p (1/m^2) with constant M")
    p_varying: float = Field(8.0, description="gain p (1/m^2) for M(y) = M (1 - (y/L)^2)")
    theta0_sine: float = Field(0.1, description="initial twist 0.1 sin(pi y/2L) amplitude (rad)")
    theta0_const: float = Field(0.05, description="initial uniform twist (rad)")
    t_end: Time = Field(30.0, gt=0)
    n_out: int = Field(301, ge=11)
    discretization: Discretization = Discretization(kind="fe", n=24, order=2)
    check: Discretization = Discretization(kind="galerkin", n=32)


def _fig5_cases(prm: Fig5Params):
    a, L = prm.beam.a, prm.beam.L
    M = prm.M_over_a * a
    cases = [(f"p{p:g}", p, M, "constant") for p in prm.p_values]
    cases.append((f"p{prm.p_varying:g}_My", prm.p_varying, lambda y: M * (1 - (y / L) ** 2), "M(1-y^2)"))
    return cases


def run_fig5(prm: Fig5Params, folder, progress: bool) -> dict:
    """Simulate the closed loop (31) exactly (matrix exponential) for each case; write
    ``data.csv`` (time histories), ``plots/profiles_<case>.png`` and ``plots/histories.png``."""
    a, b, L = prm.beam.a, prm.beam.b, prm.beam.L
    t = np.linspace(0.0, prm.t_end, prm.n_out)
    y = np.linspace(0.0, L, 81)
    theta0 = lambda x: prm.theta0_sine * np.sin(np.pi * x / (2 * L)) + prm.theta0_const  # noqa: E731
    basis, check_basis = prm.discretization.make(L), prm.check.make(L)
    cols = {"t_s": t}
    hist = {"log10 L2 norm of\ntheta (rad m^0.5)": {}}
    stable_hist = {"root twist U (rad)": {}, "tip twist (rad)": {}}
    cases = {}
    for name, p, M, kind in _fig5_cases(prm):
        op = TwistOperator(basis, a, b, M)
        loop = BacksteppingLoop(op, BacksteppingController(p, L))
        J = loop.matrix()
        X = propagate_exact(J, loop.initial_state(theta0), t)
        Z = loop.full(t, X)
        norm = _l2(op, Z)
        cols[f"theta_L2_{name}_rad_m0.5"] = norm
        cols[f"U_root_{name}_rad"] = Z[:, 0]
        cols[f"theta_tip_{name}_rad"] = Z @ op.tip
        cols[f"lift_int_theta_{name}_rad_m"] = Z @ op.lift
        hist["log10 L2 norm of\ntheta (rad m^0.5)"][name] = np.log10(norm)
        lam = np.linalg.eigvals(J)
        sa = float(np.max(lam.real))
        if sa < 0:
            stable_hist["root twist U (rad)"][name] = Z[:, 0]
            stable_hist["tip twist (rad)"][name] = Z @ op.tip
        write_profiles(folder, f"profiles_{name}", y, t, _profiles(op, Z, y), ylabel="twist theta (rad)",
                       title=f"backstepping, M/a = {prm.M_over_a:g} 1/m^2 ({kind}), p = {p:g} 1/m^2",
                       spacing="quadratic" if sa < 0 else "linear")
        check_sa = spectral_abscissa(BacksteppingLoop(TwistOperator(check_basis, a, b, M),
                                                      BacksteppingController(p, L)).matrix())
        info = {
            "p_per_m2": p, "M_profile": kind, "stable": bool(sa < 0),
            "spectral_abscissa_per_s": sa, f"spectral_abscissa_{prm.check.label()}_per_s": check_sa,
            "measured_growth_rate_per_s": growth_rate(t, norm),
            "norm_ratio_final_over_initial": float(norm[-1] / norm[0]),
        }
        if kind == "constant":
            ref = analytic_eigenvalues(a, b, M, L, p=p, n_modes=1)[0]
            info["theory_slowest_mode_eq15_re_im_per_s"] = [[float(v.real), float(v.imag)] for v in ref]
            info["theory_spectral_abscissa_per_s"] = float(np.max(ref.real))
        cases[name] = info
    folder.write_table("data.csv", cols)
    plot_time_histories(t, hist, folder.plots / "histories.png",
                        title=f"[W] Fig. 5: backstepping regulation, M/a = {prm.M_over_a:g} 1/m^2")
    if stable_hist["root twist U (rad)"]:
        plot_time_histories(t, stable_hist, folder.plots / "histories_stable_cases.png",
                            title="[W] Fig. 5: stable cases, root input and tip twist")
    pstar = prm.M_over_a - np.pi**2 / (4 * L**2)
    return {
        "units": "SI, normalised case a = 1 m^2/s^2, L = 1 m; t in s, theta in rad, p in 1/m^2, rates in 1/s",
        "discretization": prm.discretization.label(),
        "theory_threshold_p_per_m2": pstar,
        "cases": cases,
        "note": ("Growth/decay rates of the simulation equal the spectral abscissa of the closed loop "
                 "and, for constant M, the slowest root of (15). The kernel (17) ignores M(y); "
                 "the M(1-y^2) case is stable at the chosen p but its threshold is not given by (14)."),
        "stop_reason": f"simulated the {len(cases)} cases to t_end = {prm.t_end:g} s",
    }


# ===========================================================================
# stability map of the backstepping gain p
# ===========================================================================
class BacksteppingMapParams(StrictModel):
    """Sweep ``p`` and locate the closed-loop stability threshold on several bases."""

    beam: TwistBeam = TwistBeam()
    M_over_a: float = 8.0
    p_min: float = 0.0
    p_max: float = 12.0
    n_p: int = Field(61, ge=3)
    galerkin_modes: list[int] = [8, 16, 32, 64]
    fe_elements: list[int] = [8, 16, 32]
    fe_order: Literal[1, 2] = 2
    include_varying_M: bool = True


def run_backstepping_map(prm: BacksteppingMapParams, folder, progress: bool) -> dict:
    """Spectral abscissa versus ``p`` (data.csv, plots/map.png) and the threshold per resolution."""
    a, b, L = prm.beam.a, prm.beam.b, prm.beam.L
    M = prm.M_over_a * a
    grid = np.linspace(prm.p_min, prm.p_max, prm.n_p)
    discs = [Discretization(kind="galerkin", n=n) for n in prm.galerkin_modes] + \
        [Discretization(kind="fe", n=n, order=prm.fe_order) for n in prm.fe_elements]
    theory = prm.M_over_a - np.pi**2 / (4 * L**2)
    cols = {"p_per_m2": grid}
    thresholds, curves = {}, {}

    def sa_fun(basis, Mc):
        op = TwistOperator(basis, a, b, Mc)
        return lambda p: spectral_abscissa(BacksteppingLoop(op, BacksteppingController(p, L)).matrix())

    for d in discs:
        f = sa_fun(d.make(L), M)
        vals = np.array([f(p) for p in grid])
        cols[f"spectral_abscissa_{d.label()}_per_s"] = vals
        curves[d.label()] = vals
        roots = crossings(f, grid, vals)
        thresholds[d.label()] = {"threshold_p_per_m2": roots[0] if roots else None,
                                 "relative_error": (roots[0] - theory) / theory if roots else None}
    out = {}
    if prm.include_varying_M:
        d = discs[-1]
        f = sa_fun(d.make(L), lambda y: M * (1 - (y / L) ** 2))
        vals = np.array([f(p) for p in grid])
        cols[f"spectral_abscissa_My_{d.label()}_per_s"] = vals
        curves[f"M(1-y^2), {d.label()}"] = vals
        roots = crossings(f, grid, vals)
        out["varying_M_threshold_p_per_m2"] = roots[0] if roots else None
        out["varying_M_discretization"] = d.label()
    folder.write_table("data.csv", cols)
    plot_time_histories(grid, {"max Re(lambda) (1/s)": curves}, folder.plots / "map.png", xlabel="gain p (1/m^2)",
                        title=f"backstepping stability map, M/a = {prm.M_over_a:g} 1/m^2; theory p* = {theory:.4f}")
    finest = {k: thresholds[d.label()] for k, d in (("galerkin", discs[len(prm.galerkin_modes) - 1]),
                                                     ("fe", discs[-1]))}
    return {
        "units": "p in 1/m^2, eigenvalues in 1/s (a = 1 m^2/s^2, L = 1 m unless set)",
        "theory_threshold_p_per_m2": theory,
        "thresholds": thresholds,
        "finest": finest,
        **out,
        "note": "threshold = first p where the closed-loop spectral abscissa changes sign (Brent refinement)",
        "stop_reason": f"swept {prm.n_p} values of p on {len(discs)} discretizations",
    }


# ===========================================================================
# Fig. 6: adaptive tip control
# ===========================================================================
class Fig6Params(StrictModel):
    """[W] Fig. 6: adaptive tip law (41') + (43) tracking ``int theta dy = H``."""

    beam: TwistBeam = TwistBeam()
    H: float = Field(0.05, description="target of int theta dy (rad m)")
    k: float = Field(4.0, gt=0, description="1/s^2")
    kc: float = Field(4.0, gt=0, description="1/s")
    gamma: float = Field(1e4, gt=0, description="normalised adaptation gain of (43) with Q = I")
    B1: float = Field(20.0, gt=0, description="projection bound on |Mhat| (1/s^2)")
    projection: Literal["smooth", "box"] = "smooth"
    measurement: Literal["consistent", "pointwise"] = "consistent"
    M_over_a_cases: list[float] = Field([1.0, 10.0], description="constant M/a (1/m^2) cases (a), (b)")
    varying_M0_over_a: float = Field(10.0, description="M0/a of case (c), M(y) = M0 (1 - (y/L)^2)")
    t_end: Time = Field(30.0, gt=0)
    n_out: int = Field(301, ge=11)
    discretization: Discretization = Discretization(kind="fe", n=16, order=2)


def run_fig6(prm: Fig6Params, folder, progress: bool) -> dict:
    """Simulate the three cases; write e(t), u(t), Mhat(t), profiles and a summary."""
    a, b, L = prm.beam.a, prm.beam.b, prm.beam.L
    t = np.linspace(0.0, prm.t_end, prm.n_out)
    y = np.linspace(0.0, L, 81)
    basis = prm.discretization.make(L)
    cases = [(f"M{r:g}", r * a, "constant") for r in prm.M_over_a_cases]
    M0 = prm.varying_M0_over_a * a
    cases.append((f"M0_{prm.varying_M0_over_a:g}_varying", lambda yy: M0 * (1 - (yy / L) ** 2), "M0(1-y^2)"))
    cols = {"t_s": t}
    hist = {"error e (rad m)": {}, "tip input u (rad/m)": {}, "estimate Mhat (1/s^2)": {}}
    summary = {}
    for name, M, kind in cases:
        op = TwistOperator(basis, a, b, M)
        law = AdaptiveLaw(prm.gamma, prm.B1, prm.k, prm.kc, projection=prm.projection)
        loop = TipLoop(op, TipTrackingLaw(0.0, prm.k, prm.kc), Reference("constant", prm.H),
                       measurement=prm.measurement, adaptive=law)
        X = loop.simulate(t, Mhat0=0.0)
        n = op.n
        e = X[:, :n] @ loop.c - prm.H
        u, Mhat = X[:, 2 * n], X[:, 2 * n + 1]
        cols[f"e_{name}_rad_m"], cols[f"u_{name}_rad_per_m"], cols[f"Mhat_{name}_per_s2"] = e, u, Mhat
        hist["error e (rad m)"][name] = e
        hist["tip input u (rad/m)"][name] = u
        hist["estimate Mhat (1/s^2)"][name] = Mhat
        Z = np.column_stack([np.zeros(len(t)), X[:, :n]])
        prof = _profiles(op, Z, y)
        write_profiles(folder, f"profiles_{name}", y, t, prof, ylabel="twist theta (rad)",
                       title=f"adaptive tip control, M = {kind}, H = {prm.H:g} rad m")
        ol = spectral_abscissa(op.open_loop_matrix())
        info = {
            "M_profile": kind, "open_loop_spectral_abscissa_per_s": ol, "open_loop_stable": bool(ol < 0),
            "e_final_rad_m": float(e[-1]), "max_abs_e_last_third_rad_m": float(np.max(np.abs(e[t >= 2 * prm.t_end / 3]))),
            "u_final_rad_per_m": float(u[-1]), "Mhat_final_per_s2": float(Mhat[-1]),
            "max_abs_Mhat_per_s2": float(np.max(np.abs(Mhat))), "within_projection_bound": bool(np.max(np.abs(Mhat)) <= prm.B1),
            "frozen_Mhat_closed_loop_spectral_abscissa_per_s": spectral_abscissa(loop.matrix(float(Mhat[-1]))),
        }
        if kind == "constant":
            k = np.sqrt(M / a)
            C = prm.H * k / (1 - np.cos(k * L))
            steady = C * np.sin(k * y)
            info.update({"M_per_s2": M, "theory_u_steady_rad_per_m": float(C * k * np.cos(k * L)),
                         "steady_profile_max_rel_deviation": float(np.max(np.abs(prof[-1] - steady)) / abs(C))})
        summary[name] = info
    folder.write_table("data.csv", cols)
    plot_time_histories(t, hist, folder.plots / "histories.png",
                        title=f"[W] Fig. 6: adaptive tip control, gamma = {prm.gamma:g}")
    return {
        "units": "SI, normalised a = 1 m^2/s^2, L = 1 m; e in rad m, u = theta_y(L) in rad/m, Mhat in 1/s^2, t in s",
        "discretization": prm.discretization.label(),
        "cases": summary,
        "note": ("the regressor is (H + e): with H = 0.05 rad m the adaptation speed scales with gamma H^2, "
                 "so gamma of order 1e4 or more is needed. Case (c) uses a scalar Mhat for M(y): Mhat converges "
                 "to the value with Mhat int theta = int M theta for the final profile, not to M0."),
        "stop_reason": f"simulated the {len(cases)} cases to t_end = {prm.t_end:g} s",
    }


# ===========================================================================
# stability margins of tip control (the 16x claim) and rolling-moment laws
# ===========================================================================
class TipMarginParams(StrictModel):
    """Sweep ``M/a`` for the open loop, the tip law (33) and the rolling-moment laws (``H = 0``)."""

    beam: TwistBeam = TwistBeam()
    Mr_min: float = 0.0
    Mr_max: float = 45.0
    n_M: int = Field(91, ge=3)
    k: float = 4.0
    kc: float = 4.0
    discretizations: list[Discretization] = [Discretization(kind="fe", n=16, order=2),
                                             Discretization(kind="fe", n=32, order=2),
                                             Discretization(kind="galerkin", n=32)]


def run_tip_margin(prm: TipMarginParams, folder, progress: bool) -> dict:
    """Spectral abscissa versus ``M/a``; thresholds per loop and discretization."""
    a, b, L = prm.beam.a, prm.beam.b, prm.beam.L
    grid = np.linspace(prm.Mr_min, prm.Mr_max, prm.n_M)
    ref = Reference("constant", 0.0)
    theory = {"open_loop": np.pi**2 / (4 * L**2), "tip_lift_33": 4 * np.pi**2 / L**2,
              "tip_roll": (4.493409457909064 / L) ** 2, "root_roll": 4 * np.pi**2 / L**2}

    def loops(basis):
        def op(r):
            return TwistOperator(basis, a, b, r * a)
        return {
            "open_loop": lambda r: spectral_abscissa(op(r).open_loop_matrix()),
            "tip_lift_33": lambda r: spectral_abscissa(TipLoop(op(r), TipTrackingLaw(r * a, prm.k, prm.kc), ref).matrix()),
            "tip_lift_33_pointwise": lambda r: spectral_abscissa(
                TipLoop(op(r), TipTrackingLaw(r * a, prm.k, prm.kc), ref, measurement="pointwise").matrix()),
            "tip_roll": lambda r: spectral_abscissa(
                TipLoop(op(r), RollingMomentLaw("tip", r * a, L, prm.k, prm.kc), ref, output="roll").matrix()),
            "root_roll": lambda r: spectral_abscissa(
                RootRollingLoop(op(r), RollingMomentLaw("root", r * a, L, prm.k, prm.kc), ref).matrix()),
        }

    cols = {"M_over_a_per_m2": grid}
    results, curves = {}, {}
    for d in prm.discretizations:
        res = {}
        for name, f in loops(d.make(L)).items():
            vals = np.array([f(r) for r in grid])
            cols[f"spectral_abscissa_{name}_{d.label()}_per_s"] = vals
            if d is prm.discretizations[0]:
                curves[name] = vals
            roots = crossings(f, grid, vals)
            res[name] = roots[0] if roots else None
        results[d.label()] = res
    folder.write_table("data.csv", cols)
    plot_time_histories(grid, {"max Re(lambda) (1/s)": curves}, folder.plots / "map.png", xlabel="M/a (1/m^2)",
                        title="tip twist control: open loop vs tracking laws")
    best = results[prm.discretizations[-2 if len(prm.discretizations) > 1 else 0].label()]
    ratio = (best["tip_lift_33"] / best["open_loop"]) if best["tip_lift_33"] and best["open_loop"] else None
    return {
        "units": "M/a in 1/m^2 (L = 1 m unless set), eigenvalues in 1/s",
        "theory_thresholds_M_over_a_per_m2": theory,
        "measured_thresholds_M_over_a_per_m2": results,
        "ratio_33_over_open_loop": ratio,
        "divergence_speed_ratio": float(np.sqrt(ratio)) if ratio else None,
        "note": ("'consistent' root flux (default) makes the discrete zero dynamics exact; the pointwise "
                 "flux theta_y(0) of the discrete profile shifts the (33) threshold and converges slowly. "
                 "Rolling-moment thresholds are zero-dynamics limits derived in controllers.md §3.4."),
        "stop_reason": f"swept {prm.n_M} values of M/a on {len(prm.discretizations)} discretizations",
    }


# ===========================================================================
# backstepping tracking with the trajectory planner
# ===========================================================================
class TrackingParams(StrictModel):
    """Root backstepping with the planner (21')-(28) tracking a smooth step of ``int theta dy``."""

    beam: TwistBeam = TwistBeam()
    M_over_a: float = 8.0
    p: float = 8.0
    H: float = Field(0.05, description="step height of int theta dy (rad m)")
    tau: Time = Field(1.0, gt=0, description="time scale of the smooth step (s)")
    t_end: Time = Field(30.0, gt=0)
    n_out: int = Field(301, ge=11)
    discretization: Discretization = Discretization(kind="fe", n=24, order=2)


def run_tracking(prm: TrackingParams, folder, progress: bool) -> dict:
    """Compare f1 = cos / static shape and the printed / corrected planner (27)."""
    a, b, L = prm.beam.a, prm.beam.b, prm.beam.L
    M = prm.M_over_a * a
    t = np.linspace(0.0, prm.t_end, prm.n_out)
    y = np.linspace(0.0, L, 81)
    op = TwistOperator(prm.discretization.make(L), a, b, M)
    ref = Reference("step", prm.H, tau=prm.tau)
    cols = {"t_s": t, "H_rad_m": np.array([ref.derivs(tt)[0] for tt in t])}
    hist = {"int theta dy (rad m)": {"H": cols["H_rad_m"]}, "root twist U (rad)": {}}
    out = {}
    for f1 in ("cos", "static"):
        for coef in ("corrected", "as_published"):
            name = f"{f1}_{coef}"
            P = TrajectoryPlanner(a, b, M, prm.p, L, f1=f1, coefficients=coef)
            loop = BacksteppingLoop(op, BacksteppingController(prm.p, L), P, ref)
            X = loop.simulate(np.zeros(loop.n_state), t)
            Z = loop.full(t, X)
            lift = Z @ op.lift
            cols[f"lift_{name}_rad_m"], cols[f"U_{name}_rad"] = lift, Z[:, 0]
            hist["int theta dy (rad m)"][name] = lift
            hist["root twist U (rad)"][name] = Z[:, 0]
            if coef == "corrected":
                write_profiles(folder, f"profiles_{name}", y, t, _profiles(op, Z, y), ylabel="twist theta (rad)",
                               title=f"backstepping + planning, f1 = {f1}, p = {prm.p:g} 1/m^2")
            Pstar = TrajectoryPlanner(a, b, M, prm.p, L, f1="static")
            predicted = P.static_accuracy() * (1 + P.I_f) / (1 + Pstar.I_f)
            last = t >= 2 * prm.t_end / 3
            out[name] = {"planner_stable": P.is_stable(), "lift_over_H_final": float(lift[-1] / prm.H),
                         "lift_over_H_last_third_range": [float(lift[last].min() / prm.H), float(lift[last].max() / prm.H)],
                         "theory_static_lift_over_H": float(predicted) if coef == "corrected" else None,
                         "I_f": P.I_f}
    folder.write_table("data.csv", cols)
    plot_time_histories(t, hist, folder.plots / "histories.png", title="backstepping tracking with trajectory planning")
    return {
        "units": "SI, normalised a = 1 m^2/s^2, L = 1 m; int theta dy in rad m, U in rad, t in s",
        "cases": out,
        "note": ("with f1 = cos the steady lift misses H by the factor (1 + I_cos)/(1 + I_f*) (controllers.md §2.4); "
                 "with the static shape f* only the planner's static error remains (exactly 0 at p = M/a). "
                 "The printed (27) has no damping on eta_1: the feed-forward oscillates without decay."),
        "stop_reason": f"simulated 4 planner variants to t_end = {prm.t_end:g} s",
    }


SCENARIOS: dict[str, Scenario] = {
    "twist_backstepping_fig5": Scenario(Fig5Params, run_fig5, "[W] Fig. 5: root backstepping regulation"),
    "twist_backstepping_map": Scenario(BacksteppingMapParams, run_backstepping_map,
                                       "stability map of the backstepping gain p"),
    "twist_backstepping_tracking": Scenario(TrackingParams, run_tracking,
                                            "backstepping + trajectory planning tracking a lift step"),
    "twist_tip_adaptive_fig6": Scenario(Fig6Params, run_fig6, "[W] Fig. 6: adaptive tip twist control"),
    "twist_tip_margin": Scenario(TipMarginParams, run_tip_margin,
                                 "stability margin of tip twist control vs M/a (16x claim) and rolling laws"),
    **DPO_SCENARIOS,
}
