"""External load vectors: nodal forces/moments, surface tractions/pressures.

Gravity is per element family (see :mod:`fem.elements`).  All vectors are full
``(n_dofs,)`` in N and N·mm.
"""

from __future__ import annotations

import numpy as np

from fem.dofs import DofMap
from fem.elements import surface
from fem.errors import InputError
from fem.model import NodalLoad, SurfaceLoad


def nodal_load(dm: DofMap, load: NodalLoad) -> np.ndarray:
    """``*CLOAD`` of ``total / n`` on each node of the set; moments need 6-DOF nodes."""
    f = np.zeros(dm.n_dofs)
    nodes = np.asarray(load.nodes, dtype=np.int64)
    total = np.asarray(load.total, float)
    share = total / nodes.size
    ncomp = 6 if np.any(total[3:] != 0) else 3
    try:
        dofs = dm.index(nodes[:, None], np.arange(ncomp)[None, :])
    except ValueError as exc:
        raise InputError(
            f"load {load.name!r}: a moment acts on nodes without rotational DOFs",
            fix="apply moments at a reference point coupled to the surface",
        ) from exc
    np.add.at(f, dofs.ravel(), np.broadcast_to(share[:ncomp], dofs.shape).ravel())
    return f


def surface_load(
    dm: DofMap, X: np.ndarray, load: SurfaceLoad, present: np.ndarray | None = None
) -> np.ndarray:
    """Area-consistent nodal loads of a uniform traction or a pressure on facets.

    Traction: t = total / A, f_a = t ∫ N_a dA.  Pressure (positive into the surface):
    f_a = p ∫ N_a n_in dA, with n_in from ``load.inward`` (pointing into the body).

    Args:
        X: ``(n_nodes, 3)`` the reference positions (they decide each facet's side).
        present: ``(n_nodes, 3)`` positions to integrate a pressure on instead (a
            following pressure of the nonlinear step: the deformed facets' area vectors,
            on the side the reference chose).
    """
    fac = np.asarray(load.facets, dtype=np.int64)
    N, dA = surface.area_vectors(X[fac])
    f_nodes = np.zeros((fac.shape[0], fac.shape[1], 3))
    if load.total is not None:
        area = np.linalg.norm(dA, axis=2)  # (e, q)
        A = area.sum()
        if A <= 0:
            raise InputError(f"load {load.name!r}: facet set has zero area")
        t = np.asarray(load.total, float) / A
        f_nodes = np.einsum("eq,qa,i->eai", area, N, t)
    else:
        sign = np.sign(np.einsum("eqi,ei->e", dA, load.inward))[:, None, None]
        if present is not None:
            dA = surface.area_vectors(present[fac])[1]
        f_nodes = load.pressure * np.einsum("eqi,qa->eai", dA * sign, N)
    dofs = dm.offset[fac][:, :, None] + np.arange(3)
    return np.bincount(dofs.ravel(), weights=f_nodes.ravel(), minlength=dm.n_dofs)
