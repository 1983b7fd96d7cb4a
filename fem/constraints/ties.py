"""Surface-to-surface ties (Abaqus ``*TIE``, position tolerance, no adjustment).

Each slave node is projected onto the master surface (TRI3 or TRI6 facets: faces of
TET4/TET10 parts or shell triangles) and follows the point it projects to,

    u_s = Σ_a N_a(ξ_s) u_a                                     (1)

with the master facet's own shape functions ``N_a`` (:func:`fem.elements.surface.shape`),
so a field the master surface interpolates exactly (any linear field) crosses the tie
unchanged: the patch test holds to round-off however the two meshes differ.  Slave
nodes carry the rows; they are eliminated like coupling nodes
(:mod:`fem.constraints.elimination`).

The search is vectorised: candidate (slave, facet) pairs are the pairs within
``tolerance + largest facet radius`` of each other (two k-d trees), each pair is
projected at once (Gauss–Newton on the facet, clamped to the triangle), and each slave
keeps its closest facet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fem.elements import surface
from fem.errors import InputError


@dataclass(frozen=True)
class TieProjection:
    """Where each slave node lands on the master surface.

    Attributes:
        slave: ``(m,)`` slave nodes tied (slave nodes that are master nodes are left out:
            they are the same node).
        masters: ``(m, k)`` nodes of the facet each slave lies on (k = 3 or 6).
        weights: ``(m, k)`` shape-function values N_a(ξ) there (they sum to 1).
        distance: ``(m,)`` slave-to-surface distance, mm.
    """

    slave: np.ndarray
    masters: np.ndarray
    weights: np.ndarray
    distance: np.ndarray


def _clamp_to_triangle(xi: np.ndarray) -> np.ndarray:
    """``xi`` ``(n, 2)`` pulled into the reference triangle ξ ≥ 0, η ≥ 0, ξ + η ≤ 1
    (negative coordinates to 0, then a point beyond the hypotenuse scaled onto it)."""
    xi = np.clip(xi, 0.0, None)
    s = xi.sum(axis=1)
    return xi / np.maximum(s, 1.0)[:, None]


def project_on_facets(p: np.ndarray, X: np.ndarray, iterations: int = 8) -> tuple:
    """Closest points of facets ``X`` ``(n, k, 3)`` to points ``p`` ``(n, 3)``, pair by pair.

    Gauss–Newton on ``x(ξ) = Σ N_a(ξ) X_a`` from the facet centroid, clamped to the
    reference triangle after each step (exact in one step on a flat TRI3 interior, a few
    on a curved TRI6).

    Returns:
        ``xi`` ``(n, 2)``, shape values ``N`` ``(n, k)`` and distances ``(n,)`` mm.
    """
    k = X.shape[1]
    xi = np.full((p.shape[0], 2), 1.0 / 3.0)
    for _ in range(iterations):
        N, dN = _shape_at(k, xi)
        x = np.einsum("na,nai->ni", N, X)
        J = np.einsum("nai,naj->nij", X, dN)  # (n, 3, 2)
        JtJ = np.einsum("nij,nik->njk", J, J)
        rhs = np.einsum("nij,ni->nj", J, p - x)
        det = JtJ[:, 0, 0] * JtJ[:, 1, 1] - JtJ[:, 0, 1] * JtJ[:, 1, 0]
        inv = (
            np.stack(
                [
                    np.stack([JtJ[:, 1, 1], -JtJ[:, 0, 1]], axis=1),
                    np.stack([-JtJ[:, 1, 0], JtJ[:, 0, 0]], axis=1),
                ],
                axis=1,
            )
            / np.where(det == 0, 1.0, det)[:, None, None]
        )
        xi = _clamp_to_triangle(xi + np.einsum("njk,nk->nj", inv, rhs))
    N, _ = _shape_at(k, xi)
    x = np.einsum("na,nai->ni", N, X)
    return xi, N, np.linalg.norm(p - x, axis=1)


def _shape_at(k: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shape values ``(n, k)`` and gradients ``(n, k, 2)`` at one point per row of ``xi``."""
    return surface.shape(k, xi)


def tie_projection(
    points: np.ndarray, slave: np.ndarray, master: np.ndarray, tolerance: float, name: str
) -> TieProjection:
    """Project the ``slave`` nodes onto the ``master`` facets ``(f, 3 | 6)`` (eq. 1).

    Raises:
        InputError: a slave node farther than ``tolerance`` from every master facet (the
            message gives how many, the first nodes with their positions and the distance
            found), or an empty side.
    """
    slave = np.unique(np.asarray(slave, np.int64))
    master = np.asarray(master, np.int64)
    if slave.size == 0 or master.shape[0] == 0:
        side = "slave node set" if slave.size == 0 else "master surface"
        raise InputError(
            f"tie {name!r}: its {side} is empty", fix="name a non-empty set on each side"
        )
    slave = slave[~np.isin(slave, master)]
    k = master.shape[1]
    if slave.size == 0:
        e = np.zeros(0, np.int64)
        return TieProjection(e, np.zeros((0, k), np.int64), np.zeros((0, k)), np.zeros(0))
    from scipy.spatial import cKDTree  # here: 0.08 s of every run's imports otherwise

    Xf = points[master]  # (f, k, 3)
    centre = Xf[:, :3].mean(axis=1)
    radius = float(np.linalg.norm(Xf - centre[:, None], axis=2).max())
    reach = radius + tolerance
    pairs = (
        cKDTree(points[slave])
        .sparse_distance_matrix(cKDTree(centre), reach * (1 + 1e-9), output_type="coo_matrix")
        .tocoo()
    )
    # a slave on a facet's centroid has distance 0: sparse_distance_matrix drops it, so
    # also pair every slave with its nearest centroid
    _, near = cKDTree(centre).query(points[slave])
    si = np.concatenate([pairs.row, np.arange(slave.size)])
    fi = np.concatenate([pairs.col, near])
    _, N, dist = project_on_facets(points[slave[si]], Xf[fi])
    order = np.lexsort((dist, si))  # by slave, closest first
    first = np.ones(order.size, bool)
    first[1:] = si[order][1:] != si[order][:-1]
    best = order[first]  # one pair per slave (every slave has its nearest-centroid pair)
    d = dist[best]
    far = d > tolerance
    if far.any():
        bad = slave[si[best][far]]
        xyz = points[bad[:3]]
        shown = "; ".join(
            f"node {int(n)} at ({x:.4g}, {y:.4g}, {z:.4g}) mm, {dd:.3g} mm away"
            for n, (x, y, z), dd in zip(bad[:3], xyz, d[far][:3], strict=False)
        )
        raise InputError(
            f"tie {name!r}: {int(far.sum())} of {slave.size} slave node(s) find no master "
            f"facet within the tolerance {tolerance:g} mm ({shown})",
            fix="check that slave and master name the two sides of the same interface, or "
            "raise the tie's tolerance",
        )
    w = N[best]
    w[np.abs(w) < 1e-13] = 0.0
    return TieProjection(slave[si[best]], master[fi[best]], w, d)


def tie_rows(tie, dm, X: np.ndarray):
    """Elimination rows of a :class:`fem.model.Tie`: eq. (1) per slave component.

    Translations always; rotations too on a slave node with six DOFs whose master facet's
    nodes all carry six (shell to shell).  Exact-zero weights (a slave on a master vertex
    or edge) are dropped.

    Returns:
        :class:`fem.constraints.elimination.Rows` claiming the slave DOFs.
    """
    from fem.constraints.elimination import Rows

    pr = tie_projection(X, tie.slave, tie.master, tie.tolerance, tie.name)
    m, k = pr.masters.shape
    six = (dm.ndof[pr.slave] == 6) & np.all(dm.ndof[pr.masters] == 6, axis=1)
    groups = [(np.arange(m), np.arange(3))]
    if six.any():
        groups.append((np.flatnonzero(six), np.arange(3, 6)))
    slave, row, master, coef, base = [], [], [], [], 0
    for sel, comps in groups:  # translations, then rotations: two blocks
        nsel, nc = sel.size, comps.size
        slave.append((dm.offset[pr.slave[sel]][:, None] + comps[None, :]).ravel())
        r = base + np.arange(nsel * nc).reshape(nsel, nc)
        row.append(np.broadcast_to(r[:, :, None], (nsel, nc, k)).ravel())
        mdofs = dm.offset[pr.masters[sel]][:, None, :] + comps[None, :, None]
        master.append(mdofs.ravel())
        coef.append(np.broadcast_to(pr.weights[sel][:, None, :], (nsel, nc, k)).ravel())
        base += nsel * nc
    s_all = np.concatenate(slave)
    r_all, m_all, c_all = np.concatenate(row), np.concatenate(master), np.concatenate(coef)
    keep = c_all != 0.0
    return Rows(tie.name, s_all, np.zeros(s_all.size), r_all[keep], m_all[keep], c_all[keep])
