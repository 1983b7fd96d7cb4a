"""Linear buckling (``*BUCKLE``): load factors λ with ``(K + λ K_σ) φ = 0`` about the
static preload of the model's own loads.

:func:`buckling` solves the preload as the static step does (:func:`analyse`, with its
residual and equilibrium checks and its mechanism diagnosis), builds the geometric
stiffness K_σ of that state (:mod:`fem.elements.geometric`), eliminates the constraints
as for statics (``u = T ū``; K_σ reduced by the same ``T``: the couplings' offsets are
taken as rigid and unrotated, the linearisation linear buckling makes everywhere) and
solves the reduced pencil for the smallest positive λ.

With ``μ = 1/λ`` the problem ``−K_σr φ = μ K_r φ`` has ``K_r`` positive definite, so
ARPACK's regular generalized mode (``scipy.sparse.linalg.eigsh`` with ``M = K_r`` and
``Minv`` the static solvers' direct factorisation) finds the largest μ, i.e. the
smallest positive load factors, without a shift that could land on a mode; negative λ
(the reversed load) are not reported.  Small systems are solved densely.  No positive μ
means the preload stiffens every mode (a tension field): no buckling, an empty result.

Units: λ is dimensionless (the critical load is λ times the applied one); mode shapes
are normalised to a largest translation of 1 mm.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem import elements
from fem.assembly import assemble_matrix
from fem.constraints.elimination import Elimination
from fem.dofs import DofMap
from fem.elements import geometric, shell, solid
from fem.errors import InputError, SolverError
from fem.model import Model
from fem.progress import Timer, null_timer
from fem.solve import solvers
from fem.solve.analysis import Solution, analyse, assemble, reduce_matrix

#: Reduced systems up to this size are solved densely (``scipy.linalg.eigh``).
DENSE_LIMIT = 600

#: ``‖(K_r + λ K_σr) φ‖ / ‖K_r φ‖`` above which a mode is a SolverError.
RESIDUAL_TOLERANCE = 1e-6

CHUNK_CELLS = 40_000  # the assembly's bound on element work arrays


@dataclass(frozen=True)
class BucklingSolution:
    """Load factors and buckling modes of a model under its loads (ascending λ).

    Attributes:
        factors: ``(k,)`` positive load factors λ (critical load = λ × applied load).
        vectors: ``(n_dofs, k)`` mode vectors ``u = T φ``, largest translation 1 mm.
        modes: ``(k, n_nodes, 6)`` the same per node [ux uy uz rx ry rz], NaN where a node
            has no such DOF (rotations of solid-only nodes).
        residuals: ``(k,)`` ``‖(K_r + λ K_σr) φ‖ / ‖K_r φ‖``.
        preload: the static :class:`fem.solve.analysis.Solution` of the loads.
        solver: back-end, eigen-solver, sizes.
        timings: seconds per stage.
    """

    model: Model
    dofmap: DofMap
    elimination: Elimination
    factors: np.ndarray
    vectors: np.ndarray
    modes: np.ndarray
    residuals: np.ndarray
    preload: Solution
    solver: dict
    timings: dict


def geometric_stiffness(model: Model, dm: DofMap, u: np.ndarray) -> sp.csr_matrix:
    """K_σ ``(n_dofs, n_dofs)`` of the stress state of displacement ``u`` ``(n_dofs,)``
    (plus, on beams, the fixed-end forces of the model's gravity, like their stresses;
    on shells, the membrane force of ``u``)."""
    acc = None if model.gravity is None else np.asarray(model.gravity.acceleration, float)
    K = sp.csr_matrix((dm.n_dofs, dm.n_dofs))
    for part in model.parts:
        fam = elements.family(part.kind)
        nc = elements.n_comp(part)
        for s in range(0, part.cells.shape[0], CHUNK_CELLS):
            cells = part.cells[s : s + CHUNK_CELLS]
            X = model.points[cells]
            dofs = dm.element_dofs(cells, nc)
            ue = u[dofs].reshape(cells.shape[0], cells.shape[1], nc)
            if fam.is_solid:
                geo = solid.geometry(part.kind, X, where=f"part {part.name!r}")
                m = part.material
                sig = solid.stress(solid.strain(geo, ue[..., :3]), m.E, m.nu)
                kg = geometric.solid_geometric_stiffness(geo, sig)
            elif part.kind == "tri3":
                m = part.material
                N = shell.shell_membrane_force(
                    X, ue.reshape(len(cells), -1), part.thickness, m.E, m.nu
                )
                kg = geometric.shell_geometric_stiffness(X, N)
            else:  # beam2
                st = fam.stress(part, X, ue, acc)
                ends = st.end_forces  # (e, 2, 6): N, Vy, Vz, T, My, Mz at both ends
                N = 0.5 * (ends[:, 0, 0] + ends[:, 1, 0])
                sec = part.section.stiffness_props()
                kg = geometric.beam_geometric_stiffness(
                    X, N, sec["A"], sec["Iy"], sec["Iz"], part.orientation
                )
            K = K + assemble_matrix(kg, dofs, dm.n_dofs)
    K = sp.csr_matrix(K)
    K.sum_duplicates()
    return K


def buckling(
    model: Model, modes: int = 5, solver: str = "auto", timer: Timer | None = None
) -> BucklingSolution:
    """The ``modes`` lowest positive load factors of ``model`` under its loads and gravity.

    Raises:
        MechanismError, SolverError: from the preload (:func:`analyse`), or a mode whose
            residual is above :data:`RESIDUAL_TOLERANCE`.
        InputError: a model without loads.
    """
    timer = timer or null_timer()
    if not model.loads and model.gravity is None:
        raise InputError(
            "buckling: the model has no loads, so there is no preload to buckle under",
            None,
            "give the loads (and gravity) whose multiple λ the step should find",
        )
    pre = analyse(model, solver, timer, recover_stresses=False)
    dm, el = pre.dofmap, pre.elimination
    t0 = time.perf_counter()
    with timer.stage("geometric stiffness"):
        K, _ = assemble(model, dm)  # a second assembly: analyse does not return its K
        Kr = reduce_matrix(K, el)
        Kg = geometric_stiffness(model, dm, pre.u)
        Kgr = reduce_matrix(Kg, el)
    n = Kr.shape[0]
    k = int(min(modes, n))
    info: dict = {"unknowns": n}
    with timer.stage("eigen", f"{k} buckling modes, {n:,} unknowns"):
        if Kgr.count_nonzero() == 0:
            # no stress to buckle under (a plate bent by pressure has no membrane force):
            # no factor, as under tension; ARPACK would stop on a zero starting vector
            mu, phi = np.zeros(0), np.zeros((n, 0))
            info["eigensolver"] = "none (K_σ is zero)"
        elif n <= DENSE_LIMIT:
            mu, phi = la.eigh(-Kgr.toarray(), Kr.toarray())
            info["eigensolver"] = "dense (scipy.linalg.eigh)"
        else:
            # Lanczos needs a fixed linear operator: a direct factorisation, whatever the
            # preload used (CG paths, mixed precision: their solves vary at 1e-10)
            m = solvers.choose(Kr, "auto" if solver in ("mixed", "amg", "pmg") else solver)
            fac = solvers.factorize(Kr, "pardiso" if m in ("mixed", "amg") else m)
            info.update(method=fac.method, eigensolver="ARPACK (eigsh, regular generalized)")
            Minv = spla.LinearOperator((n, n), matvec=lambda x: fac.solve(x, refine=False))
            mu, phi = spla.eigsh(-Kgr, k=k, M=Kr, Minv=Minv, which="LA", ncv=max(2 * k + 1, 20))
    keep = mu > 1e-12 * max(np.abs(mu).max(initial=0.0), 1e-300)  # μ = 1/λ > 0
    mu, phi = mu[keep], phi[:, keep]
    order = np.argsort(-mu)[:k]
    lam = 1.0 / mu[order]
    phi = phi[:, order]
    res = np.array(
        [
            np.linalg.norm(Kr @ phi[:, i] + lam[i] * (Kgr @ phi[:, i]))
            / max(np.linalg.norm(Kr @ phi[:, i]), 1e-300)
            for i in range(lam.size)  # a loop over the few modes
        ]
    )
    if np.any(res > RESIDUAL_TOLERANCE):
        raise SolverError(
            f"buckling: mode residuals {np.round(res, 12).tolist()} above "
            f"{RESIDUAL_TOLERANCE:.0e}; the eigen-solve did not converge"
        )
    V = el.T @ phi  # (n_dofs, k)
    node, comp = dm.node_of_dof()
    trans = comp < 3
    for i in range(lam.size):  # a loop over the few modes: largest translation +1 mm
        t = V[: node.size][trans, i]
        big = int(np.argmax(np.abs(t))) if t.size else 0
        norm = np.zeros(dm.n_nodes)
        np.add.at(norm, node[trans], t**2)
        scale = np.sqrt(norm.max()) if t.size else 1.0
        V[:, i] *= (np.sign(t[big]) or 1.0) / (scale if scale > 0 else 1.0)
    modes_ = np.full((lam.size, dm.n_nodes, 6), np.nan)
    modes_[:, node, comp] = V[: node.size].T
    timings = dict(timer.timings)
    timings.setdefault("buckling_total", time.perf_counter() - t0)
    return BucklingSolution(model, dm, el, lam, V, modes_, res, pre, info, timings)
