"""Layered plate meshes on an outline-following plan (``plate.geometry.plan = "outline"``).

The plan of the plate is meshed once by :func:`~deafem.mesh.outline_plan.outline_plan`
with every stiffener outline, the active-area border, the centre line y = W/2 (full
plates) and the lines of rectangular electrodes embedded as element edges. The plan
quadrilaterals are extruded through the z grid lines of the stack (the same lines as
the structured mesh: every layer interface, the element layers of every layer and the
split at ``z_mid``) into hexahedra in skfem's vertex order, on which the FE core puts
its hex20 elements (docs/design-3d.md §1.2).

The stiffeners are **conforming**: a tape layer is the plan quadrilaterals inside its
outline, extruded through the tape thickness from the face below, so it shares that
face's nodes (the elastomer's top or bottom face for layer 1, the tape of layer k - 1
for layer k). No tie is needed (``stiffener_ties`` is empty): the strain of the
elastomer may kink across every strip edge, which lies on element faces. Regions,
boundaries and metadata are those of :func:`~deafem.mesh.layered_plate.build_layered_plate`;
``source`` is ``"outline_plan"``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import skfem

from ..errors import MeshError
from .grid import merge_breakpoints
from .outline_plan import PlanMesh, outline_plan


def _rectangle(x0, x1, y0, y1) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def _tape_shapes(g, y_top):
    """(face, layer, region, polygon) of every stiffener of the geometry ``g``."""
    if g.stiffeners.free_form:
        return [(s.face, s.layer, f"stiffener_{k}", s.polygon, s.name) for k, s in enumerate(g.free_form_shapes())]
    out = []
    for k, s in enumerate(g.strip_list()):
        if s.y_min < y_top:
            out.append(("top", 1, f"stiffener_{k}", _rectangle(s.x_min, s.x_max, s.y_min, min(s.y_max, y_top)), None))
    return out


def extrude_plan(plan: PlanMesh, zs: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hexahedra of the plan quadrilaterals through the z levels ``zs``, where ``keep`` says so.

    Parameters
    ----------
    plan : PlanMesh
        Counter-clockwise quadrilaterals.
    zs : numpy.ndarray
        z levels (m), increasing.
    keep : numpy.ndarray
        (len(zs) - 1, n_quads) bool: which (interval, quadrilateral) pairs are elements.

    Returns
    -------
    p : numpy.ndarray
        (3, n) vertices in m (only those of kept elements).
    t : numpy.ndarray
        (8, m) hexahedra in skfem's vertex order, interval-major (interval 0 first).
    source : numpy.ndarray
        (2, m) the interval and quadrilateral of every hexahedron.
    """
    n = len(plan.points)
    q = plan.quads
    cells, src = [], []
    for k in range(len(zs) - 1):
        sel = np.nonzero(keep[k])[0]
        b, t = q[sel] + k * n, q[sel] + (k + 1) * n
        cells.append(np.column_stack([b[:, 0], b[:, 3], b[:, 1], t[:, 0], b[:, 2], t[:, 3], t[:, 1], t[:, 2]]))
        src.append(np.vstack([np.full(len(sel), k), sel]))
    t = np.vstack(cells).T.astype(np.int64)
    used = np.unique(t)
    remap = np.full(n * len(zs), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    allp = np.vstack([np.tile(plan.points.T, (1, len(zs))), np.repeat(np.asarray(zs, float), n)[None, :]])
    return allp[:, used], remap[t], np.hstack(src).astype(np.int64)


def build_outline_plate(g, extra_lines=((), ()), *, blocks: bool = True):
    """The plate of the geometry ``g`` on an outline-following plan mesh (module docstring).

    Parameters
    ----------
    g : PlateGeometry
        A validated geometry (``plan`` is not read: this builds the outline mesh).
    extra_lines : tuple of two sequences of float
        More lines x = c and y = c (m) across the plate the mesh must have (edges of
        rectangular electrodes); lines outside the model are ignored.
    blocks : bool
        Let axis-aligned layouts use the structured block mesher (False: always the
        unstructured one, e.g. to compare both on a 0-degree strip).

    Returns
    -------
    PlateMesh
        Source ``"outline_plan"``; the stiffeners conforming (no ties).

    Raises
    ------
    MeshError
        When the mesh would exceed the element limit or has a degenerate element.
    """
    from .layered_plate import MAX_ELEMENTS, _assemble, _centroids, _tag_boundaries, _z_grid

    L, W = g.length, g.width
    tol = 1e-9 * max(L, W)
    half = g.is_half_model()
    y_top = 0.5 * W if half else W
    layers = g.stack_layers()
    z_mid = g.z_mid()
    ax0, ax1 = 0.5 * (L - g.active_length), 0.5 * (L + g.active_length)
    ay0, ay1 = 0.5 * (W - g.active_width), 0.5 * (W + g.active_width)
    shapes = _tape_shapes(g, y_top)
    polygons = [_rectangle(ax0, ax1, ay0, ay1)] + [s[3] for s in shapes]
    segments = [] if half else [((0.0, 0.5 * W), (L, 0.5 * W))]
    ex, ey = extra_lines
    segments += [((float(x), 0.0), (float(x), y_top)) for x in ex if tol < x < L - tol]
    segments += [((0.0, float(y)), (L, float(y))) for y in ey if tol < y < y_top - tol]
    h = min(g.element_size_x or g.element_size, g.element_size_y or g.element_size)
    plan = outline_plan((L, y_top), polygons, segments, h, g.grading_ratio, mirror_y=not half, blocks=blocks)

    # z grid: the structured stack's lines, then the tape layers above layer 1 and those of the bottom face
    zs = _z_grid(layers, z_mid, 1e-9 * layers[-1].z_top)
    a1 = g.stiffeners.thickness
    elast = [lay for lay in layers if lay.kind != "stiffener"]
    z_el_top, z_el_bot = elast[-1].z_top, elast[0].z_bottom
    n_top = max((s[1] for s in shapes if s[0] == "top"), default=0)
    n_bot = max((s[1] for s in shapes if s[0] == "bottom"), default=0)
    ne = g.stiffener_elements + 1
    top_levels = [np.linspace(z_el_top + (k - 1) * a1, z_el_top + k * a1, ne) for k in range(2, n_top + 1)]
    bot_levels = [np.linspace(z_el_bot - k * a1, z_el_bot - (k - 1) * a1, ne) for k in range(1, n_bot + 1)]
    ztol = 1e-9 * layers[-1].z_top
    zs = merge_breakpoints(np.concatenate([zs, *top_levels, *bot_levels]), ztol)
    zc = 0.5 * (zs[1:] + zs[:-1])
    # what every z interval is: an elastomer layer, or tape layer k of a face
    face_layer = []
    for z in zc:
        if z_el_bot < z < z_el_top:
            face_layer.append(None)
        elif z > z_el_top:
            face_layer.append(("top", int(np.floor((z - z_el_top) / a1 + ztol / a1)) + 1))
        else:
            face_layer.append(("bottom", int(np.floor((z_el_bot - z) / a1 + ztol / a1)) + 1))

    import shapely

    cq = plan.points[plan.quads].mean(axis=1)  # plan centroids
    inside = {}
    for _face, _layer, region, poly, _ in shapes:
        inside[region] = shapely.contains_xy(shapely.Polygon(poly), cq[:, 0], cq[:, 1])
    keep = np.zeros((len(zc), len(plan.quads)), dtype=bool)
    for k, fl in enumerate(face_layer):
        if fl is None:
            keep[k] = True
        else:
            for face, layer, region, _, _ in shapes:
                if (face, layer) == fl:
                    keep[k] |= inside[region]
    if int(keep.sum()) > MAX_ELEMENTS:
        raise MeshError(
            f"the mesh would have {int(keep.sum())} hexahedra (limit {MAX_ELEMENTS}); increase element_size"
        )
    p, t, (interval, quad) = extrude_plan(plan, zs, keep)
    mesh = skfem.MeshHex(np.ascontiguousarray(p), np.ascontiguousarray(t))
    c = _centroids(mesh)
    in_area = (c[0] > ax0) & (c[0] < ax1) & (c[1] > ay0) & (c[1] < ay1)
    is_el = np.array([face_layer[k] is None for k in interval])
    z_if = np.array([lay.z_bottom for lay in elast] + [elast[-1].z_top])
    lay = np.clip(np.searchsorted(z_if, c[2]) - 1, 0, len(elast) - 1)
    kinds = np.array([la.kind for la in elast])[lay]
    regions = {
        "active": np.nonzero(is_el & (kinds == "active") & in_area)[0],
        "cover": np.nonzero(is_el & (kinds == "cover") & in_area)[0],
        "border": np.nonzero(is_el & ~in_area)[0],
    }
    stiffener_layer = next((i for i, la in enumerate(layers) if la.kind == "stiffener"), -1)
    element_layer = np.where(is_el, lay, -1).astype(np.int64)
    for face, layer, region, _, _ in shapes:
        on = np.array([face_layer[k] == (face, layer) for k in interval]) & inside[region][quad]
        if on.any():
            regions[region] = np.nonzero(on)[0]
            if (face, layer) == ("top", 1):
                element_layer[on] = stiffener_layer
    boundaries = _tag_boundaries(mesh, L, y_top, half, tol)
    strips = g.strip_list()
    plate = _assemble(
        mesh,
        regions,
        boundaries,
        length=L,
        width=W,
        half=half,
        strips=[(s.y_min, s.y_max) for s in strips],
        strip_x=(strips[0].x_min, strips[0].x_max) if strips else (0.0, L),
        layers=layers,
        z_mid=z_mid,
        active_area=(ax0, ax1, ay0, ay1),
        element_layer=element_layer,
        source="outline_plan",
    )
    if g.stiffeners.free_form:
        plate = replace(plate, outlines={s[2]: np.asarray(s[3], dtype=float).copy() for s in shapes})
    return plate
