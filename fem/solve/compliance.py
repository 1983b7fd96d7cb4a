"""Tip compliance and stiffness matrices from unit loads on the step's factorisation.

At a 6-DOF tip (a reference point, or one beam/shell node) six unit loads — 1 N along
x, y, z and 1 N·mm about x, y, z — give the 6×6 Cartesian compliance ``C`` (column j:
the tip's [u θ] under load j), and ``K = C⁻¹`` is the tip stiffness.  At a set of
solid nodes (3 DOFs each) three unit forces are spread equally over the set, the way
a ``force`` load is, and the set's mean displacement gives the 3×3 translational
compliance.  Maxwell–Betti makes ``C`` symmetric; it is positive definite on the
components the tip can move in when the structure is not a mechanism (both are
checked); components a support fixes at the tip (zero rows) are left out of ``K``.

The paper's stiffness of a force along a unit direction ``a`` is ``K = |F| / |δ| =
1 / |C_tt a|`` (eq. 11; ``C_tt`` the translational 3×3 block, the tip free to rotate);
the stiffness along ``a`` itself is ``1 / (aᵀ C_tt a)``.  Principal translational
stiffnesses are the eigenvalues of ``C_tt⁻¹`` (N/mm).  The 6×6 eigenvalues mix units
(N/mm, N, N·mm/rad); they are given for ``S K S`` with ``S = diag(1, 1, 1, 1/L, 1/L,
1/L)``, i.e. rotations measured as displacements at the characteristic length ``L``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from fem.dofs import DofMap

SYMMETRY_TOL = 1e-6  # relative asymmetry of C beyond which the solve is not trusted


def tip_load_columns(dm: DofMap, nodes: np.ndarray) -> sp.csr_matrix:
    """Unit load columns ``(n_dofs, 6 | 3)`` at the tip ``nodes``.

    One node with 6 DOFs: a unit force or moment on each component. Otherwise 1 N along
    x, y, z shared equally by the nodes (their mean displacement is then ``Wᵀ u``).
    """
    nodes = np.asarray(nodes, np.int64).ravel()
    if nodes.size == 1 and dm.ndof[nodes[0]] == 6:
        rows, cols, w = dm.offset[nodes[0]] + np.arange(6), np.arange(6), np.ones(6)
        m = 6
    else:
        m = 3
        rows = (dm.offset[nodes][:, None] + np.arange(3)).ravel()
        cols = np.tile(np.arange(3), nodes.size)
        w = np.full(rows.size, 1.0 / nodes.size)
    return sp.csr_matrix((w, (rows, cols)), shape=(dm.n_dofs, m))


@dataclass(frozen=True)
class TipStiffness:
    """Tip compliance ``(m, m)`` (m = 6: [u θ], mm/N, rad/N, mm/(N·mm), rad/(N·mm); m = 3:
    mm/N) and what it says along the load direction ``a`` ``(3,)`` (or None)."""

    compliance: np.ndarray
    direction: np.ndarray | None
    length_scale_mm: float

    @property
    def free(self) -> np.ndarray:
        """``(m,)`` True on the components the tip can move in: a support or symmetry
        condition on the tip fixes the others (zero rows of ``C``), whose stiffness is
        infinite; the matrices below are of the free components."""
        d = np.abs(np.diag(self.compliance))
        return d > 1e-12 * max(float(d.max()), 1e-300)

    @property
    def stiffness(self) -> np.ndarray:
        """``C⁻¹`` of the free components ``(f, f)``: N/mm, N (coupling), N·mm/rad."""
        f = self.free
        return np.linalg.inv(self.compliance[np.ix_(f, f)])

    @property
    def translational_compliance(self) -> np.ndarray:
        return self.compliance[:3, :3]

    def along(self, a: np.ndarray) -> float:
        """Stiffness along unit ``a``: ``1 / (aᵀ C_tt a)``, N/mm."""
        a = np.asarray(a, float) / np.linalg.norm(a)
        return float(1.0 / (a @ self.translational_compliance @ a))

    def force_over_displacement(self, a: np.ndarray) -> float:
        """The paper's ``K = |F| / |δ|`` for a force along ``a``: ``1 / |C_tt a|``, N/mm."""
        a = np.asarray(a, float) / np.linalg.norm(a)
        return float(1.0 / np.linalg.norm(self.translational_compliance @ a))

    def principal_translational(self) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues ``(3,)`` N/mm (ascending) and unit directions ``(3, 3)`` (rows) of
        ``C_tt⁻¹``: the stiffness of a pure force at the tip, rotations free."""
        f = self.free[:3]
        w, v = np.linalg.eigh(self.translational_compliance[np.ix_(f, f)])
        V = np.zeros((3, w.size))
        V[f] = v
        return 1.0 / w[::-1], V[:, ::-1].T

    def principal_rotational(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Eigenvalues ``(3,)`` N·mm/rad and axes ``(3, 3)`` of ``C_rr⁻¹`` (6×6 only)."""
        if self.compliance.shape[0] != 6:
            return None
        f = self.free[3:]
        w, v = np.linalg.eigh(self.compliance[3:, 3:][np.ix_(f, f)])
        V = np.zeros((3, w.size))
        V[f] = v
        return 1.0 / w[::-1], V[:, ::-1].T

    def scaled_eigenvalues(self) -> np.ndarray | None:
        """Eigenvalues ``(6,)`` N/mm of ``S K S``, ``S = diag(1, 1, 1, 1/L, 1/L, 1/L)``."""
        if self.compliance.shape[0] != 6:
            return None
        f = self.free
        s = np.r_[np.ones(3), np.full(3, self.length_scale_mm)][f]
        # S K S = (S⁻¹ C S⁻¹)⁻¹: eigenvalues are the reciprocals of the scaled compliance's
        C = self.compliance[np.ix_(f, f)]
        return np.sort(1.0 / np.linalg.eigvalsh(C * s[:, None] * s[None, :]))

    def symmetry_error(self) -> float:
        C = self.compliance
        return float(np.linalg.norm(C - C.T) / np.linalg.norm(C))

    def is_positive_definite(self) -> bool:
        f = self.free
        try:
            np.linalg.cholesky(0.5 * (self.compliance + self.compliance.T)[np.ix_(f, f)])
        except np.linalg.LinAlgError:
            return False
        return True


def lateral_directions(a: np.ndarray) -> np.ndarray:
    """Two unit directions ``(2, 3)`` normal to ``a``: the first horizontal (normal to z and
    a; x when a is vertical), the second ``a × first``."""
    a = np.asarray(a, float) / np.linalg.norm(a)
    e1 = np.cross(a, [0.0, 0.0, 1.0])
    if np.linalg.norm(e1) < 1e-9:
        e1 = np.array([1.0, 0.0, 0.0]) - a[0] * a
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(a, e1)])


def tip_stiffness(
    unit_loads: sp.csr_matrix,
    unit_responses: np.ndarray,
    direction: np.ndarray | None,
    length_scale_mm: float,
) -> TipStiffness:
    """The tip's :class:`TipStiffness` from the unit-load columns ``(n_dofs, m)`` and their
    responses ``(n_dofs, m)`` (:attr:`fem.solve.analysis.Solution.unit_responses`)."""
    C = np.asarray(unit_loads.T @ unit_responses)
    a = None if direction is None else np.asarray(direction, float) / np.linalg.norm(direction)
    return TipStiffness(C, a, float(length_scale_mm))


def tip_stiffness_results(ts: TipStiffness) -> dict[str, Any]:
    """The ``results.json`` entry ``tip_stiffness`` (see RESULT_KEYS)."""
    kt, dt = ts.principal_translational()
    out: dict[str, Any] = {
        "dofs": int(ts.compliance.shape[0]),
        "free_components": [
            n for n, f in zip(("ux", "uy", "uz", "rx", "ry", "rz"), ts.free, strict=False) if f
        ],
        "compliance": ts.compliance.tolist(),
        "stiffness": ts.stiffness.tolist(),
        "units": "[u θ] mm, rad; forces N, moments N·mm"
        if ts.compliance.shape[0] == 6
        else "mm, N",
        "symmetry_error": ts.symmetry_error(),
        "positive_definite": ts.is_positive_definite(),
        "principal_translational_N_per_mm": kt.tolist(),
        "principal_translational_directions": dt.tolist(),
    }
    rot = ts.principal_rotational()
    if rot is not None:
        out["principal_rotational_Nmm_per_rad"] = rot[0].tolist()
        out["principal_rotational_axes"] = rot[1].tolist()
        out["length_scale_mm"] = ts.length_scale_mm
        out["scaled_eigenvalues_N_per_mm"] = ts.scaled_eigenvalues().tolist()
    if ts.direction is not None:
        lat = lateral_directions(ts.direction)
        out["direction"] = ts.direction.tolist()
        out["along_load_N_per_mm"] = ts.along(ts.direction)
        out["force_over_displacement_N_per_mm"] = ts.force_over_displacement(ts.direction)
        out["lateral_directions"] = lat.tolist()
        out["lateral_N_per_mm"] = [ts.along(e) for e in lat]
    return out
