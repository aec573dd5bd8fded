"""Large cells on the sparse path: disordered supercells and periodic sphere networks.

The sparse analysis (one sparse LU of E(0), block inverse iteration) must agree with the
dense SVD where both run, classify the generic disordered triangular cell GL at every
size with a clear, reported gap, and count the self-stresses of a rigid periodic sphere
network in a fixed box as ``contacts - d (grains - 1)``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import Delaunay

from granstress.core.linalg import NULL_RESIDUAL_RTOL, SPARSE_GAP_MIN
from granstress.model.array import PeriodicArray
from granstress.model.generators import generate
from granstress.periodic.analysis import PeriodicAnalysis

#: Cells of hundreds to thousands of grains: the slow tier.
pytestmark = pytest.mark.slow


def disordered(name: str, diag: list[int], amplitude: float, seed: int) -> PeriodicArray:
    """Supercell ``diag`` of the regular array ``name`` with every grain and contact moved
    independently (:func:`granstress.model.generators.disordered_supercell`: the amplitude
    is per grain, in units of the primitive cell's length scale)."""
    from granstress.model.generators import disordered_supercell, generate

    return disordered_supercell(generate(name), diag, amplitude, seed)


def sphere_array(lattice, centers, between, offsets, what: str) -> PeriodicArray:
    """Frictionless spheres: contact points at the middle of the branch vector."""
    lattice = np.asarray(lattice, dtype=float)
    between = np.asarray(between, dtype=np.int64)
    offsets = np.asarray(offsets, dtype=np.int64)
    g, h = between[:, 0], between[:, 1]
    branch = centers[h] + offsets @ lattice - centers[g]
    return PeriodicArray(
        lattice,
        tuple(f"g{i}" for i in range(len(centers))),
        centers,
        between,
        offsets,
        centers[g] + 0.5 * branch,
        branch,
        np.zeros(len(between), dtype=bool),
        what,
    )


def delaunay_network(rng: np.random.Generator, n: int, d: int) -> PeriodicArray:
    """Random points in a periodic box joined by their periodic Delaunay edges."""
    L = n ** (1.0 / d)
    x = rng.uniform(0, L, size=(n, d))
    shifts = np.array(np.meshgrid(*[[-1, 0, 1]] * d, indexing="ij")).reshape(d, -1).T
    pts = (x[None, :, :] + L * shifts[:, None, :]).reshape(-1, d)
    img = np.repeat(np.arange(len(shifts)), n)
    idx = np.tile(np.arange(n), len(shifts))
    tri = Delaunay(pts)
    pairs = set()
    centre = int(np.flatnonzero(~np.any(shifts, axis=1))[0])
    for simplex in tri.simplices:
        for a in range(d + 1):
            for b in range(a + 1, d + 1):
                u, v = simplex[a], simplex[b]
                if img[u] != centre:
                    u, v = v, u
                if img[u] != centre:
                    continue
                i, j = int(idx[u]), int(idx[v])
                off = tuple(int(t) for t in shifts[img[v]])
                key = (i, j, off) if (i, j) < (j, i) or (i == j and off > (0,) * d) else None
                if key is None:
                    key = (j, i, tuple(-t for t in off))
                pairs.add(key)
    pairs = sorted(pairs)
    between = [(i, j) for i, j, _ in pairs]
    offsets = [off for _, _, off in pairs]
    return sphere_array(L * np.eye(d), x, between, offsets, "periodic Delaunay network")


def lattice_network(rng: np.random.Generator, n: int, d: int, removed: int) -> PeriodicArray:
    """Square (2D) or simple cubic (3D) network of n^d spheres at randomly moved sites,
    nearest-neighbour contacts, with ``removed`` random contacts taken out."""
    sites = np.array(np.meshgrid(*[np.arange(n)] * d, indexing="ij")).reshape(d, -1).T
    index = {tuple(s): k for k, s in enumerate(sites)}
    centers = sites + 0.2 * rng.uniform(-1, 1, size=sites.shape)
    between, offsets = [], []
    for k, s in enumerate(sites):
        for ax in range(d):
            t = s.copy()
            t[ax] += 1
            off = t // n
            between.append((k, index[tuple(t % n)]))
            offsets.append(off)
    keep = np.sort(rng.permutation(len(between))[removed:])
    return sphere_array(
        n * np.eye(d),
        centers.astype(float),
        np.array(between)[keep],
        np.array(offsets)[keep],
        f"{'square' if d == 2 else 'cubic'} sphere network",
    )


def law_projector(an: PeriodicAnalysis) -> np.ndarray:
    N = an.constitutive_equations
    return np.einsum("aij,akl->ijkl", N, N)


# --------------------------------------------------------------- sparse vs dense
@pytest.mark.parametrize(
    "name, diag, amplitude",
    [
        ("triangular", [8, 9], 0.1),
        ("honeycomb", [6, 7], 0.05),
        ("fcc", [3, 3, 4], 0.05),
        ("diamond", [2, 3, 3], 0.05),
        ("cubic", [4, 4, 5], 0.1),
    ],
)
def test_sparse_agrees_with_dense_svd(name, diag, amplitude):
    arr = disordered(name, diag, amplitude, seed=7)
    de = PeriodicAnalysis(arr, solver="dense").compute()
    sp = PeriodicAnalysis(arr, solver="sparse").compute()
    assert sp.sparse
    assert (sp.rank, sp.self_stresses, sp.zero_modes) == (de.rank, de.self_stresses, de.zero_modes)
    assert sp.stress_dimension == de.stress_dimension
    assert sp.class_ == de.class_
    assert np.max(np.abs(law_projector(sp) - law_projector(de))) < 1e-8
    # same self-stress and zero-mode spaces
    for a, b in (
        (sp.self_stress_basis, de.self_stress_basis),
        (sp.zero_mode_basis, de.zero_mode_basis),
    ):
        assert np.linalg.norm(a @ a.T - b @ b.T, 2) < 1e-8
    if de.extra_zero_modes.shape[1]:
        Ts = sp.differential_equations.reshape(len(sp.differential_equations), -1)
        Td = de.differential_equations.reshape(len(de.differential_equations), -1)
        assert np.linalg.norm(Ts.T @ Ts - Td.T @ Td, 2) < 1e-7
    if arr.dimension == 2 and sp.class_ in ("GL", "FPA", "DL", "mixed"):
        assert len(sp.rays) == len(de.rays)
        for t in sp.rays:
            assert max(abs(float(t @ u)) for u in de.rays) > 1 - 1e-8
    dec = sp.rank_decisions[0]
    assert dec.clear and dec.residual <= NULL_RESIDUAL_RTOL
    assert sp.warnings == []


# ------------------------------------------------------------- size independence
@pytest.mark.parametrize("amplitude", [0.02, 0.1])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_disordered_triangular_is_gl_with_a_clear_gap(amplitude, seed):
    """40 x 41 cells (1640 grains, 4920 unknowns = equations): exactly d = 2 generic
    self-stresses, so the class is GL, and the decision says which gap it relied on."""
    arr = disordered("triangular", [40, 41], amplitude, seed)
    an = PeriodicAnalysis(arr, solver="sparse").compute()
    assert an.unknowns == an.equations
    assert an.self_stresses == 2 and an.zero_modes == 2
    assert an.class_ == "GL"
    dec = an.rank_decisions[0]
    assert dec.smallest_kept is not None and dec.largest_dropped is not None
    assert dec.gap_ratio >= SPARSE_GAP_MIN
    assert dec.residual <= NULL_RESIDUAL_RTOL
    assert an.to_dict()["rank_decisions"][0]["smallest_kept"] == dec.smallest_kept
    # the self-stresses are true ones and carry the macroscopic force balance
    E0 = an.operator.matrix(None, sparse=True)
    assert np.max(np.abs(E0 @ an.self_stress_basis)) < 1e-12
    assert an.force_balance_check < 1e-10


def test_gl_at_growing_sizes_while_singular_values_shrink():
    """The smallest kept singular value shrinks with the cell (long-wavelength near
    modes), yet the class stays GL: the cut follows the gap, not a fixed tolerance."""
    kept = []
    for n in (10, 20, 40, 70):
        an = PeriodicAnalysis(disordered("triangular", [n, n + 1], 0.1, 3), solver="sparse")
        an.compute()
        assert an.class_ == "GL" and an.self_stresses == 2
        dec = an.rank_decisions[0]
        assert dec.clear
        kept.append(dec.smallest_kept)
    assert kept[-1] < kept[0]


def test_fcc_disordered_3d_is_gl():
    arr = disordered("fcc", [6, 6, 7], 0.05, 11)
    an = PeriodicAnalysis(arr, solver="sparse").compute()
    assert an.unknowns == an.equations
    assert an.self_stresses == 3 and an.class_ == "GL"
    assert an.rank_decisions[0].clear


# ------------------------------------------------------------------ sphere networks
@pytest.mark.parametrize("d, n", [(2, 60), (3, 40)])
def test_delaunay_sphere_network_counts(d, n):
    """A rigid periodic network in a fixed box: rank d (N - 1), only the d translations
    as zero modes, Nc - d (N - 1) self-stresses, every stress supported."""
    arr = delaunay_network(np.random.default_rng(d), n, d)
    assert arr.is_sphere.all()
    de = PeriodicAnalysis(arr, solver="dense").compute()
    sp = PeriodicAnalysis(arr, solver="sparse").compute()
    N, Nc = arr.n_grains, arr.n_contacts
    for an in (de, sp):
        assert an.rank == d * (N - 1)
        assert an.zero_modes == d and an.extra_zero_modes.shape[1] == 0
        assert an.self_stresses == Nc - d * (N - 1)
        assert an.stress_dimension == d * (d + 1) // 2
        assert an.class_ == "hyperstatic"
    assert (
        np.linalg.norm(
            sp.self_stress_basis @ sp.self_stress_basis.T
            - de.self_stress_basis @ de.self_stress_basis.T,
            2,
        )
        < 1e-8
    )
    assert sp.rank_decisions[0].clear


@pytest.mark.parametrize("d, n, removed", [(2, 12, 0), (2, 12, 1), (3, 5, 1), (3, 5, 2)])
def test_near_isostatic_sphere_network(d, n, removed):
    """n^d spheres with d n^d - removed contacts: rank stays d (N - 1), so there are
    d - removed self-stresses and as many supported stresses; with fewer contacts than
    equations the periodic array is hypostatic (Bloch mechanisms at k != 0) although it
    is rigid in its box."""
    arr = lattice_network(np.random.default_rng(5), n, d, removed)
    N, Nc = arr.n_grains, arr.n_contacts
    an = PeriodicAnalysis(arr, solver="sparse").compute()
    assert an.sparse
    assert an.rank == d * (N - 1)
    assert an.self_stresses == Nc - d * (N - 1) == d - removed
    assert an.zero_modes == d
    assert an.stress_dimension == d - removed
    assert an.class_ == ("hypostatic" if removed else ("GL" if an.stress_dimension == d else "?"))
    E0 = an.operator.matrix(None, sparse=True)
    assert np.max(np.abs(E0 @ an.self_stress_basis)) < 1e-12
    assert np.max(np.abs(E0.T @ an.zero_mode_basis)) < 1e-12
    assert an.rank_decisions[0].clear
    de = PeriodicAnalysis(arr, solver="dense").compute()
    assert (de.rank, de.stress_dimension, de.class_) == (an.rank, an.stress_dimension, an.class_)


def test_unclear_decision_gives_a_warning():
    """The regular honeycomb (DL) with its intracell contact moved by 1e-9: one
    singular value of E(0) is about 1e-10, genuine but closer to round-off than to the
    rest. The widest gap puts it among the null values, whose residual check then fails:
    the decision is not clear and the analysis says so in its warnings."""
    arr = generate("honeycomb", c=[1e-9, 0.0]).supercell(np.diag([6, 7]))
    an = PeriodicAnalysis(arr, solver="sparse").compute()
    dec = an.rank_decisions[0]
    assert not dec.clear and dec.residual > NULL_RESIDUAL_RTOL
    assert an.warnings and "not clear" in an.warnings[0] and "residual" in an.warnings[0]
    assert an.to_dict()["warnings"] == an.warnings
    ok = PeriodicAnalysis(disordered("triangular", [6, 7], 0.1, 0), solver="sparse").compute()
    assert "warnings" not in ok.to_dict()
