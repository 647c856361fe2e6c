"""A second stable state of the free plate, reached through a tied edge.

Along the field ramp the seed plates stay stable (no bifurcation), yet at the
seed's fields they are bistable: with the far edge tied while the field is
ramped, the soft regions beside the strip take another shape, and that state,
stroked to zero net edge force and released, stays in equilibrium on the
free plate. Procedure (physics.md 7.2 tie, at the target field):

1. tie the far edge's mid-thickness line at u_z = 0, ramp the field;
2. stroke the tie up until its net force changes sign; find the zero-force
   stroke by regula falsi;
3. release the tie (its nodal reactions as dead loads, scaled to zero);
4. if the free state reached differs from the field-ramp one, follow it in
   the field down to where it ends (a fold: the lowest field at which the
   plate is bistable) and report both states at the target field.

Units: V/m, m, 1/m, N.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from ..config.base import Length, StrictModel
from ..fem.problem import Loads
from ..measure.curvature import plate_centreline_measures
from ..results.plan_view import mirror_half, plan_map
from ..solve.newton import NewtonOptions
from ..solve.path import follow_path
from ..solve.stability import negative_eigenvalues_or_unknown
from .fe_common import ramp_field
from .tied_edge import release_tie, tied_plate, zero_force_stroke


class SecondStateOptions(StrictModel):
    """``[second_state]`` of a plate study: look for a second free state at the
    target field through the tied edge. ``stroke_step`` (m) is the largest
    stroke step of the tie, ``field_steps`` the steps of the tied field ramp,
    ``distinct`` the relative tip difference that makes the released state
    another one than the field-ramp state."""

    stroke_step: Length = Field(1.0e-3, gt=0)
    field_steps: int = Field(8, ge=1, le=1000)
    distinct: float = Field(0.01, gt=0, lt=1)


def find_second_state(cfg, opts: SecondStateOptions, plate, space, problem, solver, E: float,
                      primary_tip: float, bar=None):
    """Search (module docstring) at the nominal field ``E`` (V/m) on the study's
    free ``problem`` (``solver`` its linear solver) whose field-ramp state has
    the tip deflection ``primary_tip`` (m). Returns ``(summary, branch, x)``:
    the summary (tips, curvatures, stability, the fold field), the second
    branch's rows (field, curvature, tip, negative eigenvalues) and its state
    at ``E`` (None when no second state was found)."""
    nopt = NewtonOptions(rtol=cfg.solver.rtol, max_iter=cfg.solver.max_iterations)
    tp = tied_plate(cfg, plate)
    tied, tsolver, force = tp.problem, tp.solver, tp.force
    at = lambda d: tp.loads(E, d)
    out = {"field_V_per_m": E, "primary_tip_uz_m": primary_tip, "found": False}
    # 1. tied field ramp
    show = None if bar is None else (
        lambda st_: bar.update(st_.lam, f"second state: tied ramp {math.sqrt(st_.lam) * E / 1e6:.4g} MV/m"))
    st, why = ramp_field(tied, tsolver, cfg.solver, E, tp.prescribed(0.0), opts.field_steps, show)
    if st is None:
        out["stop_reason"] = f"tied field ramp failed: {why}"
        return out, [], None
    out["tied_blocking_force_N"] = force(st.evaluation)
    # 2. stroke to zero net force
    pts = [(0.0, out["tied_blocking_force_N"], st.x)]

    def on_stroke(d, res):
        pts.append((d, force(res.evaluation), res.x))
        return "force changed sign" if pts[-1][1] <= 0 else None

    _, _, why = follow_path(tied, tsolver, at, st.x, 0.0, 3.0 * plate.length, 0.1 * opts.stroke_step,
                            opts.stroke_step, nopt, on_stroke)
    if why != "force changed sign":
        out["stop_reason"] = f"the tied stroke found no zero force: {why or 'stroke limit reached'}"
        return out, [], None
    s, f, xs = (np.array([p[0] for p in pts]), np.array([p[1] for p in pts]), [p[2] for p in pts])
    d0, x0 = zero_force_stroke(tied, tsolver, at, force, s, f, xs, cfg)
    if x0 is None:
        out["stop_reason"] = "the zero-force stroke solve failed"
        return out, [], None
    out["tied_zero_force_stroke_m"] = d0
    # 3. release
    x2, info = release_tie(problem, solver, tied, x0, at(d0), tp.edge, nopt)
    out["release"] = info
    if x2 is None:
        out["stop_reason"] = "the release did not reach zero edge load"
        return out, [], None
    m2 = _measures(plate, space, problem, x2)
    out.update(tip_uz_m=m2.tip_u_z, curvature_per_m=m2.curvature, negative_eigenvalues=info["negative_eigenvalues"])
    if abs(m2.tip_u_z - primary_tip) <= opts.distinct * abs(primary_tip):
        out["stop_reason"] = "the released state is the field-ramp state: no second state this way"
        return out, [], None
    out["found"] = True
    # 4. the second branch in the field, down to its end
    rows = [_row(E, m2, info["negative_eigenvalues"])]

    def on_field(q, res):
        rows.append(_row(math.sqrt(q), _measures(plate, space, problem, res.x),
                         negative_eigenvalues_or_unknown(solver, problem)))
        if bar is not None:
            bar.update(1.0 - q / E**2, f"second state at {math.sqrt(q) / 1e6:.4g} MV/m")
        return None

    _, q_end, why = follow_path(problem, solver, lambda q: Loads(s={"field": q}), x2, E**2, 0.0, 0.02 * E**2,
                                0.05 * E**2, nopt, on_field)
    rows.sort(key=lambda r: r["field_V_per_m"])
    out["lowest_field_V_per_m"] = math.sqrt(max(q_end, 0.0))
    out["stop_reason"] = ("the second branch reaches zero field" if why is None else
                          f"the second branch ends (fold) at {math.sqrt(q_end) / 1e6:.5g} MV/m")
    out["stable_to_lowest_field"] = all(r["negative_eigenvalues"] == 0 for r in rows)
    return out, rows, x2


def _measures(plate, space, problem, x):
    u, _ = problem.expand(x, np.zeros(len(problem.fixed)))
    return plate_centreline_measures(plate, space.vertex_displacement(u))


def _row(E, m, n) -> dict:
    return {"field_V_per_m": E, "curvature_per_m": m.curvature, "tip_uz_m": m.tip_u_z, "negative_eigenvalues": n}


def plot_two_states(path, plate, space, u1, u2, E: float) -> None:
    """PNG: u_z (mm) of the top surface in the field-ramp state and the second
    state at the nominal field ``E`` (V/m), and their difference."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    top = plate.boundary_vertices("top")
    w1, w2 = space.vertex_displacement(u1)[top, 2], space.vertex_displacement(u2)[top, 2]
    x, y, w1, w2 = mirror_half(plate, plate.mesh.p[0, top], plate.mesh.p[1, top], w1, w2)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, w, title in zip(axes, (w1, w2, w2 - w1), ("field-ramp state", "second state", "second - field-ramp")):
        plan_map(fig, ax, plate, x, y, w * 1e3, label="u_z (mm)", title=f"{title}, {E / 1e6:.4g} kV/mm",
                 cmap="coolwarm" if "-" in title else "viridis", strip_color="k", strip_width=0.5)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
