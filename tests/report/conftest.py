"""Helpers of the report tests: one section of the registry, computed once per session."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from granstress.report.core import Section


def check_section(sec: Section) -> Section:
    """A section computed alone (quick settings) must pass, and every check must have a
    finite deviation within a finite, non-negative tolerance."""
    failed = [c.name for c in sec.checks if not c.passed]
    assert sec.passed, failed or sec.error or sec.missing or "no checks"
    for c in sec.checks:
        assert math.isfinite(c.deviation), c
        assert math.isfinite(c.tolerance) and c.tolerance >= 0, c
        assert c.deviation >= 0, c
    return sec


@pytest.fixture(scope="session")
def section_alone(quick_section: Callable[[str], Section]) -> Callable[[str], Section]:
    """``section_alone(key)``: the section ``key`` of the registry (quick settings, computed
    once per session and shared with the ``reproduce --quick`` report), checked."""

    def get(key: str) -> Section:
        return check_section(quick_section(key))

    return get
