"""Point-load response of periodic packings of compliant grains and the continuum limit."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.core.errors import AnalysisError, InputError
from granstress.core.serialize import to_jsonable
from granstress.model.compliance import Interaction, with_interaction
from granstress.model.generators import disordered_supercell, generate
from granstress.periodic.elastic import elastic, elastic_system
from granstress.transmission.elastic import (
    coarse_grained_stress,
    crossover_length,
    elastic_response,
)


@pytest.fixture(scope="module")
def jammed():
    from granstress.model.packings.jamming import jam

    arr = jam(2, 32, 1e-2, law="hertz", seed=5).to_array()
    return with_interaction(arr, Interaction("hertz"))


@pytest.fixture(scope="module")
def crystal():
    return generate("disks_triangular").supercell(np.diag([16, 16]))


def test_response_matches_a_direct_dense_solve(jammed):
    F = np.array([0.3, -1.0])
    res = elastic_response(jammed, 4, F)
    sysm = elastic_system(jammed)
    N, d = jammed.n_grains, 2
    loads = np.tile(-F / N, (N, 1))
    loads[4] += F
    u = (np.linalg.pinv(sysm.matrix.toarray()) @ loads.ravel()).reshape(N, d)
    u -= u.mean(axis=0)
    np.testing.assert_allclose(res.displacements, u, atol=1e-9 * np.max(np.abs(u)))
    assert res.residual < 1e-10
    # normal force increments: -k n . du, compressive positive, in file order
    n = jammed.branch_vectors / np.linalg.norm(jammed.branch_vectors, axis=1)[:, None]
    du = u[jammed.between[:, 1]] - u[jammed.between[:, 0]]
    np.testing.assert_allclose(
        res.contact_force_increments,
        -sysm.stiffness * np.einsum("ij,ij->i", du, n),
        atol=1e-9 * np.max(np.abs(res.contact_force_increments)),
    )
    assert res.stiffness_source == "law" and res.prestress


@pytest.mark.parametrize("prestress", [True, False])
def test_force_increments_balance_the_load_on_every_grain(jammed, prestress):
    F = np.array([1.0, 0.5])
    res = elastic_response(jammed, "7", F, prestress=prestress)
    N = jammed.n_grains
    net = np.zeros((N, 2))
    np.add.at(net, jammed.between[:, 1], res.force_vector_increments)
    np.add.at(net, jammed.between[:, 0], -res.force_vector_increments)
    loads = np.tile(-F / N, (N, 1))
    loads[jammed.index("7")] += F
    np.testing.assert_allclose(net + loads, 0.0, atol=1e-10)


def test_coarse_grained_stress_averages_to_the_love_stress(crystal):
    rng = np.random.default_rng(0)
    dF = rng.standard_normal((crystal.n_contacts, 2))
    sig = coarse_grained_stress(crystal, dF, 1.5, 64)
    l = crystal.branch_vectors
    love = -0.5 * np.einsum("ci,cj->ij", l, dF) / crystal.volume
    love = love + love.T
    np.testing.assert_allclose(sig.mean(axis=(0, 1)), love, atol=1e-12)


@pytest.mark.slow
def test_ordered_spring_lattice_follows_the_continuum_green_function(crystal):
    """Unit springs on a triangular lattice are isotropic: its response to a point force
    is the periodic elastic Green's function's once coarse-grained."""
    devs = []
    for W in (1.0, 2.0):
        res = elastic_response(crystal, 0, [0.0, -1.0], coarse_grain=W)
        devs.append(res.deviation)
        assert res.relative_deviation[-1] < 0.02
    assert devs[1] < devs[0] < 0.02
    # the grid only resolves the fields: spacing W/4 and W/16 agree to a few 1e-3
    fine = elastic_response(crystal, 0, [0.0, -1.0], coarse_grain=2.0, grid=128)
    coarse = elastic_response(crystal, 0, [0.0, -1.0], coarse_grain=2.0, grid=32)
    assert abs(fine.deviation - coarse.deviation) < 3e-3


@pytest.mark.slow
def test_disorder_raises_the_deviation_and_crossover(crystal):
    disordered = disordered_supercell(generate("disks_triangular"), [16, 16], 0.2, 4)
    ordered = crossover_length(crystal, loads=2, widths=[1, 2])
    rough = crossover_length(disordered, loads=2, widths=[1, 2])
    assert np.all(rough.deviations > 3 * ordered.deviations)
    assert rough.deviations[1] < rough.deviations[0]  # wider Gaussians: closer to continuum
    fine = elastic_response(disordered, 3, [1.0, 0.0], coarse_grain=2.0, grid=128)
    coarse = elastic_response(disordered, 3, [1.0, 0.0], coarse_grain=2.0, grid=32)
    assert fine.deviation == pytest.approx(coarse.deviation, rel=0.1)
    assert ordered.status == "below" and ordered.l_star is None
    doc = to_jsonable(rough)
    assert doc["threshold"] == 0.5 and len(doc["deviations"]) == 2


def test_floppy_packings_and_bad_loads_are_refused(jammed):
    floppy = generate("square_disks").supercell(np.diag([3, 3]))
    with pytest.raises(AnalysisError, match="not rigid"):
        elastic_response(floppy, 0, [1.0, 0.0])
    with pytest.raises(InputError, match="point-force"):
        elastic_response(jammed, 99, [1.0, 0.0])
    with pytest.raises(InputError, match="point-force"):
        elastic_response(jammed, 0, [0.0, 0.0])
    with pytest.raises(InputError, match="point-force"):
        elastic_response(jammed, 0, [1.0, 0.0, 0.0])
    with pytest.raises(InputError, match="coarse-grain"):
        elastic_response(jammed, 0, [1.0, 0.0], coarse_grain=0.1, grid=8)


def test_a_packing_unstable_to_shear_has_no_continuum_prediction(jammed):
    """With its prestress this small packing has a negative shear modulus (finite
    packings jammed in a fixed cell may be unstable to shear): no Green's function."""
    e = elastic(jammed)
    assert e.rigid and e.shear_modulus < 0
    with pytest.raises(AnalysisError, match="acoustic tensor"):
        elastic_response(jammed, 0, [1.0, 0.0], coarse_grain=1.0)


def test_json_form(jammed):
    res = elastic_response(jammed, 0, [1.0, 0.0], coarse_grain=1.0, prestress=False)
    doc = to_jsonable(res)
    assert len(doc["contact_force_increments"]) == jammed.n_contacts
    assert np.array(doc["displacements"]).shape == (jammed.n_grains, 2)
    cg = doc["coarse_grain"]
    assert cg["width"] == 1.0 and len(cg["grid"]) == 2
    assert np.array(cg["stress_increment"]).shape == tuple(cg["grid"]) + (2, 2)
    assert "stress_increment" not in res.to_dict(fields=False)["coarse_grain"]
    assert repr(res).startswith("ElasticResponse(grain 0")
    e = elastic(jammed)
    assert e.rigid  # the fixture is a rigid packing
