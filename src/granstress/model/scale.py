"""Lengths normalised by the array's own scale before any numerics.

The statics of a rigid-grain array is invariant under a uniform scaling of all
lengths: the self-stresses (contact forces), the class, the constitutive equations
``N`` and the characteristics do not change, while quantities with the dimension of a
length (the differential term ``T`` of the first-order law, positions, fit residuals)
scale with it. An array written in metres of 1e160 (or 1e-160) therefore has the
same statics as one of unit size, but its volume, torques and tolerances overflow or
underflow float64.

:func:`normalise` divides every length by a power of two ``scale`` close to the
largest lattice-vector component, so that the scaled lattice has components of order
one. Scaling by a power of two is exact in floating point; an array whose lattice is
within :data:`UNIT_RANGE` of one is returned unchanged (``scale == 1``), and results
in length units are turned back by multiplying with ``scale``, exactly. What still
cannot be represented after the normalisation (a contact point or grain centre
:data:`MAX_LENGTH_RATIO` lattice spacings away, a lattice whose normalised volume
underflows) is refused with an :class:`~granstress.core.errors.InputError` naming the
field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray

__all__ = ["MAX_LENGTH_RATIO", "UNIT_RANGE", "Normalised", "length_unit", "normalise"]

#: Arrays whose largest lattice-vector component lies within a factor UNIT_RANGE of
#: one are used as they are (their numerics are safe, and their results keep the
#: array's own units everywhere, figures included); others are normalised. The
#: transmission point-load pipeline treats loads the same way.
UNIT_RANGE = 2.0**16

#: Largest accepted distance of a grain centre or contact point from the origin, in
#: lattice spacings (beyond it float64 keeps fewer than about 7 significant digits of
#: the contact geometry relative to the cell).
MAX_LENGTH_RATIO = 1e9


@dataclass(frozen=True)
class Normalised:
    """An array with lengths divided by ``scale``.

    Attributes
    ----------
    array : PeriodicArray
        The normalised array (the input itself when ``scale == 1``).
    scale : float
        The length unit of ``array`` in the input's units (a power of two): a length
        ``x`` of ``array`` is ``x * scale`` in the input's units.
    """

    array: PeriodicArray
    scale: float

    def lengths_back(self, value: float | np.ndarray) -> float | np.ndarray:
        """A length (or array of lengths) of the normalised array in the input's units."""
        return value * self.scale if self.scale != 1.0 else value


def length_unit(array: PeriodicArray) -> float:
    """The length unit :func:`normalise` uses: 1 within :data:`UNIT_RANGE` of one, else
    the power of two just above the largest lattice-vector component.

    Parameters
    ----------
    array : PeriodicArray

    Returns
    -------
    float
        ``2**e`` with ``2**(e-1) <= max|lattice| < 2**e``, or 1.0. May be ``inf`` in
        float (``2**1024``) for lattices near the float64 limit: use :func:`normalise`.
    """
    m = float(np.max(np.abs(array.lattice)))
    if 1.0 / UNIT_RANGE <= m <= UNIT_RANGE:
        return 1.0
    _, e = math.frexp(m)
    return math.ldexp(1.0, e) if e < 1024 else math.inf


def normalise(array: PeriodicArray, field: str = "file") -> Normalised:
    """Divide every length of ``array`` by its own scale (a power of two, exactly).

    Parameters
    ----------
    array : PeriodicArray
    field : str
        Name used in error messages for the array as a whole.

    Returns
    -------
    Normalised
        ``array`` unchanged with ``scale = 1`` when its largest lattice-vector
        component is within :data:`UNIT_RANGE` of one.

    Raises
    ------
    InputError
        A grain centre or contact point more than :data:`MAX_LENGTH_RATIO` lattice
        spacings from the origin (e.g. a tiny lattice with a far contact point, or a
        point at 1e308), or a lattice that is not representable after normalisation.
    """
    m = float(np.max(np.abs(array.lattice)))
    if 1.0 / UNIT_RANGE <= m <= UNIT_RANGE:
        scaled, scale = array, 1.0
    else:
        _, e = math.frexp(m)
        factor = math.ldexp(1.0, -e)  # exact, also for e = 1024 or subnormal lattices
        with np.errstate(all="ignore"):
            scaled = array.transformed(scale=factor)
        scale = math.ldexp(1.0, e) if e < 1024 else math.inf
    ell = scaled.length_scale
    if not (math.isfinite(ell) and ell > 0):
        raise InputError("lattice", "the cell volume cannot be represented in float64")
    with np.errstate(all="ignore"):
        far_c = np.max(np.abs(scaled.centers), axis=1) / ell
        far_p = np.max(np.abs(scaled.points), axis=1) / ell
    worst_c = int(np.argmax(far_c))
    worst_p = int(np.argmax(far_p))
    if far_p[worst_p] >= far_c[worst_c] and not far_p[worst_p] <= MAX_LENGTH_RATIO:
        raise InputError(
            f"contacts[{worst_p}].point",
            f"lies {far_p[worst_p]:.3g} lattice spacings from the origin (at most "
            f"{MAX_LENGTH_RATIO:.0e}): float64 cannot resolve the contact geometry of this "
            "array",
        )
    if not far_c[worst_c] <= MAX_LENGTH_RATIO:
        raise InputError(
            f"grains[{worst_c}].center",
            f"lies {far_c[worst_c]:.3g} lattice spacings from the origin (at most "
            f"{MAX_LENGTH_RATIO:.0e}): float64 cannot resolve the contact geometry of this "
            "array",
        )
    return Normalised(scaled, scale)
