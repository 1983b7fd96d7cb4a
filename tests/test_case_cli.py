"""Case files and the CLI: contract keys, strict validation with file:line, exit status 2,
nothing half-written, --set overrides.  The numbers are checked against beam theory
with a tolerance that covers the coarse mesh used here for speed."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fem.run import main, run

ROOT = Path(__file__).resolve().parents[1]
CANTILEVER = ROOT / "cases" / "verification" / "cantilever.yaml"

CONTRACT_KEYS = {
    "case",
    "tip_displacement_mm",
    "tip_displacement_magnitude_mm",
    "load_N",
    "stiffness_N_per_mm",
    "stiffness_along_load_N_per_mm",
    "von_mises_peak_MPa",
    "von_mises_peak_by_part_MPa",
    "reaction_sum_N",
    "equilibrium_error",
    "dofs",
    "elements",
    "timings_s",
    "solver",
    "versions",
}


@pytest.fixture(scope="module")
def cantilever_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "cantilever"
    res = run(CANTILEVER, out, ["mesh.size=4"], images=False, quiet=True)
    return out, res


def _copy_case(tmp_path: Path, text: str) -> Path:
    shutil.copy(CANTILEVER.with_suffix(".geo"), tmp_path / "cantilever.geo")
    p = tmp_path / "case.yaml"
    p.write_text(text)
    return p


def test_results_json_has_every_contract_key(cantilever_run):
    out, _ = cantilever_run
    res = json.loads((out / "results.json").read_text())
    assert CONTRACT_KEYS <= set(res)
    assert (out / "model.vtu").stat().st_size > 0 and (out / "report.md").exists()


def test_stiffness_and_reactions_against_beam_theory(cantilever_run):
    _, res = cantilever_run
    # Timoshenko: δ = PL³/3EI + PL/(kGA), k = 10(1+ν)/(12+11ν) (Cowper, rectangle).
    E, nu, P, L, b = 210_000.0, 0.3, 100.0, 100.0, 10.0
    inertia, area, G = b**4 / 12, b * b, E / (2 * (1 + nu))
    k = 10 * (1 + nu) / (12 + 11 * nu)
    delta = P * L**3 / (3 * E * inertia) + P * L / (k * G * area)
    # Coarse TET10 (size 4) and a root that also blocks Poisson contraction: within 2 %.
    assert res["tip_displacement_magnitude_mm"] == pytest.approx(delta, rel=0.02)
    assert res["stiffness_N_per_mm"] == pytest.approx(
        P / res["tip_displacement_magnitude_mm"], rel=1e-12
    )
    # The load is along -z and the tip moves along -z: K along the load equals |F|/|δ| to
    # within the (tiny) transverse components.
    assert res["stiffness_along_load_N_per_mm"] == pytest.approx(
        res["stiffness_N_per_mm"], rel=1e-3
    )
    # Reactions balance the 100 N tip load exactly.
    assert res["reaction_sum_N"][2] == pytest.approx(100.0, rel=1e-9)
    assert res["equilibrium_error"] < 1e-8
    # Peak bending stress 6PL/(bh²) = 60 MPa at the root; node-averaged TET10 stress on a
    # coarse mesh at the clamped corner is within 15 % (singular corner + averaging).
    assert res["von_mises_peak_MPa"] == pytest.approx(60.0, rel=0.15)


def test_set_override_changes_the_load(tmp_path):
    out = tmp_path / "o"
    res = run(
        CANTILEVER, out, ["mesh.size=5", "loads.0.total=[0, 0, -200]"], images=False, quiet=True
    )
    base = run(CANTILEVER, tmp_path / "b", ["mesh.size=5"], images=False, quiet=True)
    # linear: twice the load, twice the displacement, same stiffness
    assert res["tip_displacement_magnitude_mm"] == pytest.approx(
        2 * base["tip_displacement_magnitude_mm"], rel=1e-9
    )
    assert res["stiffness_N_per_mm"] == pytest.approx(base["stiffness_N_per_mm"], rel=1e-9)


@pytest.mark.parametrize(
    ("mutation", "expected"),
    [
        (
            ("material: steel-s355}", "material: steel-s355, colour: red}"),
            ["case.yaml:", "unknown key 'colour'"],
        ),
        (("cells: beam", "cells: bem"), ["no cell set named 'bem'", "did you mean 'beam'"]),
        (("nodes: tip,", "nodes: tips,"), ["no node set named 'tips'", "did you mean 'tip'"]),
        (("total: [0, 0, -100]", "total: [0, -100]"), ["case.yaml:", "loads[0].total"]),
        (("material: steel-s355", "material: steel-s356"), ["steel-s355"]),
        (("fix: [ux, uy, uz]", "fix: [ux, uy, uw]"), ["supports[0].fix"]),
        (
            ("name: cantilever", "name: cantilever\nmesh_file: x"),
            ["unknown key 'mesh_file'", "did you mean 'mesh'"],
        ),
    ],
)
def test_bad_case_exits_2_with_location_and_writes_nothing(tmp_path, capsys, mutation, expected):
    text = CANTILEVER.read_text()
    old, new = mutation
    assert old in text
    case = _copy_case(tmp_path, text.replace(old, new, 1))
    out = tmp_path / "out"
    code = main([str(case), "--out", str(out), "--quiet", "--no-images"])
    err = capsys.readouterr().err
    assert code == 2, err
    for piece in expected:
        assert piece in err, err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


def test_unknown_key_error_cites_the_line(tmp_path, capsys):
    text = CANTILEVER.read_text()
    lines = text.splitlines()
    idx = next(i for i, ln in enumerate(lines) if ln.startswith("output:"))
    lines.insert(idx, "solvr: {method: pardiso}")
    case = _copy_case(tmp_path, "\n".join(lines) + "\n")
    assert main([str(case), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"case.yaml:{idx + 1}" in err and "did you mean 'solver'" in err


def test_yaml_tags_are_refused(tmp_path, capsys):
    case = _copy_case(tmp_path, "name: !!python/object/apply:os.system ['echo hi']\n")
    assert main([str(case), "--quiet"]) == 2
    assert "not valid YAML" in capsys.readouterr().err


def test_cli_module_entry_point(tmp_path):
    out = tmp_path / "cli"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "fem.run",
            str(CANTILEVER),
            "--out",
            str(out),
            "--set",
            "mesh.size=6",
            "--no-images",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert "stiffness K = |F|/|δ|" in proc.stdout
    res = json.loads((out / "results.json").read_text())
    assert res["case"] == "cantilever"


def test_images_render_off_screen(tmp_path):
    """The stress picture is a real rendering: mostly white background plus a colour map."""
    import numpy as np
    from PIL import Image

    out = tmp_path / "img"
    run(CANTILEVER, out, ["mesh.size=6"], images=True, quiet=True)
    img = np.asarray(Image.open(out / "von_mises.png").convert("RGB")).astype(int)
    assert img.shape[:2] == (1000, 1600)
    coloured = (img.max(axis=2) - img.min(axis=2)) > 60  # saturated colour-map pixels
    # the beam and the colour bar cover a few percent of the frame, never nothing
    assert 0.01 < coloured.mean() < 0.6
    assert "![von_mises.png](von_mises.png)" in (out / "report.md").read_text()


def test_unknown_tip_is_an_error_not_a_blank_result(tmp_path, capsys):
    case = _copy_case(
        tmp_path, CANTILEVER.read_text().replace("output: {tip: tip}", "output: {tip: tipp}")
    )
    assert main([str(case), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "output.tip" in err and "did you mean 'tip'" in err


def test_solver_settings_from_the_case_reach_the_solver(tmp_path):
    """solver.method/rtol in the case drive AMG-CG: a looser rtol takes fewer iterations and
    still agrees with the direct solution to about that tolerance."""
    common = ["mesh.size=5"]
    direct = run(
        CANTILEVER, tmp_path / "d", [*common, "solver.method=pardiso"], images=False, quiet=True
    )
    loose = run(
        CANTILEVER,
        tmp_path / "l",
        [*common, "solver.method=amg", "solver.rtol=1e-5"],
        images=False,
        quiet=True,
    )
    tight = run(
        CANTILEVER, tmp_path / "t", [*common, "solver.method=amg"], images=False, quiet=True
    )
    assert loose["solver"]["method"] == tight["solver"]["method"] == "amg"
    assert loose["solver"]["cg_iterations"][0] < tight["solver"]["cg_iterations"][0]
    d = direct["tip_displacement_magnitude_mm"]
    # error in u is bounded by cond-dependent multiples of rtol; 1e-3 leaves ample margin
    assert loose["tip_displacement_magnitude_mm"] == pytest.approx(d, rel=1e-3)
    assert tight["tip_displacement_magnitude_mm"] == pytest.approx(d, rel=1e-8)
