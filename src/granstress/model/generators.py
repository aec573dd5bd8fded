"""Generators of the periodic arrays of Ball & Grinev and of counting edge cases.

Every generator returns a :class:`~granstress.model.PeriodicArray`. Geometric
parameters are explicit arguments; random perturbations are drawn from
``numpy.random.default_rng(seed)`` and only when ``seed`` is given. With
``seed=None`` (the default) the array is the regular one: undistorted lattice,
contact points at the bond midpoints, and for aspherical grains a fixed,
deterministic pattern of normal tilts of amplitude ``normal_tilt``. Setting every
random amplitude to zero also gives the regular array, whatever the seed.

Lengths are in units of the nearest-neighbour distance of the regular array.

Arrays (``GENERATORS``):

===================== = ==================================== ===================================
name                  d grains, contacts                     class (engine)
===================== = ==================================== ===================================
``triangular``        2 1 aspherical frictionless, z = 6     GL; FPA iff Tr P = 0 (regular: FPA)
``fcc``               3 1 aspherical frictionless, z = 12    GL
``cubic``             3 1 frictionless sphere, z = 6 = 2d    FPA iff orthogonal, else GL
``honeycomb``         2 2 frictional, z = 3                  DL at c = 0, else GL
``diamond``           3 2 frictional, z = 4                  DL at c = 0, else mixed
``disks_triangular``  2 1 frictionless disk, z = 6 > 2d      hyperstatic
``square_aspherical`` 2 1 aspherical frictionless, z = 4 < 6 hypostatic
``square_disks``      2 1 frictionless disk, z = 4 = 2d      FPA iff orthogonal, else GL
===================== = ==================================== ===================================

:func:`disordered_supercell` (and :func:`disorder` for a cell already built) turns
any array into a genuinely disordered periodic cell of M grains: every grain and
contact of the big cell moved independently, by an amplitude per grain in units of
the primitive cell's length, whatever the size of the supercell.

:func:`granstress.periodic.compression.supports_compression` tells whether an
analysed array carries a compressive (negative-definite) macroscopic stress with
every contact pushing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray

__all__ = [
    "GENERATORS",
    "balance_normals",
    "PARAMETERS",
    "Parameter",
    "cubic",
    "diamond",
    "disorder",
    "disordered_supercell",
    "disks_triangular",
    "fcc",
    "generate",
    "honeycomb",
    "intracell_displacement",
    "one_grain_array",
    "square_aspherical",
    "square_disks",
    "supercell_matrix",
    "triangular",
]

# ----------------------------------------------------------------- regular bases

#: Triangular lattice with unit nearest-neighbour distance; the offsets
#: (1, 0), (0, 1), (-1, -1) are the three nearest-neighbour directions.
TRIANGULAR_LATTICE = np.array([[1.0, 0.0], [-0.5, np.sqrt(3.0) / 2.0]])
TRIANGULAR_OFFSETS = np.array([[1, 0], [0, 1], [-1, -1]])

#: fcc primitive vectors b1, b2, b3 with unit nearest-neighbour distance.
FCC_LATTICE = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]]) / np.sqrt(2.0)
#: Offsets of the six contact pairs b1, b2, b3, b2 - b1, b3 - b2, b1 - b3.
FCC_OFFSETS = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 0], [0, -1, 1], [1, 0, -1]])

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


# ------------------------------------------------------------------ parameters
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


# ----------------------------------------------------------------- geometry kit
def _rng(seed: int | None) -> np.random.Generator | None:
    return None if seed is None else np.random.default_rng(seed)


def _strain(rng: np.random.Generator | None, d: int, amplitude: float) -> np.ndarray:
    """I + amplitude * G with a random G of spectral norm <= 1 (identity without rng)."""
    if rng is None or amplitude == 0.0:
        return np.eye(d)
    G = rng.uniform(-1.0, 1.0, size=(d, d))
    G /= max(1.0, float(np.linalg.norm(G, 2)))
    return np.eye(d) + amplitude * G


def _rot2(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perp_unit(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit vector along the part of v perpendicular to the unit vector a."""
    w = v - (v @ a) * a
    return w / np.linalg.norm(w)


def _rodrigues(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector w."""
    t = float(np.linalg.norm(w))
    if t == 0.0:
        return np.eye(3)
    k = w / t
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(t) * K + (1.0 - np.cos(t)) * (K @ K)


def _description(
    title: str, seed: int | None, fixed: dict[str, Any], random: dict[str, Any]
) -> str:
    """The description of a generated array: what was built, and nothing else.

    Parameters
    ----------
    title : str
        What the array is (``"Frictionless disks on a square lattice (z = 4)"``).
    seed : int or None
        The random seed; ``None`` for the regular array.
    fixed : dict
        Parameters that shape the array with or without a seed (tilt pattern, shear,
        intracell displacement).
    random : dict
        Amplitudes of the random perturbations, which apply only with a seed.

    Returns
    -------
    str
        ``"title; k=v, ..., seed=S."`` with a seed; ``"title; regular (no random
        perturbation), k=v, ..."`` with the fixed parameters only, without.
    """

    def show(v: Any) -> str:
        return str(v.tolist() if isinstance(v, np.ndarray) else v)

    if seed is None:
        items = ["regular (no random perturbation)"]
        items += [f"{k}={show(v)}" for k, v in fixed.items()]
    else:
        items = [f"{k}={show(v)}" for k, v in {**fixed, **random}.items()]
        items.append(f"seed={seed}")
    return f"{title}; {', '.join(items)}."


def balance_normals(
    translations: np.ndarray, normals: np.ndarray, prestress: np.ndarray
) -> np.ndarray:
    """Rotate all normals of a one-grain array together so that a prestress balances.

    For one grain per cell the k = 0 torque balance is ``sum_i phi_i R_i x n_i = 0``
    (force balance holds identically). This returns ``Q n_i`` with the rotation Q
    closest to the identity that makes the given positive ``phi_i`` a self-stress,
    so that the array carries the stress ``-(1/V) sum phi_i R_i n_i`` with every
    contact pushing.

    Parameters
    ----------
    translations : ndarray, shape (C, d)
        Cell translations ``R_i`` of the contacts.
    normals : ndarray, shape (C, d)
        Unit normals.
    prestress : ndarray, shape (C,)
        The contact forces ``phi_i`` to balance.

    Returns
    -------
    ndarray, shape (C, d)
    """
    R = np.asarray(translations, dtype=float)
    n = np.asarray(normals, dtype=float)
    phi = np.asarray(prestress, dtype=float)
    if R.shape[1] == 2:
        A = float(np.sum(phi * (R[:, 0] * n[:, 1] - R[:, 1] * n[:, 0])))
        B = float(np.sum(phi * np.einsum("ij,ij->i", R, n)))
        beta = np.arctan2(-A, B)
        return np.array([_rot2(v, beta) for v in n])
    scale = float(np.sum(phi * np.linalg.norm(R, axis=1)))
    for _ in range(100):
        tau = np.einsum("i,ij->j", phi, np.cross(R, n))
        if np.linalg.norm(tau) <= 1e-15 * scale:
            break
        M = np.sum(phi * np.einsum("ij,ij->i", R, n)) * np.eye(3) - np.einsum(
            "i,ij,ik->jk", phi, n, R
        )
        n = n @ _rodrigues(np.linalg.solve(M, -tau)).T
    return n


def _array(
    lattice: np.ndarray,
    names: Sequence[str],
    centers: np.ndarray,
    between: Sequence[Sequence[int]],
    offsets: np.ndarray,
    points: np.ndarray,
    normals: np.ndarray,
    friction: bool,
    description: str,
) -> PeriodicArray:
    C = len(between)
    return PeriodicArray(
        lattice=np.asarray(lattice, dtype=float),
        names=tuple(names),
        centers=np.asarray(centers, dtype=float),
        between=np.asarray(between, dtype=np.int64).reshape(C, 2),
        offsets=np.asarray(offsets, dtype=np.int64),
        points=np.asarray(points, dtype=float),
        normals=np.asarray(normals, dtype=float),
        friction=np.full(C, bool(friction)),
        description=description,
    )


def one_grain_array(
    lattice: np.ndarray,
    offsets: np.ndarray,
    points: np.ndarray,
    normals: np.ndarray,
    description: str = "",
) -> PeriodicArray:
    """One frictionless grain per cell at the origin with the given contacts.

    Parameters
    ----------
    lattice : ndarray, shape (d, d)
        Lattice vectors (rows).
    offsets : ndarray of int, shape (C, d)
        Cell offsets of the contacts (each contact pair listed once).
    points, normals : ndarray, shape (C, d)
        Contact points relative to the grain centre and contact normals.
    description : str
        Free text.

    Returns
    -------
    PeriodicArray
    """
    offsets = np.asarray(offsets)
    return _array(
        lattice, ("A",), np.zeros((1, len(lattice))), [(0, 0)] * len(offsets), offsets,
        points, normals, False, description,
    )  # fmt: skip


# ------------------------------------------------------------------ generators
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


# ---------------------------------------------------------- derived quantities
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


# ----------------------------------------------------------------- disorder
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
