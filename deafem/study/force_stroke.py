"""Study kind ``force_stroke``: the seed's force-stroke protocol (physics.md 7.2).

For each target field: the plate is clamped at x = 0 and the out-of-plane
displacement of every node of its far edge face (x = L) is tied to one value
``delta`` (in-plane components free). With ``delta = 0`` the field is ramped
to the target; the summed reaction of the edge is the blocking force. At
constant field ``delta`` is then prescribed in steps; the reaction ``F(delta)``
(force the actuator exerts on the support, positive toward the tape side; a
half model is doubled) is recorded, and the free stroke ``F(delta_f) = 0`` is
found by regula falsi on re-solved states (not read off a grid point).

The tied face is not a neutral support under the field: near the free end
the elastomer is not held by the tape over a shear-lag length of the order of
its thickness, so in the free actuator it expands along x and thins (plane
strain: by about eps E0^2 / (4 mu), 1.5 % or ~4.5 um of the 3-cell active
layer at 8 kV/mm) and the free end face is not flat. Tying the u_z of every
face node forbids that thinning, which costs forces of the order of the
blocked electrostatic stress times the face area, comparable to the
actuator's own forces: on a plane-strain strip the face tie lowers the free
stroke from the free tip deflection 1.43 mm to 0.38 mm at 8 kV/mm. The
default ``edge_tie = "midline"`` ties the far edge as a line, at the
laminate mid-thickness, and leaves the face free to thin; there the free
stroke equals the free tip deflection to 4e-8. Units: V/m, m, N.
"""

from __future__ import annotations

import logging
import math
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from ..config.base import ElectricField, Length, StrictModel
from ..config.fe import OutputConfig
from ..fem.problem import Loads
from ..results.run_folder import RunFolder
from ..solve.continuation import Continuation, LoadPath
from ..solve.newton import NewtonOptions, newton
from ..solve.stability import negative_eigenvalues
from .fe_common import (StepProgress, add_stabilization, continuation_options, equal_field_checkpoints,
                        make_linear_solver, storage_is_upper)
from .plate import PlateStudy, build_plate, check_solver, plate_problem

log = logging.getLogger(__name__)


class Stroke(StrictModel):
    """Stroke schedule at constant field: from 0 to ``to`` (m; "20 mm") in
    ``steps`` steps, extended by the same increments (up to ``max_factor`` x
    ``to``) until the force changes sign, and cut short once the force past the
    free stroke is as large as the blocking force; ``negative`` (m) adds a
    branch to ``-negative`` (pulling the edge against the actuator)."""

    to: Length = Field(gt=0)
    steps: int = Field(10, ge=1, le=1000)
    max_factor: float = Field(3.0, ge=1.0, le=20.0)
    negative: Length | None = Field(None, gt=0)


class Config(PlateStudy):
    """A ``force_stroke`` study."""

    kind: Literal["force_stroke"]
    fields: list[ElectricField]
    field_steps: int = Field(8, ge=1, le=1000)
    stroke: Stroke
    #: which far-edge nodes share the prescribed u_z: the far edge as a line at
    #: the laminate mid-thickness (default), or every node of the edge face as
    #: physics.md 7.2 words it (see the module docstring for why that distorts)
    edge_tie: Literal["face", "midline"] = "midline"
    output: OutputConfig = Field(default_factory=OutputConfig)

    @field_validator("fields")
    @classmethod
    def _fields(cls, v):
        if not v or any(f <= 0 for f in v):
            raise ValueError("fields: one or more positive nominal fields (V/m, e.g. '20.8 kV/mm')")
        return v


COLUMNS = ["field_V_per_m", "stage", "stroke_m", "force_N", "newton_iterations", "negative_eigenvalues"]


def _edge_dofs(plate, space, which: str = "face") -> np.ndarray:
    """The u_z DOFs of the tied far edge: all nodes of the x = L face, or the
    nodes of its line at the laminate mid-thickness ``z_mid``."""
    nodes = space.facet_nodes(plate.boundaries["far_edge"])
    if which == "midline":
        z = space.node_coords[2, nodes]
        nodes = nodes[np.abs(z - plate.z_mid) <= 1e-9 * max(plate.z_mid, 1e-12)]
        if not len(nodes):
            raise ValueError("no far-edge nodes at the laminate mid-thickness")
    return space.dofs_of(nodes, [2])


def run(cfg: Config, folder: RunFolder, *, progress: bool = True) -> dict:
    """Run the protocol for every field into ``folder``; return the summary."""
    check_solver(cfg.solver)
    plate = build_plate(cfg.plate)
    mult = 2.0 if plate.half else 1.0
    table = folder.table("data.csv", COLUMNS)
    results, curves, last = [], {}, None
    for E in cfg.fields:
        # one problem per field keeps every run independent of the previous field
        space, regions, problem = plate_problem(plate, cfg.materials, cfg.solver,
                                                symmetric=storage_is_upper(cfg.solver), supports=cfg.supports,
                                                extra_fixed=lambda sp_: _edge_dofs(plate, sp_, cfg.edge_tie))
        edge = _edge_dofs(plate, space, cfg.edge_tie)
        add_stabilization(cfg.solver, problem)
        solver = make_linear_solver(cfg.solver, problem)
        on_edge = np.isin(problem.fixed, edge)
        presc = lambda d: np.where(on_edge, d, 0.0)
        force = lambda ev: -mult * float(ev.internal_force[edge].sum())
        res = _one_field(cfg, problem, solver, E, presc, force, table, progress)
        results.append(res)
        curves[E] = (np.array(res.pop("_strokes")), np.array(res.pop("_forces")))
        last = res
    summary = {
        "stop_reason": "; ".join(f"{r['field_V_per_m'] / 1e6:.4g} MV/m: {r['stop_reason']}" for r in results),
        "units": {"field": "V/m", "force": "N (whole plate, toward the tape side)", "stroke": "m"},
        "fields": results,
        "plate": {"half_model": plate.half, "strips": plate.strips},
        "dofs": last["dofs"] if last else None,
    }
    if cfg.output.plots:
        _plots(folder, curves, results)
    return summary


def _one_field(cfg, problem, solver, E, presc, force, table, progress) -> dict:
    opts = continuation_options(cfg.solver, equal_field_checkpoints(cfg.field_steps), method="load")
    zero = presc(0.0)
    ramp = LoadPath(Loads(s={"field": 0.0}, prescribed=zero), Loads(s={"field": E**2}, prescribed=zero))
    bar = StepProgress(progress, f"{cfg.name or 'force_stroke'} {E / 1e6:.4g} MV/m")
    cont = Continuation(problem, ramp, solver, opts,
                        describe=lambda lam: f"field {math.sqrt(lam) * E / 1e6:.5g} MV/m")
    state = None
    for state in cont.run():
        bar.update(0.5 * state.lam, f"ramp {math.sqrt(state.lam) * E / 1e6:.4g} MV/m")
    out = {"field_V_per_m": E, "dofs": problem.n_sys}
    if state is None or state.lam < 1.0:
        bar.close()
        out.update(stop_reason=f"field ramp failed: {cont.stop_reason}", blocking_force_N=None,
                   free_stroke_m=None, _strokes=[], _forces=[])
        return out
    Fb = force(state.evaluation)
    table.append({"field_V_per_m": E, "stage": "blocked", "stroke_m": 0.0, "force_N": Fb,
                  "newton_iterations": state.iterations,
                  "negative_eigenvalues": -1 if state.n_negative is None else state.n_negative})
    strokes, forces, states = [0.0], [Fb], [state]
    # stroke branch(es) at constant field
    d_step = cfg.stroke.to / cfg.stroke.steps
    reason = "stroke schedule done"
    nopt = NewtonOptions(rtol=cfg.solver.rtol, max_iter=cfg.solver.max_iterations)
    first_unstable = None
    for sign, limit in ((1.0, cfg.stroke.to * cfg.stroke.max_factor), (-1.0, cfg.stroke.negative or 0.0)):
        if limit <= 0:
            continue
        # secant predictor along the stroke (a bare jump of the tied nodes would
        # distort, even invert, the elements next to them); the first step is short
        st, prev, d = states[0], None, 0.0
        step = 0.1 * d_step
        while abs(d) < limit - 1e-15:
            d_new = d + sign * min(step, limit - abs(d))
            x0 = st.x if prev is None else st.x + (st.x - prev[1]) * ((d_new - d) / (d - prev[0]))
            loads = Loads(s={"field": E**2}, prescribed=presc(d_new))
            res = newton(problem, loads, x0, solver, options=nopt)
            if not res.converged:
                step *= 0.5
                if step < 1e-4 * d_step:
                    reason = f"stroke step to {d_new * 1e3:.4g} mm failed: {res.reason}"
                    break
                continue
            prev, d = (d, st.x), d_new
            st = type(st)(st.step + 1, 1.0, res.x, res.evaluation, loads, res.iterations, "stroke",
                          None, res.records)
            F = force(st.evaluation)
            neg = _negatives(solver, problem)
            if neg > 0 and first_unstable is None:
                first_unstable = d
                log.warning("the stroke branch at %.4g MV/m is unstable from %.4g mm on (%d negative eigenvalues "
                            "of the tangent)", E / 1e6, d * 1e3, neg)
            strokes.append(d)
            forces.append(F)
            states.append(st)
            table.append({"field_V_per_m": E, "stage": "stroke", "stroke_m": d, "force_N": F,
                          "newton_iterations": st.iterations, "negative_eigenvalues": neg})
            bar.update(0.5 + 0.5 * min(abs(d) / cfg.stroke.to, 1.0), f"stroke {d * 1e3:.4g} mm, force {F * 1e3:.4g} mN")
            step = min(d_step, 2.0 * step) if res.iterations <= 6 else step
            if sign > 0 and min(forces) < 0 and F > forces[-2]:
                # the force rises with the stroke past the free stroke: the branch has
                # turned or jumped (snap of the stroked plate); beyond, the
                # stroke-controlled path is not the actuator's curve
                reason = f"stroke branch ended at {d * 1e3:.4g} mm: the force rises with the stroke past the free stroke"
                break
            if sign > 0 and F < 0 and (abs(d) >= cfg.stroke.to - 1e-15 or -F >= abs(Fb)):
                # past the free stroke: at the end of the schedule, or as far past it
                # (in force) as the blocked state is before it; beyond, the plate is
                # pulled against its own bending and the branch buckles (no data of use)
                break
    bar.close()
    order = np.argsort(strokes)
    s_arr, f_arr = np.array(strokes)[order], np.array(forces)[order]
    free = _free_stroke(problem, solver, E, presc, force, s_arr, f_arr, [states[i] for i in order], cfg)
    out.update(stop_reason=reason if free is not None else reason + "; the force did not change sign",
               blocking_force_N=Fb, free_stroke_m=free, first_unstable_stroke_m=first_unstable,
               free_stroke_on_stable_branch=None if free is None else (first_unstable is None or free < first_unstable),
               _strokes=list(s_arr), _forces=list(f_arr))
    return out


def _negatives(solver, problem) -> int:
    """Negative eigenvalues of the last factorized tangent (the last Newton
    iteration's, next to the converged state); -1 when the solver cannot tell."""
    n = negative_eigenvalues(solver, problem)
    return -1 if n is None else n


def _free_stroke(problem, solver, E, presc, force, s, f, states, cfg, tol=1e-7):
    """Root of F(delta) by regula falsi on re-solved states, from the
    bracketing pair of the solved curve; each solve starts from the linear
    interpolation of the bracket's states (m; None if F keeps its sign)."""
    idx = np.nonzero((f[:-1] > 0) & (f[1:] <= 0))[0]
    if not len(idx):
        return None
    i = int(idx[0])
    lo = (s[i], f[i], states[i].x)
    hi = (s[i + 1], f[i + 1], states[i + 1].x)
    if hi[1] == 0.0:
        return float(hi[0])
    d = lo[0]
    for _ in range(40):
        d = lo[0] - lo[1] * (hi[0] - lo[0]) / (hi[1] - lo[1])
        t = (d - lo[0]) / (hi[0] - lo[0])
        loads = Loads(s={"field": E**2}, prescribed=presc(d))
        res = newton(problem, loads, (1 - t) * lo[2] + t * hi[2], solver,
                     options=NewtonOptions(rtol=cfg.solver.rtol, max_iter=cfg.solver.max_iterations))
        if not res.converged:
            log.warning("free-stroke solve at %.6g m did not converge (%s)", d, res.reason)
            return float(d)
        Fd = force(res.evaluation)
        if abs(Fd) <= tol * max(abs(f[0]), 1e-30) or hi[0] - lo[0] <= 1e-12:
            return float(d)
        if Fd > 0:
            lo = (d, Fd, res.x)
        else:
            hi = (d, Fd, res.x)
    return float(d)


def _plots(folder, curves, results) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.8, 4.0))
    for (E, (s, f)), r in zip(curves.items(), results):
        if len(s):
            ax.plot(s * 1e3, f * 1e3, "o-", ms=3, label=f"{E / 1e6:.4g} kV/mm")
        if r.get("free_stroke_m") is not None:
            ax.plot(r["free_stroke_m"] * 1e3, 0.0, "kx")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("stroke of the tied far edge (mm)")
    ax.set_ylabel("force on the support (mN)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder.plots / "force_stroke.png", dpi=130)
    plt.close(fig)
    fields = [E for E, (s, _) in curves.items() if len(s) > 1]
    if len(fields) >= 2:
        grid = np.linspace(min(curves[E][0].min() for E in fields), max(curves[E][0].max() for E in fields), 60)
        Z = np.array([np.interp(grid, curves[E][0], curves[E][1], left=np.nan, right=np.nan) for E in fields])
        fig, ax = plt.subplots(figsize=(5.8, 4.0))
        cs = ax.contourf(grid * 1e3, np.array(fields) / 1e6, Z * 1e3, levels=21, cmap="coolwarm")
        ax.contour(grid * 1e3, np.array(fields) / 1e6, Z, levels=[0.0], colors="k")
        fig.colorbar(cs, ax=ax, label="force (mN)")
        ax.set_xlabel("stroke (mm)")
        ax.set_ylabel("nominal field (kV/mm)")
        ax.set_title("force map (black: free stroke)")
        fig.tight_layout()
        fig.savefig(folder.plots / "force_map.png", dpi=130)
        plt.close(fig)
