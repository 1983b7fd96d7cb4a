"""ATHENA-1/-2 kinematics against hand computations and a plain scalar reference.

The scalar reference below is written directly from the paper's equations
(eq. 5 with trigonometry, eqs. 1-3 solved by hand, eq. 8 solved by a
bracketing root finder on the printed residual), sharing no code with
geometry/, so it checks both the algebra and the vectorisation.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from geometry import athena1, athena2
from geometry.athena1 import Athena1Params, top_point
from geometry.athena2 import Athena2Params
from geometry.kinematics import (
    condition_number,
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_pose,
    joint_positions,
    pose_from_tip,
    tip_from_pose,
    valid_tips,
)

# Round numbers for hand computation: at theta = 0, l_ins = 200 the outer end
# is P = (0, 0, 200), 300 mm below the rail axis (0, ., 500), so h = 300 - 100
# = 200, s = sqrt(250^2 - 200^2) = 150, slider offset c = sqrt(l3^2 - s^2) = 150,
# piston S->A = (150, -200), length 250 (a 3-4-5 triangle).
HAND = dict(l=400.0, l1=250.0, l3=150.0 * math.sqrt(2.0), l4=100.0, l01=0.0, l02=-200.0, l03=500.0)
HAND1 = Athena1Params(**HAND, l5=20.0, l2min=50.0, l2max=300.0)
HAND2 = Athena2Params(**HAND, l2=250.0 / math.sqrt(2.0), l0=0.0)


def _case_params():
    from geometry.athena_case import load_case

    return load_case("cases/athena1.yaml").params, load_case("cases/athena2.yaml").params


A1, A2 = _case_params()


# ---------------------------------------------------------------- scalar reference
def ref_ik(p, psi, theta, l_ins):
    """Plain scalar IK from the paper's equations; returns (q1, q2, q3) or None if invalid."""
    if not (0.0 < l_ins < p.l_ins_max and l_ins < p.l):
        return None
    XP = math.cos(psi) * math.sin(theta) * (p.l - l_ins)  # eq. (5)
    YP = math.sin(psi) * math.sin(theta) * (p.l - l_ins)
    ZP = math.cos(theta) * (p.l - l_ins)
    lam = math.atan2(ZP - p.l03, XP - p.l01)
    R = math.sqrt((ZP - p.l03) ** 2 + (XP - p.l01) ** 2)  # eq. (2): l4 + sqrt(...) = R
    h = R - p.l4
    if h < 0 or h > p.l1:
        return None
    s = math.sqrt(p.l1**2 - h**2)
    a = YP - p.l02  # eq. (1)
    if p.slider_reading == "symmetric":  # a = (q1 + q2)/2, s = (q2 - q1)/2
        q1, q2 = a - s, a + s
    else:  # a = q1 + q2/2, s = q2 - q1/2
        q1 = (a - s / 2) / 1.25
        q2 = s + q1 / 2
    if not (0 <= q1 <= p.l1 and 0 <= q2 <= 2 * p.l1):
        return None
    if isinstance(p, Athena1Params):
        if s > p.l3:
            return None
        # eq. (3) solved for q3 (positive root: a length).
        L = math.sqrt(
            (XP - p.l01 - p.l4 * math.cos(lam) + math.sqrt(p.l3**2 - s**2)) ** 2
            + (ZP - p.l4 * math.sin(lam) - p.l03) ** 2
        )
        q3 = L - p.l2min - p.l5
        return (q1, q2, q3) if p.l2min <= q3 <= p.l2max else None
    # ATHENA-2, eq. (8) as read in docs/kinematics.md, eq. (10) about the rail axis.
    cx, cz = (p.l01, p.l03) if p.eq10_reading == "rail_axis" else (-p.l0, 0.0)
    t1 = math.sqrt((XP - cx) ** 2 + (ZP - cz) ** 2)
    t3 = math.atan2(XP - cx, ZP - cz)
    s10 = (q2 - q1) / 2
    if abs(s10) > p.l3 or t1 < p.l4:
        return None

    def f3(q3):
        t2 = math.sqrt(p.l3**2 - s10**2) - p.l2 * math.cos(q3)
        return (
            ((t1 - p.l4) * math.sin(t3) + t2) ** 2
            + ((t1 - p.l4) * math.cos(t3) - p.l2 * math.sin(q3)) ** 2
            - p.l2**2
        )

    # All roots of f3 on (-pi, pi] by sign changes on a fine scan, refined by brentq.
    qs = np.linspace(-math.pi, math.pi, 721)
    fs = [f3(q) for q in qs]
    roots = [brentq(f3, qs[i], qs[i + 1], xtol=1e-14) for i in range(720) if fs[i] * fs[i + 1] < 0]
    if len(roots) != 2:
        return None  # tangent (singular) or unreachable coupler
    # Branch "up": crank end C on the counter-clockwise side of S->A.
    dx = (t1 - p.l4) * math.sin(t3) + math.sqrt(p.l3**2 - s10**2)
    dz = (t1 - p.l4) * math.cos(t3)
    up = [r for r in roots if dx * math.sin(r) - dz * math.cos(r) > 0]
    q3 = up[0] if p.crank_branch == "up" else next(r for r in roots if r not in up)
    return (q1, q2, q3) if p.q3_min <= q3 <= p.q3_max else None


# ---------------------------------------------------------------- hand-computed poses
def test_hand_pose_athena1_symmetric_and_printed():
    sol = inverse_kinematics_pose(HAND1, 0.0, 0.0, 0.3, 200.0)
    # a = Y_P - l02 = 200, s = 150: q1 = a - s, q2 = a + s; piston 250 = q3 + 50 + 20.
    np.testing.assert_allclose(sol.q[0], [50.0, 350.0, 180.0, 0.3], atol=1e-9)
    assert sol.valid[0]
    printed = dataclasses.replace(HAND1, slider_reading="printed")
    sol = inverse_kinematics_pose(printed, 0.0, 0.0, 0.0, 200.0)
    # q1 + q2/2 = 200 and q2 - q1/2 = 150  ->  q1 = 100, q2 = 200 (by substitution).
    np.testing.assert_allclose(sol.q[0, :3], [100.0, 200.0, 180.0], atol=1e-9)


def test_hand_pose_athena2():
    sol = inverse_kinematics_pose(HAND2, 0.0, 0.0, 0.0, 200.0)
    # |S A| = 250 = 2 l2 cos(alpha): alpha = 45 deg; S->A points at atan2(-200, 150).
    q3 = math.radians(45.0) + math.atan2(-200.0, 150.0)
    np.testing.assert_allclose(sol.q[0, :3], [50.0, 350.0, q3], atol=1e-12)
    assert sol.valid[0]
    down = inverse_kinematics_pose(dataclasses.replace(HAND2, crank_branch="down"), 0, 0, 0, 200)
    # The other branch is at -45 - 53.13 deg: outside [-45, 45], so invalid.
    np.testing.assert_allclose(down.q[0, 2], math.atan2(-200.0, 150.0) - math.radians(45.0))
    assert not down.valid[0]


def test_hand_joint_positions():
    pts = joint_positions(HAND1, 0.0, 0.0, 0.0, 200.0)
    np.testing.assert_allclose(pts["apex"], [0, 0, 300], atol=1e-9)
    np.testing.assert_allclose(pts["slider"], [-150, 0, 500], atol=1e-9)
    np.testing.assert_allclose(pts["carriage_1"], [0, -150, 500], atol=1e-9)
    np.testing.assert_allclose(pts["carriage_2"], [0, 150, 500], atol=1e-9)
    np.testing.assert_allclose(
        pts["cylinder_end"], [-150 + 0.6 * 230, 0, 500 - 0.8 * 230], atol=1e-9
    )
    np.testing.assert_allclose(pts["P"], [0, 0, 200], atol=1e-9)
    np.testing.assert_allclose(pts["tip"], [0, 0, -200], atol=1e-9)


@pytest.mark.parametrize("params", [A1, A2], ids=["athena1", "athena2"])
def test_joint_positions_close_every_link(params):
    pts = joint_positions(params, math.pi, math.radians(25), 0.0, 180.0)
    d = {k: v for k, v in pts.items()}

    def dist(a, b):
        return float(np.linalg.norm(d[a] - d[b]))

    for c in ("carriage_1", "carriage_2"):
        assert dist(c, "apex") == pytest.approx(params.l1, rel=1e-12)
        assert dist(c, "slider") == pytest.approx(params.l3, rel=1e-12)
    assert dist("apex", "P") == pytest.approx(params.l4, rel=1e-12)
    assert dist("P", "tip") == pytest.approx(params.l, rel=1e-12)
    assert dist("RCM", "tip") == pytest.approx(180.0, rel=1e-12)
    q = inverse_kinematics_pose(params, math.pi, math.radians(25), 0.0, 180.0).q[0]
    if isinstance(params, Athena1Params):
        assert dist("slider", "apex") == pytest.approx(q[2] + params.l2min + params.l5, rel=1e-12)
        assert dist("cylinder_end", "apex") == pytest.approx(params.l5, rel=1e-9)
    else:
        assert dist("slider", "crank_end") == pytest.approx(params.l2, rel=1e-12)
        assert dist("crank_end", "apex") == pytest.approx(params.l2, rel=1e-9)


def test_joint_positions_rejects_unreachable_pose():
    with pytest.raises(ValueError, match="not reachable"):
        joint_positions(A1, math.pi, 0.0, 0.0, 10.0)


# ---------------------------------------------------------------- scalar reference comparison
def _random_poses(n, seed):
    rng = np.random.default_rng(seed)
    psi = rng.uniform(-math.pi, math.pi, n)
    theta = rng.uniform(0.0, math.radians(70), n)
    l_ins = rng.uniform(-10.0, 270.0, n).clip(0.5)  # also beyond the 250 mm limit
    return psi, theta, l_ins


@pytest.mark.parametrize("reading", ["symmetric", "printed"])
@pytest.mark.parametrize("base", [A1, A2], ids=["athena1", "athena2"])
def test_vectorised_matches_scalar_reference(base, reading):
    params = dataclasses.replace(base, slider_reading=reading)
    psi, theta, l_ins = _random_poses(1500, seed=1)
    sol = inverse_kinematics_pose(params, psi, theta, 0.0, l_ins)
    ref = [ref_ik(params, *args) for args in zip(psi, theta, l_ins, strict=True)]
    ref_valid = np.array([r is not None for r in ref])
    # Both sides decide validity from the same limits; a disagreement would need a
    # pose within rounding (~1e-12 mm) of a limit, which random floats do not hit.
    np.testing.assert_array_equal(sol.valid, ref_valid)
    assert 50 < ref_valid.sum() < 1450  # the sample exercises both outcomes
    ref_q = np.array([r for r in ref if r is not None])
    # q3 of ATHENA-2 from brentq (xtol 1e-14 rad); lengths agree to rounding.
    np.testing.assert_allclose(sol.q[sol.valid, :3], ref_q, rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------- limits and complex roots
@pytest.mark.parametrize("params", [A1, A2, HAND1, HAND2])
def test_never_nan_and_valid(params):
    rng = np.random.default_rng(7)
    tip = rng.uniform([-400, -400, -400], [400, 400, 50], (20000, 3))
    sol = inverse_kinematics(params, tip)
    assert np.all(np.isfinite(sol.q[sol.valid]))
    assert (~sol.valid).any()


def test_complex_roots_give_nan_and_invalid():
    # h = R - l4 > l1: links cannot reach (P = (0, 0, 140): R = 360 > l4 + l1 = 350).
    far = inverse_kinematics(HAND1, [[0.0, 0.0, -260.0]])
    assert np.isnan(far.q[0, 0]) and not far.valid[0]
    # R < l4: P inside the l4 circle around the rail (R = 300 < l4 = 350): h < 0.
    near = inverse_kinematics_pose(dataclasses.replace(HAND1, l4=350.0), 0.0, 0.0, 0.0, 200.0)
    assert np.isnan(near.q[0, 0]) and not near.valid[0]
    # ATHENA-2 coupler out of reach: |S A| > 2 l2.
    short = dataclasses.replace(HAND2, l2=100.0)
    sol = inverse_kinematics_pose(short, 0.0, 0.0, 0.0, 200.0)
    assert np.isnan(sol.q[0, 2]) and not sol.valid[0]


def test_limits_each_joint():
    # At the hand pose q = (50, 350, 180): tighten each limit just below its value.
    assert inverse_kinematics_pose(HAND1, 0, 0, 0, 200).valid[0]
    assert not inverse_kinematics_pose(dataclasses.replace(HAND1, l2max=179.9), 0, 0, 0, 200).valid[
        0
    ]
    # q3 = 250 - l2min - l5 = 180 < l2min = 190.
    low = dataclasses.replace(HAND1, l2min=190.0, l5=-120.0)
    assert not inverse_kinematics_pose(low, 0, 0, 0, 200).valid[0]
    # q1 = a - s < 0: P = (0, -60, 200) keeps R = 300, s = 150 but a = 140.
    P = np.array([0.0, -60.0, 200.0])
    d = np.linalg.norm(P)
    tip = -P / d * (HAND1.l - d)
    sol = inverse_kinematics(HAND1, tip[None])
    np.testing.assert_allclose(sol.q[0, :2], [-10.0, 290.0], atol=1e-9)
    assert not sol.valid[0]
    # l_ins < 250 is strict.
    assert not inverse_kinematics(A1, [[0.0, 0.0, -250.0]]).valid[0]
    # ATHENA-2 crank window: q3 = -8.13 deg is outside [-5, 45] deg.
    narrow = dataclasses.replace(HAND2, q3_min=math.radians(-5.0))
    assert not inverse_kinematics_pose(narrow, 0, 0, 0, 200).valid[0]


# ---------------------------------------------------------------- FK round trip
def _valid_grid(params, step=10.0):
    g = np.arange(-300, 301, step)
    X, Y, Z = np.meshgrid(g, g, np.arange(-300, 1, step), indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    return pts[inverse_kinematics(params, pts).valid]


VALID = {"athena1": _valid_grid(A1), "athena2": _valid_grid(A2)}


def _check_fk(params, target, start, phi=0.0):
    """FK of IK(target) from start: converged, the same tip (and pose), phi = q4."""
    target, start = np.atleast_2d(target), np.atleast_2d(start)
    sol = inverse_kinematics(params, target, phi)
    assert sol.valid.all()
    fk = forward_kinematics(params, sol.q, start)
    assert fk.converged.all(), fk.residual[~fk.converged]
    # |f| < 1e-10 mm; near the serial singularities cond(J) ~ 1e5 keeps the tip within 1e-6 mm.
    np.testing.assert_allclose(fk.tip, target, atol=1e-6)
    np.testing.assert_array_equal(fk.phi, sol.q[:, 3])
    psi, theta, l_ins = pose_from_tip(target)
    # psi through the instrument direction: -pi and pi are the same, and psi is
    # undefined at theta = 0 (where the signed zeros of the tip decide atan2).
    np.testing.assert_allclose(
        np.stack([np.sin(fk.theta) * np.cos(fk.psi), np.sin(fk.theta) * np.sin(fk.psi)]),
        np.stack([np.sin(theta) * np.cos(psi), np.sin(theta) * np.sin(psi)]),
        atol=1e-9,
    )
    np.testing.assert_allclose(
        np.stack([fk.theta, fk.l_ins]),
        np.stack([theta, l_ins]),
        atol=1e-6,
    )
    return fk


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    arch=st.sampled_from(["athena1", "athena2"]),
    i=st.integers(0, 10**9),
    j=st.integers(0, 10**9),
    jitter=st.tuples(*[st.floats(-5.0, 5.0)] * 3),
    start_jitter=st.tuples(*[st.floats(-5.0, 5.0)] * 3),
    phi=st.floats(-3.0, 3.0),
)
def test_ik_fk_round_trip(arch, i, j, jitter, start_jitter, phi):
    # Target and start drawn independently over the whole valid workspace: FK must
    # converge for BOTH architectures from any valid start.
    params = A1 if arch == "athena1" else A2
    pts = VALID[arch]
    target = pts[i % len(pts)] + np.array(jitter)
    start = pts[j % len(pts)] + np.array(start_jitter)
    if not valid_tips(params, np.stack([target, start])).all():
        return  # jitter left the workspace: not a valid pair
    _check_fk(params, target, start, phi)


def _extreme_poses(params):
    """Worst-case valid tips of the 10 mm grid: workspace corners and nearest-singular poses."""
    pts = VALID["athena1" if isinstance(params, Athena1Params) else "athena2"]
    q = inverse_kinematics(params, pts).q
    P, _ = top_point(pts, params.l)
    s = 0.5 * (q[:, 1] - q[:, 0])
    picks = [np.argmin(s), np.argmax(s)]  # s -> 0: l1 links stretched (serial singularity)
    for k in range(3):
        picks += [
            np.argmin(pts[:, k]),
            np.argmax(pts[:, k]),
            np.argmin(q[:, k]),
            np.argmax(q[:, k]),
        ]
    if isinstance(params, Athena2Params):
        # |S A| / (2 l2) -> 1: crank and coupler aligned (serial singularity of eq. 8).
        h = np.sqrt(params.l1**2 - s**2)
        R = np.hypot(P[:, 0] - params.l01, P[:, 2] - params.l03)
        A = np.stack([P[:, 0] - params.l01, P[:, 2] - params.l03], axis=1) * (h / R)[:, None]
        SA = np.hypot(A[:, 0] + np.sqrt(params.l3**2 - s**2), A[:, 1])
        picks += [np.argmax(SA), np.argmin(np.abs(q[:, 2]))]
    return pts[np.unique(picks)]


def _near_singular_tips(params, eps):
    """Valid tips within eps of a serial singularity, built from the chain geometry.

    ATHENA-1/2: s = eps (l1 links almost stretched, R = l4 + sqrt(l1^2 - eps^2)),
    swept over the apex angle lambda and Y_P; ATHENA-2 additionally |S A| =
    2 l2 - eps (crank and coupler almost aligned), found by bisection along
    rays from a valid interior tip.
    """
    lam = np.radians(np.linspace(-150, -30, 121))
    y = np.linspace(-200, 200, 41)
    lam, y = (v.ravel() for v in np.meshgrid(lam, y))
    R = params.l4 + np.sqrt(params.l1**2 - eps**2)
    P = np.stack([params.l01 + R * np.cos(lam), y, params.l03 + R * np.sin(lam)], axis=1)
    d = np.linalg.norm(P, axis=1)
    tips = -P * ((params.l - d) / d)[:, None]
    tips = tips[valid_tips(params, tips)]
    if isinstance(params, Athena2Params):
        # Bisection on the coupler reach: tips where the crank IK just becomes complex.
        rng = np.random.default_rng(5)
        centre = tip_from_pose(math.pi, math.radians(30.0), 150.0)
        u = rng.normal(size=(400, 3))
        u /= np.linalg.norm(u, axis=1)[:, None]
        lo, hi = np.zeros(400), np.full(400, 400.0)
        for _ in range(60):  # bisection steps, vectorised over rays
            mid = 0.5 * (lo + hi)
            q = inverse_kinematics(params, centre + mid[:, None] * u).q
            real = np.isfinite(q[:, 2])
            lo, hi = np.where(real, mid, lo), np.where(real, hi, mid)
        edge = centre + (lo - eps)[:, None] * u
        tips = np.concatenate([tips, edge[valid_tips(params, edge)]])
    return tips


@pytest.mark.parametrize("params", [A1, A2], ids=["athena1", "athena2"])
def test_fk_worst_pairs(params):
    # Every ordered pair of extreme poses (corners, joint extremes, nearest-singular).
    ext = _extreme_poses(params)
    a, b = np.meshgrid(np.arange(len(ext)), np.arange(len(ext)))
    _check_fk(params, ext[a.ravel()], ext[b.ravel()])
    # Near the serial singularities (FK is well posed there, the IK is not: at
    # eps = 0 the acceptance check |IK(tip) - q| would amplify 1e-13 mm of tip
    # rounding to ~1e-5 mm): target eps away, start at the far extreme poses.
    for eps in (1e-1, 1e-3):
        near = _near_singular_tips(params, eps)
        assert len(near) > 20
        starts = ext[np.arange(len(near)) % len(ext)]
        _check_fk(params, near, starts)
        _check_fk(params, starts, near)  # and starting from the near-singular pose


def test_fk_crosses_the_athena2_parallel_singularity():
    # With l1 = l3 the roots of eqs. (6)-(8) merge at q3 = 0 (apex on the slider):
    # every joint path between q3 > 0 and q3 < 0 crosses it, which is where the
    # former Newton-from-start failed.  Both signs are in the workspace.
    pts = VALID["athena2"]
    q3 = inverse_kinematics(A2, pts).q[:, 2]
    pos, neg = pts[q3 > 0], pts[q3 < 0]
    assert len(pos) > 100 and len(neg) > 100
    rng = np.random.default_rng(11)
    tp, tn = pos[rng.choice(len(pos), 500)], neg[rng.choice(len(neg), 500)]
    _check_fk(A2, tp, tn)
    _check_fk(A2, tn, tp)


@pytest.mark.parametrize("params", [A1, A2], ids=["athena1", "athena2"])
def test_fk_assembly_modes_unique_in_workspace(params):
    # The other assembly mode never maps back onto q (so FK is unique and the
    # start cannot select a wrong pose); both modes satisfy the constraints.
    pts = VALID["athena1" if isinstance(params, Athena1Params) else "athena2"]
    q = inverse_kinematics(params, pts).q
    modes = (athena1 if isinstance(params, Athena1Params) else athena2).assembly_modes(params, q)
    for k in range(2):
        f = (athena1 if isinstance(params, Athena1Params) else athena2).constraint_residual(
            params, modes[:, k], q
        )
        good = np.isfinite(f).all(axis=1)
        assert np.abs(f[good]).max() < 1e-8
    fk = forward_kinematics(params, q)  # no start needed
    assert fk.converged.all()
    np.testing.assert_allclose(fk.tip, pts, atol=1e-6)
    d = np.linalg.norm(modes - top_point(pts, params.l)[0][:, None], axis=2)
    assert np.all(np.sort(d, axis=1)[:, 0] < 1e-8)  # one mode is the pose itself
    assert not valid_tips(
        params, _tips_from_P(params, modes[np.arange(len(q)), np.argmax(d, 1)])
    ).any()


def _tips_from_P(params, P):
    d = np.linalg.norm(P, axis=1)
    return -P * ((params.l - d) / d)[:, None]


def test_fk_flags_unreachable_joints():
    # Joints no tip produces (ATHENA-1 piston longer than h + cs): converged False, no exception.
    q = inverse_kinematics(A1, VALID["athena1"][:3]).q
    q[:, 2] = 5000.0
    fk = forward_kinematics(A1, q, VALID["athena1"][:3])
    assert not fk.converged.any()


def test_fk_vectorised_many_starts():
    for params, arch in ((A1, "athena1"), (A2, "athena2")):
        pts = VALID[arch]
        rng = np.random.default_rng(3)
        target = pts[rng.choice(len(pts), 2000)]
        _check_fk(params, target, pts[rng.choice(len(pts), 2000)])


# ---------------------------------------------------------------- singularity measure
def test_condition_number_against_scalar_reference():
    # Central differences of the scalar reference, then cond = s_max / s_min.
    psi, theta, l_ins = math.pi, math.radians(20.0), 150.0
    tip = tip_from_pose(psi, theta, l_ins)[0]
    for params, scale in ((A1, 1.0), (A2, A2.l2)):
        J = np.zeros((3, 3))
        for k in range(3):
            e = np.zeros(3)
            e[k] = 1e-3
            qp = ref_ik(params, *(v[0] for v in pose_from_tip((tip + e)[None])))
            qm = ref_ik(params, *(v[0] for v in pose_from_tip((tip - e)[None])))
            J[:, k] = (np.array(qp) - np.array(qm)) / 2e-3
        J[2] *= scale
        sv = np.linalg.svd(J, compute_uv=False)
        assert condition_number(params, tip[None])[0] == pytest.approx(sv[0] / sv[-1], rel=1e-5)


def test_condition_number_grows_at_stretched_links():
    # s -> 0 (links l1 aligned) is a serial singularity: ds/dR = -h/s -> infinity.
    # Deepen the insertion at theta = 0 of the hand geometry towards h = l1 (R = 350).
    tips = tip_from_pose(0.0, 0.0, np.array([200.0, 240.0, 249.0, 249.9]))
    cond = condition_number(HAND1, tips)
    assert np.all(np.diff(cond) > 0) and cond[-1] > 10 * cond[0]
