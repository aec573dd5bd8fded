"""Compliance in the model: stiffness and interaction fields, the law's stiffnesses."""

from __future__ import annotations

import json

import numpy as np
import pytest

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.model.compliance import (
    Interaction,
    contact_stiffness,
    law_forces,
    law_stiffness,
    pair_energy,
    pair_force,
    pair_stiffness,
    stiffness_source,
    with_interaction,
)
from granstress.model.io import array_from_dict, array_to_dict, dumps_array, loads_array
from granstress.model.packings.spheres import sphere_packing


@pytest.fixture(scope="module")
def hex_disks() -> PeriodicArray:
    """A compressed triangular crystal of equal disks (radius 0.5, spacing 0.98)."""
    a = 0.98
    lattice = np.array([[a, 0.0], [0.5 * a, np.sqrt(3) / 2 * a]])
    centres = np.mgrid[0:3, 0:3].reshape(2, -1).T @ lattice
    array, _ = sphere_packing(lattice * 3, centres, [0.5] * 9)
    return array


@pytest.fixture(scope="module")
def jammed():
    from granstress.model.packings.jamming import jam

    return {law: jam(2, 32, 1e-3, law=law, seed=3).to_array() for law in ("harmonic", "hertz")}


# ------------------------------------------------------------------ the pair law
@pytest.mark.parametrize("a", [2.0, 2.5, 3.3, 1.7])
def test_law_derivatives_against_finite_differences(a):
    it = Interaction("power", a, energy_scale=2.7)
    s = 1.3
    r = np.array([0.9, 1.1, 1.25])
    h = 1e-5
    f_fd = -(pair_energy(r + h, s, it) - pair_energy(r - h, s, it)) / (2 * h)
    U = pair_energy
    k_fd = (U(r + h, s, it) - 2 * U(r, s, it) + U(r - h, s, it)) / h**2
    np.testing.assert_allclose(pair_force(r, s, it), f_fd, rtol=1e-7)
    np.testing.assert_allclose(pair_stiffness(r, s, it), k_fd, rtol=1e-4)


def test_harmonic_and_hertz_closed_forms():
    s, r, eps = 1.2, 1.15, 3.0
    assert pair_stiffness(r, s, Interaction("harmonic", energy_scale=eps)) == pytest.approx(
        eps / s**2
    )
    assert pair_stiffness(r, s, Interaction("hertz", energy_scale=eps)) == pytest.approx(
        1.5 * eps / s**2 * (1 - r / s) ** 0.5
    )
    # no overlap: no force, no stiffness
    assert pair_force(1.3, s, Interaction("hertz")) == 0.0
    assert pair_stiffness(1.3, s, Interaction("harmonic")) == 0.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"law": "cubic"}, "interaction.law"),
        ({"law": "harmonic", "exponent": 3.0}, "interaction.exponent"),
        ({"law": "power"}, "interaction.exponent"),
        ({"law": "power", "exponent": 1.0}, "interaction.exponent"),
        ({"law": "hertz", "energy_scale": 0.0}, "interaction.energy_scale"),
        ({"law": "hertz", "energy_scale": float("nan")}, "interaction.energy_scale"),
        ({"law": "hertz", "tangential_ratio": -1.0}, "interaction.tangential_ratio"),
    ],
)
def test_interaction_validation(kwargs, field):
    with pytest.raises(InputError) as err:
        Interaction(**kwargs)
    assert err.value.field == field


# ------------------------------------------------------------- attached to arrays
def test_with_interaction_on_a_crystal(hex_disks):
    it = Interaction("harmonic", energy_scale=2.0)
    arr = with_interaction(hex_disks, it)
    assert stiffness_source(arr) == "law"
    np.testing.assert_allclose(arr.stiffness[:, 0], 2.0 / 1.0**2)
    assert np.isnan(arr.stiffness[:, 1]).all()  # frictionless: no k_t
    hz = with_interaction(hex_disks, Interaction("hertz"))
    np.testing.assert_allclose(hz.stiffness[:, 0], 1.5 * (1 - 0.98) ** 0.5)
    np.testing.assert_allclose(law_forces(hex_disks, Interaction("hertz")), (1 - 0.98) ** 1.5)


def test_law_forces_of_jammed_packings_match_their_measured_forces(jammed):
    for law, arr in jammed.items():
        f = law_forces(arr, Interaction(law))
        assert np.max(np.abs(f - arr.normal_forces)) < 1e-9 * np.mean(f)
        k = law_stiffness(arr, Interaction(law))
        assert np.all(k > 0)


def test_law_needs_radii_and_overlap(hex_disks):
    bare = PeriodicArray(
        hex_disks.lattice,
        hex_disks.names,
        hex_disks.centers,
        hex_disks.between,
        hex_disks.offsets,
        hex_disks.points,
        hex_disks.normals,
        hex_disks.friction,
    )
    with pytest.raises(InputError, match="radius"):
        with_interaction(bare, Interaction("harmonic"))
    small = PeriodicArray(
        hex_disks.lattice,
        hex_disks.names,
        hex_disks.centers,
        hex_disks.between,
        hex_disks.offsets,
        hex_disks.points,
        hex_disks.normals,
        hex_disks.friction,
        radii=np.full(9, 0.48),
    )
    with pytest.raises(InputError, match=r"contacts\[0\]: the grains do not overlap"):
        with_interaction(small, Interaction("hertz"))


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_stiffness_is_an_input_error_naming_the_field(hex_disks, bad):
    k = np.ones(hex_disks.n_contacts)
    k[4] = bad
    with pytest.raises(InputError) as err:
        PeriodicArray(
            hex_disks.lattice,
            hex_disks.names,
            hex_disks.centers,
            hex_disks.between,
            hex_disks.offsets,
            hex_disks.points,
            hex_disks.normals,
            hex_disks.friction,
            stiffness=k,
        )
    assert err.value.field == "contacts[4].stiffness"


def test_rough_contacts_need_a_tangential_stiffness(hex_disks):
    fr = np.ones(hex_disks.n_contacts, dtype=bool)
    k = np.ones((hex_disks.n_contacts, 2))
    k[2, 1] = 0.0
    args = (
        hex_disks.lattice,
        hex_disks.names,
        hex_disks.centers,
        hex_disks.between,
        hex_disks.offsets,
        hex_disks.points,
        hex_disks.normals,
        fr,
    )
    with pytest.raises(InputError, match=r"contacts\[2\]\.stiffness: the tangential"):
        PeriodicArray(*args, stiffness=k)
    arr = PeriodicArray(*args, stiffness=np.full(hex_disks.n_contacts, 3.0))
    np.testing.assert_array_equal(arr.stiffness, 3.0)  # k_t = k_n when one number
    hz = with_interaction(
        PeriodicArray(*args, radii=hex_disks.radii), Interaction("hertz", tangential_ratio=0.5)
    )
    np.testing.assert_allclose(hz.stiffness[:, 1], 0.5 * hz.stiffness[:, 0])


def test_transformations_carry_stiffness_and_interaction(hex_disks):
    arr = with_interaction(hex_disks, Interaction("hertz", energy_scale=2.0))
    k = arr.stiffness[:, 0]
    rng = np.random.default_rng(0)
    cp = rng.permutation(arr.n_contacts)
    gp = rng.permutation(arr.n_grains)
    np.testing.assert_array_equal(arr.permuted(gp, cp).stiffness[:, 0], k[cp])
    assert arr.permuted(gp, cp).interaction == arr.interaction
    np.testing.assert_array_equal(arr.flipped([0, 3]).stiffness[:, 0], k)
    np.testing.assert_array_equal(arr.with_basis([[1, 1], [0, 1]]).stiffness[:, 0], k)
    sup = arr.supercell(np.diag([2, 1]))
    np.testing.assert_array_equal(sup.stiffness[:, 0], np.tile(k, 2))
    assert sup.interaction == arr.interaction
    # scaling lengths by s: forces kept, stiffness / s, energy scale * s; the law agrees
    rot = np.array([[0.6, -0.8], [0.8, 0.6]])
    big = arr.transformed(rotation=rot, scale=3.0)
    np.testing.assert_allclose(big.stiffness[:, 0], k / 3.0)
    assert big.interaction.energy_scale == pytest.approx(6.0)
    np.testing.assert_allclose(contact_stiffness(big)[0][:, 0], k / 3.0, rtol=1e-12)
    np.testing.assert_allclose(
        law_forces(big, big.interaction), law_forces(arr, arr.interaction), rtol=1e-12
    )


def test_sources_and_law_agreement(hex_disks):
    assert contact_stiffness(hex_disks)[1] == "uniform"
    np.testing.assert_array_equal(contact_stiffness(hex_disks)[0][:, 0], 1.0)
    arr = with_interaction(hex_disks, Interaction("harmonic"))
    d = array_to_dict(arr)
    d.pop("interaction")
    d["contacts"][0]["stiffness"] = 5.0
    filed = array_from_dict(d)
    assert contact_stiffness(filed)[1] == "file"
    assert contact_stiffness(filed)[0][0, 0] == 5.0
    d = array_to_dict(arr)
    d["contacts"][1]["stiffness"] = 5.0
    with pytest.raises(InputError, match=r"contacts\[1\]\.stiffness: 5 differs"):
        contact_stiffness(array_from_dict(d))


# ------------------------------------------------------------------------- files
def test_file_round_trip(hex_disks):
    arr = with_interaction(hex_disks, Interaction("hertz", energy_scale=0.5))
    text = dumps_array(arr)
    doc = json.loads(text)
    assert list(doc)[:4] == ["description", "dimension", "lattice", "interaction"]
    assert doc["interaction"] == {
        "law": "hertz",
        "exponent": 2.5,
        "energy_scale": 0.5,
        "tangential_ratio": 1.0,
    }
    assert isinstance(doc["contacts"][0]["stiffness"], float)
    back = loads_array(text)
    np.testing.assert_array_equal(back.stiffness, arr.stiffness)
    assert back.interaction == arr.interaction
    # arrays without the fields write none of them
    assert "interaction" not in json.loads(dumps_array(hex_disks))
    assert "stiffness" not in json.loads(dumps_array(hex_disks))["contacts"][0]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["contacts"][0].update(stiffness=0.0), r"^contacts\[0\]\.stiffness: the"),
        (lambda d: d["contacts"][1].update(stiffness=-2), r"^contacts\[1\]\.stiffness: the normal"),
        (lambda d: d["contacts"][0].update(stiffness="1"), r"^contacts\[0\]\.stiffness: must be"),
        (lambda d: d["contacts"][0].update(stiffness=[1.0, 1.0]), r"one number k_n"),
        (lambda d: d["contacts"][2].pop("stiffness"), r"^contacts\[2\]\.stiffness: required"),
        (lambda d: d.update(interaction={"law": "soft"}), r"^interaction\.law: must be one of"),
        (lambda d: d.update(interaction={"law": "power"}), r"^interaction\.exponent: the power"),
        (lambda d: d.update(interaction={"law": "hertz", "eps": 1}), r"^interaction\.eps: unknown"),
        (
            lambda d: d.update(interaction={"law": "hertz", "energy_scale": -1.0}),
            r"^interaction\.energy_scale: must be a positive",
        ),
    ],
)
def test_bad_files_name_the_field(hex_disks, edit, message):
    d = array_to_dict(with_interaction(hex_disks, Interaction("harmonic")))
    edit(d)
    with pytest.raises(InputError, match=message) as err:
        array_from_dict(json.loads(json.dumps(d)))
    assert "\n" not in str(err.value)


def test_rough_contact_stiffness_pair_in_files(hex_disks):
    d = array_to_dict(hex_disks)
    for c in d["contacts"]:
        c["friction"] = True
        c["stiffness"] = [2.0, 0.5]
    arr = array_from_dict(d)
    np.testing.assert_array_equal(arr.stiffness, [[2.0, 0.5]] * arr.n_contacts)
    assert json.loads(dumps_array(arr))["contacts"][0]["stiffness"] == [2.0, 0.5]
    d["contacts"][0]["stiffness"] = [2.0]
    with pytest.raises(InputError, match=r"contacts\[0\]\.stiffness: must have length 2"):
        array_from_dict(d)
