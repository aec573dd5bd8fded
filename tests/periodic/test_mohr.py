"""Paper eq. 16, Mohr-Coulomb and the friction range of 2D linear laws."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granstress.core.errors import InputError
from granstress.model import generators as G
from granstress.periodic import closedforms as CF
from granstress.periodic import mohr
from granstress.periodic.analysis import analyze

ratios = st.floats(1.0, 1e6, allow_nan=False)
mus = st.floats(-1e3, 1e3, allow_nan=False)


@given(r=ratios)
def test_mu_ratio_round_trip(r):
    assert mohr.ratio_from_mu(mohr.mu_from_ratio(r)) == pytest.approx(r, rel=1e-9)


@given(mu=mus)
def test_ratio_mu_round_trip(mu):
    assert mohr.mu_from_ratio(mohr.ratio_from_mu(mu)) == pytest.approx(mu, rel=1e-9, abs=1e-9)


@given(r=ratios)
def test_mu_is_tan_of_mohr_coulomb_angle(r):
    """tan(asin((r-1)/(r+1))) == (r-1)/(2 sqrt r)."""
    phi = mohr.angle_from_ratio(r)
    assert np.tan(np.arcsin((r - 1) / (r + 1))) == pytest.approx(
        (r - 1) / (2 * np.sqrt(r)), rel=1e-7, abs=1e-12
    )
    assert mohr.mu_from_angle(phi) == pytest.approx(mohr.mu_from_ratio(r), rel=1e-7, abs=1e-12)
    assert mohr.ratio_from_angle(phi) == pytest.approx(r, rel=1e-7)


@given(s1=st.floats(0.01, 100), s2=st.floats(0.01, 100), ang=st.floats(0, np.pi))
def test_mu_from_stress_uses_magnitudes(s1, s2, ang):
    q = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    comp = -q @ np.diag([s1, s2]) @ q.T  # tensile-positive: a compressive state
    hi, lo = max(s1, s2), min(s1, s2)
    want = (hi - lo) / (2 * np.sqrt(hi * lo))
    assert mohr.mu_from_stress(comp) == pytest.approx(want, rel=1e-6, abs=1e-9)
    assert mohr.mu_from_stress(-comp) == pytest.approx(want, rel=1e-6, abs=1e-9)


def test_mu_undefined_for_mixed_signs():
    with pytest.raises(InputError):
        mohr.mu_from_stress(np.diag([-1.0, 2.0]))
    with pytest.raises(InputError):
        mohr.mu_from_ratio(-2.0)
    with pytest.raises(InputError):
        mohr.ratio_from_angle(np.pi / 2)
    # 3D: largest and smallest magnitudes
    assert mohr.mu_from_stress(-np.diag([4.0, 2.0, 1.0])) == pytest.approx(3 / 4)


@pytest.mark.parametrize("seed", range(10))
def test_law_friction_against_engine(seed):
    an = analyze(G.triangular(seed=seed))
    N = an.constitutive_equations[0]
    lf = mohr.law_friction(N)
    assert not lf.elliptic and not lf.fpa
    # the minimal state lies in the supported space and has the minimal mu
    e = lf.major_axis
    f = np.array([-e[1], e[0]])
    sig = -(lf.ratio_min * np.outer(e, e) + np.outer(f, f))
    assert abs(np.sum(N * sig)) < 1e-12 * lf.ratio_min
    resid = sig - np.einsum("sij,skl,kl->ij", an.allowed_stresses, an.allowed_stresses, sig)
    assert np.max(np.abs(resid)) < 1e-10 * lf.ratio_min
    assert mohr.mu_from_stress(sig) == pytest.approx(lf.mu_min, rel=1e-9)
    # the rays are the Mohr-Coulomb slip lines of that state: +-(45 deg - phi/2)
    major = np.arctan2(e[1], e[0])
    dev = sorted(
        ((np.arctan2(t[1], t[0]) - major + np.pi / 2) % np.pi) - np.pi / 2 for t in an.rays
    )
    assert np.allclose(dev, [-lf.ray_half_angle, lf.ray_half_angle], atol=1e-7)
    # every other orientation mobilises more friction
    for th in np.linspace(0, np.pi, 181):
        r = mohr.ratio_for_orientation(N, th)
        if np.isfinite(r) and r > 0:
            assert mohr.angle_from_ratio(max(r, 1 / r)) >= lf.phi_min - 1e-9


def test_law_friction_fpa_and_elliptic():
    lf = mohr.law_friction(analyze(G.square_disks()).constitutive_equations)
    assert lf.fpa and lf.phi_min == 0.0 and lf.ratio_min == pytest.approx(1.0)
    # FPA: at 45 degrees to N's eigenvectors any ratio is allowed
    N = analyze(G.square_disks()).constitutive_equations[0]
    assert np.isnan(mohr.ratio_for_orientation(N, 0.0))
    assert mohr.ratio_for_orientation(N, 0.3) == pytest.approx(1.0)
    lf = mohr.law_friction(np.eye(2))
    assert lf.elliptic
    arr = G.triangular(seed=1, twist=0.8)
    assert mohr.law_friction(analyze(arr).constitutive_equations).elliptic
    for seed in range(5):  # |chirality| = sin(phi_min)
        arr = G.triangular(seed=seed, twist=0.05 * seed)
        lf = mohr.law_friction(CF.triangular_law(arr))
        assert abs(CF.chirality(arr)) == pytest.approx(lf.sin_phi_min, rel=1e-8, abs=1e-14)


@settings(max_examples=80, deadline=None)
@given(
    n0=st.floats(-1, 1),
    nu=st.floats(0.05, 1),
    alpha=st.floats(0, np.pi),
    th=st.floats(0, np.pi),
)
def test_law_friction_bound_random(n0, nu, alpha, th):
    e = np.array([np.cos(alpha), np.sin(alpha)])
    f = np.array([-e[1], e[0]])
    N = n0 * np.eye(2) + nu * (np.outer(e, e) - np.outer(f, f))
    lf = mohr.law_friction(N)
    assert lf.elliptic == (abs(n0) > nu * (1 + 1e-10)) or abs(abs(n0) - nu) < 1e-9
    r = mohr.ratio_for_orientation(N, th)
    if np.isfinite(r) and r > 0 and not lf.elliptic:
        sin_phi = abs(r - 1) / (r + 1)
        assert sin_phi >= lf.sin_phi_min - 1e-9
    if lf.elliptic:  # no state of one sign (up to round-off at the elliptic border)
        assert not (np.isfinite(r) and r > 1e-9)
