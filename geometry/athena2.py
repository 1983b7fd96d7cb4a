"""ATHENA-2 inverse kinematics, paper eqs. (6)-(10).

Eqs. (6)-(7) are eqs. (1)-(2) of ATHENA-1 (same carriages, l1 links, apex,
l4 link); see :mod:`geometry.athena1`.  The piston of ATHENA-1 is replaced
by an active revolute joint q3 on the slider S, a crank l2 and a coupler l2
to the apex A, so eq. (8) is the coupler closure |A - C|^2 = l2^2 with the
crank end C = S + l2 (cos q3, sin q3) in the XZ plane.

Reading of the garbled eqs. (8) and (10) (docs/kinematics.md):

- eq. (8) ``(X + t2 + Z - l2 sin q3)^2 - l2^2`` is read as the sum of two
  squares ``(X + t2)^2 + (Z - l2 sin q3)^2 - l2^2`` with
  X = (t1 - l4) sin t3, Z = (t1 - l4) cos t3;
- t1 is the radial distance r of P from the centre of eq. (10) (the printed
  ``(r - l4)^2`` is dimensionally inconsistent with ``t1 - l4`` in eq. 8);
- t2 = sqrt(l3^2 - ((q2 - q1)/2)^2) - l2 cos q3 (the printed extra
  parenthesis and square are dropped);
- t3 = atan2(X_P + l0, Z_P): the printed (-1/2) powers only normalise the
  atan2 arguments;
- the centre of eq. (10): ``rail_axis`` (default) takes it on the rail axis
  (X, Z) = (l01, l03) used by eq. (7), so t1 - l4 is the apex radius h;
  ``printed`` takes (X, Z) = (-l0, 0) literally.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from geometry.athena1 import (
    BoolArray,
    FloatArray,
    SliderReading,
    _sqrt_real,
    carriage_coordinates,
    chain,
    circle_intersections,
    outer_end_from_apex,
    pose_mask,
    top_point,
)

Eq10Reading = Literal["rail_axis", "printed"]
CrankBranch = Literal["up", "down"]


@dataclass(frozen=True)
class Athena2Params:
    """ATHENA-2 geometric parameters (paper symbols): lengths mm, angles rad.

    ``q3_min``/``q3_max`` are the crank limits of §4 (-45 deg, 45 deg).
    ``crank_branch``: ``up`` puts the crank end C on the counter-clockwise
    side of S->A in the (X, Z) plane (q3 = beta + alpha), ``down`` on the
    other (q3 = beta - alpha).
    """

    l: float  # noqa: E741 -- the paper's symbol
    l1: float
    l2: float
    l3: float
    l4: float
    l01: float
    l02: float
    l03: float
    l0: float
    l_ins_max: float = 250.0
    q3_min: float = -np.pi / 4
    q3_max: float = np.pi / 4
    slider_reading: SliderReading = "symmetric"
    eq10_reading: Eq10Reading = "rail_axis"
    crank_branch: CrankBranch = "up"

    @property
    def q_lower(self) -> FloatArray:
        """Lower limits of (q1 mm, q2 mm, q3 rad), paper §4."""
        return np.array([0.0, 0.0, self.q3_min])

    @property
    def q_upper(self) -> FloatArray:
        """Upper limits of (q1 mm, q2 mm, q3 rad), paper §4."""
        return np.array([self.l1, 2.0 * self.l1, self.q3_max])

    @property
    def eq10_centre(self) -> tuple[float, float]:
        """(X, Z) of the centre that eq. (10) measures t1 and t3 from, mm."""
        return (self.l01, self.l03) if self.eq10_reading == "rail_axis" else (-self.l0, 0.0)


def _crank(p: Athena2Params, tip: FloatArray):
    """Shared part of the ATHENA-2 IK: chain of eqs. (6)-(7) and crank of eq. (8).

    Returns (chain, slider ``(n, 2)`` (X, Z), crank direction e ``(n, 2)``,
    valid ``(n,)``: real and within §4's limits; NaN compares False).
    """
    P, l_ins = top_point(tip, p.l)
    c = chain(P, l_ins, l1=p.l1, l4=p.l4, l01=p.l01, l02=p.l02, l03=p.l03, reading=p.slider_reading)
    cx, cz = p.eq10_centre
    t1 = np.hypot(P[:, 0] - cx, P[:, 2] - cz)
    t1 = np.where(t1 > 0.0, t1, np.nan)
    sin_t3, cos_t3 = (P[:, 0] - cx) / t1, (P[:, 2] - cz) / t1
    h10 = t1 - p.l4
    h10 = np.where(h10 >= 0.0, h10, np.nan)
    # Eq. (10) prints (q2 - q1)/2; under the symmetric reading this is s itself.
    s10 = 0.5 * (c.q2 - c.q1) if p.slider_reading == "printed" else c.s
    c10 = _sqrt_real(p.l3 * p.l3 - s10 * s10)
    # Vector S -> A in (X, Z): S sits at (cx - c10, cz), A at centre + h10 (sin t3, cos t3).
    dx = h10 * sin_t3 + c10
    dz = h10 * cos_t3
    d = np.hypot(dx, dz)
    d = np.where(d > 0.0, d, np.nan)
    # |D - l2 e| = l2  <=>  D.e = d^2 / (2 l2): e is D/d turned by alpha, cos alpha = d/(2 l2).
    cos_a = d / (2.0 * p.l2)
    sin_a = _sqrt_real(1.0 - cos_a * cos_a)
    if p.crank_branch == "down":
        sin_a = -sin_a
    ux, uz = dx / d, dz / d
    e = np.stack([ux * cos_a - uz * sin_a, uz * cos_a + ux * sin_a], axis=1)
    slider = np.stack([cx - c10, np.full_like(c10, cz)], axis=1)
    # The angle window is tested on e itself (cross products with the limit
    # directions), so validity never depends on the rounding of arctan2.
    lo_x, lo_z = np.cos(p.q3_min), np.sin(p.q3_min)
    hi_x, hi_z = np.cos(p.q3_max), np.sin(p.q3_max)
    in_window = (lo_x * e[:, 1] - lo_z * e[:, 0] >= 0.0) & (e[:, 0] * hi_z - e[:, 1] * hi_x >= 0.0)
    valid = (
        pose_mask(c, p.l, p.l_ins_max)
        & (c.q1 >= 0.0)
        & (c.q1 <= p.l1)
        & (c.q2 >= 0.0)
        & (c.q2 <= 2.0 * p.l1)
        & in_window
    )
    return c, slider, e, valid


def inverse_position(p: Athena2Params, tip: FloatArray) -> tuple[FloatArray, BoolArray]:
    """Active joints (q1, q2, q3) for tip positions, eqs. (6)-(10).

    Args:
        p: parameters.
        tip: ``(n, 3)`` tip positions E in the RCM frame, mm.

    Returns:
        q: ``(n, 3)`` (q1, q2 mm; q3 crank angle rad, from +X towards +Z),
        NaN where a root is complex (coupler cannot reach: |S A| > 2 l2).
        valid: ``(n,)`` True where every joint is real and within §4's limits.
    """
    c, _, e, valid = _crank(p, tip)
    q = np.stack([c.q1, c.q2, np.arctan2(e[:, 1], e[:, 0])], axis=1)
    return q, valid


def constraint_residual(p: Athena2Params, P: FloatArray, q: FloatArray) -> FloatArray:
    """Residuals f1..f3 of eqs. (6)-(8) (as read, module docstring) at P ``(n, 3)``, mm.

    Smooth in P for known q (see :func:`geometry.athena1.constraint_residual`);
    f2 is divided by 2 (l4 + h), f3 by 2 l2.
    """
    a, s = carriage_coordinates(q[:, 0], q[:, 1], p.slider_reading)
    h = _sqrt_real(p.l1**2 - s**2)
    s10 = 0.5 * (q[:, 1] - q[:, 0])
    cx, cz = p.eq10_centre
    t1 = np.hypot(P[:, 0] - cx, P[:, 2] - cz)
    sin_t3, cos_t3 = (P[:, 0] - cx) / t1, (P[:, 2] - cz) / t1
    t2 = _sqrt_real(p.l3**2 - s10**2) - p.l2 * np.cos(q[:, 2])
    f1 = p.l02 + a - P[:, 1]
    f2 = ((p.l4 + h) ** 2 - (P[:, 2] - p.l03) ** 2 - (P[:, 0] - p.l01) ** 2) / (2.0 * (p.l4 + h))
    f3 = (
        ((t1 - p.l4) * sin_t3 + t2) ** 2
        + ((t1 - p.l4) * cos_t3 - p.l2 * np.sin(q[:, 2])) ** 2
        - p.l2**2
    ) / (2.0 * p.l2)
    # Eq. (8) also holds with C on the other side of S->A (the other crank
    # branch); NaN there keeps the Newton line search in the chosen branch.
    dx = (t1 - p.l4) * sin_t3 + t2 + p.l2 * np.cos(q[:, 2])
    dz = (t1 - p.l4) * cos_t3
    side = dx * np.sin(q[:, 2]) - dz * np.cos(q[:, 2])
    f3 = np.where(side > 0.0 if p.crank_branch == "up" else side < 0.0, f3, np.nan)
    return np.stack([f1, f2, f3], axis=1)


def assembly_modes(p: Athena2Params, q: FloatArray) -> FloatArray | None:
    """Every solution P of eqs. (6)-(8) for joints q ``(n, >=3)``: ``(n, 2, 3)`` mm.

    Closed form (``eq10_reading: rail_axis``; ``None`` for ``printed``, whose
    eq. (8) apex is measured from another centre and is not a circle in P).
    Eq. (6) fixes Y_P; eq. (7) puts the apex A on the circle of radius h about
    the rail axis; eq. (8) on the circle of radius l2 about the crank end
    C = S + l2 (cos q3, sin q3), S = (l01 - sqrt(l3^2 - s10^2), l03).  The two
    intersections are the two assembly modes of the coupler (mirror images in
    the line rail-C), either crank branch.  With l1 = l3 (the case files)
    |rail S| = |rail A| and |S C| = |C A|: rail-S-C-A is a kite, one root is
    A = S itself (P at Z = l03, never reachable) and the roots merge at q3 = 0.
    """
    if p.eq10_reading != "rail_axis":
        return None
    a, s = carriage_coordinates(q[:, 0], q[:, 1], p.slider_reading)
    h = _sqrt_real(p.l1**2 - s**2)
    c10 = _sqrt_real(p.l3**2 - (0.5 * (q[:, 1] - q[:, 0])) ** 2)
    K = np.stack([-c10 + p.l2 * np.cos(q[:, 2]), p.l2 * np.sin(q[:, 2])], axis=1)
    A = circle_intersections(K, h, np.full_like(h, p.l2))
    return outer_end_from_apex(A, h, p.l02 + a, l4=p.l4, l01=p.l01, l03=p.l03)


def valid_position(p: Athena2Params, tip: FloatArray) -> BoolArray:
    """Validity mask of :func:`inverse_position` without computing q (workspace scans)."""
    return _crank(p, tip)[3]


def joint_points(p: Athena2Params, tip: FloatArray) -> dict[str, FloatArray]:
    """Key joint positions of ATHENA-2 for tips ``(n, 3)``: name -> ``(n, 3)``, mm.

    carriage_1/2, apex (eq. 7), slider S (crank pivot), crank_end C, P, RCM,
    tip.  Under ``eq10_reading: printed`` the crank is solved against the
    apex of eq. (10), which differs from the eq. (7) apex unless
    l0 = -l01 and l03 = 0.
    """
    c, slider, e, _ = _crank(p, tip)
    y = c.P[:, 1]
    zero = np.zeros_like(y)
    rail = np.stack([np.full_like(y, p.l01), y, np.full_like(y, p.l03)], axis=1)
    apex = rail + c.h[:, None] * np.stack([c.cos_lam, zero, c.sin_lam], axis=1)
    s3 = np.stack([slider[:, 0], y, slider[:, 1]], axis=1)
    dy = np.stack([zero, c.s, zero], axis=1)
    return {
        "carriage_1": rail - dy,
        "carriage_2": rail + dy,
        "apex": apex,
        "slider": s3,
        "crank_end": s3 + p.l2 * np.stack([e[:, 0], zero, e[:, 1]], axis=1),
        "P": c.P,
        "RCM": np.zeros_like(c.P),
        "tip": np.asarray(tip, dtype=float),
    }


__all__ = [
    "Athena2Params",
    "CrankBranch",
    "Eq10Reading",
    "assembly_modes",
    "carriage_coordinates",
    "constraint_residual",
    "inverse_position",
    "joint_points",
    "valid_position",
]
