"""VTU files of FE states (meshio) and their ParaView .pvd series.

Point data are given at the mesh vertices (the corners of the hexahedra);
names carry units, e.g. ``displacement_m``. Cell data (region ids, strains)
are per element.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np
import skfem
from skfem.io.meshio import to_meshio


class VtuSeries:
    """Write one VTU per state into ``folder`` and keep ``series.pvd`` current
    (rewritten after every file, so a killed run leaves a valid series)."""

    def __init__(self, folder: Path, mesh: skfem.MeshHex, *, stem: str = "state",
                 cell_data: dict[str, np.ndarray] | None = None):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.stem = stem
        base = to_meshio(mesh)
        self.points = base.points
        self.cells = base.cells
        self.cell_data = {k: [np.asarray(v)] for k, v in (cell_data or {}).items()}
        self.entries: list[tuple[float, str]] = []

    def write(self, time_value: float, point_data: dict[str, np.ndarray],
              cell_data: dict[str, np.ndarray] | None = None) -> Path:
        """Write the state labelled ``time_value`` (e.g. the field in V/m)."""
        name = f"{self.stem}_{len(self.entries):04d}.vtu"
        cd = dict(self.cell_data)
        for k, v in (cell_data or {}).items():
            cd[k] = [np.asarray(v)]
        m = meshio.Mesh(self.points, self.cells, point_data=point_data, cell_data=cd)
        path = self.folder / name
        m.write(path)
        self.entries.append((time_value, name))
        self._write_pvd()
        return path

    def _write_pvd(self) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1">',
                 "  <Collection>"]
        for t, name in self.entries:
            lines.append(f"    <DataSet timestep={quoteattr(repr(float(t)))} part=\"0\" file={quoteattr(name)}/>")
        lines += ["  </Collection>", "</VTKFile>", ""]
        tmp = self.folder / f"{self.stem}.pvd.tmp"
        tmp.write_text("\n".join(lines))
        tmp.replace(self.folder / f"{self.stem}.pvd")
