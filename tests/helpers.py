"""Small canonical meshes and independent reference tools for the FEM verification tests.

Everything here is written from the textbook definitions, not from ``fem/``, so that
tests compare the code under test against something that does not share its bugs:
the VTK edge table, a structured Kuhn (Freudenthal) tetrahedral box, a Voigt
B-matrix stiffness, collapsed Gauss–Legendre quadrature on triangles.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from materials import Material

#: VTK quadratic tetra: mid-edge node 4 + k sits on the edge VTK_TET10_EDGES[k]
#: (VTK file-format documentation, VTK_QUADRATIC_TETRA).
VTK_TET10_EDGES = np.array([[0, 1], [1, 2], [2, 0], [0, 3], [1, 3], [2, 3]])
#: Faces of a positively oriented tetrahedron, outward by the right-hand rule.
TET_FACES = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])


def material(E: float = 210_000.0, nu: float = 0.3, density: float = 7.85e-9) -> Material:
    """An inline isotropic material (MPa, tonne/mm³)."""
    return Material("inline", f"test E={E} nu={nu}", E, nu, density, 355.0, "test")


def signed_volumes(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Corner-tetrahedron volumes ``(n_cells,)`` mm³ (positive = right-handed)."""
    X = points[cells[:, :4]]
    return (
        np.einsum("ei,ei->e", X[:, 1] - X[:, 0], np.cross(X[:, 2] - X[:, 0], X[:, 3] - X[:, 0])) / 6
    )


def reference_tet(kind: str) -> tuple[np.ndarray, np.ndarray]:
    """The reference tetrahedron as a one-cell mesh (points, cells) in VTK node order."""
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    c = np.arange(4)[None, :]
    if kind == "tet4":
        return p, c
    p10, c10 = to_tet10(p, c)
    return p10[c10[0]], np.arange(10)[None, :]


def box_tet4(
    n: tuple[int, int, int],
    lengths: tuple[float, float, float] = (1.0, 1.0, 1.0),
    distort: float = 0.0,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Structured box ``[0, Lx] × [0, Ly] × [0, Lz]`` of 6 n_x n_y n_z Kuhn tetrahedra.

    Each hexahedron is cut along its main diagonal into the six tetrahedra
    ``0 → e_σ1 → e_σ1 + e_σ2 → (1,1,1)`` (one per permutation σ); the split is
    translation invariant, so the mesh is conforming.  ``distort`` moves every interior
    node by a uniform random offset of up to ``distort`` × the local spacing per axis.
    """
    nx, ny, nz = n
    axes = [np.linspace(0.0, L, k + 1) for L, k in zip(lengths, n, strict=True)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])

    def nid(i, j, k):
        return (i * (ny + 1) + j) * (nz + 1) + k

    ii, jj, kk = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    ii, jj, kk = ii.ravel(), jj.ravel(), kk.ravel()
    tets = []
    for perm in itertools.permutations(range(3)):
        path = [np.zeros(3, int)]
        for ax in perm:
            step = path[-1].copy()
            step[ax] = 1
            path.append(step)
        tets.append(np.column_stack([nid(ii + d[0], jj + d[1], kk + d[2]) for d in path]))
    cells = np.vstack(tets)
    if distort:
        rng = np.random.default_rng(seed)
        h = np.array([L / k for L, k in zip(lengths, n, strict=True)])
        interior = np.all((pts > 1e-12) & (pts < np.array(lengths) - 1e-12), axis=1)
        pts[interior] += distort * h * rng.uniform(-1, 1, (interior.sum(), 3))
    vol = signed_volumes(pts, cells)
    cells[vol < 0] = cells[vol < 0][:, [0, 2, 1, 3]]
    if np.any(np.abs(signed_volumes(pts, cells)) < 1e-12 * np.prod(lengths) / cells.shape[0]):
        raise ValueError("distortion too large: degenerate tetrahedron")
    return pts, cells


def to_tet10(points: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Add straight mid-edge nodes (VTK order) to a TET4 mesh → (points, (n, 10) cells)."""
    e = cells[:, VTK_TET10_EDGES]  # (n, 6, 2)
    key = np.sort(e.reshape(-1, 2), axis=1)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    mid = 0.5 * (points[uniq[:, 0]] + points[uniq[:, 1]])
    new = points.shape[0] + inv.reshape(-1, 6)
    return np.vstack([points, mid]), np.hstack([cells, new])


def boundary_facets(cells: np.ndarray) -> np.ndarray:
    """Boundary faces ``(m, 3 | 6)`` (TRI3 or VTK TRI6), outward for positive cells."""
    faces = cells[:, TET_FACES].reshape(-1, 3)
    key = np.sort(faces, axis=1)
    _, idx, cnt = np.unique(key, axis=0, return_index=True, return_counts=True)
    keep = idx[cnt == 1]
    if cells.shape[1] == 4:
        return faces[keep]
    # mid-edge node of every corner pair of the tetra, to complete the TRI6 faces
    lut = {}
    for k, (a, b) in enumerate(VTK_TET10_EDGES):
        lut[(a, b)] = lut[(b, a)] = 4 + k
    loc = TET_FACES.reshape(-1, 3)
    cell_of = keep // 4
    local = loc[keep % 4]
    mids = np.array([[lut[(f[0], f[1])], lut[(f[1], f[2])], lut[(f[2], f[0])]] for f in local])
    return np.hstack([faces[keep], cells[cell_of[:, None], mids]])


def voigt_D(E: float, nu: float) -> np.ndarray:
    """Isotropic elasticity matrix, Voigt order xx yy zz yz xz xy (engineering shear)."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    D = np.zeros((6, 6))
    D[:3, :3] = lam
    D[np.arange(3), np.arange(3)] += 2 * mu
    D[np.arange(3, 6), np.arange(3, 6)] = mu
    return D


def stress_of_strain(eps: np.ndarray, E: float, nu: float) -> np.ndarray:
    """σ (3, 3) from ε (3, 3) through the Voigt matrix (independent of fem.solid.stress)."""
    v = np.array([eps[0, 0], eps[1, 1], eps[2, 2], 2 * eps[1, 2], 2 * eps[0, 2], 2 * eps[0, 1]])
    s = voigt_D(E, nu) @ v
    return np.array([[s[0], s[5], s[4]], [s[5], s[1], s[3]], [s[4], s[3], s[2]]])


def b_matrix_stiffness(dN: np.ndarray, dV: np.ndarray, E: float, nu: float) -> np.ndarray:
    """Textbook K = Σ_q Bᵀ D B dV for one cell; ``dN`` (q, a, 3), ``dV`` (q,)."""
    q, a, _ = dN.shape
    D = voigt_D(E, nu)
    K = np.zeros((3 * a, 3 * a))
    for k in range(q):
        B = np.zeros((6, 3 * a))
        for n in range(a):
            gx, gy, gz = dN[k, n]
            B[:, 3 * n : 3 * n + 3] = [
                [gx, 0, 0],
                [0, gy, 0],
                [0, 0, gz],
                [0, gz, gy],
                [gz, 0, gx],
                [gy, gx, 0],
            ]
        K += B.T @ D @ B * dV[k]
    return K


def rigid_modes(points: np.ndarray) -> np.ndarray:
    """``(3 n, 6)`` node-major rigid-body modes: three translations, three rotations."""
    n = points.shape[0]
    R = np.zeros((n, 3, 6))
    R[:, :, :3] = np.eye(3)
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        R[:, :, 3 + j] = np.cross(e, points)
    return R.reshape(3 * n, 6)


def tri_gauss(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Collapsed (Duffy) Gauss–Legendre rule on the reference triangle, exact to 2m − 2.

    Returns points ``(m², 2)`` and weights ``(m²,)`` summing to 1/2.
    """
    x, w = np.polynomial.legendre.leggauss(m)
    x, w = 0.5 * (x + 1), 0.5 * w
    u, v = np.meshgrid(x, x, indexing="ij")
    wu, wv = np.meshgrid(w, w, indexing="ij")
    pts = np.column_stack([u.ravel(), (v * (1 - u)).ravel()])
    return pts, (wu * wv * (1 - u)).ravel()


def tri_shape(k: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """TRI3/TRI6 (VTK: mids on (0,1), (1,2), (2,0)) shape functions and ∂/∂(ξ, η)."""
    L = np.column_stack([1 - xi[:, 0] - xi[:, 1], xi[:, 0], xi[:, 1]])
    dL = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    if k == 3:
        return L, np.broadcast_to(dL, (xi.shape[0], 3, 2))
    pairs = [(0, 1), (1, 2), (2, 0)]
    N = [L[:, i] * (2 * L[:, i] - 1) for i in range(3)] + [4 * L[:, a] * L[:, b] for a, b in pairs]
    dN = [(4 * L[:, i, None] - 1) * dL[i] for i in range(3)] + [
        4 * (L[:, b, None] * dL[a] + L[:, a, None] * dL[b]) for a, b in pairs
    ]
    return np.column_stack(N), np.stack(dN, axis=1)


def consistent_traction(
    points: np.ndarray, facets: np.ndarray, traction, order: int = 6
) -> np.ndarray:
    """Nodal forces ``(n_points, 3)`` of a traction field ``t(x)`` ``(q, 3) → (q, 3)`` N/mm².

    f_a = ∫ N_a t dA with a collapsed Gauss rule (exact for polynomial t up to the rule).
    """
    xi, w = tri_gauss(order)
    N, dN = tri_shape(facets.shape[1], xi)
    X = points[facets]  # (e, k, 3)
    x = np.einsum("qa,eai->eqi", N, X)
    t1 = np.einsum("qa,eai->eqi", dN[:, :, 0], X)
    t2 = np.einsum("qa,eai->eqi", dN[:, :, 1], X)
    dA = np.linalg.norm(np.cross(t1, t2), axis=2) * w
    tv = traction(x.reshape(-1, 3)).reshape(x.shape)
    fe = np.einsum("eq,qa,eqi->eai", dA, N, tv)
    f = np.zeros((points.shape[0], 3))
    np.add.at(f, facets.ravel(), fe.reshape(-1, 3))
    return f


def monomial_integral_tet(a: int, b: int, c: int) -> float:
    """∫ ξ^a η^b ζ^c over the reference tetrahedron = a! b! c! / (a + b + c + 3)!."""
    return math.factorial(a) * math.factorial(b) * math.factorial(c) / math.factorial(a + b + c + 3)


def monomial_integral_tri(a: int, b: int) -> float:
    """∫ ξ^a η^b over the reference triangle = a! b! / (a + b + 2)!."""
    return math.factorial(a) * math.factorial(b) / math.factorial(a + b + 2)


def zoo() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Tiny canonical meshes (points, cells), meshio-zoo style."""
    p4, c4 = reference_tet("tet4")
    skew = np.array([[0.1, -0.2, 0.05], [2.0, 0.3, -0.1], [0.4, 1.7, 0.2], [0.3, 0.5, 1.4]])
    cube = box_tet4((1, 1, 1))
    return {
        "ref_tet4": (p4, c4),
        "ref_tet10": reference_tet("tet10"),
        "skew_tet4": (skew, c4),
        "skew_tet10": to_tet10(skew, c4),
        "cube6_tet4": cube,
        "cube6_tet10": to_tet10(*cube),
        "distorted_tet4": box_tet4((3, 3, 3), (2.0, 1.5, 1.0), distort=0.25, seed=3),
    }


def tet_gauss(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Collapsed (Duffy) Gauss–Legendre rule on the reference tetrahedron, exact to 2m − 3.

    ξ = u, η = v (1 − u), ζ = w (1 − u)(1 − v), Jacobian (1 − u)² (1 − v).
    Returns points ``(m³, 3)`` and weights ``(m³,)`` summing to 1/6.
    """
    x, w = np.polynomial.legendre.leggauss(m)
    x, w = 0.5 * (x + 1), 0.5 * w
    u, v, s = (a.ravel() for a in np.meshgrid(x, x, x, indexing="ij"))
    wu, wv, ws = (a.ravel() for a in np.meshgrid(w, w, w, indexing="ij"))
    pts = np.column_stack([u, v * (1 - u), s * (1 - u) * (1 - v)])
    return pts, wu * wv * ws * (1 - u) ** 2 * (1 - v)


def run_ccx(ccx: str, cwd, stem: str) -> None:
    """Run CalculiX on ``cwd/stem.inp`` (one thread, a clean environment); raises when ccx
    fails."""
    import subprocess

    subprocess.run(
        [ccx, "-i", stem],
        cwd=cwd,
        capture_output=True,
        timeout=300,
        check=True,
        env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )


def grid(nx: int, ny: int, a: float = 1.0, b: float = 1.0, jitter: float = 0.0, seed: int = 0):
    """Structured triangulation of [0, a] x [0, b] in the xy-plane.

    Diagonals alternate between neighbouring quads so the mesh has no preferred
    direction; ``jitter`` moves interior nodes by up to that fraction of a cell.

    Returns:
        points ``(n, 3)``, triangles ``(m, 3)`` (counter-clockwise, normal +z).
    """
    xs, ys = np.meshgrid(np.linspace(0, a, nx + 1), np.linspace(0, b, ny + 1), indexing="xy")
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    if jitter:
        rng = np.random.default_rng(seed)
        inner = (xs.ravel() > 0) & (xs.ravel() < a) & (ys.ravel() > 0) & (ys.ravel() < b)
        step = np.array([a / nx, b / ny])
        pts[inner, :2] += jitter * step * rng.uniform(-1, 1, (inner.sum(), 2))
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    i, j = i.ravel(), j.ravel()
    n00, n10 = i + (nx + 1) * j, i + 1 + (nx + 1) * j
    n01, n11 = n00 + nx + 1, n10 + nx + 1
    flip = (i + j) % 2 == 1
    t1 = np.where(flip[:, None], np.column_stack([n00, n10, n01]), np.column_stack([n00, n10, n11]))
    t2 = np.where(flip[:, None], np.column_stack([n10, n11, n01]), np.column_stack([n00, n11, n01]))
    return pts, np.vstack([t1, t2])
