"""Measured contact forces against the self-stresses of the array."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from randomarrays import random_honeycomb, random_rotation, random_triangular

from granstress.core.errors import InputError
from granstress.model.generators import disks_triangular
from granstress.model.packings.jamming import jam
from granstress.periodic.analysis import analyze
from granstress.periodic.equilibrium import EquilibriumOperator
from granstress.periodic.forces import force_vector, measured_forces


def null_space(array) -> np.ndarray:
    """Self-stress basis by an independent dense SVD (scipy)."""
    return sla.null_space(EquilibriumOperator(array).matrix(None, sparse=False), rcond=1e-10)


@pytest.fixture(scope="module")
def packing():
    """A harmonic jammed disk packing at p = 1e-5: 1 self-stress (Nc = 2(N-1)+1)."""
    res = jam(2, 32, 1e-5, seed=1)
    return res.to_array()


def test_jammed_isostatic_forces_are_the_geometry_only_prediction(packing) -> None:
    """At isostaticity the force law drops out: the soft-disk forces are the unique
    self-stress with their stress, to the force-balance residual of the packing."""
    an = analyze(packing)
    assert an.self_stresses == 1 and an.local_self_stresses == 0
    mf = measured_forces(packing)  # the forces the array carries
    assert mf.unique
    assert mf.residual < 1e-8
    assert mf.outside_self_stresses < 1e-8
    assert mf.prediction_deviation < 1e-8
    assert mf.prediction_max_deviation < 1e-7
    assert mf.pressure == pytest.approx(1e-5, rel=1e-2)
    # a compressed packing: negative-definite, symmetric Love-Weber stress
    assert np.all(np.linalg.eigvalsh(mf.stress) < 0)
    assert mf.stress_asymmetry < 1e-12
    # the prediction is the measured forces, contact by contact
    np.testing.assert_allclose(mf.predicted, packing.normal_forces, rtol=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_self_stress_recovered_to_roundoff(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for array in (random_triangular(rng), random_honeycomb(rng, 0.1)):
        an = analyze(array)
        assert an.local_self_stresses == 0 and an.self_stresses > 0
        x = null_space(array) @ rng.normal(size=an.self_stresses)
        mf = measured_forces(array, x)
        assert mf.residual < 1e-12
        assert mf.outside_self_stresses < 1e-12
        assert mf.prediction_deviation < 1e-12
        np.testing.assert_allclose(mf.predicted, x, atol=1e-12 * np.linalg.norm(x))


@pytest.mark.parametrize("eps", [1e-6, 1e-3, 0.1, 1.0])
def test_non_equilibrium_part_detected(eps: float) -> None:
    rng = np.random.default_rng(7)
    array = random_triangular(rng).supercell(np.diag([3, 2]))  # 6 grains, 18 unknowns
    Phi = null_space(array)
    x0 = Phi @ rng.normal(size=Phi.shape[1])
    r = rng.normal(size=array.n_unknowns)
    e = r - Phi @ (Phi.T @ r)  # orthogonal to every self-stress
    e *= eps * np.linalg.norm(x0) / np.linalg.norm(e)
    mf = measured_forces(array, x0 + e)
    assert mf.outside_self_stresses == pytest.approx(eps / np.sqrt(1 + eps**2), rel=1e-8)
    # the residual is E(0) e per grain, and is not zero
    E0 = EquilibriumOperator(array).matrix(None, sparse=False)
    net = E0 @ e
    M, d = array.n_grains, 2
    worst = max(
        np.max(np.linalg.norm(net[: M * d].reshape(M, d), axis=1)),
        np.max(np.abs(net[M * d :])),
    )
    assert mf.residual == pytest.approx(worst / mf.mean_force, rel=1e-10)
    assert mf.residual > 0.01 * eps


def test_stress_is_love_weber_and_prediction_matches_stress() -> None:
    rng = np.random.default_rng(3)
    array = random_honeycomb(rng, 0.1)
    x = rng.normal(size=array.n_unknowns)  # anything, balanced or not
    mf = measured_forces(array, x)
    # sigma = -(1/V) sum_c l_c (x) f_c by hand, with f_c the Cartesian force vector
    f = x.reshape(-1, 2)
    sig = -np.einsum("ci,cj->ij", array.branch_vectors, f) / array.volume
    np.testing.assert_allclose(mf.stress, sig, atol=1e-14)
    assert mf.pressure == pytest.approx(-np.trace(sig) / 2)
    # the prediction is a self-stress that carries the supported part of the measured
    # stress (the Frobenius projection on the allowed stresses)
    pred = measured_forces(array, mf.predicted)
    assert pred.residual < 1e-12 and pred.outside_self_stresses < 1e-12
    A = analyze(array).allowed_stresses
    supported = np.einsum("jab,j->ab", A, np.einsum("jab,ab->j", A, sig))
    np.testing.assert_allclose(pred.stress, supported, atol=1e-12)
    unsupported = np.linalg.norm(sig - supported) / np.linalg.norm(sig)
    assert mf.stress_fit_residual == pytest.approx(unsupported, rel=1e-8)


def test_invariance_under_rotation_permutation_and_flip() -> None:
    rng = np.random.default_rng(11)
    array = random_honeycomb(rng, 0.1)  # rough contacts: force vectors rotate
    Phi = null_space(array)
    x = Phi @ rng.normal(size=Phi.shape[1]) + 0.01 * rng.normal(size=array.n_unknowns)
    base = measured_forces(array, x)
    Q = random_rotation(rng, 2)
    rot = array.transformed(rotation=Q, shift=[0.3, -0.2], scale=2.0)
    f = x.reshape(-1, 2)
    mr = measured_forces(rot, (f @ Q.T).reshape(-1))
    C = array.n_contacts
    gp, cp = rng.permutation(array.n_grains), rng.permutation(C)
    mp = measured_forces(array.permuted(gp, cp), f[cp].reshape(-1))
    flip = rng.choice(C, size=C // 2, replace=False)
    g = f.copy()
    g[flip] *= -1.0  # a flipped contact's unknown is the force h exerts on g
    mfl = measured_forces(array.flipped(flip), g.reshape(-1))
    for other, stress in (
        (mr, Q @ base.stress @ Q.T / 2.0),  # lengths x2: stress / 2 in 2D (l / V)
        (mp, base.stress),
        (mfl, base.stress),
    ):
        assert other.outside_self_stresses == pytest.approx(base.outside_self_stresses, rel=1e-9)
        assert other.prediction_deviation == pytest.approx(base.prediction_deviation, rel=1e-7)
        np.testing.assert_allclose(other.stress, stress, atol=1e-13)
    assert mp.residual == pytest.approx(base.residual, rel=1e-9)
    assert mfl.residual == pytest.approx(base.residual, rel=1e-9)


def test_local_self_stresses_mean_no_unique_prediction() -> None:
    array = disks_triangular(seed=1).supercell(np.diag([2, 2]))
    an = analyze(array)
    assert an.local_self_stresses > 0
    x = null_space(array) @ np.random.default_rng(0).normal(size=an.self_stresses)
    mf = measured_forces(array, x)
    assert not mf.unique and mf.predicted is None and mf.prediction_deviation is None
    assert mf.outside_self_stresses < 1e-12
    d = mf.to_dict()
    assert d["prediction_unique"] is False and d["prediction_deviation"] is None


def test_sparse_path_agrees_with_dense() -> None:
    rng = np.random.default_rng(5)
    array = random_triangular(rng).supercell(np.diag([10, 8]))  # 240 unknowns
    Phi = null_space(random_triangular(np.random.default_rng(5)))
    assert Phi.shape[1] == 2
    an = analyze(array, solver="dense")
    x = an.self_stress_basis @ rng.normal(size=an.self_stresses)
    x = x + 1e-3 * np.linalg.norm(x) * rng.normal(size=x.size) / np.sqrt(x.size)
    md = measured_forces(array, x, solver="dense")
    ms = measured_forces(array, x, solver="sparse")
    assert md.solver == "dense" and ms.solver == "sparse"
    assert ms.outside_self_stresses == pytest.approx(md.outside_self_stresses, rel=1e-8)
    assert ms.prediction_deviation == pytest.approx(md.prediction_deviation, rel=1e-8)
    np.testing.assert_allclose(ms.predicted, md.predicted, atol=1e-10 * np.linalg.norm(x))


def test_force_layouts() -> None:
    rng = np.random.default_rng(2)
    array = random_honeycomb(rng)  # every contact rough: (C, d) rows are the unknowns
    x = rng.normal(size=array.n_unknowns)
    np.testing.assert_array_equal(force_vector(array, x.reshape(-1, 2)), x)
    np.testing.assert_array_equal(force_vector(array, list(x.reshape(-1, 2))), x)
    disks = disks_triangular(seed=1)
    phi = rng.normal(size=disks.n_contacts)
    vecs = phi[:, None] * disks.normals  # force vectors of frictionless contacts
    np.testing.assert_allclose(force_vector(disks, vecs), phi, atol=1e-15)
    np.testing.assert_array_equal(force_vector(disks, phi), phi)


@pytest.mark.parametrize(
    "forces, field",
    [
        ([1.0, 2.0], "contacts[].force"),
        ([1.0, None, 2.0], "contacts[1].force"),
        ([1.0, np.nan, 2.0], "contacts[1].force"),
        ([1.0, [1.0, 2.0], 2.0], "contacts[1].force"),
        ([0.0, 0.0, 0.0], "contacts[].force"),
    ],
)
def test_bad_forces(forces, field: str) -> None:
    disks = disks_triangular(seed=1)
    with pytest.raises(InputError) as exc:
        measured_forces(disks, forces)
    assert exc.value.field == field


def test_no_forces_is_an_error() -> None:
    with pytest.raises(InputError, match="no measured forces"):
        measured_forces(disks_triangular(seed=1))


def test_stiffness_path_agrees_with_the_basis() -> None:
    """Without the self-stress basis: x - E^+ E x from one LU of the stiffness."""
    rng = np.random.default_rng(13)
    for array in (
        disks_triangular(seed=2).supercell(np.diag([4, 3])),  # hyperstatic: auto -> stiffness
        random_honeycomb(rng, 0.1).supercell(np.diag([3, 3])),
    ):
        Phi = null_space(array)
        x = Phi @ rng.normal(size=Phi.shape[1])
        for eps in (0.0, 1e-6, 0.3):
            r = rng.normal(size=x.size)
            e = r - Phi @ (Phi.T @ r)
            xe = x + eps * np.linalg.norm(x) * e / np.linalg.norm(e)
            mb = measured_forces(array, xe, projection="basis")
            ms = measured_forces(array, xe, projection="stiffness")
            assert ms.solver == "stiffness" and ms.self_stresses is None and not ms.unique
            want = eps / np.sqrt(1 + eps**2)
            assert mb.outside_self_stresses == pytest.approx(want, rel=1e-8, abs=1e-13)
            assert ms.outside_self_stresses == pytest.approx(want, rel=1e-8, abs=1e-12)
            assert ms.residual == mb.residual
            np.testing.assert_array_equal(ms.stress, mb.stress)
    hyper = disks_triangular(seed=2).supercell(np.diag([4, 3]))
    assert measured_forces(hyper, null_space(hyper)[:, 0]).solver == "stiffness"
    with pytest.raises(InputError):
        measured_forces(hyper, null_space(hyper)[:, 0], projection="svd")
