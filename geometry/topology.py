"""Bodies and joints of ATHENA-1 / ATHENA-2 at a pose: the kinematic schemes of paper §2.

Topology only: centre-line polylines through the joint points, joint types,
points and axes, all placed by the kinematics (:func:`geometry.kinematics.joint_positions`)
and by the closed-form spherical five-bar (:mod:`geometry.spherical`).  No
section, material or element lives here: the idealisation (beams today, gmsh
solids later) is built on top of a :class:`Topology` by :mod:`geometry.beam_model`.

Reading (DESIGN.md "ATHENA notes", docs/athena-model.md for the diagram and
every choice the paper leaves open), RCM frame, mm:

- a rail parallel to Y through (X, Z) = (l01, l03) carries carriages q1, q2
  (active prismatic along Y);
- links l1 from the carriages meet at the apex A (universal joints U1R, U2R at
  the carriages: rail direction Y and the link-plane normal n; revolutes R1R,
  R2R at A about n to the l4 body), l4 runs radially from A to P;
- links l3 from the carriages to the slider S lie in the plane Z = l03
  (revolutes R4R…R7R about Z); S rides a cross-slide in X (P1R), the
  cross-slide rides two frame rails in Y (P2R, P3R);
- ATHENA-1: piston cylinder on S (R3R, axis Y), rod sliding in it (q3, along
  S→A), rod end on l4 at A (R8R, axis Y), length l2min + q3 + l5 = |SA|;
  ATHENA-2: crank on S (q3, revolute about Y), coupler from the crank end C to
  A (R3R at C, R8R at A, axis Y);
- the instrument (E → RCM → P) hangs from a holder at P: universal joint R9R
  (two axes normal to the instrument axis u, so the spin is blocked there) and
  q4 (active revolute about u) between holder and instrument; the spherical
  five-bar (R_S1…R_S5, all axes through the RCM, R_S3 = u) holds it through the
  cylindrical joint C_S1 (axis u); its base is fixed to the frame through the
  locked spherical joints S1, S2.

Every dimension not given by the kinematic parameters is a field of
:class:`Layout` with an ENGINEERING-ASSUMPTION default (commented there).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from geometry.athena1 import Athena1Params, FloatArray
from geometry.kinematics import Params, inverse_kinematics_pose, joint_positions
from geometry.spherical import FiveBar, SphericalParams, great_arc, solve_five_bar, unit

JointType = Literal["lock", "hinge", "cylindrical", "prismatic", "universal", "spherical"]
"""Connector types of the engine (docs/joints.md); a revolute joint is a ``hinge``."""

Role = Literal[
    "frame",
    "carriage",
    "l1",
    "l3",
    "l4",
    "slider",
    "cross_slide",
    "cylinder",
    "rod",
    "crank",
    "coupler",
    "holder",
    "instrument",
    "rcm_base",
    "rcm_arm",
]
"""Kind of body; the structural spec gives one section and material per role."""

X_AXIS = np.array([1.0, 0.0, 0.0])
Y_AXIS = np.array([0.0, 1.0, 0.0])
Z_AXIS = np.array([0.0, 0.0, 1.0])

# Closure of the placed geometry (link lengths, collinearity): the kinematics is
# closed form, so anything above rounding means an inconsistent reading.
CLOSURE_TOL = 1e-6  # mm


@dataclass(frozen=True)
class Layout:
    """Dimensions the kinematic parameters do not fix (ENGINEERING ASSUMPTIONS, mm).

    None of these is tuned to the paper's Table 1; each default says why it was chosen.
    """

    # The carriage rail runs over the full carriage travel (q1 in [0, l1], q2 in
    # [0, 2 l1], paper §4) plus 50 mm for end blocks.
    rail_margin: float = 50.0
    # Carriage block length along the rail: a size-25 profile-rail carriage is ~60-80 mm.
    carriage_length: float = 60.0
    # Slider block length along the cross-slide (same block family as the carriages).
    slider_length: float = 60.0
    # Outer cross-slide rail (P2R) 70 mm beyond the slider's farthest X (l01 - l3, s = 0):
    # half the slider block + half the rail's carriage block (60/2 + 60/2) + 10 mm, so that
    # the two blocks on the cross-slide never meet over the slider's travel.
    cross_slide_outer: float = 70.0
    # Inner cross-slide rail (P3R) 70 mm short of the carriage rail (X = l01 - 70), likewise.
    cross_slide_inner: float = 70.0
    # q4 drive housing on the instrument's outer end, along the instrument axis.
    holder_length: float = 50.0
    spherical: SphericalParams = field(default_factory=SphericalParams)


@dataclass(frozen=True)
class Body:
    """One rigid body of the scheme (a link, a carriage, the instrument …).

    Attributes:
        name: unique body name (``l1_1``, ``rcm_arm_2`` …).
        role: kind of body (:data:`Role`), selects its section and material.
        points: ``(k, 3)`` mm, centre-line polyline; every joint point of the body
            is one of its vertices (arcs of the five-bar are sampled as chords).
        orientation: ``(3,)`` unit reference direction for the section's local y
            axis, normal to every segment of ``points``.
    """

    name: str
    role: Role
    points: FloatArray
    orientation: FloatArray

    @property
    def length(self) -> float:
        """Centre-line length, mm (sum of the polyline segments)."""
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())


@dataclass(frozen=True)
class Joint:
    """One joint between two bodies.

    Attributes:
        name: the paper's symbol (q1…q4, P1R…P3R, U1R, U2R, R1R…R9R, R_S1…R_S5,
            C_S1, S1, S2).
        type: kinematic type (:data:`JointType`); an active joint keeps its free
            type here (prismatic / hinge) and is locked by the idealisation.
        body_a, body_b: body names; a is the frame-side (or base-side) body.
        point: ``(3,)`` mm, where both bodies meet.
        axis: ``(3,)`` unit joint axis (slide direction, hinge axis; arbitrary for locks).
        axis_b: ``(3,)`` unit second axis of a universal joint (fixed in body b), else None.
        active: actuated (locked in the paper's load case).
    """

    name: str
    type: JointType
    body_a: str
    body_b: str
    point: FloatArray
    axis: FloatArray
    axis_b: FloatArray | None = None
    active: bool = False


@dataclass(frozen=True)
class Topology:
    """Bodies and joints of one robot at one pose.

    Attributes:
        architecture: ``athena1`` or ``athena2``.
        bodies, joints: in a fixed order (frame first).
        points: named key points ``(3,)`` mm (the kinematics' joint points plus
            the five-bar's and the frame's).
        instrument_axis: ``(3,)`` unit u, from the tip E through the RCM towards P.
        five_bar: the assembled spherical mechanism.
        q: ``(4,)`` active joints at the pose (q1, q2 mm; q3 mm or rad; q4 rad).
    """

    architecture: Literal["athena1", "athena2"]
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    points: dict[str, FloatArray]
    instrument_axis: FloatArray
    five_bar: FiveBar
    q: FloatArray

    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"no body {name!r}; bodies: {', '.join(b.name for b in self.bodies)}")

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(f"no joint {name!r}; joints: {', '.join(j.name for j in self.joints)}")


def _normal_to(d: FloatArray, prefer: FloatArray) -> FloatArray:
    """Unit vector normal to direction ``d``: ``prefer`` made normal to d (or a fallback)."""
    d = unit(d)
    for cand in (prefer, X_AXIS, Y_AXIS, Z_AXIS):
        v = np.asarray(cand, float) - d * (d @ cand)
        if np.linalg.norm(v) > 1e-3:
            return unit(v)
    raise AssertionError("unreachable: some global axis is not parallel to d")


def _check(name: str, got: float, want: float) -> None:
    if not abs(got - want) <= CLOSURE_TOL:
        raise ValueError(
            f"{name} = {got:.9f} mm, expected {want:.9f} mm: the joint points do not close "
            "(a kinematic reading that does not describe one linkage, e.g. eq10_reading: printed)"
        )


def topology(case, layout: Layout | None = None) -> Topology:
    """Bodies and joints of a validated :class:`geometry.athena_case.AthenaCase` at its pose."""
    p = case.pose
    return topology_at(case.params, p.psi, p.theta, p.phi, p.l_ins, layout)


def topology_at(
    params: Params,
    psi: float,
    theta: float,
    phi: float,
    l_ins: float,
    layout: Layout | None = None,
) -> Topology:
    """Bodies and joints at the pose (psi, theta, phi rad; l_ins mm), RCM frame.

    Raises:
        ValueError: the pose is not reachable (kinematics limits, the five-bar's
            reach, the cross-slide span) or the joint points do not close.
    """
    lay = layout or Layout()
    jp = joint_positions(params, psi, theta, phi, l_ins)
    q = inverse_kinematics_pose(params, psi, theta, phi, l_ins).q[0]
    arch: Literal["athena1", "athena2"] = (
        "athena1" if isinstance(params, Athena1Params) else "athena2"
    )
    C1, C2, A, S, P, E = (jp[k] for k in ("carriage_1", "carriage_2", "apex", "slider", "P", "tip"))
    rcm = jp["RCM"]
    u = unit(P - E)  # instrument axis, tip -> P (through the RCM)
    y_p = float(P[1])
    rail_x, rail_z = params.l01, params.l03

    # Link-plane normal n: the plane of the l1 links holds the rail direction Y and the
    # radial direction r from the rail axis to the apex (eq. 2).
    r = unit(np.array([A[0] - rail_x, 0.0, A[2] - rail_z]))
    n = unit(np.cross(Y_AXIS, r))

    # Closure checks of the placed points against the paper's link lengths.
    _check("|C1 A| (l1)", float(np.linalg.norm(A - C1)), params.l1)
    _check("|C2 A| (l1)", float(np.linalg.norm(A - C2)), params.l1)
    _check("|C1 S| (l3)", float(np.linalg.norm(S - C1)), params.l3)
    _check("|C2 S| (l3)", float(np.linalg.norm(S - C2)), params.l3)
    _check("|A P| (l4)", float(np.linalg.norm(P - A)), params.l4)
    _check(
        "distance of P from the line rail-A",
        float(np.linalg.norm(np.cross(P - A, r))),
        0.0,
    )

    # Frame: carriage rail over the whole carriage travel (paper §4: q1 in [0, l1],
    # q2 in [0, 2 l1] from l02), cross-slide rails at both ends of the cross-slide.
    y_lo = params.l02 - lay.rail_margin
    y_hi = params.l02 + 2.0 * params.l1 + lay.rail_margin
    x_out = rail_x - params.l3 - lay.cross_slide_outer
    x_in = rail_x - lay.cross_slide_inner
    if not x_out < S[0] < x_in:
        raise ValueError(
            f"slider X = {S[0]:.3f} mm is off the cross-slide [{x_out:.3f}, {x_in:.3f}] mm"
        )
    if not (y_lo < min(C1[1], C2[1]) and max(C1[1], C2[1]) < y_hi):
        raise ValueError(f"a carriage is off the rail Y in ({y_lo:.3f}, {y_hi:.3f}) mm")
    rail_lo, rail_hi = np.array([rail_x, y_lo, rail_z]), np.array([rail_x, y_hi, rail_z])
    G_out = np.array([x_out, y_p, rail_z])  # P2R: cross-slide on the outer rail
    G_in = np.array([x_in, y_p, rail_z])  # P3R: cross-slide on the inner rail

    fb = solve_five_bar(lay.spherical, u)
    w = fb.axes
    Rs = fb.points  # R_S1..R_S5 joint points
    M1, M2 = fb.mounts  # S1, S2
    nseg = lay.spherical.arc_segments

    def seg(a_: FloatArray, b_: FloatArray) -> FloatArray:
        return np.stack([a_, b_])

    def centred(c: FloatArray, d: FloatArray, length: float) -> FloatArray:
        return np.stack([c - 0.5 * length * d, c, c + 0.5 * length * d])

    # Universal joint R9R at P: first axis (on l4) = Y made normal to u, second (on the
    # holder) = u × first, so the blocked rotation x × y is the instrument axis itself.
    a9 = _normal_to(u, Y_AXIS)
    b9 = unit(np.cross(u, a9))

    base_pts = np.vstack([M1, great_arc(Rs[0], Rs[4], nseg), M2])
    base_normal = unit(np.cross(w[0], w[4]))

    bodies: list[Body] = [
        Body(
            "frame_rail",
            "frame",
            np.stack([rail_lo, *sorted([C1, C2], key=lambda v: v[1]), rail_hi]),
            X_AXIS,
        ),
        Body(
            "frame_rail_outer",
            "frame",
            np.stack([[x_out, y_lo, rail_z], G_out, [x_out, y_hi, rail_z]]),
            X_AXIS,
        ),
        Body(
            "frame_rail_inner",
            "frame",
            np.stack([[x_in, y_lo, rail_z], G_in, [x_in, y_hi, rail_z]]),
            X_AXIS,
        ),
        Body("frame_rcm", "frame", seg(M1, M2), _normal_to(M2 - M1, Z_AXIS)),
        Body("carriage_1", "carriage", centred(C1, Y_AXIS, lay.carriage_length), X_AXIS),
        Body("carriage_2", "carriage", centred(C2, Y_AXIS, lay.carriage_length), X_AXIS),
        Body("l1_1", "l1", seg(C1, A), n),
        Body("l1_2", "l1", seg(C2, A), n),
        Body("l3_1", "l3", seg(C1, S), Z_AXIS),
        Body("l3_2", "l3", seg(C2, S), Z_AXIS),
        Body("l4", "l4", seg(A, P), Y_AXIS),
        Body("slider", "slider", centred(S, X_AXIS, lay.slider_length), Y_AXIS),
        Body("cross_slide", "cross_slide", np.stack([G_out, S, G_in]), Y_AXIS),
    ]
    sa = unit(A - S)
    if arch == "athena1":
        Ce = jp["cylinder_end"]
        _check(
            "piston |S A| (l2min + q3 + l5)",
            float(np.linalg.norm(A - S)),
            params.l2min + q[2] + params.l5,
        )
        _check("rod |cylinder_end A| (l5)", float(np.linalg.norm(A - Ce)), params.l5)
        bodies += [
            Body("cylinder", "cylinder", seg(S, Ce), Y_AXIS),
            Body("rod", "rod", seg(Ce, A), Y_AXIS),
        ]
    else:
        Cc = jp["crank_end"]
        _check("crank |S C| (l2)", float(np.linalg.norm(Cc - S)), params.l2)
        _check("coupler |C A| (l2)", float(np.linalg.norm(A - Cc)), params.l2)
        # The crank leaves S at the angle q3 in the XZ plane (eq. 8, from +X towards +Z).
        crank_dir = np.array([np.cos(q[2]), 0.0, np.sin(q[2])])
        _check("crank end vs q3", float(np.linalg.norm(Cc - S - params.l2 * crank_dir)), 0.0)
        bodies += [
            Body("crank", "crank", seg(S, Cc), Y_AXIS),
            Body("coupler", "coupler", seg(Cc, A), Y_AXIS),
        ]
    bodies += [
        Body("holder", "holder", seg(P, P + lay.holder_length * u), a9),
        # The RCM is a vertex only so that results can be read there; no joint acts on it.
        Body("instrument", "instrument", np.stack([E, rcm, Rs[2], P]), a9),
        Body("rcm_base", "rcm_base", base_pts, base_normal),
        *(
            Body(
                f"rcm_arm_{i + 1}",
                "rcm_arm",
                great_arc(Rs[i], Rs[i + 1], nseg),
                unit(np.cross(w[i], w[i + 1])),
            )
            for i in range(4)
        ),
    ]

    J = Joint
    joints: list[Joint] = [
        # Actuators (locked in the paper's load case).
        J("q1", "prismatic", "frame_rail", "carriage_1", C1, Y_AXIS, active=True),
        J("q2", "prismatic", "frame_rail", "carriage_2", C2, Y_AXIS, active=True),
    ]
    if arch == "athena1":
        joints.append(J("q3", "prismatic", "cylinder", "rod", jp["cylinder_end"], sa, active=True))
    else:
        joints.append(J("q3", "hinge", "slider", "crank", S, Y_AXIS, active=True))
    joints += [
        J("q4", "hinge", "holder", "instrument", P, u, active=True),
        # Passive prismatic joints of the piston's cross-slide (paper §3: "free
        # translations along the OX and the OY axes using linear sliders translating
        # along rails mounted on the robot frame").
        J("P1R", "prismatic", "cross_slide", "slider", S, X_AXIS),
        J("P2R", "prismatic", "frame_rail_outer", "cross_slide", G_out, Y_AXIS),
        J("P3R", "prismatic", "frame_rail_inner", "cross_slide", G_in, Y_AXIS),
        # Universal joints at the carriages: about the rail (the plane angle lambda)
        # and about the link-plane normal (the link's swing in its plane).
        J("U1R", "universal", "carriage_1", "l1_1", C1, Y_AXIS, n),
        J("U2R", "universal", "carriage_2", "l1_2", C2, Y_AXIS, n),
        J("R1R", "hinge", "l1_1", "l4", A, n),
        J("R2R", "hinge", "l1_2", "l4", A, n),
    ]
    if arch == "athena1":
        joints.append(J("R3R", "hinge", "slider", "cylinder", S, Y_AXIS))
    else:
        joints.append(J("R3R", "hinge", "crank", "coupler", jp["crank_end"], Y_AXIS))
    joints += [
        J("R4R", "hinge", "carriage_1", "l3_1", C1, Z_AXIS),
        J("R5R", "hinge", "carriage_2", "l3_2", C2, Z_AXIS),
        J("R6R", "hinge", "l3_1", "slider", S, Z_AXIS),
        J("R7R", "hinge", "l3_2", "slider", S, Z_AXIS),
        # R8R on l4 (not on an l1 link): its Y axis blocks l4's swing about n, which
        # R1R/R2R leave free, so l4 stays radial (P, A, rail axis collinear: eq. 2).
        J("R8R", "hinge", "rod" if arch == "athena1" else "coupler", "l4", A, Y_AXIS),
        J("R9R", "universal", "l4", "holder", P, a9, b9),
        # Spherical five-bar: every axis through the RCM.
        J("R_S1", "hinge", "rcm_base", "rcm_arm_1", Rs[0], w[0]),
        J("R_S2", "hinge", "rcm_arm_1", "rcm_arm_2", Rs[1], w[1]),
        J("R_S3", "hinge", "rcm_arm_2", "rcm_arm_3", Rs[2], w[2]),
        J("R_S4", "hinge", "rcm_arm_3", "rcm_arm_4", Rs[3], w[3]),
        J("R_S5", "hinge", "rcm_arm_4", "rcm_base", Rs[4], w[4]),
        J("C_S1", "cylindrical", "rcm_arm_2", "instrument", Rs[2], u),
        # Pre-planning spherical joints, locked during surgery (paper §2); a lock's axis
        # only orients its (unused) connector frame.
        J("S1", "lock", "frame_rcm", "rcm_base", M1, w[0]),
        J("S2", "lock", "frame_rcm", "rcm_base", M2, w[4]),
    ]

    points = {k: np.asarray(v, float) for k, v in jp.items()}
    points.update(
        {f"R_S{i + 1}": Rs[i] for i in range(5)} | {"S1": M1, "S2": M2, "P2R": G_out, "P3R": G_in}
    )
    topo = Topology(arch, tuple(bodies), tuple(joints), points, u, fb, q)
    _check_incidence(topo)
    return topo


def _check_incidence(topo: Topology) -> None:
    """Every joint point is a vertex of both its bodies (so each gets its own node there)."""
    names = {b.name for b in topo.bodies}
    if len(names) != len(topo.bodies):
        raise ValueError("body names repeat")
    for j in topo.joints:
        for bn in (j.body_a, j.body_b):
            b = topo.body(bn)
            d = np.linalg.norm(b.points - j.point, axis=1).min()
            if d > CLOSURE_TOL:
                raise ValueError(f"joint {j.name} at {j.point} is not on body {bn} ({d:.3g} mm)")


__all__ = [
    "Body",
    "Joint",
    "JointType",
    "Layout",
    "Role",
    "Topology",
    "topology",
    "topology_at",
]
