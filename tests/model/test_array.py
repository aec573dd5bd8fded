"""The optional per-grain and per-contact data of a PeriodicArray and its transformations."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray


def two_grain_array(friction: bool, forces: np.ndarray | None) -> PeriodicArray:
    """Two disks per square cell, a chain along x and a chain along y, 4 contacts.

    The measured forces are a self-stress: every grain is balanced.
    """
    lat = np.array([[2.0, 0.0], [0.0, 1.5]])
    centers = np.array([[0.0, 0.0], [1.0, 0.0]])
    between = np.array([[0, 1], [1, 0], [0, 0], [1, 1]])
    offsets = np.array([[0, 0], [1, 0], [0, 1], [0, 1]])
    branch = centers[between[:, 1]] + offsets @ lat - centers[between[:, 0]]
    points = centers[between[:, 0]] + 0.5 * branch
    return PeriodicArray(
        lattice=lat,
        names=("a", "b"),
        centers=centers,
        between=between,
        offsets=offsets,
        points=points,
        normals=branch,
        friction=np.full(4, friction),
        radii=np.array([0.5, 0.55]),
        source_ids=(7, "x9"),
        forces=forces,
    )


def net_force(arr: PeriodicArray) -> np.ndarray:
    """Net measured force on every grain, (M, d)."""
    f = arr.force_vectors
    net = np.zeros((arr.n_grains, arr.dimension))
    np.add.at(net, arr.between[:, 0], -f)
    np.add.at(net, arr.between[:, 1], f)
    return net


def balanced(friction: bool) -> PeriodicArray:
    arr = two_grain_array(friction, None)
    n = arr.normals
    # chain x: contacts 0 and 1 carry the same phi; chains y: contacts 2, 3 anything
    phi = np.array([1.5, 1.5, 0.7, 0.3])
    f = phi if not friction else phi[:, None] * n
    return two_grain_array(friction, f)


@pytest.mark.parametrize("friction", [False, True])
def test_balanced_forces_stay_balanced_under_every_transformation(friction: bool) -> None:
    arr = balanced(friction)
    assert np.abs(net_force(arr)).max() < 1e-12
    theta = 0.7
    Q = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    variants = [
        arr.transformed(Q, shift=[0.3, -1.0], scale=2.5),
        arr.with_basis(np.array([[1, 1], [0, 1]])),
        arr.permuted([1, 0], [3, 1, 0, 2]),
        arr.flipped([0, 2]),
        arr.supercell(np.array([[2, 0], [1, 1]])),
    ]
    for v in variants:
        assert np.abs(net_force(v)).max() < 1e-12
        # the normal forces (compressive positive) are a property of the contacts
        assert sorted(np.round(v.normal_forces, 12))[-1] == 1.5
        assert v.radii is not None and v.source_ids is not None


def test_flip_keeps_phi_and_negates_force_vectors() -> None:
    smooth = balanced(False).flipped([0])
    np.testing.assert_array_equal(smooth.forces, [1.5, 1.5, 0.7, 0.3])
    rough = balanced(True)
    back = rough.flipped([0])
    np.testing.assert_allclose(back.forces[0], -rough.forces[0])
    np.testing.assert_allclose(back.normal_forces, rough.normal_forces)


def test_transformations_carry_radii_and_ids() -> None:
    arr = balanced(False)
    scaled = arr.transformed(scale=3.0)
    np.testing.assert_allclose(scaled.radii, [1.5, 1.65])
    perm = arr.permuted([1, 0], [0, 1, 2, 3])
    assert perm.source_ids == ("x9", 7)
    np.testing.assert_array_equal(perm.radii, [0.55, 0.5])
    big = arr.supercell(np.diag([2, 3]))
    assert big.n_grains == 12 and big.source_ids.count(7) == 6
    assert big.forces.shape == (24,) and big.radii.shape == (12,)


def test_rotated_rough_forces_rotate() -> None:
    rough = balanced(True)
    Q = np.array([[0.0, -1.0], [1.0, 0.0]])
    rot = rough.transformed(Q)
    np.testing.assert_allclose(rot.forces, rough.forces @ Q.T)
    np.testing.assert_allclose(rot.normal_forces, rough.normal_forces)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"radii": np.array([0.5, 0.0])}, "grains[1].radius"),
        ({"radii": np.array([0.5, -1.0])}, "grains[1].radius"),
        ({"radii": np.array([0.5])}, "grains[].radius"),
        ({"source_ids": (1,)}, "grains[].source_id"),
        ({"source_ids": (1, 2.5)}, "grains[1].source_id"),
        ({"source_ids": (True, 2)}, "grains[0].source_id"),
        ({"forces": np.ones(3)}, "contacts[].force"),
        ({"forces": np.array([1.0, np.inf, 0.0, 0.0])}, "contacts[1].force"),
        (
            {"forces": np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])},
            "contacts[3].force",
        ),
    ],
)
def test_bad_optional_fields_name_the_field(change: dict, field: str) -> None:
    arr = two_grain_array(False, None)
    kw = {
        "lattice": arr.lattice,
        "names": arr.names,
        "centers": arr.centers,
        "between": arr.between,
        "offsets": arr.offsets,
        "points": arr.points,
        "normals": arr.normals,
        "friction": arr.friction,
        "radii": arr.radii,
        "source_ids": arr.source_ids,
    }
    kw.update(change)
    with pytest.raises(InputError) as exc:
        PeriodicArray(**kw)
    assert exc.value.field == field


def test_numbers_per_contact_need_frictionless_contacts() -> None:
    with pytest.raises(InputError) as exc:
        two_grain_array(True, np.ones(4))
    assert exc.value.field == "contacts[0].force"


def test_first_bad_contact_is_named() -> None:
    arr = two_grain_array(False, None)
    normals = arr.normals.copy()
    normals[2] = 0.0
    with pytest.raises(InputError) as exc:
        PeriodicArray(
            arr.lattice,
            arr.names,
            arr.centers,
            arr.between,
            arr.offsets,
            arr.points,
            normals,
            arr.friction,
        )
    assert str(exc.value) == "contacts[2].normal: must not be the zero vector"
    offsets = arr.offsets.copy()
    offsets[3] = 0
    with pytest.raises(InputError) as exc:
        PeriodicArray(
            arr.lattice,
            arr.names,
            arr.centers,
            arr.between,
            offsets,
            arr.points,
            arr.normals,
            arr.friction,
        )
    assert exc.value.field == "contacts[3]"
