"""Mechanism diagnosis: name the part, joint and free motion instead of a singular solve.

Energy is measured against the *physical* displacement, not against the reduced unknowns.
With ``u = T z`` (:mod:`fem.constraints.elimination`) and ``D = diag K`` of the unreduced
stiffness (:func:`energy_weights`), a motion ``z`` is "without strain" when its Rayleigh
quotient in the pencil ``(Kr, M)``, ``M = Tᵀ D T``,

    ρ(z) = uᵀ K u / uᵀ D u,   u = T z,

is below ``MECHANISM_RATIO``.  ρ is dimensionless and independent of the parametrisation:
a reference point (RP) far from its surface has a rotational diagonal ∝ lever arm², which
made the old ratio ``λ_min(Kr) / max diag Kr`` fall like 1/L² (a fully fixed link read as
a mechanism one model size away) — and Jacobi scaling does not help, the scaled
(u_RP, θ) block tends to a singular one.  ρ is evaluated as ``(TZ)ᵀ K (TZ)``, which has no
cancellation between lever-arm terms; the formed ``Kr`` rounds ∝ (L/h)².

Three layers, cheapest first:

1. :func:`check_structure` — from ``T`` alone: a reduced unknown with no stiffness
   (``Kr_jj`` against its own weight ``Σ_i T_ij² D_i``), and combinations of RP unknowns
   that move no DOF with stiffness (:func:`free_reference_motions`: an RP coupled to one
   node or to a line of nodes swings about it).
2. After the solve, :func:`fem.solve.analysis.analyse` probes with one step of inverse
   iteration for the pencil on two random vectors (same factorisation as the load case)
   and takes the smallest generalized Rayleigh–Ritz value (:func:`ritz`), an upper bound
   of λ_min; below ``MECHANISM_RATIO`` it goes to 3.
3. :func:`diagnose` — near-zero-energy modes (shift-invert block iteration on the same
   pencil, plus the whole model's rigid motions) with ρ below ``MECHANISM_RATIO`` are
   expanded to the full model and described: for each part the rigid motion fitted to
   its nodes (translation along / rotation about which axis), for each connector the
   relative motion it allows.

``MECHANISM_RATIO = 1e-11``, measured over the test suite (tests/test_mechanism.py,
test_solvers.py, test_connectors.py, test_case_models.py and the rest): well-posed models
give probe values 1.2e-7 (shell plate clamped in a block) to 1, true mechanisms
< 1e-16 (probe) and < 7e-16 (diagnose).  ρ ≈ (radius of gyration / length)² (h / length)²
for the lowest bending mode of a slender part (estimate; 2e-6 against 1.3e-6 measured on
the link), so 1e-11 still leaves slender, finely meshed parts (1:100, h = 1e-3 length →
1e-10) above the line; the old ratio to the largest diagonal — a lower bound of ρ when
``T`` only drops supported DOFs — sat above 1e-10 on the robot models.
tests/test_mechanism_offsets.py: a fixed link gives 1.34e-6 at every RP offset from 0 to
1e4 model sizes (exact λ_min 1.31e-6); its unsupported versions < 1e-16.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from fem.constraints import connectors as conn
from fem.constraints.elimination import Elimination
from fem.dofs import COMPONENTS, DofMap
from fem.errors import MechanismError, SolverError
from fem.model import Model
from fem.solve import solvers

MECHANISM_RATIO = 1e-11  # λ_min of the pencil (Kr, Tᵀ D T); see the module docstring
WEIGHT_FLOOR = 1e-10  # weight of zero-stiffness DOFs, relative to the mean solid diagonal


def _node_label(model: Model, node: int) -> str:
    for name, idx in model.reference_points.items():
        if idx == node:
            return f"reference point {name!r}"
    for p in model.parts:
        if (p.cells == node).any():
            return f"part {p.name!r} (node {node})"
    return f"node {node} (in no part)"


def energy_weights(K: sp.spmatrix, dm: DofMap, X: np.ndarray) -> np.ndarray:
    """Metric ``D`` ``(n_dofs,)``: the diagonal of the full (unreduced) stiffness ``K``.

    DOFs with no stiffness of their own (reference points, which act only through
    ``T``) get the floor ``WEIGHT_FLOOR · D̄`` (translations) and ``WEIGHT_FLOOR · D̄ ℓ²``
    (rotations), ``D̄`` the mean positive translational diagonal and ``ℓ`` the model size,
    so that ``Tᵀ D T`` is positive definite.  The floor is small enough not to compete
    with the physical weights: an RP at lever arm L swinging the face it carries adds
    ``1e-10 D̄ L²`` against ``~n_face D̄ h²`` (100 against 2500 at L = 1e6 mm, h = 5 mm).
    Motions of RPs alone, which only the floor would weigh, are found kinematically
    (:func:`free_reference_motions`).
    """
    D = np.asarray(K.diagonal(), dtype=float).copy()
    _, comp = dm.node_of_dof()
    rot = np.zeros(D.size, bool)
    rot[: comp.size] = comp >= 3
    pos = D > 0
    ref = D[pos & ~rot]
    dbar = float(ref.mean()) if ref.size else float(D[pos].mean()) if pos.any() else 1.0
    size = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0))) if X.size else 1.0
    size = size or 1.0
    floor = np.where(rot, WEIGHT_FLOOR * dbar * size**2, WEIGHT_FLOOR * dbar)
    return np.where(pos, D, floor)


def _rigid_motions(dm: DofMap, X: np.ndarray) -> np.ndarray:
    """``(n_dofs, 6)`` translations and small rotations of the whole model about its centroid."""
    node, comp = dm.node_of_dof()
    d = X[node] - X.mean(axis=0)
    B = np.zeros((dm.n_dofs, 6))
    tr = comp < 3
    B[np.nonzero(tr)[0], comp[tr]] = 1.0
    rot = np.nonzero(~tr)[0]
    B[rot, comp[rot]] = 1.0  # θ_j = 1 in rotation column 3 + j
    E = np.eye(3)
    for j in range(3):  # rotation about axis j: u = e_j × d on translations
        B[np.nonzero(tr)[0], 3 + j] = np.cross(E[j], d[tr])[np.arange(tr.sum()), comp[tr]]
    return B


def _whiten(T: sp.spmatrix, D: np.ndarray, Z: np.ndarray, rcond: float) -> np.ndarray:
    """``(k, r)`` coefficients ``C`` with ``Z C`` orthonormal in ``Tᵀ D T`` (SVD of ``√D ⊙ T Z``).

    Directions below ``rcond`` of the largest singular value are dropped: two probes that
    converged to the same null vector leave a rank-1 span, not a singular Gram matrix.
    """
    _, s, Vt = np.linalg.svd(np.sqrt(D)[:, None] * (T @ Z), full_matrices=False)
    keep = s > rcond * s[0] if s.size and s[0] > 0 else np.zeros(s.size, bool)
    return Vt[keep].T / s[keep]


def ritz(
    K: sp.spmatrix, T: sp.spmatrix, D: np.ndarray, Z: np.ndarray, rcond: float = 1e-8
) -> tuple[np.ndarray, np.ndarray]:
    """Generalized Rayleigh–Ritz of the pencil ``(Tᵀ K T, Tᵀ D T)`` on the span of ``Z``.

    Energies are evaluated on the physical displacements ``U = T Z`` (``Uᵀ K U`` over
    ``Uᵀ D U``), never on the parametrisation: the result does not depend on how the
    reduced unknowns are chosen (a reference point's lever arm cancels), and ``K U`` has no
    cancellation between the huge lever-arm terms of ``Tᵀ K T``.  Equivalent to
    ``eigh(ZᵀKrZ, (TZ)ᵀD(TZ))``, but robust when the Gram matrix is (nearly) singular.

    Returns:
        ``(w, C)``: Ritz values ascending (dimensionless) and ``(k, r)`` coefficients, the
        Ritz vectors being ``Z @ C``.
    """
    C = _whiten(T, D, Z, rcond)
    W = T @ (Z @ C)
    H = W.T @ (K @ W)
    w, V = np.linalg.eigh(0.5 * (H + H.T))
    return w, C @ V


def check_structure(
    model: Model,
    dm: DofMap,
    el: Elimination,
    Kr: sp.csr_matrix,
    K: sp.spmatrix | None = None,
    D: np.ndarray | None = None,
) -> None:
    """Raise :class:`MechanismError` for motions that strain nothing, found from ``T`` alone.

    1. A reduced unknown ``j`` with ``Kr_jj ≤ 1e-14 Σ_i T_ij² D_i`` (its own weight in the
       pencil, not the largest diagonal: a far reference point's rotational diagonal grows
       with the lever arm², which must not make an ordinary node look unstiffened).
    2. With ``K``: combinations of stiffness-free unknowns (reference-point DOFs) that move
       no DOF with stiffness — :func:`free_reference_motions`, e.g. a reference point
       coupled to a single node or a line of nodes spinning about it.  Their energy is
       zero whatever the lever arm, but the probe's Rayleigh quotient would only see the
       rounding of ``Kr`` (∝ lever arm²) over the weight floor, so they are caught here,
       kinematically.

    Without ``K`` (and ``D``) the largest diagonal of ``Kr`` is the reference of 1, as before.
    """
    d = Kr.diagonal()
    if D is None and K is not None:
        D = energy_weights(K, dm, model.points)
    if D is None:
        ref = np.full(d.shape, np.abs(d).max(initial=0.0))
    else:
        T = el.T
        ref = T.multiply(T).T @ D
    zero = np.nonzero(d <= 1e-14 * ref)[0]
    if zero.size:
        node, comp = dm.node_of_dof()
        full = el.retained[zero]
        full = full[full < node.size]
        items = []
        for f in full[:6]:
            items.append(
                f"{_node_label(model, int(node[f]))} is free in {COMPONENTS[int(comp[f])]}"
            )
        raise MechanismError(
            f"{zero.size} unknown(s) have no stiffness: " + "; ".join(items),
            fix="attach the reference point (coupling/connector), support it, or give the joint "
            "a stiffness in that component",
        )
    if K is None:
        return
    Z = free_reference_motions(el, np.asarray(K.diagonal()) > 0, D)
    if Z.shape[1]:
        _raise_modes(model, dm, el, Z)


def free_reference_motions(el: Elimination, stiff: np.ndarray, D: np.ndarray) -> np.ndarray:
    """``(n_retained, q)`` motions of stiffness-free unknowns that move no stiff DOF.

    A reduced unknown whose own DOF has no stiffness (``stiff`` false: reference points)
    acts only through ``T``.  Every retained DOF with stiffness maps to itself, so a motion
    without strain energy that moves nothing stiff lives on those unknowns alone: the null
    space of ``B = √D ⊙ T[stiff rows, free columns]``.  ``B``'s columns are normalised, so
    the test is scale-free: a coupled surface far from its reference point has a smallest
    singular value ~ (surface size / lever arm), a true null motion ~ 1e-16.  Columns are
    grouped by the rows they share (one group per reference point or chain of them) and
    each group's ``R`` factor is built by chunked QR, so memory stays ``chunk × group``.
    """
    n = el.T.shape[1]
    free = np.nonzero(~stiff[el.retained])[0]
    if free.size == 0:
        return np.zeros((n, 0))
    w = np.sqrt(np.where(stiff, D, 0.0))
    B = (sp.diags(w) @ sp.csc_matrix(el.T)[:, free]).tocsc()
    B.eliminate_zeros()
    norm = np.sqrt(np.asarray(B.multiply(B).sum(axis=0)).ravel())
    ok = norm > 0  # zero columns are single free unknowns (reported by check_structure)
    free, B, norm = free[ok], B[:, ok], norm[ok]
    if free.size == 0:
        return np.zeros((n, 0))
    B = (B @ sp.diags(1.0 / norm)).tocsc()
    pattern = (abs(B).T @ abs(B)).tocsr()
    n_groups, label = connected_components(pattern, directed=False)
    out = _small_group_null_motions(B, label, n_groups, free, norm, n)
    for g in np.unique(label[~_in_small_groups(B, label, n_groups)]):  # big groups: few
        cols = np.nonzero(label == g)[0]
        Bg = B[:, cols].tocsr()
        Bg = Bg[np.diff(Bg.indptr) > 0]
        m = cols.size
        chunk = max(m, 4_000_000 // m)
        R = np.zeros((0, m))
        for s in range(0, Bg.shape[0], chunk):
            R = np.linalg.qr(np.vstack([R, Bg[s : s + chunk].toarray()]), mode="r")
        _, sv, Vt = np.linalg.svd(R)  # Vt is (m, m); fewer rows than columns → zeros
        sv = np.concatenate([sv, np.zeros(m - sv.size)])
        null = Vt[sv <= 1e-9 * sv[0]]  # unit columns: sv[0] ≥ 1
        for v in null:
            z = np.zeros(n)
            z[free[cols]] = v / norm[cols]
            out.append(z)
    return np.column_stack(out) if out else np.zeros((n, 0))


SMALL_GROUP_ROWS = 2_000  # groups with at most this many rows are QR'd together, batched


def _group_sizes(B: sp.csc_matrix, label: np.ndarray, n_groups: int):
    """Per entry of ``B``: its group and row; per group: its columns and distinct rows."""
    col = np.repeat(np.arange(B.shape[1]), np.diff(B.indptr))
    gid = label[col]
    key = gid.astype(np.int64) * B.shape[0] + B.indices
    ukey, inv = np.unique(key, return_inverse=True)
    rows_per_group = np.bincount(ukey // B.shape[0], minlength=n_groups)
    cols_per_group = np.bincount(label, minlength=n_groups)
    return col, gid, ukey, inv, rows_per_group, cols_per_group


def _in_small_groups(B: sp.csc_matrix, label: np.ndarray, n_groups: int) -> np.ndarray:
    """``(n_cols,)`` True for the columns of groups the batched path handles."""
    rows = _group_sizes(B, label, n_groups)[4]
    return (rows <= SMALL_GROUP_ROWS)[label]


def _small_group_null_motions(
    B: sp.csc_matrix, label: np.ndarray, n_groups: int, free, norm, n: int
) -> list[np.ndarray]:
    """Null motions of the groups with at most ``SMALL_GROUP_ROWS`` rows, the groups of
    one column count QR'd and SVD'd as one stack (a robot has dozens of reference points:
    one LAPACK call per group would cost more than its solve).  Same test as the loop in
    :func:`free_reference_motions`: singular values ≤ 1e-9 of the largest."""
    col, gid, ukey, inv, rows_g, cols_g = _group_sizes(B, label, n_groups)
    small = rows_g <= SMALL_GROUP_ROWS
    # local row: rank among the group's distinct rows; local column: rank among its columns
    first_row = np.searchsorted(ukey // B.shape[0], np.arange(n_groups))
    lrow = inv - first_row[gid]
    order = np.argsort(label, kind="stable")
    col_rank = np.empty(label.size, np.int64)
    col_rank[order] = np.arange(label.size) - np.searchsorted(label[order], label[order])
    lcol = col_rank[col]
    out = []
    for m in np.unique(cols_g[small]):  # one stack per column count (a few)
        groups = np.nonzero(small & (cols_g == m))[0]
        slot = np.full(n_groups, -1)
        slot[groups] = np.arange(groups.size)
        sel = slot[gid] >= 0
        A = np.zeros((groups.size, max(int(rows_g[groups].max()), 1), m))
        A[slot[gid[sel]], lrow[sel], lcol[sel]] = B.data[sel]
        R = np.linalg.qr(A, mode="r")
        _, sv, Vt = np.linalg.svd(R)  # (k, m, m); fewer rows than columns → zeros
        sv = np.concatenate([sv, np.zeros((groups.size, m - sv.shape[1]))], axis=1)
        for b, i in zip(*np.nonzero(sv <= 1e-9 * sv[:, :1]), strict=True):
            cols = order[np.searchsorted(label[order], groups[b]) + np.arange(m)]
            z = np.zeros(n)
            z[free[cols]] = Vt[b, i] / norm[cols]
            out.append(z)
    return out


def _raise_modes(model: Model, dm: DofMap, el: Elimination, modes: np.ndarray) -> None:
    descriptions = [describe_mode(model, dm, el, modes[:, i]) for i in range(modes.shape[1])]
    raise MechanismError(
        f"the model is a mechanism: {modes.shape[1]} free motion(s) without strain energy:\n  - "
        + "\n  - ".join(descriptions),
        fix="support the part, lock the joint (connector type lock / kinematic coupling), give "
        "the free connector component a stiffness, or couple the reference point to a surface "
        "(not a point or a line)",
    )


def near_null_modes(
    Kr: sp.csr_matrix,
    k: int = 6,
    iters: int = 8,
    metric: tuple[sp.spmatrix, sp.spmatrix, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Smallest eigenpairs of ``Kr`` by shift-invert block iteration.

    Without ``metric``: the standard problem, shift 1e-9 · mean diag.  With
    ``metric = (K, T, D)``: the pencil ``(Kr, M)``, ``M = Tᵀ D T`` (formed here: this is the
    failure path), shift ``1e-9 M`` and iteration ``Z ← (Kr + σ M)⁻¹ M Z``, Ritz values
    from :func:`ritz` (dimensionless, compare with ``MECHANISM_RATIO``).  The shift is
    then the same for every mode whatever the parametrisation; a multiple of ``I`` or of
    ``diag Kr`` is not, and a far reference point (diagonal ∝ lever arm²) swamps it.
    """
    n = Kr.shape[0]
    k = min(k, n)
    if metric is None:
        sigma = 1e-9 * float(Kr.diagonal().mean())
        Ks = (Kr + sigma * sp.identity(n, format="csr")).tocsr()
    else:
        K, T, D = metric
        T = sp.csr_matrix(T)
        M = (T.T @ sp.diags(D) @ T).tocsr()
        Ks = (Kr + 1e-9 * M).tocsr()
    try:
        fac = solvers.factorize(Ks, "superlu" if n < 50_000 else "auto")
    except SolverError:
        fac = solvers.factorize(Ks, "superlu")
    rng = np.random.default_rng(1)
    Z = rng.standard_normal((n, k))
    if metric is not None:
        for _ in range(iters):
            Z = fac.solve(M @ Z)
            Z = Z @ _whiten(T, D, Z, 1e-10)
        w, C = ritz(K, T, D, Z)
        return w, Z @ C
    for _ in range(iters):
        Z, _ = np.linalg.qr(fac.solve(Z))
    H = Z.T @ (Kr @ Z)
    w, V = np.linalg.eigh(0.5 * (H + H.T))
    return w, Z @ V


def diagnose(
    model: Model, dm: DofMap, el: Elimination, K, Kr: sp.csr_matrix, D: np.ndarray | None = None
) -> None:
    """Raise :class:`MechanismError` describing every near-zero-energy mode found.

    A mode is "zero" when its generalized Rayleigh quotient (energy over the ``D``-weighted
    squared physical displacement, :func:`ritz`) is below ``MECHANISM_RATIO`` — the same
    test as the probe in :func:`fem.solve.analysis.analyse`, so both agree.
    """
    if D is None:
        D = energy_weights(K, dm, model.points)
    Z = free_reference_motions(el, np.asarray(K.diagonal()) > 0, D)
    if Z.shape[1]:
        _raise_modes(model, dm, el, Z)
    _, modes = near_null_modes(Kr, metric=(K, el.T, D))
    # The iteration runs on the formed Kr, whose rounding (∝ lever arm²) limits how well it
    # converges for a reference point thousands of model sizes away; Rayleigh–Ritz on the
    # physical energy over its span plus the six rigid motions of the whole model (exact,
    # consistent with every coupling and connector) restores them.  Ritz values bound the
    # eigenvalues from above, so this can only find fewer zero modes than there are.
    basis = np.column_stack([modes, _rigid_motions(dm, model.points)[el.retained]])
    w, C = ritz(K, el.T, D, basis)
    modes = basis @ C
    zero = np.nonzero(w < MECHANISM_RATIO)[0]
    if zero.size:
        _raise_modes(model, dm, el, modes[:, zero])


def _axis_name(v: np.ndarray) -> str:
    v = v / np.linalg.norm(v)
    i = int(np.argmax(np.abs(v)))
    if abs(v[i]) > 0.999:
        return ("+" if v[i] > 0 else "-") + "XYZ"[i]
    return "[" + ", ".join(f"{c:.2f}" for c in v) + "]"


def describe_mode(model: Model, dm: DofMap, el: Elimination, z: np.ndarray) -> str:
    """One line: which parts move rigidly (and how) and which joints open, for mode ``z``."""
    u = el.T @ z
    node, comp = dm.node_of_dof()
    U = np.zeros((dm.n_nodes, 6))
    U[node, comp] = u[: node.size]
    X = model.points
    has_rot = dm.ndof == 6
    U[~has_rot, 3:] = 0.0
    in_part = np.zeros(dm.n_nodes, bool)
    for p in model.parts:
        in_part[p.cells.ravel()] = True
    Xp = X[in_part] if in_part.any() else X
    L = float(np.linalg.norm(Xp.max(axis=0) - Xp.min(axis=0))) or 1.0
    L_all = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0))) or 1.0
    # translations and rotations × model size, so a part spinning about its own axis
    # (beam nodes on the axis barely translate) still counts as moving
    amp_all = max(np.abs(U[:, :3]).max(), L * np.abs(U[:, 3:]).max()) or 1.0
    # parts are compared with the largest part motion: a reference point far from the parts
    # it carries moves (lever arm / model size) times more than they do; below 1e-8 of the
    # whole mode nothing physical moves (a reference point swinging on its own)
    amp = max(np.abs(U[in_part, :3]).max(initial=0.0), L * np.abs(U[in_part, 3:]).max(initial=0.0))
    if amp < 1e-8 * amp_all:
        amp = amp_all
    moving = []
    for p in model.parts:
        nodes = np.unique(p.cells)
        un = U[nodes, :3]
        rn = U[nodes, 3:]
        if max(np.abs(un).max(), L * np.abs(rn).max()) < 1e-3 * amp:
            continue
        c = X[nodes].mean(axis=0)
        d = X[nodes] - c
        size = np.linalg.norm(d, axis=1).max() or 1.0
        # u ≈ t + θ × d on every node, and size·θ_node ≈ size·θ on 6-DOF nodes → (t, θ)
        G = np.zeros((nodes.size, 6, 6))
        G[:, :3, :3] = np.eye(3)
        G[:, 0, 4], G[:, 0, 5] = d[:, 2], -d[:, 1]
        G[:, 1, 3], G[:, 1, 5] = -d[:, 2], d[:, 0]
        G[:, 2, 3], G[:, 2, 4] = d[:, 1], -d[:, 0]
        rot = has_rot[nodes]
        G[rot, 3:, 3:] = size * np.eye(3)
        rhs = np.concatenate([un, size * rn], axis=1)
        sol = np.linalg.lstsq(G.reshape(-1, 6), rhs.ravel(), rcond=None)[0]
        t, th = sol[:3], sol[3:]
        if np.linalg.norm(th) * size > 0.2 * np.linalg.norm(t):
            # rotation: find the axis point closest to the centroid, p = c + (θ × t)/|θ|²
            piv = c + np.cross(th, t) / (th @ th)
            moving.append(
                f"part {p.name!r} rotates about axis {_axis_name(th)} through "
                f"({piv[0]:.1f}, {piv[1]:.1f}, {piv[2]:.1f}) mm"
            )
        else:
            moving.append(f"part {p.name!r} translates along {_axis_name(t)}")
    for name, i in model.reference_points.items():
        if all(not (p.cells == i).any() for p in model.parts):
            r = U[i]
            if np.abs(r).max() > 1e-3 * max(amp, np.abs(U[:, 3:]).max()):
                comps = [COMPONENTS[j] for j in range(6) if abs(r[j]) > 1e-3 * np.abs(r).max()]
                text = f"reference point {name!r} moves in {'/'.join(comps)}"
                t, th = r[:3], r[3:]
                if not moving and np.linalg.norm(th) * L_all > 0.2 * np.linalg.norm(t):
                    # no part moves: say about which line the reference point swings
                    piv = X[i] + np.cross(th, t) / (th @ th)
                    text += (
                        f", rotating about axis {_axis_name(th)} through "
                        f"({piv[0]:.1f}, {piv[1]:.1f}, {piv[2]:.1f}) mm"
                    )
                moving.append(text)
    joints = []
    for c in model.connectors:
        R = conn.connector_frame(c.axis, c.axis_b)
        D = conn.relative_motion_matrix(X[c.a], X[c.b], R)
        rel = D @ np.concatenate([U[c.a], U[c.b]])
        scale = np.abs(U).max() or 1.0
        big = [conn.LOCAL_COMPONENTS[j] for j in range(6) if abs(rel[j]) > 1e-3 * scale]
        if big:
            joints.append(f"{c.type} {c.name!r} opens in {'/'.join(big)} (connector frame)")
    text = "; ".join(moving) if moving else "no part moves rigidly"
    if joints:
        text += "; through " + ", ".join(joints)
    return text
