"""The interaction record of an array: the pair law of its grains.

A :class:`PeriodicArray` may carry an :class:`Interaction`, the repulsive pair energy
of two grains ``g, h`` (radii ``R_g, R_h``) at centre distance ``r``,

    U(r) = (eps / a) (1 - r / s)**a   for r < s = R_g + R_h,   0 otherwise,

with exponent ``a`` (``a = 2`` harmonic, ``a = 5/2`` Hertzian) and energy scale
``eps``. It lives in its own module (below :mod:`granstress.model.array`, which
validates and carries it); the stiffnesses it gives are computed by
:mod:`granstress.model.compliance`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granstress.core.errors import InputError

__all__ = ["LAWS", "Interaction"]

#: Named laws and their exponents; ``"power"`` takes any exponent ``a > 1``.
LAWS: dict[str, float | None] = {"harmonic": 2.0, "hertz": 2.5, "power": None}


@dataclass(frozen=True)
class Interaction:
    """The pair law ``U(r) = (eps / a) (1 - r / s)**a`` of an array's grains.

    Parameters
    ----------
    law : {"harmonic", "hertz", "power"}
        Name of the law. ``harmonic`` fixes ``a = 2``, ``hertz`` ``a = 5/2``;
        ``power`` takes the given exponent.
    exponent : float, optional
        The exponent ``a > 1`` (default: the law's own).
    energy_scale : float
        ``eps > 0`` (default 1).
    tangential_ratio : float
        ``k_t / k_n`` given to perfectly rough contacts (default 1); the law itself
        only has a normal part.

    Raises
    ------
    InputError
        ``interaction.<field>`` for an unknown law, an exponent that contradicts
        the law's name or is not above 1, or a non-positive or non-finite scale.
    """

    law: str
    exponent: float | None = None
    energy_scale: float = 1.0
    tangential_ratio: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.law, str) or self.law not in LAWS:
            raise InputError(
                "interaction.law", f"must be one of {', '.join(LAWS)}, got {self.law!r}"
            )
        own = LAWS[self.law]
        a = own if self.exponent is None else self.exponent
        if a is None:
            raise InputError("interaction.exponent", "the power law needs an exponent")
        if isinstance(a, bool) or not isinstance(a, int | float):
            raise InputError("interaction.exponent", "must be a number")
        a = float(a)
        if not (math.isfinite(a) and a > 1.0):
            raise InputError("interaction.exponent", f"must be a finite number above 1, got {a!r}")
        if own is not None and a != own:
            raise InputError(
                "interaction.exponent", f"the {self.law} law has exponent {own:g}, got {a:g}"
            )
        for name in ("energy_scale", "tangential_ratio"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise InputError(f"interaction.{name}", "must be a number")
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"interaction.{name}", f"must be a positive number, got {v!r}")
            object.__setattr__(self, name, float(v))
        object.__setattr__(self, "exponent", a)

    def scaled(self, factor: float) -> Interaction:
        """The same law with ``energy_scale`` multiplied by ``factor`` (> 0)."""
        return Interaction(
            self.law, self.exponent, self.energy_scale * factor, self.tangential_ratio
        )

    def to_dict(self) -> dict:
        """The record as written in a file (``docs/format.md``)."""
        return {
            "law": self.law,
            "exponent": self.exponent,
            "energy_scale": self.energy_scale,
            "tangential_ratio": self.tangential_ratio,
        }
