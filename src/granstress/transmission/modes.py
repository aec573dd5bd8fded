"""Bloch modes of a 2D array along the depth of a slab, with the stability verdict.

:func:`modes` is what ``granstress modes`` prints: for every wavenumber q along the
layers of the cut ``I a0 + J a1``, the roots k_z of det E(q, k_z) = 0 classified as
propagating, decaying or growing with depth (:mod:`granstress.transmission.dispersion`),
the rays of the small-q branches, the warnings for a slab of the given depth and the
verdict on the cut (:func:`granstress.transmission.stability.layer_verdict`): unstable
when a mode grows with depth, stable otherwise, and whether the layer block is singular
at q = 0 (the slab solver then refuses the cut).

The memory and time of the sampling are estimated before anything is computed
(:func:`estimate_modes`; :func:`granstress.core.estimates.check_fits` refuses what
cannot fit). The array is analysed in units of its own scale
(:func:`granstress.model.scale.normalise`, an exact power of two); the wavenumbers,
``k_z`` and layer geometry of :meth:`ModesResult.to_dict` are in the array's units.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.errors import AnalysisError, InputError
from granstress.core.estimates import Estimate, check_fits
from granstress.core.serialize import to_jsonable
from granstress.model.array import PeriodicArray
from granstress.model.inputs import as_array
from granstress.model.scale import normalise
from granstress.transmission.dispersion import (
    Dispersion,
    brillouin_zone,
    dispersion,
    layer_frame,
    small_q_rays,
    warnings,
)
from granstress.transmission.stability import LayerVerdict, layer_verdict

__all__ = [
    "MAX_DEPTH",
    "MAX_LAYER_INDEX",
    "MIN_SAMPLES",
    "ModesResult",
    "estimate_modes",
    "modes",
]

#: Largest depth (layers) and ``|I|``, ``|J|`` of the layer vector.
MAX_DEPTH = 10**9
MAX_LAYER_INDEX = 10**6

#: Fewest wavenumbers sampled.
MIN_SAMPLES = 3


def estimate_modes(array: PeriodicArray, samples: int, layer: Sequence[int] = (1, 0)) -> Estimate:
    """Memory and time of sampling ``samples`` wavenumbers: one eigenproblem of the
    layer pencil each, of size ``m`` = (largest number of layers a contact crosses) x
    (unknowns per cell), costing about ``m**3``.

    Parameters
    ----------
    array : PeriodicArray
    samples : int
    layer : (int, int)

    Returns
    -------
    Estimate
    """
    frame = layer_frame(array, tuple(layer))
    spans = np.abs(array.with_basis(frame.basis).offsets[:, -1])
    m = float(max(int(spans.max(initial=1)), 1) * array.n_unknowns)
    n = float(samples)
    nbytes = n * (400.0 + 64.0 * m) + 100.0 * m**2
    seconds = n * (1.5e-3 + 1.5e-9 * m**3)
    return Estimate(f"{samples} wavenumbers (pencil size {m:.0f})", nbytes, seconds)


@dataclass(frozen=True, eq=False)
class ModesResult:
    """The Bloch modes of a cut and what they say about its slabs.

    Attributes
    ----------
    layer : (int, int)
        The layer vector ``I a0 + J a1``.
    depth : int
        Slab depth (layers) of the warnings and the growth over depth.
    dispersion : Dispersion
        The sampled modes, in units of the array's scale (see ``scale``).
    small_q_rays : list of (float, float)
        Unit directions of the small-q branches (into the slab).
    small_q_note : str or None
        Why there are no small-q rays, when there are none.
    warnings : list of str
        Warnings for a slab of ``depth`` layers.
    verdict : LayerVerdict
        Growth with depth and the singularity of the layer block at q = 0.
    estimate : Estimate
        The memory and time estimated before sampling.
    scale : float
        Length unit of the computation in the array's units (an exact power of two).
    array : PeriodicArray
        The array as given.
    """

    layer: tuple[int, int]
    depth: int
    dispersion: Dispersion
    small_q_rays: list
    small_q_note: str | None
    warnings: list
    verdict: LayerVerdict
    estimate: Estimate
    scale: float = 1.0
    array: PeriodicArray | None = dataclasses.field(default=None, repr=False)

    # ------------------------------------------------------------------ verdict
    @property
    def modes(self) -> int:
        """Depth modes per wavenumber (contact unknowns crossing a cut, per cell)."""
        return int(self.dispersion.crossing_unknowns)

    @property
    def well_posed(self) -> bool:
        """No mode grows with depth at any sampled wavenumber."""
        return bool(self.dispersion.well_posed)

    @property
    def wavenumbers_with_growing_modes(self) -> int:
        """Sampled wavenumbers at which some mode grows with depth."""
        return int(sum(c["growing"] > 0 for c in self.dispersion.counts()))

    @property
    def max_growth_per_layer(self) -> float:
        """Largest ``|lam|`` over the modes (at least 1)."""
        return float(np.nanmax(np.abs(self.dispersion.lam), initial=1.0))

    @property
    def growth_over_depth(self) -> float:
        """Largest growth factor over ``depth`` layers (inf when it overflows)."""
        return float(np.max(self.dispersion.growth_factor(self.depth)))

    @property
    def stable(self) -> bool:
        """Stable in depth: no mode grows (the layer block may still be singular)."""
        return self.well_posed

    @property
    def status(self) -> str:
        """``"unstable"``, ``"stable, singular layer block"`` or ``"stable"``."""
        if not self.well_posed:
            return "unstable"
        if self.verdict.singular_at_zero is not None:
            return "stable, singular layer block"
        return "stable"

    def stability_line(self) -> str:
        """The verdict in one sentence (the second line of ``granstress modes``)."""
        if not self.well_posed:
            return (
                f"unstable: modes grow with depth at {self.wavenumbers_with_growing_modes} "
                f"sampled wavenumbers (up to x{self.max_growth_per_layer:.3g} per layer, "
                f"x{self.growth_over_depth:.3g} over {self.depth} layers)"
            )
        if self.verdict.singular_at_zero is not None:
            return (
                "stable in depth: no mode grows with depth; but the layer block is singular "
                "at q = 0, so a slab cut along these layers has no unique forces"
            )
        return "stable: no mode grows with depth"

    # ------------------------------------------------------------------ units
    def dispersion_in_units(self) -> Dispersion:
        """The dispersion with q and k_z in the array's units (for figures)."""
        disp = self.dispersion
        if self.scale == 1.0:
            return disp
        return dataclasses.replace(disp, q=disp.q / self.scale, kz=disp.kz / self.scale)

    def to_dict(self) -> dict[str, Any]:
        """The fields of ``granstress modes --json`` (JSON-ready; docs/format.md)."""
        report: dict[str, Any] = {
            "layer": list(self.layer),
            "depth": self.depth,
            "modes": self.modes,
            "well_posed": self.well_posed,
            "wavenumbers_with_growing_modes": self.wavenumbers_with_growing_modes,
            "max_growth_per_layer": self.max_growth_per_layer,
            "growth_over_depth": self.growth_over_depth,
            "small_q_rays": [list(t) for t in self.small_q_rays],
            "warnings": list(self.warnings),
            "dispersion": self.dispersion.to_dict(),
        }
        if self.small_q_note is not None:
            report["small_q_note"] = self.small_q_note
        report["layer_block"] = self.verdict.to_dict()
        if self.scale != 1.0:
            _units_back(report, self.scale)
        return to_jsonable(report)

    def __repr__(self) -> str:
        d = self.dispersion
        rays = ", ".join(f"{np.degrees(np.arctan2(t[1], t[0])):.1f}" for t in self.small_q_rays)
        return (
            f"<ModesResult layer {self.layer[0]} {self.layer[1]}: {self.status}, "
            f"{self.modes} modes at {len(d.q)} wavenumbers, "
            f"{self.wavenumbers_with_growing_modes} with growing modes, "
            f"small-q rays [{rays}] deg, {len(self.warnings)} warning(s)>"
        )

    def plot(self, ax: Any = None, title: str | None = None) -> Any:
        """Draw Re k_z and Im k_z against q (:func:`granstress.plot.modes.plot_modes`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes or pair of them, optional
            Draw here (default: a new figure).
        title : str, optional
            Default: the array's description and the layer vector.

        Returns
        -------
        (Axes, Axes)
            The Re k_z and Im k_z axes.
        """
        # The plot layer sits above this one; it is looked up by name when drawing.
        import importlib

        if title is None:
            name = self.dispersion.description or "array"
            title = f"{name} (layer {self.layer[0]} {self.layer[1]})"
        plot_modes = importlib.import_module("granstress.plot.modes").plot_modes
        return plot_modes(self.dispersion_in_units(), ax=ax, title=title)


def _units_back(report: dict[str, Any], scale: float) -> None:
    """Wavenumbers, k_z and the layer geometry of a report in the array's units."""
    disp = report["dispersion"]
    disp["q"] = [q / scale for q in disp["q"]]
    disp["kz"] = [[None if z is None else [z[0] / scale, z[1] / scale] for z in row]
                  for row in disp["kz"]]  # fmt: skip
    frame = disp.get("frame", {})
    for key in ("layer_vectors", "stacking"):
        if key in frame:
            frame[key] = (np.asarray(frame[key], dtype=float) * scale).tolist()
    if "spacing" in frame:
        frame["spacing"] = float(frame["spacing"]) * scale


def _integer(value: Any, field: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(field, f"must be an integer, got {value!r}")
    v = int(value)
    if v < low:
        raise InputError(field, f"must be at least {low}, got {v}")
    if v > high:
        shown = str(v) if len(str(v)) <= 20 else f"a {len(str(v))}-digit number"
        raise InputError(field, f"must be at most {high}, got {shown}")
    return v


def modes(
    array: Any,
    layer: Sequence[int] = (1, 0),
    *,
    samples: int = 65,
    depth: int = 100,
    progress: Callable[[str, float], None] | None = None,
) -> ModesResult:
    """Bloch modes of a 2D array along the depth of slabs cut with ``layer``.

    Parameters
    ----------
    array : PeriodicArray, import or jam result, or path
        A 2D array (see :func:`granstress.model.inputs.as_array`).
    layer : (int, int)
        Layer vector ``I a0 + J a1``, ``gcd(I, J) = 1``.
    samples : int
        Wavenumbers sampled across the zone (at least 3).
    depth : int
        Slab depth (layers) of the warnings and the growth over depth.
    progress : callable, optional
        ``progress(stage, fraction)``.

    Returns
    -------
    ModesResult

    Raises
    ------
    InputError
        Not a 2D array, a bad layer vector, sample count or depth, or a sampling that
        cannot fit in memory or time (the estimate in the message).

    Examples
    --------
    >>> import granstress as gs  # doctest: +SKIP
    >>> gs.modes("tri.json", (1, 0)).stable  # doctest: +SKIP
    True
    """
    arr_in = as_array(array)
    if len(layer) != 2:
        raise InputError("layer", f"a 2D layer vector is two integers I J, got {len(layer)}")
    lay = (
        _integer(layer[0], "layer", -MAX_LAYER_INDEX, MAX_LAYER_INDEX),
        _integer(layer[1], "layer", -MAX_LAYER_INDEX, MAX_LAYER_INDEX),
    )
    n = _integer(samples, "samples", MIN_SAMPLES, 10**15)
    h = _integer(depth, "depth", 1, MAX_DEPTH)
    if arr_in.dimension != 2:
        raise InputError("file", "granstress modes samples 2D arrays (3D: use the library)")
    if np.gcd(*lay) != 1:
        raise InputError("layer", f"gcd(I, J) must be 1, got {lay}")
    norm = normalise(arr_in)
    arr = norm.array
    est = estimate_modes(arr, n, lay)
    check_fits(est, "samples", "use fewer samples")
    if progress is not None:
        progress("sampling", 0.0)
    disp = dispersion(arr, brillouin_zone(arr, n, lay), lay)
    if progress is not None:
        progress("rays and layer verdict", 0.9)
    try:
        sq = small_q_rays(arr, lay)
        rays = [np.asarray(t).tolist() for t in sq["rays"]]
        note = None
    except AnalysisError as exc:
        rays, note = [], str(exc)
    return ModesResult(
        layer=lay,
        depth=h,
        dispersion=disp,
        small_q_rays=rays,
        small_q_note=note,
        warnings=warnings(disp, h),
        verdict=layer_verdict(arr, disp, lay),
        estimate=est,
        scale=float(norm.scale),
        array=arr_in,
    )
