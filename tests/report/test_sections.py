"""granstress.report.sections: the registry and what the sections share (common)."""

from __future__ import annotations

import numpy as np
import pytest

import granstress.report as report
from granstress.model import generators
from granstress.periodic.analysis import analyze
from granstress.report.sections import SECTIONS, common

KEYS = [
    "counting",
    "triangular",
    "fcc",
    "cubic",
    "friction",
    "classes",
    "transmission",
    "mohr",
    "disorder",
    "forcelaws",
    "elastic",
]


def test_the_registry_lists_every_section_once_in_order():
    assert [s.key for s in SECTIONS] == KEYS
    assert len({s.title for s in SECTIONS}) == len(SECTIONS)
    assert all(callable(s.compute) and s.paper for s in SECTIONS)
    assert report.SECTIONS is SECTIONS


def test_mandel_rows_and_subspace_distance():
    stack = np.array([[[1.0, 2.0], [0.0, 3.0]], [[0.0, 1.0], [1.0, 0.0]]])
    rows = common.mandel(stack)
    assert rows.shape == (2, 3)
    # symmetric part: off-diagonal 1 with weight sqrt2 in Mandel coordinates
    np.testing.assert_allclose(np.sort(np.abs(rows[0])), np.sort([1.0, 3.0, np.sqrt(2.0)]))
    assert common.mandel(np.zeros((0, 2, 2))).shape == (0, 3)
    assert common.dist(stack, stack[::-1]) < 1e-14
    assert common.dist(stack, stack[:1]) == 1.0


def test_rank_and_tally():
    assert common.rank(np.array([[1.0, 0.0], [2.0, 0.0]])) == 1
    assert common.rank(np.array([[1.0, 0.0], [0.0, 1e-12]])) == 1
    assert common.rank(np.eye(3)) == 3
    counts: dict = {}
    for k in ("b", "a", "b"):
        common.tally(counts, k)
    assert counts == {"b": 2, "a": 1} and list(counts) == ["b", "a"]


@pytest.mark.parametrize(
    ("name", "params", "n"),
    [("honeycomb", {}, 1), ("triangular", {}, 0), ("disks_triangular", {}, 0)],
)
def test_n_T_counts_differential_equations_of_laws_only(name, params, n):
    an = analyze(generators.GENERATORS[name](**params))
    assert common.n_T(an) == n
