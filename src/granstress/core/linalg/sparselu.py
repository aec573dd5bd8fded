"""Sparse LU factorisation: column orderings (nested dissection), a permuted LU,
a norm estimate, and the perturbation that lets a singular matrix factorise."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp


def _orthonormal(X: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the columns of X (thin QR, same number of columns)."""
    if X.shape[1] == 0:
        return X
    Q, _ = np.linalg.qr(X)
    return Q


def norm_estimate(A, iters: int = 40, seed: int = 0) -> float:
    """Largest singular value of a sparse matrix by power iteration on ``A^T A``.

    Parameters
    ----------
    A : sparse or dense array, shape (m, n)
    iters : int
        Power steps; the estimate is a lower bound that converges from below.

    Returns
    -------
    float
    """
    n = A.shape[1]
    if n == 0 or A.shape[0] == 0:
        return 0.0
    x = np.random.default_rng(seed).standard_normal(n)
    x /= np.linalg.norm(x)
    s = 0.0
    for _ in range(iters):
        y = A.T @ (A @ x)
        ny = float(np.linalg.norm(y))
        if ny == 0.0:
            return 0.0
        s_new = np.sqrt(ny)
        x = y / ny
        if abs(s_new - s) <= 1e-4 * s_new:
            s = s_new
            break
        s = s_new
    return float(s)


def nested_dissection(A, coords: np.ndarray, scale: np.ndarray, leaf: int = 16) -> np.ndarray:
    """Column ordering of a sparse matrix by geometric nested dissection of its rows.

    The rows (equations) carry positions ``coords`` (fractional coordinates in the
    periodic cell, in [0, 1)); a set of rows is split at the median of its longest
    extent (fractional extent times ``scale``, the lengths of the cell vectors), and the
    columns touching rows on both sides (the contacts across the cut, and across the
    periodic boundary) are ordered after both halves, recursively. This bounds the
    fill of an LU with partial pivoting by that of a nested-dissection Cholesky
    factor of ``A^T A``, which for a d-dimensional network grows like that of a
    d-dimensional mesh.

    Parameters
    ----------
    A : sparse array, shape (m, n)
    coords : ndarray, shape (m, d)
    scale : ndarray, shape (d,)
    leaf : int
        Sets of at most this many columns are not split further.

    Returns
    -------
    ndarray of int, shape (n,)
        A permutation of the columns.
    """
    import scipy.sparse as sp

    A = sp.csc_array(A)
    m, n = A.shape
    indptr, indices = A.indptr, A.indices
    side = np.zeros(m, dtype=np.int64)
    parts: list[np.ndarray] = []
    # explicit stack of (columns, rows, is_separator); separators are emitted after
    # their two halves (post-order)
    stack: list[tuple[np.ndarray, np.ndarray | None]] = [(np.arange(n), np.arange(m))]
    while stack:
        cols, rows = stack.pop()
        if rows is None:  # a separator (or leaf) to emit
            parts.append(cols)
            continue
        if len(cols) <= leaf or len(rows) < 2:
            parts.append(cols)
            continue
        c = coords[rows]
        ext = (c.max(axis=0) - c.min(axis=0)) * scale
        ax = int(np.argmax(ext))
        med = np.median(c[:, ax])
        left = c[:, ax] < med
        if left.all() or not left.any():
            parts.append(cols)
            continue
        side[rows[left]] = 0
        side[rows[~left]] = 1
        lens = indptr[cols + 1] - indptr[cols]
        starts = indptr[cols]
        idx = np.repeat(starts - np.cumsum(lens) + lens, lens) + np.arange(int(lens.sum()))
        cid = np.repeat(np.arange(len(cols)), lens)
        right_count = np.bincount(cid, weights=side[indices[idx]], minlength=len(cols))
        in_left = right_count == 0
        in_right = right_count == lens
        sep = ~(in_left | in_right)
        # post-order: left half, right half, separator -> push in reverse
        stack.append((cols[sep], None))
        stack.append((cols[in_right], rows[~left]))
        stack.append((cols[in_left], rows[left]))
    order = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)
    return order.astype(np.int64)


class PermutedLU:
    """LU of ``F[:, perm]`` (SuperLU, no further column ordering) solving with F.

    Parameters
    ----------
    lu : scipy.sparse.linalg.SuperLU
        Factorisation of ``F[:, perm]``.
    perm : ndarray of int
    """

    def __init__(self, lu, perm: np.ndarray) -> None:
        self.lu = lu
        self.perm = perm

    def solve(self, b: np.ndarray, trans: str = "N") -> np.ndarray:
        """``F^{-1} b`` (``trans="N"``) or ``F^{-T} b`` (``trans="T"``)."""
        if trans == "N":
            y = self.lu.solve(b)
            x = np.empty_like(y)
            x[self.perm] = y
            return x
        return self.lu.solve(b[self.perm], trans="T")


def sparse_lu(F, scale: float = 1.0, seed: int = 0, perm: np.ndarray | None = None):
    """SuperLU factorisation of a square sparse matrix with a COLAMD column ordering,
    or with the column ordering ``perm`` (then a :class:`PermutedLU`).

    A matrix that is singular in floating point factorises (its smallest pivots are
    round-off); only an exactly zero pivot stops SuperLU. Then the non-zeros are
    perturbed by ``1e-13 * scale`` (random, same pattern) and, if that is not enough
    (a structurally singular matrix), a diagonal of that size is added. Either
    perturbation is far below round-off of the null vectors computed with the
    factors, which are checked against ``F`` itself by the caller.

    Parameters
    ----------
    F : sparse array, shape (N, N)
    scale : float
        Size of the matrix (its largest singular value).

    Returns
    -------
    scipy.sparse.linalg.SuperLU
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    F = sp.csc_array(F, dtype=float)
    spec = "COLAMD"
    if perm is not None:
        F = sp.csc_array(F[:, perm])
        spec = "NATURAL"

    def wrap(lu):
        return lu if perm is None else PermutedLU(lu, perm)

    try:
        return wrap(splu(F, permc_spec=spec))
    except RuntimeError:
        pass
    rng = np.random.default_rng(seed)
    G = F.copy()
    G.data = G.data + 1e-13 * max(scale, 1.0) * rng.standard_normal(G.nnz)
    try:
        return wrap(splu(G, permc_spec=spec))
    except RuntimeError:
        pass
    n = F.shape[0]
    d = 1e-13 * max(scale, 1.0) * (1.0 + rng.random(n))
    return wrap(splu((G + sp.diags_array(d)).tocsc(), permc_spec=spec))


def smallest_eigenvalues(
    A: sp.spmatrix, solve: Callable[[np.ndarray], np.ndarray], cut: float, block: int = 8,
    rtol: float = 1e-8,
) -> np.ndarray:  # fmt: skip
    """Smallest-magnitude eigenvalues of a symmetric sparse ``A``, sorted.

    Shift-invert Lanczos about 0 with the given solve of ``A`` (a sparse LU's), in
    blocks of ``block`` that double until one eigenvalue has magnitude above ``cut``
    (so every eigenvalue below ``cut`` is found) or all but one are computed.

    Parameters
    ----------
    A : scipy.sparse matrix
        Symmetric, ``n x n``.
    solve : callable
        ``x = A^{-1} b`` (the LU of ``A``, or of ``A`` slightly shifted).
    cut : float
        The magnitude that one eigenvalue of the block must exceed.
    block : int
        Eigenvalues of the first block.
    rtol : float
        Relative accuracy of the eigenvalues (``eigsh``'s ``tol``).

    Returns
    -------
    numpy.ndarray
    """
    from scipy.sparse.linalg import LinearOperator, eigsh

    n = A.shape[0]
    op = LinearOperator((n, n), matvec=solve, dtype=float)
    rng = np.random.default_rng(0)
    k = block
    while True:
        k = min(k, n - 1)
        lam = eigsh(
            A, k=k, sigma=0.0, OPinv=op, which="LM", return_eigenvectors=False,
            v0=rng.standard_normal(n), tol=rtol,
        )  # fmt: skip
        if np.any(np.abs(lam) > cut) or k >= n - 1:
            return np.sort(lam)
        k *= 2
