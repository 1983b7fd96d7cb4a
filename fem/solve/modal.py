"""Natural frequencies and mode shapes: ``K φ = ω² M φ`` on the constrained model.

:func:`frequencies` assembles K (:func:`fem.solve.analysis.assemble`) and the consistent
mass M (:func:`fem.elements.mass.mass_matrix`, point masses included), eliminates the
constraints as the static step does (``u = T ū``; prescribed values ``g`` play no part in
the free vibration about the reference state) and solves the reduced pencil
``(Kr, Mr) = (Tᵀ K T, Tᵀ M T)`` by shift-invert Lanczos (ARPACK through
``scipy.sparse.linalg.eigsh``, mode 3) whose operator ``(Kr − σ Mr)⁻¹`` is a
factorisation from :func:`fem.solve.solvers.factorize`, the static step's solvers.

Units: with mm, N, tonne, s, ``N = tonne·mm/s²`` and ``K/M`` is in s⁻² directly, so
``f = √λ / 2π`` Hz with no conversion factor.

Shift: ``σ = 0`` when the model is supported (the static factorisation of Kr); when it
has rigid-body or mechanism modes, ``Kr`` is singular and ``σ = −FREE_SHIFT · median
(Kr_ii / Mr_ii)`` < 0 (``Kr + |σ| Mr`` is positive definite), so the zero modes come out
as eigenvalues ≈ 0; a second Lanczos run on the same factorisation, with them deflated,
gives the elastic modes to round-off (:func:`_deflated`).  Zero modes are rotated onto the
rigid motions they contain, described one by one (part, axis, joint:
:func:`fem.solve.mechanism.describe_mode`), and the model's mechanism diagnosis
(:func:`fem.solve.mechanism.diagnose`) is kept as text, never raised.

Effective mass: ``Γ_d = (T φ)ᵀ M r_d`` with the rigid motion ``r_d`` of the *whole*
model, supported DOFs included: the base-excitation load of a consistent mass, which
couples the free DOFs to the supported ones (CalculiX's ``φᵀ M_ff r_f`` leaves that
coupling out; lumped masses make the two equal).  Over all modes of a supported model the
fractions sum to the M-projection of the rigid motion on the admissible motions (≤ 1).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.constraints.elimination import Elimination, eliminate
from fem.dofs import DofMap
from fem.elements.mass import PointMass, mass_matrix
from fem.errors import InputError, MechanismError, SolverError
from fem.model import Model
from fem.progress import Timer, null_timer
from fem.solve import mechanism, solvers
from fem.solve.analysis import assemble, build_dofmap, reduce_matrix, reduced_rigid_modes

#: ``σ = −FREE_SHIFT · median(Kr_ii / Mr_ii)`` for models with zero modes.  The median
#: diagonal ratio is a typical element frequency², far above the lowest modes, so
#: |σ| stays below the first elastic eigenvalue of any part that the static step accepts
#: (the mechanism test's shift is the same 1e-9 of its own metric, and well-posed parts
#: measure ≥ 1e-10 there): the zero modes dominate the operator and converge first, and
#: the elastic ones keep the separation they have at σ = 0 (a |σ| above λ_1 would
#: cluster them).  ``Kr + |σ| Mr`` has a condition number of about 1e9–1e11, harmless to
#: the zero modes; the elastic ones are recomputed with the zero modes deflated.
FREE_SHIFT = 1e-9

#: Mode residual ``‖Kr φ − λ Mr φ‖ / ‖Kr φ‖`` above which the solve is a SolverError
#: (the static step's self-check tolerance; see also :data:`FLOOR_FACTOR`).
RESIDUAL_TOLERANCE = 1e-6

#: A mode fails only when its residual is also this many times its rounding floor
#: (:func:`_residuals`): on slender, finely meshed models the floor itself approaches 1e-6.
FLOOR_FACTOR = 100.0

#: Reduced systems at most this large (or asked for nearly all their modes) are solved
#: densely (``scipy.linalg.eigh`` on the shifted pencil); ARPACK needs k < n.
DENSE_LIMIT = 60

#: Column labels of ``participation`` and ``effective_mass``: translations, then
#: rotations about axes through the centre of mass.
DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class ModalSolution:
    """Natural frequencies and mode shapes of a model (modes ascending in frequency).

    Attributes:
        eigenvalues: ``(k,)`` λ = ω², s⁻² (zero modes: round-off, possibly < 0).
        frequencies_hz: ``(k,)`` ``√max(λ, 0) / 2π``, Hz.
        vectors: ``(n_dofs, k)`` mass-normalised mode vectors ``u = T φ`` (``φᵀ Mr φ = 1``),
            mm and rad per √tonne; the sign makes the largest component positive.
        modes: ``(k, n_nodes, 6)`` the same per node [ux uy uz rx ry rz], NaN where a node
            has no such DOF (rotations of solid-only nodes), like ``Solution.displacement``.
        zero_modes: ``(k,)`` True for rigid-body / mechanism modes (see :func:`is_zero_mode`).
        descriptions: ``(k,)`` what each zero mode moves (part, axis, joint), "" otherwise.
        mechanism: the diagnosis of the model's free motions (the ``MechanismError`` text
            the static step would raise), or None for a supported model.
        participation: ``(k, 6)`` ``Γ = φᵀ Tᵀ M r_d`` for unit rigid motions ``r_d`` of the
            whole model along x, y, z and about the axes x, y, z through the centre of mass
            (:data:`DIRECTIONS`); √tonne and √tonne·mm.
        effective_mass: ``(k, 6)`` Γ², tonne (translations) and tonne·mm² (rotations).
        effective_mass_fraction: ``(k, 6)`` effective mass over the model's total
            (``rigid_mass`` diagonal), so the columns of all modes of a free model sum to 1.
        total_mass: tonne.
        centre_of_mass: ``(3,)`` mm.
        rigid_mass: ``(6, 6)`` ``Rᵀ M R`` of the rigid motions above: the total mass on the
            translations and the inertia tensor about the centre of mass, tonne, tonne·mm².
        residuals: ``(k,)`` ``‖Kr φ − λ Mr φ‖ / ‖Kr φ‖`` (zero modes: the normwise backward
            error, see :func:`_residuals`).
        shift: σ, s⁻².
        solver: back-end, shift-invert solves, dense or ARPACK, tolerance.
        timings: seconds per stage.
    """

    model: Model
    dofmap: DofMap
    elimination: Elimination
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    vectors: np.ndarray
    modes: np.ndarray
    zero_modes: np.ndarray
    descriptions: tuple[str, ...]
    mechanism: str | None
    participation: np.ndarray
    effective_mass: np.ndarray
    effective_mass_fraction: np.ndarray
    total_mass: float
    centre_of_mass: np.ndarray
    rigid_mass: np.ndarray
    residuals: np.ndarray
    shift: float
    solver: dict
    timings: dict


def frequencies(
    model: Model,
    n_modes: int,
    point_masses: Sequence[PointMass] = (),
    solver: solvers.Method = "auto",
    shift: float | None = None,
    timer: Timer | None = None,
    solid_mass_degree: int | None = None,
    rtol: float = 1e-10,
) -> ModalSolution:
    """The ``n_modes`` lowest natural frequencies and mode shapes of ``model``.

    Args:
        n_modes: how many modes (the lowest, or the nearest to ``shift``).
        point_masses: concentrated masses and rotary inertias (:class:`PointMass`), added
            to the model's own (:attr:`fem.model.Model.point_masses`).
        solver: ``auto``, ``pardiso``, ``mixed``, ``superlu`` or ``amg``, as the static step.
        shift: σ in s⁻² (``(2π f)²``) to find the modes nearest to it; None: 0 for a
            supported model, a small negative shift when it has zero modes.  A positive
            shift makes ``Kr − σ Mr`` indefinite; it is factorised by SuperLU with
            partial pivoting.
        solid_mass_degree: quadrature degree of the solid mass (None = exact;
            2 = CalculiX's C3D10 rule, see :func:`fem.elements.mass.element_mass`).
        rtol: relative residual of the AMG-CG inner solves.

    Raises:
        InputError: ``n_modes`` < 1, every DOF constrained, a bad point mass.
        MechanismError: a free unknown that has no mass either (nothing to vibrate).
        SolverError: a mode's residual above ``RESIDUAL_TOLERANCE``.
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, int | np.integer) or n_modes < 1:
        raise InputError(f"n_modes must be a positive integer, got {n_modes!r}", "frequency step")
    timer = timer or null_timer()
    dm = build_dofmap(model)
    with timer.stage("assemble", f"stiffness and mass, {dm.n_dofs:,} DOFs"):
        K, _ = assemble(model, dm, timer)
        M = mass_matrix(model, dm, point_masses, solid_mass_degree)
    with timer.stage("constraints"):
        el = eliminate(model, dm)
        Kr, Mr = reduce_matrix(K, el), reduce_matrix(M, el)
    n = Kr.shape[0]
    if n == 0:
        raise InputError("every DOF is constrained: nothing vibrates", "frequency step")
    D = mechanism.energy_weights(K, dm, model.points)
    with timer.stage("factorize", f"{n:,} unknowns"):
        sigma, fac, diagnosis = _shift_and_factor(model, dm, el, K, Kr, Mr, D, solver, shift, rtol)
    with timer.stage("eigensolve", f"{n_modes} modes, σ = {sigma:.3g} s⁻²"):
        lam, phi, info = _eigensolve(Kr, Mr, fac, sigma, n_modes)
        zero = is_zero_mode(K, el.T, D, phi)
        dense = info["eigensolver"].startswith("dense")  # accurate as it is: no rerun
        if diagnosis is not None and shift is None and zero.any() and not zero.all() and not dense:
            lam, phi, zero, info = _deflated(Kr, Mr, fac, sigma, n_modes, lam, phi, zero, info)
    with timer.stage("recover"):
        if zero.any() and diagnosis is None:
            diagnosis = _diagnosis(model, dm, el, K, Kr, D)
        out = _results(model, dm, el, M, Kr, Mr, lam, phi, zero)
    base = max(RESIDUAL_TOLERANCE, 10 * rtol) if fac.method == "amg" else RESIDUAL_TOLERANCE
    tol = np.maximum(base, FLOOR_FACTOR * out["floor"])
    res = out["residuals"]
    if not np.all(res < tol):
        bad = np.nonzero(~(res < tol))[0]
        raise SolverError(
            f"frequency step: mode(s) {(bad + 1).tolist()} have residual "
            f"‖Kφ − λMφ‖/‖Kφ‖ = {res[bad].max():.2e} (should be < {tol[bad].max():.1e}); the "
            "model is probably ill-conditioned — check for near-mechanisms or try solver: pardiso"
        )
    info.update(method=fac.method, tolerance=tol.tolist(), residual_floor=out.pop("floor").tolist())
    return ModalSolution(
        model=model,
        dofmap=dm,
        elimination=el,
        zero_modes=zero,
        mechanism=diagnosis,
        shift=float(sigma),
        solver=info,
        timings=dict(timer.timings),
        **out,
    )


def _results(model, dm, el, M, Kr, Mr, lam, phi, zero) -> dict:
    """The :class:`ModalSolution` fields computed from the eigenpairs: normalised and
    aligned modes, node arrays, participation, effective masses, mass properties, residuals
    (and their rounding floor, ``floor``)."""
    centre, R = _rigid_motions_about_centre(M, dm, model.points)
    MR = M @ R
    rigid = R.T @ MR
    phi = _normalise(phi, Mr, el.T)
    if zero.sum() > 1:
        phi0 = phi[:, zero]
        phi[:, zero] = _align_zero_modes(phi0, (el.T @ phi0).T @ MR, rigid)
        phi = _normalise(phi, Mr, el.T)
        lam[zero] = np.einsum("ik,ik->k", phi[:, zero], Kr @ phi[:, zero])  # Rayleigh
    res, floor = _residuals(Kr, Mr, lam, phi, zero)
    vectors = el.T @ phi
    gamma = vectors.T @ MR  # (k, 6)
    eff = gamma**2
    total = np.diag(rigid)
    node, comp = dm.node_of_dof()
    modes = np.full((phi.shape[1], dm.n_nodes, 6), np.nan)
    modes[:, node, comp] = vectors[: node.size].T
    return {
        "eigenvalues": lam,
        "frequencies_hz": np.sqrt(np.maximum(lam, 0.0)) / (2.0 * np.pi),
        "vectors": vectors,
        "modes": modes,
        "descriptions": tuple(
            mechanism.describe_mode(model, dm, el, phi[:, j]) if zero[j] else ""
            for j in range(phi.shape[1])
        ),
        "participation": gamma,
        "effective_mass": eff,
        "effective_mass_fraction": np.divide(eff, total, out=np.zeros_like(eff), where=total > 0),
        "total_mass": float(rigid[0, 0]),
        "centre_of_mass": centre,
        "rigid_mass": rigid,
        "residuals": res,
        "floor": floor,
    }


# --- shift and factorisation ---------------------------------------------------------


def _shift_and_factor(model, dm, el, K, Kr, Mr, D, solver, shift, rtol):
    """(σ, factorisation of ``Kr − σ Mr``, diagnosis text or None).

    Without ``shift``: the structure check and an inverse-iteration probe on the
    factorisation of ``Kr`` (as the static step) decide whether the model has zero modes;
    if so the factorisation is redone at the negative shift of :data:`FREE_SHIFT`.
    """
    diagnosis = None
    try:
        mechanism.check_structure(model, dm, el, Kr, K=K, D=D)
    except MechanismError as exc:
        diagnosis = str(exc)
    B = None  # AMG wants the rigid-body modes as near-null space, as in statics
    if solvers.choose(Kr, solver) == "amg":
        B = reduced_rigid_modes(dm, el, model.points)
    if shift is not None:
        return float(shift), _factor(Kr - shift * Mr, solver, rtol, B, shift > 0), diagnosis
    if diagnosis is None:
        try:
            fac = _factor(Kr, solver, rtol, B)
            if not _probe_finds_mechanism(K, el.T, D, fac):
                return 0.0, fac, None
        except SolverError:
            pass
        diagnosis = _diagnosis(model, dm, el, K, Kr, D)
    sigma = -free_shift(Kr, Mr)
    own_weight = el.T.multiply(el.T).T @ D  # an unknown's weight in the pencil (statics)
    massless_free = (Kr.diagonal() <= 1e-14 * own_weight) & (Mr.diagonal() <= 0)
    try:
        if massless_free.any():
            raise SolverError(f"{int(massless_free.sum())} unknown(s) with no stiffness or mass")
        fac = _factor(Kr - sigma * Mr, solver, rtol, B)
    except SolverError:
        raise MechanismError(
            "the model has free motions and some of them carry no mass, so they have no "
            f"frequency: {diagnosis or 'see the mechanism check'}",
            "frequency step",
            "support or connect the massless part (a reference point with no coupling), or "
            "give it a point mass",
        ) from None
    return sigma, fac, diagnosis


def _factor(A: sp.spmatrix, solver, rtol: float, near_null=None, indefinite: bool = False):
    """Factorise ``A``; an indefinite one (positive shift) with SuperLU's partial pivoting."""
    A = sp.csr_matrix(A)
    A.sort_indices()
    if not indefinite:
        return solvers.factorize(A, solvers.choose(A, solver), near_null=near_null, rtol=rtol)
    f = solvers.Factorization("superlu", A, {"rtol": rtol, "pivoting": "partial"})
    t = time.perf_counter()
    try:
        f._impl = spla.splu(A.tocsc())
    except RuntimeError as exc:
        raise SolverError(f"SuperLU factorisation of K − σM failed: {exc}") from exc
    f.info["factorize_s"] = time.perf_counter() - t
    return f


def _probe_finds_mechanism(K, T, D, fac) -> bool:
    """One inverse-iteration step on two random probes (the static step's test): the
    smallest Rayleigh–Ritz value of ``(Kr, Tᵀ D T)`` below ``MECHANISM_RATIO``."""
    R = np.random.default_rng(0).standard_normal((T.shape[1], 2))
    Z = fac.solve(T.T @ (D[:, None] * (T @ R)))
    if not np.isfinite(Z).all():
        return True
    w = mechanism.ritz(K, T, D, Z)[0]
    return bool(w.size == 0 or w[0] < mechanism.MECHANISM_RATIO)


def _diagnosis(model, dm, el, K, Kr, D) -> str:
    """The mechanism description the static step would raise, as text."""
    try:
        mechanism.diagnose(model, dm, el, K, Kr, D)
    except MechanismError as exc:
        return str(exc)
    return "zero-frequency modes found, but the mechanism diagnosis names none"


def free_shift(Kr: sp.spmatrix, Mr: sp.spmatrix) -> float:
    """``FREE_SHIFT · median(Kr_ii / Mr_ii)`` over unknowns with stiffness and mass, s⁻²."""
    k, m = Kr.diagonal(), Mr.diagonal()
    ok = (k > 0) & (m > 0)
    typical = float(np.median(k[ok] / m[ok])) if ok.any() else 1.0
    return FREE_SHIFT * typical


# --- eigensolution -------------------------------------------------------------------


def _eigensolve(
    Kr, Mr, fac, sigma: float, k: int, deflate: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Eigenpairs ``(λ (k,), φ (n, k))`` of ``(Kr, Mr)`` nearest σ, ascending.

    ARPACK mode 3 (``OPinv = (Kr − σ Mr)⁻¹`` from ``fac``, M-inner products) with a fixed
    start vector, so runs are reproducible; tiny systems densely: ``eigh(Mr, Kr − σMr)``
    gives θ = 1/(λ − σ).  ``deflate`` ``(n, k0)`` (M-orthonormal) restricts the operator
    to their M-orthogonal complement, ``P (Kr − σMr)⁻¹ Pᵀ``, ``P = I − Z Zᵀ Mr``.
    """
    n = Kr.shape[0]
    calls = [0]
    Z = np.zeros((n, 0)) if deflate is None else deflate
    MZ = Mr @ Z
    inverse = _linear_inverse(fac)

    def solve(b):
        calls[0] += 1
        b = np.asarray(b, float).reshape(n, -1)
        y = inverse(b - MZ @ (Z.T @ b)).reshape(n, -1)
        return (y - Z @ (MZ.T @ y)).reshape(np.shape(b) if b.shape[1] > 1 else (n,))

    if deflate is None and (n <= DENSE_LIMIT or k >= n - 1):
        if sigma > 0:
            theta, V = la.eig(solve(Mr.toarray()))  # (Kr − σMr)⁻¹ Mr, not symmetric
            theta, V = theta.real, V.real
        else:
            theta, V = la.eigh(Mr.toarray(), (Kr - sigma * Mr).toarray())
        finite = theta > 1e-14 * np.abs(theta).max(initial=0.0)  # massless: θ = 0, λ = ∞
        theta, V = theta[finite], V[:, finite]
        lam = sigma + 1.0 / theta
        order = np.argsort(np.abs(lam - sigma))[:k]
        info = {"eigensolver": "dense (scipy.linalg)", "solves": calls[0]}
    else:
        op = spla.LinearOperator((n, n), matvec=solve, dtype=float)
        v0 = np.random.default_rng(0).standard_normal(n)
        v0 -= Z @ (MZ.T @ v0)
        lam, V = spla.eigsh(Kr, k=k, M=Mr, sigma=sigma, which="LM", OPinv=op, v0=v0)
        order = np.arange(lam.size)
        info = {"eigensolver": "ARPACK shift-invert Lanczos (eigsh, mode 3)", "solves": calls[0]}
    lam, V = lam[order], V[:, order]
    asc = np.argsort(lam)
    info["factorize_s"] = fac.info.get("factorize_s")
    return lam[asc], V[:, asc], info


def _linear_inverse(fac):
    """The factorisation's plain forward/back substitution, ``b ↦ (Kr − σMr)⁻¹ b``.

    Lanczos needs one fixed linear operator.  :meth:`Factorization.solve` adds iterative
    refinement that it accepts or not per call (a step must cut the residual tenfold),
    which makes the operator change at the 1e-8 level from call to call: measured on a
    12k-DOF TET10 cantilever, mode residuals 1.9e-6 (SuperLU) and 8.7e-7 (PARDISO) with
    it, 6.1e-8 and 5.5e-8 without (the rounding floor of ``‖Kφ‖`` there is 1.4e-7).
    The iterative paths (AMG-CG, mixed precision) have no plain substitution and keep
    ``solve``; their modes are as good as the CG tolerance.
    """
    if fac.method in ("pardiso", "superlu"):
        return lambda b: fac.solve(b, refine=False)
    return fac.solve


def _deflated(Kr, Mr, fac, sigma, k, lam, phi, zero, info):
    """The elastic modes of a model with zero modes, again, with the zero modes deflated.

    At the small negative shift the zero modes dominate ``(Kr − σMr)⁻¹`` by
    ``λ_1/|σ|``, and the factorisation's rounding (``ε λ_max/|σ|`` relative, with the
    condition number ~1e10) spills from them into the elastic Ritz vectors: residuals
    1.4e-6 (slender free beam of tests/test_modal.py) and 3.6e-7 (free TET10 bar) after
    the first run, 1.1e-10 and 1.4e-9 after this one.  The zero modes' own vectors are
    accurate to ``ε λ_max/λ_1``,
    so a second Lanczos run on the same factorisation with them projected out of every
    right-hand side and solution (:func:`_eigensolve` ``deflate``) recovers the elastic
    modes to round-off; a larger shift instead would cluster the wanted θ = 1/(λ − σ).
    """
    Z = phi[:, zero]
    Z = Z @ np.linalg.inv(np.linalg.cholesky(Z.T @ (Mr @ Z)).T)  # M-orthonormal
    n_el = k - Z.shape[1]
    if Kr.shape[0] - Z.shape[1] <= n_el + 1:
        return lam, phi, zero, info  # nothing left to deflate into: keep the first solve
    lam_e, phi_e, info_e = _eigensolve(Kr, Mr, fac, sigma, n_el, deflate=Z)
    lam0 = np.einsum("ik,ik->k", Z, Kr @ Z)
    info = {**info_e, "solves": info["solves"] + info_e["solves"], "deflated": Z.shape[1]}
    keep = np.concatenate([np.ones(Z.shape[1], bool), np.zeros(n_el, bool)])
    return np.concatenate([lam0, lam_e]), np.hstack([Z, phi_e]), keep, info


def is_zero_mode(K: sp.spmatrix, T: sp.spmatrix, D: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """``(k,)`` True where a mode strains nothing: ``uᵀ K u / uᵀ D u < MECHANISM_RATIO``,
    ``u = T φ``, ``D`` the stiffness diagonal (:func:`fem.solve.mechanism.energy_weights`).

    The same dimensionless energy ratio and threshold (1e-11) as the static mechanism
    check, so a zero mode here is exactly what the static step would call a mechanism:
    measured there, well-posed models give ≥ 1.2e-7 and free motions < 1e-15.  Unlike a
    threshold on λ itself it does not depend on the mesh size or the mass units.
    """
    U = T @ phi
    num = np.einsum("ik,ik->k", U, K @ U)
    den = np.einsum("ik,ik->k", U, D[:, None] * U)
    return num < mechanism.MECHANISM_RATIO * den


def _normalise(phi: np.ndarray, Mr: sp.spmatrix, T: sp.spmatrix) -> np.ndarray:
    """Mass-normalise the columns (``φᵀ Mr φ = 1``) and make the largest ``|T φ|`` positive."""
    phi = phi / np.sqrt(np.einsum("ik,ik->k", phi, Mr @ phi))
    U = T @ phi
    big = U[np.argmax(np.abs(U), axis=0), np.arange(U.shape[1])]
    return phi * np.where(big < 0, -1.0, 1.0)


def _residuals(Kr, Mr, lam, phi, zero) -> tuple[np.ndarray, np.ndarray]:
    """``‖Kr φ − λ Mr φ‖ / ‖Kr φ‖`` per mode ``(k,)``, and its rounding floor ``(k,)``.

    The floor ``ε (‖Kr‖ + |λ| ‖Mr‖) ‖φ‖ / ‖Kr φ‖`` is what evaluating ``Kr φ`` in double
    precision costs even for the exact eigenvector: ``Kr φ = λ Mr φ`` is a cancellation by
    about λ_max/λ (1e-7 measured on a slender 12k-DOF TET10 cantilever, whose modes
    reach 5.5e-8).  A zero mode has ``Kr φ ≈ 0``, so its ratio is rounding over rounding;
    it gets the normwise backward error ``‖Kr φ − λ Mr φ‖ / ((‖Kr‖ + |λ| ‖Mr‖) ‖φ‖)``
    instead (Higham & Higham 1998; ∞-norms bound the 2-norms of symmetric matrices), and
    its floor is ε.
    """
    KP, MP = Kr @ phi, Mr @ phi
    r = np.linalg.norm(KP - MP * lam, axis=0)
    norm_k = float(abs(Kr).sum(axis=1).max())
    norm_m = float(abs(Mr).sum(axis=1).max())
    backward = (norm_k + np.abs(lam) * norm_m) * np.linalg.norm(phi, axis=0)
    scale = np.maximum(np.where(zero, backward, np.linalg.norm(KP, axis=0)), 1e-300)
    return r / scale, np.finfo(float).eps * backward / scale


def _align_zero_modes(phi0: np.ndarray, gamma0: np.ndarray, rigid: np.ndarray) -> np.ndarray:
    """Rotate a (degenerate) zero-mode basis onto the rigid motions it contains.

    ``gamma0`` ``(k0, 6)`` are the zero modes' participations in the unit rigid motions.
    A pivoted QR of their columns scaled to unit rigid mass orders x, y, z, rx, ry, rz by
    how much of each the zero space holds and returns an orthogonal ``Q`` (k0 × k0); the
    modes ``φ0 Q`` stay mass-orthonormal, and for a free body each is one translation or
    one rotation about the centre of mass (ARPACK's basis of a multiple eigenvalue is an
    arbitrary mix), in the order x, y, z, rx, ry, rz of the rigid motion each follows.
    """
    scale = np.sqrt(np.where(np.diag(rigid) > 0, np.diag(rigid), 1.0))
    Q, _, piv = la.qr(gamma0 / scale, pivoting=True)
    m = min(Q.shape[0], 6)  # columns past the sixth follow no rigid motion
    order = np.concatenate([np.argsort(piv[:m]), np.arange(m, Q.shape[0])])
    return phi0 @ Q[:, order]


# --- rigid motions and mass properties -----------------------------------------------


def rigid_motions(dm: DofMap, X: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """``(n_dofs, 6)`` unit translations along x, y, z and unit (small) rotations about the
    axes x, y, z through ``centre``: ``u = e_j × (x − centre)``, ``θ = e_j`` on 6-DOF nodes."""
    node, comp = dm.node_of_dof()
    d = X[node] - np.asarray(centre, float)
    R = np.zeros((dm.n_dofs, 6))
    tr = np.nonzero(comp < 3)[0]
    R[tr, comp[tr]] = 1.0
    rot = np.nonzero(comp >= 3)[0]
    R[rot, comp[rot]] = 1.0
    E = np.eye(3)
    for j in range(3):  # the three rotation columns, each vectorised over all DOFs
        R[tr, 3 + j] = np.cross(E[j], d[tr])[np.arange(tr.size), comp[tr]]
    return R


def _rigid_motions_about_centre(M: sp.spmatrix, dm: DofMap, X: np.ndarray):
    """Centre of mass ``(3,)`` and the rigid motions about it ``(n_dofs, 6)``.

    The first moment S = ∫ ρ x dV comes from the mass matrix itself: for a translation
    ``t_i`` and a rotation ``r_j`` about the origin, ``t_iᵀ M r_j = S · (e_i × e_j)``,
    exact for consistent masses, which interpolate rigid motions exactly (beams through
    their rotations, point masses included).
    """
    R0 = rigid_motions(dm, X, np.zeros(3))
    B = R0.T @ (M @ R0)
    m = float(B[0, 0])
    if m <= 0:
        raise InputError("the model has no mass (density 0 everywhere)", "frequency step")
    S = np.array([B[1, 5], B[2, 3], B[0, 4]])
    centre = S / m
    return centre, rigid_motions(dm, X, centre)
