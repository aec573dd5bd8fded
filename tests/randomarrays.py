"""Small random arrays built with the plain builder, independently of the generators
module (so that engine tests do not depend on it)."""

from __future__ import annotations

import numpy as np

from granstress.model.array import ArrayBuilder, PeriodicArray


def random_triangular(rng: np.random.Generator, tilt: float = 0.3) -> PeriodicArray:
    """One aspherical frictionless grain on a randomly distorted triangular lattice."""
    base = np.array([[1.0, 0.0], [-0.5, np.sqrt(3) / 2]])
    lat = base @ (np.eye(2) + 0.2 * rng.normal(size=(2, 2))).T
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0])
    for off in ([1, 0], [0, 1], [-1, -1]):
        R = np.array(off) @ lat
        ang = tilt * rng.normal()
        rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        n = rot @ (R / np.linalg.norm(R))
        p = 0.5 * R + 0.1 * rng.normal(size=2)
        b.add_contact("A", "A", off, p, n)
    return b.build()


def random_honeycomb(rng: np.random.Generator, c_amp: float = 0.0) -> PeriodicArray:
    """Two frictional grains on a distorted honeycomb; intracell contact displaced."""
    a1 = np.array([np.sqrt(3), 0.0])
    a2 = np.array([np.sqrt(3) / 2, 1.5])
    lat = np.array([a1, a2]) @ (np.eye(2) + 0.15 * rng.normal(size=(2, 2))).T
    bvec = (lat[0] + lat[1]) / 3 + 0.1 * rng.normal(size=2)
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0])
    b.add_grain("B", bvec)
    for off in ([0, 0], [-1, 0], [0, -1]):
        R = np.array(off) @ lat
        p = 0.5 * (bvec + R)
        if not any(off):
            p = p + c_amp * rng.normal(size=2)
        b.add_contact("A", "B", off, p, bvec + R, friction=True)
    return b.build()


def random_fcc(rng: np.random.Generator, tilt: float = 0.2) -> PeriodicArray:
    """One aspherical frictionless grain on a distorted fcc lattice (z = 12)."""
    base = 0.5 * np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    lat = base @ (np.eye(3) + 0.15 * rng.normal(size=(3, 3))).T
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0, 0.0])
    for off in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 0], [0, -1, 1], [1, 0, -1]):
        R = np.array(off) @ lat
        n = R / np.linalg.norm(R) + tilt * rng.normal(size=3)
        b.add_contact("A", "A", off, 0.5 * R + 0.05 * rng.normal(size=3), n)
    return b.build()


def random_rotation(rng: np.random.Generator, d: int) -> np.ndarray:
    """A random proper rotation matrix."""
    q, r = np.linalg.qr(rng.normal(size=(d, d)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q
