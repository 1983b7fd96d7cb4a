"""fem/assembly.py: the 3 × 3 block path and the scalar COO path build the same matrix.

The reference is a dense sum of the element matrices written out in the test (np.add.at
on a dense array), so both paths are checked against something that shares none of
their sorting or summing code.
"""

from __future__ import annotations

import numpy as np
import pytest

from fem import assembly


def dense_reference(ke, dofs, n):
    A = np.zeros((n, n))
    r = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
    c = np.tile(dofs, (1, dofs.shape[1])).ravel()
    np.add.at(A, (r, c), ke.ravel())
    return A


@pytest.mark.parametrize("layout", ["solid nodes", "6-DOF nodes", "unaligned"])
def test_block_and_coo_assembly_equal_the_dense_sum(layout, monkeypatch):
    rng = np.random.default_rng(0)
    n_nodes, e = 30, 200
    if layout == "solid nodes":  # 3 DOFs a node, TET10-like cells of 10 nodes
        cells = np.array([rng.choice(n_nodes, 10, replace=False) for _ in range(e)])
        dofs = (3 * cells[:, :, None] + np.arange(3)).reshape(e, -1)
        n = 3 * n_nodes
    elif layout == "6-DOF nodes":  # beams: two 6-DOF nodes, offsets 6 apart
        cells = np.array([rng.choice(n_nodes, 2, replace=False) for _ in range(e)])
        dofs = (6 * cells[:, :, None] + np.arange(6)).reshape(e, -1)
        n = 6 * n_nodes
    else:  # triples not aligned to multiples of 3: the scalar path must take it
        cells = np.array([rng.choice(n_nodes, 2, replace=False) for _ in range(e)])
        dofs = (3 * cells[:, :, None] + 1 + np.arange(3)).reshape(e, -1)
        n = 3 * n_nodes + 3
    m = dofs.shape[1]
    ke = rng.standard_normal((e, m, m))
    ref = dense_reference(ke, dofs, n)
    assert assembly._node_triples(dofs) == (layout != "unaligned")
    K = assembly.assemble_matrix(ke, dofs, n)
    assert np.abs(K.toarray() - ref).max() <= 1e-13 * np.abs(ref).max()
    assert K.has_sorted_indices
    monkeypatch.setattr(assembly, "_node_triples", lambda d: False)  # force the COO path
    K2 = assembly.assemble_matrix(ke, dofs, n)
    assert np.abs(K2.toarray() - ref).max() <= 1e-13 * np.abs(ref).max()


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_model_assembly_in_chunks_and_threads_equals_the_dense_sum(workers, monkeypatch):
    """fem.solve.analysis.assemble splits cells into chunks and a big chunk over threads;
    every split must give the dense sum of all element matrices and body loads (chunks of
    7 of the 48 cells, threads from 5 cells on: full and partial chunks, uneven shares)."""
    from helpers import box_tet4, material, to_tet10

    from fem import elements
    from fem.model import Gravity, Model, Part
    from fem.solve import analysis

    pts, cells = to_tet10(*box_tet4((2, 2, 2), (2.0, 1.5, 1.0), distort=0.2, seed=1))
    part = Part("block", "tet10", cells, material())
    model = Model(pts, (part,), gravity=Gravity(np.array([0.0, 0.0, -9810.0])))
    monkeypatch.setattr(analysis, "CHUNK_CELLS", 7)
    monkeypatch.setattr(analysis, "THREAD_CELLS", 5)
    monkeypatch.setattr(analysis, "WORKERS", workers)
    dm = analysis.build_dofmap(model)
    K, fg = analysis.assemble(model, dm)
    dofs = dm.element_dofs(cells, 3)
    ref = dense_reference(elements.stiffness(part, pts[cells]), dofs, dm.n_dofs)
    f_ref = np.zeros(dm.n_dofs)
    np.add.at(
        f_ref,
        dofs.ravel(),
        elements.body_load(part, pts[cells], model.gravity.acceleration).ravel(),
    )
    assert cells.shape[0] == 48
    assert np.abs(K.toarray() - ref).max() < 1e-12 * np.abs(ref).max()
    assert np.abs(fg - f_ref).max() < 1e-12 * np.abs(f_ref).max()
