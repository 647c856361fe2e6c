"""Outline-following plan meshes (docs/design-3d.md §1.2): ``plate.geometry.plan = "outline"``.

The plan quadrilaterals must follow every outline (no element straddles a stiffener
edge, the active-area border or the centre line), be convex and counter-clockwise,
give hexahedra with positive Jacobians at every quadrature point, make mirror layouts
mirror meshes, and reproduce the structured mesh where both can (an axis-aligned layout).
"""

import numpy as np
import pytest
import shapely

from deafem.errors import ConfigError
from deafem.fem.space import HexSpace
from deafem.mesh import PlateGeometry, build_layered_plate
from deafem.mesh.outline_plan import outline_plan, quad_quality
from deafem.mesh.outline_plate import build_outline_plate

BASE = {
    "length": "10 mm",
    "width": "10 mm",
    "active_length": "8 mm",
    "active_width": "8 mm",
    "cells": 1,
    "element_size": "1 mm",
    "edge_element_size": None,
    "model": "full",
}
ACTIVE = np.array([[1e-3, 1e-3], [9e-3, 1e-3], [9e-3, 9e-3], [1e-3, 9e-3]])


def plate(stiffeners, **more):
    return build_layered_plate({**BASE, "stiffeners": stiffeners, "plan": "outline", **more})


def plan_of(angle, size=1e-3):
    g = PlateGeometry.model_validate({**BASE, "stiffeners": {"angle": angle}})
    polys = [s.polygon for s in g.free_form_shapes()] + [ACTIVE]
    return polys, outline_plan((10e-3, 10e-3), polys, [((0.0, 5e-3), (10e-3, 5e-3))], size, 1.5, mirror_y=True)


def quad_polygons(pm):
    return shapely.polygons(pm.points[pm.quads])


@pytest.mark.parametrize("size", [2e-3, 1e-3, 0.5e-3])
def test_no_plan_element_straddles_an_outline(size):
    """Every quadrilateral lies inside or outside every outline (its area inside is 0 or all of it), the
    quadrilaterals inside a polygon tile it exactly, and the centre line is a chain of element edges."""
    polys, pm = plan_of("30 deg", size)
    assert pm.mesher == "unstructured"
    q = quad_polygons(pm)
    area = shapely.area(q)
    assert abs(area.sum() - 1e-4) < 1e-12 * 1e-4
    for p in polys:
        P = shapely.Polygon(p)
        frac = shapely.area(shapely.intersection(q, P)) / area
        assert np.all((frac < 1e-9) | (frac > 1 - 1e-9)), "an element straddles an outline"
        assert abs(area[frac > 0.5].sum() - P.area) < 1e-9 * P.area
    dy = pm.points[pm.quads][:, :, 1] - 5e-3
    assert not np.any((dy.min(axis=1) < -1e-15) & (dy.max(axis=1) > 1e-15)), "an element straddles y = W/2"
    on_line = np.abs(pm.points[:, 1] - 5e-3) < 1e-15
    assert np.ptp(pm.points[on_line, 0]) == pytest.approx(10e-3)


@pytest.mark.parametrize("angle", ["30 deg", "45 deg", "-20 deg"])
def test_plan_quadrilaterals_are_convex_and_counter_clockwise(angle):
    _, pm = plan_of(angle)
    q = quad_quality(pm.points, pm.quads)
    print(angle, q)
    assert q["min_scaled_jacobian"] > 0.15  # every corner between 8.6 and 171 degrees
    assert 0 < q["min_angle_deg"] and q["max_angle_deg"] < 180
    P = pm.points[pm.quads]
    signed = 0.5 * np.sum(P[:, :, 0] * np.roll(P[:, :, 1], -1, 1) - np.roll(P[:, :, 0], -1, 1) * P[:, :, 1], 1)
    assert np.all(signed > 0)


def test_the_mesh_of_a_mirror_layout_is_the_mirror_image():
    _, plus = plan_of("30 deg")
    _, minus = plan_of("-30 deg")
    assert plus.mirrored != minus.mirrored
    assert plus.points.shape == minus.points.shape and plus.quads.shape == minus.quads.shape
    mirrored = np.column_stack([plus.points[:, 0], 10e-3 - plus.points[:, 1]])
    # same points, and every quadrilateral of one is a quadrilateral of the other
    key = {tuple(np.round(p / 1e-12).astype(np.int64)): i for i, p in enumerate(minus.points)}
    idx = np.array([key[tuple(np.round(p / 1e-12).astype(np.int64))] for p in mirrored])
    assert np.abs(minus.points[idx] - mirrored).max() < 1e-15
    qa = {frozenset(q) for q in idx[plus.quads]}
    qb = {frozenset(q) for q in minus.quads}
    assert qa == qb


def _rounded(points):
    return [tuple(r) for r in np.round(points.T / 1e-12).astype(np.int64)]


def test_an_axis_aligned_layout_is_the_structured_mesh():
    """The block mesher on a 0-degree layout (two strips, uniform size) gives the structured
    plate mesh: the same vertices, elements and regions."""
    stiff = {"count": 2, "width": "2 mm", "pitch": "4 mm"}
    outline = plate(stiff)
    structured = build_layered_plate({**BASE, "stiffeners": stiff})
    assert outline.source == "outline_plan" and not outline.stiffener_ties
    ka, kb = _rounded(outline.mesh.p), _rounded(structured.mesh.p)
    assert set(ka) == set(kb)
    ea = [frozenset(ka[i] for i in e) for e in outline.mesh.t.T]
    eb = [frozenset(kb[i] for i in e) for e in structured.mesh.t.T]
    assert set(ea) == set(eb)
    assert set(outline.regions) == set(structured.regions)
    for name in structured.regions:
        assert {ea[i] for i in outline.regions[name]} == {eb[i] for i in structured.regions[name]}, name
    assert set(outline.boundaries) == set(structured.boundaries)
    for name in structured.boundaries:
        assert len(outline.boundaries[name]) == len(structured.boundaries[name]), name


SHAPES = [
    {"angle": "30 deg"},
    {
        "kind": "shapes",
        "shapes": [
            {"name": "diagonal", "width": "2 mm", "angle": "-40 deg", "clip": True},
            {"name": "patch", "vertices": [["2 mm", "6 mm"], ["5 mm", "7 mm"], ["3 mm", "9 mm"]], "face": "bottom"},
            {
                "name": "second",
                "centre": ["5 mm", "5 mm"],
                "length": "4 mm",
                "width": "1 mm",
                "angle": "-40 deg",
                "layer": 2,
            },
        ],
    },
]


@pytest.mark.parametrize("stiffeners", SHAPES)
def test_hexahedra_are_positive_and_the_stiffeners_conforming(stiffeners):
    p = plate(stiffeners)
    space = HexSpace(p.mesh, "hex20")  # raises on a non-positive Jacobian at a quadrature point
    assert np.all(space.w > 0)
    g = PlateGeometry.model_validate({**BASE, "stiffeners": stiffeners})
    vol = p.region_volumes()
    t_el = sum(lay.thickness for lay in g.stack_layers() if lay.kind != "stiffener")
    assert abs(vol["elastomer"] - 1e-4 * t_el) < 1e-9 * vol["elastomer"]
    shapes = g.free_form_shapes()
    a1 = g.stiffeners.thickness
    for k, s in enumerate(shapes):
        assert abs(vol[f"stiffener_{k}"] - shapely.Polygon(s.polygon).area * a1) < 1e-9 * vol[f"stiffener_{k}"]
    # conforming: each tape's face nodes are nodes of the face below it (shared vertices, no ties)
    assert not p.stiffener_ties and p.source == "outline_plan"
    m = p.mesh
    el_nodes = set(np.unique(m.t[:, p.regions["elastomer"]]).tolist())
    z_top = m.p[2, list(el_nodes)].max()
    for k, s in enumerate(shapes):
        nodes = np.unique(m.t[:, p.regions[f"stiffener_{k}"]])
        if s.layer == 1:
            face = nodes[np.abs(m.p[2, nodes] - (z_top if s.face == "top" else 0.0)) < 1e-12]
            assert len(face) > 0 and set(face.tolist()) <= el_nodes
    # every element is in exactly one of the base regions
    base = np.concatenate([p.regions[k] for k in p.regions if k not in ("elastomer", "stiffener")])
    assert np.array_equal(np.sort(base), np.arange(m.nelements))


def test_the_plan_key_is_checked_and_defaults_to_structured():
    assert PlateGeometry().plan == "structured"
    assert build_layered_plate({**BASE, "stiffeners": {"angle": "30 deg"}}).source == "tied_stiffeners"
    with pytest.raises(ConfigError, match="plan"):
        from deafem.config.base import validate_model

        validate_model(PlateGeometry, {**BASE, "plan": "delaunay"}, "plate.geometry")


def test_a_half_model_and_electrode_lines_follow_the_plan():
    """A mirror-symmetric layout on the half model, with an electrode line: still the structured mesh."""
    g = PlateGeometry.model_validate({**BASE, "model": "half", "stiffeners": {"count": 1, "width": "3 mm"}})
    a = build_outline_plate(g, ((3e-3,), (2e-3,)))
    b = build_layered_plate(g, extra_lines=((3e-3,), (2e-3,)))
    assert a.half and set(_rounded(a.mesh.p)) == set(_rounded(b.mesh.p))
    assert "symmetry" in a.boundaries and len(a.boundaries["symmetry"]) == len(b.boundaries["symmetry"])
