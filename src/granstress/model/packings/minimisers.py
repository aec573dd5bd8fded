"""Energy minimisers of the soft-grain system: FIRE and Newton on the sparse Hessian.

FIRE (Bitzek et al. 2006, with the corrections of Guénolé et al. 2020) relaxes a
state to a tolerance on the largest net force over the mean contact force; Newton
steps on the backbone's sparse Hessian then bring the net force on every backbone
grain down to round-off. :func:`minimise` alternates them with tightening
tolerances.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from granstress.model.packings.softgrains import (
    SoftDisks,
    _max_stiffness,
    _scale,
    backbone_mask,
    roundoff_floor,
)

#: FIRE stops (and Newton takes over) once the largest net force on a grain is below
#: this fraction of the mean contact force: the tightest tolerance ...
FIRE_FTOL = 1e-7

#: ... and the stages on the way there (Newton is tried after each).
FIRE_STAGES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, FIRE_FTOL)

#: Minimisations to a goal of at least this residual use FIRE alone (Newton steps
#: pay off only near a settled contact network).
NEWTON_GOAL = 1e-3

#: A minimisation down to round-off stops once Newton has brought the residual within
#: this factor of :func:`roundoff_floor`.
ROUNDOFF_GOAL = 10.0

#: FIRE tolerance of the minimisations that search for the pressure (before the
#: final one, which goes down to round-off).
COARSE_FTOL = 1e-2

#: Newton steps stop when the largest net force no longer drops by this factor.
NEWTON_STALL = 0.5

#: Largest FIRE time step, in units of 1 / sqrt(2 (d + 1) k_max) (k_max the stiffest
#: contact; unit masses).
DT_FACTOR = 0.5


@dataclass
class MinimiseStats:
    """Counters of one minimisation."""

    fire_steps: int = 0
    newton_steps: int = 0
    residual: float = float("inf")


def fire(
    system: SoftDisks,
    x: np.ndarray,
    ftol: float = FIRE_FTOL,
    max_steps: int = 200_000,
    dt0: float | None = None,
) -> tuple[np.ndarray, int]:
    """FIRE minimisation (semi-implicit Euler, FIRE 2.0 rules, unit masses).

    Parameters
    ----------
    system : SoftDisks
    x : ndarray, shape (N, d)
        Start; not modified.
    ftol : float
        Stop when the largest net force is below ``ftol`` times the mean contact force.
    max_steps : int
    dt0 : float, optional
        Initial time step (default from the stiffest contact).

    Returns
    -------
    x : ndarray, shape (N, d)
    steps : int
    """
    x = x.copy()
    v = np.zeros_like(x)
    alpha0, f_alpha, f_inc, f_dec, n_min = 0.1, 0.99, 1.1, 0.5, 5
    c = system.contacts(x)
    k_max = _max_stiffness(system, c)
    dt_max = DT_FACTOR / math.sqrt(max(k_max, 1e-300) * 2.0 * (system.dimension + 1))
    dt = 0.1 * dt_max if dt0 is None else dt0
    a = alpha0
    n_pos = 0
    F, unit = system.fast_forces(x)
    for step in range(max_steps):
        if unit == 0.0 or np.max(np.abs(F)) <= ftol * unit:
            return x, step
        P = float(np.vdot(F, v))
        if P > 0:
            n_pos += 1
            if n_pos > n_min:
                dt = min(dt * f_inc, dt_max)
                a *= f_alpha
        else:
            n_pos = 0
            dt = max(dt * f_dec, 1e-3 * dt_max)
            a = alpha0
            x -= 0.5 * dt * v
            v[:] = 0.0
        v += dt * F
        vn = math.sqrt(float(np.vdot(v, v)))
        fn = math.sqrt(float(np.vdot(F, F)))
        if fn > 0:
            v = (1.0 - a) * v + (a * vn / fn) * F
        x += dt * v
        F, unit = system.fast_forces(x)
        if step % 500 == 499:  # the stiffness changes as the packing relaxes
            k_max = _max_stiffness(system, system.contacts(x))
            dt_max = DT_FACTOR / math.sqrt(max(k_max, 1e-300) * 2.0 * (system.dimension + 1))
    return x, max_steps


def newton(system: SoftDisks, x: np.ndarray, max_steps: int = 30) -> tuple[np.ndarray, int, float]:
    """Newton steps on the backbone's sparse Hessian, down to round-off.

    Rattlers and their contacts are left out; one backbone grain is held fixed
    (removing the d translations). A step is kept only when it lowers the largest
    net force on a backbone grain; the loop stops when that force no longer drops
    by the factor ``NEWTON_STALL``.

    Parameters
    ----------
    system : SoftDisks
    x : ndarray, shape (N, d)
        A state close to a minimum (after FIRE); not modified.
    max_steps : int

    Returns
    -------
    x : ndarray, shape (N, d)
    steps : int
        Newton steps kept.
    residual : float
        Largest net force on a backbone grain over the mean contact force.
    """
    d = system.dimension
    n = len(system.radii)
    x = x.copy()

    def state(x: np.ndarray):
        c = system.contacts(x)
        keep = backbone_mask(n, c["i"], c["j"], d)
        live = keep[c["i"]] & keep[c["j"]]
        cb = {k: v[live] for k, v in c.items()}
        F = system.net_forces(x, cb)
        F[~keep] = 0.0
        unit = _scale(cb)
        res = float(np.max(np.abs(F))) / unit if unit > 0 else float("inf")
        return cb, keep, F, res

    cb, keep, F, res = state(x)
    steps = 0
    for _ in range(max_steps):
        if not keep.any():
            break
        H = system.hessian(cb)
        free = np.repeat(keep, d)
        first = int(np.flatnonzero(keep)[0])
        free[first * d : first * d + d] = False
        idx = np.flatnonzero(free)
        Hf = H[idx][:, idx].tocsc()
        try:
            dxf = spla.spsolve(Hf, F.ravel()[idx])
        except (RuntimeError, ValueError):
            break
        if not np.all(np.isfinite(dxf)):
            break
        dx = np.zeros(n * d)
        dx[idx] = dxf
        dx = dx.reshape(n, d)
        for t in (1.0, 0.5, 0.25):  # backtracking on the largest net force
            xt = x + t * dx
            system.invalidate()
            cbt, keept, Ft, rest = state(xt)
            if rest < res:
                break
        if not rest < res:
            system.invalidate()
            break
        x, cb, keep, F = xt, cbt, keept, Ft
        steps += 1
        stalled = rest > NEWTON_STALL * res
        res = rest
        if stalled:
            break
    system.invalidate()
    return x, steps, res


def minimise(
    system: SoftDisks,
    x: np.ndarray,
    goal: float = 0.0,
    max_fire: int = 200_000,
) -> tuple[np.ndarray, MinimiseStats]:
    """FIRE and Newton alternately, with FIRE tolerances tightening by tens.

    FIRE relaxes to ``FIRE_STAGES[k]`` (largest net force over the mean contact
    force); Newton steps on the backbone then try to finish (not for a coarse
    ``goal >= NEWTON_GOAL``, where FIRE stops at the goal). The loop ends as soon
    as the residual is at most ``goal``; with ``goal = 0`` it ends once Newton has
    stalled at round-off after FIRE reached ``FIRE_FTOL``.

    Parameters
    ----------
    system : SoftDisks
    x : ndarray, shape (N, d)
    goal : float
        Residual (largest net force on a backbone grain over the mean contact force)
        that is good enough; 0: down to round-off.
    max_fire : int
        FIRE steps allowed per stage.

    Returns
    -------
    x : ndarray, shape (N, d)
    stats : MinimiseStats
    """
    st = MinimiseStats()
    for ftol in FIRE_STAGES:
        if ftol < goal:
            ftol = goal
        x, nf = fire(system, x, ftol=ftol, max_steps=max_fire)
        st.fire_steps += nf
        c = system.contacts(x)
        if len(c["f"]) == 0:  # unjammed
            st.residual = 0.0
            return x, st
        if goal >= NEWTON_GOAL:  # a coarse minimisation: FIRE alone is cheaper
            unit = _scale(c)
            st.residual = float(np.max(np.abs(system.net_forces(x, c)))) / unit
            return x, st
        x, nn, res = newton(system, x)
        st.newton_steps += nn
        st.residual = res
        if res <= goal or (goal == 0.0 and ftol <= FIRE_FTOL):
            return x, st
        if goal == 0.0 and nn > 0 and res <= ROUNDOFF_GOAL * roundoff_floor(system, x):
            return x, st
    return x, st


