"""Rigidity of the periodic tiling: the displacement-side singular values of E(k)."""

from __future__ import annotations

import numpy as np
import pytest
from randomarrays import random_honeycomb, random_rotation, random_triangular

from granstress.core.errors import InputError
from granstress.model.array import ArrayBuilder
from granstress.model.generators import cubic, disks_triangular, square_disks
from granstress.model.packings.jamming import jam
from granstress.periodic.analysis import analyze
from granstress.periodic.bloch import (
    BLOCH_RTOL,
    bloch_scan,
    displacement_singular_values,
    grid_points,
)


def bond_network_values(array, q: np.ndarray) -> np.ndarray:
    """Singular values of a one-grain frictionless bond network by hand.

    Every contact joins the grain to its own image at R_c along n_c, so its column of
    E(k) is ``n_c (exp(-i k.R_c) - 1)`` and ``E E^H = sum_c 4 sin^2(k.R_c / 2) n_c n_c^T``.
    """
    theta = 2 * np.pi * array.offsets @ q  # k.R_c
    H = np.einsum("c,ci,cj->ij", 4 * np.sin(theta / 2) ** 2, array.normals, array.normals)
    return np.sqrt(np.clip(np.linalg.eigvalsh(H), 0, None))


@pytest.fixture(scope="module")
def packings():
    """Harmonic jammed disk packings: near isostatic (p = 1e-5) and compressed (1e-2)."""
    return jam(2, 32, 1e-5, seed=1).to_array(), jam(2, 48, 1e-2, seed=3).to_array()


def test_square_lattice_has_floppy_lines_away_from_k0() -> None:
    """Square lattice of disks: rows slide past each other. Rigid in its box (only the
    translations at k = 0), but E(k) loses rank on the lines q1 = 0 and q2 = 0."""
    array = square_disks()
    N = 6
    scan = bloch_scan(array, N)
    assert scan.rigid_in_box and not scan.rigid_tiling
    assert scan.counting_zero_modes == 0  # 2 contacts, 2 equations
    q = scan.fractional
    on_line = (q[:, 0] == 0) ^ (q[:, 1] == 0)
    np.testing.assert_array_equal(np.sort(scan.flagged), np.flatnonzero(on_line))
    assert len(scan.flagged) == 2 * (N - 1)
    assert np.all(scan.zero_modes[on_line] == 1)
    for p in np.flatnonzero(scan.away):
        np.testing.assert_allclose(
            scan.singular_values[p, :2], bond_network_values(array, q[p]), atol=1e-14
        )
    # the gap around the tolerance: exact zeros against 2 sin(pi / N)
    assert scan.largest_dropped < 1e-15
    assert scan.smallest_kept == pytest.approx(2 * np.sin(np.pi / N))
    assert scan.clear


def test_triangular_lattice_is_a_rigid_tiling() -> None:
    array = disks_triangular(seed=4)  # distorted, still one grain and three bonds
    scan = bloch_scan(array, 8)
    assert scan.rigid_tiling and len(scan.flagged) == 0
    for p in np.flatnonzero(scan.away):
        np.testing.assert_allclose(
            scan.singular_values[p, :2],
            bond_network_values(array, scan.fractional[p]),
            atol=1e-13,
        )
    # the smallest value sits next to k = 0 (acoustic branch, of order |k|)
    i = scan.min_away_index
    assert np.max(np.abs(scan.fractional[i])) == pytest.approx(1 / 8)
    assert scan.min_away > 1e3 * scan.tolerance


@pytest.mark.parametrize("case", ["square", "triangular-aspherical", "packing"])
def test_supercell_zero_modes_are_the_folded_bloch_zero_modes(case: str, packings) -> None:
    """The 2x2 supercell's k = 0 zero modes are the primitive cell's zero modes at the
    four wavevectors q in {0, 1/2}^2 that fold onto k = 0 (plus the translations)."""
    array = {
        "square": square_disks(shear=0.3),
        "triangular-aspherical": random_triangular(np.random.default_rng(2)),
        "packing": packings[0],
    }[case]
    scan = bloch_scan(array, 2)  # exactly the points q in {-1/2, 0}^2
    sup = analyze(array.supercell(np.diag([2, 2])), solver="dense")
    assert sup.zero_modes == 2 + int(np.sum(scan.zero_modes))


def test_isostatic_packing_is_floppy_as_a_tiling_at_first_order(packings) -> None:
    """A fixed-box isostatic packing, Nc = d(N-1)+1 < dN, has d - 1 zero modes of E(k)
    at every k != 0 (counting); the compressed packing has enough contacts."""
    iso, dense = packings
    assert iso.n_contacts == 2 * (iso.n_grains - 1) + 1
    s = bloch_scan(iso, 4)
    assert s.rigid_in_box
    assert s.counting_zero_modes == 1
    assert np.all(s.zero_modes[s.away] == 1)
    assert len(s.beyond_counting) == 0
    assert s.min_beyond_counting > 1e3 * s.tolerance
    c = bloch_scan(dense, 4)
    assert c.counting_zero_modes == 0 and c.rigid_tiling and c.min_away > 1e3 * c.tolerance


def test_sparse_path_agrees_with_dense_svd(packings) -> None:
    for array in (random_triangular(np.random.default_rng(8)).supercell(np.diag([6, 6])),
                  packings[0]):  # fmt: skip
        d = bloch_scan(array, 4, solver="dense")
        s = bloch_scan(array, 4, solver="sparse")
        assert d.solver == "dense" and s.solver == "sparse"
        np.testing.assert_allclose(s.singular_values, d.singular_values, atol=1e-12)
        np.testing.assert_array_equal(s.zero_modes, d.zero_modes)
        # the zeros themselves come out at round-off, not at sqrt(round-off)
        if d.largest_dropped is not None:
            assert s.largest_dropped < 1e-13


def test_single_wavevector_sparse_and_dense() -> None:
    array = random_honeycomb(np.random.default_rng(4), 0.1).supercell(np.diag([5, 4]))
    k = np.array([0.37, -0.21])
    dense = displacement_singular_values(array, k, n_values=5, solver="dense")
    sparse = displacement_singular_values(array, k, n_values=5, solver="sparse")
    np.testing.assert_allclose(sparse, dense, rtol=1e-10)


def test_invariant_under_rotation_relabelling_and_basis() -> None:
    rng = np.random.default_rng(9)
    array = random_honeycomb(rng, 0.1)
    base = np.sort(bloch_scan(array, 6).smallest)
    Q = random_rotation(rng, 2)
    others = [
        array.transformed(rotation=Q, shift=[0.4, 0.1]),
        array.permuted([1, 0], [2, 0, 1]),
        array.flipped([0, 2]),
        array.with_basis(np.array([[1, 1], [0, 1]])),
    ]
    for other in others:
        np.testing.assert_allclose(np.sort(bloch_scan(other, 6).smallest), base, atol=1e-12)


def test_grid_and_json() -> None:
    q = grid_points(4, 2)
    assert q.shape == (16, 2) and np.count_nonzero(~q.any(axis=1)) == 1
    assert set(np.round(q[:, 0] * 4).astype(int)) == {-2, -1, 0, 1}
    scan = bloch_scan(square_disks(), 4)
    d = scan.to_dict()
    assert d["points"] == 16 and d["flagged_points"] == 6 and d["rigid_tiling"] is False
    assert d["rtol"] == BLOCH_RTOL and len(d["smallest_singular_values"]) == 16
    assert {tuple(f["fractional"]) for f in d["flagged"]} == {
        (-0.5, 0.0), (-0.25, 0.0), (0.25, 0.0), (0.0, -0.5), (0.0, -0.25), (0.0, 0.25),
    }  # fmt: skip
    assert scan.image().shape == (4, 4)


@pytest.mark.parametrize("N", [0, 65, 2.5, True])
def test_bad_grid(N) -> None:
    with pytest.raises(InputError):
        bloch_scan(square_disks(), N)


def fcc_spheres():
    """Frictionless spheres on the fcc lattice: one grain, 6 bonds (z = 12)."""
    lat = 0.5 * np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0, 0.0])
    for off in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 0], [0, -1, 1], [1, 0, -1]):
        R = np.array(off) @ lat
        b.add_contact("A", "A", off, 0.5 * R, R)
    return b.build()


def test_three_dimensions() -> None:
    """Simple cubic spheres: floppy planes (one zero mode where one component of q is
    0, two on the axes); fcc spheres are a rigid tiling."""
    scan = bloch_scan(cubic(), 4)
    zeros = np.count_nonzero(scan.fractional == 0, axis=1)
    away = scan.away
    np.testing.assert_array_equal(scan.zero_modes[away], zeros[away])
    assert len(scan.flagged) == 4**3 - 3**3 - 1
    f = fcc_spheres()
    assert bool(np.all(f.is_sphere))
    s = bloch_scan(f, 4)
    assert s.rigid_tiling and s.min_away > 1e3 * s.tolerance
    for p in np.flatnonzero(s.away):
        np.testing.assert_allclose(
            s.singular_values[p, :3], bond_network_values(f, s.fractional[p]), atol=1e-13
        )
