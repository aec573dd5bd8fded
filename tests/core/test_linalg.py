"""Rank decisions and null spaces: the sparse LU path against the dense SVD."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from granstress.core.linalg import (
    NULL_RESIDUAL_RTOL,
    SPARSE_GAP_MIN,
    RankDecision,
    nested_dissection,
    norm_estimate,
    sparse_lu,
    sparse_subspaces,
    subspaces,
)


def projector(B: np.ndarray) -> np.ndarray:
    return B @ B.T


def sparse_low_rank(rng, m: int, n: int, r: int, density: float = 0.05) -> np.ndarray:
    """A sparse-ish matrix of rank r: a sparse m x n matrix with n - r columns replaced
    by combinations of a few others."""
    A = sp.random_array((m, n), density=density, rng=rng, data_sampler=rng.standard_normal)
    A = A.toarray() + np.eye(m, n)
    for j in range(r, n):
        picks = rng.choice(r, size=3, replace=False)
        A[:, j] = A[:, picks] @ rng.standard_normal(3)
    return A


@pytest.mark.parametrize("m, n, r", [(80, 80, 76), (90, 80, 75), (80, 90, 75), (70, 90, 70)])
def test_sparse_null_spaces_match_dense_svd(m, n, r):
    rng = np.random.default_rng(m * 1000 + n)
    A = sparse_low_rank(rng, m, n, r)
    dense = subspaces(A, "A")
    sparse = sparse_subspaces(sp.csr_array(A), "A")
    assert sparse.decision.rank == dense.decision.rank == r
    assert np.linalg.norm(projector(sparse.right_null) - projector(dense.right_null), 2) < 1e-9
    assert np.linalg.norm(projector(sparse.left_null) - projector(dense.left_null), 2) < 1e-9
    dec = sparse.decision
    assert dec.clear and dec.residual <= NULL_RESIDUAL_RTOL
    assert dec.required_gap == SPARSE_GAP_MIN


def designed(rng, n: int, svals: np.ndarray) -> np.ndarray:
    Q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return Q1 @ np.diag(svals) @ Q2.T


def test_small_genuine_singular_value_is_kept_by_the_gap():
    """A singular value of 3e-9 (below the fixed relative tolerance 1e-8 that the dense
    rule uses) is a genuine one: its vector's residual is far above round-off, and the
    widest gap is between it and the two exact zeros."""
    rng = np.random.default_rng(1)
    n = 120
    s = np.concatenate([np.logspace(0, -3, n - 3), [3e-9, 0.0, 0.0]])
    A = designed(rng, n, s)
    dec = sparse_subspaces(sp.csr_array(A), "A").decision
    assert dec.rank == n - 2
    assert dec.smallest_kept == pytest.approx(3e-9, rel=1e-2)
    assert dec.largest_dropped < 1e-13
    assert dec.clear and dec.gap_ratio > 1e4
    # the fixed-tolerance dense rule drops it
    assert subspaces(A, "A").decision.rank == n - 3


def test_no_gap_is_not_clear_and_says_so():
    rng = np.random.default_rng(2)
    n = 100
    A = designed(rng, n, np.logspace(0, -15, n))
    dec = sparse_subspaces(sp.csr_array(A), "A").decision
    assert not dec.clear
    msg = dec.warning()
    assert msg is not None and "not clear" in msg and "gap ratio" in msg


def test_structurally_singular_matrix():
    """A zero row and a zero column: SuperLU meets an exact zero pivot; the fallback
    still factorises and the null vectors are the exact ones."""
    rng = np.random.default_rng(3)
    A = sparse_low_rank(rng, 60, 60, 60, density=0.1)
    A[17] = 0.0
    A[:, 33] = 0.0
    S = sparse_subspaces(sp.csr_array(A), "A")
    assert S.decision.rank == 59
    assert abs(S.right_null[33, 0]) == pytest.approx(1.0, abs=1e-10)
    assert abs(S.left_null[17, 0]) == pytest.approx(1.0, abs=1e-10)


def test_translations_are_a_minimum_left_nullity():
    """With translations=k the decision keeps at least k left null vectors."""
    rng = np.random.default_rng(4)
    A = sparse_low_rank(rng, 50, 50, 48)
    S = sparse_subspaces(sp.csr_array(A), "A", translations=2)
    assert S.left_null.shape[1] == 2 and S.decision.rank == 48


def test_norm_estimate():
    rng = np.random.default_rng(5)
    A = sp.random_array((200, 150), density=0.05, rng=rng)
    assert norm_estimate(A) == pytest.approx(np.linalg.norm(A.toarray(), 2), rel=1e-3)


def test_nested_dissection_ordering_and_permuted_lu():
    """A 2D grid of 'grains' (rows at grid points) with 'contacts' between neighbours:
    the ordering is a permutation, and the LU factorised in that order solves F and F^T."""
    rng = np.random.default_rng(6)
    n = 20
    rows, cols, vals = [], [], []
    col = 0
    for i in range(n):
        for j in range(n):
            for di, dj in ((1, 0), (0, 1)):
                a, b = i * n + j, ((i + di) % n) * n + (j + dj) % n
                rows += [a, b]
                cols += [col, col]
                vals += list(rng.standard_normal(2))
                col += 1
    A = sp.csc_array((vals, (rows, cols)), shape=(n * n, col))
    coords = np.array([(i / n, j / n) for i in range(n) for j in range(n)])
    perm = nested_dissection(A, coords, np.ones(2), leaf=8)
    assert np.array_equal(np.sort(perm), np.arange(col))
    F = sp.vstack([A, sp.random_array((col - n * n, col), density=0.3, rng=rng)]).tocsc()
    lu = sparse_lu(F, perm=perm)
    b = rng.standard_normal(col)
    assert np.allclose(F @ lu.solve(b), b)
    assert np.allclose(F.T @ lu.solve(b, trans="T"), b)


def test_rank_decision_json_names():
    dense = RankDecision("E", 3, 4, 1e-8, 0.5, 1e-16)
    d = dense.to_dict()
    assert {"smallest_kept", "largest_dropped", "gap_ratio", "clear"} <= set(d)
    assert "residual" not in d and "required_gap" not in d
    sparse = RankDecision("E", 3, 4, 1e-8, 0.5, 1e-16, residual=1e-15, required_gap=1e3)
    d = sparse.to_dict()
    assert d["residual"] == 1e-15 and d["required_gap"] == 1e3 and d["clear"]
    # a null vector that is not a true one spoils a wide gap
    bad = RankDecision("E", 3, 4, 1e-8, 0.5, 1e-16, residual=1e-6, required_gap=1e3)
    assert not bad.clear and "residual" in bad.warning()


def test_cluster_of_small_singular_values_larger_than_the_block():
    """Twelve genuine singular values between 1e-10 and 5e-9 (below rtol * s_max, more
    than the first block holds) above two exact zeros: the block grows until a value
    above the cap is seen, and the cut is the gap at the zeros."""
    rng = np.random.default_rng(7)
    n = 150
    s = np.concatenate([np.logspace(0, -3, n - 14), np.logspace(np.log10(5e-9), -10, 12), [0, 0]])
    A = designed(rng, n, s)
    dec = sparse_subspaces(sp.csr_array(A), "A").decision
    assert dec.rank == n - 2
    assert dec.smallest_kept == pytest.approx(1e-10, rel=1e-2)
    assert dec.clear


def test_span_distance_is_the_sine_of_the_largest_principal_angle_and_scale_free():
    from granstress.core.linalg import span_distance

    a = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    # the same plane from other (and much smaller) vectors
    d, da, db = span_distance(a, 1e-6 * np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0]]))
    assert d < 1e-14 and da.rank == db.rank == 2 and da.clear and db.clear
    # a line tilted by an angle theta out of the plane: sin(theta)
    theta = 1e-3
    c = np.array([[np.cos(theta), 0.0, np.sin(theta)]])
    assert span_distance(a[:1], c)[0] == pytest.approx(np.sin(theta), rel=1e-9)
    # different dimensions, and empty spans
    assert span_distance(a, a[:1])[0] == 1.0
    assert span_distance(np.zeros((0, 3)), np.zeros((0, 3)))[0] == 0.0
    # a vector at round-off relative to the others does not add a dimension
    assert span_distance(np.vstack([a, [0.0, 0.0, 1e-12]]), a)[0] < 1e-12
