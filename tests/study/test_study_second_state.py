"""Second free state through the tied edge (deafem.plate.find_second_state)."""

import csv
import json

import pytest

from deafem.errors import ConfigError
from deafem.study import load_study, run_study

PS = {
    "plate": {
        "geometry": {
            "length": "25 mm",
            "width": "1 mm",
            "active_length": "25 mm",
            "active_width": "1 mm",
            "cells": 3,
            "element_size_x": "0.5 mm",
            "element_size_y": "1 mm",
            "edge_element_size": None,
            "stiffeners": {"kind": "full"},
            "model": "full",
        }
    },
    "supports": {"lateral": "rollers"},
}


def test_plane_strain_strip_has_one_state(tmp_path):
    """On rollers the tie changes nothing: the released protocol state is the
    field-ramp state (same tip to 1e-6), so no second state is reported."""
    out = run_study(
        {
            "kind": "curvature_vs_field",
            "name": "c",
            **PS,
            "field": {"to": "8 kV/mm", "steps": 2},
            "second_state": {"stroke_step": "0.5 mm"},
            "output": {"vtu": False, "plots": False, "surface": "none"},
        },
        tmp_path / "c",
        progress=False,
    )
    s = json.loads((out / "summary.json").read_text())["second_state"]
    assert not s["found"] and "no second state" in s["stop_reason"]
    assert s["release"]["stop_reason"] == "reached zero edge load"
    assert abs(s["tip_uz_m"] / s["primary_tip_uz_m"] - 1) < 1e-6
    assert s["tied_zero_force_stroke_m"] == pytest.approx(s["primary_tip_uz_m"], rel=1e-6)
    # both states are stable in the hybrid and in the displacement formulation
    for key in ("primary_stability", "stability"):
        assert s[key] == {"negative": 0, "physical": 0, "spurious": 0, "displacement_check_negative": 0}


def test_second_state_refuses_stabilization():
    with pytest.raises(ConfigError, match="second_state"):
        load_study(
            {
                "kind": "curvature_vs_field",
                "field": {"to": "8 kV/mm"},
                "second_state": {},
                "solver": {"stabilization": {"fraction": 2e-4}},
            }
        )


@pytest.mark.slow
def test_one_strip_plate_is_bistable(tmp_path):
    """3-cell one-strip plate (coarse) at 17.6 kV/mm: the tied edge leads to a
    second stable free state with less than half the field-ramp tip
    deflection, which exists down to a fold near 12 kV/mm (measured 2 mm / 1 mm
    mesh: tips 10.61 and 3.93 mm, fold 12.08 MV/m)."""
    geo = {
        "plate": {
            "geometry": {
                "cells": 3,
                "element_size": "2 mm",
                "edge_element_size": "1 mm",
                "stiffeners": {"kind": "strips", "count": 1, "width": "3 mm"},
            }
        }
    }
    out = run_study(
        {
            "kind": "curvature_vs_field",
            "name": "c",
            **geo,
            "field": {"to": "17.6 kV/mm", "steps": 4},
            "second_state": {},
            "output": {"vtu": True, "plots": True, "surface": "none"},
        },
        tmp_path / "c",
        progress=False,
    )
    s = json.loads((out / "summary.json").read_text())["second_state"]
    assert s["found"] and s["negative_eigenvalues"] == 0 and s["stable_to_lowest_field"]
    for key in ("primary_stability", "stability"):  # both states, classified and cross-checked
        assert s[key]["physical"] == 0 and s[key]["displacement_check_negative"] == 0, s[key]
    assert s["tip_uz_m"] < 0.5 * s["primary_tip_uz_m"]
    assert 10e6 < s["lowest_field_V_per_m"] < 14e6 and "fold" in s["stop_reason"]
    rows = list(csv.DictReader((out / "second_state.csv").open()))
    assert all(int(r["displacement_check_negative"]) == 0 for r in rows)
    assert len(rows) > 5 and min(float(r["field_V_per_m"]) for r in rows) == pytest.approx(s["lowest_field_V_per_m"])
    assert (out / "plots" / "second_state.png").exists() and list((out / "fields").glob("second_state_*.vtu"))
