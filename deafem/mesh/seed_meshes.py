"""The seed actuators' default meshes (the files committed under ``meshes/``).

Paper 1: 1-, 2- and 3-cell stacks with one 3 mm strip. Paper 2: 3-cell stacks
with the 3 mm total strip width split into 2 to 5 strips, and the fully
covered top face. All with the default :class:`PlateGeometry` (25 x 25 mm,
22 x 22 mm active area, tape 50 um, merged active layers, 1 mm in plane graded
to 0.5 mm at the strip edges, half model). Plus the FE core's reference
benchmark plate.

Regenerate with ``python -m deafem.mesh.seed_meshes meshes``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .io import write_plate_mesh
from .layered_plate import PlateMesh, build_layered_plate, reference_benchmark_plate

SEED_MESHES: dict[str, dict] = {
    "seed_1cell_1strip": {"cells": 1},
    "seed_2cell_1strip": {"cells": 2},
    "seed_3cell_1strip": {"cells": 3},
    **{f"seed_3cell_{n}strips": {"cells": 3, "stiffeners": {"count": n}} for n in range(2, 6)},
    "seed_3cell_full": {"cells": 3, "stiffeners": {"kind": "full"}},
}
REFERENCE_MESH = "reference_benchmark_plate"


def seed_mesh(name: str) -> PlateMesh:
    """Build the named seed mesh (a key of :data:`SEED_MESHES` or ``REFERENCE_MESH``)."""
    if name == REFERENCE_MESH:
        return reference_benchmark_plate()
    if name not in SEED_MESHES:
        raise KeyError(f"unknown seed mesh {name!r}; known: {sorted(SEED_MESHES) + [REFERENCE_MESH]}")
    return build_layered_plate(SEED_MESHES[name])


def write_seed_meshes(directory: str | Path) -> list[Path]:
    """Write every seed mesh as ``<name>.vtu`` into ``directory``; returns the paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return [write_plate_mesh(seed_mesh(n), directory / f"{n}.vtu") for n in [*SEED_MESHES, REFERENCE_MESH]]


if __name__ == "__main__":
    for path in write_seed_meshes(sys.argv[1] if len(sys.argv) > 1 else "meshes"):
        print(path)
