"""granstress.report.sections.forcelaws: harmonic and Hertzian packings against the geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granstress.model.packings import jamming as J
from granstress.report.sections import forcelaws as F


def test_the_section_passes_alone(section_alone):
    sec = section_alone("forcelaws")
    assert [t.key for t in sec.tables] == ["forcelaw_packings", "forcelaw_scaling"]
    assert [f.name for f in sec.figures] == ["forcelaws-distance", "forcelaws-scaling"]
    assert all(f.png[:4] == b"\x89PNG" for f in sec.figures)
    rows = sec.results["packings"]
    assert {r["law"] for r in rows} == set(J.LAWS)
    for r in rows:
        assert r["self_stresses"] == r["contacts"] - 2 * (r["grains"] - 1)
        assert r["excess_contacts"] == r["self_stresses"] - 1


def test_expected_exponents_from_ohern():
    # dz ~ (phi - phi_c)^(1/2), p ~ (phi - phi_c)^(alpha - 1)
    assert F.EXPECTED_EXPONENT["harmonic"] == pytest.approx(0.5)
    assert F.EXPECTED_EXPONENT["hertz"] == pytest.approx(1 / 3)


def _fake(law, p, seed, excess, grains=100):
    r = J.JamResult(
        pressure=p,
        target_pressure=p,
        packing_fraction=0.84,
        grains=grains,
        rattlers=0,
        contacts=2 * (grains - 1) + 1 + excess,
        excess_contacts=excess,
        energy=0.0,
        residual=0.0,
        roundoff_residual=0.0,
        iterations=0,
        minimisations=0,
        dimension=2,
        law=law,
        seed=seed,
        polydispersity=1.4,
        box=10.0,
    )
    return F.PackingMeasure(law, seed, p, r, excess + 1, excess + 1, 0, 0.0, 0.0, 0.1, False)


def test_scaling_fit_recovers_a_power_law_and_its_error():
    # dz = 2 excess / N = 3 p^(1/2) exactly at three pressures (two seeds each)
    rows = []
    for p in (1e-2, 1e-3, 1e-4):
        excess = 3 * math.sqrt(p) * 100 / 2
        rows += [_fake("harmonic", p, s, excess) for s in (1, 2)]
    fit = F.scaling_fit(rows, "harmonic")
    assert fit.exponent == pytest.approx(0.5, abs=1e-9)
    assert fit.prefactor == pytest.approx(3.0, rel=1e-9)
    assert all(fit.used)
    # scatter between seeds widens the error bar
    noisy = []
    rng = np.random.default_rng(0)
    for p in (1e-2, 1e-3, 1e-4):
        noisy += [
            _fake("harmonic", p, s, 150 * math.sqrt(p) * rng.uniform(0.5, 1.5)) for s in range(4)
        ]
    nf = F.scaling_fit(noisy, "harmonic")
    assert nf.exponent_error > fit.exponent_error
    assert abs(nf.exponent - 0.5) < 4 * nf.exponent_error + 0.05


def test_scaling_fit_leaves_out_small_pn2_and_zero_excess():
    rows = [_fake("hertz", 1e-2, 1, 30), _fake("hertz", 1e-3, 1, 14), _fake("hertz", 1e-5, 1, 0)]
    fit = F.scaling_fit(rows, "hertz")
    assert fit.used == [True, True, False]  # p N^2 = 0.1 and dz = 0
    bad = F.scaling_fit([_fake("hertz", 1e-2, 1, 30)], "hertz")
    assert math.isnan(bad.exponent)


@pytest.mark.slow
def test_isostatic_packing_forces_are_the_geometry_prediction():
    # a packing with a single self-stress: its forces are fixed by the geometry up to
    # scale, whatever the law; the least-norm distance agrees with periodic.forces
    from granstress.core.linalg import subspaces, to_mandel
    from granstress.periodic.analysis import analyze
    from granstress.periodic.equilibrium import EquilibriumOperator

    for law in J.LAWS:
        r = J.jam(2, 32, 1e-5, law=law, seed=3)
        m = F.measure(r, law, 3, 1e-5)
        assert m.self_stresses == m.counted_self_stresses
        if m.unique:
            assert m.distance < 1e-8
        arr = r.to_array()
        an = analyze(arr, solver="sparse")
        x = np.asarray(arr.normal_forces, dtype=float)
        d = F.least_norm_distance(arr, x, an)
        # the section's distance is this one (a unique prediction: the same number
        # through periodic.forces)
        assert d == pytest.approx(m.distance, abs=1e-8)
        # independently: the forces, a self-stress, exceed the least-norm self-stress of
        # their stress by exactly their part along the self-stresses carrying no stress
        phi = an.self_stress_basis
        stress = np.einsum("ijn,ns->sij", EquilibriumOperator(arr).stress_map(), phi)
        free = subspaces(to_mandel(stress).reshape(phi.shape[1], -1).T, "S").right_null
        a = phi.T @ x
        expected = np.linalg.norm(free @ (free.T @ a)) / np.linalg.norm(x)
        assert d == pytest.approx(expected, abs=1e-8)
        assert d <= 1.0 + 1e-8
        assert (free.shape[1] == 0) == m.unique


def test_law_collapse_measures_the_distance_between_the_curves():
    rows = []
    for k, dz in enumerate((0.1, 0.2, 0.4)):
        h = _fake("harmonic", 1e-3, k, dz * 50)
        z = _fake("hertz", 1e-3, k, dz * 50)
        rows.append(F.PackingMeasure(**{**h.__dict__, "distance": dz}))
        rows.append(F.PackingMeasure(**{**z.__dict__, "distance": 2 * dz}))
    median, points = F.law_collapse(rows)
    assert points == 3
    assert median == pytest.approx(math.log(2))
