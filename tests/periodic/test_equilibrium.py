"""The Bloch equilibrium matrix: structure, derivative, periodicity in k."""

from __future__ import annotations

import numpy as np
import pytest
from arrays import load_example
from randomarrays import random_fcc, random_honeycomb, random_triangular

from granstress.periodic.equilibrium import EquilibriumOperator

MAKERS = [random_triangular, random_honeycomb, random_fcc]


@pytest.mark.parametrize("maker", MAKERS)
def test_derivative_matches_finite_difference(maker, rng):
    arr = maker(rng)
    op = EquilibriumOperator(arr)
    k = rng.normal(size=arr.dimension)
    h = 1e-6
    dE = op.derivative(k, sparse=False)
    for b in range(arr.dimension):
        e = np.zeros(arr.dimension)
        e[b] = h
        fd = (op.matrix(k + e, sparse=False) - op.matrix(k - e, sparse=False)) / (2 * h)
        assert np.max(np.abs(fd - dE[b])) < 1e-7


@pytest.mark.parametrize("maker", MAKERS)
def test_periodic_in_reciprocal_lattice(maker, rng):
    arr = maker(rng)
    op = EquilibriumOperator(arr)
    G = 2 * np.pi * np.linalg.inv(arr.lattice).T  # rows: reciprocal vectors
    k = rng.normal(size=arr.dimension)
    for g in G:
        assert np.allclose(op.matrix(k, sparse=False), op.matrix(k + g, sparse=False), atol=1e-12)


@pytest.mark.parametrize("maker", MAKERS)
def test_sparse_equals_dense(maker, rng):
    arr = maker(rng)
    op = EquilibriumOperator(arr)
    k = rng.normal(size=arr.dimension)
    assert np.allclose(op.matrix(k, sparse=True).toarray(), op.matrix(k, sparse=False))


def test_balance_of_a_single_contact_by_hand():
    """E(0) columns are the forces and torques a unit contact force exerts (2D)."""
    arr = load_example("honeycomb-frictional")
    op = EquilibriumOperator(arr)
    E = op.matrix(None, sparse=False)
    assert E.shape == (6, 6)
    # column 0: x-force of contact 0 (A -> B): -x on A, +x on B
    assert np.allclose(E[:4, 0], [-1, 0, 1, 0])
    # torque of that force on A: r x f with r = point - x_A, force -e_x on A
    r = arr.points[0] - arr.centers[0]
    assert np.isclose(E[4, 0] * arr.length_scale, -(r[0] * 0 - r[1] * 1.0))


def test_spheres_have_no_torque_rows():
    arr = load_example("cubic-spheres")
    assert arr.is_sphere.all()
    assert arr.n_equations == 3 and arr.n_unknowns == 3
    E = EquilibriumOperator(arr).matrix(None, sparse=False)
    # a single sphere touching its own images: every contact force cancels at k = 0
    assert np.allclose(E, 0)


def test_rigid_translations_are_left_null_vectors(rng):
    for maker in MAKERS:
        arr = maker(rng)
        E = EquilibriumOperator(arr).matrix(None, sparse=False)
        d = arr.dimension
        for a in range(d):
            u = np.zeros(arr.n_equations)
            u[a : arr.n_grains * d : d] = 1.0
            assert np.max(np.abs(u @ E)) < 1e-13
