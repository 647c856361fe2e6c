"""``curvature_vs_field`` with ``[electrostatics] model = "solved"`` (docs/protocols.md §7.12): a small
one-cell plate with a border and one strip runs both models at the same fields; the solved curvature
is close to the imposed one (same mesh), the electrode charge exceeds the parallel-plate charge of
the electrode area (fringing), and options the solved model does not take are refused."""

import csv
import json

import pytest

from deafem.errors import ConfigError
from deafem.materials import elastomer
from deafem.study import run_study
from deafem.study.runner import load_study

EPS = elastomer().dielectric.eps
SMALL = {
    "kind": "curvature_vs_field",
    "plate": {
        "geometry": {
            "length": "6 mm", "width": "6 mm", "active_length": "4 mm", "active_width": "4 mm", "cells": 1,
            "layers": "resolved", "active_elements": 1, "element_size": "1 mm", "edge_element_size": None,
            "stiffeners": {"kind": "strips", "count": 1, "width": "2 mm"},
        }
    },
    "field": {"to": "12 kV/mm", "steps": 2},
    "electrostatics": {"model": "solved"},
    "output": {"vtu": False, "surface": "none", "plots": False},
}  # fmt: skip


def _run(cfg, folder):
    out = run_study(cfg, folder, progress=False)
    with open(out / "data.csv") as fh:
        return json.loads((out / "summary.json").read_text()), list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """The small plate's solved run next to its imposed one (summary, rows)."""
    return _run(SMALL, tmp_path_factory.mktemp("small") / "solved")


def test_small_plate_solved_next_to_imposed(small_run):
    summary, rows = small_run
    assert summary["stop_reason"] == "target reached" and len(rows) == 2
    assert summary["dofs"]["potential_unknowns"] > 0
    for r in rows:
        k, ki = float(r["curvature_per_m"]), float(r["curvature_imposed_per_m"])
        assert k > 0 and ki > 0
        # the same plate and mesh: the fringing field actuates the border too (the 1 mm border is a
        # quarter of the electrode width here: measured +10.9 % and +10.2 %)
        assert abs(float(r["curvature_difference_rel"]) - (k - ki) / ki) <= 1e-12
        assert 0.0 < k - ki <= 0.2 * ki, (k, ki)
        assert 0.0 < float(r["charge_excess_fraction"]) < 0.5  # fringing adds charge (measured 0.14, 0.15)
        assert int(r["unstable_directions"]) in (0, -1)
    assert float(rows[1]["curvature_per_m"]) > float(rows[0]["curvature_per_m"])


@pytest.mark.parametrize(
    "extra, what",
    [({"second_state": {}}, "second_state"), ({"prestretch": {"stretch": 1.2}}, "prestretch"),
     ({"plate": {"tie": "surface"}}, "surface-tied")],
)  # fmt: skip
def test_solved_model_refuses_what_it_does_not_take(extra, what):
    cfg = {**SMALL, **extra}
    if "plate" in extra:
        cfg["plate"] = {**SMALL["plate"], **extra["plate"]}
    with pytest.raises(ConfigError, match=what):
        load_study(cfg)


def test_default_is_the_imposed_model():
    assert load_study({k: v for k, v in SMALL.items() if k != "electrostatics"})[0].electrostatics.model == "imposed"


def test_charge_control_of_the_small_plate(tmp_path):
    """The driven electrode holding the parallel-plate charge of the ramp's fields: the electrode
    charge is the load, the voltage an outcome below V = E g (fringing and thinning add capacitance)."""
    cfg = {**SMALL, "electrostatics": {"model": "solved", "control": "charge", "compare_imposed": False}}
    out = run_study(cfg, tmp_path / "charge", progress=False)
    with open(out / "data.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert json.loads((out / "summary.json").read_text())["control"] == "charge"
    gap = 100e-6
    for r in rows:
        E_ramp = float(r["charge_ramp_field_V_per_m"])
        assert float(r["voltage_V"]) == pytest.approx(float(r["field_V_per_m"]) * gap, rel=1e-12)
        # the charge is the load: n eps A E_ramp (one cell, the half model's 4 x 2 mm of electrode)
        assert float(r["charge_C"]) == pytest.approx(EPS * 4e-3 * 2e-3 * E_ramp, rel=1e-8)
        assert float(r["voltage_V"]) < E_ramp * gap
        assert float(r["curvature_per_m"]) > 0
    with pytest.raises(ConfigError, match="needs model"):
        load_study({**SMALL, "electrostatics": {"control": "charge"}})


def test_neighbouring_electrodes_at_different_voltages_interact(tmp_path):
    """Two electrodes side by side (0.4 mm apart across y) on the one-cell plate, one driven to
    12 kV/mm, the other held at 0 V: the field between their driven planes induces a negative
    charge on the idle one, and the driven one carries more than alone would across its own area."""
    geo = {**SMALL["plate"]["geometry"], "model": "full"}
    cfg = {
        **SMALL,
        "plate": {"geometry": geo},
        "field": None,
        "electrodes": [
            {"name": "a", "x": ["1 mm", "5 mm"], "y": ["1 mm", "2.8 mm"]},
            {"name": "b", "x": ["1 mm", "5 mm"], "y": ["3.2 mm", "5 mm"]},
        ],
        "load_path": [{"fields": {"a": "12 kV/mm"}, "steps": 2}],
        "electrostatics": {"model": "solved", "compare_imposed": False},
    }
    cfg = {k: v for k, v in cfg.items() if v is not None}
    out = run_study(cfg, tmp_path / "segmented", progress=False)
    with open(out / "data.csv") as fh:
        rows = list(csv.DictReader(fh))
    last = rows[-1]
    assert float(last["field_a_V_per_m"]) == pytest.approx(12e6, rel=1e-12)
    assert float(last["field_b_V_per_m"]) == 0.0
    qa, qb = float(last["charge_a_C"]), float(last["charge_b_C"])
    assert qa > EPS * 4e-3 * 1.8e-3 * 12e6  # fringing past its edges (measured 1.21 times)
    assert -0.2 * qa < qb < 0.0  # induced on the idle neighbour (measured -0.7 % of qa)
    assert float(last["curvature_per_m"]) > 0


def test_fringing_share_of_the_curvature_difference(small_run, tmp_path):
    """The electrode to the plate edge (no passive border, the same plate and mesh): the solved and
    imposed curvatures then agree to 0.1 % (what is left is the non-uniform field across the bent tapes
    and the covers), so on this plate the solved model's excess is the fringing into the border."""
    geo = {**SMALL["plate"]["geometry"], "active_length": "6 mm", "active_width": "6 mm"}
    _, rows_edge = _run({**SMALL, "plate": {"geometry": geo}}, tmp_path / "edge")
    _, rows = small_run
    assert len(rows_edge) == len(rows) == 2
    for r, e in zip(rows, rows_edge):
        assert float(e["field_V_per_m"]) == float(r["field_V_per_m"])
        d_border, d_edge = float(r["curvature_difference_rel"]), float(e["curvature_difference_rel"])
        assert d_border > 0.05  # measured +10.9 % and +10.2 %
        assert abs(d_edge) < 0.01  # measured -0.002 % and +0.09 %
        assert (d_border - d_edge) / d_border > 0.9  # the fringing share (measured 1.000 and 0.991)
        # no border: the charge over the parallel-plate charge is the stretch of the capacitor alone
        # (measured 0.7 % and 2.9 %), a fraction of the bordered plate's (14 % and 15 %)
        assert 0.0 < float(e["charge_excess_fraction"]) < 0.25 * float(r["charge_excess_fraction"])
