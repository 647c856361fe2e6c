"""The bend-twist surface fit and the free-edge pose on shapes whose answer is known (docs/protocols.md §7.7)."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from deafem.measure.bend_twist import edge_pose, fit_surface_curvature


def grid(n=9, half=5e-3):
    g = np.linspace(-half, half, n)
    X, Y = np.meshgrid(g, g)
    return np.column_stack([X.ravel(), Y.ravel()])


@pytest.mark.parametrize("kx, kxy, ky", [(80.0, 0.0, 0.0), (30.0, -12.0, 5.0), (0.0, 25.0, 0.0), (-40.0, 7.0, 60.0)])
def test_exact_quadratic_surface_is_recovered(kx, kxy, ky, verification):
    P = grid()
    z = 0.5 * kx * P[:, 0] ** 2 + kxy * P[:, 0] * P[:, 1] + 0.5 * ky * P[:, 1] ** 2
    cur = np.column_stack([P, z])
    c = fit_surface_curvature(P, cur, (0.0, 0.0), degree=2)
    err = max(abs(c.kappa_x - kx), abs(c.kappa_xy - kxy), abs(c.kappa_y - ky)) / max(abs(kx), abs(kxy), abs(ky))
    verification(
        "bend-twist surface fit of an exact quadratic surface",
        "kappa_x, kappa_xy, kappa_y (max relative error)",
        err,
        tolerance=1e-10,
        doc="protocols.md §7.7",
    )
    assert err < 1e-10
    H = np.array([[kx, kxy], [kxy, ky]])
    w, v = np.linalg.eigh(H)
    assert c.kappa_1 == pytest.approx(w[1], rel=1e-10) and c.kappa_2 == pytest.approx(w[0], rel=1e-10, abs=1e-9)
    if abs(w[1] - w[0]) > 1e-9:
        ang = math.atan2(v[1, 1], v[0, 1])
        assert math.isclose(math.tan(c.principal_angle), math.tan(ang), rel_tol=1e-8, abs_tol=1e-8)
    # a rigid motion of the whole surface changes nothing
    R = Rotation.from_euler("zyx", [0.3, -0.4, 0.2]).as_matrix()
    moved = cur @ R.T + np.array([1e-3, -2e-3, 3e-3])
    m = fit_surface_curvature(P, moved, (0.0, 0.0), degree=2)
    assert abs(m.kappa_xy - c.kappa_xy) < 1e-8 * max(abs(kx), abs(kxy), abs(ky))
    assert abs(m.kappa_x - c.kappa_x) < 1e-8 * max(abs(kx), abs(kxy), abs(ky))


def test_bent_cylinder_within_the_truncation_error(verification):
    """r = (R sin(X/R), Y, R (1 - cos(X/R))): curvature 1/R along X, none along Y, no twist. The
    quadratic fit over a window of half-width h errs by O((h/R)^2); a quartic by O((h/R)^4)."""
    Rr = 0.02  # 50 1/m
    P = grid(13, 5e-3)
    cur = np.column_stack([Rr * np.sin(P[:, 0] / Rr), P[:, 1], Rr * (1 - np.cos(P[:, 0] / Rr))])
    errs = {}
    for degree in (2, 4):
        c = fit_surface_curvature(P, cur, (0.0, 0.0), degree=degree)
        errs[degree] = abs(c.kappa_x * Rr - 1)
        assert abs(c.kappa_y) < 1e-9 and abs(c.kappa_xy) < 1e-9
    h = 5e-3 / Rr
    verification(
        "bend-twist surface fit of a bent cylinder, window half-width 0.25 R",
        "kappa_x relative error, quadratic fit",
        errs[2],
        tolerance=h**2,
        doc="protocols.md §7.7",
    )
    assert errs[2] < h**2 and errs[4] < h**4 and errs[4] < 0.05 * errs[2]


def test_edge_pose_of_a_rotated_edge():
    R = Rotation.from_euler("ZYX", [0.2, -0.5, 0.3]).as_matrix()  # R_z(yaw) R_y(pitch) R_x(roll)
    shift = np.array([25e-3, 1e-3, 4e-3])
    pt = lambda y, z: R @ np.array([0.0, y, z]) + shift
    pose = edge_pose(pt(-5e-3, 0.0), pt(5e-3, 0.0), pt(0.0, -1e-4), pt(0.0, 1e-4))
    assert (pose.yaw, pose.pitch, pose.roll) == pytest.approx((0.2, -0.5, 0.3), abs=1e-12)
    assert pose.position == pytest.approx(tuple(shift), abs=1e-15)


def test_grid_sampling_makes_the_fit_independent_of_where_the_vertices_lie():
    """A twisted, non-quadratic surface w = k X Y + c X^4 / (4 s^2) (its quartic term
    biases a quadratic fit by where the points lie) sampled at the vertices of a uniform
    and of a strongly graded grid: the vertex fits differ, the fits of the surface
    interpolated onto one regular grid agree to the interpolation error."""
    from deafem.measure.bend_twist import grid_samples

    s, k, c = 5e-3, 40.0, 400.0
    w = lambda X, Y: k * X * Y + c * X**4 / (4 * s**2)
    uniform, t = np.linspace(-s, s, 41), np.linspace(-1, 1, 41)
    graded = s * np.sign(t) * t**2  # crowded at X = 0
    fits = {}
    for name, xs in (("uniform", uniform), ("graded", graded)):
        gx, gy = np.meshgrid(xs, uniform[::2], indexing="ij")
        P = np.column_stack([gx.ravel(), gy.ravel()])
        cur = np.column_stack([P, w(P[:, 0], P[:, 1])])
        vert = fit_surface_curvature(P, cur, (0.0, 0.0))
        G, g = grid_samples(P, cur, ((-s, s), (-s, s)), 81)
        grid_fit = fit_surface_curvature(G, g, (0.0, 0.0))
        fits[name] = (vert, grid_fit)
    (vu, gu), (vg, gg) = fits["uniform"], fits["graded"]
    # measured: vertex fits 179.6 / 168.3 1/m, grid fits 176.0 / 177.3 1/m
    assert abs(vu.kappa_x - vg.kappa_x) > 0.05 * abs(vu.kappa_x)  # the vertices decide the vertex fit
    assert abs(gu.kappa_x - gg.kappa_x) < 0.01 * abs(gu.kappa_x)
    assert abs(gu.kappa_xy - gg.kappa_xy) < 1e-3 * k and abs(gu.kappa_xy - k) < 1e-2 * k
    with pytest.raises(ValueError, match="outside"):
        grid_samples(P, cur, ((-2 * s, s), (-s, s)), 9)
