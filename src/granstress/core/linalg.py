"""Rank decisions with explicit tolerances, null spaces, symmetric-tensor coordinates.

Every rank decision in granstress goes through :func:`decide_rank`, which returns
a :class:`RankDecision` recording the tolerance used and the singular-value gap it
relied on (smallest singular value kept, largest dropped). Matrices passed here are
dimensionless (see :mod:`granstress.periodic.equilibrium`), so the rule

    rank = #{ s_i > rtol * max(s_max, 1) },   rtol = RANK_RTOL = 1e-8

is independent of units. A decision is *clear* when the gap ratio
``smallest_kept / largest_dropped`` exceeds ``1 / sqrt(rtol)`` (or nothing was dropped or kept).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Default relative tolerance of every rank decision.
RANK_RTOL = 1e-8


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

    @property
    def gap_ratio(self) -> float:
        """smallest_kept / largest_dropped (inf when nothing was dropped or nothing kept)."""
        if self.smallest_kept is None or self.largest_dropped is None or self.largest_dropped == 0:
            return float("inf")
        return self.smallest_kept / self.largest_dropped

    @property
    def clear(self) -> bool:
        """Whether the gap is wide (ratio above 1/sqrt(rtol))."""
        return bool(self.gap_ratio > 1.0 / np.sqrt(self.rtol))

    def to_dict(self) -> dict:
        """JSON-ready form."""
        r = self.gap_ratio
        return {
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


def sparse_subspaces(
    A, what: str, rtol: float = RANK_RTOL, k0: int = 8, max_k: int | None = None
) -> Subspaces:
    """Null spaces of a large sparse matrix by shift-invert Lanczos.

    The symmetric augmented matrix ``B = [[0, A], [A^T, 0]]`` has eigenvalues
    ``+-s_i`` (the singular values of A) and ``|m - n|`` extra zeros; its zero
    eigenspace is ``left_null(A) (+) right_null(A)``. The eigenvalues of B closest to
    0 are computed with ``scipy.sparse.linalg.eigsh`` in shift-invert mode (one sparse
    LU of ``B - tau I`` with a small shift ``tau``), doubling their number until one
    of them lies above the rank threshold; the rank rule is that of
    :func:`decide_rank`, with ``s_max`` estimated by a few Lanczos steps on B. The
    left and right parts of the zero eigenvectors are orthonormalised separately.

    Working on B instead of ``A^T A`` keeps the accuracy of singular values near zero
    at round-off times ``s_max`` (``A^T A`` would square it).

    Returns
    -------
    Subspaces
        ``range_`` is not computed for the sparse path (empty, shape (m, 0)).
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import eigsh

    A = sp.csr_array(A, dtype=float)
    m, n = A.shape
    B = sp.block_array([[None, A], [A.T, None]], format="csc")
    N = m + n
    smax = float(abs(eigsh(B, k=1, which="LA", return_eigenvectors=False, tol=1e-6)[0]))
    tol = rtol * max(smax, 1.0)
    tau = -0.5 * tol  # shift just below zero: B - tau I is non-singular
    k = min(k0, N - 2)
    max_k = N - 2 if max_k is None else min(max_k, N - 2)
    from scipy.sparse.linalg import ArpackNoConvergence

    while True:
        try:
            vals, vecs = eigsh(
                B, k=k, sigma=tau, which="LM", tol=1e-10, maxiter=500,
                ncv=min(N - 1, max(2 * k + 1, 24)),
            )  # fmt: skip
        except ArpackNoConvergence as exc:
            # the zero eigenvalues (mapped to 1/|tau|) converge first; clustered small
            # non-zero ones may not: keep what converged if it settles the rank
            vals, vecs = exc.eigenvalues, exc.eigenvectors
            if len(vals) == 0 or np.all(np.abs(vals) <= tol):
                raise ValueError(
                    f"{what}: the sparse eigensolver did not converge "
                    f"({len(vals)} of {k} eigenvalues); use the dense solver"
                ) from None
        order = np.argsort(np.abs(vals))
        vals, vecs = vals[order], vecs[:, order]
        zero = np.abs(vals) <= tol
        if not np.all(zero) or k >= max_k:
            break
        k = min(2 * k, max_k)
    nz = int(np.count_nonzero(zero))
    Z = vecs[:, zero]
    if nz:
        # two steps of inverse iteration with B - tau I sharpen the (degenerate) zero
        # eigenvectors from the Lanczos accuracy to round-off
        from scipy.sparse.linalg import splu

        lu = splu((B - tau * sp.eye_array(N, format="csc")).tocsc())
        for _ in range(2):
            Z, _r = np.linalg.qr(lu.solve(Z))
    left, dl = orth(Z[:m], "left null", rtol=1e-6) if nz else (np.zeros((m, 0)), None)
    right, dr = orth(Z[m:], "right null", rtol=1e-6) if nz else (np.zeros((n, 0)), None)
    # rank = n - dim right null = m - dim left null
    rank = n - right.shape[1]
    kept = float(np.min(np.abs(vals[~zero]))) if np.any(~zero) else None
    dropped = float(np.max(np.abs(vals[zero]))) if nz else (0.0 if rank < min(m, n) else None)
    dec = RankDecision(f"{what} (sparse)", rank, min(m, n), tol, kept, dropped, rtol)
    if right.shape[1] - left.shape[1] != n - m:
        raise ValueError(
            f"{what}: inconsistent sparse null spaces (left {left.shape[1]}, right "
            f"{right.shape[1]}, shape {m} x {n}); use the dense solver"
        )
    return Subspaces(dec, right, left, np.zeros((m, 0)))
