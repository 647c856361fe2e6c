"""Study kind ``time_response``: a plate's motion under a field history in time, by
generalized-alpha time integration with inertia (docs/dynamics.md §9).

The plate (the blocks of every plate study) starts at rest, undeformed, at
``t = 0`` (a step at ``t = 0`` acts from the first time step on); the nominal
field follows ``[field]`` (``shape = "step" | "ramp" | "sine" | "square"``, as
in the ``homogeneous_time`` kind, zero before ``start``) or the two-column CSV
``field_csv`` (``time_s``, ``field_V_per_m``, linear in between,
held after its last row). ``[time]``: ``end`` and ``step`` (s), ``rho_inf`` (the
numerical damping of :class:`~deafem.solve.time_integration.GeneralizedAlpha`).
Damping: Rayleigh, ``[damping]`` as in ``frequency_response`` (a ratio at two
modes of the unloaded plate, or ``alpha`` and ``beta``), ``C = alpha M + beta
K_0`` with ``K_0`` the tangent of the undeformed plate. Outputs: data.csv
(``time_s``, ``field_V_per_m``, ``tip_deflection_m``, ``end_rotation_rad``,
``kinetic_energy_J``, ``iterations``, ``step_s``, ``error_estimate_m``,
``rejected_steps``), summary.json (final and peak values), ``plots/time_response.png``.
``[time] adaptive = true`` chooses the steps by the local error estimate
(``error_tolerance`` in m over the run, ``min_step``, ``max_step`` in s) and lands them on
the history's breakpoints (docs/dynamics.md §5.5); a viscoelastic elastomer
(``materials.elastomer.branches``) carries its internal variables through the steps
(docs/dynamics.md §5.6).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..config.base import Length, StrictModel, Time
from ..config.fe import ElastomerConfig, MaxwellBranchConfig, ViscoelasticElastomerConfig
from ..errors import ConfigError, ConvergenceError
from ..fem.mass import mass_matrix, total_mass
from ..fem.problem import Loads
from ..materials import Material
from ..measure.curvature import plate_centreline_measures
from ..plotting import save, subplots
from ..results.run_folder import RunFolder
from ..solve.modes import natural_modes
from ..solve.time_integration import AdaptiveSteps, GeneralizedAlpha, integrate, rayleigh_damping
from .frequency_response import DampingConfig
from .homogeneous_time import FieldHistoryConfig
from .modal import DensityConfig
from .plate_config import PlateMaterials, PlateStudy, plate_setup, study_plate


class TimeStepping(StrictModel):
    """Time span and step (s) and the generalized-alpha spectral radius ``rho_inf``; with
    ``adaptive = true`` the steps follow the local error estimate (docs/dynamics.md §5.5):
    ``error_tolerance`` (m) the displacement error allowed over the run, ``step`` the first
    step, ``min_step`` and ``max_step`` (s) its bounds."""

    end: Time = Field(gt=0)
    step: Time = Field(gt=0)
    rho_inf: float = Field(0.8, ge=0, le=1)
    adaptive: bool = False
    error_tolerance: Length | None = Field(
        None, gt=0, description="displacement error allowed over the run (m; adaptive steps)"
    )
    min_step: Time | None = Field(None, gt=0, description="smallest adaptive step (s; default 1e-6 end)")
    max_step: Time | None = Field(None, gt=0, description="largest adaptive step (s; default end / 10)")

    @model_validator(mode="after")
    def _steps(self):
        if self.end / self.step > 100000:
            raise ValueError("time: more than 100000 steps")
        if not self.adaptive and (self.error_tolerance, self.min_step, self.max_step) != (None, None, None):
            raise ValueError("time: error_tolerance, min_step and max_step need adaptive = true")
        if self.adaptive:
            if self.error_tolerance is None:
                raise ValueError("time.error_tolerance (m) is required with adaptive = true")
            if self.end / self.bounds()[0] > 1e7:
                raise ValueError("time.min_step: more than 1e7 steps of it would fit in the run")
            lo, hi = self.bounds()
            if lo > hi:
                raise ValueError("time.min_step must not exceed time.max_step")
        return self

    def bounds(self) -> tuple[float, float]:
        """``(min_step, max_step)`` of adaptive steps, s (defaults filled in)."""
        lo = self.min_step if self.min_step is not None else min(1e-6 * self.end, self.step)
        hi = self.max_step if self.max_step is not None else max(self.step, self.end / 10)
        return lo, hi

    def adaptive_steps(self) -> AdaptiveSteps | None:
        """The controls of :func:`~deafem.solve.time_integration.integrate` (None: constant steps)."""
        if not self.adaptive:
            return None
        return AdaptiveSteps(self.error_tolerance, *self.bounds())


class DynamicElastomerConfig(ElastomerConfig):
    """The plate elastomer, optionally viscoelastic: with Maxwell ``branches`` ``mu`` is the
    equilibrium (relaxed) modulus and the branches add their springs and dashpots
    (docs/formulation.md §3.9, docs/dynamics.md §5.6)."""

    branches: list[MaxwellBranchConfig] | None = Field(
        None,
        min_length=1,
        max_length=20,
        description="Maxwell branches [{mu = ..., tau = ...}, ...]: spring modulus (Pa) and relaxation time (s)",
    )

    def material(self, name: str = "elastomer") -> Material:
        """The elastic or viscoelastic :class:`~deafem.materials.Material` this block describes."""
        if self.branches is None:
            return super().material(name)
        data = self.model_dump()
        return ViscoelasticElastomerConfig.model_validate(data).material(name)


class TimeResponseMaterials(PlateMaterials):
    """Plate materials; the elastomer may be viscoelastic (``branches``, docs/dynamics.md §5.6)."""

    elastomer: DynamicElastomerConfig = DynamicElastomerConfig()


class Config(PlateStudy):
    """A ``time_response`` study."""

    kind: Literal["time_response"]
    field: FieldHistoryConfig | None = None
    field_csv: str | None = Field(None, description="CSV with columns time_s, field_V_per_m")
    time: TimeStepping
    materials: TimeResponseMaterials = Field(default_factory=TimeResponseMaterials)
    density: DensityConfig
    damping: DampingConfig = Field(default_factory=lambda: DampingConfig(ratio=0.05, proportional="mass"))
    output_plots: bool = True

    @model_validator(mode="after")
    def _one_history(self):
        if (self.field is None) == (self.field_csv is None):
            raise ValueError("give [field] or field_csv (one field history)")
        if self.field_csv is not None:
            read_field_csv(self.field_csv)
        if self.solver.stabilization is not None:
            raise ValueError("solver.stabilization: inertia and damping replace the viscous stabilization")
        return self


def read_field_csv(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and fields (V/m) of a field-history CSV (columns ``time_s``, ``field_V_per_m``).

    Parameters
    ----------
    path : str
        The CSV file.

    Returns
    -------
    t, E : numpy.ndarray
        Ascending times and their fields.

    Raises
    ------
    ConfigError
        When the file is missing, lacks the columns, or its times do not ascend.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"field_csv {path!r} does not exist")
    with p.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    try:
        t = np.array([float(r["time_s"]) for r in rows])
        E = np.array([float(r["field_V_per_m"]) for r in rows])
    except (KeyError, ValueError) as exc:
        raise ConfigError(f"field_csv {path!r}: needs numeric columns time_s, field_V_per_m ({exc})") from None
    if len(t) < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(E)) or np.any(E < 0):
        raise ConfigError(f"field_csv {path!r}: two or more rows, ascending times, finite fields >= 0")
    return t, E


def _field_of(cfg: Config):
    """``E(t)`` (V/m); at ``t = 0`` the left limit: the plate is at rest before a step at 0
    (constant steps: the step acts from the first step on)."""
    if cfg.field is not None:
        h = cfg.field.history()
        return lambda s: h.field(s) if s > 0 else h.field_before(0.0)
    t, E = read_field_csv(cfg.field_csv)
    return lambda s: float(np.interp(s, t, E))


def _history_of(cfg: Config):
    """(``E(t)`` right-continuous, ``E`` just before ``t``, breakpoints in (0, end)) of the
    field history (V/m, s): adaptive steps land on the breakpoints and a jump at ``t = 0``
    acts at ``0+`` (the initial acceleration is that of the stepped load)."""
    end = cfg.time.end
    if cfg.field is not None:
        h = cfg.field.history()
        return h.field, h.field_before, [p for p in h.breakpoints(0.0, end) if p < end]
    t, E = read_field_csv(cfg.field_csv)

    def f(s):
        return float(np.interp(s, t, E))

    return f, f, [float(p) for p in t if 0 < p < end]


def run(cfg: Config, folder: RunFolder, *, progress: bool = True) -> dict:
    """Run the study into ``folder``; return the summary (SI units)."""
    plate = study_plate(cfg)
    setup = plate_setup(cfg)
    channels = cfg.channels()
    problem = setup.problem(plate)
    densities = {"VHB": cfg.density.elastomer, "tape": cfg.density.tape}
    M = mass_matrix(problem, densities)
    x0 = np.zeros(problem.n)
    L0 = Loads(s={c: 0.0 for c in channels})
    K0 = problem.evaluate(x0, L0, tangent=True).tangent
    w = None
    if cfg.damping.ratio is not None:
        modes = natural_modes(problem, x0, L0, M, count=cfg.damping.at_modes[1], linear_solver=cfg.solver.linear_solver)
        w = np.sqrt(modes.omega2)
    alpha, beta = cfg.damping.coefficients(w)
    C = rayleigh_damping(M, K0, alpha, beta)
    adaptive = cfg.time.adaptive_steps()
    if adaptive is None:
        E_of = _field_of(cfg)
        E_before, marks = E_of, ()
    else:
        E_of, E_before, marks = _history_of(cfg)
    space = problem.space

    def loads(t):
        return Loads(s={c: E_of(t) ** 2 for c in channels})

    def loads_before(t):
        return Loads(s={c: E_before(t) ** 2 for c in channels})

    cols = ["time_s", "field_V_per_m", "tip_deflection_m", "end_rotation_rad", "kinetic_energy_J", "iterations"]
    cols += ["step_s", "error_estimate_m", "rejected_steps"]
    table = folder.table("data.csv", cols)
    rows = []
    stop = "reached the end time"
    try:
        for st in integrate(
            problem,
            M,
            loads,
            x0,
            t_end=cfg.time.end,
            dt=cfg.time.step,
            scheme=GeneralizedAlpha(cfg.time.rho_inf),
            damping=C,
            solver=setup.solver(problem),
            adaptive=adaptive,
            breakpoints=marks,
            loads_before=loads_before,
        ):
            cm = plate_centreline_measures(plate, space.vertex_displacement(problem.displacement(st.x, st.loads)))
            h = st.t - rows[-1][0] if rows else 0.0
            row = [st.t, E_of(st.t), cm.tip_u_z, cm.angle, st.kinetic, st.iterations, h, st.error, st.rejected]
            table.append(row)
            rows.append(row)
    except ConvergenceError as exc:  # a step that does not converge ends the run with what it has
        if not rows:
            raise
        stop = f"stopped: {exc}"
    table.close()
    R = np.array(rows)
    if cfg.output_plots:
        fig, (a1, a2) = subplots(2, 1, figsize=(6.0, 5.0), sharex=True)
        a1.plot(R[:, 0], R[:, 1] / 1e6)
        a1.set_ylabel("field (kV/mm)")
        a2.plot(R[:, 0], R[:, 2] * 1e3)
        a2.set_ylabel("tip deflection (mm)")
        a2.set_xlabel("time (s)")
        for ax in (a1, a2):
            ax.grid(alpha=0.3)
        save(fig, folder.plots / "time_response.png", dpi=130)
    return {
        "stop_reason": stop,
        "units": {"time": "s", "field": "V/m", "tip": "m", "rotation": "rad", "alpha": "1/s", "beta": "s"},
        "steps": len(rows) - 1,
        "final": {"time_s": R[-1, 0], "tip_deflection_m": R[-1, 2], "end_rotation_rad": R[-1, 3]},
        "peak_tip_deflection_m": float(R[np.argmax(np.abs(R[:, 2])), 2]),
        "damping": {"alpha_per_s": alpha, "beta_s": beta},
        "rho_inf": cfg.time.rho_inf,
        "mass_kg": (2.0 if plate.half else 1.0) * total_mass(problem, densities),
        "dofs": problem.n_sys,
        "half_model": plate.half,
        "time_per_step_note": (
            f"{math.ceil(cfg.time.end / cfg.time.step)} steps of {cfg.time.step:g} s"
            if adaptive is None
            else f"{len(rows) - 1} adaptive steps of {R[1:, 6].min() if len(R) > 1 else 0:.3g} to {R[:, 6].max():.3g} s"
        ),
        "adaptive": None
        if adaptive is None
        else {
            "error_tolerance_m": adaptive.tolerance,
            "min_step_s": adaptive.min_step,
            "max_step_s": adaptive.max_step,
            "rejected_steps": int(R[:, 8].sum()),
            "breakpoints_s": list(marks),
        },
        "viscoelastic": bool(problem.history),
    }
