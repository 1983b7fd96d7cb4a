"""ATHENA case files: loading, the paper's shared parameters, strict validation with file:line."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from fem.errors import InputError
from geometry.athena1 import Athena1Params
from geometry.athena2 import Athena2Params
from geometry.athena_case import load_case

SHARED = ("l", "l1", "l3", "l4", "l01", "l02", "l03", "l_ins_max", "slider_reading")


def test_both_cases_load_in_code_units():
    c1, c2 = load_case("cases/athena1.yaml"), load_case("cases/athena2.yaml")
    assert isinstance(c1.params, Athena1Params) and isinstance(c2.params, Athena2Params)
    assert c1.pose.theta == pytest.approx(math.radians(30.0))  # degrees in file, radians in code
    assert c2.params.q3_max == pytest.approx(math.pi / 4)  # section 4: q3 in [-45, 45] deg
    assert c1.grid.n_points == 13_314_576


def test_shared_parameters_identical():
    # Section 2: "all other kinematic chains and geometrical parameters remain identical".
    c1, c2 = load_case("cases/athena1.yaml"), load_case("cases/athena2.yaml")
    for k in SHARED:
        assert getattr(c1.params, k) == getattr(c2.params, k), k
    assert c1.pose == c2.pose and c1.grid == c2.grid and c1.required_volume == c2.required_volume


@pytest.mark.parametrize("path", ["cases/athena1.yaml", "cases/athena2.yaml"])
def test_every_kinematic_value_is_commented(path):
    lines = Path(path).read_text().splitlines()
    start = lines.index("kinematics:")
    block = []
    for line in lines[start + 1 :]:
        if not line.startswith("  "):
            break
        block.append(line)
    assert len(block) >= 10
    for line in block:
        assert re.match(r"^  \w+: \S+\s+#\s*\S", line), f"no source comment: {line!r}"


def _bad(tmp_path, old, new, src="cases/athena1.yaml"):
    text = Path(src).read_text()
    assert old in text
    p = tmp_path / "bad.yaml"
    p.write_text(text.replace(old, new, 1))
    with pytest.raises(InputError) as e:
        load_case(p)
    return e.value, text.replace(old, new, 1).splitlines()


def _line_of(lines, needle):
    return next(i for i, line in enumerate(lines, 1) if needle in line)


def test_unknown_key_names_line_and_suggests(tmp_path):
    err, lines = _bad(tmp_path, "  l5: 70 ", "  l55: 70 ")
    assert err.where == f"{tmp_path / 'bad.yaml'}:{_line_of(lines, 'l55:')} (kinematics.l55)"
    assert "unknown key 'l55'" in err.what and "did you mean 'l5'" in err.fix


def test_structure_section_is_strict(tmp_path):
    # the structural section exists now (issue 8); a misspelt key inside it is still an error
    err, lines = _bad(tmp_path, "  fidelity: solid ", "  fidelty: beam ")
    assert "unknown key 'fidelty'" in err.what and "did you mean 'fidelity'" in err.fix
    assert err.where.endswith(f":{_line_of(lines, 'fidelty')} (structure.fidelty)")


def test_bad_value_missing_and_duplicate(tmp_path):
    err, lines = _bad(tmp_path, "  l1: 370 ", "  l1: -370 ")
    assert (
        f":{_line_of(lines, 'l1: -370')} (kinematics.l1)" in err.where
        and "greater than 0" in err.what
    )
    err, _ = _bad(tmp_path, "  l4: 200 ", "  #l4: 200 ")
    assert "required field 'l4' is missing" in err.what
    err, lines = _bad(tmp_path, "  l5: 70 ", "  l5: 70\n  l5: 71 ")
    assert "duplicate key 'l5'" in err.what and err.where.endswith(f":{_line_of(lines, 'l5: 71')}")


def test_bad_architecture_reading_and_volume(tmp_path):
    err, _ = _bad(tmp_path, "architecture: athena1", "architecture: athena3")
    assert "architecture" in err.what and err.where.endswith(":8 (architecture)")
    err, _ = _bad(tmp_path, "slider_reading: symmetric", "slider_reading: mirrored")
    assert "kinematics.slider_reading" in err.where
    err, _ = _bad(tmp_path, "type: cylinder", "type: sphere")
    assert "required_volume" in err.where
    err, _ = _bad(tmp_path, "radius: 50", "radiuss: 50")
    assert "did you mean 'radius'" in err.fix
    err, _ = _bad(tmp_path, "axis: [0.5, 0, -0.8660254]", "axis: [0, 0, 0]")
    assert "zero vector" in err.what


def test_unreachable_pose_and_yaml_syntax(tmp_path):
    err, lines = _bad(tmp_path, "  l_ins: 249 ", "  l_ins: 20 ")
    assert "pose is not reachable" in err.what and "q" in err.what
    assert err.where.endswith(f":{_line_of(lines, 'pose:')} (pose)")
    err, _ = _bad(tmp_path, "  l_ins: 249 ", "  l_ins: 260 ")
    assert "pose is not reachable" in err.what
    err, _ = _bad(tmp_path, "name: athena1", "name: [athena1")
    assert "not valid YAML" in err.what


def test_no_python_objects(tmp_path):
    # safe loading: a python tag is a YAML error, never executed.
    err, _ = _bad(tmp_path, "name: athena1", "name: !!python/object/apply:os.system ['true']")
    assert "YAML" in err.what
