"""Rays of a point-loaded slab: measured from the transmitted forces, and predicted.

For a single point load, :func:`measure_rays` finds the rays from the transmitted
forces alone: every crossing contact below the load votes, with the load-direction
component of its transmitted force, for the angle of the line from the load point to
it; peaks of that angular distribution (deeper cuts weigh more) are the rays, the
valleys between them split the contacts into one cluster per ray. Each ray's
direction is a straight-line fit of its cluster's centroid against depth (pointing
into the slab), its share the cluster's part of the transmitted load (the shares add up
to one, up to the part not assigned to a ray, reported separately).

In 3D, :func:`measure_rays_3d` does the same over the lateral plane: the contacts are
placed by the direction (polar angle and azimuth) of the line from the load point to
them, the peaks of that two-dimensional distribution are the spots of force, and each
spot's signed first moment, tracked down the cuts, gives a ray's direction.

:func:`predicted_rays_with_note` gives the rays of the continuum point-load solution
(:mod:`granstress.transmission.continuum`) for a slab and load, as :class:`Ray`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.errors import GranstressError
from granstress.core.serialize import to_jsonable
from granstress.periodic.analysis import analyze
from granstress.transmission.continuum import predicted_rays, predicted_rays_3d
from granstress.transmission.loads import Load
from granstress.transmission.slab import Slab

__all__ = [
    "MAX_CUTS_3D",
    "Ray",
    "RayMeasurement",
    "dot_last",
    "measure_rays",
    "measure_rays_3d",
    "predicted_rays_for",
    "predicted_rays_with_note",
    "wrap_lateral",
]

#: At most this many cuts of a 3D response are read for its rays.
MAX_CUTS_3D = 128


# ---------------------------------------------------------------- results
@dataclass(frozen=True)
class Ray:
    """One ray from the load point: measured from the contact forces, or predicted.

    Attributes
    ----------
    direction : tuple of float, shape (d,)
        Unit direction into the slab (along the surface for a surface ray).
    share : float
        Its part of the transmitted normal force (the shares of a load sum to 1).
    amplitude : float or None
        Predicted rays: the force ``f`` it carries (compression positive, ``F = sum f t``).
    tension : bool or None
        Predicted rays: ``f < 0``.
    surface : bool or None
        Predicted rays: the ray runs along the top surface (share 0).
    angle_deg : float or None
        2D: angle of ``direction`` from the x axis, degrees.
    polar_deg : float or None
        3D: angle of ``direction`` from ``down``, degrees.
    azimuth_deg : float or None
        3D measured rays: azimuth in :attr:`Slab.lateral_axes`, degrees.
    force_direction : tuple of float or None, shape (d,)
        Direction of the force the ray transmits (measured: the cluster's mean).
    fit_rms : float or None
        Measured rays: rms residual of the straight-line fit (length units).
    offset : float or None
        3D measured rays: lateral distance of the fitted line from the load point at
        the load's depth.
    cuts : int or None
        Measured rays: cuts used in the fit.

    Notes
    -----
    :meth:`to_dict` writes the fields that are set, in the order above.
    """

    direction: tuple[float, ...]
    share: float
    amplitude: float | None = None
    tension: bool | None = None
    surface: bool | None = None
    angle_deg: float | None = None
    polar_deg: float | None = None
    azimuth_deg: float | None = None
    force_direction: tuple[float, ...] | None = None
    fit_rms: float | None = None
    offset: float | None = None
    cuts: int | None = None

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any]) -> Ray:
        """A ray from a mapping with the field names (e.g. a continuum ray dict).

        Raises
        ------
        TypeError
            On a key that is no field of :class:`Ray`.
        """
        names = {f.name for f in dataclasses.fields(cls)}
        extra = set(d) - names
        if extra:
            raise TypeError(f"not fields of Ray: {sorted(extra)}")
        kw = dict(d)
        kw["direction"] = tuple(float(v) for v in d["direction"])
        if d.get("force_direction") is not None:
            kw["force_direction"] = tuple(float(v) for v in d["force_direction"])
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the fields that are set."""
        return {
            f.name: to_jsonable(getattr(self, f.name))
            for f in dataclasses.fields(self)
            if getattr(self, f.name) is not None
        }

    def brief(self) -> dict[str, Any]:
        """``{"direction", "share"}`` (the ``rays`` entries of ``respond --json``)."""
        return {"direction": list(self.direction), "share": self.share}

    def __repr__(self) -> str:
        where = ", ".join(f"{v:.4f}" for v in self.direction)
        if self.angle_deg is not None:
            where += f"; {self.angle_deg:.2f} deg"
        elif self.polar_deg is not None:
            where += f"; polar {self.polar_deg:.2f} deg"
        kind = "predicted" if self.amplitude is not None else "measured"
        flags = "".join(
            [", tension" if self.tension else "", ", along the surface" if self.surface else ""]
        )
        return f"<Ray {kind} ({where}), share {self.share:.4g}{flags}>"


@dataclass(frozen=True)
class RayMeasurement:
    """The rays measured from a response and the diagnostics of the measurement.

    Attributes
    ----------
    rays : list of Ray
    note : str or None
        Why no (or no more) rays could be measured.
    unassigned : float or None
        Share of the load not in a reported ray (set when the measurement ran).
    cuts_used : int or None
        Cuts read for the measurement.
    weights : str or None
        3D: ``"normal"`` (shares of the force along ``down``) or ``"load"`` (along the
        load, for a load parallel to the layers).
    """

    rays: list[Ray]
    note: str | None = None
    unassigned: float | None = None
    cuts_used: int | None = None
    weights: str | None = None

    def __repr__(self) -> str:
        shares = ", ".join(f"{r.share:.3g}" for r in self.rays)
        extra = f", unassigned {self.unassigned:.2g}" if self.unassigned is not None else ""
        cuts = f", {self.cuts_used} cuts" if self.cuts_used is not None else ""
        note = f": {self.note}" if self.note else ""
        return f"<RayMeasurement {len(self.rays)} ray(s) [shares {shares}]{extra}{cuts}{note}>"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``ray_details`` of ``respond --json``)."""
        out: dict[str, Any] = {"rays": [r.to_dict() for r in self.rays]}
        early_note = self.unassigned is None
        if early_note and self.note is not None:
            out["note"] = self.note
        if self.unassigned is not None:
            out["unassigned"] = self.unassigned
        if self.cuts_used is not None:
            out["cuts_used"] = self.cuts_used
        if self.weights is not None:
            out["weights"] = self.weights
        if not early_note and self.note is not None:
            out["note"] = self.note
        return out


# ---------------------------------------------------------------- helpers
def dot_last(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``a @ v`` over the last axis without BLAS (its threaded matrix-vector products
    stall on a busy machine for the tall arrays met here).

    Parameters
    ----------
    a : ndarray, shape (..., k)
    v : ndarray, shape (k,)

    Returns
    -------
    ndarray, shape (...)
    """
    out = a[..., 0] * v[0]
    for k in range(1, len(v)):
        out = out + a[..., k] * v[k]
    return out


def wrap_lateral(u: np.ndarray, period: float | None) -> np.ndarray:
    """Lateral offsets wrapped into ``[-period/2, period/2)`` (unchanged for ``None``)."""
    if period is None:
        return u
    return (u + 0.5 * period) % period - 0.5 * period


def _cluster_stats(m: np.ndarray, w: np.ndarray, fv: np.ndarray, deep: np.ndarray) -> dict:
    """Share per cut, mean share and mean transmitted force direction (over the deep
    cuts) of the contacts selected by the mask ``m`` (cuts x contacts)."""
    shares = (w * m).sum(axis=1)
    fsum = (fv * m[..., None]).sum(axis=1)[deep].mean(axis=0)
    nf = float(np.linalg.norm(fsum))
    return {
        "mask": m,
        "shares": shares,
        "share": float(np.mean(shares[deep])),
        "fdir": fsum / nf if nf > 0 else fsum,
        "nf": nf,
    }


def _usable_cuts(usable: np.ndarray, max_cuts: int) -> np.ndarray | None:
    """Indices of the usable cuts (at most ``max_cuts``, evenly spread), or None when
    fewer than three are usable."""
    idx = np.flatnonzero(usable)
    if len(idx) < 3:
        return None
    if len(idx) > max_cuts:
        idx = idx[np.unique(np.linspace(0, len(idx) - 1, max_cuts).round().astype(int))]
    return idx


def _too_few_cuts(usable: np.ndarray) -> RayMeasurement:
    return RayMeasurement(
        [],
        note="fewer than three cuts below the load before the "
        "response reaches the sides: widen the slab to measure rays",
        cuts_used=int(np.count_nonzero(usable)),
    )


def _stop_at_sides(usable: np.ndarray, far: np.ndarray, tot: np.ndarray) -> None:
    """Mark every cut from the first one reaching the sides (``far > 1 %``) unusable."""
    bad = np.flatnonzero((far > 0.01) & (tot > 0))
    if len(bad):
        usable[bad[0] :] = False


def _parallel(ci: dict, cj: dict, merge_deg: float, normalise: bool) -> bool:
    """Whether two clusters transmit parallel forces (within ``merge_deg``)."""
    if ci["nf"] == 0 or cj["nf"] == 0:
        return True
    f1, f2 = ci["fdir"], cj["fdir"]
    if normalise:
        cosang = abs(float(f1 @ f2)) / (np.linalg.norm(f1) * np.linalg.norm(f2))
    else:
        cosang = abs(float(f1 @ f2))
    return bool(np.degrees(np.arccos(min(1.0, cosang))) < merge_deg)


def _line_fit(
    c: dict, w: np.ndarray, u: np.ndarray, D: np.ndarray, deep: np.ndarray, signed_okc: bool
) -> tuple[np.ndarray, float, int] | None:
    """Weighted straight-line fit of a cluster's signed first moment against depth.

    Parameters
    ----------
    c : dict
        Cluster (see :func:`_cluster_stats`).
    w : ndarray (nc, n)
        Signed weights of the contacts.
    u : ndarray (nc, n) or (nc, n, 2)
        Lateral offsets from the load.
    D : ndarray (nc, n)
        Depths below the load.
    deep : ndarray of bool (nc,)
        Cuts beyond the near field.
    signed_okc : bool
        2D rule for a cluster of zero share (any non-zero moment counts).

    Returns
    -------
    (coef, rms, cuts) or None
        ``coef`` (2,) or (2, 2): offset and slope of the lateral position against depth.
    """
    m, shares, share = c["mask"], c["shares"], c["share"]
    # first moments with the signed transmitted force: for a linear response these
    # follow the characteristic exactly even where a ray spreads into an oscillating
    # fan (absolute weights would be biased by its tails)
    am = w * m
    asum = am.sum(axis=1)
    if signed_okc and share == 0:
        okc = asum != 0
    else:
        okc = np.abs(asum) > 0.1 * abs(share)
    den = np.where(okc, asum, 1.0)
    if u.ndim == 3:
        cents = (am[..., None] * u).sum(axis=1) / den[:, None]
    else:
        cents = (am * u).sum(axis=1) / den
    Ds = (am * D).sum(axis=1) / den
    ok = deep & okc & (np.abs(shares) > 0.1 * abs(share))
    if ok.sum() < 2:
        return None
    wt = np.abs(shares[ok])
    Afit = np.vstack([np.ones(ok.sum()), Ds[ok]]).T
    if u.ndim == 3:
        coef, *_ = np.linalg.lstsq(Afit * wt[:, None], cents[ok] * wt[:, None], rcond=None)
        res = Afit @ coef - cents[ok]
        rms = float(np.sqrt(np.average((res**2).sum(axis=1), weights=wt)))
    else:
        coef, *_ = np.linalg.lstsq(Afit * wt[:, None], cents[ok] * wt, rcond=None)
        rms = float(np.sqrt(np.average((Afit @ coef - cents[ok]) ** 2, weights=wt)))
    return coef, rms, int(ok.sum())


# ---------------------------------------------------------------- 2D measurement
def _side_fraction_2d(
    slab: Slab, points: np.ndarray, u: np.ndarray, a: np.ndarray, tot: np.ndarray, period
) -> np.ndarray | None:
    """Per cut, the fraction of the transmitted load near the sides (None: no sides)."""
    safe = np.where(tot > 0, tot, 1.0)
    if period is not None:
        return (a * (np.abs(u) > 0.4 * period)).sum(axis=1) / safe
    if slab.sides != "periodic":
        half = 0.5 * slab.width[0] * float(np.linalg.norm(slab.layer_vectors[0]))
        lat = dot_last(points, slab.lateral_axes[0])
        mid = float(np.mean(lat)) if points.size else 0.0
        return (a * (np.abs(lat - mid) > 0.8 * half)).sum(axis=1) / safe
    return None


def _angular_peaks(ang: np.ndarray, wts: np.ndarray, bin_deg: float):
    """Smoothed angular distribution of the transmitted load and its merged peaks.

    Returns
    -------
    sm : ndarray (nb,)
        Smoothed histogram over ``[-90, 90]`` degrees.
    edges : ndarray (nb + 1,)
    peaks : list of int
        Bins of the peaks with a real valley between neighbours.
    """
    nb = int(round(180.0 / bin_deg))
    edges = np.linspace(-90.0, 90.0, nb + 1)
    bins = np.clip(((ang + 90.0) / bin_deg).astype(np.int64), 0, nb - 1)
    hist = np.bincount(bins.ravel(), weights=wts.ravel(), minlength=nb)
    k = max(1, int(round(1.0 / bin_deg)))
    ker = np.exp(-0.5 * (np.arange(-3 * k, 3 * k + 1) / k) ** 2)
    sm = np.convolve(hist, ker / ker.sum(), mode="same")
    thr = 0.05 * sm.max()
    left = np.concatenate([[-np.inf], sm[:-1]])
    right = np.concatenate([sm[1:], [-np.inf]])
    peaks = np.flatnonzero((sm >= thr) & (sm >= left) & (sm > right))
    merged: list[int] = []
    for i in peaks:  # merge peaks without a real valley between them
        if merged:
            j = merged[-1]
            if sm[j : i + 1].min() > 0.6 * min(sm[i], sm[j]):
                if sm[i] > sm[j]:
                    merged[-1] = int(i)
                continue
        merged.append(int(i))
    return sm, edges, merged


def _merge_parallel_spans(
    spans: list[list[float]], cluster: Callable[..., dict], merge_deg: float
) -> list[dict]:
    """Clusters of neighbouring angular spans, merged while their forces are parallel.

    A characteristic carries the uniaxial stress ``t t``: the force it transmits is
    along ``t``. Neighbouring clusters whose transmitted forces are parallel (within
    ``merge_deg``) are pieces of one ray spread by the lattice dispersion.
    """
    clusters = [cluster(*sp) for sp in spans]
    changed = True
    while changed and len(clusters) > 1:
        changed = False
        for i in range(len(clusters) - 1):
            if _parallel(clusters[i], clusters[i + 1], merge_deg, normalise=True):
                spans[i] = [spans[i][0], spans[i + 1][1]]
                del spans[i + 1]
                clusters[i] = cluster(*spans[i])
                del clusters[i + 1]
                changed = True
                break
    return clusters


def measure_rays(
    slab: Slab,
    points: np.ndarray,
    forces: np.ndarray,
    load_pos: np.ndarray,
    force: np.ndarray,
    period: float | None,
    min_share: float = 0.01,
    bin_deg: float = 0.25,
    max_cuts: int = 256,
    merge_deg: float = 2.0,
) -> RayMeasurement:
    """Rays of a 2D point-load response from the transmitted forces alone.

    Parameters
    ----------
    slab : Slab
    points, forces : ndarray (n_cuts, n, 2)
        Crossing contact points and transmitted forces of the cuts below the load, from
        the top down (pad with zero forces where cuts have fewer contacts).
    load_pos, force : ndarray (2,)
        Load point and force.
    period : float or None
        Lateral period (periodic sides).
    min_share : float
        Clusters carrying less than this (absolute) share are not reported as rays.
    bin_deg : float
        Angular bin of the distribution of the transmitted load.
    max_cuts : int
        At most this many cuts (evenly spread over the usable ones) are used.
    merge_deg : float
        Neighbouring clusters whose transmitted forces are parallel within this angle
        are one ray (a ray transmits force along itself).

    Returns
    -------
    RayMeasurement
        Rays with ``direction``, ``share``, ``angle_deg``, ``force_direction``,
        ``fit_rms`` and ``cuts``; ``unassigned`` (share not in a reported ray),
        ``cuts_used`` and, when no ray could be measured, ``note``.

    Notes
    -----
    Only the cuts above the first one whose response reaches the sides (more than 1 %
    of the transmitted load beyond 40 % of the period from the load, or wrapped
    around) are used. The first 30 % of the depth range used is the near field: it
    counts in the angular distribution but not in the line fits and shares.
    """
    up = slab.up
    e1 = slab.lateral_axes[0]
    fmag = float(np.linalg.norm(force))
    if fmag == 0 or len(points) == 0:
        return RayMeasurement([], note="no load or no cut below it")
    fhat = force / fmag
    D = float(load_pos @ up) - dot_last(points, up)  # (nc, n)
    u = wrap_lateral(dot_last(points, e1) - float(load_pos @ e1), period)
    w = dot_last(forces, fhat) / fmag
    a = np.abs(w)
    tot = a.sum(axis=1)
    Dm = (a * D).sum(axis=1) / np.where(tot > 0, tot, 1.0)
    usable = (tot > 0) & (Dm > 0)
    # stop at the first cut whose response reaches the sides of the slab
    far = _side_fraction_2d(slab, points, u, a, tot, period)
    if far is not None:
        _stop_at_sides(usable, far, tot)
    idx = _usable_cuts(usable, max_cuts)
    if idx is None:
        return _too_few_cuts(usable)
    D, u, w, a, tot, Dm = D[idx], u[idx], w[idx], a[idx], tot[idx], Dm[idx]
    fv = forces[idx] / fmag
    ang = np.degrees(np.arctan2(u, np.maximum(D, 1e-12)))
    wts = a / tot[:, None] * (Dm / float(Dm.max()))[:, None]
    sm, edges, merged = _angular_peaks(ang, wts, bin_deg)
    if not merged:
        return RayMeasurement([], note="no ray found", cuts_used=len(idx))
    bounds = [-np.inf]
    for p, q in zip(merged[:-1], merged[1:], strict=True):
        bounds.append(float(edges[p + int(np.argmin(sm[p : q + 1]))]))
    bounds.append(np.inf)
    deep = Dm >= Dm.min() + 0.3 * (Dm.max() - Dm.min())

    def cluster(lo: float, hi: float) -> dict[str, Any]:
        return _cluster_stats((ang >= lo) & (ang < hi), w, fv, deep)

    spans = [[bounds[i], bounds[i + 1]] for i in range(len(merged))]
    rays = []
    for c in _merge_parallel_spans(spans, cluster, merge_deg):
        if abs(c["share"]) < min_share:
            continue
        fit = _line_fit(c, w, u, D, deep, signed_okc=True)
        if fit is None:
            continue
        coef, rms, n_cuts = fit
        dvec = float(coef[1]) * e1 - up
        dvec = dvec / np.linalg.norm(dvec)
        rays.append(
            Ray(
                direction=tuple(float(v) for v in dvec),
                share=c["share"],
                angle_deg=float(np.degrees(np.arctan2(dvec[1], dvec[0]))),
                force_direction=tuple(float(v) for v in np.asarray(c["fdir"])),
                fit_rms=rms,
                cuts=n_cuts,
            )
        )
    total = sum(r.share for r in rays)
    return RayMeasurement(rays, unassigned=float(1.0 - total), cuts_used=int(len(idx)))


# ---------------------------------------------------------------- 3D measurement
def _direction_map_peaks(mp: np.ndarray, wts: np.ndarray, bin_deg: float, smooth_deg: float):
    """Peaks of the smoothed direction map, merged where no valley separates them.

    Parameters
    ----------
    mp : ndarray (nc, n, 2)
        Map coordinates ``theta (cos phi, sin phi)`` of the contacts, degrees.
    wts : ndarray (nc, n)
        Weights of the contacts.

    Returns
    -------
    ndarray (k, 2)
        Map coordinates of the kept peaks (bin centres), degrees; empty when none.
    """
    from scipy.ndimage import gaussian_filter, map_coordinates, maximum_filter

    nb = int(round(180.0 / bin_deg))
    bins = np.clip(((mp + 90.0) / bin_deg).astype(np.int64), 0, nb - 1)
    flat = (bins[..., 0] * nb + bins[..., 1]).ravel()
    hist = np.bincount(flat, weights=wts.ravel(), minlength=nb * nb).reshape(nb, nb)
    sm = gaussian_filter(hist, smooth_deg / bin_deg, mode="constant")
    k = max(1, int(round(smooth_deg / bin_deg)))
    thr = 0.05 * sm.max()
    pk = np.argwhere((sm == maximum_filter(sm, size=2 * k + 1)) & (sm >= thr) & (sm > 0))
    pk = pk[np.argsort(-sm[pk[:, 0], pk[:, 1]], kind="stable")]
    kept: list[np.ndarray] = []
    for p in pk:  # merge peaks without a real valley between them
        h = sm[p[0], p[1]]
        merged = False
        for q in kept:
            n_s = int(np.ceil(np.abs(p - q).max())) + 2
            line = np.linspace(p, q, n_s).T
            prof = map_coordinates(sm, line, order=1)
            if prof.min() > 0.6 * min(h, sm[q[0], q[1]]):
                merged = True
                break
        if not merged:
            kept.append(p)
    return (np.array(kept, dtype=float).reshape(-1, 2) + 0.5) * bin_deg - 90.0


def _merge_parallel_masks(
    clusters: list[dict], cluster: Callable[[np.ndarray], dict], merge_deg: float
) -> list[dict]:
    """Clusters merged (any pair) while their transmitted forces are parallel."""
    changed = True
    while changed and len(clusters) > 1:
        changed = False
        for i in range(len(clusters)):
            for j in range(i + 1, len(clusters)):
                ci, cj = clusters[i], clusters[j]
                if _parallel(ci, cj, merge_deg, normalise=False):
                    clusters[i] = cluster(ci["mask"] | cj["mask"])
                    del clusters[j]
                    changed = True
                    break
            if changed:
                break
    return clusters


def _ray_3d(c: dict, coef: np.ndarray, rms: float, n_cuts: int, ax: np.ndarray, down) -> Ray:
    """The measured 3D ray of a cluster from its line fit."""
    slope = coef[1]
    dvec = slope @ ax + down
    dvec = dvec / np.linalg.norm(dvec)
    return Ray(
        direction=tuple(float(v) + 0.0 for v in dvec),
        share=c["share"],
        polar_deg=float(np.degrees(np.arccos(np.clip(dvec @ down, -1.0, 1.0)))),
        azimuth_deg=float(np.degrees(np.arctan2(slope[1], slope[0]))),
        force_direction=tuple(float(v) for v in np.asarray(c["fdir"])),
        fit_rms=rms,
        offset=float(np.linalg.norm(coef[0])),
        cuts=n_cuts,
    )


def measure_rays_3d(
    slab: Slab,
    points: np.ndarray,
    forces: np.ndarray,
    load_pos: np.ndarray,
    force: np.ndarray,
    min_share: float = 0.01,
    bin_deg: float = 0.5,
    smooth_deg: float = 1.0,
    max_cuts: int = MAX_CUTS_3D,
    merge_deg: float = 2.0,
    edge: float = 0.4,
) -> RayMeasurement:
    """Rays of a 3D point-load response from the transmitted forces alone.

    At every horizontal cut below the load the transmitted forces form a field over the
    lateral plane (periodic along both layer vectors). Each crossing contact is placed
    by the direction of the line from the load point to it: polar angle ``theta`` from
    ``down`` and azimuth ``phi`` in the layer plane, mapped to
    ``theta (cos phi, sin phi)`` (degrees). The transmitted-force magnitudes, deeper
    cuts weighing more, make a histogram over that map; lightly smoothed, its peaks
    (merged where no valley separates them) are the spots of force, and every contact
    belongs to the nearest spot. Clusters whose transmitted forces are parallel (a ray
    carries the uniaxial stress ``t t``: its force is along ``t``) are one ray.

    Each ray's direction is a straight-line fit, against depth, of its cluster's signed
    first moment of the transmitted normal force (signed weights: for a linear response
    the first moment follows the characteristic exactly even where a ray spreads into
    an oscillating fan); its share is the mean over the deep cuts of its transmitted
    normal force over that of the load.

    Parameters
    ----------
    slab : Slab
        A 3D slab (periodic sides).
    points, forces : ndarray (n_cuts, n, 3)
        Crossing contact points and transmitted forces of the cuts below the load, from
        the top down (pad with zero forces where cuts have fewer contacts).
    load_pos, force : ndarray (3,)
        Load point and force.
    min_share : float
        Clusters carrying less than this (absolute) share are not reported as rays.
    bin_deg : float
        Bin of the direction map, degrees.
    smooth_deg : float
        Standard deviation of the Gaussian smoothing of the map, degrees.
    max_cuts : int
        At most this many cuts (evenly spread over the usable ones) are used.
    merge_deg : float
        Clusters whose transmitted forces are parallel within this angle are one ray.
    edge : float
        A cut reaches the sides when more than 1 % of its transmitted force lies
        beyond ``edge`` times the width from the load along a layer vector.

    Returns
    -------
    RayMeasurement
        Rays with ``direction``, ``share``, ``polar_deg``, ``azimuth_deg`` (in
        :attr:`Slab.lateral_axes`), ``force_direction``, ``fit_rms``, ``offset`` (the
        lateral distance of the fitted line from the load point at the load's depth) and
        ``cuts``; ``unassigned``, ``cuts_used``, ``weights`` (``"normal"``: shares of
        the force along ``down``; ``"load"``: along the load, for a load parallel to the
        layers) and, when no ray could be measured, ``note``.

    Notes
    -----
    Only the cuts above the first one whose response reaches the sides are used; the
    first 30 % of the depth range used is the near field: it counts in the direction
    map but not in the line fits and shares.
    """
    up = slab.up
    down = -up
    ax = slab.lateral_axes
    Lv = slab.layer_vectors
    W = np.asarray(slab.width, dtype=float)
    fmag = float(np.linalg.norm(force))
    if fmag == 0 or len(points) == 0 or points.shape[1] == 0:
        return RayMeasurement([], note="no load or no cut below it")
    Fd = float(force @ down)
    if Fd > 1e-9 * fmag:
        wdir, wscale, kind = down, Fd, "normal"
    else:
        wdir, wscale, kind = force / fmag, fmag, "load"
    D = float(load_pos @ up) - dot_last(points, up)  # (nc, n)
    rel = points - load_pos
    rel = rel - dot_last(rel, up)[..., None] * up
    frac = rel @ np.linalg.pinv(Lv)  # lateral offset in layer-vector units (nc, n, 2)
    frac = (frac + 0.5 * W) % W - 0.5 * W
    lat = frac @ Lv
    u = np.stack([dot_last(lat, ax[0]), dot_last(lat, ax[1])], axis=-1)  # (nc, n, 2)
    w = dot_last(forces, wdir) / wscale
    a = np.linalg.norm(forces, axis=-1) / fmag
    tot = a.sum(axis=1)
    safe = np.where(tot > 0, tot, 1.0)
    Dm = (a * D).sum(axis=1) / safe
    usable = (tot > 0) & (Dm > 0)
    _stop_at_sides(usable, (a * np.any(np.abs(frac) > edge * W, axis=-1)).sum(axis=1) / safe, tot)
    idx = _usable_cuts(usable, max_cuts)
    if idx is None:
        return _too_few_cuts(usable)
    D, u, w, a, tot, Dm = D[idx], u[idx], w[idx], a[idx], tot[idx], Dm[idx]
    fv = forces[idx] / fmag
    # direction map: theta (cos phi, sin phi), degrees
    r = np.linalg.norm(u, axis=-1)
    theta = np.degrees(np.arctan2(r, np.maximum(D, 1e-12)))
    scale = np.where(r > 0, theta / np.where(r > 0, r, 1.0), 0.0)
    mp = u * scale[..., None]
    centres = _direction_map_peaks(
        mp, a / tot[:, None] * (Dm / Dm.max())[:, None], bin_deg, smooth_deg
    )
    if not len(centres):
        return RayMeasurement([], note="no ray found", cuts_used=int(len(idx)))
    label = np.argmin(((mp[..., None, :] - centres) ** 2).sum(axis=-1), axis=-1)  # (nc, n)
    deep = Dm >= Dm.min() + 0.3 * (Dm.max() - Dm.min())

    def cluster(m: np.ndarray) -> dict[str, Any]:
        return _cluster_stats(m, w, fv, deep)

    clusters = [cluster(label == i) for i in range(len(centres))]
    rays = []
    for c in _merge_parallel_masks(clusters, cluster, merge_deg):
        if abs(c["share"]) < min_share:
            continue
        fit = _line_fit(c, w, u, D, deep, signed_okc=False)
        if fit is not None:
            rays.append(_ray_3d(c, *fit, ax, down))
    total = sum(r.share for r in rays)
    return RayMeasurement(
        rays,
        note=None if rays else "no cluster of the transmitted force carries a share of the load",
        unassigned=float(1.0 - total),
        cuts_used=int(len(idx)),
        weights=kind,
    )


# ---------------------------------------------------------------- predicted rays
def predicted_rays_for(slab: Slab, load: Load) -> list[Ray]:
    """Predicted rays for a slab and load.

    2D: from :func:`granstress.transmission.continuum.predicted_rays`; 3D: from
    :func:`granstress.transmission.continuum.predicted_rays_3d` (three rays where the
    supported stresses are spanned by uniaxial stresses along three contact directions).
    Empty for loads other than a single point force and where the continuum gives no
    rays (elliptic law, no square law, 3D characteristic cones); see
    :func:`predicted_rays_with_note` for the reason.
    """
    return predicted_rays_with_note(slab, load)[0]


def predicted_rays_with_note(slab: Slab, load: Load) -> tuple[list[Ray], str | None]:
    """Predicted rays (see :func:`predicted_rays_for`) and, in 3D, why there are none.

    Returns
    -------
    rays : list of Ray
    note : str or None
        3D only: the reason when ``rays`` is empty.
    """
    p = load.single_point
    if p is None:
        return [], "rays are predicted for a single point load only"
    fdir = np.asarray(p.force, dtype=float)
    nf = np.linalg.norm(fdir)
    fdir = fdir / nf if nf > 0 else -slab.up
    try:
        an = analyze(slab.array)
        if slab.dimension == 2:
            out = predicted_rays(an, slab.layer_vectors[0], fdir, grain=int(p.grain))
        else:
            out = predicted_rays_3d(an, slab.layer_vectors, fdir)
    except (GranstressError, ValueError) as exc:
        return [], (str(exc) if slab.dimension == 3 else None)
    rays = [Ray.from_mapping(r) for r in out]
    note = None
    if not rays and slab.dimension == 3:
        note = "no ray carries force"
    return rays, note
