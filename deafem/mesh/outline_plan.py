"""All-quadrilateral plan meshes of a plate whose element edges follow given outlines (gmsh).

The plan of the plate (the model rectangle ``[0, L] x [0, y_top]``) is cut by
*outlines*: closed polygons (stiffeners, the active area, rectangular
electrodes) and straight segments (the centre line y = W/2, the edges of
rectangular electrodes). gmsh's OpenCASCADE kernel fragments the rectangle by
all of them, so every outline is a chain of mesh edges and every element lies
wholly inside or outside every polygon (docs/design-3d.md §1.2). Two meshers:

- **blocks**, when every outline is axis-aligned: every x and y of an outline
  becomes a line across the whole plate, the fragments are a tensor grid of
  rectangles, and each is a transfinite (structured) block whose sides are
  divided into ``ceil(length / h)`` equal parts: the grid of the structured
  plate mesh with a uniform element size;
- **unstructured** otherwise: gmsh's Frontal-Delaunay for quads at size 2h,
  Blossom recombination and one subdivision of every element (quadrilaterals
  into four, any triangle left into three), so the result is all
  quadrilaterals of size about h. Close features (two outline points, or a point and an
  outline it is not on, nearer than 2h) get the element size of their distance d
  (at least h/4, so that every size of the mesh scales with h), growing linearly
  by ``grading_ratio - 1`` per unit distance (at least to 2h within 2h), so slivers
  between outlines are meshed with elements of about their own size.

All outlines are straight, so the elements are straight-sided quadrilaterals:
the serendipity quad8 of each (edge midpoints as its mid-side nodes) is the
face of the kernel's hex20, which puts its mid-edge nodes on the edge midpoints.

**Mirror images.** For a full plate (``mirror_y`` given) the outlines are first
put in a canonical orientation: the layout whose signed moments about the plate
centre (the product moment of area ``int (x - L/2)(y - W/2) dA`` of the
polygons, then their first moment in y, then the segments' ones) are
positive is meshed, and its mirror image is the mirror of that mesh. So a layout
at -theta gets exactly the mirror image of the mesh of the layout at +theta,
and mirror layouts give mirror solutions to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MeshError

#: the plan is meshed in units of this fraction of the larger plate side (OpenCASCADE's tolerances are absolute)
_UNIT_FRACTION = 1e-2
#: smallest element size of a close feature, as a fraction of the coarse size 2h (so every size scales with h)
_FEATURE_FLOOR = 0.125


@dataclass(frozen=True)
class PlanMesh:
    """A quadrilateral plan mesh.

    Attributes
    ----------
    points : numpy.ndarray
        (n, 2) vertex coordinates in m.
    quads : numpy.ndarray
        (m, 4) vertex indices, counter-clockwise, every quadrilateral convex.
    mesher : str
        ``"blocks"`` or ``"unstructured"``.
    mirrored : bool
        Whether the mesh is the mirror image of the mesh of the canonical (mirrored) layout.
    """

    points: np.ndarray
    quads: np.ndarray
    mesher: str
    mirrored: bool


def _clip_outlines(box, polygons, segments, tol):
    """Polygons and segments clipped to the model rectangle (shapely); pieces of zero size dropped."""
    from shapely.geometry import LineString, Polygon
    from shapely.geometry import box as shapely_box

    L, Y = box
    rect = shapely_box(0.0, 0.0, L, Y)
    polys, segs = [], []
    for p in polygons:
        g = Polygon(np.asarray(p, dtype=float)).intersection(rect)
        parts = getattr(g, "geoms", [g])
        for part in parts:
            if part.geom_type == "Polygon" and part.area > tol * tol:
                ring = np.asarray(part.exterior.coords)[:-1]
                polys.append(ring)
    for a, b in segments:
        g = LineString([a, b]).intersection(rect)
        if g.geom_type == "LineString" and g.length > tol:
            c = np.asarray(g.coords)
            segs.append((c[0], c[-1]))
    return polys, segs


def _polygon_moments(p: np.ndarray, centre) -> tuple[float, float]:
    """(int (x - xc)(y - yc) dA, int (y - yc) dA) of a simple polygon (either sense: absolute orientation)."""
    q = p - np.asarray(centre)
    x, y = q[:, 0], q[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * cross.sum()
    sign = 1.0 if area >= 0 else -1.0
    ixy = np.sum(cross * (x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y)) / 24.0
    sy = np.sum(cross * (y + y1)) / 6.0
    return sign * float(ixy), sign * float(sy)


def _orientation(box, polys, segs) -> float:
    """A signed moment of the outlines about the plate centre that changes sign under y -> Y - y
    (0 for layouts that are their own mirror image, to the tolerance of the coordinates)."""
    L, Y = box
    c = (0.5 * L, 0.5 * Y)
    scale = max(L, Y)
    tol = 1e-9
    ixy = sum(_polygon_moments(p, c)[0] for p in polys) / scale**4
    sy = sum(_polygon_moments(p, c)[1] for p in polys) / scale**3
    seg_xy = (
        sum(np.linalg.norm(b - a) * (0.5 * (a[0] + b[0]) - c[0]) * (0.5 * (a[1] + b[1]) - c[1]) for a, b in segs)
        / scale**3
    )
    seg_y = sum(np.linalg.norm(b - a) * (0.5 * (a[1] + b[1]) - c[1]) for a, b in segs) / scale**2
    for m in (ixy, sy, seg_xy, seg_y):
        if abs(m) > tol:
            return float(m)
    return 0.0


def _canonical(polys, segs, unit):
    """Outlines in model units, rounded (so that a layout and the mirror of its mirror image are the same
    numbers), polygons counter-clockwise from their lowest-then-leftmost vertex, segments from their lower end,
    both sorted: the gmsh input depends on the geometry only, not on how it was listed."""
    out_p = []
    for p in polys:
        q = np.round(np.asarray(p) / unit, 9) + 0.0
        x, y = q[:, 0], q[:, 1]
        if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:
            q = q[::-1]
        k = min(range(len(q)), key=lambda i: (q[i, 1], q[i, 0]))
        out_p.append(np.roll(q, -k, axis=0))
    out_p.sort(key=lambda q: (len(q), tuple(q.ravel())))
    out_s = []
    for a, b in segs:
        a, b = np.round(np.asarray(a) / unit, 9) + 0.0, np.round(np.asarray(b) / unit, 9) + 0.0
        if (b[1], b[0]) < (a[1], a[0]):
            a, b = b, a
        out_s.append((a, b))
    out_s.sort(key=lambda s: (*s[0], *s[1]))
    return out_p, out_s


def _axis_aligned(polys, segs, tol) -> bool:
    def aligned(a, b):
        return abs(a[0] - b[0]) <= tol or abs(a[1] - b[1]) <= tol

    return all(aligned(p[i], p[(i + 1) % len(p)]) for p in polys for i in range(len(p))) and all(
        aligned(a, b) for a, b in segs
    )


def _feature_sizes(points: np.ndarray, curves: list[tuple[int, int]], size: float) -> np.ndarray:
    """Element size at every geometry point: the distance to the nearest other point or to the nearest
    outline segment it is not an end of, at most ``size``."""
    n = len(points)
    out = np.full(n, size)
    for i in range(n):
        d = np.linalg.norm(points - points[i], axis=1)
        d[i] = np.inf
        best = d.min() if n > 1 else np.inf
        for a, b in curves:
            if i in (a, b):
                continue
            pa, pb = points[a], points[b]
            t = np.clip(np.dot(points[i] - pa, pb - pa) / max(np.dot(pb - pa, pb - pa), 1e-300), 0.0, 1.0)
            best = min(best, float(np.linalg.norm(points[i] - (pa + t * (pb - pa)))))
        out[i] = min(size, best)
    return out


def _gmsh_plan(box, polys, segs, size, grading_ratio, blocks):
    """Mesh the fragmented plan with gmsh (coordinates in model units); returns points (n, 2), quads, mesher."""
    import gmsh

    L, Y = box
    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
    name = f"deafem_plan_{id(polys)}"
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add(name)
        occ = gmsh.model.occ
        tol = 1e-9 * max(L, Y)
        structured = blocks and _axis_aligned(polys, segs, tol)
        tools = []
        if structured:
            xs = sorted({0.0, L, *(v for p in polys for v in p[:, 0]), *(v for s in segs for v in (s[0][0], s[1][0]))})
            ys = sorted({0.0, Y, *(v for p in polys for v in p[:, 1]), *(v for s in segs for v in (s[0][1], s[1][1]))})
            xs = [v for k, v in enumerate(xs) if k == 0 or v - xs[k - 1] > tol]
            ys = [v for k, v in enumerate(ys) if k == 0 or v - ys[k - 1] > tol]
            for x in xs[1:-1]:
                tools.append((1, occ.addLine(occ.addPoint(x, 0, 0), occ.addPoint(x, Y, 0))))
            for y in ys[1:-1]:
                tools.append((1, occ.addLine(occ.addPoint(0, y, 0), occ.addPoint(L, y, 0))))
        else:
            for p in polys:
                pts = [occ.addPoint(float(x), float(y), 0) for x, y in p]
                lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
                tools.append((2, occ.addPlaneSurface([occ.addCurveLoop(lines)])))
            for a, b in segs:
                tools.append((1, occ.addLine(occ.addPoint(a[0], a[1], 0), occ.addPoint(b[0], b[1], 0))))
        plate = occ.addRectangle(0, 0, 0, L, Y)
        if tools:
            occ.fragment([(2, plate)], tools)
        occ.synchronize()
        # drop fragments outside the plate (none after clipping, but a tool surface could survive on its own)
        surfaces = gmsh.model.getEntities(2)
        model = gmsh.model
        if structured:
            for dim, c in model.getEntities(1):
                a, b = model.getBoundary([(dim, c)], oriented=False)
                pa = np.array(model.getValue(0, a[1], []))[:2]
                pb = np.array(model.getValue(0, b[1], []))[:2]
                n = max(1, math.ceil(np.linalg.norm(pb - pa) / size - 1e-9))
                model.mesh.setTransfiniteCurve(c, n + 1)
            for _, s in surfaces:
                model.mesh.setTransfiniteSurface(s)
                model.mesh.setRecombine(2, s)
            gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 0)
        else:
            vtags = [t for _, t in model.getEntities(0)]
            vpos = np.array([model.getValue(0, t, [])[:2] for t in vtags])
            index = {t: i for i, t in enumerate(vtags)}
            curves = []
            for dim, c in model.getEntities(1):
                a, b = model.getBoundary([(dim, c)], oriented=False)
                curves.append((index[a[1]], index[b[1]]))
            coarse = 2.0 * size
            local = np.maximum(_feature_sizes(vpos, curves, coarse), _FEATURE_FLOOR * coarse)
            field = model.mesh.field
            thresholds = []
            for t, s in zip(vtags, local):
                if s < coarse * (1 - 1e-9):
                    d = field.add("Distance")
                    field.setNumbers(d, "PointsList", [t])
                    th = field.add("Threshold")
                    field.setNumber(th, "InField", d)
                    field.setNumber(th, "SizeMin", s)
                    field.setNumber(th, "SizeMax", coarse)
                    field.setNumber(th, "DistMin", 0.0)
                    field.setNumber(th, "DistMax", min((coarse - s) / (grading_ratio - 1.0), coarse))
                    thresholds.append(th)
            if thresholds:
                mn = field.add("Min")
                field.setNumbers(mn, "FieldsList", thresholds)
                field.setAsBackgroundMesh(mn)
            gmsh.option.setNumber("Mesh.MeshSizeMax", coarse)
            gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
            gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
            gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
            gmsh.option.setNumber("Mesh.Algorithm", 8)  # Frontal-Delaunay for quads
            gmsh.option.setNumber("Mesh.RecombineAll", 1)
            gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)  # Blossom
            gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 1)  # all quadrilaterals
        model.mesh.generate(2)
        tags, xyz, _ = model.mesh.getNodes()
        types, _, conn = model.mesh.getElements(2)
        found = dict(zip((int(t) for t in types), conn))
        if set(found) - {3}:
            raise MeshError(f"gmsh left non-quadrilateral plan elements (types {sorted(found)}); this is a bug")
        order = np.argsort(tags)
        pos = xyz.reshape(-1, 3)[order, :2]
        quads = np.searchsorted(tags[order], np.asarray(found[3], dtype=np.int64)).reshape(-1, 4)
        return pos, quads, "blocks" if structured else "unstructured"
    finally:
        try:
            gmsh.model.remove()
        finally:
            if own:
                gmsh.finalize()


def quad_quality(points: np.ndarray, quads: np.ndarray) -> dict[str, float]:
    """Shape measures of a quadrilateral mesh.

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) in m.
    quads : numpy.ndarray
        (m, 4), counter-clockwise.

    Returns
    -------
    dict of str to float
        ``min_angle_deg`` / ``max_angle_deg`` over all corners, ``min_scaled_jacobian``
        (the smallest ``sin`` of a corner angle, 1 for a rectangle, <= 0 for a non-convex
        or inverted quadrilateral), ``elements``.
    """
    P = points[quads]  # (m, 4, 2)
    nxt, prv = np.roll(P, -1, axis=1) - P, np.roll(P, 1, axis=1) - P
    ln = np.linalg.norm(nxt, axis=2) * np.linalg.norm(prv, axis=2)
    cos = np.sum(nxt * prv, axis=2) / ln
    sin = (nxt[..., 0] * prv[..., 1] - nxt[..., 1] * prv[..., 0]) / ln
    ang = np.degrees(np.arctan2(sin, cos))
    return {
        "min_angle_deg": float(ang.min()),
        "max_angle_deg": float(ang.max()),
        "min_scaled_jacobian": float(sin.min()),
        "elements": float(len(quads)),
    }


def outline_plan(
    box: tuple[float, float],
    polygons=(),
    segments=(),
    size: float = 1e-3,
    grading_ratio: float = 1.5,
    *,
    mirror_y: bool = False,
    blocks: bool = True,
) -> PlanMesh:
    """An all-quadrilateral plan mesh of the rectangle ``box`` following the outlines (module docstring).

    Parameters
    ----------
    box : tuple of float
        (L, y_top): the model rectangle ``[0, L] x [0, y_top]`` in m.
    polygons : sequence of array_like
        Closed outlines (n, 2) in m, either sense; clipped to the rectangle.
    segments : sequence of pair of array_like
        Straight lines ((x0, y0), (x1, y1)) in m; clipped to the rectangle.
    size : float
        Element size (m).
    grading_ratio : float
        Growth of the element size away from close features (> 1).
    mirror_y : bool
        Mesh the canonical one of the layout and its mirror image about y = y_top / 2
        (full plates: mirror layouts get mirror meshes).
    blocks : bool
        Use the structured block mesher when every outline is axis-aligned (else always
        the unstructured one).

    Returns
    -------
    PlanMesh

    Raises
    ------
    MeshError
        For a non-positive size, or when the mesh has a non-convex quadrilateral.
    """
    L, Y = (float(v) for v in box)
    if not size > 0 or not grading_ratio > 1:
        raise MeshError(f"outline plan: size must be > 0 and grading_ratio > 1, got {size!r}, {grading_ratio!r}")
    unit = _UNIT_FRACTION * max(L, Y)
    tol = 1e-9 * max(L, Y)
    polys, segs = _clip_outlines((L, Y), polygons, segments, tol)
    mirrored = mirror_y and _orientation((L, Y), polys, segs) < 0
    if mirrored:
        polys = [np.column_stack([p[:, 0], Y - p[:, 1]]) for p in polys]
        segs = [(np.array([a[0], Y - a[1]]), np.array([b[0], Y - b[1]])) for a, b in segs]
    polys, segs = _canonical(polys, segs, unit)
    pts, quads, mesher = _gmsh_plan(
        (L / unit, Y / unit),
        polys,
        segs,
        size / unit,
        grading_ratio,
        blocks,
    )
    pts = pts * unit
    used = np.unique(quads)
    remap = np.full(len(pts), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    pts, quads = pts[used], remap[quads]
    # counter-clockwise
    P = pts[quads]
    area = 0.5 * np.sum(P[:, :, 0] * np.roll(P[:, :, 1], -1, axis=1) - np.roll(P[:, :, 0], -1, axis=1) * P[:, :, 1], 1)
    quads[area < 0] = quads[area < 0][:, ::-1]
    if mirrored:
        pts = np.column_stack([pts[:, 0], Y - pts[:, 1]])
        quads = quads[:, ::-1].copy()
    q = quad_quality(pts, quads)
    if q["min_scaled_jacobian"] <= 1e-3:
        raise MeshError(
            f"the outline plan mesh has a degenerate or non-convex quadrilateral (smallest corner sine "
            f"{q['min_scaled_jacobian']:.3g}); change plate.geometry.element_size"
        )
    return PlanMesh(pts, np.ascontiguousarray(quads, dtype=np.int64), mesher, bool(mirrored))
