"""One call from a periodic array to a point-loaded slab's response: :func:`respond`.

:func:`respond` does what ``granstress respond`` does: choose the layer vector (given,
or :func:`~granstress.transmission.stability.stable_layer` for ``"auto"``), cut the slab,
build the load, solve (or stream), measure and predict the rays, name the constitutive
law (:func:`constitutive_law`) and collect plain warnings about it and about modes that
grow with depth (:func:`~granstress.transmission.stability.mode_warnings`). The
:class:`Response` it returns carries all of it; ``Response.to_dict()`` is the JSON of
``respond --json``.

Before any numerics :func:`respond` estimates the memory and time of the solve
(:func:`estimate_respond`) and refuses what cannot fit; it divides the array's lengths
by the array's own scale and the load by its own size (both powers of two, so exactly;
:mod:`granstress.model.scale`), solves, and turns the results back: lengths in the
JSON are in the array's units, forces in the load's. A solution whose forces still
overflow float64 is refused, never reported as a success. Every response reports its
contacts in tension (:class:`~granstress.transmission.slabresponse.TensionSummary`) and
warns when a cohesionless packing would open.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.core.estimates import Estimate, check_fits
from granstress.model.array import PeriodicArray
from granstress.model.inputs import as_array
from granstress.model.scale import UNIT_RANGE, normalise
from granstress.periodic.analysis import analyze
from granstress.transmission.elasticslab import solve_elastic
from granstress.transmission.loads import Load
from granstress.transmission.rays import Ray
from granstress.transmission.slab import Slab, build_slab
from granstress.transmission.slabresponse import SlabResponse, StreamResponse
from granstress.transmission.solvers import solve, stream
from granstress.transmission.solvers.common import Progress
from granstress.transmission.stability import LayerChoice, mode_warnings, stable_layer

__all__ = [
    "CLOSURES",
    "LOADS",
    "Law",
    "Response",
    "constitutive_law",
    "estimate_respond",
    "respond",
]

#: Load kinds of :func:`respond`.
LOADS = ("point", "distributed", "gravity")

#: Closures of :func:`respond`: rigid grains (statics) or compliant grains (elasticity).
CLOSURES = ("rigid", "elastic")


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
        Plain warnings: the law first, then modes growing with depth, then contacts in
        tension (a cohesionless packing would open).
    layer_choice : LayerChoice or None
        The automatic layer choice, when ``layer="auto"``.
    timings : dict of str to float
        Seconds per stage (``choose_layer``, ``build``, ``solve``, ``measure``,
        ``dispersion``, ``total``), after the solver's own stages.
    length_unit : float
        The slab's length unit in the array's units (a power of two, 1 for arrays of
        order one): ``response.slab`` is cut from the normalised array
        (:func:`~granstress.model.scale.normalise`); :meth:`to_dict` gives lengths in
        the array's units.
    """

    response: SlabResponse | StreamResponse
    law: Law
    warnings: list[str]
    layer_choice: LayerChoice | None = None
    timings: dict[str, float] = field(default_factory=dict)
    length_unit: float = 1.0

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
        if self.length_unit != 1.0:
            _lengths_back(out, self.length_unit)
        out["timings"] = {**out["timings"], **self.timings}
        out["law"] = self.law.to_dict()
        out["warnings"] = list(self.warnings)
        if self.layer_choice is not None:
            out["layer_choice"] = self.layer_choice.to_dict()
        return out


#: Keys of ``respond --json`` with the dimension of a length (top level / per ray).
_LENGTH_KEYS = ("stack", "layer_vectors", "layer_spacing")
_RAY_LENGTH_KEYS = ("fit_rms", "offset")


def _lengths_back(out: dict[str, Any], unit: float) -> None:
    """Multiply the length-valued entries of a response dict by ``unit`` (in place)."""
    for key in _LENGTH_KEYS + ("max_displacement",):
        if key in out and out[key] is not None:
            out[key] = (np.asarray(out[key], dtype=float) * unit).tolist()
    spread = out.get("spread")
    if spread:  # the elastic closure's widths and depths
        for key in ("depths", "widths"):
            spread[key] = (np.asarray(spread[key], dtype=float) * unit).tolist()
    for ray in out.get("ray_details", {}).get("rays", []):
        for key in _RAY_LENGTH_KEYS:
            if ray.get(key) is not None:
                ray[key] = float(ray[key]) * unit


def estimate_respond(
    array: PeriodicArray,
    width: int | Sequence[int],
    depth: int,
    *,
    sides: str = "periodic",
    method: str = "auto",
    stream_depths: bool = False,
    n_depths: int = 16,
) -> Estimate:
    """Memory and time of :func:`respond`, from the sizes alone (nothing is allocated).

    The coefficients were measured on the regular triangular array (``bench/``-style
    runs of 1e6 to 3e7 unknowns) and rounded up: the FFT solver keeps the unknowns
    and a few blocks per wavenumber, the sparse LU (walls, free sides, ``splu``) a
    factor per layer that grows with the width, a streaming solve a few layers only.

    Parameters
    ----------
    array : PeriodicArray
    width : int or sequence of int
        Cells along the layer vector(s).
    depth : int
        Layers.
    sides, method : str
        As for :func:`respond`.
    stream_depths : bool
        A streaming solve.
    n_depths : int
        Cuts a streaming solve keeps.

    Returns
    -------
    Estimate
    """
    widths = [int(w) for w in np.atleast_1d(np.asarray(width, dtype=object))]
    lateral = math.prod(float(w) for w in widths)
    nc = float(array.n_unknowns)
    unknowns = lateral * float(depth) * nc
    fft = sides == "periodic" and method in ("auto", "fft")
    if stream_depths:
        nbytes = 48.0 * lateral * nc * (n_depths + 8) + 300.0 * nc**2 * lateral
        seconds = 2e-8 * unknowns + 3e-6 * lateral * nc
    elif fft:
        nbytes = 24.0 * unknowns + 300.0 * nc**2 * lateral
        seconds = 4e-7 * unknowns + 3e-6 * lateral * nc
    elif method == "spsolve":
        nbytes = 400.0 * unknowns + 1500.0 * lateral * nc
        seconds = 2e-6 * unknowns + 3e-6 * lateral * nc
    else:
        nbytes = 40.0 * unknowns + 1500.0 * lateral * nc
        seconds = 6e-7 * unknowns + 3e-6 * lateral * nc
    size = " x ".join(str(w) for w in widths)
    what = f"a {size} x {depth} slab ({unknowns:.3g} unknowns)"
    return Estimate(what, nbytes, seconds)


def _load_exponent(slab: Slab, ld: Load) -> int:
    """``e`` such that the load divided by ``2**e`` has terms of order one; 0 for loads
    within :data:`~granstress.model.scale.UNIT_RANGE` of one (solved as they are)."""
    fmax = slab.load_max(ld)
    if not math.isfinite(fmax):
        raise InputError("force", "must be finite numbers")
    if fmax == 0.0 or 1.0 / UNIT_RANGE <= fmax <= UNIT_RANGE:
        return 0
    return math.frexp(fmax)[1]


def _check_solution(resp: SlabResponse | StreamResponse, e: int) -> None:
    """Refuse forces that overflowed, or would overflow once scaled by ``2**e``."""
    with np.errstate(all="ignore"):
        peak = float(np.max(np.abs(resp.x), initial=0.0))
    if not math.isfinite(peak) or not math.isfinite(resp.residual):
        raise InputError(
            "force", "the contact forces cannot be computed in float64 (they overflow)"
        )
    if e and not math.isfinite(float(np.ldexp(peak, e))):
        raise InputError(
            "force",
            f"the largest contact force of this load is {peak:.3g} times 2^{e}, beyond "
            "float64 (about 1.8e308): use a smaller load",
        )


def _check_finite(out: dict[str, Any]) -> None:
    """Refuse a response whose summary numbers overflowed (a false success otherwise)."""
    for key in ("residual", "max_force", "total_load", "reaction"):
        if key in out and not np.all(np.isfinite(np.asarray(out[key], dtype=float))):
            raise InputError(
                "force", f"the {key.replace('_', ' ')} overflows float64: use a smaller load"
            )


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
    check_resources: bool = True,
    closure: str = "rigid",
) -> Response:
    """Cut a slab from ``array``, load it, solve it and say what it means.

    Parameters
    ----------
    array : PeriodicArray, ImportResult, JamResult, str or path-like
        The array, or what stands for one (:func:`granstress.model.inputs.as_array`).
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
    check_resources : bool
        Refuse a slab that cannot fit in the available memory (or would take longer
        than :data:`~granstress.core.estimates.MAX_SECONDS`) before building it.
    closure : {"rigid", "elastic"}
        Rigid grains (the forces from the statics of the slab) or compliant grains
        (:func:`~granstress.transmission.elasticslab.solve_elastic`: the stiffness
        system of the same slab, one sparse LU; for hyperstatic arrays).

    Returns
    -------
    Response

    Raises
    ------
    InputError
        On inconsistent options, a slab too large for this machine, or forces that
        overflow float64.
    SingularSystemError
        When the slab is singular or ill-conditioned and ``singular="raise"``.
    """
    t_start = time.perf_counter()
    array = as_array(array)
    timings: dict[str, float] = {}
    if depths is not None and not stream_depths:
        raise InputError("depths", "only with --stream")
    if closure not in CLOSURES:
        raise InputError("closure", f"must be one of {', '.join(CLOSURES)}")
    elastic = closure == "elastic"
    if elastic and (stream_depths or method != "auto" or singular != "raise"):
        what = "stream" if stream_depths else ("method" if method != "auto" else "least-squares")
        raise InputError(what, "not with --closure elastic (one sparse LU of the stiffness matrix)")
    if stream_depths and sides != "periodic":
        raise InputError("stream", "streaming needs periodic sides")
    if check_resources:
        est = estimate_respond(
            array,
            width,
            depth,
            sides=sides,
            method="spsolve" if elastic else method,
            stream_depths=stream_depths,
            n_depths=16 if depths is None else len(depths),
        )
        check_fits(est, "width", "use a smaller --width or --depth")
    norm = normalise(array)
    array = norm.array
    layer_v, choice = _resolve_layer(array, layer, timings)
    t0 = time.perf_counter()
    slab = build_slab(array, width, depth, layer=layer_v, sides=sides, floor=floor)
    ld = _build_load(slab, load, force, at, at_layer, grain)
    e = _load_exponent(slab, ld)
    ld_solved = ld if e == 0 else ld * math.ldexp(1.0, -e)
    timings["build"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if progress is not None:
        progress("solving", 0.0)
    if elastic:
        resp = solve_elastic(slab, ld_solved, progress=progress)
    elif stream_depths:
        resp = stream(slab, ld_solved, depths=depths, singular=singular, progress=progress)
    else:
        resp = solve(slab, ld_solved, method=method, singular=singular, progress=progress)
    _check_solution(resp, e)
    timings["solve"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if progress is not None:
        progress("measuring rays", 0.0)
    resp.ray_measurement  # noqa: B018  (measured here, timed as its own stage)
    resp.tension  # noqa: B018
    if e:
        resp = resp.rescaled(ld, e)
    predicted = resp.predicted_rays
    timings["measure"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    grow = (
        []  # growing modes are those of the rigid statics
        if elastic
        else mode_warnings(array, depth, _layer_vector(layer_v, array.dimension), resp.conditioning)
    )
    timings["dispersion"] = time.perf_counter() - t0
    law, law_notes = constitutive_law(array, predicted)
    tension = resp.tension.warning()
    notes = law_notes + grow + ([tension] if tension else [])
    timings["total"] = time.perf_counter() - t_start
    out = Response(resp, law, notes, choice, timings, length_unit=norm.scale)
    _check_finite(resp.to_dict(predicted=False))
    return out
