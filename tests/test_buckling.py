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
from pathlib import Path

import meshio
import numpy as np
import pytest
from helpers import box_tet4, grid, material, run_ccx, to_tet10

from fem.case.schema import StepSpec
from fem.elements.geometric import shell_geometric_stiffness, solid_geometric_stiffness
from fem.elements.sections import circle
from fem.elements.shell import shell_frames
from fem.elements.solid import geometry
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


def simply_supported_plate(n: int, a: float = 100.0, t: float = 1.0, P: float = 100.0):
    """A square plate, n × n grid of DKT/Allman triangles, simply supported on all four
    edges (w = 0 and the rotation about the edge fixed, as the hard support of
    ``tests/test_shell.py``), compressed along x by P N spread uniformly over the edge
    x = a (u = 0 on x = 0, v = 0 at one corner: the membrane state is exactly uniform,
    ``N_xx = −P/a``).  Returns the model and the plate's ``D``."""
    pts, tris = grid(n, n, a, a)
    x, y = pts[:, 0], pts[:, 1]
    on_x = np.flatnonzero((x == 0) | (x == a))
    on_y = np.flatnonzero((y == 0) | (y == a))
    right = np.flatnonzero(x == a)
    share = np.where((y[right] == 0) | (y[right] == a), 0.5, 1.0) / n  # tributary lengths
    loads = tuple(
        NodalLoad(f"p{k}", np.array([node]), np.array([-P * w, 0, 0, 0, 0, 0]))
        for k, (node, w) in enumerate(zip(right, share, strict=True))
    )
    supports = (
        Support("w", np.union1d(on_x, on_y), (2,), (0.0,)),
        Support("rx", on_x, (3,), (0.0,)),
        Support("ry", on_y, (4,), (0.0,)),
        Support("u", np.flatnonzero(x == 0), (0,), (0.0,)),
        Support("v", np.flatnonzero((x == 0) & (y == 0)), (1,), (0.0,)),
    )
    part = Part("plate", "tri3", tris, MAT, thickness=t)
    return Model(pts, (part,), supports=supports, loads=loads), MAT.E * t**3 / (
        12 * (1 - MAT.nu**2)
    )


def test_simply_supported_plate_buckles_at_the_classical_load():
    """``N_cr = k π² D / b²`` with ``k = (m b/a + a/(m b))²``: 4 for one half-wave on the
    square plate, 6.25 for two (Timoshenko & Gere §9.2).  Measured on 16 × 16: +1.1e-4
    and +6.2e-3 (the second mode has half the wavelength); the fundamental is held to
    1e-3 (the issue asks 1 %), the overtone to 1 %."""
    a, P = 100.0, 100.0
    model, D = simply_supported_plate(16, a=a, P=P)
    bs = buckling(model, modes=2)
    ncr = np.array([4.0, 6.25]) * math.pi**2 * D / a**2
    assert bs.factors[0] * P / a == pytest.approx(ncr[0], rel=1e-3)
    assert bs.factors[1] * P / a == pytest.approx(ncr[1], rel=1e-2)
    # the fundamental mode is sin(πx/a) sin(πy/a)
    x, y = model.points[:, 0], model.points[:, 1]
    w = bs.modes[0, :, 2] / bs.modes[0, np.argmax(np.abs(bs.modes[0, :, 2])), 2]
    assert w == pytest.approx(np.sin(math.pi * x / a) * np.sin(math.pi * y / a), abs=2e-3)
    assert np.all(bs.residuals < 1e-8)


def test_plate_buckling_load_converges_as_h_squared():
    """The linear interpolation of the deflection in K_σ converges as h².  The overtone
    (two half-waves, k = 6.25) shows it cleanly: errors +7.8e-2, +2.3e-2, +6.1e-3 at 4,
    8, 16 elements per side (slopes 1.77, 1.92).  The fundamental's error changes sign
    (−1.5e-2, −8.4e-4, +1.1e-4) where the DKT's own error, of the other sign, takes
    over, so it gives no clean slope.  Held: the 8 → 16 slope within 0.2 of 2."""
    a, P = 100.0, 100.0
    errs = []
    for n in (8, 16):
        model, D = simply_supported_plate(n, a=a, P=P)
        factor = buckling(model, modes=2).factors[1]
        errs.append(factor * P / a / (6.25 * math.pi**2 * D / a**2) - 1)
    rate = math.log(errs[0] / errs[1]) / math.log(2.0)
    assert rate == pytest.approx(2.0, abs=0.2), errs


def test_shell_geometric_stiffness_is_the_initial_stress_work():
    """On a linear field u = G x (x in the element's plane, G any 3 × 3), the work
    ``uᵀ K_σ u`` equals ``A Σ_k (G_k · N · G_k)`` with G_k the in-plane gradient of
    component k, for a tilted triangle and a full membrane force N."""
    rng = np.random.default_rng(3)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    X = (np.array([[0.0, 0, 0], [3, 0.5, 0], [1, 2.5, 0]]) @ Q.T)[None]
    N = np.array([[[2.0, -0.7], [-0.7, 1.3]]])
    Gm = rng.normal(size=(3, 3))
    u = np.zeros((3, 6))
    u[:, :3] = X[0] @ Gm.T
    kg = shell_geometric_stiffness(X, N)[0]
    R = shell_frames(X)[0]
    G_loc = Gm @ R[:2].T  # (3 components, 2 local in-plane directions)
    area = 0.5 * np.linalg.norm(np.cross(X[0, 1] - X[0, 0], X[0, 2] - X[0, 0]))
    expect = area * np.einsum("ki,ij,kj->", G_loc, N[0], G_loc)
    assert u.ravel() @ kg @ u.ravel() == pytest.approx(expect, rel=1e-12)
    assert np.allclose(kg, kg.T)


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


def test_a_plate_bent_by_pressure_has_nothing_to_buckle(tmp_path):
    """The verification plate (in-plane edges held, pressure across): its preload has no
    membrane force, so K_σ is zero and there is no factor, a warning instead of ARPACK's
    zero-start-vector error; the buckling step's own default of 5 modes applies when the
    step names none (the case is frozen once validated: the default is set before)."""
    case = Path(__file__).resolve().parents[1] / "cases" / "verification" / "plate.yaml"
    out = tmp_path / "out"
    assert main([str(case), "--set", "step.type=buckling", "--out", str(out), "--quiet"]) == 0
    res = jsonio.loads_strict((out / "results.json").read_text())
    assert res["buckling_factors"] == [] and res["lowest_buckling_factor"] is None
    assert any("stress none" in w for w in res["warnings"])
    assert StepSpec(type="buckling").modes == 5 and StepSpec(type="frequency").modes == 10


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
