"""Flat shell triangle (Allman membrane + DKT): sanity, patch tests, benchmarks.

References for the benchmarks are independent of the code: Navier's series
(Timoshenko & Woinowsky-Krieger, *Theory of Plates and Shells*, 1959, §30),
the clamped-plate value of the same book (Table 35), MacNeal & Harder's
Scordelis–Lo roof (Finite Elem. Anal. Des. 1, 1985, 3–20) and Euler–Bernoulli
beam theory.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from helpers import grid

from fem.assembly import assemble_matrix, assemble_vector
from fem.elements.shell import (
    shell_body_load,
    shell_frames,
    shell_pressure_load,
    shell_stiffness,
    shell_stress,
    split_quads,
    von_mises,
)
from fem.errors import InputError

E_STEEL, NU = 210_000.0, 0.3


# ---------------------------------------------------------------- helpers


def cell_dofs(tris: np.ndarray) -> np.ndarray:
    """``(m, 18)`` global DOFs, node i component c -> 6 i + c."""
    return (6 * tris[:, :, None] + np.arange(6)).reshape(len(tris), 18)


def solve(pts, tris, t, E, nu, fixed: dict[int, float], f: np.ndarray) -> np.ndarray:
    """Assemble, eliminate prescribed DOFs ``{dof: value}``, solve; full U ``(6 n,)``."""
    n_dofs = 6 * len(pts)
    dofs = cell_dofs(tris)
    K = assemble_matrix(shell_stiffness(pts[tris], t, E, nu), dofs, n_dofs).tocsc()
    u = np.zeros(n_dofs)
    fix = np.fromiter(fixed.keys(), dtype=int)
    u[fix] = np.fromiter(fixed.values(), dtype=float)
    free = np.setdiff1d(np.arange(n_dofs), fix)
    rhs = f[free] - K[free][:, fix] @ u[fix]
    u[free] = spla.spsolve(K[free][:, free], rhs)
    return u


def random_rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


# ---------------------------------------------------------------- element sanity


def rigid_modes(X: np.ndarray) -> np.ndarray:
    """``(6, 18)`` rigid-body displacement vectors of one triangle ``(3, 3)``."""
    modes = []
    for c in range(3):
        m = np.zeros((3, 6))
        m[:, c] = 1.0
        modes.append(m.ravel())
    for c in range(3):
        w = np.eye(3)[c]
        m = np.zeros((3, 6))
        m[:, :3] = np.cross(w, X)
        m[:, 3:] = w
        modes.append(m.ravel())
    return np.array(modes)


def test_element_symmetric_psd_six_rigid_modes():
    rng = np.random.default_rng(3)
    X = rng.normal(scale=20.0, size=(8, 3, 3))
    K = shell_stiffness(X, rng.uniform(0.5, 3.0, 8), E_STEEL, NU)
    np.testing.assert_allclose(K, K.transpose(0, 2, 1), rtol=0, atol=1e-12 * np.abs(K).max())
    for k, x in zip(K, X, strict=True):
        ev = np.linalg.eigvalsh(k) / np.abs(k).max()
        # round-off level ~1e-15; the softest physical (drilling-penalty) mode
        # sits orders of magnitude higher, so 1e-10 separates them cleanly
        assert np.all(ev > -1e-10)
        assert np.sum(ev < 1e-10) == 6 and ev[6] > 1e-7
        r = rigid_modes(x)
        assert np.abs(k @ r.T).max() < 1e-9 * np.abs(k).max() * np.abs(r).max()


def test_flat_mesh_not_singular_in_drilling():
    """A flat plate clamped on one edge is nonsingular in every DOF, rz included."""
    pts, tris = grid(4, 4, 10.0, 10.0)
    K = assemble_matrix(shell_stiffness(pts[tris], 1.0, E_STEEL, NU), cell_dofs(tris), 6 * len(pts))
    fix = np.flatnonzero(pts[:, 0] == 0.0)
    free = np.setdiff1d(np.arange(K.shape[0]), (6 * fix[:, None] + np.arange(6)).ravel())
    ev = np.linalg.eigvalsh(K[free][:, free].toarray())
    assert ev[0] > 1e-8 * ev[-1]


def test_frames_and_degenerate_cells():
    X = np.array([[[0, 0, 0], [2, 0, 0], [0, 3, 0]], [[0, 0, 0], [0, 0, 1], [0, 1, 0]]], float)
    R = shell_frames(X)
    np.testing.assert_allclose(R[0], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(R[1, 2], [-1, 0, 0], atol=1e-15)  # (0,0,1) x (0,1,0)
    bad = np.concatenate([X, [[[0, 0, 0], [1, 1, 1], [2, 2, 2]]]])
    with pytest.raises(InputError, match=r"cells \[2\]"):
        shell_stiffness(bad, 1.0, E_STEEL, NU)


def test_loads_resultants():
    pts, tris = grid(3, 2, 6.0, 4.0)
    Q = random_rotation(1)
    X = pts[tris] @ Q.T
    normal = Q[:, 2]
    fp = shell_pressure_load(X, 0.5).reshape(-1, 3, 6)
    np.testing.assert_allclose(fp[..., :3].sum(axis=(0, 1)), -0.5 * 24.0 * normal, rtol=1e-12)
    fg = shell_body_load(X, 2.0e-9, [0, 0, -9810.0]).reshape(-1, 3, 6)
    np.testing.assert_allclose(fg[..., :3].sum(axis=(0, 1)), [0, 0, -2e-9 * 24 * 9810], rtol=1e-12)


def test_von_mises():
    s = np.zeros((2, 3, 3))
    s[0, 0, 0] = 100.0
    s[1, 0, 1] = s[1, 1, 0] = 10.0
    np.testing.assert_allclose(von_mises(s), [100.0, 10.0 * np.sqrt(3.0)], rtol=1e-14)


# ---------------------------------------------------------------- patch tests


def patch_solve(field, seed: int):
    """Distorted 4x4 patch in a random 3D plane; boundary from ``field``, interior free.

    ``field(x, y) -> (n, 6)`` gives local ``[u v w θx θy θz]`` at local (x, y).
    Returns global points, triangles, U ``(n, 6)`` and the local exact ``(n, 6)``.
    """
    pts, tris = grid(4, 4, 8.0, 6.0, jitter=0.3, seed=seed)
    Q = random_rotation(seed)  # columns: local axes in global components
    exact_l = field(pts[:, 0], pts[:, 1])
    exact_g = np.hstack([exact_l[:, :3] @ Q.T, exact_l[:, 3:] @ Q.T])
    gpts = pts @ Q.T + [5.0, -2.0, 7.0]
    edge = np.flatnonzero((pts[:, 0] % 8.0 == 0) | (pts[:, 1] % 6.0 == 0))
    fixed = {6 * i + c: exact_g[i, c] for i in edge for c in range(6)}
    u = solve(gpts, tris, 0.4, E_STEEL, NU, fixed, np.zeros(6 * len(pts)))
    return gpts, tris, u.reshape(-1, 6), exact_g, Q


def test_membrane_patch_linear_field_constant_stress():
    a, b, c, d = 1e-3, -4e-4, 7e-4, 2e-4  # u = a x + b y, v = c x + d y

    def field(x, y):
        f = np.zeros((len(x), 6))
        f[:, 0], f[:, 1], f[:, 5] = a * x + b * y, c * x + d * y, 0.5 * (c - b)
        return f

    gpts, tris, u, exact, Q = patch_solve(field, seed=5)
    # the element reproduces linear fields exactly: only round-off differs
    np.testing.assert_allclose(u, exact, rtol=0, atol=1e-12)
    eps = np.array([a, d, b + c])
    s = E_STEEL / (1 - NU**2) * np.array([eps[0] + NU * eps[1], eps[1] + NU * eps[0], 0.0])
    s[2] = E_STEEL / (2 * (1 + NU)) * eps[2]
    sl = np.array([[s[0], s[2], 0], [s[2], s[1], 0], [0, 0, 0]])
    sig = shell_stress(gpts[tris], u[tris].reshape(-1, 18), 0.4, E_STEEL, NU)
    np.testing.assert_allclose(sig, np.broadcast_to(Q @ sl @ Q.T, sig.shape), atol=1e-9)


def test_bending_patch_constant_curvature():
    kx, ky, kxy = 2e-4, -1e-4, 3e-4  # w = (kx x² + ky y²)/2 + kxy x y

    def field(x, y):
        f = np.zeros((len(x), 6))
        f[:, 2] = 0.5 * (kx * x**2 + ky * y**2) + kxy * x * y
        f[:, 3] = ky * y + kxy * x  # θx = w,y
        f[:, 4] = -(kx * x + kxy * y)  # θy = -w,x
        return f

    t = 0.4
    gpts, tris, u, exact, Q = patch_solve(field, seed=7)
    np.testing.assert_allclose(u, exact, rtol=0, atol=1e-12)
    # σ(z) = -z C [w,xx, w,yy, 2 w,xy]: top (z = +t/2) compressive for kx > 0
    C = E_STEEL / (1 - NU**2) * np.array([[1, NU, 0], [NU, 1, 0], [0, 0, (1 - NU) / 2]])
    s_top = -0.5 * t * C @ np.array([kx, ky, 2 * kxy])
    sl = np.array([[s_top[0], s_top[2], 0], [s_top[2], s_top[1], 0], [0, 0, 0]])
    sig = shell_stress(gpts[tris], u[tris].reshape(-1, 18), t, E_STEEL, NU)
    for layer, sign in enumerate([-1.0, 0.0, 1.0]):
        np.testing.assert_allclose(
            sig[:, layer], np.broadcast_to(sign * Q @ sl @ Q.T, sig[:, 0].shape), atol=1e-9
        )


# ---------------------------------------------------------------- plates


def navier_centre_coefficient(nu_terms: int = 199) -> float:
    """``w_c D / (q a^4)`` of a simply supported square plate, Navier double series.

    ``w = 16 q / (π⁶ D) Σ_{m,n odd} sin(mπ/2) sin(nπ/2) / (m n (m²/a² + n²/b²)²)``
    (Timoshenko & Woinowsky-Krieger §30); the terms fall as 1/(m n)^3, so 100
    odd terms per direction leave < 1e-7 relative truncation.
    """
    m = np.arange(1, nu_terms + 1, 2, dtype=float)
    mm, nn = np.meshgrid(m, m)
    sign = np.sin(mm * np.pi / 2) * np.sin(nn * np.pi / 2)
    return 16.0 / np.pi**6 * float(np.sum(sign / (mm * nn * (mm**2 + nn**2) ** 2)))


def square_plate_centre(n: int, clamped: bool) -> float:
    """Centre deflection ``w D / (q a⁴)`` of an n x n mesh of the full plate under uniform q."""
    a, t, q = 100.0, 1.0, 0.01
    pts, tris = grid(n, n, a, a)
    D = E_STEEL * t**3 / (12 * (1 - NU**2))
    f = assemble_vector(shell_pressure_load(pts[tris], q), cell_dofs(tris), 6 * len(pts))
    x, y = pts[:, 0], pts[:, 1]
    fixed = {6 * i + c: 0.0 for i in range(len(pts)) for c in (0, 1, 5)}  # membrane decoupled
    on_x, on_y = np.flatnonzero((x == 0) | (x == a)), np.flatnonzero((y == 0) | (y == a))
    for i in np.union1d(on_x, on_y):
        fixed[6 * i + 2] = 0.0
    # hard simple support: w = 0 along the edge forces the rotation about the edge to zero
    for i in on_x:
        fixed[6 * i + 3] = 0.0
    for i in on_y:
        fixed[6 * i + 4] = 0.0
    if clamped:
        for i in np.union1d(on_x, on_y):
            fixed[6 * i + 3] = fixed[6 * i + 4] = 0.0
    u = solve(pts, tris, t, E_STEEL, NU, fixed, f)
    centre = np.flatnonzero((x == a / 2) & (y == a / 2))[0]
    return -u[6 * centre + 2] * D / (q * a**4)  # pressure into the +z-normal surface: w < 0


def test_simply_supported_plate_navier():
    ref = navier_centre_coefficient()
    assert abs(ref - 0.00406) < 1e-5  # the tabulated value, as a check of the series
    w = square_plate_centre(16, clamped=False)
    # DKT on 16 x 16 (512 triangles) is within a few tenths of a percent; 2 % is the brief
    assert abs(w / ref - 1) < 0.02, (w, ref)


def test_clamped_plate():
    ref = 0.00126532  # Timoshenko & Woinowsky-Krieger Table 35 (0.00126), refined by series
    w = square_plate_centre(16, clamped=True)
    assert abs(w / ref - 1) < 0.02, (w, ref)


def test_plate_convergence_rate():
    """DKT deflection error falls as h² (Batoz et al. 1980); fitted slope within 0.1 of 2."""
    ref = navier_centre_coefficient()
    ns = np.array([8, 16, 32])
    err = [abs(square_plate_centre(n, clamped=False) / ref - 1) for n in ns]
    rate = np.polyfit(np.log(1.0 / ns), np.log(err), 1)[0]  # measured 1.98
    assert abs(rate - 2.0) < 0.1, rate


# ---------------------------------------------------------------- curved shell


def scordelis_lo(n: int) -> float:
    """Scordelis–Lo roof, quarter model, n x n grid: downward deflection at mid free edge.

    MacNeal & Harder (1985), original units: R = 25, L = 50, t = 0.25, E = 4.32e8,
    ν = 0, 40° half angle, self weight 90 per unit area, rigid diaphragms at the
    ends (ux = uz = 0).  The cylinder axis is y; crown at x = 0.
    """
    R, L, t, E = 25.0, 50.0, 0.25, 4.32e8
    p, tris = grid(n, n, np.deg2rad(40.0), L / 2)  # (φ, y)
    phi, y = p[:, 0], p[:, 1]
    pts = np.column_stack([R * np.sin(phi), y, R * np.cos(phi)])
    f = assemble_vector(
        shell_body_load(pts[tris], 90.0, [0, 0, -1.0]), cell_dofs(tris), 6 * len(pts)
    )
    fixed = {}
    for i in np.flatnonzero(phi == 0):  # symmetry plane x = 0
        fixed.update({6 * i: 0.0, 6 * i + 4: 0.0, 6 * i + 5: 0.0})
    for i in np.flatnonzero(y == 0):  # symmetry plane y = 0
        fixed.update({6 * i + 1: 0.0, 6 * i + 3: 0.0, 6 * i + 5: 0.0})
    for i in np.flatnonzero(y == L / 2):  # diaphragm
        fixed.update({6 * i: 0.0, 6 * i + 2: 0.0})
    u = solve(pts, tris, t, E, 0.0, fixed, f)
    tip = np.flatnonzero((phi == phi.max()) & (y == 0))[0]
    return -u[6 * tip + 2]


def test_scordelis_lo_roof():
    ref = 0.3024  # MacNeal & Harder (1985) normalising value
    w = np.array([scordelis_lo(n) for n in (8, 16, 32)])
    err = w / ref - 1
    # measured: -2.5 %, -1.2 %, -0.76 %; flat facets approach from below (stiff)
    assert np.all(np.diff(np.abs(err)) < 0)
    assert abs(err[1]) < 0.02 and abs(err[2]) < 0.01, err


def pinched_hemisphere(n: int) -> float:
    """Pinched hemisphere with an 18° hole, quarter model: radial displacement under the load.

    MacNeal & Harder (1985): R = 10, t = 0.04, E = 6.825e7, ν = 0.3, diametral
    forces ±2 at the equator, 90° apart (±1 on the quarter).  The mesh is the
    n x n grid of (azimuth 0..90°, latitude 0..72°); symmetry on x = 0 and y = 0,
    uz held at one loaded node (the loads have no z resultant, so no reaction).
    """
    R, t, E, nu = 10.0, 0.04, 6.825e7, 0.3
    p, tris = grid(n, n, np.pi / 2, np.deg2rad(72.0))
    az, lat = p[:, 0], p[:, 1]
    pts = R * np.column_stack([np.cos(lat) * np.cos(az), np.cos(lat) * np.sin(az), np.sin(lat)])
    fixed = {}
    for i in np.flatnonzero(az == 0):  # plane y = 0
        fixed.update({6 * i + 1: 0.0, 6 * i + 3: 0.0, 6 * i + 5: 0.0})
    for i in np.flatnonzero(az == az.max()):  # plane x = 0
        fixed.update({6 * i: 0.0, 6 * i + 4: 0.0, 6 * i + 5: 0.0})
    a = np.flatnonzero((az == 0) & (lat == 0))[0]
    b = np.flatnonzero((az == az.max()) & (lat == 0))[0]
    fixed[6 * a + 2] = 0.0
    f = np.zeros(6 * len(pts))
    f[6 * a], f[6 * b + 1] = 1.0, -1.0  # outward along x, inward along y
    u = solve(pts, tris, t, E, nu, fixed, f)
    assert abs(u[6 * a] + u[6 * b + 1]) < 1e-9 * abs(u[6 * a])  # the problem's symmetry
    return u[6 * a]


def test_pinched_hemisphere():
    ref = 0.094  # MacNeal & Harder (1985)
    # flat triangles converge slowly here (membrane locking in a bending-dominated
    # shell): measured -3.5 % on 24 x 24 and -1.6 % on 32 x 32 (2048 triangles)
    u = pinched_hemisphere(32)
    assert abs(u / ref - 1) < 0.02, u


def twisted_beam(nx: int, ny: int, direction: int) -> float:
    """MacNeal & Harder (1985) twisted beam: tip displacement along the load.

    L = 12, width 1.1, t = 0.32, E = 29e6, ν = 0.22, pretwisted 90° from the
    clamped root (width along y) to the tip (width along z); unit tip load along
    global ``direction`` (2 = z, in the plane of the tip; 1 = y, out of it),
    shared by trapezoid weights; the weighted mean tip displacement is returned.
    Each grid quad is warped, each triangle flat: a test of the facet rotations.
    """
    L, w, t, E, nu = 12.0, 1.1, 0.32, 29e6, 0.22
    pts, tris, tip, root, wts = strip(nx, ny, L, w)
    x, s = pts[:, 0], pts[:, 1] - w / 2
    a = 0.5 * np.pi * x / L
    pts = np.column_stack([x, s * np.cos(a), s * np.sin(a)])
    f = np.zeros(6 * len(pts))
    f[6 * tip + direction] = wts
    u = solve(pts, tris, t, E, nu, {6 * i + c: 0.0 for i in root for c in range(6)}, f)
    return float(np.sum(wts * u[6 * tip + direction]))


@pytest.mark.parametrize(("direction", "ref"), [(2, 5.424e-3), (1, 1.754e-3)])
def test_twisted_beam(direction, ref):
    # 48 x 8: measured -0.52 % (in-plane) and -0.65 % (out-of-plane); the
    # fine-mesh limit (96 x 8) stays -0.5 % stiff, this thick strip (t/w = 0.29)
    # being at the edge of Kirchhoff theory, hence 1.5 %
    u = twisted_beam(48, 8, direction)
    assert abs(u / ref - 1) < 0.015, u


# ---------------------------------------------------------------- beams and stress


def strip(nx: int, ny: int, L: float, b: float):
    pts, tris = grid(nx, ny, L, b)
    tip = np.flatnonzero(pts[:, 0] == L)
    root = np.flatnonzero(pts[:, 0] == 0)
    # trapezoid weights along the tip edge: the consistent load of a linear edge field
    wts = np.full(len(tip), 1.0 / ny)
    wts[[0, -1]] = 0.5 / ny
    order = np.argsort(pts[tip, 1])
    return pts, tris, tip[order], root, wts


@pytest.mark.parametrize("direction", ["out_of_plane", "in_plane"])
def test_cantilever_strip_vs_beam(direction):
    L, b, t, P = 100.0, 10.0, 1.0, 1.0
    nx, ny = (20, 2) if direction == "out_of_plane" else (80, 8)
    pts, tris, tip, root, wts = strip(nx, ny, L, b)
    f = np.zeros(6 * len(pts))
    comp = 2 if direction == "out_of_plane" else 1
    f[6 * tip + comp] = P * wts
    fixed = {6 * i + c: 0.0 for i in root for c in range(6)}
    u = solve(pts, tris, t, E_STEEL, 0.0, fixed, f)  # ν = 0: no anticlastic plate effect
    delta = np.sum(wts * u[6 * tip + comp])
    if direction == "out_of_plane":
        ref = P * L**3 / (3 * E_STEEL * b * t**3 / 12)
        tol = 0.005  # DKT on 20 x 2: measured +0.015 %
    else:
        inertia, A, G = t * b**3 / 12, b * t, E_STEEL / 2
        ref = P * L**3 / (3 * E_STEEL * inertia) + P * L / (5 / 6 * G * A)  # Timoshenko beam
        # Allman converges as h² (measured -14 %, -4.1 %, -1.1 % on 20x2, 40x4, 80x8; CST:
        # -43 %, -16 %, -4.5 %); the rest is the fully clamped root, stiffer than a beam's
        tol = 0.02
    assert abs(delta / ref - 1) < tol, (delta, ref)


def test_pure_bending_stress_top_bottom():
    """Self-equilibrated end moments M on a free strip: σ_xx = ±6 M / (b t²), σ_yy = 0."""
    L, b, t, M = 60.0, 12.0, 2.0, 50.0
    pts, tris, tip, root, wts = strip(12, 4, L, b)
    root = root[np.argsort(pts[root, 1])]
    f = np.zeros(6 * len(pts))
    f[6 * tip + 4] = M * wts  # moment about +y at x = L ...
    f[6 * root + 4] = -M * wts  # ... and its opposite at x = 0
    # one fully fixed node removes the six rigid modes with zero reaction
    u = solve(pts, tris, t, E_STEEL, NU, {6 * root[0] + c: 0.0 for c in range(6)}, f)
    sig = shell_stress(pts[tris], u.reshape(-1, 6)[tris].reshape(-1, 18), t, E_STEEL, NU)
    s0 = 6 * M / (b * t**2)
    expected = np.zeros((3, 3, 3))
    expected[0, 0, 0], expected[2, 0, 0] = -s0, s0  # bottom compressed, top stretched
    # DKT reproduces constant curvature exactly: agreement to round-off
    np.testing.assert_allclose(sig, np.broadcast_to(expected, sig.shape), atol=1e-8 * s0)
    np.testing.assert_allclose(von_mises(sig[:, 2]), s0, rtol=1e-8)


def test_per_cell_properties_and_bad_input():
    X = np.random.default_rng(2).normal(size=(2, 3, 3))
    k = shell_stiffness(X, [1.0, 2.0], [70e3, 210e3], [0.33, 0.3])
    np.testing.assert_allclose(k[1], shell_stiffness(X[1:], 2.0, 210e3, 0.3)[0], rtol=1e-13)
    with pytest.raises(InputError, match="thickness"):
        shell_stiffness(X, [1.0, 0.0], 70e3, 0.3)
    with pytest.raises(InputError, match="Poisson"):
        shell_stiffness(X, 1.0, 70e3, 0.5)


def test_split_quads_keeps_orientation_and_area():
    pts = np.array([[0, 0, 0], [4, 0, 0], [5, 3, 0], [0, 2, 0]], float)
    tris, parent = split_quads(pts, np.array([[0, 1, 2, 3]]))
    X = pts[tris]
    np.testing.assert_allclose(shell_frames(X)[:, 2], [[0, 0, 1]] * 2)  # normal kept
    area = 0.5 * np.linalg.norm(np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), axis=1)
    assert area.sum() == pytest.approx(11.0) and parent.tolist() == [0, 0]  # shoelace
    assert set(tris[0]) & set(tris[1]) == {1, 3}  # diagonal 1-3 (4.47) beats 0-2 (5.83)
