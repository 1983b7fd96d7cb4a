"""gmsh as the mesh source: one session manager, geometry scripts/CAD/.msh → :class:`MeshData`.

gmsh physical groups become named sets: volumes → cell sets, surfaces → facet +
node sets (and shell cells), curves → node sets (and beam cells), points → node
sets; a model without physical groups (a STEP/BREP part) gets one set per entity,
``volume<tag>`` … ``point<tag>``, and ``all`` (:func:`named_groups`).  The gmsh → VTK
node permutation tables are explicit below.  Quadratic lines and triangles used as
beams/shells are split into linear ones (their mid-nodes would otherwise carry no
stiffness).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from fem.errors import InputError
from fem.mesh.topology import MeshData, compact, split_line3, split_triangle6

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


@contextmanager
def session(name: str = "model", threads: int = 1) -> Iterator[None]:
    """One gmsh model for the duration of the block; gmsh initialised here if it is not yet.

    Quiet terminal, ``threads`` meshing threads (1 by default: gmsh's parallel meshers are
    not deterministic) and a tiny random factor so that the same input gives the same mesh.
    The model is removed afterwards and gmsh finalised if this block initialised it.
    """
    import gmsh

    initialized_here = not gmsh.isInitialized()
    if initialized_here:
        # interruptible=False: gmsh would set SIGINT to SIG_DFL (and never restore it), so
        # that Ctrl-C killed the run outright, leaving its temporary output folder behind.
        gmsh.initialize(["-noenv"], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.option.setNumber("Mesh.RandomFactor", 1e-9)
        _seed_c_random()
        gmsh.model.add(name)
        yield
    finally:
        gmsh.model.remove()
        if initialized_here:
            gmsh.finalize()


def _seed_c_random() -> None:
    """Seed the C library's ``rand()``, which gmsh's meshers draw on (the random factor's
    perturbation, point shuffles), so that the same input meshes the same way in any
    process.  Why: unseeded, the same ATHENA-1 case meshed two of its bodies with 36 and 17
    elements more or fewer from one run to the next (91,479 against 91,426 nodes at size
    factor 1.6, measured four times; with the seed, twice the same element counts)."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    try:
        ctypes.CDLL(name).srand(0)
    except (OSError, AttributeError, TypeError):  # no C library found by that name: no seed
        pass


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
    try:
        with session("case", threads):
            gmsh.open(str(path))
            if path.suffix.lower() != ".msh":
                if size is not None:
                    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
                if size_min is not None:
                    gmsh.option.setNumber("Mesh.MeshSizeMin", size_min)
                gmsh.option.setNumber("Mesh.ElementOrder", order)
                gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
                gmsh.model.mesh.generate(gmsh.model.getDimension())
            return mesh_from_gmsh_model()
    except InputError:
        raise
    except Exception as exc:  # gmsh raises plain Exception with its log message
        raise InputError(
            f"gmsh could not mesh {path}: {exc}",
            fix="open the file in the gmsh GUI to see the problem",
        ) from exc


ENTITY_PREFIX = {0: "point", 1: "curve", 2: "surface", 3: "volume"}


def named_groups() -> list[tuple[int, str, list[int]]]:
    """``(dim, name, entity tags)`` of the current model's physical groups.

    A model without any physical group (a STEP/BREP part, a bare script or .msh) gets one
    group per geometric entity, named by its gmsh tag: ``volume<tag>``, ``surface<tag>``,
    ``curve<tag>``, ``point<tag>``, and ``all``: every entity of the highest dimension (the
    whole solid).  Tags are those gmsh shows in its GUI (Tools > Visibility) for the file.
    """
    import gmsh

    groups = gmsh.model.getPhysicalGroups()
    if groups:
        return [
            (
                dim,
                gmsh.model.getPhysicalName(dim, ptag) or f"physical_{dim}_{ptag}",
                list(gmsh.model.getEntitiesForPhysicalGroup(dim, ptag)),
            )
            for dim, ptag in groups
        ]
    entities = gmsh.model.getEntities()
    out = [(dim, f"{ENTITY_PREFIX[dim]}{tag}", [tag]) for dim, tag in entities]
    top = max((dim for dim, _ in entities), default=-1)
    if top >= 0:
        out.append((top, "all", [tag for dim, tag in entities if dim == top]))
    return out


def mesh_from_gmsh_model() -> MeshData:
    """The current gmsh model's mesh and physical groups (or, without any, its entities:
    :func:`named_groups`) as :class:`MeshData`."""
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
    for dim, name, entities in named_groups():
        blocks: dict[str, list[np.ndarray]] = {}
        for ent in entities:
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
