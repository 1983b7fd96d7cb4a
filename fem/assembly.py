"""Sparse assembly of batched element matrices, COO → CSR.

The only loops here are over nothing: element matrices arrive as one
``(n_cells, m, m)`` array with their global DOF indices ``(n_cells, m)``;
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
    # int32 indices halve the memory of the COO triplets and speed up coo → csr.
    itype = np.int32 if n_dofs < 2**31 - 1 else np.int64
    d = dofs.astype(itype, copy=False)
    rows = np.repeat(d, m, axis=1).ravel()
    cols = np.tile(d, (1, m)).ravel()
    k = sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(n_dofs, n_dofs)).tocsr()
    k.sum_duplicates()
    k.sort_indices()
    return k


def assemble_vector(fe: np.ndarray, dofs: np.ndarray, n_dofs: int) -> np.ndarray:
    """Global vector from element vectors ``(n_cells, m)`` at ``dofs`` ``(n_cells, m)``."""
    fe = np.asarray(fe, dtype=float)
    dofs = np.asarray(dofs, dtype=np.int64)
    if fe.shape != dofs.shape:
        raise ValueError(f"element vectors {fe.shape} do not match DOF table {dofs.shape}")
    return np.bincount(dofs.ravel(), weights=fe.ravel(), minlength=n_dofs)
