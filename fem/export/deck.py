"""One input deck being written: its model, labels, numbering, text blocks and warnings.

:func:`deck_text` is the pipeline: mesh and sets, materials and sections, the target's
constraints (:mod:`fem.export.abaqus` or :mod:`fem.export.calculix`), then the steps.
:func:`export_model` writes it atomically (a temporary file beside the target, renamed
at the end), so a refused export leaves nothing behind.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from fem.dofs import DofMap
from fem.export import text
from fem.export.mesh import Numbering
from fem.model import Model

Target = Literal["abaqus", "calculix"]
TARGETS: tuple[Target, ...] = ("abaqus", "calculix")


@dataclass
class ExtraNodes:
    """Nodes the deck adds to the model's (CalculiX: rotation, spring and constant nodes).

    Attributes:
        ids: ``(n,)`` node ids; xyz: ``(n, 3)`` mm; what: a comment line.
    """

    ids: np.ndarray
    xyz: np.ndarray
    what: str


@dataclass(frozen=True)
class ExportSummary:
    """What an export wrote (the CLI prints it).

    Attributes:
        target: ``"abaqus"`` or ``"calculix"``; path: the deck written (None: text only).
        nodes / elements: counts in the deck (added nodes and connector / spring elements
            included); node_sets / element_sets / surfaces: named sets written.
        constraints: ``{kind: count}`` (couplings, connectors, ties, equations, …).
        warnings: every approximation or caveat, also written as comments in the deck.
    """

    target: str
    path: Path | None
    nodes: int
    elements: int
    node_sets: int
    element_sets: int
    surfaces: int
    constraints: dict[str, int]
    warnings: tuple[str, ...]

    def lines(self) -> list[str]:
        """The terminal summary: one line of counts, one per warning."""
        cons = ", ".join(f"{v:,} {k}" for k, v in self.constraints.items() if v) or "none"
        head = (
            f"wrote {self.path} ({self.target}): {self.nodes:,} nodes, {self.elements:,} "
            f"elements, {self.node_sets:,} node sets, {self.element_sets:,} element sets, "
            f"{self.surfaces:,} surfaces; constraints: {cons}; {len(self.warnings)} warning(s)"
        )
        return [head, *(f"warning: {w}" for w in self.warnings)]


@dataclass
class Deck:
    """A deck under construction (mutable: the writers append to it in order).

    Attributes:
        model / dm: the model and its DOF map (:func:`fem.solve.analysis.build_dofmap`).
        target: the code the deck is for; approximate: write nearest equivalents of what
            the target cannot express (with a warning) instead of refusing.
        numbering: element ids of the parts; next_element: the next free element id.
        rot_id: ``(n_points,)`` CalculiX only: the node whose DOFs 1–3 carry the rotations
            of a 6-DOF node that no beam or shell gives rotations (0: none).
        blocks: model-data text in order; steps: step text; extra_nodes: added nodes.
        materials: ``{material key: label}``; pressure_plans: ``{id(load): plan}``
            (:class:`fem.export.abaqus.PressurePlan`); support_sets: Abaqus ``[(node set
            label, support)]``; mass_elsets: the point masses' element sets (gravity).
    """

    model: Model
    dm: DofMap
    target: Target
    approximate: bool
    labels: text.Labels = field(default_factory=text.Labels)
    numbering: Numbering | None = None
    next_element: int = 1
    rot_id: np.ndarray | None = None
    blocks: list[str] = field(default_factory=list)
    steps: list[str] = field(default_factory=list)
    extra_nodes: list[ExtraNodes] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    constraints: dict[str, int] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    materials: dict[str, str] = field(default_factory=dict)
    pressure_plans: dict[int, object] = field(default_factory=dict)
    support_sets: list[tuple[str, object]] = field(default_factory=list)
    mass_elsets: list[str] = field(default_factory=list)

    @property
    def width(self) -> int | None:
        """Characters a real number may take (CalculiX: 20; Abaqus: no field limit)."""
        return text.CALCULIX_REAL_WIDTH if self.target == "calculix" else None

    def real(self, x: float) -> str:
        """:func:`fem.export.text.real` for this deck's target."""
        return text.real(x, self.width)

    def table(self, *columns: np.ndarray) -> str:
        """:func:`fem.export.text.table` for this deck's target."""
        return text.table(*columns, width=self.width)

    def add(self, *chunks: str) -> None:
        """Append model-data text (empty chunks are skipped)."""
        self.blocks.extend(c for c in chunks if c)

    def warn(self, message: str) -> None:
        """Record a warning (printed by the CLI and written as a comment in the deck)."""
        self.warnings.append(message)

    def count(self, kind: str, n: int = 1) -> None:
        self.constraints[kind] = self.constraints.get(kind, 0) + n

    def new_nodes(self, xyz: np.ndarray, what: str) -> np.ndarray:
        """Add nodes at ``xyz`` ``(n, 3)`` mm after every node so far; return their ids."""
        start = self.model.points.shape[0] + sum(e.ids.size for e in self.extra_nodes) + 1
        ids = start + np.arange(xyz.shape[0], dtype=np.int64)
        self.extra_nodes.append(ExtraNodes(ids, np.asarray(xyz, float).reshape(-1, 3), what))
        return ids

    def new_elements(self, n: int) -> np.ndarray:
        """Reserve ``n`` element ids after the parts' (connector and spring elements)."""
        ids = self.next_element + np.arange(n, dtype=np.int64)
        self.next_element += n
        return ids

    def dof_ids(self, dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Global DOFs ``(n,)`` → (node id, degree of freedom 1–6) in the deck.

        Abaqus: node + 1, component + 1.  CalculiX: a rotation of a node without beam or
        shell elements is DOF 1–3 of its rotation node (:attr:`rot_id`)."""
        node, comp = self.dm.node_of_dof()
        n, c = node[dofs], comp[dofs]
        ids, dof = n + 1, c + 1
        if self.rot_id is not None:
            moved = (c >= 3) & (self.rot_id[n] > 0)
            ids = np.where(moved, self.rot_id[n], ids)
            dof = np.where(moved, c - 2, dof)
        return ids.astype(np.int64), dof.astype(np.int64)


def node_block(deck: Deck) -> str:
    """``*NODE``: the model's points (ids 1…n, reference points last) and added nodes."""
    X = deck.model.points
    ids = np.arange(1, X.shape[0] + 1, dtype=np.int64)
    n_rp = len(deck.model.reference_points)
    out = [
        text.comment(f"{X.shape[0]:,} nodes, mm (reference points are the last {n_rp})"),
        "*NODE",
        deck.table(ids, X),
    ]
    for e in deck.extra_nodes:
        out += [text.comment(e.what), "*NODE", deck.table(e.ids, e.xyz)]
    return "\n".join(out)


def deck_text(
    model: Model, target: Target = "abaqus", approximate: bool = False, heading: str = ""
) -> tuple[str, ExportSummary]:
    """The input deck of ``model`` for ``target`` and its summary (nothing written).

    Raises:
        InputError: the target cannot express part of the model exactly and
            ``approximate`` is False (CalculiX: beam and shell parts, prescribed values
            through equations), or the model's constraints are inconsistent (the engine
            refuses them too).
    """
    from fem.export import abaqus, calculix
    from fem.solve.analysis import build_dofmap

    if target not in TARGETS:
        raise ValueError(f"unknown export target {target!r}; known: {', '.join(TARGETS)}")
    deck = Deck(model, build_dofmap(model), target, approximate)
    deck.numbering = Numbering.of(model)
    deck.next_element = deck.numbering.n_elements + 1
    if target == "calculix":
        calculix.check_expressible(deck)
        calculix.rotation_nodes(deck)
    abaqus.mesh_blocks(deck)
    abaqus.mass_blocks(deck)
    abaqus.material_blocks(deck)
    abaqus.surface_loads_model_data(deck)
    if target == "abaqus":
        abaqus.constraint_blocks(deck)
    else:
        calculix.constraint_blocks(deck)
    abaqus.step_blocks(deck)
    head = [
        "*HEADING",
        (heading or "athena-fem model").replace("\n", " ")[: text.MAX_LINE],
        text.comment(
            f"Written by athena-fem (python -m fem.export) for {target}: the model the engine "
            "solves.  Units mm, N, MPa, tonne, s.  Every number is written to full double "
            "precision (repr)"
            + (
                ", except that CalculiX reads reals in 20-character fields: a longer one is "
                "rounded to fit (14 or more significant digits)."
                if target == "calculix"
                else "."
            )
        ),
        *(text.comment(f"WARNING: {w}") for w in deck.warnings),
    ]
    if deck.labels.renamed:
        head.append(
            text.comment(
                "labels (names changed to Abaqus rules: at most 80 characters, letters, "
                "digits and _, case-insensitive unique):"
            )
        )
        head += [text.comment(f"  {ns} {name!r} -> {lab}") for ns, name, lab in deck.labels.renamed]
    body = "\n".join([*head, node_block(deck), *deck.blocks, *deck.steps]) + "\n"
    abaqus.check_line_lengths(body)
    n_nodes = model.points.shape[0] + sum(e.ids.size for e in deck.extra_nodes)
    summary = ExportSummary(
        target,
        None,
        n_nodes,
        deck.next_element - 1,
        deck.counts.get("nsets", 0),
        deck.counts.get("elsets", 0),
        deck.counts.get("surfaces", 0),
        dict(deck.constraints),
        tuple(deck.warnings),
    )
    return body, summary


def export_model(
    model: Model,
    path: str | Path,
    target: Target = "abaqus",
    approximate: bool = False,
    heading: str = "",
) -> ExportSummary:
    """Write the deck of ``model`` to ``path`` (atomically: nothing is written on error).

    Args:
        target: ``"abaqus"`` or ``"calculix"``.
        approximate: CalculiX: write what ccx would not solve as the engine does (beam
            and shell parts, prescribed values carried through equations) with a warning
            each, instead of refusing.
        heading: the ``*HEADING`` line (case name and description).
    """
    path = Path(path)
    body, summary = deck_text(model, target, approximate, heading)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "w", encoding="ascii", errors="replace") as fh:
            fh.write(body)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 is for the temporary file only
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return dataclasses.replace(summary, path=path)
