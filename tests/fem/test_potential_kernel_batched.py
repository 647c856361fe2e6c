"""The batched u-phi kernel (matrix products on the space's gradient layouts) computes what the plain
element-by-element contraction of docs/formulation.md §3.10 gives: energy, residual and every tangent
block equal a small ``einsum`` reference implementation, kept here, to round-off (1e-12 relative) on a
random state of a distorted mesh, for both formulations, every element and a passive region."""

import numpy as np
import pytest
from fem_helpers import distorted_box

from deafem.fem.potential_kernel import PotentialKernel, coupling_tangent, half_tangent
from deafem.fem.space import HexSpace
from deafem.materials import IdealDielectric, Material, MooneyRivlin, elastomer, tape
from deafem.materials.kinematics import det_and_inv_transpose, outer, outer_crossed

FIELD = 1.5e7  # V/m


def _reference(k: PotentialKernel, u: np.ndarray, phi: np.ndarray):
    """Energy, element residuals and tangents by direct ``einsum`` contractions over all elements."""
    sp, solid, diel = k.space, k.material.solid, k.material.dielectric
    ne, nb, nq = len(k.elems), sp.nb, sp.nq
    G, w = sp.G[k.elems], sp.w[k.elems]
    F = np.einsum("eai,eqaJ->iJeq", u[sp.edofs[k.elems]].reshape(ne, nb, 3), G)
    for i in range(3):
        F[i, i] += 1.0
    E0 = -np.einsum("ea,eqaK->Keq", phi[sp.element_nodes[k.elems]], G).reshape(3, -1)
    F = F.reshape(3, 3, -1)
    Kc = 0.0
    if k.hybrid:
        J, H = det_and_inv_transpose(F)
        Q = k.Q
        g = np.einsum("eq,qm->em", (J.reshape(ne, nq) - 1.0) * w, Q)
        pe = solid.K * np.einsum("emn,en->em", k.Minv, g)
        pv = (pe @ Q.T).reshape(-1)
        psi = solid.iso_energy(F) + np.repeat(0.5 * np.sum(pe * g, axis=1) / w.sum(axis=1), nq)
        P = solid.iso_stress(F, J, H) + pv * J * H
        A = solid.iso_tangent(F, J, H) + pv * J * (outer(H, H) - outer_crossed(H, H))
        D = np.einsum("iJeq,eqaJ,eq->eqai", (J * H).reshape(3, 3, ne, nq), G, w).reshape(ne, nq, 3 * nb)
        B = np.einsum("qm,eqx->emx", Q, D)
        Kc = solid.K * np.einsum("emx,emn,eny->exy", B, k.Minv, B)
    else:
        psi, P, A = solid.energy(F), solid.stress(F), solid.tangent(F)
    D0 = np.zeros((3, F.shape[-1]))
    dP = np.zeros((3, 3, 3, F.shape[-1]))
    dD = np.zeros((3, 3, F.shape[-1]))
    if diel is not None:
        psi, P, A = psi + diel.energy(F, E0), P + diel.stress(F, E0), A + diel.tangent(F, E0)
        D0, dP, dD = coupling_tangent(F, E0, diel.eps)
    sh = (ne, nq)
    res_u = np.einsum("iJeq,eq,eqaJ->eai", P.reshape(3, 3, *sh), w, G).reshape(ne, 3 * nb)
    res_p = np.einsum("Keq,eq,eqaK->ea", D0.reshape(3, *sh), w, G)
    Kuu = np.einsum("eqaJ,iJkLeq,eq,eqbL->eaibk", G, A.reshape(3, 3, 3, 3, *sh), w, G, optimize=True)
    Kup = -np.einsum("eqaJ,iJKeq,eq,eqbK->eaib", G, dP.reshape(3, 3, 3, *sh), w, G, optimize=True)
    Kpp = -np.einsum("eqaK,KLeq,eq,eqbL->eab", G, dD.reshape(3, 3, *sh), w, G, optimize=True)
    Kuu = Kuu.reshape(ne, 3 * nb, 3 * nb) + Kc
    Kup = Kup.reshape(ne, 3 * nb, nb)
    K = np.block([[Kuu, Kup], [Kup.transpose(0, 2, 1), Kpp]])
    return float(w.reshape(-1) @ psi), np.concatenate([res_u, res_p], axis=1), K


@pytest.mark.parametrize(
    "element, formulation, solid, passive",
    [("hex20", "hybrid", "neo_hookean", False), ("hex20", "displacement", "neo_hookean", False),
     ("hex8", "hybrid", "neo_hookean", False), ("hex27", "hybrid", "mooney_rivlin", False),
     ("hex20", "displacement", "mooney_rivlin", False), ("hex20", "displacement", "neo_hookean", True)],
)  # fmt: skip
def test_batched_kernel_equals_the_einsum_reference(rng, element, formulation, solid, passive):
    space = HexSpace(distorted_box(n=(3, 2, 2)), element)
    mat = elastomer(3e4, K=3e7)
    if solid == "mooney_rivlin":
        mat = Material(MooneyRivlin(1e4, 5e3, 3e7), IdealDielectric(3.21))
    if passive:
        mat = tape(1e6, 0.3)
    # all 12 elements, and every other one (a region whose element numbering has gaps)
    elems = np.arange(space.mesh.t.shape[1])
    N = space.nnodes
    u = 1e-5 * rng.standard_normal(3 * N)
    phi = -FIELD * space.node_coords[2] + 2e3 * rng.standard_normal(N)
    for sub in (elems, elems[::2]):
        k = PotentialKernel(space, sub, mat, formulation)
        out = k.evaluate(u, phi)
        energy, res, K = _reference(k, u, phi)
        assert out.energy == pytest.approx(energy, rel=1e-12)
        assert np.abs(out.residual - res).max() <= 1e-12 * np.abs(res).max()
        for rows, cols in ((slice(None, 3 * space.nb),) * 2, (slice(None, 3 * space.nb), slice(3 * space.nb, None)),
                           (slice(3 * space.nb, None),) * 2):  # fmt: skip
            ref = K[:, rows, cols]
            scale = np.abs(ref).max()
            if passive and scale == 0.0:
                assert not np.any(out.tangent[:, rows, cols])
                continue
            assert np.abs(out.tangent[:, rows, cols] - ref).max() <= 1e-12 * scale
        nu = 3 * space.nb
        assert np.array_equal(out.tangent[:, nu:, :nu], out.tangent[:, :nu, nu:].transpose(0, 2, 1))
        # the residual alone (no tangent) is the same
        assert np.array_equal(k.evaluate(u, phi, tangent=False).residual, out.residual)


def test_many_chunks_equal_the_reference(rng):
    """A mesh with more elements than one chunk, evaluated on the kernel's threads."""
    space = HexSpace(distorted_box(n=(5, 4, 2)), "hex20")
    k = PotentialKernel(space, np.arange(space.mesh.t.shape[1]), elastomer(3e4, K=3e7), "hybrid")
    assert len(k.elems) > 32
    N = space.nnodes
    u = 1e-5 * rng.standard_normal(3 * N)
    phi = -FIELD * space.node_coords[2] + 2e3 * rng.standard_normal(N)
    out = k.evaluate(u, phi)
    energy, res, K = _reference(k, u, phi)
    assert out.energy == pytest.approx(energy, rel=1e-12)
    assert np.abs(out.residual - res).max() <= 1e-12 * np.abs(res).max()
    assert np.abs(out.tangent - K).max() <= 1e-12 * np.abs(K).max()


def test_half_tangent_is_half_of_the_materials_tangent(rng):
    """``S + S^T`` (major transpose) of the fused half tangent equals the solid's plus the ideal
    dielectric's tangent of :mod:`deafem.materials`, with and without the field."""
    mat = elastomer(3e4, K=3e7)
    F = np.eye(3)[:, :, None] + 0.1 * rng.standard_normal((3, 3, 20))
    E0 = FIELD * rng.standard_normal((3, 20))
    J, H = det_and_inv_transpose(F)
    pv = mat.solid.dU(J)
    a_hh, a_hx = mat.solid.d2U(J) * J * J + pv * J, pv * J
    for field in (None, E0):
        S = half_tangent(F, J, H, mat.solid.mu, a_hh, a_hx, field, mat.dielectric.eps)
        A = mat.solid.tangent(F) + (mat.dielectric.tangent(F, field) if field is not None else 0.0)
        assert np.abs(S + S.transpose(2, 3, 0, 1, 4) - A).max() <= 1e-12 * np.abs(A).max()
