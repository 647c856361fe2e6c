"""The compiled (numba) fused neo-Hookean kernel gives the NumPy kernel's numbers.

Both kernels evaluate the same plate (a 1-cell laminate with one stiff strip,
hybrid elastomer with condensed pressure, displacement-formulation strip) at a
deformed state under a field; energy, residual, field derivative, round-off
scale and assembled tangent agree to 1e-13 relative. Saddle-point (K = inf)
and displacement formulations on a distorted box, the residual-only path, the
non-fused materials (which keep the NumPy path) and the det F <= 0 check are
covered too.
"""

import numpy as np
import pytest
from fem_helpers import distorted_box

from deafem.fem.problem import Loads, Problem, Region
from deafem.fem.space import HexSpace
from deafem.materials import Gent, IdealDielectric, Material, NeoHookean, elastomer, tape
from deafem.mesh import build_layered_plate
from deafem.plate import plate_problem

pytest.importorskip("numba")

TOL = 1e-13


def _small_plate():
    return build_layered_plate(
        {
            "length": 4e-3,
            "width": 3e-3,
            "active_length": 3e-3,
            "active_width": 2e-3,
            "cells": 1,
            "element_size": 1e-3,
            "edge_element_size": 0.5e-3,
            "stiffeners": {"kind": "strips", "count": 1, "width": 1e-3},
        }
    )


def _deformed(problem, rng, kappa=40.0, twist=5.0, pressure=2e3):
    """A bent, twisted and stretched state (large rotations), small noise, nonzero pressures."""
    x_, y_, z_ = problem.space.node_coords
    u = np.zeros((3, x_.size))
    u[0] = -kappa * x_ * z_ + 0.02 * x_
    u[1] = 0.01 * y_ - twist * x_ * z_
    u[2] = 0.5 * kappa * x_**2 + twist * x_ * y_
    u += 1e-8 * rng.standard_normal(u.shape)
    return problem.compose(u.T.reshape(-1), pressure * rng.standard_normal(problem.n - problem.n_u))


def _compare(a, b):
    """Relative differences of two evaluations of the same state."""
    Ka, Kb = a.tangent, b.tangent
    assert (Ka.indptr == Kb.indptr).all() and (Ka.indices == Kb.indices).all()
    out = {
        "energy": abs(a.energy - b.energy) / abs(a.energy),
        "residual": np.abs(a.residual - b.residual).max() / a.force_scale,
        "force_scale": abs(a.force_scale - b.force_scale) / a.force_scale,
        "internal_force": np.abs(a.internal_force - b.internal_force).max() / a.force_scale,
        "tangent": np.abs(Ka.data - Kb.data).max() / np.abs(Ka.data).max(),
        "mechanical_energy": abs(a.energy_parts["mechanical"] - b.energy_parts["mechanical"]) / abs(a.energy),
    }
    for c, v in a.dr_ds.items():
        out[f"dr_ds[{c}]"] = np.abs(v - b.dr_ds[c]).max() / np.abs(v).max()
    return out


def _pair(build):
    numpy_problem, numba_problem = build("numpy"), build("numba")
    assert not any(k.compiled for k in numpy_problem.kernels)
    return numpy_problem, numba_problem


def test_numba_kernel_equals_numpy_on_a_plate(rng):
    plate = _small_plate()
    pa, pb = _pair(lambda kernel: plate_problem(plate, elastomer(), tape(), kernel=kernel))
    assert all(k.compiled for k in pb.kernels)
    assert {k.formulation for k in pb.kernels} == {"hybrid", "displacement"}
    x = _deformed(pa, rng)
    loads = Loads(s={"field": (20e6) ** 2})
    a, b = pa.evaluate(x, loads), pb.evaluate(x, loads)
    err = _compare(a, b)
    assert max(err.values()) < TOL, err
    assert a.tangent.nnz > 0 and np.abs(a.dr_ds["field"]).max() > 0
    # the residual-only call gives the same residual
    r = pb.evaluate(x, loads, tangent=False)
    assert r.tangent is None
    assert np.abs(r.residual - a.residual).max() / a.force_scale < TOL


@pytest.mark.parametrize("case", ["mixed", "displacement"])
def test_numba_kernel_equals_numpy_on_a_distorted_box(rng, case):
    space = HexSpace(distorted_box((2, 2, 2)), "hex20")
    active = Material(NeoHookean(3e4, np.inf if case == "mixed" else 3e7), IdealDielectric(3.21), "active")
    stiff = Material(NeoHookean(1e6, 2e6), None, "stiff")
    zc = space.mesh.p[2, space.mesh.t].mean(axis=0)
    low, high = np.nonzero(zc < 0.5e-3)[0], np.nonzero(zc >= 0.5e-3)[0]
    form = "hybrid" if case == "mixed" else "displacement"
    fixed = space.dofs_of(space.nodes_where(lambda x, y, z: x < 1e-12))

    def build(kernel):
        regions = [
            Region("active", low, active, form, channel="field", direction=(0.0, 0.6, 0.8)),
            Region("stiff", high, stiff, "displacement"),
        ]
        return Problem(space, regions, fixed, symmetric=True, kernel=kernel)

    pa, pb = _pair(build)
    if case == "mixed":
        assert pb.n_p > 0
    x = _deformed(pa, rng, kappa=200.0, twist=50.0)
    loads = Loads(s={"field": (30e6) ** 2})
    err = _compare(pa.evaluate(x, loads), pb.evaluate(x, loads))
    assert max(err.values()) < TOL, err


def test_other_materials_keep_the_numpy_path():
    space = HexSpace(distorted_box((1, 1, 1)), "hex20")
    gent = Material(Gent(3e4, 100.0, 3e7), IdealDielectric(3.21), "gent")
    problem = Problem(space, [Region("all", np.arange(space.nel), gent, "hybrid", channel="field")], [], kernel="numba")
    assert not problem.kernels[0].compiled


def test_numba_kernel_rejects_an_inverted_element(rng):
    plate = _small_plate()
    problem = plate_problem(plate, elastomer(), tape(), kernel="numba")
    x = problem.initial_state()
    x[: problem.n_u] = 1e-2 * rng.standard_normal(problem.n_u)  # far beyond the element size
    with pytest.raises(FloatingPointError, match="Jacobian"):
        problem.evaluate(x, Loads(s={"field": 1e12}))


def test_unknown_kernel_is_refused():
    space = HexSpace(distorted_box((1, 1, 1)), "hex20")
    with pytest.raises(ValueError, match="kernel"):
        Problem(space, [Region("all", np.arange(space.nel), elastomer(), "hybrid")], [], kernel="fortran")
