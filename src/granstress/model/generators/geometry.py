"""The geometry kit of the generators: random strains, rotations, normals balanced
under a prestress, the assembly of a :class:`~granstress.model.array.PeriodicArray` and the
description of what was built."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from granstress.model.array import PeriodicArray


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
