"""Abaqus and CalculiX input decks (``fem.export``, ``python -m fem.export``).

1. Read-back: a model with every kind of object (TET4, TET10, beam and shell parts, node
   and facet sets, reference points, supports, both couplings, a connector of every type,
   a tie, point, moment, traction, pressure and gravity loads, a load case) is written as
   an Abaqus deck and parsed back by the small keyword parser below, written from the
   Abaqus input syntax (not from ``fem.export``).  Every node (bit-exact), element
   (through the Abaqus node order of the manual), set, support, load total, coupling,
   connector and tie is compared with the model.
2. CalculiX: small TET4 and TET10 cases (kinematic coupling at a reference point,
   supports, point load and moment there, six springs; two blocks joined through uniform
   and area-weighted distributing couplings by a sprung hinge) are exported and solved by
   ``ccx`` when it is on PATH; its nodal displacements (and the reference points'
   rotations, on their rotation nodes) match the engine's to 1e-6 of the largest: ccx
   prints 7 significant digits (e13.6, a rounding of at most 5e-7 of each value) and both
   solve the same linear system directly.  Without ccx the decks' equations are still
   checked against the engine's solution (they must hold to round-off).
3. Refusal: CalculiX cannot express shells exactly → exit 2, nothing written; with
   ``--approximate`` it is written with a warning naming the part.
4. The CLI: exit 0 and a deck; a bad case → exit 2 and no file.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import boundary_facets, box_tet4, material, to_tet10

from fem import api
from fem.constraints import ties
from fem.constraints.connectors import connector_frame
from fem.elements.sections import tube
from fem.export import deck_text, export_model
from fem.export.__main__ import main as export_main
from fem.model import (
    Connector,
    DistributingCoupling,
    Gravity,
    KinematicCoupling,
    LoadCase,
    Model,
    NodalLoad,
    Part,
    Support,
    SurfaceLoad,
    Tie,
)

CCX = shutil.which("ccx")

# Abaqus C3D10 (Analysis User's Guide, solid element library): node 5..10 sit on the
# edges 1-2, 2-3, 3-1, 1-4, 2-4, 3-4 (1-based); faces of tetrahedra S1..S4.
ABAQUS_C3D10_EDGES = np.array([[1, 2], [2, 3], [3, 1], [1, 4], [2, 4], [3, 4]]) - 1
ABAQUS_TET_FACES = np.array([[1, 2, 3], [1, 4, 2], [2, 4, 3], [3, 4, 1]]) - 1
ABAQUS_ELEMENT = {"tet4": "C3D4", "tet10": "C3D10", "beam2": "B31", "tri3": "S3"}


# --- an independent reader of keyword decks -------------------------------------------


def parse(deck: str) -> list[tuple[str, dict, list[list[str]]]]:
    """Keyword blocks ``(KEYWORD, {PARAM: value}, data lines split at commas)``."""
    blocks: list = []
    for raw in deck.splitlines():
        line = raw.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            head, *params = (p.strip() for p in line[1:].split(","))
            opts = {}
            for p in params:
                k, _, v = p.partition("=")
                opts[k.strip().upper()] = v.strip()
            blocks.append((head.upper(), opts, []))
        else:
            blocks[-1][2].append([f.strip() for f in line.split(",")])
    return blocks


def keyword(blocks, name: str, **opts):
    """The blocks of keyword ``name`` whose parameters include ``opts``."""
    return [b for b in blocks if b[0] == name and all(b[1].get(k) == v for k, v in opts.items())]


def node_table(blocks) -> dict[int, np.ndarray]:
    return {
        int(r[0]): np.array([float(x) for x in r[1:4]])
        for b in keyword(blocks, "NODE")
        for r in b[2]
    }


def id_set(block) -> set[int]:
    if "GENERATE" in block[1]:
        a, b, s = (int(x) for x in block[2][0][:3])
        return set(range(a, b + 1, s))
    return {int(x) for r in block[2] for x in r if x}


def equations(block) -> list[list[tuple[int, int, float]]]:
    """``*EQUATION`` data → per equation its terms (node, dof, coefficient)."""
    out, rows, k = [], block[2], 0
    while k < len(rows):
        n = int(rows[k][0])
        k += 1
        terms: list = []
        while len(terms) < n:
            f = [x for x in rows[k] if x]
            terms += [(int(f[i]), int(f[i + 1]), float(f[i + 2])) for i in range(0, len(f), 3)]
            k += 1
        out.append(terms)
    return out


def step_blocks(blocks) -> list[list]:
    steps, cur = [], None
    for b in blocks:
        if b[0] == "STEP":
            cur = []
        elif b[0] == "END STEP":
            steps.append(cur)
            cur = None
        elif cur is not None:
            cur.append(b)
    return steps


# --- a model with every kind of object ---------------------------------------------


def _rich_model() -> Model:
    pa, ca = to_tet10(*box_tet4((4, 2, 2), (40.0, 10.0, 10.0)))
    pb, cb = box_tet4((3, 2, 3), (30.0, 10.0, 10.0))
    pb = pb + np.array([40.0, 0.0, 0.0])
    nb0 = pa.shape[0]
    rod = np.array([[70.0, 5, 5], [80, 5, 5], [90, 5, 5], [100, 5, 5]])
    skin = np.array([[0.0, 0, 12], [10, 0, 12], [10, 10, 12], [0, 10, 12]])
    nr0 = nb0 + pb.shape[0]
    ns0 = nr0 + rod.shape[0]
    mesh = np.vstack([pa, pb, rod, skin])
    n = mesh.shape[0]
    rp_xyz = np.array(
        [[0.0, 5, 5], [0, 5, 5], [40, 5, 5], [40, 5, 5], [100, 5, 5], [100, 5, 5], [105, 5, 5]]
        + [[100.0, 5, 5]] * 6
    )
    rp_names = ["root", "ground", "ra", "rb", "tip", "t2", "far"] + [f"s{i}" for i in range(6)]
    rps = {k: n + i for i, k in enumerate(rp_names)}
    points = np.vstack([mesh, rp_xyz])
    steel = material()
    parts = (
        Part("A", "tet10", ca, steel),
        Part("B", "tet4", cb + nb0, material(E=70_000.0, nu=0.33, density=2.7e-9)),
        Part(
            "rod",
            "beam2",
            np.array([[0, 1], [1, 2], [2, 3]]) + nr0,
            steel,
            section=tube(12.0, 1.5),
            orientation=np.array([0.0, 0.3, 1.0]),
        ),
        Part("skin", "tri3", np.array([[0, 1, 2], [0, 3, 2]]) + ns0, steel, thickness=1.5),
    )
    fa = boundary_facets(ca)  # outward TRI6 faces of A
    ctr = pa[fa[:, :3]].mean(axis=1)
    a_end, a_root = fa[np.isclose(ctr[:, 0], 40.0)], fa[np.isclose(ctr[:, 0], 0.0)]
    a_side = fa[np.isclose(ctr[:, 1], 0.0)]
    a_top = fa[np.isclose(ctr[:, 2], 10.0)]
    b_start = np.flatnonzero(np.isclose(pb[:, 0], 40.0)) + nb0
    b_far = np.flatnonzero(np.isclose(pb[:, 0], 70.0)) + nb0
    p = pa[a_side[:, :3]]
    outward = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    inward = -outward / np.linalg.norm(outward, axis=1, keepdims=True)
    skin_push = np.array([[0, 0, -1.0], [0, 0, -1.0]])  # triangle 2 is wound the other way
    facet_sets = {
        "a_end": a_end,
        "a_root": a_root,
        "a_side": a_side,
        "a_top": a_top,
        "skin": np.array([[0, 1, 2], [0, 3, 2]]) + ns0,
    }
    node_sets = {
        "a_root": np.unique(a_root),
        "b_far": b_far,
        "b_start": b_start,
        "three": np.array([9, 12, 15]),
        "rod_start": np.array([nr0]),
    }
    w_area = np.linspace(1.0, 2.0, np.unique(a_end).size)
    z = np.array([0.0, 0, 1])
    connectors = (
        Connector("weld", "lock", rps["tip"], rps["t2"], np.array([1.0, 0, 0])),
        Connector("pin", "hinge", rps["ra"], rps["rb"], np.array([0.0, 1, 0]), None, {"rx": 5.0e6}),
        Connector("cyl", "cylindrical", rps["tip"], rps["s0"], np.array([1.0, 1, 0])),
        Connector("slide", "prismatic", rps["tip"], rps["s1"], np.array([0.0, 0, 1])),
        Connector("cross", "universal", rps["tip"], rps["s2"], z, np.array([1.0, 0.2, 0])),
        Connector("ball", "spherical", rps["tip"], rps["s3"], z, None, {"ry": 3.0e5}),
        Connector("bush", "lock", rps["tip"], rps["s4"], z, None, {"uy": 1.0e4}),
        Connector("arm", "hinge", rps["tip"], rps["far"], z),  # b 5 mm off a
    )
    load_cases = (
        LoadCase(
            "lateral",
            (NodalLoad("side", np.array([rps["tip"]]), np.array([0.0, 7, 0, 0, 0, 11])),),
            Gravity(np.array([9810.0, 0, 0])),
        ),
    )
    return Model(
        points,
        parts,
        node_sets,
        facet_sets,
        rps,
        (
            Support("clamp", b_far, (0, 1, 2), (0.0, 0.0, 0.0)),
            Support("push", np.array([3]), (0,), (0.01,)),
            Support("ground", np.array([rps["ground"]]), (0, 1, 2, 3, 4, 5), (0.0,) * 6),
        ),
        (
            KinematicCoupling("cap", rps["root"], np.unique(a_root), (0, 1, 2)),
            KinematicCoupling("rod end", rps["tip"], np.array([nr0 + 3]), (0, 1, 2, 3, 4, 5)),
        ),
        (
            DistributingCoupling(
                "uniform", rps["ra"], np.unique(a_end), np.ones(np.unique(a_end).size)
            ),
            DistributingCoupling("area", rps["rb"], b_start, w_area[: b_start.size]),
        ),
        connectors,
        (
            NodalLoad("three", np.array([9, 12, 15]), np.array([3.0, -6, 9, 0, 0, 0])),
            NodalLoad("twist", np.array([rps["tip"]]), np.array([0.0, 0, 0, 100, -200, 300])),
            SurfaceLoad("drag", a_top, total=np.array([4.0, 0, -2])),
            SurfaceLoad("squeeze", a_side, pressure=0.25, inward=inward),
            SurfaceLoad("wind", facet_sets["skin"], pressure=0.5, inward=skin_push),
        ),
        Gravity(np.array([0.0, 0, -9810])),
        load_cases,
        (Tie("glue", b_start, a_end, 1e-6),),
    )


@pytest.fixture(scope="module")
def rich():
    model = _rich_model()
    deck, summary = deck_text(model, "abaqus", heading="rich")
    return model, deck, parse(deck), summary


def test_nodes_elements_and_sets_read_back(rich):
    model, deck, blocks, summary = rich
    nodes = node_table(blocks)
    assert sorted(nodes) == list(range(1, model.points.shape[0] + 1))
    xyz = np.array([nodes[i + 1] for i in range(model.points.shape[0])])
    assert np.array_equal(xyz, model.points)  # bit-exact through repr
    for p in model.parts:
        (b,) = keyword(blocks, "ELEMENT", ELSET=p.name)
        assert b[1]["TYPE"] == ABAQUS_ELEMENT[p.kind]
        conn = np.array([[int(x) for x in r[1:]] for r in b[2]]) - 1
        assert np.array_equal(conn, p.cells)  # VTK and Abaqus orders coincide (below)
        if p.kind == "tet10":  # the Abaqus manual's mid-edge positions, on straight edges
            X = model.points[conn]
            mid = 0.5 * (X[:, ABAQUS_C3D10_EDGES[:, 0]] + X[:, ABAQUS_C3D10_EDGES[:, 1]])
            np.testing.assert_allclose(X[:, 4:], mid, rtol=0, atol=1e-12)
    ids = [int(r[0]) for p in model.parts for r in keyword(blocks, "ELEMENT", ELSET=p.name)[0][2]]
    assert ids == list(range(1, sum(p.cells.shape[0] for p in model.parts) + 1))
    for name, nset in model.node_sets.items():
        (b,) = keyword(blocks, "NSET", NSET=name)
        assert id_set(b) == set((np.asarray(nset) + 1).tolist())
    for name, i in model.reference_points.items():
        (b,) = keyword(blocks, "NSET", NSET=name)
        assert id_set(b) == {i + 1}
    # element-face surfaces: every face's corners (Abaqus face table) are a facet of the set
    elements = {
        int(r[0]): [int(x) - 1 for x in r[1:]] for b in keyword(blocks, "ELEMENT") for r in b[2]
    }
    for name, fac in model.facet_sets.items():
        (b,) = keyword(blocks, "SURFACE", NAME=name)
        got = set()
        for eid, face in b[2]:
            cell = elements[int(eid)]
            corners = (
                cell[:3]
                if face in ("SPOS", "SNEG")
                else [cell[k] for k in ABAQUS_TET_FACES[int(face[1:]) - 1]]
            )
            got.add(tuple(sorted(corners)))
        assert got == {tuple(sorted(f)) for f in np.asarray(fac)[:, :3].tolist()}
    assert all(len(line) <= 256 for line in deck.splitlines())
    for b in keyword(blocks, "NSET"):
        assert all(len(r) <= 16 for r in b[2])
    assert summary.nodes == len(nodes) and summary.warnings  # beams and shells are warned


def test_materials_and_sections_read_back(rich):
    model, _, blocks, _ = rich
    rod = next(p for p in model.parts if p.kind == "beam2")
    (b,) = keyword(blocks, "BEAM GENERAL SECTION", ELSET="rod")
    s, m = rod.section, rod.material
    assert [float(x) for x in b[2][0]] == [s.A, s.Iy, 0.0, s.Iz, s.J]
    assert [float(x) for x in b[2][1]] == rod.orientation.tolist()
    assert [float(x) for x in b[2][2]] == [m.E, m.G] and float(b[1]["DENSITY"]) == m.density
    i = blocks.index(b)
    assert blocks[i + 1][0] == "TRANSVERSE SHEAR STIFFNESS"
    assert [float(x) for x in blocks[i + 1][2][0][:2]] == [m.G * s.Avz, m.G * s.Avy]
    (sh,) = keyword(blocks, "SHELL SECTION", ELSET="skin")
    assert float(sh[2][0][0]) == 1.5
    for p in model.parts:
        if p.kind in ("tet4", "tet10"):
            (ss,) = keyword(blocks, "SOLID SECTION", ELSET=p.name)
            k = next(
                j
                for j, bb in enumerate(blocks)
                if bb[0] == "MATERIAL" and bb[1]["NAME"] == ss[1]["MATERIAL"]
            )
            assert [float(x) for x in blocks[k + 1][2][0]] == [p.material.E, p.material.nu]
            assert float(blocks[k + 2][2][0][0]) == p.material.density


def test_supports_and_loads_read_back(rich):
    model, _, blocks, _ = rich
    steps = step_blocks(blocks)
    assert len(steps) == 2
    assert [b[1] for b in keyword(blocks, "STEP")] == [
        {"NAME": "step", "PERTURBATION": ""},
        {"NAME": "lateral", "PERTURBATION": ""},
    ]
    nsets = {b[1]["NSET"]: id_set(b) for b in keyword(blocks, "NSET")}
    want = {
        (int(n) + 1, c + 1, v)
        for s in model.supports
        for n in s.nodes
        for c, v in zip(s.components, s.values, strict=True)
    }
    for st in steps:  # every step carries the supports
        got = set()
        for b in (b for b in st if b[0] == "BOUNDARY"):
            for name, a, z, v in b[2]:
                assert a == z
                got |= {(n, int(a), float(v)) for n in nsets[name]}
        assert got == want
    # point loads and tractions: per-node values total/n; the sums are the totals
    cl = np.zeros((model.points.shape[0] + 1, 6))
    for b in (b for b in steps[0] if b[0] == "CLOAD"):
        for n, d, v in b[2]:
            cl[int(n), int(d) - 1] += float(v)
    three = model.loads[0]
    assert np.array_equal(cl[three.nodes + 1, :3], np.tile(three.total[:3] / 3, (3, 1)))
    tip = model.reference_points["tip"] + 1
    assert np.array_equal(cl[tip], model.loads[1].total)
    drag = model.loads[2]
    on_drag = np.zeros(cl.shape[0], bool)
    on_drag[np.unique(drag.facets) + 1] = True
    np.testing.assert_allclose(cl[on_drag, :3].sum(axis=0), drag.total, rtol=1e-13, atol=1e-13)
    assert not cl[~on_drag & ~np.isin(np.arange(cl.shape[0]), [*three.nodes + 1, tip])].any()
    # pressures: the resultant of the faces' P (face geometry from the deck) is p A n_push
    surfaces = {b[1]["NAME"]: b[2] for b in keyword(blocks, "SURFACE", TYPE="ELEMENT")}
    elements = {
        int(r[0]): [int(x) - 1 for x in r[1:]] for b in keyword(blocks, "ELEMENT") for r in b[2]
    }
    X = model.points
    want = np.zeros(3)
    got = np.zeros(3)
    for ld in model.loads[3:]:
        c = X[ld.facets[:, :3]]
        a = 0.5 * np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
        want += ld.pressure * (
            np.abs(np.einsum("ij,ij->i", a, ld.inward))[:, None] * ld.inward
        ).sum(axis=0)
    for b in (b for b in steps[0] if b[0] == "DSLOAD"):
        for surf, _, value in b[2]:
            for eid, face in surfaces[surf]:
                cell = elements[int(eid)]
                if face in ("SPOS", "SNEG"):
                    c = X[cell[:3]]
                    a = 0.5 * np.cross(c[1] - c[0], c[2] - c[0])
                    got += float(value) * (-a if face == "SPOS" else a)
                else:
                    c = X[[cell[k] for k in ABAQUS_TET_FACES[int(face[1:]) - 1]]]
                    a = 0.5 * np.cross(c[1] - c[0], c[2] - c[0])
                    got += float(value) * a * np.sign(a @ (X[cell[:4]].mean(0) - c.mean(0)))
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
    # gravity on every part, and the load case's own loads
    for st, grav in ((steps[0], model.gravity), (steps[1], model.load_cases[0].gravity)):
        (g,) = [b for b in st if b[0] == "DLOAD"]
        assert sorted(r[0] for r in g[2]) == sorted(p.name for p in model.parts)
        for r in g[2]:
            assert r[1] == "GRAV"
            np.testing.assert_allclose(
                float(r[2]) * np.array([float(x) for x in r[3:6]]), grav.acceleration, rtol=1e-15
            )
    (c1,) = [b for b in steps[1] if b[0] == "CLOAD"]
    assert {(int(n), int(d), float(v)) for n, d, v in c1[2]} == {(tip, 2, 7.0), (tip, 6, 11.0)}


def test_couplings_connectors_and_ties_read_back(rich):
    model, _, blocks, _ = rich
    X = model.points
    surf = {b[1]["NAME"]: b for b in keyword(blocks, "SURFACE", TYPE="NODE")}
    nsets = {b[1]["NSET"]: id_set(b) for b in keyword(blocks, "NSET")}
    cpl = keyword(blocks, "COUPLING")
    assert len(cpl) == 4
    by_ref = {int(b[1]["REF NODE"]): b for b in cpl}
    for kc in model.kinematic_couplings:
        b = by_ref[kc.reference + 1]
        s = surf[b[1]["SURFACE"]]
        nodes = set().union(*(nsets[r[0]] for r in s[2]))
        assert nodes == set((kc.nodes + 1).tolist())
        kin = blocks[blocks.index(b) + 1]
        assert kin[0] == "KINEMATIC"
        dofs = {d for a, z in kin[2] for d in range(int(a), int(z) + 1)}
        assert dofs == {c + 1 for c in kc.components}
    for dc in model.distributing_couplings:
        b = by_ref[dc.reference + 1]
        s = surf[b[1]["SURFACE"]]
        got = {int(n): float(w) for n, w in s[2]}
        assert got == dict(zip((dc.nodes + 1).tolist(), dc.weights.tolist(), strict=True))
        dist = blocks[blocks.index(b) + 1]
        assert dist[0] == "DISTRIBUTING" and dist[2] == [["1", "6"]]
    # connectors: element ends, connection types (Abaqus connection-type library), frame
    expect = {
        "weld": (["BEAM"], []),
        "pin": (["JOIN", "REVOLUTE"], []),
        "cyl": (["SLOT", "REVOLUTE"], []),
        "slide": (["SLOT", "ALIGN"], []),
        "cross": (["JOIN", "UNIVERSAL"], []),
        "ball": (["JOIN", "CARDAN"], []),
        "bush": (["CARTESIAN", "ALIGN"], [1, 3]),  # uy sprung: ux, uz rigid
        "arm": (["CARTESIAN", "REVOLUTE"], [1, 2, 3]),  # JOIN cannot hold b 5 mm off a
    }
    orient = {
        b[1]["NAME"]: np.array([float(x) for x in b[2][0]]) for b in keyword(blocks, "ORIENTATION")
    }
    behav = {}
    for i, b in enumerate(blocks):
        if b[0] == "CONNECTOR BEHAVIOR":
            el, rig = {}, []
            for bb in blocks[i + 1 :]:
                if bb[0] != "CONNECTOR ELASTICITY":
                    break
                if "RIGID" in bb[1]:
                    rig = [int(x) for x in bb[2][0]]
                else:
                    el[int(bb[1]["COMPONENT"])] = float(bb[2][0][0])
            behav[b[1]["NAME"]] = (el, rig)
    conn_el = {
        b[1]["ELSET"]: [int(x) for x in b[2][0]] for b in keyword(blocks, "ELEMENT", TYPE="CONN3D2")
    }
    secs = keyword(blocks, "CONNECTOR SECTION")
    assert len(secs) == len(model.connectors)
    for c, sec in zip(model.connectors, secs, strict=True):
        types, rigid = expect[c.name]
        assert sec[2][0] == types
        assert conn_el[sec[1]["ELSET"]][1:] == [c.a + 1, c.b + 1]
        e1, e2 = orient[sec[2][1][0]][:3], orient[sec[2][1][0]][3:]
        R = connector_frame(c.axis, c.axis_b)
        np.testing.assert_allclose(e1, R[:, 0], atol=1e-15)  # local 1 = the joint's axis
        assert abs(e1 @ e2) < 1e-15
        e3 = np.cross(e1, e2)
        if types[-1] == "UNIVERSAL":  # free about e1 and e3 = the second axis (axis_b)
            np.testing.assert_allclose(e3, R[:, 1], atol=1e-15)
        el, rig = behav.get(sec[1].get("BEHAVIOR"), ({}, []))
        assert sorted(rig) == rigid
        axes = {1: e1, 2: e2, 3: e3, 4: e1, 5: e2, 6: e3}
        for comp, k in c.stiffness.items():  # the component along our local axis
            i = "uxuyuzrxryrz".index(comp) // 2
            (n,) = [n for n in el if (n > 3) == (i > 2) and abs(axes[n] @ R[:, i % 3]) > 0.999]
            assert el[n] == k
    # the tie: one equation per slave component; weights reproduce the slave's position
    (eqb,) = keyword(blocks, "EQUATION")
    eqs = equations(eqb)
    t = model.ties[0]
    assert len(eqs) == 3 * t.slave.size
    assert {e[0][0] for e in eqs} == set((t.slave + 1).tolist())
    for e in eqs:
        (s, d, one), rest = e[0], e[1:]
        assert one == 1.0 and all(dd == d for _, dd, _ in rest)
        w = -np.array([c for *_, c in rest])
        m = np.array([n for n, *_ in rest]) - 1
        assert abs(w.sum() - 1.0) < 1e-13
        np.testing.assert_allclose(w @ X[m], X[s - 1], rtol=0, atol=1e-12)


def test_labels_follow_abaqus_rules():
    from fem.export.text import Labels, real

    lab = Labels()
    a = lab.label("NSET", "q1@carriage_1.zone")
    b = lab.label("NSET", "Q1@CARRIAGE_1 ZONE")  # the same label after sanitising, any case
    c = lab.label("NSET", "9" + "x" * 100)
    assert a == "q1_carriage_1_zone" and b.upper() != a.upper() and b.endswith("_2")
    assert len(c) <= 80 and c[0].isalpha() and lab.label("NSET", "q1@carriage_1.zone") == a
    for v in (0.1, 1e-05, 1e22, -3.552713678800501e-15, 123456789.123456789):
        assert float(real(v)) == v and "." in real(v)  # exact, always with a decimal point
        short = real(v, 20)
        assert len(short) <= 20 and abs(float(short) - v) <= 1e-13 * abs(v)


# --- CalculiX: the engine's constraints as equations, solved by ccx ----------------------

BAR_GEO = """\
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 60, 10, 10};
Physical Volume("bar") = {1};
Physical Surface("root") = {1};
Physical Surface("end") = {2};
Physical Surface("side") = {3};
Physical Surface("top") = {6};
"""

TET4_CASE = """\
name: export_tet4
mesh: {file: bar.geo, order: 1, size: 2}
parts: [{name: bar, cells: bar, material: steel-s355}]
reference_points:
  - {name: cap, at: [60, 5, 5]}
  - {name: ground, at: [60, 5, 5]}
couplings:
  - {name: cap, type: kinematic, reference: cap, nodes: end}
connectors:
  - {name: bush, type: lock, a: ground, b: cap, axis: [1, 1, 0],
     stiffness: {ux: 2.0e3, uy: 3.0e3, uz: 4.0e3, rx: 1.0e6, ry: 2.0e6, rz: 3.0e6}}
supports:
  - {name: root, nodes: root, fix: [uy, uz], prescribed: {ux: 0.001}}
  - {name: ground, reference: ground, fix: [ux, uy, uz, rx, ry, rz]}
loads:
  - {name: tip force, type: force, reference: cap, total: [10, -20, -100]}
  - {name: tip moment, type: moment, reference: cap, total: [1000, -500, 2000]}
  - {name: squeeze, type: pressure, facets: side, value: 0.5}
  - {name: drag, type: traction, facets: top, total: [5, 0, -30]}
  - {type: gravity, acceleration: [0, 0, -9810]}
load_cases:
  - {name: twist, loads: [{type: moment, reference: cap, total: [5000, 0, 0]}]}
output: {tip: cap, images: false}
"""

TET10_CASE = """\
name: export_tet10
mesh: {file: hinge_pair.geo, order: 2, size: 5}
parts:
  - {name: A, cells: A, material: steel-s355}
  - {name: B, cells: B, material: aluminium-6061-t6}
reference_points:
  - {name: ra, at: [50, 5, 5]}
  - {name: rb, at: [50, 5, 5]}
couplings:
  - {name: ca, type: distributing, reference: ra, nodes: a_end}
  - {name: cb, type: distributing, reference: rb, nodes: b_start, weighting: area}
connectors:
  - {name: J, type: hinge, a: ra, b: rb, axis: [0, 1, 0], stiffness: {rx: 1.0e7}}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip load, type: force, nodes: tip, total: [20, 10, -100]}
output: {tip: tip, images: false}
"""


def _case(tmp_path: Path, case: str, geo_name: str, geo: str) -> Path:
    (tmp_path / geo_name).write_text(geo)
    path = tmp_path / "case.yaml"
    path.write_text(case)
    return path


def _dat_blocks(path: Path) -> list[dict[int, np.ndarray]]:
    """``displacements`` blocks of a ccx .dat file: {node: (ux, uy, uz)} per step."""
    out: list = []
    for line in path.read_text().splitlines():
        if line.strip().startswith("displacements"):
            out.append({})
            continue
        f = line.split()
        if out and len(f) == 4 and f[0].isdigit():
            out[-1][int(f[0])] = np.array([float(x) for x in f[1:]])
    return out


ROTATION_NODE = re.compile(r"^\*\* +node (\d+)(?: \('[^']*'\))?: rotations on node (\d+)$")


def _deck_values(deck: str, sol) -> tuple[dict, dict]:
    """The deck's unknowns from the engine's solution: ``{(node id, dof): value}`` for the
    model's nodes (DOFs 1-3) and the rotation nodes (DOFs 1-3 = rx ry rz of their node,
    read from the deck's own mapping comments), and that mapping."""
    val = {}
    for i, u in enumerate(sol.displacement):
        for d in range(3):
            val[(i + 1, d + 1)] = u[d]
    rot = {}
    for line in deck.splitlines():
        m = ROTATION_NODE.match(line)
        if m:
            owner, node = int(m[1]), int(m[2])
            rot[node] = owner
            for d in range(3):
                val[(node, d + 1)] = sol.rotation[owner - 1, d]
    return val, rot


def _solve_and_compare(tmp_path: Path, case_path: Path) -> dict:
    """Export the case to CalculiX; check the deck's equations and prescribed values
    against the engine's solution; solve it with ccx (when present) and compare."""
    case = api.load(case_path)
    prep = case.prepare()
    return _compare(tmp_path, prep.model, case.run(stresses=False).solution, prep.name)


def _compare(tmp_path: Path, model: Model, sol, name: str) -> dict:
    """:func:`_solve_and_compare` for a model and the engine's solution of it."""
    out = tmp_path / "model.inp"
    summary = export_model(model, out, "calculix", heading=name)
    assert summary.warnings == ()
    deck = out.read_text()
    blocks = parse(deck)
    val, rot = _deck_values(deck, sol)
    n = sol.displacement.shape[0]
    scale = max(
        np.abs(sol.displacement).max(),
        60 * np.abs(sol.rotation[np.isfinite(sol.rotation)]).max(initial=0.0),
    )
    consts = {}
    for b in keyword(blocks, "BOUNDARY"):
        for node, a, z, v in b[2]:
            for d in range(int(a), int(z) + 1):
                if (int(node), d) in val:
                    assert abs(val[(int(node), d)] - float(v)) <= 1e-14 * scale
                else:
                    consts[(int(node), d)] = float(v)  # constant, spring or aux nodes
    worst, n_eq = 0.0, 0
    for b in keyword(blocks, "EQUATION"):
        for terms in equations(b):
            if (terms[0][0], terms[0][1]) not in val:
                continue  # a spring node: the equation defines it
            r = sum(
                c * (val.get((nd, d)) if (nd, d) in val else consts[(nd, d)]) for nd, d, c in terms
            )
            worst, n_eq = max(worst, abs(r)), n_eq + 1
    assert n_eq > 0 and worst <= 1e-12 * scale, (worst, scale)
    out_info = {"equations": n_eq, "residual": worst / scale, "ccx": None, "model": model}
    if CCX is None:
        return out_info
    run = subprocess.run(
        [CCX, "-i", out.stem],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )
    dat = _dat_blocks(out.with_suffix(".dat"))
    assert dat, run.stdout[-2000:]
    sols = [(sol.displacement, sol.rotation)]
    sols += [(lc.displacement, lc.rotation) for lc in sol.load_cases.values()]
    assert len(dat) == len(sols)
    diffs = []
    for block, (u, r) in zip(dat, sols, strict=True):
        got = np.array([block[i + 1] for i in range(n)])
        ok = np.isfinite(u).all(axis=1)
        diffs.append(np.abs(got[ok] - u[ok]).max() / np.abs(u[ok]).max())
        if rot:  # the rotation nodes carry the reference points' rotations
            rr = np.array([block[node] for node in rot])
            want = np.array([r[owner - 1] for owner in rot.values()])
            diffs.append(np.abs(rr - want).max() / np.abs(want).max())
    out_info["ccx"] = max(diffs)
    assert max(diffs) <= 1e-6, diffs
    return out_info


def test_calculix_tet4_kinematic_coupling_springs_and_loads(tmp_path):
    info = _solve_and_compare(tmp_path, _case(tmp_path, TET4_CASE, "bar.geo", BAR_GEO))
    # every translation of the coupled face's nodes (solid nodes: no rotations)
    assert info["equations"] == 3 * info["model"].node_sets["end"].size
    print(f"TET4: ccx vs engine {info['ccx']}, equation residual {info['residual']:.1e}")


def test_calculix_refuses_prescribed_values_through_equations(tmp_path):
    """A non-zero support on a coupled node is an equation with a constant (the engine
    writes the support in the coupling's masters).  ccx 2.20 mis-solves such chained
    equations (measured: 10-30 % off, with a higher potential energy than the engine's),
    so the export refuses it; with ``approximate`` the deck is written, and its equations
    still hold exactly for the engine's solution."""
    from dataclasses import replace

    from fem.errors import InputError
    from fem.solve.analysis import analyse

    model = api.load(_case(tmp_path, TET4_CASE, "bar.geo", BAR_GEO)).prepare().model
    node = int(model.node_sets["end"][0])
    nudge = Support("nudge", np.array([node]), (0,), (0.002,))
    model = replace(model, supports=(*model.supports, nudge))
    out = tmp_path / "nudge.inp"
    with pytest.raises(InputError, match="'nudge'"):
        export_model(model, out, "calculix")
    assert not out.exists()
    summary = export_model(model, out, "calculix", approximate=True)
    assert any("'nudge'" in w for w in summary.warnings)
    deck = out.read_text()
    assert "constant node: u1 = 1" in deck
    val, _ = _deck_values(deck, analyse(model))
    const = {(i, 1): 1.0 for i in _const_nodes(parse(deck))}
    worst = max(
        abs(sum(c * {**val, **const}[(nd, d)] for nd, d, c in terms))
        for b in keyword(parse(deck), "EQUATION")
        for terms in equations(b)
        if (terms[0][0], terms[0][1]) in val
    )
    assert worst <= 1e-15, worst


def _const_nodes(blocks) -> list[int]:
    """Nodes held at 1 in DOF 1 and 0 in DOFs 2-3 (the deck's constant node)."""
    ones = {
        int(r[0])
        for b in keyword(blocks, "BOUNDARY")
        for r in b[2]
        if r[1:3] == ["1", "1"] and float(r[3]) == 1.0
    }
    return sorted(ones)


def test_calculix_tet10_distributing_couplings_and_sprung_hinge(tmp_path):
    geo = (Path(__file__).parents[1] / "cases/verification/hinge_pair.geo").read_text()
    info = _solve_and_compare(tmp_path, _case(tmp_path, TET10_CASE, "hinge_pair.geo", geo))
    assert info["equations"] == 6 + 6 + 5  # two RBE3 references, the hinge's locked five
    print(f"TET10: ccx vs engine {info['ccx']}, equation residual {info['residual']:.1e}")


def test_calculix_point_mass_under_gravity(tmp_path):
    """A point mass on the coupled reference point (``*MASS`` on a ``MASS`` element):
    ccx computes its weight under GRAV itself, and the displacements match the engine's
    (1e-6, as above).  The mass, 0.05 t, weighs 490 N against the 100 N tip force."""
    case = TET4_CASE.replace(
        "loads:\n", "point_masses:\n  - {name: motor, reference: cap, mass: 0.05}\nloads:\n", 1
    )
    info = _solve_and_compare(tmp_path, _case(tmp_path, case, "bar.geo", BAR_GEO))
    blocks = parse((tmp_path / "model.inp").read_text())
    (el,) = keyword(blocks, "ELEMENT", TYPE="MASS")
    assert int(el[2][0][1]) == info["model"].reference_points["cap"] + 1
    (ms,) = keyword(blocks, "MASS", ELSET=el[1]["ELSET"])
    assert float(ms[2][0][0]) == 0.05
    grav = [r for b in keyword(blocks, "DLOAD") for r in b[2] if r[1] == "GRAV"]
    assert el[1]["ELSET"] in {r[0] for r in grav}


def test_rotary_inertia_in_abaqus_and_its_warning_for_calculix(tmp_path):
    """Abaqus: ``ROTARYI`` + ``*ROTARY INERTIA`` (I11, I22, I33, I12, I13, I23 in global
    axes); CalculiX has no such element: the deck says so and keeps the mass."""
    case = TET4_CASE.replace(
        "loads:\n",
        "point_masses:\n  - {name: drive, reference: cap, mass: 0.002, inertia: [3, 4, 5]}\n"
        "loads:\n",
        1,
    )
    model = api.load(_case(tmp_path, case, "bar.geo", BAR_GEO)).prepare().model
    deck, summary = deck_text(model, "abaqus")
    blocks = parse(deck)
    (ri,) = keyword(blocks, "ELEMENT", TYPE="ROTARYI")
    assert int(ri[2][0][1]) == model.reference_points["cap"] + 1
    (rv,) = keyword(blocks, "ROTARY INERTIA", ELSET=ri[1]["ELSET"])
    assert [float(x) for x in rv[2][0]] == [3.0, 4.0, 5.0, 0.0, 0.0, 0.0]
    ids = [int(r[0]) for b in keyword(blocks, "ELEMENT") for r in b[2]]
    assert len(ids) == len(set(ids))  # the mass elements take fresh element ids
    assert not any("inertia" in w for w in summary.warnings)
    deck, summary = deck_text(model, "calculix")
    assert keyword(parse(deck), "ELEMENT", TYPE="MASS")
    assert not keyword(parse(deck), "ELEMENT", TYPE="ROTARYI")
    assert any("rotary inertia of point mass(es) 'drive'" in w for w in summary.warnings)


TIE_GEO = """\
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 50, 10, 10};
Box(2) = {50, 2, 2, 40, 6, 6};
Physical Volume("A") = {1};
Physical Volume("B") = {2};
Physical Surface("root") = {1};
Physical Surface("a_end") = {2};
Physical Surface("b_start") = {7};
Physical Surface("tip") = {8};
"""

TIE_CASE = """\
name: export_tie
mesh: {file: tie.geo, order: 2, size: 4}
parts:
  - {name: A, cells: A, material: steel-s355}
  - {name: B, cells: B, material: steel-s355}
ties:
  - {name: glue, slave: b_start, master: a_end}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip load, type: force, nodes: tip, total: [30, -10, -50]}
"""


@pytest.mark.skipif(
    not hasattr(ties, "tie_rows"), reason="the engine does not eliminate ties yet (tie_rows)"
)
def test_calculix_tet10_tie_between_non_matching_meshes(tmp_path):
    info = _solve_and_compare(tmp_path, _case(tmp_path, TIE_CASE, "tie.geo", TIE_GEO))
    assert info["equations"] == 3 * info["model"].node_sets["b_start"].size
    print(f"tie: ccx vs engine {info['ccx']}, equation residual {info['residual']:.1e}")


# --- refusal, approximation and the CLI --------------------------------------------------

PLATE_CASE = """name: export_plate
mesh: {file: plate.geo, order: 1, size: 10}
parts:
  - {name: plate, cells: plate, material: steel-s355, thickness: 1}
supports:
  - {name: edges, nodes: edges, fix: [ux, uy, uz]}
loads:
  - {name: q, type: pressure, facets: plate, value: 0.01}
"""


def test_calculix_refuses_shells_unless_approximate(tmp_path, capsys):
    geo = (Path(__file__).parents[1] / "cases/verification/plate.geo").read_text()
    case = _case(tmp_path, PLATE_CASE, "plate.geo", geo)
    out = tmp_path / "plate.ccx.inp"
    assert export_main([str(case), str(out)]) == 2  # CalculiX from the suffix
    err = capsys.readouterr().err
    assert "'plate' (tri3)" in err and "--approximate" in err
    assert not out.exists() and list(tmp_path.glob("*.tmp")) == []
    assert export_main([str(case), str(out), "--approximate"]) == 0
    err = capsys.readouterr().err
    assert "warning: part 'plate' (tri3)" in err
    deck = out.read_text()
    assert "** WARNING: part 'plate' (tri3)" in deck
    blocks = parse(deck)
    (sh,) = keyword(blocks, "SHELL SECTION", ELSET="plate")
    assert float(sh[2][0][0]) == 1.0
    # the same case for Abaqus: exact shell section, S3 elements, pressure on SPOS faces
    assert export_main([str(case), str(tmp_path / "plate.inp")]) == 0
    ab = parse((tmp_path / "plate.inp").read_text())
    (el,) = keyword(ab, "ELEMENT", ELSET="plate")
    assert el[1]["TYPE"] == "S3"
    (ds,) = keyword(ab, "DSLOAD")
    assert ds[2][0][1:] == ["P", "0.01"]


def test_cli_writes_and_refuses_bad_input(tmp_path, capsys):
    case = _case(tmp_path, TET4_CASE, "bar.geo", BAR_GEO)
    out = tmp_path / "bar.inp"
    assert export_main([str(case), str(out), "--set", "mesh.size=5"]) == 0
    assert out.exists() and out.read_text().startswith("*HEADING\nexport_tet4")
    head = capsys.readouterr().out
    assert "wrote" in head and "(abaqus)" in head and "1 kinematic couplings" in head
    bad = tmp_path / "bad.yaml"
    bad.write_text(TET4_CASE.replace("nodes: end}", "nodes: nowhere}"))
    out2 = tmp_path / "bad.inp"
    assert export_main([str(bad), str(out2)]) == 2
    assert "no node set named 'nowhere'" in capsys.readouterr().err
    assert not out2.exists() and list(tmp_path.glob("*.tmp")) == []
    assert export_main([str(case), str(out2), "--set", "mesh.nope=1"]) == 2
    assert not out2.exists()
