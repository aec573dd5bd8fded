"""granstress.ensembles.statistics: the median's interval covers as documented on a
bimodal, heavy-tailed spread (where a bootstrap error of the rms does not)."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.ensembles import statistics as T


def _bimodal(rng, n):
    """Most cells barely rotate, a third rotate a lot: the spread's shape at 0.02."""
    big = rng.random(n) < 0.35
    return np.where(big, rng.lognormal(np.log(0.6), 0.3, n), rng.lognormal(np.log(0.05), 0.6, n))


def test_median_ranks_give_the_exact_binomial_coverage():
    lo, hi, cov = T.median_ranks(24)
    assert (lo, hi) == (9, 14) and cov == pytest.approx(0.6925, abs=1e-4)
    assert T.median_ranks(24, 0.95)[2] >= 0.95
    for n in (5, 12, 24, 48):
        assert T.median_ranks(n)[2] >= T.LEVEL


def test_the_median_interval_covers_the_true_median_of_a_bimodal_spread():
    rng = np.random.default_rng(7)
    truth = float(np.median(_bimodal(rng, 1_000_000)))
    trials, n = 4000, 24
    samples = _bimodal(rng, trials * n).reshape(trials, n)
    ci = T.median_ci(samples[0])
    assert ci.lo <= ci.median <= ci.hi and ci.n == n
    lo, hi, _ = T.median_ranks(n)
    x = np.sort(samples, axis=1)  # the same order statistics median_ci takes
    assert (x[0, lo], x[0, hi]) == (ci.lo, ci.hi)
    cover = int(np.sum((x[:, lo] <= truth) & (truth <= x[:, hi])))
    exact = T.median_ranks(n)[2]
    # the coverage is exactly the binomial sum, whatever the distribution
    assert abs(cover / trials - exact) < 3 * np.sqrt(exact * (1 - exact) / trials)


def test_a_bootstrap_error_of_the_rms_undercovers_on_few_bimodal_realisations():
    # the method the summary no longer uses for its verdicts: with 6 realisations,
    # rms +- its bootstrap standard error covers the true rms far less than 68 %
    rng = np.random.default_rng(8)
    truth = float(np.sqrt(np.mean(_bimodal(rng, 1_000_000) ** 2)))
    trials, n, B = 2000, 6, 200
    x = _bimodal(rng, trials * n).reshape(trials, n)
    rms = np.sqrt(np.mean(x**2, axis=1))
    idx = rng.integers(0, n, size=(trials, B, n))
    boots = np.sqrt(np.mean(np.take_along_axis(x[:, None, :], idx, axis=2) ** 2, axis=2))
    cover = np.mean(np.abs(rms - truth) <= np.std(boots, axis=1, ddof=1))
    assert cover < 0.6


def test_rank_correlation_matches_its_definition_and_ignores_missing_values():
    rng = np.random.default_rng(0)
    x = rng.normal(size=60)
    y = np.exp(x) + 0.3 * rng.normal(size=60)
    r = T.rank_correlation(x, y, "x", "y")
    assert 0.6 < r.rho < 1 and r.p_value < 1e-6 and r.n == 60
    # monotone transforms leave it unchanged; NaN pairs are dropped
    r2 = T.rank_correlation(np.exp(x).tolist() + [np.nan], y.tolist() + [1.0])
    assert r2.rho == pytest.approx(r.rho, abs=1e-12) and r2.n == 60
    noise = T.rank_correlation(rng.normal(size=60), rng.normal(size=60))
    assert noise.p_value > 1e-3
    assert T.rank_correlation([1, 2, 3], [3, 2, 1]).rho is None  # too few pairs


def test_split_half_verdict():
    assert T.split_verdict("self-averaging", ("self-averaging", "self-averaging")) == (
        "self-averaging"
    )
    v = T.split_verdict("self-averaging", ("self-averaging", "not self-averaging"))
    assert v.startswith("undetermined")
    assert T.verdict(-0.5, 0.05).startswith("self-averaging")
    assert T.verdict(0.5, 0.05).startswith("growing")
    assert T.verdict(None, None) == "no fit"
