"""The paper's closed forms against the general engine on random geometries."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from granstress.model import generators as G
from granstress.periodic import closedforms as CF
from granstress.periodic.analysis import analyze
from granstress.periodic.equilibrium import EquilibriumOperator

TOL = 1e-8
SEEDS = range(20)


def _random_normals_array(base, rng):
    """Same lattice and points, normals drawn uniformly on the sphere/circle."""
    n = rng.normal(size=base.normals.shape)
    return G.one_grain_array(base.lattice, base.offsets, base.points, n)


def _annihilates(N, allowed):
    return float(np.max(np.abs(np.einsum("nij,sij->ns", N, allowed)))) if len(N) else 0.0


# ----------------------------------------------------------------- triangular
@pytest.mark.parametrize("seed", SEEDS)
def test_triangular_law_matches_engine(seed):
    rng = np.random.default_rng(seed)
    arrays_ = [
        G.triangular(seed=seed, normal_tilt=0.3),
        _random_normals_array(G.triangular(seed=seed), rng),
    ]
    for arr in arrays_:
        an = analyze(arr)
        assert an.class_ in ("GL", "FPA")
        N = CF.triangular_law(arr)
        assert CF.subspace_distance(N, an.constitutive_equations) < TOL
        assert _annihilates(N, an.allowed_stresses) < TOL
        # describing contacts from the other side or reordering them changes nothing
        other = arr.flipped([1]).permuted([0], [2, 0, 1])
        assert CF.subspace_distance(CF.triangular_law(other), an.constitutive_equations) < TOL


def _tri_from_m(lattice, m):
    offs = G.TRIANGULAR_OFFSETS
    R = offs @ lattice
    return G.one_grain_array(lattice, offs, 0.5 * R + 0.05, m)


@pytest.mark.parametrize("seed", SEEDS)
def test_fpa_iff_trace_p_zero(seed):
    rng = np.random.default_rng(1000 + seed)
    L = G.TRIANGULAR_LATTICE @ (np.eye(2) + 0.2 * rng.uniform(-1, 1, (2, 2))).T
    a = G.TRIANGULAR_OFFSETS @ L
    m1 = a[0] + 0.4 * rng.normal(size=2)
    m2 = a[1] + 0.4 * rng.normal(size=2)
    # impose m2 . a1 = m1 . a2 by moving m2 along a1
    m2_fpa = m2 + (m1 @ a[1] - m2 @ a[0]) / (a[0] @ a[0]) * a[0]
    fpa = _tri_from_m(L, np.array([m1, m2_fpa, -m1 - m2_fpa]))
    P = CF.triangular_order_parameter(fpa)
    assert abs(np.trace(P)) < 1e-12 * np.linalg.norm(P)
    assert analyze(fpa).class_ == "FPA"
    gl = _tri_from_m(L, np.array([m1, m2, -m1 - m2]))
    P = CF.triangular_order_parameter(gl)
    assert abs(np.trace(P)) > 1e-3 * np.linalg.norm(P)
    assert analyze(gl).class_ == "GL"
    # Tr P = m2.a1 - m1.a2 (paper eq. 8), with the m's as normalised by the code
    aa, _, m = CF.triangular_geometry(gl)
    assert np.trace(P) == pytest.approx(m[1] @ aa[0] - m[0] @ aa[1], abs=1e-14)


vec2 = arrays(np.float64, (2,), elements=st.floats(-3, 3, allow_nan=False))


@settings(max_examples=60, deadline=None)
@given(a1=vec2, a2=vec2, m1=vec2, m2=vec2)
def test_order_parameter_chirality(a1, a2, m1, m2):
    """P flips sign under odd relabellings and is invariant under cyclic ones."""
    a = np.array([a1, a2, -a1 - a2])
    m = np.array([m1, m2, -m1 - m2])
    P = CF.order_parameter(a, m)
    scale = 1.0 + float(np.max(np.abs(a))) * float(np.max(np.abs(m)))
    for perm, sign in [((1, 2, 0), 1), ((2, 0, 1), 1), ((1, 0, 2), -1), ((0, 2, 1), -1),
                       ((2, 1, 0), -1)]:  # fmt: skip
        Pp = CF.order_parameter(a[list(perm)], m[list(perm)])
        assert np.allclose(Pp, sign * P, atol=1e-12 * scale)


@settings(max_examples=60, deadline=None)
@given(a1=vec2, a2=vec2, m1=vec2, m2=vec2, phi3=st.floats(-2, 2))
def test_order_parameter_identity(a1, a2, m1, m2, phi3):
    """a1 x S x m2 = a2 x S x m1 for S = sum_i psi_i a_i m_i (any psi)."""
    a = np.array([a1, a2, -a1 - a2])
    m = np.array([m1, m2, -m1 - m2])
    psi = np.array([0.7, -1.3, phi3])
    S = np.einsum("i,ij,ik->jk", psi, a, m)
    P = CF.order_parameter(a, m)
    lhs = np.trace(P @ S)  # Tr(P.S), S not symmetric: the identity is exact anyway
    scale = 1.0 + (np.max(np.abs(a)) * np.max(np.abs(m))) ** 2
    assert abs(lhs) < 1e-10 * scale


def test_chirality_is_label_free_and_pseudoscalar():
    arr = G.triangular(seed=0, normal_tilt=0.3)
    chi = CF.chirality(arr)
    assert abs(chi) > 1e-3
    assert CF.chirality(arr.permuted([0], [1, 0, 2])) == pytest.approx(chi, rel=1e-12)
    mirror = arr.transformed(rotation=np.diag([-1.0, 1.0]))
    assert CF.chirality(mirror) == pytest.approx(-chi, rel=1e-12)
    assert abs(CF.chirality(G.triangular())) < 1e-12  # mirror-symmetric regular array
    # |chi| < 1 exactly when N is indefinite
    for seed in range(6):
        for twist in (0.0, 0.3, 0.8):
            a = G.triangular(seed=seed, twist=twist)
            hyper = analyze(a).characteristics.hyperbolic
            assert (abs(CF.chirality(a)) < 1.0) == hyper


# ------------------------------------------------------------------------ fcc
@pytest.mark.parametrize("seed", SEEDS)
def test_fcc_circuits_match_engine(seed):
    rng = np.random.default_rng(2000 + seed)
    for arr in (G.fcc(seed=seed, normal_tilt=0.4), _random_normals_array(G.fcc(seed=seed), rng)):
        an = analyze(arr)
        assert an.class_ == "GL"
        eqs = CF.fcc_circuit_equations(arr)
        assert eqs.shape == (6, 3, 3)
        assert CF._rank(eqs) == 3
        assert CF.subspace_distance(eqs, an.constitutive_equations) < TOL
        assert _annihilates(eqs, an.allowed_stresses) < TOL


def test_fcc_circuit_identity_holds_for_any_phi():
    """Both sides pick out phi_6 alone, also for a non-symmetric S."""
    arr = G.fcc(seed=3, normal_tilt=0.5)
    a, n = arr.translations, arr.normals
    tet = CF.tetrahedron(arr.offsets)
    phi = np.random.default_rng(0).normal(size=6)
    S = np.einsum("i,ij,ik->jk", phi, a, n)
    for x, y, z, w, _e5, e6 in CF._circuits(tet):
        ua, va = np.cross(a[x], a[y]), np.cross(n[z], n[w])
        ub, vb = np.cross(a[z], a[w]), np.cross(n[x], n[y])
        lhs = ua @ S @ va / ((ua @ a[e6]) * (n[e6] @ va))
        rhs = ub @ S @ vb / ((ub @ a[e6]) * (n[e6] @ vb))
        assert lhs == pytest.approx(phi[e6], rel=1e-10)
        assert rhs == pytest.approx(phi[e6], rel=1e-10)


def test_fcc_tetrahedron_structure():
    tet = CF.tetrahedron(G.FCC_OFFSETS)
    assert len(tet["faces"]) == 4 and len(tet["stars"]) == 4
    assert {frozenset((i, j)) for i, j in tet["opposite"].items()} == {
        frozenset((0, 4)),
        frozenset((1, 5)),
        frozenset((2, 3)),
    }
    a = G.fcc(seed=1).translations
    vols = [abs(np.linalg.det(a[list(s)])) for s in tet["stars"]]
    assert np.allclose(vols, vols[0])  # |a.a'xa''| = 6 V at every vertex


def test_fcc_paper_scaling():
    """The literal scaling m.m'xm''=1 exists iff a sign condition holds; then eq. 10 works."""
    rng = np.random.default_rng(11)
    exists = missing = 0
    for seed in range(40):
        arr = _random_normals_array(G.fcc(seed=seed), rng)
        an = analyze(arr)
        lam = CF.fcc_paper_scaling(arr)
        tet = CF.tetrahedron(arr.offsets)
        Ta = [np.linalg.det(arr.translations[list(s)]) for s in tet["stars"]]
        Tn = [np.linalg.det(arr.normals[list(s)]) for s in tet["stars"]]
        parity = np.prod(np.sign(Ta) * np.sign(Tn))
        assert (lam is not None) == (parity > 0)
        # the self-normalised equations hold either way
        assert CF.subspace_distance(CF.fcc_circuit_equations(arr), an.constitutive_equations) < TOL
        if lam is None:
            missing += 1
            assert CF.fcc_paper_equations(arr) is None
            continue
        exists += 1
        m = lam[:, None] * arr.normals
        for s, ta in zip(tet["stars"], Ta, strict=True):
            assert np.linalg.det(m[list(s)]) == pytest.approx(np.sign(ta), rel=1e-10)
        lit = CF.fcc_paper_equations(arr)
        assert CF.subspace_distance(lit, an.constitutive_equations) < TOL
    assert exists > 5 and missing > 5  # both happen for random normals
    for seed in range(10):  # near-bond normals: always realisable
        assert CF.fcc_paper_scaling(G.fcc(seed=seed)) is not None


# ---------------------------------------------------------------------- cubic
@pytest.mark.parametrize("seed", SEEDS)
def test_cubic_supported_stresses_match_engine(seed):
    rng = np.random.default_rng(3000 + seed)
    for arr in (G.cubic(distortion=0.3, seed=seed), G.square_disks(distortion=0.3, seed=seed)):
        an = analyze(arr)
        sup = CF.cubic_supported_stresses(arr)
        d = arr.dimension
        # compare allowed spaces and constitutive spaces
        assert CF.subspace_distance(sup, an.allowed_stresses) < TOL
        assert CF.subspace_distance(CF.cubic_law(arr), an.constitutive_equations) < TOL
        G_ = arr.translations @ arr.translations.T
        ortho = np.allclose(G_, np.diag(np.diag(G_)))
        assert (an.class_ == "FPA") == ortho
        assert len(CF.cubic_law(arr)) == d * (d - 1) // 2
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    arr = G.cubic(lattice=np.diag(rng.uniform(0.5, 2, 3)) @ q.T)
    assert analyze(arr).class_ == "FPA"
    assert CF.subspace_distance(CF.cubic_law(arr), analyze(arr).constitutive_equations) < TOL


# ------------------------------------------------------------------ honeycomb
@pytest.mark.parametrize("seed", SEEDS)
def test_honeycomb_law_matches_engine(seed):
    rng = np.random.default_rng(4000 + seed)
    c = rng.uniform(-0.2, 0.2, 2)
    arr = G.honeycomb(c=c, seed=seed, distortion=0.2)
    an = analyze(arr)
    assert an.class_ == "GL"
    N = CF.honeycomb_law(arr)
    assert CF.subspace_distance(N, an.constitutive_equations) < TOL
    assert CF.subspace_distance(CF.torque_law(arr), an.constitutive_equations) < TOL
    # reversing the description of contacts changes nothing
    flipped = arr.flipped([1])
    assert CF.subspace_distance(CF.honeycomb_law(flipped), an.constitutive_equations) < TOL
    # the labelling matters: a1 + a2 instead of a1 - a2 is a different law
    g = CF._two_grain_geometry(arr)
    wrong = CF._sym(np.outer(CF.rotate90(g["c"]), CF.rotate90(g["a"][0] + g["a"][1])))
    assert CF.subspace_distance(wrong[None], an.constitutive_equations) > 1e-3


@pytest.mark.parametrize("seed", range(8))
def test_honeycomb_symmetric_case_and_jitter(seed):
    arr = G.honeycomb(seed=seed)
    assert np.allclose(CF.honeycomb_law(arr), 0.0)
    assert analyze(arr).class_ == "DL"
    rng = np.random.default_rng(seed)
    jit = G.honeycomb(c=rng.uniform(-0.1, 0.1, 2), seed=seed, contact_jitter=0.1)
    an = analyze(jit)
    # the paper's law assumes the intercell contacts are paired; the exact torque law holds
    assert CF.subspace_distance(CF.honeycomb_law(jit), an.constitutive_equations) > 1e-3
    assert CF.subspace_distance(CF.torque_law(jit), an.constitutive_equations) < TOL


def test_honeycomb_torque_difference_eq12():
    """Paper eq. 12: the torque on A is c x S x (a1 - a2) / (a1 x a2), on B minus that.

    So eq. 12's Delta G is G_A = -G_B (half the difference G_A - G_B), with the
    paper's S = a1 f1 + a2 f2 and f_i the force A exerts on B.
    """
    rng = np.random.default_rng(5)
    for seed in range(6):
        arr = G.honeycomb(c=rng.uniform(-0.2, 0.2, 2), seed=seed)
        g = CF._two_grain_geometry(arr)
        a1, a2 = g["a"]
        r = np.linalg.inv(g["a"]).T
        S = rng.normal(size=(2, 2))
        S = S + S.T  # paper's S = a1 f1 + a2 f2 (f_i from A to B)
        f = [S.T @ r[0], S.T @ r[1]]
        assert np.allclose(np.outer(a1, f[0]) + np.outer(a2, f[1]), S)
        x = np.concatenate([-(f[0] + f[1]), f[0], f[1]])  # contacts 0 (intra), 1, 2
        E0 = EquilibriumOperator(arr).matrix()
        res = E0 @ x
        assert np.max(np.abs(res[:4])) < 1e-12  # force balance
        tA, tB = res[4:] * arr.length_scale  # torque applied by the contacts
        paper = (CF.rotate90(g["c"]) @ S @ CF.rotate90(a1 - a2)) / CF._cross2(a1, a2)
        assert tA + tB == pytest.approx(0.0, abs=1e-12)
        assert tA == pytest.approx(paper, rel=1e-9, abs=1e-13)


# -------------------------------------------------------------------- diamond
@pytest.mark.parametrize("seed", SEEDS)
def test_diamond_law_matches_engine_rank_two(seed):
    rng = np.random.default_rng(5000 + seed)
    c = rng.uniform(-0.2, 0.2, 3)
    arr = G.diamond(c=c, seed=seed, distortion=0.2)
    an = analyze(arr)
    assert an.class_ == "mixed" and an.stress_dimension == 4
    eqs = CF.diamond_law(arr)
    assert CF._rank(eqs) == 2  # not 3: c . (c x sigma s) = 0 identically
    assert np.allclose(np.einsum("k,kij->ij", c, eqs), 0.0, atol=1e-14)
    assert CF.subspace_distance(eqs, an.constitutive_equations) < TOL
    assert CF.subspace_distance(CF.torque_law(arr), an.constitutive_equations) < TOL
    assert len(an.differential_equations) == 1


@pytest.mark.parametrize("seed", range(8))
def test_diamond_symmetric_and_jittered(seed):
    arr = G.diamond(seed=seed)
    assert np.allclose(CF.diamond_law(arr), 0.0)
    assert analyze(arr).class_ == "DL"
    rng = np.random.default_rng(seed)
    jit = G.diamond(c=rng.uniform(-0.1, 0.1, 3), seed=seed, contact_jitter=0.1)
    an = analyze(jit)
    assert an.class_ == "GL" and an.stress_dimension == 3
    assert CF._rank(CF.torque_law(jit)) == 3
    assert CF.subspace_distance(CF.torque_law(jit), an.constitutive_equations) < TOL
    # with the intercell contacts off the midpoints eq. 14 is no longer the law
    assert CF.subspace_distance(CF.diamond_law(jit), an.constitutive_equations) == 1.0


# --------------------------------------------------------------------- report
@pytest.mark.parametrize(
    ("name", "params", "kind", "agrees", "rank", "expected"),
    [
        ("triangular", {"seed": 1}, "triangular", True, 1, 1),
        ("fcc", {"seed": 1}, "fcc", True, 3, 3),
        ("cubic", {"shear": 0.2}, "cubic", True, 3, 3),
        ("square_disks", {}, "cubic", True, 1, 1),
        ("honeycomb", {"c": (0.1, 0.0)}, "honeycomb", True, 1, 1),
        ("honeycomb", {}, "honeycomb", True, 0, 0),
        ("diamond", {"c": (0.1, 0.0, 0.05)}, "diamond", True, 2, 3),
        ("diamond", {"c": (0.1, 0.0, 0.05), "seed": 2, "contact_jitter": 0.1}, "diamond",
         False, 2, 3),
        ("disks_triangular", {}, None, None, 0, None),
    ],
)  # fmt: skip
def test_closed_form_report(name, params, kind, agrees, rank, expected):
    rep = CF.closed_form_report(G.generate(name, **params))
    assert rep["kind"] == kind
    assert rep["agrees"] is agrees
    assert rep["rank"] == rank
    assert rep["expected_rank"] == expected
    assert isinstance(rep["note"], str) and rep["note"]
    if kind == "diamond" and agrees:
        assert rep["engine_class"] == "mixed"
        assert rep["engine_differential_equations"] == 1
    if kind == "diamond" and agrees is False:
        assert rep["general_distance"] < TOL and rep["general_rank"] == 3


def test_subspace_distance_basics():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(2, 3, 3))
    A = A + np.swapaxes(A, 1, 2)
    B = np.array([A[0] + 2 * A[1], A[0] - A[1]])
    assert CF.subspace_distance(A, B) < 1e-12
    assert CF.subspace_distance(A, A[:1]) == 1.0
    C = A.copy()
    C[1] += 1e-3 * np.eye(3)
    assert 1e-5 < CF.subspace_distance(A, C) < 1e-2
    assert CF.subspace_distance(np.zeros((0, 3, 3)), np.zeros((1, 3, 3))) == 0.0


@pytest.mark.parametrize("seed", range(10))
def test_honeycomb_rays_along_c_and_a1_minus_a2(seed):
    """N ~ sym((R c)(R(a1 - a2))): N:(t t) = 0 for t along c or along a1 - a2."""
    rng = np.random.default_rng(6000 + seed)
    arr = G.honeycomb(c=rng.uniform(-0.2, 0.2, 2), seed=seed)
    an = analyze(arr)
    assert an.characteristics.hyperbolic
    g = CF._two_grain_geometry(arr)
    want = [g["c"], g["a"][0] - g["a"][1]]
    for t in an.rays:
        assert min(abs(abs(t @ w) / np.linalg.norm(w) - 1.0) for w in want) < 1e-7
