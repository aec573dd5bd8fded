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

#: FIRE re-reads the largest contact stiffness (its largest time step) every this many
#: steps.
STIFFNESS_EVERY = 500

#: Largest FIRE time step, in units of 1 / sqrt(2 (d + 1) k_max) (k_max the stiffest
#: contact; unit masses).
DT_FACTOR = 0.5


@dataclass
class MinimiseStats:
    """Counters of one minimisation."""

    fire_steps: int = 0
    newton_steps: int = 0
    residual: float = float("inf")
    capped: bool = False


def _dt_max(system: SoftDisks, x: np.ndarray, factor: float) -> float:
    k_max = _max_stiffness(system, system.contacts(x))
    return factor / math.sqrt(max(k_max, 1e-300) * 2.0 * (system.dimension + 1))


def fire(
    system: SoftDisks,
    x: np.ndarray,
    ftol: float = FIRE_FTOL,
    max_steps: int = 200_000,
    dt0: float | None = None,
    dt_factor: float = DT_FACTOR,
) -> tuple[np.ndarray, int]:
    """FIRE minimisation (semi-implicit Euler, FIRE 2.0 rules, unit masses).

    Compiled (:func:`~granstress.model.packings.jamkernels.fire_block`) when
    ``system.compiled``, else in numpy; the same rules either way.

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
    dt_factor : float
        Largest time step in units of ``1 / sqrt(2 (d + 1) k_max)``.

    Returns
    -------
    x : ndarray, shape (N, d)
    steps : int
    """
    if system.compiled:
        return _fire_compiled(system, x, ftol, max_steps, dt0, dt_factor)
    x = x.copy()
    v = np.zeros_like(x)
    alpha0, f_alpha, f_inc, f_dec, n_min = 0.1, 0.99, 1.1, 0.5, 5
    dt_max = _dt_max(system, x, dt_factor)
    dt = 0.1 * dt_max if dt0 is None else dt0
    a = alpha0
    n_pos = 0
    F, unit = system.fast_forces(x)
    for step in range(max_steps):
        if unit == 0.0 or np.max(np.abs(F)) <= ftol * unit:
            return x, step
        # einsum, not vdot: a multithreaded BLAS dot product waits for a second
        # thread on a busy machine (8.8x slower per step at 10^4 grains)
        P = float(np.einsum("ij,ij->", F, v))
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
        vn = math.sqrt(float(np.einsum("ij,ij->", v, v)))
        fn = math.sqrt(float(np.einsum("ij,ij->", F, F)))
        if fn > 0:
            v = (1.0 - a) * v + (a * vn / fn) * F
        x += dt * v
        F, unit = system.fast_forces(x)
        if step % STIFFNESS_EVERY == STIFFNESS_EVERY - 1:  # the stiffness changes
            dt_max = _dt_max(system, x, dt_factor)
    return x, max_steps


def _fire_compiled(
    system: SoftDisks,
    x: np.ndarray,
    ftol: float,
    max_steps: int,
    dt0: float | None,
    dt_factor: float,
) -> tuple[np.ndarray, int]:
    from granstress.model.packings import jamkernels as K

    x = np.array(x, dtype=float, order="C")
    v = np.zeros_like(x)
    F = np.empty_like(x)
    dt_max = _dt_max(system, x, dt_factor)
    box, alpha = system.box, system.alpha
    limit2 = (0.5 * system.skin) ** 2

    def rebuild() -> tuple[np.ndarray, ...]:
        pi, pj, inv_s, ref = system.neighbours(x)
        _, fsum, nc = K.pair_forces(x, pi, pj, inv_s, box, alpha, F)
        return pi, pj, inv_s, ref, (fsum / nc if nc else 0.0)

    pi, pj, inv_s, ref, fmean = rebuild()
    state = np.array([0.1 * dt_max if dt0 is None else dt0, 0.1, 0.0, dt_max, fmean])
    total = 0
    since = 0
    while total < max_steps:
        block = min(max_steps - total, STIFFNESS_EVERY - since)
        steps, status = K.fire_block(
            x, v, F, state, pi, pj, inv_s, box, alpha, ref, limit2, ftol, block
        )
        total += steps
        since += steps
        if status == 0:
            break
        if status == 1:  # stale neighbour list
            pi, pj, inv_s, ref, state[4] = rebuild()
        if since >= STIFFNESS_EVERY:
            state[3] = _dt_max(system, x, dt_factor)
            since = 0
    return x, total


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
    dt_factor: float = DT_FACTOR,
) -> tuple[np.ndarray, MinimiseStats]:
    """FIRE and Newton alternately, with FIRE tolerances tightening by tens.

    FIRE relaxes to ``FIRE_STAGES[k]`` (largest net force over the mean contact
    force); Newton steps on the backbone then try to finish. A coarse
    ``goal >= NEWTON_GOAL`` is one FIRE run to the goal itself. The loop ends as soon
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
        FIRE steps allowed per stage (``stats.capped`` says when a stage used them all).
    dt_factor : float
        FIRE's largest time step (:func:`fire`).

    Returns
    -------
    x : ndarray, shape (N, d)
    stats : MinimiseStats
    """
    st = MinimiseStats()
    if goal >= NEWTON_GOAL:
        # a coarse minimisation: FIRE straight to the goal (Newton pays off only near
        # a settled contact network)
        x, nf = fire(system, x, ftol=goal, max_steps=max_fire, dt_factor=dt_factor)
        st.fire_steps += nf
        st.capped = nf >= max_fire
        c = system.contacts(x)
        unit = _scale(c)
        st.residual = float(np.max(np.abs(system.net_forces(x, c)))) / unit if unit else 0.0
        return x, st
    for ftol in FIRE_STAGES:
        if ftol < goal:
            ftol = goal
        x, nf = fire(system, x, ftol=ftol, max_steps=max_fire, dt_factor=dt_factor)
        st.fire_steps += nf
        st.capped = st.capped or nf >= max_fire
        c = system.contacts(x)
        if len(c["f"]) == 0:  # unjammed
            st.residual = 0.0
            return x, st
        x, nn, res = newton(system, x)
        st.newton_steps += nn
        st.residual = res
        if res <= goal or (goal == 0.0 and ftol <= FIRE_FTOL):
            return x, st
        if goal == 0.0 and nn > 0 and res <= ROUNDOFF_GOAL * roundoff_floor(system, x):
            return x, st
    return x, st
