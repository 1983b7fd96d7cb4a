"""Strain energy by part and by elastic connector, and the compliance budget built on it.

For a displacement ``u`` the total strain energy ½ uᵀ K u is a sum over the element
blocks (parts) and the connector springs, because K is assembled from them.  Under a
single force F (supports fixed at zero, no other load) Clapeyron's theorem gives
F·δ = 2U, so the displacement along the load, F·δ / |F|, splits exactly into the shares
2 U_i / |F| of the parts and elastic joints: where the stiffness is lost.
"""

from __future__ import annotations

import numpy as np

from fem import elements
from fem.constraints import connectors as conn
from fem.dofs import DofMap
from fem.elements import solid
from fem.model import Model

CHUNK_CELLS = 40_000  # the same bound on element work arrays as the assembly


def energy_by_part(model: Model, dm: DofMap, u: np.ndarray) -> dict[str, float]:
    """``{part: ½ Σ_e u_eᵀ K_e u_e}`` N·mm for the full displacement vector ``u`` ``(n_dofs,)``."""
    out: dict[str, float] = {}
    for part in model.parts:
        nc = elements.n_comp(part)
        total = 0.0
        for s in range(0, part.cells.shape[0], CHUNK_CELLS):
            cells = part.cells[s : s + CHUNK_CELLS]
            ue = u[dm.element_dofs(cells, nc)]  # (e, m)
            if elements.family(part.kind).is_solid:
                # ½ Σ_q dV ε:σ on the stiffness rule: u_eᵀ K_e u_e without forming K_e
                # (a third of the time at 300k DOFs)
                geo = solid.geometry(part.kind, model.points[cells], where=f"part {part.name!r}")
                eps = solid.strain(geo, ue.reshape(ue.shape[0], -1, nc)[..., :3])
                sig = solid.stress(eps, part.material.E, part.material.nu)
                total += 0.5 * float(np.einsum("eqij,eqij,eq->", eps, sig, geo.dV))
            else:
                ke = elements.stiffness(part, model.points[cells])  # (e, m, m)
                total += 0.5 * float(np.einsum("ei,eij,ej->", ue, ke, ue))
        out[part.name] = total
    return out


def energy_by_connector(model: Model, dm: DofMap, u: np.ndarray) -> dict[str, float]:
    """``{connector: ½ Σ k_i (D u)_i²}`` N·mm over the sprung components of each connector."""
    return {
        name: 0.5 * float(k @ (Ds @ u[ends]) ** 2)
        for name, Ds, k, ends in conn.spring_terms(model.connectors, model.points, dm.offset)
    }


def compliance_budget(
    model: Model, dm: DofMap, u_force: np.ndarray, force: np.ndarray
) -> dict[str, dict[str, dict[str, float]] | float]:
    """Share of the tip displacement along the load by part and by elastic connector.

    Args:
        u_force: ``(n_dofs,)`` displacement under the tip force alone (no gravity), mm/rad.
        force: ``(3,)`` the tip force, N.

    Returns:
        ``{"parts": {name: {"mm": 2 U_i / |F|, "share": U_i / U}}, "joints": {...},
        "total_mm": Σ mm}``, each group in decreasing order; ``total_mm`` equals F·δ / |F|
        (checked by the caller against the tip displacement).
    """
    F = float(np.linalg.norm(force))
    groups = {
        "parts": energy_by_part(model, dm, u_force),
        "joints": energy_by_connector(model, dm, u_force),
    }
    total = sum(sum(g.values()) for g in groups.values())
    out: dict[str, dict[str, dict[str, float]] | float] = {}
    for key, group in groups.items():
        out[key] = {
            name: {
                "mm": 2.0 * U / F if F > 0 else 0.0,
                "share": U / total if total > 0 else 0.0,
            }
            for name, U in sorted(group.items(), key=lambda kv: -kv[1])
        }
    out["total_mm"] = 2.0 * total / F if F > 0 else 0.0
    return out
