"""Compiled inner loops of the jamming minimisers (numba).

The forces and energy of the soft grains summed over a neighbour list, and whole
blocks of FIRE steps, compiled with numba (a dependency of granstress). The pure
numpy versions in :mod:`~granstress.model.packings.softgrains` and
:mod:`~granstress.model.packings.minimisers` compute the same quantities (the tests
compare them); the compiled ones avoid the multithreaded BLAS dot products and the
temporaries of every step, which on a busy two-core machine cost most of the time
of a FIRE step above 10^4 grains.

Every function here is serial (no ``parallel=True``): the summation order, and so
the minimum FIRE finds, is the same on every run.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def pair_forces(
    x: np.ndarray,
    pi: np.ndarray,
    pj: np.ndarray,
    inv_s: np.ndarray,
    box: float,
    alpha: float,
    F: np.ndarray,
) -> tuple[float, float, int]:
    """Net forces into ``F`` (N, d); returns (energy, sum of contact forces, contacts).

    ``pi, pj`` are the candidate pairs of the neighbour list and ``inv_s`` the inverse
    contact distances ``1 / (R_i + R_j)``; a pair is a contact when it overlaps.
    """
    n, d = x.shape
    for a in range(n):
        for b in range(d):
            F[a, b] = 0.0
    dx = np.empty(d)
    half = 0.5 * box
    energy = 0.0
    fsum = 0.0
    nc = 0
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        r2 = 0.0
        for b in range(d):
            t = x[j, b] - x[i, b]
            # nearest image (grains stay within a few diameters of the box)
            while t > half:
                t -= box
            while t < -half:
                t += box
            dx[b] = t
            r2 += t * t
        s_inv = inv_s[k]
        if r2 * s_inv * s_inv >= 1.0:
            continue
        r = math.sqrt(r2)
        ov = 1.0 - r * s_inv
        if ov <= 0.0:
            continue
        if alpha == 2.0:
            f = ov * s_inv
            energy += 0.5 * ov * ov
        elif alpha == 2.5:
            sq = math.sqrt(ov)
            f = ov * sq * s_inv
            energy += 0.4 * ov * ov * sq
        else:
            f = ov ** (alpha - 1.0) * s_inv
            energy += ov**alpha / alpha
        fsum += f
        nc += 1
        w = f / r
        for b in range(d):
            fb = w * dx[b]
            F[j, b] += fb
            F[i, b] -= fb
    return energy, fsum, nc


@njit(cache=True)
def max_displacement2(x: np.ndarray, ref: np.ndarray) -> float:
    """Largest squared displacement of a grain between ``ref`` and ``x``."""
    n, d = x.shape
    best = 0.0
    for a in range(n):
        s = 0.0
        for b in range(d):
            t = x[a, b] - ref[a, b]
            s += t * t
        if s > best:
            best = s
    return best


@njit(cache=True)
def abs_max(F: np.ndarray) -> float:
    """Largest absolute entry."""
    best = 0.0
    for v in F.ravel():
        a = abs(v)
        if a > best:
            best = a
    return best


@njit(cache=True)
def fire_block(
    x: np.ndarray,
    v: np.ndarray,
    F: np.ndarray,
    state: np.ndarray,
    pi: np.ndarray,
    pj: np.ndarray,
    inv_s: np.ndarray,
    box: float,
    alpha: float,
    ref: np.ndarray,
    limit2: float,
    ftol: float,
    max_steps: int,
) -> tuple[int, int]:
    """FIRE steps in place until converged, the neighbour list is stale or ``max_steps``.

    ``F`` holds the forces at ``x`` on entry and on return. ``state`` is
    ``[dt, a, n_pos, dt_max, fmean]`` (updated in place; ``fmean`` the mean contact
    force at ``x``). The FIRE 2.0 rules of :func:`~granstress.model.packings.minimisers.fire`.

    Returns
    -------
    steps : int
        Steps taken.
    status : int
        0: converged (largest net force at most ``ftol`` times the mean contact force,
        or no contact); 1: a grain moved more than ``sqrt(limit2)`` from ``ref`` (the
        neighbour list must be rebuilt); 2: ``max_steps`` taken.
    """
    alpha0, f_alpha, f_inc, f_dec, n_min = 0.1, 0.99, 1.1, 0.5, 5
    dt, a, n_pos, dt_max, fmean = state[0], state[1], int(state[2]), state[3], state[4]
    n, d = x.shape
    steps = 0
    status = 2
    while steps < max_steps:
        if fmean == 0.0 or abs_max(F) <= ftol * fmean:
            status = 0
            break
        P = 0.0
        for i in range(n):
            for b in range(d):
                P += F[i, b] * v[i, b]
        if P > 0.0:
            n_pos += 1
            if n_pos > n_min:
                dt = min(dt * f_inc, dt_max)
                a *= f_alpha
        else:
            n_pos = 0
            dt = max(dt * f_dec, 1e-3 * dt_max)
            a = alpha0
            for i in range(n):
                for b in range(d):
                    x[i, b] -= 0.5 * dt * v[i, b]
                    v[i, b] = 0.0
        vv = 0.0
        ff = 0.0
        for i in range(n):
            for b in range(d):
                v[i, b] += dt * F[i, b]
                vv += v[i, b] * v[i, b]
                ff += F[i, b] * F[i, b]
        if ff > 0.0:
            c = a * math.sqrt(vv) / math.sqrt(ff)
            for i in range(n):
                for b in range(d):
                    v[i, b] = (1.0 - a) * v[i, b] + c * F[i, b]
        for i in range(n):
            for b in range(d):
                x[i, b] += dt * v[i, b]
        _, fsum, nc = pair_forces(x, pi, pj, inv_s, box, alpha, F)
        fmean = fsum / nc if nc else 0.0
        steps += 1
        if max_displacement2(x, ref) > limit2:
            status = 1
            break
    state[0], state[1], state[2], state[3], state[4] = dt, a, n_pos, dt_max, fmean
    return steps, status
