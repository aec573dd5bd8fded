"""Memory and time of building large arrays, estimated before anything is allocated.

:meth:`PeriodicArray.supercell <granstress.model.array.PeriodicArray.supercell>` of
``S`` holds ``|det S|`` copies of every grain and contact, and on the way enumerates
a grid of integer translations around the supercell (about ``d^d |det S|`` points
for a diagonal ``S``). :func:`supercell_estimate` turns these sizes into an
:class:`~granstress.core.estimates.Estimate`; :func:`check_supercell` refuses a
supercell that cannot fit in the memory available (or would take longer than
:data:`~granstress.core.estimates.MAX_SECONDS`) with the estimate, so that
``lattice --supercell 100000 100000`` ends with one line naming the need and the
memory available instead of numpy's allocation error.

The coefficients are the peak memory traced by ``tracemalloc`` and the time of
``supercell`` on square, honeycomb, fcc and diamond arrays of 1,600 to 90,000
copies: about 70 bytes per grid point, 150 per grain copy and 200 per contact copy
(the fits reproduce the measured peaks to within 3%), and 12 us per contact copy on
a busy machine (load average 17 on 2 cores).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from granstress.core.estimates import Estimate, check_fits

__all__ = [
    "CONTACT_BYTES",
    "GRAIN_BYTES",
    "GRID_BYTES",
    "check_supercell",
    "supercell_estimate",
    "translation_grid_points",
]


class _Cell(Protocol):
    """What the estimate reads of a :class:`~granstress.model.array.PeriodicArray`
    (this module is imported by it, so it does not import it back)."""

    @property
    def n_grains(self) -> int: ...

    @property
    def n_contacts(self) -> int: ...


#: Peak bytes per point of the grid of candidate translations.
GRID_BYTES = 70.0

#: Peak bytes per grain copy (its name, centre and the copies on the way).
GRAIN_BYTES = 150.0

#: Peak bytes per contact copy (endpoints, offsets, point, normal and temporaries).
CONTACT_BYTES = 200.0

#: Seconds per contact copy, per grain copy and per grid point (a busy machine).
_CONTACT_SECONDS = 1.2e-5
_GRAIN_SECONDS = 3e-6
_GRID_SECONDS = 2e-7


def translation_grid_points(S: np.ndarray) -> float:
    """Points of the grid of integer translations the supercell builder scans.

    Along axis ``i`` the builder scans from ``floor(min(0, d min S[:, i])) - 1`` to
    ``ceil(max(0, d max S[:, i])) + 1``; the grid is the product of these ranges.

    Parameters
    ----------
    S : numpy.ndarray, shape (d, d)
        The integer supercell matrix.

    Returns
    -------
    float
        The number of points (a float: it may exceed every integer type).
    """
    S = np.asarray(S, dtype=float)
    d = S.shape[0]
    total = 1.0
    for i in range(d):
        lo = math.floor(min(0.0, float(S[:, i].min()) * d)) - 1
        hi = math.ceil(max(0.0, float(S[:, i].max()) * d)) + 2
        total *= hi - lo
    return total


def supercell_estimate(array: _Cell, S: np.ndarray) -> Estimate:
    """Memory and time of ``array.supercell(S)``.

    Parameters
    ----------
    array : PeriodicArray
        The primitive cell.
    S : numpy.ndarray, shape (d, d)
        The integer supercell matrix.

    Returns
    -------
    Estimate
        The peak bytes and the seconds of building the supercell (not of writing it).
    """
    S = np.asarray(S, dtype=float)
    copies = abs(float(np.linalg.det(S)))
    grains = copies * array.n_grains
    contacts = copies * array.n_contacts
    grid = translation_grid_points(S)
    nbytes = GRID_BYTES * grid + GRAIN_BYTES * grains + CONTACT_BYTES * contacts
    seconds = _GRID_SECONDS * grid + _GRAIN_SECONDS * grains + _CONTACT_SECONDS * contacts
    what = f"a supercell of {copies:.4g} copies ({grains:.4g} grains, {contacts:.4g} contacts)"
    return Estimate(what, nbytes, seconds)


def check_supercell(array: _Cell, S: np.ndarray, field: str = "supercell") -> None:
    """Refuse a supercell that cannot be built in the memory available.

    Parameters
    ----------
    array : PeriodicArray
        The primitive cell.
    S : numpy.ndarray, shape (d, d)
        The integer supercell matrix.
    field : str
        The field named by the error.

    Raises
    ------
    InputError
        With :func:`supercell_estimate` and the memory available
        (:func:`granstress.core.estimates.check_fits`).
    """
    check_fits(supercell_estimate(array, S), field, "use a smaller supercell")
