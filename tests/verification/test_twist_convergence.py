"""Mesh convergence of the twist of an angled strip (docs/verification.md §5.8): the
``mesh_convergence`` kind with ``quantity = "kappa_xy_per_m"`` on one 3 mm strip at 30
degrees tied on a 1-cell 10 x 10 mm plate at 5 kV/mm, three in-plane element sizes
refined by 2 (the strip's own mesh refines with the elastomer's: its element size is the
plate's). The observed order and the Richardson error of the default (middle) mesh are
the measures; the target for the default mesh is 2 %. The same on the outline-following
plan (``plate.geometry.plan = "outline"``, the strip conforming: docs/verification.md
§5.19), with the mirror symmetry of +-30 degree strips on coarse outline meshes as a fast
check."""

import json

import pytest

from deafem.study import run_study


def plate(element_size, plan="structured", angle="30 deg"):
    return {
        "plate": {
            "geometry": {
                "length": "10 mm",
                "width": "10 mm",
                "active_length": "8 mm",
                "active_width": "8 mm",
                "cells": 1,
                "element_size": element_size,
                "edge_element_size": None,
                "model": "full",
                "stiffeners": {"angle": angle},
                "plan": plan,
            }
        },
        "field": {"to": "5 kV/mm", "steps": 1},
        "solver": {"rtol": 1e-12},
        "output": {"vtu": False, "plots": False, "surface": "none"},
    }


def convergence(tmp_path, element_size, quantity="kappa_xy_per_m", plan="structured"):
    cfg = {
        "kind": "mesh_convergence",
        "name": "twist",
        "study": plate(element_size, plan),
        "factors": [2.0, 1.0, 0.5],
        "quantity": quantity,
    }
    out = run_study(cfg, tmp_path / "twist", progress=False)
    return out, json.loads((out / "summary.json").read_text())


def test_twist_levels_are_the_levels_final_twist(tmp_path):
    """Fast coarse subset (4, 2, 1 mm): the kind analyses kappa_xy, each level's value is
    that level's own curvature_vs_field final kappa_xy, every level twists the same way
    (negative at +30 degrees, docs/verification.md §5.8), and the Richardson analysis is
    the one of the values (order and limit from the same three numbers)."""
    from deafem.study.mesh_convergence import richardson

    out, s = convergence(tmp_path, "2 mm")
    assert s["quantity"] == "kappa_xy_per_m" and s["stop_reason"] == "all levels run"
    vals = s["values"]
    for k, v in enumerate(vals):
        level = json.loads((out / "levels" / str(k) / "summary.json").read_text())
        assert level["final"]["kappa_xy_per_m"] == v
    assert all(v < 0 for v in vals)
    r = richardson(vals, 2.0)
    assert s["richardson"]["order"] == r["order"]
    assert s["default_level_error_estimate"] == r["relative_errors"][1]


MEASURED = {
    "structured": "kappa_xy = -0.4878, -0.5445, -0.4340 1/m on 2, 1, 0.5 mm (strip tied, its edges crossing "
    "elastomer elements)",
    "outline": "kappa_xy = -0.3925, -0.4573, -0.4268 1/m on 2, 1, 0.5 mm (outline-following plan, strip conforming)",
}


@pytest.mark.slow
@pytest.mark.parametrize(
    "plan",
    [
        pytest.param(
            p,
            marks=pytest.mark.xfail(
                strict=True,
                reason=f"not met (measured): {MEASURED[p]} is not monotone, so there is no observed order and no "
                "Richardson error (docs/verification.md §5.8, §5.19)",
            ),
        )
        for p in ("structured", "outline")
    ],
)
def test_twist_richardson_error_of_the_default_mesh(tmp_path, verification, plan):
    """2, 1 and 0.5 mm elements (1 mm is the mesh of the design tests), on the structured mesh
    (strip tied) and on the outline-following mesh (strip conforming): the observed order
    of kappa_xy and the Richardson error of the 1 mm mesh, against the 2 % target. Not met
    on either (the xfail's reason has the measured values): the test turns into a failure
    (strict) once a mesh change makes the twist converge, so the record gets updated."""
    out, s = convergence(tmp_path, "1 mm", plan=plan)
    r = s["richardson"]
    print(
        plan, "kappa_xy per level", s["values"], "order", r["order"], "limit", r["extrapolated"], r["relative_errors"]
    )
    assert r["order"] is not None and r["order"] > 0
    err = verification(
        f"1-cell 10 x 10 mm plate, 3 mm strip at 30 deg, 5 kV/mm, 2 / 1 / 0.5 mm, {plan} plan",
        "Richardson error of kappa_xy on the 1 mm mesh",
        s["default_level_error_estimate"],
        tolerance=0.02,
        doc="verification.md §5.19",
    )
    assert err < 0.02


def run_angle(tmp_path, angle, element_size="4 mm"):
    cfg = {"kind": "curvature_vs_field", "name": f"strip_{angle.split()[0]}", **plate(element_size, "outline", angle)}
    out = run_study(cfg, tmp_path / angle.replace(" ", "_"), progress=False)
    return json.loads((out / "summary.json").read_text())["final"]


def test_mirror_strips_on_outline_meshes_bend_alike_and_twist_oppositely(tmp_path, verification):
    """Fast coarse subset (4 mm outline meshes): the strip at +30 and -30 degrees. The outline
    mesher meshes one of the two and mirrors it for the other (docs/design-3d.md §1.2), so the
    two FE problems are mirror images: equal bending, opposite twist, to the round-off of the
    solution (bound 1e-6 relative)."""
    a, b = run_angle(tmp_path, "30 deg"), run_angle(tmp_path, "-30 deg")
    bend = max(abs(a[k] - b[k]) / abs(a[k]) for k in ("kappa_x_per_m", "kappa_y_per_m", "tip_uz_m"))
    twist = abs(a["kappa_xy_per_m"] + b["kappa_xy_per_m"]) / abs(a["kappa_xy_per_m"])
    print("outline +-30:", {k: (a[k], b[k]) for k in ("kappa_x_per_m", "kappa_y_per_m", "kappa_xy_per_m")}, bend, twist)
    verification(
        "3 mm strip at +-30 deg, 4 mm outline meshes",
        "bending (kappa_x, kappa_y, tip) relative difference",
        bend,
        tolerance=1e-6,
        doc="verification.md §5.19",
    )
    verification(
        "3 mm strip at +-30 deg, 4 mm outline meshes",
        "kappa_xy(+30) + kappa_xy(-30), relative",
        twist,
        tolerance=1e-6,
        doc="verification.md §5.19",
    )
    assert a["kappa_xy_per_m"] < 0 < b["kappa_xy_per_m"]
    assert bend < 1e-6 and twist < 1e-6
