"""Pictures, report.md / report.html, --check and the comparison report.

References: the pictures' pixels (a white background, the model inside the frame,
nothing clipped at the edges) and a stored baseline; the reports against the
results.json they were written from (every value, digit for digit) and against the
paper's Table 1 (PAPER_TABLE1, typed from the paper); the HTML against a strict tag
balance and the absence of any network reference.
"""

from __future__ import annotations

import json
import os
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fem.compare import main as compare_main
from fem.output.report import ref_cell
from fem.run import main, run
from geometry.structure import PAPER_TABLE1

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
FRAME = CASES / "verification" / "frame.yaml"
HINGE = CASES / "verification" / "hinge_pair.yaml"
BASELINES = Path(__file__).with_name("baselines")
BEAM = ["structure.fidelity=beam"]


def _rgb(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _drawn(img: np.ndarray) -> np.ndarray:
    """Pixels that are not the white background."""
    return img.min(axis=2) < 245


@pytest.fixture(scope="module")
def hinge_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hinge") / "out"
    res = run(HINGE, out, ["output.images=true"], quiet=True)
    return out, res


@pytest.mark.parametrize("name", ["von_mises.png", "displacement.png", "parts.png"])
def test_pictures_show_the_model_inside_the_frame(hinge_run, name):
    out, _ = hinge_run
    img = _rgb(out / name)
    assert img.shape[:2] == (1000, 1600)
    drawn = _drawn(img)
    # the model (not the text, the bar or the axes) fills a good part of the middle
    middle = drawn[150:850, 250:1300]
    assert 0.03 < middle.mean() < 0.7
    rows, cols = np.nonzero(middle)
    assert np.ptp(rows) > 0.25 * middle.shape[0] or np.ptp(cols) > 0.25 * middle.shape[1]
    # nothing is clipped: the last columns and rows are background
    assert not drawn[:, -8:].any() and not drawn[-6:, :].any()


def test_von_mises_picture_has_its_colour_bar_and_peak_in_the_title(hinge_run):
    out, res = hinge_run
    img = _rgb(out / "von_mises.png")
    bar = img[200:750, int(0.87 * 1600) : int(0.92 * 1600)]
    saturated = (bar.max(axis=2) - bar.min(axis=2)) > 100  # the jet colour bar
    assert saturated.mean() > 0.3
    md = (out / "report.md").read_text()
    # the caption (and the picture's title) quote the peak results.json reports
    assert f"peak {res['von_mises_peak_MPa']:.4g} MPa in part" in md


def test_picture_matches_its_baseline():
    """The frame's von Mises picture against tests/baselines (ATHENA_UPDATE_BASELINES=1
    rewrites it).  Tolerance: software OpenGL differs by antialiasing between versions,
    so the mean difference may reach 1 % of full scale and 2 % of pixels may differ by
    more than a quarter of it; a moved camera, a new colour map or a lost part fails."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        run(FRAME, Path(tmp) / "o", ["output.images=true"], quiet=True)
        got = _rgb(Path(tmp) / "o" / "von_mises.png")
        base = BASELINES / "frame_von_mises.png"
        if os.environ.get("ATHENA_UPDATE_BASELINES") == "1":
            BASELINES.mkdir(exist_ok=True)
            Image.fromarray(got.astype(np.uint8)).save(base)
    ref = _rgb(base)
    assert got.shape == ref.shape
    diff = np.abs(got - ref).max(axis=2) / 255.0
    assert diff.mean() < 0.01
    assert (diff > 0.25).mean() < 0.02


class _Strict(HTMLParser):
    VOID = frozenset({"meta", "img", "br", "hr", "link", "input"})

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.refs: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.refs += [v for k, v in attrs if k in ("src", "href") and v]
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, f"</{tag}> closes {self.stack[-1:]}"
        self.stack.pop()


def _check_html(path: Path, images: bool = True) -> str:
    text = path.read_text()
    p = _Strict()
    p.feed(text)
    p.close()
    assert p.stack == [], f"unclosed tags {p.stack}"
    assert bool(p.refs) == images
    assert all(r.startswith("data:image/png;base64,") for r in p.refs)
    assert not re.search(r"https?://", text.replace("Pisla", ""))  # no network needed
    return text


def test_html_report_is_well_formed_and_self_contained(hinge_run):
    out, _ = hinge_run
    text = _check_html(out / "report.html")
    n_images = len(re.findall(r"!\[[^]]*\]\(", (out / "report.md").read_text()))
    assert text.count("<img ") == n_images >= 4


def test_case_text_is_escaped_in_html(tmp_path):
    src = HINGE.read_text()
    evil = "<script>alert(1)</script> & 'x'"
    src = re.sub(r"^description:.*$", f'description: "{evil}"', src, flags=re.M)
    case = tmp_path / "hinge_pair.yaml"
    case.write_text(src)
    for f in ("hinge_pair.geo",):
        (tmp_path / f).write_text((HINGE.parent / f).read_text())
    run(case, tmp_path / "o", ["output.images=false"], quiet=True)
    text = _check_html(tmp_path / "o" / "report.html", images=False)
    assert "<script" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text


def _leaves(v, key=""):
    if isinstance(v, dict) and v:
        for k, x in v.items():
            yield from _leaves(x, f"{key}.{k}" if key else k)
    else:
        yield key, v


@pytest.fixture(scope="module")
def robot_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("robots")
    runs = {}
    for arch in ("athena1", "athena2"):
        out = base / arch
        runs[arch] = (out, run(CASES / f"{arch}.yaml", out, BEAM, quiet=True))
    return base, runs


@pytest.mark.parametrize("arch", ["athena1", "athena2"])
def test_reports_hold_every_results_value_and_every_table1_row(robot_runs, arch):
    _, runs = robot_runs
    out, _ = runs[arch]
    written = json.loads((out / "results.json").read_text())
    md = (out / "report.md").read_text()
    html = _check_html(out / "report.html")
    import html as h

    for key, value in _leaves(written):
        text = json.dumps(value, ensure_ascii=False)
        assert f"| {key} | {text.replace('|', chr(92) + '|')} |" in md, key
        assert h.escape(text) in html, key
    for label, row in PAPER_TABLE1.items():
        cells = [ref_cell(row[k]) for k in row]
        line = next(ln for ln in md.splitlines() if ln.startswith(f"| {label}"))
        assert all(c in line for c in cells), (label, line)


def test_comparison_report_sets_both_robots_beside_table1(robot_runs, tmp_path, capsys):
    _, runs = robot_runs
    out = tmp_path / "cmp"
    assert compare_main([str(runs["athena1"][0]), str(runs["athena2"][0]), "--out", str(out)]) == 0
    md = (out / "report.md").read_text()
    _check_html(out / "report.html")
    k1 = runs["athena1"][1]["stiffness_force_only_N_per_mm"]
    k2 = runs["athena2"][1]["stiffness_force_only_N_per_mm"]
    # the conclusion's factor is the ratio of the two runs' stiffnesses
    assert f"ATHENA-1 is {k1 / k2:.3g} times as stiff as ATHENA-2" in md
    for label in ("ATHENA-1", "ATHENA-2"):
        for key in ("tip_displacement_mm", "stiffness_N_per_mm", "von_mises_peak_MPa"):
            assert ref_cell(PAPER_TABLE1[label][key]) in md
    for f in ("a_von_mises.png", "b_von_mises.png", "a_displacement.png", "b_displacement.png"):
        assert (out / f).stat().st_size > 10_000
    # both drawn on one colour scale: the shared range is in both captions
    vm = max(r["von_mises_peak_MPa"] for _, r in runs.values())
    assert md.count(f"colour scale 0–{vm:.4g} MPa shared") == 2
    assert compare_main([str(tmp_path), str(runs["athena2"][0]), "--out", str(out)]) == 2
    assert "not the output of a run" in capsys.readouterr().err


def test_check_draws_the_model_without_solving(tmp_path, capsys):
    out = tmp_path / "chk"
    assert main([str(HINGE), "--out", str(out), "--check", "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "check.json",
        "parts.png",
    ]
    stats = json.loads((out / "check.json").read_text())
    assert stats["solved"] is False and stats["connectors"] == {"J": "hinge"}
    assert stats["elements_by_part"] == {"A": 254, "B": 254}
    assert "not solved" in capsys.readouterr().out


def test_a_fixed_camera_that_cuts_the_model_off_says_so(tmp_path):
    # the frame (400 x 300 mm) seen from 200 mm away through a 50 mm-high window
    close = [
        "output.images=true",
        "output.camera={position: [200, 150, 200], focal_point: [200, 150, 0], up: [0, 1, 0], "
        "parallel_scale: 25}",
    ]
    run(FRAME, tmp_path / "near", close, quiet=True)
    md = (tmp_path / "near" / "report.md").read_text()
    assert md.count("extends beyond this fixed camera's view") == 3
    far = [
        "output.images=true",
        "output.camera={position: [200, 150, 3000], "
        "focal_point: [200, 150, 0], up: [0, 1, 0], parallel_scale: 400}",
    ]
    run(FRAME, tmp_path / "far", far, quiet=True)
    assert "extends beyond" not in (tmp_path / "far" / "report.md").read_text()


def test_a_camera_looking_along_its_up_is_an_input_error(tmp_path, capsys):
    bad = "output.camera={position: [0, 0, 100], focal_point: [0, 0, 0], up: [0, 0, 1]}"
    assert main([str(FRAME), "--out", str(tmp_path / "o"), "--set", bad, "--quiet"]) == 2
    assert "line of sight" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


REFERENCE = ROOT / "reports" / "reference"


@pytest.mark.parametrize("arch", ["athena1", "athena2"])
def test_committed_reference_report_is_of_todays_model(arch):
    """reports/reference/<robot>/ must be regenerated (examples/reference_reports.py) when
    the default model changes: its results are of the case file's current model, and its
    report.md is the report of those results."""
    from geometry.athena_case import load_case
    from geometry.structure import model_fingerprint

    res = json.loads((REFERENCE / arch / "results.json").read_text())
    assert res["model_fingerprint"] == model_fingerprint(load_case(CASES / f"{arch}.yaml"))
    md = (REFERENCE / arch / "report.md").read_text()
    for key, value in _leaves(res):
        text = json.dumps(value, ensure_ascii=False).replace("|", "\\|")
        assert f"| {key} | {text} |" in md, key
    for name in res["images"]["files"]:
        assert (REFERENCE / arch / name).stat().st_size > 10_000
    _check_html(REFERENCE / arch / "report.html")


def test_pictures_keep_the_analysis_note_when_the_run_warns(tmp_path):
    # 1e5 N on the frame: stress beyond yield and a large displacement, two warnings
    res = run(
        FRAME, tmp_path / "o", ["output.images=true", "loads.0.total=[0, 0, -1e5]"], quiet=True
    )
    assert len(res["warnings"]) >= 1
    md = (tmp_path / "o" / "report.md").read_text()
    captions = [ln for ln in md.splitlines() if ln.startswith(("*von Mises", "*displacement"))]
    assert len(captions) == 2
    assert all("linear static step" in c for c in captions)
    assert not any(w in c for w in res["warnings"] for c in captions)


def test_the_appendix_gives_each_value_its_own_unit():
    """Each row of the appendix carries the unit of that value, not of its whole entry:
    the units stated by the names (``frequencies_Hz``, ``K_axis_N_per_mm``), a buckling
    factor dimensionless beside frequencies in Hz, an iteration count none, and members
    that share their entry's units keep them (a connector's force, "N, N·mm")."""
    from fem.output.report import appendix

    res = {
        "dynamics": {"frequencies_Hz": [65.2], "buckling_factors": [33.8], "unknowns": 1314},
        "nonlinear": {"tip_displacement_mm": [0.0, 0.0, 1.0], "iterations": 3},
        "stiffness_map": {"K_axis_N_per_mm": {"min": 1.0, "softest_at_mm": [0, 0, 0]}},
        "connector_forces": {"R1R": [0.0] * 6},
        "tip_stiffness": {"principal_rotational_Nmm_per_rad": [1.0], "stiffness": [[1.0]]},
    }
    (table,) = appendix(res).blocks
    unit = {key: u for key, _, u in table.rows}
    assert unit == {
        "dynamics.frequencies_Hz": "Hz",
        "dynamics.buckling_factors": "-",
        "dynamics.unknowns": "",
        "nonlinear.tip_displacement_mm": "mm",
        "nonlinear.iterations": "",
        "stiffness_map.K_axis_N_per_mm.min": "N/mm",
        "stiffness_map.K_axis_N_per_mm.softest_at_mm": "mm",
        "connector_forces.R1R": "N, N·mm",
        "tip_stiffness.principal_rotational_Nmm_per_rad": "N·mm/rad",
        "tip_stiffness.stiffness": "N/mm, N·mm/rad",
    }
