"""Jammed soft-sphere packings (granstress.model.packings.jamming), numpy engine.

The checks are physical and independent of the engine's own bookkeeping: the net
force on every grain and the Love-Weber pressure are recomputed from the written
array (centres, lattice, offsets, normals and forces), the contact count from the
overlaps, the Hessian against finite differences of the forces.
"""

from __future__ import annotations

import numpy as np
import pytest

from granstress.core.errors import InputError
from granstress.model.packings import jamming as J


@pytest.fixture(scope="module")
def disks() -> J.JamResult:
    return J.jam(2, 64, 1e-3, law="harmonic", seed=4)


@pytest.fixture(scope="module")
def spheres() -> J.JamResult:
    return J.jam(3, 64, 1e-3, law="hertz", seed=5)


def _net_force(array) -> np.ndarray:
    """Net force on every grain of an array from its measured contact forces."""
    f = array.force_vectors  # force that g exerts on h
    F = np.zeros((array.n_grains, array.dimension))
    np.add.at(F, array.between[:, 1], f)
    np.add.at(F, array.between[:, 0], -f)
    return F


def _branches(array) -> np.ndarray:
    c = array.centers
    return c[array.between[:, 1]] + array.offsets @ array.lattice - c[array.between[:, 0]]


@pytest.mark.parametrize("which", ["disks", "spheres"])
def test_force_balance_at_roundoff(which, request):
    r = request.getfixturevalue(which)
    array = r.to_array()
    F = _net_force(array)
    mean_f = np.mean(array.normal_forces)
    residual = np.max(np.abs(F)) / mean_f
    # round-off of positions of size L alone allows about eps L k z / <f>
    assert residual <= 10 * r.roundoff_residual
    assert residual < 1e-9
    assert r.residual == pytest.approx(residual, rel=1e-3, abs=1e-14)
    assert np.all(array.normal_forces > 0)


@pytest.mark.parametrize("which", ["disks", "spheres"])
def test_pressure_hits_target_and_is_the_love_weber_pressure(which, request):
    r = request.getfixturevalue(which)
    assert abs(r.pressure / r.target_pressure - 1) <= J.PRESSURE_RTOL
    array = r.to_array()
    branch = _branches(array)
    sigma = np.einsum("ci,cj->ij", array.force_vectors, branch) / array.volume
    assert np.allclose(sigma, sigma.T, atol=1e-12 * np.abs(sigma).max())
    p = np.trace(sigma) / array.dimension
    assert p == pytest.approx(r.pressure, rel=1e-12)
    # the contacts are the overlaps: branch length below the sum of radii, and
    # the force law f = (1/s) (1 - |l|/s)**(alpha - 1)
    s = array.radii[array.between[:, 0]] + array.radii[array.between[:, 1]]
    length = np.linalg.norm(branch, axis=1)
    assert np.all(length < s)
    alpha = J.LAWS[r.law]
    assert np.allclose(array.normal_forces, (1 - length / s) ** (alpha - 1) / s, rtol=1e-9)


def test_counts_and_rattlers(disks):
    r = disks
    d = r.dimension
    assert r.grains + r.rattlers == 64
    assert r.excess_contacts == r.contacts - (d * (r.grains - 1) + 1)
    # a jammed packing under pressure is at least isostatic
    assert r.excess_contacts >= 0
    z = np.bincount(r.pairs.ravel(), minlength=len(r.radii))
    assert np.all(z[r.backbone] >= d + 1)
    assert np.all(z[~r.backbone] == 0)
    # every overlap between backbone grains is a contact of the output
    system = J.SoftDisks(r.radii, r.box, J.LAWS[r.law], d)
    c = system.contacts(r.positions)
    both = r.backbone[c["i"]] & r.backbone[c["j"]]
    assert int(both.sum()) == r.contacts
    phi = np.sum(J.grain_volumes(r.radii, d)) / r.box**d
    assert r.packing_fraction == pytest.approx(phi)
    # near the jamming point of the 1:1.4 mixture
    assert 0.80 < r.packing_fraction < 0.88


def test_backbone_mask_cascades():
    # a triangle-rich core (grains 0-3 all touching: 3 contacts each in 2D) and a
    # chain 3-4-5 hanging off it: 5 has one contact, then 4 has one, both go
    i = np.array([0, 0, 0, 1, 1, 2, 3, 4])
    j = np.array([1, 2, 3, 2, 3, 3, 4, 5])
    keep = J.backbone_mask(6, i, j, 2)
    assert keep.tolist() == [True, True, True, True, False, False]
    # in 3D (d + 1 = 4 contacts) nothing survives
    assert not J.backbone_mask(6, i, j, 3).any()


def test_excess_contacts_grow_with_pressure():
    # O'Hern et al.: z - z_iso grows as a power of p; over two decades the excess
    # contacts of the same system at least double, for both laws
    for law in ("harmonic", "hertz"):
        hi = [J.jam(2, 48, 1e-2, law=law, seed=s).excess_contacts for s in (1, 2)]
        lo = [J.jam(2, 48, 1e-4, law=law, seed=s).excess_contacts for s in (1, 2)]
        assert sum(hi) > 2 * sum(lo), (law, hi, lo)


def test_hertz_packs_denser_than_harmonic_at_same_pressure():
    # p ~ (phi - phi_c)**(alpha - 1): at p < 1 the softer Hertzian law overlaps more
    h = J.jam(2, 64, 1e-3, law="harmonic", seed=3)
    z = J.jam(2, 64, 1e-3, law="hertz", seed=3)
    assert z.packing_fraction > h.packing_fraction


def test_determinism_by_seed():
    a = J.jam(2, 32, 1e-2, seed=7)
    b = J.jam(2, 32, 1e-2, seed=7)
    c = J.jam(2, 32, 1e-2, seed=8)
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.forces, b.forces)
    assert a.to_dict() | {"seconds": 0} == b.to_dict() | {"seconds": 0}
    assert not np.allclose(a.positions, c.positions)


def test_hessian_matches_finite_differences():
    rng = np.random.default_rng(0)
    radii = J.bidisperse_radii(20)
    for law, alpha in J.LAWS.items():
        L = J.box_for_fraction(radii, 2, 0.9)
        system = J.SoftDisks(radii, L, alpha, 2)
        x = rng.uniform(0, L, (20, 2))
        c = system.contacts(x)
        H = system.hessian(c).toarray()
        assert np.allclose(H, H.T)
        h = 1e-7
        num = np.empty_like(H)
        for k in range(40):
            e = np.zeros(40)
            e[k] = h
            fp = system.net_forces(x + e.reshape(20, 2)).ravel()
            fm = system.net_forces(x - e.reshape(20, 2)).ravel()
            num[:, k] = -(fp - fm) / (2 * h)
        assert np.allclose(H, num, atol=1e-6 * np.abs(H).max()), law
        # and the sparse fast path of FIRE gives the same forces
        F, fmean = system.fast_forces(x)
        assert np.allclose(F, system.net_forces(x), atol=1e-15)
        assert fmean == pytest.approx(np.mean(c["f"]))


def test_decompression_from_a_start():
    a = J.jam(2, 48, 1e-2, seed=2)
    b = J.jam(2, 48, 1e-3, seed=2, start=(a.positions, a.box))
    assert abs(b.pressure / 1e-3 - 1) <= J.PRESSURE_RTOL
    assert b.packing_fraction < a.packing_fraction
    assert b.residual < 1e-9


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"law": "cubic"}, "law"),
        ({"pressure": 0.0}, "pressure"),
        ({"pressure": float("nan")}, "pressure"),
        ({"polydispersity": 0.5}, "polydispersity"),
        ({"dimension": 4}, "dimension"),
        ({"grains": 1}, "grains"),
        ({"grains": 3}, "grains"),
    ],
)
def test_bad_inputs(kwargs, field):
    args = {"dimension": 2, "grains": 32, "pressure": 1e-3} | kwargs
    with pytest.raises(InputError) as exc:
        J.jam(**args)
    assert exc.value.field == field


def test_compiled_forces_match_the_numpy_forces():
    from granstress.model.packings import jamkernels as K

    rng = np.random.default_rng(1)
    for d, law in ((2, "harmonic"), (3, "hertz")):
        radii = J.bidisperse_radii(60)
        L = J.box_for_fraction(radii, d, 0.9 if d == 2 else 0.7)
        system = J.SoftDisks(radii, L, J.LAWS[law], d)
        x = rng.uniform(0, L, (60, d))
        pi, pj, inv_s, _ = system.neighbours(x)
        F = np.empty_like(x)
        energy, fsum, nc = K.pair_forces(x, pi, pj, inv_s, L, J.LAWS[law], F)
        c = system.contacts(x)
        assert nc == len(c["f"]) > 0
        assert np.allclose(F, system.net_forces(x, c), rtol=1e-12, atol=1e-15)
        assert energy == pytest.approx(system.energy(c), rel=1e-12)
        assert fsum / nc == pytest.approx(np.mean(c["f"]), rel=1e-12)


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_both_builtin_engines_jam_to_roundoff(engine):
    r = J.jam(2, 48, 1e-3, seed=6, engine=engine)
    assert r.engine == engine
    assert abs(r.pressure / 1e-3 - 1) <= J.PRESSURE_RTOL
    assert r.residual < 1e-9
    assert r.exponent == 2.0 and r.energy_scale == 1.0


def test_pressure_floor_refuses_unresolvable_pressures():
    floor = J.pressure_floor(2, 256)
    assert 0 < floor < 1e-8
    # more grains: a larger box, coarser positions, a higher floor
    assert J.pressure_floor(2, 10_000) > floor
    with pytest.raises(InputError) as exc:
        J.jam(2, 256, 1e-300)
    assert exc.value.field == "pressure" and "round-off" in exc.value.message
    assert f"{floor:.2g}" in exc.value.message


def test_search_bounds_end_with_what_was_reached():
    with pytest.raises(J.SearchBoundError) as exc:
        J.jam(2, 48, 1e-3, seed=1, max_minimisations=2)
    e = exc.value
    assert e.minimisations == 2 and e.steps > 0
    assert e.pressure > 0 and 0.5 < e.packing_fraction < 0.95
    assert "reached p =" in str(e) and "\n" not in str(e)
    with pytest.raises(J.SearchBoundError, match="bound of 1e-09 s"):
        J.jam(2, 48, 1e-3, seed=1, max_seconds=1e-9)


def test_memory_estimate_refuses_a_billion_grains():
    with pytest.raises(InputError) as exc:
        J.jam(2, 10**9, 1e-3)
    assert exc.value.field == "grains" and "memory" in exc.value.message
