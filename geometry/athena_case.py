"""Loader of the kinematic sections of the ATHENA case files (cases/athena*.yaml).

Layout (lengths mm, angles degrees; see docs/kinematics.md)::

    name: athena1
    architecture: athena1            # or athena2
    kinematics: {l: ..., l1: ..., ...}
    pose: {psi: ..., theta: ..., phi: ..., l_ins: ...}
    workspace:
      grid: {x: [0, 300], y: [-500, 500], z: [-350, 0], step: 2}
      required_volume: {type: cylinder, axis: [..], radius: .., depth: [.., ..]}
      singularity_threshold: 100

Parsing and error reporting go through the one case-file loader,
:mod:`fem.casefile` (safe YAML, line marks, duplicate keys and alias bombs
refused), so an error names file, line, field and what to change.
Validation is strict (pydantic v2, ``extra='forbid'``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from fem import casefile
from fem.errors import InputError
from geometry.athena1 import Athena1Params
from geometry.athena2 import Athena2Params
from geometry.kinematics import Params, inverse_kinematics_pose, limit_violations
from geometry.structure_spec import StructureSpec
from geometry.volumes import BoxVolume, ConeVolume, CylinderVolume, Grid, RequiredVolume

Pos = Annotated[float, Field(gt=0)]
Vec3 = tuple[float, float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Kinematics1(_Strict):
    """ATHENA-1 parameters, mm (paper eqs. 1-5 and §4)."""

    l: Pos = Field(description="instrument length, mm (eq. 5)")  # noqa: E741 -- the paper's symbol
    l1: Pos = Field(description="carriage-to-apex links (two, U1R/U2R to the apex), mm (eq. 2)")
    l3: Pos = Field(description="carriage-to-slider links, mm (eq. 3)")
    l4: Pos = Field(description="apex-to-P link, mm (eq. 2)")
    l5: Annotated[float, Field(ge=0)] = Field(description="piston rod-end link, mm (eq. 3)")
    l01: float = Field(description="rail axis X, mm (eqs. 2-3)")
    l02: float = Field(description="carriage Y origin, mm (eq. 1)")
    l03: float = Field(description="rail axis Z, mm (eqs. 2-3)")
    l2min: Annotated[float, Field(ge=0)] = Field(
        description="piston closed-length term and lower q3 limit, mm (eq. 3, §4)"
    )
    l2max: Pos = Field(description="upper q3 limit, mm (§4)")
    l_ins_max: Pos = Field(250.0, description="insertion limit, mm (§4: l_ins < 250)")
    slider_reading: Literal["symmetric", "printed"] = Field(
        "symmetric",
        description="eqs. 1-2: symmetric (q1+q2)/2, (q2-q1)/2, or as printed (docs/kinematics.md)",
    )

    @model_validator(mode="after")
    def _stroke(self) -> Kinematics1:
        if self.l2max <= self.l2min:
            raise ValueError(
                f"l2max = {self.l2max} must exceed l2min = {self.l2min} (q3 stroke [l2min, l2max])"
            )
        return self


class Kinematics2(_Strict):
    """ATHENA-2 parameters: lengths mm, q3 limits degrees (paper eqs. 6-10 and §4)."""

    l: Pos = Field(description="instrument length, mm (eq. 5)")  # noqa: E741 -- the paper's symbol
    l1: Pos = Field(description="carriage-to-apex links, mm (eq. 7)")
    l2: Pos = Field(description="crank and coupler length, mm (eq. 8)")
    l3: Pos = Field(description="carriage-to-slider links, mm (eq. 10)")
    l4: Pos = Field(description="apex-to-P link, mm (eq. 7)")
    l01: float = Field(description="rail axis X, mm (eq. 7)")
    l02: float = Field(description="carriage Y origin, mm (eq. 6)")
    l03: float = Field(description="rail axis Z, mm (eq. 7)")
    l0: float = Field(description="eq. 10 centre offset, mm (used by eq10_reading: printed)")
    l_ins_max: Pos = Field(250.0, description="insertion limit, mm (§4: l_ins < 250)")
    q3_min: float = Field(-45.0, description="lower crank limit, degrees (§4: -45)")
    q3_max: float = Field(45.0, description="upper crank limit, degrees (§4: 45)")
    slider_reading: Literal["symmetric", "printed"] = Field(
        "symmetric", description="eqs. 6-7: symmetric or printed slider pair (docs/kinematics.md)"
    )
    eq10_reading: Literal["rail_axis", "printed"] = Field(
        "rail_axis", description="eq. 10 centre: about the rail axis, or (-l0, 0) as printed"
    )
    crank_branch: Literal["up", "down"] = Field(
        "up", description="assembly branch of the crank (eq. 8): up or down"
    )

    @model_validator(mode="after")
    def _window(self) -> Kinematics2:
        if not 0.0 < self.q3_max - self.q3_min < 180.0:
            raise ValueError(
                "need 0 < q3_max - q3_min < 180 degrees (the crank window is tested as an arc)"
            )
        return self


class PoseSpec(_Strict):
    """Instrument pose: psi, theta, phi degrees; l_ins mm (eq. 5)."""

    psi: float = Field(description="instrument azimuth ψ, degrees (eq. 5)")
    theta: float = Field(description="instrument polar angle θ from +Z, degrees (eq. 5)")
    phi: float = Field(0.0, description="tip rotation φ = q4, degrees (eq. 4; moves no link)")
    l_ins: Pos = Field(description="insertion length below the RCM, mm (eq. 5)")


class GridSpec(_Strict):
    """Tip grid of §4, mm."""

    x: tuple[float, float] = Field(
        (0.0, 300.0), description="tip X range [min, max], mm (§4: [0, 300])"
    )
    y: tuple[float, float] = Field((-500.0, 500.0), description="tip Y range, mm (§4: [-500, 500])")
    z: tuple[float, float] = Field((-350.0, 0.0), description="tip Z range, mm (§4: [-350, 0])")
    step: Pos = Field(2.0, description="grid spacing, mm (§4: 2)")

    @model_validator(mode="after")
    def _order(self) -> GridSpec:
        for name in ("x", "y", "z"):
            lo, hi = getattr(self, name)
            if hi < lo:
                raise ValueError(
                    f"{name} = [{lo}, {hi}]: the first bound must not exceed the second"
                )
        return self


def _unit(v: Vec3) -> Vec3:
    n = math.sqrt(sum(c * c for c in v))
    if n == 0.0:
        raise ValueError("axis must not be the zero vector")
    return (v[0] / n, v[1] / n, v[2] / n)


class BoxSpec(_Strict):
    """Axis-aligned box in the RCM frame: corners min, max (mm)."""

    type: Literal["box"] = Field(description="box")
    min: Vec3 = Field(description="lower corner, mm (RCM frame)")
    max: Vec3 = Field(description="upper corner, mm")

    @model_validator(mode="after")
    def _order(self) -> BoxSpec:
        if any(a > b for a, b in zip(self.min, self.max, strict=True)):
            raise ValueError("every component of min must be <= the one of max")
        return self


class CylinderSpec(_Strict):
    """Cylinder on an axis through the RCM.

    axis: direction into the body; radius mm; depth [d0, d1] mm along the axis.
    """

    type: Literal["cylinder"] = Field(description="cylinder")
    axis: Vec3 = Field(description="axis direction through the RCM, into the body")
    radius: Pos = Field(description="radius, mm")
    depth: tuple[float, float] = Field(description="[d0, d1] along the axis from the RCM, mm")

    @model_validator(mode="after")
    def _check(self) -> CylinderSpec:
        _unit(self.axis)
        if not 0.0 <= self.depth[0] < self.depth[1]:
            raise ValueError("depth = [d0, d1] needs 0 <= d0 < d1 (mm along the axis from the RCM)")
        return self


class ConeSpec(_Strict):
    """Cone with apex at the RCM.

    axis: direction into the body; half_angle degrees in (0, 90); depth [d0, d1] mm.
    """

    type: Literal["cone"] = Field(description="cone (apex at the RCM)")
    axis: Vec3 = Field(description="axis direction, into the body")
    half_angle: Annotated[float, Field(gt=0, lt=90)] = Field(
        description="half angle, degrees in (0, 90)"
    )
    depth: tuple[float, float] = Field(description="[d0, d1] along the axis from the RCM, mm")

    @model_validator(mode="after")
    def _check(self) -> ConeSpec:
        _unit(self.axis)
        if not 0.0 <= self.depth[0] < self.depth[1]:
            raise ValueError("depth = [d0, d1] needs 0 <= d0 < d1 (mm along the axis from the RCM)")
        return self


VolumeSpec = Annotated[BoxSpec | CylinderSpec | ConeSpec, Field(discriminator="type")]


class StiffnessMapSpec(_Strict):
    """The stiffness map of the main job's report (``python -m geometry.stiffness_map`` maps
    at any step, on Dask)."""

    step: Pos = Field(
        50.0, description="grid spacing of the map, mm (50: some 35 poses, a few seconds)"
    )
    fidelity: Literal["beam", "solid"] = Field(
        "beam", description="structural model of every pose (beam: ~50 ms a pose)"
    )


class WorkspaceSpec(_Strict):
    grid: GridSpec = Field(GridSpec(), description="the §4 tip grid")
    stiffness_map: StiffnessMapSpec | None = Field(
        StiffnessMapSpec(),
        description="tip stiffness over the workspace in the main job's report; null: none",
    )
    required_volume: VolumeSpec | None = Field(
        None, description="the surgical volume to cover: box, cylinder or cone (type: ...)"
    )
    singularity_threshold: Pos = Field(
        100.0, description="cond(dq/dE) above which a point counts as near-singular"
    )


class _CaseBase(_Strict):
    name: casefile.CaseName = Field(
        description="case name; the default output folder is reports/<name>/"
    )
    pose: PoseSpec = Field(description="instrument pose of the structural analysis")
    workspace: WorkspaceSpec = Field(WorkspaceSpec(), description="workspace scan settings (§4)")
    structure: StructureSpec = Field(
        StructureSpec(),
        description="the structural model of §3: bodies, joints, load case (docs/athena-model.md)",
    )


class Case1Spec(_CaseBase):
    architecture: Literal["athena1"] = Field(
        description="athena1: three linear actuators q1-q3 (eqs. 1-5)"
    )
    kinematics: Kinematics1 = Field(description="ATHENA-1 link lengths and readings")


class Case2Spec(_CaseBase):
    architecture: Literal["athena2"] = Field(
        description="athena2: the q3 piston replaced by a crank (eqs. 6-10)"
    )
    kinematics: Kinematics2 = Field(description="ATHENA-2 link lengths and readings")


_SPECS: dict[str, type[_CaseBase]] = {"athena1": Case1Spec, "athena2": Case2Spec}
_TAGS: dict[str, type[BaseModel]] = {"box": BoxSpec, "cylinder": CylinderSpec, "cone": ConeSpec}


@dataclass(frozen=True)
class Pose:
    """Instrument pose, radians and mm."""

    psi: float
    theta: float
    phi: float
    l_ins: float


@dataclass(frozen=True)
class AthenaCase:
    """A validated ATHENA case: parameters in code units (mm, rad)."""

    name: str
    architecture: Literal["athena1", "athena2"]
    path: Path
    params: Params
    pose: Pose
    grid: Grid
    required_volume: RequiredVolume | None
    singularity_threshold: float
    structure: StructureSpec = field(default_factory=StructureSpec)
    stiffness_map: StiffnessMapSpec | None = None


def _to_params(k: Kinematics1 | Kinematics2) -> Params:
    if isinstance(k, Kinematics1):
        return Athena1Params(**k.model_dump())
    d = k.model_dump()
    d["q3_min"], d["q3_max"] = math.radians(d["q3_min"]), math.radians(d["q3_max"])
    return Athena2Params(**d)


def _to_volume(v: BoxSpec | CylinderSpec | ConeSpec | None) -> RequiredVolume | None:
    if v is None:
        return None
    if isinstance(v, BoxSpec):
        return BoxVolume(v.min, v.max)
    if isinstance(v, CylinderSpec):
        return CylinderVolume(_unit(v.axis), v.radius, v.depth)
    return ConeVolume(_unit(v.axis), math.radians(v.half_angle), v.depth)


def load_case(path: str | Path) -> AthenaCase:
    """Read and validate an ATHENA case file.

    Raises:
        InputError: naming file, line, field and the fix, for syntax errors,
        unknown/duplicate/missing keys, bad values, or a pose that the
        kinematics cannot reach within the joint limits.
    """
    src = Path(path)
    data, lines = casefile.read(src)
    return case_from_data(data, src, lines)


def case_from_data(data: Any, src: Path, lines: dict) -> AthenaCase:
    """Validate ATHENA case data already read by :func:`fem.casefile.read` (and perhaps
    overridden by ``--set``); ``src`` and ``lines`` place the error messages."""
    if not isinstance(data, dict):
        raise InputError(
            "the case file must be a mapping of keys", f"{src}:1", "see cases/athena1.yaml"
        )
    arch = data.get("architecture")
    if arch not in _SPECS:
        raise InputError(
            f"architecture must be one of {sorted(_SPECS)} (got {arch!r})",
            casefile.where(src, lines, ("architecture",)),
            "set 'architecture: athena1' or 'architecture: athena2'",
        )
    spec = casefile.validate(
        _SPECS[arch], data, src, lines, "lengths are mm and angles degrees (docs/kinematics.md)"
    )
    params = _to_params(spec.kinematics)
    p = spec.pose
    pose = Pose(math.radians(p.psi), math.radians(p.theta), math.radians(p.phi), p.l_ins)
    sol = inverse_kinematics_pose(params, pose.psi, pose.theta, pose.phi, pose.l_ins)
    if not sol.valid[0]:
        bad = limit_violations(params, sol.q[0]) or [
            f"l_ins = {p.l_ins} mm must be in "
            f"(0, min(l_ins_max = {params.l_ins_max}, l = {params.l}))"
        ]
        raise InputError(
            "pose is not reachable: " + "; ".join(bad),
            casefile.where(src, lines, ("pose",)),
            "change psi/theta/l_ins (degrees, mm) or the kinematics parameters",
        )
    g = spec.workspace.grid
    return AthenaCase(
        name=spec.name,
        architecture=arch,
        path=src,
        params=params,
        pose=pose,
        grid=Grid(g.x, g.y, g.z, g.step),
        required_volume=_to_volume(spec.workspace.required_volume),
        singularity_threshold=spec.workspace.singularity_threshold,
        structure=spec.structure,
        stiffness_map=spec.workspace.stiffness_map,
    )
