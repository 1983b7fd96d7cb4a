"""Corotational form of the two-node Timoshenko beam (the nonlinear step's beams).

The element's rigid motion is taken out by a frame that moves with it (Crisfield 1990;
Battini & Pacoste 2002), and what is left, small, meets the linear element
(:func:`fem.elements.beam._local_stiffness`, Przemieniecki's matrix at the initial
length).  With ``Q₀`` the initial frame (columns local x, y, z), ``Λ₁, Λ₂`` the nodes'
rotations and ``x₁, x₂`` their positions:

* rigid frame ``R_r = [r₁ r₂ r₃]``: ``r₁ = (x₂ − x₁)/l``; ``q = ½ (Λ₁ + Λ₂) Q₀ e_y``;
  ``r₃ = r₁ × q / |r₁ × q|``, ``r₂ = r₃ × r₁``;
* natural deformations ``p = [ū, θ̄₁, θ̄₂]`` (7): the stretch ``ū = l − l₀`` (formed as
  ``(l² − l₀²)/(l + l₀)``, precise when small) and the nodes' rotations relative to the
  frame, ``θ̄ᵢ = log(R_rᵀ Λᵢ Q₀)``;
* energy ``½ pᵀ k p`` with ``k`` the linear element's matrix on the natural DOFs (axial
  at node 2, the rotations at both nodes: the others are rigid motion, which ``k``
  does not resist), so at u = 0 the tangent is the linear stiffness.

The internal force ``f = Bᵀ k p`` needs ``B = ∂p/∂d`` for ``d = [δx₁ δω₁ δx₂ δω₂]`` (spins,
``Λ ← exp(δω) Λ``).  It is taken by fourth-order central differences of ``p`` (steps
1e-3 of the length and 1e-3 rad: truncation ~h⁴ ~ 1e-12, round-off ~1e-13 of B, so the
internal force is as precise as the converged residual needs), and the tangent by
central differences of ``f`` (step 1e-4: ~1e-8 of K, which only affects Newton's rate,
not the answer).  Every perturbed state of every element goes through one vectorised
evaluation of ``p``.  ``B``'s closed form (Battini & Pacoste) is long and easy to get
wrong; a beam model has thousands of elements, not millions.  The tangent is
symmetrised (spins make it slightly unsymmetric away from equilibrium).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from fem.elements import beam

NATURAL = np.array([6, 3, 4, 5, 9, 10, 11])  # local DOFs of ū, θ̄₁, θ̄₂ in the 12-vector
H_TRANSLATION = 1e-3  # B's difference step per element length (fourth order)
H_ROTATION = 1e-3  # rad
H_TANGENT = 1e-4  # the tangent's (second-order) step: truncation ~1e-8 of K
FOURTH = (np.array([2.0, 1.0, -1.0, -2.0]), np.array([-1.0, 8.0, -8.0, 1.0]) / 12.0)
SECOND = (np.array([1.0, -1.0]), np.array([0.5, -0.5]))


def _perturb(U, th, steps: np.ndarray, l0: np.ndarray):
    """Every state with one DOF moved: ``(12 s, n, 2, 3)`` displacements and rotation
    vectors for the ``s`` relative ``steps`` (times ``l0`` for translations, in rad for
    spins ``Λ ← exp(h e) Λ``), DOF-major then step."""
    n, s = U.shape[0], steps.size
    Up = np.broadcast_to(U, (12, s, n, 2, 3)).copy()
    tp = np.broadcast_to(th, (12, s, n, 2, 3)).copy()
    for j in range(12):  # twelve DOFs, each vectorised over steps and elements
        node, comp = divmod(j, 6)
        if comp < 3:
            Up[j, :, :, node, comp] += steps[:, None] * l0[None, :]
        else:
            w = np.zeros((s, n, 3))
            w[:, :, comp - 3] = steps[:, None]
            old = Rotation.from_rotvec(np.broadcast_to(th[:, node], (s, n, 3)).reshape(-1, 3))
            new = Rotation.from_rotvec(w.reshape(-1, 3)) * old
            tp[j, :, :, node] = new.as_rotvec().reshape(s, n, 3)
    return Up.reshape(-1, n, 2, 3), tp.reshape(-1, n, 2, 3)


class CorotationalBeams:
    """The beam elements of a model, with what stays fixed over the iterations.

    Args:
        X: ``(n, 2, 3)`` initial node coordinates; props: the linear element's
            properties (E, G, A, Iy, Iz, J, Avy, Avz, orientation) as for
            :func:`fem.elements.beam.beam_stiffness`.
    """

    def __init__(self, X: np.ndarray, **props):
        orientation = props.pop("orientation")
        R, length, c = beam._prepare(X, orientation=orientation, **props)
        self.Q0 = np.swapaxes(R, 1, 2)  # columns: local x, y, z
        self.dX = X[:, 1] - X[:, 0]
        self.l0 = length
        k = beam._local_stiffness(length, **c)
        self.k = k[:, NATURAL[:, None], NATURAL[None, :]]  # (n, 7, 7)

    def natural(self, U: np.ndarray, th: np.ndarray) -> np.ndarray:
        """``p`` ``(m, n, 7)`` of ``m`` states: displacements ``U`` and rotation vectors
        ``th``, each ``(m, n, 2, 3)``."""
        m, n = U.shape[:2]
        du = U[:, :, 1] - U[:, :, 0]
        d = self.dX + du
        lsq = np.einsum("mni,mni->mn", 2 * self.dX + du, du)  # l² − l₀²
        length = np.linalg.norm(d, axis=2)
        ubar = lsq / (length + self.l0)
        r1 = d / length[..., None]
        L = Rotation.from_rotvec(th.reshape(-1, 3)).as_matrix().reshape(m, n, 2, 3, 3)
        ey0 = self.Q0[:, :, 1]
        q = 0.5 * np.einsum("mnkij,nj->mni", L, ey0)
        r3 = np.cross(r1, q)
        r3 /= np.linalg.norm(r3, axis=2)[..., None]
        Rr = np.stack([r1, np.cross(r3, r1), r3], axis=3)  # (m, n, 3, 3) columns r1 r2 r3
        local = np.einsum("mnji,mnkjl,nlc->mnkic", Rr, L, self.Q0)  # R_rᵀ Λ_k Q₀
        t = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_rotvec().reshape(m, n, 2, 3)
        return np.concatenate([ubar[..., None], t[:, :, 0], t[:, :, 1]], axis=2)

    def _forces(self, U: np.ndarray, th: np.ndarray) -> np.ndarray:
        """``f = Bᵀ k p`` ``(m, n, 12)`` of ``m`` states ``(m, n, 2, 3)`` each."""
        m, n = U.shape[:2]
        steps, w = FOURTH
        Ui, ti = U.reshape(m * n, 2, 3), th.reshape(m * n, 2, 3)
        l0 = np.tile(self.l0, m)
        Up, tp = _perturb(Ui, ti, steps * H_ROTATION, l0 * H_TRANSLATION / H_ROTATION)
        # one evaluation for all 48 perturbations of all states; rows (dof, step, state)
        P = self._natural_tiled(Up.reshape(12 * steps.size, m, n, 2, 3), tp, m, n)
        P = P.reshape(12, steps.size, m, n, 7)
        h = np.where(np.arange(12) % 6 < 3, H_TRANSLATION, H_ROTATION)
        scale = np.where((np.arange(12) % 6 < 3)[:, None], self.l0[None, :], 1.0) * h[:, None]
        B = np.einsum("s,jsmnk->mnkj", w, P) / scale.T[None, :, None, :]  # (m, n, 7, 12)
        p = self.natural(U, th)
        return np.einsum("mnkj,mnk->mnj", B, np.einsum("nkl,mnl->mnk", self.k, p))

    def _natural_tiled(self, Up, tp, m: int, n: int) -> np.ndarray:
        """``natural`` of ``(r, m, n, 2, 3)`` states as ``(r·m, n)`` rows."""
        r = Up.shape[0]
        return self.natural(Up.reshape(r * m, n, 2, 3), tp.reshape(r * m, n, 2, 3))

    def force(self, U: np.ndarray, th: np.ndarray) -> np.ndarray:
        """``(n, 12)`` internal force (global, node 1 then node 2: force, moment) at
        displacements ``U`` and rotation vectors ``th``, ``(n, 2, 3)`` each."""
        return self._forces(U[None], th[None])[0]

    def force_and_tangent(self, U: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The internal force ``(n, 12)`` and the symmetrised tangent ``(n, 12, 12)``."""
        n = U.shape[0]
        steps, w = SECOND
        Up, tp = _perturb(U, th, steps * H_TANGENT, self.l0)
        F = self._forces(Up, tp).reshape(12, steps.size, n, 12)  # (dof j, step, n, i)
        K = np.einsum("s,jsni->nij", w, F) / H_TANGENT
        K /= np.where(np.arange(12) % 6 < 3, self.l0[:, None], 1.0)[:, None, :]
        return self.force(U, th), 0.5 * (K + np.swapaxes(K, 1, 2))
