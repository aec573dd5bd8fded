"""Coordinates of symmetric tensors: the Frobenius-orthonormal (Mandel) basis."""

from __future__ import annotations

import numpy as np


def sym_basis(d: int) -> np.ndarray:
    """Frobenius-orthonormal basis of symmetric d x d matrices, shape (D, d, d).

    Order: diagonal (11, 22[, 33]) then off-diagonal (12[, 13, 23]) scaled by 1/sqrt(2).
    """
    out = []
    for i in range(d):
        e = np.zeros((d, d))
        e[i, i] = 1.0
        out.append(e)
    for i in range(d):
        for j in range(i + 1, d):
            e = np.zeros((d, d))
            e[i, j] = e[j, i] = 1.0 / np.sqrt(2.0)
            out.append(e)
    return np.array(out)


def to_mandel(S: np.ndarray) -> np.ndarray:
    """Coordinates of the symmetric part of S (..., d, d) in :func:`sym_basis`."""
    S = np.asarray(S)
    d = S.shape[-1]
    B = sym_basis(d)
    return np.einsum("pij,...ij->...p", B, S)


def from_mandel(v: np.ndarray, d: int) -> np.ndarray:
    """Symmetric matrices from Mandel coordinates (..., D)."""
    return np.einsum("pij,...p->...ij", sym_basis(d), np.asarray(v))
