"""Small hand-built periodic arrays shared by several test modules."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from granstress.model.array import ArrayBuilder, PeriodicArray

S3 = np.sqrt(3.0)
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def honeycomb(c=(0.0, 0.0)) -> PeriodicArray:
    """Frictional honeycomb, bond length 1; the intracell contact displaced by c."""
    a1, a2 = np.array([S3, 0.0]), np.array([S3 / 2, 1.5])
    A, B = np.zeros(2), np.array([S3 / 2, 0.5])
    b = ArrayBuilder([a1, a2])
    b.add_grain("A", A)
    b.add_grain("B", B)
    for off, shift in (((0, 0), np.asarray(c, float)), ((-1, 0), 0.0), ((0, -1), 0.0)):
        Bh = B + off[0] * a1 + off[1] * a2
        b.add_contact("A", "B", off, (A + Bh) / 2 + shift, Bh - A, friction=True)
    return b.build()


def triangular(dp, dn) -> PeriodicArray:
    """One aspherical frictionless grain per cell on a triangular lattice."""
    lat = np.array([[1.0, 0.0], [0.5, S3 / 2]])
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0])
    for i, o in enumerate([(1, 0), (0, 1), (-1, -1)]):
        R = o[0] * lat[0] + o[1] * lat[1]
        b.add_contact("A", "A", o, R / 2 + np.asarray(dp[i]), R / np.linalg.norm(R) + dn[i])
    return b.build()


#: a GL array with two well separated rays (seeded geometry, rounded)
TRI_A = dict(
    dp=[[-0.08, -0.132], [-0.025, 0.042], [0.114, 0.011]],
    dn=[[-0.166, -0.235], [0.225, 0.49], [0.082, -0.37]],
)


def load_example(name: str) -> PeriodicArray:
    """An example file of ``examples/`` (``name`` with or without ``.json``) built directly,
    without the builder or the io module."""
    if not name.endswith(".json"):
        name += ".json"
    d = json.loads((EXAMPLES / name).read_text())
    names = [g["name"] for g in d["grains"]]
    idx = {n: i for i, n in enumerate(names)}
    cs = d["contacts"]
    return PeriodicArray(
        np.array(d["lattice"]),
        names,
        np.array([g["center"] for g in d["grains"]]),
        np.array([[idx[c["between"][0]], idx[c["between"][1]]] for c in cs]),
        np.array([c["offset"] for c in cs]),
        np.array([c["point"] for c in cs]),
        np.array([c["normal"] for c in cs]),
        np.array([c.get("friction", False) for c in cs]),
    )
