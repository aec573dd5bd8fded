"""Rank decisions with explicit tolerances, null spaces, symmetric-tensor coordinates.

Every rank decision in granstress goes through :func:`decide_rank`, which returns
a :class:`RankDecision` recording the tolerance used and the singular-value gap it
relied on (smallest singular value kept, largest dropped). Matrices passed here are
dimensionless (see :mod:`granstress.periodic.equilibrium`), so the rule

    rank = #{ s_i > rtol * max(s_max, 1) },   rtol = RANK_RTOL = 1e-8

is independent of units. A decision is *clear* when the gap ratio
``smallest_kept / largest_dropped`` exceeds ``1 / sqrt(rtol)`` (or nothing was dropped or kept).

Large sparse matrices go through :func:`sparse_subspaces` (one sparse LU, block inverse
iteration, Rayleigh-Ritz with the matrix itself); its rank rule does not depend on the
size of the matrix: the cut is the widest gap among the Ritz singular values below
``rtol * s_max``, each null vector accepted must be a true null vector (relative
residual ``||A x|| / (s_max ||x||)`` below :data:`NULL_RESIDUAL_RTOL`), and the decision
is clear only when the gap ratio is at least :data:`SPARSE_GAP_MIN`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Default relative tolerance of every rank decision.
RANK_RTOL = 1e-8

#: Sparse path: a computed null vector x of A is a true one when
#: ``||A x|| <= NULL_RESIDUAL_RTOL * s_max * ||x||`` (round-off of a backward-stable LU
#: is about 1e-16 to 1e-14 at every size; genuine small singular values of large cells
#: are far above this).
NULL_RESIDUAL_RTOL = 1e-11

#: Sparse path: the gap ratio smallest_kept / largest_dropped a clear decision needs.
SPARSE_GAP_MIN = 1e3


@dataclass(frozen=True)
class RankDecision:
    """Outcome of a rank decision.

    Attributes
    ----------
    what : str
        Which matrix it was about.
    rank : int
        The rank decided.
    size : int
        min(m, n) of the matrix.
    tolerance : float
        Absolute threshold on singular values.
    smallest_kept : float or None
        Smallest singular value counted as non-zero.
    largest_dropped : float or None
        Largest singular value counted as zero.
    """

    what: str
    rank: int
    size: int
    tolerance: float
    smallest_kept: float | None
    largest_dropped: float | None
    rtol: float = RANK_RTOL
    #: sparse path only: largest relative residual ``||A x|| / (s_max ||x||)`` of the
    #: null vectors accepted (both sides), and the gap ratio a clear decision needs
    residual: float | None = None
    required_gap: float | None = None
    #: sparse path only: the largest singular value the relative numbers refer to
    s_max: float | None = None

    @property
    def gap_ratio(self) -> float:
        """smallest_kept / largest_dropped (inf when nothing was dropped or nothing kept)."""
        if self.smallest_kept is None or self.largest_dropped is None or self.largest_dropped == 0:
            return float("inf")
        return self.smallest_kept / self.largest_dropped

    @property
    def clear(self) -> bool:
        """Whether the gap is wide (ratio above 1/sqrt(rtol), or above ``required_gap``
        with every null vector a true one when that is set)."""
        if self.required_gap is not None:
            ok_res = self.residual is None or self.residual <= NULL_RESIDUAL_RTOL
            # a kept value at the level of round-off is no evidence of a non-zero one
            ok_kept = (
                self.smallest_kept is None
                or self.s_max is None
                or self.smallest_kept > NULL_RESIDUAL_RTOL * self.s_max
            )
            return bool(self.gap_ratio >= self.required_gap and ok_res and ok_kept)
        return bool(self.gap_ratio > 1.0 / np.sqrt(self.rtol))

    def warning(self) -> str | None:
        """A plain sentence when the decision is not clear, else None."""
        if self.clear:
            return None
        r = self.gap_ratio

        def num(v: float | None) -> str:
            return "none" if v is None else f"{v:.2e}"

        msg = (
            f"the rank decision on {self.what} is not clear: smallest kept singular value "
            f"{num(self.smallest_kept)}, largest dropped {num(self.largest_dropped)} "
            f"(gap ratio {r:.2e}"
        )
        if self.required_gap is not None:
            msg += f", {self.required_gap:.0e} needed"
        msg += ")"
        if (
            self.s_max is not None
            and self.smallest_kept is not None
            and self.smallest_kept <= NULL_RESIDUAL_RTOL * self.s_max
        ):
            msg += "; the smallest kept value is at the level of round-off"
        if self.residual is not None and self.residual > NULL_RESIDUAL_RTOL:
            msg += (
                f"; a null vector accepted has relative residual {self.residual:.1e}, "
                f"above round-off ({NULL_RESIDUAL_RTOL:.0e})"
            )
        return msg + "; the class may depend on the tolerance"

    def to_dict(self) -> dict:
        """JSON-ready form (``residual`` and ``required_gap`` only when set)."""
        r = self.gap_ratio
        out = {
            "what": self.what,
            "rank": self.rank,
            "size": self.size,
            "tolerance": self.tolerance,
            "smallest_kept": self.smallest_kept,
            "largest_dropped": self.largest_dropped,
            "gap_ratio": None if not np.isfinite(r) else r,
            "rtol": self.rtol,
            "clear": self.clear,
        }
        if self.residual is not None:
            out["residual"] = self.residual
        if self.required_gap is not None:
            out["required_gap"] = self.required_gap
        if self.s_max is not None:
            out["s_max"] = self.s_max
        return out


def decide_rank(svals: np.ndarray, what: str, size: int, rtol: float = RANK_RTOL) -> RankDecision:
    """Decide a rank from singular values (descending)."""
    s = np.asarray(svals, dtype=float)
    smax = float(s[0]) if s.size else 0.0
    tol = rtol * max(smax, 1.0)
    r = int(np.count_nonzero(s > tol))
    kept = float(s[r - 1]) if r > 0 else None
    # singular values beyond len(s) (rectangular matrices) are exact zeros
    dropped = float(s[r]) if r < s.size else (0.0 if r < size else None)
    return RankDecision(what, r, size, tol, kept, dropped, rtol)


@dataclass(frozen=True)
class Subspaces:
    """Row/column null spaces of a matrix with the rank decision used."""

    decision: RankDecision
    right_null: np.ndarray  # (n, n - r), orthonormal columns
    left_null: np.ndarray  # (m, m - r), orthonormal columns
    range_: np.ndarray  # (m, r) orthonormal basis of the column space


def subspaces(A: np.ndarray, what: str, rtol: float = RANK_RTOL) -> Subspaces:
    """Full SVD of a dense matrix and its four fundamental subspaces."""
    A = np.asarray(A)
    m, n = A.shape
    if m == 0 or n == 0:
        dec = RankDecision(what, 0, 0, 0.0, None, None, rtol)
        return Subspaces(dec, np.eye(n), np.eye(m), np.zeros((m, 0)))
    U, s, Vh = np.linalg.svd(A, full_matrices=True)
    dec = decide_rank(s, what, min(m, n), rtol)
    r = dec.rank
    return Subspaces(dec, Vh[r:].conj().T, U[:, r:], U[:, :r])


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


def orth(
    A: np.ndarray, what: str = "basis", rtol: float = RANK_RTOL
) -> tuple[np.ndarray, RankDecision]:
    """Orthonormal basis of the column space of A with its rank decision."""
    A = np.asarray(A)
    if A.size == 0:
        return np.zeros((A.shape[0], 0)), RankDecision(what, 0, 0, 0.0, None, None, rtol)
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    dec = decide_rank(s, what, min(A.shape), rtol)
    return U[:, : dec.rank], dec


def complement(B: np.ndarray, dim: int) -> np.ndarray:
    """Orthonormal basis of the orthogonal complement of the columns of B in R^dim."""
    if B.shape[1] == 0:
        return np.eye(dim)
    U, _, _ = np.linalg.svd(B, full_matrices=True)
    return U[:, B.shape[1] :]


def ext_gcd(a: int, b: int) -> tuple[int, int, int]:
    """(g, x, y) with a x + b y = g = gcd(a, b) >= 0 (extended Euclid, integers)."""
    x0, y0, x1, y1 = 1, 0, 0, 1
    while b:
        q, a, b = a // b, b, a % b
        x0, x1 = x1, x0 - q * x1
        y0, y1 = y1, y0 - q * y1
    if a < 0:
        a, x0, y0 = -a, -x0, -y0
    return a, x0, y0


#: Cells with more unknowns than this are analysed with the sparse solver by default.
SPARSE_ANALYSIS_LIMIT = 2000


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
