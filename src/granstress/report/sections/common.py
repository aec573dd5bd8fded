"""What the sections share: tolerances and comparisons of tensor subspaces."""

from __future__ import annotations

import numpy as np

from granstress.core.linalg import RANK_RTOL, orth, span_distance, to_mandel
from granstress.periodic.analysis import PeriodicAnalysis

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
        See :func:`granstress.core.linalg.span_distance`.
    """
    return span_distance(mandel(A), mandel(B), "stack")[0]


def rank(rows: np.ndarray, rtol: float = RANK_RTOL) -> int:
    """Dimension of the span of ``rows``: the rank rule of :func:`granstress.core.linalg.orth`
    on the rows divided by their Frobenius norm (a span does not depend on scale).

    Parameters
    ----------
    rows : ndarray, shape (m, n)
    rtol : float

    Returns
    -------
    int
    """
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    nrm = float(np.linalg.norm(rows)) if rows.size else 0.0
    if nrm == 0.0:
        return 0
    return orth((rows / nrm).T, "rows", rtol)[1].rank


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
