"""Structural section of an ATHENA case file: bodies, joints, idealisation, load case.

A strict pydantic v2 model (unknown keys are errors, instances are frozen), read from
the ``structure:`` section of cases/athena*.yaml; what a case file leaves out keeps the
defaults below.  Units: mm, N, mm/s², degrees for the five-bar's angles (as everywhere
in case files).

Every default is an ENGINEERING ASSUMPTION (the paper gives no section,
material or dimension of its CAD models), commented where it is set, and none
was tuned to the paper's Table 1 (ATHENA-1 130.43 N/mm, ATHENA-2 7.58 N/mm).

Layout::

    structure:
      fidelity: solid             # or beam
      bodies:                     # by role (geometry.topology.Role); missing roles keep defaults
        l4: {section: {type: hollow_rectangle, width: 40, height: 30, wall: 4},
             material: aluminium-6061-t6}
      joints:                     # optional bearing / drive stiffness, connector frame
        q3: {stiffness: {ux: 2.0e4}}      # N/mm on a locked component replaces the lock
      frame: {support: joints}
      load: {tip_force: 30, gravity: [0, 0, -9810]}
      mesh: {element_length: 30}
      layout: {rail_margin: 50, spherical: {radius: 100, proximal: 50, distal: 45}}
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, get_args

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from athena_common.errors import InputError
from fem.case.schema import SolverSpec
from fem.elements.sections import section_from_spec
from geometry.spherical import SphericalParams
from geometry.topology import Layout, Role

Pos = Annotated[float, Field(gt=0)]
Vec3 = tuple[float, float, float]
Component = Literal["ux", "uy", "uz", "rx", "ry", "rz"]

#: Joint names of both schemes (the paper's symbols; docs/athena-model.md).
KNOWN_JOINTS: tuple[str, ...] = (
    "q1",
    "q2",
    "q3",
    "q4",
    "P1R",
    "P2R",
    "P3R",
    "U1R",
    "U2R",
    *(f"R{i}R" for i in range(1, 10)),
    *(f"R_S{i}" for i in range(1, 6)),
    "C_S1",
    "S1",
    "S2",
)
ROLES: tuple[str, ...] = get_args(Role)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TubeSection(_Strict):
    """Circular tube, mm."""

    type: Literal["tube"] = Field(description="tube")
    outer_diameter: Pos = Field(description="outer diameter, mm")
    wall: Pos = Field(description="wall thickness, mm")


class CircleSection(_Strict):
    """Solid circle, mm."""

    type: Literal["circle"] = Field(description="solid circle")
    diameter: Pos = Field(description="diameter, mm")


class RectangleSection(_Strict):
    """Solid rectangle, mm: width along the body's local y (its ``orientation``), height along z."""

    type: Literal["rectangle"] = Field(description="solid rectangle")
    width: Pos = Field(description="width along the body's local z, mm")
    height: Pos = Field(description="height along the body's local y (Body.orientation), mm")


class HollowRectangleSection(_Strict):
    """Rectangular hollow section of uniform wall, mm (width along local y)."""

    type: Literal["hollow_rectangle"] = Field(description="rectangular box")
    width: Pos = Field(description="outer width (local z), mm")
    height: Pos = Field(description="outer height (local y), mm")
    wall: Pos = Field(description="wall thickness, mm")
    corner_radius: float = Field(
        0.0,
        ge=0,
        description="outer corner radius, mm (inner: this - wall); 0: sharp, a machined box. "
        "Rounded corners (e.g. 2 x wall, a cold-formed tube) are resolved with 8 elements "
        "per 2π along the whole body: about 2 x the nodes of a link",
    )


SectionSpec = Annotated[
    TubeSection | CircleSection | RectangleSection | HollowRectangleSection,
    Field(discriminator="type"),
]


class BodySpec(_Strict):
    """Section and material of every body of one role."""

    section: SectionSpec = Field(
        description="cross-section (type tube | circle | rectangle | hollow_rectangle), mm"
    )
    material: str = Field(description="material id (materials/library.yaml)")

    @model_validator(mode="after")
    def _check(self) -> BodySpec:
        from materials import get_material

        try:
            get_material(self.material)
            # The engine's own constructor: a wall thicker than the radius is caught here.
            section_from_spec(self.section.model_dump())
        except InputError as exc:
            raise ValueError(f"{exc.what}; {exc.fix}" if exc.fix else exc.what) from None
        return self


class JointSpec(_Strict):
    """Elastic joint: springs on connector-frame components (local x = joint axis).

    N/mm (ux uy uz) or N·mm/rad (rx ry rz).  On a free component it makes the joint
    elastic; on a locked one (any component of an active joint) it replaces the lock by
    a compliant bearing or drive.  Default: rigid, as in the paper.
    """

    stiffness: dict[Component, Pos] = Field(
        {},
        description=(
            "springs on connector-frame components (local x = joint axis): N/mm or N·mm/rad; on a "
            "locked component a compliant bearing or drive"
        ),
    )


class FrameSpec(_Strict):
    """How the frame is held.

    ``joints`` (default): every frame node that carries a joint, and each frame body's
    ends, is clamped — the paper's "fixed boundary conditions on the components that are
    directly or indirectly fixed on the frame" (§3), i.e. a rigid frame.  ``ends``: only
    the ends of each frame body are clamped, so the rails bend between their mounts.
    """

    support: Literal["joints", "ends"] = Field(
        "joints",
        description=(
            "joints: every frame node carrying a joint is clamped (rigid frame, the paper); ends: "
            "only the frame bodies' ends, the rails bend between mounts"
        ),
    )


class LoadSpec(_Strict):
    """The paper's load case (§3).

    ``tip_force`` N along the instrument axis at the tip, positive towards P (from the tip
    through the RCM): the tissue reaction pushing the instrument back out of the patient.
    ``gravity`` mm/s² on every body: 1 g along −Z.
    """

    tip_force: float = Field(
        30.0,
        description=(
            "force along the instrument axis at the tip, N, positive towards P (tissue reaction; "
            "paper §3: 30 N)"
        ),
    )
    gravity: Vec3 = Field(
        (0.0, 0.0, -9810.0),
        description=(
            "gravity on every body, mm/s² (paper §3: 1 g; Z up in the RCM frame, assumption)"
        ),
    )


class BeamMeshSpec(_Strict):
    """Subdivision of the centre lines into two-node Timoshenko beams.

    Each polyline segment gets ceil(length / element_length) elements (at least
    ``min_elements``).  The Timoshenko element is exact at its nodes for end loads and
    consistent uniform loads, so this controls stress sampling and the picture, not the
    stiffness of straight members.
    """

    element_length: Pos = Field(
        30.0, description="beam element length, mm (each segment gets ceil(length / this) elements)"
    )  # mm; ~12 elements on a 370 mm link
    min_elements: int = Field(1, ge=1, description="least elements per segment")
    joints: Literal["lugs", "points"] = Field(
        "lugs",
        description="lugs: each body's joint end at the lug where the solid model puts its "
        "boss or block (offset along the pin axis), joined by a rigid arm to a reference point "
        "at the joint point, so that beam and solid idealise one design; points: the bare "
        "kinematic scheme, every joint at its point on the centre lines",
    )
    rigid_zone_factor: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="joints lugs: share of each passive joint's boss or block (along the centre "
        "line) taken as rigid, as the rigid-end-zone factor of frame programs (locked joints are "
        "always rigid over their boss: kinematic couplings in the solid model); 0: the boss "
        "counts as link, 1: fully rigid",
    )


class SolidMeshSpec(_Strict):
    """The solid (TET10) idealisation: mesh size and the proportions of bores and bosses.

    ENGINEERING ASSUMPTIONS, mm; none tuned to the paper's Table 1
    (:mod:`geometry.solid_model` explains each).
    """

    size: Pos = Field(14.0, description="largest TET10 edge, mm (14: both robots near 300k DOFs)")
    size_factor: Pos = Field(
        1.0,
        description="every mesh size times this (bodies and curved faces): a uniform "
        "refinement for mesh convergence studies up to 1.23 (e.g. 1.19, 1, 0.84); coarser "
        "levels keep the curved faces' minimum resolution",
    )
    wall_size_factor: Pos = Field(
        3.0, description="element size per wall thickness of hollow sections"
    )
    frame_size_factor: Pos = Field(
        2.0, description="frame bodies (clamped at their joints) are meshed this much coarser"
    )
    bore_ratio: Pos = Field(
        0.35, description="pin bore radius per smallest section size of the joint's bodies"
    )
    boss_ratio: Pos = Field(1.6, description="boss radius per bore radius (at least)")
    boss_width_factor: Pos = Field(
        1.25, description="boss width along its axis per the link's extent along it"
    )
    bore_gap: Pos = Field(
        0.5, description="wall between two bores of one body at one point, per bore radius"
    )
    sleeve_min_wall: Pos = Field(
        0.15, description="least sleeve wall around a guide, per guide size"
    )
    block_per_size: Pos = Field(
        2.0, description="block length of a sliding joint with no layout field, per section size"
    )
    fillet_ratio: float = Field(
        0.075,
        ge=0,
        description="fillet radius where the body runs into one of its pin bosses, per its "
        "smaller section dimension (0.075: 1.5 mm on a 20 mm link; halved where OCC cannot "
        "blend that); hollow sections only, solid bars keep sharp corners; 0: none",
    )
    select_tol: Pos = Field(
        1e-3, description="tolerance of the coupled-surface selection, per element size"
    )
    convergence_study: str | None = Field(
        None,
        description="results.json of a mesh-convergence study of this model (python -m "
        "fem.convergence), relative to the case file; the run reports its Richardson estimate "
        "when one of the study's levels is this very model (same fingerprint)",
    )


class SphericalSpec(_Strict):
    """Five-bar proportions (geometry.spherical.SphericalParams), mm and degrees."""

    radius: Pos = Field(
        SphericalParams.radius, description="distance of every five-bar joint from the RCM, mm"
    )
    axis: Vec3 = Field(SphericalParams.axis, description="central axis of the five-bar (RCM frame)")
    spread: Vec3 = Field(
        SphericalParams.spread, description="direction in which the two base axes are spread apart"
    )
    base_half_angle: float = Field(
        math.degrees(SphericalParams.base_half_angle),
        gt=0,
        lt=90,
        description="angle of each base axis from the central axis, degrees",
    )
    proximal: float = Field(
        math.degrees(SphericalParams.proximal),
        gt=0,
        lt=180,
        description="arc of arms 1 and 4 (base axis to middle axis), degrees",
    )
    distal: float = Field(
        math.degrees(SphericalParams.distal),
        gt=0,
        lt=180,
        description="arc of arms 2 and 3 (middle axis to instrument axis), degrees",
    )
    mount_offset: Pos = Field(
        SphericalParams.mount_offset,
        description="radial lug from the base joints to the mounts S1, S2, mm",
    )
    arc_segments: int = Field(
        SphericalParams.arc_segments, ge=1, description="straight segments per arm arc"
    )
    branch: Literal["out", "in"] = Field(
        SphericalParams.branch, description="assembly mode of the middle axes: elbows out or in"
    )

    @model_validator(mode="after")
    def _directions(self) -> SphericalSpec:
        a, s = np.asarray(self.axis, float), np.asarray(self.spread, float)
        if not np.linalg.norm(a) > 0 or not np.linalg.norm(s) > 0:
            raise ValueError("axis and spread must not be the zero vector (they are directions)")
        if np.linalg.norm(np.cross(a, s)) < 1e-6 * np.linalg.norm(a) * np.linalg.norm(s):
            raise ValueError("spread must not be parallel to axis (it spreads the base axes apart)")
        return self

    def to_params(self) -> SphericalParams:
        return SphericalParams(
            radius=self.radius,
            axis=self.axis,
            spread=self.spread,
            base_half_angle=math.radians(self.base_half_angle),
            proximal=math.radians(self.proximal),
            distal=math.radians(self.distal),
            mount_offset=self.mount_offset,
            arc_segments=self.arc_segments,
            branch=self.branch,
        )


class LayoutSpec(_Strict):
    """Dimensions the kinematics leaves open (geometry.topology.Layout), mm."""

    rail_margin: Pos = Field(
        Layout.rail_margin, description="rail length beyond the carriage travel at each end, mm"
    )  # > 0: a carriage never sits on a rail end
    carriage_length: Pos = Field(
        Layout.carriage_length, description="carriage block length along the rail, mm"
    )
    slider_length: Pos = Field(
        Layout.slider_length, description="slider block length along the cross-slide, mm"
    )
    cross_slide_outer: Pos = Field(
        Layout.cross_slide_outer,
        description="outer cross-slide rail (P2R) beyond the slider's farthest X, mm",
    )
    cross_slide_inner: Pos = Field(
        Layout.cross_slide_inner,
        description="inner cross-slide rail (P3R) short of the carriage rail, mm",
    )
    holder_length: Pos = Field(
        Layout.holder_length, description="q4 drive housing length along the instrument, mm"
    )
    spherical: SphericalSpec = Field(SphericalSpec(), description="five-bar proportions")

    def to_layout(self) -> Layout:
        d = self.model_dump(exclude={"spherical"})
        return Layout(**d, spherical=self.spherical.to_params())


# Sections and materials per role: ENGINEERING ASSUMPTIONS (no drawing is available).
DEFAULT_BODIES: dict[str, dict[str, Any]] = {
    # Frame members (rails, the five-bar's bridge): steel box, clamped where they carry
    # joints (FrameSpec), so their size matters only under FrameSpec.support = ends.
    "frame": {
        "section": {"type": "hollow_rectangle", "width": 60, "height": 40, "wall": 4},
        "material": "steel-s355",
    },
    # Profile-rail carriage / slider blocks: solid aluminium 50 x 30 mm.
    "carriage": {
        "section": {"type": "rectangle", "width": 50, "height": 30},
        "material": "aluminium-6061-t6",
    },
    "slider": {
        "section": {"type": "rectangle", "width": 50, "height": 30},
        "material": "aluminium-6061-t6",
    },
    # Cross-slide beam carrying the slider between its two rails: aluminium box 40 x 40 x 4.
    "cross_slide": {
        "section": {"type": "hollow_rectangle", "width": 40, "height": 40, "wall": 4},
        "material": "aluminium-6061-t6",
    },
    # Links l1, l3 (and ATHENA-2's crank and coupler): aluminium box 30 x 20 x 3,
    # a machined-link size for ~370 mm spans carrying tens of newtons.
    "l1": {
        "section": {"type": "hollow_rectangle", "width": 30, "height": 20, "wall": 3},
        "material": "aluminium-6061-t6",
    },
    "l3": {
        "section": {"type": "hollow_rectangle", "width": 30, "height": 20, "wall": 3},
        "material": "aluminium-6061-t6",
    },
    "crank": {
        "section": {"type": "hollow_rectangle", "width": 30, "height": 20, "wall": 3},
        "material": "aluminium-6061-t6",
    },
    "coupler": {
        "section": {"type": "hollow_rectangle", "width": 30, "height": 20, "wall": 3},
        "material": "aluminium-6061-t6",
    },
    # l4 carries the instrument holder: a heavier aluminium box 40 x 30 x 4.
    "l4": {
        "section": {"type": "hollow_rectangle", "width": 40, "height": 30, "wall": 4},
        "material": "aluminium-6061-t6",
    },
    # Lead-screw actuator q3: aluminium housing tube 40 x 4, stainless push rod d = 16.
    "cylinder": {
        "section": {"type": "tube", "outer_diameter": 40, "wall": 4},
        "material": "aluminium-6061-t6",
    },
    "rod": {"section": {"type": "circle", "diameter": 16}, "material": "stainless-304"},
    # q4 drive housing: aluminium tube 30 x 4.
    "holder": {
        "section": {"type": "tube", "outer_diameter": 30, "wall": 4},
        "material": "aluminium-6061-t6",
    },
    # Laparoscopic instrument shaft: stainless tube 10 mm x 1 mm wall.
    "instrument": {
        "section": {"type": "tube", "outer_diameter": 10, "wall": 1},
        "material": "stainless-304",
    },
    # Five-bar arcs: solid aluminium bars, width along the arc-plane normal x height
    # radial: base 12 x 30, arms 10 x 20 (RCM five-bars of this radius are ~10-20 mm bars).
    "rcm_base": {
        "section": {"type": "rectangle", "width": 12, "height": 30},
        "material": "aluminium-6061-t6",
    },
    "rcm_arm": {
        "section": {"type": "rectangle", "width": 10, "height": 20},
        "material": "aluminium-6061-t6",
    },
}


class StructureSpec(_Strict):
    """The structural model of a robot case (solid by default, beam for speed)."""

    fidelity: Literal["beam", "solid"] = Field(
        "solid",
        description="idealisation of every body: solid (gmsh OpenCASCADE solids, TET10, the "
        "paper's kind of model; a few minutes) or beam (Timoshenko beams with the same lugs; "
        "well under a second, for sweeps and stiffness maps); docs/athena-model.md",
    )
    nonlinear: Literal["beam", "own"] = Field(
        "beam",
        description="which model gives the report's nonlinear tip displacement (issue 13): "
        "beam (the beam-fidelity model at the pose, about a second) or own (the run's own "
        "model, one increment, the paper's kind of step; for the solid models about 40 s "
        "more for ATHENA-1 and 2 minutes for ATHENA-2 at their default meshes, and ATHENA-2's "
        "run of it peaked at 8 GiB; where it fails, the beam model's, with the reason)",
    )
    bodies: dict[Role, BodySpec] = Field(
        description="section and material by body role (roles not named keep their defaults)",
        default_factory=lambda: {k: BodySpec(**v) for k, v in DEFAULT_BODIES.items()},
    )
    joints: dict[str, JointSpec] = Field(
        {}, description="optional joint stiffness by the paper's joint symbol (default rigid)"
    )
    frame: FrameSpec = Field(FrameSpec(), description="how the frame is held")
    load: LoadSpec = Field(LoadSpec(), description="the paper's load case")
    mesh: BeamMeshSpec = Field(BeamMeshSpec(), description="beam subdivision")
    solid: SolidMeshSpec = Field(
        SolidMeshSpec(), description="solid mesh size and bore/boss proportions"
    )
    layout: LayoutSpec = Field(LayoutSpec(), description="dimensions the kinematics leaves open")
    solver: SolverSpec = Field(
        SolverSpec(), description="linear solver of the generated model (the generic solver: key)"
    )

    @model_validator(mode="before")
    @classmethod
    def _merge_bodies(cls, data: Any) -> Any:
        # A case file names only the roles it changes; the others keep their defaults.
        if isinstance(data, dict) and isinstance(data.get("bodies"), dict):
            data = {**data, "bodies": {**DEFAULT_BODIES, **data["bodies"]}}
        return data

    @model_validator(mode="after")
    def _joint_names(self) -> StructureSpec:
        bad = sorted(set(self.joints) - set(KNOWN_JOINTS))
        if bad:
            raise ValueError(
                f"unknown joint(s) {bad}; joints are the paper's symbols: {', '.join(KNOWN_JOINTS)}"
            )
        return self


__all__ = [
    "DEFAULT_BODIES",
    "KNOWN_JOINTS",
    "ROLES",
    "BeamMeshSpec",
    "BodySpec",
    "FrameSpec",
    "JointSpec",
    "LayoutSpec",
    "LoadSpec",
    "SolidMeshSpec",
    "SphericalSpec",
    "StructureSpec",
]
