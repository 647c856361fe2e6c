"""A second stable state of the free plate, reached through a tied edge.

Along the field ramp the seed plates stay stable (no bifurcation), yet at the
seed's fields they are bistable (docs/protocols.md, bistability): with the
far edge tied while the field is ramped, the soft regions beside the strip
take another shape, and that state, stroked to zero net edge force and
released, stays in equilibrium on the free plate. Procedure, at the target
field:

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
from dataclasses import dataclass, field

import numpy as np

from ..fem.problem import Loads, Problem
from ..measure.curvature import plate_centreline_measures
from ..mesh import PlateMesh
from ..solve.negative_modes import state_stability
from ..solve.path import follow_path
from .ramp import ramp_field
from .setup import FIELD_CHANNEL, PlateSetup
from .tied_edge import release_tie, tied_plate, zero_force_stroke

__all__ = ["SecondState", "find_second_state"]


@dataclass
class SecondState:
    """Outcome of :func:`find_second_state` (SI units).

    Attributes
    ----------
    field_V_per_m : float
        The target nominal field.
    primary_tip_uz_m : float
        Tip deflection of the field-ramp state.
    found : bool
        Whether a second free state was found.
    stop_reason : str
        Why the search ended.
    tied_blocking_force_N, tied_zero_force_stroke_m : float or None
        The tied ramp's edge force and the stroke where it vanishes.
    release : dict or None
        Record of the release (:func:`~deafem.plate.tied_edge.release_tie`).
    tip_uz_m, curvature_per_m : float or None
        The released state's tip deflection (m) and curvature (1/m).
    negative_eigenvalues : int or None
        Physical negative eigenvalues of the tangent at the released state
        (docs/formulation.md §3.7; spurious modes of the hybrid element excluded).
    stability : dict or None
        The released state's stability record
        (:func:`~deafem.solve.negative_modes.state_stability`: all, physical and
        spurious negative eigenvalues and the displacement-formulation cross-check).
    primary_stability : dict or None
        The same for the field-ramp state at the target field (when its state is given).
    lowest_field_V_per_m : float or None
        Where the second branch ends (its fold), following it down in the field.
    stable_to_lowest_field : bool or None
        Whether the branch is stable at every state down to there.
    branch : list of dict
        Rows (field, curvature, tip, negative eigenvalues) of the second branch, by field.
    x : numpy.ndarray or None
        The second state at the target field.
    """

    field_V_per_m: float
    primary_tip_uz_m: float
    found: bool = False
    stop_reason: str = ""
    tied_blocking_force_N: float | None = None
    tied_zero_force_stroke_m: float | None = None
    release: dict | None = None
    tip_uz_m: float | None = None
    curvature_per_m: float | None = None
    negative_eigenvalues: int | None = None
    stability: dict | None = None
    primary_stability: dict | None = None
    lowest_field_V_per_m: float | None = None
    stable_to_lowest_field: bool | None = None
    branch: list[dict] = field(default_factory=list, repr=False)
    x: np.ndarray | None = field(default=None, repr=False)

    def summary(self) -> dict:
        """The summary.json entries (the fields set, without the branch rows and the state).

        Returns
        -------
        dict
            Field name -> value (SI, units in the names), for the fields that are set.
        """
        keys = (
            "field_V_per_m",
            "primary_tip_uz_m",
            "found",
            "tied_blocking_force_N",
            "tied_zero_force_stroke_m",
            "release",
            "tip_uz_m",
            "curvature_per_m",
            "negative_eigenvalues",
            "stability",
            "primary_stability",
            "lowest_field_V_per_m",
            "stable_to_lowest_field",
            "stop_reason",
        )
        return {k: getattr(self, k) for k in keys if getattr(self, k) is not None}


def find_second_state(
    plate: PlateMesh,
    setup: PlateSetup,
    problem: Problem,
    solver,
    E: float,
    primary_tip: float,
    *,
    stroke_step: float = 1e-3,
    field_steps: int = 8,
    distinct: float = 0.01,
    progress=None,
    primary_x: np.ndarray | None = None,
) -> SecondState:
    """Search for a second free state at the nominal field ``E`` (module docstring).

    Parameters
    ----------
    plate : PlateMesh
    setup : PlateSetup
        How the tied problem is built (same materials and solver settings as ``problem``).
    problem : Problem
        The free plate's problem.
    solver : object
        Its linear solver.
    E : float
        Nominal field (V/m).
    primary_tip : float
        Tip deflection (m) of the field-ramp state at ``E``.
    stroke_step : float
        Largest stroke step of the tie (m).
    field_steps : int
        Steps of the tied field ramp.
    distinct : float
        Relative tip difference that makes the released state another one.
    progress : callable, optional
        ``progress(fraction, text)`` for a progress bar.
    primary_x : numpy.ndarray, optional
        The field-ramp state at ``E`` (its stability is then recorded too).

    Returns
    -------
    SecondState
        What was found (fields in V/m, lengths in m, forces in N).
    """
    nopt = setup.newton
    tp = tied_plate(plate, setup)
    tied, tsolver, force = tp.problem, tp.solver, tp.force
    at = lambda d: tp.loads(E, d)
    out = SecondState(field_V_per_m=E, primary_tip_uz_m=primary_tip)
    free_loads = lambda q: Loads(s={FIELD_CHANNEL: q})
    if primary_x is not None:
        out.primary_stability = state_stability(problem, primary_x, free_loads(E**2))
    # 1. tied field ramp
    show = (
        None
        if progress is None
        else (lambda st_: progress(st_.lam, f"second state: tied ramp {math.sqrt(st_.lam) * E / 1e6:.4g} MV/m"))
    )
    st, why = ramp_field(tied, tsolver, E, tp.prescribed(0.0), field_steps, setup.continuation, show)
    if st is None:
        out.stop_reason = f"tied field ramp failed: {why}"
        return out
    out.tied_blocking_force_N = force(st.evaluation)
    # 2. stroke to zero net force
    pts = [(0.0, out.tied_blocking_force_N, st.x)]

    def on_stroke(d, res):
        pts.append((d, force(res.evaluation), res.x))
        return "force changed sign" if pts[-1][1] <= 0 else None

    _, _, why = follow_path(
        tied, tsolver, at, st.x, 0.0, 3.0 * plate.length, 0.1 * stroke_step, stroke_step, nopt, on_stroke
    )
    if why != "force changed sign":
        out.stop_reason = f"the tied stroke found no zero force: {why or 'stroke limit reached'}"
        return out
    s, f, xs = (np.array([p[0] for p in pts]), np.array([p[1] for p in pts]), [p[2] for p in pts])
    d0, x0 = zero_force_stroke(tied, tsolver, at, force, s, f, xs, nopt)
    if x0 is None:
        out.stop_reason = "the zero-force stroke solve failed"
        return out
    out.tied_zero_force_stroke_m = d0
    # 3. release
    x2, info = release_tie(problem, solver, tied, x0, at(d0), tp.edge, nopt)
    out.release = info
    if x2 is None:
        out.stop_reason = "the release did not reach zero edge load"
        return out
    m2 = _measures(plate, problem, x2)
    out.tip_uz_m, out.curvature_per_m = m2.tip_u_z, m2.curvature
    out.stability = state_stability(problem, x2, free_loads(E**2))
    out.negative_eigenvalues = out.stability["physical"]
    if abs(m2.tip_u_z - primary_tip) <= distinct * abs(primary_tip):
        out.stop_reason = "the released state is the field-ramp state: no second state this way"
        return out
    out.found, out.x = True, x2
    # 4. the second branch in the field, down to its end
    rows = [_row(E, m2, out.stability)]

    def on_field(q, res):
        stab = state_stability(problem, res.x, free_loads(q))
        rows.append(_row(math.sqrt(q), _measures(plate, problem, res.x), stab))
        if progress is not None:
            progress(1.0 - q / E**2, f"second state at {math.sqrt(q) / 1e6:.4g} MV/m")
        return None

    _, q_end, why = follow_path(
        problem, solver, lambda q: Loads(s={FIELD_CHANNEL: q}), x2, E**2, 0.0, 0.02 * E**2, 0.05 * E**2, nopt, on_field
    )
    rows.sort(key=lambda r: r["field_V_per_m"])
    out.branch = rows
    out.lowest_field_V_per_m = math.sqrt(max(q_end, 0.0))
    out.stop_reason = (
        "the second branch reaches zero field"
        if why is None
        else f"the second branch ends (fold) at {math.sqrt(q_end) / 1e6:.5g} MV/m"
    )
    out.stable_to_lowest_field = all(r["negative_eigenvalues"] == 0 for r in rows)  # physical counts
    return out


def _measures(plate, problem, x):
    u, _ = problem.expand(x, np.zeros(len(problem.fixed)))
    return plate_centreline_measures(plate, problem.space.vertex_displacement(u))


def _row(E, m, stab: dict) -> dict:
    """A branch row; ``negative_eigenvalues`` is the physical count (-1: unknown)."""
    n, check = stab["physical"], stab["displacement_check_negative"]
    return {
        "field_V_per_m": E,
        "curvature_per_m": m.curvature,
        "tip_uz_m": m.tip_u_z,
        "negative_eigenvalues": -1 if n is None else n,
        "spurious_negative_eigenvalues": stab["spurious"],
        "displacement_check_negative": -1 if check is None else check,
    }
