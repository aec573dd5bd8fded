"""granstress.report.sections.mohr: mu of eq. 16 and the Mohr-Coulomb angle."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.report.core import Settings
from granstress.report.sections import mohr


def test_the_section_passes_alone(section_alone):
    sec = section_alone("mohr")
    assert [t.key for t in sec.tables] == ["mohr", "law_friction"]
    assert sec.results["ratios"] == list(mohr.RATIOS)


def test_eq16_and_the_search_over_planes():
    assert mohr.eq16(1.0) == 0.0
    assert mohr.eq16(4.0) == pytest.approx(0.75)
    sigma = -np.diag([3.0, 1.0])
    ratio, theta = mohr.max_obliquity(sigma)
    assert ratio == pytest.approx(mohr.eq16(3.0), rel=1e-9)
    assert 0.0 <= theta <= np.pi


def test_every_ratio_row_agrees_four_ways():
    for r in mohr.ratio_rows(Settings(quick=True)):
        assert r.tan_phi == pytest.approx(r.mu16, abs=1e-12)
        assert r.mu_module == pytest.approx(r.mu16, abs=1e-12)
        assert r.search == pytest.approx(r.mu16, rel=1e-9, abs=1e-12)
        assert r.mu_tensor == pytest.approx(r.mu16, abs=1e-12)


def test_law_rows_skip_arrays_without_a_linear_law():
    rows = mohr.law_rows(Settings(quick=True))
    labels = [r.label for r in rows]
    assert labels and set(labels) <= {c[0] for c in mohr.law_cases(Settings())}
    assert mohr.law_row("dl", "honeycomb", {}) is None
    for r in rows:
        if not r.elliptic:
            assert r.support_distance < 1e-9 and r.mu_deviation < 1e-10
