"""Arrays with two frictional grains per cell (honeycomb, diamond) and the displacement
of their intracell contact."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.model.generators.geometry import (
    _array,
    _description,
    _rng,
    _strain,
)
from granstress.model.generators.parameters import (
    _CJIT,
    _DIST,
    _check_float,
    _check_seed,
    _check_vector,
)

#: Regular honeycomb (unit bonds): lattice and the position of grain B.
HONEYCOMB_LATTICE = np.array([[np.sqrt(3.0), 0.0], [np.sqrt(3.0) / 2.0, 1.5]])
HONEYCOMB_B = np.array([np.sqrt(3.0) / 2.0, 0.5])
HONEYCOMB_OFFSETS = np.array([[0, 0], [-1, 0], [0, -1]])

#: Regular diamond (unit bonds): fcc lattice of cube edge 4/sqrt(3), B at (1,1,1)/sqrt(3).
_DIAMOND_EDGE = 4.0 / np.sqrt(3.0)
DIAMOND_LATTICE = (
    0.5 * _DIAMOND_EDGE * np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
)
DIAMOND_B = np.ones(3) / np.sqrt(3.0)
DIAMOND_OFFSETS = np.array([[0, 0, 0], [-1, 0, 0], [0, -1, 0], [0, 0, -1]])


def _two_grain(
    L: np.ndarray,
    b: np.ndarray,
    offsets: np.ndarray,
    c: np.ndarray,
    jitter: np.ndarray,
    description: str,
) -> PeriodicArray:
    R = offsets @ L
    bonds = b + R
    points = 0.5 * bonds  # intercell contacts at bond midpoints; centroid = b / 2
    points = points + jitter
    intra = int(np.flatnonzero(~np.any(offsets, axis=1))[0])
    # The centroid of the intercell contacts (both sides) with the jitter applied:
    mask = np.arange(len(offsets)) != intra
    cen = np.mean(np.concatenate([points[mask], points[mask] - R[mask]]), axis=0)
    points[intra] = cen + c
    return _array(
        L, ("A", "B"), np.array([np.zeros_like(b), b]), [(0, 1)] * len(offsets), offsets,
        points, bonds, True, description,
    )  # fmt: skip


def _perturbed_two_grain(
    lattice: np.ndarray,
    b: np.ndarray,
    offsets: np.ndarray,
    c: Any,
    distortion: Any,
    contact_jitter: Any,
    seed: Any,
    title: str,
) -> PeriodicArray:
    """Shared body of :func:`honeycomb` and :func:`diamond` (checks, random strain,
    random shift of B and of the intercell contacts, description)."""
    d = lattice.shape[1]
    c = _check_vector("c", c, d)
    distortion = _check_float(_DIST, distortion)
    contact_jitter = _check_float(_CJIT, contact_jitter)
    seed = _check_seed(seed)
    rng = _rng(seed)
    F = _strain(rng, d, distortion)
    L = lattice @ F.T
    b = F @ b
    jit = np.zeros((len(offsets), d))
    if rng is not None:
        b = b + 0.5 * distortion * rng.uniform(-1.0, 1.0, size=d)
        jit[1:] = contact_jitter * rng.uniform(-1.0, 1.0, size=(len(offsets) - 1, d))
    return _two_grain(
        L, b, offsets, c, jit,
        _description(
            title, seed, {"c": c}, {"distortion": distortion, "contact_jitter": contact_jitter}
        ),
    )  # fmt: skip


def honeycomb(
    c: Sequence[float] = (0.0, 0.0),
    distortion: float = 0.15,
    contact_jitter: float = 0.0,
    seed: int | None = None,
) -> PeriodicArray:
    """Two frictional grains per cell on a honeycomb (z = 3).

    Grain A at the origin, B at ``b``; contacts A-B with offsets (0, 0), (-1, 0),
    (0, -1). The intercell contacts (1, 2) sit at the bond midpoints; the intracell
    contact (0) sits at the centroid of the four intercell contact points around
    the A-B pair (``p1, p2`` seen from A, ``p1 - R1, p2 - R2`` seen from B) displaced
    by ``c`` (see :func:`intracell_displacement`).

    Parameters
    ----------
    c : sequence of 2 floats
        Displacement of the intracell contact from that centroid.
    distortion : float
        Amplitude of the random affine strain of the lattice and of the random
        shift of B (with ``seed`` only).
    contact_jitter : float
        Amplitude of a random shift of the intercell contact points off the bond
        midpoints (with ``seed`` only). Non-zero values break the pairing of the
        intercell contacts that the paper's honeycomb law assumes.
    seed : int, optional
        Random seed; ``None`` gives the regular honeycomb.

    Returns
    -------
    PeriodicArray

    Notes
    -----
    At ``c = 0`` (and no contact jitter) the array is centrosymmetric about the
    intracell contact, the torque balances of A and B coincide at k = 0 and the
    array is DL; otherwise it is GL with ``c x sigma x (a1 - a2) = 0``.
    """
    return _perturbed_two_grain(
        HONEYCOMB_LATTICE, HONEYCOMB_B, HONEYCOMB_OFFSETS, c, distortion, contact_jitter, seed,
        "Two frictional grains per cell on a honeycomb (z = 3)",
    )  # fmt: skip


def diamond(
    c: Sequence[float] = (0.0, 0.0, 0.0),
    distortion: float = 0.15,
    contact_jitter: float = 0.0,
    seed: int | None = None,
) -> PeriodicArray:
    """Two frictional grains per cell on a diamond lattice (z = 4).

    Grain A at the origin, B at ``b``; contacts A-B with offsets 0, -e1, -e2, -e3.
    The three intercell contacts sit at the bond midpoints and the intracell one at
    the centroid of the six intercell contact points around the A-B pair,
    displaced by ``c``.

    Parameters
    ----------
    c : sequence of 3 floats
        Displacement of the intracell contact from that centroid.
    distortion : float
        Amplitude of the random affine strain and of the random shift of B (with
        ``seed`` only).
    contact_jitter : float
        Amplitude of a random shift of the intercell contact points off the bond
        midpoints (with ``seed`` only).
    seed : int, optional
        Random seed; ``None`` gives the regular diamond lattice.

    Returns
    -------
    PeriodicArray

    Notes
    -----
    At ``c = 0`` the array is DL. At ``c != 0`` with midpoint intercell contacts
    the k = 0 torque constraint is ``c x sigma.s = 0`` with
    ``s = a1 x a2 + a2 x a3 + a3 x a1``, whose component along ``c`` vanishes
    identically: only two linear equations, four supported stresses, class
    ``mixed`` (one further equation is differential). Intercell contacts moved off
    the midpoints (``contact_jitter > 0``) give three linear equations (GL).
    """
    return _perturbed_two_grain(
        DIAMOND_LATTICE, DIAMOND_B, DIAMOND_OFFSETS, c, distortion, contact_jitter, seed,
        "Two frictional grains per cell on a diamond lattice (z = 4)",
    )  # fmt: skip


def _intracell_split(array: PeriodicArray) -> tuple[int, np.ndarray]:
    """Index of the unique intracell contact of a two-grain array and the others."""
    if array.n_grains != 2:
        raise InputError("grains", "intracell displacement needs exactly two grains per cell")
    intra = np.flatnonzero(
        ~np.any(array.offsets, axis=1) & (array.between[:, 0] != array.between[:, 1])
    )
    if len(intra) != 1:
        raise InputError("contacts", "need exactly one contact between the two grains of a cell")
    others = np.setdiff1d(np.arange(array.n_contacts), intra)
    if np.any(array.between[others, 0] == array.between[others, 1]):
        raise InputError("contacts", "every intercell contact must join the two different grains")
    return int(intra[0]), others


def intracell_displacement(array: PeriodicArray) -> np.ndarray:
    """Displacement c of the intracell contact from the centroid of the intercell ones.

    For a two-grain array (honeycomb, diamond) with one contact between the two
    grains of the same cell and the others between the cells: every intercell
    contact c at point ``p_c`` (frame of its first grain in cell 0) is counted twice,
    at ``p_c`` (next to its first grain in cell 0) and at ``p_c - R_c`` (next to its
    second grain in cell 0); c is the intracell contact point minus the centroid of
    these 2(C - 1) points. The result does not depend on how the contacts are
    oriented.

    Parameters
    ----------
    array : PeriodicArray
        A two-grain array.

    Returns
    -------
    ndarray, shape (d,)
    """
    intra, others = _intracell_split(array)
    pts = array.points[others]
    R = array.translations[others]
    centroid = np.mean(np.concatenate([pts, pts - R]), axis=0)
    return array.points[intra] - centroid
