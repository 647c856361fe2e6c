"""Structured hexahedral meshes of layered DEA plates with stiffener strips.

Geometry (docs/seed-model.md §2): a plate of length L (x, along the strips; clamped
edge x = 0, free edge x = L) and width W (y), an elastomer stack of n cells
(z = 0 at the bottom): one passive cover tape, 2n active tapes (two per cell,
field between electrodes), one passive cover tape, then the stiffener strips
of thickness a1 on the top face. The field acts only in the active tapes inside
the centred active (electroded) area; the rest of the elastomer outside that
area is the inactive border.

The mesh is a tensor product of 1-D grids (``skfem.MeshHex.init_tensor``) with
grid lines on every layer interface, the active-area border, every strip edge,
the plate centre y = W/2 and the laminate mid-thickness ``z_mid``; the cells of
the stiffener layer outside the strips are removed. The FE core puts quadratic
elements on this topology itself.

Element regions (``PlateMesh.regions``), every element in exactly one of
``active``, ``cover``, ``border``, ``stiffener_<k>``:

- ``active``: active tapes inside the active area (the FE puts E0 = Phi0 N there);
- ``cover``: cover tapes inside the active area;
- ``border``: all elastomer outside the active area (every layer);
- ``stiffener_<k>``: strip k of the layout, numbered in increasing y over the
  full plate (a half model holds only the strips that meet y <= W/2; a strip
  across the centre is cut there); ``stiffener_0`` for a fully covered face;

plus the unions ``elastomer`` and ``stiffener``.

Boundaries (``PlateMesh.boundaries``, skfem facet indices): ``clamp`` (x = 0),
``far_edge`` (x = L), ``symmetry`` (y = W/2, half model only), ``side``
(y = 0, and y = W in a full model), ``bottom`` (z = 0) and ``top`` (every
boundary facet facing +z: the top of the strips and the uncovered elastomer).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Literal

import numpy as np
import skfem
from pydantic import Field, model_validator

from ..config.base import StrictModel, validate_model
from ..errors import MeshError
from .grid import graded_grid, merge_breakpoints, split_layer
from .stiffeners import (
    PositiveLength,
    ResolvedShape,
    StiffenerLayout,
    Strip,
    free_form_shapes,
    is_mirror_symmetric,
    strip_layout,
)

#: upper limit on the number of hexahedra a builder may create (guards typos in sizes)
MAX_ELEMENTS = 2_000_000
#: upper limit on ``cells`` and on the element layers of one material layer (a 100-cell stack is 10 mm of VHB)
MAX_LAYER_COUNT = 100


@dataclass(frozen=True)
class LayerInfo:
    """One material layer of the stack.

    Parameters
    ----------
    name : str
        Layer name (``"cover_bottom"``, ``"active"``, ``"active_3"``, ``"stiffener"``, ...).
    kind : str
        ``"cover"``, ``"active"`` or ``"stiffener"``.
    z_bottom, z_top : float
        z extent in m.
    elements : int
        Number of element layers across it.
    """

    name: str
    kind: str
    z_bottom: float
    z_top: float
    elements: int

    @property
    def thickness(self) -> float:
        """Layer thickness (m)."""
        return self.z_top - self.z_bottom


def _nearest_line(coords: np.ndarray, target: float, tol: float) -> float:
    """The coordinate value nearest to ``target`` among ``coords``; ties (within
    ``tol``) go to the lower value."""
    levels = np.unique(coords)
    dist = np.abs(levels - target)
    return float(levels[np.nonzero(dist <= dist.min() + tol)[0][0]])


@dataclass
class PlateMesh:
    """A tagged hexahedral plate mesh (SI, m) and its geometry metadata (see the module docstring).

    Parameters
    ----------
    mesh : skfem.MeshHex
        The mesh, carrying the same tags as ``regions``/``boundaries`` (skfem
        ``subdomains``/``boundaries``).
    regions : dict of str to numpy.ndarray
        Element indices of every region.
    boundaries : dict of str to numpy.ndarray
        Facet indices of every boundary.
    length, width : float
        Plate size in m (full plate, also for a half model).
    half : bool
        Whether the mesh is a half model on y = W/2.
    strips : list of tuple of float
        Every strip of the layout as (y_min, y_max) in m, full-plate coordinates.
    strip_x : tuple of float
        The strips' x extent in m.
    layers : list of LayerInfo
        Material layers bottom to top.
    z_mid : float
        Laminate mid-thickness (tape included) in m, used for the centreline.
    active_area : tuple of float
        (x_min, x_max, y_min, y_max) of the electroded area in m.
    element_layer : numpy.ndarray
        Each element's index into ``layers`` (-1 when unknown).
    field_direction : numpy.ndarray
        Unit direction of the nominal field (default +z).
    source : str
        What built the mesh (``"layered_plate"``, ``"meshio"``, ``"tied_stiffeners"``, ...).
    stiffener_ties : dict of str to tuple of (str, float)
        For stiffeners meshed on their own: region -> (the region whose face it
        is tied to, z of that face in m); empty for a conforming mesh.
    outlines : dict of str to numpy.ndarray
        Plan outline (n, 2) in m of every free-form stiffener region (drawing).
    electrode_channels : dict of str to str
        Segmented electrodes: region (``active_<name>``) -> the field channel
        driving it; empty: the ``active`` region is driven by one channel.
    electrode_outlines : dict of str to numpy.ndarray
        Plan outline (n, 2) in m of every electrode (drawing).
    """

    mesh: skfem.MeshHex
    regions: dict[str, np.ndarray]
    boundaries: dict[str, np.ndarray]
    length: float
    width: float
    half: bool
    strips: list[tuple[float, float]]
    strip_x: tuple[float, float]
    layers: list[LayerInfo]
    z_mid: float
    active_area: tuple[float, float, float, float]
    element_layer: np.ndarray
    field_direction: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    source: str = "layered_plate"
    stiffener_ties: dict[str, tuple[str, float]] = field(default_factory=dict)
    outlines: dict[str, np.ndarray] = field(default_factory=dict)
    electrode_channels: dict[str, str] = field(default_factory=dict)
    electrode_outlines: dict[str, np.ndarray] = field(default_factory=dict)

    # ----- geometry helpers -------------------------------------------------
    @property
    def centre_y(self) -> float:
        """y of the plate centre line (m): W/2 (the symmetry plane of a half model)."""
        return 0.5 * self.width

    @property
    def thickness(self) -> float:
        """Total thickness of the mesh (m), tape included."""
        return float(self.mesh.p[2].max() - self.mesh.p[2].min())

    @property
    def z_interfaces(self) -> list[tuple[str, float]]:
        """(name, z) of every layer boundary, bottom to top: ``"bottom"``,
        ``"<lower>/<upper>"`` for each interface, ``"top"``."""
        if not self.layers:
            return []
        out = [("bottom", self.layers[0].z_bottom)]
        for lo, hi in zip(self.layers[:-1], self.layers[1:]):
            out.append((f"{lo.name}/{hi.name}", lo.z_top))
        out.append(("top", self.layers[-1].z_top))
        return out

    def centreline_location(self) -> tuple[float, float, bool]:
        """Location of the node line used as centreline.

        The grid line nearest to y = W/2 and to z = ``z_mid``.

        Returns
        -------
        y, z : float
            Coordinates of the line in m.
        exact : bool
            False when either is only the nearest line (e.g. the reference benchmark
            plate, whose y-grid has no line at its centre).
        """
        p = self.mesh.p
        tol = 1e-9 * max(self.length, self.width)
        y = _nearest_line(p[1], self.centre_y, tol)
        z = _nearest_line(p[2], self.z_mid, tol)
        exact = abs(y - self.centre_y) <= tol and abs(z - self.z_mid) <= tol
        return float(y), float(z), bool(exact)

    def centreline_nodes(self) -> np.ndarray:
        """Vertex indices of the centreline (see :meth:`centreline_location`).

        Returns
        -------
        numpy.ndarray
            Indices sorted by x from the clamp to the free edge.
        """
        y, z, _ = self.centreline_location()
        p = self.mesh.p
        tol = 1e-9 * max(self.length, self.width)
        idx = np.nonzero((np.abs(p[1] - y) <= tol) & (np.abs(p[2] - z) <= tol))[0]
        return idx[np.argsort(p[0, idx], kind="stable")]

    def boundary_vertices(self, name: str) -> np.ndarray:
        """Vertices of the facets of one boundary.

        Parameters
        ----------
        name : str
            Boundary name (e.g. ``far_edge``, whose mean u_z is the benchmark's tip deflection).

        Returns
        -------
        numpy.ndarray
            Sorted vertex indices.
        """
        if name not in self.boundaries:
            raise MeshError(f"no boundary {name!r}; available: {sorted(self.boundaries)}")
        return np.unique(self.mesh.facets[:, self.boundaries[name]])

    # ----- summaries --------------------------------------------------------
    def element_volumes(self) -> np.ndarray:
        """Volume of every element, exact for trilinear hexahedra.

        Returns
        -------
        numpy.ndarray
            Volumes in m^3.
        """
        basis = skfem.CellBasis(self.mesh, skfem.ElementHex1(), intorder=3)
        return np.asarray(basis.dx.sum(axis=1))

    def region_volumes(self) -> dict[str, float]:
        """Volume of every region.

        Returns
        -------
        dict of str to float
            Region -> volume in m^3.
        """
        vol = self.element_volumes()
        return {name: float(vol[idx].sum()) for name, idx in self.regions.items()}

    def dof_counts(self) -> dict[str, int]:
        """Element, node and unknown counts of this topology.

        Returns
        -------
        dict of str to int
            Elements and nodes; displacement DOF counts (3 per node) for 20-node
            (``hex20``, vertices + edge nodes) and 27-node (``hex27``, + face and
            centre nodes) elements; pressure unknowns of a hybrid form for a
            continuous linear field on the elastomer vertices (``p1``) and a constant
            per elastomer element (``p0``).
        """
        m = self.mesh
        el = self.regions.get("elastomer", np.arange(m.nelements))
        n20 = m.nvertices + m.nedges
        return {
            "elements": int(m.nelements),
            "elastomer_elements": int(len(el)),
            "stiffener_elements": int(len(self.regions.get("stiffener", []))),
            "vertices": int(m.nvertices),
            "hex20_u_dofs": int(3 * n20),
            "hex27_u_dofs": int(3 * (n20 + m.nfacets + m.nelements)),
            "p1_pressure_dofs": int(np.unique(m.t[:, el]).size),
            "p0_pressure_dofs": int(len(el)),
        }


# ----------------------------------------------------------------------------
# geometry input
# ----------------------------------------------------------------------------


class PlateGeometry(StrictModel):
    """Geometry and mesh controls of a layered DEA plate (lengths accept "25 mm",
    "50 um" or SI numbers).

    - ``length`` x ``width``: plate size (default 25 x 25 mm);
    - ``active_length`` x ``active_width``: centred electroded area (default
      22 x 22 mm, i.e. a 1.5 mm inactive border);
    - ``cells``: n-cell stack, each cell two ``tape_thickness`` VHB tapes between
      electrodes, plus one cover tape at the bottom and one at the top;
    - ``layers``: ``"merged"`` (all active tapes one layer, like the seed's FE)
      or ``"resolved"`` (every tape its own layer);
    - ``stiffeners``: see :class:`~deafem.mesh.stiffeners.StiffenerLayout`;
    - ``element_size`` (in plane; ``element_size_x``/``element_size_y`` override
      it per direction), ``edge_element_size``/``grading_ratio``: size at the
      strip edges and growth ratio away from them (``None``: uniform);
    - ``cover_elements``, ``active_elements`` (across the merged active layer, or
      per tape when resolved), ``stiffener_elements``: element layers through
      the thickness; the layer holding ``z_mid`` is split there;
    - ``model``: ``"auto"`` (half model on y = W/2 when the layout is mirror
      symmetric, else full), ``"half"`` or ``"full"``;
    - ``plan``: ``"structured"`` (the tensor grid; free-form stiffeners get their own
      meshes, tied) or ``"outline"`` (an all-quadrilateral gmsh plan mesh whose edges
      follow every stiffener outline, extruded through the same z lines, the
      stiffeners conforming: :mod:`deafem.mesh.outline_plate`; uniform
      ``element_size``, ``edge_element_size`` is not used).
    """

    length: PositiveLength = 25.0e-3
    width: PositiveLength = 25.0e-3
    active_length: PositiveLength = 22.0e-3
    active_width: PositiveLength = 22.0e-3
    cells: Annotated[int, Field(ge=1, le=MAX_LAYER_COUNT)] = 3
    tape_thickness: PositiveLength = 50.0e-6
    layers: Literal["merged", "resolved"] = "merged"
    stiffeners: StiffenerLayout = Field(default_factory=StiffenerLayout)
    element_size: PositiveLength = Field(
        0.8e-3,
        description="in-plane element size (m); the plate's FE model must stay within DEAFEM_MAX_DOFS DOFs "
        "(environment variable, default 1e6; deafem validate shows the estimate)",
    )
    element_size_x: PositiveLength | None = None
    element_size_y: PositiveLength | None = None
    edge_element_size: PositiveLength | None = 0.4e-3
    grading_ratio: Annotated[float, Field(gt=1.0)] = 1.5
    cover_elements: Annotated[int, Field(ge=1, le=MAX_LAYER_COUNT)] = 1
    active_elements: Annotated[int, Field(ge=1, le=MAX_LAYER_COUNT)] = 2
    stiffener_elements: Annotated[int, Field(ge=1, le=MAX_LAYER_COUNT)] = 2
    model: Literal["auto", "half", "full"] = "auto"
    plan: Literal["structured", "outline"] = Field(
        "structured",
        description="plan mesh of the elastomer: 'structured' (tensor grid; free-form stiffeners meshed on their "
        "own and tied) or 'outline' (gmsh quadrilaterals whose edges follow every stiffener outline, the "
        "stiffeners conforming; docs/design-3d.md §1.2)",
    )

    @model_validator(mode="after")
    def _fits(self):
        if self.active_length > self.length * (1 + 1e-12):
            raise ValueError(f"active_length = {self.active_length:g} m exceeds the plate length {self.length:g} m")
        if self.active_width > self.width * (1 + 1e-12):
            raise ValueError(f"active_width = {self.active_width:g} m exceeds the plate width {self.width:g} m")
        strips = strip_layout(self.stiffeners, self.length, self.width)  # MeshError is a ValueError
        if self.stiffeners.free_form:
            free_form_shapes(self.stiffeners, self.length, self.width)
            if self.model == "half":
                raise ValueError(
                    "model = 'half': free-form stiffeners (angled strips, shapes) are meshed on the "
                    "full plate; use model = 'auto' or 'full'"
                )
        if self.model == "half" and not is_mirror_symmetric(strips, self.width):
            raise ValueError(
                "model = 'half' needs a stiffener layout that is mirror symmetric about "
                "y = W/2; use model = 'auto' or 'full'"
            )
        return self

    def strip_list(self) -> list[Strip]:
        """The strips of this geometry.

        Returns
        -------
        list of Strip
            Full-plate coordinates, m.
        """
        return strip_layout(self.stiffeners, self.length, self.width)

    def free_form_shapes(self) -> list[ResolvedShape]:
        """The free-form stiffeners of this geometry (empty for conforming layouts).

        Returns
        -------
        list of ResolvedShape
            Placed and checked, plan coordinates in m.
        """
        return free_form_shapes(self.stiffeners, self.length, self.width)

    def stiffener_element_size(self) -> float:
        """In-plane element size of stiffeners meshed on their own (m).

        Returns
        -------
        float
            ``stiffeners.element_size``, else ``edge_element_size``, else ``element_size``.
        """
        return self.stiffeners.element_size or self.edge_element_size or self.element_size

    def is_half_model(self) -> bool:
        """Whether the built mesh is a half model on y = W/2.

        Returns
        -------
        bool
            True for a half model.
        """
        if self.model == "full" or self.stiffeners.free_form:
            return False
        return self.model == "half" or is_mirror_symmetric(self.strip_list(), self.width)

    def stack_layers(self) -> list[LayerInfo]:
        """Material layers bottom to top (cover, active tape(s), cover, stiffener).

        Returns
        -------
        list of LayerInfo
            The layers, z in m.
        """
        t = self.tape_thickness
        n = self.cells
        out = [LayerInfo("cover_bottom", "cover", 0.0, t, self.cover_elements)]
        if self.layers == "merged":
            out.append(LayerInfo("active", "active", t, t + 2 * n * t, self.active_elements))
        else:
            out += [
                LayerInfo(f"active_{k + 1}", "active", t + k * t, t + (k + 1) * t, self.active_elements)
                for k in range(2 * n)
            ]
        z = t + 2 * n * t
        out.append(LayerInfo("cover_top", "cover", z, z + t, self.cover_elements))
        if self.stiffeners.kind != "none" and self.top_tape_layers() > 0:
            out.append(
                LayerInfo("stiffener", "stiffener", z + t, z + t + self.stiffeners.thickness, self.stiffener_elements)
            )
        return out

    def top_tape_layers(self) -> int:
        """Tape layers on the top face (0 without stiffener; 1 for conforming layouts).

        Returns
        -------
        int
            The highest top-face layer of a free-form layout, else 1 (0 for ``kind = "none"``).
        """
        if self.stiffeners.kind == "none":
            return 0
        if self.stiffeners.kind == "shapes":
            return max((s.layer for s in self.stiffeners.shapes if s.face == "top"), default=0)
        return 1

    def z_mid(self) -> float:
        """Laminate mid-thickness, tape included: (elastomer + a1)/2.

        Returns
        -------
        float
            z in m.
        """
        return 0.5 * self.stack_layers()[-1].z_top


# ----------------------------------------------------------------------------
# builders
# ----------------------------------------------------------------------------


def _as_geometry(geometry, overrides) -> PlateGeometry:
    if geometry is None:
        geometry = {}
    if isinstance(geometry, PlateGeometry):
        if overrides:
            return validate_model(PlateGeometry, {**geometry.model_dump(), **overrides}, "geometry")
        return geometry
    if isinstance(geometry, dict):
        return validate_model(PlateGeometry, {**geometry, **overrides}, "geometry")
    raise MeshError(f"geometry must be a PlateGeometry or a dict, got {type(geometry).__name__}")


def _z_grid(layers: list[LayerInfo], z_mid: float, tol: float) -> np.ndarray:
    parts = [split_layer(l.z_bottom, l.z_top, l.elements, split_at=z_mid, tol=tol) for l in layers]
    return merge_breakpoints(np.concatenate(parts), tol)


def _centroids(mesh: skfem.MeshHex) -> np.ndarray:
    return mesh.p[:, mesh.t].mean(axis=1)


def _tag_boundaries(
    mesh: skfem.MeshHex, length: float, width_model: float, half: bool, tol: float
) -> dict[str, np.ndarray]:
    """Facet sets of the plate: clamp, far_edge, symmetry (half), side, bottom, top."""
    bnd = mesh.boundary_facets()
    fp = mesh.p[:, mesh.facets[:, bnd]]  # (3, 4, nb)
    lo, hi = fp.min(axis=1), fp.max(axis=1)  # (3, nb)

    def on_plane(axis, value):
        return (np.abs(lo[axis] - value) <= tol) & (np.abs(hi[axis] - value) <= tol)

    flat_z = np.abs(hi[2] - lo[2]) <= tol
    owner = mesh.f2t[0, bnd]
    below = _centroids(mesh)[2, owner] < lo[2]
    out = {
        "clamp": bnd[on_plane(0, 0.0)],
        "far_edge": bnd[on_plane(0, length)],
        "bottom": bnd[on_plane(2, float(mesh.p[2].min()))],
        "top": bnd[flat_z & below],
    }
    if half:
        out["symmetry"] = bnd[on_plane(1, width_model)]
        out["side"] = bnd[on_plane(1, 0.0)]
    else:
        out["side"] = bnd[on_plane(1, 0.0) | on_plane(1, width_model)]
    return {k: np.sort(v).astype(np.int64) for k, v in out.items()}


def _assemble(mesh, regions, boundaries, **meta) -> PlateMesh:
    regions = {k: np.asarray(v, dtype=np.int64) for k, v in regions.items()}
    stiff = sorted((k for k in regions if k.startswith("stiffener_")), key=lambda s: int(s.split("_")[1]))
    regions["stiffener"] = np.sort(np.concatenate([regions[k] for k in stiff])) if stiff else np.zeros(0, np.int64)
    regions["elastomer"] = np.sort(np.concatenate([regions[k] for k in ("active", "cover", "border")]))
    tagged = mesh.with_subdomains(dict(regions)).with_boundaries(dict(boundaries))
    return PlateMesh(mesh=tagged, regions=regions, boundaries=boundaries, **meta)


def build_layered_plate(
    geometry: PlateGeometry | dict | None = None, *, extra_lines=((), ()), **overrides
) -> PlateMesh:
    """Mesh a layered DEA plate with stiffener strips (see the module docstring).

    Free-form layouts (angled strips, ``kind = "shapes"``) mesh the elastomer
    alone and every stiffener on its own
    (:func:`~deafem.mesh.tied_stiffeners.attach_stiffeners`), to be tied to it;
    ``plan = "outline"`` builds the outline-following mesh instead
    (:func:`~deafem.mesh.outline_plate.build_outline_plate`, stiffeners conforming).

    Parameters
    ----------
    geometry : PlateGeometry or dict or None
        The geometry, or a dict of its keys (validated, unit strings allowed);
        ``None``: the defaults.
    extra_lines : tuple of two sequences of float
        More grid lines x and y (m) the mesh must have (e.g. the edges of
        rectangular electrodes); lines outside the model are ignored.
    **overrides
        Single keys replaced, e.g. ``build_layered_plate(cells=1, stiffeners={"count": 3})``.

    Returns
    -------
    PlateMesh
        The tagged mesh, in m.

    Raises
    ------
    MeshError
        For an invalid geometry or more than :data:`MAX_ELEMENTS` hexahedra.
    """
    g = _as_geometry(geometry, overrides)
    if g.plan == "outline":
        from .outline_plate import build_outline_plate

        return build_outline_plate(g, extra_lines)
    L, W = g.length, g.width
    tol = 1e-9 * max(L, W)
    strips = g.strip_list()
    half = g.is_half_model()
    y_top = 0.5 * W if half else W
    layers = g.stack_layers()
    z_mid = g.z_mid()

    ax0, ax1 = 0.5 * (L - g.active_length), 0.5 * (L + g.active_length)
    ay0, ay1 = 0.5 * (W - g.active_width), 0.5 * (W + g.active_width)
    sx = (strips[0].x_min, strips[0].x_max) if strips else (0.0, L)

    ex, ey = extra_lines
    x_breaks = [0.0, L, ax0, ax1, *sx] + [float(v) for v in ex if tol < v < L - tol]
    y_breaks = [0.0, y_top, ay0, ay1, 0.5 * W] + [v for s in strips for v in (s.y_min, s.y_max)]
    y_breaks += [float(v) for v in ey if tol < v < y_top - tol]
    y_breaks = [v for v in y_breaks if -tol <= v <= y_top + tol]
    x_refine = [v for v in sx if tol < v < L - tol]
    y_refine = [v for s in strips for v in (s.y_min, s.y_max) if tol < v < W - tol and v <= y_top + tol]
    hx = g.element_size_x or g.element_size
    hy = g.element_size_y or g.element_size
    xs = graded_grid(x_breaks, hx, x_refine, g.edge_element_size, g.grading_ratio, tol)
    ys = graded_grid(np.clip(y_breaks, 0.0, y_top), hy, y_refine, g.edge_element_size, g.grading_ratio, tol)
    zs = _z_grid(layers, z_mid, 1e-9 * layers[-1].z_top)
    n_est = (len(xs) - 1) * (len(ys) - 1) * (len(zs) - 1)
    if n_est > MAX_ELEMENTS:
        raise MeshError(
            f"the mesh would have {n_est} hexahedra (limit {MAX_ELEMENTS}); increase element_size or edge_element_size"
        )

    full = skfem.MeshHex.init_tensor(xs, ys, zs)
    c = _centroids(full)
    z_if = np.array([l.z_bottom for l in layers] + [layers[-1].z_top])
    lay = np.clip(np.searchsorted(z_if, c[2]) - 1, 0, len(layers) - 1)
    kinds = np.array([l.kind for l in layers])[lay]
    in_area = (c[0] > ax0) & (c[0] < ax1) & (c[1] > ay0) & (c[1] < ay1)

    strip_masks = {}
    for k, s in enumerate(strips):
        m = (
            (kinds == "stiffener")
            & (c[1] > s.y_min)
            & (c[1] < min(s.y_max, y_top))
            & (c[0] > s.x_min)
            & (c[0] < s.x_max)
        )
        if m.any():
            strip_masks[f"stiffener_{k}"] = m
    in_strip = np.zeros(full.nelements, bool)
    for m in strip_masks.values():
        in_strip |= m
    keep = (kinds != "stiffener") | in_strip
    new_index = np.cumsum(keep) - 1
    mesh = full.restrict(np.nonzero(keep)[0])

    elastomer = kinds != "stiffener"
    masks = {
        "active": elastomer & (kinds == "active") & in_area,
        "cover": elastomer & (kinds == "cover") & in_area,
        "border": elastomer & ~in_area,
        **strip_masks,
    }
    regions = {k: new_index[np.nonzero(m & keep)[0]] for k, m in masks.items()}
    boundaries = _tag_boundaries(mesh, L, y_top, half, tol)
    plate = _assemble(
        mesh,
        regions,
        boundaries,
        length=L,
        width=W,
        half=half,
        strips=[(s.y_min, s.y_max) for s in strips],
        strip_x=sx,
        layers=layers,
        z_mid=z_mid,
        active_area=(ax0, ax1, ay0, ay1),
        element_layer=lay[keep].astype(np.int64),
        source="layered_plate",
    )
    if not g.stiffeners.free_form:
        return plate
    from .tied_stiffeners import attach_stiffeners

    return attach_stiffeners(
        plate,
        g.free_form_shapes(),
        g.stiffeners.thickness,
        g.stiffener_elements,
        g.stiffener_element_size(),
        tag_boundaries=lambda m: _tag_boundaries(m, L, y_top, half, tol),
    )


# ----------------------------------------------------------------------------
# the FE core's reference benchmark plate
# ----------------------------------------------------------------------------


def reference_plate_grid() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid lines of the reference benchmark plate.

    x: 25 x 1 mm; y: 13 intervals over 12.5 mm with lines at 4.75 and 7.75 mm
    (5 x 0.95 mm, 3 x 1 mm, 5 x 0.95 mm); z: 4 x 0.1 mm.

    Returns
    -------
    xs, ys, zs : numpy.ndarray
        Grid lines in m.
    """
    xs = np.linspace(0.0, 25e-3, 26)
    ys = np.concatenate(
        (np.linspace(0.0, 4.75e-3, 6), np.linspace(4.75e-3, 7.75e-3, 4)[1:], np.linspace(7.75e-3, 12.5e-3, 6)[1:])
    )
    zs = np.linspace(0.0, 0.4e-3, 5)
    return xs, ys, zs


def reference_benchmark_plate() -> PlateMesh:
    """The FE core's reference plate: 25 mm (x) x 12.5 mm (y) x 0.4 mm (z), 25 x 13 x 4 hexahedra.

    Grid of :func:`reference_plate_grid`, full model, clamp at x = 0. Regions:
    ``stiffener_0`` = top element layer over 4.75 < y < 7.75 mm; ``active`` = the
    soft cells under the strip in the lower three layers (field there only);
    ``cover`` = every other soft cell; ``border`` is empty. The centreline helper
    uses z = 0.2 mm and the nearest y line (5.75 mm; the grid has no line at
    y = 6.25 mm). Tip deflection of the benchmark: mean u_z of the vertices of
    ``far_edge``.

    Returns
    -------
    PlateMesh
        The tagged mesh, in m.
    """
    xs, ys, zs = reference_plate_grid()
    L, W = 25e-3, 12.5e-3
    mesh = skfem.MeshHex.init_tensor(xs, ys, zs)
    c = _centroids(mesh)
    under = (c[1] > 4.75e-3) & (c[1] < 7.75e-3)
    top = c[2] > 0.3e-3
    regions = {
        "stiffener_0": np.nonzero(under & top)[0],
        "active": np.nonzero(under & ~top)[0],
        "cover": np.nonzero(~under)[0],
        "border": np.zeros(0, np.int64),
    }
    layers = [LayerInfo(f"soft_{k + 1}", "active", k * 1e-4, (k + 1) * 1e-4, 1) for k in range(3)]
    layers.append(LayerInfo("top", "stiffener", 3e-4, 4e-4, 1))
    lay = np.clip(np.searchsorted(zs, c[2]) - 1, 0, 3).astype(np.int64)
    boundaries = _tag_boundaries(mesh, L, W, False, 1e-9 * L)
    return _assemble(
        mesh,
        regions,
        boundaries,
        length=L,
        width=W,
        half=False,
        strips=[(4.75e-3, 7.75e-3)],
        strip_x=(0.0, L),
        layers=layers,
        z_mid=0.2e-3,
        active_area=(0.0, L, 4.75e-3, 7.75e-3),
        element_layer=lay,
        source="reference_benchmark_plate",
    )
