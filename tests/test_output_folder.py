"""The output folder: a run replaces only what a run wrote (fem/output/folder.py).

Regressions for a run that deleted the user's files: ``--out`` on a folder of other files,
on the case's own folder, the current or the home folder, and a case named ``..``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import fem
from fem.errors import InputError
from fem.output.folder import MARKER
from fem.run import main

ROOT = Path(__file__).resolve().parents[1]
FRAME = ROOT / "cases" / "verification" / "frame.yaml"
RUN_FILES = ["model.vtu", "report.html", "report.md", "results.json"]


def _copy_case(folder: Path, name: str = "frame") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(FRAME.with_suffix(".geo"), folder / "frame.geo")
    case = folder / "frame.yaml"
    case.write_text(FRAME.read_text().replace("name: frame", f"name: {name!r}", 1))
    return case


def _run(case: Path, *args: str) -> int:
    return main([str(case), *args, "--no-images", "--quiet"])


def _tree(root: Path) -> dict[str, bytes | None]:
    """Every entry under ``root`` with its content (None for folders)."""
    return {
        str(p.relative_to(root)): None if p.is_dir() else p.read_bytes()
        for p in sorted(root.rglob("*"))
    }


def _marker(out: Path) -> dict:
    def no_constant(name):
        raise ValueError(name)

    return json.loads((out / MARKER).read_text(), parse_constant=no_constant)


@pytest.fixture
def no_solve(monkeypatch):
    """Fail the test if a refused run gets as far as meshing."""

    def build_model(*_a, **_k):
        raise AssertionError("the output folder must be checked before the model is built")

    monkeypatch.setattr("fem.case.build.build_model", build_model)


def test_folder_of_other_files_is_refused_and_left_intact(tmp_path, capsys):
    case = _copy_case(tmp_path / "case")
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.txt").write_text("four years of work")
    before = _tree(tmp_path)
    assert _run(case, "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert str(out) in err and "thesis.txt" in err and "--out" in err, err
    assert (out / "thesis.txt").read_text() == "four years of work"
    assert _tree(tmp_path) == before  # nothing else written, no temporary sibling


def test_refusal_comes_before_the_solve(tmp_path, no_solve):
    """A refused folder costs nothing: it is checked right after the case is read."""
    case = _copy_case(tmp_path / "case")
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.txt").write_text("four years of work")
    assert _run(case, "--out", str(out)) == 2


@pytest.mark.parametrize("kind", ["file", "symlink"])
def test_out_that_is_not_a_plain_folder_is_refused(tmp_path, capsys, no_solve, kind):
    case = _copy_case(tmp_path / "case")
    out = tmp_path / "out"
    if kind == "file":
        out.write_text("not a folder")
    else:
        (tmp_path / "elsewhere").mkdir()
        out.symlink_to(tmp_path / "elsewhere")
    before = _tree(tmp_path)
    assert _run(case, "--out", str(out)) == 2
    assert str(out) in capsys.readouterr().err
    assert _tree(tmp_path) == before


def test_empty_folder_is_written_with_a_marker(tmp_path):
    case = _copy_case(tmp_path / "case")
    out = tmp_path / "out"
    out.mkdir()
    assert _run(case, "--out", str(out)) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, *RUN_FILES])
    marker = _marker(out)
    assert marker["files"] == RUN_FILES
    assert marker["case"] == "frame" and marker["version"] == fem.__version__
    assert marker["written_utc"]
    assert {p.name for p in tmp_path.iterdir()} == {"case", "out"}  # no temporary sibling


def test_second_run_replaces_run_files_and_keeps_user_files(tmp_path):
    case = _copy_case(tmp_path / "case")
    out = tmp_path / "out"
    assert _run(case, "--out", str(out)) == 0
    # As if the first run had also drawn a picture that the second one does not.
    marker = _marker(out)
    marker["files"].append("von_mises.png")
    (out / MARKER).write_text(json.dumps(marker))
    (out / "von_mises.png").write_bytes(b"png")
    (out / "notes.txt").write_text("mine")
    assert _run(case, "--out", str(out), "--set", "loads.0.total=[0, 0, -200]") == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert not (out / "von_mises.png").exists()
    assert json.loads((out / "results.json").read_text())["load_N"] == [0, 0, -200]
    assert _marker(out)["files"] == RUN_FILES
    assert {p.name for p in tmp_path.iterdir()} == {"case", "out"}


def test_run_never_overwrites_a_file_its_marker_does_not_list(tmp_path, capsys):
    case = _copy_case(tmp_path / "case")
    out = tmp_path / "out"
    assert _run(case, "--out", str(out)) == 0
    marker = _marker(out)
    marker["files"].remove("report.md")  # report.md is now the user's
    (out / MARKER).write_text(json.dumps(marker))
    (out / "report.md").write_text("my own report")
    before = _tree(tmp_path)
    assert _run(case, "--out", str(out)) == 2
    assert "report.md" in capsys.readouterr().err
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("target", ["case folder", "its parent", "cwd", "cwd parent", "home"])
def test_protected_folders_are_refused(tmp_path, monkeypatch, capsys, target):
    case = _copy_case(tmp_path / "case")
    work, home = tmp_path / "work", tmp_path / "home"
    work.mkdir()
    home.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("HOME", str(home))
    out = {
        "case folder": case.parent,
        "its parent": tmp_path,
        "cwd": Path("."),
        "cwd parent": Path(".."),
        "home": home,
    }[target]
    # A valid run marker, so that only the protected-folder rule can refuse it.
    (out / MARKER).write_text(json.dumps({"files": []}))
    before = _tree(tmp_path)
    assert _run(case, "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert "never writes there" in err and "--out" in err, err
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("name", ["..", ".", ".hidden"])
def test_case_name_with_a_leading_dot_is_refused(tmp_path, monkeypatch, capsys, name):
    work = tmp_path / "work"
    case = _copy_case(work, name)
    (work / "thesis.txt").write_text("four years of work")
    monkeypatch.chdir(work)
    before = _tree(tmp_path)
    assert _run(case) == 2  # default output folder reports/<name>
    err = capsys.readouterr().err
    assert "name" in err and "may not start with a dot" in err, err
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("name", ["..", ".hidden"])
def test_robot_case_name_with_a_leading_dot_is_refused(tmp_path, name):
    from geometry.athena_case import load_case

    case = tmp_path / "athena1.yaml"
    case.write_text(
        (ROOT / "cases" / "athena1.yaml").read_text().replace("name: athena1", f"name: {name!r}", 1)
    )
    with pytest.raises(InputError, match="name"):
        load_case(case)
