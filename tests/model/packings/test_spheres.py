"""Contact networks of periodic sphere and disk packings (granstress.model.packings.spheres)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from granstress.core.errors import InputError
from granstress.model.packings.spheres import (
    find_contacts,
    isostatic_contacts,
    minimum_image_offsets,
    rattler_threshold,
    remove_rattlers,
    sphere_packing,
)

TOUCH = 1e-9  # gap that makes exactly touching crystal neighbours count


def square_crystal(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n x n unit disks of diameter 1 in a sheared cell [[n, 0], [1, n]] (triclinic)."""
    pos = np.array([[i, j] for i in range(n) for j in range(n)], dtype=float)
    return np.array([[n, 0.0], [1.0, n]]), pos


def triangular_crystal(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n x n disks of diameter 1 on a triangular lattice in its 60-degree rhombic cell."""
    a1, a2 = np.array([1.0, 0.0]), np.array([0.5, np.sqrt(3) / 2])
    pos = np.array([i * a1 + j * a2 for i in range(n) for j in range(n)])
    return np.array([n * a1, n * a2]), pos


def fcc_crystal(n: int) -> tuple[np.ndarray, np.ndarray]:
    """fcc, nearest-neighbour distance 1: n^3 conventional cells (4 n^3 spheres).

    The cell is given by the triclinic basis (a1, a2 + a1, a3 + a2) of the cubic
    supercell, which describes the same periodic crystal.
    """
    a = np.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a
    cells = np.array(list(itertools.product(range(n), repeat=3)), dtype=float) * a
    pos = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    L = n * a * np.eye(3)
    U = np.array([[1, 0, 0], [1, 1, 0], [0, 1, 1]])
    return U @ L, pos


def brute_force(L, x, r, gap):
    """Every (i, j, n) with |x_j + n L - x_i| < r_i + r_j + gap, n in a wide range."""
    d = L.shape[0]
    found = set()
    rng = range(-3, 4)
    for i in range(len(x)):
        for j in range(i, len(x)):
            for n in itertools.product(rng, repeat=d):
                if i == j and not _lex_positive(n):
                    continue
                dist = np.linalg.norm(x[j] + np.array(n) @ L - x[i])
                if dist < r[i] + r[j] + gap:
                    found.add((i, j, tuple(n)))
    return found


def _lex_positive(n) -> bool:
    for v in n:
        if v:
            return v > 0
    return False


@pytest.mark.parametrize(
    ("crystal", "n", "per_grain"),
    [(square_crystal, 4, 4), (triangular_crystal, 3, 6), (fcc_crystal, 2, 12)],
)
def test_crystals_have_their_hand_counted_contacts(crystal, n: int, per_grain: int) -> None:
    L, pos = crystal(n)
    M = len(pos)
    arr, info = sphere_packing(L, pos, np.full(M, 0.5), gap=TOUCH)
    assert info.contacts == per_grain * M // 2
    assert info.mean_coordination == per_grain
    assert info.rattlers == 0
    np.testing.assert_allclose(np.linalg.norm(arr.branch_vectors, axis=1), 1.0)
    # contact point halfway (equal radii) and the normal along the branch vector
    np.testing.assert_allclose(
        arr.points, arr.centers[arr.between[:, 0]] + 0.5 * arr.branch_vectors
    )
    np.testing.assert_allclose(arr.normals, arr.branch_vectors)
    # each grain has per_grain contacts
    counts = np.bincount(arr.between.ravel(), minlength=M)
    assert (counts == per_grain).all()
    assert info.isostatic_contacts == arr.dimension * (M - 1) + 1


def test_without_gap_touching_neighbours_are_not_contacts_but_overlapping_are() -> None:
    L, pos = triangular_crystal(3)
    with pytest.raises(InputError, match="no two grains touch"):
        sphere_packing(L, pos, np.full(9, 0.5 - 1e-6))
    _, info = sphere_packing(L, pos, np.full(9, 0.5 + 1e-6))
    assert info.contacts == 27


def test_unwrapped_positions_give_the_same_network() -> None:
    L, pos = fcc_crystal(2)
    rng = np.random.default_rng(3)
    far = pos + rng.integers(-3, 4, size=(len(pos), 3)) @ L
    a, _ = sphere_packing(L, pos, np.full(len(pos), 0.5), gap=TOUCH)
    b, _ = sphere_packing(L, far, np.full(len(pos), 0.5), gap=TOUCH)

    def network(arr):
        return sorted(
            (int(g), int(h), *np.round(v, 9))
            for (g, h), v in zip(arr.between, arr.branch_vectors, strict=True)
        )

    assert len(network(a)) == 192
    assert network(a) == network(b)
    # the centres are the same grains up to lattice translations
    frac = (a.centers - b.centers) @ np.linalg.inv(L)
    np.testing.assert_allclose(frac, np.rint(frac), atol=1e-9)


@pytest.mark.parametrize(("seed", "d"), [(0, 2), (1, 2), (2, 3), (3, 3)])
def test_search_matches_brute_force_in_a_skewed_cell(seed: int, d: int) -> None:
    """Random polydisperse grains in a strongly sheared small cell (images matter)."""
    rng = np.random.default_rng(seed)
    M = 14 if d == 2 else 10
    L = np.eye(d) * 3.0 + np.triu(rng.uniform(-2.0, 2.0, (d, d)), 1)
    x = rng.uniform(0, 1, (M, d)) @ L
    r = rng.uniform(0.3, 0.6, M)
    i, j, off, dist = find_contacts(L, x, r, gap=0.1)
    got = {(int(a), int(b), tuple(int(v) for v in n)) for a, b, n in zip(i, j, off, strict=True)}
    want = brute_force(L, x - np.floor(x @ np.linalg.inv(L)) @ L, r, 0.1)
    assert got == want
    assert len(got) == len(i)  # no contact listed twice
    assert (dist < r[i] + r[j] + 0.1).all()


def test_radius_weighted_contact_point() -> None:
    L = np.eye(2) * 10.0
    x = np.array([[1.0, 1.0], [3.0, 1.0]])
    arr, _ = sphere_packing(L, x, [0.5, 1.5], keep_rattlers=True, gap=TOUCH)
    np.testing.assert_allclose(arr.points[0], [1.5, 1.0])
    np.testing.assert_allclose(arr.normals[0], [1.0, 0.0])


def test_rattlers_removed_iteratively() -> None:
    # grain 3 has 2 contacts: removed; then grain 2 is left with 2: removed too
    i = np.array([0, 0, 1, 0, 1, 2, 2, 3])
    j = np.array([1, 1, 0, 2, 2, 3, 4, 4])
    g, c = remove_rattlers(5, i, j, 3)
    # counts: 0:4, 1:4, 2:4, 3:2, 4:2 -> drop 3, 4; then 2 has 2 -> drop; 0, 1 keep 3 each
    assert g.tolist() == [True, True, False, False, False]
    assert c.tolist() == [True, True, True, False, False, False, False, False]


def test_rattler_in_a_vacancy_is_removed_and_ids_kept() -> None:
    """A small disk in the hole of a triangular crystal with a vacancy touches nothing."""
    L, pos = triangular_crystal(4)
    radii = np.full(len(pos), 0.5)
    radii[5] = 0.2  # grain 5 shrinks: a vacancy with a rattler in it
    order = [k for k in range(16) if k != 5] + [5]
    pos, radii = pos[order], radii[order]
    ids = [100 + k for k in range(len(pos))]
    arr, info = sphere_packing(L, pos, radii, ids=ids, gap=TOUCH)
    assert info.rattlers == 1 and info.grains == 15
    # the 6 neighbours of the vacancy keep 5 contacts: 3 * 16 - 6 contacts remain
    assert info.contacts == 48 - 6
    assert ids[-1] not in arr.source_ids
    assert arr.source_ids == tuple(ids[:-1])
    assert arr.names == tuple(str(v) for v in ids[:-1])
    kept_all, info_all = sphere_packing(L, pos, radii, ids=ids, gap=TOUCH, keep_rattlers=True)
    assert info_all.rattlers == 0 and info_all.grains == 16


def test_rough_rule_and_counts() -> None:
    assert rattler_threshold(2, False) == 3 and rattler_threshold(3, False) == 4
    assert rattler_threshold(2, True) == 2 and rattler_threshold(3, True) == 2
    assert isostatic_contacts(10, 2, False) == 19
    assert isostatic_contacts(10, 3, False) == 28
    # rough: C d >= N d (d + 1) / 2 - d + 1
    assert isostatic_contacts(10, 2, True) == 15  # 2 C >= 29
    assert isostatic_contacts(10, 3, True) == 20  # 3 C >= 58
    L, pos = square_crystal(3)
    arr, info = sphere_packing(L, pos, np.full(9, 0.5), gap=TOUCH, friction=True)
    assert arr.friction.all() and info.friction and info.isostatic_contacts == 13
    assert arr.n_unknowns == 2 * 18


def test_explicit_contacts_with_forces_and_the_sign_convention() -> None:
    """Uniform compression of a triangular crystal: equal forces, every grain balanced."""
    L, pos = triangular_crystal(3)
    r = np.full(9, 0.5)
    i, j, off, _ = find_contacts(L, pos, r, gap=TOUCH)
    # give half the contacts from the other side; phi is the same
    flip = np.arange(i.size) % 2 == 1
    i2, j2, off2 = np.where(flip, j, i), np.where(flip, i, j), np.where(flip[:, None], -off, off)
    arr, info = sphere_packing(L, pos, r, contacts=(i2, j2, off2), forces=np.full(i.size, 2.0))
    np.testing.assert_array_equal(arr.forces, 2.0)
    assert info.force_balance_residual < 1e-12
    # force vectors: the force i exerts on j; compressive pushes j away from i
    branch = pos[j2] + off2 @ L - pos[i2]
    vec = 2.0 * branch / np.linalg.norm(branch, axis=1)[:, None]
    arr_v, _ = sphere_packing(L, pos, r, contacts=(i2, j2, off2), forces=vec)
    np.testing.assert_allclose(arr_v.forces, 2.0)
    rough, info_r = sphere_packing(L, pos, r, contacts=(i2, j2, off2), forces=vec, friction=True)
    np.testing.assert_allclose(rough.normal_forces, 2.0)
    assert info_r.force_balance_residual < 1e-12
    # a contact listed twice is kept once
    dup = (np.r_[i2, j2[:1]], np.r_[j2, i2[:1]], np.r_[off2, -off2[:1]])
    arr_d, info_d = sphere_packing(L, pos, r, contacts=dup, forces=np.full(i.size + 1, 2.0))
    assert info_d.contacts == i.size
    # an unbalanced force shows in the residual
    f = np.full(i.size, 2.0)
    f[0] = 3.0
    _, info_u = sphere_packing(L, pos, r, contacts=(i2, j2, off2), forces=f)
    assert info_u.force_balance_residual == pytest.approx(1.0 / (2.0 + 1.0 / i.size))


def test_explicit_contacts_of_unwrapped_positions() -> None:
    L, pos = square_crystal(3)
    r = np.full(9, 0.5)
    i, j, off, _ = find_contacts(L, pos, r, gap=TOUCH)
    shifted = pos + np.array([[2, -1]]) @ L  # every grain one cell away
    shifted[0] += L[0]  # grain 0 one more
    off_s = minimum_image_offsets(L, shifted, i, j)
    a, _ = sphere_packing(L, pos, r, contacts=(i, j, minimum_image_offsets(L, pos, i, j)))
    b, _ = sphere_packing(L, shifted, r, contacts=(i, j, off_s))
    np.testing.assert_allclose(a.branch_vectors, b.branch_vectors, atol=1e-12)
    np.testing.assert_array_equal(a.offsets, b.offsets)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"radii": [0.5, 0.0, 0.5, 0.5]}, "radius: must be positive and finite, got 0.0"),
        ({"radii": [0.5, 0.5, np.nan, 0.5]}, "radius: must be positive"),
        ({"radii": [4.0] * 4}, "radius: grains"),
        ({"ids": [1, 2, 2, 3]}, "id: duplicate particle id 2"),
        ({"gap": -1.0}, "gap: must be a non-negative length"),
        ({"forces": [1.0] * 4}, "forces: measured forces need explicit contacts"),
    ],
)
def test_bad_inputs_are_one_line_errors(kwargs: dict, message: str) -> None:
    L, pos = square_crystal(2)
    args = {"radii": [0.5] * 4, "gap": TOUCH}
    args.update(kwargs)
    radii = args.pop("radii")
    with pytest.raises(InputError) as exc:
        sphere_packing(L, pos, radii, **args)
    assert str(exc.value).startswith(message)
    assert "\n" not in str(exc.value)


def test_everything_overlapping_is_refused_before_the_search_blows_up() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 10, (2000, 2))
    with pytest.raises(InputError, match="neighbours per grain"):
        sphere_packing(np.eye(2) * 10, x, np.full(2000, 3.0))
