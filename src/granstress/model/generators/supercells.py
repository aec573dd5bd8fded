"""Supercells and disorder: every grain and contact of a cell moved independently, by an
amplitude per grain in units of the primitive cell's length."""

from __future__ import annotations

from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.model.generators.parameters import (
    Parameter,
    _check_float,
)

#: Largest accepted disorder amplitude (per grain, in primitive cell lengths).
MAX_DISORDER = 0.5


def _check_disorder(amplitude: Any) -> float:
    p = Parameter("disorder", "float", 0.0, "disorder amplitude", 0.0, MAX_DISORDER)
    return _check_float(p, amplitude)


def supercell_matrix(supercell: Any, d: int) -> np.ndarray:
    """The integer supercell matrix S of a diagonal (d integers) or a full d x d matrix.

    Parameters
    ----------
    supercell : array_like
        ``d`` positive integers (the diagonal of S) or an integer d x d matrix.
    d : int
        Space dimension.

    Returns
    -------
    ndarray of int, shape (d, d)

    Raises
    ------
    InputError
        Field ``supercell``: wrong shape, not integers, singular.
    """
    try:
        a = np.asarray(supercell, dtype=float)
    except (TypeError, ValueError):
        raise InputError("supercell", f"must be {d} integers, got {supercell!r}") from None
    if a.ndim == 1:
        if a.shape != (d,):
            raise InputError("supercell", f"must be {d} integers (one per axis), got {a.size}")
        if np.any(a < 1):
            raise InputError("supercell", "every diagonal entry must be a positive integer")
        a = np.diag(a)
    if a.shape != (d, d):
        raise InputError("supercell", f"must be {d} integers or a {d} x {d} integer matrix")
    if not np.all(np.isfinite(a)) or np.any(a != np.round(a)):
        raise InputError("supercell", "entries must be integers")
    S = np.round(a).astype(np.int64)
    if round(abs(np.linalg.det(S.astype(float)))) == 0:
        raise InputError("supercell", "must be a non-singular integer matrix")
    return S


def disorder(
    array: PeriodicArray,
    amplitude: float,
    seed: int | np.random.Generator | np.random.SeedSequence,
    length: float | None = None,
    description: str | None = None,
) -> PeriodicArray:
    """A copy of ``array`` with every grain and contact moved independently.

    Each component of every grain centre moves by ``amplitude * length * u`` with
    ``u`` uniform in [-1, 1]; so do the contact points. Contacts between two
    frictionless spheres stay sphere contacts: their point is put at the middle of
    the new branch vector and their normal along it (the grains stay spheres).
    Every other normal is tilted by a Gaussian of standard deviation
    ``amplitude / sqrt(d)`` per component (about ``amplitude`` radians). The lattice,
    the contact graph and the friction flags do not change.

    Parameters
    ----------
    array : PeriodicArray
        The cell to disorder (usually a supercell).
    amplitude : float
        Disorder amplitude per grain, in units of ``length``; in [0, 0.5).
    seed : int, numpy.random.Generator or numpy.random.SeedSequence
        The random stream (an int or seed sequence gives the same copy every time).
    length : float, optional
        The unit of the displacements: the length ``V**(1/d)`` of the primitive cell
        that ``array`` repeats. Default: ``array.length_scale / M**(1/d)``, the
        length per grain of ``array``.

    Returns
    -------
    PeriodicArray

    Raises
    ------
    InputError
        Field ``disorder`` (amplitude out of range) or ``length``.
    """
    amplitude = _check_disorder(amplitude)
    d = array.dimension
    if length is None:
        length = array.length_scale / array.n_grains ** (1.0 / d)
    length = float(length)
    if not np.isfinite(length) or length <= 0.0:
        raise InputError("length", f"must be a positive number, got {length!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    step = amplitude * length
    centers = array.centers + step * rng.uniform(-1.0, 1.0, size=array.centers.shape)
    g, h = array.between[:, 0], array.between[:, 1]
    branch = centers[h] + array.translations - centers[g]
    sph = array.is_sphere[g] & array.is_sphere[h] & ~array.friction
    points = array.points + step * rng.uniform(-1.0, 1.0, size=array.points.shape)
    normals = array.normals + amplitude * rng.normal(size=array.normals.shape) / np.sqrt(d)
    points[sph] = centers[g[sph]] + 0.5 * branch[sph]
    normals[sph] = branch[sph]
    return PeriodicArray(
        array.lattice,
        array.names,
        centers,
        array.between,
        array.offsets,
        points,
        normals,
        array.friction,
        description
        if description is not None
        else f"{array.description.rstrip('.')}; disordered, amplitude {amplitude:g} per "
        f"grain (length unit {length:.6g}).",
    )


def disordered_supercell(
    array: PeriodicArray,
    supercell: Any,
    amplitude: float,
    seed: int | np.random.Generator | np.random.SeedSequence,
) -> PeriodicArray:
    """The supercell ``S`` of ``array`` with every grain and contact moved independently.

    The amplitude is per grain, in units of the length ``V**(1/d)`` of the primitive
    cell ``array`` (not of the supercell): at amplitude ``A`` every coordinate of every
    grain centre moves by at most ``A * array.length_scale``, whatever ``S``. See
    :func:`disorder` for what moves and how spheres keep their contacts on the
    branch vector.

    Parameters
    ----------
    array : PeriodicArray
        The primitive cell.
    supercell : array_like
        ``d`` positive integers (diagonal of S) or an integer d x d matrix.
    amplitude : float
        Disorder amplitude, in [0, 0.5).
    seed : int, numpy.random.Generator or numpy.random.SeedSequence
        The random stream.

    Returns
    -------
    PeriodicArray
        ``|det S| * M`` grains.
    """
    S = supercell_matrix(supercell, array.dimension)
    amplitude = _check_disorder(amplitude)
    big = array.supercell(S)
    rows = ";".join(",".join(str(int(v)) for v in r) for r in S)
    what = f"seed={seed}" if isinstance(seed, int | np.integer) else "random stream"
    text = (
        f"Disordered supercell S = [{rows}] ({big.n_grains} grains) of: "
        f"{array.description.rstrip('.')}; every grain and contact moved independently, "
        f"amplitude {amplitude:g} per grain in primitive cell lengths "
        f"({array.length_scale:.6g}), {what}."
    )
    return disorder(big, amplitude, seed, length=array.length_scale, description=text)
