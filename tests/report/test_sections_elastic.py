"""granstress.report.sections.elastic: moduli of jammed packings and the force law."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.report.sections import elastic as el


def test_the_section_passes_alone(section_alone):
    sec = section_alone("elastic")
    assert [t.key for t in sec.tables] == ["moduli", "exponents", "law_sensitivity"]
    sens = sec.results["law_sensitivity"]
    assert all(r["balance_of_difference"] < 1e-9 for r in sens)
    assert all(r["local_part"] <= r["difference"] + 1e-12 for r in sens)


def test_power_fit_recovers_an_exponent_and_its_error():
    x = np.array([1e-3, 1e-2, 1e-1, 1.0])
    slope, err = el.power_fit(x, 3.0 * x**0.5)
    assert slope == pytest.approx(0.5, abs=1e-12) and err < 1e-10
    noisy = 3.0 * x**0.5 * np.array([1.1, 0.9, 1.05, 0.97])
    slope, err = el.power_fit(x, noisy)
    assert abs(slope - 0.5) < 3 * err and err > 0
