"""Generators: counts, classes checked with the engine, physics of the defaults, CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granstress.cli import main
from granstress.core.errors import InputError
from granstress.model import generators as G
from granstress.model.io import array_to_dict, loads_array
from granstress.periodic.analysis import analyze
from granstress.periodic.compression import supports_compression
from granstress.periodic.equilibrium import EquilibriumOperator

SPEC_EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# name, params, unknowns, equations, z, z_m, class, self-stresses, stress dimension
COUNTS = [
    ("triangular", {"seed": 0}, 3, 3, 6, 6, "GL", 2, 2),
    ("triangular", {}, 3, 3, 6, 6, "FPA", 2, 2),
    ("fcc", {"seed": 0}, 6, 6, 12, 12, "GL", 3, 3),
    ("fcc", {}, 6, 6, 12, 12, "GL", 3, 3),
    ("cubic", {}, 3, 3, 6, 6, "FPA", 3, 3),
    ("cubic", {"shear": 0.3}, 3, 3, 6, 6, "GL", 3, 3),
    ("honeycomb", {}, 6, 6, 3, 3, "DL", 3, 3),
    ("honeycomb", {"c": (0.1, -0.05), "seed": 1}, 6, 6, 3, 3, "GL", 2, 2),
    ("diamond", {}, 12, 12, 4, 4, "DL", 6, 6),
    ("diamond", {"c": (0.1, -0.05, 0.02), "seed": 1}, 12, 12, 4, 4, "mixed", 4, 4),
    ("diamond", {"c": (0.1, -0.05, 0.02), "seed": 1, "contact_jitter": 0.1}, 12, 12, 4, 4,
     "GL", 3, 3),
    ("disks_triangular", {"seed": 2}, 3, 2, 6, 4, "hyperstatic", 3, 3),
    ("square_aspherical", {"seed": 2}, 2, 3, 4, 6, "hypostatic", 1, 1),
    ("square_disks", {}, 2, 2, 4, 4, "FPA", 2, 2),
    ("square_disks", {"shear": 0.4}, 2, 2, 4, 4, "GL", 2, 2),
]  # fmt: skip


@pytest.mark.parametrize(("name", "params", "u", "e", "z", "zm", "cls", "ss", "sd"), COUNTS)
def test_counts_and_class(name, params, u, e, z, zm, cls, ss, sd):
    arr = G.generate(name, **params)
    an = analyze(arr)
    assert (an.unknowns, an.equations) == (u, e)
    assert arr.coordination == pytest.approx(z)
    assert arr.minimal_coordination == pytest.approx(zm)
    assert an.class_ == cls
    assert an.self_stresses == ss
    assert an.stress_dimension == sd
    for dec in an.rank_decisions:
        assert dec.clear, dec


def test_minimal_coordination_formula():
    """z_m = (d^2 + d)/d' for aspherical grains, 2d for frictionless spheres."""
    for name, d, dprime, sphere in [
        ("triangular", 2, 1, False),
        ("fcc", 3, 1, False),
        ("honeycomb", 2, 2, False),
        ("diamond", 3, 3, False),
        ("cubic", 3, 1, True),
        ("square_disks", 2, 1, True),
    ]:
        arr = G.generate(name, seed=4)
        assert bool(arr.is_sphere.all()) is sphere
        expected = 2 * d if sphere else (d * d + d) / dprime
        assert arr.minimal_coordination == pytest.approx(expected)
        assert arr.coordination == pytest.approx(expected)  # all of them are minimal


# ------------------------------------------------------------------ triangular
@pytest.mark.parametrize("seed", range(20))
def test_triangular_defaults_hyperbolic_and_compressive(seed):
    an = analyze(G.triangular(seed=seed))
    assert an.class_ == "GL"
    assert an.characteristics.hyperbolic
    assert len(an.rays) == 2
    assert supports_compression(an)
    N = an.constitutive_equations[0]
    w = np.linalg.eigvalsh(N)
    assert w[0] < 0 < w[1]  # indefinite exactly when the rays are real


def test_triangular_untilted_is_not_fpa():
    """Normals along the bonds: the k = 0 torque equation vanishes identically."""
    jittered = analyze(G.triangular(normal_tilt=0.0, seed=3))
    assert jittered.class_ == "DL" and jittered.stress_dimension == 3
    midpoints = analyze(G.triangular(normal_tilt=0.0, point_jitter=0.0, seed=3))
    assert midpoints.class_ == "hyperstatic"
    assert bool(midpoints.array.is_sphere[0])


def test_triangular_regular_is_mirror_symmetric_fpa():
    arr = G.triangular()
    an = analyze(arr)
    assert an.class_ == "FPA"
    assert an.isotropic_residual < 1e-12
    # a twist (common rotation of the normals) breaks the mirror symmetry: GL
    tw = analyze(G.triangular(twist=0.03))
    assert tw.class_ == "GL" and tw.characteristics.hyperbolic


def test_twist_makes_elliptic_and_no_compression():
    for seed in range(5):
        an = analyze(G.triangular(twist=0.6, seed=seed))
        assert an.class_ == "GL"
        assert not an.characteristics.hyperbolic
        assert not supports_compression(an)
        w = np.linalg.eigvalsh(an.constitutive_equations[0])
        assert w[0] * w[1] > 0  # definite


@pytest.mark.slow
def test_compression_implies_hyperbolic_sweep():
    """A compressive supported stress forces an indefinite N (2D)."""
    seen = {True: 0, False: 0}
    for seed in range(12):
        for twist in (0.0, 0.05, 0.1, 0.2, 0.4):
            an = analyze(G.triangular(twist=twist, seed=seed, normal_tilt=0.2))
            comp = supports_compression(an)
            seen[comp] += 1
            if comp:
                assert an.characteristics.hyperbolic
    assert seen[True] > 5 and seen[False] > 5


def test_spec_example_triangular_is_elliptic_and_not_compressive():
    path = SPEC_EXAMPLES / "triangular-frictionless.json"
    an = analyze(loads_array(path.read_text()))
    assert an.class_ == "GL"
    assert not an.characteristics.hyperbolic
    assert not supports_compression(an)


def test_balance_normals_prestress_is_self_stress():
    rng = np.random.default_rng(7)
    for d in (2, 3):
        base = G.triangular(seed=1) if d == 2 else G.fcc(seed=1)
        n = base.normals + 0.3 * rng.normal(size=base.normals.shape)
        n /= np.linalg.norm(n, axis=1)[:, None]
        phi = rng.uniform(0.5, 1.5, size=base.n_contacts)
        nb = G.balance_normals(base.translations, n, phi)
        arr = G.one_grain_array(base.lattice, base.offsets, base.points, nb)
        E0 = EquilibriumOperator(arr).matrix()
        assert np.max(np.abs(E0 @ phi)) < 1e-12
        # a single common rotation: all pairwise angles are kept
        assert np.allclose(nb @ nb.T, n @ n.T, atol=1e-12)


# ------------------------------------------------------------------------ fcc
@pytest.mark.parametrize("seed", range(8))
def test_fcc_defaults_gl_and_compressive(seed):
    an = analyze(G.fcc(seed=seed))
    assert an.class_ == "GL"
    assert supports_compression(an)


def test_fcc_lattice_vectors_are_tetrahedron_edges():
    arr = G.fcc(seed=2)
    b1, b2, b3 = arr.lattice
    want = np.array([b1, b2, b3, b2 - b1, b3 - b2, b1 - b3])
    assert np.allclose(arr.translations, want)
    assert np.allclose(np.linalg.norm(G.fcc().translations, axis=1), 1.0)


# ---------------------------------------------------------------------- cubic
def test_cubic_fpa_iff_orthogonal():
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    rot = analyze(G.cubic(lattice=np.diag([1.0, 1.3, 0.7]) @ q.T))
    assert rot.class_ == "FPA"
    for seed in range(4):
        assert analyze(G.cubic(distortion=0.2, seed=seed)).class_ == "GL"
    assert analyze(G.cubic(shear=1e-3)).class_ == "GL"


def test_square_disks_rays_along_axes():
    an = analyze(G.square_disks())
    rays = np.abs(an.rays)
    assert np.allclose(np.sort(rays, axis=0), [[0.0, 0.0], [1.0, 1.0]], atol=1e-9)
    sheared = G.square_disks(shear=0.5)
    an = analyze(sheared)
    dirs = sheared.lattice / np.linalg.norm(sheared.lattice, axis=1)[:, None]
    # the two rays are the two lattice directions (a load travels down a column)
    for t in an.rays:
        assert min(abs(abs(t @ v) - 1.0) for v in dirs) < 1e-9


# --------------------------------------------------------------- two grains
@pytest.mark.parametrize("seed", range(6))
def test_intracell_displacement_round_trip(seed):
    rng = np.random.default_rng(seed)
    for gen, d in ((G.honeycomb, 2), (G.diamond, 3)):
        c = rng.uniform(-0.15, 0.15, size=d)
        arr = gen(c=c, seed=seed, contact_jitter=0.05 * (seed % 2))
        assert np.allclose(G.intracell_displacement(arr), c, atol=1e-13)
        # independent of how contacts are described and ordered
        flipped = arr.flipped([0, 2])
        assert np.allclose(G.intracell_displacement(flipped), c, atol=1e-13)
        perm = arr.permuted([1, 0], list(range(arr.n_contacts))[::-1])
        assert np.allclose(G.intracell_displacement(perm), c, atol=1e-13)


def test_spec_honeycomb_has_zero_displacement():
    path = SPEC_EXAMPLES / "honeycomb-frictional.json"
    arr = loads_array(path.read_text())
    assert np.allclose(G.intracell_displacement(arr), 0.0, atol=1e-9)
    assert analyze(arr).class_ == "DL"


# one seed in the fast tier, all five in the full suite
@pytest.mark.parametrize(
    "seed", [0, *(pytest.param(s, marks=pytest.mark.slow) for s in range(1, 5))]
)
def test_honeycomb_and_diamond_classes(seed):
    rng = np.random.default_rng(100 + seed)
    plain = analyze(G.honeycomb(seed=seed))
    assert plain.class_ == "DL"
    assert analyze(G.honeycomb(c=rng.uniform(-0.1, 0.1, 2), seed=seed)).class_ == "GL"
    assert analyze(G.diamond(seed=seed)).class_ == "DL"
    mixed = analyze(G.diamond(c=rng.uniform(-0.1, 0.1, 3), seed=seed))
    assert mixed.class_ == "mixed"
    assert mixed.stress_dimension == 4
    assert len(mixed.constitutive_equations) == 2
    assert len(mixed.differential_equations) == 1  # 2 + 1 = (d^2 - d)/2
    for an in (plain, mixed):
        assert supports_compression(an)


def test_honeycomb_regular_rays_along_lattice_directions():
    """As the contract says: rays along a1, a2, a1 - a2 (perpendicular to the bonds)."""
    arr = G.honeycomb()
    an = analyze(arr)
    a1, a2 = arr.lattice
    dirs = [v / np.linalg.norm(v) for v in (a1, a2, a1 - a2)]
    assert len(an.rays) == 3
    for t in an.rays:
        assert min(abs(abs(t @ v) - 1.0) for v in dirs) < 1e-6
    bonds = arr.branch_vectors
    assert np.allclose(np.abs(an.rays @ bonds.T).min(axis=1), 0.0, atol=1e-6)


# ------------------------------------------------------------ api behaviour
def test_seed_reproducible_and_regular_without_seed():
    a, b = G.fcc(seed=5), G.fcc(seed=5)
    assert array_to_dict(a) == array_to_dict(b)
    assert array_to_dict(G.fcc(seed=6)) != array_to_dict(a)
    assert np.allclose(G.triangular().lattice, G.TRIANGULAR_LATTICE)
    zero = G.triangular(distortion=0.0, point_jitter=0.0, normal_tilt=0.0, seed=9)
    assert np.allclose(zero.lattice, G.TRIANGULAR_LATTICE)
    assert np.allclose(zero.points, 0.5 * zero.translations)
    assert np.allclose(G.cubic(seed=3).lattice, np.eye(3))  # distortion defaults to 0


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), tilt=st.floats(0.02, 0.3))
def test_triangular_random_seeds_carry_compression(seed, tilt):
    an = analyze(G.triangular(seed=seed, normal_tilt=tilt))
    assert an.class_ in ("GL", "FPA")
    assert an.characteristics.hyperbolic
    assert supports_compression(an)


def test_generate_errors():
    with pytest.raises(InputError, match="unknown array"):
        G.generate("hexagonal")
    with pytest.raises(InputError) as exc:
        G.generate("triangular", c=(0.1, 0.2))
    assert exc.value.field == "c"
    with pytest.raises(InputError) as exc:
        G.generate("honeycomb", c=(0.1, 0.2, 0.3))
    assert exc.value.field == "c"
    for bad in (-0.1, 0.95, float("nan"), "x"):
        with pytest.raises(InputError) as exc:
            G.triangular(distortion=bad)
        assert exc.value.field == "distortion"
    with pytest.raises(InputError) as exc:
        G.fcc(seed=-3)
    assert exc.value.field == "seed"
    with pytest.raises(InputError):
        G.cubic(lattice=[[1, 0, 0], [0, 1, 0], [1, 1, 0]])
    assert set(G.GENERATORS) == set(G.PARAMETERS) == set(G.DIMENSIONS)


# ------------------------------------------------------------------------ CLI
def test_cli_lattice_matches_generator(capsys):
    rc = main(["lattice", "honeycomb", "--seed", "3", "--c", "0.1,-0.05", "--param",
               "distortion=0.1"])  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0
    want = array_to_dict(G.honeycomb(c=(0.1, -0.05), distortion=0.1, seed=3))
    assert json.loads(out) == json.loads(json.dumps(want))
    arr = loads_array(out)
    assert analyze(arr).class_ == "GL"


def test_cli_lattice_list(capsys):
    assert main(["lattice", "--list"]) == 0
    out = capsys.readouterr().out
    for name in G.GENERATORS:
        assert name in out
    assert "--normal-tilt" in out and "--contact-jitter" in out


@pytest.mark.parametrize(
    ("argv", "where"),
    [
        (["lattice", "triangular", "--normal-tilt", "abc"], "--normal-tilt"),
        (["lattice", "triangular", "--distortion", "inf"], "--distortion"),
        (["lattice", "triangular", "--c", "0.1,0.1"], "--c"),
        (["lattice", "honeycomb", "--c", "0.1"], "--c"),
        (["lattice", "honeycomb", "--param", "c=0.1,zz"], "--param c"),
        (["lattice", "fcc", "--param", "bogus=1"], "--param bogus"),
        (["lattice", "fcc", "--param", "seed"], "--param"),
        (["lattice", "fcc", "--seed", "1.5"], "--seed"),
        (["lattice", "cubic", "--lattice", "1,0;0,1"], "--lattice"),
        (["lattice", "square_aspherical", "--normal-tilt", "0"], "--normal-tilt"),
        (["lattice", "nope"], "NAME"),
        (["lattice"], "NAME"),
    ],
)
def test_cli_lattice_errors(capsys, argv, where):
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert f"error: {where}:" in cap.err


@pytest.mark.parametrize("name", sorted(G.GENERATORS))
def test_description_says_what_was_built(name):
    regular = G.generate(name).description
    assert "regular (no random perturbation)" in regular
    for random_only in ("distortion", "jitter", "seed"):
        assert random_only not in regular
    seeded = G.generate(name, seed=4).description
    assert seeded.endswith("seed=4.")
    assert "regular" not in seeded


# ------------------------------------------------------------------- disorder
def _displacements(base, S, amplitude, seed):
    exact = base.supercell(np.diag(S))
    moved = G.disordered_supercell(base, S, amplitude, seed)
    return exact, moved, (moved.centers - exact.centers) / base.length_scale


@pytest.mark.parametrize("name", ["triangular", "honeycomb", "fcc", "cubic"])
def test_disorder_amplitude_is_per_grain_in_primitive_lengths(name):
    base = G.generate(name, seed=3)
    d = base.dimension
    small = (2,) * d
    big = (16, 17) if d == 2 else (6, 6, 7)
    amplitude = 0.04
    stats = []
    for S in (small, big):
        exact, moved, u = _displacements(base, S, amplitude, 11)
        assert moved.n_grains == exact.n_grains == int(np.prod(S)) * base.n_grains
        # every coordinate of every grain moved, by at most the amplitude (uniform law)
        assert np.all(np.abs(u) > 0) and np.max(np.abs(u)) <= amplitude
        stats.append(u.ravel())
    # the large cell: the displacement law is uniform on [-A, A] (std A/sqrt 3, max -> A)
    u = stats[1]
    assert abs(np.std(u) - amplitude / np.sqrt(3)) < 0.05 * amplitude
    assert np.max(np.abs(u)) > 0.97 * amplitude
    # and it does not grow with the supercell (the bug: scaled by the big cell's length)
    assert abs(np.std(stats[0]) - np.std(stats[1])) < 0.35 * amplitude


def test_disorder_is_deterministic_by_seed():
    base = G.generate("triangular", seed=1)
    a = G.disordered_supercell(base, (4, 5), 0.1, 7)
    b = G.disordered_supercell(base, (4, 5), 0.1, 7)
    c = G.disordered_supercell(base, (4, 5), 0.1, 8)
    assert array_to_dict(a) == array_to_dict(b)
    assert not np.allclose(a.centers, c.centers)
    np.testing.assert_array_equal(a.between, c.between)
    np.testing.assert_array_equal(a.offsets, c.offsets)


@pytest.mark.parametrize("name", ["cubic", "square_disks", "disks_triangular"])
def test_disordered_spheres_keep_their_contacts_on_the_branch_vectors(name):
    base = G.generate(name, shear=0.2) if name != "disks_triangular" else G.generate(name)
    assert np.all(base.is_sphere)
    S = (3,) * base.dimension
    moved = G.disordered_supercell(base, S, 0.1, 5)
    assert np.all(moved.is_sphere)
    lb = moved.branch_vectors
    unit = lb / np.linalg.norm(lb, axis=1)[:, None]
    # normal along the branch vector, point at its middle
    assert np.max(np.abs(np.abs(np.sum(unit * moved.normals, axis=1)) - 1.0)) < 1e-12
    mid = moved.centers[moved.between[:, 0]] + 0.5 * lb
    assert np.max(np.abs(moved.points - mid)) < 1e-12
    # and the branch vectors really changed: the disorder is not a rigid shift
    exact = base.supercell(np.diag(S))
    assert np.min(np.linalg.norm(lb - exact.branch_vectors, axis=1)) > 0


def test_disordered_aspherical_cell_moves_points_and_normals():
    base = G.generate("triangular", seed=2)
    exact = base.supercell(np.diag([3, 3]))
    moved = G.disordered_supercell(base, (3, 3), 0.05, 1)
    assert np.all(np.linalg.norm(moved.points - exact.points, axis=1) > 0)
    tilt = np.arccos(np.clip(np.abs(np.sum(moved.normals * exact.normals, axis=1)), 0, 1))
    assert 0 < np.median(tilt) < 0.2
    an = analyze(moved)
    assert (an.class_, an.stress_dimension) == ("GL", 2)


def test_disorder_errors():
    base = G.generate("triangular")
    for kwargs, field in (
        ({"supercell": (2,), "amplitude": 0.1}, "supercell"),
        ({"supercell": (2, 0), "amplitude": 0.1}, "supercell"),
        ({"supercell": (2, 1.5), "amplitude": 0.1}, "supercell"),
        ({"supercell": (2, 2), "amplitude": -0.1}, "disorder"),
        ({"supercell": (2, 2), "amplitude": 0.7}, "disorder"),
    ):
        with pytest.raises(InputError) as exc:
            G.disordered_supercell(base, seed=1, **kwargs)
        assert exc.value.field == field
