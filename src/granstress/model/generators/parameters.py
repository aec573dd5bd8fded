"""The parameters of the generators (for the command line) and their checks: a bad
value is an :class:`~granstress.core.errors.InputError` naming the parameter."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.errors import InputError


@dataclass(frozen=True)
class Parameter:
    """Description of one generator parameter (used by the command line).

    Attributes
    ----------
    name : str
        Keyword argument name.
    kind : str
        ``"float"``, ``"int"``, ``"vector"`` (d floats) or ``"matrix"`` (d x d floats).
    default : object
        Default value (``None`` for "not set").
    help : str
        One-line description.
    minimum : float or None
        Inclusive lower bound of a ``"float"``.
    maximum : float or None
        Exclusive upper bound of a ``"float"``.
    """

    name: str
    kind: str
    default: Any
    help: str
    minimum: float | None = None
    maximum: float | None = None


_SEED = Parameter("seed", "int", None, "random seed; omitted: the regular array", 0)
_DIST = Parameter(
    "distortion", "float", 0.15, "amplitude of the random affine strain of the lattice", 0.0, 0.9
)
_TILT = Parameter(
    "normal_tilt", "float", 0.1, "tilt of the normals away from the branch vectors (rad)", 0.0, 1.5
)
_JIT = Parameter(
    "point_jitter", "float", 0.05, "amplitude of the random shift of the contact points", 0.0, 0.4
)

_TWIST = Parameter("twist", "float", 0.0, "common rotation of all normals (rad)", -1.5, 1.5)
_CJIT = Parameter(
    "contact_jitter", "float", 0.0, "random shift of the intercell contacts off the midpoints",
    0.0, 0.4,
)  # fmt: skip
_C2 = Parameter("c", "vector", (0.0, 0.0), "displacement of the intracell contact (d numbers)")
_C3 = Parameter("c", "vector", (0.0, 0.0, 0.0), "displacement of the intracell contact (d numbers)")
_SHEAR = Parameter("shear", "float", 0.0, "simple shear of the lattice")


def _check_float(p: Parameter, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(p.name, f"must be a number, got {value!r}") from None
    if not np.isfinite(v):
        raise InputError(p.name, "must be finite")
    if p.minimum is not None and v < p.minimum:
        raise InputError(p.name, f"must be >= {p.minimum}, got {v}")
    if p.maximum is not None and v >= p.maximum:
        raise InputError(p.name, f"must be < {p.maximum}, got {v}")
    return v


def _check_seed(seed: Any) -> int | None:
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError("seed", f"must be a non-negative integer, got {seed!r}")
    return int(seed)


def _check_vector(name: str, value: Any, d: int) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(name, f"must be {d} numbers, got {value!r}") from None
    if v.shape != (d,):
        raise InputError(name, f"must be {d} numbers, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise InputError(name, "must be finite")
    return v


def _check_matrix(name: str, value: Any, d: int) -> np.ndarray:
    try:
        m = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, f"must be a {d} x {d} matrix, got {value!r}") from None
    if m.shape != (d, d):
        raise InputError(name, f"must be a {d} x {d} matrix (one lattice vector per row)")
    if not np.all(np.isfinite(m)):
        raise InputError(name, "must be finite")
    sv = np.linalg.svd(m, compute_uv=False)
    if sv[-1] <= 1e-9 * max(sv[0], 1e-300):
        raise InputError(name, "lattice vectors must be linearly independent")
    return m
