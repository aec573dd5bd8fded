"""Statistics that hold for heavy-tailed, bimodal spreads: the median and its
distribution-free confidence interval, split-half verdicts, rank correlations.

The spread of a disordered law over realisations is heavy-tailed and often
bimodal (most cells barely rotate, a few rotate a lot). A bootstrap standard
error over a handful of realisations understates the error of a mean or an rms
there. The ensemble summary therefore states each spread as the **median** over
realisations with its **order-statistic confidence interval** (:func:`median_ci`):
for n independent draws of any continuous distribution, the number of draws below
the true median is Binomial(n, 1/2), so the interval ``[x_(l), x_(u)]`` between two
order statistics covers the true median with probability exactly
``P(l <= B < u)``, B ~ Binomial(n, 1/2), whatever the distribution; the ranks are
chosen symmetric and as narrow as gives at least the nominal level.
``tests/ensembles/test_ensemble_statistics.py`` draws thousands of samples of 24
from a bimodal mixture and checks that the interval covers the true median as often
as that binomial sum says (and that a bootstrap standard error of the rms does not).

A verdict on a trend (:func:`split_verdict`) is made on the whole sample and on
its two halves (even and odd realisation indices): when the halves disagree, the
verdict is ``"undetermined"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Nominal coverage of the interval used as the "1 sigma" error bar (68.27 %).
LEVEL = 0.6827


def _binom_cdf(k: int, n: int) -> float:
    """P(B <= k) for B ~ Binomial(n, 1/2)."""
    if k < 0:
        return 0.0
    if k >= n:
        return 1.0
    return float(sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n)


def median_ranks(n: int, level: float = LEVEL) -> tuple[int, int, float]:
    """Ranks (0-based) of the order-statistic interval for the median.

    Parameters
    ----------
    n : int
        Sample size (at least 1).
    level : float
        Nominal coverage, in (0, 1).

    Returns
    -------
    lo, hi : int
        The interval is ``[x_sorted[lo], x_sorted[hi]]``.
    coverage : float
        Its exact coverage for a continuous distribution: with B the number of draws
        below the true median m, ``x_(lo) <= m <= x_(hi)`` iff ``lo + 1 <= B <= hi``,
        so the coverage is ``P(lo + 1 <= B <= hi)``, B ~ Binomial(n, 1/2). At least
        ``level`` when n allows it (else the whole sample's range).
    """
    if n < 1:
        raise ValueError("median_ranks needs a sample of at least one value")
    best = (0, n - 1, 1.0 - 2.0 * 0.5**n)
    for lo in range(0, n // 2 + 1):
        hi = n - 1 - lo
        if hi <= lo:
            break
        cov = _binom_cdf(hi, n) - _binom_cdf(lo, n)
        if cov >= level:
            best = (lo, hi, cov)
        else:
            break
    return best


@dataclass(frozen=True)
class MedianCI:
    """The median of a sample and its distribution-free confidence interval.

    Attributes
    ----------
    n : int
    median : float
    lo, hi : float
        Order statistics bracketing the median at coverage ``coverage``.
    coverage : float
        Exact coverage of ``[lo, hi]`` for a continuous distribution.
    """

    n: int
    median: float
    lo: float
    hi: float
    coverage: float

    @property
    def log_error(self) -> float | None:
        """Half the width of the interval in log: the error of log(median) used by the
        power-law fits (None when the interval reaches 0)."""
        if self.lo <= 0 or self.hi <= 0:
            return None
        return 0.5 * (math.log(self.hi) - math.log(self.lo))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "n": self.n,
            "median": self.median,
            "lo": self.lo,
            "hi": self.hi,
            "coverage": self.coverage,
        }

    def __repr__(self) -> str:
        return (
            f"MedianCI({self.median:.4g} in [{self.lo:.4g}, {self.hi:.4g}] "
            f"at {100 * self.coverage:.1f}%, n={self.n})"
        )


def median_ci(values, level: float = LEVEL) -> MedianCI | None:
    """The median and its order-statistic interval (None for an empty sample).

    Parameters
    ----------
    values : array_like
        The sample (non-finite values are dropped).
    level : float
        Nominal coverage (default :data:`LEVEL`, the "1 sigma" error bar).

    Returns
    -------
    MedianCI or None
    """
    x = np.sort(np.asarray(values, dtype=float).ravel())
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return None
    lo, hi, cov = median_ranks(len(x), level)
    return MedianCI(int(len(x)), float(np.median(x)), float(x[lo]), float(x[hi]), float(cov))


@dataclass(frozen=True)
class RankCorrelation:
    """Spearman's rank correlation of a predictor with a response.

    Attributes
    ----------
    predictor, response : str
    n : int
        Pairs with both values finite.
    rho : float or None
    p_value : float or None
        Two-sided, from the t distribution with n - 2 degrees of freedom of
        ``rho sqrt((n-2)/(1-rho^2))`` (the approximation of scipy.stats.spearmanr).
    """

    predictor: str
    response: str
    n: int
    rho: float | None
    p_value: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "predictor": self.predictor,
            "response": self.response,
            "n": self.n,
            "rho": self.rho,
            "p_value": self.p_value,
        }

    def __repr__(self) -> str:
        if self.rho is None:
            return f"RankCorrelation({self.predictor} ~ {self.response}: n={self.n}, none)"
        return (
            f"RankCorrelation({self.predictor} ~ {self.response}: rho={self.rho:+.3f}, "
            f"p={self.p_value:.2g}, n={self.n})"
        )


def rank_correlation(x, y, predictor: str = "x", response: str = "y") -> RankCorrelation:
    """Spearman's rho of x and y over the pairs where both are finite.

    Returns
    -------
    RankCorrelation
        rho and p None with fewer than 4 pairs or a constant side.
    """
    from scipy.special import stdtr

    a = np.asarray(x, dtype=float)
    b = np.asarray(y, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    n = int(ok.sum())
    if n < 4 or np.ptp(a[ok]) == 0 or np.ptp(b[ok]) == 0:
        return RankCorrelation(predictor, response, n, None, None)
    ra, rb = _ranks(a[ok]), _ranks(b[ok])
    rho = float(np.corrcoef(ra, rb)[0, 1])
    if abs(rho) >= 1.0:
        return RankCorrelation(predictor, response, n, float(np.sign(rho)), 0.0)
    t = rho * np.sqrt((n - 2) / (1.0 - rho * rho))
    p = float(2.0 * stdtr(n - 2, -abs(t)))
    return RankCorrelation(predictor, response, n, rho, p)


def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n, ties given their average rank."""
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    r[order] = np.arange(1, len(x) + 1)
    _, inv, counts = np.unique(x, return_inverse=True, return_counts=True)
    if np.any(counts > 1):
        sums = np.bincount(inv, weights=r)
        r = sums[inv] / counts[inv]
    return r


def verdict(exponent: float | None, error: float | None) -> str:
    """Whether an exponent is consistent (within 2 sigma) with -1/2, with 0, both."""
    if exponent is None or error is None or not np.isfinite(error):
        return "no fit"
    half = abs(exponent + 0.5) <= 2 * error
    zero = abs(exponent) <= 2 * error
    if half and zero:
        return "undecided (-1/2 and 0 both within 2 sigma)"
    if half:
        return "self-averaging (-1/2 within 2 sigma)"
    if zero:
        return "not self-averaging (0 within 2 sigma)"
    if exponent > 0:
        return "growing (above 0 by more than 2 sigma)"
    return "neither -1/2 nor 0 within 2 sigma"


def split_verdict(whole: str, halves: tuple[str, str]) -> str:
    """The verdict of the whole sample when its two halves reach the same verdict,
    else ``"undetermined"`` (with what each half says)."""
    a, b = halves
    if a == b:
        return whole
    return f"undetermined (the two halves say: {a}; {b})"
