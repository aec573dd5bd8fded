"""k = 0 analysis: counts, self-stresses, stress subspace, class, first order."""

from __future__ import annotations

import numpy as np
import pytest
from arrays import load_example
from randomarrays import random_fcc, random_honeycomb, random_triangular

from granstress.model.array import ArrayBuilder
from granstress.periodic.analysis import analyze


@pytest.mark.parametrize(
    "name, cls, selfs, zm",
    [
        ("triangular-frictionless", "GL", 2, 6.0),
        ("honeycomb-frictional", "DL", 3, 3.0),
        ("cubic-spheres", "FPA", 3, 6.0),
    ],
)
def test_spec_examples(name, cls, selfs, zm):
    an = analyze(load_example(name))
    assert an.class_ == cls
    assert an.self_stresses == selfs
    assert an.array.minimal_coordination == zm
    assert an.unknowns == an.equations
    assert all(r.clear for r in an.rank_decisions)


def test_honeycomb_example_rays_along_lattice_directions():
    arr = load_example("honeycomb-frictional")
    an = analyze(arr)
    lat_dirs = [arr.lattice[0], arr.lattice[1], arr.lattice[1] - arr.lattice[0]]
    for t in an.rays:
        best = max(abs(t @ v) / np.linalg.norm(v) for v in lat_dirs)
        assert best > 1 - 1e-9
    assert len(an.rays) == 3


def test_self_stresses_are_balanced_and_symmetric(rng):
    for maker in (random_triangular, random_honeycomb, random_fcc):
        an = analyze(maker(rng))
        E0 = an.operator.matrix(None, sparse=False)
        assert np.max(np.abs(E0 @ an.self_stress_basis)) < 1e-12
        assert an.self_stress_asymmetry < 1e-12
        assert an.force_balance_check < 1e-12


def test_constitutive_equations_orthogonal_to_allowed(rng):
    for maker in (random_triangular, random_fcc, random_honeycomb):
        an = analyze(maker(rng, 0.2) if maker is random_honeycomb else maker(rng))
        A = an.allowed_stresses
        N = an.constitutive_equations
        d = an.array.dimension
        assert len(A) + len(N) == d * (d + 1) // 2
        assert np.max(np.abs(np.einsum("aij,nij->an", A, N))) < 1e-10
        G = np.einsum("aij,bij->ab", A, A)
        assert np.allclose(G, np.eye(len(A)))
        for S in A:
            assert np.allclose(S, S.T)


def test_classes_of_random_arrays(rng):
    for _ in range(10):
        assert analyze(random_triangular(rng)).class_ == "GL"
        assert analyze(random_fcc(rng)).class_ == "GL"
        assert analyze(random_honeycomb(rng, 0.0)).class_ == "DL"
        assert analyze(random_honeycomb(rng, 0.1)).class_ == "GL"


def test_untilted_triangular_supports_every_stress(rng):
    """Normals along the branch vectors: every torque vanishes at k = 0, so sym(P) = 0
    and no linear law is left (all three stresses supported, class DL)."""
    an = analyze(random_triangular(rng, tilt=0.0))
    assert an.rank == 0
    assert an.class_ == "DL"
    assert an.isotropic_supported
    assert len(an.constitutive_equations) == 0


def test_gl_rays_are_null_directions_of_N(rng):
    n_hyp = 0
    for _ in range(20):
        an = analyze(random_triangular(rng))
        ch = an.characteristics
        N = an.constitutive_equations[0]
        eig = np.linalg.eigvalsh(N)
        # real rays exist exactly when N is indefinite
        assert ch.hyperbolic == (eig[0] * eig[1] < 0)
        for t in an.rays:
            assert abs(t @ N @ t) < 1e-9
        n_hyp += ch.hyperbolic
    assert n_hyp > 0


def test_dl_law_annihilates_ray_stresses(rng):
    """Each DL ray t (wavevector k perpendicular) satisfies sum_b k_b T_b:(t t) = 0."""
    an = analyze(random_honeycomb(rng, 0.0))
    T = an.differential_equations
    assert T.shape[0] == 1
    ch = an.characteristics
    assert len(ch.rays) == 3
    for t, k in zip(ch.rays, ch.wavevectors, strict=True):
        val = np.einsum("b,bij,i,j->", k, T[0], t, t)
        assert abs(val) < 1e-9


def test_counting_edge_cases():
    # frictionless disks on a triangular lattice: hyperstatic
    lat = np.array([[1.0, 0.0], [0.5, np.sqrt(3) / 2]])
    b = ArrayBuilder(lat)
    b.add_grain("A", [0, 0])
    for off in ([1, 0], [0, 1], [-1, -1]):
        R = np.array(off) @ lat
        b.add_contact("A", "A", off, R / 2, R)
    an = analyze(b.build())
    assert an.array.is_sphere.all()
    assert (an.unknowns, an.equations) == (3, 2)
    assert an.class_ == "hyperstatic"
    assert an.array.minimal_coordination == 4.0
    # aspherical grains on a square lattice: hypostatic
    b = ArrayBuilder(np.eye(2))
    b.add_grain("A", [0, 0])
    b.add_contact("A", "A", [1, 0], [0.5, 0.1], [1.0, 0.2])
    b.add_contact("A", "A", [0, 1], [0.1, 0.5], [0.1, 1.0])
    an = analyze(b.build())
    assert (an.unknowns, an.equations) == (2, 3)
    assert an.class_ == "hypostatic"
    assert an.zero_modes == an.equations - an.rank
    assert an.self_stresses == an.unknowns - an.rank


def test_sheared_cubic_spheres_fpa_iff_orthogonal(rng):
    for shear, cls in ((0.0, "FPA"), (0.3, "GL")):
        lat = np.eye(3)
        lat[1, 0] = shear
        b = ArrayBuilder(lat)
        b.add_grain("A", [0, 0, 0])
        for i in range(3):
            off = [0, 0, 0]
            off[i] = 1
            b.add_contact("A", "A", off, lat[i] / 2, lat[i])
        an = analyze(b.build())
        assert an.class_ == cls
        # supported stresses are the normal stresses along the axes
        for i in range(3):
            a = lat[i] / np.linalg.norm(lat[i])
            S = np.outer(a, a)
            P = an.allowed_stresses
            proj = np.einsum("aij,ij->a", P, S)
            assert np.isclose(np.linalg.norm(proj), 1.0)


def test_sparse_analysis_equals_dense(rng):
    """The shift-invert Lanczos path gives the same counts, law and rays as the SVD."""
    cases = [
        random_triangular(rng).supercell(np.diag([4, 3])),
        random_honeycomb(rng, 0.0).supercell(np.diag([3, 2])),
        random_honeycomb(rng, 0.1).supercell(np.diag([3, 3])),
        random_fcc(rng).supercell(np.diag([2, 2, 2])),
    ]
    for arr in cases:
        ad = analyze(arr, solver="dense")
        asp = analyze(arr, solver="sparse")
        assert asp.rank_decisions[0].what.endswith("(sparse)")
        assert (asp.class_, asp.self_stresses, asp.zero_modes, asp.stress_dimension) == (
            ad.class_,
            ad.self_stresses,
            ad.zero_modes,
            ad.stress_dimension,
        )
        assert asp.rank_decisions[0].clear
        Nd, Ns = ad.constitutive_equations, asp.constitutive_equations
        assert np.allclose(
            np.einsum("aij,akl->ijkl", Nd, Nd), np.einsum("aij,akl->ijkl", Ns, Ns), atol=1e-9
        )
        assert np.max(np.abs(asp.operator.matrix(None) @ asp.self_stress_basis)) < 1e-10
        for t in ad.rays:
            assert max(abs(t @ s) for s in asp.rays) > 1 - 1e-8


# ---------------------------------------------------------------------- cache and progress
def test_analyze_returns_the_cached_analysis():
    from granstress.periodic import analysis as A

    arr = load_example("honeycomb-frictional")
    first = analyze(arr)
    assert analyze(arr) is first
    assert analyze(arr, rtol=1e-6) is not first
    assert analyze(arr, rtol=1e-6) is analyze(arr, rtol=1e-6)
    assert not hasattr(arr, "_analyses") and "_analyses" not in vars(arr)
    # dropped by every caller: still reused while among the most recent
    del first
    again = analyze(arr)
    assert again is analyze(arr)
    assert A.cached_analyses() >= 1


def test_cache_entry_goes_with_the_array():
    import gc
    import weakref

    from granstress.periodic import analysis as A

    arr = load_example("triangular-frictionless")
    analyze(arr)
    gone = weakref.ref(arr)
    assert arr in A._CACHE
    del arr
    for _ in range(A.RECENT):  # push it out of the recent window
        analyze(load_example("cubic-spheres"))
    gc.collect()
    assert gone() is None
    assert all(key is not None for key in A._CACHE.keys())
    assert len(A._CACHE) <= A.RECENT


def test_clear_cache():
    from granstress.periodic import analysis as A

    arr = load_example("cubic-spheres")
    an = analyze(arr)
    A.clear_cache()
    assert A.cached_analyses() == 0
    assert analyze(arr) is not an
    assert analyze(arr).class_ == an.class_


def test_progress_reports_every_stage_in_order():
    from granstress.periodic.analysis import STAGES, PeriodicAnalysis

    seen = []
    arr = load_example("honeycomb-frictional")
    PeriodicAnalysis(arr, progress=lambda stage, f: seen.append((stage, f))).compute()
    assert seen == list(STAGES)
    fractions = [f for _, f in seen]
    assert fractions == sorted(fractions) and fractions[0] == 0.0 and fractions[-1] == 1.0
    # analyze reports only when it computes
    from granstress.periodic import analysis as A

    A.clear_cache()
    seen.clear()
    analyze(arr, progress=lambda stage, f: seen.append(stage))
    analyze(arr, progress=lambda stage, f: seen.append(stage))
    assert seen == [s for s, _ in STAGES]
