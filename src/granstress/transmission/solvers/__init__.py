"""Solvers of the slab system ``A x_t + sum_s B_s x_{t-s} + F_t = 0`` (see
:mod:`granstress.transmission.slab`).

One entry point, :func:`solve`, dispatches on ``method`` to one module per backend,
all returning the same :class:`~granstress.transmission.slabresponse.SlabResponse`:

``"fft"`` (periodic sides, the default there)
    :mod:`.fourier`: one small system per wavenumber, swept down the layers.
``"splu"`` (any sides)
    :mod:`.superlu`: the layer block factorised once with SuperLU, swept down the
    layers; non-square blocks in the least-squares or minimum-norm sense.
``"spsolve"``
    :mod:`.spsolve`: the whole sparse system at once, the measured baseline.

:func:`stream` is the streaming FFT solve that keeps a few layers only.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from granstress.core.errors import InputError
from granstress.transmission.loads import Load
from granstress.transmission.slab import Slab
from granstress.transmission.slabresponse import SlabResponse, StreamResponse
from granstress.transmission.solvers.common import (
    MAX_AMPLIFICATION,
    METHODS,
    Progress,
    as_loads,
    partial_residual,
    residual,
)
from granstress.transmission.solvers.fourier import fourier_layers, solve_fft, stream_fft
from granstress.transmission.solvers.spsolve import solve_spsolve
from granstress.transmission.solvers.superlu import solve_splu

__all__ = ["MAX_AMPLIFICATION", "METHODS", "fourier_layers", "residual", "solve", "stream"]

SINGULAR_MODES = ("raise", "lstsq")


def _check_options(method: str, singular: str) -> None:
    if method not in METHODS:
        raise InputError("method", f"must be one of {', '.join(METHODS)}")
    if singular not in SINGULAR_MODES:
        raise InputError("singular", "must be 'raise' or 'lstsq'")


def solve(
    slab: Slab,
    load: Load | Sequence[Load] | None = None,
    method: str = "auto",
    singular: str = "raise",
    progress: Progress | None = None,
    max_amplification: float | None = MAX_AMPLIFICATION,
) -> SlabResponse | list[SlabResponse]:
    """Solve a slab under one load or several (vectorised over the loads).

    Parameters
    ----------
    slab : Slab
    load : Load or sequence of Load, optional
        Default: :meth:`Slab.point_load` with its defaults.
    method : {"auto", "fft", "splu", "spsolve"}
        ``auto`` picks ``fft`` for periodic sides and ``splu`` otherwise.
    singular : {"raise", "lstsq"}
        What to do with a singular or ill-conditioned layer block: raise
        :class:`~granstress.core.errors.SingularSystemError` (default) or, with the FFT
        solver, take the least-squares (pseudo-inverse) solution per wavenumber.
    progress : callable, optional
        ``progress(stage, fraction)`` during long sweeps.
    max_amplification : float or None
        Refuse (FFT solver) a slab whose layer transfer amplifies some wavenumber by more
        than this over its depth; ``None`` solves anyway (the conditioning is reported).

    Returns
    -------
    SlabResponse or list of SlabResponse
        One response per load (a list when a sequence was given).

    Raises
    ------
    InputError
        On a bad method, singular mode or load.
    SingularSystemError
        When the slab system is singular or ill-conditioned and ``singular="raise"``.
    """
    _check_options(method, singular)
    loads, one = as_loads(slab, load)
    if method == "auto":
        method = "fft" if slab.sides == "periodic" else "splu"
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    if method == "fft":
        X, cond, timings = solve_fft(slab, loads, singular, max_amplification, progress)
    elif method == "splu":
        X, cond = solve_splu(slab, loads, progress)
        timings["factorize_and_sweep"] = time.perf_counter() - t0
    else:
        X, cond = solve_spsolve(slab, loads)
        timings["assemble"] = cond.pop("assemble_s")
        timings["spsolve"] = time.perf_counter() - t0 - timings["assemble"]
    t3 = time.perf_counter()
    F = np.stack([slab.load_array(ld).reshape(slab.depth, -1) for ld in loads])
    res = residual(slab, X, F)
    timings["residual"] = time.perf_counter() - t3
    timings["solve_total"] = time.perf_counter() - t0
    out = [
        SlabResponse(slab, ld, X[k], float(res[k]), method, cond, dict(timings))
        for k, ld in enumerate(loads)
    ]
    return out[0] if one else out


def _stream_depths(slab: Slab, depths: Sequence[int] | None, n_depths: int) -> np.ndarray:
    H = slab.depth
    if depths is None:
        depths = np.unique(np.linspace(0, H - 1, min(n_depths, H)).round().astype(int))
    out = np.unique(np.asarray(depths, dtype=int))
    if out.size and (out.min() < 0 or out.max() >= H):
        raise InputError("depths", f"must be layers in 0..{H - 1}")
    return out


def _layer_totals(slab: Slab, load: Load) -> np.ndarray:
    """Force crossing every cut = load on the layers above it (force balance), (H, d)."""
    F_layers = np.zeros((slab.depth, slab.dimension))
    for u in load.uniform:
        f = np.asarray(u.force) * len(u.grains) * slab.n_cells_layer
        F_layers[slice(None) if u.layers is None else list(u.layers)] += f
    for p in load.points:
        F_layers[p.layer] += np.asarray(p.force)
    return np.cumsum(F_layers, axis=0)


def stream(
    slab: Slab,
    load: Load | None = None,
    depths: Sequence[int] | None = None,
    n_depths: int = 16,
    singular: str = "raise",
    progress: Progress | None = None,
    max_amplification: float | None = MAX_AMPLIFICATION,
) -> StreamResponse:
    """Streaming FFT solve: memory grows with the width only.

    Only the transmitted-force profiles at chosen depths are kept (and the contact
    forces of those layers), plus the total force crossing every cut. The residual is
    evaluated on the kept layers (each with the layers above it that it couples to).

    Parameters
    ----------
    slab : Slab
        A slab with periodic sides.
    load : Load, optional
        Default: the default point load.
    depths : sequence of int, optional
        Layers (from the top) whose cut below is recorded; default ``n_depths`` layers
        evenly spread from the load down to the bottom.
    n_depths : int
        Number of default depths.
    singular : {"raise", "lstsq"}
    progress : callable, optional
    max_amplification : float or None
        As in :func:`solve`.

    Returns
    -------
    StreamResponse

    Raises
    ------
    InputError
        On several loads or depths outside the slab.
    SingularSystemError
        As in :func:`solve`.
    """
    loads, _ = as_loads(slab, load)
    if len(loads) != 1:
        raise InputError("load", "streaming solves one load at a time")
    depths_a = _stream_depths(slab, depths, n_depths)
    t0 = time.perf_counter()
    need, X, cond, timings = stream_fft(
        slab, loads[0], depths_a, singular, max_amplification, progress
    )
    t3 = time.perf_counter()
    F_need = slab.load_array(loads[0], need) if len(need) else None
    res = partial_residual(slab, need, X, F_need, depths_a, slab.max_span)
    timings["residual"] = time.perf_counter() - t3
    total = _layer_totals(slab, loads[0])
    timings["solve_total"] = time.perf_counter() - t0
    return StreamResponse(slab, loads[0], need, X, depths_a, total, res, cond, timings)
