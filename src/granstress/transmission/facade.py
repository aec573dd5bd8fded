"""One call from a periodic array to a point-loaded slab's response: :func:`respond`.

:func:`respond` does what ``granstress respond`` does: choose the layer vector (given,
or :func:`~granstress.transmission.stability.stable_layer` for ``"auto"``), cut the slab,
build the load, solve (or stream), measure and predict the rays, name the constitutive
law (:func:`constitutive_law`) and collect plain warnings about it and about modes that
grow with depth (:func:`~granstress.transmission.stability.mode_warnings`). The
:class:`Response` it returns carries all of it; ``Response.to_dict()`` is the JSON of
``respond --json``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.periodic.analysis import analyze
from granstress.transmission.loads import Load
from granstress.transmission.rays import Ray
from granstress.transmission.results import SlabResponse, StreamResponse
from granstress.transmission.slab import Slab, build_slab
from granstress.transmission.solvers import solve, stream
from granstress.transmission.solvers.common import Progress
from granstress.transmission.stability import LayerChoice, mode_warnings, stable_layer

__all__ = ["LOADS", "Law", "Response", "constitutive_law", "respond"]

#: Load kinds of :func:`respond`.
LOADS = ("point", "distributed", "gravity")


@dataclass(frozen=True)
class Law:
    """The constitutive law of an array as the continuum route sees it.

    Attributes
    ----------
    class_ : str
        Class of the periodic analysis (``"GL"``, ``"FPA"``, ``"DL"``, ``"hyperstatic"``...).
    hyperbolic : bool or None
        Whether the characteristics are real (``None`` without characteristics).
    complex_characteristics : int or None
        Number of complex characteristic roots (``None`` without characteristics).
    fragile : bool
        A predicted ray carries tension under the load.
    """

    class_: str
    hyperbolic: bool | None
    complex_characteristics: int | None
    fragile: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``law`` of ``respond --json``)."""
        out: dict[str, Any] = {"class": self.class_}
        if self.hyperbolic is not None:
            out["hyperbolic"] = self.hyperbolic
            out["complex_characteristics"] = self.complex_characteristics
        out["fragile"] = self.fragile
        return out


def constitutive_law(array: PeriodicArray, predicted: Sequence[Ray]) -> tuple[Law, list[str]]:
    """The law of the array and plain warnings when it cannot give rays: not
    statically determinate, elliptic, or fragile (a predicted ray in tension).

    Parameters
    ----------
    array : PeriodicArray
    predicted : sequence of Ray
        The predicted rays of the load.

    Returns
    -------
    law : Law
    warnings : list of str
    """
    an = analyze(array)
    ch = an.characteristics
    notes: list[str] = []
    if an.class_ in ("hyperstatic", "hypostatic"):
        notes.append(
            f"the array is {an.class_}: statics alone gives no constitutive law, so no "
            "rays are predicted"
        )
    hyperbolic = complex_roots = None
    if ch is not None:
        hyperbolic = bool(ch.hyperbolic)
        complex_roots = int(ch.complex_roots)
        if ch.complex_roots:
            notes.append(
                "the constitutive law is elliptic (complex characteristics): a load "
                "spreads instead of travelling along rays, and a top-loaded slab amplifies "
                "short wavelengths with depth"
            )
    fragile = any(bool(r.tension) for r in predicted)
    if fragile:
        notes.append(
            "a predicted ray carries tension under this load: the array is fragile "
            "(rigid grains cannot hold this load with compressive contacts only)"
        )
    return Law(an.class_, hyperbolic, complex_roots, fragile), notes


@dataclass(eq=False)
class Response:
    """Everything :func:`respond` computed.

    Attributes
    ----------
    response : SlabResponse or StreamResponse
        The solved slab.
    law : Law
    warnings : list of str
        Plain warnings: the law first, then modes growing with depth.
    layer_choice : LayerChoice or None
        The automatic layer choice, when ``layer="auto"``.
    timings : dict of str to float
        Seconds per stage (``choose_layer``, ``build``, ``solve``, ``measure``,
        ``dispersion``, ``total``), after the solver's own stages.
    """

    response: SlabResponse | StreamResponse
    law: Law
    warnings: list[str]
    layer_choice: LayerChoice | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def slab(self) -> Slab:
        """The slab."""
        return self.response.slab

    @property
    def rays(self) -> list[Ray]:
        """The measured rays."""
        return self.response.rays

    @property
    def predicted_rays(self) -> list[Ray]:
        """The rays of the continuum point-load solution."""
        return self.response.predicted_rays

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the output of ``respond --json``."""
        out = self.response.to_dict()
        out["timings"] = {**out["timings"], **self.timings}
        out["law"] = self.law.to_dict()
        out["warnings"] = list(self.warnings)
        if self.layer_choice is not None:
            out["layer_choice"] = self.layer_choice.to_dict()
        return out


def _resolve_layer(
    array: PeriodicArray, layer: Sequence | str | None, timings: dict[str, float]
) -> tuple[Sequence | None, LayerChoice | None]:
    if not (isinstance(layer, str) and layer == "auto"):
        if isinstance(layer, str):
            raise InputError("layer", "must be a layer vector or 'auto'")
        return layer, None
    t0 = time.perf_counter()
    choice = stable_layer(array)
    timings["choose_layer"] = time.perf_counter() - t0
    return choice.layer, choice


def _build_load(
    slab: Slab,
    load: str,
    force: Sequence[float] | float | None,
    at: Sequence[int] | int | None,
    at_layer: int,
    grain: int | str,
) -> Load:
    if load == "point":
        return slab.point_load(force=force, cell=at, layer=at_layer, grain=grain)
    if at is not None or at_layer != 0 or grain != 0:
        raise InputError("at", "--at, --at-layer and --grain apply to a point load only")
    if load == "distributed":
        return slab.distributed_load(force)
    if load == "gravity":
        return slab.gravity(force)
    raise InputError("load", f"must be one of {', '.join(LOADS)}")


def _layer_vector(layer: Sequence | None, d: int) -> list[int] | None:
    """The 2D layer vector as a list (for the dispersion warnings), or None."""
    if layer is None or d != 2:
        return None
    return [int(v) for v in layer]


def respond(
    array: PeriodicArray,
    width: int | Sequence[int],
    depth: int,
    *,
    layer: Sequence | str | None = None,
    sides: str = "periodic",
    floor: str = "rough",
    load: str = "point",
    force: Sequence[float] | float | None = None,
    at: Sequence[int] | int | None = None,
    at_layer: int = 0,
    grain: int | str = 0,
    method: str = "auto",
    singular: str = "raise",
    stream_depths: bool = False,
    depths: Sequence[int] | None = None,
    progress: Progress | None = None,
) -> Response:
    """Cut a slab from ``array``, load it, solve it and say what it means.

    Parameters
    ----------
    array : PeriodicArray
    width : int or sequence of int
        Cells along the layer vector(s).
    depth : int
        Number of layers.
    layer : sequence, "auto" or None
        Layer vector(s) (see :func:`~granstress.transmission.slab.layer_basis`);
        ``"auto"`` (2D) picks it with :func:`~granstress.transmission.stability.stable_layer`.
    sides, floor : str
        Boundary conditions (see :func:`~granstress.transmission.slab.build_slab`).
    load : {"point", "distributed", "gravity"}
        A point force, a uniform top load or self-weight.
    force : sequence of float or float, optional
        Point: the force; distributed: the total; gravity: the weight of each grain (a
        number or a vector). Default unit, into the slab.
    at : int or sequence of int, optional
        Lateral cell of the point force (default the middle cell).
    at_layer : int
        Layer of the point force, from the top.
    grain : int or str
        Grain of the cell (index or name) taking the point force.
    method : {"auto", "fft", "splu", "spsolve"}
        Solver (see :func:`~granstress.transmission.solvers.solve`).
    singular : {"raise", "lstsq"}
        Refuse a singular or ill-conditioned slab, or take the least-squares forces.
    stream_depths : bool
        Streaming FFT solve keeping only the cuts below ``depths``.
    depths : sequence of int, optional
        Layers whose cut a streaming solve keeps (default 16 spread over the depth).
    progress : callable, optional
        ``progress(stage, fraction)``.

    Returns
    -------
    Response

    Raises
    ------
    InputError
        On inconsistent options.
    SingularSystemError
        When the slab is singular or ill-conditioned and ``singular="raise"``.
    """
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    if depths is not None and not stream_depths:
        raise InputError("depths", "only with --stream")
    if stream_depths and sides != "periodic":
        raise InputError("stream", "streaming needs periodic sides")
    layer_v, choice = _resolve_layer(array, layer, timings)
    t0 = time.perf_counter()
    slab = build_slab(array, width, depth, layer=layer_v, sides=sides, floor=floor)
    ld = _build_load(slab, load, force, at, at_layer, grain)
    timings["build"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if progress is not None:
        progress("solving", 0.0)
    if stream_depths:
        resp = stream(slab, ld, depths=depths, singular=singular, progress=progress)
    else:
        resp = solve(slab, ld, method=method, singular=singular, progress=progress)
    timings["solve"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if progress is not None:
        progress("measuring rays", 0.0)
    resp.ray_measurement  # noqa: B018  (measured here, timed as its own stage)
    predicted = resp.predicted_rays
    timings["measure"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    grow = mode_warnings(array, depth, _layer_vector(layer_v, array.dimension), resp.conditioning)
    timings["dispersion"] = time.perf_counter() - t0
    law, law_notes = constitutive_law(array, predicted)
    timings["total"] = time.perf_counter() - t_start
    return Response(resp, law, law_notes + grow, choice, timings)
