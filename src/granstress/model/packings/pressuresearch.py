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
from collections.abc import Callable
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
    max_minimisations: int = 80,
    progress: ProgressFn | None = None,
    dimension: int = 2,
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
    max_minimisations : int
    progress : callable, optional
    dimension : int

    Returns
    -------
    minimisations : int
    iterations : int
        Minimiser steps, in all.
    residual : float
        Residual of the last minimisation.

    Raises
    ------
    SingularSystemError
        When the pressure is not reached.
    """
    d = dimension
    expo = 1.0 / (alpha - 1.0)
    target_x = pressure**expo  # p**(1/(alpha-1)), about linear in phi near jamming
    below: tuple[float, float, int] | None = None  # (phi, p**expo, k) with p < target
    above: tuple[float, float, int] | None = None
    iterations = 0
    history: list[tuple[float, float]] = []
    polish = False  # coarse minimisations until the pressure is first within tolerance
    k = 0
    while k < max_minimisations:
        k += 1
        steps, residual = engine.minimise(polish)
        iterations += steps
        phi, p, m = engine.measure()
        history.append((phi, p))
        if progress is not None:
            progress(
                f"minimisation {k}: phi = {phi:.5f}, p = {p:.3e} (target {pressure:.3e})",
                min(1.0, 1.0 / (1.0 + abs(math.log(max(p, 1e-300) / pressure)))),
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
    raise SingularSystemError(
        f"the pressure did not reach {pressure:g} within {max_minimisations} minimisations "
        f"(last p = {history[-1][1]:.3g} at phi = {history[-1][0]:.5f})"
    )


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

