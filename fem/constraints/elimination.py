"""Constraints by elimination: supports, couplings and connectors → ``u = T ū + g``.

Every constraint contributes *rows* ``u[s] = Σ_m A[s, m] u[m] + g0[s]`` that claim
one DOF ``s`` each (master–slave, as Abaqus eliminates ``*EQUATION`` /
coupling DOFs).  A DOF claimed twice is a :class:`ConstraintConflict` naming both
claims.  Chains (a node coupled to a reference point that is itself fixed or
joined by a connector) are resolved by substitution ``T = P + A T``, which
terminates because the dependency graph is acyclic; a cycle is an error.

Connectors whose end DOFs are already claimed (e.g. a hinge between two
distributing-coupling reference points, the paper's passive joints) are written
as general equations in the retained DOFs and eliminated by column-pivoted QR:
the pivots become new slaves.

The solver sees ``Tᵀ K T ū = Tᵀ (f − K g)`` (symmetric positive definite when the
model is not a mechanism).  Constraint forces are recovered from the full
residual ``r = K u − f``: with the rows written as ``C u = g``, ``C = E_S − A``,
equilibrium ``K u + Cᵀ λ = f`` gives ``λ_S = −r_S + A_SSᵀ λ_S``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.constraints import connectors as conn
from fem.dofs import COMPONENTS, DofMap
from fem.errors import ConstraintConflict, InputError
from fem.model import Model


@dataclass(frozen=True)
class Rows:
    """Constraint rows of one named constraint.

    Attributes:
        slave: ``(m,)`` claimed DOFs.
        g: ``(m,)`` constant part.
        row / master / coef: ``(k,)`` COO entries of A (row indexes ``slave``).
        name: constraint name for messages.
    """

    name: str
    slave: np.ndarray
    g: np.ndarray
    row: np.ndarray
    master: np.ndarray
    coef: np.ndarray


@dataclass(frozen=True)
class Elimination:
    """Result of constraint elimination.

    Attributes:
        T: ``(n_dofs, n_retained)`` CSR map.
        g: ``(n_dofs,)`` constant part (prescribed displacements).
        retained: ``(n_retained,)`` full DOF index of each reduced DOF.
        slaves: ``(n_slaves,)`` eliminated DOFs, ``A`` ``(n_dofs, n_dofs)`` their raw rows
            (connector rows are written in the DOFs retained when they were eliminated).
        owner: ``(n_slaves,)`` index into ``names`` of the constraint claiming each slave.
        A0 / T0 / retained0: rows, map and retained DOFs of supports and couplings alone
            (the first ``n_stage0`` slaves), before any connector is eliminated.
        equations: the connectors' locked equations, in elimination order (and the
            supports on coupled or tied DOFs, ``kind="support"``).
        kinds: ``"support"``, ``"coupling"``, ``"tie"``, ``"connector equations"`` or
            ``"support equations"`` (a support on coupled or tied DOFs) for each of ``names``.
        notes: what the elimination reconciled (supports merged, redundant support
            equations dropped), for the run log.
    """

    T: sp.csr_matrix
    g: np.ndarray
    retained: np.ndarray
    slaves: np.ndarray
    A: sp.csr_matrix
    owner: np.ndarray
    names: tuple[str, ...]
    A0: sp.csr_matrix | None = None
    T0: sp.csr_matrix | None = None
    retained0: np.ndarray | None = None
    n_stage0: int = 0
    equations: tuple[ConnectorEquations, ...] = ()
    kinds: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    # the LU factors of the connector multiplier system (built once, used by every load
    # case and by the connector forces): not data, so neither compared nor shown
    _lu: dict = field(default_factory=dict, compare=False, repr=False)

    def expand(self, ur: np.ndarray) -> np.ndarray:
        """Full DOF vector ``(n_dofs,)`` from reduced ``(n_retained,)``: u = T ū + g."""
        return self.T @ ur + self.g

    def connector_multipliers(self, r: np.ndarray) -> list[np.ndarray]:
        """Multipliers μ ``(k,)`` of each connector's equations ``D u_ends = 0`` (N, N·mm).

        With the supports and couplings eliminated (``u = T0 ū0 + g0``), equilibrium of the
        stage-0 reduced system is ``T0ᵀ r + Σ_c E_cᵀ μ_c = 0`` with ``E_c = D_c T0[ends]``;
        its rows at the pivot DOFs form a square system (invertible because the pivots were
        eliminable).  The force of connector c on its end DOFs is ``−D_cᵀ μ_c``.
        """
        if not self.equations:
            return []
        if "M" not in self._lu:
            # E0 = [D_c T0[ends_c]] stacked, from T0's rows directly (a product per connector
            # costs more than the whole multiplier solve of a small model)
            r_, c_, v_, base = [], [], [], 0
            for e in self.equations:  # few connectors; each block vectorised
                row_of, idx, val = _csr_rows(self.T0, e.end_dofs)
                k = e.D.shape[0]
                r_.append(np.repeat(base + np.arange(k), idx.size))
                c_.append(np.tile(idx, k))
                v_.append((e.D[:, row_of] * val[None, :]).ravel())
                base += k
            E0 = sp.csr_matrix(
                (np.concatenate(v_), (np.concatenate(r_), np.concatenate(c_))),
                shape=(base, self.T0.shape[1]),
            )
            piv = np.concatenate([e.pivots for e in self.equations])
            pos0 = np.searchsorted(self.retained0, piv)
            # sparse LU: M is as large as the connectors' locked components (~10³ on a robot)
            self._lu["M"] = spla.splu(E0.tocsc()[:, pos0].T.tocsc())
            self._lu["pos0"] = pos0
        mu = self._lu["M"].solve(-(self.T0.T @ r)[self._lu["pos0"]])
        split = np.cumsum([e.pivots.size for e in self.equations])[:-1]
        return np.split(mu, split)

    def connector_forces(self, r: np.ndarray) -> dict[str, np.ndarray]:
        """Force/moment ``(6,)`` each connector's locked components apply on end b.

        Connector frame [fx fy fz mx my mz], N and N·mm, moment about end b; zero in free
        and sprung components (the springs' ``−k Δ`` is added by the caller).  Exact for any
        chain of constraints, including a grounded end (support on a or b).
        """
        out = {}
        for e, mu in zip(self.equations, self.connector_multipliers(r), strict=True):
            if e.kind != "connector":
                continue
            F = np.zeros(6)
            # force on the structure −Dᵀμ; the b block of D is Rᵀ, so locally it is −μ
            F[e.locked] = -mu
            out[e.name] = F
        return out

    def reactions(self, r: np.ndarray) -> np.ndarray:
        """Support reactions ``(n_dofs,)`` (or ``(n_dofs, k)``) on the structure from the
        full residual ``r = K u − f``: ``−λ`` on the DOFs supports eliminate, and ``−Dᵀμ``
        on supported DOFs that a coupling or tie eliminates (their support equations)."""
        lam = self.multipliers(r)
        R = np.zeros_like(lam)
        is_support = np.array([k == "support" for k in self.kinds], bool)
        if self.slaves.size and is_support.size:
            sel = self.slaves[is_support[self.owner]]
            R[sel] = -lam[sel]
        if any(e.kind == "support" for e in self.equations):
            for e, mu in zip(self.equations, self.connector_multipliers(r), strict=True):
                if e.kind == "support":  # few supports; each block vectorised
                    np.add.at(R, e.end_dofs, -(e.D.T @ mu))
        return R

    def _transposed(self, name: str) -> sp.csr_matrix:
        """``Aᵀ`` (or ``A0ᵀ``) as CSR, built once: every load case's multipliers use it."""
        key = f"{name}T"
        if key not in self._lu:
            self._lu[key] = getattr(self, name).T.tocsr()
        return self._lu[key]

    def multipliers(self, r: np.ndarray) -> np.ndarray:
        """Row multipliers λ ``(n_dofs,)`` (non-zero on slaves) from the full residual ``r``
        (or ``(n_dofs, k)`` from k residuals at once).

        The force a constraint applies on its slave DOF ``s`` is ``−λ_s`` and on a master
        ``m`` it is ``+A[s, m] λ_s``; for a support row ``−λ_s`` is the reaction.  Support
        and coupling rows get the exact multipliers, connector forces on grounded or coupled
        ends included (see :meth:`connector_multipliers`); on connector pivots λ is the
        multiplier of the row in the elimination basis (use :meth:`connector_forces` for
        the physical connector force).
        """
        if not self.equations:
            return _chain_multipliers(self._transposed("A"), self.slaves, r)
        r0 = r.copy()
        for e, mu in zip(self.equations, self.connector_multipliers(r), strict=True):
            np.add.at(r0, e.end_dofs, e.D.T @ mu)
        lam = _chain_multipliers(self._transposed("A0"), self.slaves[: self.n_stage0], r0)
        piv = self.slaves[self.n_stage0 :]
        lam[piv] = _chain_multipliers(self._transposed("A"), self.slaves, r)[piv]
        return lam


def _csr_rows(T: sp.csr_matrix, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Entries of ``T``'s ``rows``: (position in ``rows``, column, value) ``(nnz,)`` each,
    straight from the CSR arrays (``T[rows]`` builds a matrix: 0.1 ms a call)."""
    a, b = T.indptr[rows], T.indptr[rows + 1]
    lens = b - a
    first = np.cumsum(lens) - lens  # where each row's entries start in the output
    idx = np.arange(int(lens.sum())) - np.repeat(first - a, lens)
    return np.repeat(np.arange(rows.size), lens), T.indices[idx], T.data[idx]


def _substitution(
    n: int,
    keep: np.ndarray,
    pos: np.ndarray,
    piv: np.ndarray,
    rest: np.ndarray,
    i_r: np.ndarray,
    i_c: np.ndarray,
    values: np.ndarray,
) -> sp.csr_matrix:
    """``Sub`` ``(n, keep.size)``: identity on the kept columns, and pivot row ``piv[i]``
    holding ``values`` at the kept positions of ``rest[i_c]`` (``i_r`` ascending, as
    ``np.nonzero`` gives it).  Built as CSR directly, columns sorted in every row."""
    per_row = np.ones(n, np.int64)
    per_row[piv] = np.bincount(i_r, minlength=piv.size)
    indptr = np.concatenate([[0], np.cumsum(per_row)])
    indices = np.empty(indptr[-1], np.int64)
    data = np.empty(indptr[-1])
    indices[indptr[keep]] = pos[keep]
    data[indptr[keep]] = 1.0
    within = np.arange(i_r.size) - np.searchsorted(i_r, i_r)  # rank inside its pivot row
    at = indptr[piv[i_r]] + within
    indices[at] = pos[rest[i_c]]
    data[at] = values
    return sp.csr_matrix((data, indices, indptr), shape=(n, keep.size))


def _chain_multipliers(At: sp.csr_matrix, slaves: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Solve ``λ_S = −r_S + (Aᵀ λ)_S`` by substitution (terminates: the rows form a DAG);
    ``At`` is ``Aᵀ`` as CSR."""
    n = r.shape[0]
    lam = np.zeros(r.shape)  # (n,) or (n, k): k residuals at once
    lam[slaves] = -r[slaves]
    is_slave = np.zeros(n, bool)
    is_slave[slaves] = True
    if r.ndim == 2:
        is_slave = is_slave[:, None]
    base = lam.copy()
    for _ in range(64):
        new = base + (At @ lam) * is_slave
        if np.allclose(new, lam, rtol=0, atol=1e-14 * (np.abs(new).max() + 1e-300)):
            return new
        lam = new
    raise RuntimeError("constraint multipliers did not converge (cyclic constraints?)")


def _skew_rows(d: np.ndarray) -> np.ndarray:
    """(n, 3, 3) matrices S with S θ = θ × d for each row of ``d`` (n, 3)."""
    n = d.shape[0]
    S = np.zeros((n, 3, 3))
    # θ × d = (θy dz − θz dy, θz dx − θx dz, θx dy − θy dx)
    S[:, 0, 1], S[:, 0, 2] = d[:, 2], -d[:, 1]
    S[:, 1, 0], S[:, 1, 2] = -d[:, 2], d[:, 0]
    S[:, 2, 0], S[:, 2, 1] = d[:, 1], -d[:, 0]
    return S


def support_rows(name: str, dm: DofMap, nodes: np.ndarray, comps, values) -> Rows:
    """Prescribed values: slaves with no masters."""
    nodes = np.asarray(nodes, dtype=np.int64)
    comps = np.asarray(comps, dtype=np.int64)
    try:
        dofs = dm.index(nodes[:, None], comps[None, :]).ravel()
    except ValueError as exc:
        raise InputError(
            f"support {name!r}: {exc}", fix="fix only ux, uy, uz on solid nodes"
        ) from exc
    g = np.broadcast_to(np.asarray(values, float)[None, :], (nodes.size, comps.size)).ravel()
    e = np.zeros(0, np.int64)
    return Rows(name, dofs, g.copy(), e, e, np.zeros(0))


def kinematic_rows(
    name: str, dm: DofMap, X: np.ndarray, ref: int, nodes: np.ndarray, comps
) -> Rows:
    """RBE2: u_n = u_ref + θ_ref × (x_n − x_ref); θ_n = θ_ref on 6-DOF nodes."""
    nodes = np.asarray(nodes, dtype=np.int64)
    nodes = nodes[nodes != ref]
    comps = [int(c) for c in comps]
    d = X[nodes] - X[ref]
    S = _skew_rows(d)
    ref_dof = dm.offset[ref]
    off = dm.offset[nodes]
    six = np.nonzero(dm.ndof[nodes] == 6)[0]  # rotations couple only 6-DOF nodes
    sizes = [nodes.size if c < 3 else six.size for c in comps]
    starts = np.cumsum([0, *sizes[:-1]])
    # slaves component by component (their order numbers the rows), then the entries of
    # every translational row at once (u_n = u_ref + θ_ref × d: four masters) and of every
    # rotational row (θ_n = θ_ref): no pass per component (a robot has dozens of couplings)
    slave = np.concatenate(
        [off + c if c < 3 else off[six] + c for c in comps] or [np.zeros(0, np.int64)]
    )
    t = [i for i, c in enumerate(comps) if c < 3]
    q = [i for i, c in enumerate(comps) if c >= 3]
    rows, masters, coefs = [], [], []
    if t:
        C = np.array([comps[i] for i in t])
        r_t = starts[t][:, None] + np.arange(nodes.size)[None, :]  # (nt, n)
        nt, n = r_t.shape
        rows.append(np.repeat(r_t[..., None], 4, axis=2).ravel())
        m = np.empty((nt, n, 4), np.int64)
        m[..., 0] = (ref_dof + C)[:, None]
        m[..., 1:] = ref_dof + 3 + np.arange(3)
        masters.append(m.ravel())
        k = np.empty((nt, n, 4))
        k[..., 0] = 1.0
        k[..., 1:] = S[:, C, :].transpose(1, 0, 2)
        coefs.append(k.ravel())
    if q:
        C = np.array([comps[i] for i in q])
        r_q = starts[q][:, None] + np.arange(six.size)[None, :]
        rows.append(r_q.ravel())
        masters.append(np.broadcast_to((ref_dof + C)[:, None], r_q.shape).ravel())
        coefs.append(np.ones(r_q.size))
    if not rows:
        e = np.zeros(0, np.int64)
        return Rows(name, slave, np.zeros(slave.size), e, e, np.zeros(0))
    r_all, m_all, k_all = np.concatenate(rows), np.concatenate(masters), np.concatenate(coefs)
    keep = k_all != 0
    return Rows(name, slave, np.zeros(slave.size), r_all[keep], m_all[keep], k_all[keep])


def distributing_rows(
    name: str, dm: DofMap, X: np.ndarray, ref: int, nodes: np.ndarray, weights: np.ndarray
) -> Rows:
    """RBE3: the reference point follows the weighted least-squares rigid motion of the nodes.

    With normalised weights w, centroid c, d_i = x_i − c, J = Σ w_i (|d_i|² I − d_i d_iᵀ):
    θ = J⁻¹ Σ w_i d_i × u_i and u_ref = Σ w_i u_i + θ × (x_ref − c).  Only the nodes'
    translations take part (Abaqus default for distributing couplings).
    """
    nodes = np.asarray(nodes, dtype=np.int64)
    w = np.asarray(weights, float)
    w = w / w.sum()
    c = w @ X[nodes]
    d = X[nodes] - c
    J = np.einsum("i,ij,ik->jk", w, d, d)
    J = np.trace(J) * np.eye(3) - J
    ev = np.linalg.eigvalsh(J)
    if ev[0] <= 1e-9 * max(ev[-1], 1e-300):
        raise InputError(
            f"distributing coupling {name!r}: its {nodes.size} nodes are collinear or coincident, "
            "so the rotation of the reference point is undetermined",
            fix="couple a surface (not a line or point) or use a kinematic coupling",
        )
    Jinv = np.linalg.inv(J)
    # node i, comp k -> θ: Jinv @ (w_i [d_i]×) where [d]× u = d × u
    dx = -_skew_rows(d)  # (−S) u = −(u × d) = d × u
    R = np.einsum("jl,i,ilk->ijk", Jinv, w, dx)  # (n, 3 θ, 3 u)
    e = X[ref] - c
    # u_ref = Σ w_i u_i + θ × e = Σ (w_i I + S_e R_i) u_i with S_e θ = θ × e
    Se = _skew_rows(e[None, :])[0]
    U = w[:, None, None] * np.eye(3)[None] + np.einsum("jl,ilk->ijk", Se, R)
    coef = np.concatenate([U, R], axis=1)  # (n, 6 ref comps, 3 node comps)
    ref_dofs = dm.offset[ref] + np.arange(6)
    node_dofs = dm.offset[nodes][:, None] + np.arange(3)  # (n, 3)
    row = np.broadcast_to(np.arange(6)[None, :, None], coef.shape).ravel()
    master = np.broadcast_to(node_dofs[:, None, :], coef.shape).ravel()
    k = coef.ravel()
    keep = k != 0
    return Rows(name, ref_dofs, np.zeros(6), row[keep], master[keep], k[keep])


def _resolve(
    n: int, slave: np.ndarray, A: sp.csr_matrix, g0: np.ndarray, names_of_slave
) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """T (n, n_r) and g (n,) from raw rows by substitution T = P + A T."""
    is_slave = np.zeros(n, bool)
    is_slave[slave] = True
    retained = np.nonzero(~is_slave)[0]
    P = sp.csr_matrix(
        (np.ones(retained.size), (retained, np.arange(retained.size))), shape=(n, retained.size)
    )
    T = P.copy()
    g = g0.copy()
    A_ss = A  # rows only on slaves
    for _ in range(64):
        T_new = (P + A_ss @ T).tocsr()
        g_new = g0 + A_ss @ g
        T_new.eliminate_zeros()
        diff = abs(T_new - T).max() if T_new.nnz or T.nnz else 0.0
        if diff == 0 and np.array_equal(g_new, g):
            return T_new, g_new, retained
        T, g = T_new, g_new
    # still changing after 64 substitutions: a cycle
    chained = np.unique(A[slave].nonzero()[1])
    chained = chained[is_slave[chained]]
    who = sorted({names_of_slave(s) for s in chained[:20]})
    raise InputError(
        f"constraints depend on each other in a cycle (depth > 64): {', '.join(who)}",
        fix="a reference point cannot be both coupled to a set and that set's master; "
        "break the loop",
    )


@dataclass(frozen=True)
class ConnectorEquations:
    """Locked relative motions of one connector, ``D_locked [u_a θ_a u_b θ_b] = 0``.

    A support on DOFs a coupling or tie already eliminates is an equation block of the
    same form (``kind="support"``): ``D`` selects the supported DOFs ``end_dofs`` and the
    equations hold them at the support's values.

    Attributes:
        locked: local component indices (0..5) the equations lock.
        D: ``(k, 12)`` rows of :func:`fem.connectors.relative_motion_matrix` (``(k, m)``
            unit rows for a support).
        end_dofs: ``(12,)`` full DOFs of ends a and b (``(m,)`` supported DOFs).
        pivots: ``(k,)`` full DOFs eliminated by these equations.
    """

    name: str
    locked: np.ndarray
    D: np.ndarray
    end_dofs: np.ndarray
    pivots: np.ndarray
    kind: str = "connector"  # or "support": a support on DOFs a coupling or tie holds


def eliminate(
    model: Model,
    dm: DofMap,
    gaps: dict[str, np.ndarray] | None = None,
    tie_points: np.ndarray | None = None,
    pivots: dict[str, np.ndarray] | None = None,
) -> Elimination:
    """Build ``u = T ū + g`` from the model's supports, couplings, ties and connectors.

    Order: supports, couplings and ties claim their slave DOFs (stage 0, resolved by
    substitution); supports on DOFs a coupling or tie claims become equations in the
    retained DOFs; then each connector's locked equations.  Supports that hold a DOF at
    the same value merge (a note); different values are a :class:`ConstraintConflict`.

    Args:
        gaps: ``{connector name: (6,)}`` its present relative motion in its local
            components (a Newton iteration of the nonlinear step, linearised at the present
            configuration): the locked equations become ``D u_ends = −gap`` so that the
            increment closes the gap the last update left.  None: ``D u_ends = 0``.
        tie_points: ``(n_nodes, 3)`` where the ties' slave nodes are projected onto their
            masters (default: the model's points).  The nonlinear step passes the
            reference configuration: a tie joins material points.
        pivots: ``{connector name: (k,) full DOFs}`` the pivots a previous elimination
            chose (:attr:`ConnectorEquations.pivots`).  A connector keeps them while they
            stay well conditioned (:func:`_kept_pivots`), so that a Newton iteration of
            the nonlinear step keeps its reduced unknowns and its factorisation.
    """
    from fem.constraints.ties import tie_rows

    X = model.points
    sup = [support_rows(s.name, dm, s.nodes, s.components, s.values) for s in model.supports]
    sup, notes = _merge_supports(sup, dm)
    held: list[Rows] = []
    for kc in model.kinematic_couplings:
        _check_reference(dm, kc.reference, f"kinematic coupling {kc.name!r}")
        held.append(kinematic_rows(kc.name, dm, X, kc.reference, kc.nodes, kc.components))
    for dc in model.distributing_couplings:
        _check_reference(dm, dc.reference, f"distributing coupling {dc.name!r}")
        held.append(distributing_rows(dc.name, dm, X, dc.reference, dc.nodes, dc.weights))
    held_kinds = ["coupling"] * len(held)
    for t in model.ties:
        held.append(tie_rows(t, dm, X if tie_points is None else tie_points))
        held_kinds.append("tie")
    claimed = np.concatenate([r.slave for r in held]) if held else np.zeros(0, np.int64)
    sup, on_held = _split_held(sup, claimed)

    rows = sup + held
    kinds_l = ["support"] * len(sup) + held_kinds
    n = dm.n_dofs
    names = tuple(r.name for r in rows)
    slave = np.concatenate([r.slave for r in rows]) if rows else np.zeros(0, np.int64)
    owner = (
        np.concatenate([np.full(r.slave.size, i) for i, r in enumerate(rows)])
        if rows
        else np.zeros(0, np.int64)
    )
    _check_claims(dm, slave, owner, names)
    A0, g0 = _raw(n, rows, slave)
    owner_of = np.full(n, -1)
    owner_of[slave] = owner
    T, g, retained = _resolve(n, slave, A0, g0, lambda s: names[owner_of[s]])
    T0, retained0, n0 = T, retained, slave.size

    equations: list[ConnectorEquations] = []
    names_l = list(names)
    a_r, a_m, a_k = [], [], []  # COO of the equation rows of A

    def columns(D: np.ndarray, end_dofs: np.ndarray):
        """The equations ``D u[end_dofs]`` in the retained DOFs: (columns, E, columns end b
        holds).  E is the (k, n_cols) block of the columns they touch (exact zeros dropped),
        from the ends' rows of T compressed to the columns they hold (dense, few)."""
        row_of, t_idx, t_val = _csr_rows(T, end_dofs)
        tc = np.unique(t_idx)
        Tl = np.zeros((end_dofs.size, tc.size))
        t_col = np.searchsorted(tc, t_idx)
        np.add.at(Tl, (row_of, t_col), t_val)
        El = D @ Tl
        nz = np.any(El != 0.0, axis=0)
        on_b = np.zeros(tc.size, bool)  # columns end b's DOFs hold (structurally)
        on_b[t_col[row_of >= end_dofs.size // 2]] = True
        return tc[nz], El[:, nz], on_b[nz]

    def impose(name, kind, locked, D, end_dofs, cols, E, rhs, piv_l) -> None:
        """Eliminate the pivots ``cols[piv_l]`` of ``E ū[cols] = rhs``: T ← T Sub."""
        nonlocal T, g, retained, slave, owner
        piv = cols[piv_l]
        not_piv = np.ones(cols.size, bool)
        not_piv[piv_l] = False
        rest_l = np.flatnonzero(not_piv)
        rest = cols[rest_l]
        # u_p = Ep⁻¹ (rhs − E_rest ū_rest)
        Einv = np.linalg.inv(E[:, piv_l])
        coef = -Einv @ E[:, rest_l]  # (k, n_rest)
        coef[np.abs(coef) <= 1e-14 * np.abs(coef).max(initial=1.0)] = 0.0
        gp = Einv @ rhs
        piv_full = retained[piv]
        idx = len(names_l)
        names_l.append(name)
        # the pivots' owner: not "support" (their λ is a basis multiplier, not a reaction)
        kinds_l.append(f"{kind} equations")
        i_r, i_c = np.nonzero(coef)
        a_r.append(piv_full[i_r])
        a_m.append(retained[rest[i_c]])
        a_k.append(coef[i_r, i_c])
        g0[piv_full] = gp
        owner_of[piv_full] = idx
        slave = np.concatenate([slave, piv_full])
        owner = np.concatenate([owner, np.full(piv_full.size, idx)])
        equations.append(ConnectorEquations(name, locked, D, end_dofs, piv_full, kind))
        # Substitute the pivots: Sub = identity on the kept columns plus the pivot rows
        # (a mask, not setdiff1d: that sorts ~1e6 retained DOFs once per block)
        keep_mask = np.ones(retained.size, dtype=bool)
        keep_mask[piv] = False
        keep = np.flatnonzero(keep_mask)
        pos = np.full(retained.size, -1)
        pos[keep] = np.arange(keep.size)
        Sub = _substitution(retained.size, keep, pos, piv, rest, i_r, i_c, coef[i_r, i_c])
        gsub = np.zeros(retained.size)
        gsub[piv] = gp
        g = g + T @ gsub
        T = (T @ Sub).tocsr()
        retained = retained[keep]

    for name, dofs, values in on_held:  # supports on coupled / tied DOFs
        D = np.eye(dofs.size)
        cols, E, _ = columns(D, dofs)
        rhs = values - g[dofs]
        ind, piv_l, dropped = _independent_rows(E, rhs, name, dofs, dm, owner_of, names_l)
        if dropped:
            notes.append(
                f"support {name!r}: {dropped} of its {dofs.size} DOF(s) on coupled or tied "
                "nodes are already held by its other DOFs through the coupling (consistent, "
                "so dropped as redundant, as Abaqus resolves a consistent overconstraint)"
            )
        if ind.size:
            impose(
                name, "support", np.arange(ind.size), D[ind], dofs, cols, E[ind], rhs[ind], piv_l
            )

    for c in model.connectors:  # one pass per connector (few); vectorised inside
        where = f"connector {c.name!r}"
        R = conn.connector_frame(c.axis, c.axis_b, where)
        locked, _ = conn.components(c.type, c.stiffness, where)
        if not locked:
            continue
        D = conn.relative_motion_matrix(X[c.a], X[c.b], R)[locked]  # (k, 12)
        end_dofs = np.concatenate([dm.offset[c.a] + np.arange(6), dm.offset[c.b] + np.arange(6)])
        # Equations D [u_a; u_b] = −gap in the retained DOFs: E ū = −D g_ends − gap.
        cols, E, on_b = columns(D, end_dofs)
        rhs = -D @ g[end_dofs]
        locked = np.asarray(locked)
        if gaps is not None and c.name in gaps:
            rhs = rhs - np.asarray(gaps[c.name], float)[locked]
        ind, drop, off = _redundant_rows(E, rhs)
        if drop.size and np.all(np.abs(off) <= _mismatch_tol(rhs)):
            # locked motions its ends' supports already fix (consistently): Abaqus resolves
            # such an overconstraint by removing the redundant constraint; so do we, noted
            claims = sorted({names_l[o] for o in owner_of[end_dofs] if o >= 0})
            gone = ", ".join(conn.LOCAL_COMPONENTS[i] for i in locked[drop])
            notes.append(
                f"connector {c.name!r} ({c.type}): its locked {gone} already held by "
                f"{', '.join(map(repr, claims)) or 'the constraints on its ends'}: dropped as "
                "redundant; its force there is 0 (those supports carry it)"
            )
            D, E, rhs, locked = D[ind], E[ind], rhs[ind], locked[ind]
            if ind.size == 0:
                continue
        piv_l = _pick_pivots(E, on_b, where, c, dm, end_dofs, owner_of, names_l)
        if pivots is not None and c.name in pivots:
            piv_l = _kept_pivots(E, piv_l, retained[cols], pivots[c.name])
        impose(c.name, "connector", locked, D, end_dofs, cols, E, rhs, piv_l)
    A = A0
    if a_r:
        rr, mm, kk = np.concatenate(a_r), np.concatenate(a_m), np.concatenate(a_k)
        A = (A0 + sp.csr_matrix((kk, (rr, mm)), shape=(n, n))).tocsr()
    T.eliminate_zeros()
    return Elimination(
        T,
        g,
        retained,
        slave,
        A,
        owner,
        tuple(names_l),
        A0=A0,
        T0=T0,
        retained0=retained0,
        n_stage0=n0,
        equations=tuple(equations),
        kinds=tuple(kinds_l),
        notes=tuple(notes),
    )


def _merge_supports(rows: list[Rows], dm: DofMap) -> tuple[list[Rows], list[str]]:
    """Supports that hold one DOF at the same value merge: the first keeps the DOF.

    The standard way to model a quarter of a part puts symmetry planes that meet a clamped
    face at an edge, so the edge's DOFs are fixed twice; Abaqus accepts that.  Two values
    for one DOF cannot both hold: a :class:`ConstraintConflict` naming both supports.

    Returns:
        the rows with each DOF once, and one note per pair of supports merged.
    """
    if len(rows) < 2:
        return rows, []
    slave = np.concatenate([r.slave for r in rows])
    g = np.concatenate([r.g for r in rows])
    owner = np.concatenate([np.full(r.slave.size, i) for i, r in enumerate(rows)])
    order = np.argsort(slave, kind="stable")  # each DOF's claims in support order
    s = slave[order]
    new_run = np.ones(s.size, bool)
    new_run[1:] = s[1:] != s[:-1]
    if new_run.all():
        return rows, []
    first = order[np.maximum.accumulate(np.where(new_run, np.arange(s.size), 0))]
    a, b = g[first], g[order]
    differ = np.abs(a - b) > 1e-12 * np.maximum(np.abs(a), np.abs(b))
    if differ.any():
        i = int(np.flatnonzero(differ)[0])
        dof = int(s[i])
        node, comp = dm.node_of_dof()
        one, two = rows[owner[first[i]]].name, rows[owner[order[i]]].name
        raise ConstraintConflict(
            f"supports {one!r} and {two!r} hold node {int(node[dof])} "
            f"{COMPONENTS[int(comp[dof])]} at different values "
            f"({float(a[i])!r} and {float(b[i])!r}); "
            f"{int(differ.sum())} DOF(s) disagree in all",
            fix="a DOF can take one value: remove it from one of the supports, or give both "
            "the same value",
        )
    dup = order[~new_run]  # repeated claims: dropped
    keep = np.ones(slave.size, bool)
    keep[dup] = False
    pairs, counts = np.unique(
        np.stack([owner[first[~new_run]], owner[dup]], axis=1), axis=0, return_counts=True
    )
    notes = [
        f"supports {rows[i].name!r} and {rows[j].name!r} both hold {c} DOF(s) at the same "
        f"value: merged ({rows[i].name!r} keeps them)"
        for (i, j), c in zip(pairs, counts, strict=True)
    ]
    out, start = [], 0
    for r in rows:  # few supports; each a vectorised mask
        k = keep[start : start + r.slave.size]
        start += r.slave.size
        e = np.zeros(0, np.int64)
        out.append(Rows(r.name, r.slave[k], r.g[k], e, e, np.zeros(0)))
    return out, notes


def _split_held(
    rows: list[Rows], claimed: np.ndarray
) -> tuple[list[Rows], list[tuple[str, np.ndarray, np.ndarray]]]:
    """Support rows on DOFs no coupling or tie claims, and per support the (DOFs, values)
    it holds that one does: those become equations in the coupling's masters."""
    out, eqs = [], []
    for r in rows:  # few supports
        on = np.isin(r.slave, claimed)
        e = np.zeros(0, np.int64)
        out.append(Rows(r.name, r.slave[~on], r.g[~on], e, e, np.zeros(0)))
        if on.any():
            eqs.append((r.name, r.slave[on], r.g[on]))
    return out, eqs


def _redundant_rows(E: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split equations ``E ū = rhs`` into independent rows and rows the others imply.

    Rank by column-pivoted QR of ``Eᵀ``; for each implied row, the value the kept rows give
    it (least squares ``E_indᵀ c = E_dropᵀ``), so the caller can tell a consistent
    overconstraint (drop it) from a contradiction (an error).

    Returns:
        kept rows ``(r,)``, dropped rows ``(k − r,)``, and each dropped row's mismatch
        ``rhs − implied`` ``(k − r,)``.
    """
    k = E.shape[0]
    if E.shape[1] == 0 or not np.any(E):
        ind = np.zeros(0, np.int64)
    else:
        _, Rq, perm = la.qr(E.T, mode="economic", pivoting=True, check_finite=False)
        diag = np.abs(np.diag(Rq))
        ind = np.sort(perm[: int((diag > 1e-10 * diag[0]).sum())])
    drop = np.setdiff1d(np.arange(k), ind)
    implied = np.zeros(drop.size)
    if drop.size and ind.size:
        c = np.linalg.lstsq(E[ind].T, E[drop].T, rcond=None)[0]
        implied = c.T @ rhs[ind]
    return ind, drop, rhs[drop] - implied


def _mismatch_tol(rhs: np.ndarray) -> float:
    """Mismatch of an implied row's value that still counts as agreeing (mm or rad)."""
    return 1e-9 * max(np.abs(rhs).max(initial=0.0), 1e-12)


def _independent_rows(
    E: np.ndarray, rhs: np.ndarray, name: str, dofs: np.ndarray, dm: DofMap, owner_of, names
) -> tuple[np.ndarray, np.ndarray, int]:
    """Independent rows of a support's equations ``E ū = rhs`` and their pivot columns.

    Rows the others imply (a support on every node of a kinematic coupling holds the
    reference point six times over) are dropped when their values agree with the rest;
    otherwise the support and the coupling contradict each other: an error naming both.

    Returns:
        rows kept ``(r,)``, pivot columns ``(r,)`` (indices into E's columns), rows dropped.
    """
    ind, drop, off = _redundant_rows(E, rhs)
    bad = np.abs(off) > _mismatch_tol(rhs)
    if bad.any():
        i = drop[np.flatnonzero(bad)[0]]
        node, comp = dm.node_of_dof()
        dof = int(dofs[i])
        who = names[owner_of[dof]] if owner_of[dof] >= 0 else "another constraint"
        raise ConstraintConflict(
            f"support {name!r} holds node {int(node[dof])} {COMPONENTS[int(comp[dof])]}, "
            f"which {who!r} ties to DOFs that this and other supports already hold at "
            f"values implying a different one (off by {off[bad][0]:.6g})",
            fix=f"remove the support from the nodes {who!r} ties, or make the prescribed "
            "values agree with a rigid motion of the coupling",
        )
    if ind.size == 0:
        return ind, np.zeros(0, np.int64), int(drop.size)
    _, perm = la.qr(E[ind], mode="r", pivoting=True, check_finite=False)
    return ind, np.sort(perm[: ind.size]), int(drop.size)


def _check_reference(dm: DofMap, ref: int, where: str) -> None:
    if dm.ndof[ref] != 6:
        raise InputError(
            f"{where}: its reference node {ref} carries no rotations (a solid node)",
            fix="use a reference point (reference_points:) as the coupling reference",
        )


def _pick_pivots(
    E: np.ndarray, on_b: np.ndarray, where: str, c, dm, end_dofs, owner_of, names
) -> np.ndarray:
    """Pivot columns (indices into ``E``) for the connector equations, preferring side b."""
    k = E.shape[0]
    for cand in (np.nonzero(on_b)[0], np.arange(E.shape[1])):
        if cand.size < k:
            continue
        # R alone (no Q) of the pivoted QR: its diagonal ranks the columns
        Rq, perm = la.qr(E[:, cand], mode="r", pivoting=True, check_finite=False)
        diag = np.abs(np.diag(Rq))
        if diag.size >= k and diag[k - 1] > 1e-10 * diag[0]:
            return np.sort(cand[perm[:k]])
    claims = sorted({names[o] for o in owner_of[end_dofs] if o >= 0})
    node, _ = dm.node_of_dof()
    raise ConstraintConflict(
        f"{where} ({c.type}) cannot be imposed: the relative motions it locks are already fixed "
        f"by {', '.join(map(repr, claims)) or 'other constraints'} on its ends "
        f"(nodes {int(node[end_dofs[0]])} and {int(node[end_dofs[6]])})",
        fix="remove the redundant support/coupling, or make the connector free in those components",
    )


# a previous elimination's pivots are kept while their block of the equations is at least
# this fraction as well conditioned (smallest singular value) as the block QR picks now
KEEP_PIVOTS = 0.1


def _kept_pivots(
    E: np.ndarray, piv_l: np.ndarray, col_dofs: np.ndarray, prefer: np.ndarray
) -> np.ndarray:
    """The pivots (indices into ``E``'s columns ``col_dofs``): the previous ones ``prefer``
    (full DOFs) while :data:`KEEP_PIVOTS` holds for them, else ``piv_l``, QR's choice."""
    old = np.flatnonzero(np.isin(col_dofs, prefer))
    if old.size != piv_l.size or np.array_equal(old, piv_l):
        return piv_l
    s_old = np.linalg.svd(E[:, old], compute_uv=False)[-1]
    s_new = np.linalg.svd(E[:, piv_l], compute_uv=False)[-1]
    return old if s_old >= KEEP_PIVOTS * s_new else piv_l


def _raw(n: int, rows: list[Rows], slave: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    g0 = np.zeros(n)
    if not rows:
        return sp.csr_matrix((n, n)), g0
    g0[slave] = np.concatenate([r.g for r in rows])
    rr, mm, kk = [], [], []
    for r in rows:
        rr.append(r.slave[r.row])
        mm.append(r.master)
        kk.append(r.coef)
    A = sp.csr_matrix((np.concatenate(kk), (np.concatenate(rr), np.concatenate(mm))), shape=(n, n))
    return A, g0


def _check_claims(dm: DofMap, slave: np.ndarray, owner: np.ndarray, names: tuple[str, ...]) -> None:
    if slave.size == 0:
        return
    order = np.argsort(slave, kind="stable")
    s = slave[order]
    dup = np.nonzero(s[1:] == s[:-1])[0]
    if dup.size == 0:
        return
    i = dup[0]
    dof = int(s[i])
    first, second = names[owner[order[i]]], names[owner[order[i + 1]]]
    node, comp = dm.node_of_dof()
    raise ConstraintConflict(
        f"{dup.size} DOF(s) are claimed twice; first: node {int(node[dof])} "
        f"{COMPONENTS[int(comp[dof])]} is claimed by both {first!r} and {second!r}",
        fix="a DOF may be eliminated once: remove the support on coupled nodes, or take the node "
        "out of one of the coupling sets",
    )
