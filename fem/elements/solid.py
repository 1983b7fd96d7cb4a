"""Isoparametric solid elements (TET4, TET10): stiffness, body loads, strains, stresses.

Everything is batched over cells and quadrature points: geometry ``X`` is
``(n_cells, n_nodes, 3)`` mm, gradients ``(n_cells, n_qp, n_nodes, 3)``.
Element DOFs are node-major ``[u0x u0y u0z u1x ...]``.

Isotropic linear elasticity, written without a B matrix:
``K[a i, b j] = ∫ λ ∂_i N_a ∂_j N_b + μ (∂_j N_a ∂_i N_b + δ_ij ∇N_a·∇N_b) dV``
(Hughes, *The Finite Element Method*, §2.7), which is one batched matmul.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np

from fem.elements import quadrature, tet4, tet10
from fem.errors import InputError

ELEMENTS: dict[str, ModuleType] = {"tet4": tet4, "tet10": tet10}


def lame(E: float, nu: float) -> tuple[float, float]:
    """Lamé constants (λ, μ) in MPa from Young's modulus E [MPa] and Poisson's ratio ν."""
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


@dataclass(frozen=True)
class Geometry:
    """Evaluated isoparametric map of a block of solid cells.

    Attributes:
        N: ``(n_qp, n_nodes)`` shape functions at the quadrature points.
        dN: ``(n_cells, n_qp, n_nodes, 3)`` physical gradients, 1/mm.
        dV: ``(n_cells, n_qp)`` quadrature weight × det J, mm³.
    """

    N: np.ndarray
    dN: np.ndarray
    dV: np.ndarray


def geometry(
    kind: str, X: np.ndarray, degree: int | None = None, where: str = "solid block"
) -> Geometry:
    """Jacobians and physical shape-function gradients for ``X`` ``(n_cells, n_nodes, 3)``.

    Raises:
        InputError: an inverted or degenerate cell (det J ≤ 0 at a quadrature point),
            naming the first few cell indices.
    """
    el = ELEMENTS[kind]
    rule = quadrature.tet_rule(el.STIFFNESS_DEGREE if degree is None else degree)
    dN_ref = el.shape_grad(rule.points)  # (q, a, j)
    # J_ij = ∂x_i/∂ξ_j: one BLAS product over all cells (einsum here is 4× slower)
    J = np.tensordot(X, dN_ref, axes=([1], [1])).transpose(0, 2, 1, 3)
    det, invJ = _det_inv3(J)
    scale = np.abs(det).max(initial=0.0)
    bad = np.nonzero((det <= 1e-12 * scale).any(axis=1))[0]
    if bad.size:
        raise InputError(
            f"{bad.size} {kind} cell(s) are inverted or degenerate (det J <= 0), "
            f"first cell indices {bad[:5].tolist()}",
            where,
            "check the mesh orientation and quality (gmsh: Mesh.Optimize / OptimizeNetgen)",
        )
    dN = np.matmul(dN_ref[None], invJ)  # (e, q, a, i) = Σ_j ∂N_a/∂ξ_j ∂ξ_j/∂x_i
    return Geometry(el.shape(rule.points), dN, det * rule.weights[None, :])


def _det_inv3(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Determinants ``(...)`` and inverses ``(..., 3, 3)`` of 3 × 3 matrices by cofactors
    (vectorised; ``np.linalg.inv`` calls LAPACK once per matrix).  Callers reject
    det ≤ 0 before using the inverse; a zero det gives inf/nan there, not an error."""
    a, b, c = J[..., 0, 0], J[..., 0, 1], J[..., 0, 2]
    d, e, f = J[..., 1, 0], J[..., 1, 1], J[..., 1, 2]
    g, h, i = J[..., 2, 0], J[..., 2, 1], J[..., 2, 2]
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g  # cofactors of the first row
    det = a * A + b * B + c * C
    adj = np.stack(
        [
            np.stack([A, c * h - b * i, b * f - c * e], axis=-1),
            np.stack([B, a * i - c * g, c * d - a * f], axis=-1),
            np.stack([C, b * g - a * h, a * e - b * d], axis=-1),
        ],
        axis=-2,
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        return det, adj / det[..., None, None]


# Cells per block of the stiffness kernel.  Its temporaries (two (block, 3a, 3a) arrays)
# then stay in cache and the allocator reuses them; on 47,634 TET10 cells one pass over all
# of them took 1.0–1.4 s, blocks of 2,048 cells 0.30 s (same matrices bit for bit).
STIFFNESS_BLOCK = 2048


def stiffness(geo: Geometry, E: float, nu: float) -> np.ndarray:
    """Element stiffness matrices ``(n_cells, 3 n_nodes, 3 n_nodes)`` in N/mm."""
    lam, mu = lame(E, nu)
    n, q, a, _ = geo.dN.shape
    out = np.empty((n, 3 * a, 3 * a))
    for s in range(0, n, STIFFNESS_BLOCK):  # a loop over blocks of cells, not over cells
        blk = slice(s, s + STIFFNESS_BLOCK)
        g = geo.dN[blk].reshape(-1, q, 3 * a)  # column (a, i)
        gw = g * geo.dV[blk, :, None]
        # A[(a,i),(b,j)] = Σ_q dV ∂_i N_a ∂_j N_b; the three terms are added in place
        A = np.matmul(gw.transpose(0, 2, 1), g)
        K = out[blk]
        np.multiply(A, lam, out=K)
        m = K.shape[0]
        A5, K5 = A.reshape(m, a, 3, a, 3), K.reshape(m, a, 3, a, 3)
        K5 += mu * A5.transpose(0, 1, 4, 3, 2)
        grad_dot = np.einsum("eakbk->eab", A5)  # ∫ ∇N_a·∇N_b
        for i in range(3):  # δ_ij term, one diagonal block at a time
            K5[:, :, i, :, i] += mu * grad_dot
    return out


def body_load(geo: Geometry, density: float, acceleration: np.ndarray) -> np.ndarray:
    """Consistent nodal loads of a body force ρ·a, ``(n_cells, 3 n_nodes)`` N.

    Args:
        density: tonne/mm³.
        acceleration: ``(3,)`` mm/s² (gravity: ``[0, 0, -9810]``).
    """
    wa = np.einsum("eq,qa->ea", geo.dV, geo.N)  # ∫ N_a dV
    return (density * wa[:, :, None] * np.asarray(acceleration)[None, None, :]).reshape(
        wa.shape[0], -1
    )


def strain(geo: Geometry, ue: np.ndarray) -> np.ndarray:
    """Small strain at the quadrature points ``(n_cells, n_qp, 3, 3)``.

    Args:
        ue: ``(n_cells, n_nodes, 3)`` nodal displacements, mm.
    """
    grad = np.einsum("eai,eqaj->eqij", ue, geo.dN)
    return 0.5 * (grad + grad.transpose(0, 1, 3, 2))


def stress(eps: np.ndarray, E: float, nu: float) -> np.ndarray:
    """Cauchy stress σ = λ tr(ε) I + 2 μ ε, same shape as ``eps`` ``(..., 3, 3)``, MPa."""
    lam, mu = lame(E, nu)
    tr = np.trace(eps, axis1=-2, axis2=-1)
    return 2 * mu * eps + lam * tr[..., None, None] * np.eye(3)


def qp_to_nodes(kind: str, values: np.ndarray) -> np.ndarray:
    """Extrapolate quadrature-point values of the stiffness rule to the element nodes.

    The values at the (1 or 4) points are fitted by the linear field through them and
    evaluated at the corners; mid-edge nodes take the mean of their two corners
    (the usual TET10 practice, as in Abaqus/CalculiX output).

    Args:
        values: ``(n_cells, n_qp, ...)``.

    Returns:
        ``(n_cells, n_nodes, ...)``.
    """
    el = ELEMENTS[kind]
    rule = quadrature.tet_rule(el.STIFFNESS_DEGREE)
    if rule.points.shape[0] == 1:
        return np.repeat(values, el.N_NODES, axis=1)
    # Linear interpolation from the qp "virtual tet": N_lin(corners) @ inv(N_lin(qp)).
    M = np.linalg.inv(tet4.shape(rule.points)) @ np.eye(4)  # qp values -> linear coeffs
    E = tet4.shape(tet4.NODES) @ M  # (corners, qp)
    corner = np.einsum("cq,eq...->ec...", E, values)
    if el.N_NODES == 4:
        return corner
    edges = 0.5 * (corner[:, tet10.EDGES[:, 0]] + corner[:, tet10.EDGES[:, 1]])
    return np.concatenate([corner, edges], axis=1)
