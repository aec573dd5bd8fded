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

The modules: :mod:`~granstress.core.linalg.rank` (dense rank decisions, null spaces,
span distances), :mod:`~granstress.core.linalg.tensors` (Mandel coordinates),
:mod:`~granstress.core.linalg.integers` (lattice index arithmetic),
:mod:`~granstress.core.linalg.sparselu` (orderings and the sparse LU) and
:mod:`~granstress.core.linalg.sparsenull` (sparse null spaces). Every public name is
importable from this package.
"""

from __future__ import annotations

from granstress.core.linalg.integers import ext_gcd
from granstress.core.linalg.rank import (
    NULL_RESIDUAL_RTOL,
    RANK_RTOL,
    SPARSE_GAP_MIN,
    RankDecision,
    Subspaces,
    complement,
    decide_rank,
    orth,
    span_distance,
    subspaces,
)
from granstress.core.linalg.sparselu import (
    PermutedLU,
    nested_dissection,
    norm_estimate,
    smallest_eigenvalues,
    sparse_lu,
)
from granstress.core.linalg.sparsenull import (
    DENSE_BORDER_LIMIT,
    SPARSE_ANALYSIS_LIMIT,
    sparse_subspaces,
)
from granstress.core.linalg.tensors import from_mandel, sym_basis, to_mandel

__all__ = [
    "smallest_eigenvalues",
    "DENSE_BORDER_LIMIT",
    "NULL_RESIDUAL_RTOL",
    "RANK_RTOL",
    "SPARSE_ANALYSIS_LIMIT",
    "SPARSE_GAP_MIN",
    "PermutedLU",
    "RankDecision",
    "Subspaces",
    "complement",
    "decide_rank",
    "ext_gcd",
    "from_mandel",
    "nested_dissection",
    "norm_estimate",
    "orth",
    "span_distance",
    "sparse_lu",
    "sparse_subspaces",
    "subspaces",
    "sym_basis",
    "to_mandel",
]
