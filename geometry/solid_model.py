"""Solid idealisation of an ATHENA topology (TET10) → a plain generic case (dict) + its mesh.

The same topology as :mod:`geometry.beam_model`, but every body is a real solid built with
gmsh's OpenCASCADE kernel and meshed as TET10 (order 2), one volume and one cell set per
body.  Bodies are NOT fused with each other: they meet only through joints (reference
points, couplings, connectors), never through shared nodes, and there is no contact.

Geometry of one body (all sizes from :class:`geometry.structure_spec.StructureSpec` and the
constants :data:`DEFAULTS` of this module, mm):

- its section swept along its centre line, one straight piece per polyline segment
  (cylinder for circle / tube, a box placed in the segment frame for rectangle /
  hollow_rectangle, local y = ``Body.orientation``), with a knuckle at every kink (a
  cylinder about the bend normal for boxes, a sphere for round sections) so that the
  pieces of a sampled arc close without a wedge gap; the hollow core is cut afterwards;
- a **boss** at each of its pin joints: a cylinder along the joint axis (radius
  ``max(boss_ratio × bore, section half-size)``, width ≈ the section's extent along the
  axis) with the **bore** cut through it (radius ``bore_ratio ×`` the smallest section
  size of the joint's bodies, or the guide's radius when the axis runs along a guide);
- a **sleeve** at each prismatic / cylindrical joint of which it is the sliding (outer)
  body: a block of the joint's block length around the guide with the guide's outer
  profile as its hole; the guiding (inner) body runs straight through it, and is cut (as
  conforming pieces of one continuum) at the block's two end planes, so that its coupled
  guide surface is exactly the part inside the block;
- a hollow body's core stops in a plane just beyond each of its bosses and blocks (the
  link's end is a solid plug), and a boss nearly tangent to a neighbouring boss's end
  face is narrowed to clear it (the holder's collar): both keep the booleans free of
  slivers that gmsh cannot mesh.

Boxes are placed by a rotation and a translation (an affine map would turn their planes
into B-splines), curved faces get at least 8 elements per 2π, and a face or body that
gmsh fails to mesh is retried with the next surface algorithm (:func:`_generate`).

Joint stacking (bodies must not overlap): the bosses of one axis line at one point are
stacked side by side along the axis — two bodies at −w/2 and +w/2, a hub body (in several
joints of the line, e.g. l4 at the apex A with R1R/R2R) in the middle slot and the others
outwards.  Where other joints meet the same point on a different axis their stack starts
beyond the first one's bore, or beyond the sleeve's outer envelope when a guide passes
through the point; each body's joint vertex is moved to its boss centre (interior vertices
follow linearly along the arc length), which is kinematically neutral because the offset is
along the hinge axis.  On a sleeve owner, the other joints at the sleeve's point use the
sleeve's hole as their coupled surface (the block is the bearing housing).  Separate
bodies may still overlap where different-axis joints meet at one point:
:func:`overlaps` measures where and how much.

Joints (DESIGN.md "ATHENA case files", paper §3): every joint has two reference points at
the joint point, ``rp:<joint>@<body>``, each tied to its body's coupled surface (facet and
node set ``<joint>@<body>``, selected from the mesh: the boundary facets whose six nodes lie
on the bore cylinder / guide profile within the boss or block span).  Active joints q1–q4
and the locked S1, S2 are locked "by kinematic coupling": kinematic couplings of both
surfaces to their RPs and a ``lock`` connector between the RPs (so :func:`release` frees
an actuator by changing the connector's type, as in the beam model); passive joints are
distributing couplings (``weighting: area``) and a connector of the joint's type.  Frame
surfaces always use distributing couplings: their nodes are clamped (a kinematic coupling
would claim the same DOFs as the support).

Supports: on every frame body, its end faces where a centre-line end is not a joint, and
its coupled surfaces (``frame.support: joints``; with ``ends`` only the surfaces at the
centre-line ends).  Loads: ``load.tip_force`` N along the instrument axis at the RP ``tip``
kinematically coupled to the instrument's tip face, gravity on every body.  ``output.tip``
= ``tip``.

To solve: ``model = build(data, mesh)`` then :func:`fem.solve.analysis.analyse`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from athena_common.errors import InputError
from fem.elements import tet10
from fem.elements.sections import hollow_rectangle
from fem.mesh.topology import MeshData
from geometry.beam_model import (
    ALL_COMPONENTS,
    PLACEHOLDER_MESH,
    build,
    connector_entry,
    node_set_name,
    paper_loads,
    release,  # the same semantics: the lock connector becomes the joint's free type
)
from geometry.structure_spec import SolidMeshSpec, StructureSpec
from geometry.topology import CLOSURE_TOL, Body, Joint, Topology, topology

FloatArray = np.ndarray

# Parallel axes / a point on a line: the topology is closed form, rounding only.
AXIS_TOL = 1e-6
# Roles that guide a prismatic / cylindrical joint (the inner body, which runs straight
# through the block), in order of precedence (P2R: frame rail before cross-slide).
GUIDE_ROLES: tuple[str, ...] = ("frame", "cross_slide", "rod", "instrument")
# Fragments of a body's boolean result below this fraction of its main solid are slivers.
SLIVER = 1e-4


# The solid-only parameters are a section of the case file (structure.solid); their
# defaults and reasons live in geometry.structure_spec.SolidMeshSpec.
SolidParams = SolidMeshSpec
DEFAULTS = SolidParams()


# ---------------------------------------------------------------------------------------
# Layout (pure numpy): where every sweep, boss, sleeve and coupled surface goes


@dataclass(frozen=True)
class Section:
    """A body's section in numbers (mm): ``shape`` circle|rect, outer dims, wall or None.

    ``corner``: outer corner radius of a rectangular tube (its inner corners:
    ``corner - wall``), 0 for sharp corners.
    """

    shape: Literal["circle", "rect"]
    width: float  # along local y (diameter for circles)
    height: float  # along local z (diameter for circles)
    wall: float | None
    corner: float = 0.0

    @property
    def size(self) -> float:
        """Largest outer dimension, mm."""
        return max(self.width, self.height)

    @property
    def area(self) -> float:
        """Cross-section area, mm²."""
        if self.shape == "circle":
            r = self.width / 2
            ri = r - self.wall if self.wall else 0.0
            return math.pi * (r * r - ri * ri)
        if not self.wall:
            return self.width * self.height
        return hollow_rectangle(self.width, self.height, self.wall, corner_radius=self.corner).A

    def extent(self, y: FloatArray, z: FloatArray, a: FloatArray) -> float:
        """Width of the section projected on direction ``a`` (``(3,)`` unit), mm."""
        ay, az = float(a @ y), float(a @ z)
        if self.shape == "circle":
            return self.width * math.hypot(ay, az)
        return abs(ay) * self.width + abs(az) * self.height


def _section(spec: dict[str, Any]) -> Section:
    t = spec["type"]
    if t == "circle":
        return Section("circle", spec["diameter"], spec["diameter"], None)
    if t == "tube":
        return Section("circle", spec["outer_diameter"], spec["outer_diameter"], spec["wall"])
    if t == "rectangle":
        return Section("rect", spec["width"], spec["height"], None)
    return Section(
        "rect", spec["width"], spec["height"], spec["wall"], spec.get("corner_radius") or 0.0
    )


def _unit(v: FloatArray) -> FloatArray:
    v = np.asarray(v, float)
    return v / math.sqrt(v @ v)  # = np.linalg.norm (sqrt of the same dot), without its overhead


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a × b`` of two 3-vectors: the products and differences np.cross forms, in Python
    floats (np.cross costs ~40 µs a call; a stiffness map lays out thousands of poses)."""
    (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _frame(d: FloatArray, orientation: FloatArray) -> FloatArray:
    """Rows x, y, z ``(3, 3)`` of a section frame: x = d, y = orientation made normal to x."""
    x = _unit(d)
    y = _unit(orientation - x * (x @ orientation))
    return np.stack([x, y, _cross(x, y)])


def _cross_norm(a: FloatArray, b: FloatArray) -> float:
    """|a × b| of two 3-vectors by hand: np.cross costs ~40 µs a call, and the layout of
    one pose asks ~10⁴ times (stiffness maps lay out thousands of poses)."""
    (a0, a1, a2), (b0, b1, b2) = a, b
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    return math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)


def _parallel(a: FloatArray, b: FloatArray) -> bool:
    return _cross_norm(a, b) <= AXIS_TOL


@dataclass(frozen=True)
class Boss:
    """Pin boss of one body (mm): cylinder centre ± width/2 · axis, ``radius``, bore ``bore``."""

    body: str
    centre: FloatArray
    axis: FloatArray
    width: float
    radius: float
    bore: float


@dataclass(frozen=True)
class Sleeve:
    """Block of a sliding body around its guide (mm).

    ``frame`` rows: slide axis, guide's local y, z.  ``hole`` = the guide's outer profile
    (rect: width, height; circle: diameter twice), ``outer`` the block's.
    """

    joint: str
    owner: str
    guide: str
    point: FloatArray
    frame: FloatArray
    length: float
    shape: Literal["circle", "rect"]
    hole: tuple[float, float]
    outer: tuple[float, float]

    def half_extent(self, a: FloatArray) -> float:
        """Half the block's outer extent along unit direction ``a``, mm."""
        ax, ay, az = (float(a @ e) for e in self.frame)
        if self.shape == "circle":
            return 0.5 * (abs(ax) * self.length + math.hypot(ay, az) * self.outer[0])
        return 0.5 * (abs(ax) * self.length + abs(ay) * self.outer[0] + abs(az) * self.outer[1])


@dataclass(frozen=True)
class Surface:
    """Coupled surface of one (joint, body), as it is selected from the mesh.

    ``bore``: the cylinder of ``radius`` about the line ``point + t axis``, t in ``span``.
    ``profile``: the guide's outer profile (``shape``, ``dims``) in ``frame`` (rows: axis,
    y, z) for t in ``span`` — the guide's outer faces, or the sleeve's hole.
    """

    joint: str
    body: str
    kind: Literal["bore", "profile"]
    point: FloatArray
    axis: FloatArray
    span: tuple[float, float]
    radius: float = 0.0
    frame: FloatArray | None = None
    shape: Literal["circle", "rect"] = "circle"
    dims: tuple[float, float] = (0.0, 0.0)

    @property
    def name(self) -> str:
        return node_set_name(self.joint, self.body)

    @property
    def area(self) -> float:
        """Lateral area of the ideal surface, mm² (2π r w, or the profile perimeter × length)."""
        w = self.span[1] - self.span[0]
        if self.kind == "bore":
            return 2 * math.pi * self.radius * w
        if self.shape == "circle":
            return math.pi * self.dims[0] * w
        return 2 * (self.dims[0] + self.dims[1]) * w


@dataclass(frozen=True)
class SolidLayout:
    """Everything the OCC builder and the surface selection need (mm).

    Attributes:
        centre_lines: ``{body: (k, 3)}`` swept polylines (joint vertices moved to their
            boss centres, guides extended through their blocks).
        bosses, sleeves: per body.
        surfaces: ``{(joint, body): Surface}`` for every joint end.
        sizes: ``{body: element size}``.
        sections: ``{body: Section}``.
        tip_face: (point, normal) of the instrument's tip face.
        mounts: ``{frame body: [(point, normal)]}`` end faces that are not joints.
        vertices: ``{body: (k,)}`` index in ``centre_lines[body]`` of each vertex of the
            topology's polyline (guides gain vertices where they run through blocks).
        notes: where the layout had to compromise (for the report).
    """

    centre_lines: dict[str, FloatArray]
    bosses: dict[str, tuple[Boss, ...]]
    sleeves: dict[str, tuple[Sleeve, ...]]
    surfaces: dict[tuple[str, str], Surface]
    sizes: dict[str, float]
    sections: dict[str, Section]
    tip_face: tuple[FloatArray, FloatArray]
    mounts: dict[str, tuple[tuple[FloatArray, FloatArray], ...]]
    vertices: dict[str, tuple[int, ...]] = field(default_factory=dict)
    notes: tuple[str, ...] = field(default=())
    fillet_radius: dict[str, float] = field(default_factory=dict)

    def boss_joints(self, body: str) -> list[str]:
        """Name of each boss of ``body``: the joints whose bores it carries, '+'-joined."""
        out = []
        for bo in self.bosses[body]:
            names = []
            for (jn, bn), srf in self.surfaces.items():
                if bn != body or srf.kind != "bore":
                    continue
                d = bo.centre - srf.point
                t = float(d @ srf.axis)  # the boss centre on the bore's line, inside its span
                if (
                    np.linalg.norm(d - t * srf.axis) <= CLOSURE_TOL
                    and srf.span[0] - CLOSURE_TOL <= t <= srf.span[1] + CLOSURE_TOL
                ):
                    names.append(jn)
            out.append("+".join(sorted(names)) or f"boss@{np.round(bo.centre, 1).tolist()}")
        return out


def _block_length(j: Joint, owner: Body, sec: Section, topo_layout, par: SolidParams) -> float:
    if j.name in ("q1", "q2", "P2R", "P3R"):
        return topo_layout.carriage_length  # profile-rail carriage blocks
    if j.name in ("P1R", "q3"):
        return topo_layout.slider_length  # the slider's block, the piston's gland
    return par.block_per_size * sec.size


def layout_solids(topo: Topology, spec: StructureSpec, par: SolidParams = DEFAULTS) -> SolidLayout:
    """Place sweeps, bosses, sleeves and coupled surfaces of every body (no OCC yet)."""
    lay = spec.layout.to_layout()
    bodies = {b.name: b for b in topo.bodies}
    secs = {b.name: _section(spec.bodies[b.role].section.model_dump()) for b in topo.bodies}
    frames = {
        b.name: _frame(b.points[1] - b.points[0], b.orientation) for b in topo.bodies
    }  # first segment's frame; every segment of a straight body shares it
    notes: list[str] = []

    # -- sleeves (prismatic / cylindrical joints)
    sleeves: dict[str, Sleeve] = {}  # by joint
    for j in topo.joints:
        if j.type not in ("prismatic", "cylindrical"):
            continue
        roles = {bn: bodies[bn].role for bn in (j.body_a, j.body_b)}
        cand = [bn for r in GUIDE_ROLES for bn in (j.body_a, j.body_b) if roles[bn] == r]
        if not cand:
            raise ValueError(f"{j.name}: no guide body among {list(roles)}")
        guide = cand[0]
        owner = j.body_b if guide == j.body_a else j.body_a
        gs, os_ = secs[guide], secs[owner]
        if gs.corner:
            role = bodies[guide].role
            raise InputError(
                f"{j.name}: the guide {guide!r} has rounded corners (corner_radius "
                f"{gs.corner:g} mm), but a block's hole is its square profile",
                f"structure.bodies.{role}.section.corner_radius",
                "give the guide's section corner_radius: 0 (a ground guide profile)",
            )
        gf = _frame(j.axis, frames[guide][1])
        L = _block_length(j, bodies[owner], os_, lay, par)
        if gs.shape == "circle":
            r = gs.width / 2
            t = max(math.sqrt(r * r + os_.area / math.pi) - r, par.sleeve_min_wall * gs.size)
            # a round owner (the piston's cylinder) gets a gland wider than its tube, so that
            # a slightly tilted tube does not meet the gland's surface at a grazing angle
            R = max(r + t, par.boss_width_factor * os_.size / 2 if os_.shape == "circle" else 0.0)
            hole, outer = (gs.width, gs.width), (2 * R, 2 * R)
        else:
            W, H = gs.width, gs.height
            # 4t² + 2(W + H)t = A_own: the sleeve has the sliding body's own section area
            t = (-(W + H) + math.sqrt((W + H) ** 2 + 4 * os_.area)) / 4
            t = max(t, par.sleeve_min_wall * min(W, H))
            hole, outer = (W, H), (W + 2 * t, H + 2 * t)
        sleeves[j.name] = Sleeve(j.name, owner, guide, j.point, gf, L, gs.shape, hole, outer)

    # -- pin entries grouped by point, then by axis line
    axes: dict[tuple[str, str], FloatArray] = {}

    def pin_axis(j: Joint, bn: str) -> FloatArray:
        key = (j.name, bn)
        if key not in axes:
            axes[key] = _unit(j.axis_b if j.type == "universal" and bn == j.body_b else j.axis)
        return axes[key]

    clusters: list[tuple[FloatArray, list[Joint]]] = []
    for j in topo.joints:
        for p, js in clusters:
            if np.linalg.norm(p - j.point) <= CLOSURE_TOL:
                js.append(j)
                break
        else:
            clusters.append((j.point, [j]))

    sleeves0 = dict(sleeves)

    # Geometry queries that do not depend on the stacking sides: memoised, because the
    # greedy search below calls place() some 40 times with the same points and axes
    vcache: dict[tuple, int] = {}
    arc = {  # arc length at each vertex of each body
        bn: np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(b.points, axis=0), axis=1))])
        for bn, b in bodies.items()
    }
    acache: dict[tuple, FloatArray | None] = {}
    wcache: dict[tuple, float] = {}

    def vertex_index(bn: str, p: FloatArray) -> int:
        key = (bn, p.tobytes())
        if key not in vcache:
            vcache[key] = int(np.argmin(np.linalg.norm(bodies[bn].points - p, axis=1)))
        return vcache[key]

    def local_frame(bn: str, p: FloatArray) -> FloatArray:
        b = bodies[bn]
        i = min(vertex_index(bn, p), len(b.points) - 2)
        return _frame(b.points[i + 1] - b.points[i], b.orientation)

    def axial_segment(bn: str, a: FloatArray, p: FloatArray) -> FloatArray | None:
        """The body's segment leaving ``p`` along ±a (vector from p), if any."""
        key = (bn, a.tobytes(), p.tobytes())
        if key not in acache:
            acache[key] = _axial_segment(bn, a, p)
        return acache[key]

    def _axial_segment(bn: str, a: FloatArray, p: FloatArray) -> FloatArray | None:
        P = bodies[bn].points
        i = vertex_index(bn, p)
        for k in (i - 1, i + 1):
            if 0 <= k < len(P) and _parallel(_unit(P[k] - P[i]), a):
                return P[k] - P[i]
        return None

    def boss_width(bn: str, a: FloatArray, p: FloatArray) -> float:
        key = (bn, a.tobytes(), p.tobytes())
        if key not in wcache:
            wcache[key] = _boss_width(bn, a, p)
        return wcache[key]

    def _boss_width(bn: str, a: FloatArray, p: FloatArray) -> float:
        s = secs[bn]
        seg = axial_segment(bn, a, p)
        if seg is None:
            f = local_frame(bn, p)
            # wider than the link: faces of a slightly tilted link would otherwise be nearly
            # coplanar with the boss's end faces (sliver faces the mesher cannot close)
            return par.boss_width_factor * s.extent(f[1], f[2], a)
        # axial joint (the body runs along the axis): the section's size, but at most half
        # the axial segment, so that a boss at its other end (the five-bar base's R_S5 and
        # S2 lie on one axis line) keeps its own half
        return min(s.size, 0.5 * float(np.linalg.norm(seg)))

    def place_cluster(ci: int, p: FloatArray, js: list[Joint], flip: frozenset[str]):
        """One cluster's keys, notes, surfaces, bosses and vertex moves (``ops``: (overwrite,
        body, vertex, offset) in order) with the stacking sides of ``flip`` mirrored: they
        depend on no other cluster, so :func:`place` computes each once per choice."""
        keys: list[str] = []
        notes: list[str] = []
        surfaces: dict[tuple[str, str], Surface] = {}
        bosses: list[tuple[str, Boss]] = []
        ops: list[tuple[bool, str, int, FloatArray]] = []
        slv = [sleeves0[j.name] for j in js if j.name in sleeves0]
        if len(slv) > 1:
            raise NotImplementedError(f"two sliding joints at one point ({[s.joint for s in slv]})")
        sl = slv[0] if slv else None
        if sl is not None:
            for bn in (sl.guide, sl.owner):
                ops.append(
                    (True, bn, vertex_index(bn, p), np.zeros(3))
                )  # the block stays on the axis
                surfaces[(sl.joint, bn)] = Surface(
                    sl.joint,
                    bn,
                    "profile",
                    p,
                    sl.frame[0],
                    (-sl.length / 2, sl.length / 2),
                    frame=sl.frame,
                    shape=sl.shape,
                    dims=sl.hole,
                )
        entries = []  # (joint, body, axis)
        for j in js:
            if j.name in sleeves0:
                continue
            for bn in (j.body_a, j.body_b):
                a = pin_axis(j, bn)
                if sl is not None and bn == sl.guide:
                    raise NotImplementedError(f"{j.name}: a pin on the guide {bn} inside a block")
                if sl is not None and bn == sl.owner:
                    # the block is the bearing housing: couple the joint to its hole
                    surfaces[(j.name, bn)] = replace(surfaces[(sl.joint, bn)], joint=j.name)
                    continue
                entries.append((j, bn, a))
        groups: list[list[tuple[Joint, str, FloatArray]]] = []
        for e in entries:
            for g in groups:
                if _parallel(g[0][2], e[2]):
                    g.append(e)
                    break
            else:
                groups.append([e])

        # primary line: the one with most bodies (the apex's R1R/R2R with l4 as hub, so
        # that the two l1 links sit symmetrically); it is centred on the point
        # (moving a body along its own axis costs nothing: lines of axial bodies last)
        def n_cross(g, p=p):
            return sum(axial_segment(e[1], e[2], p) is None for e in g)

        groups.sort(key=lambda g: (-n_cross(g), -len({e[1] for e in g})))
        placed: dict[str, tuple[float, FloatArray]] = {}  # body: (bore, axis) here
        for g in groups:
            a0 = g[0][2]
            names = list(dict.fromkeys(e[1] for e in g))
            along_guide = sl is not None and _parallel(a0, sl.frame[0])
            if along_guide:
                r = 0.5 * (sl.hole[0] if sl.shape == "circle" else math.hypot(*sl.hole))
            else:
                r = par.bore_ratio * min(secs[n].size for n in names)
            widths = {n: boss_width(n, a0, p) for n in names}
            count = {n: sum(e[1] == n for e in g) for n in names}
            hubs = [n for n in names if count[n] > 1]
            # axial bodies (running along the axis) take the side where they lie
            side = {}
            for n in names:
                seg = axial_segment(n, a0, p)
                if seg is not None:
                    side[n] = float(np.sign(seg @ a0))
            # a line is centred on the point unless one of its bodies already has a boss
            # here (then it must clear that bore) or a guide passes through the point
            first = [n for n in names if n in placed]
            centred = sl is None and not first
            key = f"{ci}:{g[0][0].name}:{g[0][1]}"
            keys.append(key)
            m = -1.0 if key in flip else 1.0
            if centred:
                if hubs:
                    order = [hubs[0]] + [n for n in names if n != hubs[0]]
                    slots = {order[0]: (-widths[order[0]] / 2, widths[order[0]] / 2)}
                    lo, hi = slots[order[0]]
                    for k, n in enumerate(order[1:]):
                        if k % 2 == 0:
                            slots[n], lo = (lo - widths[n], lo), lo - widths[n]
                        else:
                            slots[n], hi = (hi, hi + widths[n]), hi + widths[n]
                    slots = {n: tuple(sorted((m * a_, m * b_))) for n, (a_, b_) in slots.items()}
                elif len(names) == 1:
                    slots = {names[0]: (-widths[names[0]] / 2, widths[names[0]] / 2)}
                else:
                    na, nb = names[0], names[-1]
                    # body a on the minus side, unless an axial body says otherwise
                    sa = side[na] if na in side else -side[nb] if nb in side else -m
                    slots = {na: tuple(sorted((0.0, sa * widths[na])))}
                    if nb != na:
                        slots[nb] = tuple(sorted((0.0, -sa * widths[nb])))
            else:
                if sl is not None:
                    d0 = sl.length / 2 if along_guide else sl.half_extent(a0)
                else:
                    # beyond the body's own bore here, with a wall of bore_gap x the
                    # larger bore (no ligament between two bores of one body)
                    d0 = max(
                        (placed[n][0] + par.bore_gap * max(r, placed[n][0]))
                        / max(float(np.linalg.norm(_cross(a0, placed[n][1]))), 1e-3)
                        for n in first
                    )
                # A body already holding a boss at this point keeps its new boss next to its
                # own material, on one side; the other bodies go to the other side from the
                # same distance (a fork straddling the first line: the apex's R8R), so that
                # none of them is pushed out by the width of the others.
                rest = [n for n in hubs if n not in first] + [
                    n for n in names if n not in first and n not in hubs
                ]
                sgn = next((side[n] for n in first + rest if n in side), m)
                slots, t0 = {}, {1.0: d0, -1.0: d0}
                for n in first + rest:
                    # axial bodies keep their own side; the others of a fork the opposite
                    sg = side.get(n, sgn if n in first or not first else -sgn)
                    slots[n] = tuple(sorted((sg * t0[sg], sg * (t0[sg] + widths[n]))))
                    t0[sg] += widths[n]
            for n in names:
                s0, s1 = slots[n]
                s = secs[n]
                # clear of the link's own surface (a boss as wide as a round link makes two
                # near-tangent cylinders, which the surface mesher cannot resolve)
                R = max(par.boss_ratio * r, par.boss_width_factor * s.size / 2)
                bosses.append((n, Boss(n, p + 0.5 * (s0 + s1) * a0, a0, s1 - s0, R, r)))
                for j, bn, _ in g:
                    if bn == n:
                        surfaces[(j.name, n)] = Surface(j.name, n, "bore", p, a0, (s0, s1), r)
                # the first line to move a vertex sets it (an earlier cluster's included)
                ops.append((False, n, vertex_index(n, p), 0.5 * (s0 + s1) * a0))
                placed.setdefault(n, (r, a0))
            if not centred and sl is None:
                notes.append(
                    f"at {', '.join(sorted({e[0].name for e in g}))}: offset "
                    f"{abs(slots[names[0]][0]):.1f} mm along the axis from the first joint line"
                )

        return keys, notes, surfaces, bosses, ops

    clusters_done: dict[tuple[int, frozenset[str]], tuple] = {}

    chain_offsets: dict[tuple, tuple] = {}  # (sleeve, its ends' offset arrays): its offset

    def place(flip: frozenset[str], full: bool = True):
        """Bosses, surfaces and vertex offsets with the stacking sides of ``flip`` mirrored;
        ``full`` false: the vertex offsets alone (what the search compares)."""
        keys: list[str] = []
        sleeves = dict(sleeves0)
        notes: list[str] = []
        surfaces: dict[tuple[str, str], Surface] = {}
        bosses: dict[str, list[Boss]] = {b: [] for b in bodies}
        moved: dict[str, dict[int, FloatArray]] = {b: {} for b in bodies}

        flipped: dict[int, set[str]] = {}  # the flipped keys by cluster ("ci:joint:body")
        for k in flip:
            flipped.setdefault(int(k.split(":", 1)[0]), set()).add(k)
        for ci, (p, js) in enumerate(clusters):
            mine = frozenset(flipped.get(ci, ()))
            if (ci, mine) not in clusters_done:
                clusters_done[(ci, mine)] = place_cluster(ci, p, js, mine)
            k_c, n_c, s_c, b_c, ops = clusters_done[(ci, mine)]
            keys += k_c
            if full:
                notes += n_c
                surfaces.update(s_c)
                for n, b in b_c:
                    bosses[n].append(b)
            for overwrite, bn, vi, v in ops:
                if overwrite or vi not in moved[bn]:
                    moved[bn][vi] = v

        # -- a block between two bodies that both moved along one hinge direction normal to the
        # slide (the piston: cylinder at S, rod at A, both offset along Y) moves with them,
        # interpolated along the chain, so the piston stays straight and its gland coaxial
        def other_offset(bn: str, p: FloatArray) -> tuple[FloatArray, float] | None:
            s_ = arc[bn]
            i = vertex_index(bn, p)
            cand = [(abs(s_[k] - s_[i]), v) for k, v in moved[bn].items() if k != i and v.any()]
            return None if not cand else min(cand, key=lambda c: c[0])[::-1]

        for jn, sl in list(sleeves.items()):
            oo, og = other_offset(sl.owner, sl.point), other_offset(sl.guide, sl.point)
            if oo is None or og is None:
                continue
            (vo, lo), (vg, lg) = oo, og
            # the same ends' offsets give the same array (the search's tilt cache keys on it)
            ckey = (jn, id(vo), id(vg), lo, lg)
            if ckey not in chain_offsets:
                along = _parallel(_unit(vo), _unit(vg)) and abs(_unit(vo) @ sl.frame[0]) <= AXIS_TOL
                off = (vo * lg + vg * lo) / (lo + lg) if along else None
                chain_offsets[ckey] = (vo, vg, off)  # vo, vg kept alive: their ids stay theirs
            off = chain_offsets[ckey][2]
            if off is None:
                continue
            for bn in (sl.owner, sl.guide):
                moved[bn][vertex_index(bn, sl.point)] = off
            if not full:
                continue
            sleeves[jn] = replace(sl, point=sl.point + off)
            for key, srf in surfaces.items():
                if srf.kind == "profile" and key[1] in (sl.owner, sl.guide):
                    if np.linalg.norm(srf.point - sl.point) <= CLOSURE_TOL:
                        surfaces[key] = replace(srf, point=srf.point + off)
            notes.append(f"{jn}: block moved {np.linalg.norm(off):.1f} mm with its chain")

        return bosses, surfaces, moved, notes, keys, sleeves

    body_tilt: dict[tuple, tuple[list, float]] = {}

    def tilt(moved_) -> float:
        """Σ over bodies of |offset change|² between consecutive joint vertices, mm².

        A body's term is kept by the identity of its offset arrays (the clusters' cached
        results, alive in ``clusters_done``; the cache holds them too, so no id is reused):
        the greedy search changes few bodies per trial."""
        total = 0.0
        for mv in moved_.values():
            if len(mv) > 1:
                ks = sorted(mv)
                key = tuple((k, id(mv[k])) for k in ks)
                if key not in body_tilt:
                    arrs = [mv[k] for k in ks]
                    body_tilt[key] = (arrs, float(np.sum(np.diff(np.stack(arrs), axis=0) ** 2)))
                total += body_tilt[key][1]
        return total

    # Each stack may go to either side along its axis; pick the sides greedily so that the
    # links stay as parallel to their beam centre lines as possible (least offset change
    # along each body, i.e. least eccentricity).
    flip: frozenset[str] = frozenset()
    best = place(flip)
    cost = tilt(best[2])
    start = flip
    for _ in range(3):
        improved = False
        for key in best[4]:  # the keys do not depend on the sides
            trial = flip ^ {key}
            c = tilt(place(trial, full=False)[2])
            if c < cost - 1e-9:
                flip, cost, improved = trial, c, True
        if not improved:
            break
    if flip != start:
        best = place(flip)
    bosses, surfaces, moved, notes, _, sleeves = best
    # -- centre lines: joint vertices to boss centres, the rest linearly along the arc
    centre_lines = {}
    for bn, b in bodies.items():
        P = b.points.copy()
        mv = moved[bn]
        if len(mv) == 1 and not any(np.any(v) for v in mv.values()):
            mv = {}
        if mv:
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
            idx = np.array(sorted(mv))
            off = np.stack([mv[i] for i in idx])
            P = P + np.column_stack([np.interp(s, s[idx], off[:, k]) for k in range(3)])
        centre_lines[bn] = P
    # guides run straight through their blocks: extend a guide that ends at its block's
    # point, and where the guide goes on beyond the block along another direction (the
    # piston rod towards its offset pivot at A) add a vertex at the block's end, so that
    # the guide's surface inside the block is the ideal profile the coupling selects
    vertices = {bn: np.arange(len(b.points)) for bn, b in bodies.items()}
    for sl in sleeves.values():
        P = centre_lines[sl.guide]
        x = sl.frame[0]
        for end in (0, -1):
            if np.linalg.norm(P[end] - sl.point) <= 1e-6 * sl.length:
                out = _unit(P[end] - P[1 if end == 0 else -2])  # away from the body
                ext = sl.point + 0.5 * sl.length * x * np.sign(out @ x)
                P = np.vstack([ext, P]) if end == 0 else np.vstack([P, ext])
                if end == 0:
                    vertices[sl.guide] = vertices[sl.guide] + 1
        i = int(np.argmin(np.linalg.norm(P - sl.point, axis=1)))
        pts = list(P)
        for k in (i + 1, i - 1):  # after first: inserting at i + 1 keeps i valid
            if not 0 <= k < len(P):
                continue
            seg = P[k] - P[i]
            if _parallel(_unit(seg), x) or _parallel(_unit(seg), -x):
                continue
            if abs(seg @ x) <= 0.5 * sl.length:
                raise ValueError(
                    f"{sl.joint}: {sl.guide} leaves its block's axis within the block "
                    f"({abs(seg @ x):.1f} mm < half the block length {0.5 * sl.length:.1f})"
                )
            q = max(i, k)
            pts.insert(q, sl.point + 0.5 * sl.length * np.sign(seg @ x) * x)
            v = vertices[sl.guide]
            vertices[sl.guide] = np.where(v >= q, v + 1, v)
        centre_lines[sl.guide] = np.array(pts)

    # -- element sizes, tip face, frame mounts
    sizes = {}
    for bn, b in bodies.items():
        s = secs[bn]
        f = par.frame_size_factor if b.role == "frame" else 1.0
        # hollow: a few walls per element; solid: at least ~1.5 elements across
        h = par.wall_size_factor * s.wall if s.wall else 0.75 * min(s.width, s.height)
        sizes[bn] = par.size_factor * f * min(par.size, h)
    inst = centre_lines["instrument"]
    tip_face = (inst[0], _unit(inst[0] - inst[1]))
    joint_pts = {bn: [j.point for j in topo.joints if bn in (j.body_a, j.body_b)] for bn in bodies}
    mounts = {}
    for bn, b in bodies.items():
        if b.role != "frame":
            continue
        faces = []
        P = centre_lines[bn]
        for end, nxt in ((0, 1), (-1, -2)):
            if not any(np.linalg.norm(b.points[end] - q) <= CLOSURE_TOL for q in joint_pts[bn]):
                faces.append((P[end], _unit(P[end] - P[nxt])))
        mounts[bn] = tuple(faces)
    return SolidLayout(
        centre_lines,
        {k: tuple(v) for k, v in bosses.items()},
        {bn: tuple(s for s in sleeves.values() if s.owner == bn) for bn in bodies},
        surfaces,
        sizes,
        secs,
        tip_face,
        mounts,
        {bn: tuple(int(i) for i in v) for bn, v in vertices.items()},
        tuple(notes),
        # hollow sections only: on the five-bar's solid bars OCC's blends failed, or left
        # a shape that broke the next synchronisation ("wire in surface")
        {bn: par.fillet_ratio * min(c.width, c.height) * bool(c.wall) for bn, c in secs.items()},
    )


# ---------------------------------------------------------------------------------------
# OpenCASCADE solids


def _rotation(F: FloatArray) -> tuple[FloatArray, float]:
    """Axis and angle of the rotation sending the global axes to the rows of ``F``.

    ``F`` is orthonormal and right-handed (:func:`_frame`); through the quaternion
    (Shepperd's method), which is well conditioned at every angle, 180° included.
    """
    R = np.asarray(F, float).T  # local -> global
    tr = float(np.trace(R))
    if tr > 0.0:
        w = 0.5 * math.sqrt(1.0 + tr)
        v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (4 * w)
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        q = 0.5 * math.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 0.0))
        v = np.zeros(3)
        v[i] = q
        v[j] = (R[j, i] + R[i, j]) / (4 * q)
        v[k] = (R[k, i] + R[i, k]) / (4 * q)
        w = (R[k, j] - R[j, k]) / (4 * q)
    n = float(np.linalg.norm(v))
    if n < 1e-15:
        return np.array([0.0, 0.0, 1.0]), 0.0
    return v / n, 2.0 * math.atan2(n, w)


def _box(F: FloatArray, origin: FloatArray, L: float, W: float, H: float) -> tuple[int, int]:
    """Box ``[0, L] x [-W/2, W/2] x [-H/2, H/2]`` in the frame ``F`` (rows) at ``origin``.

    Placed by a rigid rotation + translation, not ``occ.affineTransform``: OCC applies a
    general affine map by converting the solid to B-splines, so the box's
    planes came out as B-spline surfaces; their booleans with the cylinders of bosses and
    bores are then approximate and left sub-millimetre sliver faces that gmsh could not
    mesh coarse ("invalid boundary mesh").  A rotation keeps planes planes.
    """
    import gmsh

    occ = gmsh.model.occ
    t = occ.addBox(0.0, -W / 2, -H / 2, L, W, H)
    axis, angle = _rotation(F)
    if angle != 0.0:
        occ.rotate([(3, t)], 0.0, 0.0, 0.0, *map(float, axis), angle)
    occ.translate([(3, t)], *map(float, origin))
    return (3, t)


def _rounded_prism(
    F: FloatArray, origin: FloatArray, L: float, W: float, H: float, r: float
) -> tuple[int, int]:
    """:func:`_box` with the four edges along ``F[0]`` rounded to radius ``r`` (mm).

    The profile (gmsh's rounded rectangle: lines and circle arcs) is extruded along the
    local z and placed by the rotation sending z to ``F[0]``: planes and cylinders only.
    """
    import gmsh

    if r <= 0.0:
        return _box(F, origin, L, W, H)
    occ = gmsh.model.occ
    face = occ.addRectangle(-W / 2, -H / 2, 0.0, W, H, roundedRadius=r)
    v = next(t for d, t in occ.extrude([(2, face)], 0.0, 0.0, L) if d == 3)
    occ.remove([(2, face)], recursive=True)
    axis, angle = _rotation(np.array([F[1], F[2], F[0]]))  # local (x, y, z) -> (y, z, axis)
    if angle != 0.0:
        occ.rotate([(3, v)], 0.0, 0.0, 0.0, *map(float, axis), angle)
    occ.translate([(3, v)], *map(float, origin))
    return (3, v)


def _cyl(p0: FloatArray, d: FloatArray, r: float) -> tuple[int, int]:
    import gmsh

    return (3, gmsh.model.occ.addCylinder(*map(float, p0), *map(float, d), r))


def _fuse(parts: list[tuple[int, int]]) -> list[tuple[int, int]]:
    import gmsh

    if len(parts) < 2:
        return parts
    out, _ = gmsh.model.occ.fuse(parts[:1], parts[1:])
    return out


def _cut(obj: list[tuple[int, int]], tools: list[tuple[int, int]]) -> list[tuple[int, int]]:
    import gmsh

    if not tools:
        return obj
    out, _ = gmsh.model.occ.cut(obj, tools)
    return out


def _sweep(P: FloatArray, orientation: FloatArray, s: Section, core: bool):
    """Outer pieces (``core`` False) or the hollow core (True) along polyline ``P``."""
    d = np.diff(P, axis=0)
    L = np.linalg.norm(d, axis=1)
    parts = []
    if core and not s.wall:
        return parts
    t = s.wall if core else 0.0
    W, H = s.width - 2 * t, s.height - 2 * t
    corner = max(s.corner - t, 0.0)  # the tube's inner corners: outer radius - wall
    # the core pokes out of free ends so that no face of the cut is coplanar with an end
    eps = 1e-2 * s.size if core else 0.0
    for i in range(L.size):
        F = _frame(d[i], orientation)
        e0 = eps if i == 0 else 0.0
        e1 = eps if i == L.size - 1 else 0.0
        p0 = P[i] - e0 * F[0]
        if s.shape == "circle":
            parts.append(_cyl(p0, F[0] * (L[i] + e0 + e1), W / 2))
        else:
            parts.append(_rounded_prism(F, p0, L[i] + e0 + e1, W, H, corner))
    for i in range(1, L.size):  # knuckles at kinks close the wedge between two pieces
        b = np.cross(d[i - 1], d[i])
        if np.linalg.norm(b) <= 1e-9 * L[i - 1] * L[i]:
            continue
        import gmsh

        if s.shape == "circle":
            parts.append((3, gmsh.model.occ.addSphere(*map(float, P[i]), W / 2)))
        else:
            b = _unit(b)
            F = _frame(d[i - 1], orientation)
            ip = np.cross(b, F[0])  # in-plane normal at the kink
            rad = 0.5 * (abs(ip @ F[1]) * W + abs(ip @ F[2]) * H)
            ext = abs(b @ F[1]) * W + abs(b @ F[2]) * H
            parts.append(_cyl(P[i] - 0.5 * ext * b, ext * b, rad))
    return parts


# A hollow body's core stops this far (per section size) beyond a boss or block in it.
PLUG_MARGIN = 0.05


def _boss_half_extent(bo: Boss, u: FloatArray) -> float:
    """Half the boss cylinder's extent along unit direction ``u``, mm."""
    c = abs(float(u @ bo.axis))
    return 0.5 * bo.width * c + bo.radius * math.sqrt(max(1.0 - c * c, 0.0))


def _boss_solid(bo: Boss, r: float) -> tuple[int, int]:
    """The boss's cylinder of radius ``r`` (its outer radius, or its bore's)."""
    return _cyl(bo.centre - 0.5 * bo.width * bo.axis, bo.width * bo.axis, r)


def _sleeve_solid(sl: Sleeve, dims: tuple[float, float]) -> tuple[int, int]:
    """The block's prism of profile ``dims`` (its outer profile, or its hole's)."""
    p0 = sl.point - 0.5 * sl.length * sl.frame[0]
    if sl.shape == "circle":
        return _cyl(p0, sl.length * sl.frame[0], dims[0] / 2)
    return _box(sl.frame, p0, sl.length, *dims)


def _plugs(
    P: FloatArray, orientation: FloatArray, s: Section, bosses, sleeves, core
) -> list[tuple[int, int]]:
    """Slabs across the hollow core ``core`` wherever a boss or block of the body meets it.

    The core is cut back by them, so it ends in a plane normal to the centre line a margin
    (:data:`PLUG_MARGIN` x the section size) beyond the boss's or block's extent along the
    line: the end of a hollow link is a solid plug, and no surface of a boss or block faces
    the cavity.  Without the plugs the cavity ended on the boss's cylinder (a 50° wedge
    between two curved faces on the piston's tube, whose coarse surface meshes crossed: "PLC
    error"), and a boss or block that reaches a fraction of a millimetre into the cavity
    (the stacked boss of l4 at A: 0.25 mm; the holder's two bosses) left sub-millimetre
    slivers and closed micro-voids there.
    """
    from functools import partial

    import gmsh

    occ = gmsh.model.occ
    d = np.diff(P, axis=0)
    L = np.linalg.norm(d, axis=1)
    big = s.size  # the slab (2 big wide) spans the core's whole section
    m = PLUG_MARGIN * s.size
    envelopes = [
        (bo.centre, partial(_boss_half_extent, bo), _boss_solid(bo, bo.radius)) for bo in bosses
    ]
    envelopes += [(sl.point, sl.half_extent, _sleeve_solid(sl, sl.outer)) for sl in sleeves]
    slabs = []
    for c, half_extent, solid in envelopes:
        hit, _ = occ.intersect(occ.copy(core), [solid])  # removes both copies
        vol = sum(occ.getMass(dd, t) for dd, t in hit if dd == 3)
        occ.remove(hit, recursive=True)
        if vol <= 0.0:
            continue  # the boss or block lies beside the core
        for i in range(L.size):
            F = _frame(d[i], orientation)
            t = float((c - P[i]) @ F[0])
            e = half_extent(F[0]) + m
            # only the segments the envelope reaches
            if np.linalg.norm(c - (P[i] + np.clip(t, 0.0, L[i]) * F[0])) <= e + s.size:
                slabs.append(_box(F, P[i] + (t - e) * F[0], 2 * e, 2 * big, 2 * big))
    return slabs


# A boss whose cylinder is within this fraction of its radius of being tangent to another
# boss's end plane is narrowed (or, round a large bore, widened) to clear it by that much.
TANGENT_TOL = 0.05


def _untangent(bosses: tuple[Boss, ...]) -> list[Boss]:
    """The bosses, each one's radius changed where its cylinder would touch another's end plane.

    A cylinder tangent to a plane it meets (the holder's collar for q4, radius 18.75, along
    the tube and the pin boss at its end, half-width 18.75) meets it in a line: OCC returns
    the boolean, but the faces come out pinched to a point there and gmsh meshed them with
    0.1 mm elements that curved inverted (and failed "periodic surface" at coarse sizes).
    Narrowed (the collar: 18.75 → 17.8 mm, inside the pin boss's end planes) rather than
    widened, which left sliver faces where the collar stuck out past them.  Only the outer
    radius changes: bores, widths and so the coupled surfaces do not.
    """
    out = []
    for a in bosses:
        r = a.radius
        for bo in bosses:
            if bo is a or abs(float(a.axis @ bo.axis)) > AXIS_TOL:
                continue  # end planes of a boss normal to the other's axis only
            reach = math.hypot(a.radius, 0.5 * a.width) + math.hypot(bo.radius, 0.5 * bo.width)
            if np.linalg.norm(bo.centre - a.centre) > reach:
                continue  # too far apart to touch
            off = float(bo.axis @ (bo.centre - a.centre))
            for dist in (abs(off - 0.5 * bo.width), abs(off + 0.5 * bo.width)):
                m = TANGENT_TOL * a.radius
                if abs(dist - r) < m:  # inside the plane's edge if the bore leaves room
                    r = dist - m if dist - m > a.bore + m else dist + m
        out.append(a if r == a.radius else replace(a, radius=r))
    return out


# A point lies on a boss's surface within this distance (mm): OCC's intersection curves
# of planes and cylinders are exact or approximated to ~1e-7.
ON_BOSS_TOL = 1e-3
# A fillet adds the material of its concave corners (and rounds the odd convex edge
# where two bosses meet); a result outside these bounds of the body's volume is a
# failed blend that OCC returned as a solid (seen: the holder lost 23 %).
FILLET_VOLUME_CHANGE = (-5e-3, 2e-2)


def _on_boss(X: FloatArray, bo: Boss, tol: float = ON_BOSS_TOL) -> np.ndarray:
    """``(n,)`` whether points ``X`` lie on the boss's cylinder or on one of its end discs."""
    d = X - bo.centre
    a = d @ bo.axis
    r = np.linalg.norm(d - np.outer(a, bo.axis), axis=1)
    cyl = (np.abs(r - bo.radius) < tol) & (np.abs(a) <= bo.width / 2 + tol)
    end = (np.abs(np.abs(a) - bo.width / 2) < tol) & (r <= bo.radius + tol)
    return cyl | end


def _curve_points(tag: int, n: int = 5) -> FloatArray:
    """``(n, 3)`` points inside the parameter range of model curve ``tag``."""
    import gmsh

    lo, hi = gmsh.model.getParametrizationBounds(1, tag)
    t = np.linspace(lo[0], hi[0], n + 2)[1:-1]
    return np.asarray(gmsh.model.getValue(1, tag, t)).reshape(-1, 3)


def _junctions(v: int, bosses: list[Boss]) -> list[int]:
    """Curves of volume ``v`` where a face on one of ``bosses`` meets a face that is not.

    These are the edges where a link, block or other boss runs into the boss: the
    re-entrant corners a designer fillets.  A boss's own edges (its end circles) join two
    faces of the same boss and are not junctions.  Needs a synchronised model.
    """
    import gmsh

    faces = [t for _, t in gmsh.model.getBoundary([(3, v)], oriented=False)]
    curves_of = {
        f: [abs(c) for _, c in gmsh.model.getBoundary([(2, f)], oriented=False)] for f in faces
    }
    points = {c: _curve_points(c) for cs in curves_of.values() for c in cs}
    on = {
        f: {i for i, bo in enumerate(bosses) if all(_on_boss(points[c], bo).all() for c in cs)}
        for f, cs in curves_of.items()
    }
    faces_of: dict[int, list[int]] = {}
    for f, cs in curves_of.items():
        for c in cs:
            faces_of.setdefault(c, []).append(f)
    out = []
    for c, fs in faces_of.items():
        if len(fs) != 2:
            continue
        for i, bo in enumerate(bosses):
            if _on_boss(points[c], bo).all() and ((i in on[fs[0]]) != (i in on[fs[1]])):
                out.append(c)
                break
    return out


def _fillet(v: int, bosses: list[Boss], radius: float) -> tuple[int, bool]:
    """Volume ``v`` with its junctions at ``bosses`` filleted to ``radius``, if OCC can.

    Tried on a copy (a failed fillet deletes its input); the result is kept only if it is
    one solid whose volume changed within :data:`FILLET_VOLUME_CHANGE`.  Returns (volume,
    filleted).
    """
    import gmsh

    occ = gmsh.model.occ
    cp = occ.copy([(3, v)])[0][1]
    out: list[tuple[int, int]] = []
    try:
        occ.synchronize()
        curves = _junctions(cp, bosses)
        if curves:
            out = occ.fillet([cp], curves, [radius], removeVolume=True)
    except Exception:  # gmsh raises a bare Exception: "Could not compute fillet"
        out = []
    solids = [t for d, t in out if d == 3]
    if len(solids) == 1:
        change = occ.getMass(3, solids[0]) / occ.getMass(3, v) - 1.0
        if FILLET_VOLUME_CHANGE[0] <= change <= FILLET_VOLUME_CHANGE[1]:
            occ.remove([(3, v)], recursive=True)
            return solids[0], True
    leftovers = [(3, t) for t in (cp, *solids) if (3, t) in occ.getEntities(3)]
    occ.remove(leftovers, recursive=True)
    return v, False


def _fillets(v: int, bosses: list[Boss], radius: float) -> tuple[int, list[float]]:
    """Fillet every boss junction of volume ``v``: all at once, else boss by boss, at
    ``radius`` and then at half of it where OCC cannot blend the full one.

    Returns the volume and the radius each boss got (0: none, its corner stays sharp).
    """
    if radius <= 0.0 or not bosses:
        return v, [0.0] * len(bosses)
    v, ok = _fillet(v, bosses, radius)
    if ok:
        return v, [radius] * len(bosses)
    got = []
    for bo in bosses:
        for r in (radius, radius / 2):
            v, ok = _fillet(v, [bo], r)
            if ok:
                got.append(r)
                break
        else:
            got.append(0.0)
    return v, got


def _build_body(
    b: Body, lay: SolidLayout, fillet_radius: float = 0.0
) -> tuple[list[tuple[int, int]], list[float]]:
    """The OCC volume(s) of one body: sweep − core, + bosses and sleeves, − bores and holes,
    then fillets at the bosses; and the fillet radius each boss got (:func:`_fillets`).

    The core of a hollow body is cut back where a boss or block meets it (:func:`_plugs`);
    bosses are kept off tangency with each other's end planes (:func:`_untangent`).
    """
    s = lay.sections[b.name]
    P = lay.centre_lines[b.name]
    bosses, sleeves = _untangent(lay.bosses[b.name]), lay.sleeves[b.name]
    body = _fuse(_sweep(P, b.orientation, s, core=False))
    core = _fuse(_sweep(P, b.orientation, s, core=True))
    if core:
        core = _cut(core, _plugs(P, b.orientation, s, bosses, sleeves, core))
    body = _cut(body, core)
    adds = [_boss_solid(bo, bo.radius) for bo in bosses]
    adds += [_sleeve_solid(sl, sl.outer) for sl in sleeves]
    cuts = [_boss_solid(bo, bo.bore) for bo in bosses]
    cuts += [_sleeve_solid(sl, sl.hole) for sl in sleeves]
    body = _cut(_fuse(body + adds), cuts)
    got = [0.0] * len(bosses)
    solids = [t for d, t in body if d == 3]
    # last, on the finished solid: a blend OCC accepts but that breaks a later boolean
    # (rcm_arm_4's bore cut came out empty) is then never kept
    if fillet_radius > 0.0 and len(solids) == 1 and bosses:
        v, got = _fillets(solids[0], bosses, fillet_radius)
        body = [(3, v)]
    return body, got


def _split_at_guides(v: int, sleeves: list[Sleeve]) -> list[int]:
    """Cut the guide volume ``v`` at both end planes of every block that runs on it.

    The guide's faces then have edges exactly where each block starts and ends, so the
    coupled guide surface (the part of the guide inside the block) is a set of whole mesh
    facets.  The pieces are fragments of one another (conforming: shared internal faces,
    shared nodes), so the body stays one continuum.  Returns the body's volume tags.
    """
    import gmsh

    occ = gmsh.model.occ
    tools = []
    for sl in sleeves:
        # a box over the block's span, a little wider than the guide's profile: it cuts
        # the guide only (no joint of the guide lies inside a block, layout_solids checks)
        W, H = (1.5 * sl.hole[0], 1.5 * sl.hole[1])
        p0 = sl.point - 0.5 * sl.length * sl.frame[0]
        if sl.shape == "circle":
            tools.append(_cyl(p0, sl.length * sl.frame[0], W / 2))
        else:
            tools.append(_box(sl.frame, p0, sl.length, W, H))
    if not tools:
        return [v]
    out, out_map = occ.fragment([(3, v)], tools)
    mine = {t for d, t in out_map[0] if d == 3}
    occ.remove([(d, t) for d, t in out if d == 3 and t not in mine], recursive=True)
    return sorted(mine)


def build_occ(
    topo: Topology, lay: SolidLayout, fillets: dict[str, dict[str, float]] | None = None
) -> dict[str, list[int]]:
    """Build every body in the current gmsh model; ``{body: volume tags}`` (synchronised).

    A body is one volume, or several conforming pieces of one continuum where a guide is
    cut at the ends of the blocks that run on it (:func:`_split_at_guides`).  Its boss
    junctions are filleted to ``lay.fillet_radius[body]``; ``fillets``, if given, receives
    ``{body: {boss (its joints): radius got, mm}}`` (0: OCC could not blend it).

    Raises:
        ValueError: a body came out as several disconnected volumes (a boss not touching
            its link).
    """
    import gmsh

    occ = gmsh.model.occ
    guided: dict[str, list[Sleeve]] = {}
    for sls in lay.sleeves.values():
        for sl in sls:
            guided.setdefault(sl.guide, []).append(sl)
    vols = {}
    for b in topo.bodies:  # one pass per body (~20); OCC does the work inside
        made, got = _build_body(b, lay, lay.fillet_radius.get(b.name, 0.0))
        out = [t for d, t in made if d == 3]
        if fillets is not None and got:
            fillets[b.name] = dict(zip(lay.boss_joints(b.name), got, strict=True))
        mass = np.array([occ.getMass(3, t) for t in out])
        # Booleans of a tilted chord box against a bore of the same width leave slivers of
        # ~1e-6 of the body at the bore's rim; drop them (they would mesh as junk).
        keep = mass > SLIVER * mass.max()
        if keep.sum() != 1:
            raise ValueError(
                f"body {b.name!r} is {int(keep.sum())} disconnected solids "
                f"({', '.join(f'{m:.0f}' for m in mass)} mm³), expected one"
            )
        occ.remove([(3, t) for t, k in zip(out, keep, strict=True) if not k], recursive=True)
        vols[b.name] = _split_at_guides(out[int(np.argmax(mass))], guided.get(b.name, []))
    gmsh.model.occ.synchronize()
    return vols


def occ_volumes(
    topo: Topology, spec: StructureSpec, par: SolidParams = DEFAULTS
) -> dict[str, float]:
    """Exact (OCC) volume of every body's solid, mm³ — the reference for the mesh."""
    import gmsh

    from fem.mesh.gmsh import session

    lay = layout_solids(topo, spec, par)
    with session("athena-solid-volumes"):
        vols = build_occ(topo, lay)
        return {bn: sum(gmsh.model.occ.getMass(3, t) for t in v) for bn, v in vols.items()}


def overlaps(
    topo: Topology, spec: StructureSpec, par: SolidParams = DEFAULTS
) -> dict[tuple[str, str], float]:
    """Volume shared by two separate bodies ``{(a, b): mm³}`` (> 1e-6 of the smaller one)."""
    import gmsh

    from fem.mesh.gmsh import session

    lay = layout_solids(topo, spec, par)
    out = {}
    with session("athena-solid-overlaps"):
        vols = build_occ(topo, lay)
        occ = gmsh.model.occ
        names = list(vols)
        boxes = {}
        for n in names:
            bb = np.array([occ.getBoundingBox(3, t) for t in vols[n]])
            boxes[n] = np.concatenate([bb[:, :3].min(axis=0), bb[:, 3:].max(axis=0)])
        mass = {n: sum(occ.getMass(3, t) for t in vols[n]) for n in names}
        for i, a in enumerate(names):
            for bn in names[i + 1 :]:
                ba, bb = boxes[a], boxes[bn]
                if np.any(ba[3:] < bb[:3]) or np.any(bb[3:] < ba[:3]):
                    continue
                ca = occ.copy([(3, t) for t in vols[a]])
                cb = occ.copy([(3, t) for t in vols[bn]])
                res, _ = occ.intersect(ca, cb)
                v = sum(occ.getMass(d, t) for d, t in res if d == 3)
                occ.remove(res, recursive=True)
                if v > 1e-6 * min(mass[a], mass[bn]):
                    out[(a, bn)] = float(v)
    return out


# ---------------------------------------------------------------------------------------
# Mesh → sets


def boundary_facets(cells: FloatArray) -> FloatArray:
    """TRI6 faces ``(m, 6)`` (VTK order, outward) that belong to one TET10 of ``cells`` only."""
    faces = cells[:, tet10.FACES].reshape(-1, 6)
    key = np.sort(faces[:, :3], axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return faces[cnt[inv.ravel()] == 1]


def select_surface(X: FloatArray, facets: FloatArray, srf: Surface, tol: float) -> FloatArray:
    """Facets ``(k, 6)`` of ``facets`` whose six nodes lie on ``srf`` (within ``tol`` mm)."""
    Y = X[facets] - srf.point  # (m, 6, 3)
    t = Y @ srf.axis
    inside = (t >= srf.span[0] - tol) & (t <= srf.span[1] + tol)
    if srf.kind == "bore":
        rho = np.linalg.norm(Y - t[..., None] * srf.axis, axis=2)
        on = np.abs(rho - srf.radius) <= tol
    elif srf.shape == "circle":
        F = srf.frame
        rho = np.hypot(Y @ F[1], Y @ F[2])
        on = np.abs(rho - srf.dims[0] / 2) <= tol
    else:
        F = srf.frame
        y, z = np.abs(Y @ F[1]), np.abs(Y @ F[2])
        hw, hh = srf.dims[0] / 2, srf.dims[1] / 2
        face_y = (np.abs(y - hw) <= tol) & (z <= hh + tol)
        face_z = (np.abs(z - hh) <= tol) & (y <= hw + tol)
        # all six nodes on one face plane (an edge-straddling facet does not exist)
        on = face_y.all(axis=1, keepdims=True) | face_z.all(axis=1, keepdims=True)
        on = np.broadcast_to(on, inside.shape)
    return facets[(inside & on).all(axis=1)]


def select_plane(X: FloatArray, facets: FloatArray, point, normal, radius: float, tol: float):
    """Facets whose six nodes lie on the plane (point, normal) within ``radius`` of point."""
    Y = X[facets] - point
    dist = Y @ normal
    rad = np.linalg.norm(Y - dist[..., None] * normal, axis=2)
    return facets[((np.abs(dist) <= tol) & (rad <= radius)).all(axis=1)]


# ---------------------------------------------------------------------------------------
# The case


def solid_case(
    case,
    spec: StructureSpec | None = None,
    topo: Topology | None = None,
    *,
    params: SolidParams = DEFAULTS,
    released: tuple[str, ...] | list[str] = (),
) -> tuple[dict[str, Any], MeshData]:
    """Generic solid (TET10) case of a validated :class:`geometry.athena_case.AthenaCase`.

    Args:
        case: the robot case (parameters and pose).
        spec: structural parameters (defaults: :class:`StructureSpec`).
        topo: the topology, if already built (``topology(case, spec.layout)``).
        params: solid-only parameters (mesh size, bores …), :data:`DEFAULTS`.
        released: active joints given their free type instead of locked.

    Returns:
        (data, mesh): ``data`` validates with :func:`fem.case.schema.parse`; ``mesh`` is
        passed to :func:`fem.case.build.build_model`.
    """
    spec = spec or StructureSpec()
    topo = topo or topology(case, spec.layout.to_layout())
    data, mesh = solid_case_of(topo, spec, name=f"{case.name}-solid", params=params)
    for r in released:
        data = release(data, topo, r)
    return data, mesh


# Curved faces (bores, bosses, tubes, the rod) get this many elements per 2π (gmsh's
# Mesh.MeshSizeFromCurvature) at the default mesh, the target divided by the mesh scale
# on finer levels: the chordal volume error of quadratic triangles falls like (h/r)⁴, and
# the 16 mm rod meshed at its 12 mm body size came out 0.5 % short of its OCC volume (8
# per 2π: 3e-4).
CURVATURE_ELEMENTS = 8.0
# ... and never fewer than CURVATURE_ELEMENTS_MIN: with ~5 per 2π the chords of a tube's
# outer surface cut through its inner one (tube walls of r/5: piston, holder, instrument)
# and small bores get overlapping facets; with 6 the elastic curving of TET10 spanning 60°
# of a boss's rim left elements inverted that gmsh's optimiser could not untangle (ATHENA-1
# at 2 x the default size: rcm_base, holder).  Down to size factor 8 / 6.5 ≈ 1.23 every
# size of the mesh scales with the factor (a uniform refinement, the family a Richardson
# estimate needs: 1.19 / 1 / 0.84); beyond it a coarser level coarsens the bodies but not
# the resolution of their curved faces (:func:`uniform_refinement`).
CURVATURE_ELEMENTS_MIN = 6.5
# Surface algorithms tried in turn on a face gmsh fails to mesh (or on every face of a body
# whose volume fails): Frontal-Delaunay (gmsh's default), MeshAdapt, Delaunay.  Faces
# where booleans meet at grazing angles (the holder's two bosses) mesh with some but not
# all of them, and which one fails depends on the order the faces are meshed in.
SURFACE_ALGORITHMS = (6, 1, 5)
# gmsh errors that are not failures: the high-order optimiser could not lift a quality
# measure to its target (gmsh then keeps the mesh it started from; validity is checked).
_BENIGN = ("Failed to reach critical value", "Optimization failed")


def _curvature_elements(par: SolidParams) -> float:
    """Elements per 2π on curved faces at the mesh level of ``par`` (scale 1: default)."""
    scale = par.size_factor
    return max(CURVATURE_ELEMENTS / scale, CURVATURE_ELEMENTS_MIN)


def uniform_refinement(par: SolidParams) -> bool:
    """Whether every mesh size of level ``par`` is the default's times ``size_factor``.

    False above size factor CURVATURE_ELEMENTS / CURVATURE_ELEMENTS_MIN, where the curved
    faces keep their minimum resolution: such a level is no member of the uniformly
    refined family that Richardson extrapolation assumes.
    """
    return CURVATURE_ELEMENTS / par.size_factor >= CURVATURE_ELEMENTS_MIN


def _logged(run) -> list[str]:
    """Run ``run()`` with gmsh's errors reported, not thrown; the error lines (not benign).

    gmsh's high-order optimiser raises its error inside an OpenMP region, where the C++
    exception cannot unwind: with the default ``General.AbortOnError`` (2, throw) the
    process died of ``std::terminate`` (SIGABRT, "Failed to reach critical value in pass 1
    for measure(s): ScaledJac", seen on ATHENA-1 at 1.41 x the default size).  With 1
    gmsh logs and goes on (abandoning the current mesh stage), so the caller checks the
    mesh itself: which entities got elements, and whether any element is inverted.
    """
    import gmsh

    gmsh.logger.start()
    gmsh.option.setNumber("General.AbortOnError", 1)
    try:
        run()
        log = gmsh.logger.get()
    finally:
        gmsh.option.setNumber("General.AbortOnError", 2)
        gmsh.logger.stop()
    return [m for m in log if m.startswith("Error") and not any(b in m for b in _BENIGN)]


def _meshed(dim: int, tag: int) -> bool:
    import gmsh

    return len(gmsh.model.mesh.getElements(dim, tag)[0]) > 0


def _inverted(tag: int) -> int:
    """Number of elements of volume ``tag`` that are inverted: gmsh's Jacobian determinant
    not positive somewhere, or the straight tetrahedron of the corners turned inside out
    (the engine's mesh check, :func:`fem.mesh.checks.tet_measures`, refuses those: a
    curved TET10 can pass gmsh's test with its corners inverted, ATHENA-2's holder at
    size factor 1.19)."""
    import gmsh

    from fem.mesh.checks import tet_measures

    _, etags, enodes = gmsh.model.mesh.getElements(3, tag)
    if not len(etags):
        return 0
    q = np.asarray(gmsh.model.mesh.getElementQualities(etags[0], "minDetJac"))
    nodes, coords, _ = gmsh.model.mesh.getNodes(3, tag, includeBoundary=True)
    pos = np.empty(int(nodes.max()) + 1, np.int64)
    pos[nodes] = np.arange(nodes.size)
    npe = len(enodes[0]) // len(etags[0])
    cells = pos[np.asarray(enodes[0], np.int64).reshape(-1, npe)]
    volume, _ = tet_measures(np.asarray(coords).reshape(-1, 3), cells)
    return int(np.count_nonzero((q <= 0.0) | (volume <= 0.0)))


class MeshingError(RuntimeError):
    """gmsh could not mesh the bodies."""


class BodyMeshError(MeshingError):
    """gmsh could not mesh one body (``body``); ``inverted``: it meshed, but left inverted
    TET10 that its optimiser could not untangle."""

    def __init__(self, body: str, message: str, inverted: bool = False) -> None:
        super().__init__(message)
        self.body = body
        self.inverted = inverted


def _generate(vols: dict[str, list[int]]) -> None:
    """Surface then volume mesh of every body, retrying what fails (see ``SURFACE_ALGORITHMS``).

    A face that fails gets the next surface algorithm; a body whose volume fails gets the
    next one on all its faces and is re-meshed.  Elements left inverted by the elastic
    high-order curving are untangled by gmsh's high-order optimiser on their volume.

    Raises:
        MeshingError: a face or body still fails with the last algorithm, or stays inverted.
    """
    import re

    import gmsh

    mesh = gmsh.model.mesh
    faces_of = {
        bn: sorted({t for _, t in gmsh.model.getBoundary([(3, t) for t in v], oriented=False)})
        for bn, v in vols.items()
    }
    owner = {f: bn for bn, fs in faces_of.items() for f in fs}
    level = dict.fromkeys(owner, 0)  # index into SURFACE_ALGORITHMS, per face
    errors: list[str] = []

    def bump(faces, why: str) -> None:
        for f in faces:
            level[f] += 1
            if level[f] >= len(SURFACE_ALGORITHMS):
                raise BodyMeshError(
                    owner[f],
                    f"gmsh could not mesh body {owner[f]!r} (surface {f}) with any surface "
                    f"algorithm {SURFACE_ALGORITHMS}: {why}",
                )
            mesh.setAlgorithm(2, f, SURFACE_ALGORITHMS[level[f]])

    for _ in range(3 * len(vols)):  # each pass fixes at least one face or body
        while True:  # surfaces
            errors = _logged(lambda: mesh.generate(2))
            empty = [f for f in owner if not _meshed(2, f)]
            if not empty:
                break
            named = {int(t) for e in errors for t in re.findall(r"surface (\d+)", e)}
            bump([f for f in empty if f in named] or empty, "; ".join(errors))
        errors = _logged(lambda: mesh.generate(3))
        failed = [bn for bn, v in vols.items() if not all(_meshed(3, t) for t in v)]
        if not failed:
            break
        for bn in failed:
            bump(faces_of[bn], "; ".join(errors))
        mesh.clear()
    else:
        raise MeshingError(f"gmsh could not mesh the bodies: {'; '.join(errors)}")
    for bn, v in vols.items():
        bad = [t for t in v if _inverted(t)]
        if bad:
            _logged(lambda bad=bad: mesh.optimize("HighOrder", dimTags=[(3, t) for t in bad]))
            n = sum(_inverted(t) for t in bad)
            if n:
                raise BodyMeshError(
                    bn, f"{n} TET10 of body {bn!r} stay inverted after optimising", inverted=True
                )


# a body left with inverted TET10 is meshed again this much finer (a different mesh of
# the same geometry), at most RETRIES times
RETRY_SIZE = 0.93
RETRIES = 3


def mesh_solids(
    topo: Topology,
    lay: SolidLayout,
    par: SolidParams = DEFAULTS,
    fillets: dict[str, dict[str, float]] | None = None,
    notes: list[str] | None = None,
) -> MeshData:
    """TET10 mesh of every body (one cell set each), one meshing thread (deterministic).

    ``fillets`` receives what :func:`build_occ` says of them; a body whose fillets gmsh
    cannot mesh is meshed without them (reported with radius 0).  A body without fillets
    that gmsh cannot mesh, or leaves with inverted TET10, is meshed again at
    :data:`RETRY_SIZE` of its element size (up to :data:`RETRIES` times); ``notes``
    receives a line for each.

    Element size: ``lay.sizes[body]`` on every point of the body, and at most
    2π r / :func:`_curvature_elements` on a face of curvature radius r (fillets too).

    Raises:
        MeshingError: gmsh could not mesh a body (:func:`_generate`).
    """
    unfilleted: set[str] = set()
    finer: dict[str, int] = {}
    while True:
        # a body whose fillets gmsh cannot mesh is rebuilt without them (the coupler's
        # 1.5 mm blends at its box corners: "overlapping facets"), once per body
        radii = {bn: 0.0 if bn in unfilleted else r for bn, r in lay.fillet_radius.items()}
        sizes = {bn: h * RETRY_SIZE ** finer.get(bn, 0) for bn, h in lay.sizes.items()}
        got: dict[str, dict[str, float]] = {}
        try:
            mesh = _mesh_once(topo, replace(lay, fillet_radius=radii, sizes=sizes), par, got)
        except BodyMeshError as e:
            if e.body not in unfilleted and any(got.get(e.body, {}).values()):
                unfilleted.add(e.body)
                continue
            # inverted TET10, or a surface mesh the volume mesher refuses ("a segment and a
            # facet intersect": a slender tube at a coarse size factor): a finer mesh of
            # the same body is a different mesh, and usually a good one
            if finer.get(e.body, 0) < RETRIES:
                finer[e.body] = finer.get(e.body, 0) + 1
                continue
            raise
        if fillets is not None:
            fillets.update(got)
        if notes is not None:
            notes += [
                f"body {bn!r}: gmsh could not mesh it well at its element size (inverted "
                f"TET10 or an invalid surface mesh), so it is meshed at {RETRY_SIZE**k:.3g} of "
                f"it ({sizes[bn]:.3g} mm)"
                for bn, k in finer.items()
            ]
        return mesh


def _mesh_once(
    topo: Topology, lay: SolidLayout, par: SolidParams, fillets: dict[str, dict[str, float]]
) -> MeshData:
    """One attempt of :func:`mesh_solids` at the fillet radii of ``lay``."""
    import gmsh

    from fem.mesh.gmsh import mesh_from_gmsh_model, session

    with session("athena-solid", threads=1):
        vols = build_occ(topo, lay, fillets)
        for bn, v in vols.items():
            dt = [(3, t) for t in v]
            pts = gmsh.model.getBoundary(dt, combined=False, oriented=False, recursive=True)
            gmsh.model.mesh.setSize(pts, lay.sizes[bn])
            gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, v), bn)
        opt = gmsh.option.setNumber
        opt("Mesh.MeshSizeMax", max(lay.sizes.values()))
        opt("Mesh.MeshSizeFromCurvature", _curvature_elements(par))
        opt("Mesh.ElementOrder", 2)
        opt("Mesh.SecondOrderLinear", 0)  # mid-edge nodes on the CAD surface (curved bores)
        # curving coarse TET10 onto small bores can invert a few: the elastic analogy
        # (3) first, gmsh's optimiser only where that leaves inverted elements (_generate)
        opt("Mesh.HighOrderOptimize", 3)
        _generate(vols)
        return mesh_from_gmsh_model()


def solid_case_of(
    topo: Topology,
    spec: StructureSpec,
    *,
    name: str,
    params: SolidParams = DEFAULTS,
    layout: SolidLayout | None = None,
    mesh: MeshData | None = None,
    fillets: dict[str, dict[str, float]] | None = None,
    notes: list[str] | None = None,
) -> tuple[dict[str, Any], MeshData]:
    """:func:`solid_case` from an already built topology (and optionally layout / mesh).

    ``fillets`` receives the fillet radius every boss got (:func:`build_occ`) when the mesh
    is made here, ``notes`` what the meshing had to change (:func:`mesh_solids`).
    """
    lay = layout or layout_solids(topo, spec, params)
    m = mesh or mesh_solids(topo, lay, params, fillets, notes)
    X = m.points
    node_sets = dict(m.node_sets)
    facet_sets = dict(m.facet_sets)
    tol = params.select_tol * params.size
    bfac = {b.name: boundary_facets(m.cell_sets[b.name][1]) for b in topo.bodies}

    def put(set_name: str, fac: FloatArray, what: str) -> None:
        if fac.shape[0] == 0:
            raise ValueError(f"no mesh facet found for {what} ({set_name!r})")
        facet_sets[set_name] = fac
        node_sets[set_name] = np.unique(fac)

    rps, couplings, connectors = [], [], []
    locked = {j.name for j in topo.joints if j.active or j.type == "lock"}
    for j in topo.joints:
        ends = []
        for bn in (j.body_a, j.body_b):
            srf = lay.surfaces[(j.name, bn)]
            put(srf.name, select_surface(X, bfac[bn], srf, tol), f"joint {j.name} on {bn}")
            rp = f"rp:{srf.name}"
            rps.append({"name": rp, "at": j.point.tolist()})
            frame_side = topo.body(bn).role == "frame"
            if j.name in locked and not frame_side:
                couplings.append(
                    {"name": srf.name, "type": "kinematic", "reference": rp, "nodes": srf.name}
                )
            else:
                couplings.append(
                    {
                        "name": srf.name,
                        "type": "distributing",
                        "reference": rp,
                        "nodes": srf.name,
                        "weighting": "area",
                    }
                )
            ends.append(rp)
        ctype = "lock" if j.name in locked else j.type
        connectors.append(connector_entry(j, ctype, ends[0], ends[1], spec))

    supports = []
    for b in topo.bodies:
        if b.role != "frame":
            continue
        s = lay.sections[b.name]
        parts = [
            select_plane(X, bfac[b.name], p, nrm, 0.75 * s.size, tol)
            for p, nrm in lay.mounts[b.name]
        ]
        for j in topo.joints:
            if b.name not in (j.body_a, j.body_b):
                continue
            at_end = any(np.linalg.norm(b.points[e] - j.point) <= CLOSURE_TOL for e in (0, -1))
            if spec.frame.support == "joints" or at_end:
                parts.append(facet_sets[node_set_name(j.name, b.name)])
        fac = np.vstack(parts)
        put(f"{b.name}.mounts", fac, f"mount faces of {b.name}")
        supports.append(
            {"name": f"{b.name}.mounts", "nodes": f"{b.name}.mounts", "fix": ["ux", "uy", "uz"]}
        )

    tip_p, tip_n = lay.tip_face
    inst = lay.sections["instrument"]
    put("tip.face", select_plane(X, bfac["instrument"], tip_p, tip_n, inst.size, tol), "tip face")
    rps.append({"name": "tip", "at": topo.points["tip"].tolist()})
    couplings.append({"name": "tip", "type": "kinematic", "reference": "tip", "nodes": "tip.face"})

    parts = [
        {"name": b.name, "cells": b.name, "material": spec.bodies[b.role].material}
        for b in topo.bodies
    ]
    u = topo.instrument_axis
    data: dict[str, Any] = {
        "name": name,
        "description": (
            f"{topo.architecture} solid model (geometry.solid_model, TET10): "
            f"{len(topo.bodies)} bodies, {len(topo.joints)} joints"
        ),
        "mesh": {"file": PLACEHOLDER_MESH},
        "parts": parts,
        "reference_points": rps,
        "couplings": couplings,
        "connectors": connectors,
        "supports": supports,
        "loads": paper_loads(spec, u, reference="tip"),
        "output": {"tip": "tip"},
    }
    return data, MeshData(X, dict(m.cell_sets), node_sets, facet_sets)


__all__ = [
    "ALL_COMPONENTS",
    "DEFAULTS",
    "SolidLayout",
    "SolidParams",
    "Surface",
    "boundary_facets",
    "build",
    "build_occ",
    "layout_solids",
    "mesh_solids",
    "occ_volumes",
    "overlaps",
    "release",
    "select_surface",
    "solid_case",
    "solid_case_of",
]
