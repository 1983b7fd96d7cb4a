"""Mechanism detection does not depend on how far a reference point sits from its surface.

The link of ``cases/verification/link_rp`` (TET10, 100 x 10 x 10 mm, meshed at 5 mm) has its
end face kinematically coupled to a reference point (RP) moved along an oblique direction by
offsets of 0 to 1e4 model sizes (100 mm).  The RP's rotational stiffness grows with the
lever arm², which made the old probe (λ_min over the largest diagonal) report a fully fixed
link as a mechanism from about one model size on.

Independent references:

* statics: a force F at the RP is the force F plus the moment r × F at the face centre, so
  the rigid motion of the coupled face (fitted here to its nodes) must equal that of a model
  with the RP on the face carrying both; the root reactions must sum to −F;
* the physical smallest eigenvalue of the pencil (Kr, Tᵀ D T), which does not depend on
  where the RP is, computed once by ARPACK shift-invert on the RP-on-the-face model;
* kinematics: how many rigid motions a support or a coupling leaves free.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.constraints.elimination import eliminate
from fem.errors import MechanismError
from fem.mesh.files import load_mesh
from fem.model import KinematicCoupling, Model, NodalLoad, Part, Support
from fem.run import main
from fem.solve import analysis, mechanism, solvers
from fem.solve.analysis import analyse
from materials import get_material

CASES = Path(__file__).resolve().parents[1] / "cases" / "verification"
SIZE = 100.0  # model size: link length, mm
H = 5.0  # mesh size, mm
CENTRE = np.array([100.0, 5.0, 5.0])  # centre of the coupled end face x = 100
DIRECTION = np.array([1.0, 0.3, -0.5]) / np.linalg.norm([1.0, 0.3, -0.5])
FORCE = np.array([300.0, 40.0, -100.0])  # N, axial, lateral and vertical: r × F has 3 parts
MAT = get_material("steel-s355")


@pytest.fixture(scope="module")
def mesh():
    return load_mesh(CASES / "link_rp.geo", order=2, size=H)


def link(mesh, rp, total, root=(0, 1, 2), nodes=None, comps=(0, 1, 2, 3, 4, 5)) -> Model:
    """The link with an RP at ``rp`` coupled to ``nodes`` (default: the end face), loaded there."""
    kind, cells = mesh.cell_sets["link"]
    assert kind == "tetra10"
    X = np.vstack([mesh.points, [rp]])
    r = X.shape[0] - 1
    sup = (
        () if root is None else (Support("root", mesh.node_sets["root"], root, (0.0,) * len(root)),)
    )
    nodes = mesh.node_sets["end"] if nodes is None else nodes
    return Model(
        X,
        (Part("link", "tet10", cells, MAT),),
        reference_points={"cap": r},
        supports=sup,
        kinematic_couplings=(KinematicCoupling("cap", r, nodes, comps),),
        loads=(NodalLoad("P", np.array([r]), np.asarray(total, float)),),
    )


def face_motion(mesh, displacement: np.ndarray) -> np.ndarray:
    """Rigid motion (t at the face centre, θ) least-squares fitted to the end-face nodes."""
    end = mesh.node_sets["end"]
    d = mesh.points[end] - CENTRE
    G = np.zeros((end.size, 3, 6))
    G[:, :, :3] = np.eye(3)
    G[:, 0, 4], G[:, 0, 5] = d[:, 2], -d[:, 1]  # u = t + θ × d
    G[:, 1, 3], G[:, 1, 5] = -d[:, 2], d[:, 0]
    G[:, 2, 3], G[:, 2, 4] = d[:, 1], -d[:, 0]
    return np.linalg.lstsq(G.reshape(-1, 6), displacement[end].ravel(), rcond=None)[0]


def transfer_tolerance(offset: float) -> float:
    """Allowed relative difference between the offset run and the transferred-load run.

    The lever-arm parametrisation makes the rounding of Kr = Tᵀ K T grow like (L/h)²
    relative to the face-rotation stiffness.  Measured on this mesh (relative error of t
    and θ): 1e-11 at L = 50 mm, 6e-11 at 100, 3e-10 at 500, 2.7e-9 at 1e3, 3e-7 at 1e4,
    2e-5 at 1e5, 1.4e-3 at 1e6 — at most 1.5e-13 (L/h)² + 1e-11.  The bound leaves ~10x.
    """
    return 1e-10 + 1.5e-12 * (offset / H) ** 2


@pytest.fixture(scope="module")
def reference_lambda(mesh):
    """Smallest eigenvalue of the pencil (Kr, Tᵀ D T) with the RP on the face (ARPACK)."""
    m = link(mesh, CENTRE, np.zeros(6))
    dm = analysis.build_dofmap(m)
    K, _ = analysis.assemble(m, dm)
    el = eliminate(m, dm)
    Kr = analysis.reduce_matrix(K, el)
    D = mechanism.energy_weights(K, dm, m.points)
    M = (el.T.T @ sp.diags(D) @ el.T).tocsc()
    w = spla.eigsh(Kr.tocsc(), k=3, M=M, sigma=0.0, which="LM", return_eigenvectors=False)
    return float(np.sort(w)[0])


def recording_probe(monkeypatch) -> list[float]:
    """Record every λ_min the production probe computes."""
    seen: list[float] = []
    original = analysis._lambda_min

    def spy(*args):
        value = original(*args)
        seen.append(value)
        return value

    monkeypatch.setattr(analysis, "_lambda_min", spy)
    return seen


def check_probe(seen: list[float], lam: float) -> None:
    # One inverse-iteration step from two random vectors gives a Ritz value between λ1 and
    # about λ2 = 1.07 λ1 (λ3 = 38 λ1 is damped 38x); measured 1.02–1.09 λ1 at every offset.
    # The weight floor on the RP DOFs (1e-10 of a nodal diagonal) can only lower it, by
    # < 1e-3 here.  The old ratio to the largest diagonal fell like 1/L² (2.7e-25 at 1e6 mm).
    assert len(seen) == 1
    assert 0.95 * lam <= seen[0] <= 1.5 * lam


@pytest.mark.parametrize("frac", [0.0, 0.5, 1.0, 2.0, 5.0])
def test_offset_reference_point_solves_like_the_transferred_load(
    mesh, reference_lambda, frac, monkeypatch
):
    offset = frac * SIZE
    rp = CENTRE + offset * DIRECTION
    ref = analyse(link(mesh, CENTRE, np.concatenate([FORCE, np.cross(rp - CENTRE, FORCE)])))
    seen = recording_probe(monkeypatch)
    sol = analyse(link(mesh, rp, np.concatenate([FORCE, np.zeros(3)])))  # self-checks inside
    check_probe(seen, reference_lambda)
    a, b = face_motion(mesh, ref.displacement), face_motion(mesh, sol.displacement)
    tol = transfer_tolerance(offset)
    assert np.linalg.norm(b[:3] - a[:3]) <= tol * np.linalg.norm(a[:3])
    assert np.linalg.norm(b[3:] - a[3:]) <= tol * np.linalg.norm(a[3:])
    # statics: the fixed root carries the whole force.  Reactions from r = K u − f on the root
    # DOFs (element forces are self-equilibrated), not from the constraint multipliers;
    # measured ≤ 3e-11 |F| at these offsets
    dm = sol.dofmap
    K, _ = analysis.assemble(sol.model, dm)
    root = dm.offset[mesh.node_sets["root"]][:, None] + np.arange(3)
    R = (K @ sol.u - sol.f)[root].sum(axis=0)
    assert np.linalg.norm(R + FORCE) <= 1e-9 * np.linalg.norm(FORCE)
    # and the RP follows the face rigidly: u_rp = t + θ × (x_rp − c)
    rp_u = sol.displacement[-1]
    np.testing.assert_allclose(
        rp_u, b[:3] + np.cross(b[3:], rp - CENTRE), rtol=0, atol=1e-9 * np.abs(rp_u).max()
    )


@pytest.mark.parametrize("frac", [10.0, 100.0, 1e3, 1e4])
def test_far_reference_point_is_not_a_mechanism(mesh, reference_lambda, frac, monkeypatch):
    """Beyond ~10 model sizes analyse's residual self-check (‖Kr u − f‖/‖f‖ in the lever-arm
    parametrisation, whose rounding floor grows like (L/h)²) rejects the run, so this drives
    the same pipeline by hand: structure check, factorisation, solve and probe."""
    offset = frac * SIZE
    rp = CENTRE + offset * DIRECTION
    model = link(mesh, rp, np.concatenate([FORCE, np.zeros(3)]))
    dm = analysis.build_dofmap(model)
    K, _ = analysis.assemble(model, dm)
    f = analysis.load_vector(model, dm)
    el = eliminate(model, dm)
    Kr = analysis.reduce_matrix(K, el)
    fr = el.T.T @ f
    mechanism.check_structure(model, dm, el, Kr, K=K)
    fac = solvers.factorize(Kr, solvers.choose(Kr, "auto"))
    seen = recording_probe(monkeypatch)
    D = mechanism.energy_weights(K, dm, model.points)
    ur = analysis._solve_and_probe(model, dm, el, K, Kr, fr, fac, D)  # raises if a mechanism
    check_probe(seen, reference_lambda)
    u = el.expand(ur)
    node, comp = dm.node_of_dof()
    U = np.zeros((dm.n_nodes, 6))
    U[node, comp] = u
    ref = analyse(link(mesh, CENTRE, np.concatenate([FORCE, np.cross(rp - CENTRE, FORCE)])))
    a, b = face_motion(mesh, ref.displacement), face_motion(mesh, U[:, :3])
    tol = transfer_tolerance(offset)
    assert np.linalg.norm(b[:3] - a[:3]) <= tol * np.linalg.norm(a[:3])
    assert np.linalg.norm(b[3:] - a[3:]) <= tol * np.linalg.norm(a[3:])
    # root reactions r = K u − f on the fixed face balance F (element forces are self-
    # equilibrated); measured 1e-10 · |F| at 1e3 mm up to 3e-4 · |F| at 1e6 mm, i.e. the
    # same (L/h)² growth as the displacements
    root = dm.offset[mesh.node_sets["root"]][:, None] + np.arange(3)
    R = (K @ u - f)[root].sum(axis=0)
    assert np.linalg.norm(R + FORCE) <= tol * np.linalg.norm(FORCE)


def test_structure_check_does_not_compare_nodes_with_a_far_reference_point(mesh):
    """At 1e5 model sizes the RP's rotational diagonal is 1e14x a nodal one: a zero test
    against the largest diagonal flags ordinary nodes; the per-unknown weight does not."""
    model = link(mesh, CENTRE + 1e7 * DIRECTION, np.zeros(6))
    dm = analysis.build_dofmap(model)
    K, _ = analysis.assemble(model, dm)
    el = eliminate(model, dm)
    Kr = analysis.reduce_matrix(K, el)
    d = Kr.diagonal()
    assert (d <= 1e-14 * d.max()).any()  # the old criterion would report a mechanism here
    mechanism.check_structure(model, dm, el, Kr, K=K)  # every node is in an element: passes


OFFSETS = [0.0, 0.5, 1.0, 10.0, 100.0, 1e3, 1e4]


@pytest.mark.parametrize("solver", ["superlu", "pardiso"])
@pytest.mark.parametrize("frac", OFFSETS)
def test_unsupported_or_roller_link_is_a_mechanism_at_every_offset(mesh, frac, solver):
    rp = CENTRE + frac * SIZE * DIRECTION
    load = np.concatenate([FORCE, np.zeros(3)])
    # no support: the six rigid motions
    with pytest.raises(MechanismError) as exc:
        analyse(link(mesh, rp, load, root=None), solver=solver)
    msg = str(exc.value)
    assert "6 free motion(s)" in msg and "part 'link'" in msg
    # root held in ux only: translations along Y and Z and the rotation about X stay free
    with pytest.raises(MechanismError) as exc:
        analyse(link(mesh, rp, load, root=(0,)), solver=solver)
    msg = str(exc.value)
    assert "3 free motion(s)" in msg and "part 'link'" in msg


@pytest.mark.parametrize("frac", OFFSETS[1:])
def test_reference_point_on_a_point_or_a_line_spins_freely_at_every_offset(mesh, frac):
    """An RP coupled (translations) to one node, or to a line of nodes, carries a moment:
    the RP can swing about the node (3 motions) or spin about the line (1), moving nothing
    with stiffness.  No single unknown is free, so the zero-diagonal test cannot see it."""
    rp = CENTRE + frac * SIZE * DIRECTION
    load = np.array([0.0, 0.0, -100.0, 1e3, 2e3, 3e3])
    P = mesh.points
    end = mesh.node_sets["end"]
    centre = end[np.argmin(np.linalg.norm(P[end] - CENTRE, axis=1))]
    with pytest.raises(MechanismError) as exc:
        analyse(link(mesh, rp, load, nodes=np.array([centre]), comps=(0, 1, 2)))
    msg = str(exc.value)
    assert "3 free motion(s)" in msg and msg.count("reference point 'cap' moves") == 3
    # the edge x = 100, y = 0 (along Z): the RP spins about that line
    edge = end[np.isclose(P[end, 1], 0.0)]
    assert edge.size >= 3 and np.ptp(P[edge, 0]) == 0 and np.ptp(P[edge, 1]) == 0
    with pytest.raises(MechanismError) as exc:
        analyse(link(mesh, rp, load, nodes=edge, comps=(0, 1, 2)))
    msg = str(exc.value)
    assert "1 free motion(s)" in msg
    m = re.search(r"rotating about axis [+-]Z through \(([^)]*)\) mm", msg)
    assert m is not None
    x, y, _ = np.array(m.group(1).split(", "), float)
    assert abs(x - 100.0) < 0.05 and abs(y) < 0.05


@pytest.mark.parametrize("frac", OFFSETS)
def test_uncoupled_rp_component_is_named_at_every_offset(mesh, frac):
    # the face is coupled in ux, uy only: nothing resists the RP's uz
    rp = CENTRE + frac * SIZE * DIRECTION
    with pytest.raises(MechanismError, match=r"reference point 'cap' is free in uz"):
        analyse(link(mesh, rp, np.array([0, 0, -100.0, 0, 0, 0]), comps=(0, 1)))


# --- the CLI regression -------------------------------------------------------------------


def cli(tmp_path: Path, at: str, capsys) -> tuple[int, str, Path]:
    out = tmp_path / "out"
    argv = [str(CASES / "link_rp.yaml"), "--set", f"reference_points.0.at={at}"]
    code = main([*argv, "--out", str(out), "--quiet", "--no-images"])
    return code, capsys.readouterr().err, out


def test_cli_rp_off_the_face_solves_and_moves_with_the_face(tmp_path, capsys):
    code, err, out = cli(tmp_path, "[200,5,5]", capsys)
    assert code == 0, err
    res = json.loads((out / "results.json").read_text())
    # reference: the case's own mesh (size 2.5), RP on the face with −100 N along Z plus its
    # moment about the face centre, r × F = (100, 0, 0) × (0, 0, −100) = (0, 1e4, 0) N·mm
    m = load_mesh(CASES / "link_rp.geo", order=2, size=2.5)
    ref = analyse(link(m, CENTRE, np.array([0, 0, -100.0, 0, 1e4, 0])))
    t, th = ref.displacement[-1], ref.rotation[-1]
    expect = t + np.cross(th, np.array([100.0, 0, 0]))  # the RP rides on the rigid cap
    # both runs round to ~1e-10 relative at one model size (see transfer_tolerance);
    # measured 4.6e-11 mm
    np.testing.assert_allclose(res["tip_displacement_mm"], expect, rtol=0, atol=1e-8 * 1.33)


@pytest.mark.parametrize("at", ["[1000,5,5]", "[1e6,5,5]"])
def test_cli_far_rp_is_not_reported_as_a_mechanism(tmp_path, capsys, at):
    """Exit 2 ("mechanism ... 6 free motions") before the fix.  [1000,5,5] solves (residual
    7e-7); at [1e6,5,5] the residual self-check still exits 3, its floor growing like
    (L/h)² in the lever-arm parametrisation (equilibrium is 7e-3 there)."""
    code, err, _ = cli(tmp_path, at, capsys)
    assert code != 2 and "is a mechanism" not in err
