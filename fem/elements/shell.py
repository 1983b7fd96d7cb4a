"""Flat 3-node shell triangle: Allman membrane with drilling + DKT plate bending.

Each node carries six DOFs ``[ux uy uz rx ry rz]`` (node-major, 18 per
element).  In the element's local frame (:func:`shell_frames`) the stiffness
splits into two uncoupled parts, assembled there and rotated to global:

* **membrane** ``(u, v, θz)`` — Allman's triangle with drilling rotations
  (D. J. Allman, "A compatible triangular element including vertex rotations
  for plane elasticity analysis", Comput. Struct. 19, 1984, 1–8).  It is the
  6-node LST whose midside displacements are slaved to corner displacements and
  drilling rotations, ``u_k = (u_i+u_j)/2 + (y_j-y_i)(θ_j-θ_i)/8``,
  ``v_k = (v_i+v_j)/2 - (x_j-x_i)(θ_j-θ_i)/8``
  (Cook, Malkus, Plesha & Witt, *Concepts and Applications of FEA*, 4th ed.,
  §9.4).  Its one spurious mode (equal nodal θz, no displacement) is removed by
  a penalty on the difference between the mean nodal drilling rotation and the
  continuum rotation ``(∂v/∂x - ∂u/∂y)/2`` at the centroid, weight
  ``DRILLING_PENALTY · G t A``.  Rigid rotation and every linear displacement
  field leave the penalty unstrained, so the patch test is untouched.
* **bending** ``(w, θx, θy)`` — the discrete Kirchhoff triangle DKT
  (J.-L. Batoz, K.-J. Bathe & L.-W. Ho, "A study of three-node triangular plate
  bending elements", IJNME 15, 1980, 1771–1812), built from its definition:
  quadratic normal rotations ``β = (βx, βy) = (θy, -θx)`` on the 6-node
  triangle, Kirchhoff constraints at the corners and edge midpoints, cubic
  ``w`` and linear normal rotation along each edge.

Both strain fields are linear, so the 3-point edge-midpoint rule integrates the
stiffness exactly.  Units: mm, N, MPa.  Conventions and benchmarks:
``docs/shell.md``.
"""

from __future__ import annotations

import numpy as np

from fem.elements.invariants import von_mises
from fem.errors import InputError

__all__ = [
    "DRILLING_PENALTY",
    "shell_body_load",
    "shell_frames",
    "shell_local_stiffness",
    "shell_membrane_force",
    "shell_pressure_load",
    "shell_stiffness",
    "shell_stress",
    "split_quads",
    "von_mises",
]

DRILLING_PENALTY = 1.0e-2
"""Dimensionless weight α of the drilling penalty ``α G t A (θ̄z - ω_c)²``.

Large enough to lift the spurious drilling mode clearly off zero (eigenvalue
≈ α G t A, cf. ≈ E t for the physical modes), small enough not to stiffen any
benchmark: it only acts on the part of θz that is not the continuum rotation.
"""

# Edges (i, j) in the order of the midside nodes 4, 5, 6 of the quadratic triangle.
_EDGES = np.array([[0, 1], [1, 2], [2, 0]])
# Edge-midpoint quadrature in area coordinates (L1, L2, L3), weight A/3 each:
# exact for quadratic integrands, i.e. for B(linear)ᵀ C B(linear).
_QP = np.array([[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]])
_CENTROID = np.array([[1.0, 1.0, 1.0]]) / 3.0


def _dn_dl(lc: np.ndarray) -> np.ndarray:
    """Derivatives of the 6-node quadratic shape functions w.r.t. area coordinates.

    Args:
        lc: ``(n_qp, 3)`` area coordinates.

    Returns:
        ``(n_qp, 6, 3)``: ``[q, a, m] = ∂N_a/∂L_m``; corners 0–2, midsides 3–5 on
        the edges ``_EDGES``.
    """
    d = np.zeros((lc.shape[0], 6, 3))
    for i in range(3):  # the six shape functions, not elements
        d[:, i, i] = 4.0 * lc[:, i] - 1.0
    for k, (i, j) in enumerate(_EDGES):
        d[:, 3 + k, i] = 4.0 * lc[:, j]
        d[:, 3 + k, j] = 4.0 * lc[:, i]
    return d


def shell_frames(X: np.ndarray) -> np.ndarray:
    """Local element frames.

    Args:
        X: ``(n, 3, 3)`` node coordinates [cell, node, xyz], mm.

    Returns:
        ``(n, 3, 3)`` rotation matrices R whose rows are the local axes in global
        components: x along node 1 → node 2, z the normal by the right-hand rule
        over the node order, y = z × x.  Local coordinates are ``R @ (X - X1)``.

    Raises:
        InputError: for zero-area (degenerate) triangles, naming the cells.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 3 or X.shape[1:] != (3, 3):
        raise InputError(
            f"shell coordinates have shape {X.shape}, expected (n_cells, 3, 3)",
            "shell_frames",
            "pass one 3-node triangle per row (node, xyz)",
        )
    a = X[:, 1] - X[:, 0]
    b = X[:, 2] - X[:, 0]
    n = np.cross(a, b)
    two_area = np.linalg.norm(n, axis=1)
    scale = np.max(np.linalg.norm(X - X[:, [1, 2, 0]], axis=2), axis=1) ** 2
    bad = np.flatnonzero(~(two_area > 1e-12 * scale))
    if bad.size:
        raise InputError(
            f"{bad.size} shell triangle(s) have zero area (collinear or coincident nodes)",
            f"shell cells {bad[:20].tolist()}" + (" ..." if bad.size > 20 else ""),
            "remesh the surface or remove the collapsed triangles",
        )
    ex = a / np.linalg.norm(a, axis=1)[:, None]
    ez = n / two_area[:, None]
    ey = np.cross(ez, ex)
    return np.stack([ex, ey, ez], axis=1)


def _local_geometry(X: np.ndarray):
    """Frames, in-plane local coordinates ``(n, 3, 2)`` and areas ``(n,)``."""
    R = shell_frames(X)
    xl = np.einsum("nij,naj->nai", R, X - X[:, :1])[:, :, :2]
    x, y = xl[..., 0], xl[..., 1]
    area = 0.5 * (
        (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    )
    return R, xl, area


def _dn_dx(xl: np.ndarray, area: np.ndarray, lc: np.ndarray) -> np.ndarray:
    """Cartesian gradients ``(n, n_qp, 6, 2)`` of the quadratic shape functions.

    ``∂L_i/∂x = (y_j - y_k)/2A``, ``∂L_i/∂y = (x_k - x_j)/2A`` with (i, j, k) cyclic.
    """
    x, y = xl[..., 0], xl[..., 1]
    j, k = [1, 2, 0], [2, 0, 1]
    dl = np.stack([y[:, j] - y[:, k], x[:, k] - x[:, j]], axis=2) / (2.0 * area[:, None, None])
    return np.einsum("qam,nmd->nqad", _dn_dl(lc), dl)


def _edge_vectors(xl: np.ndarray):
    """Edge vectors ``(n, 3, 2)`` (node i → j of ``_EDGES``) and lengths ``(n, 3)``."""
    d = xl[:, _EDGES[:, 1]] - xl[:, _EDGES[:, 0]]
    return d, np.linalg.norm(d, axis=2)


def _allman_map(xl: np.ndarray) -> np.ndarray:
    """Allman (1984) map from corner ``(u, v, θz)`` to the 6-node LST displacements.

    Returns:
        ``(n, 6, 2, 9)``: [cell, LST node, (u, v), corner DOF 3·i + (u, v, θz)].
    """
    n = xl.shape[0]
    g = np.zeros((n, 6, 2, 9))
    for i in range(3):
        g[:, i, 0, 3 * i] = 1.0
        g[:, i, 1, 3 * i + 1] = 1.0
    d, _ = _edge_vectors(xl)
    for k, (i, j) in enumerate(_EDGES):
        dx, dy = d[:, k, 0], d[:, k, 1]
        g[:, 3 + k, 0, [3 * i, 3 * j]] = 0.5
        g[:, 3 + k, 1, [3 * i + 1, 3 * j + 1]] = 0.5
        # quadratic normal bulge of the edge from the end rotations (Cook §9.4)
        g[:, 3 + k, 0, 3 * i + 2] = -dy / 8.0
        g[:, 3 + k, 0, 3 * j + 2] = dy / 8.0
        g[:, 3 + k, 1, 3 * i + 2] = dx / 8.0
        g[:, 3 + k, 1, 3 * j + 2] = -dx / 8.0
    return g


def _dkt_map(xl: np.ndarray) -> np.ndarray:
    """DKT map from corner ``(w, θx, θy)`` to the 6-node rotations β = (βx, βy).

    Corners: ``β = (θy, -θx)`` (Kirchhoff, β = -∇w).  Midside k of edge i → j
    with unit tangent s and normal n (Batoz et al. 1980, eqs. for β_s, β_n):
    ``β_s = -3 (w_j - w_i) / 2l - (β_s,i + β_s,j)/4``, ``β_n = (β_n,i + β_n,j)/2``.

    Returns:
        ``(n, 6, 2, 9)``: [cell, node, (βx, βy), corner DOF 3·i + (w, θx, θy)].
    """
    n = xl.shape[0]
    h = np.zeros((n, 6, 2, 9))
    for i in range(3):
        h[:, i, 0, 3 * i + 2] = 1.0
        h[:, i, 1, 3 * i + 1] = -1.0
    d, length = _edge_vectors(xl)
    s = d / length[..., None]
    nrm = np.stack([s[..., 1], -s[..., 0]], axis=2)
    # β_k = s β_s + n β_n  =  s (-3Δw / 2l)  +  M (β_i + β_j),  M = -s sᵀ/4 + n nᵀ/2
    m = -0.25 * np.einsum("nka,nkb->nkab", s, s) + 0.5 * np.einsum("nka,nkb->nkab", nrm, nrm)
    for k, (i, j) in enumerate(_EDGES):
        h[:, 3 + k, :, 3 * i] = 1.5 * s[:, k] / length[:, k, None]
        h[:, 3 + k, :, 3 * j] = -1.5 * s[:, k] / length[:, k, None]
        h[:, 3 + k] += np.einsum("nab,nbd->nad", m[:, k], h[:, i] + h[:, j])
    return h


def _strain_operator(dn: np.ndarray, field_map: np.ndarray) -> np.ndarray:
    """Engineering strain operator ``(n, qp, 3, 9)`` of a 2-vector field.

    ``[f_x,x, f_y,y, f_x,y + f_y,x]`` with ``f = Σ_a N_a field_map[a] · U``.
    """
    b = np.einsum("nqad,nacj->nqcdj", dn, field_map)  # [.., component, derivative, dof]
    return np.stack([b[:, :, 0, 0], b[:, :, 1, 1], b[:, :, 0, 1] + b[:, :, 1, 0]], axis=2)


def _plane_stress(E: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Plane-stress elasticity ``(n, 3, 3)`` per cell, MPa, engineering shear strain."""
    c = np.zeros((E.shape[0], 3, 3))
    c[:, 0, 0] = c[:, 1, 1] = 1.0
    c[:, 0, 1] = c[:, 1, 0] = nu
    c[:, 2, 2] = 0.5 * (1.0 - nu)
    return (E / (1.0 - nu**2))[:, None, None] * c


def _material(E, nu, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-cell ``(n,)`` E and ν from scalars or arrays, checked."""
    E = _per_cell(E, n, "Young's modulus E")
    nu = np.broadcast_to(np.asarray(nu, dtype=float), (n,))
    bad = np.flatnonzero(~((nu > -1.0) & (nu < 0.5)))
    if bad.size:
        raise InputError(
            f"shell Poisson's ratio must lie in (-1, 0.5), got {nu[bad[0]]}",
            f"shell cells {bad[:20].tolist()}",
            "check the material of the shell part",
        )
    return E, nu


def _per_cell(value, n: int, name: str) -> np.ndarray:
    v = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    if np.any(~(v > 0)):
        bad = np.flatnonzero(~(v > 0))
        raise InputError(
            f"shell {name} must be positive, got {v[bad[0]]}",
            f"shell cells {bad[:20].tolist()}",
            f"give every shell part a positive {name}",
        )
    return v


# local DOF positions of the membrane (u, v, θz) and bending (w, θx, θy) sets
_MEM = np.array([[6 * a + c for c in (0, 1, 5)] for a in range(3)]).ravel()
_BEN = np.array([[6 * a + c for c in (2, 3, 4)] for a in range(3)]).ravel()


def _local_operators(xl: np.ndarray, area: np.ndarray, lc: np.ndarray):
    """Membrane and bending strain operators ``(n, qp, 3, 9)`` at area coordinates lc."""
    dn = _dn_dx(xl, area, lc)
    return _strain_operator(dn, _allman_map(xl)), _strain_operator(dn, _dkt_map(xl))


def _btdb(b: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``Σ_q B_qᵀ D B_q`` for B ``(n, qp, 3, m)``, D ``(n, 3, 3)`` → ``(n, m, m)``.

    Batched matmul (BLAS) rather than one multi-operand einsum, which numpy
    would evaluate as a naive loop over every index.
    """
    n, nq, nc, m = b.shape
    db = (d[:, None] @ b).reshape(n, nq * nc, m)
    return b.reshape(n, nq * nc, m).transpose(0, 2, 1) @ db


def shell_local_stiffness(X: np.ndarray, thickness, E, nu) -> tuple[np.ndarray, np.ndarray]:
    """Element stiffness matrices in each element's own frame (:func:`shell_frames`).

    Args: as :func:`shell_stiffness`.

    Returns:
        ``R`` ``(n, 3, 3)`` the frames (rows: local axes) and ``k_l`` ``(n, 18, 18)``
        the stiffness on the local DOFs ``[u v w θx θy θz]`` per node, node-major:
        membrane ``t ∫ BmᵀC Bm`` + bending ``t³/12 ∫ BbᵀC Bb`` + drilling penalty.  The
        corotational shells (:mod:`fem.elements.corotational`) use it as it is.
    """
    X = np.asarray(X, dtype=float)
    R, xl, area = _local_geometry(X)
    n = X.shape[0]
    t = _per_cell(thickness, n, "thickness")
    E, nu = _material(E, nu, n)
    C = _plane_stress(E, nu)
    bm, bb = _local_operators(xl, area, _QP)
    w = area / 3.0
    km = _btdb(bm, C * (w * t)[:, None, None])
    kb = _btdb(bb, C * (w * t**3 / 12.0)[:, None, None])

    # drilling penalty on mean nodal θz minus continuum rotation at the centroid
    dn_c = _dn_dx(xl, area, _CENTROID)[:, 0]
    grad = np.einsum("nad,nacj->ncdj", dn_c, _allman_map(xl))
    p = 0.5 * (grad[:, 1, 0] - grad[:, 0, 1])  # ω_c = (v,x - u,y)/2, (n, 9)
    p[:, 2::3] -= 1.0 / 3.0
    G = E / (2.0 * (1.0 + nu))
    km += np.einsum("n,ni,nj->nij", DRILLING_PENALTY * G * t * area, p, p)

    kl = np.zeros((n, 18, 18))
    kl[:, _MEM[:, None], _MEM[None, :]] = km
    kl[:, _BEN[:, None], _BEN[None, :]] = kb
    return R, kl


def shell_stiffness(X: np.ndarray, thickness, E: float, nu: float) -> np.ndarray:
    """Element stiffness matrices in the global frame.

    Args:
        X: ``(n, 3, 3)`` node coordinates, mm.
        thickness: ``(n,)`` or scalar shell thickness t, mm.
        E: ``(n,)`` or scalar Young's modulus, MPa.
        nu: ``(n,)`` or scalar Poisson's ratio.

    Returns:
        ``(n, 18, 18)`` stiffness, N/mm (N·mm/rad for rotations), DOF order
        ``[ux uy uz rx ry rz]`` per node, node-major: :func:`shell_local_stiffness`
        rotated as ``Tᵀ K T``.
    """
    R, kl = shell_local_stiffness(X, thickness, E, nu)
    n = kl.shape[0]
    # Tᵀ K T as Rᵀ K_ab R on the 3×3 blocks, two pairwise contractions (measured
    # faster than dense 18×18 batched matmuls and than a 3-operand einsum)
    k = np.einsum("nki,nakbl->naibl", R, kl.reshape(n, 6, 3, 6, 3))
    k = np.einsum("naibl,nlj->naibj", k, R).reshape(n, 18, 18)
    return 0.5 * (k + k.transpose(0, 2, 1))


def _local_state(X: np.ndarray, Ue: np.ndarray, thickness, E, nu):
    """Frames, local coordinates and areas (:func:`_local_geometry`), per-cell thickness
    and material, and the element displacements ``(n, 18)`` in the local frames."""
    X = np.asarray(X, dtype=float)
    R, xl, area = _local_geometry(X)
    n = X.shape[0]
    t = _per_cell(thickness, n, "thickness")
    E, nu = _material(E, nu, n)
    ul = np.einsum("nij,naj->nai", R, np.asarray(Ue, dtype=float).reshape(n, 6, 3)).reshape(n, 18)
    return R, xl, area, t, E, nu, ul


def shell_membrane_force(X: np.ndarray, Ue: np.ndarray, thickness, E, nu) -> np.ndarray:
    """Mean membrane force of each element, in its local frame (the buckling preload).

    ``N = t C ε_m`` averaged over the element: the Allman strain is linear, so its mean
    is the mean of the edge-midpoint values.

    Args:
        X: ``(n, 3, 3)`` node coordinates, mm; Ue: ``(n, 18)`` element displacements,
            global frame; thickness, E, nu: as :func:`shell_stiffness`.

    Returns:
        ``(n, 2, 2)`` ``[[N_xx, N_xy], [N_xy, N_yy]]``, N/mm, local axes x, y.
    """
    _, xl, area, t, E, nu, ul = _local_state(X, Ue, thickness, E, nu)
    bm, _ = _local_operators(xl, area, _QP)
    eps = np.einsum("nqci,ni->nc", bm, ul[:, _MEM]) / 3.0
    s = np.einsum("ncd,nd->nc", _plane_stress(E, nu), eps) * t[:, None]
    return np.stack([s[:, [0, 2]], s[:, [2, 1]]], axis=1)


def shell_body_load(X: np.ndarray, mass_per_area, acceleration) -> np.ndarray:
    """Lumped body (gravity) load.

    Each node gets a third of the element's force ``m A a``, no moments — the
    consistent load of linear interpolation, which DKT (no interior ``w``
    field) and the membrane's corner part share.

    Args:
        X: ``(n, 3, 3)`` node coordinates, mm.
        mass_per_area: ``(n,)`` or scalar ρ t, tonne/mm².
        acceleration: ``(3,)`` mm/s² (e.g. ``[0, 0, -9810]``).

    Returns:
        ``(n, 18)`` nodal forces, N, global frame, node-major ``[fx fy fz mx my mz]``.
    """
    X = np.asarray(X, dtype=float)
    _, _, area = _local_geometry(X)
    m = np.broadcast_to(np.asarray(mass_per_area, dtype=float), area.shape)
    f = np.zeros((X.shape[0], 3, 6))
    f[:, :, :3] = (m * area / 3.0)[:, None, None] * np.asarray(acceleration, dtype=float)
    return f.reshape(-1, 18)


def shell_pressure_load(X: np.ndarray, p) -> np.ndarray:
    """Lumped pressure load, positive *into* the surface, i.e. along ``-normal``.

    The normal is the right-hand one over the node order (:func:`shell_frames`).

    Args:
        X: ``(n, 3, 3)`` node coordinates, mm.
        p: ``(n,)`` or scalar pressure, MPa.

    Returns:
        ``(n, 18)`` nodal forces ``-p A n / 3`` per node, N, global frame.
    """
    X = np.asarray(X, dtype=float)
    R, _, area = _local_geometry(X)
    p = np.broadcast_to(np.asarray(p, dtype=float), area.shape)
    f = np.zeros((X.shape[0], 3, 6))
    f[:, :, :3] = (-p * area / 3.0)[:, None, None] * R[:, None, 2, :]
    return f.reshape(-1, 18)


def shell_stress(X: np.ndarray, Ue: np.ndarray, thickness, E: float, nu: float) -> np.ndarray:
    """Stress at the element centroid for the layers bottom, mid and top.

    Plane stress in the local frame, ``σ(z) = C (ε_m + z κ)`` with membrane
    strain ε_m (Allman field) and curvature κ = ∇β (DKT) at the centroid,
    ``z = -t/2, 0, +t/2`` along the element normal, then ``σ_g = Rᵀ σ_l R``.

    Args:
        X: ``(n, 3, 3)`` node coordinates, mm.
        Ue: ``(n, 18)`` element displacements, global frame, mm and rad.
        thickness: ``(n,)`` or scalar, mm.
        E: ``(n,)`` or scalar Young's modulus, MPa.
        nu: ``(n,)`` or scalar Poisson's ratio.

    Returns:
        ``(n, 3, 3, 3)`` [cell, layer (bottom, mid, top), i, j] symmetric
        Cauchy stress in global components, MPa.
    """
    R, xl, area, t, E, nu, ul = _local_state(X, Ue, thickness, E, nu)
    n = ul.shape[0]
    bm, bb = _local_operators(xl, area, _CENTROID)
    eps = np.einsum("nci,ni->nc", bm[:, 0], ul[:, _MEM])
    kap = np.einsum("nci,ni->nc", bb[:, 0], ul[:, _BEN])
    z = np.array([-0.5, 0.0, 0.5])[None, :] * t[:, None]
    s = np.einsum(
        "ncd,nld->nlc", _plane_stress(E, nu), eps[:, None, :] + z[..., None] * kap[:, None, :]
    )
    sl = np.zeros((n, 3, 3, 3))
    sl[..., 0, 0], sl[..., 1, 1] = s[..., 0], s[..., 1]
    sl[..., 0, 1] = sl[..., 1, 0] = s[..., 2]
    return np.einsum("nki,nlkm,nmj->nlij", R, sl, R)


def split_quads(points: np.ndarray, quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split 4-node shell cells into two triangles each, along the shorter diagonal.

    The node order (hence the normal) of each quad is kept; the shorter diagonal
    gives the better-shaped pair and, for warped quads, the smaller fold.

    Args:
        points: ``(n_points, 3)`` coordinates, mm.
        quads: ``(m, 4)`` node indices in VTK/meshio order (around the boundary).

    Returns:
        triangles ``(2 m, 3)`` and ``parent`` ``(2 m,)``, the quad of each triangle.
    """
    points = np.asarray(points, dtype=float)
    q = np.asarray(quads, dtype=np.int64)
    if q.ndim != 2 or q.shape[1] != 4:
        raise InputError(
            f"quadrilateral connectivity has shape {q.shape}, expected (m, 4)",
            "split_quads",
            "pass 4-node shell cells (quad), one per row",
        )
    ac = np.linalg.norm(points[q[:, 2]] - points[q[:, 0]], axis=1)
    bd = np.linalg.norm(points[q[:, 3]] - points[q[:, 1]], axis=1)
    use_ac = (ac <= bd)[:, None]
    t1 = np.where(use_ac, q[:, [0, 1, 2]], q[:, [0, 1, 3]])
    t2 = np.where(use_ac, q[:, [0, 2, 3]], q[:, [1, 2, 3]])
    m = q.shape[0]
    return np.concatenate([t1, t2]), np.concatenate([np.arange(m), np.arange(m)])
