"""Sparse SPD back-ends agree: PARDISO, SuperLU and AMG-CG on a TET10 cantilever.

The reference is each back-end's own residual ‖K x − b‖/‖b‖ (computed here with the
matrix, not taken from the solver) and the other back-ends' answers.  Direct solvers
agree to ~1e-12; AMG-CG stops at a relative residual of 1e-10, and the error then
is at most cond(K) times that in the worst case, in practice ~1e-8 (measured below).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from helpers import material, rigid_modes

from fem.assembly import assemble_matrix
from fem.elements import solid
from fem.errors import MechanismError, SolverError
from fem.mesh.files import load_mesh
from fem.model import Model, NodalLoad, Part, Support
from fem.solve import solvers
from fem.solve.analysis import analyse

GEO = Path(__file__).resolve().parents[1] / "cases/verification/cantilever.geo"
MAT = material()


@pytest.fixture(scope="module")
def system():
    m = load_mesh(GEO, order=2, size=5.0)
    cells = m.cell_sets["beam"][1]
    pts = m.points
    n = pts.shape[0]
    dofs = (3 * cells[:, :, None] + np.arange(3)).reshape(cells.shape[0], -1)
    K = assemble_matrix(
        solid.stiffness(solid.geometry("tet10", pts[cells]), MAT.E, MAT.nu), dofs, 3 * n
    )
    fixed = np.zeros(3 * n, bool)
    fixed[(3 * m.node_sets["root"][:, None] + np.arange(3)).ravel()] = True
    free = np.nonzero(~fixed)[0]
    Kf = K[free][:, free].tocsr()
    tip = m.node_sets["tip"]
    b = np.zeros((3 * n, 3))
    for j in range(3):  # three load cases: unit tip force along x, y, z
        b[3 * tip + j, j] = 1.0 / tip.size
    B = rigid_modes(pts - pts.mean(axis=0))[free]
    return m, Kf, b[free], B


def backward_error(K, x, b):
    """Normwise backward error ‖K x − b‖ / (‖K‖ ‖x‖ + ‖b‖) per column (∞-norms)."""
    knorm = abs(K).sum(axis=1).max()
    r = np.abs(K @ x - b).max(axis=0)
    return r / (knorm * np.abs(x).max(axis=0) + np.abs(b).max(axis=0))


@pytest.mark.parametrize("method", ["pardiso", "mixed", "superlu", "amg"])
def test_multiple_rhs_residual_and_agreement(system, method):
    _, K, b, B = system
    ref = solvers.factorize(K, "superlu").solve(b)
    fac = solvers.factorize(K, method, near_null=B)
    assert fac.method == method
    x = fac.solve(b)  # (n, 3): one factorisation, three load cases
    assert x.shape == b.shape
    # A backward-stable direct solver leaves a backward error of a few ε (1e-14 allows
    # ~50 ε); CG stops at ‖r‖/‖b‖ = 1e-10, which is a larger backward error.
    be = backward_error(K, x, b).max()
    err = (np.abs(x - ref).max(axis=0) / np.abs(ref).max(axis=0)).max()
    print(f"{method}: backward error {be:.1e}, difference from SuperLU {err:.1e}")
    # mixed: CG stops at ‖r‖/‖b‖ = 1e-12 (≥ the backward error), in a few steps
    assert be < {"amg": 1e-11, "mixed": 1e-12}.get(method, 1e-14)
    # forward error ≲ cond(K) × backward error; cond ≈ 1e7 for this slender block
    assert err < 1e-8  # measured: pardiso 1e-11, amg 7e-12
    if method == "mixed":
        assert fac.info["precision"] == "single" and max(fac.info["cg_iterations"]) <= 10
    if method == "amg":
        assert len(fac.info["cg_iterations"]) == 3 and max(fac.info["cg_iterations"]) < 500
    # column-by-column solves give the same answer as the block solve
    x1 = fac.solve(b[:, 1])
    assert np.abs(x1 - x[:, 1]).max() <= 1e-8 * np.abs(x[:, 1]).max()


def test_auto_choice(system, monkeypatch):
    _, K, _, _ = system
    # a small system goes to SuperLU whatever the memory (its per-call cost is lowest) ...
    assert K.shape[0] < solvers.SMALL_SYSTEM
    monkeypatch.setattr(solvers, "available_memory", lambda: 1 << 20)
    assert solvers.choose(K, "auto") == "superlu"
    # ... a larger one (the size threshold lowered below K's) to PARDISO when its few-MB
    # factor fits in memory ...
    monkeypatch.setattr(solvers, "SMALL_SYSTEM", 10)
    assert solvers.estimate_factor_bytes(K) < 1 << 30
    monkeypatch.setattr(solvers, "available_memory", lambda: 64 << 30)
    assert solvers.choose(K, "auto") == "pardiso"
    # ... mixed precision when only the single-precision factor fits ...
    need = solvers.estimate_factor_bytes(K)
    monkeypatch.setattr(solvers, "available_memory", lambda: int(need / 0.8 * 0.8))
    assert solvers.choose(K, "auto") == "mixed"
    # ... iterative when neither fits
    monkeypatch.setattr(solvers, "available_memory", lambda: 1 << 20)
    assert solvers.choose(K, "auto") == "amg"
    assert solvers.choose(K, "superlu") == "superlu"
    with pytest.raises(SolverError, match="unknown solver"):
        solvers.factorize(K, "cholmod")


@pytest.mark.parametrize("method", ["superlu", "pardiso", "mixed", "amg"])
def test_unsupported_model_is_a_mechanism_not_a_solution(system, method):
    # A free-floating block: K has six rigid-body modes.  Every back-end may "solve" a
    # numerically singular system, so analyse must diagnose it instead of returning u.
    m, _, _, _ = system
    model = Model(
        m.points,
        (Part("beam", "tet10", m.cell_sets["beam"][1], MAT),),
        loads=(NodalLoad("P", m.node_sets["tip"], np.array([0, 0, -100.0, 0, 0, 0])),),
    )
    with pytest.raises(MechanismError, match="6 free motion"):
        analyse(model, solver=method)


def clamped(m) -> Model:
    """The cantilever clamped at its root with 100 N down at its tip."""
    return Model(
        m.points,
        (Part("beam", "tet10", m.cell_sets["beam"][1], MAT),),
        supports=(Support("root", m.node_sets["root"], (0, 1, 2), (0.0, 0.0, 0.0)),),
        loads=(NodalLoad("P", m.node_sets["tip"], np.array([0, 0, -100.0, 0, 0, 0])),),
    )


def test_analyse_gives_same_answer_with_every_backend(system):
    m, _, _, _ = system
    model = clamped(m)
    methods = ("pardiso", "mixed", "superlu", "amg")
    u = {s: analyse(model, solver=s).displacement for s in methods}
    scale = np.abs(u["superlu"]).max()
    assert np.abs(u["pardiso"] - u["superlu"]).max() < 1e-10 * scale
    # the target: mixed precision within 1e-8 of the double factorisation
    assert np.abs(u["mixed"] - u["pardiso"]).max() < 1e-8 * scale
    assert np.abs(u["amg"] - u["superlu"]).max() < 1e-6 * scale
    sol = analyse(model, solver="auto")
    assert sol.solver["method"] == "superlu"  # a small system (solvers.SMALL_SYSTEM)
    assert np.abs(sol.displacement - u["superlu"]).max() < 1e-6 * scale


@pytest.mark.parametrize(
    "ratio, why", [(1e3, None), (1e6, "CG stalled"), (1e12, "factorisation failed")]
)
def test_mixed_precision_falls_back_to_double_on_an_ill_conditioned_matrix(ratio, why):
    """A chain of 400 springs alternating 1 and ``ratio`` N/mm, grounded at one end, 1 N at
    the other: cond(K) ~ ratio · 200².  At 1e3 the float32 factor preconditions CG to
    1e-12 in a few steps; at 1e6 CG stalls (60 steps) and at 1e12 float32 hits a zero
    pivot: both times the double factorisation takes over by itself, with the reason in
    ``info["fallback"]``.  The answer is the closed form x_i = Σ_{j ≤ i} F / k_j, to the
    accuracy the conditioning allows (ε·cond: 1e-11 at 1e3, 1e-5 at 1e6; measured 1e-13,
    6e-8), and at 1e12 only the method is checked (ε·cond ~ 10)."""
    n = 400
    k = np.where(np.arange(n) % 2 == 0, 1.0, ratio)
    main = k + np.append(k[1:], 0.0)
    K = sp.diags([main, -k[1:], -k[1:]], [0, 1, -1], format="csr")  # node 0 grounded by k_0
    b = np.zeros(n)
    b[-1] = 1.0
    fac = solvers.factorize(K, "mixed")
    x = fac.solve(b)
    exact = np.cumsum(1.0 / k)
    if why is None:
        assert fac.method == "mixed" and "fallback" not in fac.info
        assert np.abs(x - exact).max() <= 1e-11 * exact.max()
    else:
        assert fac.method == "pardiso" and why in fac.info["fallback"]
        if ratio < 1e9:
            assert np.abs(x - exact).max() <= 1e-6 * exact.max()


def test_auto_moves_on_when_the_factor_does_not_fit(system, monkeypatch, capsys):
    """The factor estimate is ±30 %: when PARDISO runs out of memory after all, ``auto``
    takes the mixed path (then AMG-CG), says so, and the answer is the same; an explicit
    ``pardiso`` does not move on."""
    from fem.errors import OutOfMemory

    m, _, _, _ = system
    model = clamped(m)
    ref = analyse(model, solver="pardiso").displacement
    real = solvers._pardiso_factor

    def no_double(upper, single):
        if not single:
            raise OutOfMemory("PARDISO phase 12 failed: error -2 (not enough memory)")
        return real(upper, single)

    monkeypatch.setattr(solvers, "_pardiso_factor", no_double)
    monkeypatch.setattr(solvers, "SMALL_SYSTEM", 10)
    monkeypatch.setattr(solvers, "available_memory", lambda: 64 << 30)
    sol = analyse(model, solver="auto")
    assert sol.solver["method"] == "mixed"
    err = capsys.readouterr().err  # the warning says what happened and what comes next
    assert "not enough memory" in err and "trying mixed" in err
    assert np.abs(sol.displacement - ref).max() < 1e-8 * np.abs(ref).max()
    with pytest.raises(OutOfMemory):
        analyse(model, solver="pardiso")


def test_a_kept_pardiso_analysis_factorises_new_values_on_its_pattern(system):
    """Newton's tangents share a pattern: the numerical factorisation on the analysis in
    hand (phase 22) solves the new matrix as a fresh factorisation (phase 12) does.  The
    reference is the fresh factorisation's answer: the same ordering, so the same
    arithmetic (measured: 0 and 2e-16 apart); the old values' factor answers 4e4 times
    off, so 1e-9 leaves room for rounding amplified by cond(K) and none for a stale
    factor."""
    _, K, b, _ = system
    K = (0.5 * (K + K.T)).tocsr()  # the assembly keeps a few explicit zeros; a sum drops them
    rng = np.random.default_rng(3)

    def off(M, x):  # ‖x − M⁻¹ b‖ / ‖M⁻¹ b‖, M⁻¹ b from a fresh factorisation
        ref = solvers.factorize(M, "pardiso").solve(b, refine=False)
        return float(np.linalg.norm(x - ref) / np.linalg.norm(ref))

    # new values on the same pattern: K plus a symmetric positive perturbation of its entries
    D = K.copy()
    D.data = np.abs(D.data) * rng.uniform(0.0, 0.1, D.nnz)
    K2 = (K + 0.5 * (D + D.T) + sp.diags(np.asarray(abs(D).sum(axis=1)).ravel())).tocsr()
    K2.sort_indices()
    assert np.array_equal(K2.indices, K.indices)  # the same pattern
    f = solvers.factorize(K, "pardiso")
    x_old = f.solve(b, refine=False)
    g = solvers.factorize(K2, "pardiso", reuse=f)
    assert g.info["analysis_reused"] == 1 and f._impl is None  # the factor was handed over
    assert off(K2, x_old) > 1.0  # the test can tell the old factor from the new
    assert off(K2, g.solve(b, refine=False)) < 1e-9
    # a pattern within the analysed one (a block of off-diagonal entries dropped, as a
    # value that cancels to zero drops out of a sparse product): padded with zeros
    C = sp.triu(K2, 1).tocoo()
    drop = (C.row < K.shape[0] // 50) & (C.col > C.row + 10)  # (in 2 % of the rows)
    C = sp.csr_matrix((C.data[~drop], (C.row[~drop], C.col[~drop])), shape=K.shape)
    K3 = (C + C.T + sp.diags(2.0 * K2.diagonal())).tocsr()
    assert K3.nnz < K.nnz
    h = solvers.factorize(K3, "pardiso", reuse=g)
    assert h.info["analysis_reused"] == 2
    assert off(K3, h.solve(b, refine=False)) < 1e-9
    # entries outside it at rounding level (1e-17 √(a_ii a_jj)): left out, reused
    n = K.shape[0]
    far = 1e-17 * np.sqrt(K.diagonal()[0] * K.diagonal()[n - 1])
    N = (K + sp.csr_matrix(([far, far], ([0, n - 1], [n - 1, 0])), K.shape)).tocsr()
    q = solvers.factorize(N, "pardiso", reuse=h)
    assert q.info["analysis_reused"] == 3 and q.info["dropped_entries"] == 1
    assert off(N, q.solve(b, refine=False)) < 1e-9
    # an entry outside it that counts (1e-3 N/mm, 1e-9 of √(a_ii a_jj)): a fresh analysis
    E = (K + sp.csr_matrix(([1e-3, 1e-3], ([0, n - 1], [n - 1, 0])), K.shape)).tocsr()
    e = solvers.factorize(E, "pardiso", reuse=q)
    assert "analysis_reused" not in e.info and q._impl is None
    assert off(E, e.solve(b, refine=False)) < 1e-12


@pytest.mark.parametrize("seed", range(4))
def test_values_onto_an_analysed_pattern_against_entry_by_entry_lookup(seed, monkeypatch):
    """:func:`fem.solve.mkl_pardiso._onto_pattern` against a dictionary of the analysed
    pattern's (row, column) → position: every value lands on its entry, zeros elsewhere,
    and the entries outside come back (exact: no arithmetic)."""
    from fem.solve import mkl_pardiso

    monkeypatch.setattr(mkl_pardiso, "_MOST_ROWS_DIFFER", 1.0)
    rng = np.random.default_rng(seed)
    for _ in range(50):
        n = int(rng.integers(1, 30))
        A = sp.random(n, n, density=rng.uniform(0.0, 0.5), random_state=rng, format="csr")
        A.sort_indices()
        B = A.tolil()
        for _ in range(int(rng.integers(0, 6))):  # a few entries added or removed
            i, j = rng.integers(0, n, 2)
            B[i, j] = 0.0 if B[i, j] else rng.uniform(1.0, 2.0)
        B = B.tocsr()
        B.eliminate_zeros()
        B.sort_indices()
        B.data = rng.uniform(1.0, 2.0, B.nnz)
        a, rows, cols, vals = mkl_pardiso._onto_pattern(A.indptr, A.indices, B)
        at = {}
        for i in range(n):
            for q in range(A.indptr[i], A.indptr[i + 1]):
                at[i, int(A.indices[q])] = q
        ref, outside = np.zeros(A.nnz), []
        Bc = B.tocoo()
        for i, j, v in zip(Bc.row.tolist(), Bc.col.tolist(), Bc.data.tolist(), strict=True):
            if (i, j) in at:
                ref[at[i, j]] = v
            else:
                outside.append((i, j, v))
        assert np.array_equal(a, ref)
        assert sorted(zip(rows.tolist(), cols.tolist(), vals.tolist(), strict=True)) == sorted(
            outside
        )
