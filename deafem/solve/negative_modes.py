"""Physical and spurious negative eigenvalues of a tangent.

Mixed u-p elements at finite strain can have negative eigenvalues that the
continuum does not (Auricchio et al., Comput. Mech. 2013): a deformation whose
pointwise volume change is orthogonal to the element's pressure space costs no
volumetric energy in the hybrid element, and a compressive stress can make its
energy negative. deafem's hybrid hex20 shows them at compressed free faces when
the elements are long in a direction the deformation may vary in (one thick
element layer through a plane-strain model; docs/formulation.md §3.7).

:func:`classify_negative_modes` classifies the negative eigenvalues of a state:

1. the **count** (:func:`~deafem.solve.stability.trusted_negative_count` of the
   state's own tangent);
2. the **cross-check**: the displacement formulation's tangent at the same
   deformation and stress (the hybrid tangent with its projected volumetric
   stiffness replaced by a pointwise one of bulk modulus
   ``K_c = min(K, CHECK_BULK_RATIO mu)``; :mod:`deafem.fem.volumetric`) and
   its negative eigenvalues;
3. when the cross-check finds fewer, the **modes** (the lowest eigenvectors of
   both tangents) and, per hybrid mode: its Rayleigh wavelength against the
   element size, the share of its deformation energy ``int |grad phi|^2`` in
   the outermost element layer (elements on a free face) and in its largest
   element, the share of its pointwise volume change the pressure space does not
   see, and its overlap with the cross-check's negative subspace.

A mode is **spurious** when the cross-check does not reproduce it (overlap
below ``OVERLAP``) and it is suspicious by its shape (mesh-scale, confined to the
outer layer or to single elements, or mostly a hidden volume change); every
other negative eigenvalue is physical. Stability verdicts (branch switching,
bifurcations, bistability) use the physical count.
"""

from __future__ import annotations

import logging
import math
import weakref
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..fem.volumetric import pointwise_volumetric_difference
from ..materials.kinematics import det_and_inv_transpose
from .linear import PardisoSolver, pardiso_available
from .stability import InertiaCount, constrained_eigenpairs, lowest_eigenpairs, trusted_negative_count

log = logging.getLogger(__name__)

#: K_c / mu of the cross-check's pointwise volumetric stiffness (K_c = min(K, ratio mu))
CHECK_BULK_RATIO = 10.0
#: a hybrid mode whose squared projection on the cross-check's negative subspace is below this is not reproduced
OVERLAP = 0.5
#: suspicious shapes: outer-layer energy share (with that layer at most LAYER_VOLUME of the volume),
#: single-element share, wavelength in element sizes, share of the volume change hidden from the pressure
LAYER_SHARE = 0.8
LAYER_VOLUME = 0.5
ELEMENT_SHARE = 0.25
WAVELENGTH_ELEMENTS = 2.5
HIDDEN_VOLUME = 0.5
#: modes computed per state at most (the rest of a larger count stays physical)
MAX_MODES = 12


@dataclass
class ModeReport:
    """One negative eigenvalue's mode and the measures it is classified by.

    Attributes
    ----------
    eigenvalue : float
        N/m.
    wavelength_elements : float
        Rayleigh wavelength ``2 pi sqrt(int |phi|^2 / int |grad phi|^2)`` over the
        energy-weighted element size (cube root of the element volume).
    layer_share : float
        Share of ``int |grad phi|^2`` in the elements on a free face.
    layer_volume : float
        Volume fraction of those elements.
    element_share : float
        Largest share of one element.
    hidden_volume : float
        Pointwise volume change orthogonal to the element pressure space,
        ``int (J H : grad phi)_perp^2``, relative to ``int |grad phi|^2`` over the
        hybrid regions (0 without them).
    overlap : float
        Squared norm of the projection of the (unit) mode on the cross-check's
        negative subspace.
    suspicious : bool
        Whether its shape is one of the suspicious ones.
    spurious : bool
        The verdict.
    """

    eigenvalue: float
    wavelength_elements: float
    layer_share: float
    layer_volume: float
    element_share: float
    hidden_volume: float
    overlap: float
    suspicious: bool
    spurious: bool

    def as_dict(self) -> dict:
        """JSON-ready values."""
        return {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v)) for k, v in vars(self).items()}


@dataclass
class StabilityVerdict:
    """The negative eigenvalues of one state, classified.

    Attributes
    ----------
    negative : int or None
        All negative eigenvalues (trusted count; None if unknown).
    physical : int or None
        The physical ones (the count stability verdicts use).
    spurious : int
        The spurious ones.
    check_negative : int or None
        Negative eigenvalues of the displacement-formulation cross-check (None
        when not computed: no negative eigenvalue, or no hybrid region).
    count : InertiaCount
        How ``negative`` was obtained.
    modes : list of ModeReport
        The classified modes (empty when the cross-check reproduced every one).
    """

    negative: int | None
    physical: int | None
    spurious: int = 0
    check_negative: int | None = None
    count: InertiaCount | None = None
    modes: list = field(default_factory=list)

    def as_dict(self) -> dict:
        """JSON-ready summary."""
        c = self.count
        return {
            "negative_eigenvalues": self.negative,
            "physical": self.physical,
            "spurious": self.spurious,
            "cross_check_negative": self.check_negative,
            "count_source": None if c is None else c.source,
            "perturbed_pivots": 0 if c is None else c.perturbed_pivots,
            "modes": [m.as_dict() for m in self.modes],
        }


def check_bulk_moduli(problem, ratio: float = CHECK_BULK_RATIO) -> dict[str, float]:
    """Bulk modulus (Pa) of the cross-check's pointwise term per hybrid region:
    ``min(K, ratio * mu)``."""
    out = {}
    for r, k in zip(problem.regions, problem.kernels):
        if k.mixed or k.local:
            sol = r.material.solid
            out[r.name] = min(sol.K, ratio * sol.mu)
    return out


def cross_check_tangent(
    problem, x: np.ndarray, loads, tangent: sp.csr_matrix, *, ratio: float = CHECK_BULK_RATIO
) -> sp.csr_matrix:
    """The displacement formulation's tangent at the state ``x``: the
    displacement block of the hybrid ``tangent`` (the problem's storage) with the
    projected volumetric stiffness replaced by the pointwise one of
    :func:`check_bulk_moduli`. Same storage as ``tangent``, ``(n_u, n_u)``, N/m."""
    u = problem.displacement(x, loads)
    diff = pointwise_volumetric_difference(problem, u, check_bulk_moduli(problem, ratio))
    Kuu = tangent[: problem.n_u, : problem.n_u]
    return (Kuu + (sp.triu(diff) if problem.symmetric else diff)).tocsr()


def has_hybrid_regions(problem) -> bool:
    """Whether any region of ``problem`` uses the hybrid formulation."""
    return any(k.mixed or k.local for k in problem.kernels)


def classify_negative_modes(
    problem,
    x: np.ndarray,
    loads,
    *,
    tangent: sp.csr_matrix | None = None,
    ratio: float = CHECK_BULK_RATIO,
    modes: bool = False,
    max_modes: int = MAX_MODES,
) -> StabilityVerdict:
    """Count and classify the negative eigenvalues of the tangent at the state ``x``.

    Parameters
    ----------
    problem : Problem
        The discrete problem.
    x : numpy.ndarray
        A converged state.
    loads : Loads
        Its loads.
    tangent : scipy.sparse.csr_matrix, optional
        The linear-system tangent at ``x`` (assembled if not given).
    ratio : float
        ``K_c / mu`` of the cross-check.
    modes : bool
        Compute and report the modes even when the cross-check reproduces
        every negative eigenvalue.
    max_modes : int
        Modes classified at most.

    Returns
    -------
    StabilityVerdict
    """
    if not pardiso_available():
        return StabilityVerdict(None, None)
    if tangent is None:
        tangent = problem.evaluate(x, loads, tangent=True).tangent
    solver = PardisoSolver(saddle_point=problem.n_p > 0)
    solver.factorize(tangent if problem.symmetric else sp.triu(tangent).tocsr())
    count = trusted_negative_count(solver, problem)
    n = count.negative
    verdict = StabilityVerdict(n, n, 0, None, count)
    if not n or not has_hybrid_regions(problem):
        return verdict
    Kc, m = _cross_check_count(problem, x, loads, tangent, ratio)
    verdict.check_negative = m
    if m is not None and m >= n and not modes:
        return verdict
    k = min(n, max_modes)
    values, vectors = negative_eigenpairs(
        lambda kk, sh: constrained_eigenpairs(tangent, problem, k=kk, shift=sh),
        k,
        _diagonal_scale(tangent, problem.n_u),
        problem.n_u,
    )
    basis = None
    if m:
        km = min(m, max_modes)
        _, cvec = negative_eigenpairs(
            lambda kk, sh: lowest_eigenpairs(Kc, upper=problem.symmetric, k=kk, shift=sh),
            km,
            _diagonal_scale(Kc, problem.n_u),
            problem.n_u,
        )
        if cvec.size:
            basis, _ = np.linalg.qr(cvec)
    if len(values) < k:
        log.warning(
            "found %d of the %d negative eigenpairs; the other %d are counted physical", len(values), k, k - len(values)
        )
    geo = _geometry(problem)
    u = problem.displacement(x, loads)
    reports = []
    for j in range(len(values)):
        phi = vectors[: problem.n_u, j]
        phi = phi / np.linalg.norm(phi)
        ov = float(np.sum((basis.T @ phi) ** 2)) if basis is not None else 0.0
        reports.append(_report(problem, geo, u, phi, float(values[j]), ov))
    verdict.modes = reports
    verdict.spurious = sum(r.spurious for r in reports)
    verdict.physical = n - verdict.spurious
    return verdict


def _cross_check_count(problem, x, loads, tangent, ratio: float):
    """(tangent, negative eigenvalues) of the displacement-formulation cross-check at ``x``."""
    Kc = cross_check_tangent(problem, x, loads, tangent, ratio=ratio)
    cs = PardisoSolver()
    cs.factorize(Kc if problem.symmetric else sp.triu(Kc).tocsr())
    return Kc, trusted_negative_count(cs, _DisplacementOnly(problem)).negative


def state_stability(problem, x: np.ndarray, loads, *, ratio: float = CHECK_BULK_RATIO) -> dict:
    """The stability record of one state for a report: the negative eigenvalues of
    its tangent, classified (:func:`classify_negative_modes`), and the count of the
    displacement-formulation cross-check at the same state computed always, also
    when the hybrid tangent has none (a stable verdict then holds in both
    formulations).

    Parameters
    ----------
    problem : Problem
        The discrete problem.
    x : numpy.ndarray
        A converged state.
    loads : Loads
        Its loads.
    ratio : float
        ``K_c / mu`` of the cross-check (dimensionless).

    Returns
    -------
    dict
        ``negative``, ``physical``, ``spurious`` (ints or None when no inertia is
        available) and ``displacement_check_negative`` (int, or None without hybrid
        regions or PARDISO).
    """
    tangent = problem.evaluate(x, loads, tangent=True).tangent
    v = classify_negative_modes(problem, x, loads, tangent=tangent, ratio=ratio)
    check = v.check_negative
    if check is None and v.negative is not None and has_hybrid_regions(problem):
        _, check = _cross_check_count(problem, x, loads, tangent, ratio)
    return {
        "negative": v.negative,
        "physical": v.physical,
        "spurious": v.spurious,
        "displacement_check_negative": check,
    }


def _diagonal_scale(K: sp.csr_matrix, n_u: int) -> float:
    d = np.abs(K.diagonal()[:n_u])
    return float(np.median(d[d > 0])) if np.any(d > 0) else 1.0


def negative_eigenpairs(eigs, k: int, scale: float, n_u: int, tries: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``k`` negative eigenpairs from ``eigs(kk, shift)`` (the ``kk``
    eigenpairs nearest ``shift``): shift-invert about a shift just below zero and,
    while fewer than ``k`` distinct negative ones are found, about a lower shift.
    The ``kk`` eigenvalues returned are all those within their largest distance
    ``R`` from the shift, so the missing ones lie below ``shift - R``: the next
    shift is the lower of twice the lowest negative value found and
    ``shift - 2 R`` (a shift moved down by a fixed factor only could stay among
    small positive eigenvalues and never reach negative ones far below zero).
    Returns (values ascending, the vectors' first ``n_u`` entries, unit length,
    as columns)."""
    vals: list[float] = []
    vecs: list[np.ndarray] = []
    shift = -1e-8 * scale
    for _ in range(tries):
        ep = eigs(k + 2, shift)
        for v, phi in zip(ep.values, ep.vectors.T):
            if v >= 0:
                continue
            phi = phi[:n_u] / np.linalg.norm(phi[:n_u])
            if vecs:
                Q = np.array(vecs).T
                if np.linalg.norm(Q.T @ phi) > 0.7:  # already found (same eigenspace)
                    continue
            vals.append(float(v))
            vecs.append(phi)
        if len(vals) >= k:
            break
        reach = float(np.max(np.abs(np.asarray(ep.values) - shift))) if len(ep.values) else 0.0
        shift = min(2.0 * min(vals) if vals else 10.0 * shift, shift - 2.0 * reach)
    order = np.argsort(vals)[:k]
    V = np.array(vecs).T[:, order] if vecs else np.zeros((n_u, 0))
    return np.asarray(vals)[order], V


def mode_is_suspicious(problem, x: np.ndarray, loads, phi_u: np.ndarray) -> bool:
    """Whether a mode (over the displacement unknowns) of the state ``x`` has one of
    the shapes of a spurious mode (mesh-scale, confined to the outer layer or to
    single elements, mostly a volume change hidden from the pressure space)."""
    phi = np.asarray(phi_u, dtype=float)
    phi = phi / np.linalg.norm(phi)
    return _report(problem, _geometry(problem), problem.displacement(x, loads), phi, 0.0, 1.0).suspicious


class _DisplacementOnly:
    """A stand-in problem without global pressures (for counting the cross-check)."""

    n_p = 0

    def __init__(self, problem):
        self.n_u = problem.n_u
        self.n_sys = problem.n_u
        self.symmetric = problem.symmetric


@dataclass
class _Geometry:
    layer: np.ndarray  # bool per element: on a free face
    size: np.ndarray  # cube root of the element volume, m
    volume: np.ndarray  # element volume, m^3


_GEOMETRY: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _geometry(problem) -> _Geometry:
    """Outer element layer (elements with a facet on a free boundary face: a
    boundary facet whose vertices are not all held, fixed or tied, in the
    direction of its normal) and element sizes; cached per problem."""
    g = _GEOMETRY.get(problem)
    if g is not None:
        return g
    space = problem.space
    mesh = space.mesh
    held = np.zeros(space.ndof, dtype=bool)
    held[np.asarray(problem.fixed, dtype=np.int64)] = True
    held[np.asarray(problem.tied, dtype=np.int64)] = True
    bf = mesh.boundary_facets()
    verts = mesh.facets[:, bf]  # (4, nbf) mesh vertices, in cyclic order
    P = mesh.p[:, verts]  # (3, 4, nbf)
    normal = np.cross((P[:, 2] - P[:, 0]).T, (P[:, 3] - P[:, 1]).T)  # (nbf, 3)
    comp = np.argmax(np.abs(normal), axis=1)
    vnodes = space.vertex_nodes[verts]  # (4, nbf) scalar nodes
    free = ~np.all(held[3 * vnodes + comp[None, :]], axis=0)
    layer = np.zeros(space.nel, dtype=bool)
    layer[mesh.f2t[0, bf[free]]] = True
    volume = space.w.sum(axis=1)
    g = _Geometry(layer=layer, size=np.cbrt(volume), volume=volume)
    _GEOMETRY[problem] = g
    return g


def _report(problem, geo: _Geometry, u: np.ndarray, phi_u: np.ndarray, value: float, overlap: float) -> ModeReport:
    space = problem.space
    v = problem.expand_increment(phi_u)
    ve = v[space.edofs].reshape(space.nel, space.nb, 3)
    grad = np.einsum("eai,eqaJ->eqiJ", ve, space.G)  # (e, q, i, J)
    g2 = np.einsum("eqiJ,eqiJ,eq->e", grad, grad, space.w)
    # |phi|^2 per element with the quadrature of the element (shape functions at the points)
    Nq = _shape_values(space)  # (q, a)
    vq = np.einsum("qa,eai->eqi", Nq, ve)
    v2 = np.einsum("eqi,eqi,eq->e", vq, vq, space.w)
    total = float(g2.sum())
    share = g2 / total if total > 0 else np.zeros_like(g2)
    wavelength = 2 * math.pi * math.sqrt(float(v2.sum()) / total) if total > 0 else math.inf
    h = float(share @ geo.size)
    layer_share = float(share[geo.layer].sum())
    layer_volume = float(geo.volume[geo.layer].sum() / geo.volume.sum())
    hidden = _hidden_volume_share(problem, u, ve)
    lam_h = wavelength / h if h > 0 else math.inf
    suspicious = (
        (layer_share >= LAYER_SHARE and layer_volume <= LAYER_VOLUME)
        or float(share.max()) >= ELEMENT_SHARE
        or lam_h <= WAVELENGTH_ELEMENTS
        or hidden >= HIDDEN_VOLUME
    )
    return ModeReport(
        eigenvalue=value,
        wavelength_elements=lam_h,
        layer_share=layer_share,
        layer_volume=layer_volume,
        element_share=float(share.max()),
        hidden_volume=hidden,
        overlap=overlap,
        suspicious=bool(suspicious),
        spurious=bool(suspicious and overlap < OVERLAP),
    )


_SHAPES: dict = {}


def _shape_values(space) -> np.ndarray:
    """Shape-function values at the quadrature points, (q, a) (the same on every element)."""
    key = (space.element, space.nq)
    if key not in _SHAPES:
        b = space.basis
        _SHAPES[key] = np.stack([np.array(b.basis[a][0])[0] for a in range(space.nb)], axis=1)
    return _SHAPES[key]


def _hidden_volume_share(problem, u: np.ndarray, ve: np.ndarray) -> float:
    """The mode's pointwise volume change that the element pressure space does not
    see, ``int (J H : grad phi - its projection)^2``, relative to its deformation
    ``int |grad phi|^2``, over the hybrid regions (0 when there are none)."""
    space = problem.space
    hidden = grad2 = 0.0
    for _r, k in zip(problem.regions, problem.kernels):
        if not (k.mixed or k.local):
            continue
        e = k.elems
        ue = u[space.edofs[e]].reshape(len(e), space.nb, 3)
        F = np.einsum("eai,eqaJ->iJeq", ue, k.G)
        F[0, 0] += 1.0
        F[1, 1] += 1.0
        F[2, 2] += 1.0
        J, H = det_and_inv_transpose(F)
        grad = np.einsum("eai,eqaJ->eqiJ", ve[e], k.G)
        dv = np.einsum("eqiJ,eqiJ->eq", (J * H).transpose(2, 3, 0, 1), grad)  # J H : grad phi
        w = k.w
        g = np.einsum("eq,qm->em", dv * w, k.Q)
        hidden += float(np.sum(dv * dv * w)) - float(np.einsum("em,emn,en->", g, k.Minv, g))
        grad2 += float(np.einsum("eqiJ,eqiJ,eq->", grad, grad, w))
    return 0.0 if grad2 <= 0 else max(0.0, hidden / grad2)
