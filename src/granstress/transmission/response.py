"""The response of a slab: contact and grain forces, stress fields, transmitted
profiles, rays, JSON output and the force-network figure.

Sign conventions
----------------
* A contact's force ``f`` is the force its first grain exerts on its second one.
* The *transmitted* force of a contact crossing a horizontal cut is the force that
  the grain above the cut exerts on the grain below it; the transmitted forces across
  any cut add up to the total load applied above the cut (force balance).
* Stress is tensile-positive: ``sigma = -(1/A) sum l (x) f`` (Love-Weber), with ``l``
  the branch vector from the first grain to the second.

Rays
----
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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from granstress.transmission.slab import Load, Slab

#: At most this many cuts of a 3D response are read for its rays.
MAX_CUTS_3D = 128


# ---------------------------------------------------------------- geometry
def instance_geometry(slab: Slab) -> dict[str, np.ndarray]:
    """Positions of the contact instances of layer 0 (subtract ``t * M`` for layer t).

    Returns
    -------
    dict
        ``point``, ``g_center``, ``h_center``, ``branch`` (n_inst, d); ``span``,
        ``owner_is_h`` (n_inst,); ``g_lat``, ``h_lat`` lateral cells (n_inst, d - 1) and
        ``g_dep``, ``h_dep`` depth offsets of both ends from the owner layer.
    """
    key = "instance_geometry"
    if key in slab._cache:
        return slab._cache[key]
    c = slab.cell
    lay = slab.layout
    geo = slab.contact_geometry
    con = lay.contact
    g_lat = lay.owner + geo["g_lat"][con]
    h_lat = lay.owner + geo["h_lat"][con]
    g_dep = geo["g_dep"][con]
    h_dep = geo["h_dep"][con]
    og = slab.cell_origin(g_lat, g_dep)
    g = c.between[con, 0]
    h = c.between[con, 1]
    out = {
        "point": og + c.points[con],
        "g_center": og + c.centers[g],
        "h_center": og + c.centers[h] + c.translations[con],
        "branch": c.branch_vectors[con],
        "span": geo["span"][con],
        "owner_is_h": geo["owner_is_h"][con],
        "g_lat": g_lat,
        "h_lat": h_lat,
        "g_dep": g_dep,
        "h_dep": h_dep,
        "g": g,
        "h": h,
    }
    slab._cache[key] = out
    return out


def lateral_coordinates(slab: Slab, pos: np.ndarray) -> np.ndarray:
    """In-layer coordinates of Cartesian positions, (..., d - 1)."""
    return pos @ slab.lateral_axes.T


def _dotv(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``a @ v`` over the last axis without BLAS (its threaded matrix-vector products
    stall on a busy machine for the tall arrays met here)."""
    out = a[..., 0] * v[0]
    for k in range(1, len(v)):
        out = out + a[..., k] * v[k]
    return out


def _wrap(u: np.ndarray, period: float | None) -> np.ndarray:
    if period is None:
        return u
    return (u + 0.5 * period) % period - 0.5 * period


# ---------------------------------------------------------------- base
class _ResponseBase:
    """Shared machinery of full and streamed responses."""

    slab: Slab
    load: Load

    # subclasses provide x of a layer (full column numbering)
    def layer_unknowns(self, t: int) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def period(self) -> float | None:
        """Lateral period (2D, periodic sides) in length units, else None."""
        s = self.slab
        if s.sides != "periodic":
            return None
        return float(s.width[0] * np.linalg.norm(s.layer_vectors[0]))

    def layer_contact_forces(self, t: int) -> np.ndarray:
        """Force vectors of the contacts owned by layer t, (n_inst, d)."""
        s = self.slab
        x = self.layer_unknowns(t)
        dirs = s.column_directions(t)
        fc = x[:, None] * dirs
        return np.add.reduceat(fc, s.layout.first_col[:-1], axis=0) if len(fc) else fc

    def cut(self, t: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Contacts crossing the cut below layer t (from the top).

        Returns
        -------
        points : ndarray (n, d)
            Contact points.
        forces : ndarray (n, d)
            Transmitted forces (upper grain on lower grain).
        heights : ndarray (n,)
            Heights of the contact points along ``up``.
        """
        s = self.slab
        geo = instance_geometry(s)
        pts, frc = [], []
        for k in range(s.max_span):
            tt = t - k
            if tt < 0:
                continue
            m = geo["span"] > k
            if not m.any():
                continue
            f = self.layer_contact_forces(tt)[m]
            sign = np.where(geo["owner_is_h"][m], -1.0, 1.0)
            frc.append(sign[:, None] * f)
            pts.append(geo["point"][m] - tt * s.stack_vector)
        if not pts:
            d = s.dimension
            return np.zeros((0, d)), np.zeros((0, d)), np.zeros(0)
        P = np.concatenate(pts)
        return P, np.concatenate(frc), _dotv(P, s.up)

    def load_point(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(position, force) of the load when it is a single point force."""
        p = self.load.single_point
        if p is None:
            return None
        s = self.slab
        flat = int(np.ravel_multi_index(p.cell, s.width))
        cell = np.array(np.unravel_index(flat, s.width))
        pos = s.cell_origin(cell, p.layer) + s.cell.centers[p.grain]
        return pos, np.asarray(p.force, dtype=float)

    def transmitted_profile(
        self, depths: np.ndarray | None = None, bins: str = "cell"
    ) -> dict[str, Any]:
        """Transmitted force across the cuts below some layers, binned laterally.

        Parameters
        ----------
        depths : array_like of int, optional
            Layers (from the top); default every available one.
        bins : {"cell", "contact"}
            ``cell``: sum per lateral cell-width bin (2D: width |L|; 3D: cells of the
            layer lattice); ``contact``: one entry per crossing contact.

        Returns
        -------
        dict
            ``layers``, ``heights`` (mean height of each cut), and either ``forces``
            (n_cuts, n_bins, d) with ``centers`` (n_bins, d - 1) or per-cut lists
            ``points`` / ``forces``.
        """
        s = self.slab
        layers = self.available_cuts() if depths is None else np.asarray(depths, dtype=int)
        out: dict[str, Any] = {"layers": layers.tolist()}
        heights = []
        if bins == "contact":
            P, Fv = [], []
            for t in layers:
                p, f, h = self.cut(int(t))
                P.append(p)
                Fv.append(f)
                heights.append(float(h.mean()) if h.size else np.nan)
            out.update(points=P, forces=Fv, heights=np.array(heights))
            return out
        Lv = s.layer_vectors
        nb = s.n_cells_layer
        prof = np.zeros((len(layers), nb, s.dimension))
        for i, t in enumerate(layers):
            p, f, h = self.cut(int(t))
            heights.append(float(h.mean()) if h.size else np.nan)
            frac = np.linalg.lstsq(Lv.T, (p - np.outer(p @ s.up, s.up)).T, rcond=None)[0].T
            b = np.floor(frac + 1e-9).astype(np.int64)
            if s.sides == "periodic":
                b = np.mod(b, s.width)
            else:
                b = np.clip(b, 0, np.array(s.width) - 1)
            flat = np.ravel_multi_index(tuple(b.T), s.width)
            np.add.at(prof[i], flat, f)
        grid = np.stack(
            np.meshgrid(*[np.arange(w) + 0.5 for w in s.width], indexing="ij"), -1
        ).reshape(-1, s.n_lat)
        out.update(
            forces=prof, heights=np.array(heights), centers=lateral_coordinates(s, grid @ Lv)
        )
        return out

    def available_cuts(self) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # ------------------------------------------------------------ rays
    @cached_property
    def rays(self) -> list[dict]:
        """Rays measured from the transmitted forces (single point load); see
        :func:`measure_rays` (2D) and :func:`measure_rays_3d` (3D). Empty when not
        defined."""
        return self.ray_measurement["rays"]

    @cached_property
    def ray_measurement(self) -> dict[str, Any]:
        """Rays with the details of their measurement (fits, cuts used, notes)."""
        s = self.slab
        lp = self.load_point()
        if lp is None:
            return {"rays": [], "note": "rays are measured for a single point load only"}
        pos, F = lp
        layers = self.available_cuts()
        layers = layers[layers >= self.load.single_point.layer]
        # plenty for line fits; bounds time and memory (3D cuts hold many more contacts)
        cap = 256 if s.dimension == 2 else MAX_CUTS_3D
        if len(layers) > cap:
            layers = layers[np.unique(np.linspace(0, len(layers) - 1, cap).round().astype(int))]
        P, Fv = self.cut_arrays(layers)
        if s.dimension == 3:
            return measure_rays_3d(s, P, Fv, pos, F)
        return measure_rays(s, P, Fv, pos, F, self.period)

    def cut_arrays(self, layers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Crossing points and transmitted forces of several cuts, padded to a common
        length with zero forces: (n_cuts, n, d) each."""
        cuts = [self.cut(int(t))[:2] for t in layers]
        n = max((len(c[0]) for c in cuts), default=0)
        d = self.slab.dimension
        P = np.zeros((len(cuts), n, d))
        Fv = np.zeros((len(cuts), n, d))
        for i, (p, f) in enumerate(cuts):
            P[i, : len(p)] = p
            P[i, len(p) :] = p[0] if len(p) else 0.0
            Fv[i, : len(f)] = f
        return P, Fv

    @cached_property
    def _predicted(self) -> tuple[list[dict], str | None]:
        return predicted_rays_with_note(self.slab, self.load)

    @property
    def predicted_rays(self) -> list[dict]:
        """Rays predicted by the periodic analysis and the continuum solution."""
        return self._predicted[0]

    @property
    def predicted_rays_note(self) -> str | None:
        """Why no rays are predicted (``None`` when some are, or in 2D)."""
        return self._predicted[1]


def predicted_rays_for(slab: Slab, load: Load) -> list[dict]:
    """Predicted rays for a slab and load.

    2D: from :func:`granstress.continuum.predicted_rays`; 3D: from
    :func:`granstress.continuum.predicted_rays_3d` (three rays where the supported
    stresses are spanned by uniaxial stresses along three contact directions). Empty
    for loads other than a single point force and where the continuum gives no rays
    (elliptic law, no square law, 3D characteristic cones); see
    :func:`predicted_rays_with_note` for the reason."""
    return predicted_rays_with_note(slab, load)[0]


def predicted_rays_with_note(slab: Slab, load: Load) -> tuple[list[dict], str | None]:
    """Predicted rays (see :func:`predicted_rays_for`) and, in 3D, why there are none.

    Returns
    -------
    rays : list of dict
    note : str or None
        3D only: the reason when ``rays`` is empty.
    """
    from granstress.core.errors import GranstressError
    from granstress.periodic.analysis import analyze
    from granstress.transmission.continuum import predicted_rays, predicted_rays_3d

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
    rays = [_jsonable(dict(r)) for r in out]
    note = None
    if not rays and slab.dimension == 3:
        note = "no ray carries force"
    return rays, note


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


def _too_few_cuts(usable: np.ndarray) -> dict[str, Any]:
    return {
        "rays": [],
        "note": "fewer than three cuts below the load before the "
        "response reaches the sides: widen the slab to measure rays",
        "cuts_used": int(np.count_nonzero(usable)),
    }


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
) -> dict[str, Any]:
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
    dict
        ``rays`` (list of ``{"direction", "share", "angle_deg", "force_direction",
        "fit_rms", "cuts"}``), ``unassigned`` (share not in a reported ray),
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
        return {"rays": [], "note": "no load or no cut below it"}
    fhat = force / fmag
    y0 = float(load_pos @ up)
    s0 = float(load_pos @ e1)
    D = y0 - _dotv(points, up)  # (nc, n)
    u = _wrap(_dotv(points, e1) - s0, period)
    w = _dotv(forces, fhat) / fmag
    a = np.abs(w)
    tot = a.sum(axis=1)
    Dm = (a * D).sum(axis=1) / np.where(tot > 0, tot, 1.0)
    usable = (tot > 0) & (Dm > 0)
    # stop at the first cut whose response reaches the sides of the slab
    edge = 0.4 * period if period is not None else None
    if edge is not None:
        far = (a * (np.abs(u) > edge)).sum(axis=1) / np.where(tot > 0, tot, 1.0)
        bad = np.flatnonzero((far > 0.01) & (tot > 0))
        if len(bad):
            usable[bad[0] :] = False
    elif slab.sides != "periodic":
        half = 0.5 * slab.width[0] * float(np.linalg.norm(slab.layer_vectors[0]))
        lat = _dotv(points, e1)
        mid = float(np.mean(lat)) if points.size else 0.0
        far = (a * (np.abs(lat - mid) > 0.8 * half)).sum(axis=1) / np.where(tot > 0, tot, 1.0)
        bad = np.flatnonzero((far > 0.01) & (tot > 0))
        if len(bad):
            usable[bad[0] :] = False
    idx = _usable_cuts(usable, max_cuts)
    if idx is None:
        return _too_few_cuts(usable)
    D, u, w, a, tot, Dm = D[idx], u[idx], w[idx], a[idx], tot[idx], Dm[idx]
    fv = forces[idx] / fmag
    Dmax = float(Dm.max())
    nb = int(round(180.0 / bin_deg))
    edges = np.linspace(-90.0, 90.0, nb + 1)
    ang = np.degrees(np.arctan2(u, np.maximum(D, 1e-12)))
    bins = np.clip(((ang + 90.0) / bin_deg).astype(np.int64), 0, nb - 1)
    wts = a / tot[:, None] * (Dm / Dmax)[:, None]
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
    if not merged:
        return {"rays": [], "note": "no ray found", "cuts_used": len(idx)}
    bounds = [-np.inf]
    for p, q in zip(merged[:-1], merged[1:], strict=True):
        bounds.append(float(edges[p + int(np.argmin(sm[p : q + 1]))]))
    bounds.append(np.inf)
    deep = Dm >= Dm.min() + 0.3 * (Dm.max() - Dm.min())

    def cluster(lo: float, hi: float) -> dict[str, Any]:
        return _cluster_stats((ang >= lo) & (ang < hi), w, fv, deep)

    # A characteristic carries the uniaxial stress t t: the force it transmits is
    # along t. Neighbouring angular clusters whose transmitted forces are parallel
    # (within merge_deg) are pieces of one ray spread by the lattice dispersion, and
    # are merged before the line fits.
    clusters = [cluster(bounds[i], bounds[i + 1]) for i in range(len(merged))]
    spans = [[bounds[i], bounds[i + 1]] for i in range(len(merged))]
    changed = True
    while changed and len(clusters) > 1:
        changed = False
        for i in range(len(clusters) - 1):
            f1, f2 = clusters[i]["fdir"], clusters[i + 1]["fdir"]
            if clusters[i]["nf"] == 0 or clusters[i + 1]["nf"] == 0:
                par = True
            else:
                cosang = abs(float(f1 @ f2)) / (np.linalg.norm(f1) * np.linalg.norm(f2))
                par = np.degrees(np.arccos(min(1.0, cosang))) < merge_deg
            if par:
                spans[i] = [spans[i][0], spans[i + 1][1]]
                del spans[i + 1]
                clusters[i] = cluster(*spans[i])
                del clusters[i + 1]
                changed = True
                break
    rays = []
    for c in clusters:
        m, shares, share = c["mask"], c["shares"], c["share"]
        # first moments with the signed transmitted force: for a linear response
        # these follow the characteristic exactly even where a ray spreads into an
        # oscillating fan (absolute weights would be biased by its tails)
        am = w * m
        asum = am.sum(axis=1)
        okc = np.abs(asum) > 0.1 * abs(share) if share != 0 else asum != 0
        den = np.where(okc, asum, 1.0)
        cents = (am * u).sum(axis=1) / den
        Ds = (am * D).sum(axis=1) / den
        if abs(share) < min_share:
            continue
        ok = deep & okc & (np.abs(shares) > 0.1 * abs(share))
        if ok.sum() < 2:
            continue
        wt = np.abs(shares[ok])
        Afit = np.vstack([np.ones(ok.sum()), Ds[ok]]).T
        coef, *_ = np.linalg.lstsq(Afit * wt[:, None], cents[ok] * wt, rcond=None)
        slope = float(coef[1])
        rms = float(np.sqrt(np.average((Afit @ coef - cents[ok]) ** 2, weights=wt)))
        dvec = slope * e1 - up
        dvec = dvec / np.linalg.norm(dvec)
        rays.append(
            {
                "direction": dvec.tolist(),
                "share": share,
                "angle_deg": float(np.degrees(np.arctan2(dvec[1], dvec[0]))),
                "force_direction": np.asarray(c["fdir"]).tolist(),
                "fit_rms": rms,
                "cuts": int(ok.sum()),
            }
        )
    total = sum(r["share"] for r in rays)
    return {"rays": rays, "unassigned": float(1.0 - total), "cuts_used": int(len(idx))}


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
) -> dict[str, Any]:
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
    dict
        ``rays`` (list of ``{"direction", "share", "polar_deg", "azimuth_deg",
        "force_direction", "fit_rms", "offset", "cuts"}``; ``azimuth_deg`` is measured
        in :attr:`Slab.lateral_axes`, ``offset`` is the lateral distance of the fitted
        line from the load point at the load's depth), ``unassigned`` (share not in a
        reported ray), ``cuts_used``, ``weights`` (``"normal"``: shares of the force
        along ``down``; ``"load"``: along the load, for a load parallel to the layers)
        and, when no ray could be measured, ``note``.

    Notes
    -----
    Only the cuts above the first one whose response reaches the sides are used; the
    first 30 % of the depth range used is the near field: it counts in the direction
    map but not in the line fits and shares.
    """
    from scipy.ndimage import gaussian_filter, map_coordinates, maximum_filter

    up = slab.up
    down = -up
    ax = slab.lateral_axes
    Lv = slab.layer_vectors
    W = np.asarray(slab.width, dtype=float)
    fmag = float(np.linalg.norm(force))
    if fmag == 0 or len(points) == 0 or points.shape[1] == 0:
        return {"rays": [], "note": "no load or no cut below it"}
    Fd = float(force @ down)
    if Fd > 1e-9 * fmag:
        wdir, wscale, kind = down, Fd, "normal"
    else:
        wdir, wscale, kind = force / fmag, fmag, "load"
    y0 = float(load_pos @ up)
    D = y0 - _dotv(points, up)  # (nc, n)
    rel = points - load_pos
    rel = rel - _dotv(rel, up)[..., None] * up
    frac = rel @ np.linalg.pinv(Lv)  # lateral offset in layer-vector units (nc, n, 2)
    frac = (frac + 0.5 * W) % W - 0.5 * W
    lat = frac @ Lv
    u = np.stack([_dotv(lat, ax[0]), _dotv(lat, ax[1])], axis=-1)  # (nc, n, 2)
    w = _dotv(forces, wdir) / wscale
    a = np.linalg.norm(forces, axis=-1) / fmag
    tot = a.sum(axis=1)
    safe = np.where(tot > 0, tot, 1.0)
    Dm = (a * D).sum(axis=1) / safe
    usable = (tot > 0) & (Dm > 0)
    far = (a * np.any(np.abs(frac) > edge * W, axis=-1)).sum(axis=1) / safe
    bad = np.flatnonzero((far > 0.01) & (tot > 0))
    if len(bad):
        usable[bad[0] :] = False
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
    nb = int(round(180.0 / bin_deg))
    bins = np.clip(((mp + 90.0) / bin_deg).astype(np.int64), 0, nb - 1)
    wts = a / tot[:, None] * (Dm / Dm.max())[:, None]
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
    if not kept:
        return {"rays": [], "note": "no ray found", "cuts_used": int(len(idx))}
    centres = (np.array(kept, dtype=float) + 0.5) * bin_deg - 90.0  # (k, 2)
    d2 = ((mp[..., None, :] - centres) ** 2).sum(axis=-1)  # (nc, n, k)
    label = np.argmin(d2, axis=-1)
    deep = Dm >= Dm.min() + 0.3 * (Dm.max() - Dm.min())

    def cluster(m: np.ndarray) -> dict[str, Any]:
        return _cluster_stats(m, w, fv, deep)

    clusters = [cluster(label == i) for i in range(len(kept))]
    changed = True
    while changed and len(clusters) > 1:
        changed = False
        for i in range(len(clusters)):
            for j in range(i + 1, len(clusters)):
                ci, cj = clusters[i], clusters[j]
                if ci["nf"] == 0 or cj["nf"] == 0:
                    par = True
                else:
                    cosang = min(1.0, abs(float(ci["fdir"] @ cj["fdir"])))
                    par = np.degrees(np.arccos(cosang)) < merge_deg
                if par:
                    clusters[i] = cluster(ci["mask"] | cj["mask"])
                    del clusters[j]
                    changed = True
                    break
            if changed:
                break
    rays = []
    for c in clusters:
        m, shares, share = c["mask"], c["shares"], c["share"]
        if abs(share) < min_share:
            continue
        am = w * m
        asum = am.sum(axis=1)
        okc = np.abs(asum) > 0.1 * abs(share)
        den = np.where(okc, asum, 1.0)
        cents = (am[..., None] * u).sum(axis=1) / den[:, None]  # (nc, 2)
        Ds = (am * D).sum(axis=1) / den
        ok = deep & okc & (np.abs(shares) > 0.1 * abs(share))
        if ok.sum() < 2:
            continue
        wt = np.abs(shares[ok])
        Afit = np.vstack([np.ones(ok.sum()), Ds[ok]]).T
        coef, *_ = np.linalg.lstsq(Afit * wt[:, None], cents[ok] * wt[:, None], rcond=None)
        res = Afit @ coef - cents[ok]
        rms = float(np.sqrt(np.average((res**2).sum(axis=1), weights=wt)))
        slope = coef[1]
        dvec = slope @ ax + down
        dvec = dvec / np.linalg.norm(dvec)
        rays.append(
            {
                "direction": [float(v) + 0.0 for v in dvec],
                "share": share,
                "polar_deg": float(np.degrees(np.arccos(np.clip(dvec @ down, -1.0, 1.0)))),
                "azimuth_deg": float(np.degrees(np.arctan2(slope[1], slope[0]))),
                "force_direction": np.asarray(c["fdir"]).tolist(),
                "fit_rms": rms,
                "offset": float(np.linalg.norm(coef[0])),
                "cuts": int(ok.sum()),
            }
        )
    total = sum(r["share"] for r in rays)
    out: dict[str, Any] = {
        "rays": rays,
        "unassigned": float(1.0 - total),
        "cuts_used": int(len(idx)),
        "weights": kind,
    }
    if not rays:
        out["note"] = "no cluster of the transmitted force carries a share of the load"
    return out


# ---------------------------------------------------------------- full response
@dataclass(eq=False)
class SlabResponse(_ResponseBase):
    """The solved slab under one load.

    Attributes
    ----------
    slab : Slab
    load : Load
    x : ndarray (H, n_columns)
        Contact unknowns, layer-major, in the column order of :class:`~.slab.LayerLayout`.
    residual : float
        ``max |E x + F|`` over every equation of the slab.
    method : str
        Solver used.
    conditioning : dict
        Condition estimates of the layer block and of the layer transfer.
    timings : dict
        Seconds per stage.
    """

    slab: Slab
    load: Load
    x: np.ndarray
    residual: float
    method: str
    conditioning: dict
    timings: dict = field(default_factory=dict)

    def layer_unknowns(self, t: int) -> np.ndarray:
        """Contact unknowns of layer t."""
        return self.x[t]

    def available_cuts(self) -> np.ndarray:
        """Every layer (the cut below the last one carries the support reactions)."""
        return np.arange(self.slab.depth)

    @cached_property
    def contact_forces(self) -> np.ndarray:
        """Force vectors of every contact, (H, n_inst, d), f = first grain on second."""
        s = self.slab
        out = np.empty((s.depth, s.layout.n_instances, s.dimension))
        base = s.column_directions(0)
        for t in range(s.depth):
            dirs = s.column_directions(t)
            if dirs is base:
                continue
            out[t] = np.add.reduceat(self.x[t][:, None] * dirs, s.layout.first_col[:-1], 0)
        plain = [t for t in range(s.depth) if s.column_directions(t) is base]
        if plain:
            xt = self.x[plain]
            fc = xt[:, :, None] * base[None]
            out[plain] = np.add.reduceat(fc, s.layout.first_col[:-1], axis=1)
        return out

    def cut_arrays(self, layers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Crossing points and transmitted forces of several cuts, (n_cuts, n, d) each
        (vectorised over the cuts when every contact spans one layer)."""
        s = self.slab
        if s.max_span != 1 or s.floor == "smooth":
            return super().cut_arrays(layers)
        layers = np.asarray(layers, dtype=int)
        geo = instance_geometry(s)
        lay = s.layout
        m = geo["span"] > 0
        inst = np.flatnonzero(m)
        dp = np.diff(lay.first_col)[inst]
        cols = (
            np.concatenate([lay.first_col[i] + np.arange(k) for i, k in zip(inst, dp, strict=True)])
            if len(inst)
            else np.zeros(0, int)
        )
        starts = np.concatenate([[0], np.cumsum(dp)[:-1]])
        dirs = s.column_directions(0)[cols]
        xs = self.x[layers][:, cols]
        f = np.add.reduceat(xs[:, :, None] * dirs[None], starts, axis=1)
        sign = np.where(geo["owner_is_h"][m], -1.0, 1.0)
        Fv = sign[None, :, None] * f
        P = geo["point"][m][None] - layers[:, None, None] * s.stack_vector
        return P, Fv

    @cached_property
    def max_force(self) -> float:
        """Largest contact force magnitude (computed by chunks of layers)."""
        if "contact_forces" in self.__dict__:
            return float(np.max(np.linalg.norm(self.contact_forces, axis=-1)))
        s = self.slab
        lay = s.layout
        best = 0.0
        if not np.any(s.cell.friction) and s.floor == "rough":
            return float(np.max(np.abs(self.x))) if self.x.size else 0.0
        for a in range(0, s.depth, 256):
            for t in range(a, min(s.depth, a + 256)):
                dirs = s.column_directions(t)
                f = np.add.reduceat(self.x[t][:, None] * dirs, lay.first_col[:-1], axis=0)
                best = max(best, float(np.max(np.einsum("nd,nd->n", f, f))))
        return float(np.sqrt(best))

    def layer_totals(self) -> np.ndarray:
        """Total transmitted force across the cut below every layer, (H, d)."""
        return np.array([self.cut(t)[1].sum(axis=0) for t in range(self.slab.depth)])

    @property
    def reaction(self) -> np.ndarray:
        """Total force on the supports (the transmitted force below the bottom layer)."""
        return self.cut(self.slab.depth - 1)[1].sum(axis=0)

    def grain_force_sum(self) -> np.ndarray:
        """Sum of contact force magnitudes on every grain, (H, cells per layer, M)."""
        s = self.slab
        geo = instance_geometry(s)
        M = s.cell.n_grains
        out = np.zeros((s.depth, s.n_cells_layer, M))
        mag = np.linalg.norm(self.contact_forces, axis=-1)  # (H, n)
        W = np.array(s.width)
        t = np.arange(s.depth)[:, None]
        for end in ("g", "h"):
            lat = geo[f"{end}_lat"]
            dep = geo[f"{end}_dep"]
            if s.sides == "periodic":
                inside = np.ones(len(lat), dtype=bool)
                latw = np.mod(lat, W)
            else:
                inside = np.all((lat >= 0) & (lat < W), axis=1)
                latw = np.clip(lat, 0, W - 1)
            flat = np.ravel_multi_index(tuple(latw.T), s.width)
            tl = t + dep[None, :]
            ok = (tl < s.depth) & inside[None, :]
            idx = (tl * s.n_cells_layer + flat[None, :]) * M + geo[end][None, :]
            np.add.at(out.reshape(-1), idx[ok], mag[ok])
        return out

    # ------------------------------------------------------------ stresses
    def _lf(self) -> np.ndarray:
        """-(l (x) f) of every contact, (H, n_inst, d, d)."""
        geo = instance_geometry(self.slab)
        return -np.einsum("ni,tnj->tnij", geo["branch"], self.contact_forces)

    def stress_windows(self, size: tuple[int, int] | int = 4) -> dict[str, np.ndarray]:
        """Love-Weber stress over windows of ``(layers, cells)`` (2D) or
        ``(layers, cells_1, cells_2)`` (3D), contacts assigned to their owner cell.

        Returns
        -------
        dict
            ``sigma`` (n_layers_windows, *n_lateral_windows, d, d) and ``centers``
            (same leading shape, d) in Cartesian coordinates.
        """
        s = self.slab
        sz = np.atleast_1d(np.asarray(size, dtype=int))
        if sz.size == 1:
            sz = np.repeat(sz, s.dimension)
        wt, wl = int(sz[0]), tuple(int(v) for v in sz[1:])
        lay = s.layout
        lf = self._lf()
        d = s.dimension
        nwt = s.depth // wt
        nwl = tuple(w // a for w, a in zip(s.width, wl, strict=True))
        owner = np.mod(lay.owner, np.array(s.width)) if s.sides == "periodic" else lay.owner
        win_l = owner // np.array(wl)
        okl = np.all((win_l >= 0) & (win_l < np.array(nwl)), axis=1)
        flat_l = np.ravel_multi_index(tuple(np.clip(win_l, 0, np.array(nwl) - 1).T), nwl)
        sig = np.zeros((nwt, int(np.prod(nwl)), d, d))
        tw = np.arange(s.depth) // wt
        for t in range(nwt * wt):
            np.add.at(sig[tw[t]], flat_l[okl], lf[t][okl])
        area = wt * int(np.prod(wl)) * s.cell.volume
        sig /= area
        grid = np.stack(
            np.meshgrid(
                *[(np.arange(n) + 0.5) * a for n, a in zip(nwl, wl, strict=True)], indexing="ij"
            ),
            -1,
        ).reshape(-1, s.n_lat)
        tc = (np.arange(nwt) + 0.5) * wt - 0.5
        centers = (grid @ s.layer_vectors)[None, :, :] + (
            (s.depth - 1 - tc)[:, None, None] * s.stack_vector[None, None, :]
        )
        return {"sigma": sig.reshape(nwt, *nwl, d, d), "centers": centers.reshape(nwt, *nwl, d)}

    def stress_field(self, width: float) -> dict[str, np.ndarray]:
        """Gaussian coarse-grained stress of kernel width ``width`` (length units).

        The contacts' ``-l (x) f`` are binned per layer and per lateral cell (by the
        contact point) and smoothed with a Gaussian of standard deviation ``width``
        (wrapped around periodic sides, mirrored at the top, bottom and walls so that the
        integral of the field over the slab is the total Love-Weber moment).

        Returns
        -------
        dict
            ``sigma`` (H, *width, d, d) at the bin centres, ``centers`` (H, *width, d).
        """
        from scipy.ndimage import gaussian_filter

        s = self.slab
        geo = instance_geometry(s)
        lf = self._lf()
        Lv = s.layer_vectors
        p0 = geo["point"]
        lat0 = p0 - np.outer(p0 @ s.up, s.up)
        d = s.dimension
        grid = np.zeros((s.depth, s.n_cells_layer, d, d))
        W = np.array(s.width)
        for t in range(s.depth):
            lat = lat0 - t * (s.stack_vector - (s.stack_vector @ s.up) * s.up)
            frac = np.linalg.lstsq(Lv.T, lat.T, rcond=None)[0].T
            b = np.floor(frac).astype(np.int64)
            b = np.mod(b, W) if s.sides == "periodic" else np.clip(b, 0, W - 1)
            flat = np.ravel_multi_index(tuple(b.T), s.width)
            np.add.at(grid[t], flat, lf[t])
        grid = grid.reshape(s.depth, *s.width, d, d) / s.cell.volume
        sig_axes = [width / s.layer_spacing] + [width / np.linalg.norm(v) for v in Lv]
        # wrap around periodic sides, mirror at the top, bottom and walls (the kernel
        # mass stays in the slab, so the integral of the field is conserved)
        modes = ["reflect"] + (
            ["wrap"] * s.n_lat if s.sides == "periodic" else ["reflect"] * s.n_lat
        )
        out = np.empty_like(grid)
        for i in range(d):
            for j in range(d):
                out[..., i, j] = gaussian_filter(grid[..., i, j], sig_axes, mode=modes)
        cg = (
            np.stack(
                np.meshgrid(*[np.arange(w) + 0.5 for w in s.width], indexing="ij"), -1
            ).reshape(-1, s.n_lat)
            @ Lv
        )
        centers = (
            cg[None]
            + (s.depth - 1 - np.arange(s.depth) + 0.5)[:, None, None] * s.stack_vector[None, None]
        )
        return {"sigma": out, "centers": centers.reshape(s.depth, *s.width, d)}

    # ------------------------------------------------------------ output
    def to_dict(self, predicted: bool = True) -> dict[str, Any]:
        """JSON-ready summary (the contract fields of ``respond --json`` and more)."""
        s = self.slab
        fmax = s.load_max(self.load)
        tot = s.load_total(self.load)
        react = self.reaction
        meas = self.ray_measurement
        out: dict[str, Any] = {
            **s.describe(),
            "method": self.method,
            "residual": self.residual,
            "residual_relative": self.residual / max(fmax, 1e-300),
            "load": self.load.to_dict(),
            "total_load": tot.tolist(),
            "reaction": react.tolist(),
            "reaction_error": float(np.max(np.abs(react - tot))),
            "max_force": self.max_force,
            "rays": [{"direction": r["direction"], "share": r["share"]} for r in meas["rays"]],
            "ray_details": meas,
            "predicted_rays": self.predicted_rays if predicted else [],
            "conditioning": _jsonable(self.conditioning),
            "timings": dict(self.timings),
        }
        if s.dimension == 3 and predicted:
            out["predicted_rays_note"] = self.predicted_rays_note
        return out


@dataclass(eq=False)
class StreamResponse(_ResponseBase):
    """Result of a streaming solve: a few layers only.

    Attributes
    ----------
    slab, load
    layers : ndarray of int
        Layers whose contact unknowns are kept.
    x : ndarray (len(layers), n_columns)
    depths : ndarray of int
        Layers whose cut below was asked for.
    totals : ndarray (H, d)
        Total force crossing the cut below every layer (the load above it).
    residual : float
        ``max |E x + F|`` over the equations of the kept layers that can be checked.
    conditioning, timings : dict
    """

    slab: Slab
    load: Load
    layers: np.ndarray
    x: np.ndarray
    depths: np.ndarray
    totals: np.ndarray
    residual: float
    conditioning: dict
    timings: dict = field(default_factory=dict)

    @cached_property
    def _pos(self) -> dict[int, int]:
        return {int(t): i for i, t in enumerate(self.layers)}

    def layer_unknowns(self, t: int) -> np.ndarray:
        """Contact unknowns of a kept layer."""
        return self.x[self._pos[int(t)]]

    def available_cuts(self) -> np.ndarray:
        """The requested depths."""
        return np.asarray(self.depths)

    def to_dict(self, predicted: bool = True) -> dict[str, Any]:
        """JSON-ready summary."""
        meas = self.ray_measurement
        return {
            **self.slab.describe(),
            "method": "fft-stream",
            "residual": self.residual,
            "residual_layers": [int(t) for t in self.depths],
            "depths": [int(t) for t in self.depths],
            "load": self.load.to_dict(),
            "rays": [{"direction": r["direction"], "share": r["share"]} for r in meas["rays"]],
            "ray_details": meas,
            "predicted_rays": self.predicted_rays if predicted else [],
            **(
                {"predicted_rays_note": self.predicted_rays_note}
                if predicted and self.slab.dimension == 3
                else {}
            ),
            "conditioning": _jsonable(self.conditioning),
            "timings": dict(self.timings),
        }


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


# ---------------------------------------------------------------- figure
def plot_network(
    resp: SlabResponse,
    ax=None,
    predicted: list[dict] | bool | None = True,
    measured: bool = True,
    profile_ax=None,
    depths: int = 4,
    window: float | None = None,
    max_segments: int = 200_000,
    min_fraction: float = 1e-3,
):
    """Draw the force network of a 2D slab response (and the transmitted profiles).

    The slab is drawn with its layers horizontal (x along the layer vector, y along the
    layer normal). Contacts are drawn between grain centres (supports: down to the
    contact point), the line width growing with the force magnitude and the shade from
    light to dark grey (tensile contacts dotted). Predicted rays are dashed black lines
    from the load point, measured rays wide light-grey lines under them. When
    ``profile_ax`` is given, or no ``ax`` is given (a two-panel figure is made), the
    load-direction component of the transmitted force at a few depths is plotted
    against the lateral position.

    Parameters
    ----------
    resp : SlabResponse
    ax : matplotlib Axes, optional
        Axes of the network; default a new two-panel figure.
    predicted : list of dict or bool
        Rays to draw dashed (``True``: ``resp.predicted_rays``).
    measured : bool
        Draw the measured rays (dotted).
    profile_ax : matplotlib Axes, optional
        Axes of the profiles.
    depths : int
        Number of profiles.
    window : float, optional
        Half-width (length units) of the drawn region around the load point.
    max_segments : int
        At most this many contacts, the strongest first.
    min_fraction : float
        Contacts below this fraction of the largest force are not drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    if ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    s = resp.slab
    if s.dimension != 2:
        raise ValueError("plot_network draws 2D slabs")
    own = ax is None
    if own:
        fig, (ax, profile_ax) = plt.subplots(
            1, 2, figsize=(12, 5.5), gridspec_kw={"width_ratios": [1.6, 1.0]}
        )
    else:
        fig = ax.figure
    geo = instance_geometry(s)
    f = resp.contact_forces  # (H, n, 2)
    mag = np.linalg.norm(f, axis=-1)
    fmax = float(mag.max()) if mag.size else 1.0
    fmax = fmax if fmax > 0 else 1.0
    H = s.depth
    e1 = s.lateral_axes[0]
    R = np.vstack([e1, s.up])  # slab frame: along the layers, height

    def frame(v: np.ndarray) -> np.ndarray:
        return np.einsum("...d,kd->...k", v, R)

    t = np.arange(H)[:, None, None]
    shift = frame(t * s.stack_vector[None, None, :])
    a = frame(geo["g_center"])[None] - shift
    b = frame(geo["h_center"])[None] - shift
    # supports: draw to the contact point
    sup = (np.arange(H)[:, None] + geo["span"][None, :]) >= H
    sup &= geo["span"][None, :] > 0
    pt = frame(geo["point"])[None] - shift
    low_is_g = geo["owner_is_h"][None, :, None]
    a = np.where(sup[..., None] & low_is_g, pt, a)
    b = np.where(sup[..., None] & ~low_is_g, pt, b)
    comp = np.einsum("tnd,nd->tn", f, (geo["h_center"] - geo["g_center"]))
    lp = resp.load_point()
    mask = mag > min_fraction * fmax
    period = resp.period
    x0 = 0.0
    if lp is not None:
        x0 = float(lp[0] @ e1)
        if period is not None:  # unwrap around the load point: the picture is centred on it
            mid = 0.5 * (a[..., 0] + b[..., 0])
            du = _wrap(mid - x0, period) - (mid - x0)
            a = a + du[..., None] * np.array([1.0, 0.0])
            b = b + du[..., None] * np.array([1.0, 0.0])
        if window is not None:
            mask &= np.abs(0.5 * (a[..., 0] + b[..., 0]) - x0) <= window
    a = a - np.array([x0, 0.0])
    b = b - np.array([x0, 0.0])
    idx = np.argwhere(mask)
    if len(idx) > max_segments:
        order = np.argsort(-mag[mask])[:max_segments]
        idx = idx[order]
    segs = np.stack([a[idx[:, 0], idx[:, 1]], b[idx[:, 0], idx[:, 1]]], axis=1)
    m = mag[idx[:, 0], idx[:, 1]] / fmax
    tens = comp[idx[:, 0], idx[:, 1]] < 0
    order = np.argsort(m)
    segs, m, tens = segs[order], m[order], tens[order]
    cmap = plt.get_cmap("Greys")
    lc = LineCollection(
        segs,
        linewidths=0.3 + 3.2 * m,
        colors=cmap(0.25 + 0.75 * m),
        linestyles=["dotted" if x else "solid" for x in tens],
    )
    ax.add_collection(lc)
    sm = plt.cm.ScalarMappable(
        cmap=matplotlib.colors.ListedColormap(cmap(np.linspace(0.25, 1, 256))),
        norm=matplotlib.colors.Normalize(0, fmax),
    )
    fig.colorbar(sm, ax=ax, label="contact force magnitude |f| (dotted: tensile)", shrink=0.8)
    # slab outline: top and bottom of the cell rows
    top = float(s.cell_origin(np.zeros(1, dtype=int), 0) @ s.up + s.layer_spacing)
    bottom = float(s.cell_origin(np.zeros(1, dtype=int), H - 1) @ s.up)
    heights = (
        np.concatenate([segs[..., 1].ravel(), [top, bottom]])
        if len(segs)
        else np.array([top, bottom])
    )
    top, bottom = float(heights.max()), float(heights.min())
    if len(segs):
        xs = segs[..., 0]
        xlo, xhi = float(xs.min()) - 1.0, float(xs.max()) + 1.0
    else:
        xlo, xhi = -1.0, 1.0
    ax.axhline(top, color="0.75", lw=0.8)
    ax.axhline(bottom, color="0.75", lw=0.8)
    if lp is not None:
        pos = frame(lp[0]) - np.array([x0, 0.0])
        F = frame(lp[1])
        L = max(1.0, 0.08 * (top - bottom))
        fhat = F / max(np.linalg.norm(F), 1e-300)
        ax.annotate(
            "",
            xy=pos,
            xytext=pos - L * fhat,
            arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.5},
            annotation_clip=False,
        )
        depth_len = pos[1] - bottom

        def _ray(dvec, style, color, lw, label):
            d2 = frame(np.asarray(dvec, dtype=float))
            if -d2[1] <= 1e-9:  # along the surface: draw along it up to the picture's edge
                end = pos + d2 * (xhi - xlo)
            else:
                end = pos + d2 * depth_len / -d2[1]
            ax.plot([pos[0], end[0]], [pos[1], end[1]], style, color=color, lw=lw, label=label)

        if measured:
            for i, r in enumerate(resp.rays):
                _ray(r["direction"], "-", "0.6", 3.0, "measured ray" if i == 0 else None)
        pr = resp.predicted_rays if predicted is True else (predicted or [])
        for i, r in enumerate(pr):
            _ray(r["direction"], "--", "black", 1.0, "predicted ray" if i == 0 else None)
        if pr or (measured and resp.rays):
            ax.legend(loc="lower right", fontsize=8, framealpha=0.9)
    pad = 0.05 * (top - bottom) + 0.5
    ax.set_xlim(xlo, xhi)
    ax.set_ylim(bottom - pad, top + pad + (0.1 * (top - bottom) if lp is not None else 0.0))
    ax.set_aspect("equal")
    ax.set_xlabel("position along the layers" + (" from the load" if lp is not None else ""))
    ax.set_ylabel("height above the bottom layer")
    ax.set_title(f"force network: {s.width[0]} x {H} cells, max |f| = {fmax:.3g}")
    if profile_ax is not None:
        n = max(1, min(depths, H))
        start = 0 if lp is None else resp.load.single_point.layer
        ts = np.unique(np.linspace(start, H - 1, n + 1)[1:].round().astype(int))
        fdir = (lp[1] / np.linalg.norm(lp[1])) if lp is not None else -s.up
        styles = ["-", "--", "-.", ":"]
        for i, tt in enumerate(ts):
            p, fv, h = resp.cut(int(tt))
            u = _dotv(p, e1)
            if lp is not None:
                u = _wrap(u - x0, period)
            w = _dotv(fv, fdir)
            # sum per cell-width bin for a readable curve
            Lw = float(np.linalg.norm(s.layer_vectors[0]))
            bins = np.floor(u / Lw).astype(int)
            ub, inv = np.unique(bins, return_inverse=True)
            wb = np.bincount(inv, weights=w)
            profile_ax.plot(
                (ub + 0.5) * Lw,
                wb,
                styles[i % 4],
                color=str(0.6 * i / max(1, len(ts) - 1)),
                label=f"below layer {tt} (depth {lp[0] @ s.up - h.mean():.3g})"
                if lp is not None
                else f"below layer {tt}",
            )
        profile_ax.set_xlabel(
            "lateral position relative to the load" if lp is not None else "lateral position"
        )
        profile_ax.set_ylabel("transmitted force along the load, per cell")
        profile_ax.set_title("transmitted force profiles")
        profile_ax.legend(fontsize=8)
    if own:
        fig.tight_layout()
    return fig
