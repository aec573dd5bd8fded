"""Elastic analysis: stiffness matrix and elastic tensor against the packing's own energy."""

from __future__ import annotations

import json

import numpy as np
import pytest

import granstress.periodic.elastic as el
from granstress.core.errors import AnalysisError, InputError
from granstress.core.linalg import sym_basis
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.compliance import Interaction, pair_energy, with_interaction
from granstress.model.generators import disordered_supercell, generate
from granstress.model.io import array_from_dict, array_to_dict
from granstress.periodic.elastic import elastic, elastic_system

SQ3 = float(np.sqrt(3.0))


@pytest.fixture(scope="module")
def packings() -> dict[str, PeriodicArray]:
    """Jammed 32-disk packings of both laws, with the law attached."""
    from granstress.model.packings.jamming import jam

    out = {}
    for law in ("harmonic", "hertz"):
        arr = jam(2, 32, 1e-2, law=law, seed=5).to_array()
        out[law] = with_interaction(arr, Interaction(law))
    return out


def bare(arr: PeriodicArray, **extras) -> PeriodicArray:
    """The geometry of ``arr`` with only the given optional fields."""
    return PeriodicArray(
        arr.lattice,
        arr.names,
        arr.centers,
        arr.between,
        arr.offsets,
        arr.points,
        arr.normals,
        arr.friction,
        **extras,
    )


class Network:
    """The packing's energy as a function of positions and lattice (fixed contact list).

    With a law: the law's pair energy. Without: harmonic springs of the array's
    stiffness whose rest lengths give the measured forces (zero without forces).
    """

    def __init__(self, arr: PeriodicArray, k: np.ndarray, f: np.ndarray) -> None:
        self.arr = arr
        self.g, self.h = arr.between[:, 0], arr.between[:, 1]
        self.off = arr.offsets.astype(float)
        r = np.linalg.norm(arr.branch_vectors, axis=1)
        self.law = arr.interaction
        if self.law is not None:
            self.s = arr.radii[self.g] + arr.radii[self.h]
        self.k = k
        self.r0 = r + f / k

    def branches(self, X: np.ndarray, L: np.ndarray) -> np.ndarray:
        return X[self.h] + self.off @ L - X[self.g]

    def energy(self, X: np.ndarray, L: np.ndarray) -> float:
        r = np.linalg.norm(self.branches(X, L), axis=1)
        if self.law is not None:
            return float(np.sum(pair_energy(r, self.s, self.law)))
        return float(np.sum(0.5 * self.k * (r - self.r0) ** 2))

    def gradient(self, X: np.ndarray, L: np.ndarray) -> np.ndarray:
        lv = self.branches(X, L)
        r = np.linalg.norm(lv, axis=1)
        if self.law is not None:
            a, eps = self.law.exponent, self.law.energy_scale
            dU = -eps / self.s * np.clip(1 - r / self.s, 0, None) ** (a - 1)
        else:
            dU = self.k * (r - self.r0)
        t = (dU / r)[:, None] * lv
        G = np.zeros_like(X)
        np.add.at(G, self.h, t)
        np.add.at(G, self.g, -t)
        return G

    def hessian_fd(self, X: np.ndarray, L: np.ndarray, h: float = 1e-7) -> np.ndarray:
        n = X.size
        H = np.zeros((n, n))
        for i in range(n):
            dX = np.zeros(n)
            dX[i] = h
            gp = self.gradient(X + dX.reshape(X.shape), L).ravel()
            gm = self.gradient(X - dX.reshape(X.shape), L).ravel()
            H[:, i] = (gp - gm) / (2 * h)
        return 0.5 * (H + H.T)

    def relaxed_energy(self, strain: np.ndarray, steps: int = 5) -> float:
        """Energy after the affine map F = I + strain and relaxation (grain 0 pinned).

        Newton steps with the finite-difference Hessian of the undeformed packing
        (computed once): the iteration converges linearly at a rate of order
        strain / overlap, to round-off in a few steps.
        """
        F = np.eye(len(strain)) + strain
        X = self.arr.centers @ F.T
        L = self.arr.lattice @ F.T
        d = X.shape[1]
        if not hasattr(self, "_h0"):
            self._h0 = self.hessian_fd(self.arr.centers, self.arr.lattice)[d:, d:]
        for _ in range(steps):
            g = self.gradient(X, L).ravel()[d:]
            step = np.linalg.solve(self._h0, -g)
            X = X + np.concatenate([np.zeros(d), step]).reshape(X.shape)
        return self.energy(X, L)


def network(arr: PeriodicArray) -> Network:
    sysm = elastic_system(arr)
    return Network(arr, sysm.stiffness, sysm.forces)


# ------------------------------------------------------------ the stiffness matrix
@pytest.mark.parametrize("law", ["harmonic", "hertz"])
def test_stiffness_matrix_is_the_hessian_of_the_energy(packings, law):
    arr = packings[law]
    net = network(arr)
    H_fd = net.hessian_fd(arr.centers, arr.lattice)
    H = elastic_system(arr).matrix.toarray()
    assert np.max(np.abs(H - H_fd)) < 1e-6 * np.max(np.abs(H))
    # the prestress term matters at this precision: without it the match fails
    H0 = elastic_system(arr, prestress=False).matrix.toarray()
    assert np.max(np.abs(H0 - H_fd)) > 1e-3 * np.max(np.abs(H))


def test_stiffness_matrix_of_springs_with_measured_forces(packings):
    arr = packings["harmonic"]
    k = np.random.default_rng(1).uniform(0.5, 2.0, arr.n_contacts)
    springs = bare(arr, radii=arr.radii, forces=arr.normal_forces, stiffness=k)
    sysm = elastic_system(springs)
    assert sysm.stiffness_source == "file" and sysm.prestress_forces == "file"
    net = Network(springs, k, np.asarray(arr.normal_forces))
    H_fd = net.hessian_fd(arr.centers, arr.lattice)
    assert np.max(np.abs(sysm.matrix.toarray() - H_fd)) < 1e-6 * np.max(np.abs(H_fd))


# ------------------------------------------------------------------ the tensor
def random_strains(d: int, n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        e = rng.standard_normal((d, d))
        out.append(0.5 * (e + e.T))
    return out


@pytest.mark.parametrize("law", ["harmonic", "hertz"])
def test_elastic_tensor_against_finite_differences_of_the_relaxed_energy(packings, law):
    arr = packings[law]
    res = elastic(arr)
    assert res.rigid and res.zero_modes == 0
    net = network(arr)
    V = arr.volume
    U0 = net.energy(arr.centers, arr.lattice)
    t = 2e-5

    def richardson(energy) -> tuple[float, float]:
        """First and second derivative along the strain, Richardson-extrapolated from
        steps t and 2t (the t^2 truncation cancels; round-off stays ~1e-7)."""
        d1, d2 = [], []
        for h in (t, 2 * t):
            up, um = energy(h), energy(-h)
            d1.append((up - um) / (2 * h))
            d2.append((up + um - 2 * U0) / h**2)
        return (4 * d1[0] - d1[1]) / 3, (4 * d2[0] - d2[1]) / 3

    F = np.eye(2)
    for e in random_strains(2, 3):
        first, second = richardson(lambda h, e=e: net.relaxed_energy(h * e))
        assert first == pytest.approx(V * np.sum(res.stress * e), rel=1e-6)
        quad = V * np.einsum("ij,ijkl,kl->", e, res.elastic_tensor, e)
        # the relaxed form may nearly vanish: tolerance on the size of the affine one
        size = V * np.linalg.norm(res.affine_elastic_tensor) * np.sum(e * e)
        assert second == pytest.approx(quad, rel=1e-5, abs=1e-6 * size)
        # the affine tensor is the unrelaxed energy's
        _, second_a = richardson(
            lambda h, e=e: net.energy(arr.centers @ (F + h * e).T, arr.lattice @ (F + h * e).T)
        )
        qa = V * np.einsum("ij,ijkl,kl->", e, res.affine_elastic_tensor, e)
        assert second_a == pytest.approx(qa, rel=1e-5, abs=1e-6 * size)
        assert quad < qa  # relaxation lowers the energy


def test_symmetries_and_moduli(packings):
    res = elastic(packings["hertz"])
    C = res.elastic_tensor
    np.testing.assert_allclose(C, np.swapaxes(C, 0, 1), atol=1e-14)
    np.testing.assert_allclose(C, np.swapaxes(C, 2, 3), atol=1e-14)
    np.testing.assert_allclose(C, np.transpose(C, (2, 3, 0, 1)), atol=1e-14)
    assert res.bulk_modulus == pytest.approx(np.einsum("iijj->", C) / 4)
    assert res.bulk_modulus > 0 and elastic(packings["hertz"], prestress=False).shear_modulus > 0
    assert res.pressure == pytest.approx(1e-2, rel=1e-3)
    assert res.stiffness_source == "law" and res.prestress_forces == "law"
    assert res.force_balance_residual < 1e-8


def test_triangular_spring_network_known_moduli():
    """Unit springs on a unit triangular lattice: lambda = mu = sqrt(3) k / 4."""
    tri = generate("disks_triangular")
    for arr in (tri, tri.supercell(np.diag([4, 3]))):
        res = elastic(arr)
        assert res.bulk_modulus == pytest.approx(SQ3 / 2, rel=1e-12)
        assert res.shear_modulus == pytest.approx(SQ3 / 4, rel=1e-12)
        lam = mu = SQ3 / 4
        d = np.eye(2)
        iso = lam * np.einsum("ij,kl->ijkl", d, d) + mu * (
            np.einsum("ik,jl->ijkl", d, d) + np.einsum("il,jk->ijkl", d, d)
        )
        np.testing.assert_allclose(res.elastic_tensor, iso, atol=1e-12)
        assert res.stiffness_source == "uniform" and res.prestress_forces == "none"
    # a disordered supercell relaxes: relaxed below affine
    arr = disordered_supercell(generate("disks_triangular"), [4, 4], 0.1, seed=2)
    res = elastic(arr)
    assert res.bulk_modulus <= res.affine_bulk_modulus + 1e-12
    assert res.shear_modulus < res.affine_shear_modulus


def test_rotation_rotates_the_tensor(packings):
    arr = packings["harmonic"]
    th = 0.7
    Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    C = elastic(arr).elastic_tensor
    Cr = elastic(arr.transformed(rotation=Q)).elastic_tensor
    expected = np.einsum("ia,jb,kc,ld,abcd->ijkl", Q, Q, Q, Q, C)
    np.testing.assert_allclose(Cr, expected, atol=1e-10 * np.max(np.abs(C)))


@pytest.mark.parametrize("scale", [3.0, 0.25])
def test_scaling_lengths_scales_the_moduli(packings, scale):
    """Forces kept, stiffness / s: C, B, G and p scale as s**(1 - d)."""
    arr = packings["hertz"]
    a, b = elastic(arr), elastic(arr.transformed(scale=scale))
    factor = scale ** (1 - arr.dimension)
    np.testing.assert_allclose(b.elastic_tensor, factor * a.elastic_tensor, rtol=1e-9, atol=1e-14)
    assert b.bulk_modulus == pytest.approx(factor * a.bulk_modulus, rel=1e-9)
    assert b.pressure == pytest.approx(factor * a.pressure, rel=1e-9)


def test_no_prestress_keeps_only_k_nn(packings):
    arr = packings["harmonic"]
    off = elastic(arr, prestress=False)
    assert not off.prestress
    # the same as the geometry with the same springs and no forces at all
    springs = bare(arr, stiffness=elastic_system(arr).stiffness)
    np.testing.assert_allclose(off.elastic_tensor, elastic(springs).elastic_tensor, atol=1e-13)
    on = elastic(arr)
    assert not np.allclose(on.elastic_tensor, off.elastic_tensor, rtol=1e-6)


# ----------------------------------------------------------------- zero modes
def test_floppy_square_lattice_reports_zero_modes_not_a_tensor():
    """Rows and columns of a 3 x 3 square lattice of springs slide: 3 + 3 - 2 zero modes."""
    arr = generate("square_disks").supercell(np.diag([3, 3]))
    res = elastic(arr)
    assert res.zero_modes == 4 and not res.rigid
    assert res.elastic_tensor is None and res.bulk_modulus is None
    dec = res.zero_mode_decision
    assert dec.clear and dec.largest_dropped < 1e-12 < 1e-3 < dec.smallest_kept
    with pytest.raises(AnalysisError, match="not rigid: 4 zero modes"):
        elastic_system(arr).solve(np.zeros((9, 2)))
    assert "not rigid" in repr(res)


def test_sparse_and_dense_zero_mode_paths_agree(packings, monkeypatch):
    arr = packings["hertz"]
    dense = elastic(arr)
    floppy = generate("square_disks").supercell(np.diag([4, 3]))
    dense_f = elastic(floppy)
    monkeypatch.setattr(el, "DENSE_MODES_LIMIT", 0)
    sparse = elastic(arr)
    assert sparse.zero_modes == 0 and "sparse" in sparse.zero_mode_decision.what
    np.testing.assert_allclose(sparse.elastic_tensor, dense.elastic_tensor, rtol=1e-10)
    assert sparse.zero_mode_decision.smallest_kept == pytest.approx(
        dense.zero_mode_decision.smallest_kept, rel=1e-6
    )
    assert dense.zero_mode_decision.rank == sparse.zero_mode_decision.rank == 62
    assert elastic(floppy).zero_modes == dense_f.zero_modes == 5


# --------------------------------------------------------------- input checks
def test_rough_contacts_and_disagreeing_stiffness_are_refused(packings):
    arr = packings["harmonic"]
    rough = bare(arr, radii=arr.radii)
    rough = PeriodicArray(
        rough.lattice,
        rough.names,
        rough.centers,
        rough.between,
        rough.offsets,
        rough.points,
        rough.normals,
        np.ones(arr.n_contacts, dtype=bool),
    )
    with pytest.raises(AnalysisError, match=r"contacts\[0\]\.friction"):
        elastic(rough)
    with pytest.raises(AnalysisError, match="branch vector"):
        elastic(generate("triangular"))
    d = array_to_dict(arr)
    d["contacts"][3]["stiffness"] = 2 * d["contacts"][3]["stiffness"]
    with pytest.raises(InputError, match=r"contacts\[3\]\.stiffness"):
        elastic(array_from_dict(d))


def test_json_and_repr(packings):
    res = elastic(packings["harmonic"])
    doc = json.loads(dumps(res))
    for key in (
        "elastic_tensor",
        "affine_elastic_tensor",
        "bulk_modulus",
        "shear_modulus",
        "pressure",
        "prestress",
        "stiffness_source",
        "zero_modes",
        "excess_contacts",
    ):
        assert key in doc
    assert np.array(doc["elastic_tensor"]).shape == (2, 2, 2, 2)
    assert doc["excess_contacts"] == res.contacts - (2 * (res.grains - 1) + 1)
    text = repr(res)
    assert text.startswith("ElasticResult(2D") and "G/B" in text and len(text) < 300


def test_basis_is_orthonormal():
    E = sym_basis(3)
    np.testing.assert_allclose(np.einsum("mij,nij->mn", E, E), np.eye(6), atol=1e-14)


# ------------------------------------------------------------ density of states
def test_density_of_states_dense_and_sparse(packings, monkeypatch):
    arr = packings["harmonic"]
    dos = el.density_of_states(arr)
    lam = np.linalg.eigvalsh(elastic_system(arr).matrix.toarray())[2:]
    np.testing.assert_allclose(dos.frequencies, np.sqrt(lam), rtol=1e-8, atol=1e-10)
    assert dos.complete and dos.method == "dense"
    assert np.sum(dos.density * np.diff(dos.edges)) == pytest.approx(1.0)
    assert dos.edges[0] < dos.omega_star < dos.edges[-1]
    monkeypatch.setattr(el, "DOS_DENSE_LIMIT", 0)
    monkeypatch.setattr(el, "DOS_SPARSE_MODES", 10)
    low = el.density_of_states(arr)
    assert not low.complete and low.omega_star is None and len(low.frequencies) == 10
    np.testing.assert_allclose(low.frequencies, dos.frequencies[:10], rtol=1e-7)


def test_omega_star_of_a_crystal_is_far_above_that_of_a_jammed_packing(packings):
    """Near jamming the excess modes reach down to omega* ~ Delta z; a crystal has a
    Debye spectrum that rises towards its band edge."""
    crystal = el.density_of_states(generate("disks_triangular").supercell(np.diag([8, 8])))
    jammed = el.density_of_states(packings["harmonic"])
    assert jammed.omega_star / jammed.edges[-1] < 0.6 * crystal.omega_star / crystal.edges[-1]
