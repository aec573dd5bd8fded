"""Rank decisions of dense matrices with explicit tolerances, and their subspaces.

Every rank decision in granstress goes through :func:`decide_rank` (dense) or
:func:`granstress.core.linalg.sparsenull.sparse_subspaces` (sparse); both return a
:class:`RankDecision` recording the tolerance used and the singular-value gap.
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


def span_distance(
    A: np.ndarray, B: np.ndarray, what: str = "span", rtol: float = RANK_RTOL
) -> tuple[float, RankDecision, RankDecision]:
    """Distance between the spans of the rows of A and of B, with both rank decisions.

    The sine of the largest principal angle, ``||P_A - P_B||_2`` with ``P`` the orthogonal
    projector on a span; 0 for equal spans and 1 when their dimensions differ. A span does
    not depend on the scale of its vectors, so each stack is divided by its Frobenius norm
    before the rank decision (:func:`orth`, tolerance ``rtol``).

    Parameters
    ----------
    A, B : ndarray, shape (m, n) and (p, n)
        Spanning vectors, one per row.
    what : str
        Name of the spans in the two decisions (``"<what> A"``, ``"<what> B"``).
    rtol : float
        Relative tolerance of the two rank decisions.

    Returns
    -------
    distance : float
    decision_a, decision_b : RankDecision
        The rank decisions of the two spans (their gaps say how clear each dimension is).
    """

    def basis(X: np.ndarray, name: str) -> tuple[np.ndarray, RankDecision]:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        nrm = float(np.linalg.norm(X)) if X.size else 0.0
        if nrm == 0.0:
            return np.zeros((X.shape[-1], 0)), RankDecision(name, 0, 0, 0.0, None, None, rtol)
        return orth((X / nrm).T, name, rtol)

    QA, da = basis(A, f"{what} A")
    QB, db = basis(B, f"{what} B")
    if QA.shape[1] != QB.shape[1]:
        return 1.0, da, db
    if QA.shape[1] == 0:
        return 0.0, da, db
    return float(np.linalg.norm(QA @ QA.T - QB @ QB.T, 2)), da, db
