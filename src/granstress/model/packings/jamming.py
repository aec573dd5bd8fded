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
Guénolé et al. 2020) and then with Newton steps on the sparse Hessian of the
backbone, which bring the net force on every backbone grain down to round-off;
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
from granstress.model.packings.jamresult import JamResult, _result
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
    "JamResult",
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

def _check_inputs(
    dimension: int, grains: int, pressure: float, polydispersity: float, pressure_rtol: float
) -> None:
    if dimension not in (2, 3):
        raise InputError("dimension", f"must be 2 or 3, got {dimension}")
    if not isinstance(grains, int | np.integer) or grains < 2:
        raise InputError("grains", f"must be an integer >= 2, got {grains}")
    if not (math.isfinite(pressure) and 0.0 < pressure < 1.0):
        raise InputError("pressure", f"must be positive and below 1, got {pressure}")
    if not (math.isfinite(polydispersity) and 1.0 <= polydispersity <= 3.0):
        raise InputError("polydispersity", f"must be in [1, 3], got {polydispersity}")
    if not (0.0 < pressure_rtol < 1.0):
        raise InputError("pressure_rtol", f"must be in (0, 1), got {pressure_rtol}")



def jam(
    dimension: int,
    grains: int,
    pressure: float,
    *,
    law: str = "harmonic",
    polydispersity: float = DEFAULT_POLYDISPERSITY,
    seed: int = 0,
    pressure_rtol: float = PRESSURE_RTOL,
    max_minimisations: int = 80,
    progress: ProgressFn | None = None,
    start: tuple[np.ndarray, float] | None = None,
    coarse_ftol: float = COARSE_FTOL,
) -> JamResult:
    """A jammed packing of soft frictionless grains at the pressure ``pressure``.

    Parameters
    ----------
    dimension : int
        2 (disks) or 3 (spheres).
    grains : int
        Number of grains N, rattlers included.
    pressure : float
        Target pressure, ``0 < p < 1`` (units eps / d_small**d).
    law : {"harmonic", "hertz"}
    polydispersity : float
        Large over small diameter of the 50:50 mixture (1: monodisperse).
    seed : int
        Seed of the random initial positions (the result is a function of it).
    pressure_rtol : float
        Stop when ``|p / pressure - 1| <= pressure_rtol``.
    max_minimisations : int
        Give up after this many minimisations.
    progress : callable, optional
        ``progress(stage, fraction)`` after each minimisation.
    start : (positions, box), optional
        Start from this state instead of random positions (e.g. a packing at another
        pressure, for a sequence of decompressions).
    coarse_ftol : float
        FIRE tolerance of the minimisations before the pressure is first reached.

    Returns
    -------
    JamResult

    Raises
    ------
    InputError
        For bad parameters.
    SingularSystemError
        When the protocol does not reach the pressure.
    """
    t0 = time.perf_counter()
    _check_inputs(dimension, grains, pressure, polydispersity, pressure_rtol)
    alpha = law_exponent(law)
    d = dimension
    if start is None:
        radii, x, L = initial_state(d, int(grains), pressure, law, polydispersity, seed)
    else:
        radii = bidisperse_radii(int(grains), polydispersity)
        x, L = np.array(start[0], dtype=float), float(start[1])
    system = SoftDisks(radii, L, alpha, d)
    engine = _NumpyEngine(system, x, coarse_ftol)
    k, iterations, residual = pressure_search(
        engine, pressure, alpha, pressure_rtol, max_minimisations, progress, d
    )
    return _result(
        system,
        engine.x,
        residual,
        pressure,
        iterations,
        k,
        law,
        seed,
        polydispersity,
        time.perf_counter() - t0,
    )


@dataclass
class _NumpyEngine:
    """The numpy minimisers behind :class:`PressureEngine`."""

    system: SoftDisks
    x: np.ndarray
    coarse_ftol: float = COARSE_FTOL

    def minimise(self, polish: bool) -> tuple[int, float]:
        self.x, st = minimise(self.system, self.x, goal=0.0 if polish else self.coarse_ftol)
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

