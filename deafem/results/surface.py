"""Export of deformed boundary surfaces as triangle meshes (trimesh)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh


def deformed_surface(mesh, facets: np.ndarray, vertex_displacement: np.ndarray, *,
                     mirror_y: float | None = None) -> trimesh.Trimesh:
    """Triangle mesh of the given quadrilateral boundary ``facets`` of a
    scikit-fem hexahedral ``mesh`` in the deformed configuration (m).

    ``vertex_displacement`` has shape (n_vertices, 3). With ``mirror_y`` the
    surface is reflected about the plane y = mirror_y and joined to itself
    (the full plate from a half model)."""
    quads = mesh.facets[:, np.asarray(facets)].T              # (nf, 4), order not guaranteed cyclic
    P = mesh.p.T
    # put the vertex opposite to the first one (farthest in the reference) third
    d = np.linalg.norm(P[quads[:, 1:]] - P[quads[:, :1]], axis=2)
    opp = np.argmax(d, axis=1) + 1
    rest = np.array([[2, 3], [1, 3], [1, 2]])[opp - 1]
    nf = len(quads)
    q = np.column_stack([quads[:, 0], quads[np.arange(nf), rest[:, 0]], quads[np.arange(nf), opp],
                         quads[np.arange(nf), rest[:, 1]]])
    pts = P + np.asarray(vertex_displacement)
    tris = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    used = np.unique(tris)
    remap = -np.ones(pts.shape[0], dtype=np.int64)
    remap[used] = np.arange(len(used))
    verts, faces = pts[used], remap[tris]
    if mirror_y is not None:
        mv = verts.copy()
        mv[:, 1] = 2.0 * mirror_y - mv[:, 1]
        faces = np.concatenate([faces, faces[:, ::-1] + len(verts)])
        verts = np.concatenate([verts, mv])
    surf = trimesh.Trimesh(vertices=verts, faces=faces, process=True)
    surf.fix_normals()
    return surf


def export_surface(surface: trimesh.Trimesh, path: str | Path) -> Path:
    """Write ``surface`` to ``path`` (format from the suffix: .stl or .ply; coordinates in m)."""
    path = Path(path)
    if path.suffix.lower() not in (".stl", ".ply"):
        raise ValueError(f"surface format must be .stl or .ply, got {path.suffix!r}")
    surface.export(path)
    return path
