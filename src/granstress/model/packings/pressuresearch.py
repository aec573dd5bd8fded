"""The pressure search of the jamming protocol, for any minimiser (:class:`PressureEngine`).

Minimise, measure the pressure from the Love-Weber stress of the contact forces,

    sigma = (1 / V) sum_c f_c r_c n_c n_c^T,    p = tr(sigma) / d,

rescale the box affinely and repeat, with a secant step on ``p**(1/(alpha - 1))``
(linear in the packing fraction near jamming) guarded by bisection between packing
fractions known to be below and above the target, until ``p`` is within
``pressure_rtol`` of the target.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from granstress.core.errors import SingularSystemError

#: Default relative tolerance on the pressure: |p / p_target - 1| <= this.
PRESSURE_RTOL = 1e-3

#: FIRE tolerance of the minimisations that search for the pressure (before the
#: final one, which goes down to round-off).
COARSE_FTOL = 1e-2

#: The pressure search ends when the bracket [phi below, phi above] of the target
#: is narrower than this (relative): p(phi) jumps over the target there.
BRACKET_RTOL = 1e-9

#: Largest relative change of the packing fraction in one rescaling.
MAX_STEP = 0.03

#: A state found this many minimisations ago no longer bounds the search.
BRACKET_AGE = 6

ProgressFn = Callable[[str, float], None]


@dataclass(frozen=True)
class SearchBounds:
    """Bounds of the pressure search.

    Attributes
    ----------
    minimisations : int
        Most minimisations (pressure measurements).
    steps : int
        Most minimiser steps, over every minimisation (checked after each one).
    seconds : float
        Most wall-clock seconds (checked after each minimisation).
    """

    minimisations: int = 80
    steps: int = 20_000_000
    seconds: float = 24 * 3600.0


class SearchBoundError(SingularSystemError):
    """The pressure search reached one of its bounds before the target pressure.

    Attributes
    ----------
    pressure, packing_fraction, residual : float
        What the last minimisation reached.
    minimisations, steps : int
    seconds : float
    """

    def __init__(
        self,
        bound: str,
        target: float,
        pressure: float,
        packing_fraction: float,
        residual: float,
        minimisations: int,
        steps: int,
        seconds: float,
    ) -> None:
        self.pressure = pressure
        self.packing_fraction = packing_fraction
        self.residual = residual
        self.minimisations = minimisations
        self.steps = steps
        self.seconds = seconds
        super().__init__(
            f"the pressure search stopped at its bound of {bound} before reaching "
            f"p = {target:g}: reached p = {pressure:.4g} at phi = {packing_fraction:.6f} "
            f"with force residual {residual:.2g}, after {minimisations} minimisations, "
            f"{steps} steps and {seconds:.1f} s"
        )


def _eta(elapsed: float, k: int, polish: bool, p: float, target: float, rtol: float) -> float:
    """Seconds left, roughly: the mean time of a minimisation so far times the
    minimisations the secant still needs (it about doubles the correct digits of
    ``|p / target - 1|`` each time) plus the polish (counted as three)."""
    miss = abs(p / target - 1.0) if p > 0 else 1.0
    if miss <= rtol:
        more = 0
    else:
        digits = math.log(rtol) / math.log(min(miss, 0.5))
        more = math.ceil(math.log2(max(digits, 1.0))) + 1
    return elapsed / max(k, 1) * (more + (0 if polish else 3))


class PressureEngine(Protocol):
    """What :func:`pressure_search` needs from a minimiser (numpy or LAMMPS)."""

    def minimise(self, polish: bool) -> tuple[int, float]:
        """Minimise the energy; ``polish``: down to round-off. Returns (steps, residual)."""
        ...

    def measure(self) -> tuple[float, float, float]:
        """(packing fraction, pressure, mean overlap of the contacts)."""
        ...

    def rescale(self, factor: float) -> None:
        """Multiply the box side and every position by ``factor``."""
        ...


def pressure_search(
    engine: PressureEngine,
    pressure: float,
    alpha: float,
    pressure_rtol: float = PRESSURE_RTOL,
    max_minimisations: int | None = None,
    progress: ProgressFn | None = None,
    dimension: int = 2,
    bounds: SearchBounds | None = None,
) -> tuple[int, int, float]:
    """Compress or decompress until the minimised state has the target pressure.

    Coarse minimisations until ``|p / pressure - 1| <= pressure_rtol``, then the
    same state minimised down to round-off and, when its pressure has moved out of
    the tolerance, more round-off minimisations with the secant from there.

    Parameters
    ----------
    engine : PressureEngine
    pressure : float
    alpha : float
        Force-law exponent (the secant works on ``p**(1/(alpha-1))``).
    pressure_rtol : float
    max_minimisations : int, optional
        Overrides ``bounds.minimisations``.
    progress : callable, optional
        ``progress(stage, fraction)`` after each minimisation; the stage text ends
        with an estimate of the time left.
    dimension : int
    bounds : SearchBounds, optional

    Returns
    -------
    minimisations : int
    iterations : int
        Minimiser steps, in all.
    residual : float
        Residual of the last minimisation.

    Raises
    ------
    SearchBoundError
        When a bound is reached first (with what was reached).
    """
    b = bounds if bounds is not None else SearchBounds()
    if max_minimisations is not None:
        b = SearchBounds(int(max_minimisations), b.steps, b.seconds)
    t0 = time.perf_counter()
    d = dimension
    expo = 1.0 / (alpha - 1.0)
    target_x = pressure**expo  # p**(1/(alpha-1)), about linear in phi near jamming
    below: tuple[float, float, int] | None = None  # (phi, p**expo, k) with p < target
    above: tuple[float, float, int] | None = None
    iterations = 0
    history: list[tuple[float, float]] = []
    polish = False  # coarse minimisations until the pressure is first within tolerance
    k = 0
    phi = p = residual = float("nan")
    while True:
        elapsed = time.perf_counter() - t0
        bound = None
        if k >= b.minimisations:
            bound = f"{b.minimisations} minimisations"
        elif k and iterations >= b.steps:
            bound = f"{b.steps} steps"
        elif k and elapsed >= b.seconds:
            bound = f"{b.seconds:g} s"
        if bound is not None:
            raise SearchBoundError(bound, pressure, p, phi, residual, k, iterations, elapsed)
        k += 1
        steps, residual = engine.minimise(polish)
        iterations += steps
        phi, p, m = engine.measure()
        history.append((phi, p))
        if progress is not None:
            elapsed = time.perf_counter() - t0
            left = _eta(elapsed, k, polish, p, pressure, pressure_rtol)
            progress(
                f"minimisation {k}{' (polish)' if polish else ''}: phi = {phi:.5f}, "
                f"p = {p:.3e} (target {pressure:.3e}), residual {residual:.1e}, "
                f"{steps} steps; about {left:.0f} s left",
                min(1.0, elapsed / max(elapsed + left, 1e-9)),
            )
        if abs(p / pressure - 1.0) <= pressure_rtol:
            if polish:
                return k, iterations, residual
            # the same state, minimised down to round-off; the coarse pressures are
            # not accurate enough for the secant from now on
            polish = True
            history.clear()
            below = above = None
            continue
        xp = p**expo
        # bracket ends older than BRACKET_AGE minimisations are dropped: the packing
        # rearranges, and an old state says little about the present one
        if below is not None and k - below[2] > BRACKET_AGE:
            below = None
        if above is not None and k - above[2] > BRACKET_AGE:
            above = None
        if p < pressure:
            below = (phi, xp, k) if below is None or phi > below[0] else below
        else:
            above = (phi, xp, k) if above is None or phi < above[0] else above
        if below is not None and above is not None:
            width = (above[0] - below[0]) / above[0]
            if width <= 0.0:  # history dependence: a denser state under the target
                below, above = (None, above) if p >= pressure else (below, None)
            elif polish and width <= BRACKET_RTOL:
                # p(phi) jumps across the target (a rearrangement of the finite
                # packing): the closest state is the answer; its pressure is reported
                return k, iterations, residual
        phi_new = _next_fraction(
            [(h[0], h[1] ** expo) for h in history], target_x, below, above, m, d
        )
        engine.rescale((phi / phi_new) ** (1.0 / d))


def _next_fraction(
    history: list[tuple[float, float]],
    target_x: float,
    below: tuple[float, float, int] | None,
    above: tuple[float, float, int] | None,
    mean_overlap: float,
    d: int,
) -> float:
    """The next packing fraction: secant on ``p**(1/(alpha-1))``, kept in the bracket.

    Parameters
    ----------
    history : list of (phi, p**(1/(alpha-1)))
        Every minimisation so far, last one last.
    target_x : float
        ``p_target**(1/(alpha-1))``.
    below, above : (phi, x, minimisation) or None
        The densest state under the target and the loosest one above it.
    mean_overlap : float
        Mean overlap ``1 - r/s`` of the last state (first step only).
    d : int
    """
    jammed = [h for h in history if h[1] > 0.0]
    phi, xp = history[-1]
    if len(jammed) >= 2 and xp > 0.0 and jammed[-2][1] != jammed[-1][1]:
        (p1, x1), (p2, x2) = jammed[-2], jammed[-1]
        guess = p2 + (target_x - x2) * (p2 - p1) / (x2 - x1)
    elif xp > 0.0:
        # one jammed state: phi_c estimated by undoing the mean overlap
        phi_c = phi * (1.0 - mean_overlap) ** d if mean_overlap > 0 else phi * 0.99
        guess = phi_c + (phi - phi_c) * target_x / xp
    else:  # unjammed: compress
        guess = phi * 1.01
    lo = below[0] if below is not None else 0.0
    hi = above[0] if above is not None else 1.0
    stalled = abs(guess - phi) <= 1e-14 * phi
    if stalled or not (lo < guess < hi):
        if below is not None and above is not None:
            guess = 0.5 * (lo + hi)
        elif above is None:
            guess = max(guess, lo * 1.01)
        else:
            guess = min(guess, hi * 0.999)
    # never more than MAX_STEP (relative) at once
    guess = min(max(guess, phi * (1.0 - MAX_STEP)), phi * (1.0 + MAX_STEP))
    return float(min(max(guess, 1e-3), 0.99))
