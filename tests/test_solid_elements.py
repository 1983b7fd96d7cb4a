"""Element sanity for TET4/TET10: shape functions, quadrature, stiffness, node order.

References are closed forms (monomial integrals, Kronecker property, rigid motions)
and an independent Voigt B-matrix stiffness from tests/helpers.py.  Tolerances are
round-off: 1e-12 relative unless said otherwise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import (
    VTK_TET10_EDGES,
    b_matrix_stiffness,
    material,
    monomial_integral_tet,
    monomial_integral_tri,
    reference_tet,
    rigid_modes,
    signed_volumes,
    zoo,
)

from fem.elements import quadrature, solid, tet4, tet10
from fem.errors import InputError
from fem.mesh.files import load_mesh

ROOT = Path(__file__).resolve().parents[1]
KINDS = {"tet4": tet4, "tet10": tet10}
RNG = np.random.default_rng(7)


def random_points_in_tet(n: int) -> np.ndarray:
    """Uniform reference points (sorted uniforms give barycentric coordinates)."""
    u = np.sort(RNG.uniform(size=(n, 3)), axis=1)
    return np.column_stack([u[:, 0], u[:, 1] - u[:, 0], u[:, 2] - u[:, 1]])


@pytest.mark.parametrize("kind", ["tet4", "tet10"])
def test_partition_of_unity_and_zero_gradient_sum(kind):
    xi = random_points_in_tet(50)
    el = KINDS[kind]
    # Σ N_a = 1 and Σ ∇N_a = 0 identically: only round-off may remain.
    assert np.abs(el.shape(xi).sum(axis=1) - 1).max() < 1e-14
    assert np.abs(el.shape_grad(xi).sum(axis=1)).max() < 1e-13


@pytest.mark.parametrize("kind", ["tet4", "tet10"])
def test_kronecker_property_in_vtk_node_order(kind):
    # Node positions built from the VTK edge table, not from fem: N_a(X_b) = δ_ab.
    p, _ = reference_tet(kind)
    assert np.abs(KINDS[kind].shape(p) - np.eye(p.shape[0])).max() < 1e-14
    assert np.allclose(KINDS[kind].NODES, p, atol=1e-15)


@pytest.mark.parametrize("kind", ["tet4", "tet10"])
def test_gradients_match_finite_differences(kind):
    el = KINDS[kind]
    xi = random_points_in_tet(10)
    h = 1e-6
    fd = np.stack(
        [(el.shape(xi + h * e) - el.shape(xi - h * e)) / (2 * h) for e in np.eye(3)], axis=-1
    )
    # Central differences of a quadratic are exact up to round-off ~ eps / h ≈ 1e-10.
    assert np.abs(fd - el.shape_grad(xi)).max() < 1e-8


def test_tet10_reproduces_quadratic_fields():
    # Isoparametric completeness: Σ N_a p(X_a) = p(ξ) for every quadratic p.
    p, _ = reference_tet("tet10")
    xi = random_points_in_tet(30)

    def poly(x):
        return 1 + 2 * x[:, 0] - x[:, 1] + 3 * x[:, 0] * x[:, 2] - x[:, 1] ** 2 + 0.5 * x[:, 2] ** 2

    assert np.abs(tet10.shape(xi) @ poly(p) - poly(xi)).max() < 1e-13


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_tet_quadrature_exact_to_its_degree(degree):
    rule = quadrature.tet_rule(degree)
    x = rule.points
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            for c in range(degree + 1 - a - b):
                q = rule.weights @ (x[:, 0] ** a * x[:, 1] ** b * x[:, 2] ** c)
                assert q == pytest.approx(monomial_integral_tet(a, b, c), rel=1e-13, abs=1e-16)
    # ... and not beyond: the degree is sharp (the rule's claim is neither too low nor high).
    top = degree + 1
    errs = [
        abs(
            rule.weights @ (x[:, 0] ** a * x[:, 1] ** (top - a))
            - monomial_integral_tet(a, top - a, 0)
        )
        for a in range(top + 1)
    ]
    assert max(errs) > 1e-6
    assert rule.degree == degree


@pytest.mark.parametrize("degree", [1, 2, 4])
def test_triangle_quadrature_exact_to_its_degree(degree):
    rule = quadrature.tri_rule(degree)
    x = rule.points
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            q = rule.weights @ (x[:, 0] ** a * x[:, 1] ** b)
            # Dunavant's degree-4 points are printed to 15 digits: 1e-12 relative.
            assert q == pytest.approx(monomial_integral_tri(a, b), rel=1e-12)


@pytest.mark.parametrize("name", ["skew_tet4", "skew_tet10", "cube6_tet10", "distorted_tet4"])
def test_volume_is_sum_of_weights(name):
    pts, cells = zoo()[name]
    kind = "tet4" if cells.shape[1] == 4 else "tet10"
    geo = solid.geometry(kind, pts[cells])
    # Straight-sided cells: V = det/6 exactly.
    np.testing.assert_allclose(geo.dV.sum(axis=1), signed_volumes(pts, cells), rtol=1e-13)


@pytest.mark.parametrize("name", ["skew_tet4", "skew_tet10", "cube6_tet10"])
def test_stiffness_matches_b_matrix_form(name):
    pts, cells = zoo()[name]
    kind = "tet4" if cells.shape[1] == 4 else "tet10"
    E, nu = 70_000.0, 0.33
    geo = solid.geometry(kind, pts[cells])
    K = solid.stiffness(geo, E, nu)
    for e in range(cells.shape[0]):
        ref = b_matrix_stiffness(geo.dN[e], geo.dV[e], E, nu)
        # Two algebraically identical sums; round-off relative to the largest entry.
        assert np.abs(K[e] - ref).max() < 1e-12 * np.abs(ref).max()


def test_stiffness_blocks_of_cells_cover_every_cell(monkeypatch):
    """The kernel runs over blocks of cells: with blocks of 4 the six cells of the cube
    come in a full block and a partial one, and each must still be its B-matrix form."""
    pts, cells = zoo()["cube6_tet10"]
    monkeypatch.setattr(solid, "STIFFNESS_BLOCK", 4)
    geo = solid.geometry("tet10", pts[cells])
    K = solid.stiffness(geo, 70_000.0, 0.33)
    assert K.shape == (6, 30, 30)
    for e in range(6):
        ref = b_matrix_stiffness(geo.dN[e], geo.dV[e], 70_000.0, 0.33)
        assert np.abs(K[e] - ref).max() < 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("name", ["skew_tet4", "skew_tet10", "ref_tet10"])
def test_element_matrix_symmetric_psd_with_six_rigid_modes(name):
    pts, cells = zoo()[name]
    kind = "tet4" if cells.shape[1] == 4 else "tet10"
    K = solid.stiffness(solid.geometry(kind, pts[cells]), 210_000.0, 0.3)[0]
    scale = np.abs(K).max()
    assert np.abs(K - K.T).max() < 1e-14 * scale
    R = rigid_modes(pts[cells[0]])
    # Rigid motions carry zero force and zero strain energy (to round-off).
    assert np.abs(K @ R).max() < 1e-12 * scale * np.abs(R).max()
    assert np.abs(np.einsum("ik,ij,jk->k", R, K, R)).max() < 1e-12 * scale * np.abs(R).max() ** 2
    w = np.linalg.eigvalsh(K)
    # Exactly six zero eigenvalues, all others clearly positive (no spurious modes).
    assert np.abs(w[:6]).max() < 1e-11 * w[-1]
    assert w[6] > 1e-4 * w[-1]


def test_tet10_body_load_corner_and_edge_shares():
    # Uniform body force on a straight TET10: corners get −1/20, mid-edges +1/5 of ρ a V
    # (∫ L(2L−1) dV = −V/20, ∫ 4 La Lb dV = V/5; Zienkiewicz & Taylor vol. 1).
    pts, cells = zoo()["skew_tet10"]
    V = signed_volumes(pts, cells)[0]
    f = solid.body_load(solid.geometry("tet10", pts[cells]), 2.0, np.array([0.0, 0, -3.0]))
    fz = f.reshape(10, 3)[:, 2]
    np.testing.assert_allclose(fz[:4], 6.0 * V / 20, rtol=1e-13)
    np.testing.assert_allclose(fz[4:], -6.0 * V / 5, rtol=1e-13)


@pytest.mark.parametrize("kind", ["tet4", "tet10"])
def test_qp_to_nodes_is_exact_for_linear_fields(kind):
    pts, cells = zoo()[f"skew_{kind}"]
    el = KINDS[kind]
    rule = quadrature.tet_rule(el.STIFFNESS_DEGREE)
    X = pts[cells[0]]
    xq = el.shape(rule.points) @ X  # physical quadrature points

    def field(x):
        return 3.0 + x @ np.array([1.0, -2.0, 0.5])

    vals = field(xq)[None, :]
    out = solid.qp_to_nodes(kind, vals)[0]
    if kind == "tet4":  # one point: the constant is the centroid value
        np.testing.assert_allclose(out, field(X.mean(axis=0, keepdims=True))[0], rtol=1e-14)
    else:  # a linear field is recovered exactly at all ten nodes
        np.testing.assert_allclose(out, field(X), rtol=1e-12)


def test_inverted_cell_is_an_input_error():
    pts, cells = zoo()["skew_tet4"]
    with pytest.raises(InputError, match="inverted or degenerate"):
        solid.geometry("tet4", pts[cells[:, [0, 2, 1, 3]]])


def test_gmsh_tet10_node_order_is_vtk():
    # gmsh numbers the last two mid-edge nodes (2,3), (1,3); the loader must swap them.
    # Straight box edges: every mid-edge node lies at the midpoint of its VTK edge.
    m = load_mesh(ROOT / "cases/verification/cantilever.geo", order=2, size=5.0)
    kind, cells = m.cell_sets["beam"]
    assert kind == "tetra10"
    X = m.points[cells]
    mid = 0.5 * (X[:, VTK_TET10_EDGES[:, 0]] + X[:, VTK_TET10_EDGES[:, 1]])
    assert np.abs(X[:, 4:] - mid).max() < 1e-9  # gmsh writes coordinates to ~1e-16 mm
    assert (signed_volumes(m.points, cells) > 0).all()
    # and the whole block passes the isoparametric det J check
    geo = solid.geometry("tet10", X)
    assert geo.dV.sum() == pytest.approx(100 * 10 * 10, rel=1e-12)
    K = solid.stiffness(geo, material().E, material().nu)
    assert K.shape == (cells.shape[0], 30, 30)
