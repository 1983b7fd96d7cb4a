"""Two-node 3D shear-deformable (Timoshenko) beam, batched over elements.

Element DOFs, 12 per element, node 1 then node 2: ``[ux uy uz rx ry rz]``,
in the global frame for every public function. The local frame (rows of
:func:`beam_frames`) is x = node 1 -> node 2, y = the orientation vector
projected normal to x (Abaqus' beam ``n1``), z = x × y.

The stiffness is Przemieniecki's exact two-node Timoshenko matrix
(J. S. Przemieniecki, *Theory of Matrix Structural Analysis*, 1968, §5.6, eq. 5.116),
with ``phi = 12 E I / (G As L²)`` per bending plane: it reproduces the exact
nodal displacements of a Timoshenko beam under end loads and, with the
consistent loads of :func:`beam_line_load`, under uniform line loads. The
derivation and all sign conventions are written out in ``docs/beam.md``.

Section forces (:func:`beam_end_forces`) use the stress-resultant convention:
at a cut with outward normal +x the stresses on the face give
``N = ∫σ dA`` (tension positive), ``Vy = ∫τxy``, ``Vz = ∫τxz``,
``T = ∫(y τxz - z τxy)``, ``My = ∫z σ``, ``Mz = -∫y σ``, so that
``σ = N/A + My z/Iy - Mz y/Iz``.

Units: mm, N, MPa; shapes are ``(n_cells, ...)``; no loops over elements.
"""

from __future__ import annotations

import numpy as np

from fem.elements.sections import Section
from fem.errors import InputError

# Orientation vectors within this angle (sine) of the beam axis give no usable
# y axis: the projection would be dominated by round-off in the node coordinates.
_PARALLEL_SINE = 1e-6


def _as_cells(values: object, n: int, name: str) -> np.ndarray:
    """Broadcast a scalar or ``(n,)`` property to ``(n,)`` float; ``None`` -> inf."""
    if values is None:
        return np.full(n, np.inf)
    arr = np.asarray(values, dtype=float)
    try:
        return np.broadcast_to(arr, (n,)).astype(float)
    except ValueError:
        raise InputError(
            f"beam property {name} has shape {arr.shape}, expected a scalar or ({n},)",
            None,
            f"give {name} once per element or as one value",
        ) from None


def _check_positive(values: np.ndarray, name: str, allow_inf: bool = False) -> None:
    bad = ~(values > 0.0) | (~np.isfinite(values) & ~allow_inf)
    if np.any(bad):
        idx = np.flatnonzero(bad)
        raise InputError(
            f"beam property {name} must be positive and finite at element(s) {idx[:10].tolist()}"
            f" (values {values[idx[:3]].tolist()})",
            None,
            f"check the section / material giving {name}",
        )


def _geometry(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validated ``(n, 2, 3)`` coordinates and element lengths ``(n,)``."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 3 or X.shape[1:] != (2, 3):
        raise InputError(
            f"beam node coordinates have shape {X.shape}, expected (n_cells, 2, 3)",
            None,
            "pass points[cells] for two-node line cells",
        )
    length = np.linalg.norm(X[:, 1] - X[:, 0], axis=1)
    scale = np.max(np.abs(X)) if X.size else 1.0
    short = np.flatnonzero(length <= 1e-12 * max(scale, 1.0))
    if short.size:
        raise InputError(
            f"beam element(s) {short[:10].tolist()} have zero length",
            None,
            "merge duplicate nodes or remove degenerate line cells",
        )
    return X, length


def beam_frames(X: np.ndarray, orientation: np.ndarray) -> np.ndarray:
    """Local frames of beam elements.

    Args:
        X: ``(n, 2, 3)`` node coordinates, mm.
        orientation: ``(n, 3)`` or ``(3,)`` approximate local-y direction.

    Returns:
        ``(n, 3, 3)`` rotation matrices whose rows are the local x, y, z unit
        vectors in global components, so ``v_local = R @ v_global``.

    Raises:
        InputError: zero-length elements, or an orientation parallel to the
            axis (naming the element indices).
    """
    X, length = _geometry(X)
    n = X.shape[0]
    ex = (X[:, 1] - X[:, 0]) / length[:, None]
    o = np.broadcast_to(np.asarray(orientation, dtype=float), (n, 3))
    y = o - np.einsum("ni,ni->n", o, ex)[:, None] * ex
    ny = np.linalg.norm(y, axis=1)
    bad = np.flatnonzero(~(ny > _PARALLEL_SINE * np.linalg.norm(o, axis=1)))
    if bad.size:
        raise InputError(
            f"beam orientation is zero or parallel to the axis of element(s) "
            f"{bad[:10].tolist()}{' ...' if bad.size > 10 else ''}",
            None,
            "give an orientation vector (local y) that is not along the beam",
        )
    ey = y / ny[:, None]
    ez = np.cross(ex, ey)
    return np.stack([ex, ey, ez], axis=1)


def _transformation(R: np.ndarray) -> np.ndarray:
    """``(n, 12, 12)`` block-diagonal ``T = diag(R, R, R, R)``: ``u_local = T u_global``."""
    T = np.zeros((R.shape[0], 12, 12))
    for b in range(4):  # four 3-vectors per element, not a loop over elements
        T[:, 3 * b : 3 * b + 3, 3 * b : 3 * b + 3] = R
    return T


def _local_stiffness(
    length: np.ndarray,
    E: np.ndarray,
    G: np.ndarray,
    A: np.ndarray,
    Iy: np.ndarray,
    Iz: np.ndarray,
    J: np.ndarray,
    Avy: np.ndarray,
    Avz: np.ndarray,
) -> np.ndarray:
    """Przemieniecki (1968) eq. 5.116 in the local frame, ``(n, 12, 12)``, N/mm and N·mm/rad."""
    L = length
    n = L.shape[0]
    k = np.zeros((n, 12, 12))
    ax = E * A / L
    tor = G * J / L
    # phi = bending / shear flexibility ratio; As = inf -> phi = 0 (Euler-Bernoulli).
    phi_y = 12.0 * E * Iz / (G * Avy * L**2)  # bending in x-y: v, rz, shear along y
    phi_z = 12.0 * E * Iy / (G * Avz * L**2)  # bending in x-z: w, ry, shear along z

    for i, j in ((0, 0), (6, 6)):
        k[:, i, j] = ax
        k[:, i + 3, j + 3] = tor
    for i, j in ((0, 6), (6, 0)):
        k[:, i, j] = -ax
        k[:, i + 3, j + 3] = -tor

    # x-y plane, DOFs (v1, rz1, v2, rz2) = (1, 5, 7, 11); rz = +dv/dx.
    c = E * Iz / ((1.0 + phi_y) * L**3)
    sub = np.array([1, 5, 7, 11])
    blk = np.empty((n, 4, 4))
    blk[:] = [[12, 0, -12, 0], [0, 0, 0, 0], [-12, 0, 12, 0], [0, 0, 0, 0]]
    blk[:, 0, 1] = blk[:, 1, 0] = blk[:, 0, 3] = blk[:, 3, 0] = 6.0 * L
    blk[:, 2, 1] = blk[:, 1, 2] = blk[:, 2, 3] = blk[:, 3, 2] = -6.0 * L
    blk[:, 1, 1] = blk[:, 3, 3] = (4.0 + phi_y) * L**2
    blk[:, 1, 3] = blk[:, 3, 1] = (2.0 - phi_y) * L**2
    k[:, sub[:, None], sub[None, :]] = c[:, None, None] * blk

    # x-z plane, DOFs (w1, ry1, w2, ry2) = (2, 4, 8, 10); ry = -dw/dx flips the couplings.
    c = E * Iy / ((1.0 + phi_z) * L**3)
    sub = np.array([2, 4, 8, 10])
    blk = np.empty((n, 4, 4))
    blk[:] = [[12, 0, -12, 0], [0, 0, 0, 0], [-12, 0, 12, 0], [0, 0, 0, 0]]
    blk[:, 0, 1] = blk[:, 1, 0] = blk[:, 0, 3] = blk[:, 3, 0] = -6.0 * L
    blk[:, 2, 1] = blk[:, 1, 2] = blk[:, 2, 3] = blk[:, 3, 2] = 6.0 * L
    blk[:, 1, 1] = blk[:, 3, 3] = (4.0 + phi_z) * L**2
    blk[:, 1, 3] = blk[:, 3, 1] = (2.0 - phi_z) * L**2
    k[:, sub[:, None], sub[None, :]] = c[:, None, None] * blk
    return k


def _prepare(
    X: np.ndarray,
    E: object,
    G: object,
    A: object,
    Iy: object,
    Iz: object,
    J: object,
    Avy: object,
    Avz: object,
    orientation: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Frames, lengths and validated ``(n,)`` properties shared by the public functions."""
    R = beam_frames(X, orientation)
    X, length = _geometry(X)
    n = X.shape[0]
    props = {"E": E, "G": G, "A": A, "Iy": Iy, "Iz": Iz, "J": J}
    cells = {name: _as_cells(v, n, name) for name, v in props.items()}
    for name, v in cells.items():
        _check_positive(v, name)
    for name, v in (("Avy", Avy), ("Avz", Avz)):
        cells[name] = _as_cells(v, n, name)
        _check_positive(cells[name], name, allow_inf=True)
    return R, length, cells


def beam_stiffness(
    X: np.ndarray,
    E: float | np.ndarray,
    G: float | np.ndarray,
    A: float | np.ndarray,
    Iy: float | np.ndarray,
    Iz: float | np.ndarray,
    J: float | np.ndarray,
    Avy: float | np.ndarray | None,
    Avz: float | np.ndarray | None,
    orientation: np.ndarray,
) -> np.ndarray:
    """Element stiffness matrices in the global frame.

    Args:
        X: ``(n, 2, 3)`` node coordinates, mm.
        E, G: Young's and shear moduli, MPa; scalars or ``(n,)``.
        A, Iy, Iz, J: area (mm²), second moments about local y and z, St-Venant
            torsion constant (mm⁴); scalars or ``(n,)``.
        Avy, Avz: shear areas (mm²) for shear along local y and z; ``inf`` or
            ``None`` gives the Euler-Bernoulli matrix.
        orientation: ``(n, 3)`` or ``(3,)`` approximate local y.

    Returns:
        ``(n, 12, 12)`` symmetric ``K = Tᵀ k T``, DOF order
        ``[ux uy uz rx ry rz]`` of node 1 then node 2 (N/mm, N, N·mm/rad).
    """
    R, length, c = _prepare(X, E, G, A, Iy, Iz, J, Avy, Avz, orientation)
    k = _local_stiffness(length, **c)
    T = _transformation(R)
    # batched matmul, not a three-operand einsum: that one runs as an n·12⁴ loop (measured
    # 40 ms vs 2 ms for 900 elements)
    return np.swapaxes(T, 1, 2) @ k @ T


def beam_line_load(
    X: np.ndarray, force_per_length: np.ndarray, orientation: np.ndarray
) -> np.ndarray:
    """Consistent nodal loads of a uniform line load given in global components.

    Args:
        X: ``(n, 2, 3)`` node coordinates, mm.
        force_per_length: ``(n, 3)`` or ``(3,)`` load ``q``, N/mm, global frame.
        orientation: ``(n, 3)`` or ``(3,)`` approximate local y.

    Returns:
        ``(n, 12)`` global nodal forces and moments: ``q L/2`` at each node and
        the fixed-end moments ``± q⊥ L²/12``. These are the exact fixed-end
        forces of both Euler-Bernoulli and Timoshenko beams (shear deformation
        does not change the end moments of a symmetric fixed-fixed beam), so
        nodal displacements stay exact.
    """
    R = beam_frames(X, orientation)
    _, L = _geometry(X)
    n = R.shape[0]
    q = np.einsum("nij,nj->ni", R, np.broadcast_to(np.asarray(force_per_length, float), (n, 3)))
    f = np.zeros((n, 12))
    f[:, 0:3] = f[:, 6:9] = q * (L / 2.0)[:, None]
    m = L**2 / 12.0
    f[:, 5], f[:, 11] = q[:, 1] * m, -q[:, 1] * m  # rz: +dv/dx
    f[:, 4], f[:, 10] = -q[:, 2] * m, q[:, 2] * m  # ry: -dw/dx
    return np.einsum("nai,na->ni", _transformation(R), f)


def beam_body_load(
    X: np.ndarray,
    mass_per_length: float | np.ndarray,
    acceleration: np.ndarray,
    orientation: np.ndarray,
) -> np.ndarray:
    """Consistent gravity / body load ``q = rho A a``.

    Args:
        X: ``(n, 2, 3)`` node coordinates, mm.
        mass_per_length: ``rho A``, tonne/mm; scalar or ``(n,)``.
        acceleration: ``(3,)`` body acceleration, mm/s² (e.g. ``[0, 0, -9810]``).
        orientation: ``(n, 3)`` or ``(3,)`` approximate local y.

    Returns:
        ``(n, 12)`` global nodal loads, N and N·mm (see :func:`beam_line_load`).
    """
    _, L = _geometry(X)
    mpl = _as_cells(mass_per_length, L.shape[0], "mass_per_length")
    q = mpl[:, None] * np.asarray(acceleration, dtype=float)[None, :]
    return beam_line_load(X, q, orientation)


def beam_end_forces(
    X: np.ndarray,
    Ue: np.ndarray,
    E: float | np.ndarray,
    G: float | np.ndarray,
    A: float | np.ndarray,
    Iy: float | np.ndarray,
    Iz: float | np.ndarray,
    J: float | np.ndarray,
    Avy: float | np.ndarray | None,
    Avz: float | np.ndarray | None,
    orientation: np.ndarray,
    line_load: np.ndarray | None = None,
) -> np.ndarray:
    """Section forces at both ends, local frame, stress-resultant convention.

    Args:
        X, E ... orientation: as :func:`beam_stiffness`.
        Ue: ``(n, 12)`` element displacements in the global frame, mm and rad.
        line_load: optional ``(n, 3)`` or ``(3,)`` uniform load (N/mm, global) the
            element carries; its fixed-end forces are removed so the end forces
            are the true ones (``f = k u - f_eq``).

    Returns:
        ``(n, 2, 6)``: ``[N, Vy, Vz, T, My, Mz]`` at node 1 and node 2 (N, N·mm).
        The nodal force the element feels at node 2 *is* the stress resultant
        (outward normal +x); at node 1 it is minus the resultant.
        For a cantilever fixed at node 1 with tip force ``+P`` along y:
        ``Vy = P`` and ``Mz = P L`` at node 1, ``Mz = 0`` at node 2.
    """
    R, length, c = _prepare(X, E, G, A, Iy, Iz, J, Avy, Avz, orientation)
    Ue = np.asarray(Ue, dtype=float)
    if Ue.shape != (R.shape[0], 12):
        raise InputError(
            f"element displacements have shape {Ue.shape}, expected ({R.shape[0]}, 12)",
            None,
            "gather U[dofs] with the (n_cells, 12) beam DOF table",
        )
    T = _transformation(R)
    f = (_local_stiffness(length, **c) @ (T @ Ue[..., None]))[..., 0]
    if line_load is not None:
        f -= np.einsum("nai,ni->na", T, beam_line_load(X, line_load, orientation))
    return np.stack([-f[:, 0:6], f[:, 6:12]], axis=1)


def beam_fibre_stress(
    X: np.ndarray,
    Ue: np.ndarray,
    E: float | np.ndarray,
    G: float | np.ndarray,
    A: float | np.ndarray,
    Iy: float | np.ndarray,
    Iz: float | np.ndarray,
    J: float | np.ndarray,
    Avy: float | np.ndarray | None,
    Avz: float | np.ndarray | None,
    orientation: np.ndarray,
    section: Section,
    line_load: np.ndarray | None = None,
) -> np.ndarray:
    """Axial stress ``σ = N/A + My z/Iy - Mz y/Iz`` at the section fibres, MPa.

    Returns:
        ``(n, 2, n_fibres)`` at node 1 and node 2 for ``section.fibres``.
    """
    s = beam_end_forces(X, Ue, E, G, A, Iy, Iz, J, Avy, Avz, orientation, line_load)
    n = s.shape[0]
    a, iy, iz = (_as_cells(v, n, k) for v, k in ((A, "A"), (Iy, "Iy"), (Iz, "Iz")))
    y, z = section.fibres[:, 0], section.fibres[:, 1]
    return (
        (s[..., 0] / a[:, None])[..., None]
        + (s[..., 4] / iy[:, None])[..., None] * z
        - (s[..., 5] / iz[:, None])[..., None] * y
    )


def beam_von_mises(
    X: np.ndarray,
    Ue: np.ndarray,
    E: float | np.ndarray,
    G: float | np.ndarray,
    A: float | np.ndarray,
    Iy: float | np.ndarray,
    Iz: float | np.ndarray,
    J: float | np.ndarray,
    Avy: float | np.ndarray | None,
    Avz: float | np.ndarray | None,
    orientation: np.ndarray,
    section: Section,
    line_load: np.ndarray | None = None,
) -> np.ndarray:
    """Peak von Mises stress per element, MPa, ``(n,)``.

    At each end: ``σ_max`` = the largest ``|σ|`` over the fibres (round
    sections: ``|N|/A + sqrt(My² + Mz²) r/I``, exact); ``τ_max`` =
    ``|T| r_t/J + sqrt((f_y Vy/A)² + (f_z Vz/A)²)`` — torsional and transverse
    shear stresses are vectors in the section plane, and ``τxy``, ``τxz`` are
    orthogonal components, so this bounds ``|τ|`` everywhere. Then
    ``sqrt(σ_max² + 3 τ_max²)``, maximised over both ends. This is conservative:
    the normal-stress peak (outer fibre) and the transverse-shear peak (neutral
    axis) rarely coincide; it is exact for pure tension, bending or torsion of
    round sections and for a shaft under bending + torsion (no shear force).

    ``A``, ``Iy``, ``Iz``, ``J`` are the per-element arguments; ``section``
    supplies the fibres, torsion radius, shear factors and outer radius.
    """
    s = beam_end_forces(X, Ue, E, G, A, Iy, Iz, J, Avy, Avz, orientation, line_load)
    n = s.shape[0]
    a, iy, iz, j = (
        _as_cells(v, n, k)[:, None] for v, k in ((A, "A"), (Iy, "Iy"), (Iz, "Iz"), (J, "J"))
    )
    N, Vy, Vz, Tq, My, Mz = np.moveaxis(s, -1, 0)  # each (n, 2)
    if section.outer_radius is not None:
        r = section.outer_radius
        sigma = np.abs(N) / a + np.hypot(My / iy, Mz / iz) * r
    else:
        if section.fibres.shape[0] == 0:
            raise InputError(
                f"section {section.kind!r} has no stress-recovery points",
                None,
                "give c_y and c_z (extreme-fibre distances) for a general section",
            )
        fib = beam_fibre_stress(
            X, Ue, E, G, A, Iy, Iz, J, Avy, Avz, orientation, section, line_load
        )
        sigma = np.max(np.abs(fib), axis=-1)
    tau = np.abs(Tq) * section.torsion_radius / j + np.hypot(
        section.shear_factor_y * Vy / a, section.shear_factor_z * Vz / a
    )
    return np.max(np.sqrt(sigma**2 + 3.0 * tau**2), axis=1)
