"""Linear buckling (fem/solve/buckling.py, fem/elements/geometric.py) against Euler.

A pinned–pinned column of length L under an axial force P buckles at
P_E = π² E I / L² (mode k at k² P_E, a half-sine of k half-waves).  Shear flexibility
lowers it to P_E / (1 + P_E / (k_s G A)) (Engesser; Timoshenko & Gere, *Theory of
Elastic Stability*, §2.19): 2e-5 for the beam column below, 1.6e-3 for the solid one.
The issue asks for 1 %; the beam, with its cubic geometric stiffness, converges as h⁴
and is held to 1e-4 at 20 elements; the TET10 column to 1 % of Engesser's value.
"""

from __future__ import annotations

import math
import re
import shutil

import meshio
import numpy as np
import pytest
from helpers import box_tet4, material, run_ccx, to_tet10

from fem.elements.geometric import solid_geometric_stiffness
from fem.elements.sections import circle
from fem.elements.solid import geometry
from fem.errors import InputError
from fem.export.deck import export_model
from fem.model import Gravity, KinematicCoupling, Model, NodalLoad, Part, Support
from fem.output import jsonio
from fem.run import main
from fem.solve.buckling import buckling
from materials import get_material

MAT = material()
G = MAT.E / (2 * (1 + MAT.nu))


def beam_column(n_el: int = 20, L: float = 1000.0, d: float = 20.0, load: float = -1.0):
    z = np.linspace(0.0, L, n_el + 1)
    pts = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    cells = np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)])
    sec = circle(d, MAT.nu)
    part = Part("column", "beam2", cells, MAT, section=sec, orientation=np.array([1.0, 0, 0]))
    return Model(
        pts,
        (part,),
        supports=(
            Support("pin", np.array([0]), (0, 1, 2, 5), (0.0,) * 4),  # rz: no twist
            Support("roller", np.array([n_el]), (0, 1), (0.0, 0.0)),
        ),
        loads=(NodalLoad("P", np.array([n_el]), np.array([0, 0, load, 0, 0, 0])),),
    ), sec


def test_beam_column_buckles_at_the_euler_load_and_its_overtones():
    model, sec = beam_column()
    bs = buckling(model, modes=4)
    L = 1000.0
    pe = math.pi**2 * MAT.E * sec.Iy / L**2
    # the circle buckles in x and in y at the same load: pairs 1, 1, 4, 4 × P_E
    engesser = [k**2 * pe / (1 + k**2 * pe / (sec.Avy * G)) for k in (1, 1, 2, 2)]
    assert bs.factors == pytest.approx(engesser, rel=1e-4)
    # mode 1 is a half-sine: lateral deflection at mid-height is the largest, ends zero
    u = bs.modes[0, :, :2]
    lateral = np.linalg.norm(u, axis=1)
    z = model.points[:, 2]
    expect = np.abs(np.sin(math.pi * z / L))
    assert lateral / lateral.max() == pytest.approx(expect, abs=1e-3)
    assert np.all(bs.residuals < 1e-8)


def test_tension_does_not_buckle_and_doubling_the_load_halves_the_factor():
    model, _ = beam_column(load=+1.0)
    assert buckling(model, modes=2).factors.size == 0  # a tension field stiffens
    one = buckling(beam_column(load=-1.0)[0], modes=1).factors[0]
    two = buckling(beam_column(load=-2.0)[0], modes=1).factors[0]
    assert two == pytest.approx(one / 2, rel=1e-10)


def test_self_weight_column_against_greenhill():
    """A column clamped at its foot, free at its top, under its own weight only: it
    buckles when the weight q L reaches 7.837 E I / L² (Greenhill 1881; Timoshenko &
    Gere §2.10); the factor multiplies gravity."""
    n, L, d = 40, 2000.0, 10.0
    z = np.linspace(0.0, L, n + 1)
    pts = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    cells = np.column_stack([np.arange(n), np.arange(1, n + 1)])
    sec = circle(d, MAT.nu)
    model = Model(
        pts,
        (Part("c", "beam2", cells, MAT, section=sec, orientation=np.array([1.0, 0, 0])),),
        supports=(Support("clamp", np.array([0]), (0, 1, 2, 3, 4, 5), (0.0,) * 6),),
        gravity=Gravity(np.array([0.0, 0.0, -9810.0])),
    )
    q = MAT.density * sec.A * 9810.0  # N/mm
    critical = 7.837 * MAT.E * sec.Iy / L**3  # q_cr
    lam = buckling(model, modes=1).factors[0]
    assert lam == pytest.approx(critical / q, rel=2e-3)  # 7.837: four digits


def test_solid_geometric_stiffness_is_the_initial_stress_work():
    """uᵀ K_σ u = ∫ σ : (∇u)ᵀ ∇u dV for a linear field u = B x (exact on any mesh):
    for uniform σ that is V · σ_ij (Bᵀ B)_ij."""
    pts, cells = to_tet10(*box_tet4((2, 2, 2), (2.0, 3.0, 4.0), distort=0.2))
    geo = geometry("tet10", pts[cells])
    rng = np.random.default_rng(2)
    s = rng.standard_normal((3, 3))
    sigma = np.broadcast_to(s + s.T, (*geo.dN.shape[:2], 3, 3))
    kg = solid_geometric_stiffness(geo, sigma)
    B = rng.standard_normal((3, 3))
    ue = (pts[cells] @ B.T).reshape(cells.shape[0], -1)
    got = np.einsum("ei,eij,ej->", ue, kg, ue)
    assert got == pytest.approx(24.0 * np.sum((s + s.T) * (B.T @ B)), rel=1e-12)


def pinned_tet10_column(n, b: float, L: float) -> Model:
    """A b × b × L TET10 column of ``n`` cells; each end face kinematically coupled to a
    reference point at its centre (pinned: rotations free, twist held at the foot), 1 N
    down on the head."""
    pts, cells = to_tet10(*box_tet4(n, (b, b, L)))
    m = pts.shape[0]
    foot = np.nonzero(pts[:, 2] < 1e-9)[0]
    head = np.nonzero(pts[:, 2] > L - 1e-9)[0]
    return Model(
        np.vstack([pts, [[b / 2, b / 2, 0.0], [b / 2, b / 2, L]]]),
        (Part("column", "tet10", cells, MAT),),
        reference_points={"foot": m, "head": m + 1},
        supports=(
            Support("pin", np.array([m]), (0, 1, 2, 5), (0.0,) * 4),
            Support("roller", np.array([m + 1]), (0, 1), (0.0, 0.0)),
        ),
        kinematic_couplings=(KinematicCoupling("f", m, foot), KinematicCoupling("h", m + 1, head)),
        loads=(NodalLoad("P", np.array([m + 1]), np.array([0, 0, -1.0, 0, 0, 0])),),
    )


@pytest.mark.parametrize("n", [(3, 3, 60)])
def test_tet10_column_buckles_at_the_euler_load(n):
    """A 10 × 10 × 400 mm TET10 column; each end face kinematically coupled to a
    reference point at its centre (pinned: rotations free, twist held at the foot)."""
    b, L = 10.0, 400.0
    model = pinned_tet10_column(n, b, L)
    bs = buckling(model, modes=2)
    pe = math.pi**2 * MAT.E * b**4 / 12 / L**2
    engesser = pe / (1 + pe / (5 / 6 * G * b * b))
    print(f"TET10 column: λ = {bs.factors}, Engesser {engesser:.2f}, Euler {pe:.2f}")
    # a square buckles in x and in y at the same load
    assert bs.factors == pytest.approx([engesser, engesser], rel=1e-2)


def test_shells_are_refused_with_a_fix():
    pts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    model = Model(
        pts,
        (Part("plate", "tri3", np.array([[0, 1, 2]]), MAT, thickness=1.0),),
        supports=(Support("s", np.array([0, 1]), (0, 1, 2, 3, 4, 5), (0.0,) * 6),),
        loads=(NodalLoad("P", np.array([2]), np.array([0, -1.0, 0, 0, 0, 0])),),
    )
    with pytest.raises(InputError, match="shell"):
        buckling(model, modes=1)


def test_buckling_step_from_a_case_file(tmp_path):
    """``step: {type: buckling}`` on a cantilever column (clamped foot, 1 N down on the
    free top): P_cr = π² E I / (4 L²); results.json, model.vtu with the modes, the report
    and the picture; the loads' own response is the preload."""
    L, B = 1000.0, 10.0
    (tmp_path / "col.geo").write_text(
        f"Point(1) = {{0, 0, 0}};\nPoint(2) = {{0, 0, {L}}};\nLine(1) = {{1, 2}};\n"
        'Physical Curve("col") = {1};\nPhysical Point("foot") = {1};\n'
        'Physical Point("top") = {2};\n'
    )
    (tmp_path / "col.yaml").write_text(
        "name: col\nmesh: {file: col.geo, order: 1, size: 50}\n"
        "parts:\n  - {name: col, cells: col, material: steel-s355,\n"
        f"     section: {{type: rectangle, width: {B}, height: {B}}}, orientation: [1, 0, 0]}}\n"
        "supports:\n  - {name: foot, nodes: foot, fix: [ux, uy, uz, rx, ry, rz]}\n"
        "loads:\n  - {name: P, type: force, nodes: top, total: [0, 0, -1]}\n"
        "step: {type: buckling, modes: 3}\n"
    )
    out = tmp_path / "out"
    assert main([str(tmp_path / "col.yaml"), "--out", str(out), "--quiet"]) == 0
    res = jsonio.loads_strict((out / "results.json").read_text())
    mat = get_material("steel-s355")
    pe = math.pi**2 * mat.E * B**4 / 12 / (4 * L**2)
    assert res["step"] == "buckling" and len(res["buckling_factors"]) == 3
    # 20 elements; the square buckles in x and y at once, then the second mode at 9 P_E
    assert res["buckling_factors"][:2] == pytest.approx([pe, pe], rel=1e-3)
    assert res["lowest_buckling_factor"] == res["buckling_factors"][0]
    assert res["preload"]["residual"] < 1e-10
    vtu = meshio.read(out / "model.vtu")
    assert {"displacement", "buckling_mode_1", "buckling_mode_3"} <= set(vtu.point_data)
    assert (out / "buckling_modes.png").stat().st_size > 1000
    assert "Load factors" in (out / "report.md").read_text()


CCX = shutil.which("ccx")


@pytest.mark.skipif(
    CCX is None, reason="CalculiX (ccx) is not on PATH: apt-get install calculix-ccx"
)
def test_tet10_column_against_calculix_buckle(tmp_path):
    """The pinned TET10 column exported with fem.export (its couplings as ccx equations)
    and solved by ``ccx`` with ``*BUCKLE`` on the same mesh.  Measured agreement 1.2e-5
    (at ccx's default accuracy and at 1e-9 alike; ccx prints 7 digits); the bound is 5e-5.
    The residual difference is not the mesh (same mesh) nor the static preload (the
    export tests agree to 2e-7); where it comes from inside ccx is not established."""

    model = pinned_tet10_column((2, 2, 30), 10.0, 400.0)
    ours = buckling(model, modes=3).factors
    deck = tmp_path / "col.inp"
    export_model(model, deck, "calculix", heading="column")
    text = deck.read_text().replace("*STATIC\n", "*BUCKLE\n3, 1e-9\n")
    deck.write_text(text.replace("*NODE PRINT, NSET=ALL_NODES\nU\n", ""))
    run_ccx(CCX, tmp_path, "col")
    dat = (tmp_path / "col.dat").read_text()
    table = dat[dat.index("B U C K L I N G") :]
    theirs = [float(v) for v in re.findall(r"^\s+\d+\s+([-+.\dE]+)\s*$", table, re.M)][:3]
    assert len(theirs) == 3
    assert ours == pytest.approx(theirs, rel=5e-5)
