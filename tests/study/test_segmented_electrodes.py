"""Segmented electrodes (docs/design-3d.md §2): two halves driven together are the
full electrode, separately driven channels superpose at small field, and bad
electrodes are config errors naming them."""

import csv

import pytest

from deafem.errors import ConfigError
from deafem.study import load_study, run_study

#: a small 1-cell plate (10 x 8 mm, 8 x 6 mm active, one 3 mm strip along x): 7260 DOFs
GEOMETRY = {
    "length": "10 mm",
    "width": "8 mm",
    "active_length": "8 mm",
    "active_width": "6 mm",
    "cells": 1,
    "element_size": "1 mm",
    "edge_element_size": None,
    "model": "full",
}
OUTPUT = {"vtu": False, "plots": False, "surface": "none"}
#: Newton to 1e-12 of the first residual: runs that differ only in round-off agree to ~1e-12
SOLVER = {"rtol": 1e-12}
HALVES = [
    {"name": "left", "x": ["1 mm", "9 mm"], "y": ["1 mm", "4 mm"]},
    {"name": "right", "x": ["1 mm", "9 mm"], "y": ["4 mm", "7 mm"]},
]
MEASURES = ["kappa_x_per_m", "kappa_y_per_m", "tip_uz_m", "free_edge_mean_uz_m", "curvature_fit_per_m"]


def cfg(**keys):
    return {
        "kind": "curvature_vs_field",
        "name": "seg",
        "plate": {"geometry": dict(GEOMETRY)},
        "output": OUTPUT,
        "solver": SOLVER,
        **keys,
    }


def rows_of(tmp_path, name, config):
    out = run_study(config, tmp_path / name, progress=False)
    with (out / "data.csv").open() as fh:
        return list(csv.DictReader(fh))


def test_two_halves_driven_together_are_the_full_electrode(tmp_path, verification):
    """The full 8 x 6 mm electrode against its halves y < W/2 and y > W/2 on two channels
    driven together by one load-path stage: y = W/2 is a grid line of every plate mesh, so
    both runs solve the same equations with the field regions split in two; they agree to
    the Newton tolerance. The default one-electrode layout is the same plate."""
    full = rows_of(
        tmp_path,
        "full",
        cfg(
            field={"to": "5 kV/mm", "steps": 1},
            electrodes=[{"name": "all", "x": ["1 mm", "9 mm"], "y": ["1 mm", "7 mm"], "channel": "field"}],
        ),
    )[-1]
    halves = rows_of(
        tmp_path,
        "halves",
        cfg(electrodes=HALVES, load_path=[{"fields": {"left": "5 kV/mm", "right": "5 kV/mm"}, "steps": 1}]),
    )[-1]
    default = rows_of(tmp_path, "default", cfg(field={"to": "5 kV/mm", "steps": 1}))[-1]
    assert float(halves["field_left_V_per_m"]) == float(halves["field_right_V_per_m"]) == 5e6
    worst = max(abs(float(halves[k]) / float(full[k]) - 1) for k in MEASURES)
    worst_default = max(abs(float(default[k]) / float(full[k]) - 1) for k in MEASURES)
    verification(
        "1-cell 10 x 8 mm plate, 5 kV/mm",
        "two half electrodes together vs the full electrode "
        "(largest relative difference of kappa_x, kappa_y, tip and mean free-edge u_z, circle-fit curvature)",
        worst,
        tolerance=1e-10,
        doc="design-3d.md §2",
    )
    assert worst < 1e-10
    assert worst_default < 1e-10
    # the twist of the symmetric layout vanishes (to the Newton tolerance)
    assert abs(float(halves["kappa_xy_per_m"])) < 1e-9 * abs(float(halves["kappa_x_per_m"]))


def _stage_ends(rows):
    """The last row of every load-path stage."""
    ends = {}
    for r in rows:
        ends[int(r["stage"])] = r
    return [ends[k] for k in sorted(ends)]


def test_separate_channels_superpose_at_small_field(tmp_path, verification):
    """Left alone, right alone and both, each to E/2 then E (two load-path stages):
    the response is linear in the channel values s = E^2 up to O(s^2), so the
    superposition defect |r_both - r_left - r_right| / |r_both| is O(E^2): it falls
    fourfold from E to E/2 (and stays small)."""
    E = 4e6

    def path(*channels):
        return [{"fields": {c: E / 2 for c in channels}, "steps": 1}, {"fields": {c: E for c in channels}, "steps": 1}]

    runs = {
        name: _stage_ends(rows_of(tmp_path, name, cfg(electrodes=HALVES, load_path=path(*ch))))
        for name, ch in (("left", ("left",)), ("right", ("right",)), ("both", ("left", "right")))
    }
    defects = []
    for k in (0, 1):
        d = max(
            abs(float(runs["both"][k][m]) - float(runs["left"][k][m]) - float(runs["right"][k][m]))
            / abs(float(runs["both"][k][m]))
            for m in ("kappa_x_per_m", "kappa_y_per_m", "tip_uz_m")
        )
        defects.append(d)
    # the left half alone twists the plate; the right half the other way
    kl, kr = float(runs["left"][1]["kappa_xy_per_m"]), float(runs["right"][1]["kappa_xy_per_m"])
    assert kl * kr < 0 and abs(kl + kr) < 1e-8 * abs(kl)
    ratio = defects[1] / defects[0]
    verification(
        "1-cell 10 x 8 mm plate, halves at 2 and 4 kV/mm",
        "superposition defect at 4 kV/mm / at 2 kV/mm (O(E^2): 4)",
        ratio,
        4.0,
        tolerance=0.05,
        doc="design-3d.md §2",
    )
    verification(
        "1-cell 10 x 8 mm plate, halves at 4 kV/mm",
        "superposition defect |r_both - r_left - r_right| / |r_both| (kappa_x, kappa_y, tip u_z)",
        defects[1],
        tolerance=3e-3,
        doc="design-3d.md §2",
    )
    assert defects[1] < 3e-3  # measured 1.4e-3 (3.5e-4 at 2 kV/mm)
    assert abs(ratio / 4.0 - 1) < 0.05  # measured 4.07


@pytest.mark.parametrize(
    "electrodes, load_path, words",
    [
        ([{"name": "far", "x": ["5 mm", "12 mm"], "y": ["1 mm", "7 mm"]}], None, ["far", "beyond the plate"]),
        (
            [
                {"name": "a", "x": ["1 mm", "6 mm"], "y": ["1 mm", "7 mm"]},
                {"name": "b", "x": ["5 mm", "9 mm"], "y": ["1 mm", "7 mm"]},
            ],
            None,
            ["'a'", "'b'", "overlap"],
        ),
        (
            [{"name": "sliver", "vertices": [["4.1 mm", "1 mm"], ["4.3 mm", "1 mm"], ["4.2 mm", "1.4 mm"]]}],
            None,
            ["sliver", "no element"],
        ),
        (HALVES, [{"fields": {"left": "1 kV/mm", "middle": "1 kV/mm"}}], ["middle", "unknown channel"]),
    ],
)
def test_bad_electrodes_are_config_errors_naming_them(electrodes, load_path, words):
    """Outside the plate, two on one cell overlapping, one holding no element of the mesh
    (a sliver of a triangle between element centres), a load path driving a channel no electrode has: each
    is refused when the study is loaded (deafem validate), naming the electrode or channel."""
    keys = {"electrodes": electrodes}
    if load_path is None:
        keys["field"] = {"to": "1 kV/mm", "steps": 1}
    else:
        keys["load_path"] = load_path
    with pytest.raises(ConfigError) as exc:
        load_study(cfg(**keys))
    for w in words:
        assert w in str(exc.value)


def test_grid_sampling_of_the_surface_fit_reaches_the_measures(tmp_path):
    """``[measure] sampling = "grid"`` fits the surface interpolated onto a regular grid:
    the same state's bend and twist, changed by the sampling alone; an unknown sampling is
    a config error."""
    field = {"to": "5 kV/mm", "steps": 1}
    left = [{"name": "left", "x": ["1 mm", "9 mm"], "y": ["1 mm", "4 mm"]}]
    base = cfg(field=field, electrodes=left)
    v = rows_of(tmp_path, "v", base)[-1]
    g = rows_of(tmp_path, "g", {**base, "measure": {"sampling": "grid", "grid_points": 41}})[-1]
    assert g["tip_uz_m"] == v["tip_uz_m"]  # the same state
    kx = float(v["kappa_x_per_m"]), float(g["kappa_x_per_m"])
    kxy = float(v["kappa_xy_per_m"]), float(g["kappa_xy_per_m"])
    assert kx[0] != kx[1] and kxy[0] != kxy[1]
    # measured: kappa_x 0.2013 / 0.2004 1/m; the small twist -6.0e-4 / -4.4e-4 1/m (a change of
    # 8e-4 of kappa_x); its sign is the state's
    assert abs(kx[1] / kx[0] - 1) < 0.01
    assert kxy[0] * kxy[1] > 0
    with pytest.raises(ConfigError, match="sampling"):
        load_study({**base, "measure": {"sampling": "area"}})
