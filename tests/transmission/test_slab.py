"""Finite slabs: layer basis, geometry, counts, assembly and load validation."""

from __future__ import annotations

import numpy as np
import pytest
from arrays import load_example
from slabcases import fcc, triangular

from granstress.core.errors import InputError
from granstress.model import generators as G
from granstress.model.array import PeriodicArray
from granstress.transmission.slab import build_slab, layer_basis


@pytest.mark.parametrize("layer", [(1, 0), (0, 1), (1, 1), (2, 1), (1, -2), (3, 2), (-1, 0)])
def test_layer_basis_2d(layer):
    arr = triangular()
    U = layer_basis(arr, layer)
    assert abs(round(np.linalg.det(U))) == 1
    assert U[0].tolist() == list(layer)
    L, M = U @ arr.lattice
    assert L[0] * M[1] - L[1] * M[0] > 0  # M on the side of L rotated by +90 degrees
    assert abs(M @ L) <= 0.5 * (L @ L) + 1e-12
    s = build_slab(arr, 7, 3, layer=layer)
    assert np.allclose(s.layer_vectors[0], layer[0] * arr.lattice[0] + layer[1] * arr.lattice[1])
    assert s.layer_spacing > 0


def test_layer_basis_3d_and_rejections(rng):
    arr = fcc(rng)
    for layer in (((1, 0, 0), (0, 1, 0)), ((1, -1, 0), (0, 1, -1)), ((1, 1, 0), (0, 0, 1))):
        U = layer_basis(arr, layer)
        assert abs(round(np.linalg.det(U))) == 1
        assert U[:2].tolist() == [list(v) for v in layer]
        Lc = U @ arr.lattice
        assert np.cross(Lc[0], Lc[1]) @ Lc[2] > 0
    with pytest.raises(InputError, match="primitive"):
        layer_basis(arr, ((2, 0, 0), (0, 1, 0)))
    with pytest.raises(InputError, match="gcd"):
        layer_basis(triangular(), (2, 2))
    with pytest.raises(InputError):
        build_slab(triangular(), 0, 3)
    with pytest.raises(InputError):
        build_slab(triangular(), 5, 0)
    with pytest.raises(InputError, match="exceed"):
        build_slab(triangular(), 2, 3)
    with pytest.raises(InputError):
        build_slab(triangular(), 5, 3, sides="open")


def _generator_arrays() -> list[tuple[str, PeriodicArray]]:
    return [(name, G.generate(name)) for name in G.GENERATORS]


def test_square_counts_for_every_generator_array():
    """Unknowns = equations for the slab exactly when the periodic array is at minimal
    coordination, for every generator array and several layer vectors."""
    arrays = _generator_arrays() + [
        (n, load_example(n))
        for n in ("triangular-frictionless", "honeycomb-frictional", "cubic-spheres")
    ]
    n_square = 0
    for name, arr in arrays:
        layers = [None, (1, 1), (2, 1)] if arr.dimension == 2 else [None, ((1, -1, 0), (0, 1, -1))]
        for layer in layers:
            s = build_slab(arr, 6 if arr.dimension == 2 else (5, 6), 4, layer=layer)
            cells = s.n_cells
            assert s.n_unknowns == cells * arr.n_unknowns, name
            assert s.n_equations == cells * arr.n_equations, name
            minimal = arr.n_unknowns == arr.n_equations
            assert s.is_square == minimal, name
            K = s.matrix()
            assert K.shape == (s.n_equations, s.n_unknowns)
            # every unknown appears in some equation, every equation has an unknown
            assert np.all(np.diff(K.indptr) > 0)
            assert np.all(np.bincount(K.indices, minlength=K.shape[1]) > 0)
            n_square += minimal
    assert n_square >= 6


def test_load_validation():
    s = build_slab(triangular(), 10, 5)
    with pytest.raises(InputError, match="at"):
        s.point_load(cell=10)
    with pytest.raises(InputError, match="layer"):
        s.point_load(layer=5)
    with pytest.raises(InputError, match="force"):
        s.point_load([1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="grain"):
        s.point_load(grain=3)
    assert s.point_load().single_point.cell == (5,)
    assert (s.point_load() + s.point_load()).kind == "points"


def test_slab_caches_only_its_own_geometry():
    """The slab keeps no cache dict for others: solver blocks live with the solvers."""
    s = build_slab(triangular(), 10, 5)
    assert not hasattr(s, "_cache")
    assert s.instance_geometry is s.instance_geometry
    assert s.column_directions(0) is s.column_directions(4)
    sm = build_slab(triangular(), 10, 5, floor="smooth")
    assert sm.column_directions(4) is not sm.column_directions(0)
