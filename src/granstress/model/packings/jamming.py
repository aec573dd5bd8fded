"""Jammed packings of soft frictionless disks and spheres (O'Hern et al. protocol).

The grains are soft frictionless disks (d = 2) or spheres (d = 3) in a periodic
cubic box of side ``L``, a 50:50 mixture of diameters 1 and ``polydispersity``
(1.4 by default). Two grains ``i, j`` at distance ``r < s = R_i + R_j`` repel with
the pair energy

    U(r) = (eps / alpha) (1 - r / s)**alpha,     eps = 1,

``alpha = 2`` (harmonic, ``law="harmonic"``) or ``alpha = 5/2`` (Hertzian,
``law="hertz"``), so that the normal force is ``f = (1 / s) (1 - r / s)**(alpha - 1)``
(O'Hern, Silbert, Liu and Nagel, Phys. Rev. E 68, 011306, 2003). Lengths are in
units of the small diameter, energies in ``eps``, pressures in ``eps / d_small**d``.

Protocol (:func:`jam`): random positions at a packing fraction above jamming;
minimise the energy with FIRE (Bitzek et al. 2006, with the corrections of
Guénolé et al. 2020; compiled with numba by default, ``engine="numba"``, the same
in numpy with ``engine="numpy"``, LAMMPS with ``engine="lammps"``) and then with
Newton steps on the sparse Hessian of the backbone, which bring the net force on
every backbone grain down to round-off;
measure the pressure from the Love-Weber stress of the contact forces,

    sigma = (1 / V) sum_c f_c r_c n_c n_c^T,    p = tr(sigma) / d;

rescale the box affinely and repeat, with a secant step on ``p**(1/(alpha - 1))``
(linear in the packing fraction near jamming) guarded by bisection between
packing fractions known to be below and above the target, until ``p`` is within
``pressure_rtol`` of the target. Rattlers (fewer than d + 1 contacts) are removed
iteratively; the backbone, with its contacts and normal forces, becomes a
:class:`~granstress.model.array.PeriodicArray` through
:func:`granstress.model.packings.spheres.sphere_packing`.

The pieces live in their own modules: the soft grains and their energy
(:mod:`~granstress.model.packings.softgrains`), the minimisers
(:mod:`~granstress.model.packings.minimisers`), the pressure search
(:mod:`~granstress.model.packings.pressuresearch`), the result
(:mod:`~granstress.model.packings.jamresult`) and the LAMMPS engine
(:mod:`~granstress.model.packings.lammps_engine`); their public names are importable
from here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import InputError
from granstress.core.estimates import Estimate, check_fits
from granstress.model.packings.jamresult import JamResult, numpy_result
from granstress.model.packings.minimisers import (
    DT_FACTOR,
    FIRE_FTOL,
    FIRE_STAGES,
    NEWTON_GOAL,
    NEWTON_STALL,
    ROUNDOFF_GOAL,
    MinimiseStats,
    fire,
    minimise,
    newton,
)
from granstress.model.packings.pressuresearch import (
    BRACKET_AGE,
    BRACKET_RTOL,
    COARSE_FTOL,
    MAX_STEP,
    PRESSURE_RTOL,
    PressureEngine,
    ProgressFn,
    SearchBoundError,
    SearchBounds,
    pressure_search,
)
from granstress.model.packings.softgrains import (
    CONTACT_OVERLAP_TOL,
    DEFAULT_POLYDISPERSITY,
    JAMMING_FRACTION,
    LAWS,
    PRESSURE_PREFACTOR,
    SKIN,
    SoftDisks,
    _check_inputs,
    backbone_mask,
    bidisperse_radii,
    box_for_fraction,
    grain_volumes,
    initial_state,
    law_exponent,
    roundoff_floor,
)

__all__ = [
    "BRACKET_AGE",
    "BRACKET_RTOL",
    "COARSE_FTOL",
    "CONTACT_OVERLAP_TOL",
    "DEFAULT_POLYDISPERSITY",
    "DT_FACTOR",
    "FIRE_FTOL",
    "FIRE_STAGES",
    "JAMMING_FRACTION",
    "LAWS",
    "MAX_STEP",
    "NEWTON_GOAL",
    "NEWTON_STALL",
    "PRESSURE_PREFACTOR",
    "PRESSURE_RTOL",
    "ROUNDOFF_GOAL",
    "SKIN",
    "ENGINES",
    "MAX_ROUNDOFF_RESIDUAL",
    "JamResult",
    "SearchBoundError",
    "SearchBounds",
    "check_jam_request",
    "jam_estimate",
    "pressure_floor",
    "MinimiseStats",
    "PressureEngine",
    "ProgressFn",
    "SoftDisks",
    "backbone_mask",
    "bidisperse_radii",
    "box_for_fraction",
    "fire",
    "grain_volumes",
    "initial_state",
    "jam",
    "law_exponent",
    "minimise",
    "newton",
    "pressure_search",
    "roundoff_floor",
]

#: Engines of :func:`jam`: the compiled (numba) and pure numpy minimisers of the same
#: protocol, and LAMMPS (the ``lammps`` extra; the only one with friction).
ENGINES = ("numba", "numpy", "lammps")

#: The pressure floor: the overlaps at the target pressure must be large enough that
#: round-off of the positions (machine epsilon times the box side) leaves the force
#: balance resolved to this fraction of the mean contact force.
MAX_ROUNDOFF_RESIDUAL = 1e-4

#: Rough peak memory per grain (bytes, d = 2 and 3) of a jam: positions, velocities,
#: forces, the neighbour list, the contacts and the sparse Hessian of the Newton
#: polish with its LU factor (the largest part).
BYTES_PER_GRAIN = {2: 4_000.0, 3: 20_000.0}

#: Rough seconds of a jam on one core: this times N**1.5 (the FIRE steps to jam grow
#: about as sqrt(N), their cost as N).
SECONDS_PER_GRAIN_POWER = 2e-5

#: Default bounds of the search: minimisations, minimiser steps in all, and seconds.
MAX_MINIMISATIONS = 80
MAX_STEPS = 20_000_000
MAX_SECONDS = 24 * 3600.0


def jam_estimate(dimension: int, grains: int) -> Estimate:
    """Memory and time of a jam of ``grains`` grains (a rough guide, before starting)."""
    n = float(grains)
    return Estimate(
        what=f"jamming {grains:,} grains (d = {dimension})",
        bytes=n * BYTES_PER_GRAIN.get(dimension, BYTES_PER_GRAIN[3]),
        seconds=SECONDS_PER_GRAIN_POWER * n**1.5,
    )


def pressure_floor(
    dimension: int,
    grains: int,
    law: str = "harmonic",
    polydispersity: float = DEFAULT_POLYDISPERSITY,
) -> float:
    """Lowest target pressure whose force balance round-off can still resolve.

    Near jamming the overlaps are ``delta ~ (phi - phi_J) / (d phi_J)`` with
    ``p = c (phi - phi_J)**(alpha - 1)``; a position is known to ``eps L`` (machine
    epsilon times the box side), so the net force on a grain of ``2 d`` contacts is
    known to about ``2 d eps L / delta`` of the contact force. The floor is the
    pressure at which that is :data:`MAX_ROUNDOFF_RESIDUAL`.

    Returns
    -------
    float
    """
    d = dimension
    alpha = law_exponent(law)
    radii = bidisperse_radii(2, polydispersity)
    phi_j = JAMMING_FRACTION[d]
    vol = float(np.mean(grain_volumes(radii, d))) * grains / phi_j
    L = vol ** (1.0 / d)
    eps = float(np.finfo(float).eps)
    delta = 2 * d * eps * L / MAX_ROUNDOFF_RESIDUAL
    return float(PRESSURE_PREFACTOR[(law, d)] * (d * phi_j * delta) ** (alpha - 1.0))


def check_jam_request(
    dimension: int,
    grains: int,
    pressure: float,
    *,
    law: str = "harmonic",
    polydispersity: float = DEFAULT_POLYDISPERSITY,
    pressure_rtol: float = PRESSURE_RTOL,
    engine: str = "numba",
    friction: float = 0.0,
) -> None:
    """Refuse a jam that cannot succeed, before anything is allocated.

    Raises
    ------
    InputError
        Bad parameters; an engine without friction asked for friction; a pressure
        under :func:`pressure_floor` (the message says why); more grains than fit in
        memory (with the estimate, :func:`~granstress.core.estimates.check_fits`).
    """
    if engine not in ENGINES:
        raise InputError("engine", f"must be one of {', '.join(ENGINES)}, got {engine!r}")
    _check_inputs(dimension, grains, pressure, polydispersity, pressure_rtol)
    law_exponent(law)
    if not (isinstance(friction, int | float) and math.isfinite(friction) and friction >= 0):
        raise InputError("friction", f"must be a non-negative number, got {friction!r}")
    if friction and engine != "lammps":
        raise InputError("friction", "frictional packings need the lammps engine (--engine lammps)")
    check_fits(jam_estimate(dimension, int(grains)), "grains", "ask for fewer grains")
    floor = pressure_floor(dimension, int(grains), law, polydispersity)
    if pressure < floor:
        raise InputError(
            "pressure",
            f"must be at least {floor:.2g} for {int(grains)} grains ({law} law, d = "
            f"{dimension}), got {pressure:g}: below it the overlaps approach the round-off "
            f"of the positions (machine epsilon times the box side) and force balance "
            f"cannot be resolved to {MAX_ROUNDOFF_RESIDUAL:g} of the mean contact force",
        )


def jam(
    dimension: int,
    grains: int,
    pressure: float,
    *,
    law: str = "harmonic",
    polydispersity: float = DEFAULT_POLYDISPERSITY,
    seed: int = 0,
    engine: str = "numba",
    friction: float = 0.0,
    pressure_rtol: float = PRESSURE_RTOL,
    max_minimisations: int = MAX_MINIMISATIONS,
    max_steps: int = MAX_STEPS,
    max_seconds: float = MAX_SECONDS,
    progress: ProgressFn | None = None,
    start: tuple[np.ndarray, float] | None = None,
    coarse_ftol: float = COARSE_FTOL,
    ranks: int = 1,
) -> JamResult:
    """A jammed packing of soft grains at the pressure ``pressure``.

    Parameters
    ----------
    dimension : int
        2 (disks) or 3 (spheres).
    grains : int
        Number of grains N, rattlers included.
    pressure : float
        Target pressure, ``0 < p < 1`` (units eps / d_small**d), at least
        :func:`pressure_floor`.
    law : {"harmonic", "hertz"}
    polydispersity : float
        Large over small diameter of the 50:50 mixture (1: monodisperse).
    seed : int
        Seed of the random initial positions (the result is a function of it).
    engine : {"numba", "numpy", "lammps"}
        The minimiser: compiled FIRE (default), the same in pure numpy, or LAMMPS
        (:func:`~granstress.model.packings.lammps_engine.jam_lammps`).
    friction : float
        Coulomb coefficient of frictional grains (``engine="lammps"`` only).
    pressure_rtol : float
        Stop when ``|p / pressure - 1| <= pressure_rtol``.
    max_minimisations, max_steps, max_seconds : int, int, float
        Bounds of the search: minimisations, minimiser steps in all, wall-clock
        seconds; reaching one raises
        :class:`~granstress.model.packings.pressuresearch.SearchBoundError` with the
        pressure and residual reached.
    progress : callable, optional
        ``progress(stage, fraction)`` after each minimisation; the stage text ends
        with an estimate of the time left.
    start : (positions, box), optional
        Start from this state instead of random positions (e.g. a packing at another
        pressure, for a sequence of decompressions).
    coarse_ftol : float
        FIRE tolerance of the minimisations before the pressure is first reached.
    ranks : int
        MPI ranks of the LAMMPS engine; only 1 is implemented.

    Returns
    -------
    JamResult

    Raises
    ------
    InputError
        For bad parameters (:func:`check_jam_request`).
    SearchBoundError
        When a bound of the search is reached first.
    SingularSystemError
        When the protocol does not reach the pressure.
    """
    check_jam_request(
        dimension,
        grains,
        pressure,
        law=law,
        polydispersity=polydispersity,
        pressure_rtol=pressure_rtol,
        engine=engine,
        friction=friction,
    )
    bounds = SearchBounds(int(max_minimisations), int(max_steps), float(max_seconds))
    if engine == "lammps":
        from granstress.model.packings.lammps_engine import jam_lammps

        return jam_lammps(
            dimension,
            grains,
            pressure,
            law=law,
            polydispersity=polydispersity,
            seed=seed,
            friction=friction,
            pressure_rtol=pressure_rtol,
            bounds=bounds,
            progress=progress,
            start=start,
            ranks=ranks,
        )
    if ranks != 1:
        raise InputError("ranks", "several MPI ranks need the lammps engine")
    t0 = time.perf_counter()
    alpha = law_exponent(law)
    d = dimension
    if start is None:
        radii, x, L = initial_state(d, int(grains), pressure, law, polydispersity, seed)
    else:
        radii = bidisperse_radii(int(grains), polydispersity)
        x, L = np.array(start[0], dtype=float), float(start[1])
    system = SoftDisks(radii, L, alpha, d, compiled=engine == "numba")
    runner = _NumpyEngine(system, x, coarse_ftol)
    k, iterations, residual = pressure_search(
        runner, pressure, alpha, pressure_rtol, progress=progress, dimension=d, bounds=bounds
    )
    return numpy_result(
        system,
        runner.x,
        target=pressure,
        iterations=iterations,
        minimisations=k,
        law=law,
        seed=seed,
        polydispersity=polydispersity,
        seconds=time.perf_counter() - t0,
        engine=engine,
    )


@dataclass
class _NumpyEngine:
    """The built-in minimisers (compiled or numpy) behind :class:`PressureEngine`."""

    system: SoftDisks
    x: np.ndarray
    coarse_ftol: float = COARSE_FTOL
    dt_factor: float = DT_FACTOR
    capped: bool = False

    def minimise(self, polish: bool) -> tuple[int, float]:
        goal = 0.0 if polish else self.coarse_ftol
        self.x, st = minimise(self.system, self.x, goal=goal, dt_factor=self.dt_factor)
        self.capped = st.capped
        return st.fire_steps + st.newton_steps, st.residual

    def measure(self) -> tuple[float, float, float]:
        sy = self.system
        c = sy.contacts(self.x)
        phi = float(np.sum(grain_volumes(sy.radii, sy.dimension)) / sy.box**sy.dimension)
        m = float(np.mean(c["ov"])) if len(c["ov"]) else 0.0
        return phi, sy.pressure(c), m

    def rescale(self, factor: float) -> None:
        self.x = self.x * factor
        self.system.box *= factor
        self.system.invalidate()
