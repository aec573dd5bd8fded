"""Measured forces of an imported LAMMPS packing: the part outside the self-stress space
is the same through the self-stress basis and through the stiffness solve, and it is
what ``granstress import --json`` reports."""

from __future__ import annotations

import numpy as np
import pytest
from packingfiles import jammed_disks

from granstress.cli.importer import force_outside_self_stresses
from granstress.model.packings.importing import import_packing
from granstress.periodic.forces import measured_forces


@pytest.fixture(scope="module")
def jammed(tmp_path_factory) -> dict:
    return jammed_disks(tmp_path_factory.mktemp("jam"), n=96, seed=3, phi=0.86)


def test_basis_and_stiffness_projections_agree_on_noisy_forces(jammed: dict) -> None:
    arr = import_packing(jammed["dump"], contacts=jammed["contacts"]).array
    assert measured_forces(arr).outside_self_stresses < 1e-8  # LAMMPS forces balance
    rng = np.random.default_rng(5)
    noisy = type(arr)(
        arr.lattice,
        arr.names,
        arr.centers,
        arr.between,
        arr.offsets,
        arr.points,
        arr.normals,
        arr.friction,
        forces=arr.forces * (1 + 0.2 * rng.normal(size=arr.n_contacts)),
    )
    basis = measured_forces(noisy, projection="basis").outside_self_stresses
    stiff = measured_forces(noisy, projection="stiffness").outside_self_stresses
    assert 0.01 < basis < 1.0
    assert stiff == pytest.approx(basis, rel=1e-6)
    assert force_outside_self_stresses(noisy) == pytest.approx(basis, rel=1e-6)
    assert force_outside_self_stresses(arr) < 1e-8
