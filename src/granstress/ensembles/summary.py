"""Statistics of an ensemble: per parameter group, and against the cell size.

Per group (one family, one set of parameters, every index):

* the class frequencies, and how often a 2D law is elliptic (non-real
  characteristics, no rays);
* the ray angles: the mean direction of each of the two rays of the hyperbolic
  realisations and their spread, the standard deviation (degrees) of every ray's
  angle about its ray's mean (rays are lines: angles are compared modulo 180
  degrees, and each realisation's two rays are paired with the mean pair so that
  the worse of the two angles is smallest);
* the constitutive law N: the mean law (the dominant subspace of the mean
  projector onto the realisations' N) and its spread, the root mean square of the
  sine of the largest principal angle between a realisation's N and the mean
  (sign- and basis-free; realisations with the most common number of equations).

* every principal angle (``d(d-1)/2`` of them for a GL law: 1 in 2D, 3 in 3D)
  between each realisation's law and the mean law: their sines per realisation
  (`Group.law_sines`, largest first), their rms and their medians;
* the robust spreads (:mod:`granstress.ensembles.statistics`): the median over
  realisations of the sine of the largest principal angle (``N_median``) and of
  the worse ray's deviation (``ray_median_deg``), each with its distribution-free
  order-statistic interval (68.3 %);
* per family (one primitive cell), the mechanism's rank correlations
  (`Summary.correlations`): Spearman's rho and p-value of the largest sine
  against the smallest singular value of E(0), the Love-Weber map's smallest
  relative singular value and the law's sensitivity
  (:mod:`granstress.ensembles.mechanism`), pooled over the lattice's cells.

The rms spreads (``ray_spread_deg``, ``N_spread``) keep bootstrap standard errors
(seeded, so a summary is a function of the store); they describe the sample but
understate the error of a heavy-tailed spread. Against the cell size, per family
and amplitude (or pressure), the spreads are fitted to ``spread = a M**b`` by
weighted least squares in log-log (weights from the errors: for the medians, half
the log-width of their intervals); the error of the exponent ``b`` is the fit's,
multiplied by ``sqrt(chi2 / dof)`` when that exceeds 1. Self-averaging means
``b = -1/2``. The median fits carry a verdict checked on the two halves of the
sample (even and odd realisation indices): ``undetermined`` when they disagree.
Families named ``LATTICE-SEED`` (one primitive cell each) are also pooled per
lattice (`Summary.lattices`): the conclusion over cells, with each cell's own.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstress.ensembles.statistics import (
    MedianCI,
    RankCorrelation,
    median_ci,
    rank_correlation,
    split_verdict,
    verdict,
)

#: Mechanism columns of the rows that the rotation is correlated with.
PREDICTORS = ("e0_smallest", "love_weber_rel", "law_sensitivity")

#: Bootstrap resamples of every standard error, and the seed of the resampling.
BOOTSTRAP = 400
BOOTSTRAP_SEED = 12345


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angle differences of lines (degrees) into [-90, 90)."""
    return (np.asarray(a) + 90.0) % 180.0 - 90.0


def _line_mean(a: np.ndarray) -> float:
    """Mean direction (degrees, [0, 180)) of lines at angles a."""
    t = np.radians(2.0 * np.asarray(a))
    return float(np.degrees(np.arctan2(np.sin(t).mean(), np.cos(t).mean())) / 2.0) % 180.0


def ray_deviations(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean pair of ray directions and every ray's deviation from its mean.

    Parameters
    ----------
    angles : ndarray, shape (n, 2)
        The two ray angles (degrees) of n realisations.

    Returns
    -------
    mean : ndarray, shape (2,)
        Mean direction of each ray (degrees, sorted).
    deviations : ndarray, shape (n, 2)
        Deviation (degrees, in [-90, 90)) of each realisation's rays, paired.
    """
    a = np.sort(np.asarray(angles, dtype=float) % 180.0, axis=1)
    ref = a[0].copy()
    for _ in range(5):
        dev = np.empty_like(a)
        for i, (x, y) in enumerate(a):
            straight = _wrap(np.array([x, y]) - ref)
            swapped = _wrap(np.array([y, x]) - ref)
            dev[i] = straight if np.max(np.abs(straight)) <= np.max(np.abs(swapped)) else swapped
        new = np.array([_line_mean(ref[k] + dev[:, k]) for k in range(2)])
        if np.allclose(_wrap(new - ref), 0.0, atol=1e-12):
            ref = new
            break
        ref = new
    dev = np.empty_like(a)
    for i, (x, y) in enumerate(a):
        straight = _wrap(np.array([x, y]) - ref)
        swapped = _wrap(np.array([y, x]) - ref)
        dev[i] = straight if np.max(np.abs(straight)) <= np.max(np.abs(swapped)) else swapped
    order = np.argsort(ref)
    return ref[order], dev[:, order]


def _ray_spread(dev: np.ndarray) -> float:
    """Standard deviation (degrees) of the ray angles about each ray's mean, pooled."""
    c = dev - dev.mean(axis=0)
    n = dev.shape[0]
    return float(np.sqrt(np.sum(c * c) / max(dev.size - dev.shape[1], 1))) if n > 1 else 0.0


def principal_sines(N: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Mean law and the sines of every principal angle between each law and it.

    Parameters
    ----------
    N : list of ndarray, shape (k, d*d) each
        Frobenius-orthonormal constitutive equations of n realisations.

    Returns
    -------
    mean : ndarray, shape (k, d*d)
    sines : ndarray, shape (n, k)
        Largest first.
    """
    stack = np.asarray(N, dtype=float)
    k = stack.shape[1]
    P = np.einsum("nki,nkj->ij", stack, stack) / len(stack)
    w, v = np.linalg.eigh(P)
    U = v[:, np.argsort(w)[::-1][:k]].T
    for j in range(k):
        if U[j, np.argmax(np.abs(U[j]))] < 0:
            U[j] = -U[j]
    if k == 0:
        return U, np.zeros((len(stack), 0))
    rest = stack - np.einsum("nkd,jd,je->nke", stack, U, U)
    sines = np.linalg.svd(rest, compute_uv=False)  # (n, k), descending
    return U, np.clip(sines, 0.0, 1.0)


def law_projectors(N: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Mean law and each law's sine of the largest principal angle from it.

    Parameters
    ----------
    N : list of ndarray, shape (k, d*d) each
        The flattened, Frobenius-orthonormal constitutive equations of n realisations.

    Returns
    -------
    mean : ndarray, shape (k, d*d)
        Orthonormal basis of the mean law (largest eigenvectors of the mean
        projector; sign: largest entry positive).
    sines : ndarray, shape (n,)
    """
    stack = np.asarray(N, dtype=float)  # (n, k, D)
    k = stack.shape[1]
    P = np.einsum("nki,nkj->ij", stack, stack) / len(stack)
    w, v = np.linalg.eigh(P)
    U = v[:, np.argsort(w)[::-1][:k]].T
    for j in range(k):
        if U[j, np.argmax(np.abs(U[j]))] < 0:
            U[j] = -U[j]
    if k == 0:
        return U, np.zeros(len(stack))
    rest = stack - np.einsum("nkd,jd,je->nke", stack, U, U)  # part outside the mean law
    sines = np.linalg.svd(rest, compute_uv=False)[:, 0]
    return U, np.clip(sines, 0.0, 1.0)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else 0.0


def _bootstrap(values: np.ndarray, stat, seed_key: str) -> float | None:
    """Bootstrap standard error of ``stat(values[sample])`` over the first axis."""
    n = len(values)
    if n < 2:
        return None
    tag = int.from_bytes(seed_key.encode()[:16].ljust(16, b"\0"), "little")
    rng = np.random.default_rng([BOOTSTRAP_SEED, tag])
    idx = rng.integers(0, n, size=(BOOTSTRAP, n))
    return float(np.std([stat(values[i]) for i in idx], ddof=1))


def _law_bootstrap(stack: np.ndarray, seed_key: str) -> float | None:
    """Bootstrap standard error of the rms largest sine (the same resamples as
    :func:`_bootstrap`, computed for all resamples at once)."""
    n, k, D = stack.shape
    if n < 2 or k == 0:
        return None
    tag = int.from_bytes(seed_key.encode()[:16].ljust(16, b"\0"), "little")
    rng = np.random.default_rng([BOOTSTRAP_SEED, tag])
    idx = rng.integers(0, n, size=(BOOTSTRAP, n))
    Q = np.einsum("nki,nkj->nij", stack, stack)  # (n, D, D)
    counts = np.zeros((BOOTSTRAP, n))
    np.add.at(counts, (np.repeat(np.arange(BOOTSTRAP), n), idx.ravel()), 1.0)
    P = np.einsum("bn,nij->bij", counts / n, Q)
    w, v = np.linalg.eigh(P)  # ascending
    U = np.swapaxes(v[:, :, ::-1][:, :, :k], 1, 2)  # (B, k, D)
    sample = stack[idx]  # (B, n, k, D)
    proj = np.einsum("bnkd,bjd->bnkj", sample, U)
    rest = sample - np.einsum("bnkj,bjd->bnkd", proj, U)
    sines = np.clip(np.linalg.svd(rest, compute_uv=False)[..., 0], 0.0, 1.0)  # (B, n)
    stats = np.sqrt(np.mean(sines**2, axis=1))
    return float(np.std(stats, ddof=1))


@dataclass
class Group:
    """The statistics of one parameter group.

    Attributes
    ----------
    family, kind : str
    params : dict
        The group's parameters (supercell and amplitude, or grains and pressure).
    size : int
        Median number of grains per cell, M.
    realisations : int
        Rows stored (failed ones included).
    failed : int
    classes : dict
        Class -> count.
    elliptic : int
        2D realisations whose law has non-real characteristics.
    hyperbolic : int
        2D realisations with two rays.
    ray_mean_deg : list of float
        Mean direction of each ray (degrees), empty without rays.
    ray_spread_deg, ray_spread_err_deg : float or None
        Spread of the ray angles and its bootstrap standard error.
    N_mean : list of list of float
        Mean law (flattened d x d rows).
    N_spread, N_spread_err : float or None
        RMS sine of the angle from the mean law, and its error.
    members : list of str
        Ids of the realisations whose law enters the spreads (the most common number
        of equations), in the order of `law_sines`.
    member_index : list of int
        Their indices within the group (the split-half check uses their parity).
    law_sines : list of list of float
        Per member: the sines of every principal angle to the mean law, largest first.
    N_angles_rms : list of float
        RMS over members of each principal angle's sine.
    N_angle_medians : list of MedianCI
        Median of each principal angle's sine, with its interval.
    N_median : MedianCI or None
        Median of the largest sine (the robust spread of N).
    ray_members, ray_member_index : list
        Ids and indices of the hyperbolic 2D members.
    ray_worst_deg : list of float
        Per hyperbolic member: the larger |deviation| of its two rays (degrees).
    ray_median : MedianCI or None
        Median of `ray_worst_deg` (the robust spread of the rays).
    mechanism : dict
        Predictor (:data:`PREDICTORS`) -> its value per member (None where not computed).
    """

    family: str
    kind: str
    params: dict[str, Any]
    size: int
    realisations: int
    failed: int
    classes: dict[str, int]
    elliptic: int
    hyperbolic: int
    ray_mean_deg: list[float] = field(default_factory=list)
    ray_spread_deg: float | None = None
    ray_spread_err_deg: float | None = None
    N_mean: list[list[float]] = field(default_factory=list)
    N_spread: float | None = None
    N_spread_err: float | None = None
    members: list[str] = field(default_factory=list)
    member_index: list[int] = field(default_factory=list)
    law_sines: list[list[float]] = field(default_factory=list)
    N_angles_rms: list[float] = field(default_factory=list)
    N_angle_medians: list[MedianCI] = field(default_factory=list)
    N_median: MedianCI | None = None
    ray_members: list[str] = field(default_factory=list)
    ray_member_index: list[int] = field(default_factory=list)
    ray_worst_deg: list[float] = field(default_factory=list)
    ray_median: MedianCI | None = None
    mechanism: dict[str, list[float | None]] = field(default_factory=dict)

    @property
    def N_median_value(self) -> float | None:
        """Median sine of the largest principal angle (None without laws)."""
        return self.N_median.median if self.N_median is not None else None

    @property
    def ok(self) -> int:
        """Realisations without error."""
        return self.realisations - self.failed

    @property
    def elliptic_fraction(self) -> float | None:
        """Elliptic 2D laws over the 2D realisations with a law."""
        n = self.elliptic + self.hyperbolic
        return self.elliptic / n if n else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "family": self.family,
            "kind": self.kind,
            "params": self.params,
            "size": self.size,
            "realisations": self.realisations,
            "failed": self.failed,
            "classes": dict(self.classes),
            "elliptic": self.elliptic,
            "hyperbolic": self.hyperbolic,
            "elliptic_fraction": self.elliptic_fraction,
            "ray_mean_deg": self.ray_mean_deg,
            "ray_spread_deg": self.ray_spread_deg,
            "ray_spread_err_deg": self.ray_spread_err_deg,
            "N_mean": self.N_mean,
            "N_spread": self.N_spread,
            "N_spread_err": self.N_spread_err,
            "N_angles_rms": self.N_angles_rms,
            "N_angle_medians": [m.to_dict() for m in self.N_angle_medians],
            "N_median": self.N_median.to_dict() if self.N_median else None,
            "ray_median_deg": self.ray_median.to_dict() if self.ray_median else None,
            "law_sines": dict(zip(self.members, self.law_sines, strict=True)),
        }

    def __repr__(self) -> str:
        p = " ".join(f"{k}={v}" for k, v in self.params.items())
        med = f", N median {self.N_median.median:.3g}" if self.N_median else ""
        return (
            f"Group({self.family} {p}: M={self.size}, {self.realisations} realisations, "
            f"{self.failed} failed, classes {self.classes}{med})"
        )


@dataclass
class Fit:
    """``spread = a M**exponent`` over cell sizes, for one quantity of one series.

    Attributes
    ----------
    quantity : str
        ``"ray_spread_deg"`` or ``"N_spread"``.
    sizes, values, errors : list of float
        The points (M, spread, standard error).
    exponent, exponent_err : float or None
        The fitted exponent and its error (None with fewer than two usable points).
    prefactor : float or None
        ``a``.
    chi2_dof : float or None
        Reduced chi-square (None with two points).
    """

    quantity: str
    sizes: list[float]
    values: list[float]
    errors: list[float]
    exponent: float | None
    exponent_err: float | None
    prefactor: float | None
    chi2_dof: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "quantity": self.quantity,
            "sizes": self.sizes,
            "values": self.values,
            "errors": self.errors,
            "exponent": self.exponent,
            "exponent_err": self.exponent_err,
            "prefactor": self.prefactor,
            "chi2_dof": self.chi2_dof,
        }

    @property
    def verdict(self) -> str:
        """:func:`granstress.ensembles.statistics.verdict` of the exponent."""
        return verdict(self.exponent, self.exponent_err)

    def __repr__(self) -> str:
        if self.exponent is None:
            return f"Fit({self.quantity}: no fit, {len(self.sizes)} points)"
        return (
            f"Fit({self.quantity} ~ M^({self.exponent:.3f} +- {self.exponent_err:.3f}), "
            f"{len(self.sizes)} points)"
        )


def fit_power_law(
    sizes: list[float], values: list[float], errors: list[float], quantity: str = ""
) -> Fit:
    """Weighted least-squares fit of ``log value = log a + b log M``.

    Points with a non-positive value or error are left out.

    Parameters
    ----------
    sizes, values, errors : list of float
        M, spread and its standard error.
    quantity : str
        Name kept in the result.

    Returns
    -------
    Fit
    """
    M = np.asarray(sizes, float)
    y = np.asarray(values, float)
    e = np.asarray(errors, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(y > 0, e / y, 0.0)
    # a relative error below 1e-12 is no error estimate (ties at the median)
    use = (M > 0) & (y > 0) & (rel > 1e-12) & np.isfinite(y) & np.isfinite(rel)
    out = Fit(quantity, M.tolist(), y.tolist(), e.tolist(), None, None, None, None)
    if len(np.unique(M[use])) < 2:
        return out
    x = np.log(M[use])
    ly = np.log(y[use])
    s = e[use] / y[use]  # error of log y
    w = 1.0 / s**2
    A = np.stack([np.ones_like(x), x], axis=1)
    try:
        cov = np.linalg.inv(A.T @ (w[:, None] * A))
    except np.linalg.LinAlgError:
        return out
    if not np.all(np.isfinite(cov)):
        return out
    coef = cov @ (A.T @ (w * ly))
    dof = len(x) - 2
    chi2 = float(np.sum(w * (ly - A @ coef) ** 2))
    err = float(np.sqrt(cov[1, 1]))
    red = chi2 / dof if dof > 0 else None
    if red is not None and red > 1.0:
        err *= np.sqrt(red)
    out.exponent, out.exponent_err = float(coef[1]), err
    out.prefactor, out.chi2_dof = float(np.exp(coef[0])), red
    return out


@dataclass
class RobustFit:
    """A median spread against M: the fit, its two halves, and the checked verdict.

    Attributes
    ----------
    fit : Fit
        The medians of the whole sample (errors: half the log-width of their
        intervals, times the median).
    halves : tuple of Fit
        The same on the even and on the odd realisation indices.
    verdict : str
        The fit's verdict when the halves agree, else ``"undetermined (...)"``.
    """

    fit: Fit
    halves: tuple[Fit, Fit]
    verdict: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "fit": self.fit.to_dict(),
            "halves": [h.to_dict() for h in self.halves],
            "half_verdicts": [h.verdict for h in self.halves],
            "verdict": self.verdict,
        }

    def __repr__(self) -> str:
        return f"RobustFit({self.fit!r}: {self.verdict})"


def _median_points(
    groups: list[list[tuple[float, int, float]]], sizes: list[float], parity: int | None
) -> tuple[list[float], list[float], list[float]]:
    """Per size: the median of the values (of one parity of index) and its error."""
    M, y, e = [], [], []
    for size, pts in zip(sizes, groups, strict=True):
        vals = [v for _, i, v in pts if parity is None or i % 2 == parity]
        ci = median_ci(vals)
        if ci is None or ci.log_error is None or ci.median <= 0:
            continue
        M.append(size)
        y.append(ci.median)
        e.append(ci.log_error * ci.median)
    return M, y, e


def robust_fit(
    sizes: list[float], points: list[list[tuple[float, int, float]]], quantity: str
) -> RobustFit:
    """Fit the medians of per-realisation values against M, with the split-half check.

    Parameters
    ----------
    sizes : list of float
        M of every point.
    points : list of list of (M, index, value)
        The realisations of every point.
    quantity : str

    Returns
    -------
    RobustFit
    """
    whole = fit_power_law(*_median_points(points, sizes, None), quantity)
    halves = (
        fit_power_law(*_median_points(points, sizes, 0), quantity + " (even)"),
        fit_power_law(*_median_points(points, sizes, 1), quantity + " (odd)"),
    )
    return RobustFit(
        whole, halves, split_verdict(whole.verdict, (halves[0].verdict, halves[1].verdict))
    )


def _law_points(groups: list[Group]) -> list[list[tuple[float, int, float]]]:
    return [
        [(g.size, i, s[0]) for i, s in zip(g.member_index, g.law_sines, strict=True) if s]
        for g in groups
    ]


def _ray_points(groups: list[Group]) -> list[list[tuple[float, int, float]]]:
    return [
        [(g.size, i, v) for i, v in zip(g.ray_member_index, g.ray_worst_deg, strict=True)]
        for g in groups
    ]


@dataclass
class Series:
    """One family at one amplitude (or pressure) over its cell sizes.

    Attributes
    ----------
    family : str
    fixed : dict
        The parameters held fixed (``{"amplitude": A}`` or ``{"pressure": p}``).
    groups : list of Group
        By increasing size.
    ray : Fit
        The rms ray spread against M.
    law : Fit
        The rms N spread against M.
    ray_median : RobustFit or None
        The median ray spread against M (2D families with rays).
    law_median : RobustFit or None
        The median N spread against M.
    """

    family: str
    fixed: dict[str, Any]
    groups: list[Group]
    ray: Fit
    law: Fit
    ray_median: RobustFit | None = None
    law_median: RobustFit | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "family": self.family,
            "fixed": self.fixed,
            "sizes": [g.size for g in self.groups],
            "elliptic_fraction": [g.elliptic_fraction for g in self.groups],
            "ray_fit": self.ray.to_dict(),
            "N_fit": self.law.to_dict(),
            "ray_median_fit": self.ray_median.to_dict() if self.ray_median else None,
            "N_median_fit": self.law_median.to_dict() if self.law_median else None,
        }

    def __repr__(self) -> str:
        fixed = " ".join(f"{k}={v}" for k, v in self.fixed.items())
        v = self.law_median.verdict if self.law_median else "-"
        return f"Series({self.family} {fixed}: M={[g.size for g in self.groups]}, N: {v})"


def lattice_of(family: str) -> str:
    """The lattice of a family named ``LATTICE-SEED`` (one primitive cell); the name
    itself for any other family."""
    head, _, tail = family.rpartition("-")
    return head if head and tail.isdigit() else family


@dataclass
class LatticeSeries:
    """One lattice at one amplitude over its cell sizes, pooled over its primitive cells.

    Attributes
    ----------
    lattice : str
    fixed : dict
    cells : list of str
        The families pooled (one primitive cell each).
    sizes : list of int
        M of every point (the median over cells of their M).
    realisations : list of int
        Realisations pooled at every point.
    law_median : RobustFit
        Median N spread of the pooled realisations against M.
    ray_median : RobustFit or None
    law_medians : list of MedianCI or None
        The pooled median sine of the largest angle at every size.
    angle_medians : list of list of MedianCI
        At every size, the pooled median of each principal angle's sine.
    per_cell : dict
        Family -> its own :class:`Series`' law verdict (and ray verdict in 2D).
    cells_agree : bool
        Whether every cell reaches the pooled verdict (law and rays).
    """

    lattice: str
    fixed: dict[str, Any]
    cells: list[str]
    sizes: list[int]
    realisations: list[int]
    law_median: RobustFit
    ray_median: RobustFit | None
    law_medians: list[MedianCI | None]
    angle_medians: list[list[MedianCI]]
    per_cell: dict[str, dict[str, str]]
    cells_agree: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "lattice": self.lattice,
            "fixed": self.fixed,
            "cells": self.cells,
            "sizes": self.sizes,
            "realisations": self.realisations,
            "N_median_fit": self.law_median.to_dict(),
            "ray_median_fit": self.ray_median.to_dict() if self.ray_median else None,
            "N_medians": [m.to_dict() if m else None for m in self.law_medians],
            "N_angle_medians": [[m.to_dict() for m in row] for row in self.angle_medians],
            "per_cell": self.per_cell,
            "cells_agree": self.cells_agree,
        }

    def __repr__(self) -> str:
        fixed = " ".join(f"{k}={v}" for k, v in self.fixed.items())
        return (
            f"LatticeSeries({self.lattice} {fixed}: {len(self.cells)} cells, M={self.sizes}, "
            f"N: {self.law_median.verdict}, cells agree: {self.cells_agree})"
        )


@dataclass
class Correlation:
    """The rank correlation of a mechanism with the rotation, for one lattice.

    Attributes
    ----------
    lattice : str
    amplitude : float or None
        The amplitude (None: every amplitude pooled).
    result : RankCorrelation
        Predictor (a column of :data:`PREDICTORS`) against the sine of the largest
        principal angle to the group's mean law.
    """

    lattice: str
    amplitude: float | None
    result: RankCorrelation

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"lattice": self.lattice, "amplitude": self.amplitude, **self.result.to_dict()}

    def __repr__(self) -> str:
        return f"Correlation({self.lattice}, amplitude {self.amplitude}: {self.result!r})"


@dataclass
class Summary:
    """Every group of a store and the size scaling of every series.

    Attributes
    ----------
    groups : list of Group
    series : list of Series
    lattices : list of LatticeSeries
        The series pooled over the primitive cells of each lattice.
    correlations : list of Correlation
    """

    groups: list[Group]
    series: list[Series]
    lattices: list[LatticeSeries] = field(default_factory=list)
    correlations: list[Correlation] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``{"groups", "scaling", "lattices", "correlations"}``."""
        return {
            "groups": [g.to_dict() for g in self.groups],
            "scaling": [s.to_dict() for s in self.series],
            "lattices": [x.to_dict() for x in self.lattices],
            "correlations": [c.to_dict() for c in self.correlations],
        }

    def law_sines(self) -> dict[str, list[float]]:
        """Realisation id -> the sines of its principal angles to its group's mean law."""
        return {m: s for g in self.groups for m, s in zip(g.members, g.law_sines, strict=True)}

    def __repr__(self) -> str:
        n = sum(g.realisations for g in self.groups)
        return (
            f"Summary({len(self.groups)} groups, {n} realisations, {len(self.series)} series, "
            f"{len(self.lattices)} lattice series, {len(self.correlations)} correlations)"
        )


def _group(family: str, kind: str, params: dict[str, Any], rows: list[dict]) -> Group:
    ok = [r for r in rows if r.get("error") is None]
    classes = Counter(r["class"] for r in ok)
    two_d = [r for r in ok if r.get("dimension") == 2 and r.get("complex_roots") is not None]
    elliptic = sum(1 for r in two_d if r["complex_roots"] > 0)
    hyper = [r for r in two_d if r["complex_roots"] == 0 and len(r["ray_angles_deg"]) == 2]
    sizes = [r["grains"] for r in ok] or [0]
    key = json.dumps([family, params], sort_keys=True)
    g = Group(
        family,
        kind,
        params,
        int(np.median(sizes)),
        len(rows),
        len(rows) - len(ok),
        dict(sorted(classes.items())),
        elliptic,
        len(hyper),
    )
    if hyper:
        mean, dev = ray_deviations(np.array([r["ray_angles_deg"] for r in hyper]))
        g.ray_mean_deg = mean.tolist()
        g.ray_members = [r.get("id", f"{family}:{i}") for i, r in enumerate(hyper)]
        g.ray_member_index = [int(r.get("index", i)) for i, r in enumerate(hyper)]
        g.ray_worst_deg = np.max(np.abs(dev), axis=1).tolist()
        if len(hyper) > 1:
            g.ray_spread_deg = _ray_spread(dev)
            g.ray_spread_err_deg = _bootstrap(dev, _ray_spread, "rays" + key)
            g.ray_median = median_ci(g.ray_worst_deg)
    with_law = [r for r in ok if r.get("N")]
    if with_law:
        k = Counter(np.asarray(r["N"], float).shape for r in with_law).most_common(1)[0][0]
        members = [r for r in with_law if np.asarray(r["N"], float).shape == k]
        laws = [np.asarray(r["N"], float) for r in members]
        U, sines = principal_sines(laws)
        g.N_mean = U.tolist()
        g.members = [r.get("id", f"{family}:{i}") for i, r in enumerate(members)]
        g.member_index = [int(r.get("index", i)) for i, r in enumerate(members)]
        g.law_sines = sines.tolist()
        g.mechanism = {p: [r.get(p) for r in members] for p in PREDICTORS}
        if len(laws) > 1 and sines.shape[1]:
            g.N_spread = _rms(sines[:, 0])
            g.N_angles_rms = [_rms(sines[:, j]) for j in range(sines.shape[1])]
            g.N_angle_medians = [median_ci(sines[:, j]) for j in range(sines.shape[1])]
            g.N_median = g.N_angle_medians[0]
            g.N_spread_err = _law_bootstrap(np.stack(laws), "N" + key)
    return g


def _series_fits(gs: list[Group]) -> tuple[Fit, Fit, RobustFit | None, RobustFit | None]:
    def fit(q: str) -> Fit:
        pts = [
            (g.size, getattr(g, q), getattr(g, q.replace("spread", "spread_err")))
            for g in gs
            if getattr(g, q) is not None
        ]
        return fit_power_law(
            [p[0] for p in pts],
            [p[1] for p in pts],
            [p[2] if p[2] is not None else 0.0 for p in pts],
            q,
        )

    sizes = [float(g.size) for g in gs]
    law = robust_fit(sizes, _law_points(gs), "N_median") if any(g.law_sines for g in gs) else None
    rays = (
        robust_fit(sizes, _ray_points(gs), "ray_median_deg")
        if any(g.ray_worst_deg for g in gs)
        else None
    )
    return fit("ray_spread_deg"), fit("N_spread"), rays, law


def _pooled(lattice: str, fixed: dict[str, Any], series: list[Series]) -> LatticeSeries | None:
    by_size: dict[str, list[Group]] = {}
    for se in series:
        for g in se.groups:
            cell = json.dumps(g.params.get("supercell", g.params.get("grains")))
            by_size.setdefault(cell, []).append(g)
    cells = sorted(by_size, key=lambda c: np.median([g.size for g in by_size[c]]))
    if not cells:
        return None
    sizes = [int(np.median([g.size for g in by_size[c]])) for c in cells]
    law_pts = [[p for pts in _law_points(by_size[c]) for p in pts] for c in cells]
    ray_pts = [[p for pts in _ray_points(by_size[c]) for p in pts] for c in cells]
    # points keep their own M; the pooled point is at the median M of its cells
    law_pts = [[(M, i, v) for _, i, v in pts] for M, pts in zip(sizes, law_pts, strict=True)]
    ray_pts = [[(M, i, v) for _, i, v in pts] for M, pts in zip(sizes, ray_pts, strict=True)]
    fs = [float(m) for m in sizes]
    law = robust_fit(fs, law_pts, "N_median")
    rays = robust_fit(fs, ray_pts, "ray_median_deg") if any(ray_pts) else None
    medians = [median_ci([v for _, _, v in pts]) for pts in law_pts]
    angle_medians = []
    for c in cells:
        sines = [s for g in by_size[c] for s in g.law_sines if s]
        k = min((len(s) for s in sines), default=0)
        angle_medians.append([median_ci([s[j] for s in sines]) for j in range(k)])
    per_cell: dict[str, dict[str, str]] = {}
    agree = True
    for se in series:
        mine = {"N": se.law_median.verdict if se.law_median else "no fit"}
        agree &= mine["N"] == law.verdict
        if rays is not None:
            mine["rays"] = se.ray_median.verdict if se.ray_median else "no fit"
            agree &= mine["rays"] == rays.verdict
        per_cell[se.family] = mine
    return LatticeSeries(
        lattice,
        fixed,
        [se.family for se in series],
        sizes,
        [len(pts) for pts in law_pts],
        law,
        rays,
        medians,
        angle_medians,
        per_cell,
        bool(agree),
    )


def _correlations(groups: list[Group]) -> list[Correlation]:
    out: list[Correlation] = []
    by: dict[str, list[Group]] = {}
    for g in groups:
        by.setdefault(lattice_of(g.family), []).append(g)
    for lattice, gs in sorted(by.items()):
        amps = sorted({g.params["amplitude"] for g in gs if "amplitude" in g.params})
        for amp in [None, *amps]:
            sel = [g for g in gs if amp is None or g.params.get("amplitude") == amp]
            y = [s[0] if s else np.nan for g in sel for s in g.law_sines]
            for p in PREDICTORS:
                x = [np.nan if v is None else v for g in sel for v in g.mechanism.get(p, [])]
                if len(x) != len(y):
                    continue
                out.append(Correlation(lattice, amp, rank_correlation(x, y, p, "N_sine")))
    return out


def summarise(rows: list[dict[str, Any]]) -> Summary:
    """The statistics of the rows of a store.

    Parameters
    ----------
    rows : list of dict
        :meth:`granstress.ensembles.store.Store.rows` (``params`` decoded).

    Returns
    -------
    Summary
    """
    by: dict[tuple[str, str], list[dict]] = {}
    meta: dict[tuple[str, str], tuple[str, str, dict]] = {}
    for r in rows:
        k = (r["family"], json.dumps(r["params"], sort_keys=True))
        by.setdefault(k, []).append(r)
        meta[k] = (r["family"], r["kind"], r["params"])
    groups = [_group(*meta[k], by[k]) for k in sorted(by)]
    series_of: dict[tuple[str, str], list[Group]] = {}
    for g in groups:
        fixed = {k: v for k, v in g.params.items() if k not in ("supercell", "grains")}
        series_of.setdefault((g.family, json.dumps(fixed, sort_keys=True)), []).append(g)
    series = []
    for (family, fixed), gs in sorted(series_of.items()):
        gs = sorted(gs, key=lambda g: g.size)
        ray, law, ray_m, law_m = _series_fits(gs)
        series.append(Series(family, json.loads(fixed), gs, ray, law, ray_m, law_m))
    lat_of: dict[tuple[str, str], list[Series]] = {}
    for se in series:
        lat_of.setdefault((lattice_of(se.family), json.dumps(se.fixed, sort_keys=True)), []).append(
            se
        )
    lattices = []
    for (lattice, fixed), ss in sorted(lat_of.items()):
        ls = _pooled(lattice, json.loads(fixed), ss)
        if ls is not None:
            lattices.append(ls)
    return Summary(groups, series, lattices, _correlations(groups))
