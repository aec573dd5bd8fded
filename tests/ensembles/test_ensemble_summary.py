"""granstress.ensembles.summary: ray and law spreads, bootstrap errors, the size exponent."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.ensembles import summary as S


def test_ray_deviations_pair_the_rays_and_wrap_at_180_degrees():
    rng = np.random.default_rng(0)
    true = np.array([2.0, 100.0])
    dev = rng.normal(scale=3.0, size=(400, 2))
    angles = (true + dev) % 180.0  # the first ray wraps around 0/180
    angles[::2] = angles[::2, ::-1]  # the order of the two rays is arbitrary
    mean, d = S.ray_deviations(angles)
    assert np.allclose(mean, true, atol=0.5)
    assert abs(S._ray_spread(d) - 3.0) < 0.25
    assert np.max(np.abs(d)) < 15


def test_law_spread_is_sign_and_basis_free():
    rng = np.random.default_rng(1)
    n0 = np.array([1.0, 0.3, 0.3, -0.5])
    laws = []
    for eps in rng.normal(scale=0.02, size=(50, 4)):
        n = n0 + eps
        n[2] = n[1]  # symmetric
        laws.append((rng.choice([-1, 1]) * n / np.linalg.norm(n))[None, :])
    mean, sines = S.law_projectors(laws)
    assert abs(abs(mean[0] @ n0) / np.linalg.norm(n0) - 1) < 1e-3
    flipped = [-n for n in laws]
    assert np.allclose(S.law_projectors(flipped)[1], sines)
    assert 0 < S._rms(sines) < 0.05


def test_power_law_fit_recovers_the_exponent_with_an_honest_error():
    rng = np.random.default_rng(2)
    M = np.array([100.0, 400.0, 1600.0, 6400.0])
    hits = 0
    for _ in range(200):
        err = 0.05 * 3.0 * M**-0.5
        y = 3.0 * M**-0.5 * np.exp(rng.normal(scale=0.05, size=4))
        f = S.fit_power_law(M.tolist(), y.tolist(), err.tolist())
        hits += abs(f.exponent + 0.5) <= f.exponent_err
    # a one-sigma error covers the truth about 68% of the time (more when chi2 < 1
    # leaves the error unscaled); never a tiny error that almost always misses
    assert 0.55 < hits / 200 < 0.95
    f = S.fit_power_law([10, 100], [1.0, 0.1], [0.1, 0.01])
    assert f.exponent == pytest.approx(-1.0) and f.chi2_dof is None
    assert f.exponent_err == pytest.approx(np.sqrt(2) * 0.1 / np.log(10), rel=1e-6)
    assert S.fit_power_law([10], [1.0], [0.1]).exponent is None


def _row(family, supercell, amp, index, cls="GL", angles=(10.0, 100.0), n=(1.0, 0, 0, 0.0)):
    return {
        "id": f"{family}:{index}",
        "family": family,
        "kind": "perturbed-supercell",
        "params": {"amplitude": amp, "supercell": supercell},
        "grains": int(np.prod(supercell)),
        "dimension": 2,
        "class": cls,
        "complex_roots": 0 if angles else 2,
        "ray_angles_deg": list(angles),
        "N": [list(n)],
        "error": None,
    }


def test_summary_groups_and_series():
    rng = np.random.default_rng(3)
    rows = []
    for size in (4, 16, 64):
        for i in range(30):
            s = 8.0 / np.sqrt(size)
            rows.append(_row("tri", [size, 1], 0.1, i, angles=tuple(30 + rng.normal(0, s, 2)
                                                                    + [0, 90])))  # fmt: skip
        rows.append(_row("tri", [size, 1], 0.1, 99, angles=()))  # elliptic
        rows.append({**_row("tri", [size, 1], 0.1, 98), "error": "boom", "class": None})
    summ = S.summarise(rows)
    assert [g.size for g in summ.groups] == [16, 4, 64]  # sorted by parameters' JSON
    g = summ.groups[1]
    assert (g.realisations, g.failed, g.elliptic, g.hyperbolic) == (32, 1, 1, 30)
    assert g.classes == {"GL": 31} and g.elliptic_fraction == pytest.approx(1 / 31)
    assert g.N_spread == 0.0
    (series,) = summ.series
    assert series.fixed == {"amplitude": 0.1} and [x.size for x in series.groups] == [4, 16, 64]
    fit = series.ray
    assert abs(fit.exponent + 0.5) < 3 * fit.exponent_err < 0.5
    d = summ.to_dict()
    assert set(d) == {"groups", "scaling", "lattices", "correlations"}
    assert d["scaling"][0]["ray_fit"]["exponent"] < 0
