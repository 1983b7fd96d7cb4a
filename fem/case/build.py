"""Case (validated schema) + mesh → :class:`fem.model.Model`, with every name resolved.

A set or reference point that does not exist is an error at the line of the case
file that names it, listing the close matches and the available names.
"""

from __future__ import annotations

import difflib
from pathlib import Path

import numpy as np

from fem import casefile
from fem.case.schema import Case
from fem.case.selections import add_selections
from fem.dofs import COMPONENT_INDEX
from fem.elements import FAMILIES, KIND_OF_CELL, surface
from fem.errors import InputError
from fem.mesh.files import GEOMETRY_SUFFIXES, load_mesh
from fem.mesh.topology import MeshData, inward_normals, member
from fem.model import (
    Connector,
    DistributingCoupling,
    Gravity,
    KinematicCoupling,
    LoadCase,
    Model,
    NodalLoad,
    Part,
    PointMass,
    Support,
    SurfaceLoad,
    Tie,
)


def missing_name(kind: str, name: str, have: list[str], where: str, source: str) -> InputError:
    """ "no <kind> named <name>" at ``where``, with the close matches and the names there are
    (``source`` says where names come from)."""
    close = difflib.get_close_matches(name, have, n=3)
    hint = f"did you mean {', '.join(map(repr, close))}? " if close else ""
    return InputError(
        f"no {kind} named {name!r}",
        where,
        f"{hint}available: {', '.join(have) or 'none'} ({source})",
    )


class Names:
    """Resolves names to sets with error messages at the right line."""

    def __init__(self, path: Path, lines: dict, mesh: MeshData, rps: dict[str, int]):
        self.path, self.lines, self.mesh, self.rps = path, lines, mesh, rps

    def where(self, *loc) -> str:
        return casefile.where(self.path, self.lines, loc)

    def _missing(self, kind: str, name: str, have, loc) -> InputError:
        return missing_name(
            kind, name, sorted(have), self.where(*loc), "gmsh physical groups, meshio sets, sets:"
        )

    def _nonempty(self, kind: str, name: str, items: np.ndarray, loc) -> np.ndarray:
        """``items``, unless the set is empty: a load on it would be lost, a support or a
        coupling on it would hold nothing."""
        if items.size == 0:
            raise InputError(
                f"{kind} {name!r} is empty",
                self.where(*loc),
                "name a set with nodes in it (a gmsh physical group whose entities were meshed)",
            )
        return items

    def node_set(self, name: str, loc) -> np.ndarray:
        if name in self.mesh.node_sets:
            return self._nonempty("node set", name, self.mesh.node_sets[name], loc)
        if name in self.rps:
            return np.array([self.rps[name]])
        raise self._missing("node set", name, self.mesh.node_sets, loc)

    def facet_set(self, name: str, loc) -> np.ndarray:
        if name in self.mesh.facet_sets:
            return self._nonempty("facet set", name, self.mesh.facet_sets[name], loc)
        raise self._missing("facet set (surface group)", name, self.mesh.facet_sets, loc)

    def rp(self, name: str, loc) -> int:
        """A reference point, or a one-node set (e.g. a gmsh physical point at a beam end)."""
        if name in self.rps:
            return self.rps[name]
        nodes = self.mesh.node_sets.get(name)
        if nodes is not None and nodes.size == 1:
            return int(nodes[0])
        if nodes is not None:
            raise InputError(
                f"{name!r} is a node set of {nodes.size} nodes, not a single point",
                self.where(*loc),
                "name a reference point, or a gmsh physical point with one node",
            )
        have = list(self.rps) + [k for k, v in self.mesh.node_sets.items() if v.size == 1]
        raise self._missing("reference point", name, have, loc)


PART_PROPERTIES = {  # case-file key → example, for the families that need it
    "section": "section: {type: tube, outer_diameter: 20, wall: 2}",
    "orientation": "orientation: [0, 0, 1]",
    "thickness": "thickness: <mm>",
}
SECTION_TYPES_WITH_NU = ("circle", "tube", "rectangle", "hollow_rectangle", "i_section")


def build_model(case: Case, path: Path, lines: dict, mesh: MeshData | None = None) -> Model:
    """Resolve the case against its mesh (meshing it if needed) and build the model."""
    path = Path(path)
    mesh = _mesh(case, path, lines) if mesh is None else mesh
    mesh = add_selections(mesh, case.sets, path, lines, [r.name for r in case.reference_points])
    n_mesh = mesh.points.shape[0]
    rp_xyz = np.array([r.at for r in case.reference_points], float).reshape(-1, 3)
    rps = {r.name: n_mesh + i for i, r in enumerate(case.reference_points)}
    _unique_names(case, path, lines)
    points = np.vstack([mesh.points, rp_xyz])
    names = Names(path, lines, mesh, rps)
    parts = tuple(_part(ps, ("parts", i), names) for i, ps in enumerate(case.parts))
    if case.output.tip is not None:
        names.node_set(case.output.tip, ("output", "tip"))  # must resolve: an error otherwise
    kin, dist = _couplings(case, names, points)
    loads, gravity = _loads(case.loads, names, points, parts)
    return Model(
        points,
        parts,
        dict(mesh.node_sets),
        dict(mesh.facet_sets),
        rps,
        _supports(case, names),
        kin,
        dist,
        _connectors(case, names),
        loads,
        gravity,
        _load_cases(case, names, points, parts),
        _ties(case, names, points),
        _point_masses(case, names),
    )


def _unique_names(case: Case, path: Path, lines: dict) -> None:
    """Part and reference-point names key results and other entries: one of each name."""
    for section, what in (("parts", "part"), ("reference_points", "reference point")):
        first: dict[str, int] = {}
        for i, item in enumerate(getattr(case, section)):
            if item.name in first:
                raise InputError(
                    f"{what} name {item.name!r} repeats ({section}[{first[item.name]}] has it)",
                    casefile.where(path, lines, (section, i, "name")),
                    f"give each {what} its own name",
                )
            first[item.name] = i


def _mesh(case: Case, path: Path, lines: dict) -> MeshData:
    mfile = (path.parent / case.mesh.file).resolve()
    opts = {}
    if mfile.suffix.lower() in GEOMETRY_SUFFIXES:
        m = case.mesh
        opts = {"order": m.order, "size": m.size, "size_min": m.size_min, "threads": m.threads}
    try:
        mesh = load_mesh(mfile, **opts)
    except InputError as exc:
        where = casefile.where(path, lines, ("mesh", "file"))
        raise InputError(exc.what, where, exc.fix) from None
    if not opts and "order" in case.mesh.model_fields_set:
        # order applies to meshes the run generates; a read mesh is used as it is, so an
        # order that disagrees with it would silently change the element (TET4 vs TET10)
        want = {1: "tetra", 2: "tetra10"}[case.mesh.order]
        other = {
            ps.cells: mesh.cell_sets[ps.cells][0] for ps in case.parts if ps.cells in mesh.cell_sets
        }
        wrong = {k: t for k, t in other.items() if t in ("tetra", "tetra10") and t != want}
        if wrong:
            name, ctype = next(iter(wrong.items()))
            raise InputError(
                f"mesh.order is {case.mesh.order}, but {mfile.name} holds "
                f"{'linear (TET4)' if ctype == 'tetra' else 'quadratic (TET10)'} tetrahedra in "
                f"cell set {name!r}; order only applies to meshes the run generates "
                f"(from {', '.join(GEOMETRY_SUFFIXES)})",
                casefile.where(path, lines, ("mesh", "order")),
                "remove mesh.order (the mesh is used as it is), or give a mesh of the order "
                "you want",
            )
    return mesh


def mesh_warnings(case: Case) -> list[str]:
    """Mesh options the run ignores: size, size_min and threads of a mesh it reads."""
    if Path(case.mesh.file).suffix.lower() in GEOMETRY_SUFFIXES:
        return []
    ignored = sorted({"size", "size_min", "threads"} & case.mesh.model_fields_set)
    if not ignored:
        return []
    return [
        f"mesh.{', mesh.'.join(ignored)} ignored: {case.mesh.file} is a mesh, read as it is "
        f"(these options apply to meshes the run generates from {', '.join(GEOMETRY_SUFFIXES)})"
    ]


def _part(ps, loc: tuple, names: Names) -> Part:
    from fem.mesh.checks import check_cells
    from materials import material_from_spec

    mesh = names.mesh
    if ps.cells not in mesh.cell_sets:
        raise names._missing("cell set", ps.cells, mesh.cell_sets, (*loc, "cells"))
    ctype, cells = mesh.cell_sets[ps.cells]
    kind = KIND_OF_CELL.get(ctype)
    if kind is None:
        raise InputError(f"cells of type {ctype} cannot form a part", names.where(*loc, "cells"))
    check_cells(ctype, mesh.points, cells, names.where(*loc, "cells"), f"cell set {ps.cells!r}")
    needs = FAMILIES[kind].properties
    for key in PART_PROPERTIES:
        if getattr(ps, key) is not None and key not in needs:
            raise InputError(
                f"{key} does not apply to {kind} cells", names.where(*loc, key), f"remove {key}"
            )
    missing = [k for k in needs if getattr(ps, k) is None]
    if missing:
        raise InputError(
            f"part {ps.name!r} is made of {ctype} cells ({FAMILIES[kind].description}): it "
            f"needs {' and '.join(needs)}",
            names.where(*loc),
            "e.g. " + ", ".join(PART_PROPERTIES[k] for k in needs),
        )
    mat = material_from_spec(ps.material, names.where(*loc, "material"))
    section = orientation = thickness = None
    if "section" in needs:
        from fem.elements.sections import section_from_spec

        spec = dict(ps.section)
        if spec.get("type") in SECTION_TYPES_WITH_NU:
            spec.setdefault("nu", mat.nu)  # Cowper's shear coefficients depend on ν
        section = section_from_spec(spec, names.where(*loc, "section"))
    if "orientation" in needs:
        orientation = np.asarray(ps.orientation, float)
    if "thickness" in needs:
        thickness = float(ps.thickness)
    return Part(ps.name, kind, cells, mat, section, orientation, thickness)


def _target_nodes(names: Names, spec, loc: tuple) -> np.ndarray:
    """Nodes of ``spec.nodes`` (a set) or ``spec.reference`` (one point)."""
    if spec.nodes is not None:
        return names.node_set(spec.nodes, (*loc, "nodes"))
    return np.array([names.rp(spec.reference, (*loc, "reference"))])


def _supports(case: Case, names: Names) -> tuple[Support, ...]:
    out = []
    for i, s in enumerate(case.supports):
        nodes = _target_nodes(names, s, ("supports", i))
        comps = [COMPONENT_INDEX[c] for c in s.fix] + [COMPONENT_INDEX[c] for c in s.prescribed]
        vals = [0.0] * len(s.fix) + list(s.prescribed.values())
        name = s.name or f"support[{i}] ({s.nodes or s.reference})"
        out.append(Support(name, nodes, tuple(comps), tuple(vals)))
    return tuple(out)


def _couplings(case: Case, names: Names, points: np.ndarray):
    kin, dist = [], []
    for i, c in enumerate(case.couplings):
        loc = ("couplings", i)
        ref = names.rp(c.reference, (*loc, "reference"))
        nodes = names.node_set(c.nodes, (*loc, "nodes"))
        if c.type == "kinematic":
            comps = tuple(COMPONENT_INDEX[d] for d in (c.dofs or COMPONENT_INDEX))
            kin.append(KinematicCoupling(c.name, ref, nodes, comps))
            continue
        if c.weighting == "area":  # tributary area ∫ N_a dA of each node
            fac = names.facet_set(c.nodes, (*loc, "nodes"))
            N, dA = surface.area_vectors(points[fac])
            wa = np.einsum("eq,qa->ea", np.linalg.norm(dA, axis=2), N)
            w = np.bincount(fac.ravel(), weights=wa.ravel(), minlength=points.shape[0])[nodes]
            w[np.abs(w) <= 1e-12 * np.abs(w).max()] = 0.0  # TRI6 corners: ∫N dA = 0 exactly
        else:
            w = np.ones(nodes.size)
        dist.append(DistributingCoupling(c.name, ref, nodes, w))
    return tuple(kin), tuple(dist)


def _connectors(case: Case, names: Names) -> tuple[Connector, ...]:
    out = []
    for i, c in enumerate(case.connectors):
        loc = ("connectors", i)
        axis_b = None if c.axis_b is None else np.asarray(c.axis_b, float)
        a, b = names.rp(c.a, (*loc, "a")), names.rp(c.b, (*loc, "b"))
        out.append(
            Connector(c.name, c.type, a, b, np.asarray(c.axis, float), axis_b, dict(c.stiffness))
        )
    return tuple(out)


def _point_masses(case: Case, names: Names) -> tuple[PointMass, ...]:
    """``point_masses:`` on their reference points; rotary inertia needs rotations there."""
    out = []
    for i, pm in enumerate(case.point_masses):
        node = names.rp(pm.reference, ("point_masses", i, "reference"))
        name = pm.name or f"point_masses[{i}] ({pm.reference})"
        out.append(PointMass(node, float(pm.mass), tuple(float(x) for x in pm.inertia), name))
    return tuple(out)


def _ties(case: Case, names: Names, points: np.ndarray) -> tuple[Tie, ...]:
    """``ties:`` resolved: slave node set, master facets, tolerance (default 5 % of the
    master facets' mean edge length, like Abaqus' default position tolerance)."""
    out = []
    for i, t in enumerate(case.ties):
        loc = ("ties", i)
        slave = names.node_set(t.slave, (*loc, "slave"))
        master = names.facet_set(t.master, (*loc, "master"))
        tol = t.tolerance
        if tol is None:
            c = points[master[:, :3]]
            edges = np.linalg.norm(c - np.roll(c, 1, axis=1), axis=2)
            tol = 0.05 * float(edges.mean()) if edges.size else 0.0
        out.append(Tie(t.name, slave, master, float(tol)))
    return tuple(out)


def _load_cases(
    case: Case, names: Names, points: np.ndarray, parts: tuple[Part, ...]
) -> tuple[LoadCase, ...]:
    """``load_cases:`` of the case, each resolved like the step's ``loads:``."""
    out = []
    for k, lc in enumerate(case.load_cases):
        loads, gravity = _loads(lc.loads, names, points, parts, ("load_cases", k, "loads"))
        out.append(LoadCase(lc.name, loads, gravity))
    return tuple(out)


def _pressure_normals(ld, fac, names: Names, points, solid_cells, loc) -> np.ndarray:
    """Unit vectors ``(n, 3)`` a positive pressure pushes each facet along.

    A face of a solid: into the solid (``*DSLOAD, P``).  Any other facet is a shell facet:
    against its right-hand normal (Abaqus: positive pressure on the SPOS face), along it
    with ``side: SNEG``, or the way of ``direction``.
    """
    p = points[fac[:, :3]]
    nrm = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    size = np.linalg.norm(nrm, axis=1, keepdims=True)
    if np.any(size == 0):
        raise InputError(
            f"pressure on {ld.facets!r}: {int((size == 0).sum())} facet(s) have zero area",
            names.where(*loc, "facets"),
            "remove the degenerate facets from the surface (re-mesh)",
        )
    nrm = nrm / size
    on_solid = surface_of_solids(fac, solid_cells)
    if on_solid.any() and (ld.side is not None or ld.direction is not None):
        raise InputError(
            f"pressure on {ld.facets!r}: side/direction apply to shell facets, and "
            f"{int(on_solid.sum())} of its facets are faces of a solid, where a positive "
            "pressure always pushes into the solid",
            names.where(*loc, "side" if ld.side is not None else "direction"),
            "remove side/direction (or give a negative value to pull)",
        )
    push = -nrm  # SPOS: against the normal of the node order
    if ld.side == "SNEG":
        push = nrm
    elif ld.direction is not None:
        d = np.asarray(ld.direction, float)
        along = nrm @ d
        flat = np.abs(along) <= 1e-6 * np.linalg.norm(d)
        if flat.any():
            raise InputError(
                f"pressure on {ld.facets!r}: direction {list(d)} lies in the plane of "
                f"{int(flat.sum())} facet(s), so it cannot tell their side",
                names.where(*loc, "direction"),
                "give a direction across the surface, or use side: SPOS | SNEG",
            )
        push = nrm * np.sign(along)[:, None]
    if on_solid.any():
        tets = np.vstack(solid_cells)
        push[on_solid] = inward_normals(fac[on_solid], tets, points)
    return push


def surface_of_solids(fac: np.ndarray, solid_cells: list) -> np.ndarray:
    """``(n,)`` bool: which facets are faces of a solid cell (sorted-corner join)."""
    if not solid_cells:
        return np.zeros(fac.shape[0], bool)
    from fem.elements import tet4

    faces = np.vstack(solid_cells)[:, tet4.FACES].reshape(-1, 3)
    return member(np.sort(fac[:, :3], axis=1), np.sort(faces, axis=1))


def _loads(specs, names: Names, points: np.ndarray, parts: tuple[Part, ...], at=("loads",)):
    loads: list = []
    gravity = None
    solid_cells = [p.cells[:, :4] for p in parts if FAMILIES[p.kind].is_solid]
    for i, ld in enumerate(specs):
        loc = (*at, i)
        name = ld.name or f"load[{i}]"
        if ld.type == "gravity":
            if gravity is not None:
                raise InputError("gravity given twice", names.where(*loc), "keep one")
            gravity = Gravity(np.asarray(ld.acceleration, float))
        elif ld.type in ("force", "moment"):
            vec = np.asarray(ld.total, float)
            zero = np.zeros(3)
            total = np.concatenate([vec, zero] if ld.type == "force" else [zero, vec])
            nodes = _target_nodes(names, ld, loc)
            loads.append(NodalLoad(name, nodes, total, follows=ld.follows))
        elif ld.type == "traction":
            fac = names.facet_set(ld.facets, (*loc, "facets"))
            loads.append(SurfaceLoad(name, fac, total=np.asarray(ld.total, float)))
        else:
            fac = names.facet_set(ld.facets, (*loc, "facets"))
            inward = _pressure_normals(ld, fac, names, points, solid_cells, loc)
            loads.append(
                SurfaceLoad(name, fac, pressure=float(ld.value), inward=inward, follows=ld.follows)
            )
    return tuple(loads), gravity
