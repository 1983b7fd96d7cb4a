"""Linear static analysis: assemble → eliminate constraints → solve → recover → self-check.

One call, :func:`analyse`, runs a :class:`fem.model.Model` and returns a frozen
:class:`Solution`.  Every run checks the residual of the reduced system and the
global equilibrium of reactions and applied loads (forces and moments about the
origin), and diagnoses mechanisms instead of returning garbage.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from fem import elements, loads
from fem.assembly import assemble_matrix, assemble_vector
from fem.constraints import connectors as conn
from fem.constraints.elimination import Elimination, eliminate
from fem.dofs import DofMap
from fem.errors import InputError, OutOfMemory, SolverError
from fem.model import LoadCase, Model, NodalLoad, SurfaceLoad
from fem.progress import Timer, null_timer
from fem.solve import mechanism, pmg, solvers

CHUNK_CELLS = 40_000  # cells per assembly chunk: bounds the (chunk, m, m) work arrays
FLUSH_ENTRIES = 4_000_000  # pending element-matrix entries before they go into K
# Threads that assemble a big chunk, and the chunk size from which they are used: 47,634
# TET10 cells (220k DOFs) took 1.5–2.2 s on one thread, 0.95 s on two (2-core machine).
WORKERS = min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)
THREAD_CELLS = 4_000


@dataclass(frozen=True)
class Solution:
    """Results of a linear static run (full DOF vectors are ``(n_dofs,)``).

    Attributes:
        u: displacements/rotations, mm and rad.
        f: applied loads (gravity included), N and N·mm.
        reactions: support reactions on the structure (zero off supported DOFs).
        displacement: ``(n_nodes, 3)`` mm; rotation ``(n_nodes, 3)`` rad (NaN on solid nodes).
        stresses: ``{part: PartStress}``.
        connector_forces: ``{name: (6,)}`` force/moment the connector applies on end b,
            in the connector frame [fx fy fz mx my mz], N and N·mm.
        connector_motion: ``{name: (6,)}`` relative motion of b w.r.t. a, connector frame.
        checks: ``{"residual": ..., "equilibrium_error": ..., "energy_mJ": ...}``.
        u_gravity: ``(n_dofs,)`` displacement under gravity alone (when the model has gravity
            and other loads), so ``u - u_gravity`` is the response to the other loads.
        load_cases: ``{name: LoadCaseSolution}`` of :attr:`Model.load_cases`, solved on the
            same factorisation.
        unit_loads: ``(n_dofs, k)`` sparse load columns of ``analyse(unit_loads=…)``.
        unit_responses: ``(n_dofs, k)`` displacement under each of them (mm, rad per N or
            N·mm), prescribed values excluded: flexibility columns.
        unit_checks: their self-check, ``{residual, equilibrium_error}`` per column,
            ``tolerance`` and ``passed`` (not raised: see :func:`_unit_checks`).
    """

    model: Model
    dofmap: DofMap
    elimination: Elimination
    u: np.ndarray
    f: np.ndarray
    reactions: np.ndarray
    displacement: np.ndarray
    rotation: np.ndarray
    stresses: dict
    connector_forces: dict
    connector_motion: dict
    checks: dict
    solver: dict
    timings: dict
    u_gravity: np.ndarray | None = None
    load_cases: dict = field(default_factory=dict)
    unit_loads: sp.csr_matrix | None = None
    unit_responses: np.ndarray | None = None
    unit_checks: dict | None = None


@dataclass(frozen=True)
class LoadCaseSolution:
    """One more load case of the same model (:class:`fem.model.LoadCase`), same fields as
    :class:`Solution` (``(n_dofs,)`` vectors, ``(n_nodes, 3)`` fields)."""

    name: str
    u: np.ndarray
    f: np.ndarray
    reactions: np.ndarray
    displacement: np.ndarray
    rotation: np.ndarray
    stresses: dict
    connector_forces: dict
    connector_motion: dict
    checks: dict


def build_dofmap(model: Model) -> DofMap:
    """3 DOFs on solid nodes, 6 on beam/shell nodes, reference points and connector ends."""
    ndof = np.full(model.points.shape[0], 3, dtype=np.int64)
    for p in model.parts:
        if elements.n_comp(p) == 6:
            ndof[p.cells.ravel()] = 6
    rp = np.fromiter(model.reference_points.values(), dtype=np.int64)
    ndof[rp] = 6
    for c in model.connectors:
        ndof[[c.a, c.b]] = 6
    return DofMap.build(ndof)


def assemble(
    model: Model, dm: DofMap, timer: Timer | None = None
) -> tuple[sp.csr_matrix, np.ndarray]:
    """Global stiffness ``(n_dofs, n_dofs)`` N/mm and gravity load ``(n_dofs,)`` N.

    Cells are processed in chunks of ``CHUNK_CELLS``, and element matrices are turned into
    CSR and added to K whenever ``FLUSH_ENTRIES`` of them are pending, which bounds the
    work arrays (measured at 1M DOFs: merging all chunks in one COO pass instead was no
    faster and took 3 GiB more).  A chunk of ``THREAD_CELLS`` or more is split over
    :data:`WORKERS` threads, each turning its share into CSR (numpy's kernels, the sort and
    scipy's conversions release the GIL; the shares together are one chunk, so the bound
    holds).  Small models go in one pass, their beam parts in one vectorised call (a
    robot's two dozen links would otherwise cost two dozen of each).
    """
    timer = timer or null_timer()
    n = dm.n_dofs
    K = _connector_springs(model, dm)
    acc = None if model.gravity is None else np.asarray(model.gravity.acceleration, float)
    fg = np.zeros(n) if acc is None else point_mass_weight(model, dm, acc)
    pending: list[tuple[np.ndarray, np.ndarray]] = []

    def flush(K):
        by_m: dict[int, list] = {}
        for ke, dofs in pending:
            by_m.setdefault(dofs.shape[1], []).append((ke, dofs))
        for blocks in by_m.values():
            if len(blocks) == 1:  # one big chunk: no copy of its matrices
                ke, dofs = blocks[0]
            else:
                ke = np.concatenate([b[0] for b in blocks])
                dofs = np.concatenate([b[1] for b in blocks])
            K = K + assemble_matrix(ke, dofs, n)
        pending.clear()
        return K

    def chunk(part, cells, nc):  # element matrices, their DOFs, the cells' gravity load
        X = model.points[cells]
        dofs = dm.element_dofs(cells, nc)
        fe = None if acc is None else assemble_vector(elements.body_load(part, X, acc), dofs, n)
        return elements.stiffness(part, X), dofs, fe

    def share(part, cells, nc):  # one thread's share of a chunk: its CSR and gravity
        ke, dofs, fe = chunk(part, cells, nc)
        return assemble_matrix(ke, dofs, n), fe

    beams = [p for p in model.parts if p.kind == "beam2"]
    grouped = len(beams) > 1 and sum(p.cells.shape[0] for p in beams) <= CHUNK_CELLS
    if grouped:
        cells = np.concatenate([p.cells for p in beams])
        dofs = dm.element_dofs(cells, 6)
        pending.append((elements.beam_parts_stiffness(beams, model.points), dofs))
        if acc is not None:
            fg += assemble_vector(elements.beam_parts_body_load(beams, model.points, acc), dofs, n)
    with ThreadPoolExecutor(WORKERS, thread_name_prefix="assemble") as pool:  # threads: lazily
        for part in model.parts:
            if grouped and part.kind == "beam2":
                continue
            nc = elements.n_comp(part)
            for s in range(0, part.cells.shape[0], CHUNK_CELLS):
                cells = part.cells[s : s + CHUNK_CELLS]
                if WORKERS > 1 and cells.shape[0] >= THREAD_CELLS:
                    shares = np.array_split(cells, WORKERS)
                    for Ks, fe in pool.map(share, [part] * WORKERS, shares, [nc] * WORKERS):
                        K = K + Ks
                        if fe is not None:
                            fg += fe
                    continue
                ke, dofs, fe = chunk(part, cells, nc)
                pending.append((ke, dofs))
                if sum(k.size for k, _ in pending) >= FLUSH_ENTRIES:
                    K = flush(K)  # a big chunk goes at once: no two chunks' matrices alive
                if fe is not None:
                    fg += fe
    K = sp.csr_matrix(flush(K))
    K.sum_duplicates()
    K.sort_indices()
    return K, fg


def point_mass_weight(model: Model, dm: DofMap, acceleration) -> np.ndarray:
    """``m a`` ``(n_dofs,)`` N on the translations of every point mass (``*MASS`` under
    ``*DLOAD, GRAV``); zero without point masses."""
    f = np.zeros(dm.n_dofs)
    if model.point_masses:
        nodes = np.array([p.node for p in model.point_masses], np.int64)
        m = np.array([p.mass for p in model.point_masses], float)
        dofs = dm.offset[nodes][:, None] + np.arange(3)
        np.add.at(f, dofs.ravel(), (m[:, None] * np.asarray(acceleration, float)).ravel())
    return f


def gravity_vector(model: Model, dm: DofMap, acceleration) -> np.ndarray:
    """Body load ``(n_dofs,)`` N of every part and point mass under ``acceleration``
    ``(3,)`` mm/s²."""
    acc = np.asarray(acceleration, float)
    fg = point_mass_weight(model, dm, acc)
    for part in model.parts:
        nc = elements.n_comp(part)
        for s in range(0, part.cells.shape[0], CHUNK_CELLS):
            cells = part.cells[s : s + CHUNK_CELLS]
            fg += assemble_vector(
                elements.body_load(part, model.points[cells], acc),
                dm.element_dofs(cells, nc),
                dm.n_dofs,
            )
    return fg


def load_case_vector(model: Model, dm: DofMap, lc: LoadCase) -> np.ndarray:
    """Applied load ``(n_dofs,)`` N of one :class:`fem.model.LoadCase`."""
    f = load_vector(model, dm, lc.loads)
    if lc.gravity is not None:
        f += gravity_vector(model, dm, lc.gravity.acceleration)
    return f


def _connector_springs(model: Model, dm: DofMap) -> sp.csr_matrix:
    """Elastic connector components: k Dᵀ D on [u_a θ_a u_b θ_b]."""
    terms = conn.spring_terms(model.connectors, model.points, dm.offset)
    kes = [Ds.T @ (k[:, None] * Ds) for _, Ds, k, _ in terms]
    dofs = [ends for _, _, _, ends in terms]
    if not kes:
        return sp.csr_matrix((dm.n_dofs, dm.n_dofs))
    return assemble_matrix(np.array(kes), np.array(dofs), dm.n_dofs)


def reduce_matrix(K: sp.csr_matrix, el: Elimination) -> sp.csr_matrix:
    """``Tᵀ K T`` ``(n_retained, n_retained)``: a plain row/column selection when T only
    drops fixed DOFs; else in the elimination's two stages, ``Sᵀ (T0ᵀ K T0) S`` with ``T0``
    the supports' and couplings' map and ``S = T[retained0]`` the connectors' (``T = T0 S``:
    T0 is the identity on the DOFs it retains), each by :func:`_congruence`.

    Why two stages: a connector between two distributing couplings' references writes its
    pivots on every DOF of both bores, and a kinematic coupling whose reference is such a
    pivot then gives each of its nodes that dense row; in one product the rows of the
    coupled nodes meet each other through K, a dense outer product per K entry.  In
    stages, T0 first sums the coupled nodes onto their reference (six DOFs), and only the
    connectors' few pivots carry dense rows (the solid ATHENA-2, 423k unknowns, 73M
    entries: 4.1 s against 13.9 s, the same matrix to 1e-15)."""
    T = el.T
    if T.nnz == T.shape[1] and np.all(T.data == 1.0):
        Kr = K[el.retained][:, el.retained]
    elif el.T0 is None or el.T0 is T:
        Kr = _congruence(K, T, el.retained)
    else:
        K0 = _congruence(K, el.T0, el.retained0)
        pos = np.full(T.shape[0], -1)
        pos[el.retained0] = np.arange(el.retained0.size)
        Kr = _congruence(K0, T[el.retained0], pos[el.retained])
    Kr.sort_indices()
    return Kr


def _congruence(K: sp.csr_matrix, T: sp.csr_matrix, retained: np.ndarray) -> sp.csr_matrix:
    """``Tᵀ K T`` for a map ``T`` ``(n, m)`` that is the identity on the rows ``retained``
    ``(m,)`` (``T[retained[j]] = e_j``): with ``d`` the other nonzero rows and ``C = T[d]``,
    ``K[r, r] + K[r, d] C + Cᵀ K[d, r] + Cᵀ K[d, d] C`` — the identity part is a selection,
    not a product through every entry of K.  Falls back to the product for any other T."""
    K = sp.csr_matrix(K)
    n, m = T.shape
    counts = np.diff(T.indptr)
    first = T.indptr[:-1]
    one = np.flatnonzero(counts == 1)
    col = T.indices[first[one]]
    own = one[(T.data[first[one]] == 1.0) & (retained[col] == one)]
    if own.size != m:
        return (T.T @ K @ T).tocsr()
    identity = np.zeros(n, bool)
    identity[own] = True
    dep = np.flatnonzero(~identity & (counts > 0))
    K_r = K[retained]
    Kr = _sorted(K_r[:, retained])
    if dep.size:
        C = T[dep]
        Ct = C.T.tocsr()
        K_d = K[dep]
        # sorted before adding: scipy adds canonical CSR by a merge, anything else by a
        # slower general pass (products come out unsorted; 3.9 s against 1 s on ATHENA-2)
        terms = [K_r[:, dep] @ C, Ct @ K_d[:, retained], Ct @ (K_d[:, dep] @ C)]
        extra = _sorted(terms[0]) + _sorted(terms[1])
        Kr = Kr + (extra + _sorted(terms[2]))
    return Kr.tocsr()


def _sorted(M: sp.spmatrix) -> sp.csr_matrix:
    """``M`` as CSR with sorted indices (in place when it is CSR already)."""
    M = M.tocsr()
    M.sort_indices()
    return M


def load_vector(model: Model, dm: DofMap, loads_=None) -> np.ndarray:
    """Applied point and surface loads ``(n_dofs,)`` of the model's step (or of ``loads_``);
    gravity comes from :func:`assemble` / :func:`gravity_vector`."""
    f = np.zeros(dm.n_dofs)
    for ld in model.loads if loads_ is None else loads_:
        if isinstance(ld, NodalLoad):
            f += loads.nodal_load(dm, ld)
        elif isinstance(ld, SurfaceLoad):
            f += loads.surface_load(dm, model.points, ld)
    return f


def resultant(
    dm: DofMap, X: np.ndarray, v: np.ndarray, dofs: np.ndarray | None = None
) -> np.ndarray:
    """Force and moment about the origin ``(6,)`` of nodal vector ``v`` (or of its ``dofs``)."""
    node, comp = dm.node_of_dof()
    w = v[: node.size]
    if dofs is not None:
        mask = np.zeros(node.size, bool)
        mask[dofs[dofs < node.size]] = True
        w = np.where(mask, w, 0.0)
    F = np.zeros((dm.n_nodes, 6))
    F[node, comp] = w
    force = F[:, :3].sum(axis=0)
    moment = np.cross(X, F[:, :3]).sum(axis=0) + F[:, 3:].sum(axis=0)
    return np.concatenate([force, moment])


def rigid_body_modes(dm: DofMap, X: np.ndarray) -> np.ndarray:
    """``(n_dofs, 6)`` translations and small rotations about the centroid (AMG near-null space)."""
    node, comp = dm.node_of_dof()
    d = X - X.mean(axis=0)
    B = np.zeros((dm.n_dofs, 6))
    for j in range(3):  # six columns, each vectorised over all DOFs
        B[: node.size, j] = comp == j
        e = np.zeros(3)
        e[j] = 1.0
        rot = np.cross(e, d)  # (n_nodes, 3)
        col = np.zeros(node.size)
        tr = comp < 3
        col[tr] = rot[node[tr], comp[tr]]
        col[comp == 3 + j] = 1.0
        B[: node.size, 3 + j] = col
    return B


def reduced_rigid_modes(dm: DofMap, el: Elimination, X: np.ndarray) -> np.ndarray:
    """``(n_retained, 6)`` the rigid-body modes in the reduced unknowns (AMG's near-null
    space after constraint elimination).

    A rigid motion satisfies every coupling and connector equation, so its values at the
    retained DOFs already are its reduced coordinates: ``T B[retained] = B`` on every DOF a
    support does not hold (couplings, beams' and reference points' rotations included).
    ``Tᵀ B`` is not: at a coupling's reference point it sums the rigid motion over the
    coupled nodes.
    """
    return rigid_body_modes(dm, X)[el.retained]


def analyse(
    model: Model,
    solver: str = "auto",
    timer: Timer | None = None,
    rtol: float = 1e-10,
    unit_loads: sp.spmatrix | None = None,
    recover_stresses: bool = True,
    unit_loads_optional: bool = False,
) -> Solution:
    """Run the linear static analysis of ``model``: its step, its load cases
    (:attr:`Model.load_cases`) and the columns of ``unit_loads``, all on one factorisation.

    Args:
        solver: ``auto``, ``pardiso``, ``amg`` or ``superlu`` (see :mod:`fem.solvers`).
        rtol: relative residual of the iterative (AMG-CG) path.
        unit_loads: ``(n_dofs, k)`` load columns (e.g. 1 N or 1 N·mm on one DOF each) whose
            responses are flexibility columns (:attr:`Solution.unit_responses`; the 6×6 tip
            compliance of :mod:`fem.solve.compliance`).
        unit_loads_optional: drop ``unit_loads`` when the solver is AMG-CG (each column
            would cost a CG solve; direct solvers take them for a few back-substitutions).
        recover_stresses: False skips the stress and connector-force recovery
            (stiffness-only runs: maps, sweeps); ``stresses``, ``connector_forces`` and
            ``connector_motion`` are then empty. Residual and equilibrium are still checked.

    Raises:
        MechanismError: the constrained model can move without strain (names parts/joints).
        SolverError: the residual or equilibrium check of any load case fails.
    """
    timer = timer or null_timer()
    dm = build_dofmap(model)
    n_el = sum(p.cells.shape[0] for p in model.parts)
    with timer.stage("assemble", f"{n_el:,} elements, {dm.n_dofs:,} DOFs"):
        K, fg = assemble(model, dm, timer)
        f = fg + load_vector(model, dm)
        f_cases = {lc.name: load_case_vector(model, dm, lc) for lc in model.load_cases}
    with timer.stage("constraints"):
        el = eliminate(model, dm)
        for note in el.notes:
            timer.say(f"note: {note}")
        Kr = reduce_matrix(K, el)
        Kg = K @ el.g
        fr = el.T.T @ (f - Kg)
    if Kr.shape[0] == 0:
        raise InputError("every DOF is constrained: nothing to solve")

    with timer.stage("factorize", f"{Kr.shape[0]:,} unknowns"):
        D = mechanism.energy_weights(K, dm, model.points)  # the pencil's weights, once
        mechanism.check_structure(model, dm, el, Kr, K=K, D=D)
        P = _pmg_coarse_space(model, dm, el, Kr, solver)
        method = solvers.choose(Kr, solver, None if P is None else P.shape[1])
        # auto: a factor that does not fit after all (the estimate is ±30 %) moves on to the
        # path that needs less memory: double → mixed → AMG-CG, said in the log
        order = ["pardiso", "mixed", "amg"]
        tries = order[order.index(method) :] if solver == "auto" and method in order else [method]
        for i, m in enumerate(tries):
            B = reduced_rigid_modes(dm, el, model.points) if m == "amg" else None
            try:
                fac = solvers.factorize(Kr, m, near_null=B, rtol=rtol, coarse=P)
                break
            except OutOfMemory as exc:
                if i + 1 == len(tries):
                    raise
                timer.warn(f"{exc}; solver auto: trying {tries[i + 1]}")
            except SolverError:
                mechanism.diagnose(model, dm, el, K, Kr)  # raises MechanismError if it finds one
                raise

    def unit_columns(drop: bool) -> sp.csr_matrix:
        # optional unit loads cost a CG solve per column on the iterative paths: dropped
        E = sp.csr_matrix((dm.n_dofs, 0))
        if unit_loads is not None and not drop:
            E = sp.csr_matrix(unit_loads)
        if E.shape[0] != dm.n_dofs:
            raise ValueError(f"unit_loads must have {dm.n_dofs} rows, got {E.shape[0]}")
        return E

    E = unit_columns(unit_loads_optional and fac.method in ITERATIVE)
    with timer.stage("solve", _solve_note(len(f_cases), E.shape[1])):
        ur = _solve_and_probe(model, dm, el, K, Kr, fr, fac, D)
        # p-multigrid that fell back to a direct factor takes the unit loads after all
        E = unit_columns(unit_loads_optional and fac.method in ITERATIVE)
        n_units = E.shape[1]
        # the other right-hand sides in one block on the same factorisation: gravity alone
        # (sag is not stiffness, so results give K from the other loads alone, u − u_gravity),
        # the load cases (each with the supports' prescribed values) and the unit loads
        # (flexibility columns: no prescribed values)
        cols = []
        sag = model.gravity is not None and (model.loads or np.any(el.g))
        if sag:
            cols.append((el.T.T @ fg)[:, None])
        col_of = {}
        for name, fc in f_cases.items():
            col_of[name] = sum(c.shape[1] for c in cols)
            cols.append((el.T.T @ (fc - Kg))[:, None])
        if n_units:
            cols.append((el.T.T @ E).toarray())
        Z = fac.solve(np.hstack(cols)) if cols else np.zeros((Kr.shape[0], 0))
        Z = Z.reshape(Kr.shape[0], -1)
        u_gravity = el.T @ Z[:, 0] if sag else None
    if "fallback" in fac.info:
        timer.warn(fac.info["fallback"])
    # an iterative solve is only as good as its tolerance; a direct one must be ~exact
    tol = max(1e-6, 10 * rtol) if fac.method in ITERATIVE else 1e-6
    acc = None if model.gravity is None else model.gravity.acceleration
    with timer.stage("recover"):
        u = el.expand(ur)
        main = _recover(model, dm, el, K, Kr, f, fr, ur, u, tol, acc, recover_stresses)
        cases = {}
        for lc in model.load_cases:
            z = Z[:, col_of[lc.name]]
            fc = f_cases[lc.name]
            uc = el.expand(z)
            lacc = None if lc.gravity is None else lc.gravity.acceleration
            try:
                rec = _recover(
                    model,
                    dm,
                    el,
                    K,
                    Kr,
                    fc,
                    el.T.T @ (fc - Kg),
                    z,
                    uc,
                    tol,
                    lacc,
                    recover_stresses,
                )
            except SolverError as exc:
                raise SolverError(f"load case {lc.name!r}: {exc}") from None
            reac, Uc, st, cf_, cm_, ch = rec
            cases[lc.name] = LoadCaseSolution(
                lc.name, uc, fc, reac, Uc[:, :3].copy(), Uc[:, 3:].copy(), st, cf_, cm_, ch
            )
        unit_u, unit_checks = None, None
        if n_units:
            Zu = Z[:, Z.shape[1] - n_units :]
            unit_u = el.T @ Zu
            unit_checks = _unit_checks(model, dm, el, K, Kr, E, Zu, unit_u, tol)
    reactions, U, stresses, cf, cm, checks = main
    info = {"method": fac.method, **{k: v for k, v in fac.info.items() if k != "rtol"}}
    info["check_tolerance"] = tol  # the residual the self-check demanded
    return Solution(
        model,
        dm,
        el,
        u,
        f,
        reactions,
        U[:, :3].copy(),
        U[:, 3:].copy(),
        stresses,
        cf,
        cm,
        checks,
        info,
        dict(timer.timings),
        u_gravity,
        cases,
        E if n_units else None,
        unit_u,
        unit_checks,
    )


def _solve_note(n_cases: int, n_units: int) -> str:
    parts = [f"{n_cases} more load case(s)"] if n_cases else []
    parts += [f"{n_units} unit loads"] if n_units else []
    return ", ".join(parts)


def _recover(model, dm, el, K, Kr, f, fr, ur, u, tol, acc, recover_stresses):
    """Reactions, nodal fields, stresses, connector results and the self-check of one load
    vector ``f`` with its solution ``u``; raises SolverError when the check fails."""
    r = K @ u - f
    reactions = el.reactions(r)
    checks = _checks(model, dm, Kr, fr, ur, f, reactions, K, u, tol)
    node, comp = dm.node_of_dof()
    U = np.full((dm.n_nodes, 6), np.nan)
    U[node, comp] = u[: node.size]
    stresses = {}
    if recover_stresses:
        for part in model.parts:
            nc = elements.n_comp(part)
            ue = U[part.cells][..., :nc]
            stresses[part.name] = elements.stress(part, model.points[part.cells], ue, acc)
    # connector forces are results, not checks: a stiffness-only run skips them too
    cf, cm = _connector_results(model, el, r, U) if recover_stresses else ({}, {})
    return reactions, U, stresses, cf, cm, checks


def _unit_checks(model, dm, el, K, Kr, E, Zu, unit_u, tol) -> dict:
    """Residual and equilibrium of the unit-load columns, all columns at once.

    Not raised: the unit loads are derived results (the tip stiffness), so a column that
    misses the tolerance is reported with the result (``passed`` false; results.json warns,
    a stiffness map marks the pose failed) instead of discarding the step's checked solution.
    A pure unit moment is the hardest column: its applied resultant is 1/L of a unit force's
    in the scaled equilibrium measure, so its reactions' rounding weighs L times more."""
    Fr = (el.T.T @ E).toarray()
    res = np.linalg.norm(Kr @ Zu - Fr, axis=0) / np.maximum(np.linalg.norm(Fr, axis=0), 1e-300)
    Ef = E.toarray()
    reactions = el.reactions(K @ unit_u - Ef)
    eq = np.array(  # few columns (six); each resultant is vectorised
        [_equilibrium_error(dm, model.points, Ef[:, j], reactions[:, j]) for j in range(E.shape[1])]
    )
    return {
        "residual": res.tolist(),
        "equilibrium_error": eq.tolist(),
        "tolerance": tol,
        "passed": bool(np.all(res < tol) and np.all(eq < tol)),
    }


#: Solvers whose every right-hand side costs a CG solve (the mechanism probes are solved
#: loosely, optional unit loads are dropped, the self-check allows 10·rtol).
ITERATIVE = ("amg", "pmg")


def _pmg_coarse_space(model: Model, dm: DofMap, el: Elimination, Kr, solver: str):
    """The p-multigrid prolongation when ``solver`` may use it (``auto`` on a large model,
    ``pmg``, or ``amg``, which coarsens to it before aggregating) and the model has TET10
    parts; else None."""
    if solver not in ("auto", "pmg", "amg") or not any(p.kind == "tet10" for p in model.parts):
        return None
    if solver == "auto" and Kr.shape[0] < solvers.PMG_MIN_UNKNOWNS:
        return None
    return pmg.prolongation(model.parts, dm, el)


def _solve_and_probe(model, dm, el, K, Kr, fr, fac, D) -> np.ndarray:
    """Solve the load case and probe for a mechanism with the same factorisation.

    Energy is measured against the physical displacement ``u = T z``, not against the
    reduced unknowns: with ``D = diag K`` (:func:`mechanism.energy_weights`) the probe
    estimates the smallest eigenvalue of the pencil ``(Kr, M)``, ``M = Tᵀ D T`` (never
    formed), which is dimensionless and independent of the parametrisation — a reference
    point far from its surface does not shrink it.  Two random probes get one step of
    inverse iteration, ``Z = Kr⁻¹ M R``, and the generalized Rayleigh–Ritz value on them
    (an upper bound of λ_min) is compared with ``MECHANISM_RATIO``.  Direct solvers take
    the probes in the same call as the load case (nearly free); AMG-CG solves them to a
    loose 1e-3, and a probe that does not converge is itself a sign; p-multigrid takes
    its inverse-iteration step in the coarse space, on the coarse factorisation
    (:meth:`fem.solve.pmg.TwoLevel.coarse_inverse_step`: no CG solve).
    """
    R = np.random.default_rng(0).standard_normal((Kr.shape[0], 2))
    probes = el.T.T @ (D[:, None] * (el.T @ R))
    if fac.method in ITERATIVE:
        try:
            ur = fac.solve(fr)
        except SolverError:
            mechanism.diagnose(model, dm, el, K, Kr, D)
            raise
        try:
            if fac.method == "pmg":  # (still pmg: it may have fallen back to direct)
                Z = fac.coarse_inverse_step(lambda Y: el.T.T @ (D[:, None] * (el.T @ Y)))
            else:
                Z = fac.solve(probes, rtol=1e-3, maxiter=300)
        except SolverError:
            mechanism.diagnose(model, dm, el, K, Kr, D)
            return ur  # slow probe convergence, but no mechanism found
    else:
        try:
            block = fac.solve(np.column_stack([fr, probes]))
        except SolverError:  # the mixed path's fallback met a zero pivot: a mechanism?
            mechanism.diagnose(model, dm, el, K, Kr, D)
            raise
        ur, Z = block[:, 0], block[:, 1:]
    finite = bool(np.isfinite(ur).all() and np.isfinite(Z).all())
    if not finite or _lambda_min(K, el.T, D, Z) < mechanism.MECHANISM_RATIO:
        mechanism.diagnose(model, dm, el, K, Kr, D)
        if not finite:
            raise SolverError("the solver returned non-finite values and no mechanism was found")
    return ur


def _lambda_min(K: sp.csr_matrix, T: sp.csr_matrix, D: np.ndarray, Z: np.ndarray) -> float:
    """Smallest generalized Rayleigh–Ritz value of ``(TᵀKT, TᵀDT)`` on the span of ``Z`` (n, k)."""
    w = mechanism.ritz(K, T, D, Z)[0]
    return float(w[0]) if w.size else 0.0  # no direction left: let diagnose decide


def _equilibrium_error(dm: DofMap, X: np.ndarray, f: np.ndarray, reactions: np.ndarray) -> float:
    """DESIGN.md: |Σ R + Σ F| / |Σ F|, forces and moments / model size.  When the applied
    loads cancel or vanish (a model driven by prescribed displacements) that reference is
    ~0; the gross nodal loads and reactions are used instead, so the check still measures
    relative imbalance."""
    L = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0))) or 1.0
    scale = np.array([1, 1, 1, 1 / L, 1 / L, 1 / L])
    applied = resultant(dm, X, f) * scale
    total = applied + resultant(dm, X, reactions) * scale
    gross = float(np.abs(f).sum() + np.abs(reactions).sum())
    denom = float(np.linalg.norm(applied))
    if denom < 1e-6 * gross:
        denom = gross
    return float(np.linalg.norm(total) / max(denom, 1e-300))


def _checks(model, dm, Kr, fr, ur, f, reactions, K, u, tol: float) -> dict:
    res = np.linalg.norm(Kr @ ur - fr) / max(np.linalg.norm(fr), 1e-300)
    X = model.points
    eq = _equilibrium_error(dm, X, f, reactions)
    energy = 0.5 * float(u @ (K @ u))
    checks = {
        "residual": float(res),
        "equilibrium_error": eq,
        "strain_energy_mJ": energy,
        "reaction_sum": resultant(dm, X, reactions).tolist(),
        "applied_sum": resultant(dm, X, f).tolist(),
    }
    if not (res < tol and eq < tol):
        raise SolverError(
            f"self-check failed: relative residual {res:.2e}, equilibrium error {eq:.2e} "
            f"(both should be < {tol:.0e}); the model is probably ill-conditioned — check for "
            "near-mechanisms (very soft connector springs) or try solver: pardiso"
        )
    return checks


def _connector_results(model: Model, el: Elimination, r: np.ndarray, U: np.ndarray):
    """Connector force on end b (locked components from the multipliers, springs −kΔ) and
    relative motion, both in the connector frame."""
    forces: dict[str, list[float]] = {}
    motion: dict[str, list[float]] = {}
    X = model.points
    locked = el.connector_forces(r)
    for c in model.connectors:  # one pass per connector (few), vectorised inside
        R = conn.connector_frame(c.axis, c.axis_b)
        D = conn.relative_motion_matrix(X[c.a], X[c.b], R)
        rel = D @ np.concatenate([U[c.a], U[c.b]])
        motion[c.name] = rel.tolist()
        F = np.array(locked.get(c.name, np.zeros(6)), dtype=float)
        for comp, k in c.stiffness.items():
            i = conn.LOCAL_COMPONENTS.index(comp)
            F[i] += -k * rel[i]  # the spring pulls b back towards a
        forces[c.name] = F.tolist()
    return forces, motion
