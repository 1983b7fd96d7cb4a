"""Corotational beams and shells (the nonlinear step's structural elements).

**Beams** — the two-node Timoshenko beam.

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
central differences of ``f`` (step 1e-4), with ``B`` inside them by second-order
differences (half the evaluations): ~2e-7 of K, which only affects Newton's rate, not
the answer.  Every perturbed state of every element goes through one vectorised
evaluation of ``p``.  ``B``'s closed form (Battini & Pacoste) is long and easy to get
wrong; a beam model has thousands of elements, not millions.  The tangent is
symmetrised (spins make it slightly unsymmetric away from equilibrium).

**Shells** — the flat three-node triangle of :mod:`fem.elements.shell` (Allman membrane
with drilling rotations + DKT bending), in the element-independent corotational form
(Rankin & Nour-Omid 1988; Felippa & Haugen 2005): the rigid frame ``R_r`` is the
triangle's own frame (:func:`fem.elements.shell.shell_frames`: x along node 1 → 2, z the
normal) at the present positions, and the deformational DOFs, in that frame, are

* translations ``d_a = R_r (x_a − x₁) − R₀ (X_a − X₁)`` (the in-plane stretch of the
  triangle; zero normal component by construction),
* rotations ``θ̄_a = log(R_r Λ_a R₀ᵀ)``,

which meet the linear local stiffness (:func:`fem.elements.shell.shell_local_stiffness`,
energy ``½ pᵀ k_l p``, ``p`` the 18 local DOFs).  A rigid motion leaves ``p = 0``; to
first order ``p`` is the linear element's local displacement less an infinitesimal rigid
motion, which ``k_l`` does not resist, so at u = 0 the tangent is the linear stiffness.
``B``, the force and the tangent are taken by differences as for the beams, with the
element's mean edge length for the translations' step.
"""

from __future__ import annotations

import copy

import numpy as np
from scipy.spatial.transform import Rotation

from fem.elements import beam, shell

NATURAL = np.array([6, 3, 4, 5, 9, 10, 11])  # local DOFs of ū, θ̄₁, θ̄₂ in the 12-vector
H_TRANSLATION = 1e-3  # B's difference step per element length (fourth order)
H_ROTATION = 1e-3  # rad
H_TANGENT = 1e-4  # the tangent's (second-order) step: truncation ~1e-8 of K
FOURTH = (np.array([2.0, 1.0, -1.0, -2.0]), np.array([-1.0, 8.0, -8.0, 1.0]) / 12.0)
SECOND = (np.array([1.0, -1.0]), np.array([0.5, -0.5]))


def log_rotation(R: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(N, 3)`` of rotation matrices ``(N, 3, 3)`` (the log map).

    ``θ = atan2(sin θ, cos θ)`` from the skew part ``a = ½ (R − Rᵀ)^∨`` (``|a| = sin θ``)
    and the trace (``cos θ = (tr R − 1)/2``), then ``θ a / sin θ``, with the series of
    ``θ / sin θ`` at small angles: accurate to round-off below 3 rad, about 4× faster
    than scipy's quaternion route (the deformational rotations are small).  Angles
    near π, where the skew part loses the axis, go through scipy.
    """
    a = 0.5 * np.stack(
        [R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1
    )
    sin = np.linalg.norm(a, axis=1)
    cos = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)
    theta = np.arctan2(sin, cos)
    small = sin < 1e-4
    ratio = np.where(small, 1.0 + theta**2 / 6.0, theta / np.where(small, 1.0, sin))
    out = a * ratio[:, None]
    far = theta > 3.0
    if np.any(far):
        out[far] = Rotation.from_matrix(R[far]).as_rotvec()
    return out


def _perturb(U, th, steps: np.ndarray, l0: np.ndarray):
    """Every state with one DOF moved: ``(6 k s, n, k, 3)`` displacements and rotation
    vectors of ``n`` elements of ``k`` nodes for the ``s`` relative ``steps`` (times
    ``l0`` for translations, in rad for spins ``Λ ← exp(h e) Λ``), DOF-major then step."""
    n, k, s = U.shape[0], U.shape[1], steps.size
    Up = np.broadcast_to(U, (6 * k, s, n, k, 3)).copy()
    tp = np.broadcast_to(th, (6 * k, s, n, k, 3)).copy()
    for j in range(6 * k):  # the element's DOFs, each vectorised over steps and elements
        node, comp = divmod(j, 6)
        if comp < 3:
            Up[j, :, :, node, comp] += steps[:, None] * l0[None, :]
        else:
            w = np.zeros((s, n, 3))
            w[:, :, comp - 3] = steps[:, None]
            # a copy: scipy refuses the read-only view that broadcasting can give
            old = Rotation.from_rotvec(
                np.array(np.broadcast_to(th[:, node], (s, n, 3))).reshape(-1, 3)
            )
            new = Rotation.from_rotvec(w.reshape(-1, 3)) * old
            tp[j, :, :, node] = new.as_rotvec().reshape(s, n, 3)
    return Up.reshape(-1, n, k, 3), tp.reshape(-1, n, k, 3)


class _Corotational:
    """What the corotational elements share: ``natural(U, th)`` (``(m, n, p)`` for
    ``(m, n, k, 3)`` states), its energy matrix ``k`` ``(n, p, p)`` and the translations'
    length scale ``l0`` ``(n,)``; the force ``Bᵀ k p`` and the tangent by differences."""

    k: np.ndarray
    l0: np.ndarray
    PER_ELEMENT: tuple[str, ...] = ()  # the attributes indexed by element
    BLOCK = 256  # elements per evaluation of the tangent: bounds its memory (~0.2 GB)

    def natural(self, U: np.ndarray, th: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _block(self, sl: slice) -> _Corotational:
        """The same elements' ``sl`` range, as an object of their own."""
        part = copy.copy(self)
        for name in self.PER_ELEMENT:
            setattr(part, name, getattr(self, name)[sl])
        return part

    def _forces(self, U: np.ndarray, th: np.ndarray, rule=FOURTH) -> np.ndarray:
        """``f = Bᵀ k p`` ``(m, n, 6 k)`` of ``m`` states ``(m, n, k, 3)`` each."""
        m, n, nodes = U.shape[:3]
        nd = 6 * nodes
        steps, w = rule
        Ui, ti = U.reshape(m * n, nodes, 3), th.reshape(m * n, nodes, 3)
        l0 = np.tile(self.l0, m)
        Up, tp = _perturb(Ui, ti, steps * H_ROTATION, l0 * H_TRANSLATION / H_ROTATION)
        # one evaluation for all perturbations of all states; rows (dof, step, state)
        r = nd * steps.size
        P = self.natural(Up.reshape(r * m, n, nodes, 3), tp.reshape(r * m, n, nodes, 3))
        P = P.reshape(nd, steps.size, m, n, -1)
        is_tr = np.arange(nd) % 6 < 3
        h = np.where(is_tr, H_TRANSLATION, H_ROTATION)
        scale = np.where(is_tr[:, None], self.l0[None, :], 1.0) * h[:, None]
        B = np.einsum("s,jsmnk->mnkj", w, P) / scale.T[None, :, None, :]  # (m, n, p, 6k)
        p = self.natural(U, th)
        return np.einsum("mnkj,mnk->mnj", B, np.einsum("nkl,mnl->mnk", self.k, p))

    def force(self, U: np.ndarray, th: np.ndarray) -> np.ndarray:
        """``(n, 6 k)`` internal force (global, node by node: force, moment) at
        displacements ``U`` and rotation vectors ``th``, ``(n, k, 3)`` each."""
        return self._forces(U[None], th[None])[0]

    def force_and_tangent(self, U: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The internal force ``(n, 6 k)`` and the symmetrised tangent ``(n, 6 k, 6 k)``,
        :attr:`BLOCK` elements at a time."""
        n = U.shape[0]
        if n > self.BLOCK:
            blocks = [slice(s, s + self.BLOCK) for s in range(0, n, self.BLOCK)]
            parts = [self._block(b)._force_and_tangent(U[b], th[b]) for b in blocks]
            return np.concatenate([f for f, _ in parts]), np.concatenate([k for _, k in parts])
        return self._force_and_tangent(U, th)

    def _force_and_tangent(self, U: np.ndarray, th: np.ndarray):
        n, nodes = U.shape[:2]
        nd = 6 * nodes
        steps, w = SECOND
        Up, tp = _perturb(U, th, steps * H_TANGENT, self.l0)
        # B by second-order differences inside the tangent: its truncation (1e-6 of B)
        # varies smoothly with the state, so the tangent's own difference cancels most
        # of it; half the evaluations of the fourth-order rule
        F = self._forces(Up, tp, SECOND).reshape(nd, steps.size, n, nd)  # (dof j, step, n, i)
        K = np.einsum("s,jsni->nij", w, F) / H_TANGENT
        K /= np.where(np.arange(nd) % 6 < 3, self.l0[:, None], 1.0)[:, None, :]
        return self.force(U, th), 0.5 * (K + np.swapaxes(K, 1, 2))


class CorotationalBeams(_Corotational):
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

    PER_ELEMENT = ("Q0", "dX", "l0", "k")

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
        local = np.swapaxes(Rr, 2, 3)[:, :, None] @ L @ self.Q0[None, :, None]  # R_rᵀ Λ_k Q₀
        t = log_rotation(local.reshape(-1, 3, 3)).reshape(m, n, 2, 3)
        return np.concatenate([ubar[..., None], t[:, :, 0], t[:, :, 1]], axis=2)


class CorotationalShells(_Corotational):
    """The flat shell triangles of a model, with what stays fixed over the iterations.

    Args:
        X: ``(n, 3, 3)`` initial node coordinates; thickness, E, nu: as
            :func:`fem.elements.shell.shell_stiffness`.
    """

    def __init__(self, X: np.ndarray, thickness, E, nu):
        X = np.asarray(X, float)
        self.R0, self.k = shell.shell_local_stiffness(X, thickness, E, nu)
        self.dX = X - X[:, :1]  # edges from node 1
        self.N0 = np.cross(self.dX[:, 1], self.dX[:, 2])
        self.l0 = np.linalg.norm(X - X[:, [1, 2, 0]], axis=2).mean(axis=1)

    PER_ELEMENT = ("dX", "R0", "N0", "k", "l0")

    def _frame_change(self, du: np.ndarray) -> np.ndarray:
        """``R_r − R₀`` ``(m, n, 3, 3)`` for node motions ``du`` ``(m, n, 3, 3)`` relative
        to node 1, formed from ``du`` and the initial edges alone (no difference of two
        present coordinates or axes): at a tiny motion it has its full relative
        precision, so the membrane, E t times it, is not left with round-off forces."""
        E1, E2 = self.dX[:, 1], self.dX[:, 2]
        u1, u2 = du[:, :, 1], du[:, :, 2]
        ex0, ez0 = self.R0[:, 0], self.R0[:, 2]
        e1 = E1 + u1
        l1, L1 = np.linalg.norm(e1, axis=-1), np.linalg.norm(E1, axis=-1)
        dl1 = np.einsum("mni,mni->mn", 2 * E1 + u1, u1) / (l1 + L1)  # |e₁| − |E₁|
        d_ex = (u1 - ex0 * dl1[..., None]) / l1[..., None]
        dN = np.cross(E1, u2) + np.cross(u1, E2) + np.cross(u1, u2)  # e₁ × e₂ − N₀
        N = self.N0 + dN
        nN, nN0 = np.linalg.norm(N, axis=-1), np.linalg.norm(self.N0, axis=-1)
        dnN = np.einsum("mni,mni->mn", 2 * self.N0 + dN, dN) / (nN + nN0)
        d_ez = (dN - ez0 * dnN[..., None]) / nN[..., None]
        d_ey = np.cross(d_ez, ex0 + d_ex) + np.cross(ez0, d_ex)  # ez × ex − ez₀ × ex₀
        return np.stack([d_ex, d_ey, d_ez], axis=-2)

    def natural(self, U: np.ndarray, th: np.ndarray) -> np.ndarray:
        """``p`` ``(m, n, 18)`` of ``m`` states ``(m, n, 3, 3)``: per node the local
        translations ``d_a`` and rotations ``θ̄_a`` (see the module)."""
        m, n = U.shape[:2]
        du = U - U[:, :, :1]  # (m, n, 3, 3) relative to node 1
        dR = self._frame_change(du)  # R_r − R₀
        Rr = self.R0 + dR
        # R_r (x_a − x₁) − R₀ (X_a − X₁) = (R_r − R₀)(X_a − X₁) + R_r (u_a − u₁)
        d = self.dX[None] @ np.swapaxes(dR, 2, 3) + du @ np.swapaxes(Rr, 2, 3)
        d[..., 2] = 0.0  # the frame contains the triangle: round-off only
        # R_r Λ_a R₀ᵀ = (I + ΔR R₀ᵀ) exp(R₀ θ_a): its skew part keeps its digits
        th_local = th @ np.swapaxes(self.R0, 1, 2)[None]  # rows: R₀ θ_a
        L = Rotation.from_rotvec(th_local.reshape(-1, 3)).as_matrix().reshape(m, n, 3, 3, 3)
        local = L + (dR @ np.swapaxes(self.R0, 1, 2)[None])[:, :, None] @ L
        t = log_rotation(local.reshape(-1, 3, 3)).reshape(m, n, 3, 3)
        return np.concatenate([d, t], axis=3).reshape(m, n, 18)
