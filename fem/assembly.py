"""Sparse assembly of batched element matrices into CSR.

The only loops here are over nothing: element matrices arrive as one
``(n_cells, m, m)`` array with their global DOF indices ``(n_cells, m)``.  When the DOFs
come in node triples (every solid, beam and shell here: node-major numbering) they are
summed as 3 × 3 blocks (a sort of block keys, ``np.bincount``, BSR → CSR); otherwise
scipy sums duplicate COO entries when converting to CSR.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def assemble_matrix(ke: np.ndarray, dofs: np.ndarray, n_dofs: int) -> sp.csr_matrix:
    """Global matrix from element matrices.

    Args:
        ke: ``(n_cells, m, m)`` element matrices in global DOF order of ``dofs``.
        dofs: ``(n_cells, m)`` global DOF index of each local row/column.
        n_dofs: size of the global matrix.

    Returns:
        ``(n_dofs, n_dofs)`` CSR matrix with duplicates summed and indices sorted.
    """
    ke = np.asarray(ke, dtype=float)
    dofs = np.asarray(dofs, dtype=np.int64)
    if ke.ndim != 3 or ke.shape[1] != ke.shape[2] or ke.shape[:2] != dofs.shape:
        raise ValueError(
            f"element matrices {ke.shape} do not match DOF table {dofs.shape}; "
            "expected (n_cells, m, m) and (n_cells, m)"
        )
    m = dofs.shape[1]
    if m % 3 == 0 and n_dofs % 3 == 0 and _node_triples(dofs):
        return _assemble_blocks(ke, dofs[:, ::3] // 3, n_dofs)
    # int32 indices halve the memory of the COO triplets and speed up coo → csr.
    itype = np.int32 if n_dofs < 2**31 - 1 else np.int64
    d = dofs.astype(itype, copy=False)
    rows = np.repeat(d, m, axis=1).ravel()
    cols = np.tile(d, (1, m)).ravel()
    k = sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(n_dofs, n_dofs)).tocsr()
    k.sum_duplicates()
    k.sort_indices()
    return k


def _node_triples(dofs: np.ndarray) -> bool:
    """Whether every element's DOFs come in aligned triples ``3b, 3b+1, 3b+2`` (node-major
    numbering: a solid node's ux uy uz, a 6-DOF node's translations then rotations)."""
    t = dofs.reshape(dofs.shape[0], -1, 3)
    return bool(np.all(t[..., 0] % 3 == 0) and np.all(t[..., 1:] == t[..., :1] + np.arange(1, 3)))


def _assemble_blocks(ke: np.ndarray, blocks: np.ndarray, n_dofs: int) -> sp.csr_matrix:
    """Assemble by 3 × 3 blocks: one sort of the ``n_cells · nb²`` block keys and nine
    bincounts, instead of a COO → CSR pass over nine times as many scalar entries
    (measured 1.56 → 0.80 s for 40,000 TET10 cells), then BSR → CSR.

    Args:
        ke: ``(n_cells, 3 nb, 3 nb)`` element matrices; blocks: ``(n_cells, nb)`` block
            index (DOF // 3) of each triple.
    """
    e, nb = blocks.shape
    n_blocks = n_dofs // 3
    b = blocks.astype(np.int64)
    key = (np.repeat(b, nb, axis=1) * n_blocks + np.tile(b, (1, nb))).ravel()
    order = np.argsort(key)
    sorted_key = key[order]
    new = np.concatenate([[True], sorted_key[1:] != sorted_key[:-1]])
    group = np.empty(key.size, np.int64)
    group[order] = np.cumsum(new) - 1  # the unique block each element block adds into
    key = sorted_key[new]
    ke5 = ke.reshape(e, nb, 3, nb, 3)
    summed = np.empty((key.size, 3, 3))
    for i in range(3):  # nine scatter-adds of one block component each (no big gather)
        for j in range(3):
            summed[:, i, j] = np.bincount(
                group, weights=ke5[:, :, i, :, j].ravel(), minlength=key.size
            )
    itype = np.int32 if n_dofs < 2**31 - 1 else np.int64
    rows, cols = (key // n_blocks), (key % n_blocks).astype(itype)
    indptr = np.searchsorted(rows, np.arange(n_blocks + 1)).astype(itype)
    k = sp.bsr_matrix((summed, cols, indptr), shape=(n_dofs, n_dofs)).tocsr()
    k.sort_indices()
    return k


def assemble_vector(fe: np.ndarray, dofs: np.ndarray, n_dofs: int) -> np.ndarray:
    """Global vector from element vectors ``(n_cells, m)`` at ``dofs`` ``(n_cells, m)``."""
    fe = np.asarray(fe, dtype=float)
    dofs = np.asarray(dofs, dtype=np.int64)
    if fe.shape != dofs.shape:
        raise ValueError(f"element vectors {fe.shape} do not match DOF table {dofs.shape}")
    return np.bincount(dofs.ravel(), weights=fe.ravel(), minlength=n_dofs)
