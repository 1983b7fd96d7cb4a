"""Cases that a plugin generates (robot architectures), and the plain case they become.

A case file with an ``architecture:`` key is not meshed by the engine: the plugin
registered for that architecture under the entry-point group
``athena_fem.architectures`` (``geometry`` registers ATHENA-1/-2 in ``pyproject.toml``)
turns it into a :class:`GeneratedCase` — a generic case mapping plus its mesh — which
the engine solves like any other. The engine never imports the plugin's package; it
only looks the name up. Every such run writes the generated model as a plain case
(``model.yaml`` + ``model.inp``, Abaqus input read back through meshio with every
coordinate to 17 significant digits), so ``python -m fem.run <out>/model.yaml``
reproduces the numbers without the plugin.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fem import casefile
from fem.errors import InputError
from fem.mesh.topology import MeshData

ARCHITECTURE_GROUP = "athena_fem.architectures"
PLAIN_CASE = "model.yaml"
PLAIN_MESH = "model.inp"


@dataclass(frozen=True)
class GeneratedCase:
    """What an architecture plugin returns.

    Attributes:
        data: a generic case mapping (fem/case/schema.py); ``mesh.file`` is set on writing.
        mesh: its mesh: cell sets (parts), node sets (coupling surfaces, joint ends).
        results: extra ``results.json`` entries (e.g. the paper's numbers to compare).
        report: extra markdown for ``report.md``.
        summary: extra (label, text) rows for the printed summary.
        warnings: notes about the generated model (assumptions a reader must see).
        extras: more analysis the plugin runs after the solve, as ``extras(folder, images,
            model, solution)`` (the solved :class:`fem.model.Model` and its linear
            :class:`fem.solve.analysis.Solution`) → ``(pictures [(file, caption)] it wrote
            into folder, results entries, report markdown)``; e.g. the robots' stiffness
            map over the workspace and their nonlinear step.
    """

    data: dict[str, Any]
    mesh: MeshData
    results: dict[str, Any] = field(default_factory=dict)
    report: str = ""
    summary: list[tuple[str, str]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    extras: Callable[..., tuple[list[tuple[str, str]], dict[str, Any], str]] | None = None


Builder = Callable[[Path, dict, dict], GeneratedCase]


def builder(architecture: Any, where: str) -> Builder:
    """The plugin that builds ``architecture``, or an InputError listing the known ones."""
    known = {ep.name: ep for ep in entry_points(group=ARCHITECTURE_GROUP)}
    if not isinstance(architecture, str) or architecture not in known:
        close = difflib.get_close_matches(str(architecture), list(known), n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise InputError(
            f"unknown architecture {architecture!r}",
            where,
            f"{hint}known: {', '.join(sorted(known)) or 'none (is athena-fem installed?)'}",
        )
    return known[architecture].load()


def plain_case_data(gen: GeneratedCase) -> dict[str, Any]:
    """The generated mapping with ``mesh.file`` pointing at the written mesh."""
    data = casefile.plain(gen.data)
    data["mesh"] = {"file": PLAIN_MESH}
    # its own name, so that rerunning it writes beside the run that generated it
    # (reports/<name>-model/) instead of into the folder that holds it
    data["name"] = f"{data['name']}-model"
    return data


def write_plain_case(gen: GeneratedCase, folder: Path, header: str = "") -> Path:
    """Write ``model.yaml`` + ``model.inp`` into ``folder``; return the YAML path.

    Floats are written by ``repr`` (YAML) and with 17 significant digits (meshio's Abaqus
    writer), so reading the pair back gives bit-identical input.
    """
    import meshio

    m = gen.mesh
    blocks, sets = [], {}
    for name, (ctype, conn) in m.cell_sets.items():
        sets[name] = len(blocks)
        blocks.append(meshio.CellBlock(ctype, np.asarray(conn)))
    # facet sets that are not already a cell set (surfaces used by couplings) go as triangles
    for name, fac in m.facet_sets.items():
        if name not in sets:
            sets[name] = len(blocks)
            blocks.append(meshio.CellBlock("triangle6" if fac.shape[1] == 6 else "triangle", fac))
    cell_sets = {
        name: [np.arange(len(b.data)) if i == k else np.zeros(0, int) for i, b in enumerate(blocks)]
        for name, k in sets.items()
    }
    point_sets = {k: np.asarray(v) for k, v in m.node_sets.items() if k not in sets}
    meshio.Mesh(m.points, blocks, point_sets=point_sets, cell_sets=cell_sets).write(
        folder / PLAIN_MESH
    )
    text = yaml.safe_dump(plain_case_data(gen), sort_keys=False, width=100, allow_unicode=True)
    path = folder / PLAIN_CASE
    path.write_text(header + text)
    return path
