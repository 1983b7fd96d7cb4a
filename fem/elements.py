"""Element families behind one interface, so assembly and recovery never branch on kind.

For each part: ``n_comp`` DOFs per node used by the element, ``stiffness(part, X)``
``(n_cells, m, m)``, ``body_load(part, X, a)`` ``(n_cells, m)`` and
``stress(part, X, ue)`` → :class:`PartStress`.  ``X`` is ``(n_cells, n_nodes, 3)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fem import solid
from fem.model import Part
from fem.stress import von_mises


@dataclass(frozen=True)
class PartStress:
    """Stress results of one part.

    Attributes:
        nodal: ``(n_part_nodes, 3, 3)`` stress tensor averaged at the part's nodes, MPa
            (solids; shells: the worse of top/bottom by von Mises), or None (beams).
        nodes: ``(n_part_nodes,)`` global node indices of ``nodal``.
        cell_von_mises: ``(n_cells,)`` peak von Mises per cell, MPa.
        peak_von_mises: the part's peak, MPa (from the node-averaged field for solids,
            the usual contour-plot peak; the integration-point peak is in ``qp_peak``).
        qp_peak: peak von Mises over the integration points / fibres, MPa.
    """

    nodal: np.ndarray | None
    nodes: np.ndarray
    cell_von_mises: np.ndarray
    peak_von_mises: float
    qp_peak: float


def _nodal_average(cells: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Average per-cell nodal tensors ``(e, a, 3, 3)`` at the part's nodes → (nodes, (n, 3, 3))."""
    nodes, inv = np.unique(cells.ravel(), return_inverse=True)
    M = sp.csr_matrix((np.ones(inv.size), (inv, np.arange(inv.size))), shape=(nodes.size, inv.size))
    cnt = np.asarray(M.sum(axis=1)).ravel()
    avg = (M @ values.reshape(-1, 9)) / cnt[:, None]
    return nodes, avg.reshape(-1, 3, 3)


def n_comp(part: Part) -> int:
    """DOFs per node the element family uses (3 solids, 6 beams and shells)."""
    return 3 if part.kind in solid.ELEMENTS else 6


def _geo(part: Part, X: np.ndarray) -> solid.Geometry:
    return solid.geometry(part.kind, X, where=f"part {part.name!r}")


def stiffness(part: Part, X: np.ndarray) -> np.ndarray:
    m = part.material
    if part.kind in solid.ELEMENTS:
        return solid.stiffness(_geo(part, X), m.E, m.nu)
    if part.kind == "beam2":
        from fem import beam

        s = part.section
        return beam.beam_stiffness(
            X, E=m.E, G=m.G, **s.stiffness_props(), orientation=part.orientation
        )
    if part.kind == "tri3":
        from fem import shell

        return shell.shell_stiffness(X, part.thickness, m.E, m.nu)
    raise ValueError(f"unknown element kind {part.kind!r}")


def body_load(part: Part, X: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    m = part.material
    if part.kind in solid.ELEMENTS:
        return solid.body_load(_geo(part, X), m.density, acceleration)
    if part.kind == "beam2":
        from fem import beam

        return beam.beam_body_load(X, m.density * part.section.A, acceleration, part.orientation)
    if part.kind == "tri3":
        from fem import shell

        return shell.shell_body_load(X, m.density * part.thickness, acceleration)
    raise ValueError(f"unknown element kind {part.kind!r}")


def stress(
    part: Part, X: np.ndarray, ue: np.ndarray, acceleration: np.ndarray | None = None
) -> PartStress:
    """Stress recovery; ``ue`` ``(n_cells, n_nodes, n_comp)``.

    ``acceleration`` (gravity, mm/s²) lets beams subtract the fixed-end forces of their own
    weight, without which the end moments of a self-loaded beam would be wrong.
    """
    m = part.material
    cells = part.cells
    if part.kind in solid.ELEMENTS:
        geo = _geo(part, X)
        sig_qp = solid.stress(solid.strain(geo, ue[..., :3]), m.E, m.nu)  # (e, q, 3, 3)
        at_nodes = solid.qp_to_nodes(part.kind, sig_qp)  # (e, a, 3, 3)
        nodes, avg = _nodal_average(cells, at_nodes)
        vm_nodes = von_mises(avg)
        vm_qp = von_mises(sig_qp)
        return PartStress(avg, nodes, vm_qp.max(axis=1), float(vm_nodes.max()), float(vm_qp.max()))
    if part.kind == "beam2":
        from fem import beam

        s = part.section
        line_load = None
        if acceleration is not None:
            line_load = m.density * s.A * np.asarray(acceleration, float)
        vm = beam.beam_von_mises(
            X,
            ue.reshape(ue.shape[0], -1),
            E=m.E,
            G=m.G,
            **s.stiffness_props(),
            orientation=part.orientation,
            section=s,
            line_load=line_load,
        )
        nodes = np.unique(cells.ravel())
        return PartStress(None, nodes, vm, float(vm.max()), float(vm.max()))
    if part.kind == "tri3":
        from fem import shell

        sig = shell.shell_stress(X, ue.reshape(ue.shape[0], -1), part.thickness, m.E, m.nu)
        vm_layers = von_mises(sig)  # (e, 3)
        worst = np.take_along_axis(sig, vm_layers.argmax(axis=1)[:, None, None, None], 1)[:, 0]
        nodes, avg = _nodal_average(cells, np.repeat(worst[:, None], cells.shape[1], axis=1))
        vm = vm_layers.max(axis=1)
        return PartStress(avg, nodes, vm, float(vm.max()), float(vm.max()))
    raise ValueError(f"unknown element kind {part.kind!r}")
