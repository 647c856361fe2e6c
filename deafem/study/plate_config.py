"""The configuration blocks every plate study kind shares, and what they build:
the tagged mesh (from a geometry or a file) and the :class:`~deafem.plate.PlateSetup`
(materials, element, supports, solver settings)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from ..config.base import ElectricField, Length, StrictModel, StudyName, Voltage, keyed_error
from ..config.fe import ElastomerConfig, SolverConfig, TapeConfig, incompressible_problem
from ..errors import ConfigError, MeshError
from ..mesh import PlateGeometry, PlateMesh, build_layered_plate, read_plate_mesh
from ..plate import (
    FIELD_CHANNEL,
    Electrode,
    PlateSetup,
    Stabilization,
    apply_electrodes,
    cell_gap,
    check_electrodes,
    electrode_grid_lines,
)
from ..plate.electrodes import MAX_ELECTRODES
from .fe_common import continuation_options


class PlateMaterials(StrictModel):
    """Materials of a plate: the elastomer (all VHB regions) and the tape."""

    elastomer: ElastomerConfig = ElastomerConfig()
    tape: TapeConfig = TapeConfig()


class PlateSource(StrictModel):
    """Either a geometry to mesh (``[geometry]``) or a tagged mesh file
    (``mesh_file``, .vtu or .msh, regions named active/cover/border/stiffener_k).

    ``tie``: ``"shared_nodes"`` (conforming strips) or ``"surface"`` (strips
    meshed on their own grid of ``strip_element_size``, tied to the elastomer
    face by multipoint constraints, like an ABAQUS surface tie)."""

    geometry: PlateGeometry = Field(default_factory=PlateGeometry)
    mesh_file: str | None = None
    mesh_scale: float = Field(1.0, gt=0, description="factor from file units to m")
    tie: Literal["shared_nodes", "surface"] = "shared_nodes"
    strip_element_size: Length | None = Field(
        None, gt=0, description="in-plane size of independently meshed strips (m)"
    )

    @model_validator(mode="after")
    def _check_tie(self):
        if self.tie == "surface" and self.mesh_file is not None:
            raise ValueError("tie = 'surface' remeshes the strips of a [geometry]; a mesh_file carries its own ties")
        return self

    @model_validator(mode="after")
    def _check_file(self):
        if self.mesh_file is not None and not Path(self.mesh_file).is_file():
            raise ValueError(f"mesh_file {self.mesh_file!r} does not exist")
        return self


class PlateSupports(StrictModel):
    """Supports besides the clamp: ``lateral = "rollers"`` holds ``u_y = 0`` on
    the side faces (y = 0 and y = W), i.e. plane strain across the plate
    (docs/verification.md §5.5: a fully covered plate on rollers reproduces PS-3)."""

    lateral: Literal["free", "rollers"] = "free"


class LoadStage(StrictModel):
    """One stage of a load path: the channels named here go from their values at the
    end of the previous stage (0 at the start) to these, together, in ``steps``
    equal field steps (of the channel that changes most); the others keep theirs."""

    fields: dict[str, ElectricField] = Field(
        default_factory=dict, description="channel -> nominal field at the end of the stage (V/m)"
    )
    voltages: dict[str, Voltage] = Field(
        default_factory=dict,
        description="channel -> voltage at the end of the stage (V), converted "
        "through the electrode gap of a cell (two tapes)",
    )
    steps: int = Field(10, ge=1, le=10000, description="equal field steps of the stage")

    @model_validator(mode="after")
    def _some(self):
        both = sorted(set(self.fields) & set(self.voltages))
        if both:
            raise ValueError(f"load_path stage: channel(s) {both} given both a field and a voltage")
        if not self.fields and not self.voltages:
            raise ValueError("load_path stage: give fields or voltages of one or more channels")
        if any(v < 0 for v in [*self.fields.values(), *self.voltages.values()]):
            raise ValueError("load_path stage: fields and voltages are magnitudes (>= 0)")
        if any(v > 1e9 for v in self.fields.values()):
            raise ValueError("load_path stage: a field beyond any dielectric strength; did you mean kV/mm?")
        return self


class PlateStudy(StrictModel):
    """Fields every plate study kind has: the plate, its materials and
    supports, solver and output settings (the kinds add ``kind``, loads and
    their own output switches)."""

    name: StudyName | None = None
    description: str = ""
    plate: PlateSource = Field(default_factory=PlateSource)
    electrodes: list[Electrode] | None = Field(
        None,
        min_length=1,
        max_length=MAX_ELECTRODES,
        description="segmented electrodes ([[electrodes]]: name, vertices or x/y, cells, channel, field or voltage); "
        "default: one electrode on the centred active area, channel 'field' (docs/design-3d.md §2)",
    )
    materials: PlateMaterials = Field(default_factory=PlateMaterials)
    supports: PlateSupports = Field(default_factory=PlateSupports)
    solver: SolverConfig = Field(default_factory=SolverConfig)
    stop_at_breakdown: bool = Field(
        False,
        description="end the field ramp at the first state whose true field reaches the "
        "dielectric strength (needs materials.elastomer.breakdown_field)",
    )

    @model_validator(mode="after")
    def _stop_needs_a_strength(self):
        if self.stop_at_breakdown and self.materials.elastomer.breakdown_field is None:
            raise keyed_error(
                "stop_at_breakdown", "needs materials.elastomer.breakdown_field (the dielectric strength, V/m)"
            )
        return self

    @model_validator(mode="after")
    def _quadratic_element(self):
        if self.solver.element == "hex8":
            raise ValueError(
                "solver.element: hex8 locks in bending of the thin tape (docs/formulation.md §9); "
                "use hex20 or hex27 for plates"
            )
        return self

    @model_validator(mode="after")
    def _incompressible_needs_hybrid(self):
        problem = incompressible_problem(self.materials.elastomer, self.solver)
        if problem is not None:
            raise keyed_error("materials.elastomer.incompressible", problem)
        return self

    @model_validator(mode="after")
    def _mesh_file_has_the_tags(self):
        # what plate_setup needs of a tagged mesh, checked before any run folder exists
        if self.plate.mesh_file is None:
            return self
        try:
            plate = read_plate_mesh(self.plate.mesh_file, scale=self.plate.mesh_scale)
        except MeshError as exc:
            raise keyed_error("plate.mesh_file", str(exc)) from None
        missing = []
        if not len(plate.regions.get("active", ())):
            missing.append("an 'active' region (nothing would carry the field)")
        if not len(plate.boundaries.get("clamp", ())):
            missing.append("a 'clamp' boundary")
        if plate.half and "symmetry" not in plate.boundaries:
            missing.append("a 'symmetry' boundary (it is a half model)")
        if self.supports.lateral == "rollers" and "side" not in plate.boundaries:
            missing.append("a 'side' boundary (supports.lateral = 'rollers')")
        if missing:
            raise keyed_error("plate.mesh_file", f"{self.plate.mesh_file!r} lacks " + " and ".join(missing))
        return self

    @model_validator(mode="after")
    def _electrodes_fit(self):
        if self.electrodes is None:
            return self
        if self.plate.mesh_file is not None:
            raise keyed_error(
                "electrodes", "segmented electrodes need a [plate.geometry] (a mesh_file carries its own regions)"
            )
        g = self.plate.geometry
        if g.model == "half":
            raise keyed_error(
                "electrodes", "segmented electrodes need the full model: plate.geometry.model = 'full' or 'auto'"
            )
        if g.model == "auto" and g.is_half_model():
            # a mirror-symmetric strip layout would pick the half model; electrodes need the whole plate
            g.model = "full"
        try:
            check_electrodes(self.electrodes, g.length, g.width, g.cells)
        except MeshError as exc:
            raise keyed_error("electrodes", str(exc)) from None
        partial = [e.name for e in self.electrodes if e.cells is not None and len(set(e.cells)) < g.cells]
        if partial and g.layers != "resolved":
            raise keyed_error(
                "electrodes",
                f"electrode(s) {partial} on some cells only need element layers within "
                "cells: set plate.geometry.layers = 'resolved'",
            )
        return self

    def channels(self) -> list[str]:
        """The field channels of the plate (``["field"]`` without segmented electrodes).

        Returns
        -------
        list of str
            Sorted channel names.
        """
        if self.electrodes is None:
            return [FIELD_CHANNEL]
        return sorted({e.drive for e in self.electrodes})

    def field_of_voltage(self, voltage: float) -> float:
        """Nominal field (V/m) of a voltage (V) across a cell's electrode gap.

        Parameters
        ----------
        voltage : float
            V.

        Returns
        -------
        float
            V/m.
        """
        return voltage / cell_gap(self.plate.geometry.tape_thickness)

    @model_validator(mode="after")
    def _size_within_limit(self):
        from .size_estimate import plate_size_problem

        try:
            problem = plate_size_problem(self.plate, self.solver.element)
        except MeshError as exc:
            raise keyed_error("plate.mesh_file", str(exc)) from None
        if problem is not None:
            raise keyed_error("plate", problem)
        return self

    @model_validator(mode="after")
    def _electrodes_hold_elements(self):
        # after the size check: the grid lines are built here
        if self.electrodes is None or self.plate.mesh_file is not None or self.plate.tie == "surface":
            return self
        import numpy as np
        import shapely
        from shapely.geometry import Polygon

        from .size_estimate import plate_grid_lines

        grid = plate_grid_lines(self.plate.geometry, electrode_grid_lines(self.electrodes))
        xc, yc = 0.5 * (grid.xs[1:] + grid.xs[:-1]), 0.5 * (grid.ys[1:] + grid.ys[:-1])
        X, Y = (a.ravel() for a in np.meshgrid(xc, yc, indexing="ij"))
        empty = [e.name for e in self.electrodes if not shapely.contains_xy(Polygon(e.polygon()), X, Y).any()]
        if empty:
            raise keyed_error(
                "electrodes",
                f"electrode(s) {empty} hold no element of the plate mesh (no element "
                "centre inside): enlarge them, make them rectangles (their edges become "
                "grid lines) or refine plate.geometry.element_size",
            )
        return self


def build_plate(source: PlateSource, electrodes: list[Electrode] | None = None) -> PlateMesh:
    """The tagged plate mesh of a study, with its segmented ``electrodes`` (if any)."""
    if source.mesh_file is not None:
        return read_plate_mesh(source.mesh_file, scale=source.mesh_scale)
    g = source.geometry
    if source.tie == "surface":
        from ..mesh.independent_strip import plate_with_independent_strips

        h = source.strip_element_size or 0.7 * g.element_size
        plate = plate_with_independent_strips(g, h)[0]
    else:
        plate = build_layered_plate(g, extra_lines=electrode_grid_lines(electrodes) if electrodes else ((), ()))
    if electrodes:
        plate = apply_electrodes(plate, electrodes, g.cells, g.tape_thickness)
    return plate


def study_plate(cfg: PlateStudy) -> PlateMesh:
    """The plate of a plate study: its mesh (:func:`build_plate`) with the study's electrodes."""
    return build_plate(cfg.plate, cfg.electrodes)


def load_stages(cfg: PlateStudy, default_field: float | None, default_steps: int) -> list[tuple[dict, dict, int]]:
    """The load path of a plate study as stages ``(start, end, steps)`` of channel
    values ``s = E0^2`` ((V/m)^2).

    Without ``load_path``: one stage from 0 to every electrode's ``field`` (or
    ``voltage``, or ``default_field``) in ``default_steps``; without electrodes the
    channel ``"field"`` to ``default_field``.

    Parameters
    ----------
    cfg : PlateStudy
        The study (its ``electrodes`` and, if it has one, ``load_path``).
    default_field : float or None
        Field (V/m) of channels without a target of their own.
    default_steps : int
        Steps of the default single stage.

    Returns
    -------
    list of (dict, dict, int)
        Channel -> field squared at the stage's start and end, and its steps.
    """
    channels = cfg.channels()
    start = {c: 0.0 for c in channels}
    path = getattr(cfg, "load_path", None)
    if not path:
        end = {}
        for c in channels:
            es = [e for e in (cfg.electrodes or []) if e.drive == c]
            targets = [
                e.field if e.field is not None else (cfg.field_of_voltage(e.voltage) if e.voltage is not None else None)
                for e in es
            ]
            targets = [t for t in targets if t is not None]
            E = max(targets) if targets else default_field
            if E is None:
                raise ConfigError(f"channel {c!r} has no field: give its electrode a field or voltage, or [field]")
            end[c] = E**2
        return [(start, end, default_steps)]
    stages = []
    for st in path:
        end = dict(start)
        end.update({c: E**2 for c, E in st.fields.items()})
        end.update({c: cfg.field_of_voltage(V) ** 2 for c, V in st.voltages.items()})
        stages.append((start, end, st.steps))
        start = end
    return stages


def plate_setup(cfg: PlateStudy, checkpoints: list[float] | None = None) -> PlateSetup:
    """The :class:`~deafem.plate.PlateSetup` a plate study's config describes.

    ``checkpoints`` are the continuation's load-factor checkpoints (default: the target only)."""
    s = cfg.solver
    stab = (
        None
        if s.stabilization is None
        else Stabilization(
            fraction=s.stabilization.fraction,
            factor=s.stabilization.factor,
            warn_fraction=s.stabilization.warn_fraction,
        )
    )
    return PlateSetup(
        elastomer=cfg.materials.elastomer.material("VHB"),
        tape=cfg.materials.tape.material("tape"),
        element=s.element,
        formulation=s.formulation,
        lateral=cfg.supports.lateral,
        linear_solver=s.linear_solver,
        kernel=s.kernel,
        stabilization=stab,
        continuation=continuation_options(s, checkpoints or [1.0]),
    )


def check_solver(solver: SolverConfig) -> None:
    """Plate-specific solver checks (also done at validation by :class:`PlateStudy`)."""
    if solver.element == "hex8":
        raise ConfigError(
            "solver.element: hex8 locks in bending of the thin tape (docs/formulation.md §9); "
            "use hex20 or hex27 for plates"
        )
