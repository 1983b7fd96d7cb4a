"""Sparse SPD solvers: one factorisation, many right-hand sides.

Back-ends:

* ``pardiso`` — MKL PARDISO, real SPD (mtype 2), upper triangle in CSR with sorted
  indices (the fastest here: ~10 s for 300k DOFs), through :mod:`fem.solve.mkl_pardiso`;
* ``mixed`` — PARDISO in single precision (half the factor memory) as the preconditioner
  of conjugate gradients in double precision, to a relative residual of 1e-12; falls
  back to the double factorisation by itself when CG stalls (ill-conditioned models);
* ``pmg`` — TET10 models: conjugate gradients preconditioned by the two-level
  p-multigrid cycle of :mod:`fem.solve.pmg` (the model's own TET4 corner-node mesh,
  factored by PARDISO, plus Gauss–Seidel sweeps); on the TET10 cantilever 0.8 / 0.4 /
  0.2 of the direct path's peak memory and 0.6 / 0.3 / 0.16 of its set-up + solve time at
  100k / 300k / 1M unknowns; falls back to the direct path by itself when CG converges
  slowly;
* ``amg`` — algebraic multigrid as the preconditioner of conjugate gradients, with no
  factorisation at all (the memory of K and its hierarchy): on a TET10 model the
  p-coarsening of :mod:`fem.solve.pmg` first, then pyamg smoothed aggregation on the
  TET4 operator with the rigid-body modes as near-null space; on other models smoothed
  aggregation on K itself;
* ``superlu`` — scipy's SuperLU, the fallback where MKL is unavailable (≈20× slower).

``auto`` picks p-multigrid for large TET10 models (given their coarse space), otherwise
PARDISO while the estimated factor fits in memory, the mixed-precision path while half
of it does, AMG beyond.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.errors import OutOfMemory, SolverError

Method = Literal["auto", "pardiso", "mixed", "pmg", "amg", "superlu"]


def available_memory() -> int:
    """Bytes of memory available now (psutil), or 8 GiB if unknown."""
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except Exception:  # psutil missing or unsupported platform
        return 8 << 30


def estimate_factor_bytes(K: sp.csr_matrix) -> int:
    """PARDISO memory estimate for a 3D solid FE matrix, bytes.

    nnz(L) ≈ 7.1 · nnz(triu K) · (n / 2e4)^0.41 and 1.3 × 8 bytes per factor entry,
    fitted to MKL's own report (iparm 16–18) for TET10 cantilevers of 19.5k, 61.6k
    and 170k unknowns on this machine (nnz(L)/nnz(triu K) = 7.1, 11.1, 17.1).  It only
    decides between direct and iterative, so ±30 % is good enough.
    """
    n = K.shape[0]
    nnz_upper = (K.nnz + n) // 2
    fill = 7.1 * max(n / 2e4, 1.0) ** 0.41
    return int(8 * 1.3 * fill * nnz_upper)


# Below this many unknowns 'auto' takes SuperLU: measured on the beam ATHENA-1 (1,314
# unknowns, 9 right-hand sides) SuperLU factors in 8 ms and solves in 1 ms, PARDISO in 7 ms
# and 49 ms (its per-call overhead); maps and sweeps solve thousands of such models.
SMALL_SYSTEM = 20_000


def choose(K: sp.csr_matrix, method: Method = "auto", n_coarse: int | None = None) -> str:
    """The back-end that ``method`` resolves to for matrix ``K``.

    Args:
        n_coarse: unknowns of the p-multigrid coarse space (:func:`fem.solve.pmg.prolongation`)
            when the model has one; ``auto`` takes ``pmg`` when ``K`` has at least
            ``PMG_MIN_UNKNOWNS`` unknowns and the coarse space is at most ``PMG_MAX_SHARE``
            of them (a mostly-TET10 model).
    """
    if method != "auto":
        if method in ("pardiso", "mixed", "pmg") and not _have_pardiso():
            raise SolverError(f"solver {method!r} requested but pypardiso/MKL is not installed")
        if method == "pmg" and n_coarse is None:
            raise SolverError("solver 'pmg' needs a TET10 model (its coarse space)")
        return method
    if K.shape[0] < SMALL_SYSTEM:
        return "superlu"
    if (
        n_coarse is not None
        and _have_pardiso()
        and K.shape[0] >= PMG_MIN_UNKNOWNS
        and n_coarse <= PMG_MAX_SHARE * K.shape[0]
    ):
        return "pmg"
    if not _have_pardiso():
        return "superlu" if K.shape[0] < 200_000 else "amg"
    # 0.8 of the free memory: the estimate overstates matrices with dense constraint blocks
    # (a distributing coupling joined to another surface couples all their nodes; such a
    # block is full already and does not fill further): the solid ATHENA-2 (348k unknowns,
    # nnz 1.0e8) is estimated at 11.9 GB and peaks at 5.4 GiB in all.  AMG-CG converges badly
    # on those constrained models, so the direct solver is worth the risk.
    need, free = estimate_factor_bytes(K), 0.8 * available_memory()
    if need < free:
        return "pardiso"
    return "mixed" if need * SINGLE_FACTOR_SHARE < free else "amg"


# p-multigrid against the double factorisation, TET10 cantilever (benchmarks/README.md,
# 2026-12-18): set-up + solve 2.1 s vs 3.8 s at 100k unknowns, 6.8 vs 22.1 s at 308k,
# 33 vs 211 s at 1.06M.  The 50k threshold is not tuned: below it PARDISO's factor takes
# about a second and needs no iterations.
PMG_MIN_UNKNOWNS = 50_000
# a pure TET10 mesh has ~1/7 of its unknowns on corners; mixed models keep more coarse
PMG_MAX_SHARE = 0.35
PMG_MAXITER = 300  # ~25 on the cantilever at every size; beyond 300: fall back
# The trial before the first solve: the TET10 cantilever is at ~1e-6 after 15 steps (a
# reduction of ~0.4 per step at every size); the solid ATHENA-1 (526k unknowns, slender
# links a few elements thick) is still at 0.7 after 15 and 1e-4 after 200 (92 s), where the
# direct factor takes 22 s; the trial cost it 8 s.  1e-2 after 15 steps projects to under
# 75 steps for 1e-10 (the 2-elements-thick bar of tests/test_pmg.py: 2.5e-4, 41 steps).
PMG_TRIAL_ITERS = 15
PMG_TRIAL_RESIDUAL = 1e-2

# Single-precision factor memory over double, measured with MKL's own report (iparm 15–16)
# on a 3-D Laplacian of 27k unknowns: 29.0 / 47.2 MiB (analysis arrays stay integer)
SINGLE_FACTOR_SHARE = 0.62


def _have_pardiso() -> bool:
    try:
        from fem.solve.mkl_pardiso import locate_mkl_runtime

        locate_mkl_runtime()  # before pypardiso's import: it spares its search (1 s)
        import pypardiso  # noqa: F401
    except Exception:
        return False
    return True


@dataclass
class Factorization:
    """A factored (or preconditioned) SPD matrix; ``solve`` takes ``(n,)`` or ``(n, k)``."""

    method: str
    K: sp.csr_matrix
    info: dict = field(default_factory=dict)
    _impl: object = None
    _upper: sp.csr_matrix | None = None  # PARDISO keeps the upper triangle it factored

    def solve(
        self, b: np.ndarray, rtol: float | None = None, maxiter: int = 2000, refine: bool = True
    ) -> np.ndarray:
        """Solve for ``b`` ``(n,)`` or ``(n, k)``; ``rtol`` affects the CG paths (AMG, pmg),
        ``maxiter`` AMG-CG alone.

        ``refine=False`` skips the direct solvers' conditional iterative refinement, so
        that the operator is the same linear map on every call (Lanczos needs that: a step
        accepted on one call and not on the next perturbs it at 1e-8).
        """
        t = time.perf_counter()
        if self.method == "mixed":
            x = self._mixed(b)
        elif self.method == "pmg":
            x = self._pmg(b, self.info["rtol"] if rtol is None else rtol)
        elif self.method in ("pardiso", "superlu"):
            x = self._direct(b)
            # Iterative refinement (at most 3 steps) while the residual is above 1e-12, for
            # PARDISO's perturbed tiny pivots.  A step that does not cut the residual tenfold
            # stops it: the rest is rounding.  Measured on the solid robots it does not help
            # (ATHENA-2 stays at 5.7e-7: reference points on long lever arms make the matrix
            # ill-conditioned), so there it costs one extra solve.
            nb = np.maximum(np.linalg.norm(b, axis=0), 1e-300)
            rel = np.linalg.norm(b - self.K @ x, axis=0) / nb
            for _ in range(3 if refine else 0):
                if rel.max() <= 1e-12:
                    break
                dx = self._direct(b - self.K @ x)
                new = np.linalg.norm(b - self.K @ (x + dx), axis=0) / nb
                if new.max() >= 0.1 * rel.max():
                    if new.max() < rel.max():
                        x = x + dx
                    break
                x, rel = x + dx, new
                self.info["refinement_steps"] = self.info.get("refinement_steps", 0) + 1
        else:
            x = _amg_solve(self, b, self.info["rtol"] if rtol is None else rtol, maxiter)
        self.info["solve_s"] = self.info.get("solve_s", 0.0) + time.perf_counter() - t
        return x

    def _direct(self, b: np.ndarray) -> np.ndarray:
        return self._impl.solve(b)

    def coarse_inverse_step(self, weigh, k: int = 2, seed: int = 0) -> np.ndarray:
        """``pmg`` only: one inverse-iteration step on ``k`` random coarse vectors, in the
        coarse space (:meth:`fem.solve.pmg.TwoLevel.coarse_inverse_step`), ``(n, k)``."""
        Rc = np.random.default_rng(seed).standard_normal((self._impl.n_coarse, k))
        return self._impl.coarse_inverse_step(weigh, Rc)

    def _pmg(self, b: np.ndarray, rtol: float) -> np.ndarray:
        """CG preconditioned by the two-level cycle.

        Before the first solve, a trial of ``PMG_TRIAL_ITERS`` steps on one right-hand side
        checks the convergence rate; when the residual has not dropped below
        ``PMG_TRIAL_RESIDUAL``, or CG does not converge in ``PMG_MAXITER`` steps, the direct
        path (``auto`` without p-multigrid) solves instead, logged in ``info["fallback"]``.
        """
        x0 = None
        if "pmg_trial_residual" not in self.info:
            B = b[:, None] if b.ndim == 1 else b
            j = int(np.argmax(np.linalg.norm(B, axis=0)))
            x, trial_iters, _ = pcg(self.K, B[:, j], self._impl, rtol, PMG_TRIAL_ITERS)
            nb = max(float(np.linalg.norm(B[:, j])), 1e-300)
            rel = float(np.linalg.norm(B[:, j] - self.K @ x)) / nb
            self.info["pmg_trial_residual"] = rel
            if rel > PMG_TRIAL_RESIDUAL:
                return self._pmg_fallback(
                    b,
                    f"p-multigrid: relative residual {rel:.1e} after {PMG_TRIAL_ITERS} CG "
                    f"iterations (projects to more than 75 to converge); the TET4 coarse "
                    "space represents this model poorly (slender parts only a few elements "
                    "thick, where linear tetrahedra lock in bending?)",
                )
            x0 = self._impl(B)  # the block's start; the trial's column goes on from where it is
            x0[:, j] = x
        x, iters, ok = pcg(self.K, b, self._impl, rtol, PMG_MAXITER, x0=x0)
        if x0 is not None:
            iters += trial_iters
        self.info.setdefault("cg_iterations", []).append(iters)
        if ok:
            return x
        return self._pmg_fallback(
            b,
            f"p-multigrid: CG did not converge in {iters} iterations (a model the TET4 "
            "coarse space does not represent well)",
        )

    def _pmg_fallback(self, b: np.ndarray, why: str) -> np.ndarray:
        self._impl.free()
        m = choose(self.K, "auto")
        m = "pardiso" if m == "superlu" else m
        self.info["fallback"] = f"{why}; solved with {m} instead"
        t = time.perf_counter()
        f = factorize(self.K, m, rtol=self.info["rtol"])
        self.method, self._impl, self._upper = f.method, f._impl, f._upper
        self.info["factorize_s"] = self.info.get("factorize_s", 0.0) + time.perf_counter() - t
        self.info.update({k: v for k, v in f.info.items() if k != "factorize_s"})
        return self.solve(b)

    def _mixed(self, b: np.ndarray) -> np.ndarray:
        """CG in double precision preconditioned by the single-precision factor; on a
        stall, the double factorisation (logged in ``info["fallback"]``) solves instead."""
        x, iters, ok = pcg(self.K, b, self._impl.solve, MIXED_RTOL, MIXED_MAXITER)
        self.info.setdefault("cg_iterations", []).append(iters)
        if ok:
            return x
        self.info["fallback"] = (
            f"mixed precision: CG stalled after {iters} iterations (ill-conditioned model: "
            "mixed beams and solids, very soft springs?); refactorised in double precision"
        )
        self._impl.free()
        t = time.perf_counter()
        self._impl = _pardiso_factor(self._upper, single=False)
        self.method = "pardiso"
        self.info["factorize_s"] = self.info.get("factorize_s", 0.0) + time.perf_counter() - t
        self.info.update(self._impl.info)
        return self.solve(b)


def factorize(
    K: sp.csr_matrix,
    method: Method = "auto",
    near_null: np.ndarray | None = None,
    rtol: float = 1e-10,
    coarse: sp.csr_matrix | None = None,
    reuse: Factorization | None = None,
) -> Factorization:
    """Factorise (or set up AMG / p-multigrid for) the SPD matrix ``K`` ``(n, n)``.

    Args:
        near_null: ``(n, 6)`` rigid-body modes for AMG (ignored by direct solvers).
        rtol: relative residual for the iterative path.
        coarse: ``(n, n_coarse)`` p-multigrid prolongation (:func:`fem.solve.pmg.prolongation`);
            lets ``auto`` choose ``pmg``, and makes ``amg`` coarsen to it first.
        reuse: a PARDISO factorisation of a matrix of K's size, given up to this one: when
            K's pattern lies within the one it analysed (but for entries below
            ``REUSE_DROP_BELOW``), its ordering and symbolic factorisation serve K
            (numerical factorisation alone, in its memory: ``info["analysis_reused"]``);
            else it is freed first.  Newton's tangents.
    """
    K = sp.csr_matrix(K)
    m = choose(K, method, None if coarse is None else coarse.shape[1])
    t = time.perf_counter()
    f = Factorization(m, K, {"rtol": rtol})
    kept = None if reuse is None else reuse._impl
    if reuse is not None:
        reuse._impl = None  # given up: one factor in memory at a time
    upper = None
    if m in ("pardiso", "mixed"):
        upper = sp.triu(K, format="csr")
        upper.sort_indices()
    if m == "pardiso" and _is_double_pardiso(kept) and _refactorized(kept, upper):
        f._impl, f._upper = kept, upper
        f.info.update(kept.info)
        f.info["factorize_s"] = time.perf_counter() - t
        return f
    if kept is not None and hasattr(kept, "free"):
        kept.free()
    del kept  # its arrays (the analysed matrix's values) go before the new factor is made
    if m in ("pardiso", "mixed"):
        try:
            f._impl = _pardiso_factor(upper, single=m == "mixed")
        except SolverError as exc:
            if m != "mixed" or isinstance(exc, OutOfMemory):
                raise
            # a zero pivot in float32 (stiffness ratios beyond its 7 digits): double it is
            f.info["fallback"] = (
                f"mixed precision: the single-precision factorisation failed ({exc}); "
                "factorised in double precision"
            )
            f._impl = _pardiso_factor(upper, single=False)
            f.method = "pardiso"
        f._upper = upper
        f.info.update(f._impl.info)
    elif m == "pmg":
        from fem.solve.pmg import TwoLevel

        try:
            f._impl = TwoLevel(K, coarse)
        except OutOfMemory as exc:
            raise OutOfMemory(
                f"p-multigrid: the coarse factorisation ran out of memory ({exc})"
            ) from exc
        except SolverError as exc:  # a singular coarse matrix: a mechanism, diagnosed
            raise SolverError(f"p-multigrid coarse factorisation failed: {exc}") from exc
        f.info.update(
            coarse_unknowns=f._impl.n_coarse,
            coarse_setup_s=round(f._impl.setup_s, 3),
            coarse_factorize_s=round(f._impl.coarse_factor_s, 3),
        )
    elif m == "superlu":
        try:
            f._impl = spla.splu(
                K.tocsc(),
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError as exc:  # "Factor is exactly singular": a mechanism, diagnosed
            raise SolverError(f"SuperLU factorisation failed: {exc}") from exc
    elif m == "amg" and coarse is not None:
        from fem.solve.pmg import TwoLevel

        # TET10: the p-coarsening first, smoothed aggregation on the TET4 operator.  SA on
        # the quadratic matrix itself aggregates mid-edge and corner DOFs alike and converges
        # slowly (56 CG steps and 104 s at 1.06M unknowns, benchmarks/README.md)
        f._impl = TwoLevel(K, coarse, coarse_solver="amg", near_null=near_null)
        f.info.update(
            amg_hierarchy="p-multigrid (TET10 → TET4), then smoothed aggregation",
            coarse_unknowns=f._impl.n_coarse,
            amg_levels=len(f._impl.hierarchy.levels),
        )
    elif m == "amg":
        import pyamg

        f._impl = pyamg.smoothed_aggregation_solver(
            K, B=near_null, symmetry="hermitian", strength="symmetric", max_coarse=500
        )
        f.info["amg_hierarchy"] = "smoothed aggregation"
    else:
        raise SolverError(f"unknown solver {m!r}: use auto, pardiso, mixed, pmg, amg or superlu")
    f.info["factorize_s"] = time.perf_counter() - t
    return f


def _is_double_pardiso(impl) -> bool:
    from fem.solve.mkl_pardiso import PardisoSPD

    return isinstance(impl, PardisoSPD) and not impl.single


# Entries of a matrix outside the pattern of the analysis it reuses, at most this
# fraction of √(a_ii a_jj), are left out of its factorisation: rounding noise where a
# value cancels to exactly zero in one state and not in the next (the solid ATHENA-2's
# tangents: ~7,000 such entries of 37M, the largest 8e-16).  Four orders below what the
# direct solves resolve (their residual: 1e-12 at best), and the refinement in
# Factorization.solve, on the matrix itself, removes what is left.
REUSE_DROP_BELOW = 1e-12


def _refactorized(impl, upper: sp.csr_matrix) -> bool:
    try:
        return impl.refactorize(upper, drop_below=REUSE_DROP_BELOW)
    except OutOfMemory:
        raise
    except SolverError as exc:  # a zero pivot: not positive definite, as in phase 12
        raise SolverError(f"PARDISO factorisation failed: {exc}") from exc


def _amg_solve(f: Factorization, b: np.ndarray, rtol: float, maxiter: int) -> np.ndarray:
    from fem.solve.pmg import TwoLevel

    if isinstance(f._impl, TwoLevel):  # the p-multigrid → SA hierarchy: block CG
        x, iters, ok = pcg(f.K, b, f._impl, rtol, maxiter)
        if not ok:
            raise SolverError(f"AMG-CG did not converge in {iters} iterations")
        f.info.setdefault("cg_iterations", []).append(iters)
        return x
    M = f._impl.aspreconditioner(cycle="V")
    cols = b[:, None] if b.ndim == 1 else b
    out = np.empty_like(cols, dtype=float)
    iters = []
    for j in range(cols.shape[1]):  # one CG per load case (few)
        count = [0]

        def cb(_xk, count=count):
            count[0] += 1

        x, info = spla.cg(f.K, cols[:, j], rtol=rtol, atol=0.0, M=M, maxiter=maxiter, callback=cb)
        if info != 0:
            raise SolverError(f"AMG-CG did not converge in {count[0]} iterations (info={info})")
        out[:, j] = x
        iters.append(count[0])
    f.info.setdefault("cg_iterations", []).extend(iters)
    return out[:, 0] if b.ndim == 1 else out


MIXED_RTOL = 1e-12  # relative residual of the mixed path (a direct double solve: ~1e-15)
MIXED_MAXITER = 60  # a single-precision factor cuts the error ~1e-3 per step: ~5 expected


def _pardiso_factor(upper: sp.csr_matrix, single: bool):
    from fem.solve.mkl_pardiso import PardisoSPD

    try:
        return PardisoSPD(upper, single=single).factorize()
    except OutOfMemory as exc:
        raise OutOfMemory(
            f"PARDISO ran out of memory factorising {upper.shape[0]:,} unknowns in "
            f"{'single' if single else 'double'} precision ({exc}); give solver: mixed (half "
            "the factor memory) or amg (a third), or free memory"
        ) from exc
    except SolverError as exc:  # zero pivot (a mechanism): diagnosed by the caller
        raise SolverError(f"PARDISO factorisation failed: {exc}") from exc


def pcg(
    K: sp.spmatrix, b: np.ndarray, M, rtol: float, maxiter: int, x0: np.ndarray | None = None
) -> tuple[np.ndarray, int, bool]:
    """Preconditioned conjugate gradients on every column of ``b`` ``(n,)`` / ``(n, k)`` at
    once (one ``M`` call with k right-hand sides per step), from ``x0`` (default ``M(b)``).

    Columns that have converged (‖b − K x‖ ≤ rtol ‖b‖) stop moving.  Returns (x,
    iterations, all converged).
    """
    B = b[:, None] if b.ndim == 1 else b
    nb = np.maximum(np.linalg.norm(B, axis=0), 1e-300)
    X = (M(B) if x0 is None else np.array(x0, dtype=float)).reshape(B.shape)
    R = B - K @ X
    active = np.linalg.norm(R, axis=0) > rtol * nb
    it = 0
    if active.any():
        Z = M(R).reshape(B.shape)
        P = Z.copy()
        rz = np.einsum("ij,ij->j", R, Z)
        while active.any() and it < maxiter:
            it += 1
            KP = K @ P
            pkp = np.einsum("ij,ij->j", P, KP)
            alpha = np.where(active & (pkp > 0), rz / np.where(pkp > 0, pkp, 1.0), 0.0)
            X += alpha * P
            R -= alpha * KP
            active &= np.linalg.norm(R, axis=0) > rtol * nb
            if not active.any():
                break
            Z = M(R).reshape(B.shape)
            rz_new = np.einsum("ij,ij->j", R, Z)
            beta = np.where(active, rz_new / np.where(rz != 0, rz, 1.0), 0.0)
            P = Z + beta * P
            rz = rz_new
    x = X[:, 0] if b.ndim == 1 else X
    return x, it, not active.any()
