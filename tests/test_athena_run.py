"""The main job: ``python -m fem.run cases/athena*.yaml`` builds the robot through the
geometry plugin, solves it, reports it beside the paper's Table 1, and writes the model it
built as a plain case that reruns to the same numbers without the plugin."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fem.output.results import RESULT_KEYS
from fem.run import main, run
from fem.solve.analysis import analyse
from geometry.athena_case import load_case
from geometry.beam_model import beam_case, build

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
BEAM = ["structure.fidelity=beam"]  # the fast idealisation
SOLID = ["structure.fidelity=solid"]  # the default (slow tests below)


@pytest.fixture(scope="module", params=["athena1", "athena2"])
def robot_run(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / "out"
    res = run(CASES / f"{request.param}.yaml", out, BEAM, quiet=True, images=False)
    return request.param, out, res


def test_robot_run_writes_the_contract_and_the_reference(robot_run):
    arch, out, _ = robot_run
    written = json.loads((out / "results.json").read_text())
    assert set(written) <= set(RESULT_KEYS)  # every key documented (docs/results.md)
    assert written["architecture"] == arch
    assert written["reference"]["rows"]["ATHENA-1"]["stiffness_N_per_mm"] == 130.43
    assert written["stiffness_N_per_mm"] == pytest.approx(
        30.0 / written["tip_displacement_magnitude_mm"]
    )
    assert written["equilibrium_error"] < 1e-9 and written["residual"] < 1e-9
    assert set(written["connector_forces"]) >= {"q1", "q2", "q3", "U1R", "R1R", "C_S1", "S1"}
    report = (out / "report.md").read_text()
    assert "Beside Pisla et al." in report and "| ATHENA-1" in report
    assert "linear static step" in report and "engineering assumptions" in report


def test_the_nonlinear_step_on_the_runs_own_model(robot_run, tmp_path):
    """``structure.nonlinear: own`` runs the nonlinear step on the run's own model instead
    of the separate beam-fidelity one.  On a beam-fidelity run the two are the same model
    at the same pose, so the numbers agree (to the nonlinear tolerance, 1e-8), and the
    record says which model it was."""
    arch, out, _ = robot_run
    default = json.loads((out / "results.json").read_text())["nonlinear"]
    run(
        CASES / f"{arch}.yaml",
        tmp_path,
        [*BEAM, "structure.nonlinear=own"],
        quiet=True,
        images=False,
    )
    own = json.loads((tmp_path / "results.json").read_text())["nonlinear"]
    assert own["model"].startswith("the run's own beam model")
    assert own["tip_displacement_mm"] == pytest.approx(default["tip_displacement_mm"], rel=1e-7)
    assert own["difference_percent"] == pytest.approx(default["difference_percent"], abs=1e-5)


def test_where_the_own_models_step_fails_the_beam_model_gives_the_number(tmp_path, monkeypatch):
    """A nonlinear step the run's own model cannot take (here: made to fail) does not
    leave the report without a number: the beam model's is reported, and the record says
    why.  The reference is the ``structure.nonlinear: beam`` run's number."""
    import geometry.robot_nonlinear as rn

    real = rn.nonlinear_tip
    calls = []

    def first_fails(model, linear, tip):
        calls.append(model)
        if len(calls) == 1:  # the run's own model, asked first
            return {"nonlinear": {"skipped": "nlgeom: the increment did not converge"}}
        return real(model, linear, tip)

    def nonlinear_of(folder: str, which: str) -> dict:  # a beam run's results → nonlinear
        overrides = [*BEAM, f"structure.nonlinear={which}"]
        run(CASES / "athena1.yaml", tmp_path / folder, overrides, quiet=True, images=False)
        return json.loads((tmp_path / folder / "results.json").read_text())["nonlinear"]

    monkeypatch.setattr(rn, "nonlinear_tip", first_fails)
    got = nonlinear_of("a", "own")
    monkeypatch.setattr(rn, "nonlinear_tip", real)
    beam = nonlinear_of("b", "beam")
    assert len(calls) == 2
    assert got["tip_displacement_mm"] == pytest.approx(beam["tip_displacement_mm"], rel=1e-12)
    assert got["model"].startswith("the beam-fidelity model")
    assert (
        "the run's own model's step failed: nlgeom: the increment did not converge" in got["model"]
    )
    assert "step failed" in (tmp_path / "a" / "report.md").read_text()


def test_robot_reactions_balance_tip_force_and_weight(robot_run):
    # independent of the solve: weight from the reported masses, the force from the case
    arch, _, res = robot_run
    case = load_case(CASES / f"{arch}.yaml")
    u = -np.array(
        [
            np.cos(case.pose.psi) * np.sin(case.pose.theta),
            np.sin(case.pose.psi) * np.sin(case.pose.theta),
            np.cos(case.pose.theta),
        ]
    )
    weight = res["total_mass_kg"] * 9.81  # N, along -Z
    applied = 30.0 * (-u) + np.array([0.0, 0.0, -weight])  # tip force points towards P
    assert np.allclose(res["reaction_sum_N"], -applied, rtol=0, atol=1e-6 * np.abs(applied).max())


def test_generated_plain_case_reruns_to_the_same_numbers(robot_run, tmp_path):
    arch, out, res = robot_run
    again = run(out / "model.yaml", tmp_path / "again", quiet=True, images=False)
    for key in (
        "tip_displacement_mm",
        "von_mises_peak_by_part_MPa",
        "connector_forces",
        "reaction_sum_N",
        "mass_by_part_kg",
    ):
        assert again[key] == res[key], key
    assert again["case"] == f"{arch}-model"


@pytest.mark.parametrize("step", ["frequency", "buckling"])
def test_robot_frequencies_and_buckling_are_the_plain_beam_models(robot_run, tmp_path, step):
    """The report's dynamics (issue 13, item 4) are the beam model's: the plain case the
    run wrote (model.yaml), run as a frequency or buckling step by fem.run, gives the
    same numbers; and they are plausible (positive, ascending, no zero mode)."""
    _, out, res = robot_run
    d = res["dynamics"]
    assert d["zero_modes"] == 0 and np.all(np.diff(d["frequencies_Hz"]) >= 0)
    assert d["frequencies_Hz"][0] > 0 and d["lowest_buckling_factor"] > 0
    n = 6 if step == "frequency" else 3
    sets = [f"step.type={step}", f"step.modes={n}"]
    again = run(out / "model.yaml", tmp_path / "again", sets, quiet=True, images=False)
    if step == "frequency":
        assert again["frequencies_Hz"] == pytest.approx(d["frequencies_Hz"], rel=1e-8)
    else:
        assert again["buckling_factors"] == pytest.approx(d["buckling_factors"], rel=1e-8)
    assert "Natural frequencies and buckling" in (out / "report.md").read_text()


def test_the_run_is_the_beam_model_of_the_geometry_package(robot_run):
    # the CLI path (plugin → plain files → reader) gives what the Python path gives
    arch, _, res = robot_run
    data, mesh = beam_case(load_case(CASES / f"{arch}.yaml"))
    sol = analyse(build(data, mesh))
    tip = sol.model.node_sets["tip"]
    assert np.allclose(
        sol.displacement[tip].mean(axis=0), res["tip_displacement_mm"], rtol=1e-9, atol=1e-14
    )


@pytest.mark.parametrize(
    ("old", "new", "message", "field"),
    [
        ("  theta: 30 ", "  theta: 80 ", "pose is not reachable", "(pose)"),
        ("  l2max: 375 ", "  l2max: 300 ", "q3 = ", "(pose)"),
        ("  l1: 370 ", "  l1: 150 ", "a link is too short to close the chain", "(pose)"),
        (
            ", height: 30, wall: 4}, material: aluminium-6061-t6}\n    cylinder:",
            ", height: 30, wall: 4}}\n    cylinder:",
            "required field 'material' is missing",
            "(structure.bodies.l4.material)",
        ),
        (
            "  joints: {} ",
            "  layout: {spherical: {axis: [0, 0, 0]}}\n  joints: {} ",
            "must not be the zero vector",
            "(structure.layout.spherical",
        ),
        (
            "  joints: {} ",
            "  joints: {R1: {stiffness: {rx: 1.0e3}}} ",
            "unknown joint(s) ['R1']",
            "(structure",
        ),
    ],
)
def test_bad_robot_input_exits_2_with_file_line_and_writes_nothing(
    tmp_path, capsys, old, new, message, field
):
    text = (CASES / "athena1.yaml").read_text()
    assert old in text
    case = tmp_path / "a1.yaml"
    case.write_text(text.replace(old, new, 1))
    out = tmp_path / "out"
    assert main([str(case), "--out", str(out), "--quiet", "--no-images"]) == 2
    err = capsys.readouterr().err
    assert message in err and f"{case}:" in err and field in err, err
    assert "Traceback" not in err
    assert not out.exists() and not list(tmp_path.glob(".out*"))


@pytest.fixture(scope="module", params=["athena1", "athena2"])
def solid_run(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"{request.param}-solid") / "out"
    res = run(CASES / f"{request.param}.yaml", out, SOLID, quiet=True, images=False)
    return request.param, out, res


@pytest.mark.slow
def test_the_solid_model_takes_the_nonlinear_step(solid_run):
    """The run's own plain case (model.yaml) under ``step: {nlgeom: true}``, one
    increment: the solid robot converges (it did not before the stale-tangent rule of
    fem.solve.nonlinear), balances the load about its deformed shape, and its nonlinear −
    linear difference is within 0.5 points of the beam model's that the main job reports
    (two idealisations of one robot: their stiffness agrees within 15 %, their
    geometric nonlinearity comes from the same turning links; measured 2026-12-22:
    ATHENA-1 −0.057 % against −0.010 %, ATHENA-2 +6.96 % against +6.89 %)."""
    _, out, _ = solid_run
    beam_nl = json.loads((out / "results.json").read_text())["nonlinear"]["difference_percent"]
    nl_out = out.parent / "nlgeom"
    args = [str(out / "model.yaml"), "--set", "step.nlgeom=true", "--set", "step.increments=1"]
    assert main([*args, "--no-images", "--quiet", "--out", str(nl_out)]) == 0
    res = json.loads((nl_out / "results.json").read_text())
    assert res["nlgeom"]["final_residual"] < 1e-8 and res["equilibrium_error"] < 1e-6
    assert res["nonlinear_difference_percent"] == pytest.approx(beam_nl, abs=0.5)


@pytest.mark.slow
def test_solid_run_has_complete_results(solid_run):
    arch, out, res = solid_run
    assert res["fidelity"] == "solid"
    assert set(res["element_type_by_part"].values()) == {"tet10"}
    assert res["equilibrium_error"] < 1e-6 and res["residual"] < 1e-6
    assert res["compliance_budget"]["closure_error"] < 1e-6
    written = json.loads((out / "results.json").read_text())
    assert set(written) <= set(RESULT_KEYS)
    conv = written["mesh_convergence"]  # the default mesh is a level of the committed study
    assert conv["applies"] and conv["this_level"] == 1  # of 1.19, 1, 0.84, 0.71
    # a Richardson estimate within issue 8's goal of 2 % (README: 0.93 % and 0.19 %)
    assert 0 < conv["discretisation_error"] < 0.02
    assert conv["last_change"] < 0.02 and conv["next_change"] < 0.02  # K to its neighbours
    assert (out / "model.yaml").exists() and (out / "model.inp").exists()
    # the l1 links carry fillets at both bosses: 0.075 x their 20 mm section
    fillets = written["fillet_radius_by_part_mm"]
    for body in ("l1_1", "l1_2"):
        assert list(fillets[body].values()) == pytest.approx([1.5, 1.5], abs=1e-12), body
    assert all(set(fillets[b].values()) <= {0.0, 1.5} for b in ("l3_1", "l3_2"))
    # issue 8: solid and beam agree on K within 15 %.  The beam model carries the solid's
    # lugs and makes locked joints rigid over their bosses as the solid's kinematic couplings
    # do (structure.mesh.joints: lugs); measured: ATHENA-1 beam −8.4 %, ATHENA-2 +6.7 %
    beam = run(CASES / f"{arch}.yaml", out.parent / "beam", BEAM, quiet=True, images=False)
    k_s, k_b = res["stiffness_force_only_N_per_mm"], beam["stiffness_force_only_N_per_mm"]
    assert abs(k_b / k_s - 1.0) <= 0.15
