"""A thin binding of MKL PARDISO for real symmetric positive definite matrices (mtype 2),
in double or single precision.

pypardiso passes double-precision arrays only, so PARDISO's single-precision mode
(``iparm[27] = 1``: factor and solve in float32, half the factor memory) is out of its
reach; this module calls the same ``pardiso`` entry point of the MKL runtime that
pypardiso loads (so no other dependency), with zero-based CSR (``iparm[34] = 1``: no
index copies) of the upper triangle.

Phases (MKL reference, "pardiso"): 12 = analysis + numerical factorisation, 22 =
numerical factorisation alone on the analysis in hand (the same ia / ja), 33 = solve
with iterative refinement, −1 = release all memory.  ``iparm`` entries used (0-based):
0 = 1 (not the defaults), 1 = ordering (2: METIS nested dissection, 3: parallel METIS),
7 = iterative refinement steps, 9 = pivot perturbation 10^−k, 13 = perturbed pivots
(out), 14–16 = peak memory of analysis / factorisation / solve in KiB (out), 17 = nnz of
the factor (out, when set to −1 on input), 21 / 22 = positive / negative pivots (out),
26 = matrix checker, 27 = single precision, 34 = zero-based indexing, 36 = factor storage
(−80: variable block rows).
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from fem.errors import OutOfMemory, SolverError

_P = ctypes.POINTER
_I32 = ctypes.c_int32

# PARDISO error codes (MKL reference)
_ERRORS = {
    -1: "input inconsistent",
    -2: "not enough memory",
    -3: "reordering problem",
    -4: "zero pivot, numerical factorisation or iterative refinement problem",
    -5: "unclassified (internal) error",
    -6: "reordering failed",
    -7: "diagonal matrix is singular",
    -8: "32-bit integer overflow problem",
    -9: "not enough memory for out-of-core",
    -10: "error opening out-of-core files",
    -11: "read/write error with out-of-core files",
    -12: "wrong version of pardiso_64",
}


def locate_mkl_runtime() -> None:
    """Point pypardiso at the MKL runtime of the installed ``mkl`` wheel
    (``PYPARDISO_MKL_RT``), unless it is set already.

    Without it pypardiso, failing ``ctypes.util.find_library`` (the wheel's ``lib/`` is not
    on the loader's path), globs ``sys.prefix/lib*/**`` recursively, i.e. all of
    site-packages, for every solver object it makes, one of them on import: measured 1.0 s
    of a 220k-DOF ``fem.run`` of 11 s. The wheel's own file list names the library at
    once.  Nothing is set when the wheel is absent (pypardiso then searches as before).
    """
    if "PYPARDISO_MKL_RT" in os.environ:
        return
    try:
        files = importlib.metadata.files("mkl") or []
    except importlib.metadata.PackageNotFoundError:
        return
    for f in files:
        # libmkl_rt.so.3 (Linux), mkl_rt.2.dll (Windows), libmkl_rt.2.dylib (macOS)
        if re.fullmatch(r"(lib)?mkl_rt[.\d]*\.(so|dll|dylib)[.\d]*", f.name):
            path = Path(f.locate()).resolve()
            if path.is_file():
                os.environ["PYPARDISO_MKL_RT"] = str(path)
                return


def _library() -> ctypes.CDLL:
    """The MKL runtime pypardiso finds (``PYPARDISO_MKL_RT`` skips its search)."""
    locate_mkl_runtime()
    path = os.environ.get("PYPARDISO_MKL_RT")
    if path is None:
        import pypardiso

        lib = pypardiso.PyPardisoSolver(mtype=2).libmkl
        os.environ.setdefault("PYPARDISO_MKL_RT", lib._name)
        return lib
    return ctypes.CDLL(path)


_FN = None


def _pardiso():
    global _FN
    if _FN is None:
        fn = _library().pardiso
        fn.restype = None
        fn.argtypes = [
            _P(ctypes.c_int64),  # pt (64 handles)
            _P(_I32),  # maxfct
            _P(_I32),  # mnum
            _P(_I32),  # mtype
            _P(_I32),  # phase
            _P(_I32),  # n
            ctypes.c_void_p,  # a (float64 or float32)
            _P(_I32),  # ia
            _P(_I32),  # ja
            _P(_I32),  # perm
            _P(_I32),  # nrhs
            _P(_I32),  # iparm
            _P(_I32),  # msglvl
            ctypes.c_void_p,  # b
            ctypes.c_void_p,  # x
            _P(_I32),  # error
        ]
        _FN = fn
    return _FN


@dataclass
class PardisoSPD:
    """PARDISO factorisation of an SPD matrix from its upper triangle.

    Attributes:
        upper: ``(n, n)`` CSR upper triangle with sorted indices (kept: PARDISO reads it
            in every solve).
        single: factor and solve in float32 (``iparm[27] = 1``).
        ordering: ``iparm[1]``: 2 METIS nested dissection, 3 its parallel version.
        options: further ``{iparm index (0-based): value}`` (benchmarks: e.g. 23 two-level
            factorisation, 36 block storage), applied last.
        info: after :meth:`factorize`: ``factor_blocks`` (VBSR) or ``nnz_factor``,
            ``peak_analysis_kib``,
            ``peak_factor_kib``, ``perturbed_pivots``, ``negative_pivots``.
    """

    upper: sp.csr_matrix
    single: bool = False
    ordering: int = 2
    options: dict[int, int] = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        u = self.upper
        if u.shape[0] != u.shape[1]:
            raise ValueError(f"matrix must be square, got {u.shape}")
        if not u.has_sorted_indices:
            u.sort_indices()
        if u.nnz >= 2**31:
            raise SolverError(
                f"the matrix has {u.nnz:,} stored entries: beyond PARDISO's 32-bit indices"
            )
        self._dtype = np.float32 if self.single else np.float64
        self._a = np.ascontiguousarray(u.data, dtype=self._dtype)
        self._ia = np.ascontiguousarray(u.indptr, dtype=np.int32)
        self._ja = np.ascontiguousarray(u.indices, dtype=np.int32)
        self._pt = np.zeros(64, np.int64)
        self._iparm = np.zeros(64, np.int32)
        ip = self._iparm
        ip[0] = 1  # own values below, the rest MKL's defaults (zeros)
        ip[1] = self.ordering
        ip[7] = 0  # no iterative refinement inside: callers refine in double precision
        ip[9] = 6 if self.single else 8  # pivot perturbation 1e-6 / 1e-8 (MKL's SPD default)
        ip[17] = -1  # report nnz(L)
        ip[26] = 0
        ip[27] = 1 if self.single else 0
        ip[34] = 1  # zero-based ia / ja
        # factor storage: plain (iparm[36] = 0).  Variable block storage (−80) was 12 %
        # faster on the 306k-DOF TET10 cantilever (benchmarks/README.md) but ran out of
        # memory on the solid ATHENA-1 (526k unknowns, dense coupling blocks: > 20 GiB,
        # where plain storage needs a 3.4 GiB factor), so it is an option, not the default
        ip[36] = 0
        for k, v in self.options.items():
            ip[k] = v
        self._factored = False

    @property
    def n(self) -> int:
        return self.upper.shape[0]

    def _call(self, phase: int, b: np.ndarray | None = None, x: np.ndarray | None = None) -> None:
        nrhs = 1 if b is None or b.ndim == 1 else b.shape[1]
        err = _I32(0)
        dummy = np.zeros(1, self._dtype)
        _pardiso()(
            self._pt.ctypes.data_as(_P(ctypes.c_int64)),
            ctypes.byref(_I32(1)),
            ctypes.byref(_I32(1)),
            ctypes.byref(_I32(2)),
            ctypes.byref(_I32(phase)),
            ctypes.byref(_I32(self.n)),
            self._a.ctypes.data,
            self._ia.ctypes.data_as(_P(_I32)),
            self._ja.ctypes.data_as(_P(_I32)),
            np.zeros(1, np.int32).ctypes.data_as(_P(_I32)),
            ctypes.byref(_I32(nrhs)),
            self._iparm.ctypes.data_as(_P(_I32)),
            ctypes.byref(_I32(0)),
            (dummy if b is None else b).ctypes.data,
            (dummy if x is None else x).ctypes.data,
            ctypes.byref(err),
        )
        if err.value != 0:
            what = _ERRORS.get(err.value, "unknown error")
            kind = OutOfMemory if err.value in (-2, -9) else SolverError
            raise kind(f"PARDISO phase {phase} failed: error {err.value} ({what})")

    def factorize(self) -> PardisoSPD:
        """Analysis and numerical factorisation (phase 12)."""
        self._call(12)
        ip = self._iparm
        self._factored = True
        # iparm[17] counts the factor's entries, or its blocks under VBSR (iparm[36] < 0)
        size_key = "factor_blocks" if ip[36] < 0 else "nnz_factor"
        self.info.update(
            **{size_key: int(ip[17])},
            peak_analysis_kib=int(ip[14]),
            peak_factor_kib=int(ip[15] + ip[16]),
            perturbed_pivots=int(ip[13]),
            negative_pivots=int(ip[22]),
            precision="single" if self.single else "double",
        )
        return self

    def refactorize(self, upper: sp.csr_matrix, drop_below: float = 0.0) -> bool:
        """Factorise new values on the analysis in hand (phase 22: no ordering, no
        symbolic factorisation) when ``upper``'s pattern lies within the analysed one; the
        analysed entries ``upper`` lacks become explicit zeros.  Entries outside it with
        ``|a_ij| ≤ drop_below √(a_ii a_jj)`` are left out (``info["dropped_entries"]``,
        ``info["dropped_max"]``: the largest such ratio).  Returns False, changing
        nothing, when others are outside (the caller then factorises afresh).

        Why: the tangents of a Newton iteration share one pattern but for rounding noise
        (entries that cancel to exactly zero in one state and not in the next), and the
        analysis is about half of a factorisation (the solid ATHENA-2's reduced tangent,
        433k unknowns: 7 s of 15 s).  ``upper`` ``(n, n)`` CSR upper triangle.
        """
        if not self._factored or upper.shape != self.upper.shape:
            return False
        if not upper.has_sorted_indices:
            upper.sort_indices()
        dropped, worst = 0, 0.0
        if np.array_equal(upper.indptr, self._ia) and np.array_equal(upper.indices, self._ja):
            a = upper.data
        else:
            onto = _onto_pattern(self._ia, self._ja, upper)
            if onto is None:
                return False
            a, rows, cols, vals = onto
            if vals.size:
                d = np.abs(upper.diagonal())
                ratio = np.abs(vals) / np.maximum(np.sqrt(d[rows] * d[cols]), 1e-300)
                worst = float(ratio.max())
                if not worst <= drop_below:
                    return False
                dropped = int(vals.size)
        a = np.ascontiguousarray(a, dtype=self._dtype)
        self._a, self.upper = a, upper
        self._call(22)
        ip = self._iparm
        self.info.update(
            peak_factor_kib=int(ip[15] + ip[16]),
            perturbed_pivots=int(ip[13]),
            negative_pivots=int(ip[22]),
            analysis_reused=self.info.get("analysis_reused", 0) + 1,
            dropped_entries=dropped,
            dropped_max=worst,
        )
        return True

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``K⁻¹ b`` for ``b`` ``(n,)`` or ``(n, k)`` (float64 in and out; float32 inside in
        single precision)."""
        if not self._factored:
            raise RuntimeError("factorize() first")
        bb = np.asfortranarray(b, dtype=self._dtype)
        x = np.zeros_like(bb)
        self._call(33, bb, x)
        return np.ascontiguousarray(x, dtype=np.float64)

    def free(self) -> None:
        """Release PARDISO's memory (phase −1); safe to call twice."""
        if self._factored:
            self._call(-1)
            self._factored = False

    def __del__(self) -> None:
        try:
            self.free()
        except Exception:  # at interpreter exit the library may be gone already
            pass


# Newton's tangents differ in a few rows (the solid ATHENA-2: 1,684 of 433k); beyond this
# share the pattern has changed and a fresh analysis is due anyway
_MOST_ROWS_DIFFER = 0.05


def _onto_pattern(ia: np.ndarray, ja: np.ndarray, m: sp.csr_matrix):
    """``m``'s values on the sorted CSR pattern ``(ia, ja)``, ``(ja.size,)``, zeros where
    ``m`` has no entry, and ``m``'s entries outside that pattern as (rows, columns,
    values); None when more than ``_MOST_ROWS_DIFFER`` of the rows differ.

    Rows with the same columns in both are copied slice by slice (runs of them between
    differing rows: one memory copy each); the differing rows are those whose counts
    differ or whose columns do (compared entry by entry within the runs of equal
    counts, where the entries align), and their entries are matched by a search of
    their keys.
    """
    n = ia.size - 1
    a = np.zeros(ja.size, m.data.dtype)
    cnt_new, cnt_old = np.diff(m.indptr), np.diff(ia)
    empty = np.zeros(0, np.int64)

    def runs(differ):  # the runs of rows not flagged: [starts[i], ends[i])
        edge = np.flatnonzero(np.diff(np.concatenate([[1], differ.view(np.int8), [1]])))
        return edge[0::2].tolist(), edge[1::2].tolist()

    # within a run of rows with equal counts the entries align: compare them directly
    differ = cnt_new != cnt_old
    bad = [empty]
    for r0, r1 in zip(*runs(differ), strict=True):
        lo, hi = int(ia[r0]), int(ia[r1])
        neq = ja[lo:hi] != m.indices[m.indptr[r0] : m.indptr[r1]]
        if neq.any():
            bad.append(np.searchsorted(ia, lo + np.flatnonzero(neq), side="right") - 1)
    differ[np.concatenate(bad)] = True
    if differ.sum() > _MOST_ROWS_DIFFER * max(n, 1):
        return None
    starts, ends = runs(differ)
    for r0, r1 in zip(starts, ends, strict=True):
        a[ia[r0] : ia[r1]] = m.data[m.indptr[r0] : m.indptr[r1]]
    rows = np.flatnonzero(differ)
    if rows.size == 0:
        return a, empty, empty, np.zeros(0)

    def entries(ptr, r):  # the positions of rows r's entries, and their rows
        c = np.diff(ptr)[r]
        at = np.repeat(ptr[r] - np.concatenate([[0], np.cumsum(c)[:-1]]), c)
        return at + np.arange(c.sum()), np.repeat(r, c)

    old_at, old_r = entries(ia, rows)
    new_at, new_r = entries(m.indptr, rows)
    have = old_r * n + ja[old_at]  # sorted: rows ascending, columns within
    want = new_r * n + m.indices[new_at]
    p = np.minimum(np.searchsorted(have, want), max(have.size - 1, 0))
    found = have[p] == want if have.size else np.zeros(want.size, bool)
    a[old_at[p[found]]] = m.data[new_at[found]]
    out = new_at[~found]
    return a, new_r[~found], m.indices[out], m.data[out]
