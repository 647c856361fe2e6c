"""Study kind ``curvature_vs_field``: a layered DEA plate with stiffener
strips, clamped on one edge, under a nominal field ramped by continuation
(physics.md 7.1, seed paper 1 Figs. 6/8, paper 2 Figs. 3/9/10).

At every converged state: curvature by the seed's partial-circle method
(centre of the free edge, laminate mid-thickness), least-squares circle fits
of the deformed centreline (whole and middle half), tip displacement, the
mechanical (elastic) and electric energies of the whole plate (a half model
is doubled), and the number of negative eigenvalues of the tangent (loss of
stability: wrinkling or pull-in). Outputs: data.csv, summary.json, curvature
and energy plots with the seed's analytical model, VTU series with
displacement and in-plane Green-Lagrange strains, the deformed top surface
(STL or PLY through trimesh) at the final state. With ``[second_state]``:
the search for a second stable free state at the final field through a
tied edge (:mod:`deafem.study.second_state`), second_state.csv and
``plots/second_state.png``.
"""

from __future__ import annotations

import logging
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..analytic import BilayerParams, curvature_eq2, curvature_eq11, plot_fe_vs_analytic

from ..config.fe import FieldRamp, OutputConfig
from ..fem.problem import Loads
from ..measure.curvature import plate_centreline_measures
from ..measure.strain import in_plane_strain_data
from ..results.plan_view import mirror_half, plan_map
from ..results.run_folder import RunFolder
from ..results.surface import deformed_surface, export_surface
from ..results.vtu import VtuSeries
from ..solve.continuation import Continuation, LoadPath
from .fe_common import (StepProgress, add_stabilization, continuation_options, equal_field_checkpoints,
                        make_linear_solver, newton_statistics, region_ids, storage_is_upper, vertex_point_data,
                        write_modes)
from .plate import PlateStudy, build_plate, check_solver, plate_problem
from .second_state import SecondStateOptions, find_second_state, plot_two_states

log = logging.getLogger(__name__)


class PlateOutput(OutputConfig):
    """Outputs of a plate study: VTU series, plots, and the deformed top
    surface at the final state (``surface = "stl" | "ply" | "none"``)."""

    surface: Literal["stl", "ply", "none"] = "stl"


class Config(PlateStudy):
    """A ``curvature_vs_field`` study."""

    kind: Literal["curvature_vs_field"]
    field: FieldRamp
    output: PlateOutput = Field(default_factory=PlateOutput)
    #: look for a second free state at the final field through a tied edge
    #: (``[second_state]``, see :mod:`deafem.study.second_state`)
    second_state: SecondStateOptions | None = None

    @model_validator(mode="after")
    def _second_state_needs_a_static_problem(self):
        if self.second_state is not None and self.solver.stabilization is not None:
            raise ValueError("second_state: not with solver.stabilization (the viscous term makes the "
                             "tie, release and field paths history-dependent)")
        return self


COLUMNS = ["step", "field_V_per_m", "curvature_per_m", "curvature_fit_per_m", "curvature_fit_middle_per_m",
           "angle_rad", "arc_length_mismatch", "tip_uz_m", "tip_ux_m", "free_edge_mean_uz_m",
           "elastic_energy_J", "electric_energy_J", "total_energy_J",
           "dissipated_energy_fraction", "newton_iterations", "negative_eigenvalues", "method"]


def run(cfg: Config, folder: RunFolder, *, progress: bool = True) -> dict:
    """Run the study into ``folder``; return the summary (SI units)."""
    check_solver(cfg.solver)
    plate = build_plate(cfg.plate)
    space, regions, problem = plate_problem(plate, cfg.materials, cfg.solver,
                                            symmetric=storage_is_upper(cfg.solver), supports=cfg.supports)
    solver = make_linear_solver(cfg.solver, problem)
    stab = add_stabilization(cfg.solver, problem)
    mult = 2.0 if plate.half else 1.0
    E_t = cfg.field.to
    path = LoadPath(Loads(s={"field": 0.0}), Loads(s={"field": E_t**2}))
    describe = lambda lam: f"field {path.field(lam, 'field') / 1e6:.5g} MV/m"
    opts = continuation_options(cfg.solver, equal_field_checkpoints(cfg.field.steps))
    cont = Continuation(problem, path, solver, opts, describe=describe)
    table = folder.table("data.csv", COLUMNS)
    vtu = None
    if cfg.output.vtu:
        ids, names = region_ids(space, regions)
        vtu = VtuSeries(folder.fields, space.mesh, cell_data={"region_id": ids})
        folder.write_json("fields/regions.json", names)
    far = plate.boundary_vertices("far_edge")
    bar = StepProgress(progress, cfg.name or "curvature_vs_field")
    rows, last, first_unstable = [], None, None
    for state in cont.run():
        u, _ = problem.expand(state.x, state.loads.prescribed)
        uv = space.vertex_displacement(u)
        m = plate_centreline_measures(plate, uv)
        E = path.field(state.lam, "field")
        ev = state.evaluation
        e_mech = mult * ev.energy_parts["mechanical"]
        e_el = mult * ev.energy_parts["electric"]
        row = {"step": state.step, "field_V_per_m": E, "curvature_per_m": m.curvature,
               "curvature_fit_per_m": m.fit_curvature, "curvature_fit_middle_per_m": m.fit_curvature_middle,
               "angle_rad": m.angle, "arc_length_mismatch": m.arc_length_mismatch,
               "tip_uz_m": m.tip_u_z, "tip_ux_m": m.tip_u_x, "free_edge_mean_uz_m": float(uv[far, 2].mean()),
               "elastic_energy_J": e_mech, "electric_energy_J": e_el, "total_energy_J": e_mech + e_el,
               "dissipated_energy_fraction": stab.last_fraction if stab is not None else 0.0,
               "newton_iterations": state.iterations,
               "negative_eigenvalues": -1 if state.n_negative is None else state.n_negative,
               "method": state.method}
        table.append(row)
        rows.append(row)
        if first_unstable is None and state.n_negative:
            first_unstable = {"field_V_per_m": E, "negative_eigenvalues": state.n_negative, "step": state.step}
        written = vtu is not None and state.step % cfg.output.vtu_every == 0
        if written:
            vtu.write(E, vertex_point_data(space, u), in_plane_strain_data(space, u))
        bar.update(state.lam, f"{describe(state.lam)}, curvature {m.curvature:.4g} 1/m")
        last = (state, u, uv, E, written)
    bar.close()
    if vtu is not None and last is not None and not last[4]:      # the final state is always in the series
        vtu.write(last[3], vertex_point_data(space, last[1]), in_plane_strain_data(space, last[1]))
    summary = {
        "stop_reason": cont.stop_reason,
        "units": {"field": "V/m", "curvature": "1/m", "displacement": "m", "energy": "J (whole plate)"},
        "final": None if not rows else {k: rows[-1][k] for k in ("field_V_per_m", "curvature_per_m",
                                                                  "curvature_fit_per_m", "tip_uz_m",
                                                                  "elastic_energy_J", "electric_energy_J")},
        "first_instability": first_unstable,
        "limit_points": [{"field_V_per_m": path.field(lp.lam, "field")} for lp in cont.limit_points],
        "bifurcations": write_modes(folder, space, problem,
                                    [c for c in cont.critical_points if c.kind == "bifurcation"], describe),
        "stabilization": None if stab is None else {
            "factor_Pa": stab.factor, "dissipated_energy_J": mult * stab.dissipated,
            "dissipated_fraction_of_strain_energy": stab.last_fraction,
            "above_warning_threshold": stab.last_fraction > stab.warn_fraction},
        "plate": {"half_model": plate.half, "strips": plate.strips, "cells": cfg.plate.geometry.cells
                  if cfg.plate.mesh_file is None else None, "centreline_exact": plate.centreline_location()[2]},
        "dofs": problem.n_sys, "elements": space.nel, "element": space.element,
        "formulation": cfg.solver.formulation, "linear_solver": solver.name,
        "steps": len(rows) - 1, "failed_attempts": cont.failed_attempts,
        "timing": newton_statistics(cont.records),
    }
    if last is not None and cfg.output.surface != "none":
        top = plate.boundaries.get("top")
        if top is not None and len(top):
            surf = deformed_surface(plate.mesh, top, last[2], mirror_y=plate.centre_y if plate.half else None)
            export_surface(surf, folder.path / f"deformed_top.{cfg.output.surface}")
            summary["surface_file"] = f"deformed_top.{cfg.output.surface} (m, full plate)"
    if cfg.output.plots and len(rows) > 1:
        _plots(folder, rows, cfg, plate)
        if last is not None:
            summary["strain_band"] = _strain_map(folder, plate, space, last[1], rows[-1]["field_V_per_m"])
    if cfg.second_state is not None and last is not None and rows[-1]["field_V_per_m"] > 0:
        summary["second_state"] = _second_state(cfg, folder, plate, space, problem, solver, last, rows, progress)
    return summary


SECOND_COLUMNS = ["field_V_per_m", "curvature_per_m", "tip_uz_m", "negative_eigenvalues"]


def _second_state(cfg, folder, plate, space, problem, solver, last, rows, progress) -> dict:
    """The second-state search at the final field; writes second_state.csv, the
    second state's VTU and ``plots/second_state.png``."""
    E = rows[-1]["field_V_per_m"]
    bar = StepProgress(progress, f"{cfg.name or 'curvature_vs_field'}: second state")
    out, branch, x2 = find_second_state(cfg, cfg.second_state, plate, space, problem, solver, E,
                                        rows[-1]["tip_uz_m"], bar)
    bar.close()
    if not out["found"]:
        log.info("second state at %.4g MV/m: %s", E / 1e6, out["stop_reason"])
        return out
    table = folder.table("second_state.csv", SECOND_COLUMNS)
    for r in branch:
        table.append(r)
    out["csv"] = "second_state.csv"
    u2, _ = problem.expand(x2, np.zeros(len(problem.fixed)))
    if cfg.output.vtu:
        ids, _ = region_ids(space, problem.regions)
        VtuSeries(folder.fields, space.mesh, stem="second_state", cell_data={"region_id": ids}).write(
            E, vertex_point_data(space, u2), in_plane_strain_data(space, u2))
        out["vtu"] = "fields/second_state_*.vtu"
    if cfg.output.plots:
        plot_two_states(folder.plots / "second_state.png", plate, space, last[1], u2, E)
        out["png"] = "plots/second_state.png"
    return out


def _strain_map(folder, plate, space, u, field) -> dict:
    """PNG map of the lateral Green-Lagrange strain E_yy in the top elastomer
    layer (just below the strips) and its profile across the plate at
    mid-length (the strain band along the strip edges, physics.md 7.4);
    returns the profile's peak (dimensionless) and where it is (m)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..measure.strain import green_lagrange_cells

    E = green_lagrange_cells(space, u)
    c = plate.mesh.p[:, plate.mesh.t].mean(axis=1)
    elast = np.concatenate([plate.regions.get(k, np.array([], int)) for k in ("active", "cover", "border")])
    ztop = float(plate.mesh.p[2, plate.mesh.t[:, elast]].max())
    layer = elast[np.abs(c[2, elast] - c[2, elast][np.argmax(c[2, elast])]) < 1e-12]
    x, y, eyy = mirror_half(plate, c[0, layer], c[1, layer], E[layer, 1, 1])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    plan_map(fig, ax, plate, x, y, eyy, label="E_yy (-)",
             title=f"lateral strain under the strips, {field / 1e6:.4g} kV/mm")
    xm = x[np.argmin(np.abs(x - 0.5 * plate.length))]
    sel = np.abs(x - xm) < 1e-12
    order = np.argsort(y[sel])
    bx.plot(y[sel][order] * 1e3, eyy[sel][order], "o-", ms=3, color="k")
    for y0, y1 in plate.strips:
        bx.axvspan(y0 * 1e3, y1 * 1e3, color="0.85")
    bx.set_xlabel("y (mm)")
    bx.set_ylabel(f"E_yy at x = {xm * 1e3:.2f} mm (-)")
    bx.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(folder.plots / "strain_band.png", dpi=130)
    plt.close(fig)
    k = int(np.argmax(eyy[sel]))
    return {"layer_top_z_m": ztop, "profile_x_m": float(xm), "peak_E_yy": float(eyy[sel][k]),
            "peak_y_m": float(y[sel][k]), "png": "plots/strain_band.png"}


def _plots(folder, rows, cfg: Config, plate) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    E = np.array([r["field_V_per_m"] for r in rows])
    fe = {"FE partial circle": (E, [r["curvature_per_m"] for r in rows]),
          "FE circle fit": (E, [r["curvature_fit_per_m"] for r in rows])}
    analytic = {}
    if cfg.plate.mesh_file is None:
        g = cfg.plate.geometry
        lay = g.stiffeners
        if lay.kind == "strips":
            p = BilayerParams(cells=g.cells, E1=cfg.materials.tape.E, a1=lay.thickness, w1=lay.width,
                              w2=g.width, tape=g.tape_thickness, eps_r=cfg.materials.elastomer.eps_r)
            Ea = np.linspace(0, E.max(), 100)
            analytic["seed eq. (11), f = 0.55"] = (Ea, curvature_eq11(Ea, p))
            analytic[f"seed eq. (2), {lay.count} strip(s)"] = (Ea, curvature_eq2(Ea, p, strips=lay.count))
    plot_fe_vs_analytic(folder.plots / "curvature_vs_field.png", fe, analytic,
                        title=f"{cfg.name or 'plate'}: curvature vs nominal field")
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(E / 1e6, [r["elastic_energy_J"] * 1e6 for r in rows], "o-", ms=3, label="elastic (mechanical)")
    ax.plot(E / 1e6, [-r["electric_energy_J"] * 1e6 for r in rows], "s-", ms=3, label="- electric term")
    ax.set_xlabel("nominal field E0 (kV/mm)")
    ax.set_ylabel("energy of the plate (uJ)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder.plots / "energy_vs_field.png", dpi=130)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(E / 1e6, [r["tip_uz_m"] * 1e3 for r in rows], "o-", ms=3, color="k")
    ax.set_xlabel("nominal field E0 (kV/mm)")
    ax.set_ylabel("tip deflection u_z (mm)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(folder.plots / "tip_deflection_vs_field.png", dpi=130)
    plt.close(fig)
