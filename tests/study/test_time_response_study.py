"""Study kind ``time_response``: a damped step response of a coarse strip settles on the
static FE run at the same field; field histories from the config and from a CSV."""

import csv
import json

import numpy as np
import pytest

from deafem.errors import ConfigError
from deafem.measure.curvature import plate_centreline_measures
from deafem.plate import ramp_field
from deafem.study import run_study
from deafem.study.plate_config import plate_setup, study_plate
from deafem.study.runner import load_study

E1 = 5e6


def strip(**over):
    cfg = {
        "kind": "time_response",
        "name": "strip_step",
        "field": {"shape": "step", "amplitude": "5 kV/mm"},
        "time": {"end": "0.6 s", "step": "0.012 s", "rho_inf": 0.5},
        "density": {"elastomer": "960 kg/m^3", "tape": "1400 kg/m^3"},
        # mass-proportional: zeta 0.47 at the first mode (6.98 Hz); a stiffness-proportional
        # beta K_0 creeps (docs/dynamics.md §9: the initial tangent's bulk penalty acts as a bulk
        # viscosity on the motions that are isochoric in the deformed state)
        "damping": {"alpha": 41.5, "beta": 0.0},
        "plate": {
            "geometry": {
                "length": "25 mm",
                "width": "1 mm",
                "active_length": "25 mm",
                "active_width": "1 mm",
                "cells": 3,
                "element_size_x": "2.5 mm",
                "element_size_y": "1 mm",
                "edge_element_size": None,
                "stiffeners": {"kind": "full"},
                "model": "full",
            }
        },
        "supports": {"lateral": "rollers"},
        "output_plots": False,
    }
    cfg.update(over)
    return cfg


def rows(out):
    with (out / "data.csv").open() as fh:
        r = list(csv.DictReader(fh))
    return {k: np.array([float(x[k]) for x in r]) for k in r[0]}


@pytest.mark.slow
def test_step_response_settles_on_the_static_run(tmp_path, verification):
    out = run_study(strip(), tmp_path / "step", progress=False)
    s = json.loads((out / "summary.json").read_text())
    d = rows(out)
    assert s["stop_reason"] == "reached the end time" and d["time_s"][-1] == pytest.approx(0.6)
    assert d["field_V_per_m"][0] == 0.0 and d["field_V_per_m"][1] == E1 and d["tip_deflection_m"][0] == 0.0
    cfg = load_study(strip())[0]
    plate, setup = study_plate(cfg), plate_setup(cfg)
    problem = setup.problem(plate)
    state, _ = ramp_field(problem, setup.solver(problem), E1, None, 4, setup.continuation)
    u = problem.space.vertex_displacement(problem.displacement(state.x, state.loads))
    static = plate_centreline_measures(plate, u).tip_u_z
    err = verification(
        "3-cell plane-strain strip, 2.5 mm elements, 5 kV/mm step, alpha 41.5 1/s (zeta_1 0.47), rho_inf 0.5",
        "tip deflection after 0.6 s (4.2 periods) vs static FE run",
        d["tip_deflection_m"][-1],
        static,
        tolerance=1e-4,
        unit="m",
        doc="dynamics.md §9",
    )
    assert err < 1e-4
    assert static > 0 and d["tip_deflection_m"].max() > static  # a damped step overshoots (zeta 0.5 < 1)


def test_csv_history_and_checks(tmp_path):
    f = tmp_path / "field.csv"
    f.write_text("time_s,field_V_per_m\n0,0\n0.05,2e6\n1,2e6\n")
    cfg = strip(field=None, field_csv=str(f), time={"end": "0.06 s", "step": "0.012 s"})
    d = rows(run_study(cfg, tmp_path / "csv", progress=False))
    assert d["field_V_per_m"][:3] == pytest.approx([0.0, 0.48e6, 0.96e6])
    assert d["tip_deflection_m"][-1] > 0
    with pytest.raises(ConfigError, match="one field history"):
        load_study(strip(field_csv=str(f)))
    (tmp_path / "bad.csv").write_text("t,E\n0,1\n")
    with pytest.raises(ConfigError, match="time_s"):
        load_study(strip(field=None, field_csv=str(tmp_path / "bad.csv")))


def test_default_damping_is_mass_proportional():
    """The kind's default damping has no stiffness term (it would creep, docs/dynamics.md §9)."""
    from deafem.study.frequency_response import DampingConfig
    from deafem.study.time_response import Config

    d = Config.model_fields["damping"].default_factory()
    assert d.proportional == "mass" and d.ratio == 0.05
    with pytest.raises(ValueError, match="proportional"):
        DampingConfig(alpha=1.0, proportional="mass")


def test_adaptive_steps_land_on_the_ramp_and_meet_the_checks(tmp_path):
    time = {"end": "0.04 s", "step": "1 ms", "rho_inf": 0.8, "adaptive": True, "error_tolerance": "20 um"}
    field = {"shape": "ramp", "amplitude": "5 kV/mm", "start": "0.01 s", "rise_time": "10 ms"}
    out = run_study(strip(field=field, time=time), tmp_path / "adaptive", progress=False)
    s = json.loads((out / "summary.json").read_text())
    d = rows(out)
    assert s["stop_reason"] == "reached the end time" and d["time_s"][-1] == 0.04
    assert 0.01 in list(d["time_s"]) and 0.02 in list(d["time_s"]) and s["adaptive"]["breakpoints_s"] == [0.01, 0.02]
    i = list(d["time_s"]).index(0.01)
    assert d["field_V_per_m"][i] == 0.0 and d["tip_deflection_m"][i] == 0.0  # at rest until the onset
    steps = d["step_s"][1:]
    assert steps[:i].max() > 3 * steps[i:].min()  # long at rest, shorter once it moves
    assert np.all(d["error_estimate_m"][1:] <= 20e-6 * steps / 0.04 * (1 + 1e-9))
    assert d["tip_deflection_m"][-1] > 0 and not s["viscoelastic"]
    for bad in ({"adaptive": False, "error_tolerance": "1 um"}, {"adaptive": True}):
        with pytest.raises(ConfigError):
            load_study(strip(time={"end": "0.06 s", "step": "1 ms", **bad}))


def test_viscoelastic_elastomer_relaxes_under_a_held_field(tmp_path):
    """Instantaneous modulus 60 kPa relaxing to 30 kPa with tau = 2 ms: after 0.03 s the
    viscoelastic strip bends further than the elastic one of the instantaneous modulus."""
    time = {"end": "0.03 s", "step": "1 ms", "rho_inf": 0.8, "adaptive": True, "error_tolerance": "50 um"}
    field = {"shape": "ramp", "amplitude": "5 kV/mm", "rise_time": "10 ms"}
    elastomer = {"mu": "30 kPa", "branches": [{"mu": "30 kPa", "tau": "2 ms"}]}
    tips = {}
    for name, el in (("viscous", elastomer), ("instant", {"mu": "60 kPa"})):
        out = run_study(strip(field=field, time=time, materials={"elastomer": el}), tmp_path / name, progress=False)
        s = json.loads((out / "summary.json").read_text())
        assert s["stop_reason"] == "reached the end time" and s["viscoelastic"] == (name == "viscous")
        tips[name] = rows(out)["tip_deflection_m"][-1]
    assert tips["viscous"] > 1.02 * tips["instant"] > 0  # measured 1.036 (the tape carries most of the bending)
