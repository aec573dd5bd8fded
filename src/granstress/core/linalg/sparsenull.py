"""Null spaces and rank decisions of large sparse matrices from one sparse LU.

The rank rule does not depend on the size of the matrix: the cut is the widest gap among
the Ritz singular values below ``rtol * s_max``, each null vector accepted must be a true
null vector (relative residual ``||A x|| / (s_max ||x||)`` below
:data:`~granstress.core.linalg.rank.NULL_RESIDUAL_RTOL`), and the decision is clear only
when the gap ratio is at least :data:`~granstress.core.linalg.rank.SPARSE_GAP_MIN`.
"""

from __future__ import annotations

import numpy as np

from granstress.core.linalg.rank import (
    NULL_RESIDUAL_RTOL,
    RANK_RTOL,
    SPARSE_GAP_MIN,
    RankDecision,
    Subspaces,
)
from granstress.core.linalg.sparselu import (
    _orthonormal,
    nested_dissection,
    norm_estimate,
    sparse_lu,
)

#: Cells with more unknowns than this are analysed with the sparse solver by default.
SPARSE_ANALYSIS_LIMIT = 2000


def _ritz(A, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ritz singular values of A on the orthonormal columns X, ascending, with vectors."""
    if X.shape[1] == 0:
        return np.zeros(0), X
    _, s, Vh = np.linalg.svd(A @ X, full_matrices=False)
    return s[::-1].copy(), X @ Vh[::-1].T


def _gap_cut(values: np.ndarray, cap: float, kmin: int, floor: float) -> int:
    """Number of null values: the widest gap among ascending ``values`` below ``cap``.

    Cut positions k (k values dropped) with ``values[k-1] <= cap`` and ``k >= kmin`` are
    compared by ``values[k] / max(values[k-1], floor)``; k = 0 (nothing dropped) by
    ``values[0] / floor``. ``kmin`` values are always dropped.
    """
    t = len(values)
    best_k, best = min(kmin, t), -1.0
    for k in range(min(kmin, t), t + 1):
        if k > 0 and values[k - 1] > cap and k > kmin:
            break
        below = floor if k == 0 else max(values[k - 1], floor)
        # past the last value only the cap is known to lie above (the caller makes sure
        # a value above the cap is among the values when it can)
        above = values[k] if k < t else cap
        ratio = above / below
        if ratio > best:
            best_k, best = k, ratio
    return best_k


def _square_null(F, lu, cap: float, floor: float, kmin: int, k0: int, max_k: int, rng):
    """Null spaces of the square sparse F from its LU, with the values either side.

    One round trip of block inverse iteration (``Y = F^{-T} X``, ``X = F^{-1} Y``)
    finds the null vectors at once (their amplification is 1 / round-off); the block
    grows until one of its Ritz values lies above ``cap``. The rest of the block, kept
    orthogonal to the null candidates on both sides, then iterates to the smallest
    non-zero singular values (the gap). The cut is ``_gap_cut`` over all Ritz
    values.

    Returns
    -------
    right, left : ndarray
        Orthonormal bases (N, k) of the right and left null vectors accepted.
    dropped, kept : ndarray
        Ritz singular values (ascending) of the null vectors accepted (right side) and
        the smallest kept ones.
    residual_left : float
        Largest Ritz singular value of the accepted left null vectors.
    """
    N = F.shape[0]
    q = min(kmin + k0, N)
    while True:
        out = _square_null_block(F, lu, cap, floor, kmin, q, max_k, rng)
        if out is not None:
            return out
        q = min(2 * q, max_k)


def _square_null_block(F, lu, cap: float, floor: float, kmin: int, q: int, max_k: int, rng):
    """``_square_null`` with a first block of q columns; None when every Ritz value
    found lies below ``cap`` (a cluster of small singular values larger than the block)
    and the block can still grow."""
    N = F.shape[0]
    while True:
        X = rng.standard_normal((N, q))
        Y = _orthonormal(lu.solve(X, trans="T"))
        X = _orthonormal(lu.solve(Y))
        sr, Xr = _ritz(F, X)
        sl, Yl = _ritz(F.T, Y)
        nc = int(np.count_nonzero(sr <= cap))
        if nc < q - 1 or q >= max_k:
            break
        q = min(2 * q, max_k)
    Nr = Xr[:, :nc]
    ncl = int(np.count_nonzero(sl <= cap))
    Nl = Yl[:, : max(ncl, nc)]
    # the smallest non-zero singular values: deflated block inverse iteration started
    # from the non-null Ritz vectors
    kept_vals, Z = sr[nc : nc + 3], Xr[:, nc : nc + 3]
    prev = kept_vals[0] if len(kept_vals) else None
    for _ in range(12 if Z.shape[1] else 0):
        W = lu.solve(Z, trans="T")
        W -= Nl @ (Nl.T @ W)
        W = _orthonormal(W)
        Z = lu.solve(W)
        Z -= Nr @ (Nr.T @ Z)
        Z -= Nr @ (Nr.T @ Z)
        Z = _orthonormal(Z)
        kept_vals, Z = _ritz(F, Z)
        if abs(kept_vals[0] - prev) <= 1e-2 * kept_vals[0]:
            break
        prev = kept_vals[0]
    vals = np.concatenate([sr[:nc], kept_vals])
    vecs = np.hstack([Nr, Z])
    order = np.argsort(vals, kind="stable")
    vals, vecs = vals[order], vecs[:, order]
    if (len(vals) == 0 or vals[-1] <= cap) and q < max_k:
        return None
    k = _gap_cut(vals, cap, kmin, floor)
    right = _orthonormal(vecs[:, :k])
    # left null vectors: as many as right ones (F is square)
    if ncl < k:
        # too few left candidates: one more transposed solve from the right ones
        Yk = _orthonormal(lu.solve(np.hstack([right, Nl]), trans="T"))
        sl, Yl = _ritz(F.T, Yk)
    left = _orthonormal(Yl[:, :k])
    res_left = float(np.max(_ritz(F.T, left)[0])) if k else 0.0
    return right, left, vals[:k], vals[k:], res_left


#: Borders of at most this many columns are dense Gaussian (generic with probability
#: one); wider ones are local (see ``_local_border``).
DENSE_BORDER_LIMIT = 512


def _local_border(A, p: int, rng):
    """p random columns: dense Gaussian up to :data:`DENSE_BORDER_LIMIT` columns, else
    sparse, each on the row pattern of a random column of A.

    Dense columns (of norm 1, entries far below those of A, so that partial pivoting
    leaves them to the end) add ``p * m`` entries to the LU.

    A column of the equilibrium matrix touches the equations of the two grains of one
    contact, so these extra columns act like extra contacts: local, which keeps the
    fill-in of the LU that of the matrix itself (dense or long-range random columns
    would fill it), and generic (random Gaussian values), which is all the bordering
    needs. Columns of A are drawn without replacement while there are enough.

    Returns
    -------
    csc_array, shape (m, p)
    """
    import scipy.sparse as sp

    A = sp.csc_array(A)
    m, n = A.shape
    if p == 0:
        return sp.csc_array((m, 0))
    if p <= DENSE_BORDER_LIMIT:
        return sp.csc_array(rng.standard_normal((m, p)) / np.sqrt(m))
    picks = rng.permutation(n)[:p] if p <= n else rng.integers(0, n, size=p)
    counts = np.diff(A.indptr)[picks]
    starts = A.indptr[picks]
    idx = np.repeat(starts - np.cumsum(counts) + counts, counts) + np.arange(int(counts.sum()))
    rows = A.indices[idx]
    cols = np.repeat(np.arange(p), counts)
    vals = rng.standard_normal(len(rows))
    B = sp.csc_array((vals, (rows, cols)), shape=(m, p))
    norms = np.sqrt(np.bincount(cols, weights=vals**2, minlength=p))
    norms[norms == 0] = 1.0
    return (B @ sp.diags_array(1.0 / norms)).tocsc()


def sparse_subspaces(
    A,
    what: str,
    rtol: float = RANK_RTOL,
    k0: int = 4,
    max_k: int | None = None,
    seed: int = 0,
    translations: int = 0,
    row_coords: np.ndarray | None = None,
    cell_scale: np.ndarray | None = None,
) -> Subspaces:
    """Null spaces of a large sparse matrix from one sparse LU.

    Method (square ``A``): a SuperLU factorisation of ``A`` itself (COLAMD ordering,
    partial pivoting; :func:`sparse_lu`), block inverse iteration on both sides with
    it, Rayleigh-Ritz with ``A`` for the singular values, and a deflated block for the
    smallest non-zero ones. A rectangular ``A`` (m x n) is first bordered to a square
    matrix by ``|m - n|`` random dense columns (m > n) or rows (n > m), which leaves
    the null space of the short side unchanged; the long side's null space, whose
    dimension then follows, comes from a second, non-singular bordered matrix
    ``[[A, B], [C^T, 0]]`` (Keller's bordering) with ``C`` (or ``B``) the null vectors
    already found.

    Rank rule (independent of the size of A): with ``s_max`` the largest singular value
    (power iteration) and ``cap = rtol * max(s_max, 1)``, the null vectors are those
    below the widest gap among the Ritz singular values under ``cap``
    (``_gap_cut``); ``translations`` of them at least on the left (the rigid
    translations of a periodic array). The decision reports the gap it relied on, the
    largest relative residual of the null vectors accepted, and is clear when the gap
    ratio is at least :data:`SPARSE_GAP_MIN` and that residual at most
    :data:`NULL_RESIDUAL_RTOL`.

    Parameters
    ----------
    A : sparse array, shape (m, n)
    what : str
        Name of the matrix in the decision.
    rtol : float
        Relative cap below which singular values may count as zero.
    k0 : int
        Initial block size beyond the known minimum nullity.
    max_k : int, optional
        Largest block.
    seed : int
        Seed of the random blocks and borders (results are deterministic).
    translations : int
        Known minimum left nullity (d for the equilibrium matrix of a periodic array).
    row_coords : ndarray, shape (m, d), optional
        Positions of the rows (fractional coordinates in the cell): the columns are then
        ordered by :func:`nested_dissection` (with ``cell_scale``, the lengths of the
        cell vectors) instead of COLAMD, which cuts the fill-in of 3D networks.
    cell_scale : ndarray, shape (d,), optional

    Returns
    -------
    Subspaces
        ``range_`` is not computed for the sparse path (empty, shape (m, 0)). Memory is
        that of the LU factors plus the null bases.
    """
    import scipy.sparse as sp

    A = sp.csr_array(A, dtype=float)
    A.sum_duplicates()
    m, n = A.shape
    rng = np.random.default_rng(seed)
    smax = norm_estimate(A, seed=seed)
    cap = rtol * max(smax, 1.0)
    floor = np.finfo(float).eps * max(smax, 1e-300)
    p = abs(m - n)
    # minimum nullity of the short side
    if m >= n:
        kmin = max(0, n - (m - translations))
    else:
        kmin = translations
    if m > n:
        F = sp.hstack([A, _local_border(A, p, rng)], format="csc")
    elif n > m:
        F = sp.vstack([A, _local_border(A.T, p, rng).T], format="csc")
    else:
        F = A.tocsc()
    N = F.shape[0]
    max_k = N if max_k is None else min(max_k, N)
    perm = None
    if row_coords is not None:
        scale = np.ones(row_coords.shape[1]) if cell_scale is None else cell_scale
        perm = nested_dissection(A, np.asarray(row_coords), np.asarray(scale))
        perm = np.concatenate([perm, np.arange(n, N)])  # border columns last
    lu = sparse_lu(F, smax, seed, perm)
    right_F, left_F, dropped, kept, res_left = _square_null(F, lu, cap, floor, kmin, k0, max_k, rng)
    s_short = right_F.shape[1]
    if m == n:
        right, left = right_F, left_F
        res = max(float(np.max(dropped)) if len(dropped) else 0.0, res_left)
    else:
        if m > n:
            right = _orthonormal(right_F[:n])
            r = n - s_short
            s_long = m - r
        else:
            left = _orthonormal(left_F[:m])
            r = m - s_short
            s_long = n - r
        rhs = np.zeros((N + s_short, s_long))
        rhs[N + s_short - s_long :] = np.eye(s_long)
        Bl = _local_border(A if m > n else A.T, s_long, rng)
        if m > n:
            # M = [[A, Bl], [right^T, 0]],  M^T [w; v] = [0; e_j]  ->  A^T w = 0
            M = sp.block_array([[A, Bl], [sp.csr_array(right.T), None]], format="csc")
            pm = (
                None if perm is None else np.concatenate([perm[perm < n], np.arange(n, M.shape[1])])
            )
            W = sparse_lu(M, smax, seed, pm).solve(rhs, trans="T")[:m]
            left = _orthonormal(W)
        else:
            # M = [[A, left], [Bl^T, 0]],  M [x; y] = [0; e_j]  ->  A x = 0
            M = sp.block_array([[A, sp.csr_array(left)], [Bl.T, None]], format="csc")
            pm = (
                None if perm is None else np.concatenate([perm[perm < n], np.arange(n, M.shape[1])])
            )
            X = sparse_lu(M, smax, seed, pm).solve(rhs)[:n]
            right = _orthonormal(X)
        res = 0.0
        for side, mat in ((right, A), (left, A.T)):
            if side.shape[1]:
                res = max(res, float(np.max(np.linalg.norm(mat @ side, axis=0))))
    rank = n - right.shape[1]
    kept_v = float(kept[0]) if len(kept) else None
    dropped_v = float(np.max(dropped)) if len(dropped) else None
    if dropped_v is None and rank < min(m, n):
        dropped_v = 0.0
    dec = RankDecision(
        f"{what} (sparse)",
        rank,
        min(m, n),
        float(np.sqrt(max(dropped_v or floor, floor) * (kept_v or cap))),
        kept_v,
        dropped_v,
        rtol,
        residual=res / max(smax, 1e-300),
        required_gap=SPARSE_GAP_MIN,
        s_max=smax,
    )
    if dec.residual > NULL_RESIDUAL_RTOL and m != n:
        raise ValueError(
            f"{what}: the bordered sparse solve gave null vectors with relative residual "
            f"{dec.residual:.1e}; use the dense solver"
        )
    if left.shape[1] - right.shape[1] != m - n:
        raise ValueError(
            f"{what}: inconsistent sparse null spaces (left {left.shape[1]}, right "
            f"{right.shape[1]}, shape {m} x {n}); use the dense solver"
        )
    return Subspaces(dec, right, left, np.zeros((m, 0)))
