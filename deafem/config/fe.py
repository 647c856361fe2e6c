"""Configuration blocks shared by the finite-element study kinds."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

from pydantic import Field, model_validator

from ..materials import Material, elastomer, tape
from .base import ElectricField, Length, Pressure, StrictModel, Time, keyed_error


class ElastomerConfig(StrictModel):
    """Dielectric elastomer: a hyperelastic solid and the ideal dielectric.
    ``model`` selects the solid (docs/formulation.md §3.1): ``neo_hookean``
    (``mu``), ``gent`` (``mu`` and the chain limit ``J_lim``), ``mooney_rivlin``
    (initial shear modulus ``mu = 2 (C10 + C01)`` and ``C01``) or ``ogden`` (one to
    three terms ``mu_p``, ``alpha_p``; ``mu = 1/2 sum mu_p alpha_p``, derived when not
    given, docs/formulation.md §3.12); ``bulk_ratio`` is K/mu; ``incompressible = true``
    sets K = inf (hybrid elements only)."""

    model: Literal["neo_hookean", "gent", "mooney_rivlin", "ogden"] = Field(
        "neo_hookean", description="hyperelastic model of the elastomer"
    )
    mu: Pressure = Field(3.0e4, gt=0, description="(initial) shear modulus (Pa)")
    J_lim: float | None = Field(None, gt=0, le=1e6, description="Gent chain limit of I1 - 3 (model = gent)")
    C01: Pressure | None = Field(
        None, ge=0, description="Mooney-Rivlin modulus C01 (Pa; model = mooney_rivlin, C10 = mu/2 - C01)"
    )
    mu_p: list[Pressure] | None = Field(
        None,
        min_length=1,
        max_length=3,
        description="Ogden moduli mu_p (Pa; model = ogden), one per exponent alpha_p",
    )
    alpha_p: list[float] | None = Field(
        None,
        min_length=1,
        max_length=3,
        description="Ogden exponents alpha_p (model = ogden; nonzero, |alpha_p| <= 30, mu_p alpha_p > 0)",
    )
    bulk_ratio: float = Field(1000.0, ge=1.0, le=1e10, description="K / mu")
    incompressible: bool = False
    eps_r: float = Field(3.21, gt=0, le=1e4, description="relative permittivity")
    eps_r_stretched: float | None = Field(
        None,
        gt=0,
        le=1e4,
        description="relative permittivity at large stretch: with it eps_r falls with the stretch, "
        "eps_r(I1) = eps_r_stretched + (eps_r - eps_r_stretched) exp(-(I1 - 3)/eps_r_decay) "
        "(docs/formulation.md §3.13); needs eps_r_decay",
    )
    eps_r_decay: float | None = Field(
        None, gt=0, le=1e6, description="scale of I1 - 3 of the stretch-dependent permittivity (with eps_r_stretched)"
    )
    breakdown_field: ElectricField | None = Field(
        None,
        gt=0,
        description="dielectric strength: true field at breakdown of the undeformed layer (V/m; "
        '"30 kV/mm" accepted); every state then reports its breakdown ratio',
    )
    breakdown_exponent: float = Field(
        0.0,
        ge=0.0,
        le=10.0,
        description="n of the strength's stretch "
        "dependence E_b = breakdown_field * lam_n^-n (lam_n: thickness stretch)",
    )

    @model_validator(mode="after")
    def _model_parameters(self):
        if self.model == "gent" and self.J_lim is None:
            raise ValueError("model = 'gent' needs J_lim (the chain limit of I1 - 3, about 90-120 for VHB)")
        if self.model != "gent" and self.J_lim is not None:
            raise ValueError(f"J_lim belongs to model = 'gent', not {self.model!r}")
        if self.model == "mooney_rivlin":
            if self.C01 is None:
                raise ValueError("model = 'mooney_rivlin' needs C01 (Pa); C10 = mu/2 - C01")
            if not self.C01 < 0.5 * self.mu:
                raise ValueError(
                    f"C01 = {self.C01:.6g} Pa must stay below mu/2 = {0.5 * self.mu:.6g} Pa (C10 = mu/2 - C01 > 0)"
                )
        elif self.C01 is not None:
            raise ValueError(f"C01 belongs to model = 'mooney_rivlin', not {self.model!r}")
        if (self.eps_r_stretched is None) != (self.eps_r_decay is None):
            key = "eps_r_decay" if self.eps_r_decay is None else "eps_r_stretched"
            raise keyed_error(key, "a stretch-dependent permittivity needs both eps_r_stretched and eps_r_decay")
        if self.model == "ogden":
            self._check_ogden()
        else:
            for key in ("mu_p", "alpha_p"):
                if getattr(self, key) is not None:
                    raise keyed_error(key, f"{key} belongs to model = 'ogden', not {self.model!r}")
        return self

    def _check_ogden(self) -> None:
        """The Ogden terms: as many moduli as exponents, each ``mu_p alpha_p > 0`` (so the
        consistency condition ``sum mu_p alpha_p = 2 mu > 0`` holds with a positive ``mu``),
        ``mu`` derived from them or, when given, equal to ``1/2 sum mu_p alpha_p``."""
        for key in ("mu_p", "alpha_p"):
            if getattr(self, key) is None:
                raise keyed_error(
                    key, f"model = 'ogden' needs {key} (one to three terms, e.g. mu_p = [...], alpha_p = [...])"
                )
        if len(self.mu_p) != len(self.alpha_p):
            raise keyed_error(
                "alpha_p", f"{len(self.alpha_p)} exponents alpha_p for {len(self.mu_p)} moduli mu_p: give one per term"
            )
        for i, (m, a) in enumerate(zip(self.mu_p, self.alpha_p)):
            if a == 0.0 or abs(a) > 30.0:
                raise keyed_error("alpha_p", f"alpha_p[{i}] = {a!r} must be nonzero with |alpha_p| <= 30")
            if not m * a > 0.0:
                raise keyed_error(
                    "mu_p",
                    f"term {i}: mu_p alpha_p = {m:.6g} Pa x {a:.6g} must be positive (the Ogden solid is stable "
                    "in every term only then; the moduli and exponents share their signs)",
                )
        mu = 0.5 * sum(m * a for m, a in zip(self.mu_p, self.alpha_p))
        if "mu" in self.model_fields_set:
            if abs(self.mu - mu) > 1e-9 * mu:
                raise keyed_error(
                    "mu",
                    f"mu = {self.mu:.9g} Pa is not 1/2 sum mu_p alpha_p = {mu:.9g} Pa (the Ogden consistency "
                    "condition); leave mu out to derive it",
                )
        else:
            object.__setattr__(self, "mu", mu)  # derived: the initial shear modulus of the terms

    def solid(self):
        """The hyperelastic solid (moduli in Pa)."""
        from ..materials import Gent, MooneyRivlin, NeoHookean, Ogden

        if self.model == "ogden":
            return Ogden(tuple(self.mu_p), tuple(self.alpha_p), self.K)
        if self.model == "gent":
            return Gent(self.mu, self.J_lim, self.K)
        if self.model == "mooney_rivlin":
            return MooneyRivlin(0.5 * self.mu - self.C01, self.C01, self.K)
        return NeoHookean(self.mu, self.K)

    def dielectric(self):
        """The dielectric: ideal, or with the stretch-dependent permittivity when
        ``eps_r_stretched`` is set (docs/formulation.md §3.13)."""
        from ..materials import IdealDielectric, StretchDependentDielectric

        if self.eps_r_stretched is not None:
            return StretchDependentDielectric(
                self.eps_r,
                self.breakdown_field,
                self.breakdown_exponent,
                eps_r_stretched=self.eps_r_stretched,
                decay=self.eps_r_decay,
            )
        return IdealDielectric(self.eps_r, self.breakdown_field, self.breakdown_exponent)

    def material(self, name: str = "elastomer") -> Material:
        """The :class:`~deafem.materials.Material` this block describes."""
        diel = self.dielectric()
        if self.model == "neo_hookean":
            return dataclasses.replace(elastomer(self.mu, K=self.K, eps_r=self.eps_r, name=name), dielectric=diel)
        return Material(self.solid(), diel, name)

    @property
    def K(self) -> float:
        """Bulk modulus (Pa)."""
        return math.inf if self.incompressible else self.bulk_ratio * self.mu


class MaxwellBranchConfig(StrictModel):
    """One spring-dashpot branch of a viscoelastic elastomer: neo-Hookean spring ``mu`` and
    relaxation time ``tau = eta / mu`` (docs/formulation.md §3.9)."""

    mu: Pressure = Field(gt=0, description="shear modulus of the branch spring (Pa)")
    tau: Time = Field(gt=0, description="relaxation time of the branch (s)")


class ViscoelasticElastomerConfig(ElastomerConfig):
    """Viscoelastic dielectric elastomer: the hyperelastic solid of ``model`` (``mu`` its
    equilibrium, relaxed shear modulus, ``bulk_ratio`` = K / mu) in parallel with the Maxwell
    ``branches``; instantaneous shear modulus ``mu + sum mu_k`` (docs/formulation.md §3.9)."""

    branches: list[MaxwellBranchConfig] = Field(
        min_length=1,
        max_length=20,
        description=("Maxwell branches [{mu = ..., tau = ...}, ...]: spring modulus (Pa) and relaxation time (s)"),
    )

    def material(self, name: str = "elastomer") -> Material:
        """The viscoelastic :class:`~deafem.materials.Material` this block describes."""
        from ..materials import MaxwellBranch, ViscoelasticSolid

        base = super().material(name)
        brs = tuple(MaxwellBranch(float(b.mu), float(b.tau)) for b in self.branches)
        return Material(ViscoelasticSolid(base.solid, brs), base.dielectric, name)

    @property
    def mu_instantaneous(self) -> float:
        """Instantaneous shear modulus ``mu + sum mu_k`` (Pa)."""
        return self.mu + sum(b.mu for b in self.branches)


class TapeConfig(StrictModel):
    """Stiff elastic tape (stiffener) from small-strain constants."""

    E: Pressure = Field(2.0e9, gt=0, description="Young's modulus (Pa)")
    nu: float = Field(0.35, gt=-1.0, lt=0.5, description="Poisson's ratio")

    def material(self, name: str = "tape") -> Material:
        return tape(self.E, self.nu, name=name)


class StabilizationConfig(StrictModel):
    """Viscous stabilization (ABAQUS-style): damping factor set from the
    dissipated energy ``fraction`` of the first step, or given as ``factor`` (Pa);
    a warning when the dissipated energy exceeds ``warn_fraction`` of the strain energy."""

    fraction: float = Field(2e-4, gt=0, lt=1)
    factor: Pressure | None = None
    warn_fraction: float = Field(0.05, gt=0, le=1)


class SolverConfig(StrictModel):
    """Nonlinear and linear solver settings of an FE study."""

    element: Literal["hex20", "hex27", "hex8"] = "hex20"
    formulation: Literal["hybrid", "displacement"] = "hybrid"
    linear_solver: Literal["auto", "pardiso", "scipy"] = "auto"
    method: Literal["auto", "load", "arclength"] = "auto"
    rtol: float = Field(1e-9, gt=0, lt=1, description="Newton: |r| <= rtol |r_0| per step")
    max_iterations: int = Field(25, ge=1, le=500)
    adaptive: bool = True
    min_step: float = Field(1e-6, gt=0, description="smallest load-factor step")
    max_step: float = Field(0.25, gt=0, le=1)
    predictor: Literal["tangent", "secant", "none"] = "tangent"
    continue_after_limit: int = Field(6, ge=0, le=1000, description="steps taken past a limit point")
    max_steps: int = Field(400, ge=1)
    bifurcation: Literal["switch", "primary", "stop"] = "switch"
    imperfection: Length | None = Field(None, gt=0, description="branch-switching perturbation amplitude (m)")
    exact_stability: bool = Field(
        True,
        description="factorize every converged state's own tangent for its stability verdict and polish the state "
        "by one Newton correction with it (false: the last Newton iterate's factorization, one fewer per step)",
    )
    stabilization: StabilizationConfig | None = None
    kernel: Literal["numba", "numpy"] = Field(
        "numba", description="element kernel of neo-Hookean regions: compiled (numba) or NumPy"
    )


class OutputConfig(StrictModel):
    """What a run writes besides data.csv and summary.json."""

    vtu: bool = True
    vtu_every: int = Field(1, ge=1, description="write every n-th converged state")
    plots: bool = True


def incompressible_problem(elastomer: ElastomerConfig, solver: SolverConfig) -> str | None:
    """Why an elastomer and a solver block do not go together (None when they do):
    ``incompressible = true`` (K = inf) has no displacement-only formulation."""
    if elastomer.incompressible and solver.formulation != "hybrid":
        return (
            "incompressible = true (K = inf) needs solver.formulation = 'hybrid' (the pressure carries the "
            "constraint); with 'displacement' set a finite bulk_ratio instead"
        )
    return None


class FieldRamp(StrictModel):
    """Nominal field ramp from 0 to ``to`` (V/m; "22.4 kV/mm" accepted) in
    ``steps`` equal field increments (output checkpoints; the solver may cut
    or, past a limit point, leave them)."""

    to: ElectricField = Field(gt=0)
    steps: int = Field(10, ge=1, le=10000)

    @model_validator(mode="after")
    def _check(self):
        if self.to > 1e9:
            raise ValueError(f"field {self.to:.3g} V/m is beyond any dielectric strength; did you mean kV/mm?")
        return self
