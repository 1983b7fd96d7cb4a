"""Meshes in: gmsh (geometry scripts, CAD, .msh) and meshio files, as plain arrays + named sets.

gmsh physical groups (or meshio cell/point sets) become named sets:
volumes → cell sets, surfaces → facet + node sets (and shell cells), curves →
node sets (and beam cells), points → node sets.  Node order is VTK/meshio;
the gmsh → VTK permutation tables are explicit below.  Quadratic lines and
triangles used as beams/shells are split into linear ones (their mid-nodes
would otherwise carry no stiffness).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fem.errors import InputError

# gmsh element type → (kind, permutation gmsh → VTK)
GMSH_TYPES = {
    1: ("line", [0, 1]),
    8: ("line3", [0, 1, 2]),
    2: ("triangle", [0, 1, 2]),
    9: ("triangle6", [0, 1, 2, 3, 4, 5]),
    4: ("tetra", [0, 1, 2, 3]),
    11: ("tetra10", [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]),  # gmsh edges (2,3),(1,3) → VTK (1,3),(2,3)
    15: ("vertex", [0]),
}
KIND_OF_CELL = {"tetra": "tet4", "tetra10": "tet10", "line": "beam2", "triangle": "tri3"}


@dataclass(frozen=True)
class MeshData:
    """Mesh as arrays.

    Attributes:
        points: ``(n, 3)`` mm.
        cell_sets: ``{name: (cell type, (n_cells, k) node indices)}`` (VTK names).
        node_sets: ``{name: (m,) node indices}``.
        facet_sets: ``{name: (n_facets, 3 | 6) node indices}``.
    """

    points: np.ndarray
    cell_sets: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    facet_sets: dict[str, np.ndarray] = field(default_factory=dict)


def split_line3(c: np.ndarray) -> np.ndarray:
    """Quadratic lines ``(n, 3)`` (ends, mid) → linear ``(2n, 2)``."""
    return np.vstack([c[:, [0, 2]], c[:, [2, 1]]])


def split_triangle6(c: np.ndarray) -> np.ndarray:
    """TRI6 ``(n, 6)`` → four TRI3 ``(4n, 3)``, same orientation."""
    return np.vstack([c[:, [0, 3, 5]], c[:, [3, 1, 4]], c[:, [5, 4, 2]], c[:, [3, 4, 5]]])


def mesh_with_gmsh(
    path: Path,
    order: int = 2,
    size: float | None = None,
    size_min: float | None = None,
    threads: int = 1,
) -> MeshData:
    """Mesh a gmsh script (.geo) or CAD file (.step/.brep) and return arrays + physical groups.

    One thread by default: gmsh's parallel meshers are not deterministic.
    """
    import gmsh

    path = Path(path)
    if not path.exists():
        raise InputError(
            f"geometry file {path} does not exist", fix="check the path (relative to the case file)"
        )
    initialized_here = not gmsh.isInitialized()
    if initialized_here:
        gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.option.setNumber("Mesh.RandomFactor", 1e-9)
        gmsh.model.add("case")
        gmsh.open(str(path))
        if path.suffix.lower() != ".msh":
            if size is not None:
                gmsh.option.setNumber("Mesh.MeshSizeMax", size)
            if size_min is not None:
                gmsh.option.setNumber("Mesh.MeshSizeMin", size_min)
            gmsh.option.setNumber("Mesh.ElementOrder", order)
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
            gmsh.model.mesh.generate(gmsh.model.getDimension())
        return _from_gmsh_model()
    except Exception as exc:  # gmsh raises plain Exception with its log message
        if isinstance(exc, InputError):
            raise
        raise InputError(
            f"gmsh could not mesh {path}: {exc}",
            fix="open the file in the gmsh GUI to see the problem",
        ) from exc
    finally:
        gmsh.model.remove()
        if initialized_here:
            gmsh.finalize()


def _from_gmsh_model() -> MeshData:
    import gmsh

    tags, coords, _ = gmsh.model.mesh.getNodes()
    order = np.argsort(tags)
    tags = tags[order]
    points = coords.reshape(-1, 3)[order]
    lut = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    lut[tags] = np.arange(tags.size)
    cell_sets: dict[str, tuple[str, np.ndarray]] = {}
    node_sets: dict[str, np.ndarray] = {}
    facet_sets: dict[str, np.ndarray] = {}
    for dim, ptag in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(dim, ptag) or f"physical_{dim}_{ptag}"
        blocks: dict[str, list[np.ndarray]] = {}
        for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, ptag):
            etypes, _, enodes = gmsh.model.mesh.getElements(dim, ent)
            for et, en in zip(etypes, enodes, strict=True):
                if int(et) not in GMSH_TYPES:
                    raise InputError(
                        f"gmsh element type {int(et)} in group {name!r} is not supported",
                        fix="mesh with tetrahedra/triangles/lines (Mesh.RecombineAll = 0)",
                    )
                kind, perm = GMSH_TYPES[int(et)]
                conn = lut[en.astype(np.int64)].reshape(-1, len(perm))[:, perm]
                blocks.setdefault(kind, []).append(conn)
        merged = {k: np.vstack(v) for k, v in blocks.items()}
        nodes = (
            np.unique(np.concatenate([c.ravel() for c in merged.values()]))
            if merged
            else np.zeros(0, np.int64)
        )
        node_sets[name] = nodes
        if dim == 3:
            if len(merged) != 1:
                raise InputError(f"volume group {name!r} mixes element types {list(merged)}")
            ((kind, conn),) = merged.items()
            cell_sets[name] = (kind, conn)
        elif dim == 2:
            tri = merged.get("triangle6", merged.get("triangle"))
            if tri is not None:
                facet_sets[name] = tri
                cell_sets[name] = ("triangle", split_triangle6(tri) if tri.shape[1] == 6 else tri)
        elif dim == 1:
            lines = merged.get("line3", merged.get("line"))
            if lines is not None:
                cell_sets[name] = ("line", split_line3(lines) if lines.shape[1] == 3 else lines)
    return compact(MeshData(points, cell_sets, node_sets, facet_sets))


def compact(mesh: MeshData) -> MeshData:
    """Drop nodes that no set uses (e.g. arc centre points of gmsh's built-in kernel).

    Such nodes would carry DOFs without stiffness and stop the run as a mechanism;
    gmsh's own .msh export drops them too.  Node indices are renumbered consistently.
    """
    used = [c.ravel() for _, c in mesh.cell_sets.values()]
    used += [v.ravel() for v in mesh.node_sets.values()] + [
        f.ravel() for f in mesh.facet_sets.values()
    ]
    keep = np.unique(np.concatenate(used)) if used else np.zeros(0, np.int64)
    if keep.size == mesh.points.shape[0]:
        return mesh
    new = np.full(mesh.points.shape[0], -1, dtype=np.int64)
    new[keep] = np.arange(keep.size)
    return MeshData(
        mesh.points[keep],
        {k: (t, new[c]) for k, (t, c) in mesh.cell_sets.items()},
        {k: new[v] for k, v in mesh.node_sets.items()},
        {k: new[f] for k, f in mesh.facet_sets.items()},
    )


def read_meshio(path: Path) -> MeshData:
    """Any meshio-readable file; cell sets and point sets by name (gmsh .msh included)."""
    import meshio

    try:
        m = meshio.read(path)
    except Exception as exc:
        raise InputError(
            f"cannot read mesh {path}: {exc}", fix="give a .msh/.vtu/.inp file meshio reads"
        ) from exc
    cell_sets: dict[str, tuple[str, np.ndarray]] = {}
    facet_sets: dict[str, np.ndarray] = {}
    node_sets = {k: np.asarray(v, np.int64) for k, v in m.point_sets.items()}
    for name, per_block in m.cell_sets.items():
        for block, idx in zip(m.cells, per_block, strict=True):
            idx = np.asarray(idx, dtype=np.int64)
            if idx.size == 0:
                continue
            conn = block.data[idx]
            if block.type in ("triangle", "triangle6"):
                facet_sets[name] = conn
            ctype = block.type
            if ctype == "triangle6":
                conn, ctype = split_triangle6(conn), "triangle"
            if ctype == "line3":
                conn, ctype = split_line3(conn), "line"
            cell_sets[name] = (ctype, conn)
            node_sets.setdefault(name, np.unique(conn))
    return compact(MeshData(np.asarray(m.points, float)[:, :3], cell_sets, node_sets, facet_sets))


def load_mesh(path: Path, **gmsh_options) -> MeshData:
    """Dispatch on the suffix: gmsh geometry/CAD/.msh through gmsh, the rest through meshio."""
    suffix = Path(path).suffix.lower()
    if suffix in (".geo", ".step", ".stp", ".brep", ".iges", ".igs", ".msh"):
        return mesh_with_gmsh(Path(path), **gmsh_options)
    return read_meshio(Path(path))


def inward_normals(facets: np.ndarray, tets: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Unit normals ``(n_facets, 3)`` pointing into the solid that owns each facet.

    Each facet's corner triple is matched (sorted-key join, no loops) to a tetrahedron face;
    the normal is oriented towards that tetrahedron's fourth vertex.
    """
    from fem import tet4

    corners = tets[:, :4]
    faces = corners[:, tet4.FACES]  # (e, 4, 3)
    opp = corners[:, [3, 2, 0, 1]]  # vertex opposite each face in tet4.FACES order
    key_f = np.sort(faces.reshape(-1, 3), axis=1)
    key_q = np.sort(facets[:, :3], axis=1)
    n = points.shape[0] + 1
    kf = (key_f[:, 0] * n + key_f[:, 1]) * n + key_f[:, 2]
    kq = (key_q[:, 0] * n + key_q[:, 1]) * n + key_q[:, 2]
    order = np.argsort(kf)
    pos = np.searchsorted(kf[order], kq)
    pos = np.minimum(pos, kf.size - 1)
    hit = kf[order][pos] == kq
    if not hit.all():
        raise InputError(
            f"{int((~hit).sum())} facet(s) of a surface set are not faces of any solid cell",
            fix="pressure needs a surface on the boundary of a meshed volume",
        )
    face = order[pos]
    other = opp.reshape(-1)[face]
    p = points[facets[:, :3]]
    nrm = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    towards = points[other] - p.mean(axis=1)
    return nrm * np.sign(np.einsum("ij,ij->i", nrm, towards))[:, None]
