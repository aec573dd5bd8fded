"""What the sections share: tolerances and comparisons of tensor subspaces."""

from __future__ import annotations

import numpy as np

from granstress.core.linalg import to_mandel
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.report.core import subspace_distance

#: Tolerance on subspace distances between a closed form and the engine.
SUBSPACE_TOL = 1e-9
#: Tolerance on relative round-off-sized residuals.
ROUNDOFF_TOL = 1e-10


def mandel(stack: np.ndarray) -> np.ndarray:
    """Mandel rows of a stack of d x d matrices (their symmetric parts).

    Parameters
    ----------
    stack : ndarray, shape (m, d, d)

    Returns
    -------
    ndarray, shape (m, d (d + 1) / 2)
        ``(0, 3)`` for an empty stack.
    """
    stack = np.asarray(stack, dtype=float)
    if stack.size == 0:
        return np.zeros((0, 3))
    return to_mandel(stack).reshape(len(stack), -1)


def dist(A: np.ndarray, B: np.ndarray) -> float:
    """Subspace distance between the spans of two stacks of symmetric matrices.

    Parameters
    ----------
    A, B : ndarray, shape (m, d, d) and (p, d, d)

    Returns
    -------
    float
        See :func:`granstress.report.core.subspace_distance`.
    """
    return subspace_distance(mandel(A), mandel(B))


def rank(rows: np.ndarray, rtol: float = 1e-8) -> int:
    """Number of singular values of ``rows`` above ``rtol`` times the largest.

    Parameters
    ----------
    rows : ndarray, shape (m, n)
    rtol : float

    Returns
    -------
    int
    """
    sv = np.linalg.svd(rows, compute_uv=False)
    return int(np.count_nonzero(sv > rtol * sv[0]))


def n_T(an: PeriodicAnalysis) -> int:
    """Number of differential equations of a law (0 for hyper- and hypostatic arrays).

    Parameters
    ----------
    an : PeriodicAnalysis

    Returns
    -------
    int
    """
    if an.class_ in ("hyperstatic", "hypostatic"):
        return 0
    return len(an.differential_equations)


def tally(counts: dict, key: object) -> None:
    """Add one to ``counts[key]`` (a histogram kept in first-seen order)."""
    counts[key] = counts.get(key, 0) + 1
