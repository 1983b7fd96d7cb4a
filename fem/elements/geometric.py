"""Geometric (initial-stress) stiffness of solids, beams and shells: the buckling step's K_σ.

Linearising the Green–Lagrange strain about a prestressed state σ⁰ adds to the virtual
work the term ∫ σ⁰_ij ∂_i δu_k ∂_j u_k dV (the initial-stress term of the total or
updated Lagrangian formulation; Bathe, *Finite Element Procedures*, ch. 6).  Its discrete
form is the geometric stiffness K_σ, symmetric, linear in σ⁰ and independent of the
material; linear buckling solves (K + λ K_σ) φ = 0 for the load factor λ.

* **Solids** (TET4, TET10): ``K_σ[(a,i),(b,j)] = δ_ij Σ_q dV_q ∇N_a · σ⁰_q · ∇N_b`` with
  σ⁰ at the stiffness rule's points (the same rule as K).
* **Beams** (two-node, local x along the axis): the consistent matrix of the cubic
  (Hermite) bending field under the axial force N (tension > 0) — the classic 12 × 12
  matrix of matrix structural analysis (Przemieniecki, *Theory of Matrix Structural
  Analysis*, 1968) — with the axial term N/L on u and the torsional term
  N·(I_y + I_z)/(A L) on θ_x.  The bending moments' contributions (which matter for
  lateral–torsional buckling) are left out.  N is the mean of the two end values (a
  self-weight varies it along the element).  K_σ is that of the cubic field also on
  the shear-flexible beams (their K keeps its shear flexibility).
* **Shells** (flat triangles, :mod:`fem.elements.shell`): the membrane force N⁰ (the
  element's mean, N/mm) acting on the in-plane gradients of all three translations,
  interpolated linearly from the corner nodes,
  ``K_σ[(a,i),(b,j)] = δ_ij A ∇L_a · N⁰ · ∇L_b`` — the flat shell's
  ``∫ N⁰_αβ ∂_α δu_k ∂_β u_k dA`` (Bathe ch. 6, as above, integrated through the
  thickness), with the through-thickness bending stress's part (zero mean) left out.
  The DKT's own deflection field is cubic on the edges; the linear interpolation of the
  corner deflections converges to it, so the buckling loads converge as h² (measured
  on the simply supported plate, ``tests/test_buckling.py``).  The rotations get no
  geometric stiffness.

Units: N/mm (translations), N (mixed), N·mm (rotations), like K.
"""

from __future__ import annotations

import numpy as np

from fem.elements import beam, shell, solid


def solid_geometric_stiffness(geo: solid.Geometry, sigma: np.ndarray) -> np.ndarray:
    """``(n_cells, 3 n_nodes, 3 n_nodes)`` K_σ of solid cells.

    Args:
        geo: the cells' :class:`fem.elements.solid.Geometry` (stiffness rule).
        sigma: ``(n_cells, n_qp, 3, 3)`` prestress at the same points, MPa.
    """
    n, _, a, _ = geo.dN.shape
    # ∫ ∇N_a·σ·∇N_b as batched matmuls over the points (a three-operand einsum is not
    # contracted pairwise and costs several times more on a robot's 70k TET10 cells)
    q = geo.dN.shape[1]
    dN = geo.dN.reshape(n * q, a, 3)
    s_dn = np.matmul(np.asarray(sigma).reshape(n * q, 3, 3), dN.transpose(0, 2, 1))  # σ ∇N_b
    H = np.matmul(dN * geo.dV.reshape(-1, 1, 1), s_dn).reshape(n, q, a, a).sum(axis=1)
    K = np.zeros((n, a, 3, a, 3))
    for i in range(3):  # δ_ij: the same scalar block on each component
        K[:, :, i, :, i] = H
    return K.reshape(n, 3 * a, 3 * a)


def shell_geometric_stiffness(X: np.ndarray, N: np.ndarray) -> np.ndarray:
    """``(n_cells, 18, 18)`` K_σ of flat shell triangles, global DOFs ``[u θ]`` per node.

    Args:
        X: ``(n_cells, 3, 3)`` node coordinates, mm.
        N: ``(n_cells, 2, 2)`` membrane force in each element's local frame
            (:func:`fem.elements.shell.shell_membrane_force`), N/mm.
    """
    _, xl, area = shell._local_geometry(np.asarray(X, float))  # the stiffness's own frames
    x, y = xl[..., 0], xl[..., 1]
    two_a = 2.0 * area
    # ∇L_a = (y_b − y_c, x_c − x_b) / 2A over the cyclic (a, b, c)
    b, c = [1, 2, 0], [2, 0, 1]
    grad = np.stack([y[:, b] - y[:, c], x[:, c] - x[:, b]], axis=2) / two_a[:, None, None]
    H = 0.5 * two_a[:, None, None] * np.einsum("nai,nij,nbj->nab", grad, N, grad)
    K = np.zeros((X.shape[0], 3, 6, 3, 6))
    for i in range(3):  # δ_ij; a rotation-invariant block, the same in global axes
        K[:, :, i, :, i] = H
    return K.reshape(-1, 18, 18)


def beam_local_geometric_stiffness(
    length: np.ndarray, N: np.ndarray, area: np.ndarray, Iy: np.ndarray, Iz: np.ndarray
) -> np.ndarray:
    """``(n, 12, 12)`` local K_σ, DOF order [u v w θx θy θz] at node 1 then node 2.

    Args:
        length: ``(n,)`` mm; N: ``(n,)`` axial force, N (tension > 0);
        area, Iy, Iz: ``(n,)`` mm², mm⁴ (the polar term uses I_y + I_z).
    """
    L = np.asarray(length, float)
    c = np.asarray(N, float) / L
    k = np.zeros((L.size, 12, 12))
    u1, v1, w1, t1, y1, z1, u2, v2, w2, t2, y2, z2 = range(12)

    def put(i, j, val):
        k[:, i, j] = val
        k[:, j, i] = val

    put(u1, u1, c)
    put(u2, u2, c)
    put(u1, u2, -c)
    ip = c * (np.asarray(Iy, float) + np.asarray(Iz, float)) / np.asarray(area, float)
    put(t1, t1, ip)
    put(t2, t2, ip)
    put(t1, t2, -ip)
    # bending in x–y: v with θz = dv/dx
    put(v1, v1, 1.2 * c)
    put(v2, v2, 1.2 * c)
    put(v1, v2, -1.2 * c)
    put(v1, z1, c * L / 10)
    put(v1, z2, c * L / 10)
    put(v2, z1, -c * L / 10)
    put(v2, z2, -c * L / 10)
    put(z1, z1, 2 * c * L**2 / 15)
    put(z2, z2, 2 * c * L**2 / 15)
    put(z1, z2, -c * L**2 / 30)
    # bending in x–z: w with θy = −dw/dx (the signs of the v–θz block flip on θy)
    put(w1, w1, 1.2 * c)
    put(w2, w2, 1.2 * c)
    put(w1, w2, -1.2 * c)
    put(w1, y1, -c * L / 10)
    put(w1, y2, -c * L / 10)
    put(w2, y1, c * L / 10)
    put(w2, y2, c * L / 10)
    put(y1, y1, 2 * c * L**2 / 15)
    put(y2, y2, 2 * c * L**2 / 15)
    put(y1, y2, -c * L**2 / 30)
    return k


def beam_geometric_stiffness(
    X: np.ndarray, N: np.ndarray, area, Iy, Iz, orientation: np.ndarray
) -> np.ndarray:
    """``(n, 12, 12)`` global K_σ ``Tᵀ k_σ T`` of beam elements ``X`` ``(n, 2, 3)`` under
    axial forces ``N`` ``(n,)`` N; section values scalars or ``(n,)``."""
    R = beam.beam_frames(X, orientation)
    length = np.linalg.norm(X[:, 1] - X[:, 0], axis=1)
    n = length.size
    k = beam_local_geometric_stiffness(
        length, N, np.broadcast_to(area, n), np.broadcast_to(Iy, n), np.broadcast_to(Iz, n)
    )
    T = beam._transformation(R)
    return np.swapaxes(T, 1, 2) @ k @ T
