"""Study kind ``layout_optimisation``: the stiffener layout (strip count, total
width, pitch) that maximises a force-stroke objective at one field.

The study is a ``force_stroke`` study (plate, materials, solver, stroke
schedule, one entry in ``fields``) plus an ``[optimise]`` table::

    [optimise]
    objective = "work"            # blocking_force | free_stroke | work (F_b x s_free)
    count = [1, 3]
    width = ["2 mm", "4 mm"]      # total strip width (stiffeners.width)
    pitch = ["3 mm", "7 mm"]      # centre-to-centre
    grid = 3
    refine_evaluations = 8

Each layout is a complete ``force_stroke`` run folder in the evaluation cache
(``<out>.evaluations/`` next to the run folder, or ``optimise.cache``): a run
that dies loses nothing, and a rerun reuses every finished evaluation. The
search itself is :func:`deafem.optimise.search_layouts`. Outputs: data.csv
(one row per visited layout, SI units in the column names), summary.json
(best layout and objective, best per count, the search's stages), plots of the
objective over (width, pitch) per count. Units: m, V/m, N, J.
"""

from __future__ import annotations

import json
import logging
import re
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..config.base import Length, StrictModel, keyed_error
from ..errors import MeshError
from ..mesh.stiffeners import StiffenerLayout, strip_layout
from ..optimise import Candidate, search_layouts
from . import force_stroke

log = logging.getLogger(__name__)

OBJECTIVES = {
    "blocking_force": ("blocking force", "N"),
    "free_stroke": ("free stroke", "m"),
    "work": ("work capacity F_b x s_free", "J"),
}


class OptimiseSpec(StrictModel):
    """Bounds and budget of the layout search (lengths in m or with units)."""

    objective: Literal["blocking_force", "free_stroke", "work"] = "work"
    count: tuple[int, int] = (1, 3)
    width: tuple[Length, Length] = (2.0e-3, 4.0e-3)
    pitch: tuple[Length, Length] = (3.0e-3, 7.0e-3)
    grid: int = Field(3, ge=1, le=9)
    refine_evaluations: int = Field(8, ge=0, le=500)
    cache: str | None = None

    @model_validator(mode="after")
    def _bounds(self):
        if not 1 <= self.count[0] <= self.count[1]:
            raise ValueError(f"optimise.count = {list(self.count)}: need 1 <= low <= high")
        for name in ("width", "pitch"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f"optimise.{name} = [{lo:g}, {hi:g}] m: need 0 < low <= high")
        if self.cache is not None and Path(self.cache).exists() and not Path(self.cache).is_dir():
            raise keyed_error(
                "cache", f"{self.cache!r} exists and is not a folder; the evaluation cache is a folder of run folders"
            )
        return self


class Config(force_stroke.Config):
    """A ``layout_optimisation`` study: a force-stroke study at one field plus ``optimise``."""

    kind: Literal["layout_optimisation"]
    optimise: OptimiseSpec = Field(default_factory=OptimiseSpec)

    @model_validator(mode="after")
    def _one_field(self):
        if len(self.fields) != 1:
            raise ValueError(f"fields: the optimisation runs at one field, got {len(self.fields)}")
        if self.plate.mesh_file is not None:
            raise ValueError("plate.mesh_file: the optimisation meshes every layout from [plate.geometry]")
        return self


def objective_value(summary: dict, objective: str) -> tuple[float | None, dict]:
    """Objective of one force-stroke summary (N, m or J) and its ingredients."""
    f = summary["fields"][0]
    Fb, s = f.get("blocking_force_N"), f.get("free_stroke_m")
    extra = {"blocking_force_N": Fb, "free_stroke_m": s, "stop_reason": f.get("stop_reason")}
    value = {"blocking_force": Fb, "free_stroke": s, "work": None if Fb is None or s is None else Fb * s}[objective]
    if value is None:
        extra["reason"] = f"force-stroke run gave no {objective}: {f.get('stop_reason')}"
    return (None if value is None else float(value)), extra


def _layout_dict(cfg: Config, c: Candidate) -> dict:
    """The stiffeners table of layout ``c`` on the study's geometry."""
    st = cfg.plate.geometry.stiffeners.model_dump(exclude_none=True)
    st.update(kind="strips", count=c.count, width=c.width)
    st.pop("positions", None)
    st.pop("pitch", None)
    if c.pitch is not None:
        st["pitch"] = c.pitch
    return st


def evaluation_study(cfg: Config, c: Candidate) -> dict:
    """The ``force_stroke`` study (dict, SI) that evaluates layout ``c``."""
    d = cfg.model_dump(exclude={"optimise"})  # not exclude_none: an explicit None edge_element_size is no default
    d["kind"] = "force_stroke"
    d["name"] = re.sub(r"[^A-Za-z0-9._+-]+", "_", f"{cfg.name or 'layout_optimisation'}-{c.label()}")[:128]
    d["plate"]["geometry"]["stiffeners"] = _layout_dict(cfg, c)
    d["output"] = {**d.get("output", {}), "vtu": False, "plots": False}
    return d


def feasibility(cfg: Config):
    """``feasible(candidate) -> None | reason`` on the study's plate."""
    g = cfg.plate.geometry

    def check(c: Candidate) -> str | None:
        try:
            strip_layout(StiffenerLayout(**_layout_dict(cfg, c)), g.length, g.width)
        except (MeshError, ValueError) as exc:
            return str(exc)
        return None

    return check


def _cache_folder(cfg: Config, folder) -> Path:
    if cfg.optimise.cache is not None:
        return Path(cfg.optimise.cache)
    return folder.final.with_name(folder.final.name + ".evaluations")


def run(cfg: Config, folder, *, progress: bool = True) -> dict:
    """Search the layouts (see the module docstring); return the summary."""
    from tqdm import tqdm

    from .runner import config_hash, load_study, run_study

    opt = cfg.optimise
    cache = _cache_folder(cfg, folder)
    cache.mkdir(parents=True, exist_ok=True)
    n_grid = sum(opt.grid if n == 1 else opt.grid**2 for n in range(opt.count[0], opt.count[1] + 1))
    bar = tqdm(
        total=n_grid + opt.refine_evaluations,
        desc=f"{cfg.name or 'layout_optimisation'} layouts",
        unit="layout",
        disable=not progress,
        dynamic_ncols=True,
    )
    counts = {"computed": 0, "reused": 0}

    def evaluate(c: Candidate):
        study = evaluation_study(cfg, c)
        scfg, _ = load_study(study)
        out = cache / config_hash(scfg)[:12]
        if (out / "summary.json").is_file():
            counts["reused"] += 1
        else:
            try:
                run_study(study, out, overwrite=True, progress=False, require_result=False)
                counts["computed"] += 1
            except Exception as exc:  # a failed plate is a data point, not the end of the search
                log.warning("layout %s failed: %s", c.label(), exc)
                return None, {"reason": f"run failed: {exc}", "folder": str(out)}
        summary = json.loads((out / "summary.json").read_text())
        value, extra = objective_value(summary, opt.objective)
        extra["folder"] = str(out)
        return value, extra

    def on_evaluation(ev):
        bar.update(1)
        v = "-" if ev.value is None else f"{ev.value:.4g}"
        bar.set_postfix_str(f"{ev.candidate.label()}: {v}")

    res = search_layouts(
        evaluate,
        opt.count,
        opt.width,
        opt.pitch,
        grid=opt.grid,
        refine_evaluations=opt.refine_evaluations,
        feasible=feasibility(cfg),
        on_evaluation=on_evaluation,
    )
    bar.close()
    name, unit = OBJECTIVES[opt.objective]
    rows = {
        k: []
        for k in (
            "evaluation",
            "stage",
            "count",
            "width_m",
            "strip_width_m",
            "pitch_m",
            "blocking_force_N",
            "free_stroke_m",
            "work_J",
            "objective",
            "feasible",
        )
    }
    for i, ev in enumerate(res["evaluations"]):
        c, x = ev.candidate, ev.extra
        Fb, s = x.get("blocking_force_N"), x.get("free_stroke_m")
        rows["evaluation"].append(i)
        rows["stage"].append(ev.stage)
        rows["count"].append(c.count)
        rows["width_m"].append(c.width)
        rows["strip_width_m"].append(c.width / c.count)
        rows["pitch_m"].append(np.nan if c.pitch is None else c.pitch)
        rows["blocking_force_N"].append(np.nan if Fb is None else Fb)
        rows["free_stroke_m"].append(np.nan if s is None else s)
        rows["work_J"].append(np.nan if Fb is None or s is None else Fb * s)
        rows["objective"].append(np.nan if ev.value is None else ev.value)
        rows["feasible"].append(int(not ev.reason.startswith("infeasible")))
    folder.write_table("data.csv", rows)

    def describe(ev):
        if ev is None:
            return None
        c = ev.candidate
        return {
            "count": c.count,
            "width_m": c.width,
            "strip_width_m": c.width / c.count,
            "pitch_m": c.pitch,
            "label": c.label(),
            "objective": ev.value,
            "stage": ev.stage,
            "blocking_force_N": ev.extra.get("blocking_force_N"),
            "free_stroke_m": ev.extra.get("free_stroke_m"),
            "folder": ev.extra.get("folder"),
        }

    best = res["best"]
    valued = [e.value for e in res["evaluations"] if e.value is not None]
    if cfg.output.plots and valued:
        _plot(folder, rows, opt, name, unit, best)
    return {
        "stop_reason": ("best layout found: " + best.candidate.label()) if best else res["refine_message"],
        "units": {"objective": unit, "lengths": "m", "force": "N", "field": "V/m"},
        "objective": {"name": opt.objective, "meaning": name, "unit": unit},
        "field_V_per_m": cfg.fields[0],
        "best": describe(best),
        "best_per_count": {str(k): describe(v) for k, v in res["best_per_count"].items()},
        "best_over_worst_feasible": (max(valued) / min(valued)) if valued and min(valued) > 0 else None,
        "refined_count": res["refined_count"],
        "refine_message": res["refine_message"],
        "evaluations": {
            "visited": len(res["evaluations"]),
            "valued": len(valued),
            "infeasible": sum(e.reason.startswith("infeasible") for e in res["evaluations"]),
            **counts,
            "cache": str(cache),
        },
    }


def _plot(folder, rows, opt, name, unit, best) -> None:
    from ..plotting import save, subplots

    count = np.array(rows["count"])
    obj = np.array(rows["objective"], dtype=float)
    ns = sorted(set(count.tolist()))
    fig, axes = subplots(1, len(ns), figsize=(4.2 * len(ns), 3.8), squeeze=False)
    vmin, vmax = np.nanmin(obj), np.nanmax(obj)
    for ax, n in zip(axes[0], ns):
        m = count == n
        w = np.array(rows["width_m"])[m] * 1e3
        p = np.array(rows["pitch_m"], dtype=float)[m] * 1e3
        o = obj[m]
        y = np.zeros_like(w) if n == 1 else p
        ok = np.isfinite(o)
        sc = ax.scatter(w[ok], y[ok], c=o[ok], vmin=vmin, vmax=vmax, cmap="viridis", s=60, edgecolors="k")
        ax.scatter(w[~ok], y[~ok], marker="x", c="r", label="infeasible / failed")
        if best is not None and best.candidate.count == n:
            ax.scatter(
                [best.candidate.width * 1e3],
                [0 if n == 1 else best.candidate.pitch * 1e3],
                s=250,
                facecolors="none",
                edgecolors="r",
                linewidths=2,
                label="best",
            )
        ax.set_xlabel("total strip width (mm)")
        ax.set_ylabel("pitch (mm)" if n > 1 else "(one strip: no pitch)")
        ax.set_title(f"{n} strip(s)")
        ax.grid(alpha=0.3)
        if np.any(~ok) or (best is not None and best.candidate.count == n):
            ax.legend(fontsize=7)
    fig.colorbar(sc, ax=axes[0].tolist(), label=f"{name} ({unit})")
    save(fig, folder.plots / "objective_map.png", dpi=130, tight=False)
