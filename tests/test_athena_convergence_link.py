"""A robot run reports the mesh-convergence study of its own model, and only of it.

``structure.solid.convergence_study`` names a ``fem.convergence`` results file; the run
attaches its Richardson estimate when one level of the study has the run's model
fingerprint (geometry.structure.model_fingerprint), and says it does not apply otherwise.
No meshing here: the study file is written by the test.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from fem.errors import InputError
from geometry.athena_case import load_case
from geometry.structure import mesh_convergence, model_fingerprint
from geometry.structure_spec import StructureSpec

CASES = Path(__file__).resolve().parents[1] / "cases"


def _case(tmp_path: Path, study: str | None, **solid):
    case = load_case(CASES / "athena1.yaml")
    spec = StructureSpec(solid={"convergence_study": study, **solid})
    return dataclasses.replace(case, structure=spec, path=tmp_path / "athena1.yaml")


def _study(tmp_path: Path, fingerprints: list[str]) -> str:
    K = [900.0, 950.0, 975.0]  # K∞ = 1000 with order 1 on h = 4, 2, 1: 10 %, 5 %, 2.5 %
    levels = [
        {"value": v, "dofs": d, "K_N_per_mm": k, "relative_size": h, "model_fingerprint": fp}
        for v, d, k, h, fp in zip((2, 1.41, 1), (1, 2, 3), K, (4, 2, 1), fingerprints, strict=True)
    ]
    rich = {"limit": 1000.0, "order": 1.0, "C": -25.0, "error_by_level": [0.1, 0.05, 0.025]}
    doc = {"parameter": "structure.solid.size_factor", "levels": levels, "richardson": rich}
    doc["von_mises_peak_behaviour"] = {"l4": "converging"}
    (tmp_path / "study.json").write_text(json.dumps(doc))
    return "study.json"


def test_fingerprint_ignores_names_and_pointers_but_not_the_model(tmp_path):
    a = _case(tmp_path, None)
    b = _case(tmp_path, "elsewhere.json")  # a pointer to results is not an input
    c = _case(tmp_path, None, size_factor=1.41)
    assert model_fingerprint(a) == model_fingerprint(b) != model_fingerprint(c)
    assert model_fingerprint(dataclasses.replace(a, name="other")) == model_fingerprint(a)
    # nor the choice of the model the report's nonlinear step runs on
    own = a.structure.model_copy(update={"nonlinear": "own"})
    assert model_fingerprint(dataclasses.replace(a, structure=own)) == model_fingerprint(a)


def test_the_matching_level_gives_the_discretisation_error(tmp_path):
    probe = _case(tmp_path, None, size_factor=1.41)  # the study's middle level
    fps = ["x", model_fingerprint(probe), "y"]
    case = _case(tmp_path, _study(tmp_path, fps), size_factor=1.41)
    out = mesh_convergence(case, model_fingerprint(case))
    assert out["applies"] and out["this_level"] == 1
    assert out["discretisation_error"] == pytest.approx(0.05)
    assert out["K_extrapolated_N_per_mm"] == 1000.0
    assert out["von_mises_peak_behaviour"] == {"l4": "converging"}


def test_a_study_of_another_model_does_not_apply(tmp_path):
    case = _case(tmp_path, _study(tmp_path, ["x", "y", "z"]))
    out = mesh_convergence(case, model_fingerprint(case))
    assert out["applies"] is False and "fingerprints differ" in out["reason"]
    assert "discretisation_error" not in out


def test_a_broken_study_is_an_input_error_a_missing_one_a_reason(tmp_path):
    (tmp_path / "broken.json").write_text("{not json")
    case = _case(tmp_path, "broken.json")
    with pytest.raises(InputError, match="cannot be read") as e:
        mesh_convergence(case, model_fingerprint(case))
    assert "structure.solid.convergence_study" in e.value.where
    case = _case(tmp_path, "missing.json")
    out = mesh_convergence(case, model_fingerprint(case))
    assert out["applies"] is False and "no study file" in out["reason"]
    beam = dataclasses.replace(
        case, structure=case.structure.model_copy(update={"fidelity": "beam"})
    )
    assert mesh_convergence(beam, model_fingerprint(beam)) is None


@pytest.mark.parametrize("factor", [1.19, 0.84])
def test_a_level_up_to_1_23_scales_every_mesh_size_by_its_factor(factor):
    """Richardson assumes a uniformly refined family: every size of the mesh x the factor.

    Reference: the definition (body sizes and the curved faces' element length 2πr/n alike).
    """
    from geometry.solid_model import _curvature_elements, layout_solids, uniform_refinement
    from geometry.topology import topology

    case = load_case(CASES / "athena1.yaml")
    topo = topology(case, case.structure.layout.to_layout())
    base = case.structure.solid
    level = base.model_copy(update={"size_factor": factor})
    a = layout_solids(topo, case.structure, base).sizes
    b = layout_solids(topo, case.structure, level).sizes
    assert {n: b[n] / a[n] for n in a} == pytest.approx({n: factor for n in a}, rel=1e-12)
    assert _curvature_elements(base) / _curvature_elements(level) == pytest.approx(factor)
    assert uniform_refinement(level)


def test_a_coarser_level_keeps_its_curved_faces_and_says_it_is_not_uniform():
    from geometry.solid_model import CURVATURE_ELEMENTS_MIN, _curvature_elements, uniform_refinement

    level = StructureSpec(solid={"size_factor": 1.41}).solid
    assert _curvature_elements(level) == CURVATURE_ELEMENTS_MIN
    assert not uniform_refinement(level)


def test_a_middle_level_also_reports_what_the_finer_level_changes(tmp_path):
    probe = _case(tmp_path, None, size_factor=1.41)  # the study's middle level
    fps = ["x", model_fingerprint(probe), "y"]
    case = _case(tmp_path, _study(tmp_path, fps), size_factor=1.41)
    out = mesh_convergence(case, model_fingerprint(case))
    # K = 900, 950, 975 in _study: 50 / 950 from the coarser, 25 / 950 to the finer level
    assert out["last_change"] == pytest.approx(50 / 950)
    assert out["next_change"] == pytest.approx(25 / 950)


def test_a_non_uniform_level_warns_that_it_is_no_richardson_level(tmp_path, monkeypatch):
    # no meshing: the solid builder is replaced by the beam model of the same topology
    import geometry.solid_model as sm
    from geometry.beam_model import beam_case_of
    from geometry.structure import generated_case

    def fake(topo, spec, name, params, fillets, notes=None):
        return beam_case_of(topo, spec, name=name)

    monkeypatch.setattr(sm, "solid_case_of", fake)
    coarse = generated_case(_case(tmp_path, None, size_factor=1.41))
    assert any("no uniform refinement" in w for w in coarse.warnings)
    assert coarse.results["solid_mesh_level"]["uniform_refinement"] is False
    fine = generated_case(_case(tmp_path, None, size_factor=0.84))
    assert not fine.warnings and fine.results["solid_mesh_level"]["uniform_refinement"]
