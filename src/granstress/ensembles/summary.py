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

Errors are bootstrap standard errors over the realisations (seeded, so a summary
is a function of the store). Against the cell size, per family and amplitude (or
pressure), the spreads are fitted to ``spread = a M**b`` by weighted least squares
in log-log (weights from the bootstrap errors); the error of the exponent ``b`` is
the fit's, multiplied by ``sqrt(chi2 / dof)`` when that exceeds 1. Self-averaging
means ``b = -1/2``.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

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
        }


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
    use = (M > 0) & (y > 0) & (e > 0) & np.isfinite(y) & np.isfinite(e)
    out = Fit(quantity, M.tolist(), y.tolist(), e.tolist(), None, None, None, None)
    if np.count_nonzero(np.unique(M[use])) < 2:
        return out
    x = np.log(M[use])
    ly = np.log(y[use])
    s = e[use] / y[use]  # error of log y
    w = 1.0 / s**2
    A = np.stack([np.ones_like(x), x], axis=1)
    cov = np.linalg.inv(A.T @ (w[:, None] * A))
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
    law : Fit
    """

    family: str
    fixed: dict[str, Any]
    groups: list[Group]
    ray: Fit
    law: Fit

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "family": self.family,
            "fixed": self.fixed,
            "sizes": [g.size for g in self.groups],
            "elliptic_fraction": [g.elliptic_fraction for g in self.groups],
            "ray_fit": self.ray.to_dict(),
            "N_fit": self.law.to_dict(),
        }


@dataclass
class Summary:
    """Every group of a store and the size scaling of every series.

    Attributes
    ----------
    groups : list of Group
    series : list of Series
    """

    groups: list[Group]
    series: list[Series]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``{"groups": [...], "scaling": [...]}``."""
        return {
            "groups": [g.to_dict() for g in self.groups],
            "scaling": [s.to_dict() for s in self.series],
        }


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
        if len(hyper) > 1:
            g.ray_spread_deg = _ray_spread(dev)
            g.ray_spread_err_deg = _bootstrap(dev, _ray_spread, "rays" + key)
    laws = [np.asarray(r["N"], float) for r in ok if r.get("N")]
    if laws:
        k = Counter(n.shape for n in laws).most_common(1)[0][0]
        laws = [n for n in laws if n.shape == k]
        U, sines = law_projectors(laws)
        g.N_mean = U.tolist()
        if len(laws) > 1:
            g.N_spread = _rms(sines)
            stack = np.stack(laws)

            def spread(sample: np.ndarray) -> float:
                return _rms(law_projectors(list(sample))[1])

            g.N_spread_err = _bootstrap(stack, spread, "N" + key)
    return g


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

        def fit(q: str, gs: list[Group] = gs) -> Fit:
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

        series.append(Series(family, json.loads(fixed), gs, fit("ray_spread_deg"), fit("N_spread")))
    return Summary(groups, series)
