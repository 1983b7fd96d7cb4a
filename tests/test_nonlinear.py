"""Geometrically nonlinear solids (fem/solve/nonlinear.py), first part of issue 13 item 1.

References that are not the code under test:

- the elastica of the same cantilever (scipy's solve_bvp);
- a tiny load: the linear solution (the nonlinear one differs by O(δ/L) ~ 2e-8 there);
- objectivity: a finite rigid rotation strains nothing, so the internal force vanishes;
- the tangent against central finite differences of the internal force;
- CalculiX ``NLGEOM`` (St. Venant–Kirchhoff for ``*ELASTIC``) on the same TET10 mesh,
  a cantilever under a tip load with PL²/EI = 0.57 (tip rotation ~16°): measured
  3.0e-7 of the largest displacement (ccx prints 7 digits); the issue asks ≤ 1e-4.
"""

from __future__ import annotations

import itertools
import math
import re
import shutil

import numpy as np
import pytest
from helpers import boundary_facets, box_tet4, grid, material, run_ccx, to_tet10

from fem.export.deck import export_model
from fem.model import (
    Connector,
    KinematicCoupling,
    Model,
    NodalLoad,
    Part,
    Support,
    SurfaceLoad,
    Tie,
)
from fem.solve import solvers
from fem.solve.analysis import analyse, build_dofmap
from fem.solve.mkl_pardiso import PardisoSPD
from fem.solve.nonlinear import internal_force_and_tangent, solve_nonlinear

MAT = material()
L = 100.0
CCX = shutil.which("ccx")


def cantilever(P: float) -> Model:
    pts, cells = to_tet10(*box_tet4((10, 2, 2), (L, 10.0, 10.0)))
    root = np.nonzero(pts[:, 0] < 1e-9)[0]
    tip = np.nonzero(pts[:, 0] > L - 1e-9)[0]
    return Model(
        pts,
        (Part("beam", "tet10", cells, MAT),),
        supports=(Support("root", root, (0, 1, 2), (0.0, 0.0, 0.0)),),
        loads=(NodalLoad("P", tip, np.array([0, 0, -P, 0, 0, 0])),),
    )


def test_a_tiny_load_reproduces_the_linear_step():
    model = cantilever(1e-3)
    lin = analyse(model, "superlu").displacement
    nl = solve_nonlinear(model, increments=1)
    assert np.abs(nl.displacement - lin).max() <= 1e-6 * np.abs(lin).max()


def test_a_rigid_rotation_strains_nothing():
    pts, cells = to_tet10(*box_tet4((2, 2, 2), (2.0, 3.0, 4.0), distort=0.2))
    model = Model(pts, (Part("b", "tet10", cells, MAT),))
    dm = build_dofmap(model)
    c, s = np.cos(1.0), np.sin(1.0)  # 57° about an oblique axis: R = Rz Rx
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    u = (pts @ R.T - pts).ravel()
    f, _ = internal_force_and_tangent(model, dm, u)
    f_unit, _ = internal_force_and_tangent(model, dm, 1e-3 * u)  # a strained state's scale
    assert np.abs(f).max() <= 1e-9 * np.abs(f_unit).max()


def test_the_tangent_is_the_derivative_of_the_internal_force():
    pts, cells = to_tet10(*box_tet4((2, 1, 1), (2.0, 1.0, 1.0), distort=0.1))
    model = Model(pts, (Part("b", "tet10", cells, MAT),))
    dm = build_dofmap(model)
    rng = np.random.default_rng(3)
    u = 0.05 * rng.standard_normal(dm.n_dofs)
    d = 1e-6 * rng.standard_normal(dm.n_dofs)
    _, K = internal_force_and_tangent(model, dm, u)
    fp, _ = internal_force_and_tangent(model, dm, u + d)
    fm, _ = internal_force_and_tangent(model, dm, u - d)
    # central differences: error O(|d|²), here ~1e-12 of K d
    assert np.abs((fp - fm) / 2 - K @ d).max() <= 1e-7 * np.abs(K @ d).max()


def elastica_tip(alpha: float) -> tuple[float, float]:
    """Tip (δ_x, δ_z) / L of the inextensible Euler–Bernoulli cantilever under a vertical
    end load with PL²/EI = ``alpha``: EI θ'' = P cos θ, θ(0) = 0, θ'(L) = 0 (scipy's
    solve_bvp on s/L, continued from small loads; independent of the finite elements)."""
    from scipy.integrate import cumulative_trapezoid, solve_bvp

    s = np.linspace(0.0, 1.0, 401)
    y = np.zeros((2, s.size))
    for a in np.linspace(0.0, alpha, 1 + int(np.ceil(alpha / 0.5)))[1:]:
        sol = solve_bvp(
            lambda s, y, a=a: np.vstack([y[1], a * np.cos(y[0])]),
            lambda ya, yb: np.array([ya[0], yb[1]]),
            s,
            y,
            tol=1e-10,
            max_nodes=100_000,
        )
        assert sol.status == 0
        y = sol.sol(s)
    th = y[0]
    x = cumulative_trapezoid(np.cos(th), s, initial=0.0)[-1]
    z = cumulative_trapezoid(np.sin(th), s, initial=0.0)[-1]
    return x - 1.0, z


def test_large_deflection_against_the_elastica():
    """PL²/EI = 0.57: the elastica's tip deflection is 0.965 of the linear beam's and the
    tip moves in by 0.0205 L.  The solid's own linear deflection is 1 % below the beam's
    (shear, the clamped root's Poisson restraint), so the solid is compared through its
    ratio nonlinear / linear (measured 0.9661 against 0.9651) and the shortening (measured
    −0.0202 against −0.0205 L)."""
    P, E, b = 1e4, MAT.E, 10.0
    alpha = P * L**2 / (E * b**4 / 12)
    ex, ez = elastica_tip(alpha)
    nl = solve_nonlinear(cantilever(P), increments=5)
    lin = analyse(cantilever(P), "superlu").displacement
    tip = np.nonzero(nl.model.points[:, 0] > L - 1e-9)[0]
    uz, ux = nl.displacement[tip, 2].mean(), nl.displacement[tip, 0].mean()
    assert uz / lin[tip, 2].mean() == pytest.approx(-ez / (alpha / 3), rel=5e-3)
    assert ux / L == pytest.approx(ex, rel=3e-2)
    assert all(h["iterations"] <= 8 for h in nl.history)  # Newton converges quadratically


@pytest.mark.parametrize(
    "alpha",
    [0.5, pytest.param(2.0, marks=pytest.mark.slow), pytest.param(10.0, marks=pytest.mark.slow)],
)
def test_slender_tet10_cantilever_against_the_elastica(alpha):
    """The issue's range PL²/EI = 0.5 to 10 on TET10 solids: a 1000 × 10 × 10 mm bar
    (100 × 2 × 2 boxes of six tetrahedra, 15,075 DOFs; L/h = 100, so the root strain at
    α = 10 is 2.75 %, inside St. Venant–Kirchhoff's range), 2α increments.  Compared as
    for the short cantilever, through nonlinear/linear (the solid's linear deflection is
    0.17 % below the beam's: shear, the clamped root): measured 6.5e-5, 5.1e-4, 1.1e-3
    from the elastica's ratio, held to 2e-3; the tip's shortening 2.7e-3, 1.9e-3, 8e-4
    from the elastica's, held to 5e-3 (the elastica is inextensible and unsheared)."""
    length, h = 1000.0, 10.0
    pts, cells = to_tet10(*box_tet4((100, 2, 2), (length, h, h)))
    root, tip = np.flatnonzero(pts[:, 0] < 1e-9), np.flatnonzero(pts[:, 0] > length - 1e-9)
    P = alpha * MAT.E * h**4 / 12 / length**2
    model = Model(
        pts,
        (Part("bar", "tet10", cells, MAT),),
        supports=(Support("root", root, (0, 1, 2), (0.0,) * 3),),
        loads=(NodalLoad("P", tip, np.array([0, 0, -P, 0, 0, 0])),),
    )
    nl = solve_nonlinear(model, increments=max(2, int(2 * alpha)))
    lin = analyse(model, "superlu").displacement
    ex, ez = elastica_tip(alpha)
    ratio = nl.displacement[tip, 2].mean() / lin[tip, 2].mean()
    assert ratio == pytest.approx(-ez / (alpha / 3), rel=2e-3)
    assert nl.displacement[tip, 0].mean() / length == pytest.approx(ex, rel=5e-3)


@pytest.mark.skipif(
    CCX is None, reason="CalculiX (ccx) is not on PATH: apt-get install calculix-ccx"
)
def test_against_calculix_nlgeom_on_the_same_mesh(tmp_path):
    model = cantilever(1e4)
    nl = solve_nonlinear(model, increments=5, tol=1e-10)
    got = _ccx_nlgeom(tmp_path, model)
    assert np.abs(got - nl.displacement).max() <= 1e-5 * np.abs(nl.displacement).max()


def _prescribed_tip(w: float) -> Model:
    """The cantilever without load, its tip face pulled down by ``w`` mm (a support's
    prescribed value): a step driven by displacement alone."""
    import dataclasses

    m = cantilever(0.0)
    tip = np.nonzero(m.points[:, 0] > L - 1e-9)[0]
    return dataclasses.replace(
        m, loads=(), supports=(*m.supports, Support("pull", tip, (2,), (-w,)))
    )


def test_a_tiny_prescribed_displacement_reproduces_the_linear_step():
    """No load, a 1e-4 mm prescribed tip displacement: the linear solution to 1e-6 (the
    nonlinear part is O(w/L) = 1e-6 of it; measured 6.3e-7).  The residual is measured
    against the supports' reactions (there is no load), and the first iteration, which
    carries the prescribed values into the body through −Tᵀ K g, leaves a residual of
    1.3e-4; without that term it was 1.6 (the body had not followed its moved face)."""
    model = _prescribed_tip(1e-4)
    lin = analyse(model, "superlu")
    nl = solve_nonlinear(model, increments=1)
    assert np.abs(nl.displacement - lin.displacement).max() <= 1e-6 * np.abs(lin.displacement).max()
    assert nl.history[0]["residuals"][1] <= 1e-2
    assert nl.factorisations == 1


@pytest.mark.skipif(
    CCX is None, reason="CalculiX (ccx) is not on PATH: apt-get install calculix-ccx"
)
def test_prescribed_displacement_against_calculix_nlgeom(tmp_path):
    """The tip pulled 10 mm (0.1 L: the nonlinear step differs from the linear one by
    6.5 %) against ccx NLGEOM on the same mesh, to 1e-5 of the largest displacement as
    the load-driven comparison above."""
    model = _prescribed_tip(10.0)
    nl = solve_nonlinear(model, increments=5, tol=1e-10)
    got = _ccx_nlgeom(tmp_path, model)
    assert np.abs(got - nl.displacement).max() <= 1e-5 * np.abs(nl.displacement).max()


def _ccx_nlgeom(tmp_path, model: Model) -> np.ndarray:
    """``(n_nodes, 3)`` ccx's displacements of ``model`` under NLGEOM in five increments."""
    deck = tmp_path / "c.inp"
    export_model(model, deck, "calculix", heading="nlgeom cantilever")
    text = deck.read_text().replace(
        "*STEP\n*STATIC\n", "*STEP, NLGEOM, INC=100\n*STATIC\n0.2, 1.0, 1e-5, 0.2\n"
    )
    deck.write_text(text)
    run_ccx(CCX, tmp_path, "c")
    last = (tmp_path / "c.dat").read_text().split("displacements")[-1]
    U = {}
    for line in last.splitlines():
        f = line.split()
        if len(f) == 4 and f[0].isdigit():
            U[int(f[0])] = [float(x) for x in f[1:]]
    return np.array([U[i + 1] for i in range(model.points.shape[0])])


def tied_cantilever(P: float, matching: bool) -> Model:
    """The cantilever of :func:`cantilever` in two parts joined by a tie at x = L/2: the
    right half's nodes on the cut (the slaves) follow the left half's face (the master).
    ``matching``: the right half is the same mesh with its own copies of the cut's nodes;
    else it is meshed twice as finely (its face nodes fall inside the left's facets)."""
    left, lc = to_tet10(*box_tet4((5, 2, 2), (L / 2, 10.0, 10.0)))
    n_right = (5, 2, 2) if matching else (10, 4, 4)
    right, rc = to_tet10(*box_tet4(n_right, (L / 2, 10.0, 10.0)))
    right = right + np.array([L / 2, 0.0, 0.0])
    pts = np.vstack([left, right])
    rc = rc + left.shape[0]
    fl = boundary_facets(lc)
    master = fl[np.all(np.isclose(pts[fl, 0], L / 2), axis=1)]
    slave = np.flatnonzero(np.isclose(pts[:, 0], L / 2))
    slave = slave[slave >= left.shape[0]]
    root = np.flatnonzero(pts[:, 0] < 1e-9)
    tip = np.flatnonzero(pts[:, 0] > L - 1e-9)
    return Model(
        pts,
        (Part("left", "tet10", lc, MAT), Part("right", "tet10", rc, MAT)),
        supports=(Support("root", root, (0, 1, 2), (0.0, 0.0, 0.0)),),
        ties=(Tie("cut", slave, master, 1e-6),),
        loads=(NodalLoad("P", tip, np.array([0, 0, -P, 0, 0, 0])),),
    )


def test_a_tied_cut_bends_like_the_uncut_cantilever():
    """Ties in the nonlinear step: projected once in the reference configuration and
    kept linear, u_s = Σ N_a u_a, which at any deformation keeps the slave on the point
    of the master surface it started on.  A cut with matching meshes, tied, is the uncut
    mesh: the same nonlinear solution, under a load that bends it 3.4 % less than the
    linear step, at every node (to 1e-9; measured 8e-16)."""
    whole, tied = cantilever(1e4), tied_cantilever(1e4, matching=True)
    a = solve_nonlinear(whole, increments=5)
    b = solve_nonlinear(tied, increments=5)
    lin = analyse(whole, "superlu").displacement
    tip = whole.points[:, 0] > L - 1e-9
    assert abs(a.displacement[tip, 2].mean() / lin[tip, 2].mean() - 1) > 0.02  # nonlinear
    # each node of the tied model against the uncut mesh's node at the same place
    key = {tuple(np.round(x, 9)): i for i, x in enumerate(whole.points)}
    same = np.array([key[tuple(np.round(x, 9))] for x in tied.points])
    assert (
        np.abs(b.displacement - a.displacement[same]).max() <= 1e-9 * np.abs(a.displacement).max()
    )


@pytest.mark.skipif(
    CCX is None, reason="CalculiX (ccx) is not on PATH: apt-get install calculix-ccx"
)
def test_a_non_matching_tie_against_calculix_nlgeom(tmp_path):
    """The cut's right half meshed twice as finely, tied to the left: against ccx NLGEOM
    on the same mesh, the tie exported as the same *EQUATION rows (which ccx keeps
    linear in the displacements, as we do), to 1e-5 of the largest displacement like
    the other NLGEOM comparisons (measured 3.0e-7)."""
    model = tied_cantilever(1e4, matching=False)
    nl = solve_nonlinear(model, increments=5, tol=1e-10)
    got = _ccx_nlgeom(tmp_path, model)
    assert np.abs(got - nl.displacement).max() <= 1e-5 * np.abs(nl.displacement).max()


def pressed_cantilever(p: float, follows: bool) -> Model:
    """The cantilever of :func:`cantilever` with no tip load and a pressure ``p`` MPa
    pushing down on its top face (z = 10), following the deformed face or dead."""
    import dataclasses

    m = cantilever(0.0)
    fac = boundary_facets(m.parts[0].cells)
    top = fac[np.all(np.isclose(m.points[fac, 2], 10.0), axis=1)]
    inward = np.broadcast_to([0.0, 0.0, -1.0], (len(top), 3)).copy()
    load = SurfaceLoad("p", top, pressure=p, inward=inward, follows=follows)
    return dataclasses.replace(m, loads=(load,))


def test_a_tiny_following_pressure_reproduces_the_linear_step():
    model = pressed_cantilever(1e-5, follows=True)
    lin = analyse(model, "superlu")
    nl = solve_nonlinear(model, increments=1)
    assert np.abs(nl.u - lin.u).max() <= 1e-6 * np.abs(lin.u).max()


@pytest.mark.skipif(
    CCX is None, reason="CalculiX (ccx) is not on PATH: apt-get install calculix-ccx"
)
def test_following_pressure_against_calculix_nlgeom(tmp_path):
    """10 MPa on the top face (tip deflection 7 % of L) in ccx NLGEOM, whose face
    pressure (*DLOAD Pn) acts on the deformed faces: our following pressure matches it to
    1e-5 of the largest displacement (measured 2.0e-6), the dead one does not (measured
    7.2e-3 apart), which is what makes the comparison a test of the following load."""
    following = solve_nonlinear(pressed_cantilever(10.0, True), increments=5, tol=1e-10)
    dead = solve_nonlinear(pressed_cantilever(10.0, False), increments=5, tol=1e-10)
    got = _ccx_nlgeom(tmp_path, pressed_cantilever(10.0, True))
    scale = np.abs(following.displacement).max()
    assert np.abs(got - following.displacement).max() <= 1e-5 * scale
    assert np.abs(got - dead.displacement).max() >= 1e-3 * scale


def pendulum(F: float, k: float, arm: float = 50.0, follows: bool = False) -> Model:
    """A rigid-offset pendulum: a 4 mm TET10 cube and RP 'tip' at its centre, ``arm`` mm
    below RP 'hub' at the origin (−y), all kinematically coupled to the hub; a hinge about
    z with a rotational spring ``k`` N·mm/rad joins the hub to the fixed RP 'base'; a force
    F along +x at the tip, fixed in direction or following the tip's rotation."""
    pts, cells = to_tet10(*box_tet4((2, 2, 2), (4.0, 4.0, 4.0)))
    pts = pts - pts.mean(axis=0) + [0.0, -arm, 0.0]
    n = pts.shape[0]
    return Model(
        np.vstack([pts, [[0.0, 0, 0], [0.0, 0, 0], [0.0, -arm, 0]]]),
        (Part("bob", "tet10", cells, MAT),),
        reference_points={"base": n, "hub": n + 1, "tip": n + 2},
        supports=(Support("ground", np.array([n]), (0, 1, 2, 3, 4, 5), (0.0,) * 6),),
        kinematic_couplings=(KinematicCoupling("arm", n + 1, np.r_[np.arange(n), n + 2]),),
        connectors=(Connector("pivot", "hinge", n, n + 1, np.array([0, 0, 1.0]), None, {"rx": k}),),
        loads=(NodalLoad("F", np.array([n + 2]), np.array([F, 0, 0, 0, 0, 0]), follows),),
    )


def test_rigid_offset_pendulum_against_its_closed_form(monkeypatch):
    """The offset turns with the reference point: equilibrium k θ = F a cos θ for a force
    fixed in direction (closed form, solved by brentq) at F a / k = 2, θ = 59°; the tip
    (a sin θ, −a cos θ) and the base's reaction (−F, and the spring's moment −k θ) to
    1e-8.  A force that follows the tip keeps its lever arm: k θ = F a, θ = 2 rad (115°).
    The coupled cube moves rigidly, so only the constraints and the spring act.  With the
    tangent refreshed every iteration Newton converges quadratically on the fixed force
    (the offset's load stiffness is in the tangent)."""
    from scipy.optimize import brentq

    from fem.solve import nonlinear

    F, k, a = 40.0, 1000.0, 50.0
    theta = brentq(lambda t: k * t - F * a * np.cos(t), 0.0, 1.5)
    model = pendulum(F, k, a)
    nl = solve_nonlinear(model, increments=2)
    dm, rp = nl.dofmap, model.reference_points
    assert nl.u[dm.offset[rp["hub"]] + 5] == pytest.approx(theta, rel=1e-8)
    tip = model.points[rp["tip"]] + nl.displacement[rp["tip"]]
    assert np.abs(tip - [a * np.sin(theta), -a * np.cos(theta), 0.0]).max() <= 1e-8 * a
    o = dm.offset[rp["base"]]
    assert np.abs(nl.reaction[o : o + 6] - [-F, 0, 0, 0, 0, -k * theta]).max() <= 1e-8 * k
    follower = solve_nonlinear(pendulum(F, k, a, follows=True), increments=4)
    assert follower.u[dm.offset[rp["hub"]] + 5] == pytest.approx(F * a / k, rel=1e-8)
    monkeypatch.setattr(nonlinear, "REFACTOR_RATE", 0.0)
    res = solve_nonlinear(model, increments=1).history[0]["residuals"]
    # quadratic: from 1e-2 on each residual is at most ~ the square of the previous one
    tail = [r for r in res if 1e-13 < r < 1e-2]
    assert len(tail) >= 2 and all(b < 10 * a_**2 for a_, b in itertools.pairwise(tail))


def swinging_bar(coupling: str) -> Model:
    """A 4 × 4 × 50 mm TET10 bar hanging from RP 'hub' at the origin (its top face coupled
    to it, kinematically or distributing), the hub on a hinge about z with a 1000 N·mm/rad
    spring to the fixed RP 'base', and 40 N along +x at RP 'tip', kinematically coupled to
    the bottom face: it swings by about 59°."""
    from fem.model import DistributingCoupling

    pts, cells = to_tet10(*box_tet4((2, 10, 2), (4.0, 50.0, 4.0)))
    pts = pts - [2.0, 50.0, 2.0]
    n = pts.shape[0]
    top = np.nonzero(pts[:, 1] > -1e-9)[0]
    bot = np.nonzero(pts[:, 1] < -50 + 1e-9)[0]
    couplings = {"kinematic_couplings": (KinematicCoupling("bot", n + 2, bot),)}
    if coupling == "kinematic":
        couplings["kinematic_couplings"] += (KinematicCoupling("top", n + 1, top),)
    else:
        couplings["distributing_couplings"] = (
            DistributingCoupling("top", n + 1, top, np.ones(top.size)),
        )
    return Model(
        np.vstack([pts, [[0.0, 0, 0], [0.0, 0, 0], [0.0, -50.0, 0]]]),
        (Part("bar", "tet10", cells, MAT),),
        reference_points={"base": n, "hub": n + 1, "tip": n + 2},
        supports=(Support("ground", np.array([n]), (0, 1, 2, 3, 4, 5), (0.0,) * 6),),
        connectors=(
            Connector("pivot", "hinge", n, n + 1, np.array([0, 0, 1.0]), None, {"rx": 1e3}),
        ),
        loads=(NodalLoad("F", np.array([n + 2]), np.array([40.0, 0, 0, 0, 0, 0])),),
        **couplings,
    )


@pytest.mark.parametrize("coupling, limit", [("kinematic", 1e-7), ("distributing", 2e-5)])
def test_the_constrained_tangent_is_the_derivative_of_the_reduced_residual(coupling, limit):
    """At the converged state of a large swing (59°), the reduced tangent Tᵀ K T (solid,
    spring and the kinematic couplings' offset stiffness) against central differences of
    the reduced residual Tᵀ r, each perturbed state moved by the rotation update and put
    back on its couplings, and its constraints linearised again there: what Newton's
    quadratic convergence rests on.  Measured 3e-9 with kinematic couplings (the central
    differences' own error at h = 1e-5); 5e-6 with the distributing coupling, whose
    second-order terms the tangent leaves out (the module says so)."""
    from fem.constraints.elimination import eliminate
    from fem.solve import nonlinear as nlm
    from fem.solve.analysis import load_vector

    model = swinging_bar(coupling)
    nl = solve_nonlinear(model, increments=2)
    dm = nl.dofmap
    assert nl.u[dm.offset[model.reference_points["hub"]] + 5] > 0.9  # a large swing
    kin = nlm._Kinematics(model, dm)
    f_ext = load_vector(model, dm, list(model.loads))

    def reduced(st):  # (Tᵀ r, T, K) at state st, the constraints linearised there
        present, gaps = kin.present_model(st, 1.0)
        el = eliminate(present, dm, gaps)
        f_spr, K_spr = kin.springs(present, gaps)
        f_int, K = internal_force_and_tangent(model, dm, st.u)
        r = f_ext - f_int - f_spr
        K = K + K_spr + kin.offset_stiffness(st, r)
        return el.T.T @ r, el.T, K

    st = nlm._State(nl.u.copy(), 1.0)
    rr, T, K = reduced(st)
    assert np.linalg.norm(rr) <= 1e-8 * 40.0  # converged
    Kr = T.T @ K @ T
    rng = np.random.default_rng(5)
    h = 1e-5
    for _ in range(2):
        v = rng.standard_normal(Kr.shape[0])
        v /= np.linalg.norm(v)
        side = []
        for sign in (1.0, -1.0):
            moved = st.copy()
            kin.update(moved, T @ (sign * h * v))
            kin.restore(moved)
            side.append(reduced(moved)[0])
        fd = -(side[0] - side[1]) / (2 * h)
        assert np.linalg.norm(fd - Kr @ v) <= limit * np.linalg.norm(Kr @ v)


@pytest.mark.parametrize("coupling", ["kinematic", "distributing"])
def test_starting_from_the_linear_solution_skips_the_tangent_at_zero(coupling):
    """The swinging bar (59°, two increments) from its linear solution: the converged state
    is the one reached from zero (the same equations solved to the same tolerance: 1e-7 of
    the largest displacement, the tolerance 1e-8 on the last increment's norm), and the
    first increment starts where the first iteration from zero would have gone — the bar
    carries no load on its own nodes, so the tangent at zero is the linear stiffness — so
    it forms one tangent fewer."""
    model = swinging_bar(coupling)
    lin = analyse(model, "superlu")
    a = solve_nonlinear(model, increments=2)
    b = solve_nonlinear(model, increments=2, start=lin.u)
    assert np.abs(b.displacement - a.displacement).max() <= 1e-7 * np.abs(a.displacement).max()
    assert b.history[0]["start"] == "linear solution"
    first_a, first_b = a.history[0], b.history[0]
    assert first_b["factorisations"] == first_a["factorisations"] - 1
    # one iteration fewer too, but where the distributing coupling's slow tail (its
    # second-order terms are not in the tangent) crosses the refresh thresholds the rounding
    # below can cost it back (measured 7 of 8 kinematic, 13 of 13 distributing)
    assert first_b["iterations"] <= first_a["iterations"]
    # its first residual is the one from zero's second iteration: the same state (both the
    # linear step, the bar turned finitely), up to the rounding of two solves of a system
    # whose soft hinge spring against the stiff bar makes it ill-conditioned: the two first
    # increments agree to 9e-9 of the largest (2e-9 kinematic), the residuals to 1e-3
    # (5e-9), the stiff bar magnifying the difference; the linear state not turned would
    # start at a residual of 6e5, not 1.9
    assert first_b["residuals"][0] == pytest.approx(first_a["residuals"][1], rel=1e-2)
    with pytest.raises(ValueError, match="start"):
        solve_nonlinear(model, start=lin.u[:-1])


@pytest.mark.parametrize("coupling", ["kinematic", "distributing"])
def test_a_linearised_rigid_turn_moves_the_free_body_rigidly(coupling, monkeypatch):
    """The swinging bar, its hub, tip and every bar node given the linearised rigid turn of
    0.2 rad about z, ``ω × X`` (the hub and tip their rotation ω): the update turns the bar
    finitely, kinematically coupled nodes and their references with it, so the solid is not
    strained: its internal force at most 1e-10 of the one the linearised turn leaves without
    the finite turn (a stretch ½ω² = 2 %), and the nodes keep their distances to 1e-12 mm.
    To first order the update is the increment: at ω = 2e-4 it differs from it by at most
    ~ω²·50 mm (measured against that bound with a factor 2 to spare)."""
    from fem.solve import nonlinear as nlm

    model = swinging_bar(coupling)
    dm = build_dofmap(model)
    rp = model.reference_points

    def turned(omega: float, body_turn: bool = True) -> tuple[np.ndarray, np.ndarray]:
        monkeypatch.setattr(nlm, "BODY_TURN", body_turn)
        kin = nlm._Kinematics(model, dm)
        du = np.zeros(dm.n_dofs)
        w = np.array([0.0, 0.0, omega])
        moving = np.setdiff1d(np.arange(dm.n_nodes), [rp["base"]])
        du[dm.offset[moving][:, None] + np.arange(3)] = np.cross(w, model.points[moving])
        for name in ("hub", "tip"):
            du[dm.offset[rp[name]] + 3 : dm.offset[rp[name]] + 6] = w
        st = nlm._State(np.zeros(dm.n_dofs))
        kin.update(st, du)
        kin.restore(st)
        return st.u, du

    u, _ = turned(0.2)
    f = internal_force_and_tangent(model, dm, u, tangent=False)[0]
    f_lin = internal_force_and_tangent(model, dm, turned(0.2, body_turn=False)[0], tangent=False)[0]
    assert np.linalg.norm(f) <= 1e-10 * np.linalg.norm(f_lin)
    bar = np.unique(model.parts[0].cells)
    x = model.points[bar] + u[dm.offset[bar][:, None] + np.arange(3)]
    i, j = bar[:-1] - bar[0], bar[1:] - bar[0]
    d0 = np.linalg.norm(model.points[bar][j] - model.points[bar][i], axis=1)
    assert np.abs(np.linalg.norm(x[j] - x[i], axis=1) - d0).max() <= 1e-12
    small, du = turned(2e-4)
    assert np.abs(small - du).max() <= 2 * (2e-4) ** 2 * 50.0


def test_a_step_that_raises_the_residual_on_a_kept_factor_is_undone():
    """The swinging bar (kinematic couplings, two increments) keeps its factorisation while
    the residual falls tenfold; three times a step on the kept factor raises it instead
    (measured from 6.5e-3 and 4.4e-7 in the first increment, 7.7e-5 in the second).  Each
    such step is undone: the next iteration starts from the state it left (the very same
    residual) with a tangent formed there, and the increments still converge to the step's
    tolerance."""
    nl = solve_nonlinear(swinging_bar("kinematic"), increments=2)
    undone = [(h, k) for h in nl.history for k in h.get("undone", [])]
    assert len(undone) >= 1
    for h, k in undone:
        assert h["residuals"][k - 1] == h["residuals"][k - 2]
    assert nl.history[-1]["residuals"][-1] <= 1e-8


def test_a_prescribed_displacement_from_the_linear_solution():
    """The cantilever's tip face pulled down 20 mm (a step driven by a support's value
    alone): from the linear solution, which holds the prescribed value already, the first
    increment starts with its supports at their level, and the step reaches the state and
    the reactions it reaches from zero (measured 1e-15 and 5e-14; bound 1e-7, the step's
    tolerance with margin) on no more factorisations (measured 2 against 8 in the first
    increment)."""
    model = _prescribed_tip(20.0)
    lin = analyse(model, "superlu")
    a = solve_nonlinear(model, increments=2)
    b = solve_nonlinear(model, increments=2, start=lin.u)
    assert np.abs(b.displacement - a.displacement).max() <= 1e-7 * np.abs(a.displacement).max()
    assert np.abs(b.reaction - a.reaction).max() <= 1e-7 * np.abs(a.reaction).max()
    assert b.factorisations <= a.factorisations


def test_a_constraint_conflict_at_a_diverged_iterate_cuts_the_increment_back(monkeypatch):
    """A diverged iterate can turn a connector's frame onto a motion its ends' other
    constraints hold (seen on the solid ATHENA-2): the elimination there raises a
    ConstraintConflict, which must cut the increment back, not end the run as an input
    error.  Forced here on the second elimination of the swinging bar: the step cuts back
    once and converges to the state it reaches without the fault (1e-7 of the largest
    displacement: both converged to 1e-8 on their last increments); a conflict before any
    step is the model's own and still stops it."""
    from fem.errors import ConstraintConflict
    from fem.solve import nonlinear as nlm

    model = swinging_bar("kinematic")
    ref = solve_nonlinear(model, increments=2)
    real, calls = nlm.eliminate, []

    def faulty(*args, **kwargs):
        calls.append(1)
        if len(calls) in fail_on:
            raise ConstraintConflict("a locked motion already held", None, "")
        return real(*args, **kwargs)

    monkeypatch.setattr(nlm, "eliminate", faulty)
    fail_on = {2}
    nl = solve_nonlinear(model, increments=2)
    assert nl.cutbacks == 1
    assert np.abs(nl.displacement - ref.displacement).max() <= 1e-7 * np.abs(ref.displacement).max()
    fail_on, calls[:] = {1}, []
    with pytest.raises(ConstraintConflict):
        solve_nonlinear(model, increments=2)


def test_a_connector_keeps_its_pivots_while_they_stay_well_conditioned():
    """The connector equations' pivots (fem/constraints/elimination.py): the previous
    choice is kept while its block's smallest singular value is at least KEEP_PIVOTS of
    the one QR's choice has, so that Newton iterations keep their unknowns; a block that
    has become singular gives way to QR's choice."""
    from fem.constraints.elimination import KEEP_PIVOTS, _kept_pivots

    E = np.array([[1.0, 0.0, 0.3, 0.0], [0.0, 1.0, 0.0, 0.5]])
    dofs = np.array([10, 11, 12, 13])
    qr = np.array([0, 1])  # the identity block: the best conditioned
    assert np.array_equal(_kept_pivots(E, qr, dofs, np.array([12, 13])), [2, 3])
    assert np.linalg.svd(E[:, [2, 3]], compute_uv=False)[-1] >= KEEP_PIVOTS  # 0.3 ≥ 0.1
    E2 = E.copy()
    E2[0, 2] = 0.01  # the old block's smallest singular value falls to 0.01 < 0.1
    assert np.array_equal(_kept_pivots(E2, qr, dofs, np.array([12, 13])), qr)
    # pivots no longer among the columns: QR's choice
    assert np.array_equal(_kept_pivots(E, qr, dofs, np.array([12, 99])), qr)


def test_couplings_and_connectors_at_a_tiny_load_reproduce_the_linear_step():
    """The TET10 bar of test_pmg with a kinematic coupling at its tip, a distributing
    coupling on its top face and a hinge with springs between two reference points, loaded
    by forces and a moment: at 1e-4 of its loads the nonlinear step equals the linear one
    (reference: the linear solver) to 1e-6, the issue's limit."""
    import dataclasses

    from test_pmg import constrained_bar

    base = constrained_bar()
    loads = tuple(dataclasses.replace(ld, total=1e-4 * np.asarray(ld.total)) for ld in base.loads)
    model = dataclasses.replace(base, loads=loads)
    lin = analyse(model, "superlu")
    nl = solve_nonlinear(model, increments=1)
    assert np.abs(nl.displacement - lin.displacement).max() <= 1e-6 * np.abs(lin.displacement).max()
    assert np.abs(nl.u - lin.u).max() <= 1e-6 * np.abs(lin.u).max()  # rotations too
    assert nl.factorisations == 1  # nearly linear: the first tangent serves the whole step


@pytest.mark.skipif(
    CCX is None, reason="CalculiX (ccx) is not on PATH: apt-get install calculix-ccx"
)
def test_kinematic_coupling_against_calculix_rigid_body_nlgeom(tmp_path):
    """The cantilever's tip face kinematically coupled to a reference point 20 mm beyond
    it, which carries a 6 kN tip force: the offset turns with the tip (~20°).  CalculiX's
    ``*RIGID BODY`` is its finite-rotation rigid constraint under ``NLGEOM``; on the same
    TET10 mesh the displacements agree to 1e-4 of the largest (the issue's limit)."""
    import dataclasses

    base = dataclasses.replace(cantilever(1.0), loads=())
    tip = np.nonzero(base.points[:, 0] > L - 1e-9)[0]
    n = base.points.shape[0]
    P = 6e3
    model = dataclasses.replace(
        base,
        points=np.vstack([base.points, [[L + 20.0, 5.0, 5.0]]]),
        reference_points={"rp": n},
        kinematic_couplings=(KinematicCoupling("tip", n, tip),),
        loads=(NodalLoad("P", np.array([n]), np.array([0, 0, -P, 0, 0, 0])),),
    )
    nl = solve_nonlinear(model, increments=5, tol=1e-10)
    deck = tmp_path / "c.inp"
    export_model(base, deck, "calculix", heading="nlgeom rigid body")
    ids = "\n".join(", ".join(str(i + 1) for i in tip[j : j + 8]) for j in range(0, tip.size, 8))
    rigid = (
        f"*NODE\n{n + 1}, {L + 20.0}, 5.0, 5.0\n{n + 2}, {L + 20.0}, 5.0, 5.0\n"
        f"*NSET, NSET=RBTIP\n{ids}\n"
        f"*RIGID BODY, NSET=RBTIP, REF NODE={n + 1}, ROT NODE={n + 2}\n"
        f"*NSET, NSET=RPS\n{n + 1}\n"
    )
    text = deck.read_text().replace(
        "*STEP\n*STATIC\n",
        rigid + "*STEP, NLGEOM, INC=100\n*STATIC\n0.2, 1.0, 1e-5, 0.2\n"
        f"*CLOAD\n{n + 1}, 3, {-P}\n*NODE PRINT, NSET=RPS\nU\n",
    )
    deck.write_text(text)
    run_ccx(CCX, tmp_path, "c")
    last = (tmp_path / "c.dat").read_text().split("time")[-2:]
    U = {}
    for block in last:
        for line in block.splitlines():
            f = line.split()
            if len(f) == 4 and f[0].isdigit():
                U[int(f[0])] = [float(x) for x in f[1:]]
    got = np.array([U[i + 1] for i in range(n + 1)])
    scale = np.abs(nl.displacement).max()
    assert np.abs(got - nl.displacement).max() <= 1e-4 * scale
    assert scale > 10.0  # a large motion: the rp drops more than 10 % of the length


def beam_cantilever(P: float, n: int = 20, length: float = 1000.0, d: float = 20.0) -> Model:
    """A slender (L/d = 50) round steel cantilever of ``n`` corotational beams along x,
    clamped at x = 0, a tip force P along −z fixed in direction."""
    from fem.elements.sections import circle

    pts = np.column_stack([np.linspace(0, length, n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    cells = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    part = Part("b", "beam2", cells, MAT, section=circle(d), orientation=np.array([0, 1.0, 0]))
    return Model(
        pts,
        (part,),
        supports=(Support("root", np.array([0]), (0, 1, 2, 3, 4, 5), (0.0,) * 6),),
        loads=(NodalLoad("P", np.array([n]), np.array([0, 0, -P, 0, 0, 0])),),
    )


@pytest.mark.parametrize("alpha", [0.5, 2.0, 10.0])
def test_beam_cantilever_against_the_elastica(alpha):
    """PL²/EI from 0.5 to 10 (the issue's range; at 10 the tip drops 0.81 L and moves in
    0.55 L): 20 corotational beams against the inextensible Euler–Bernoulli elastica
    (solve_bvp).  Measured 2.4e-4 to 7.8e-4 of the tip deflection: the 20 elements'
    discretisation plus the beam's shear and stretch (Timoshenko, ~2.5e-4 at α = 10)."""
    length, d = 1000.0, 20.0
    EI = MAT.E * np.pi * d**4 / 64
    nl = solve_nonlinear(beam_cantilever(alpha * EI / length**2), increments=max(2, int(alpha)))
    ex, ez = elastica_tip(alpha)
    tip = nl.displacement[-1] / length
    assert np.abs(tip[[0, 2]] - [ex, ez]).max() <= 1.5e-3 * abs(ez)
    assert abs(tip[1]) <= 1e-12  # the load's plane is kept


def test_beams_at_a_tiny_load_and_under_a_rigid_rotation():
    """At 1e-6 of a working load the corotational beams give the linear solution (1e-6);
    a finite rigid rotation (positions and nodal rotations turned by 57° about an oblique
    axis) strains nothing: zero internal force to round-off."""
    from fem.elements.corotational import CorotationalBeams

    model = beam_cantilever(1e-3)
    lin = analyse(model, "superlu")
    nl = solve_nonlinear(model, increments=1)
    assert np.abs(nl.u - lin.u).max() <= 1e-6 * np.abs(lin.u).max()
    part = model.parts[0]
    X = model.points[part.cells]
    el = CorotationalBeams(
        X, E=MAT.E, G=MAT.G, **part.section.stiffness_props(), orientation=part.orientation
    )
    axis = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    from scipy.spatial.transform import Rotation

    R = Rotation.from_rotvec(axis).as_matrix()
    U = X @ R.T - X
    th = np.broadcast_to(axis, X.shape).copy()
    f = el.force(U, th)
    # the scale: the nodes turned 1e-4 rad about y without moving (a bent state)
    f_bent = el.force(np.zeros_like(U), np.broadcast_to([0.0, 1e-4, 0.0], X.shape).copy())
    assert np.abs(f).max() <= 1e-8 * np.abs(f_bent).max()


STRIP = dict(L=100.0, b=10.0, t=1.0)
STEEL_NU0 = material(nu=0.0)  # ν = 0: the plate strip bends exactly as a beam of EI = E b t³/12


def shell_strip(P: float = 0.0, M: float = 0.0, n: int = 20, nb: int = 2) -> Model:
    """A 100 × 10 × 1 mm shell strip (n × nb cells of two triangles) along x, clamped at
    x = 0; at x = L a force P along −z or a moment M about −y spread over the tip nodes
    (tributary widths), fixed in direction."""
    L, b, t = STRIP["L"], STRIP["b"], STRIP["t"]
    pts, tris = grid(n, nb, L, b)
    tip = np.flatnonzero(pts[:, 0] == L)
    share = np.where((pts[tip, 1] == 0) | (pts[tip, 1] == b), 0.5, 1.0) / nb
    loads = tuple(
        NodalLoad(f"tip{k}", np.array([node]), np.array([0, 0, -P * w, 0, -M * w, 0]))
        for k, (node, w) in enumerate(zip(tip, share, strict=True))
    )
    root = np.flatnonzero(pts[:, 0] == 0)
    return Model(
        pts,
        (Part("strip", "tri3", tris, STEEL_NU0, thickness=t),),
        supports=(Support("root", root, (0, 1, 2, 3, 4, 5), (0.0,) * 6),),
        loads=loads,
    )


def _strip_tip(nl) -> np.ndarray:
    tip = np.flatnonzero(nl.model.points[:, 0] == STRIP["L"])
    return nl.displacement[tip, :3].mean(axis=0) / STRIP["L"]


def test_shells_at_a_tiny_load_under_a_rigid_rotation_and_at_rest():
    """The corotational triangles: at rest their tangent is the linear shell stiffness
    (measured 2.2e-7, the second-order differences of B inside it; held to 1e-6); under
    a finite rigid motion (a turn of 1.57 rad about a random axis and a shift) they carry
    no force; and at PL²/EI = 1e-6 the nonlinear step gives
    the linear solution to 1e-6 (the issue's limit; the tip's shortening, second order,
    is 2e-7 of its deflection there).  That needs the frame's change formed from the
    motions, not from the present coordinates (``_frame_change``): with the latter, the
    round-off of the frame (1e-16 of the coordinates) times the membrane stiffness E t
    left residuals of 1e-5 of this load, and Newton stalled."""
    from scipy.spatial.transform import Rotation

    from fem.elements.corotational import CorotationalShells
    from fem.elements.shell import shell_stiffness

    rng = np.random.default_rng(5)
    X = np.array([[[0.0, 0, 0], [3, 0.5, 0.2], [1, 2.5, -0.3]]]) * 10
    el = CorotationalShells(X, 0.5, MAT.E, MAT.nu)
    _, K0 = el.force_and_tangent(np.zeros((1, 3, 3)), np.zeros((1, 3, 3)))
    K = shell_stiffness(X, 0.5, MAT.E, MAT.nu)[0]
    assert np.abs(K0[0] - K).max() <= 1e-6 * np.abs(K).max()
    axis = rng.normal(size=3)
    R = Rotation.from_rotvec(axis).as_matrix()
    U = X @ R.T - X + rng.normal(size=3)  # turned and moved
    f = el.force(U, np.broadcast_to(axis, (1, 3, 3)).copy())
    bent = el.force(np.zeros((1, 3, 3)), np.broadcast_to([0.0, 1e-4, 0.0], (1, 3, 3)).copy())
    assert np.abs(f).max() <= 1e-8 * np.abs(bent).max()

    EI = STEEL_NU0.E * STRIP["b"] * STRIP["t"] ** 3 / 12
    model = shell_strip(P=1e-6 * EI / STRIP["L"] ** 2)
    lin = analyse(model, "superlu")
    nl = solve_nonlinear(model, increments=1)
    assert np.abs(nl.u - lin.u).max() <= 1e-6 * np.abs(lin.u).max()


@pytest.mark.parametrize(
    "alpha",
    [pytest.param(0.5, marks=pytest.mark.slow), 2.0, pytest.param(10.0, marks=pytest.mark.slow)],
)
def test_shell_strip_against_the_elastica(alpha):
    """The strip as a cantilever under PL²/EI = alpha (ν = 0, so the plate strip is the
    beam): tip deflection and shortening against the inextensible elastica (solve_bvp).
    Measured: 1.6e-4, 2.8e-4, 5.5e-4 of the deflection at 0.5, 2, 10 — the 20 × 2 cells'
    discretisation (the linear strip is 1.5e-4 above beam theory) — held to 1.5e-3 like
    the beams."""
    EI = STEEL_NU0.E * STRIP["b"] * STRIP["t"] ** 3 / 12
    nl = solve_nonlinear(shell_strip(P=alpha * EI / STRIP["L"] ** 2), increments=max(2, int(alpha)))
    ex, ez = elastica_tip(alpha)
    tip = _strip_tip(nl)
    assert np.abs(tip[[0, 2]] - [ex, ez]).max() <= 1.5e-3 * abs(ez)
    assert abs(tip[1]) <= 1e-6 * abs(ez)  # the load's plane is kept (to the mesh's asymmetry)


def test_shell_strip_rolls_into_a_quarter_circle_under_an_end_moment():
    """M = (π/2) EI/L bends the strip into a quarter circle of radius ρ = EI/M = 2L/π,
    its tip at (ρ − L, ρ) from where it started (the 20 chords of the arc lie a little
    outside it: measured 1.6e-4 L; held to 1e-3 L)."""
    L = STRIP["L"]
    EI = STEEL_NU0.E * STRIP["b"] * STRIP["t"] ** 3 / 12
    nl = solve_nonlinear(shell_strip(M=0.5 * math.pi * EI / L), increments=4)
    rho = 2 * L / math.pi
    assert _strip_tip(nl) == pytest.approx([(rho - L) / L, 0.0, rho / L], abs=1e-3)


def test_nonlinear_step_from_a_case_file(tmp_path, capsys):
    """``step: {nlgeom: true}`` on the verification cantilever at 10 kN (PL²/EI = 0.57):
    the run reports the nonlinear tip displacement beside the linear one, their
    difference against the elastica's (−3.49 %), balance of forces and moments about the
    deformed shape, the VTU with both fields and the report; its log shows each
    iteration as it ends (Abaqus' status file), one line per iteration in the results."""
    from pathlib import Path

    import meshio

    from fem.output import jsonio
    from fem.run import main

    src = Path(__file__).resolve().parents[1] / "cases/verification"
    (tmp_path / "cantilever.geo").write_text((src / "cantilever.geo").read_text())
    text = (src / "cantilever.yaml").read_text().replace("[0, 0, -100]", "[0, 0, -10000]")
    (tmp_path / "c.yaml").write_text(text + "step: {nlgeom: true, increments: 4}\n")
    out = tmp_path / "out"
    assert main([str(tmp_path / "c.yaml"), "--out", str(out), "--set", "mesh.size=5"]) == 0
    res = jsonio.loads_strict((out / "results.json").read_text())
    logged = capsys.readouterr()
    lines = re.findall(r"nlgeom t = [\d.]+, iteration \d+: residual", logged.out + logged.err)
    assert len(lines) == sum(res["nlgeom"]["iterations"]) >= 4
    assert res["step"] == "static, nlgeom" and res["nlgeom"]["increments"] == 4
    alpha = 1e4 * 100.0**2 / (MAT.E * 10.0**4 / 12)
    ex, ez = elastica_tip(alpha)
    # |δ| of the elastica's tip (with its shortening) over the linear beam's
    elastica = 100 * (np.hypot(ex, ez) / (alpha / 3) - 1)
    assert res["nonlinear_difference_percent"] == pytest.approx(elastica, abs=0.5)
    assert res["equilibrium_error"] < 1e-9 and res["nlgeom"]["final_residual"] < 1e-8
    vtu = meshio.read(out / "model.vtu")
    assert {"displacement", "displacement_linear"} <= set(vtu.point_data)
    assert "Nonlinear beside linear" in (out / "report.md").read_text()


def test_nlgeom_on_a_frequency_step_is_a_schema_error(tmp_path, capsys):
    from pathlib import Path

    from fem.run import main

    src = Path(__file__).resolve().parents[1] / "cases/verification"
    (tmp_path / "cantilever.geo").write_text((src / "cantilever.geo").read_text())
    text = (src / "cantilever.yaml").read_text()
    (tmp_path / "c.yaml").write_text(text + "step: {type: frequency, nlgeom: true}\n")
    assert main([str(tmp_path / "c.yaml"), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "nlgeom applies to a static step" in capsys.readouterr().err


@pytest.mark.parametrize("coupling", ["kinematic", "distributing"])
def test_the_staged_reduction_is_the_triple_product(coupling):
    """``reduce_matrix`` forms ``Tᵀ K T`` in the elimination's two stages (couplings, then
    connectors: the hinge's pivots on the hub, whose coupling spreads them over the bar's
    top face): the same matrix as the plain product to 1e-14 of its largest entry, for the
    stiffness and for an unsymmetric matrix on the same pattern (no symmetry assumed)."""
    import scipy.sparse as sp

    from fem.constraints.elimination import eliminate
    from fem.solve.analysis import assemble, reduce_matrix

    model = swinging_bar(coupling)
    dm = build_dofmap(model)
    K, _ = assemble(model, dm)
    el = eliminate(model, dm)
    assert el.T0 is not el.T  # the connector's stage is there
    rng = np.random.default_rng(2)
    U = sp.csr_matrix((rng.standard_normal(K.nnz), K.indices, K.indptr), shape=K.shape)
    for M in (K, U):
        plain = (el.T.T @ M @ el.T).toarray()
        staged = reduce_matrix(M, el).toarray()
        assert np.abs(staged - plain).max() <= 1e-14 * np.abs(plain).max()


def test_fresh_tangents_reuse_the_pardiso_analysis_with_the_same_answer(monkeypatch):
    """The swinging bar (distributing couplings: many tangents) on PARDISO, as a model
    past ``SMALL_SYSTEM`` unknowns is: every tangent after the second is factorised on
    the analysis in hand (the pattern holds; the first, at rest, lacks the entries that
    a turn fills in: measured 18 of 20), and the step ends where it ends with a fresh
    analysis for each (the reference, the phase-12 path), to the step's tolerance 1e-8
    (measured: the same iterations, the same displacements to the last bit)."""
    monkeypatch.setattr(solvers, "SMALL_SYSTEM", 0)
    a = solve_nonlinear(swinging_bar("distributing"), increments=2)
    reused = sum(h.get("analyses_reused", 0) for h in a.history)
    assert a.factorisations >= 3 and reused >= a.factorisations - 2
    monkeypatch.setattr(PardisoSPD, "refactorize", lambda self, upper, drop_below=0.0: False)
    b = solve_nonlinear(swinging_bar("distributing"), increments=2)
    assert not any("analyses_reused" in h for h in b.history)
    scale = np.abs(b.displacement).max()
    assert np.abs(a.displacement - b.displacement).max() <= 1e-8 * scale
