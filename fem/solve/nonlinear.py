"""Geometrically nonlinear static step for solids (issue 13, item 1 — first part).

Total Lagrangian TET4/TET10 with the St. Venant–Kirchhoff material: the second
Piola–Kirchhoff stress ``S = λ tr(E) I + 2μ E`` of the Green–Lagrange strain
``E = ½ (FᵀF − I)``, ``F = I + ∇₀u``.  This is CalculiX's law for ``*ELASTIC`` under
``NLGEOM`` and is adequate for large rotations with small strains (a few per cent); it
softens unphysically in strong compression (stretch below ~0.6), so metal robot links
under working loads are well inside its range.

Per element, at the stiffness rule's points (reference configuration, ``n_a = ∇₀N_a``,
``g_a = F n_a``):

* internal force ``f_a = ∫ F S n_a dV``;
* consistent tangent ``K[(a,i),(b,j)] = ∫ λ g_a,i g_b,j + μ [(F Fᵀ)_ij n_a·n_b +
  g_b,i g_a,j] dV + δ_ij ∫ n_a·S·n_b dV`` (material + initial stress; at u = 0 it is the
  linear stiffness).

Newton–Raphson on load increments ``t = Δt, 2Δt, …, 1`` (loads fixed in direction, the
supports' prescribed values scaled by t), with an automatic cut-back (the increment
halved, up to ``max_cutbacks`` times) when an increment does not converge; each
iteration's residual and increment norms are kept in the history.  Convergence:
``‖r‖ ≤ tol ‖f‖`` and ``‖Δu‖ ≤ tol ‖u‖``.

Scope of this first part: solid parts with supports and point or surface loads (gravity
included).  Couplings, ties, connectors, beams and shells need their finite-rotation
forms (the rigid offset turning with the reference point; corotational beams and shells)
and are refused with a message rather than linearised silently.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from fem.assembly import assemble_matrix, assemble_vector
from fem.constraints.elimination import Elimination, eliminate
from fem.dofs import DofMap
from fem.elements import geometric, solid
from fem.errors import InputError, SolverError
from fem.model import Model
from fem.solve import solvers
from fem.solve.analysis import build_dofmap, gravity_vector, load_vector

CHUNK_CELLS = 40_000


@dataclass(frozen=True)
class NonlinearSolution:
    """The converged state at t = 1.

    Attributes:
        u: ``(n_dofs,)`` displacements, mm.
        displacement: ``(n_nodes, 3)`` mm.
        history: one entry per accepted increment: ``{t, iterations, residuals,
            increments}`` (relative norms per iteration).
        cutbacks: how many times an increment was halved.
    """

    model: Model
    dofmap: DofMap
    elimination: Elimination
    u: np.ndarray
    displacement: np.ndarray
    history: list = field(default_factory=list)
    cutbacks: int = 0


def _check_scope(model: Model) -> None:
    bad = [p.name for p in model.parts if p.kind not in ("tet4", "tet10")]
    what = []
    if bad:
        what.append(f"beam/shell parts {bad}")
    for name, items in (
        ("couplings", (*model.kinematic_couplings, *model.distributing_couplings)),
        ("connectors", model.connectors),
        ("ties", getattr(model, "ties", ())),
    ):
        if items:
            what.append(name)
    if what:
        raise InputError(
            f"nlgeom: {', '.join(what)} are not in the nonlinear step yet (their finite-"
            "rotation forms are missing); only solids with supports and loads are",
            None,
            "run the linear step, or model the part as solids held by supports",
        )


def internal_force_and_tangent(
    model: Model, dm: DofMap, u: np.ndarray
) -> tuple[np.ndarray, sp.csr_matrix]:
    """``f_int`` ``(n_dofs,)`` N and the consistent tangent ``(n_dofs, n_dofs)`` N/mm at
    displacement ``u`` ``(n_dofs,)`` (see the module docstring)."""
    f = np.zeros(dm.n_dofs)
    K = sp.csr_matrix((dm.n_dofs, dm.n_dofs))
    for part in model.parts:
        lam, mu = solid.lame(part.material.E, part.material.nu)
        for s in range(0, part.cells.shape[0], CHUNK_CELLS):
            cells = part.cells[s : s + CHUNK_CELLS]
            geo = solid.geometry(part.kind, model.points[cells], where=f"part {part.name!r}")
            dofs = dm.element_dofs(cells, 3)
            ue = u[dofs].reshape(cells.shape[0], cells.shape[1], 3)
            n = geo.dN  # (e, q, a, J)
            Hd = np.einsum("eai,eqaj->eqij", ue, n)  # ∇₀u
            F = np.eye(3) + Hd
            # E = ½(H + Hᵀ + HᵀH), not ½(FᵀF − I): no cancellation at small strain
            E = 0.5 * (Hd + np.swapaxes(Hd, -1, -2) + np.einsum("eqki,eqkj->eqij", Hd, Hd))
            S = 2 * mu * E + lam * np.trace(E, axis1=-2, axis2=-1)[..., None, None] * np.eye(3)
            P = F @ S  # first Piola–Kirchhoff
            fe = np.einsum("eqiJ,eqaJ,eq->eai", P, n, geo.dV)
            f += assemble_vector(fe.reshape(cells.shape[0], -1), dofs, dm.n_dofs)
            g = np.einsum("eqiJ,eqaJ->eqai", F, n)  # F n_a
            gw = g * geo.dV[:, :, None, None]
            A = np.einsum("eqai,eqbj->eaibj", gw, g)
            H = np.einsum("eqaJ,eqbJ->eqab", n, n)
            FFt = F @ np.swapaxes(F, -1, -2)
            km = lam * A + mu * A.transpose(0, 1, 4, 3, 2)
            km += mu * np.einsum("eqab,eqij,eq->eaibj", H, FFt, geo.dV)
            nn = 3 * cells.shape[1]
            ke = km.reshape(-1, nn, nn) + geometric.solid_geometric_stiffness(geo, S)
            K = K + assemble_matrix(ke, dofs, dm.n_dofs)
    return f, sp.csr_matrix(K)


def solve_nonlinear(
    model: Model,
    increments: int = 5,
    tol: float = 1e-8,
    max_iterations: int = 25,
    max_cutbacks: int = 5,
) -> NonlinearSolution:
    """Total Lagrangian Newton–Raphson for ``model`` under its loads (see the module).

    Raises:
        InputError: what the step cannot model yet.
        SolverError: an increment still diverging after ``max_cutbacks`` halvings.
    """
    _check_scope(model)
    dm = build_dofmap(model)
    el = eliminate(model, dm)
    f_ext = load_vector(model, dm)
    if model.gravity is not None:
        f_ext = f_ext + gravity_vector(model, dm, model.gravity.acceleration)
    T = el.T
    z = np.zeros(T.shape[1])
    t, dt, cutbacks, history = 0.0, 1.0 / increments, 0, []
    while t < 1.0 - 1e-12:
        step = min(dt, 1.0 - t)
        t_new = t + step
        z_try, ok, its = z.copy(), False, {"t": t_new, "residuals": [], "increments": []}
        for _ in range(max_iterations):
            u = T @ z_try + t_new * el.g
            f_int, K = internal_force_and_tangent(model, dm, u)
            r = T.T @ (t_new * f_ext - f_int)
            fn = max(np.linalg.norm(T.T @ (t_new * f_ext)), 1e-300)
            Kr = (T.T @ K @ T).tocsr()
            try:
                fac = solvers.factorize(Kr, "superlu" if Kr.shape[0] < 20_000 else "pardiso")
                dz = fac.solve(r)
            except SolverError:  # an indefinite tangent (past a limit point): cut back
                its["residuals"].append(float("inf"))
                break
            z_try = z_try + dz
            rel_r = float(np.linalg.norm(r) / fn)
            rel_u = float(np.linalg.norm(dz) / max(np.linalg.norm(z_try), 1e-300))
            its["residuals"].append(rel_r)
            its["increments"].append(rel_u)
            if not np.isfinite(rel_u):
                break
            if rel_r <= tol and rel_u <= tol:
                ok = True
                break
        if ok:
            z, t = z_try, t_new
            its["iterations"] = len(its["residuals"])
            history.append(its)
            continue
        if cutbacks >= max_cutbacks:
            raise SolverError(
                f"nlgeom: the increment to t = {t_new:.4g} did not converge after "
                f"{max_cutbacks} cut-backs (last residual {its['residuals'][-1]:.2e}); the load "
                "may exceed a limit point (buckling, snap-through)"
            )
        dt, cutbacks = step / 2, cutbacks + 1
    u = T @ z + el.g
    node, comp = dm.node_of_dof()
    disp = np.zeros((dm.n_nodes, 3))
    disp[node[comp < 3], comp[comp < 3]] = u[: node.size][comp < 3]
    return NonlinearSolution(model, dm, el, u, disp, history, cutbacks)
