"""The registry of the generators: name -> function, parameters, dimension, and
:func:`generate`, which builds an array by name with checked keyword parameters."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.model.generators.onegrain import (
    cubic,
    disks_triangular,
    fcc,
    square_aspherical,
    square_disks,
    triangular,
)
from granstress.model.generators.parameters import (
    _C2,
    _C3,
    _CJIT,
    _DIST,
    _JIT,
    _SEED,
    _SHEAR,
    _TILT,
    _TWIST,
    Parameter,
)
from granstress.model.generators.twograin import diamond, honeycomb

#: name -> generator function.
GENERATORS: dict[str, Callable[..., PeriodicArray]] = {
    "triangular": triangular,
    "fcc": fcc,
    "cubic": cubic,
    "honeycomb": honeycomb,
    "diamond": diamond,
    "disks_triangular": disks_triangular,
    "square_aspherical": square_aspherical,
    "square_disks": square_disks,
}

#: name -> the parameters of the generator, in signature order.
PARAMETERS: dict[str, tuple[Parameter, ...]] = {
    "triangular": (_DIST, _TILT, _JIT, _TWIST, _SEED),
    "fcc": (_DIST, _TILT, _JIT, _SEED),
    "cubic": (
        _SHEAR,
        Parameter("lattice", "matrix", None, "explicit lattice vectors (3 x 3, rows)"),
        Parameter("distortion", "float", 0.0, _DIST.help, 0.0, 0.9),
        _SEED,
    ),
    "honeycomb": (_C2, _DIST, _CJIT, _SEED),
    "diamond": (_C3, _DIST, _CJIT, _SEED),
    "disks_triangular": (_DIST, _SEED),
    "square_aspherical": (
        Parameter("normal_tilt", "float", 0.1, _TILT.help, 0.0, 1.5),
        _DIST,
        _SEED,
    ),
    "square_disks": (_SHEAR, Parameter("distortion", "float", 0.0, _DIST.help, 0.0, 0.9), _SEED),
}

#: name -> space dimension of the generated arrays.
DIMENSIONS: dict[str, int] = {
    "triangular": 2,
    "fcc": 3,
    "cubic": 3,
    "honeycomb": 2,
    "diamond": 3,
    "disks_triangular": 2,
    "square_aspherical": 2,
    "square_disks": 2,
}


def generate(name: str, **params: Any) -> PeriodicArray:
    """Build the array ``name`` of :data:`GENERATORS` with keyword parameters.

    Parameters
    ----------
    name : str
        Generator name.
    **params
        Its parameters (see :data:`PARAMETERS`).

    Returns
    -------
    PeriodicArray

    Raises
    ------
    InputError
        Unknown generator or parameter, or a bad parameter value.
    """
    if name not in GENERATORS:
        raise InputError("lattice", f"unknown array {name!r}; known: {', '.join(GENERATORS)}")
    known = {p.name for p in PARAMETERS[name]}
    for key in params:
        if key not in known:
            raise InputError(
                key, f"not a parameter of {name} (parameters: {', '.join(sorted(known))})"
            )
    return GENERATORS[name](**params)
