"""Two-level p-multigrid for TET10 models: the quadratic solid preconditioned by its own
linear (corner-node) interpolation, solved directly.

A TET10 mesh holds a TET4 mesh on its corner nodes: interpolating every mid-edge node
linearly from its edge's two ends (the TET10 shape functions restricted to linear fields)
gives a prolongation ``P`` from the corner DOFs to all DOFs that reproduces the rigid
modes and every linear displacement field exactly.  The coarse operator ``Pᵀ K P`` is a
TET4-sparsity matrix of about 1/7 the unknowns, cheap to factor with PARDISO (0.15 GiB
against 2.5 GiB for K at 308k DOFs).  Gauss–Seidel sweeps (pyamg's compiled kernel,
forward before the coarse correction and backward after, so that the cycle is symmetric
and CG may use it) remove the high-frequency error the coarse space cannot see.  CG in
double precision with this cycle converges in a few tens of iterations (26 on the
cantilever from 100k to 1M DOFs), and needs the fine matrix (twice: a reversed copy makes
the backward sweep as fast as the forward one) and the coarse factor only: a fifth of the
direct path's peak memory at 1M DOFs, two fifths at 300k.

The method: smoothing plus a direct coarse solve on the lower polynomial degree is the
p-multigrid of Rønquist & Patera (1987) for spectral elements and of Fidkowski et al.
(2005) for discontinuous Galerkin; here it is a two-level preconditioner for CG.

Constraints: ``P`` is built in the reduced unknowns of :class:`fem.constraints.Elimination`.
A mid-edge DOF is interpolated only while its two ends are either retained unknowns or
fixed (a support, zero in the correction), at least one retained; an end that a
coupling, tie or connector made dependent keeps the mid-edge DOF as a coarse unknown of
its own, so ``P`` never has to see through the constraint map.  Reference points, beam
and shell nodes stay coarse.

Where it is weak: slender parts only a few elements thick (the solid ATHENA models),
where the linear coarse space is a poor approximation of bending; the solver measures
that on a short trial and takes the direct path instead (:mod:`fem.solve.solvers`).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from fem.elements.tet10 import EDGES


def midside_ends(parts, n_nodes: int) -> np.ndarray:
    """``(m, 3)`` rows (mid-edge node, end a, end b) of every TET10 mid-edge node that no
    element uses as a corner (a node shared with a TET4, beam or shell stays coarse).

    Args:
        parts: the model's :class:`fem.model.Part` tuple (TET10 cells in VTK order:
            corners 0–3, mid-edge node k+4 on edge ``EDGES[k]``).
        n_nodes: number of nodes of the model.
    """
    corner = np.zeros(n_nodes, bool)
    rows = []
    for p in parts:
        cells = np.asarray(p.cells, dtype=np.int64)
        if p.kind == "tet10":
            corner[cells[:, :4].ravel()] = True
            rows.append(
                np.stack(
                    [
                        cells[:, 4:].ravel(),
                        cells[:, EDGES[:, 0]].ravel(),
                        cells[:, EDGES[:, 1]].ravel(),
                    ],
                    axis=1,
                )
            )
        else:
            corner[cells.ravel()] = True
    if not rows:
        return np.zeros((0, 3), np.int64)
    r = np.concatenate(rows)
    _, first = np.unique(r[:, 0], return_index=True)  # each mid-edge node once
    r = r[first]
    return r[~corner[r[:, 0]]]


def prolongation(parts, dm, el) -> sp.csr_matrix:
    """``P`` ``(n_reduced, n_coarse)``: the coarse space's map into the reduced unknowns.

    Rows of coarse unknowns are unit rows; an interpolated mid-edge DOF's row has 0.5 at
    each retained end (a fixed end contributes zero).  Columns are ordered as the coarse
    unknowns appear among the reduced ones.

    Args:
        parts: the model's parts; dm: its :class:`fem.dofs.DofMap`; el: its
            :class:`fem.constraints.Elimination` (``T`` ``(n_dofs, n_reduced)``).
    """
    n_red = el.T.shape[1]
    red = np.full(dm.n_dofs, -1, np.int64)  # reduced index of each retained DOF
    red[el.retained] = np.arange(n_red)
    row_nnz = np.diff(el.T.indptr)
    dependent = (red < 0) & (row_nnz > 0)  # eliminated through a constraint, not fixed
    ends = midside_ends(parts, dm.n_nodes)
    comp = np.arange(3)
    fm = (dm.offset[ends[:, 0]][:, None] + comp).ravel()
    fa = (dm.offset[ends[:, 1]][:, None] + comp).ravel()
    fb = (dm.offset[ends[:, 2]][:, None] + comp).ravel()
    # an edge between two fixed ends would interpolate to zero: its mid-edge stays coarse
    interp = (red[fm] >= 0) & ~dependent[fa] & ~dependent[fb] & ((red[fa] >= 0) | (red[fb] >= 0))
    fm, fa, fb = fm[interp], fa[interp], fb[interp]
    fine = np.zeros(n_red, bool)
    fine[red[fm]] = True
    coarse_of = np.cumsum(~fine) - 1  # coarse column of each coarse reduced unknown
    n_coarse = int((~fine).sum())
    keep = np.nonzero(~fine)[0]
    rows = [keep, red[fm][red[fa] >= 0], red[fm][red[fb] >= 0]]
    cols = [coarse_of[keep], coarse_of[red[fa][red[fa] >= 0]], coarse_of[red[fb][red[fb] >= 0]]]
    vals = [np.ones(keep.size), np.full(rows[1].size, 0.5), np.full(rows[2].size, 0.5)]
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n_red, n_coarse),
    )


def reversed_order(K: sp.csr_matrix) -> sp.csr_matrix:
    """``J K J`` with ``J`` the reversal of the unknowns' order, as a CSR with sorted
    indices (rows and each row's entries read backwards: no sort).

    Why: pyamg's backward Gauss–Seidel sweep walks the matrix from its last row to its
    first, which runs 2.2x slower than the forward sweep (measured on a 218k-unknown TET10
    matrix: 39 against 18 ms; the memory is read in descending order).  A forward sweep on
    ``J K J`` of ``J b`` from ``J x`` is the backward sweep, for one more copy of K.
    """
    n = K.shape[0]
    return sp.csr_matrix(
        (
            K.data[::-1].copy(),
            (n - 1 - K.indices[::-1]).astype(K.indices.dtype),
            (K.nnz - K.indptr[::-1]).astype(K.indptr.dtype),
        ),
        shape=K.shape,
    )


class TwoLevel:
    """The symmetric two-level cycle as a preconditioner ``M(r)`` for CG.

    ``M(r)``: ``sweeps`` forward Gauss–Seidel sweeps on ``K x = r`` from zero, the coarse
    correction ``x += P Ac⁻¹ Pᵀ (r − K x)``, ``sweeps`` backward sweeps.  Symmetric and
    positive definite for SPD ``K`` (forward/backward Gauss–Seidel are each other's
    adjoints), so CG's guarantees hold.
    """

    def __init__(
        self,
        K: sp.csr_matrix,
        P: sp.csr_matrix,
        sweeps: int = 1,
        coarse_solver: str = "pardiso",
        near_null: np.ndarray | None = None,
    ):
        """Args:
        K: ``(n, n)`` the reduced SPD matrix; P: ``(n, n_coarse)`` :func:`prolongation`.
        coarse_solver: ``pardiso`` factors ``Pᵀ K P`` (an exact coarse solve: ``pmg``);
            ``amg`` applies one V-cycle of smoothed aggregation to it instead (the
            ``amg`` back-end: no factorisation at all, so the memory of K alone).
        near_null: ``(n, 6)`` rigid-body modes in the reduced unknowns, for ``amg``;
            their coarse rows are the coarse space's own (rigid motions are linear).
        """
        t = time.perf_counter()
        self.K, self.P, self.sweeps = K, P, sweeps
        self.K_reversed = reversed_order(K)
        self.PT = P.T.tocsr()
        Ac = (self.PT @ K @ P).tocsr()
        self.n_coarse = Ac.shape[0]
        self.setup_s = time.perf_counter() - t
        t = time.perf_counter()
        if coarse_solver == "amg":
            import pyamg

            Bc = None if near_null is None else coarse_rows(P, near_null)
            # the coarsest level by sparse LU: pyamg's default pseudo-inverse is a dense SVD
            # (3.5 s for 1,572 unknowns on the 100k cantilever, more than the whole CG)
            self.hierarchy = pyamg.smoothed_aggregation_solver(
                Ac,
                B=Bc,
                symmetry="hermitian",
                strength="symmetric",
                max_coarse=500,
                coarse_solver="splu",
            )
            self.coarse = _VCycle(self.hierarchy.aspreconditioner(cycle="V"))
        else:
            from fem.solve.mkl_pardiso import PardisoSPD

            upper = sp.triu(Ac, format="csr")
            upper.sort_indices()
            self.coarse = PardisoSPD(upper).factorize()
        self.coarse_factor_s = time.perf_counter() - t

    def __call__(self, R: np.ndarray) -> np.ndarray:
        from pyamg.relaxation.relaxation import gauss_seidel

        B = np.asfortranarray(R[:, None] if R.ndim == 1 else R)  # contiguous columns
        X = np.zeros(B.shape, order="F")
        for j in range(B.shape[1]):  # pyamg's kernel takes one vector, in place
            gauss_seidel(self.K, X[:, j], B[:, j], iterations=self.sweeps, sweep="forward")
        C = self.coarse.solve(self.PT @ (B - self.K @ X))
        X += self.P @ C.reshape(self.n_coarse, -1)
        # the backward sweep as a forward sweep on the reversed matrix: the same sweep (to
        # round-off), 2.2x faster, since memory is then read in ascending order
        Xr, Br = np.asfortranarray(X[::-1]), np.asfortranarray(B[::-1])
        for j in range(B.shape[1]):
            gauss_seidel(self.K_reversed, Xr[:, j], Br[:, j], iterations=self.sweeps)
        X = Xr[::-1]
        return X[:, 0] if R.ndim == 1 else X

    def coarse_inverse_step(self, weigh, Rc: np.ndarray) -> np.ndarray:
        """One step of inverse iteration restricted to the coarse space, in fine unknowns:
        ``Z = P Ac⁻¹ Pᵀ W P Rc`` for ``Rc`` ``(n_coarse, k)`` and ``weigh(Y) = W Y``.

        The mechanism probe's use: rigid motions of parts (and the motions a joint
        allows) are piecewise linear, which the coarse space holds exactly, so a
        (near-)mechanism shows in the coarse pencil as it does in the fine one, and the
        Ritz value of the fine pencil on ``Z`` bounds λ_min from above — without a CG
        solve.
        """
        Y = self.P @ Rc
        Zc = self.coarse.solve(self.PT @ weigh(Y))
        return self.P @ Zc.reshape(self.n_coarse, -1)

    def free(self) -> None:
        self.coarse.free()


class _VCycle:
    """One smoothed-aggregation V-cycle as the coarse "solve" of :class:`TwoLevel`: symmetric
    (pyamg's symmetric Gauss–Seidel before and after), so the whole cycle stays a valid CG
    preconditioner; ``solve`` takes ``(m,)`` or ``(m, k)`` like the PARDISO factor."""

    def __init__(self, M):
        self.M = M

    def solve(self, B: np.ndarray) -> np.ndarray:
        if B.ndim == 1:
            return self.M @ B
        return np.column_stack([self.M @ B[:, j] for j in range(B.shape[1])])

    def free(self) -> None:
        self.M = None


def coarse_rows(P: sp.csr_matrix, B: np.ndarray) -> np.ndarray:
    """``(n_coarse, k)`` the rows of ``B`` ``(n, k)`` at the coarse unknowns: ``P``'s unit rows
    (an interpolated DOF's row holds 0.5s), in the order of ``P``'s columns.  For fields the
    coarse space holds exactly (rigid motions, linear fields) ``P @ coarse_rows(P, B) = B``."""
    P = sp.csr_matrix(P)
    nnz = np.diff(P.indptr)
    unit = np.zeros(P.shape[0], bool)
    single = nnz == 1
    unit[single] = P.data[P.indptr[:-1][single]] == 1.0
    out = np.zeros((P.shape[1], B.shape[1]))
    out[P.indices[P.indptr[:-1][unit]]] = B[unit]
    return out
