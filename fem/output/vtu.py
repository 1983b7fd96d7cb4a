"""``model.vtu`` for ParaView (meshio), and the nodal fields it shares with the images."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem.elements import FAMILIES
from fem.elements.invariants import von_mises
from fem.solve.analysis import Solution


def nodal_stress(sol: Solution) -> np.ndarray:
    """``(n_nodes, 3, 3)`` MPa: each part's node-averaged stress tensor, zero where a part
    has none (beams, reference points)."""
    stress = np.zeros((sol.model.points.shape[0], 3, 3))
    for p in sol.model.parts:
        s = sol.stresses[p.name]
        if s.nodal is not None:
            stress[s.nodes] = s.nodal
    return stress


def write_vtu(path: Path, sol: Solution) -> None:
    """``model.vtu``: :func:`vtu_mesh` written by meshio."""
    vtu_mesh(sol).write(path)


def vtu_mesh(sol: Solution):
    """The ``meshio.Mesh`` of ``model.vtu``: the mesh with displacement, rotation, stress
    tensor and von Mises at the nodes, part id and element von Mises on the cells (the
    images draw the same object, so they need not read the file back)."""
    import meshio

    model = sol.model
    n = model.points.shape[0]
    stress = nodal_stress(sol)
    cells, part_id, cell_vm = [], [], []
    for i, p in enumerate(model.parts):
        cells.append((FAMILIES[p.kind].meshio, p.cells))
        part_id.append(np.full(p.cells.shape[0], i, dtype=np.int32))
        cell_vm.append(sol.stresses[p.name].cell_von_mises)
    point_data = {
        "displacement": np.nan_to_num(sol.displacement),
        "rotation": np.nan_to_num(sol.rotation),
        "stress": stress.reshape(n, 9),
        "von_mises": von_mises(stress),
    }
    mesh = meshio.Mesh(
        model.points,
        cells,
        point_data=point_data,
        cell_data={"part_id": part_id, "von_mises_cell": cell_vm},
    )
    return mesh
