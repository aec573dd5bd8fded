"""The response of a slab: contact and grain forces, stress fields, transmitted
profiles, rays and the JSON summary.

Sign conventions
----------------
* A contact's force ``f`` is the force its first grain exerts on its second one.
* The *transmitted* force of a contact crossing a horizontal cut is the force that
  the grain above the cut exerts on the grain below it; the transmitted forces across
  any cut add up to the total load applied above the cut (force balance).
* Stress is tensile-positive: ``sigma = -(1/A) sum l (x) f`` (Love-Weber), with ``l``
  the branch vector from the first grain to the second.

The rays of a single point load are measured by :mod:`granstress.transmission.rays`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from granstress.core.serialize import to_jsonable
from granstress.transmission.loads import Load
from granstress.transmission.rays import (
    MAX_CUTS_3D,
    Ray,
    RayMeasurement,
    dot_last,
    measure_rays,
    measure_rays_3d,
    predicted_rays_with_note,
)
from granstress.transmission.slab import Slab

__all__ = [
    "TENSION_RTOL",
    "CutProfile",
    "SlabResponse",
    "StreamResponse",
    "TensionSummary",
    "TransmittedProfile",
]

#: A contact is in tension when its normal force is below ``-TENSION_RTOL`` times the
#: load (rounding noise of a contact that carries nothing is not tension).
TENSION_RTOL = 1e-9


@dataclass(frozen=True)
class TensionSummary:
    """Contacts whose normal force pulls (rigid grains without cohesion cannot pull).

    The normal force of a contact is ``f . n`` (``f`` the force its first grain exerts
    on its second, ``n`` the normal from the first to the second): positive when
    compressive. A support of a smooth floor pushes along ``up``.

    Attributes
    ----------
    contacts : int
        Contacts counted (every contact of the slab, supports included; a streamed
        response: those of the kept layers).
    in_tension : int
        Contacts with a normal force below ``-tolerance * load``.
    max_tensile_force : float
        Largest tensile normal force (its magnitude; 0 when none is in tension).
    load : float
        The load it is compared with: the magnitude of the total load (its largest
        term when the total vanishes).
    tolerance : float
        :data:`TENSION_RTOL`.
    layers : str
        ``"all"`` or ``"kept"`` (a streamed response).
    """

    contacts: int
    in_tension: int
    max_tensile_force: float
    load: float
    tolerance: float = TENSION_RTOL
    layers: str = "all"

    @property
    def share(self) -> float:
        """Share of the counted contacts in tension."""
        return self.in_tension / self.contacts if self.contacts else 0.0

    @property
    def relative(self) -> float:
        """Largest tensile force over the load."""
        return self.max_tensile_force / self.load if self.load > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``tension`` of ``respond --json``)."""
        return {
            "contacts": self.contacts,
            "in_tension": self.in_tension,
            "share": self.share,
            "max_tensile_force": self.max_tensile_force,
            "max_tensile_relative": self.relative,
            "load_magnitude": self.load,
            "tolerance": self.tolerance,
            "layers": self.layers,
        }

    def warning(self) -> str | None:
        """The plain warning when some contact is in tension (None otherwise)."""
        if not self.in_tension:
            return None
        where = "" if self.layers == "all" else " of the kept layers"
        return (
            f"{self.in_tension} of {self.contacts} contacts{where} ({self.share:.1%}) carry "
            f"tension, the largest {self.relative:.3g} times the load: rigid grains without "
            "cohesion would open there, so this solution needs cohesive contacts and is not "
            "admissible for a cohesionless packing"
        )


# ---------------------------------------------------------------- profiles
@dataclass(frozen=True)
class CutProfile:
    """The contacts crossing the cut below one layer and the forces they transmit.

    Attributes
    ----------
    layer : int
        Layer (from the top) above the cut.
    points : ndarray, shape (n, d)
        Contact points.
    forces : ndarray, shape (n, d)
        Transmitted forces (upper grain on lower grain).
    heights : ndarray, shape (n,)
        Heights of the contact points along ``up``.
    """

    layer: int
    points: np.ndarray
    forces: np.ndarray
    heights: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """Total transmitted force across the cut, shape (d,)."""
        return self.forces.sum(axis=0)

    @property
    def height(self) -> float:
        """Mean height of the cut (NaN when no contact crosses it)."""
        return float(self.heights.mean()) if self.heights.size else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "layer": self.layer,
            "points": to_jsonable(self.points),
            "forces": to_jsonable(self.forces),
            "heights": to_jsonable(self.heights),
        }


@dataclass(frozen=True)
class TransmittedProfile:
    """Transmitted force across several cuts, summed per lateral cell-width bin.

    Attributes
    ----------
    layers : list of int
        Layers (from the top) above the cuts.
    heights : ndarray, shape (n_cuts,)
        Mean height of every cut.
    forces : ndarray, shape (n_cuts, n_bins, d)
        Transmitted force per bin (2D: bins of width ``|L|``; 3D: cells of the layer
        lattice).
    centers : ndarray, shape (n_bins, d - 1)
        In-layer coordinates of the bin centres.
    """

    layers: list[int]
    heights: np.ndarray
    forces: np.ndarray
    centers: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "layers": list(self.layers),
            "heights": to_jsonable(self.heights),
            "forces": to_jsonable(self.forces),
            "centers": to_jsonable(self.centers),
        }


def lateral_coordinates(slab: Slab, pos: np.ndarray) -> np.ndarray:
    """In-layer coordinates of Cartesian positions, (..., d - 1)."""
    return pos @ slab.lateral_axes.T


# ---------------------------------------------------------------- base
class _ResponseBase:
    """Shared machinery of full and streamed responses."""

    slab: Slab
    load: Load

    def rescaled(self, load: Load, e: int):
        """This response multiplied by ``2**e`` (exactly), as the response to ``load``.

        Statics is linear: the response to ``load`` is ``2**e`` times the one to
        ``load / 2**e``. The measurements that do not depend on the size of the load
        (rays, shares, the count of tensile contacts) are taken from this response,
        where they were computed without overflow; the forces are scaled.

        Parameters
        ----------
        load : Load
            The load, ``2**e`` times ``self.load``.
        e : int

        Returns
        -------
        SlabResponse or StreamResponse
        """
        changes: dict[str, Any] = {
            "load": load,
            "x": np.ldexp(self.x, e),
            "residual": float(np.ldexp(self.residual, e)),
        }
        if isinstance(self, StreamResponse):
            changes["totals"] = np.ldexp(self.totals, e)
        new = dataclasses.replace(self, **changes)  # type: ignore[type-var]
        t = self.tension
        known = {
            "ray_measurement": self.ray_measurement,
            "_predicted": (
                [
                    r if r.amplitude is None
                    else dataclasses.replace(r, amplitude=float(np.ldexp(r.amplitude, e)))
                    for r in self.predicted_rays
                ],
                self.predicted_rays_note,
            ),
            "tension": dataclasses.replace(
                t,
                max_tensile_force=float(np.ldexp(t.max_tensile_force, e)),
                load=float(np.ldexp(t.load, e)),
            ),
        }  # fmt: skip
        if isinstance(self, SlabResponse):
            known["max_force"] = float(np.ldexp(self.max_force, e))
        new.__dict__.update(known)  # the cached properties, already known
        return new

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

    def _normal_weights(self, t: int) -> np.ndarray:
        """Normal force per unit unknown of every column of layer t, (n_columns,)."""
        s = self.slab
        lay = s.layout
        dp = s.cell.unknowns_per_contact[lay.contact]
        inst = np.repeat(np.arange(lay.n_instances), dp)
        normals = s.cell.normals[lay.contact][inst]
        w = np.einsum("cd,cd->c", s.column_directions(t), normals)
        if s.floor == "smooth" and t >= s.depth - s.max_span:
            comp = np.arange(lay.n_columns) - lay.first_col[:-1][inst]
            w = np.where(s.support_mask(t)[inst], (comp == 0).astype(float), w)
        return w

    def _tension_of_layers(self, layers: np.ndarray, rows: np.ndarray) -> TensionSummary:
        """Tension over some layers; ``rows[i]`` is the row of ``self.x`` of layer i."""
        s = self.slab
        lay = s.layout
        starts = lay.first_col[:-1]
        tot = np.asarray(s.load_total(self.load), dtype=float)
        big = float(np.max(np.abs(tot), initial=0.0))
        total = big * float(np.linalg.norm(tot / big)) if big > 0 else 0.0
        scale = total if total > 0 else s.load_max(self.load)
        tol = TENSION_RTOL * scale
        count, worst = 0, 0.0
        plain_limit = s.depth - s.max_span if s.floor == "smooth" else s.depth
        w_plain = None

        def tally(fn: np.ndarray) -> None:
            nonlocal count, worst
            pull = fn < -tol
            count += int(np.count_nonzero(pull))
            if pull.any():
                worst = max(worst, float(-fn[pull].min()))

        for a in range(0, len(layers), 256):
            ts, rs = layers[a : a + 256], rows[a : a + 256]
            plain = ts < plain_limit
            if plain.any():
                if w_plain is None:
                    w_plain = self._normal_weights(int(ts[plain][0]))
                tally(np.add.reduceat(self.x[rs[plain]] * w_plain, starts, axis=1))
            for t, r in zip(ts[~plain], rs[~plain], strict=True):
                tally(np.add.reduceat(self.x[r] * self._normal_weights(int(t)), starts))
        return TensionSummary(
            contacts=int(len(layers) * lay.n_instances),
            in_tension=count,
            max_tensile_force=worst,
            load=scale,
            layers="all" if len(layers) == s.depth else "kept",
        )

    def layer_contact_forces(self, t: int) -> np.ndarray:
        """Force vectors of the contacts owned by layer t, (n_inst, d)."""
        s = self.slab
        x = self.layer_unknowns(t)
        dirs = s.column_directions(t)
        fc = x[:, None] * dirs
        return np.add.reduceat(fc, s.layout.first_col[:-1], axis=0) if len(fc) else fc

    def cut(self, t: int) -> CutProfile:
        """Contacts crossing the cut below layer t (from the top) and their transmitted
        forces (upper grain on lower grain).

        Parameters
        ----------
        t : int
            Layer above the cut.

        Returns
        -------
        CutProfile
        """
        s = self.slab
        geo = s.instance_geometry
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
            return CutProfile(int(t), np.zeros((0, d)), np.zeros((0, d)), np.zeros(0))
        P = np.concatenate(pts)
        return CutProfile(int(t), P, np.concatenate(frc), dot_last(P, s.up))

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

    def cuts(self, depths: np.ndarray | None = None) -> list[CutProfile]:
        """The cuts below some layers (default every available one), one per contact.

        Parameters
        ----------
        depths : array_like of int, optional
            Layers (from the top).

        Returns
        -------
        list of CutProfile
        """
        layers = self.available_cuts() if depths is None else np.asarray(depths, dtype=int)
        return [self.cut(int(t)) for t in layers]

    def transmitted_profile(self, depths: np.ndarray | None = None) -> TransmittedProfile:
        """Transmitted force across the cuts below some layers, binned per lateral cell.

        Parameters
        ----------
        depths : array_like of int, optional
            Layers (from the top); default every available one.

        Returns
        -------
        TransmittedProfile
            Forces summed per lateral cell-width bin (2D: width |L|; 3D: cells of the
            layer lattice), shape (n_cuts, n_bins, d).
        """
        s = self.slab
        layers = self.available_cuts() if depths is None else np.asarray(depths, dtype=int)
        Lv = s.layer_vectors
        prof = np.zeros((len(layers), s.n_cells_layer, s.dimension))
        heights = []
        for i, t in enumerate(layers):
            c = self.cut(int(t))
            heights.append(c.height)
            p = c.points
            frac = np.linalg.lstsq(Lv.T, (p - np.outer(p @ s.up, s.up)).T, rcond=None)[0].T
            b = np.floor(frac + 1e-9).astype(np.int64)
            if s.sides == "periodic":
                b = np.mod(b, s.width)
            else:
                b = np.clip(b, 0, np.array(s.width) - 1)
            flat = np.ravel_multi_index(tuple(b.T), s.width)
            np.add.at(prof[i], flat, c.forces)
        grid = np.stack(
            np.meshgrid(*[np.arange(w) + 0.5 for w in s.width], indexing="ij"), -1
        ).reshape(-1, s.n_lat)
        return TransmittedProfile(
            [int(t) for t in layers], np.array(heights), prof, lateral_coordinates(s, grid @ Lv)
        )

    def available_cuts(self) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # ------------------------------------------------------------ rays
    @property
    def rays(self) -> list[Ray]:
        """Rays measured from the transmitted forces (single point load); see
        :func:`~granstress.transmission.rays.measure_rays` (2D) and
        :func:`~granstress.transmission.rays.measure_rays_3d` (3D). Empty when not
        defined."""
        return self.ray_measurement.rays

    @cached_property
    def ray_measurement(self) -> RayMeasurement:
        """Rays with the details of their measurement (fits, cuts used, notes)."""
        s = self.slab
        lp = self.load_point()
        if lp is None:
            return RayMeasurement([], note="rays are measured for a single point load only")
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
        cuts = [self.cut(int(t)) for t in layers]
        n = max((len(c.points) for c in cuts), default=0)
        d = self.slab.dimension
        P = np.zeros((len(cuts), n, d))
        Fv = np.zeros((len(cuts), n, d))
        for i, c in enumerate(cuts):
            p, f = c.points, c.forces
            P[i, : len(p)] = p
            P[i, len(p) :] = p[0] if len(p) else 0.0
            Fv[i, : len(f)] = f
        return P, Fv

    @cached_property
    def _predicted(self) -> tuple[list[Ray], str | None]:
        return predicted_rays_with_note(self.slab, self.load)

    @property
    def predicted_rays(self) -> list[Ray]:
        """Rays predicted by the periodic analysis and the continuum solution."""
        return self._predicted[0]

    @property
    def predicted_rays_note(self) -> str | None:
        """Why no rays are predicted (``None`` when some are, or in 2D)."""
        return self._predicted[1]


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
        geo = s.instance_geometry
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
    def tension(self) -> TensionSummary:
        """The contacts in tension, over the whole slab."""
        layers = np.arange(self.slab.depth)
        return self._tension_of_layers(layers, layers)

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
        return np.array([self.cut(t).total for t in range(self.slab.depth)])

    @property
    def reaction(self) -> np.ndarray:
        """Total force on the supports (the transmitted force below the bottom layer)."""
        return self.cut(self.slab.depth - 1).total

    def grain_force_sum(self) -> np.ndarray:
        """Sum of contact force magnitudes on every grain, (H, cells per layer, M)."""
        s = self.slab
        geo = s.instance_geometry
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
        geo = self.slab.instance_geometry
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
        geo = s.instance_geometry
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
            "tension": self.tension.to_dict(),
            "rays": [r.brief() for r in meas.rays],
            "ray_details": meas.to_dict(),
            "predicted_rays": [r.to_dict() for r in self.predicted_rays] if predicted else [],
            "conditioning": to_jsonable(self.conditioning),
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

    @cached_property
    def tension(self) -> TensionSummary:
        """The contacts in tension, over the kept layers."""
        layers = np.asarray(self.layers, dtype=int)
        return self._tension_of_layers(layers, np.arange(len(layers)))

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
            "tension": self.tension.to_dict(),
            "rays": [r.brief() for r in meas.rays],
            "ray_details": meas.to_dict(),
            "predicted_rays": [r.to_dict() for r in self.predicted_rays] if predicted else [],
            **(
                {"predicted_rays_note": self.predicted_rays_note}
                if predicted and self.slab.dimension == 3
                else {}
            ),
            "conditioning": to_jsonable(self.conditioning),
            "timings": dict(self.timings),
        }
