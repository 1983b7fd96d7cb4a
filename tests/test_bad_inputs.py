"""Bad inputs end to end through the CLI (issue 11, item 7): each one is refused with exit
status 2, a message that names the file — and the line the defect is on, where it has one —
a fix (the ``  -> …`` line of :class:`~fem.errors.InputError`), no traceback, and nothing
written (the tree of the test folder, which is also the current folder, is byte for byte
what it was: no --out folder, no temporary sibling, no ``reports/``).

Every case is a small edit of one valid case: a 100 × 10 × 10 mm TET4 bar (a structured box
of 60 Kuhn tetrahedra, :func:`helpers.box_tet4`, in an Abaqus .inp written with meshio, so
that nothing is meshed), root fixed, 100 N at the tip.  The expected line is found in the
edited text by its content, independently of :func:`fem.casefile.where`.
"""

from __future__ import annotations

import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import meshio
import numpy as np
import pytest
from helpers import boundary_facets, box_tet4

from fem.run import EXIT_INPUT, EXIT_INTERRUPTED, main

ROOT = Path(__file__).resolve().parents[1]
CANTILEVER = ROOT / "cases" / "verification" / "cantilever.yaml"

CASE = """\
name: bar
description: a 100 x 10 x 10 mm TET4 bar, root fixed, 100 N at the tip.
mesh: {file: bar.inp}
parts:
  - {name: body, cells: body, material: steel-s355}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip load, type: force, nodes: tip, total: [0, 0, -100]}
output: {tip: tip, images: false}
"""
PART = "  - {name: body, cells: body, material: steel-s355}\n"
LOAD = "{name: tip load, type: force, nodes: tip, total: [0, 0, -100]}"
SUPPORT = "  - {name: root, nodes: root, fix: [ux, uy, uz]}\n"


def bar_mesh() -> meshio.Mesh:
    """The bar: cell sets ``body`` (tetra), ``tip_face`` (2 triangles at x = 100), ``rod``
    (10 lines along the edge y = z = 0); node sets ``root`` (x = 0), ``tip`` (x = 100) and
    ``empty`` (no nodes)."""
    p, c = box_tet4((10, 1, 1), (100.0, 10.0, 10.0))
    f = boundary_facets(c)
    tip_face = f[np.isclose(p[f][:, :, 0], 100.0).all(axis=1)]
    edge = np.flatnonzero(np.isclose(p[:, 1], 0.0) & np.isclose(p[:, 2], 0.0))
    edge = edge[np.argsort(p[edge, 0])]
    lines = np.column_stack([edge[:-1], edge[1:]])
    none = np.zeros(0, np.int64)
    return meshio.Mesh(
        p,
        [("tetra", c), ("triangle", tip_face), ("line", lines)],
        point_sets={
            "root": np.flatnonzero(np.isclose(p[:, 0], 0.0)),
            "tip": np.flatnonzero(np.isclose(p[:, 0], 100.0)),
            "empty": none,
        },
        cell_sets={
            "body": [np.arange(len(c)), none, none],
            "tip_face": [none, np.arange(len(tip_face)), none],
            "rod": [none, none, np.arange(len(lines))],
        },
    )


# --- mesh defects (each edits the meshio mesh in place before it is written) -------------


def invert_three(m: meshio.Mesh) -> None:
    """Cells 0-2 left-handed: corners 1 and 2 swapped."""
    m.cells[0].data[:3] = m.cells[0].data[:3][:, [0, 2, 1, 3]]


def flatten_one(m: meshio.Mesh) -> None:
    """Cell 5 made of four nodes of the root face x = 0: no volume."""
    m.cells[0].data[5] = np.flatnonzero(np.isclose(m.points[:, 0], 0.0))[:4]


def repeat_corner(m: meshio.Mesh) -> None:
    """Cell 7 names one node twice (a collapsed edge)."""
    m.cells[0].data[7, 3] = m.cells[0].data[7, 2]


def nan_node(m: meshio.Mesh) -> None:
    m.points[7, 2] = np.nan


def as_gmsh_with_nan(folder: Path, m: meshio.Mesh) -> None:
    """The body alone in a gmsh 2.2 .msh (read by gmsh, not meshio), node 3 at y = NaN."""
    m.points[3, 1] = np.nan
    n = len(m.cells[0].data)
    meshio.write(
        folder / "bar.msh",
        meshio.Mesh(
            m.points,
            [m.cells[0]],
            cell_data={"gmsh:physical": [np.ones(n, int)], "gmsh:geometrical": [np.ones(n, int)]},
            field_data={"body": np.array([1, 3])},
        ),
        file_format="gmsh22",
        binary=False,
    )


@dataclass(frozen=True)
class Bad:
    """One bad input: edits of :data:`CASE` and/or of the mesh, extra CLI arguments, and
    what the refusal must say.

    Attributes:
        edits: ``(old, new)`` replacements in the case text (each ``old`` must occur).
        line: text of the line the defect is on (in the edited case; exactly one line holds
            it); the message must cite ``case.yaml:<that line>``.  None: no line to cite.
        says: pieces the message must hold.
        mesh: edits the meshio mesh before it is written as ``bar.inp``.
        files: writes files into the case folder after the case and mesh are written.
        args: more CLI arguments.
        out: the --out path made from the test folder (default ``<folder>/out``).
        names: which path the first message line must name: the case file, or --out.
    """

    edits: tuple[tuple[str, str], ...] = ()
    line: str | None = None
    says: tuple[str, ...] = ()
    mesh: Callable[[meshio.Mesh], None] | None = None
    files: Callable[[Path, meshio.Mesh], None] | None = None
    args: tuple[str, ...] = ()
    out: Callable[[Path], Path] | None = None
    names: str = "case"


def _part(item: str) -> tuple[str, str]:
    """An edit that adds a second part (a flow mapping) after the bar's."""
    return (PART, f"{PART}  - {item}\n")


def _section(key: str, item: str) -> tuple[str, str]:
    """An edit that adds a section ``key`` of one item before ``supports:``."""
    return ("supports:", f"{key}:\n  - {item}\nsupports:")


def _rp(name: str, at: str = "[100, 5, 5]") -> tuple[str, str]:
    """An edit that adds a reference point ``name`` at ``at``."""
    return _section("reference_points", f"{{name: {name}, at: {at}}}")


HINGE = (
    "supports:",
    "reference_points:\n"
    "  - {name: a, at: [100, 5, 5]}\n"
    "  - {name: b, at: [100, 5, 5]}\n"
    "couplings:\n"
    "  - {name: cap, type: kinematic, reference: a, nodes: tip}\n"
    "connectors:\n"
    "  - {name: J, type: hinge, a: a, b: b, axis: [0, 1, 0]}\n"
    "supports:",
)


def _write(path: Path, text: str | bytes) -> Callable[[Path, meshio.Mesh], None]:
    def write(folder: Path, _: meshio.Mesh) -> None:
        target = folder / path
        target.write_bytes(text) if isinstance(text, bytes) else target.write_text(text)

    return write


def _remove(name: str) -> Callable[[Path, meshio.Mesh], None]:
    return lambda folder, _: (folder / name).unlink()


def _blocked_by_file(root: Path) -> Path:
    (root / "blocker").write_text("a regular file where a folder would go\n")
    return root / "blocker" / "out"


def _foreign_folder(root: Path) -> Path:
    (root / "mine").mkdir()
    (root / "mine" / "notes.txt").write_text("the user's own file\n")
    return root / "mine"


def _plain_file(root: Path) -> Path:
    (root / "results.txt").write_text("not a folder\n")
    return root / "results.txt"


BAD = {
    # --- YAML -------------------------------------------------------------------------
    "yaml-unclosed-bracket": Bad(
        (("total: [0, 0, -100]}", "total: [0, 0, -100}"),),
        "total: [0, 0, -100}",
        ("not valid YAML",),
    ),
    "yaml-tab-indent": Bad(
        ((SUPPORT, "\t- {name: root, nodes: root, fix: [ux, uy, uz]}\n"),),
        "\t- {name: root",
        ("not valid YAML", "'\\t'"),
    ),
    "yaml-duplicate-key": Bad(
        (("output:", "name: bar2\noutput:"),), "name: bar2", ("duplicate key 'name'",)
    ),
    "yaml-list-as-key": Bad(
        (("{name: root, nodes: root,", "{name: root, [a, b]: 1, nodes: root,"),),
        "[a, b]: 1",
        ("a key is a list or a mapping",),
    ),
    "case-not-a-mapping": Bad(
        files=_write(Path("case.yaml"), "- name: bar\n- mesh: {file: bar.inp}\n"),
        says=("a case file is a YAML mapping",),
    ),
    "case-not-utf8": Bad(files=_write(Path("case.yaml"), b"name: \xff\xfe bar\n"), says=("UTF-8",)),
    "case-file-missing": Bad(files=_remove("case.yaml"), says=("cannot read case file",)),
    # --- schema ------------------------------------------------------------------------
    "unknown-key": Bad(
        (("material: steel-s355}", "material: steel-s355, colour: red}"),),
        "colour: red",
        ("unknown key 'colour'", "allowed keys here: name, cells, material"),
    ),
    "misspelt-section": Bad(
        (("output:", "solvr: {method: superlu}\noutput:"),),
        "solvr:",
        ("unknown key 'solvr'", "did you mean 'solver'"),
    ),
    "wrong-type-list": Bad(
        (("total: [0, 0, -100]", "total: down"),),
        "total: down",
        ("valid list", "e.g. total: [0, 0, -30]"),
    ),
    "wrong-type-number": Bad(
        (("images: false}", "images: false, deformation_scale: big}"),),
        "deformation_scale: big",
        ("valid number", "deformation_scale: deformation scale of the images"),
    ),
    "missing-required-field": Bad(
        ((PART, "  - {name: body, cells: body}\n"),),
        "{name: body, cells: body}",
        ("required field 'material' is missing", "add material:"),
    ),
    "force-without-total": Bad(
        ((LOAD, "{name: tip load, type: force, nodes: tip}"),),
        "{name: tip load, type: force, nodes: tip}",
        ("a force load needs total", "LoadSpec in docs/case-file.md"),
    ),
    "follows-on-a-traction": Bad(
        ((LOAD, "{name: t, type: traction, facets: tip_face, total: [0, 0, 1], follows: true}"),),
        "{name: t, type: traction",
        ("follows applies to a pressure, or to a force or moment", "LoadSpec in docs"),
    ),
    "zero-thickness": Bad(
        (_part("{name: skin, cells: tip_face, material: steel-s355, thickness: 0}"),),
        "name: skin",
        ("greater than 0", "thickness: shell thickness, mm"),
    ),
    "negative-thickness": Bad(
        (_part("{name: skin, cells: tip_face, material: steel-s355, thickness: -1}"),),
        "name: skin",
        ("greater than 0 (got -1)",),
    ),
    "nan-load": Bad(
        (("total: [0, 0, -100]", "total: [0, 0, .nan]"),),
        "total: [0, 0, .nan]",
        ("nan is not a finite number", "loads[0].total[2]"),
    ),
    "overflowing-number": Bad(
        (_rp("far", "[1.0e+400, 5, 5]"),),
        "name: far",
        ("inf is not a finite number", "reference_points[0].at[0]"),
    ),
    "zero-tie-tolerance": Bad(
        (_section("ties", "{name: t, slave: tip, master: tip_face, tolerance: 0}"),),
        "name: t,",
        ("greater than 0", "tolerance: largest distance from a slave node"),
    ),
    # --- materials and sections -----------------------------------------------------------
    "nu-one-half": Bad(
        (("material: steel-s355", "material: {E: 2.1e5, nu: 0.5, density: 7.85e-9, yield: 355}"),),
        "nu: 0.5",
        ("nu must lie in (-1, 0.5), got 0.5", "Poisson's ratio"),
    ),
    "unknown-material": Bad(
        (("steel-s355", "steel-s999"),),
        "steel-s999",
        ("unknown material 'steel-s999'", "did you mean 'steel-s355'"),
    ),
    "beam-without-section": Bad(
        (_part("{name: rod, cells: rod, material: steel-s355}"),),
        "name: rod",
        ("part 'rod' is made of line cells", "needs section and orientation", "section: {type:"),
    ),
    # --- mesh files ---------------------------------------------------------------------
    "mesh-file-missing": Bad(
        (("bar.inp", "bra.inp"),), "mesh: {file: bra.inp}", ("bra.inp does not exist",)
    ),
    "mesh-file-empty": Bad(
        files=_write(Path("bar.inp"), ""),
        line="mesh: {file: bar.inp}",
        says=("bar.inp is an empty file",),
    ),
    "mesh-file-not-a-mesh": Bad(
        files=_write(Path("bar.inp"), "this is not a mesh\n"),
        line="mesh: {file: bar.inp}",
        says=("bar.inp has no nodes",),
    ),
    "inverted-tets": Bad(
        mesh=invert_three,
        line=PART.strip(),
        says=("3 of the 60 tetrahedra of cell set 'body' are inverted", "first cells [0, 1, 2]"),
    ),
    "flat-tet": Bad(
        mesh=flatten_one,
        line=PART.strip(),
        says=("1 of the 60 tetrahedra of cell set 'body' are degenerate", "first cells [5]"),
    ),
    "tet-with-a-repeated-node": Bad(
        mesh=repeat_corner, line=PART.strip(), says=("are degenerate", "first cells [7]")
    ),
    "nan-coordinate-inp": Bad(
        mesh=nan_node,
        line="mesh: {file: bar.inp}",
        says=("bar.inp: 1 node(s) have a NaN or infinite coordinate", "first nodes [7]"),
    ),
    "nan-coordinate-msh": Bad(  # the .msh holds the body only: no tip for output
        (("bar.inp", "bar.msh"), ("output: {tip: tip, images: false}", "output: {images: false}")),
        line="mesh: {file: bar.msh}",
        files=as_gmsh_with_nan,
        says=("bar.msh: 1 node(s) have a NaN or infinite coordinate",),
    ),
    # --- sets ------------------------------------------------------------------------------
    "cells-name-a-node-set": Bad(
        (("cells: body", "cells: root"),),
        "cells: root",
        ("no cell set named 'root'", "available: body, rod, tip_face"),
    ),
    "pressure-on-a-node-set": Bad(
        ((LOAD, "{name: p, type: pressure, facets: tip, value: 1}"),),
        "type: pressure",
        ("no facet set (surface group) named 'tip'", "available: tip_face"),
    ),
    "load-on-a-missing-set": Bad(
        (("nodes: tip,", "nodes: tpi,"),),
        "nodes: tpi",
        ("no node set named 'tpi'", "did you mean 'tip'"),
    ),
    "load-on-an-empty-set": Bad(
        (("nodes: tip,", "nodes: empty,"),), "nodes: empty", ("node set 'empty' is empty",)
    ),
    "tip-on-an-empty-set": Bad(
        (("output: {tip: tip", "output: {tip: empty"),),
        "tip: empty",
        ("node set 'empty' is empty",),
    ),
    "coupling-on-an-empty-set": Bad(
        (
            _rp("cap"),
            _section("couplings", "{name: c, type: kinematic, reference: cap, nodes: empty}"),
        ),
        "name: c,",
        ("node set 'empty' is empty",),
    ),
    "empty-set-name": Bad((("nodes: tip,", "nodes: '',"),), "nodes: ''", ("nodes",)),
    "part-names-repeat": Bad(
        (_part("{name: body, cells: body, material: aluminium-6061-t6}"),),
        "aluminium-6061-t6",
        ("part name 'body'",),
    ),
    "reference-point-names-repeat": Bad(
        (
            _section(
                "reference_points", "{name: cap, at: [100, 5, 5]}\n  - {name: cap, at: [0, 5, 5]}"
            ),
        ),
        "at: [0, 5, 5]",
        ("reference point name 'cap'",),
    ),
    "connector-axis-zero": Bad(
        ((HINGE[0], HINGE[1].replace("axis: [0, 1, 0]", "axis: [0, 0, 0]")),),
        "axis: [0, 0, 0]",
        ("axis",),
    ),
    # --- constraints and mechanisms (found by the solve; no single line) -------------------
    "reference-point-coupled-to-nothing": Bad(
        (_rp("lost"),),
        line="{name: lost,",  # the line of the entry the message names first
        says=("reference point 'lost' is free in ux", "attach the reference point"),
    ),
    "conflicting-supports": Bad(
        (
            (
                SUPPORT,
                SUPPORT
                + "  - {name: push, nodes: tip, prescribed: {ux: 0.1}}\n"
                + "  - {name: pull, nodes: tip, prescribed: {ux: 0.2}}\n",
            ),
        ),
        line="{name: push,",
        says=("supports 'push' and 'pull'", "different values", "give both the same value"),
    ),
    "part-held-by-nothing": Bad(
        (("supports:\n" + SUPPORT, ""),),
        line="{name: body,",
        says=("the model is a mechanism", "part 'body'", "support the part"),
    ),
    "hinge-left-free": Bad(
        (HINGE, ("nodes: tip,", "reference: b,")),
        line="{name: b,",
        says=("reference point 'b' is free in ry", "give the joint a stiffness"),
    ),
    # --- the command line ---------------------------------------------------------------------
    "set-without-equals": Bad(args=("--set", "mesh"), says=("--set 'mesh' is not key=value",)),
    "set-missing-item": Bad(
        args=("--set", "loads.3.total=[1, 2, 3]"), says=("loads has 1 item(s); there is no item 3",)
    ),
    "set-wrong-type": Bad(
        args=("--set", "loads.0.total=down"),
        line="type: force",
        says=("value from --set loads.0.total=down", "valid list"),
    ),
    "set-value-not-yaml": Bad(
        args=("--set", "loads.0.total=[1, 2"), says=("is not valid YAML", "quote the whole")
    ),
    "set-unknown-key": Bad(
        args=("--set", "solver.methd=amg"), says=("unknown key 'methd'", "did you mean 'method'")
    ),
    # --- the output folder --------------------------------------------------------------------
    "out-under-a-regular-file": Bad(out=_blocked_by_file, names="out", says=("blocker",)),
    "out-is-a-regular-file": Bad(out=_plain_file, names="out", says=("is not a folder",)),
    "out-holds-other-files": Bad(
        out=_foreign_folder, names="out", says=("no athena-fem run wrote it", "notes.txt")
    ),
    "out-is-the-case-folder": Bad(
        out=lambda root: root, names="out", says=("the folder of the case file",)
    ),
}


def _tree(root: Path) -> dict[str, tuple[int, bytes | None]]:
    """Every entry under ``root``: (mode, content or None for a folder)."""
    return {
        str(p.relative_to(root)): (p.stat().st_mode, None if p.is_dir() else p.read_bytes())
        for p in sorted(root.rglob("*"))
    }


def _line_of(text: str, piece: str) -> int:
    """1-based number of the one line of ``text`` that holds ``piece``."""
    hits = [i for i, ln in enumerate(text.splitlines(), 1) if piece in ln]
    assert len(hits) == 1, f"{piece!r} is on lines {hits}: the table's line is ambiguous"
    return hits[0]


@pytest.fixture(scope="module")
def mesh_text(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("mesh") / "bar.inp"
    meshio.write(path, bar_mesh())
    return path.read_text()


@pytest.mark.parametrize("bad", [pytest.param(b, id=k) for k, b in BAD.items()])
def test_bad_input_is_refused_with_file_line_and_fix(bad, tmp_path, monkeypatch, capsys, mesh_text):
    text = CASE
    for old, new in bad.edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    case = tmp_path / "case.yaml"
    case.write_text(text)
    if bad.mesh is None:
        (tmp_path / "bar.inp").write_text(mesh_text)
    else:
        m = bar_mesh()
        bad.mesh(m)
        meshio.write(tmp_path / "bar.inp", m)
    if bad.files is not None:
        bad.files(tmp_path, bar_mesh())
    out = bad.out(tmp_path) if bad.out is not None else tmp_path / "out"
    monkeypatch.chdir(tmp_path)
    before = _tree(tmp_path)

    code = main([str(case), "--out", str(out), "--quiet", *bad.args])

    err = capsys.readouterr().err
    assert code == EXIT_INPUT, err
    assert "Traceback" not in err
    first = err.splitlines()[0]
    named = case if bad.names == "case" else out
    assert first.startswith(f"error: {named}"), err
    if bad.line is not None:
        n = _line_of(text, bad.line)
        assert re.match(rf"error: {re.escape(str(case))}:{n}[ :]", first), f"not line {n}:\n{err}"
    else:  # no line to cite: the message must not invent one
        assert not re.match(rf"error: {re.escape(str(case))}:\d", first), err
    assert re.search(r"^  -> \S", err, re.MULTILINE), f"no fix line in:\n{err}"
    for piece in bad.says:
        assert piece in err, f"{piece!r} not in:\n{err}"
    assert _tree(tmp_path) == before  # nothing written, no temporary folder, no reports/


def test_the_unedited_case_runs(tmp_path, monkeypatch, capsys, mesh_text):
    """The battery's valid starting point runs (so each refusal is the edit's doing)."""
    (tmp_path / "case.yaml").write_text(CASE)
    (tmp_path / "bar.inp").write_text(mesh_text)
    monkeypatch.chdir(tmp_path)
    assert main(["case.yaml", "--out", "out", "--quiet"]) == 0, capsys.readouterr().err
    assert (tmp_path / "out" / "results.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bar.inp", "case.yaml", "out"]


INTERRUPTS = {
    # SIGINT when the factorisation is announced; ~33k DOFs, about 3 s uninterrupted
    "while-solving": ("2", "] factorize", 0.0),
    # SIGINT half a second into gmsh's meshing (about 3 s at size 0.8)
    "while-meshing": ("0.8", "] mesh ...", 0.5),
}


@pytest.mark.parametrize(
    "when",
    [
        "while-solving",
        "while-meshing",
    ],
)
def test_interrupted_run_exits_130_and_leaves_nothing(tmp_path, when):
    """Ctrl-C during a run of a TET10 cantilever: exit status 130 (128 + SIGINT,
    ``fem.run.EXIT_INTERRUPTED``), one line saying so and no traceback, and the run's
    temporary folder — there while it ran — gone with everything else it wrote."""
    size, stage, delay = INTERRUPTS[when]
    shutil.copy(CANTILEVER, tmp_path / "cantilever.yaml")
    shutil.copy(CANTILEVER.with_suffix(".geo"), tmp_path / "cantilever.geo")
    before = _tree(tmp_path)
    cmd = [sys.executable, "-m", "fem.run", "cantilever.yaml", "--out", "out", "--no-images"]
    proc = subprocess.Popen(
        [*cmd, "--set", f"mesh.size={size}"],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # a test run started in the background of a non-interactive shell (CI, nohup)
        # inherits SIGINT ignored, and Python then installs no Ctrl-C handler in the child:
        # give the child the terminal's default, as a user's shell would
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    seen, temp = [], []
    try:
        for line in proc.stderr:  # the progress lines
            seen.append(line)
            if stage in line:
                time.sleep(delay)
                temp = [p.name for p in tmp_path.iterdir() if p.name.startswith(".out.")]
                proc.send_signal(signal.SIGINT)
                break
        rest = proc.communicate(timeout=120)[1]
    finally:
        proc.kill()
    err = "".join(seen) + rest
    assert temp, f"no temporary folder while running:\n{err}"
    assert proc.returncode == EXIT_INTERRUPTED == 130, err
    assert "Traceback" not in err
    assert err.splitlines()[-1] == "interrupted: nothing written (the output folder is as it was)"
    assert _tree(tmp_path) == before  # no out/, no .out.* folder, no reports/
