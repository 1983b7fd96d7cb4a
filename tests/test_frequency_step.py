"""The frequency step from a case file (issue 13, item 2): ``step: {type: frequency}``.

References: Euler–Bernoulli cantilever frequencies of a slender beam (β_n L = 1.87510,
4.69409; L/h = 100, so shear and rotary inertia move them by ~1e-4), √(k/m) of a tip
mass on a nearly massless Timoshenko cantilever (k = 1/(L³/3EI + L/(κGA)), the element's
exact static tip stiffness), the weight of a point mass in a static step, and the six
rigid-body modes of an unsupported bar.
"""

from __future__ import annotations

import math
import textwrap

import pytest

from fem.output import jsonio
from fem.run import main
from materials import get_material

L, B = 1000.0, 10.0  # mm: a 1000 x 10 x 10 steel bar


def write_case(tmp_path, extra: str = "", supports: bool = True, material: str = "steel-s355"):
    (tmp_path / "bar.geo").write_text(
        f"Point(1) = {{0, 0, 0}};\nPoint(2) = {{{L}, 0, 0}};\nLine(1) = {{1, 2}};\n"
        'Physical Curve("bar") = {1};\nPhysical Point("root") = {1};\n'
        'Physical Point("tip") = {2};\n'
    )
    sup = "supports:\n  - {name: root, nodes: root, fix: [ux, uy, uz, rx, ry, rz]}\n"
    (tmp_path / "bar.yaml").write_text(
        textwrap.dedent(
            f"""\
            name: bar
            mesh: {{file: bar.geo, order: 1, size: 25}}
            parts:
              - {{name: bar, cells: bar, material: {material},
                 section: {{type: rectangle, width: {B}, height: {B}}}, orientation: [0, 1, 0]}}
            """
        )
        + (sup if supports else "")
        + extra
    )
    return tmp_path / "bar.yaml"


def run(tmp_path, case, *args) -> dict:
    out = tmp_path / "out"
    assert main([str(case), "--out", str(out), "--quiet", *args]) == 0
    return jsonio.loads_strict((out / "results.json").read_text())


def test_slender_cantilever_against_euler_bernoulli(tmp_path):
    """40 elements: discretisation (βh/L)⁴/1440 ~ 1e-8, shear and rotary inertia at
    L/h = 100 ~ 1e-4: within 1e-3 of Euler–Bernoulli for the first two bending pairs."""
    case = write_case(tmp_path, "step: {type: frequency, modes: 4}\n")
    res = run(tmp_path, case, "--set", "output.images=false")
    mat = get_material("steel-s355")
    EI, rhoA = mat.E * B**4 / 12, mat.density * B * B
    eb = [bl**2 / (2 * math.pi * L**2) * math.sqrt(EI / rhoA) for bl in (1.87510, 4.69409)]
    f = res["frequencies_Hz"]
    assert res["step"] == "frequency" and res["zero_modes"] == 0 and len(f) == 4
    for got, ref in zip(f, [eb[0], eb[0], eb[1], eb[1]], strict=True):  # square: pairs
        assert got == pytest.approx(ref, rel=1e-3)
    # the first pair's effective mass: the continuum's 61.3 % in y and z between them
    m1, m2 = res["modes"][0]["effective_mass_fraction"], res["modes"][1]["effective_mass_fraction"]
    assert m1["y"] + m2["y"] == pytest.approx(0.6131, abs=2e-3)
    assert m1["z"] + m2["z"] == pytest.approx(0.6131, abs=2e-3)
    assert res["total_mass_tonne"] == pytest.approx(rhoA * L, rel=1e-12)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "Frequencies and effective masses" in report


def test_tip_point_mass_on_a_light_beam_is_sqrt_k_over_m(tmp_path):
    """A 2 kg tip mass on a beam 1e6 times lighter: ω = √(k/m) with the Timoshenko tip
    stiffness; the beam's own mass shifts it by ~0.24 × 1e-6 / 2 (Rayleigh)."""
    rho = 7.85e-15  # tonne/mm³: the steel bar weighs 7.85e-10 t against the 2e-3 t mass
    mat = f"{{E: 210000, nu: 0.3, density: {rho:g}, yield: 355}}"
    extra = "point_masses:\n  - {name: motor, reference: tip, mass: 0.002}\n"
    case = write_case(tmp_path, extra + "step: {type: frequency, modes: 2}\n", material=mat)
    res = run(tmp_path, case, "--set", "output.images=false")
    E, nu = 210000.0, 0.3
    G, Iy, A = E / (2 * (1 + nu)), B**4 / 12, B * B
    kappa = 10 * (1 + nu) / (12 + 11 * nu)  # Cowper, rectangle (the section's own)
    k = 1 / (L**3 / (3 * E * Iy) + L / (kappa * G * A))
    f = math.sqrt(k / 0.002) / (2 * math.pi)
    assert res["frequencies_Hz"][0] == pytest.approx(f, rel=1e-6)


def test_gravity_acts_on_point_masses_in_a_static_step(tmp_path):
    """The reaction of a static step balances the bar's weight plus the point mass's."""
    extra = (
        "point_masses:\n  - {name: motor, reference: tip, mass: 0.002}\n"
        "loads:\n  - {type: gravity, acceleration: [0, 0, -9810]}\n"
        "output: {images: false}\n"
    )
    res = run(tmp_path, write_case(tmp_path, extra))
    mat = get_material("steel-s355")
    weight = (mat.density * B * B * L + 0.002) * 9810.0
    assert res["reaction_sum_N"][2] == pytest.approx(weight, rel=1e-8)  # measured 2.5e-10


def test_unsupported_bar_reports_six_named_zero_modes(tmp_path):
    case = write_case(tmp_path, "step: {type: frequency, modes: 8}\n", supports=False)
    res = run(tmp_path, case, "--set", "output.images=false")
    assert res["zero_modes"] == 6
    zero = [m for m in res["modes"] if m["zero"]]
    assert all(m["frequency_Hz"] < 1e-3 * res["frequencies_Hz"][6] for m in zero)
    assert all("'bar'" in m["description"] for m in zero)
    # the first elastic pair: free-free β L = 4.73004
    mat = get_material("steel-s355")
    ref = 4.73004**2 / (2 * math.pi * L**2) * math.sqrt(mat.E * B**4 / 12 / (mat.density * B * B))
    assert res["frequencies_Hz"][6] == pytest.approx(ref, rel=1e-3)


def test_modes_on_a_static_step_is_a_schema_error(tmp_path, capsys):
    case = write_case(tmp_path, "step: {modes: 4}\n")
    assert main([str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "modes applies to a frequency or buckling step" in err and "bar.yaml:" in err


def test_loads_in_a_frequency_step_are_named_unused(tmp_path):
    extra = (
        "loads:\n  - {type: force, nodes: tip, total: [0, 0, -10]}\n"
        "step: {type: frequency, modes: 2}\n"
    )
    res = run(tmp_path, write_case(tmp_path, extra), "--set", "output.images=false")
    assert any("loads are not used" in w for w in res["warnings"])
