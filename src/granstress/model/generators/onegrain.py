"""Arrays with one grain per cell: aspherical grains on triangular, fcc and square
lattices, frictionless spheres on cubic and disks on triangular and square lattices."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.model.generators.geometry import (
    _description,
    _perp_unit,
    _rng,
    _rot2,
    _strain,
    _unit,
    balance_normals,
    one_grain_array,
)
from granstress.model.generators.parameters import (
    _DIST,
    _JIT,
    _SHEAR,
    _TILT,
    _TWIST,
    _check_float,
    _check_matrix,
    _check_seed,
)

#: Triangular lattice with unit nearest-neighbour distance; the offsets
#: (1, 0), (0, 1), (-1, -1) are the three nearest-neighbour directions.
TRIANGULAR_LATTICE = np.array([[1.0, 0.0], [-0.5, np.sqrt(3.0) / 2.0]])
TRIANGULAR_OFFSETS = np.array([[1, 0], [0, 1], [-1, -1]])

#: fcc primitive vectors b1, b2, b3 with unit nearest-neighbour distance.
FCC_LATTICE = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]]) / np.sqrt(2.0)
#: Offsets of the six contact pairs b1, b2, b3, b2 - b1, b3 - b2, b1 - b3.
FCC_OFFSETS = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 0], [0, -1, 1], [1, 0, -1]])


def triangular(
    distortion: float = 0.15,
    normal_tilt: float = 0.1,
    point_jitter: float = 0.05,
    twist: float = 0.0,
    seed: int | None = None,
) -> PeriodicArray:
    """One aspherical frictionless grain per cell on a triangular lattice (z = 6).

    Contacts have offsets (1, 0), (0, 1), (-1, -1), the three nearest-neighbour
    directions; their points lie at the bond midpoints (plus jitter) and their
    normals are the bond directions rotated by angles ``theta_i``.

    Parameters
    ----------
    distortion : float
        Amplitude of the random affine strain of the lattice (with ``seed`` only).
    normal_tilt : float
        Amplitude (rad) of the tilts. With ``seed``: ``theta_i = normal_tilt * u_i``,
        ``u_i`` uniform in [-1, 1]; without: the pattern ``normal_tilt * (1, -1, 0)``.
    point_jitter : float
        Amplitude of the random shift of the contact points (with ``seed`` only).
        At k = 0 the law of a one-grain array does not depend on the points.
    twist : float
        Common rotation (rad) added to every ``theta_i``. A net rotation of all
        normals makes the array chiral and pushes N towards the identity: large
        twists make N definite (elliptic, no compressive stress supported).
    seed : int, optional
        Random seed; ``None`` gives the regular lattice.

    Returns
    -------
    PeriodicArray

    Notes
    -----
    With untilted normals (``normal_tilt = twist = 0``) the torque equation is
    identically zero at k = 0: with jittered points the array is DL (every stress
    supported), with midpoint contacts the grain is a disk and the array
    hyperstatic (see :func:`disks_triangular`).

    Before the twist, the normals are turned together (:func:`balance_normals`)
    so that a positive prestress (all ones without ``seed``, random in
    [0.75, 1.25] with it) is a self-stress: the array carries a compressive stress
    with every contact pushing, hence its N is indefinite and it is hyperbolic.
    The regular array (no seed, no twist) is mirror symmetric and therefore FPA
    (the order parameter changes sign under the mirror, so Tr P = 0).
    """
    distortion = _check_float(_DIST, distortion)
    normal_tilt = _check_float(_TILT, normal_tilt)
    point_jitter = _check_float(_JIT, point_jitter)
    twist = _check_float(_TWIST, twist)
    seed = _check_seed(seed)
    rng = _rng(seed)
    L = TRIANGULAR_LATTICE @ _strain(rng, 2, distortion).T
    R = TRIANGULAR_OFFSETS @ L
    if rng is None:
        theta = normal_tilt * np.array([1.0, -1.0, 0.0])
        jit = np.zeros((3, 2))
        prestress = np.ones(3)
    else:
        theta = normal_tilt * rng.uniform(-1.0, 1.0, size=3)
        jit = point_jitter * rng.uniform(-1.0, 1.0, size=(3, 2))
        prestress = rng.uniform(0.75, 1.25, size=3)
    normals = np.array([_rot2(_unit(r), t) for r, t in zip(R, theta, strict=True)])
    normals = balance_normals(R, normals, prestress)
    normals = np.array([_rot2(n, twist) for n in normals])
    points = 0.5 * R + jit
    return one_grain_array(
        L, TRIANGULAR_OFFSETS, points, normals,
        _description(
            "Aspherical frictionless grains on a triangular lattice (z = 6)", seed,
            {"normal_tilt": normal_tilt, "twist": twist},
            {"distortion": distortion, "point_jitter": point_jitter},
        ),
    )  # fmt: skip


def fcc(
    distortion: float = 0.15,
    normal_tilt: float = 0.1,
    point_jitter: float = 0.05,
    seed: int | None = None,
) -> PeriodicArray:
    """One aspherical frictionless grain per cell on an fcc lattice (z = 12).

    The six contact pairs are along b1, b2, b3, b2 - b1, b3 - b2, b1 - b3 (the
    edges of the tetrahedron 0, b1, b2, b3).

    Parameters
    ----------
    distortion : float
        Amplitude of the random affine strain (with ``seed`` only).
    normal_tilt : float
        Tilt (rad) of the normals away from the bond directions. With ``seed``
        each normal is tilted by ``normal_tilt * u``, ``u`` uniform in [0.5, 1],
        towards a random perpendicular direction; without, by ``normal_tilt``
        towards a fixed pattern of directions. All normals are then turned together
        so that a positive prestress (ones, or random in [0.75, 1.25] with ``seed``)
        is a self-stress (:func:`balance_normals`): the array carries compression.
    point_jitter : float
        Amplitude of the random shift of the contact points (with ``seed`` only).
    seed : int, optional
        Random seed; ``None`` gives the regular lattice.

    Returns
    -------
    PeriodicArray
    """
    distortion = _check_float(_DIST, distortion)
    normal_tilt = _check_float(_TILT, normal_tilt)
    point_jitter = _check_float(_JIT, point_jitter)
    seed = _check_seed(seed)
    rng = _rng(seed)
    L = FCC_LATTICE @ _strain(rng, 3, distortion).T
    R = FCC_OFFSETS @ L
    normals = np.empty((6, 3))
    for i, r in enumerate(R):
        a = _unit(r)
        if rng is None:
            e = _perp_unit(a, np.roll([1.0, 0.0, 0.0], i) * (-1.0) ** i + 0.3 * np.roll(a, 1))
            t = normal_tilt
        else:
            e = _perp_unit(a, rng.normal(size=3))
            t = normal_tilt * rng.uniform(0.5, 1.0)
        normals[i] = np.cos(t) * a + np.sin(t) * e
    prestress = np.ones(6) if rng is None else rng.uniform(0.75, 1.25, size=6)
    normals = balance_normals(R, normals, prestress)
    jit = np.zeros((6, 3)) if rng is None else point_jitter * rng.uniform(-1, 1, size=(6, 3))
    return one_grain_array(
        L, FCC_OFFSETS, 0.5 * R + jit, normals,
        _description(
            "Aspherical frictionless grains on an fcc lattice (z = 12)", seed,
            {"normal_tilt": normal_tilt},
            {"distortion": distortion, "point_jitter": point_jitter},
        ),
    )  # fmt: skip


def _bond_normal_array(L: np.ndarray, offsets: np.ndarray, description: str) -> PeriodicArray:
    """One frictionless sphere per cell: contacts at the half bonds, normals along them."""
    R = offsets @ L
    return one_grain_array(L, offsets, 0.5 * R, R, description)


def cubic(
    shear: float = 0.0,
    lattice: Sequence[Sequence[float]] | None = None,
    distortion: float = 0.0,
    seed: int | None = None,
) -> PeriodicArray:
    """Frictionless spheres on a (sheared) simple cubic lattice (z = 6 = 2d).

    Contacts join each sphere to its neighbours along the three lattice vectors,
    at the half bonds, with normals along the bonds.

    Parameters
    ----------
    shear : float
        Simple shear: the third lattice vector becomes ``(shear, 0, 1)``.
    lattice : array_like, shape (3, 3), optional
        Explicit lattice vectors (rows); replaces the sheared cube.
    distortion : float
        Amplitude of a random affine strain applied on top (with ``seed`` only).
    seed : int, optional
        Random seed.

    Returns
    -------
    PeriodicArray

    Notes
    -----
    The supported stresses are spanned by ``a_i a_i`` (normal stresses along the
    axes): FPA exactly when the axes are orthogonal, GL otherwise.
    """
    shear = _check_float(_SHEAR, shear)
    distortion = _check_float(_DIST, distortion)
    seed = _check_seed(seed)
    if lattice is None:
        L0 = np.eye(3)
        L0[2, 0] = shear
        title = "Frictionless spheres on a sheared simple cubic lattice (z = 6)"
        fixed: dict[str, Any] = {"shear": shear}
    else:
        L0 = _check_matrix("lattice", lattice, 3)
        title = "Frictionless spheres on a given lattice, contacts along its vectors (z = 6)"
        fixed = {"lattice": L0}
    L = L0 @ _strain(_rng(seed), 3, distortion).T
    return _bond_normal_array(
        L, np.eye(3, dtype=np.int64),
        _description(title, seed, fixed, {"distortion": distortion}),
    )  # fmt: skip


def disks_triangular(distortion: float = 0.15, seed: int | None = None) -> PeriodicArray:
    """Frictionless disks on a triangular lattice: z = 6 > 2d, hyperstatic.

    Parameters
    ----------
    distortion : float
        Amplitude of the random affine strain (with ``seed`` only).
    seed : int, optional
        Random seed; ``None`` gives the regular lattice.

    Returns
    -------
    PeriodicArray
    """
    distortion = _check_float(_DIST, distortion)
    seed = _check_seed(seed)
    L = TRIANGULAR_LATTICE @ _strain(_rng(seed), 2, distortion).T
    return _bond_normal_array(
        L, TRIANGULAR_OFFSETS,
        _description(
            "Frictionless disks on a triangular lattice (z = 6)", seed, {},
            {"distortion": distortion},
        ),
    )  # fmt: skip


def square_aspherical(
    normal_tilt: float = 0.1,
    distortion: float = 0.15,
    seed: int | None = None,
) -> PeriodicArray:
    """Frictionless aspherical grains on a square lattice: z = 4 < 6, hypostatic.

    Parameters
    ----------
    normal_tilt : float
        Tilt (rad) of the normals away from the bonds; must be > 0 for the grains
        to be aspherical (without ``seed``: tilts ``(+t, -t)``).
    distortion : float
        Amplitude of the random affine strain (with ``seed`` only).
    seed : int, optional
        Random seed; ``None`` gives the regular lattice.

    Returns
    -------
    PeriodicArray
    """
    normal_tilt = _check_float(_TILT, normal_tilt)
    if normal_tilt == 0.0:
        raise InputError("normal_tilt", "must be > 0 (untilted normals make the grain a disk)")
    distortion = _check_float(_DIST, distortion)
    seed = _check_seed(seed)
    rng = _rng(seed)
    L = np.eye(2) @ _strain(rng, 2, distortion).T
    off = np.eye(2, dtype=np.int64)
    R = off @ L
    if rng is None:
        theta = normal_tilt * np.array([1.0, -1.0])
    else:
        theta = normal_tilt * rng.uniform(0.5, 1.0, size=2) * rng.choice([-1.0, 1.0], size=2)
    normals = np.array([_rot2(_unit(r), t) for r, t in zip(R, theta, strict=True)])
    return one_grain_array(
        L, off, 0.5 * R, normals,
        _description(
            "Aspherical frictionless grains on a square lattice (z = 4)", seed,
            {"normal_tilt": normal_tilt}, {"distortion": distortion},
        ),
    )  # fmt: skip


def square_disks(
    shear: float = 0.0, distortion: float = 0.0, seed: int | None = None
) -> PeriodicArray:
    """Frictionless disks on a (sheared) square lattice: z = 4 = 2d.

    The supported stresses are ``a1 a1`` and ``a2 a2``: FPA (a vertical load goes
    straight down a column of disks) for orthogonal axes, GL once sheared.

    Parameters
    ----------
    shear : float
        The second lattice vector becomes ``(shear, 1)``.
    distortion : float
        Amplitude of a random affine strain on top (with ``seed`` only).
    seed : int, optional
        Random seed.

    Returns
    -------
    PeriodicArray
    """
    shear = _check_float(_SHEAR, shear)
    distortion = _check_float(_DIST, distortion)
    seed = _check_seed(seed)
    L0 = np.array([[1.0, 0.0], [shear, 1.0]])
    L = L0 @ _strain(_rng(seed), 2, distortion).T
    return _bond_normal_array(
        L, np.eye(2, dtype=np.int64),
        _description(
            "Frictionless disks on a square lattice (z = 4)", seed, {"shear": shear},
            {"distortion": distortion},
        ),
    )  # fmt: skip
