"""Study kind ``curvature_vs_field``: a layered DEA plate with stiffener
strips, clamped on one edge, under a nominal field ramped by continuation
(docs/protocols.md §7.1, seed paper 1 Figs. 6/8, paper 2 Figs. 3/9/10).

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
tied edge (:func:`deafem.plate.find_second_state`), second_state.csv and
``plots/second_state.png``.

Bend and twist (docs/protocols.md §7.7): at every state the curvatures
kappa_x, kappa_y, kappa_xy of the surface fitted over ``[measure]``'s window,
their principal values and direction, and the free edge's twist and pose;
``plots/deformed_3d_*.png`` draws the deformed plate in 3-D at the fields of
``output.pictures_at`` (and the final state). With segmented electrodes
(``[[electrodes]]``) every channel has its own field; ``[[load_path]]``
stages drive them in sequence or together (docs/design-3d.md §2).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..analytic import BilayerParams, effective_width_curvature, fitted_bilayer_curvature, plot_fe_vs_analytic
from ..config.base import ElectricField, Length, StrictModel
from ..config.fe import FieldRamp, OutputConfig
from ..fem.problem import Loads
from ..measure.bend_twist import plate_edge_pose, plate_surface_curvature
from ..measure.curvature import plate_centreline_measures
from ..measure.strain import in_plane_strain_data
from ..plate import equal_field_checkpoints, find_second_state, release_prestretch
from ..plotting import save, subplots
from ..results.plan_view import mirror_half, plan_map
from ..results.run_folder import RunFolder
from ..results.surface import deformed_surface, export_surface
from ..results.vtu import VtuSeries
from ..solve.continuation import Continuation, LoadPath
from ..solve.stabilization import stabilization_of
from .breakdown_report import BreakdownTracker
from .curvature_solved import ElectrostaticsOptions, check_electrostatics_config, run_solved
from .driver import path_summary, record_path
from .fe_common import StepProgress, region_ids, vertex_point_data, write_modes
from .plate_config import LoadStage, PlateStudy, load_stages, plate_setup, study_plate

log = logging.getLogger(__name__)


class SecondStateOptions(StrictModel):
    """``[second_state]`` of a plate study: look for a second free state at the
    target field through the tied edge (:func:`deafem.plate.find_second_state`).
    ``stroke_step`` (m) is the largest stroke step of the tie, ``field_steps``
    the steps of the tied field ramp, ``distinct`` the relative tip difference
    that makes the released state another one than the field-ramp state."""

    stroke_step: Length = Field(1.0e-3, gt=0)
    field_steps: int = Field(8, ge=1, le=1000)
    distinct: float = Field(0.01, gt=0, lt=1)


class PrestretchOptions(StrictModel):
    """``[prestretch]``: the elastomer stack was stretched by ``stretch`` before the tape was
    bonded (the mesh is the stack as bonded, the tape stress-free on it); the run first
    releases it in ``steps`` (docs/protocols.md §7.9). Nominal fields are across the
    prestretched layers."""

    stretch: float = Field(1.0, ge=1.0, le=5.0, description="prestretch lam_p of the elastomer (1: none)")
    mode: Literal["equibiaxial", "uniaxial"] = Field(
        "equibiaxial", description="equibiaxial in the plane, or uniaxial along x (free across)"
    )
    steps: int = Field(4, ge=1, le=1000, description="equal prestretch steps of the release")


class PlateOutput(OutputConfig):
    """Outputs of a plate study: VTU series, plots, and the deformed top
    surface at the final state (``surface = "stl" | "ply" | "none"``)."""

    surface: Literal["stl", "ply", "none"] = "stl"
    pictures_at: list[ElectricField] = Field(
        default_factory=list,
        max_length=20,
        description="fields (V/m; the largest channel's) at which plots/deformed_3d_*.png draws the deformed plate in "
        "3-D (the nearest state; the final state is always drawn when plots = true)",
    )


class SurfaceMeasure(StrictModel):
    """``[measure]``: the window and surface of the bend-twist fit (docs/protocols.md §7.7)."""

    window_x: tuple[float, float] = Field((0.25, 0.75), description="fit window along x, fractions of the length")
    window_y: tuple[float, float] = Field((0.25, 0.75), description="fit window across, fractions of the width")
    surface: Literal["mid", "top"] = Field("mid", description="mid-thickness plane or top face of the elastomer")
    degree: int = Field(2, ge=2, le=6, description="total degree of the fitted polynomial surface")
    sampling: Literal["vertices", "grid"] = Field(
        "vertices",
        description="fit the mesh vertices in the window (equal weights) or the surface interpolated onto a regular "
        "grid over the window (the same sampling on every mesh: for mesh convergence)",
    )
    grid_points: int = Field(81, ge=3, le=401, description="points per direction of the grid sampling")

    @model_validator(mode="after")
    def _window(self):
        for key in ("window_x", "window_y"):
            a, b = getattr(self, key)
            if not 0.0 <= a < b <= 1.0:
                raise ValueError(f"measure.{key}: fractions 0 <= a < b <= 1, got ({a}, {b})")
        return self


class Config(PlateStudy):
    """A ``curvature_vs_field`` study."""

    kind: Literal["curvature_vs_field"]
    field: FieldRamp | None = Field(
        None, description="the field ramp (required unless the electrodes or load_path give every channel its field)"
    )
    load_path: list[LoadStage] | None = Field(
        None,
        min_length=1,
        max_length=100,
        description="[[load_path]] stages driving the electrodes' channels in sequence or together",
    )
    measure: SurfaceMeasure = Field(default_factory=SurfaceMeasure)
    output: PlateOutput = Field(default_factory=PlateOutput)
    #: look for a second free state at the final field through a tied edge
    #: (``[second_state]``, see :mod:`deafem.study.second_state`)
    second_state: SecondStateOptions | None = None
    prestretch: PrestretchOptions = Field(default_factory=PrestretchOptions)
    #: imposed (default) or solved potential (docs/formulation.md §3.10.3)
    electrostatics: ElectrostaticsOptions = Field(default_factory=ElectrostaticsOptions)

    @model_validator(mode="after")
    def _solved_potential_options(self):
        check_electrostatics_config(self)
        return self

    @model_validator(mode="after")
    def _prestretch_alone(self):
        if self.prestretch.stretch != 1.0 and self.second_state is not None:
            raise ValueError("prestretch: not with [second_state] (its tied search is not done from a released stack)")
        return self

    @model_validator(mode="after")
    def _loads_defined(self):
        channels = self.channels()
        if self.load_path:
            for k, st in enumerate(self.load_path):
                unknown = sorted((set(st.fields) | set(st.voltages)) - set(channels))
                if unknown:
                    raise ValueError(f"load_path[{k}]: unknown channel(s) {unknown}; the channels are {channels}")
        elif self.field is None:
            no_target = [e.name for e in (self.electrodes or []) if e.field is None and e.voltage is None]
            if self.electrodes is None or no_target:
                raise ValueError(
                    "field: give [field] (to, steps), or a field or voltage for every electrode (or a [[load_path]])"
                )
        if self.second_state is not None and len(channels) > 1:
            raise ValueError("second_state: one field channel only (not with segmented electrodes)")
        return self

    @model_validator(mode="after")
    def _second_state_needs_a_static_problem(self):
        if self.second_state is not None and self.solver.stabilization is not None:
            raise ValueError(
                "second_state: not with solver.stabilization (the viscous term makes the "
                "tie, release and field paths history-dependent)"
            )
        return self


COLUMNS = [
    "step",
    "field_V_per_m",
    "curvature_per_m",
    "curvature_fit_per_m",
    "curvature_fit_middle_per_m",
    "angle_rad",
    "arc_length_mismatch",
    "tip_uz_m",
    "tip_ux_m",
    "free_edge_mean_uz_m",
    "elastic_energy_J",
    "electric_energy_J",
    "total_energy_J",
    "dissipated_energy_fraction",
    "newton_iterations",
    "negative_eigenvalues",
    "method",
]

#: bend-twist columns (docs/protocols.md §7.7), after today's
BEND_TWIST_COLUMNS = [
    "kappa_x_per_m",
    "kappa_y_per_m",
    "kappa_xy_per_m",
    "kappa_1_per_m",
    "kappa_2_per_m",
    "principal_angle_rad",
    "surface_fit_rms_m",
    "edge_twist_rad",
    "edge_pitch_rad",
    "edge_yaw_rad",
    "edge_x_m",
    "edge_y_m",
    "edge_z_m",
]


def bend_twist_row(plate, uv, measure: SurfaceMeasure) -> dict:
    """The :data:`BEND_TWIST_COLUMNS` of a state (1/m, rad, m).

    Parameters
    ----------
    plate : PlateMesh
    uv : numpy.ndarray
        Vertex displacements (n, 3) in m.
    measure : SurfaceMeasure
        The fit's window, surface and degree.

    Returns
    -------
    dict
        Column -> value.
    """
    c = plate_surface_curvature(
        plate,
        uv,
        (measure.window_x, measure.window_y),
        measure.surface,
        measure.degree,
        sampling=measure.sampling,
        grid_points=measure.grid_points,
    )
    e = plate_edge_pose(plate, uv)
    return {
        "kappa_x_per_m": c.kappa_x,
        "kappa_y_per_m": c.kappa_y,
        "kappa_xy_per_m": c.kappa_xy,
        "kappa_1_per_m": c.kappa_1,
        "kappa_2_per_m": c.kappa_2,
        "principal_angle_rad": c.principal_angle,
        "surface_fit_rms_m": c.rms,
        "edge_twist_rad": e.roll,
        "edge_pitch_rad": e.pitch,
        "edge_yaw_rad": e.yaw,
        "edge_x_m": e.position[0],
        "edge_y_m": e.position[1],
        "edge_z_m": e.position[2],
    }


def _stage_checkpoints(start: dict, end: dict, steps: int) -> list[float]:
    """Load factors of equal field steps of the channel whose field changes most in a stage."""
    c = max(end, key=lambda k: abs(math.sqrt(end[k]) - math.sqrt(start.get(k, 0.0))))
    a, b = math.sqrt(start.get(c, 0.0)), math.sqrt(end[c])
    if a == 0.0 or end[c] == start.get(c, 0.0):
        return equal_field_checkpoints(steps)
    return [((a + (b - a) * (k + 1) / steps) ** 2 - a * a) / (b * b - a * a) for k in range(steps)]


def run(cfg: Config, folder: RunFolder, *, progress: bool = True) -> dict:
    """Run the study into ``folder``; return the summary (SI units)."""
    if cfg.electrostatics.model == "solved":
        return run_solved(cfg, folder, progress=progress)
    plate = study_plate(cfg)
    stages = load_stages(cfg, None if cfg.field is None else cfg.field.to, cfg.field.steps if cfg.field else 10)
    segmented = cfg.electrodes is not None
    channels = cfg.channels()
    setup = plate_setup(cfg, _stage_checkpoints(*stages[0]))
    pre = cfg.prestretch
    release = release_prestretch(plate, setup, pre.stretch, pre.mode, pre.steps, channels=channels)
    setup, problem, solver = release.setup, release.problem, release.solver
    space = problem.space
    stab = stabilization_of(problem)
    mult = 2.0 if plate.half else 1.0
    largest = lambda loads: math.sqrt(max(max(loads.s.get(c, 0.0) for c in channels), 0.0))
    describe_loads = lambda loads: (
        ", ".join(f"{c} {math.sqrt(max(loads.s.get(c, 0.0), 0.0)) / 1e6:.5g}" for c in channels) + " MV/m"
        if segmented
        else f"field {largest(loads) / 1e6:.5g} MV/m"
    )
    vtu = None
    if cfg.output.vtu:
        ids, names = region_ids(space, problem.regions)
        vtu = VtuSeries(folder.fields, space.mesh, cell_data={"region_id": ids})
        folder.write_json("fields/regions.json", names)
    far = plate.boundary_vertices("far_edge")
    columns = COLUMNS + BEND_TWIST_COLUMNS
    el = cfg.materials.elastomer
    breakdown = (
        None if el.breakdown_field is None else BreakdownTracker(problem, el.breakdown_field, el.breakdown_exponent)
    )
    if breakdown is not None:
        columns = columns + ["breakdown_ratio"]
    if segmented:
        columns = columns + ["stage"] + [f"field_{c}_V_per_m" for c in channels]
    stage_no = [0]
    step_offset = [0]
    pictures: dict[float, tuple] = {}

    def measure(state) -> dict:
        u, _ = problem.expand(state.x, state.loads.prescribed)
        uv = space.vertex_displacement(u)
        m = plate_centreline_measures(plate, uv)
        ev = state.evaluation
        e_mech = mult * ev.energy_parts["mechanical"]
        e_el = mult * ev.energy_parts["electric"]
        row = {
            "step": state.step + step_offset[0],
            "field_V_per_m": largest(state.loads),
            "curvature_per_m": m.curvature,
            "curvature_fit_per_m": m.fit_curvature,
            "curvature_fit_middle_per_m": m.fit_curvature_middle,
            "angle_rad": m.angle,
            "arc_length_mismatch": m.arc_length_mismatch,
            "tip_uz_m": m.tip_u_z,
            "tip_ux_m": m.tip_u_x,
            "free_edge_mean_uz_m": float(uv[far, 2].mean()),
            "elastic_energy_J": e_mech,
            "electric_energy_J": e_el,
            "total_energy_J": e_mech + e_el,
            "dissipated_energy_fraction": stab.last_fraction if stab is not None else 0.0,
            "newton_iterations": state.iterations,
            "negative_eigenvalues": -1 if state.n_negative is None else state.n_negative,
            "method": state.method,
            **bend_twist_row(plate, uv, cfg.measure),
        }
        if breakdown is not None:
            row["breakdown_ratio"] = breakdown.update(state, row["field_V_per_m"])
        if segmented:
            row["stage"] = stage_no[0]
            row.update({f"field_{c}_V_per_m": math.sqrt(max(state.loads.s.get(c, 0.0), 0.0)) for c in channels})
        if cfg.output.plots:
            for E in cfg.output.pictures_at:
                best = pictures.get(E)
                if best is None or abs(row["field_V_per_m"] - E) < abs(best[0] - E):
                    pictures[E] = (row["field_V_per_m"], uv.copy(), describe_loads(state.loads))
        return row

    def write_fields(state, row) -> None:
        u, _ = problem.expand(state.x, state.loads.prescribed)
        vtu.write(row["field_V_per_m"], vertex_point_data(space, u), in_plane_strain_data(space, u))

    def states():
        x0 = release.x
        if x0 is None:
            return
        step0 = 0
        for k, (start, end, steps) in enumerate(stages):
            stage_no[0] = k
            path = LoadPath(Loads(s=dict(start)), Loads(s=dict(end)))
            opts = (
                setup.continuation
                if k == 0
                else dataclasses.replace(
                    setup.continuation,
                    checkpoints=_stage_checkpoints(start, end, steps),
                    initial_step=min(_stage_checkpoints(start, end, steps)[0], setup.continuation.max_step),
                )
            )
            cont = Continuation(problem, path, solver, opts, describe=lambda lam, p=path: describe_loads(p.loads(lam)))
            conts.append(cont)
            last = None
            step_offset[0] = step0
            for st in cont.run(x0):
                last = st
                if k > 0 and st.step == 0:
                    continue  # the previous stage's last state
                yield st
            if last is None or cont.stop_reason is None or not cont.stop_reason.startswith("target reached"):
                return
            x0, step0 = last.x, step0 + last.step

    conts: list[Continuation] = []
    progress_bar = StepProgress(progress, cfg.name or "curvature_vs_field")
    rec = record_path(
        states(),
        measure,
        table=folder.table("data.csv", columns),
        progress=progress_bar,
        status=lambda st, r: (
            f"{describe_loads(st.loads)}, curvature {r['curvature_per_m']:.4g} 1/m, twist {r['kappa_xy_per_m']:.4g} 1/m"
        ),
        write_fields=write_fields if vtu is not None else None,
        every=cfg.output.vtu_every,
        stop=breakdown.stop if cfg.stop_at_breakdown else None,
    )
    if not conts:  # the release of the prestretch failed
        return {
            "stop_reason": f"prestretch release failed: {release.reason}",
            "prestretch": _prestretch_summary(release, cfg),
        }
    cont = conts[-1]
    rows = rec.rows
    u_last = None if rec.last is None else problem.expand(rec.last.x, rec.last.loads.prescribed)[0]
    summary = {
        "stop_reason": rec.stopped or cont.stop_reason,
        "units": {"field": "V/m", "curvature": "1/m", "displacement": "m", "energy": "J (whole plate)", "angle": "rad"},
        "final": None
        if not rows
        else {
            k: rows[-1][k]
            for k in (
                "field_V_per_m",
                "curvature_per_m",
                "curvature_fit_per_m",
                "tip_uz_m",
                "elastic_energy_J",
                "electric_energy_J",
                "kappa_x_per_m",
                "kappa_y_per_m",
                "kappa_xy_per_m",
                "edge_twist_rad",
            )
        },
        "first_instability": rec.first_unstable,
        "limit_points": [{"field_V_per_m": largest(c.path.loads(lp.lam))} for c in conts for lp in c.limit_points],
        "bifurcations": [
            b
            for c in conts
            for b in write_modes(
                folder, space, problem, [cp for cp in c.critical_points if cp.kind == "bifurcation"], c.describe
            )
        ],
        "stabilization": None
        if stab is None
        else {
            "factor_Pa": stab.factor,
            "dissipated_energy_J": mult * stab.dissipated,
            "dissipated_fraction_of_strain_energy": stab.last_fraction,
            "above_warning_threshold": stab.last_fraction > stab.warn_fraction,
        },
        "plate": {
            "half_model": plate.half,
            "strips": plate.strips,
            "cells": cfg.plate.geometry.cells if cfg.plate.mesh_file is None else None,
            "centreline_exact": plate.centreline_location()[2],
            "stiffener_mesh": plate.source,
        },
        **path_summary(cont, rec, solver, dofs=problem.n_sys, formulation=cfg.solver.formulation),
    }
    if breakdown is not None:
        summary["breakdown"] = breakdown.summary()
    if pre.stretch != 1.0:
        summary["prestretch"] = _prestretch_summary(release, cfg)
    if len(conts) > 1:
        summary["steps"] = len(rows) - 1
        summary["failed_attempts"] = sum(c.failed_attempts for c in conts)
    if segmented:
        summary["electrodes"] = {
            e.name: {
                "channel": e.drive,
                "cells": e.cells or list(range(1, cfg.plate.geometry.cells + 1)),
                "elements": int(len(plate.regions[f"active_{e.name}"])),
            }
            for e in cfg.electrodes
        }
        summary["load_path"] = [
            {"stage": k, "fields_V_per_m": {c: math.sqrt(v) for c, v in end.items()}, "steps": n}
            for k, (_, end, n) in enumerate(stages)
        ]
    if u_last is not None and cfg.output.surface != "none":
        top = plate.boundaries.get("top")
        if top is not None and len(top):
            surf = deformed_surface(
                plate.mesh, top, space.vertex_displacement(u_last), mirror_y=plate.centre_y if plate.half else None
            )
            export_surface(surf, folder.path / f"deformed_top.{cfg.output.surface}")
            summary["surface_file"] = f"deformed_top.{cfg.output.surface} (m, full plate)"
    if cfg.output.plots and len(rows) > 1:
        crossing = None if breakdown is None else breakdown.crossing_field()
        _plots(folder, rows, cfg, plate, {} if crossing is None else {"breakdown (ratio 1)": crossing})
        if u_last is not None:
            summary["strain_band"] = _strain_map(folder, plate, space, u_last, rows[-1]["field_V_per_m"])
            from ..results.plate_3d import plot_deformed_plate

            shots = {
                "final": (rows[-1]["field_V_per_m"], space.vertex_displacement(u_last), describe_loads(rec.last.loads))
            }
            shots.update({f"{E / 1e6:.4g}MVm": v for E, v in pictures.items()})
            summary["pictures_3d"] = []
            for tag, (_E, uv, text) in shots.items():
                path = folder.plots / f"deformed_3d_{tag}.png"
                plot_deformed_plate(path, plate, uv, title=f"{cfg.name or 'plate'}: {text}")
                summary["pictures_3d"].append(f"plots/deformed_3d_{tag}.png")
    if cfg.second_state is not None and u_last is not None and rows[-1]["field_V_per_m"] > 0:
        summary["second_state"] = _second_state(
            cfg, folder, plate, setup, problem, solver, u_last, rows, progress, rec.last.x
        )
    return summary


def _prestretch_summary(release, cfg) -> dict:
    """The release of the prestretch: its steps and Newton iterations."""
    return {
        "stretch": cfg.prestretch.stretch,
        "mode": cfg.prestretch.mode,
        "steps": release.stretches,
        "newton_iterations": release.iterations,
        "released": release.x is not None,
    }


SECOND_COLUMNS = [
    "field_V_per_m",
    "curvature_per_m",
    "tip_uz_m",
    "negative_eigenvalues",
    "spurious_negative_eigenvalues",
    "displacement_check_negative",
]


def _second_state(cfg, folder, plate, setup, problem, solver, u_last, rows, progress, x_last) -> dict:
    """The second-state search at the final field; writes second_state.csv, the
    second state's VTU and ``plots/second_state.png``."""
    E = rows[-1]["field_V_per_m"]
    bar = StepProgress(progress, f"{cfg.name or 'curvature_vs_field'}: second state")
    o = cfg.second_state
    res = find_second_state(
        plate,
        setup,
        problem,
        solver,
        E,
        rows[-1]["tip_uz_m"],
        stroke_step=o.stroke_step,
        field_steps=o.field_steps,
        distinct=o.distinct,
        progress=bar.update,
        primary_x=x_last,
    )
    bar.close()
    out = res.summary()
    if not res.found:
        log.info("second state at %.4g MV/m: %s", E / 1e6, res.stop_reason)
        return out
    table = folder.table("second_state.csv", SECOND_COLUMNS)
    for r in res.branch:
        table.append(r)
    out["csv"] = "second_state.csv"
    u2, _ = problem.expand(res.x, np.zeros(len(problem.fixed)))
    space = problem.space
    if cfg.output.vtu:
        ids, _ = region_ids(space, problem.regions)
        VtuSeries(folder.fields, space.mesh, stem="second_state", cell_data={"region_id": ids}).write(
            E, vertex_point_data(space, u2), in_plane_strain_data(space, u2)
        )
        out["vtu"] = "fields/second_state_*.vtu"
    if cfg.output.plots:
        plot_two_states(folder.plots / "second_state.png", plate, space, u_last, u2, E)
        out["png"] = "plots/second_state.png"
    return out


def plot_two_states(path, plate, space, u1, u2, E: float) -> None:
    """PNG: u_z (mm) of the top surface in the field-ramp state and the second
    state at the nominal field ``E`` (V/m), and their difference."""
    top = plate.boundary_vertices("top")
    w1, w2 = space.vertex_displacement(u1)[top, 2], space.vertex_displacement(u2)[top, 2]
    x, y, w1, w2 = mirror_half(plate, plate.mesh.p[0, top], plate.mesh.p[1, top], w1, w2)
    fig, axes = subplots(1, 3, figsize=(13, 3.8))
    for ax, w, title in zip(axes, (w1, w2, w2 - w1), ("field-ramp state", "second state", "second - field-ramp")):
        plan_map(
            fig,
            ax,
            plate,
            x,
            y,
            w * 1e3,
            label="u_z (mm)",
            title=f"{title}, {E / 1e6:.4g} kV/mm",
            cmap="coolwarm" if "-" in title else "viridis",
            strip_color="k",
            strip_width=0.5,
        )
    save(fig, path, dpi=120)


def _strain_map(folder, plate, space, u, field) -> dict:
    """PNG map of the lateral Green-Lagrange strain E_yy in the top elastomer
    layer (just below the strips) and its profile across the plate at
    mid-length (the strain band along the strip edges, docs/protocols.md §7.4);
    returns the profile's peak (dimensionless) and where it is (m)."""
    from ..measure.strain import green_lagrange_cells

    E = green_lagrange_cells(space, u)
    c = plate.mesh.p[:, plate.mesh.t].mean(axis=1)
    elast = np.concatenate([plate.regions.get(k, np.array([], int)) for k in ("active", "cover", "border")])
    ztop = float(plate.mesh.p[2, plate.mesh.t[:, elast]].max())
    layer = elast[np.abs(c[2, elast] - c[2, elast][np.argmax(c[2, elast])]) < 1e-12]
    x, y, eyy = mirror_half(plate, c[0, layer], c[1, layer], E[layer, 1, 1])
    fig, (ax, bx) = subplots(1, 2, figsize=(10, 4))
    plan_map(
        fig, ax, plate, x, y, eyy, label="E_yy (-)", title=f"lateral strain under the strips, {field / 1e6:.4g} kV/mm"
    )
    xm = x[np.argmin(np.abs(x - 0.5 * plate.length))]
    sel = np.abs(x - xm) < 1e-12
    order = np.argsort(y[sel])
    bx.plot(y[sel][order] * 1e3, eyy[sel][order], "o-", ms=3, color="k")
    for y0, y1 in plate.strips:
        bx.axvspan(y0 * 1e3, y1 * 1e3, color="0.85")
    bx.set_xlabel("y (mm)")
    bx.set_ylabel(f"E_yy at x = {xm * 1e3:.2f} mm (-)")
    bx.grid(alpha=0.3)
    save(fig, folder.plots / "strain_band.png", dpi=130)
    k = int(np.argmax(eyy[sel]))
    return {
        "layer_top_z_m": ztop,
        "profile_x_m": float(xm),
        "peak_E_yy": float(eyy[sel][k]),
        "peak_y_m": float(y[sel][k]),
        "png": "plots/strain_band.png",
    }


def _plots(folder, rows, cfg: Config, plate, marks: dict | None = None) -> None:
    E = np.array([r["field_V_per_m"] for r in rows])
    fe = {
        "FE partial circle": (E, [r["curvature_per_m"] for r in rows]),
        "FE circle fit": (E, [r["curvature_fit_per_m"] for r in rows]),
    }
    analytic = {}
    if cfg.plate.mesh_file is None:
        g = cfg.plate.geometry
        lay = g.stiffeners
        if lay.kind == "strips" and lay.angle == 0.0:
            p = BilayerParams(
                cells=g.cells,
                E1=cfg.materials.tape.E,
                a1=lay.thickness,
                w1=lay.width,
                w2=g.width,
                tape=g.tape_thickness,
                eps_r=cfg.materials.elastomer.eps_r,
            )
            Ea = np.linspace(0, E.max(), 100)
            analytic["seed eq. (11), f = 0.55"] = (Ea, fitted_bilayer_curvature(Ea, p))
            analytic[f"seed eq. (2), {lay.count} strip(s)"] = (Ea, effective_width_curvature(Ea, p, strips=lay.count))
    plot_fe_vs_analytic(
        folder.plots / "curvature_vs_field.png",
        fe,
        analytic,
        title=f"{cfg.name or 'plate'}: curvature vs nominal field",
        marks=marks,
    )
    fig, ax = subplots(figsize=(5.5, 3.8))
    ax.plot(E / 1e6, [r["elastic_energy_J"] * 1e6 for r in rows], "o-", ms=3, label="elastic (mechanical)")
    ax.plot(E / 1e6, [-r["electric_energy_J"] * 1e6 for r in rows], "s-", ms=3, label="- electric term")
    ax.set_xlabel("nominal field E0 (kV/mm)")
    ax.set_ylabel("energy of the plate (uJ)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, folder.plots / "energy_vs_field.png", dpi=130)
    fig, ax = subplots(figsize=(5.5, 3.8))
    ax.plot(E / 1e6, [r["tip_uz_m"] * 1e3 for r in rows], "o-", ms=3, color="k")
    ax.set_xlabel("nominal field E0 (kV/mm)")
    ax.set_ylabel("tip deflection u_z (mm)")
    ax.grid(alpha=0.3)
    save(fig, folder.plots / "tip_deflection_vs_field.png", dpi=130)
