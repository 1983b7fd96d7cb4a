"""The 6×6 tip stiffness and load cases on one factorisation (issue 10, items 2–3).

References:
- A prismatic cantilever loaded at its tip: Timoshenko beam theory gives every entry of
  the tip compliance in closed form (axial L/EA; bending L³/3EI + L/(κGA) with the
  rotation coupling L²/2EI; torsion L/GJ; end moments L/EI), and the two-node Timoshenko
  element is exact at its nodes for end loads (docs/beam.md), so the tolerance is
  rounding (1e-9).
- A load case must equal the same loads solved as the case's one step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fem import api
from fem.errors import InputError
from fem.solve import solvers

ROOT = Path(__file__).resolve().parents[1]
BAR = ROOT / "cases/verification/bar_beam.yaml"
SOLID = ROOT / "cases/verification/cantilever.yaml"


def timoshenko_tip_compliance(L, E, G, s) -> np.ndarray:
    """6×6 tip compliance of a cantilever along +x, local y = global y ([u θ] order)."""
    C = np.zeros((6, 6))
    C[0, 0] = L / (E * s.A)
    C[1, 1] = L**3 / (3 * E * s.Iz) + L / (G * s.Avy)
    C[2, 2] = L**3 / (3 * E * s.Iy) + L / (G * s.Avz)
    C[3, 3] = L / (G * s.J)
    C[4, 4] = L / (E * s.Iy)
    C[5, 5] = L / (E * s.Iz)
    # θz = +dv/dx, θy = −dw/dx (right-handed): Fy turns the tip about +z, Fz about −y
    C[5, 1] = C[1, 5] = L**2 / (2 * E * s.Iz)
    C[4, 2] = C[2, 4] = -(L**2) / (2 * E * s.Iy)
    return C


def test_six_by_six_tip_compliance_of_a_cantilever_is_timoshenko():
    res = api.run(BAR)
    part = res.model.parts[0]
    L = float(np.ptp(res.model.points[:, 0]))
    ref = timoshenko_tip_compliance(L, part.material.E, part.material.G, part.section)
    ts = res.tip_stiffness
    assert ts.compliance.shape == (6, 6)
    np.testing.assert_allclose(ts.compliance, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    t = res["tip_stiffness"]
    assert t["symmetry_error"] < 1e-12 and t["positive_definite"]
    assert t["free_components"] == ["ux", "uy", "uz", "rx", "ry", "rz"]
    # the load is −z: along it the stiffness is 1/C_zz, and the paper's |F|/|δ| equals the
    # single-load-case K of the run (its displacement also has no other component here)
    assert t["along_load_N_per_mm"] == pytest.approx(1 / ref[2, 2], rel=1e-9)
    assert t["force_over_displacement_N_per_mm"] == pytest.approx(
        res["stiffness_N_per_mm"], rel=1e-9
    )
    # the lateral directions of a vertical load are x and y: 1/C_xx, 1/C_yy
    assert sorted(t["lateral_N_per_mm"]) == pytest.approx(sorted([1 / ref[0, 0], 1 / ref[1, 1]]))
    # principal translational stiffnesses are those of C_tt⁻¹ (with the tip free to turn)
    np.testing.assert_allclose(
        t["principal_translational_N_per_mm"],
        np.sort(1 / np.linalg.eigvalsh(ref[:3, :3])),  # ascending stiffness
        rtol=1e-9,
    )


def test_tip_stiffness_reproduces_the_single_load_case_k_of_a_robot():
    res = api.load(ROOT / "cases/athena1.yaml").with_values({"structure.fidelity": "beam"}).run()
    t = res["tip_stiffness"]
    assert t["symmetry_error"] < 1e-9 and t["positive_definite"]
    # K from the tip force alone (gravity solved separately) is 1/|C_tt a|, a = F/|F|
    assert t["force_over_displacement_N_per_mm"] == pytest.approx(
        res["stiffness_force_only_N_per_mm"], rel=1e-9
    )
    assert t["along_load_N_per_mm"] == pytest.approx(
        res["stiffness_force_only_along_load_N_per_mm"], rel=1e-9
    )
    a = np.array(t["direction"])
    F = np.array(res["load_N"])
    np.testing.assert_allclose(a, F / np.linalg.norm(F), atol=1e-12)
    # Clapeyron on the compliance: the tip displacement from the force alone is C_tt F
    C = np.array(t["compliance"])
    np.testing.assert_allclose(
        C[:3, :3] @ F, res["tip_displacement_force_only_mm"], rtol=1e-8, atol=1e-12
    )


def test_solid_tip_set_gives_a_three_by_three_compliance():
    res = api.load(SOLID).with_values({"mesh.size": 5}).run(stresses=False)
    t = res["tip_stiffness"]
    assert t["dofs"] == 3 and "principal_rotational_Nmm_per_rad" not in t
    assert t["symmetry_error"] < 1e-9 and t["positive_definite"]
    assert t["force_over_displacement_N_per_mm"] == pytest.approx(
        res["stiffness_N_per_mm"], rel=1e-9
    )


def test_load_cases_equal_separate_runs_on_one_factorisation(monkeypatch):
    lateral = [{"type": "force", "name": "lateral", "nodes": "tip", "total": [0, 40, 0]}]
    axial_g = [
        {"type": "force", "name": "axial", "nodes": "tip", "total": [500, 0, 0]},
        {"type": "gravity", "acceleration": [0, 0, -9810]},
    ]
    case = api.load(BAR).with_values(
        {
            "load_cases": [
                {"name": "lateral", "loads": lateral},
                {"name": "axial+g", "loads": axial_g},
            ]
        }
    )
    calls = []
    real = solvers.factorize
    monkeypatch.setattr(solvers, "factorize", lambda *a, **k: calls.append(1) or real(*a, **k))
    res = case.run()
    assert len(calls) == 1  # the step, two load cases and six unit loads: one factorisation
    monkeypatch.undo()
    for name, loads in (("lateral", lateral), ("axial+g", axial_g)):
        alone = api.load(BAR).with_values({"loads": loads}).run()
        lc = res["load_cases"][name]
        np.testing.assert_allclose(
            lc["tip_displacement_mm"], alone["tip_displacement_mm"], rtol=1e-10, atol=1e-14
        )
        assert lc["von_mises_peak_MPa"] == pytest.approx(alone["von_mises_peak_MPa"], rel=1e-10)
        np.testing.assert_allclose(lc["reaction_sum_N"], alone["reaction_sum_N"], atol=1e-9)
        assert lc["residual"] < 1e-10 and lc["equilibrium_error"] < 1e-10
    # the lateral case: K = F/δ of a tip force along y is 1/C_yy of the tip compliance
    C = res.tip_stiffness.compliance
    assert res["load_cases"]["lateral"]["stiffness_N_per_mm"] == pytest.approx(
        1 / C[1, 1], rel=1e-9
    )


def test_load_case_names_must_differ():
    loads = [{"type": "force", "nodes": "tip", "total": [0, 1, 0]}]
    case = api.load(BAR).with_values(
        {"load_cases": [{"name": "a", "loads": loads}, {"name": "a", "loads": loads}]}
    )
    with pytest.raises(InputError, match="load case names repeat: a"):
        case.run()


def test_unit_loads_missing_their_check_warn_and_leave_the_step(monkeypatch):
    # An ill-conditioned model (ATHENA-2's solid: unit moments at 1.0e-6) may solve the
    # step within the tolerance and a unit load just outside it. The step's results stand;
    # the tip stiffness is marked uncertain (a warning, the report's caption) and a map
    # does not use it.
    from fem.solve import analysis
    from geometry import stiffness_map as sm

    real = analysis._unit_checks

    def failing(*args):
        c = real(*args)
        return {**c, "residual": [10 * c["tolerance"], *c["residual"][1:]], "passed": False}

    monkeypatch.setattr(analysis, "_unit_checks", failing)
    res = api.run(BAR)
    assert res["stiffness_N_per_mm"] > 0 and res["tip_stiffness"]["self_check"]["passed"] is False
    assert any("tip stiffness is uncertain" in w for w in res["warnings"])
    m = sm.stiffness_map(ROOT / "cases/athena1.yaml", tips=[[100.0, 0.0, -200.0]], progress=False)
    assert m.rows[0]["status"] == "error" and "missed the self-check" in m.rows[0]["error"]


def test_tip_stiffness_by_default_only_with_a_direct_solver():
    # AMG-CG would pay a CG solve per unit load: by default it skips them; true forces them
    case = api.load(SOLID).with_values({"mesh.size": 5, "solver.method": "amg"})
    assert "tip_stiffness" not in case.run(stresses=False).results
    forced = case.with_values({"output.tip_stiffness": True}).run(stresses=False)
    direct = api.load(SOLID).with_values({"mesh.size": 5}).run(stresses=False)
    assert forced["tip_stiffness"]["force_over_displacement_N_per_mm"] == pytest.approx(
        direct["tip_stiffness"]["force_over_displacement_N_per_mm"], rel=1e-6
    )  # AMG-CG to rtol 1e-10 against the direct solve
    off = api.load(BAR).with_values({"output.tip_stiffness": False}).run()
    assert "tip_stiffness" not in off.results
