"""granstress.report.sections.friction: honeycomb and diamond with friction."""

from __future__ import annotations

import numpy as np

from granstress.model import generators
from granstress.report.core import Settings
from granstress.report.sections import friction


def test_the_section_passes_alone(section_alone):
    sec = section_alone("friction")
    assert set(sec.results["diamond_classes"]) == {"mixed"}
    assert len(sec.notes) == 1


def test_random_displacements_of_the_intracell_contact():
    rng = np.random.default_rng(1)
    for d in (2, 3):
        n = [np.linalg.norm(friction.random_c(rng, d)) for _ in range(50)]
        assert min(n) >= 0.02 and max(n) <= 0.12


def test_the_torque_difference_is_a_multiple_of_eq_12():
    arr = generators.honeycomb(c=(0.06, -0.04), seed=3)
    dev, factor = friction.torque_difference_deviation(arr, np.random.default_rng(0))
    assert dev < 1e-10 and np.isfinite(factor) and factor != 0


def test_c_zero_is_dl_and_the_regular_honeycomb_rays_follow_the_lattice():
    e = friction.dl_ensemble("honeycomb", 2, Settings(quick=True))
    assert e.not_dl == 0 and set(e.stress_dimensions) == {3} and e.full == 3
    h = friction.regular_honeycomb()
    assert h.ray_deviation < 1e-6 and h.hyperbolic
    np.testing.assert_allclose(h.lattice_angles, [0.0, 60.0, 120.0], atol=1e-9)
