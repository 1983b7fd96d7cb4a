"""Case-file schema (strict) for mesh-based models — DESIGN.md "Contracts".

Unknown keys, wrong types and missing fields are errors with file, line, field
and a suggestion.  Lengths mm, forces N, moments N·mm, stiffness N/mm or
N·mm/rad, accelerations mm/s².
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from fem import casefile
from fem.errors import InputError

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Component = Literal["ux", "uy", "uz", "rx", "ry", "rz"]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def F(default: Any = ..., doc: str = "", example: Any = None, **kw: Any) -> Any:
    """A schema field with its documentation: ``doc`` is the meaning and unit, shown in
    docs/case-file.md (generated from this schema by ``python -m fem.reference_docs``)."""
    return Field(default, description=doc, examples=None if example is None else [example], **kw)


class MeshSpec(Strict):
    """The mesh: a mesh file used as it is, or a geometry meshed by gmsh at run time."""

    file: str = F(
        doc="mesh (.msh, .inp, .vtu, … read as they are) or geometry (.geo, .step, .stp, .brep, "
        ".iges meshed by gmsh); path relative to the case file; gmsh physical groups or "
        "meshio sets name the sets",
        example="bracket.geo",
    )
    order: Literal[1, 2] = F(
        2, doc="element order of a generated mesh: 1 = TET4, 2 = TET10 (a read mesh keeps its own)"
    )
    size: float | None = F(None, doc="largest element size of a generated mesh, mm", gt=0)
    size_min: float | None = F(None, doc="smallest element size of a generated mesh, mm", gt=0)
    threads: int = F(1, doc="gmsh meshing threads (more than 1 is not deterministic)", ge=1)


class PartSpec(Strict):
    """One element block with one material; the element kind follows the cells."""

    name: str = F(doc="part name used in results and messages", example="body")
    cells: str = F(
        doc="cell set: tetrahedra → solid, lines → beam, triangles → shell", example="body"
    )
    material: str | dict[str, Any] = F(
        doc="library id (materials/library.yaml) or inline {E [MPa], nu, density [tonne/mm³], "
        "yield [MPa]}",
        example="aluminium-6061-t6",
    )
    section: dict[str, Any] | None = F(
        None,
        doc="beam cross-section, mm: {type: circle|tube|rectangle|hollow_rectangle|i_section|"
        "general, …dimensions} (docs/beam.md); beams only",
        example={"type": "tube", "outer_diameter": 20, "wall": 2},
    )
    orientation: Vec3 | None = F(
        None, doc="beam local y axis (approximate, Abaqus n1); beams only", example=[0, 0, 1]
    )
    thickness: float | None = F(None, doc="shell thickness, mm; shells only", gt=0)


class ReferencePointSpec(Strict):
    """A 6-DOF point (Abaqus reference point) for couplings, connectors, loads, supports."""

    name: str = F(doc="reference-point name", example="hole_rp")
    at: Vec3 = F(doc="position, mm", example=[40, 0, 5])


class CouplingSpec(Strict):
    """A node set tied to a reference point (Abaqus *COUPLING)."""

    name: str = F(doc="coupling name", example="hole")
    type: Literal["kinematic", "distributing"] = F(
        doc="kinematic: the nodes follow the RP rigidly (RBE2); distributing: the RP follows "
        "the weighted mean motion of the nodes (RBE3)"
    )
    reference: str = F(doc="reference point (or a one-node set)", example="hole_rp")
    nodes: str = F(doc="node set (or surface) coupled", example="hole_surface")
    dofs: list[Component] | None = F(
        None, doc="coupled components, kinematic only; default all six", example=["ux", "uy", "uz"]
    )
    weighting: Literal["uniform", "area"] = F(
        "uniform", doc="node weights, distributing only: uniform or tributary area"
    )

    @model_validator(mode="after")
    def _kinds(self):
        if self.type == "distributing" and self.dofs is not None:
            raise ValueError("dofs applies to kinematic couplings only (distributing uses all six)")
        if self.type == "kinematic" and self.weighting != "uniform":
            raise ValueError("weighting applies to distributing couplings only")
        return self


class ConnectorSpec(Strict):
    """A joint between two reference points (Abaqus *CONNECTOR SECTION); local x = axis."""

    name: str = F(doc="connector name", example="R1")
    type: Literal["lock", "hinge", "cylindrical", "prismatic", "universal", "spherical"] = F(
        doc="free relative motions: lock none; hinge rx; cylindrical ux, rx; prismatic ux; "
        "universal rx and the rotation about axis_b; spherical rx, ry, rz"
    )
    a: str = F(doc="first end: reference point or one-node set", example="rp_a")
    b: str = F(doc="second end: reference point or one-node set", example="rp_b")
    axis: Vec3 = F([1.0, 0.0, 0.0], doc="joint axis = local x (hinge, slot, cylinder axis)")
    axis_b: Vec3 | None = F(
        None, doc="second rotation axis of a universal joint (on body b)", example=[0, 1, 0]
    )
    stiffness: dict[Component, float] = F(
        {},
        doc="springs on local components: N/mm (ux uy uz) or N·mm/rad (rx ry rz); on a free "
        "component an elastic joint, on a locked one a compliant bearing",
        example={"rx": 5.0e5},
    )

    @model_validator(mode="after")
    def _universal(self):
        if not any(self.axis) or (self.axis_b is not None and not any(self.axis_b)):
            raise ValueError("a connector axis is the zero vector: give the joint's axis")
        if self.type == "universal" and self.axis_b is None:
            raise ValueError("a universal joint needs axis_b (the second rotation axis)")
        if self.type != "universal" and self.axis_b is not None:
            raise ValueError("axis_b applies to universal joints only")
        return self


class SupportSpec(Strict):
    """Fixed or prescribed components on a node set or a reference point (*BOUNDARY)."""

    name: str | None = F(None, doc="support name (for reactions and messages)", example="base")
    nodes: str | None = F(None, doc="node set supported (or give reference)", example="base")
    reference: str | None = F(None, doc="reference point supported (or give nodes)")
    fix: list[Component] = F(
        [], doc="components held at zero (global axes)", example=["ux", "uy", "uz"]
    )
    prescribed: dict[Component, float] = F(
        {}, doc="components given a value: mm or rad", example={"ux": 0.1}
    )

    @model_validator(mode="after")
    def _target(self):
        if (self.nodes is None) == (self.reference is None):
            raise ValueError(
                "give exactly one of nodes (a node set) or reference (a reference point)"
            )
        if not self.fix and not self.prescribed:
            raise ValueError("give fix: [ux, ...] and/or prescribed: {ux: value}")
        both = set(self.fix) & set(self.prescribed)
        if both:
            raise ValueError(f"{sorted(both)} are both fixed and prescribed")
        return self


class LoadSpec(Strict):
    """A load: force/moment at a node set or reference point, surface load, or gravity."""

    type: Literal["force", "moment", "traction", "pressure", "gravity"] = F(
        doc="force (N, at nodes: total/n per node, or at a reference point); moment (N·mm, at a "
        "reference point); traction (total N spread uniformly over facets); pressure (MPa, "
        "positive into the surface of a solid); gravity (every part, by its density)"
    )
    name: str | None = F(None, doc="load name", example="tip load")
    nodes: str | None = F(None, doc="node set of a force")
    reference: str | None = F(None, doc="reference point of a force or moment")
    facets: str | None = F(None, doc="surface (facet set) of a traction or pressure")
    total: Vec3 | None = F(
        None, doc="resultant force [N] or moment [N·mm], global axes", example=[0, 0, -30]
    )
    value: float | None = F(
        None,
        doc="pressure, MPa (N/mm²): on a solid's surface positive into the solid; on shell "
        "facets positive against the facet normal (Abaqus: on the SPOS face), see side",
    )
    side: Literal["SPOS", "SNEG"] | None = F(
        None,
        doc="pressure on shells: the face it acts on, as in Abaqus; SPOS (default) pushes "
        "against the normal of the node order (right-hand rule), SNEG along it",
    )
    direction: Vec3 | None = F(
        None,
        doc="pressure on shells, instead of side: a positive pressure pushes each facet the "
        "way of this vector (for meshes whose facet orientation is not known)",
        example=[0, 0, -1],
    )
    acceleration: Vec3 | None = F(
        None, doc="gravity acceleration, mm/s² (1 g = 9810)", example=[0, 0, -9810]
    )
    follows: bool = F(
        False,
        doc="nlgeom: a force or moment at a reference point that turns with the point's "
        "rotation (a follower load, Abaqus *CLOAD, FOLLOWER), or a pressure that acts on "
        "the deformed facets, normal to them and on their present area (Abaqus' NLGEOM "
        "pressure); default: fixed in direction (and, for a pressure, in area)",
    )

    @model_validator(mode="after")
    def _fields(self):
        t = self.type
        if (
            self.follows
            and t != "pressure"
            and (t not in ("force", "moment") or self.reference is None)
        ):
            raise ValueError(
                "follows applies to a pressure, or to a force or moment at a reference "
                "point (whose rotation it follows)"
            )
        need = {
            "force": ("total",),
            "moment": ("total", "reference"),
            "traction": ("total", "facets"),
            "pressure": ("value", "facets"),
            "gravity": ("acceleration",),
        }[t]
        for k in need:
            if getattr(self, k) is None:
                raise ValueError(f"a {t} load needs {k}")
        targets = [k for k in ("nodes", "reference", "facets") if getattr(self, k) is not None]
        if (t == "force" and len(targets) != 1) or (t == "force" and targets[0] == "facets"):
            raise ValueError("a force load needs exactly one of nodes or reference")
        if t == "gravity" and targets:
            raise ValueError("gravity acts on every part; it takes only acceleration")
        if t in ("traction", "pressure") and targets != ["facets"]:
            raise ValueError(f"a {t} load acts on facets only")
        if t != "pressure" and (self.side is not None or self.direction is not None):
            raise ValueError("side and direction apply to pressure loads only")
        if self.side is not None and self.direction is not None:
            raise ValueError("give side or direction, not both")
        if self.direction is not None and not any(self.direction):
            raise ValueError("direction is the zero vector: give the way the pressure pushes")
        return self


class PointMassSpec(Strict):
    """A concentrated mass on a reference point (Abaqus ``*MASS`` + ``*ROTARY INERTIA``):
    a motor, the instrument's drive.  Gravity acts on it; the frequency step vibrates it."""

    name: str | None = F(None, doc="name (for messages)", example="motor")
    reference: str = F(doc="reference point (or a one-node set) carrying the mass", example="rp")
    mass: float = F(doc="mass, tonne (1 kg = 0.001)", gt=0, example=0.0004)
    inertia: Vec3 = F(
        [0.0, 0.0, 0.0],
        doc="rotary inertia about global x, y, z through the point, tonne·mm² (kg·m² × 1000)",
    )

    @model_validator(mode="after")
    def _inertia(self):
        if any(i < 0 for i in self.inertia):
            raise ValueError("rotary inertia must be >= 0")
        return self


class StepSpec(Strict):
    """The analysis step: linear static (the default), natural frequencies or linear
    buckling."""

    type: Literal["static", "frequency", "buckling"] = F(
        "static",
        doc="static: the loads' linear response; frequency: natural frequencies and mode "
        "shapes of the supported model (loads are not used; Abaqus *FREQUENCY); buckling: "
        "load factors and modes of linear buckling about the static state of the loads "
        "(Abaqus *BUCKLE; solids, beams and shells)",
    )
    modes: int = F(
        10,
        doc="frequency or buckling step: how many of the lowest modes (default 10; buckling 5)",
        ge=1,
        le=500,
    )
    nlgeom: bool = F(
        False,
        doc="static step: geometrically nonlinear (solids total Lagrangian, St. Venant-"
        "Kirchhoff; beams and shells corotational; couplings and connectors with their "
        "offsets and frames turning; loads keep their direction unless they follow; "
        "Abaqus NLGEOM)",
    )
    increments: int = F(
        5, doc="nlgeom: equal load increments (halved on divergence)", ge=1, le=1000
    )
    tolerance: float = F(
        1e-8, doc="nlgeom: relative residual and increment norms of convergence", gt=0, lt=1e-2
    )

    @model_validator(mode="before")
    @classmethod
    def _buckling_modes(cls, data):
        # a buckling step's own default (5, not 10); set before validation because the
        # model is frozen afterwards
        if isinstance(data, dict) and data.get("type") == "buckling" and "modes" not in data:
            return {**data, "modes": 5}
        return data

    @model_validator(mode="after")
    def _modes(self):
        if self.type == "static" and "modes" in self.model_fields_set:
            raise ValueError(
                "modes applies to a frequency or buckling step (type: frequency or buckling)"
            )
        if self.type != "static" and self.nlgeom:
            raise ValueError("nlgeom applies to a static step (type: static)")
        nl_keys = {"increments", "tolerance"} & self.model_fields_set
        if nl_keys and not self.nlgeom:
            keys = ", ".join(sorted(nl_keys))
            raise ValueError(f"{keys} apply to a nonlinear step (nlgeom: true)")
        return self


class TieSpec(Strict):
    """Two surfaces glued where they touch (Abaqus ``*TIE``): each slave node follows the
    point of the master surface it lies on (the master facet's shape functions)."""

    name: str = F(doc="tie name", example="glue")
    slave: str = F(
        doc="slave side: a node set (or a surface's nodes); usually the finer mesh",
        example="bracket_face",
    )
    master: str = F(
        doc="master side: a surface (facet set) — faces of a solid or shell triangles",
        example="plate_face",
    )
    tolerance: float | None = F(
        None,
        doc="largest distance from a slave node to the master surface, mm; default 5 % of "
        "the master facets' mean edge length",
        gt=0,
    )


class CameraSpec(Strict):
    """The view of the images: fitted to the model (default) or fixed, so that two designs
    drawn with the same camera can be laid side by side."""

    view: Literal["auto", "iso", "xy", "xz", "yz"] = F(
        "auto",
        doc="auto: isometric, or for a flat model (a plate) 30° above its plane so that its "
        "deflection shows; xy / xz / yz: along the third axis",
    )
    position: Vec3 | None = F(
        None, doc="camera position, mm (a fixed camera)", example=[2000, -2400, 1600]
    )
    focal_point: Vec3 | None = F(None, doc="point the camera looks at, mm", example=[-200, 0, 260])
    up: Vec3 = F([0.0, 0.0, 1.0], doc="view-up direction")
    parallel_scale: float | None = F(
        None,
        doc="parallel projection: half the image height in mm (the same value draws two models "
        "at the same scale); default: perspective, fitted",
        gt=0,
    )

    @model_validator(mode="after")
    def _fixed_needs_both(self) -> CameraSpec:
        if (self.position is None) != (self.focal_point is None):
            raise ValueError("a fixed camera needs both position and focal_point")
        if self.position is not None:
            d = [f - p for f, p in zip(self.focal_point, self.position, strict=True)]
            n = sum(x * x for x in d) ** 0.5
            up = sum(x * x for x in self.up) ** 0.5
            if n == 0:
                raise ValueError("camera position and focal_point coincide")
            cross = (
                d[1] * self.up[2] - d[2] * self.up[1],
                d[2] * self.up[0] - d[0] * self.up[2],
                d[0] * self.up[1] - d[1] * self.up[0],
            )
            if up == 0 or sum(x * x for x in cross) ** 0.5 < 1e-6 * n * up:
                raise ValueError("camera 'up' is along the line of sight: give an up across it")
        return self


class LoadCaseSpec(Strict):
    """One more load case on the same model: its own loads, the same supports (their
    prescribed values too), solved on the step's factorisation and reported by name."""

    name: str = F(doc="load case name, used in results.json and the report", example="lateral")
    loads: list[LoadSpec] = F(doc="its loads, as under loads:", min_length=1)


class OutputSpec(Strict):
    """What the run reports and draws."""

    tip: str | None = F(
        None,
        doc="reference point or node set whose (mean) displacement is the tip displacement; "
        "K = |F|/|δ| uses the force applied there",
        example="hole_rp",
    )
    images: bool = F(
        True, doc="write the PNG images (von Mises, displacement, parts and boundary conditions)"
    )
    deformation_scale: float | None = F(
        None,
        doc="deformation scale of the images; default: largest displacement = 5 % of size",
        gt=0,
    )
    camera: CameraSpec = F(CameraSpec(), doc="the view of the images")
    tip_stiffness: bool | None = F(
        None,
        doc="with output.tip: the tip's compliance and stiffness matrices from unit loads on "
        "the step's factorisation (6×6 at a 6-DOF tip, 3×3 at a set of solid nodes); default: "
        "with a direct solver (a few back-substitutions), not with AMG-CG or pmg (a CG solve "
        "per unit load); true or false forces it",
    )


class SolverSpec(Strict):
    """Linear solver choice."""

    method: Literal["auto", "pardiso", "mixed", "pmg", "amg", "superlu"] = F(
        "auto",
        doc="auto: pmg for TET10 models of 50k unknowns and more, else PARDISO when its "
        "factor fits in memory, mixed when half of it does, else AMG-CG; pmg: CG "
        "preconditioned by p-multigrid (the TET4 corner mesh factored directly, "
        "Gauss-Seidel on the TET10 unknowns; falls back to direct by itself); pardiso: "
        "MKL direct SPD; mixed: a single-precision PARDISO factor "
        "preconditioning CG in double precision (half the memory, the same answer); amg: "
        "smoothed-aggregation AMG + CG; superlu: scipy direct (slow, no MKL needed)",
    )
    rtol: float = F(
        1e-10,
        doc="relative residual of the CG paths, amg and pmg (the self-check allows 10·rtol)",
        gt=0,
        lt=1e-3,
    )


def _nonzero(v: list[float], what: str) -> None:
    if not any(v):
        raise ValueError(f"{what} is the zero vector: give a direction")


class BoxSpec(Strict):
    """An axis-aligned box, its faces included: min ≤ x ≤ max on every axis."""

    min: Vec3 = F(doc="lower corner, mm", example=[0, 0, 0])
    max: Vec3 = F(doc="upper corner, mm", example=[10, 20, 5])

    @model_validator(mode="after")
    def _ordered(self) -> BoxSpec:
        bad = [a for a, lo, hi in zip("xyz", self.min, self.max, strict=True) if lo > hi]
        if bad:
            raise ValueError(f"box min exceeds max along {', '.join(bad)}: swap them")
        return self


_Tolerance = Annotated[
    float | None,
    F(None, doc="largest distance from the surface, mm; default 1e-5 × the mesh's diagonal", gt=0),
]


class PlaneSpec(Strict):
    """The points within a distance of a plane: |(x − point)·n̂| ≤ tolerance."""

    point: Vec3 = F(doc="a point of the plane, mm", example=[0, 0, 0])
    normal: Vec3 = F(doc="normal direction (any length)", example=[1, 0, 0])
    tolerance: _Tolerance = None

    @model_validator(mode="after")
    def _direction(self) -> PlaneSpec:
        _nonzero(self.normal, "normal")
        return self


class CylinderSpec(Strict):
    """The points on a cylinder surface (a bore): |distance from axis − radius| ≤ tolerance.

    Infinitely long: intersect it with a box to cut it."""

    point: Vec3 = F(doc="a point on the axis, mm", example=[30, 0, 0])
    axis: Vec3 = F(doc="axis direction (any length)", example=[0, 0, 1])
    radius: float = F(doc="radius, mm", gt=0, example=4)
    tolerance: _Tolerance = None

    @model_validator(mode="after")
    def _direction(self) -> CylinderSpec:
        _nonzero(self.axis, "axis")
        return self


class SphereSpec(Strict):
    """The points inside a ball, its surface included: |x − centre| ≤ radius."""

    centre: Vec3 = F(doc="centre, mm", example=[40, 0, 5])
    radius: float = F(doc="radius, mm", gt=0, example=2)


class NearestSpec(Strict):
    """The one candidate nearest a point (a facet's or cell's corner centroid; ties: lowest)."""

    point: Vec3 = F(doc="the point, mm", example=[100, 5, 5])


_Box = Annotated[
    BoxSpec | None,
    F(doc="in an axis-aligned box", example={"min": [0, 0, 0], "max": [10, 20, 5]}),
]
_Plane = Annotated[
    PlaneSpec | None,
    F(doc="on a plane", example={"point": [0, 0, 0], "normal": [1, 0, 0], "tolerance": 0.01}),
]
_Cylinder = Annotated[
    CylinderSpec | None,
    F(
        doc="on a cylinder surface (a bore)",
        example={"point": [30, 0, 0], "axis": [0, 0, 1], "radius": 4},
    ),
]
_Sphere = Annotated[
    SphereSpec | None, F(doc="in a ball", example={"centre": [40, 0, 5], "radius": 2})
]
_Nearest = Annotated[
    NearestSpec | None, F(doc="the one nearest a point", example={"point": [100, 5, 5]})
]
_Group = Annotated[
    str | None,
    F(
        doc="an existing set (gmsh physical group, meshio set or earlier sets: entry) "
        "converted to the kind: to nodes its nodes; to facets its facets, a solid cell set's "
        "boundary faces or a shell cell set's triangles, else the candidate facets whose "
        "corners are all in a node set; to cells a cell set of the candidates' type, else the "
        "candidate cells with a face in a facet set, else those with all corners in a node set",
        example="hole_surface",
    ),
]
SELECTOR_KEYS = ("box", "plane", "cylinder", "sphere", "nearest", "group")
COMBINATION_KEYS = ("union", "intersection", "difference")


def _exactly_one(spec: BaseModel, keys: tuple[str, ...]) -> None:
    given = [k for k in keys if getattr(spec, k) is not None]
    if len(given) != 1:
        raise ValueError(
            f"give exactly one of {', '.join(keys)}"
            + (f" (got {', '.join(given)})" if given else "")
        )


class SelectorSpec(Strict):
    """An inline selector in a union / intersection / difference: exactly one key."""

    box: _Box = None
    plane: _Plane = None
    cylinder: _Cylinder = None
    sphere: _Sphere = None
    nearest: _Nearest = None
    group: _Group = None

    @model_validator(mode="after")
    def _one(self) -> SelectorSpec:
        _exactly_one(self, SELECTOR_KEYS)
        return self


Operand = str | SelectorSpec


class SetSpec(Strict):
    """A named selection computed on the mesh: exactly one selector or combination.

    Candidates: nodes: every mesh node; facets: the solid's boundary faces (used by one
    tetrahedron; TRI3 of TET4, TRI6 of TET10) and the shell triangles; cells: the
    tetrahedra (a mesh without: its triangles, else its lines).  A facet or cell is selected
    when all its corner nodes satisfy the selector.  Sets are evaluated in file order; a
    facet or cell set also gives a node set of its name.  See fem/case/selections.py."""

    name: str = F(
        doc="set name, new (no mesh set, earlier set or reference point has it)", example="bore"
    )
    kind: Literal["nodes", "facets", "cells"] = F(
        doc="what the set holds, chosen among: nodes: every mesh node (supports, couplings, "
        "nodal loads); facets: the solid's boundary faces (used by one tetrahedron; TRI3 of "
        "TET4, TRI6 of TET10, normal outward) and the shell triangles (surfaces for tractions "
        "and pressures); cells: the tetrahedra (a mesh without: its triangles, else its lines). "
        "A facet or cell is selected when all its corner nodes are; a facet or cell set also "
        "gives a node set of its name",
        example="nodes",
    )
    box: _Box = None
    plane: _Plane = None
    cylinder: _Cylinder = None
    sphere: _Sphere = None
    nearest: _Nearest = None
    group: _Group = None
    union: list[Operand] | None = F(
        None,
        doc="members of any operand (set names, converted as by group, or inline selectors)",
        example=["end_face", {"box": {"min": [0, 0, 0], "max": [5, 20, 20]}}],
    )
    intersection: list[Operand] | None = F(
        None, doc="members of every operand (at least two)", example=["bore", "end_face"]
    )
    difference: list[Operand] | None = F(
        None,
        doc="members of the first operand in none of the others (at least two)",
        example=["top", {"sphere": {"centre": [40, 0, 5], "radius": 2}}],
    )
    within: str | None = F(
        None,
        doc="restrict to a part: a cell set; its nodes, the faces used once by its cells "
        "(interfaces included) or its triangles, its cells",
        example="body",
    )

    @model_validator(mode="after")
    def _one(self) -> SetSpec:
        _exactly_one(self, SELECTOR_KEYS + COMBINATION_KEYS)
        for key in COMBINATION_KEYS:
            ops = getattr(self, key)
            need = 1 if key == "union" else 2
            if ops is not None and len(ops) < need:
                raise ValueError(f"{key} needs at least {need} operand(s), got {len(ops)}")
        return self


class Case(Strict):
    """A generic (bring-your-own-mesh) case file."""

    name: casefile.CaseName = F(
        doc="case name; the default output folder is reports/<name>/", example="bracket"
    )
    description: str = F("", doc="free text shown at the top of report.md")
    mesh: MeshSpec = F(doc="the mesh (see mesh)")
    parts: list[PartSpec] = F(doc="element blocks, at least one", min_length=1)
    reference_points: list[ReferencePointSpec] = F([], doc="6-DOF points")
    sets: list[SetSpec] = F(
        [],
        doc="named node / facet / cell selections computed on the mesh (box, plane, cylinder, "
        "sphere, nearest, group, union, intersection, difference), in file order (see SetSpec)",
    )
    couplings: list[CouplingSpec] = F([], doc="node sets tied to reference points")
    connectors: list[ConnectorSpec] = F([], doc="joints between reference points")
    ties: list[TieSpec] = F([], doc="surfaces glued together (see ties)")
    point_masses: list[PointMassSpec] = F([], doc="concentrated masses on reference points")
    step: StepSpec = F(StepSpec(), doc="the analysis step (see step)")
    supports: list[SupportSpec] = F([], doc="fixed / prescribed components")
    loads: list[LoadSpec] = F([], doc="loads of the one static step")
    load_cases: list[LoadCaseSpec] = F(
        [], doc="more load cases, each solved on the step's factorisation (see load_cases)"
    )
    output: OutputSpec = F(OutputSpec(), doc="tip and pictures (see output)")
    solver: SolverSpec = F(SolverSpec(), doc="solver choice (see solver)")

    @model_validator(mode="after")
    def _load_case_names(self):
        seen = [lc.name for lc in self.load_cases]
        twice = sorted({n for n in seen if seen.count(n) > 1})
        if twice:
            raise ValueError(f"load case names repeat: {', '.join(twice)}; give each its own")
        return self


def parse(data: Any, path: Path, lines: dict) -> Case:
    """Validate raw YAML data; raise one :class:`InputError` listing every problem."""
    if not isinstance(data, dict):
        raise InputError(
            "a case file is a YAML mapping (name:, mesh:, parts:, ...)",
            str(path),
            "write the sections at the top level without '- ' (see cases/verification/)",
        )
    if "architecture" in data and "mesh" not in data:  # robot cases go through fem.run
        # A robot case (geometry/): its structural model is built from the kinematics,
        # which fem.run does not do yet.
        raise InputError(
            f"case declares architecture {data['architecture']!r}: the structural model of a "
            "robot architecture is not available in fem.run yet",
            casefile.where(path, lines, ("architecture",)),
            f"run its kinematics and workspace with: python -m geometry.workspace {path}",
        )
    return casefile.validate(Case, data, path, lines)


def load_case(path: Path, overrides: list[str] | None = None) -> tuple[Case, dict]:
    """Read, override (``--set``) and validate a case file; returns (case, line table)."""
    path = Path(path)
    data, lines = casefile.read(path)
    if overrides:
        data = casefile.apply_overrides(data, overrides, lines)
    return parse(data, path, lines), lines
