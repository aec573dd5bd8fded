"""Invariances of the analysis: rigid motions, scaling, relabelling, unit cells.

Subspaces are compared through their orthogonal projectors; rays as unordered
sets of undirected lines. Hypothesis draws the seeds (derandomised).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from randomarrays import random_fcc, random_honeycomb, random_rotation, random_triangular

from granstress.core.linalg import to_mandel
from granstress.periodic.analysis import analyze

SETTINGS = settings(max_examples=15, deadline=None, derandomize=True)
seeds = st.integers(min_value=0, max_value=2**31 - 1)


def projector(mats: np.ndarray) -> np.ndarray:
    if len(mats) == 0:
        return np.zeros((1, 1))
    V = to_mandel(mats).reshape(len(mats), -1).T
    return V @ V.T


def same_subspace(A: np.ndarray, B: np.ndarray, tol: float = 1e-8) -> bool:
    if len(A) != len(B):
        return False
    if len(A) == 0:
        return True
    return float(np.max(np.abs(projector(A) - projector(B)))) < tol


def same_rays(r1: np.ndarray, r2: np.ndarray, tol: float = 1e-7) -> bool:
    if len(r1) != len(r2):
        return False
    for t in r1:
        if not any(abs(abs(t @ s) - 1) < tol for s in r2):
            return False
    return True


def flat_T(an) -> np.ndarray:
    """The differential law as (n_T, d*d*d) rows (orthonormal)."""
    T = an.differential_equations
    return T.reshape(len(T), -1) if len(T) else np.zeros((0, 1))


def make(seed: int, kind: int):
    rng = np.random.default_rng(seed)
    if kind == 0:
        return random_triangular(rng)
    if kind == 1:
        return random_honeycomb(rng, 0.0)
    if kind == 2:
        return random_honeycomb(rng, 0.15)
    return random_fcc(rng)


kinds = st.integers(min_value=0, max_value=3)


@SETTINGS
@given(seeds, kinds)
def test_rigid_rotation_and_translation(seed, kind):
    arr = make(seed, kind)
    rng = np.random.default_rng(seed + 1)
    Q = random_rotation(rng, arr.dimension)
    a0 = analyze(arr)
    a1 = analyze(arr.transformed(rotation=Q, shift=rng.normal(size=arr.dimension)))
    assert a1.class_ == a0.class_
    assert a1.self_stresses == a0.self_stresses
    rotN = np.einsum("ij,njk,lk->nil", Q, a0.constitutive_equations, Q)
    assert same_subspace(a1.constitutive_equations, rotN)
    rotA = np.einsum("ij,njk,lk->nil", Q, a0.allowed_stresses, Q)
    assert same_subspace(a1.allowed_stresses, rotA)
    if arr.dimension == 2:
        assert same_rays(a1.rays, a0.rays @ Q.T)


@SETTINGS
@given(seeds, kinds, st.floats(min_value=1e-3, max_value=1e3))
def test_scaling(seed, kind, scale):
    arr = make(seed, kind)
    a0, a1 = analyze(arr), analyze(arr.transformed(scale=scale))
    assert a1.class_ == a0.class_
    assert same_subspace(a1.constitutive_equations, a0.constitutive_equations)
    T0, T1 = flat_T(a0), flat_T(a1)
    assert T0.shape == T1.shape
    assert np.allclose(T0.T @ T0, T1.T @ T1, atol=1e-8)
    if arr.dimension == 2:
        assert same_rays(a1.rays, a0.rays)


@SETTINGS
@given(seeds, kinds)
def test_relabelling_grains_and_contacts(seed, kind):
    arr = make(seed, kind)
    rng = np.random.default_rng(seed + 2)
    gp = rng.permutation(arr.n_grains)
    cp = rng.permutation(arr.n_contacts)
    flip = np.flatnonzero(rng.random(arr.n_contacts) < 0.5)
    other = arr.permuted(gp, cp).flipped(flip)
    a0, a1 = analyze(arr), analyze(other)
    assert a1.class_ == a0.class_
    assert same_subspace(a1.constitutive_equations, a0.constitutive_equations)
    if arr.dimension == 2:
        assert same_rays(a1.rays, a0.rays)


def unimodular(rng: np.random.Generator, d: int) -> np.ndarray:
    U = np.eye(d, dtype=np.int64)
    for _ in range(4):
        i, j = rng.choice(d, size=2, replace=False)
        U[i] += int(rng.integers(-2, 3)) * U[j]
    return U


@SETTINGS
@given(seeds, kinds)
def test_change_of_lattice_basis(seed, kind):
    arr = make(seed, kind)
    rng = np.random.default_rng(seed + 3)
    other = arr.with_basis(unimodular(rng, arr.dimension))
    a0, a1 = analyze(arr), analyze(other)
    assert a1.class_ == a0.class_
    assert same_subspace(a1.constitutive_equations, a0.constitutive_equations)
    if arr.dimension == 2:
        assert same_rays(a1.rays, a0.rays)


@settings(max_examples=8, deadline=None, derandomize=True)
@given(seeds, kinds, st.integers(1, 3), st.integers(1, 2))
def test_supercells_give_the_same_law(seed, kind, n, m):
    arr = make(seed, kind)
    S = np.diag([n, m] if arr.dimension == 2 else [n, m, 1])
    sup = arr.supercell(S)
    assert sup.n_grains == arr.n_grains * n * m
    assert np.isclose(sup.volume, arr.volume * n * m)
    a0, a1 = analyze(arr), analyze(sup)
    assert a1.class_ == a0.class_
    assert a1.stress_dimension == a0.stress_dimension
    assert same_subspace(a1.constitutive_equations, a0.constitutive_equations)
    if arr.dimension == 2:
        assert same_rays(a1.rays, a0.rays, tol=1e-6)
