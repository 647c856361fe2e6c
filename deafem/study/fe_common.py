"""Pieces every FE study kind uses: solver set-up from the config, Newton
statistics, per-step progress bar, critical modes and VTU point data."""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from ..config.fe import SolverConfig
from ..fem.problem import Problem
from ..fem.space import HexSpace
from ..solve.continuation import ContinuationOptions
from ..solve.linear import make_solver, solver_storage_is_upper
from ..solve.newton_iteration import NewtonOptions


def make_linear_solver(cfg: SolverConfig, problem: Problem):
    """Linear solver for ``problem`` (symmetric storage must match)."""
    solver = make_solver(cfg.linear_solver, saddle_point=problem.n_p > 0)
    if (solver.storage == "upper") != problem.symmetric:
        raise RuntimeError("problem storage does not match the linear solver")
    return solver


def storage_is_upper(cfg: SolverConfig) -> bool:
    """Whether the chosen linear solver takes the upper triangle (PARDISO)."""
    return solver_storage_is_upper(cfg.linear_solver)


def continuation_options(
    cfg: SolverConfig, checkpoints: list[float], *, initial_step: float | None = None, method: str | None = None
) -> ContinuationOptions:
    """Continuation controls from the solver config."""
    first = checkpoints[0] if checkpoints else cfg.max_step
    return ContinuationOptions(
        method=method or cfg.method,
        checkpoints=list(checkpoints),
        initial_step=min(initial_step or first, cfg.max_step),
        min_step=cfg.min_step,
        max_step=cfg.max_step,
        adaptive=cfg.adaptive,
        continue_after_limit=cfg.continue_after_limit,
        max_steps=cfg.max_steps,
        predictor=cfg.predictor,
        bifurcation=cfg.bifurcation,
        imperfection=cfg.imperfection,
        exact_stability=cfg.exact_stability,
        newton=NewtonOptions(rtol=cfg.rtol, max_iter=cfg.max_iterations),
    )


def write_modes(folder, space: HexSpace, problem: Problem, critical_points, describe) -> list[dict]:
    """Write every critical mode as VTU (displacement shape at the vertices,
    dimensionless, max 1) and a PNG map of its out-of-plane component over the
    top surface; return the summary entries with their file names."""
    from ..plotting import save, subplots
    from ..results.vtu import VtuSeries

    out = []
    for k, cp in enumerate(critical_points):
        full = np.zeros(problem.n)
        full[: problem.n_sys] = cp.mode
        u = problem.expand_increment(full[: problem.n_u])
        uv = space.vertex_displacement(u)
        series = VtuSeries(folder.fields, space.mesh, stem=f"mode_{k}")
        series.write(cp.lam, {"mode_shape": uv})
        cp.mode_file = f"fields/mode_{k}_0000.vtu"
        P = space.mesh.p
        top = P[2] >= P[2].max() - 1e-12
        fig, ax = subplots(figsize=(5.5, 4.0))
        tc = ax.tricontourf(P[0, top] * 1e3, P[1, top] * 1e3, uv[top, 2], levels=21, cmap="RdBu_r")
        fig.colorbar(tc, ax=ax, label="out-of-plane mode component (-)")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_aspect("equal")
        ax.set_title(f"{cp.kind} at {describe(cp.lam)}")
        save(fig, folder.plots / f"mode_{k}.png", dpi=130)
        entry = cp.as_dict(describe)
        entry["mode_png"] = f"plots/mode_{k}.png"
        out.append(entry)
    return out


def newton_statistics(records) -> dict:
    """Totals and means of the Newton iterations' phase times (s)."""
    n = sum(1 for r in records if r.factorization_s > 0)
    asm = sum(r.assembly_s for r in records)
    fac = sum(r.factorization_s for r in records)
    sol = sum(r.solve_s for r in records)
    return {
        "newton_iterations": n,
        "assembly_s": asm,
        "factorization_s": fac,
        "solve_s": sol,
        "assembly_per_iteration_s": asm / n if n else None,
        "linear_solve_per_iteration_s": (fac + sol) / n if n else None,
    }


class StepProgress:
    """A tqdm bar over the load factor (0..1) showing the current field."""

    def __init__(self, enabled: bool, desc: str):
        self.bar = tqdm(
            total=1000, desc=desc, disable=not enabled, unit="‰", leave=False, bar_format="{l_bar}{bar}| {postfix}"
        )
        self.last = 0

    def update(self, lam: float, text: str) -> None:
        v = int(round(1000 * min(max(lam, 0.0), 1.0)))
        if v > self.last:
            self.bar.update(v - self.last)
            self.last = v
        self.bar.set_postfix_str(text)

    def close(self) -> None:
        self.bar.close()


def vertex_point_data(space: HexSpace, u: np.ndarray) -> dict[str, np.ndarray]:
    """Point data at the mesh vertices: displacement (m)."""
    return {"displacement_m": space.vertex_displacement(u)}


def region_ids(space: HexSpace, regions) -> tuple[np.ndarray, dict[str, int]]:
    """Integer region id per element and the name -> id map."""
    ids = np.zeros(space.nel, dtype=np.int32)
    names = {}
    for k, r in enumerate(regions):
        ids[np.asarray(r.elements)] = k
        names[r.name] = k
    return ids, names
