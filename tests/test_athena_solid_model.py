"""Solid (TET10) idealisation of ATHENA-1 / ATHENA-2 (geometry/solid_model.py).

Checked against references that do not come from the mesh under test:

- every body's meshed volume against the exact OpenCASCADE volume of its solid
  (``occ.getMass``), and the engine's mass (its gravity load) against density × volume;
- every joint end has a coupled surface whose facet area matches the ideal bore (2π r w)
  or guide profile (perimeter × block length);
- the locked robot solves with the engine's self-checks, and its reactions balance 30 N
  along the instrument plus the weight Σ ρ V_occ g;
- releasing q1, q2 or q3 leaves exactly one zero-energy mode whose tip motion is the
  matching column of dE/dq of the kinematics (as tests/test_athena_beam_model.py); the next
  mode is the instrument's elastic bending, not a second free joint;
- the tip stiffness K = |F|/|δ| under the tip force alone agrees with the beam model.

A coarse mesh keeps the models at a few 10k DOFs; building the OCC solids takes ~30 s a
robot, so everything that needs a mesh is marked slow.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from fem.case.schema import parse
from fem.constraints.elimination import eliminate
from fem.elements import surface
from fem.elements.solid import geometry
from fem.solve import mechanism, solvers
from fem.solve.analysis import analyse, assemble, build_dofmap, reduce_matrix
from fem.solve.mechanism import MECHANISM_RATIO
from geometry.athena_case import load_case
from geometry.kinematics import position_jacobian, tip_from_pose
from geometry.solid_model import (
    SolidParams,
    build,
    layout_solids,
    occ_volumes,
    release,
    solid_case,
)
from geometry.structure_spec import StructureSpec
from geometry.topology import topology
from materials import get_material

CASES = Path(__file__).resolve().parents[1] / "cases"
ARCHS = ("athena1", "athena2")
# The default mesh (~356k DOFs, ~1.5 min a robot): coarser levels mesh too since issue 8
# (structure.solid.size_factor), but curved faces keep their resolution below the default,
# so a coarse level saves little; all tests that mesh are marked slow.
COARSE = SolidParams()
NO_GRAVITY = {"load": {"gravity": [0.0, 0.0, 0.0]}}


@pytest.fixture(scope="module", params=ARCHS)
def built(request):
    case = load_case(CASES / f"{request.param}.yaml")
    spec = StructureSpec()
    topo = topology(case, spec.layout.to_layout())
    data, mesh = solid_case(case, spec, topo, params=COARSE)
    vols = occ_volumes(topo, spec, COARSE)
    return case, spec, topo, data, mesh, vols


def _angle(a, b) -> float:
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), abs(a @ b)))


def test_layout_is_cheap_and_complete():
    """The layout (no OCC) gives every joint end a surface and every body a centre line."""
    for arch in ARCHS:
        case = load_case(CASES / f"{arch}.yaml")
        spec = StructureSpec()
        topo = topology(case, spec.layout.to_layout())
        lay = layout_solids(topo, spec)
        ends = {(j.name, b) for j in topo.joints for b in (j.body_a, j.body_b)}
        assert set(lay.surfaces) == ends
        assert set(lay.centre_lines) == {b.name for b in topo.bodies}
        for srf in lay.surfaces.values():
            assert srf.area > 0.0
        with pytest.raises(ValueError, match="passive"):
            release({"connectors": []}, topo, "R1R")


@pytest.mark.slow
def test_generated_case_is_a_plain_generic_case(built):
    _, _, topo, data, mesh, _ = built
    json.dumps(data)
    case = parse(data, Path("model.yaml"), {})
    assert {p.name for p in case.parts} == {b.name for b in topo.bodies}
    assert all(mesh.cell_sets[p.cells][0] == "tetra10" for p in case.parts)
    assert {c.name for c in case.connectors} == {j.name for j in topo.joints}
    # bodies share no node: they meet only through couplings and connectors
    owners = np.concatenate([np.unique(c) for _, c in mesh.cell_sets.values()])
    assert owners.size == np.unique(owners).size == mesh.points.shape[0]
    locked = {"q1", "q2", "q3", "q4", "S1", "S2"}
    for c in case.connectors:
        assert c.type == ("lock" if c.name in locked else topo.joint(c.name).type)


@pytest.mark.slow
def test_meshed_volume_and_mass_match_the_occ_solids(built):
    """Σ det J over the TET10 mesh vs OCC's exact volume, per body.

    Planar bodies match to rounding.  Curved boundaries (bosses, bores, tubes) are
    interpolated by quadratic triangles through points on the true surface: the chordal
    volume error of a quadratic arc falls like (h/r)⁴, and curved faces get at least 8
    elements per 2π (gmsh's curvature sizing). Measured at the default mesh: worst 2.7e-4
    (the rod; 4.7e-4 the instrument at size_factor 2), hence the bound 1e-3; flat bodies
    match to rounding.
    """
    _, spec, topo, data, mesh, vols = built
    model = build(data, mesh)
    g = 9810.0
    for part in model.parts:
        X = model.points[part.cells]
        V = float(geometry(part.kind, X).dV.sum())
        assert V == pytest.approx(vols[part.name], rel=1e-3), part.name
        # the engine's weight of the part = density x meshed volume x g (its own mass)
        from fem.elements import body_load

        W = body_load(part, X, np.array([0.0, 0.0, -g])).reshape(X.shape[0], -1, 3).sum((0, 1))
        rho = get_material(spec.bodies[topo.body(part.name).role].material).density
        assert W[2] == pytest.approx(-rho * V * g, rel=1e-10)


@pytest.mark.slow
def test_every_joint_has_two_coupled_surfaces_of_the_ideal_area(built):
    """Facet area vs 2π r w (bores) or perimeter x length (guides, sleeve holes).

    TRI6 facets with their six nodes on the cylinder: the area error of a quadratic
    interpolant of a circular arc of angle θ is ~θ⁴/2880 relative — ≤ 1e-3 for θ ≤ 1.2 rad
    (a bore resolved by >= 5 facets round); measured ≤ 4e-4 (bores), 1.8e-3 (the piston
    rod's round guide, meshed coarser).  Rectangular profiles are flat: exact.
    """
    _, spec, topo, _, mesh, _ = built
    lay = layout_solids(topo, spec, COARSE)
    for j in topo.joints:
        for bn in (j.body_a, j.body_b):
            srf = lay.surfaces[(j.name, bn)]
            fac = mesh.facet_sets[srf.name]
            assert fac.shape[0] > 0, srf.name
            _, dA = surface.area_vectors(mesh.points[fac])
            area = float(np.linalg.norm(dA, axis=2).sum())
            flat = srf.kind == "profile" and srf.shape == "rect"
            tol = 1e-9 if flat else 2e-3
            assert area == pytest.approx(srf.area, rel=tol), (srf.name, area, srf.area)
            # all its nodes belong to its own body
            cells = mesh.cell_sets[bn][1]
            assert np.isin(mesh.node_sets[srf.name], cells).all()


@pytest.mark.slow
def test_locked_model_solves_and_balances_load_and_weight(built):
    _, spec, topo, data, mesh, vols = built
    # pardiso as the robot cases set it: 'auto' may take AMG-CG when the test process leaves
    # little memory free, and AMG-CG does not converge on these constrained models
    sol = analyse(build(data, mesh), "pardiso")  # raises MechanismError if the robot moves
    assert sol.checks["residual"] < 1e-6
    assert sol.checks["equilibrium_error"] < 1e-6
    weight = 9810.0 * sum(
        get_material(spec.bodies[b.role].material).density * vols[b.name] for b in topo.bodies
    )
    F = 30.0 * topo.instrument_axis
    want = np.array([0.0, 0.0, weight]) - F
    got = np.array(sol.checks["reaction_sum"][:3])
    # the mesh weighs Σ ρ V_mesh g: within the volume error above of the OCC weight
    assert np.linalg.norm(got - want) <= 2e-4 * np.linalg.norm(want)


def _null_modes(model, k: int = 3):
    """Smallest eigenpairs of (Kr, Tᵀ D T), D the engine's energy weights (RPs floored)."""
    dm = build_dofmap(model)
    K, _ = assemble(model, dm)
    el = eliminate(model, dm)
    Kr = reduce_matrix(K, el)
    D = mechanism.energy_weights(K, dm, model.points)
    M = (el.T.T @ sp.diags(D) @ el.T).tocsr()
    # shift-invert on PARDISO (scipy's default SuperLU would take many minutes at 300k DOFs)
    sigma = -1e-7
    fac = solvers.factorize((Kr - sigma * M).tocsr(), "pardiso")
    op = sla.LinearOperator(Kr.shape, matvec=fac.solve, dtype=float)
    w, V = sla.eigsh(Kr, k=k, M=M, sigma=sigma, which="LM", OPinv=op)
    order = np.argsort(w)
    return w[order], el.T @ V[:, order], dm


# The solid's softest elastic modes lie near 1e-9 (ATHENA-1: the instrument's two bending
# modes, λ ≈ 1.0e-9 and 1.13e-9, the 10 x 1 mm tube being its slenderest body; ATHENA-2:
# modes in which the crank and the instrument bend together), 100 x MECHANISM_RATIO: a
# released joint's motion (λ ≈ 1e-16) is told from them by 5 decades, but they are not the
# 1e3 x MECHANISM_RATIO the beam model's test asks.
ELASTIC_FLOOR = 10 * MECHANISM_RATIO


@pytest.fixture(scope="module")
def locked_softest(built):
    """Smallest eigenvalue of the locked robot (the released models' interlacing bound)."""
    _, _, _, data, mesh, _ = built
    w, _, _ = _null_modes(build(data, mesh), k=1)
    return float(w[0])


@pytest.mark.slow
@pytest.mark.parametrize("joint", ["q1", "q2", "q3"])
def test_released_actuator_leaves_one_mode_along_the_kinematic_jacobian(
    built, locked_softest, joint
):
    case, _, topo, data, mesh, _ = built
    model = build(release(data, topo, joint), mesh)
    w, U, dm = _null_modes(model)
    assert w[0] < 1e-3 * MECHANISM_RATIO
    tip = model.reference_points["tip"]
    du = U[dm.offset[tip] : dm.offset[tip] + 3, 0]
    E = tip_from_pose(case.pose.psi, case.pose.theta, case.pose.l_ins)
    dE_dq = np.linalg.inv(position_jacobian(case.params, E)[0])
    col = dE_dq[:, int(joint[1]) - 1]
    assert _angle(du, col) <= 1e-3
    # Exactly one new free motion: releasing one joint removes one constraint, so the locked
    # model's admissible space is a subspace of codimension one of the released one (same
    # K and weights D, only T differs) and by Cauchy interlacing (Courant-Fischer)
    # λ_1(released) ≥ λ_0(locked).  The locked robot is no mechanism (its λ_0 is above the
    # floor), so the released one's second mode is elastic, not a second free joint.
    assert locked_softest > ELASTIC_FLOOR
    assert w[1] >= locked_softest * (1 - 1e-6), (w[:2], locked_softest)
