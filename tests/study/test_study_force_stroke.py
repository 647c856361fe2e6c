"""Force-stroke protocol: blocking force, free stroke found by root finding,
and the plane-strain consistency with the free tip deflection."""

import csv
import json

import pytest

from deafem.errors import ConfigError
from deafem.solve.linear import pardiso_available
from deafem.study import load_study, run_study

PS = {"plate": {"geometry": {"length": "25 mm", "width": "1 mm", "active_length": "25 mm", "active_width": "1 mm",
                             "cells": 3, "element_size_x": "0.5 mm", "element_size_y": "1 mm",
                             "edge_element_size": None, "stiffeners": {"kind": "full"}, "model": "full"}},
      "supports": {"lateral": "rollers"}}


def test_free_stroke_equals_tip_deflection_in_plane_strain(tmp_path):
    """Lateral faces on rollers: a tie of the far edge's mid-thickness line
    changes nothing, so the free stroke is the free tip deflection (1 %)."""
    curv = run_study({"kind": "curvature_vs_field", "name": "c", **PS, "field": {"to": "8 kV/mm", "steps": 2},
                      "output": {"vtu": False, "plots": False, "surface": "none"}}, tmp_path / "c", progress=False)
    tip = float(list(csv.DictReader((curv / "data.csv").open()))[-1]["tip_uz_m"])
    fs = run_study({"kind": "force_stroke", "name": "f", **PS, "fields": ["8 kV/mm"], "field_steps": 2,
                    "stroke": {"to": "2 mm", "steps": 4},
                    "output": {"vtu": False, "plots": True}}, tmp_path / "f", progress=False)
    s = json.loads((fs / "summary.json").read_text())
    r = s["fields"][0]
    assert r["blocking_force_N"] > 0
    assert abs(r["free_stroke_m"] / tip - 1) < 0.01
    rows = list(csv.DictReader((fs / "data.csv").open()))
    assert rows[0]["stage"] == "blocked" and float(rows[0]["stroke_m"]) == 0.0
    if pardiso_available():   # the stroke branch of the plane-strain strip is stable at every step (inertia)
        assert all(int(row["negative_eigenvalues"]) == 0 for row in rows)
        assert r["first_unstable_stroke_m"] is None and r["free_stroke_on_stable_branch"]
    assert (fs / "plots" / "force_stroke.png").exists()


def test_config_errors():
    with pytest.raises(ConfigError, match="fields"):
        load_study({"kind": "force_stroke", "fields": [], "stroke": {"to": "1 mm"}})
    with pytest.raises(ConfigError, match="edge_tie"):
        load_study({"kind": "force_stroke", "fields": ["8 kV/mm"], "stroke": {"to": "1 mm"}, "edge_tie": "all"})
