"""p-multigrid preconditioned CG (fem/solve/pmg.py) against the direct factorisation.

References that do not come from the code under test:

- the coarse space: a linear displacement field u = a + B X is reproduced exactly by the
  TET10 shape functions, so interpolating its corner values must give its mid-edge values
  (round-off); the coarse unknowns are counted from the mesh's own edges;
- the answers: PARDISO's double factorisation on the same reduced system (backward error
  of a few ε), to 1e-8 relative, the issue's bound for any non-direct path (CG stops at a
  relative residual of 1e-10; cond ≈ 1e6 for these blocks, so 1e-8 has a margin).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from helpers import box_tet4, material, to_tet10

from fem.constraints.elimination import eliminate
from fem.model import (
    Connector,
    DistributingCoupling,
    KinematicCoupling,
    Model,
    NodalLoad,
    Part,
    Support,
)
from fem.solve import pmg, solvers
from fem.solve.analysis import analyse, build_dofmap

MAT = material()
L = 20.0


def bar() -> tuple[np.ndarray, np.ndarray]:
    """A 20 × 2 × 2 mm TET10 bar, 10 × 2 × 2 cells (x from 0 to 20)."""
    return to_tet10(*box_tet4((10, 2, 2), (L, 2.0, 2.0), distort=0.2, seed=3))


def constrained_bar() -> Model:
    """Root clamped; the tip face kinematically coupled to RP 'tip' 5 mm beyond it, which
    a hinge with springs on every component (a stiff joint, no mechanism) joins to RP 'b'
    loaded by a force and a moment; the top face distributed onto RP 'top', loaded too."""
    pts, cells = bar()
    x = pts[:, 0]
    root = np.nonzero(x < 1e-9)[0]
    tipf = np.nonzero(x > L - 1e-9)[0]
    top = np.nonzero(pts[:, 2] > 2.0 - 1e-9)[0]
    top = top[(pts[top, 0] > 5.0) & (pts[top, 0] < 15.0)]
    rps = np.array([[L + 5.0, 1.0, 1.0], [L + 5.0, 1.0, 1.0], [10.0, 1.0, 4.0]])
    n = pts.shape[0]
    springs = {"ux": 1e5, "uy": 1e5, "uz": 1e5, "rx": 2e4, "ry": 1e6, "rz": 1e6}
    return Model(
        np.vstack([pts, rps]),
        (Part("bar", "tet10", cells, MAT),),
        reference_points={"tip": n, "b": n + 1, "top": n + 2},
        supports=(Support("root", root, (0, 1, 2), (0.0, 0.0, 0.0)),),
        kinematic_couplings=(KinematicCoupling("tipK", n, tipf),),
        distributing_couplings=(DistributingCoupling("topD", n + 2, top, np.ones(top.size)),),
        connectors=(Connector("J", "hinge", n, n + 1, np.array([1.0, 0, 0]), None, springs),),
        loads=(
            NodalLoad("P", np.array([n + 1]), np.array([3.0, -20.0, 10.0, 50.0, 0.0, 0.0])),
            NodalLoad("Q", np.array([n + 2]), np.array([0.0, 0.0, -15.0, 0.0, 0.0, 0.0])),
        ),
    )


def test_coarse_space_reproduces_linear_fields_exactly():
    pts, cells = bar()
    model = Model(pts, (Part("bar", "tet10", cells, MAT),))
    dm = build_dofmap(model)
    el = eliminate(model, dm)  # nothing constrained: reduced = all DOFs
    P = pmg.prolongation(model.parts, dm, el)
    corners = np.unique(cells[:, :4])
    assert P.shape == (3 * pts.shape[0], 3 * corners.size)
    rng = np.random.default_rng(1)
    a, B = rng.standard_normal(3), rng.standard_normal((3, 3))
    u = (a + pts @ B.T).ravel()  # node-major ux uy uz
    coarse = np.zeros(pts.shape[0], bool)
    coarse[corners] = True
    uc = u.reshape(-1, 3)[coarse].ravel()  # coarse columns follow the reduced order
    assert np.abs(P @ uc - u).max() < 1e-12 * np.abs(u).max()


def test_backward_sweep_on_the_reversed_matrix_is_pyamgs_backward_sweep():
    """The cycle's backward Gauss–Seidel runs as a forward sweep on J K J; the reference is
    pyamg's own backward sweep on K (same arithmetic up to the order of each row's sum)."""
    from pyamg.relaxation.relaxation import gauss_seidel

    rng = np.random.default_rng(3)
    n = 300
    A = sp.random(n, n, density=0.03, random_state=rng, format="csr")
    K = (A @ A.T + sp.eye(n) * 2.0).tocsr()  # SPD, an irregular pattern
    K.sort_indices()
    b, x0 = rng.standard_normal(n), rng.standard_normal(n)
    ref = x0.copy()
    gauss_seidel(K, ref, b, iterations=2, sweep="backward")
    R = pmg.reversed_order(K)
    assert R.has_sorted_indices
    xr = x0[::-1].copy()
    gauss_seidel(R, xr, b[::-1].copy(), iterations=2, sweep="forward")
    assert np.abs(xr[::-1] - ref).max() < 1e-13 * np.abs(ref).max()
    # and not trivially: the forward sweep on K itself is a different operator
    fwd = x0.copy()
    gauss_seidel(K, fwd, b, iterations=2, sweep="forward")
    assert np.abs(fwd - ref).max() > 1e-3 * np.abs(ref).max()


def test_midside_next_to_a_coupled_node_stays_coarse():
    """An edge from a kinematically coupled corner (a dependent DOF) to a free corner keeps
    its mid-edge node as a coarse unknown; counted here from the mesh's edges."""
    model = constrained_bar()
    dm = build_dofmap(model)
    el = eliminate(model, dm)
    P = pmg.prolongation(model.parts, dm, el)
    cells = model.parts[0].cells
    coupled = np.zeros(model.points.shape[0], bool)
    coupled[model.kinematic_couplings[0].nodes] = True
    rows = np.column_stack(
        [cells[:, 4:].ravel(), cells[:, pmg.EDGES[:, 0]].ravel(), cells[:, pmg.EDGES[:, 1]].ravel()]
    )
    mid, a, b = rows[np.unique(rows[:, 0], return_index=True)[1]].T  # each mid-edge node once
    kept = ~coupled[mid] & (coupled[a] | coupled[b])  # retained mid-edge, a dependent end
    fixed = np.zeros_like(coupled)
    fixed[model.supports[0].nodes] = True
    # interpolated: mid-edge nodes that are unknowns (neither coupled nor clamped) with no
    # coupled end and at least one free end; one clamped end is fine (zero in the correction)
    interpolated = ~coupled[mid] & ~fixed[mid] & ~coupled[a] & ~coupled[b] & ~(fixed[a] & fixed[b])
    assert P.shape[1] == el.T.shape[1] - 3 * interpolated.sum()
    rows = np.diff(P.indptr)
    assert np.count_nonzero(rows == 0) == 0  # every unknown reaches the coarse space
    assert kept.any()


@pytest.mark.parametrize("which", ["clamped", "constrained"])
def test_pmg_matches_the_direct_solution(which):
    if which == "clamped":
        pts, cells = bar()
        root = np.nonzero(pts[:, 0] < 1e-9)[0]
        tip = np.nonzero(pts[:, 0] > L - 1e-9)[0]
        model = Model(
            pts,
            (Part("bar", "tet10", cells, MAT),),
            supports=(Support("root", root, (0, 1, 2), (0.0, 0.0, 0.0)),),
            loads=(NodalLoad("P", tip, np.array([0, 0, -100.0, 0, 0, 0])),),
        )
    else:
        model = constrained_bar()
    ref = analyse(model, solver="pardiso")
    sol = analyse(model, solver="pmg")
    assert sol.solver["method"] == "pmg" and "fallback" not in sol.solver
    scale = np.abs(ref.displacement).max()
    assert np.abs(sol.displacement - ref.displacement).max() < 1e-8 * scale
    # mesh-independent convergence is the point: a few tens of steps, not hundreds
    assert max(sol.solver["cg_iterations"]) < 60
    assert sol.checks["residual"] < 1e-8


def test_amg_coarsens_to_the_tet4_space_then_aggregates():
    """``solver: amg`` on a TET10 model: the p-coarsening, then smoothed aggregation on the
    TET4 operator (more than one level here: 2,700 coarse unknowns against pyamg's 500),
    one V-cycle as the coarse solve.  Reference: PARDISO on the same reduced system, to
    the 1e-8 of any non-direct path; the coarse rows of the rigid modes are exact (rigid
    motions are linear: P reproduces them to round-off away from the support)."""
    from fem.solve.analysis import reduced_rigid_modes

    pts, cells = to_tet10(*box_tet4((40, 4, 4), (80.0, 4.0, 4.0), distort=0.2, seed=5))
    root = np.nonzero(pts[:, 0] < 1e-9)[0]
    tip = np.nonzero(pts[:, 0] > 80.0 - 1e-9)[0]
    model = Model(
        pts,
        (Part("bar", "tet10", cells, MAT),),
        supports=(Support("root", root, (0, 1, 2), (0.0, 0.0, 0.0)),),
        loads=(NodalLoad("P", tip, np.array([0, 2.0, -100.0, 0, 0, 0])),),
    )
    dm = build_dofmap(model)
    el = eliminate(model, dm)
    P = pmg.prolongation(model.parts, dm, el)
    B = reduced_rigid_modes(dm, el, model.points)
    # every row but a mid-edge DOF next to the support (whose fixed end P drops: a rigid
    # motion does not satisfy the support)
    whole = np.isclose(np.asarray(P.sum(axis=1)).ravel(), 1.0)
    assert whole.mean() > 0.95
    assert np.abs((P @ pmg.coarse_rows(P, B) - B)[whole]).max() < 1e-12 * np.abs(B).max()
    ref = analyse(model, solver="pardiso")
    sol = analyse(model, solver="amg")
    assert sol.solver["amg_hierarchy"].startswith("p-multigrid")
    assert sol.solver["amg_levels"] >= 2
    scale = np.abs(ref.displacement).max()
    assert np.abs(sol.displacement - ref.displacement).max() < 1e-8 * scale
    # a V-cycle for the exact coarse solve costs a few steps, not a different rate: pmg
    # takes ~26 at every size (module docstring); 60 is the bound its own test uses
    assert max(sol.solver["cg_iterations"]) < 60


@pytest.mark.parametrize(
    "setting, why",
    [
        (("PMG_MAXITER", 2), "did not converge in 17 iterations"),  # 15 in the trial
        (("PMG_TRIAL_RESIDUAL", 1e-30), "after 15 CG iterations"),  # the trial's verdict
    ],
)
def test_pmg_falls_back_to_direct_when_cg_converges_slowly(monkeypatch, setting, why):
    model = constrained_bar()
    ref = analyse(model, solver="pardiso").displacement
    monkeypatch.setattr(solvers, *setting)
    sol = analyse(model, solver="pmg")
    assert sol.solver["method"] == "pardiso"
    assert why in sol.solver["fallback"] and "solved with pardiso" in sol.solver["fallback"]
    assert np.abs(sol.displacement - ref).max() < 1e-10 * np.abs(ref).max()


def test_auto_takes_pmg_for_a_large_tet10_model_only(monkeypatch):
    monkeypatch.setattr(solvers, "SMALL_SYSTEM", 10)
    model = constrained_bar()
    monkeypatch.setattr(solvers, "PMG_MIN_UNKNOWNS", 10**9)
    assert analyse(model, solver="auto").solver["method"] == "pardiso"
    monkeypatch.setattr(solvers, "PMG_MIN_UNKNOWNS", 10)
    assert analyse(model, solver="auto").solver["method"] == "pmg"
    pts, cells = box_tet4((10, 2, 2), (L, 2.0, 2.0))  # TET4: no coarse space
    root = np.nonzero(pts[:, 0] < 1e-9)[0]
    tet4 = Model(
        pts,
        (Part("bar", "tet4", cells, MAT),),
        supports=(Support("root", root, (0, 1, 2), (0.0, 0.0, 0.0)),),
        loads=(NodalLoad("P", np.array([pts.shape[0] - 1]), np.array([0, 0, -1.0, 0, 0, 0])),),
    )
    assert analyse(tet4, solver="auto").solver["method"] == "pardiso"


@pytest.mark.parametrize("what", ["free hinge", "floating part", "soft mount"])
def test_pmg_names_a_mechanism_as_the_direct_solver_does(what, monkeypatch):
    """A joint left free in rx; a second bar touching nothing; that bar held by a 1e-3
    N/mm spring mount (λ_min ≈ 1.3e-14 of the pencil, below MECHANISM_RATIO): each is found
    as the direct path finds it, with the same message — the free hinge by the
    structural check, the floating bar by the coarse factorisation's zero pivot, the
    soft mount by the probe, which on this path runs in the coarse space (rigid motions
    live there) with no CG solve.  AMG-CG, on the same coarse space, gives the same
    message."""
    from fem.errors import MechanismError

    base = constrained_bar()
    j = base.connectors[0]
    springs = dict(j.stiffness)
    points, parts = base.points, base.parts
    if what == "free hinge":
        del springs["rx"]
    else:
        pts, cells = bar()
        pts = pts + np.array([0.0, 10.0, 0.0])  # beside the first, not touching it
        n0 = points.shape[0]
        points = np.vstack([points, pts])
        parts = (*parts, Part("loose", "tet10", cells + n0, MAT))
    rps, supports, kcs = dict(base.reference_points), base.supports, base.kinematic_couplings
    connectors = (Connector(j.name, j.type, j.a, j.b, j.axis, None, springs),)
    if what == "soft mount":
        g, ground = points.shape[0], points.shape[0] + 1
        points = np.vstack([points, [[-5.0, 11.0, 1.0], [-5.0, 11.0, 1.0]]])
        rps |= {"mount": g, "ground": ground}
        end = n0 + np.nonzero(pts[:, 0] < 1e-9)[0]
        kcs = (*kcs, KinematicCoupling("mountK", g, end))
        supports = (
            *supports,
            Support("ground", np.array([ground]), (0, 1, 2, 3, 4, 5), (0.0,) * 6),
        )
        soft = dict.fromkeys(("ux", "uy", "uz", "rx", "ry", "rz"), 1e-3)
        connectors = (
            *connectors,
            Connector("M", "lock", ground, g, np.array([1.0, 0, 0]), None, soft),
        )
    model = Model(
        points,
        parts,
        reference_points=rps,
        supports=supports,
        kinematic_couplings=kcs,
        distributing_couplings=base.distributing_couplings,
        connectors=connectors,
        loads=base.loads,
    )
    from fem.solve import analysis

    probed = []
    real = analysis._lambda_min
    monkeypatch.setattr(analysis, "_lambda_min", lambda *a: probed.append(real(*a)) or probed[-1])
    messages = []
    for solver in ("pardiso", "pmg"):
        with pytest.raises(MechanismError) as exc:
            analyse(model, solver=solver)
        messages.append(str(exc.value))
    assert ("rx" if what == "free hinge" else "'loose'") in messages[1]
    if what == "soft mount":
        assert "'M'" in messages[1]  # through the mount
        # the coarse-space probe estimates λ_min as the direct probe does (measured 0.4 %)
        assert len(probed) == 2 and probed[1] == pytest.approx(probed[0], rel=0.05)
    assert messages[0] == messages[1]
    # AMG-CG on the same coarse space (its probe is solved by CG instead) names it too
    with pytest.raises(MechanismError) as exc:
        analyse(model, solver="amg")
    assert str(exc.value) == messages[0]


def test_optional_unit_loads_are_dropped_on_pmg_and_kept_after_a_fallback(monkeypatch):
    """Optional unit loads (the tip stiffness) cost a CG solve each on pmg, so they are
    dropped; when pmg falls back to a direct factor, they are solved after all, and equal
    the direct path's flexibility columns."""
    import scipy.sparse as sp

    model = constrained_bar()
    dm = build_dofmap(model)
    b = model.reference_points["b"]
    dofs = dm.offset[b] + np.arange(6)
    E = sp.csr_matrix((np.ones(6), (dofs, np.arange(6))), shape=(dm.n_dofs, 6))
    ref = analyse(model, solver="pardiso", unit_loads=E, unit_loads_optional=True)
    assert ref.unit_responses is not None
    sol = analyse(model, solver="pmg", unit_loads=E, unit_loads_optional=True)
    assert sol.solver["method"] == "pmg" and sol.unit_responses is None
    monkeypatch.setattr(solvers, "PMG_TRIAL_RESIDUAL", 1e-30)
    fell = analyse(model, solver="pmg", unit_loads=E, unit_loads_optional=True)
    assert fell.solver["method"] == "pardiso"
    scale = np.abs(ref.unit_responses).max()
    assert np.abs(fell.unit_responses - ref.unit_responses).max() < 1e-10 * scale


def test_amg_near_null_space_is_the_reduced_rigid_motion():
    """A rigid motion satisfies every coupling and connector equation, so its reduced
    coordinates reproduce it exactly through T on every DOF the root support does not hold
    (reference: the six rigid motions built on the full mesh, round-off 1e-12).  Tᵀ B,
    the former near-null space, does not: at the tip's reference point it is the sum over
    the coupled face."""
    from fem.solve.analysis import reduced_rigid_modes, rigid_body_modes

    model = constrained_bar()
    dm = build_dofmap(model)
    el = eliminate(model, dm)
    B = rigid_body_modes(dm, model.points)
    free = np.ones(dm.n_dofs, bool)
    free[el.slaves[el.owner == el.names.index("root")]] = False
    scale = np.abs(B).max()
    Br = reduced_rigid_modes(dm, el, model.points)
    assert np.abs((el.T @ Br - B)[free]).max() < 1e-12 * scale
    assert np.abs((el.T @ (el.T.T @ B) - B)[free]).max() > 0.1 * scale
    # and AMG-CG with it solves the constrained bar to the direct answer
    ref = analyse(model, solver="pardiso")
    sol = analyse(model, solver="amg")
    assert np.abs(sol.displacement - ref.displacement).max() < 1e-7 * np.abs(ref.displacement).max()
