"""Bending and twisting of a deformed plate surface, and the pose of its free edge (docs/protocols.md §7.7).

Surface fit. The current positions r(X, Y) of a material surface (mid-
thickness or top of the elastomer), over a window of reference coordinates
(X, Y) around its centre (X0, Y0), are fitted component by component by a
polynomial of total degree ``degree`` (least squares). At the window centre
the fitted surface gives the tangents r_X, r_Y, the unit normal
n = r_X x r_Y / |r_X x r_Y| (+z on the flat plate), the metric
a_ij = r_i . r_j and the second fundamental form b_ij = n . r_ij. Reported:

    kappa_x  = b_XX / a_XX            (normal curvature along the deformed X line)
    kappa_y  = b_YY / a_YY            (along the deformed Y line)
    kappa_xy = b_XY / sqrt(a_XX a_YY) (twist; for w(X, Y) of a flat plate = d2w/dXdY)

and the principal curvatures kappa_1 >= kappa_2 (eigenvalues of the shape
operator a^-1 b) with the angle of the first principal direction from X
(rad, in (-pi/2, pi/2]). A curvature is positive when the surface turns
toward +n (toward the tape side for bending toward +z). For a surface that
is exactly the graph of a quadratic, z = k_x X^2/2 + k_xy X Y + k_y Y^2/2,
the fit is exact and returns k_x, k_xy, k_y at the origin; for other shapes
its error is the truncation of the polynomial over the window.

Free edge pose. The line through the free edge's corners (x = L, y = 0 and
y = W, mid-thickness) and the thickness direction at the edge centre give
the edge's frame: e_y' along the corner line, e_z' the thickness direction
made normal to it, e_x' = e_y' x e_z'. Its rotation from the reference
frame is written R = R_z(yaw) R_y(pitch) R_x(roll) (right-handed, about
the fixed axes z, y, x applied roll first): roll is the twist of the edge
about the plate axis, pitch its bending rotation (negative when the free end
moves toward +z), yaw its turn in plan. Position: the mid-point of the
corners. Units m, 1/m, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfaceCurvature:
    """Curvatures of a fitted surface at its window centre (module docstring), 1/m and rad.

    Attributes
    ----------
    kappa_x, kappa_y, kappa_xy : float
        Bending along X, along Y, and twist (1/m).
    kappa_1, kappa_2 : float
        Principal curvatures, kappa_1 >= kappa_2 (1/m).
    principal_angle : float
        Angle of the first principal direction from X in the reference plane (rad).
    rms : float
        Rms residual of the fit (m).
    points : int
        Points fitted.
    """

    kappa_x: float
    kappa_y: float
    kappa_xy: float
    kappa_1: float
    kappa_2: float
    principal_angle: float
    rms: float
    points: int


def _monomials(degree: int) -> list[tuple[int, int]]:
    return [(p, d - p) for d in range(degree + 1) for p in range(d, -1, -1)]


def fit_surface_curvature(reference_xy, current, centre, degree: int = 2) -> SurfaceCurvature:
    """Curvatures at ``centre`` of the polynomial surface fitted to a deformed material surface.

    Parameters
    ----------
    reference_xy : array_like
        Reference plan coordinates (n, 2) of the surface points, m.
    current : array_like
        Their current positions (n, 3), m.
    centre : tuple of float
        Reference point (X0, Y0) where the curvatures are evaluated, m.
    degree : int
        Total degree of the fitted polynomials (2 to 6).

    Returns
    -------
    SurfaceCurvature
        Curvatures in 1/m, angle in rad, rms in m.
    """
    if not 2 <= degree <= 6:
        raise ValueError(f"degree must be 2..6, got {degree}")
    X = np.asarray(reference_xy, dtype=float)
    R = np.asarray(current, dtype=float)
    # a direction with fewer than degree + 1 distinct lines cannot carry that degree: its
    # higher terms are left out (their derivatives taken as zero)
    lines = [len(np.unique(np.round(X[:, k] / (1e-9 * max(np.ptp(X), 1e-300))))) for k in (0, 1)]
    mons = [(p, q) for p, q in _monomials(degree) if p < lines[0] and q < lines[1]]
    if (1, 0) not in mons or (0, 1) not in mons:
        raise ValueError("a surface fit needs at least two distinct lines of points in each direction")
    if len(X) < len(mons):
        raise ValueError(f"a degree-{degree} surface fit needs at least {len(mons)} points, got {len(X)}")
    s = max(float(np.ptp(X[:, 0])), float(np.ptp(X[:, 1])), 1e-300) / 2.0
    xi, eta = (X[:, 0] - centre[0]) / s, (X[:, 1] - centre[1]) / s
    A = np.column_stack([xi**p * eta**q for p, q in mons])
    C, *_ = np.linalg.lstsq(A, R, rcond=None)  # (nmon, 3)
    rms = float(np.sqrt(np.mean(np.sum((A @ C - R) ** 2, axis=1))))
    c = {m: C[i] for i, m in enumerate(mons)}
    for m in ((2, 0), (1, 1), (0, 2)):
        c.setdefault(m, np.zeros(3))
    rX, rY = c[(1, 0)] / s, c[(0, 1)] / s
    rXX, rXY, rYY = 2.0 * c[(2, 0)] / s**2, c[(1, 1)] / s**2, 2.0 * c[(0, 2)] / s**2
    n = np.cross(rX, rY)
    n /= np.linalg.norm(n)
    a = np.array([[rX @ rX, rX @ rY], [rX @ rY, rY @ rY]])
    b = np.array([[n @ rXX, n @ rXY], [n @ rXY, n @ rYY]])
    S = np.linalg.solve(a, b)
    w, v = np.linalg.eig(S)
    w, v = np.real(w), np.real(v)
    k = int(np.argmax(w))
    ang = math.atan2(v[1, k], v[0, k])
    if ang <= -math.pi / 2:
        ang += math.pi
    elif ang > math.pi / 2:
        ang -= math.pi
    return SurfaceCurvature(
        kappa_x=float(b[0, 0] / a[0, 0]),
        kappa_y=float(b[1, 1] / a[1, 1]),
        kappa_xy=float(b[0, 1] / math.sqrt(a[0, 0] * a[1, 1])),
        kappa_1=float(w.max()),
        kappa_2=float(w.min()),
        principal_angle=float(ang),
        rms=rms,
        points=len(X),
    )


@dataclass(frozen=True)
class EdgePose:
    """Pose of the free edge (module docstring).

    Attributes
    ----------
    position : tuple of float
        Current mid-point of the corners (m).
    roll, pitch, yaw : float
        Rotation angles (rad), R = R_z(yaw) R_y(pitch) R_x(roll); roll is the twist.
    """

    position: tuple[float, float, float]
    roll: float
    pitch: float
    yaw: float


def edge_pose(corner_0, corner_1, bottom, top) -> EdgePose:
    """Pose of an edge from the current positions of its corners and of a thickness segment.

    Parameters
    ----------
    corner_0, corner_1 : array_like
        Current positions (3,) of the corners at y = 0 and y = W (mid-thickness), m.
    bottom, top : array_like
        Current positions (3,) of the bottom and top of the edge's thickness at its centre, m.

    Returns
    -------
    EdgePose
        Position in m, angles in rad.
    """
    c0, c1 = np.asarray(corner_0, float), np.asarray(corner_1, float)
    ey = c1 - c0
    ey /= np.linalg.norm(ey)
    t = np.asarray(top, float) - np.asarray(bottom, float)
    ez = t - (t @ ey) * ey
    ez /= np.linalg.norm(ez)
    ex = np.cross(ey, ez)
    Rm = np.column_stack([ex, ey, ez])
    pitch = -math.asin(max(-1.0, min(1.0, Rm[2, 0])))
    roll = math.atan2(Rm[2, 1], Rm[2, 2])
    yaw = math.atan2(Rm[1, 0], Rm[0, 0])
    pos = 0.5 * (c0 + c1)
    return EdgePose((float(pos[0]), float(pos[1]), float(pos[2])), float(roll), float(pitch), float(yaw))


# ---------------------------------------------------------------------------- plate wrappers
def _nearest(levels: np.ndarray, value: float) -> float:
    u = np.unique(levels)
    return float(u[np.argmin(np.abs(u - value))])


def _full_plate_points(plate, idx: np.ndarray, u: np.ndarray):
    """Reference and current positions of vertices ``idx``, a half model mirrored to the full plate."""
    X = plate.mesh.p[:, idx].T
    x = X + u[idx]
    if not plate.half:
        return X, x
    Xm, xm = X.copy(), x.copy()
    yc = plate.centre_y
    Xm[:, 1] = 2 * yc - Xm[:, 1]
    xm[:, 1] = 2 * yc - xm[:, 1]
    keep = np.abs(X[:, 1] - yc) > 1e-9 * plate.width
    return np.vstack([X, Xm[keep]]), np.vstack([x, xm[keep]])


def surface_vertices(plate, surface: str = "mid") -> np.ndarray:
    """Elastomer vertices of the fitted surface.

    Parameters
    ----------
    plate : PlateMesh
    surface : str
        ``"mid"`` (the grid plane nearest the laminate mid-thickness ``z_mid``) or ``"top"``
        (the elastomer's top face).

    Returns
    -------
    numpy.ndarray
        Vertex indices.
    """
    m = plate.mesh
    el = np.unique(m.t[:, plate.regions["elastomer"]])
    z = m.p[2, el]
    if surface == "mid":
        level = _nearest(z, plate.z_mid)
    elif surface == "top":
        level = float(z.max())
    else:
        raise ValueError(f"surface must be 'mid' or 'top', got {surface!r}")
    return el[np.abs(z - level) <= 1e-9 * plate.thickness]


def grid_samples(reference_xy, current, window_box, n: int):
    """The current positions of a surface sampled on a regular ``n`` x ``n`` grid of
    reference points over ``window_box``, interpolated linearly (Delaunay triangles of
    the reference points) from the given points: a sampling that does not depend on
    where the mesh has its vertices.

    Parameters
    ----------
    reference_xy : array_like
        Reference plan coordinates (m, 2) of the surface points, m.
    current : array_like
        Their current positions (m, 3), m.
    window_box : tuple
        ``((x0, x1), (y0, y1))`` of the grid, m.
    n : int
        Grid points per direction (>= 3).

    Returns
    -------
    tuple of numpy.ndarray
        Grid reference points (n*n, 2) and their interpolated current positions (n*n, 3), m.
    """
    from scipy.interpolate import LinearNDInterpolator

    if n < 3:
        raise ValueError(f"a sampling grid needs at least 3 points per direction, got {n}")
    X = np.asarray(reference_xy, dtype=float)
    (x0, x1), (y0, y1) = window_box
    gx, gy = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n), indexing="ij")
    G = np.column_stack([gx.ravel(), gy.ravel()])
    values = LinearNDInterpolator(X, np.asarray(current, dtype=float))(G)
    if not np.all(np.isfinite(values)):
        raise ValueError("the sampling grid reaches outside the surface's points")
    return G, values


def plate_surface_curvature(
    plate,
    vertex_displacement,
    window=((0.25, 0.75), (0.25, 0.75)),
    surface: str = "mid",
    degree: int = 2,
    sampling: str = "vertices",
    grid_points: int = 81,
) -> SurfaceCurvature:
    """:func:`fit_surface_curvature` of a plate over a window of its plan.

    Parameters
    ----------
    plate : PlateMesh
    vertex_displacement : array_like
        (n_vertices, 3) in m.
    window : pair of pairs of float
        (x fractions of L, y fractions of W); the curvatures are evaluated at its centre.
        A window holding fewer than three grid lines in a direction is widened to the
        whole plate in that direction.
    surface : str
        ``"mid"`` or ``"top"`` (:func:`surface_vertices`).
    degree : int
        Degree of the fit.
    sampling : str
        ``"vertices"``: fit the mesh vertices in the window, each with equal weight (a
        mesh refined in places weighs those places more); ``"grid"``: fit the surface
        interpolated onto a regular ``grid_points`` x ``grid_points`` grid over the
        window (:func:`grid_samples`), the same sampling on every mesh.
    grid_points : int
        Points per direction of the ``"grid"`` sampling.

    Returns
    -------
    SurfaceCurvature
    """
    if sampling not in ("vertices", "grid"):
        raise ValueError(f"sampling must be 'vertices' or 'grid', got {sampling!r}")
    u = np.asarray(vertex_displacement, dtype=float)
    X, x = _full_plate_points(plate, surface_vertices(plate, surface), u)
    (fx0, fx1), (fy0, fy1) = window
    L, W = plate.length, plate.width
    tol = 1e-9 * max(L, W)
    in_x = (X[:, 0] >= fx0 * L - tol) & (X[:, 0] <= fx1 * L + tol)
    in_y = (X[:, 1] >= fy0 * W - tol) & (X[:, 1] <= fy1 * W + tol)
    # a window narrower than three grid lines takes the whole plate in that direction
    if len(np.unique(np.round(X[in_x, 0] / tol))) < 3:
        in_x[:] = True
    if len(np.unique(np.round(X[in_y, 1] / tol))) < 3:
        in_y[:] = True
    sel = in_x & in_y
    centre = (0.5 * (fx0 + fx1) * L, 0.5 * (fy0 + fy1) * W)
    if sampling == "grid":
        box = tuple((float(X[sel, k].min()), float(X[sel, k].max())) for k in (0, 1))
        G, g = grid_samples(X[:, :2], x, box, grid_points)
        return fit_surface_curvature(G, g, centre, degree)
    return fit_surface_curvature(X[sel, :2], x[sel], centre, degree)


def plate_edge_pose(plate, vertex_displacement) -> EdgePose:
    """:func:`edge_pose` of the plate's free edge (x = L).

    Parameters
    ----------
    plate : PlateMesh
    vertex_displacement : array_like
        (n_vertices, 3) in m.

    Returns
    -------
    EdgePose
    """
    u = np.asarray(vertex_displacement, dtype=float)
    m = plate.mesh
    el = np.unique(m.t[:, plate.regions["elastomer"]])
    L = plate.length
    tol = 1e-9 * max(L, plate.width)
    edge = el[np.abs(m.p[0, el] - L) <= tol]
    X, x = _full_plate_points(plate, edge, u)
    zmid = _nearest(X[:, 2], plate.z_mid)
    on = np.abs(X[:, 2] - zmid) <= 1e-9 * plate.thickness
    c0 = x[on][np.argmin(X[on, 1])]
    c1 = x[on][np.argmax(X[on, 1])]
    yc = _nearest(X[:, 1], 0.5 * plate.width)
    line = np.abs(X[:, 1] - yc) <= tol
    bottom = x[line][np.argmin(X[line, 2])]
    top = x[line][np.argmax(X[line, 2])]
    return edge_pose(c0, c1, bottom, top)
