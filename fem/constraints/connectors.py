"""Connector kinematics: which relative motions of a two-node connector are free.

A connector joins reference points ``a`` and ``b`` (coincident or not).  Its
relative motion, in the connector frame (local x = ``axis``), is

    Δu = Rᵀ (u_b − u_a − θ_a × (x_b − x_a)),   Δθ = Rᵀ (θ_b − θ_a)

(small rotations; Abaqus *Analysis User's Guide*, "Connection types").  A type
frees some of these six components; the rest are locked, unless the case gives
the component an elastic stiffness, in which case it becomes a spring.

Types and their free components (Abaqus names):

=============  ==========================  ===========================
type           Abaqus                      free
=============  ==========================  ===========================
lock           BEAM / WELD                 —
hinge          HINGE                       rx
cylindrical    CYLINDRICAL                 ux, rx
prismatic      SLOT + ALIGN                ux
universal      UJOINT                      rx, rotation about axis_b
spherical      JOIN                        rx, ry, rz
=============  ==========================  ===========================
"""

from __future__ import annotations

import numpy as np

from fem.errors import InputError

FREE: dict[str, tuple[str, ...]] = {
    "lock": (),
    "hinge": ("rx",),
    "cylindrical": ("ux", "rx"),
    "prismatic": ("ux",),
    "universal": ("rx", "rb"),
    "spherical": ("rx", "ry", "rz"),
}
LOCAL_COMPONENTS = ("ux", "uy", "uz", "rx", "ry", "rz")


def connector_frame(
    axis: np.ndarray, axis_b: np.ndarray | None = None, where: str = ""
) -> np.ndarray:
    """Orthonormal connector frame ``(3, 3)``, columns local x, y, z.

    Local x is ``axis``; for a universal joint local y is the part of ``axis_b``
    normal to x (so the second free rotation is about local y); otherwise local y
    is the global axis least aligned with x, made normal to it.
    """
    x = np.asarray(axis, dtype=float)
    n = np.linalg.norm(x)
    if not np.isfinite(n) or n == 0:
        raise InputError(
            "connector axis is zero or not finite", where, "give a non-zero axis vector"
        )
    x = x / n
    if axis_b is not None:
        yb = np.asarray(axis_b, dtype=float)
        y = yb - x * (x @ yb)
        if np.linalg.norm(y) < 1e-6 * max(np.linalg.norm(yb), 1e-300):
            raise InputError(
                "axis_b of the universal joint is parallel to its axis",
                where,
                "give axis_b normal to axis (the second rotation axis of the cross)",
            )
    else:
        y = np.eye(3)[np.argmin(np.abs(x))]
        y = y - x * (x @ y)
    y /= np.linalg.norm(y)
    (x0, x1, x2), (y0, y1, y2) = x.tolist(), y.tolist()  # x × y; np.cross costs ~40 µs
    return np.column_stack([x, y, [x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0]])


def components(
    ctype: str, stiffness: dict[str, float], where: str = ""
) -> tuple[list[int], list[int]]:
    """Split the six local components into (locked, sprung) index lists.

    Free components without a stiffness are neither: they are left to move.
    ``rb`` (the universal joint's second rotation) is local ``ry``.
    """
    if ctype not in FREE:
        raise InputError(
            f"unknown connector type {ctype!r}", where, f"use one of {', '.join(FREE)}"
        )
    free = {"ry" if c == "rb" else c for c in FREE[ctype]}
    for c in stiffness:
        if c not in LOCAL_COMPONENTS:
            raise InputError(
                f"connector stiffness names unknown component {c!r}",
                where,
                f"components are {', '.join(LOCAL_COMPONENTS)} in the connector frame",
            )
        if not (np.isfinite(stiffness[c]) and stiffness[c] > 0):
            raise InputError(f"connector stiffness {c} must be positive, got {stiffness[c]}", where)
    locked = [i for i, c in enumerate(LOCAL_COMPONENTS) if c not in free and c not in stiffness]
    sprung = [i for i, c in enumerate(LOCAL_COMPONENTS) if c in stiffness]
    return locked, sprung


def relative_motion_matrix(xa: np.ndarray, xb: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``(6, 12)`` matrix D with [Δu; Δθ] (local) = D @ [u_a θ_a u_b θ_b] (global).

    Δu = Rᵀ(u_b − u_a + (x_b − x_a) × θ_a), Δθ = Rᵀ(θ_b − θ_a).
    """
    d = np.asarray(xb, float) - np.asarray(xa, float)
    skew = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    D = np.zeros((6, 12))
    Rt = R.T
    D[:3, 0:3] = -Rt
    D[:3, 3:6] = Rt @ skew  # (x_b - x_a) × θ_a = -θ_a × d ... sign: θ×d = -d×θ = -skew θ
    D[:3, 6:9] = Rt
    D[3:, 3:6] = -Rt
    D[3:, 9:12] = Rt
    return D


def spring_terms(connectors, points: np.ndarray, offset: np.ndarray):
    """The elastic components of every sprung connector, computed once for all consumers.

    Args:
        connectors: :class:`fem.model.Connector` records.
        points: ``(n_nodes, 3)`` mm; offset: ``(n_nodes + 1,)`` first DOF of each node.

    Returns:
        ``[(name, Ds, k, ends)]``: ``Ds`` ``(m, 12)`` rows of the relative-motion matrix of the
        sprung components on [u_a θ_a u_b θ_b], ``k`` ``(m,)`` their stiffness (N/mm or
        N·mm/rad), ``ends`` ``(12,)`` the global DOFs of the two ends.
    """
    out = []
    for c in connectors:
        if not c.stiffness:
            continue
        where = f"connector {c.name!r}"
        R = connector_frame(c.axis, c.axis_b, where)
        _, sprung = components(c.type, c.stiffness, where)
        D = relative_motion_matrix(points[c.a], points[c.b], R)
        k = np.array([c.stiffness[LOCAL_COMPONENTS[i]] for i in sprung])
        ends = np.concatenate([offset[c.a] + np.arange(6), offset[c.b] + np.arange(6)])
        out.append((c.name, D[sprung], k, ends))
    return out
