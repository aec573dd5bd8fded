"""granstress.ensembles.mechanism: the law's derivative against finite differences,
and the near-floppy band of fcc (periodic.bloch.bloch_line) against its supercells."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from granstress.ensembles.mechanism import law_jacobian, law_projector, mechanism
from granstress.model import generators as G
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.periodic.bloch import bloch_line


def _tangent_field(arr, seed):
    rng = np.random.default_rng(seed)
    dn = rng.normal(size=arr.normals.shape)
    dn -= np.einsum("cd,cd->c", dn, arr.normals)[:, None] * arr.normals
    return dn / np.linalg.norm(dn)


@pytest.mark.parametrize(
    ("name", "cell", "amplitude"),
    [("triangular", [4, 4], 0.02), ("fcc", [2, 2, 2], 0.0), ("fcc", [2, 2, 2], 0.02)],
)
def test_the_directional_derivative_of_the_law_is_the_finite_difference(name, cell, amplitude):
    arr = G.disordered_supercell(G.generate(name, seed=2), cell, amplitude, 5)
    an = PeriodicAnalysis(arr).compute()
    J = law_jacobian(an)
    for seed in (0, 1):
        dn = _tangent_field(an.array, seed)
        h = 1e-6
        P = [
            law_projector(
                PeriodicAnalysis(
                    dataclasses.replace(an.array, normals=an.array.normals + s * h * dn)
                ).compute()
            )
            for s in (1, -1)
        ]
        fd = (P[0] - P[1]) / (2 * h)
        exact = J.directional(dn)
        assert np.linalg.norm(fd) > 1e-3  # the law does turn
        assert np.linalg.norm(exact - fd) <= 1e-5 * np.linalg.norm(fd)
    # the norm bounds every directional derivative of a unit rotation
    assert J.norm >= np.linalg.norm(J.directional(_tangent_field(an.array, 3))) * (1 - 1e-12)


def test_mechanism_of_the_perfect_fcc_cell():
    arr = G.disordered_supercell(G.fcc(seed=2), [2, 2, 2], 0.0, 1)
    m = mechanism(PeriodicAnalysis(arr).compute())
    assert 0.5 < m.love_weber_rel < 0.7  # the perfect cell's map is far from singular
    assert 0 < m.e0_smallest < 1e-2 and 0 < m.e0_smallest_rel < m.e0_smallest
    assert 1 < m.law_sensitivity < 100
    assert set(m.to_dict()) == {"e0_smallest", "e0_smallest_rel", "love_weber_rel",
                                "law_sensitivity"}  # fmt: skip


@pytest.mark.slow
def test_the_supercells_smallest_singular_value_is_the_primitive_band():
    prim = G.fcc(seed=2)
    band = bloch_line(prim, t=np.linspace(0, 1, 9))
    assert band.singular_values[0] > 10 * band.singular_values[1]  # k = 0: translations dropped
    assert band.flatness < 1.01  # flat along q ~ (1, 1, 1)
    for n in (2, 3):
        sup = PeriodicAnalysis(G.disordered_supercell(prim, [n] * 3, 0.0, 1)).compute()
        e0 = sup.rank_decisions[0].smallest_kept
        # the supercell's torque rows are scaled by its length, n times the cell's
        on_line = bloch_line(prim, t=np.arange(1, n) / n, torque_scale=1.0 / n)
        everywhere = min(
            bloch_line(
                prim, direction=np.array(j, float), t=[1.0 / n], torque_scale=1.0 / n
            ).singular_values[0]
            for j in itertools.product(range(n), repeat=3)
            if any(j)
        )
        assert e0 == pytest.approx(min(everywhere, on_line.singular_values.min()), rel=1e-9)
        assert e0 == pytest.approx(on_line.singular_values.min(), rel=1e-9)
