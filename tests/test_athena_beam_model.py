"""Beam idealisation of ATHENA-1 / ATHENA-2 (geometry/beam_model.py, geometry/structure_spec.py).

What is checked, against references that do not come from the code under test:

- the generated case is a plain generic case (schema-valid, JSON-serialisable), every
  joint a connector between two ends at the joint point: one-node sets (``joints:
  points``), or reference points tied rigidly to the body's lug node (``joints: lugs``,
  the default), the lug offset from the joint point along the pin axis;
- the locked model of each robot solves (no mechanism), passes the engine's residual and
  equilibrium self-checks, and its reactions balance 30 N along the instrument plus the
  weight of every body computed here from textbook section areas x centre-line length x
  density;
- releasing one actuator leaves exactly one zero-energy mode, and the tip moves in that
  mode along the matching column of dE/dq = (dq/dE)⁻¹ of the kinematics — the FEM joint
  topology is the robot's.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from fem.case.schema import parse
from fem.constraints.elimination import eliminate
from fem.errors import MechanismError
from fem.solve import mechanism
from fem.solve.analysis import analyse, assemble, build_dofmap, reduce_matrix
from fem.solve.mechanism import MECHANISM_RATIO
from geometry.athena_case import Pose, load_case
from geometry.beam_model import beam_case, build, release
from geometry.kinematics import position_jacobian, tip_from_pose
from geometry.structure_spec import DEFAULT_BODIES, StructureSpec
from geometry.topology import topology
from materials import get_material

CASES = Path(__file__).resolve().parents[1] / "cases"
ARCHS = ("athena1", "athena2")
OFF_AXIS = (200.0, 25.0, 150.0)  # psi, theta deg, l_ins mm: Y_P != 0, u with a Y component


def _case(arch: str, pose: tuple[float, float, float] | None = None):
    c = load_case(CASES / f"{arch}.yaml")
    if pose is None:
        return c
    psi, theta, l_ins = pose
    return dataclasses.replace(c, pose=Pose(np.radians(psi), np.radians(theta), 0.0, l_ins))


MODES = ("lugs", "points")


@pytest.fixture(scope="module", params=[(a, m) for a in ARCHS for m in MODES], ids=str)
def built(request):
    arch, mode = request.param
    case = _case(arch)
    spec = StructureSpec(mesh={"joints": mode})
    data, mesh = beam_case(case, spec)
    return case, topology(case), data, mesh


def _end(data: dict, mesh, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(position, body nodes) of a connector end: a reference point or a one-node set."""
    rp = {r["name"]: r for r in data.get("reference_points", [])}
    if name in rp:
        kc = [c for c in data["couplings"] if c["reference"] == name]
        assert len(kc) == 1 and kc[0]["type"] == "kinematic"
        return np.array(rp[name]["at"]), mesh.node_sets[kc[0]["nodes"]]
    return mesh.points[mesh.node_sets[name][0]], mesh.node_sets[name]


def _centre_line_lengths(case, data, topo) -> dict[str, float]:
    """Length of every body's centre line: the topology's, or the solid layout's (lugs)."""
    if "reference_points" not in data:
        return {b.name: b.length for b in topo.bodies}
    from geometry.solid_model import layout_solids

    lay = layout_solids(topo, StructureSpec())
    return {
        b.name: b.length
        if b.role == "frame"
        else float(np.linalg.norm(np.diff(lay.centre_lines[b.name], axis=0), axis=1).sum())
        for b in topo.bodies
    }


def _area(sec: dict) -> float:
    """Cross-section area from the dimensions (textbook formulas), mm²."""
    t = sec["type"]
    if t == "tube":
        D, w = sec["outer_diameter"], sec["wall"]
        return math.pi / 4 * (D**2 - (D - 2 * w) ** 2)
    if t == "circle":
        return math.pi / 4 * sec["diameter"] ** 2
    if t == "rectangle":
        return sec["width"] * sec["height"]
    b, h, w = sec["width"], sec["height"], sec["wall"]
    return b * h - (b - 2 * w) * (h - 2 * w)


def _angle(a, b) -> float:
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), abs(a @ b)))


def test_generated_case_is_a_plain_generic_case(built):
    _, topo, data, mesh = built
    json.dumps(data)  # plain data only (no numpy), so it can be written as YAML and rerun
    case = parse(data, Path("generated.yaml"), {})
    assert "architecture" not in data
    assert {p.name for p in case.parts} == {b.name for b in topo.bodies}
    assert all(mesh.cell_sets[p.cells][0] == "line" for p in case.parts)
    assert {c.name for c in case.connectors} == {j.name for j in topo.joints}
    lugs = "reference_points" in data
    for c in case.connectors:
        j = topo.joint(c.name)
        (pa, na), (pb, nb) = _end(data, mesh, c.a), _end(data, mesh, c.b)
        # both ends at the joint point: the connector's rotation centre is the kinematic one
        assert np.linalg.norm(pa - j.point) <= 1e-9 and np.linalg.norm(pb - j.point) <= 1e-9
        assert np.intersect1d(na, nb).size == 0  # each body has its own node(s)
        for bn, nodes in ((j.body_a, na), (j.body_b, nb)):
            assert np.isin(nodes, mesh.cell_sets[bn][1]).all()
            if not lugs or topo.body(bn).role == "frame":
                assert nodes.size == 1
                assert np.linalg.norm(mesh.points[nodes[0]] - j.point) <= 1e-9
            else:
                # passive (rigid zone factor 0): the lug node alone, at most a lug's offset
                # away, unless a locked joint at the same point makes the boss rigid (the
                # nodes inside it, as the solid's kinematic coupling)
                near = np.linalg.norm(mesh.points[nodes] - j.point, axis=1).min()
                assert near <= 100.0
                locked_here = any(
                    (k.active or k.type == "lock")
                    and bn in (k.body_a, k.body_b)
                    and np.linalg.norm(k.point - j.point) <= 1e-9
                    for k in topo.joints
                )
                assert nodes.size == 1 or locked_here
        assert c.type == ("lock" if j.active else j.type)
    # no node is shared by two bodies: bodies meet only through connectors
    owners = np.concatenate([np.unique(cells) for _, cells in mesh.cell_sets.values()])
    assert owners.size == np.unique(owners).size == mesh.points.shape[0]
    # every body is split into beams: each segment at least once, long segments more
    if not lugs:
        for b in topo.bodies:
            seg = np.linalg.norm(np.diff(b.points, axis=0), axis=1)
            assert mesh.cell_sets[b.name][1].shape[0] == np.maximum(1, np.ceil(seg / 30.0)).sum()


def test_lug_offsets_lie_along_the_pin_axes():
    """A lug moved along its own pin axis does not change the kinematics (a bore end)."""
    from geometry.solid_model import layout_solids

    for arch in ARCHS:
        case = _case(arch)
        topo = topology(case)
        data, mesh = beam_case(case)
        lay = layout_solids(topo, StructureSpec())
        ends = {(c["name"], i): c[k] for c in data["connectors"] for i, k in ((0, "a"), (1, "b"))}
        checked = 0
        for (jn, i), name in ends.items():
            j = topo.joint(jn)
            bn = (j.body_a, j.body_b)[i]
            srf = lay.surfaces[(jn, bn)]
            if topo.body(bn).role == "frame" or srf.kind != "bore":
                continue
            _, nodes = _end(data, mesh, name)
            off = mesh.points[nodes[0]] - j.point
            assert np.linalg.norm(np.cross(off, srf.axis)) <= 1e-9 * max(1.0, np.linalg.norm(off))
            checked += 1
        assert checked >= 20


def test_locked_model_solves_and_balances_load_and_weight(built):
    case, topo, data, mesh = built
    sol = analyse(build(data, mesh))  # raises MechanismError if the locked robot could move
    # the engine's self-checks (analyse raises above 1e-6); measured ~1e-12
    assert sol.checks["residual"] < 1e-9
    assert sol.checks["equilibrium_error"] < 1e-9
    # weight of every body from its section dims, centre-line length and density (1 g)
    weight = 0.0
    length = _centre_line_lengths(case, data, topo)
    for b in topo.bodies:
        spec = DEFAULT_BODIES[b.role]
        weight += _area(spec["section"]) * length[b.name] * get_material(spec["material"]).density
    weight *= 9810.0
    F = 30.0 * topo.instrument_axis  # the tissue pushes the instrument back towards P
    want = np.array([0.0, 0.0, weight]) - F  # supports carry the weight and hold F
    got = np.array(sol.checks["reaction_sum"][:3])
    assert np.linalg.norm(got - want) <= 1e-9 * np.linalg.norm(want)
    # the tip load is 30 N along the instrument axis, towards P (paper §3)
    tip = data["loads"][0]
    assert tip["nodes"] == "tip" and np.isclose(np.linalg.norm(tip["total"]), 30.0)
    E = mesh.points[mesh.node_sets["tip"][0]]
    assert np.allclose(E, topo.points["tip"], atol=1e-9)


def test_tip_displacement_does_not_depend_on_subdivision(built):
    """Timoshenko beams are nodally exact for end and consistent uniform loads, so
    refining 30 → 10 mm elements changes the tip displacement only by rounding."""
    case, _, data, mesh = built
    coarse = analyse(build(data, mesh))
    mode = "lugs" if "reference_points" in data else "points"
    d_f, m_f = beam_case(case, StructureSpec(mesh={"element_length": 10.0, "joints": mode}))
    fine = analyse(build(d_f, m_f))
    uc = coarse.displacement[mesh.node_sets["tip"][0]]
    uf = fine.displacement[m_f.node_sets["tip"][0]]
    assert np.linalg.norm(uc - uf) <= 1e-8 * np.linalg.norm(uc)


def _null_modes(model, k: int = 3):
    """Smallest eigenpairs of the pencil (Kr, Tᵀ diag(K) T): dimensionless energies.

    Built with the same calls as analyse().  The metric is the physical displacement
    u = T z weighted by the stiffness diagonal, so the eigenvalue is independent of how the
    reduced unknowns are chosen and of units (mm vs rad); reference points (no stiffness of
    their own) get the engine's floor.  Shift-invert at a small negative shift (the pencil is
    only semi-definite when there is a mechanism).
    """
    dm = build_dofmap(model)
    K, _ = assemble(model, dm)
    el = eliminate(model, dm)
    Kr = reduce_matrix(K, el)
    D = mechanism.energy_weights(K, dm, model.points)
    assert (D > 0).all()
    M = (el.T.T @ sp.diags(D) @ el.T).tocsc()
    w, V = sla.eigsh(Kr.tocsc(), k=k, M=M, sigma=-1e-7, which="LM")
    order = np.argsort(w)
    return w[order], el.T @ V[:, order], dm


@pytest.mark.parametrize("pose", [None, OFF_AXIS], ids=["case-pose", "off-axis"])
@pytest.mark.parametrize("arch", ARCHS)
def test_locked_robot_has_no_zero_energy_mode(arch, pose):
    case = _case(arch, pose)
    w, _, _ = _null_modes(build(*beam_case(case)))
    # measured smallest 1e-6 (ATHENA-2) / 6e-6 (ATHENA-1), the engine flags < 1e-11
    assert w[0] > 1e3 * MECHANISM_RATIO


@pytest.mark.parametrize("pose", [None, OFF_AXIS], ids=["case-pose", "off-axis"])
@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("joint", ["q1", "q2", "q3"])
def test_released_actuator_leaves_one_mode_along_the_kinematic_jacobian(arch, pose, joint):
    case = _case(arch, pose)
    topo = topology(case)
    data, mesh = beam_case(case)
    w, U, dm = _null_modes(build(release(data, topo, joint), mesh))
    # exactly one zero-energy mode: measured ≤ 4e-17 (rounding), next ≥ 5e-7
    assert w[0] < 1e-3 * MECHANISM_RATIO
    assert w[1] > 1e3 * MECHANISM_RATIO
    tip = mesh.node_sets["tip"][0]
    du = U[dm.offset[tip] : dm.offset[tip] + 3, 0]
    E = tip_from_pose(case.pose.psi, case.pose.theta, case.pose.l_ins)
    dE_dq = np.linalg.inv(position_jacobian(case.params, E)[0])  # columns: tip per unit q_i
    col = dE_dq[:, int(joint[1]) - 1]
    # rigid mechanism motion vs central differences of the IK (error ~1e-8): measured
    # ≤ 1.4e-9 rad; 1e-3 rad is the brief's bound
    assert _angle(du, col) <= 1e-3


@pytest.mark.parametrize("arch", ARCHS)
def test_engine_diagnoses_the_released_actuator(arch):
    """The engine's own mechanism check agrees: one free motion, and the joint opens."""
    case = _case(arch)
    data, mesh = beam_case(case, released=("q3",))
    with pytest.raises(MechanismError) as exc:
        analyse(build(data, mesh))
    msg = str(exc.value)
    assert re.search(r"\b1 free motion", msg)
    # q3 swings the links' plane about the rail axis (X, Z) = (l01, l03) through U1R, U2R
    par = case.params
    axis = rf"axis [+-]Y through \({par.l01:.1f}, [-0-9.]+, {par.l03:.1f}\)"
    for link in ("l1_1", "l1_2", "l4"):
        pat = rf"part '{link}' rotates about {axis}"
        assert re.search(pat, msg), link
    assert "'U1R' opens in rx" in msg and "'U2R' opens in rx" in msg


@pytest.mark.parametrize("arch", ARCHS)
def test_released_q4_spins_the_instrument_only(arch):
    """q4 free: one mode, the instrument turning about its own axis; the tip stays put."""
    case = _case(arch)
    topo = topology(case)
    data, mesh = beam_case(case)
    w, U, dm = _null_modes(build(release(data, topo, "q4"), mesh))
    assert w[0] < 1e-3 * MECHANISM_RATIO < 1e3 * MECHANISM_RATIO < w[1]
    nodes = np.unique(mesh.cell_sets["instrument"][1])
    rot = np.array([U[dm.offset[n] + 3 : dm.offset[n] + 6, 0] for n in nodes])
    tr = np.array([U[dm.offset[n] : dm.offset[n] + 3, 0] for n in nodes])
    amp = np.linalg.norm(rot, axis=1).max()
    assert max(_angle(r, topo.instrument_axis) for r in rot) <= 1e-6
    assert np.linalg.norm(tr, axis=1).max() <= 1e-9 * amp * case.params.l
    # nothing else moves: the rest of the robot is at rest in this mode
    # (every other body's nodes; the instrument's reference points turn with it)
    others = np.setdiff1d(np.unique(np.concatenate([c for _, c in mesh.cell_sets.values()])), nodes)
    rest = np.array([U[dm.offset[n] : dm.offset[n] + 6, 0] for n in others])
    assert np.abs(rest).max() <= 1e-9 * amp * case.params.l


def test_joint_spring_replaces_the_lock_and_softens_the_robot():
    """A drive stiffness on q3 (spring on the locked slide) adds compliance along the load."""
    case = _case("athena1")
    no_g = {"load": {"gravity": [0.0, 0.0, 0.0]}}
    rigid = beam_case(case, StructureSpec(**no_g))
    sprung = beam_case(case, StructureSpec(**no_g, joints={"q3": {"stiffness": {"ux": 2.0e4}}}))
    q3 = next(c for c in sprung[0]["connectors"] if c["name"] == "q3")
    assert q3["type"] == "lock" and q3["stiffness"] == {"ux": 2.0e4}
    F = np.array(rigid[0]["loads"][0]["total"])
    work = []
    for data, mesh in (rigid, sprung):
        sol = analyse(build(data, mesh))
        work.append(F @ sol.displacement[mesh.node_sets["tip"][0]])
    assert 0.0 < work[0] < work[1]  # compliance F·δ grows (Rayleigh: a softer member)


def test_frame_supported_at_ends_only_still_solves():
    case = _case("athena1")
    data, mesh = beam_case(case, StructureSpec(frame={"support": "ends"}))
    assert all(mesh.node_sets[s["nodes"]].size == 2 for s in data["supports"])
    sol = analyse(build(data, mesh))
    assert sol.checks["equilibrium_error"] < 1e-9


def test_release_rejects_passive_joints(built):
    case, topo, data, _ = built
    with pytest.raises(ValueError, match="passive"):
        release(data, topo, "R1R")
    with pytest.raises(ValueError, match="passive"):
        beam_case(case, released=("U1R",))


def test_structure_spec_is_strict_and_merges_defaults():
    from pydantic import ValidationError

    spec = StructureSpec(bodies={"l4": {"section": {"type": "circle", "diameter": 30},
                                        "material": "steel-s355"}})  # fmt: skip
    assert spec.bodies["l4"].material == "steel-s355"
    assert spec.bodies["l1"].material == DEFAULT_BODIES["l1"]["material"]  # default kept
    assert set(StructureSpec().bodies) == set(DEFAULT_BODIES)
    bad = [
        {"colour": "red"},  # unknown key
        {"joints": {"R10R": {"stiffness": {"rx": 1.0}}}},  # not a joint of the paper
        {"joints": {"q3": {"stiffness": {"ux": -1.0}}}},  # springs are positive
        {"bodies": {"l1": {"section": {"type": "tube", "outer_diameter": 10, "wall": 6},
                           "material": "aluminium-6061-t6"}}},  # wall beyond the radius
        {"bodies": {"l1": {"section": {"type": "circle", "diameter": 10},
                           "material": "unobtainium"}}},  # not in materials/library.yaml
        {"bodies": {"spring": {"section": {"type": "circle", "diameter": 10},
                               "material": "steel-s355"}}},  # not a role
        {"fidelity": "shell"},  # solid or beam
        {"solid": {"size": 0}},  # sizes are positive
    ]  # fmt: skip
    for b in bad:
        with pytest.raises(ValidationError):
            StructureSpec(**b)
    with pytest.raises(ValidationError):
        StructureSpec().load.tip_force = 10.0  # frozen
