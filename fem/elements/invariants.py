"""Stress measures shared by every element family."""

from __future__ import annotations

import numpy as np


def von_mises(sigma: np.ndarray) -> np.ndarray:
    """Von Mises equivalent stress ``sqrt(3/2 s:s)`` of tensors ``(..., 3, 3)`` → ``(...)``, MPa.

    ``s`` is the deviatoric part of ``sigma`` (Hill, *Plasticity*, 1950, ch. II).
    """
    sigma = np.asarray(sigma, dtype=float)
    dev = sigma - np.trace(sigma, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) / 3.0
    return np.sqrt(1.5 * np.einsum("...ij,...ij->...", dev, dev))


def principal_stresses(sigma: np.ndarray) -> np.ndarray:
    """Principal stresses σ1 ≥ σ2 ≥ σ3 of symmetric tensors ``(..., 3, 3)`` → ``(..., 3)``, MPa.

    The eigenvalues of the Cauchy stress (:func:`numpy.linalg.eigvalsh`, symmetric input),
    largest first.
    """
    sigma = np.asarray(sigma, dtype=float)
    return np.linalg.eigvalsh(sigma)[..., ::-1]


def principal_of_axial_shear(sigma: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """σ1, σ3 of the plane state of a beam fibre (axial σ, shear τ), same shapes, MPa.

    Mohr's circle: σ1,3 = σ/2 ± sqrt((σ/2)² + τ²).
    """
    r = np.hypot(0.5 * np.asarray(sigma, float), np.asarray(tau, float))
    return 0.5 * sigma + r, 0.5 * sigma - r
