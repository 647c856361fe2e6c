"""Study kind layout_optimisation on a small coarse plate: every visited layout
is a real force-stroke run, the reported best is the best evaluated, the
objective is F_b x s_free of its run, infeasible layouts are not run, and a
rerun reuses the evaluation cache."""

import csv
import json

import numpy as np
import pytest

from deafem.errors import ConfigError
from deafem.study import load_study, run_study

STUDY = {
    "kind": "layout_optimisation",
    "name": "opt",
    "plate": {
        "geometry": {
            "length": "10 mm",
            "width": "8 mm",
            "active_length": "10 mm",
            "active_width": "8 mm",
            "cells": 1,
            "element_size": "2 mm",
            "edge_element_size": "2 mm",
            "model": "full",
            "stiffeners": {"kind": "strips", "width": "2 mm"},
        }
    },
    "fields": ["10 kV/mm"],
    "field_steps": 2,
    "stroke": {"to": "3 mm", "steps": 3},
    "optimise": {
        "objective": "work",
        "count": [1, 2],
        "width": ["1 mm", "3 mm"],
        "pitch": ["1 mm", "3 mm"],
        "grid": 2,
        "refine_evaluations": 2,
    },
    "output": {"vtu": False, "plots": True},
}


def test_layout_optimisation_end_to_end(tmp_path):
    out = run_study(STUDY, tmp_path / "opt", progress=False)
    s = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader((out / "data.csv").open()))
    assert len(rows) == s["evaluations"]["visited"]
    # 2 strips of 1.5 mm at 1 mm pitch overlap: reported, never run
    bad = [r for r in rows if r["feasible"] == "0"]
    assert bad and all(r["objective"] == "nan" for r in bad)
    assert any(float(r["pitch_m"]) < float(r["strip_width_m"]) for r in bad)
    values = [float(r["objective"]) for r in rows if r["objective"] != "nan"]
    assert s["best"]["objective"] == pytest.approx(max(values), rel=1e-12)
    run = json.loads((tmp_path / "opt.evaluations" / s["best"]["folder"].split("/")[-1] / "summary.json").read_text())
    f = run["fields"][0]
    assert f["blocking_force_N"] > 0 and f["free_stroke_m"] > 0
    assert s["best"]["objective"] == pytest.approx(f["blocking_force_N"] * f["free_stroke_m"], rel=1e-12)
    assert run["plate"]["strips"] and len(run["plate"]["strips"]) == s["best"]["count"]
    assert (out / "plots" / "objective_map.png").is_file()
    assert s["evaluations"]["computed"] == s["evaluations"]["valued"]
    # rerun: everything comes from the cache, same answer
    out2 = run_study(STUDY, tmp_path / "opt", overwrite=True, progress=False)
    s2 = json.loads((out2 / "summary.json").read_text())
    assert s2["evaluations"]["computed"] == 0 and s2["evaluations"]["reused"] == s["evaluations"]["valued"]
    assert s2["best"] == s["best"]
    assert np.isfinite(s["best_over_worst_feasible"]) and s["best_over_worst_feasible"] >= 1


def test_layout_optimisation_config_errors():
    with pytest.raises(ConfigError, match="one field"):
        load_study({**STUDY, "fields": ["8 kV/mm", "9 kV/mm"]})
    with pytest.raises(ConfigError, match="optimise.count"):
        load_study({**STUDY, "optimise": {"count": [3, 1]}})
    with pytest.raises(ConfigError, match="unknown key"):
        load_study({**STUDY, "optimise": {"objectiv": "work"}})


def test_evaluation_study_keeps_an_explicit_none():
    """An explicit ``edge_element_size = None`` (no refinement) reaches the evaluated
    layouts; dropped, they would silently run the default 0.4 mm refinement."""
    from deafem.optimise.layout_search import Candidate
    from deafem.study.layout_optimisation import evaluation_study

    geo = {**STUDY["plate"]["geometry"], "edge_element_size": None}
    cfg, _ = load_study({**STUDY, "plate": {"geometry": geo}})
    d = evaluation_study(cfg, Candidate(count=1, width=2e-3, pitch=None))
    assert "edge_element_size" in d["plate"]["geometry"] and d["plate"]["geometry"]["edge_element_size"] is None
    sub, _ = load_study(d)
    assert sub.plate.geometry.edge_element_size is None
    assert sub.plate.geometry.element_size == cfg.plate.geometry.element_size
