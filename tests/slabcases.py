"""Small arrays and helpers shared by the transmission tests."""

from __future__ import annotations

import numpy as np

from granstress.model.array import ArrayBuilder, PeriodicArray
from granstress.transmission.rays import Ray


def square_disks() -> PeriodicArray:
    """Frictionless disks on a square lattice (z = 4 = 2d)."""
    b = ArrayBuilder([[1.0, 0.0], [0.0, 1.0]])
    b.add_grain("A", [0.0, 0.0])
    b.add_contact("A", "A", [1, 0], [0.5, 0.0], [1.0, 0.0])
    b.add_contact("A", "A", [0, 1], [0.0, 0.5], [0.0, 1.0])
    return b.build()


def triangular(tilt: float = 0.3) -> PeriodicArray:
    """Regular triangular lattice, frictionless aspherical grain, normals tilted by
    ``tilt * (1, -1, 0)`` (FPA, rays along lattice directions: exact force chains)."""
    lat = np.array([[1.0, 0.0], [-0.5, np.sqrt(3) / 2]])
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0])
    for k, off in enumerate(([1, 0], [0, 1], [-1, -1])):
        R = np.array(off) @ lat
        a = tilt * (1, -1, 0)[k]
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        b.add_contact("A", "A", off, 0.5 * R, rot @ R)
    return b.build()


def gl_triangular() -> PeriodicArray:
    """A distorted triangular GL array with real characteristics (fixed numbers)."""
    b = ArrayBuilder(
        [[0.8921830456675396, 0.07839370089538053], [-0.505400170729175, 0.8453434233807171]]
    )
    b.add_grain("A", [0.0, 0.0])
    pts = [
        [0.4120654142974777, 0.06265456558861172],
        [-0.29133288337244717, 0.4117945307399248],
        [-0.19171741920704594, -0.46880576009663105],
    ]
    nrm = [
        [0.9993601252763035, 0.035767862778353955],
        [-0.5267564712885315, 0.8500162468774667],
        [-0.36293674204007914, -0.9318137803645818],
    ]
    for off, p, n in zip(([1, 0], [0, 1], [-1, -1]), pts, nrm, strict=True):
        b.add_contact("A", "A", off, p, n)
    return b.build()


def fcc(rng: np.random.Generator) -> PeriodicArray:
    """One aspherical frictionless grain on a distorted fcc lattice (z = 12)."""
    base = 0.5 * np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    lat = base @ (np.eye(3) + 0.1 * rng.normal(size=(3, 3))).T
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0, 0.0])
    for off in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 0], [0, -1, 1], [1, 0, -1]):
        R = np.array(off) @ lat
        n = R / np.linalg.norm(R) + 0.2 * rng.normal(size=3)
        b.add_contact("A", "A", off, 0.5 * R + 0.03 * rng.normal(size=3), n)
    return b.build()


def angle_between(u, v) -> float:
    u = np.asarray(u) / np.linalg.norm(u)
    v = np.asarray(v) / np.linalg.norm(v)
    return float(np.degrees(np.arccos(np.clip(u @ v, -1.0, 1.0))))


def match_rays(measured: list[Ray], expected: list[np.ndarray], tol_deg: float) -> None:
    assert len(measured) == len(expected), measured
    for e in expected:
        best = min(angle_between(r.direction, e) for r in measured)
        assert best < tol_deg, (best, measured, e)


def triangle_array(flip: bool) -> PeriodicArray:
    """The reference triangular array (normals rotated from the bonds), or the same
    with every normal reversed: each compressive contact force becomes tensile and each
    tensile one compressive."""
    a = triangular()
    if not flip:
        return a
    return PeriodicArray(
        lattice=a.lattice, names=a.names, centers=a.centers, between=a.between,
        offsets=a.offsets, points=a.points, normals=-a.normals, friction=a.friction,
    )  # fmt: skip
