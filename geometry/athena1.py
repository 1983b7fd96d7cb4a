"""ATHENA-1 inverse kinematics, paper eqs. (1)-(5).

Frame: the fixed RCM frame (origin at the Remote Centre of Motion), mm.
The instrument passes through the RCM; its tip E lies at distance ``l_ins``
below it and its outer end P at distance ``l - l_ins`` on the other side.

Geometric reading of eqs. (1)-(3) (see docs/kinematics.md): two carriages
(q1, q2) run on a rail parallel to Y through (X, Z) = (l01, l03).  Two links
l1, one per carriage, meet at the apex A at radial distance
h = sqrt(l1^2 - s^2) from the rail axis, s being half the carriage
separation; link l4 continues radially from A to P (eq. 2:
R = |P - rail|_XZ = l4 + h).  Two links l3 from the same carriages set a
slider S at X = l01 - sqrt(l3^2 - s^2), Z = l03, and the piston q3
(length q3 + l2min + l5) joins S to A (eq. 3).  All chain points lie in the
plane Y = Y_P.

Everything here is vectorised over poses: inputs ``(n, 3)`` tip or P arrays,
outputs ``(n,)`` arrays.  Invalid poses (complex roots) give NaN, never an
exception, and are flagged by the boolean masks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

SliderReading = Literal["symmetric", "printed"]
"""Reading of eqs. (1)-(2): ``symmetric`` uses the slider-pair midpoint
``(q1 + q2)/2`` and half separation ``(q2 - q1)/2`` (as eq. 10 prints it);
``printed`` uses ``q1 + q2/2`` and ``q2 - q1/2`` literally."""


@dataclass(frozen=True)
class Athena1Params:
    """ATHENA-1 geometric parameters (paper symbols), mm.

    ``q3`` is the piston stroke of eq. (3); its limits are the paper's §4
    ``q3 in [l2min, l2max]``.
    """

    l: float  # noqa: E741 -- the paper's symbol for the instrument length
    l1: float
    l3: float
    l4: float
    l5: float
    l01: float
    l02: float
    l03: float
    l2min: float
    l2max: float
    l_ins_max: float = 250.0
    slider_reading: SliderReading = "symmetric"

    @property
    def q_lower(self) -> FloatArray:
        """Lower limits of (q1, q2, q3), mm (paper §4)."""
        return np.array([0.0, 0.0, self.l2min])

    @property
    def q_upper(self) -> FloatArray:
        """Upper limits of (q1, q2, q3), mm (paper §4)."""
        return np.array([self.l1, 2.0 * self.l1, self.l2max])


class Chain(NamedTuple):
    """Intermediate quantities of eqs. (1)-(2) / (6)-(7), each ``(n,)``, mm.

    ``cos_lam``/``sin_lam`` give the direction of P from the rail axis in
    the XZ plane (lambda of eq. 5); ``h`` the apex radius; ``s`` the slider
    half separation (eq. 2's square root argument); ``q1``, ``q2`` the
    carriage joints; ``l_ins`` the insertion.
    """

    P: FloatArray
    l_ins: FloatArray
    cos_lam: FloatArray
    sin_lam: FloatArray
    h: FloatArray
    s: FloatArray
    q1: FloatArray
    q2: FloatArray


def _sqrt_real(x: FloatArray) -> FloatArray:
    """sqrt that returns NaN (silently) where the argument is negative."""
    return np.sqrt(np.where(x >= 0.0, x, np.nan))


def top_point(tip: FloatArray, l: float) -> tuple[FloatArray, FloatArray]:  # noqa: E741
    """Outer instrument end P from the tip E, eq. (5).

    Eq. (5) gives P = (l - l_ins) u with u = (cos psi sin theta,
    sin psi sin theta, cos theta); the tip is E = -l_ins u, so
    P = -(l - l_ins) E / l_ins.  Args: tip ``(n, 3)`` mm.
    Returns (P ``(n, 3)`` mm, l_ins ``(n,)`` mm); NaN where l_ins = 0.
    """
    l_ins = np.sqrt(np.einsum("ij,ij->i", tip, tip))
    safe = np.where(l_ins > 0.0, l_ins, np.nan)
    return tip * (-(l - safe) / safe)[:, None], l_ins


def carriages(
    a: FloatArray, s: FloatArray, reading: SliderReading
) -> tuple[FloatArray, FloatArray]:
    """Carriage joints (q1, q2) from eq. (1)'s offset a = Y_P - l02 and eq. (2)'s s.

    symmetric: a = (q1 + q2)/2, s = (q2 - q1)/2.
    printed:   a = q1 + q2/2,   s = q2 - q1/2  (2x2 system, determinant 5/4).
    """
    if reading == "symmetric":
        return a - s, a + s
    return 0.8 * a - 0.4 * s, 0.4 * a + 0.8 * s


def carriage_coordinates(
    q1: FloatArray, q2: FloatArray, reading: SliderReading
) -> tuple[FloatArray, FloatArray]:
    """Inverse of :func:`carriages`: (a, s) from (q1, q2), eqs. (1)-(2)."""
    if reading == "symmetric":
        return 0.5 * (q1 + q2), 0.5 * (q2 - q1)
    return q1 + 0.5 * q2, q2 - 0.5 * q1


def chain(
    P: FloatArray,
    l_ins: FloatArray,
    *,
    l1: float,
    l4: float,
    l01: float,
    l02: float,
    l03: float,
    reading: SliderReading,
) -> Chain:
    """Solve eqs. (1)-(2) (= eqs. 6-7 of ATHENA-2) for q1, q2 at points P ``(n, 3)``.

    Eq. (2) squared admits l4 + h = +-R; only h = R - l4 >= 0 is a real
    linkage.  The slider pair is taken in its assembly mode s >= 0
    (carriage 2 on the +Y side, carriages never cross).
    """
    dx = P[:, 0] - l01
    dz = P[:, 2] - l03
    R = np.hypot(dx, dz)
    R = np.where(R > 0.0, R, np.nan)  # P on the rail axis: no direction lambda
    h = R - l4
    h = np.where(h >= 0.0, h, np.nan)
    s = _sqrt_real(l1 * l1 - h * h)
    q1, q2 = carriages(P[:, 1] - l02, s, reading)
    return Chain(P, l_ins, dx / R, dz / R, h, s, q1, q2)


def slider_half_separation_eq3(c: Chain, reading: SliderReading) -> FloatArray:
    """The half separation inside eq. (3)'s sqrt(l3^2 - (.)^2).

    Eq. (3) prints the same ``q2 - q1/2`` as eq. (2), so in both readings it
    equals the s of eq. (2).
    """
    del reading
    return c.s


def pose_mask(c: Chain, l: float, l_ins_max: float) -> BoolArray:  # noqa: E741
    """Insertion limits of §4: 0 < l_ins < l_ins_max, and P outside the body (l_ins < l)."""
    return (c.l_ins > 0.0) & (c.l_ins < l_ins_max) & (c.l_ins < l)


def inverse_position(p: Athena1Params, tip: FloatArray) -> tuple[FloatArray, BoolArray]:
    """Active joints (q1, q2, q3) for tip positions, eqs. (1)-(5).

    Args:
        p: parameters.
        tip: ``(n, 3)`` tip positions E in the RCM frame, mm.

    Returns:
        q: ``(n, 3)`` (q1, q2 in mm; q3 piston stroke in mm), NaN where a
        root is complex.
        valid: ``(n,)`` True where every joint is real and within the
        limits of §4 (NaN compares False, so it is never valid).
    """
    P, l_ins = top_point(tip, p.l)
    c = chain(P, l_ins, l1=p.l1, l4=p.l4, l01=p.l01, l02=p.l02, l03=p.l03, reading=p.slider_reading)
    s3 = slider_half_separation_eq3(c, p.slider_reading)
    cs = _sqrt_real(p.l3 * p.l3 - s3 * s3)
    # Eq. (3): X_P - l01 - l4 cos(lambda) = h cos(lambda), the apex offset.
    ex = c.h * c.cos_lam + cs
    ez = c.h * c.sin_lam
    q3 = np.hypot(ex, ez) - p.l2min - p.l5
    q = np.stack([c.q1, c.q2, q3], axis=1)
    valid = (
        pose_mask(c, p.l, p.l_ins_max)
        & np.all(q >= p.q_lower, axis=1)
        & np.all(q <= p.q_upper, axis=1)
    )
    return q, valid


def constraint_residual(p: Athena1Params, P: FloatArray, q: FloatArray) -> FloatArray:
    """Residuals f1..f3 of eqs. (1)-(3) at outer ends P ``(n, 3)`` for joints q ``(n, >=3)``.

    With q known every square root of eqs. (2)-(3) is a constant, so f is
    smooth in P (unlike the inverse map, whose sqrt folds at the workspace
    boundary): this is what the numerical forward kinematics solves.
    f2, f3 are divided by twice the corresponding length so all three are mm.
    """
    a, s = carriage_coordinates(q[:, 0], q[:, 1], p.slider_reading)
    h = _sqrt_real(p.l1**2 - s**2)
    cs = _sqrt_real(p.l3**2 - s**2)
    L = q[:, 2] + p.l2min + p.l5
    dx, dz = P[:, 0] - p.l01, P[:, 2] - p.l03
    R = np.hypot(dx, dz)
    f1 = p.l02 + a - P[:, 1]
    f2 = ((p.l4 + h) ** 2 - dz**2 - dx**2) / (2.0 * (p.l4 + h))
    f3 = (L**2 - (dx - p.l4 * dx / R + cs) ** 2 - (dz - p.l4 * dz / R) ** 2) / (2.0 * L)
    return np.stack([f1, f2, f3], axis=1)


def circle_intersections(K: FloatArray, r0: FloatArray, r1: FloatArray) -> FloatArray:
    """Both intersections of the circles |A| = r0 and |A - K| = r1 in a plane, ``(n, 2, 2)``.

    K ``(n, 2)`` mm, r0, r1 ``(n,)`` mm.  With d = |K|, A = a K/d +- b K_perp/d,
    a = (r0^2 - r1^2 + d^2) / (2 d), b = sqrt(r0^2 - a^2), K_perp = K turned by
    +90 deg; index 0 is the + root (A counter-clockwise of K).  NaN where the
    circles do not meet (b^2 < 0) or are concentric (d = 0).
    """
    d = np.hypot(K[:, 0], K[:, 1])
    d = np.where(d > 0.0, d, np.nan)
    ux, uz = K[:, 0] / d, K[:, 1] / d
    a = (r0 * r0 - r1 * r1 + d * d) / (2.0 * d)
    b = _sqrt_real(r0 * r0 - a * a)
    plus = np.stack([a * ux - b * uz, a * uz + b * ux], axis=1)
    minus = np.stack([a * ux + b * uz, a * uz - b * ux], axis=1)
    return np.stack([plus, minus], axis=1)


def outer_end_from_apex(
    A: FloatArray, h: FloatArray, y: FloatArray, *, l4: float, l01: float, l03: float
) -> FloatArray:
    """P ``(n, k, 3)`` from apex positions A ``(n, k, 2)`` (X, Z relative to the rail axis).

    Eq. (2)/(7): P lies on the ray rail -> A at radius R = l4 + h; Y_P = y ``(n,)`` (eq. 1).
    """
    scale = ((l4 + h) / np.where(h > 0.0, h, np.nan))[:, None]
    return np.stack(
        [
            l01 + scale * A[..., 0],
            np.broadcast_to(y[:, None], A.shape[:2]),
            l03 + scale * A[..., 1],
        ],
        axis=-1,
    )


def assembly_modes(p: Athena1Params, q: FloatArray) -> FloatArray:
    """Every solution P of eqs. (1)-(3) for joints q ``(n, >=3)``: ``(n, 2, 3)`` mm.

    Closed form.  Eq. (1) fixes Y_P = l02 + a; eq. (2) puts the apex A on the
    circle of radius h = sqrt(l1^2 - s^2) about the rail axis; eq. (3) puts it
    on the circle of radius L = q3 + l2min + l5 about the slider
    S = (l01 - sqrt(l3^2 - s^2), l03).  The two circle intersections are the
    two assembly modes (mirror images in the line rail-S, Z = l03); NaN where
    the triangle |h - cs| <= L <= h + cs fails (no real assembly).
    """
    a, s = carriage_coordinates(q[:, 0], q[:, 1], p.slider_reading)
    h = _sqrt_real(p.l1**2 - s**2)
    cs = _sqrt_real(p.l3**2 - s**2)
    L = q[:, 2] + p.l2min + p.l5
    K = np.stack([-cs, np.zeros_like(cs)], axis=1)
    A = circle_intersections(K, h, L)
    return outer_end_from_apex(A, h, p.l02 + a, l4=p.l4, l01=p.l01, l03=p.l03)


def valid_position(p: Athena1Params, tip: FloatArray) -> BoolArray:
    """Validity mask of :func:`inverse_position` (workspace scans)."""
    return inverse_position(p, tip)[1]


def joint_points(p: Athena1Params, tip: FloatArray) -> dict[str, FloatArray]:
    """Key joint positions of ATHENA-1 for tips ``(n, 3)``: name -> ``(n, 3)``, mm.

    carriage_1/2 on the rail at Y_P -+ s (so both l1 and l3 links close in
    either reading), apex A, slider S, cylinder_end (start of the l5 rod,
    at distance l2min + q3 from S along S->A), P, RCM, tip E.
    """
    q, _ = inverse_position(p, tip)
    P, l_ins = top_point(tip, p.l)
    c = chain(P, l_ins, l1=p.l1, l4=p.l4, l01=p.l01, l02=p.l02, l03=p.l03, reading=p.slider_reading)
    cs = _sqrt_real(p.l3**2 - c.s**2)
    y = P[:, 1]
    rail = np.stack([np.full_like(y, p.l01), y, np.full_like(y, p.l03)], axis=1)
    radial = np.stack([c.cos_lam, np.zeros_like(y), c.sin_lam], axis=1)
    apex = rail + c.h[:, None] * radial
    slider = rail - np.stack([cs, np.zeros_like(y), np.zeros_like(y)], axis=1)
    along = apex - slider
    along /= np.linalg.norm(along, axis=1)[:, None]
    dy = np.stack([np.zeros_like(y), c.s, np.zeros_like(y)], axis=1)
    return {
        "carriage_1": rail - dy,
        "carriage_2": rail + dy,
        "apex": apex,
        "slider": slider,
        "cylinder_end": slider + (p.l2min + q[:, 2])[:, None] * along,
        "P": P,
        "RCM": np.zeros_like(P),
        "tip": np.asarray(tip, dtype=float),
    }
