"""Stability of a layer choice: which cut of an array gives a well-posed slab.

:func:`stable_layer` picks the 2D layer vector whose top-loaded slab neither has a
singular layer block nor modes growing with depth. :func:`layer_block_singularity` says
whether the layer block of a cut is singular at ``q = 0`` (the solver then refuses the
slab), :func:`mode_warnings` turns the Bloch dispersion along the depth into plain
warnings for a slab of a given depth, and :func:`layer_verdict` combines both for the
``modes`` command: a cut can be stable in depth and still singular at ``q = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.errors import GranstressError, InputError, SingularSystemError
from granstress.model.array import PeriodicArray
from granstress.periodic.analysis import analyze
from granstress.transmission.dispersion import Dispersion
from granstress.transmission.dispersion import warnings as dispersion_warnings
from granstress.transmission.slab import Slab, build_slab, layer_basis
from granstress.transmission.solvers.common import SINGULAR_RTOL
from granstress.transmission.solvers.fourier import fourier_layers, layer_symbols, singular_reason

__all__ = [
    "GROWTH_WARNING",
    "STABLE_RADIUS_TOL",
    "LayerChoice",
    "LayerVerdict",
    "layer_block_singularity",
    "layer_verdict",
    "mode_warnings",
    "stable_layer",
]

#: Warn when some slab mode grows by more than this factor over the depth.
GROWTH_WARNING = 1e3


@dataclass(frozen=True)
class LayerChoice:
    """Outcome of :func:`stable_layer`.

    Attributes
    ----------
    layer : tuple of int
        The chosen layer vector (lattice coordinates).
    transfer_radius : float
        Largest |eigenvalue| of the layer transfer over the sampled wavenumbers
        (1 means no mode grows with depth).
    candidates : list of dict
        Every layer vector tried, with its transfer radius (inf when its layer block
        is singular) and ``steepness``, the smallest |sin| of the angle between a ray
        of the law and the layer.
    """

    layer: tuple[int, ...]
    transfer_radius: float
    candidates: list

    @property
    def stable(self) -> bool:
        """No mode grows with depth (radius within 1e-6 of 1 or below)."""
        return self.transfer_radius <= 1.0 + STABLE_RADIUS_TOL

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``layer_choice`` of ``respond --json``)."""
        return {
            "layer": list(self.layer),
            "transfer_radius": self.transfer_radius,
            "stable": self.stable,
            "candidates": self.candidates,
        }


#: Transfer radii up to 1 + this count as neutral (no growth with depth).
STABLE_RADIUS_TOL = 1e-6


def stable_layer(array: PeriodicArray, max_index: int = 3, width: int = 64) -> LayerChoice:
    """Choose the 2D layer vector whose top-loaded slab is best conditioned.

    Tries every primitive layer vector ``(I, J)`` with ``|I|, |J| <= max_index`` (one
    of each pair of opposite vectors), measures the spectral radius of the layer
    transfer of a periodic slab ``width`` cells wide (all its wavenumbers), and
    picks, among the neutral ones (radius 1: no mode grows with depth), the one whose
    rays cross the layers most steeply (largest smallest ``|sin|`` of the angle between
    a ray and the layer; ties go to the smaller indices). When no candidate is
    neutral the smallest radius wins, and :attr:`LayerChoice.stable` is False.

    Parameters
    ----------
    array : PeriodicArray
        A 2D array.
    max_index : int
        Largest |I|, |J| tried.
    width : int
        Cells along the layer in the test slab (its wavenumber sampling).

    Returns
    -------
    LayerChoice

    Raises
    ------
    InputError
        For a 3D array or ``max_index < 1``.
    """
    if array.dimension != 2:
        raise InputError("layer", "automatic layer choice is implemented for 2D arrays")
    if max_index < 1:
        raise InputError("max_index", "must be at least 1")
    cands = []
    for i in range(0, max_index + 1):
        for j in range(-max_index, max_index + 1):
            if (i == 0 and j <= 0) or math.gcd(i, j) != 1:
                continue
            cands.append((i, j))
    cands.sort(key=lambda v: (abs(v[0]) + abs(v[1]), -v[0], -v[1]))
    rays = analyze(array).rays
    tried = []
    for v in cands:
        slab = build_slab(array, width, 2, layer=v)
        try:
            fl = fourier_layers(slab, singular="raise", max_amplification=None)
            rad = float(fl.conditioning["transfer_radius"])
        except SingularSystemError:
            rad = float("inf")
        L = np.asarray(v, dtype=float) @ array.lattice
        L /= np.linalg.norm(L)
        steep = min((abs(L[0] * t[1] - L[1] * t[0]) for t in rays), default=1.0)
        tried.append({"layer": list(v), "transfer_radius": rad, "steepness": float(steep)})
    radii = [t["transfer_radius"] for t in tried]
    neutral = [k for k, r in enumerate(radii) if r <= 1 + STABLE_RADIUS_TOL]
    if neutral:
        # among neutral slabs prefer rays that cross the layers steeply: a ray at a
        # grazing angle to the layers spreads into a fan (strong lattice dispersion)
        best = max(neutral, key=lambda k: (round(tried[k]["steepness"], 6), -k))
    else:
        best = int(np.argmin(radii))
    return LayerChoice(tuple(cands[best]), tried[best]["transfer_radius"], tried)


# ---------------------------------------------------------------- singular at q = 0
def _narrowest_slab(array: PeriodicArray, layer: Sequence | None) -> Slab:
    """A one-layer periodic slab just wide enough for its contacts to be distinct."""
    cell = array.with_basis(layer_basis(array, layer))
    lat = np.abs(cell.offsets[:, :-1]) if cell.n_contacts else np.zeros((1, array.dimension - 1))
    width = [2 * int(v) + 1 for v in lat.max(axis=0)]
    return build_slab(array, width, 1, layer=layer)


def layer_block_singularity(array: PeriodicArray, layer: Sequence | None = None) -> str | None:
    """Why the layer block of a cut is singular at ``q = 0``, or ``None`` when it is not.

    The FFT solver refuses a slab whose layer block ``A(q)`` is singular at some
    wavenumber of the slab; ``q = 0`` belongs to every width, so a block singular there
    (each layer carries a self-stress uniform along it: a characteristic runs parallel to
    the layers) makes every slab of this cut singular, whatever its width and depth.

    Parameters
    ----------
    array : PeriodicArray
    layer : sequence, optional
        Layer vector(s), see :func:`~granstress.transmission.slab.layer_basis`.

    Returns
    -------
    str or None
        The reason in words (the solver's own wording), or ``None``.
    """
    slab = _narrowest_slab(array, layer)
    E, U = slab.rows_per_cell, slab.cell.n_unknowns
    q0 = np.zeros((1, slab.n_lat))
    A0 = layer_symbols(slab.pattern, q0, slab.width, E, U, 0)[0]
    sv = np.linalg.svd(A0, compute_uv=False)
    smax = float(sv.max()) if sv.size else 0.0
    rel = float(sv.min() / smax) if smax > 0 else 0.0
    if E != U or rel < SINGULAR_RTOL:
        return singular_reason(slab, q0[0], rel, E, U, where="q = 0")
    return None


# ---------------------------------------------------------------- growth warnings
def mode_warnings(
    array: PeriodicArray,
    depth: int,
    layer: Sequence[int] | None,
    conditioning: dict[str, Any] | None = None,
) -> list[str]:
    """Warnings from the Bloch dispersion along the depth (2D): growing modes that
    dominate a slab of this depth, or layers that are singular on their own.

    When the solver measured the layer transfer of every wavenumber of the slab
    (``amplification`` in its ``conditioning``) and it stays below
    :data:`GROWTH_WARNING`, nothing can dominate and the dispersion is not sampled.

    Parameters
    ----------
    array : PeriodicArray
    depth : int
        Layers of the slab.
    layer : sequence of int or None
        2D layer vector (default ``(1, 0)``).
    conditioning : dict, optional
        The solver's conditioning of the slab.

    Returns
    -------
    list of str
        Empty for 3D arrays and for slabs that no mode dominates.
    """
    if array.dimension != 2:
        return []
    amp = (conditioning or {}).get("amplification")
    if amp is not None and np.isfinite(amp) and amp < GROWTH_WARNING:
        return []
    lv = tuple(layer) if layer else (1, 0)
    try:
        return list(dispersion_warnings(array, depth, threshold=GROWTH_WARNING, layer=lv))
    except GranstressError as exc:
        return [f"the dispersion along the depth could not be computed: {exc}"]


# ---------------------------------------------------------------- verdict
@dataclass(frozen=True)
class LayerVerdict:
    """Whether a cut gives a well-posed top-loaded slab, from both sides.

    Attributes
    ----------
    grows : bool
        Some Bloch mode grows with depth at a sampled wavenumber (unstable in depth).
    singular_at_zero : str or None
        Why the layer block is singular at ``q = 0`` (the slab solver refuses every slab
        of this cut unless the least-squares solution is asked for), or ``None``.
    """

    grows: bool
    singular_at_zero: str | None

    @property
    def solvable(self) -> bool:
        """The slab solver accepts slabs of this cut (layer block regular at q = 0)."""
        return self.singular_at_zero is None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "grows_with_depth": self.grows,
            "singular_at_zero": self.singular_at_zero is not None,
            "singular_reason": self.singular_at_zero,
        }


def layer_verdict(array: PeriodicArray, disp: Dispersion, layer: Sequence | None) -> LayerVerdict:
    """Combine the depth dispersion of a cut with the solver's singularity test at q = 0.

    Parameters
    ----------
    array : PeriodicArray
    disp : Dispersion
        The Bloch modes of the cut.
    layer : sequence, optional
        The cut's layer vector(s).

    Returns
    -------
    LayerVerdict
    """
    return LayerVerdict(not disp.well_posed, layer_block_singularity(array, layer))
