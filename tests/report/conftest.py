"""Helpers of the report tests: run one section of the registry alone."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from granstress.report.core import Section, Settings
from granstress.report.runner import run_section
from granstress.report.sections import SECTIONS


def run_alone(key: str) -> Section:
    """Run the section ``key`` of the registry alone (quick settings) and check it.

    It must pass, and every check must have a finite deviation and tolerance.
    """
    spec = next(s for s in SECTIONS if s.key == key)
    sec = run_section(spec, Settings(quick=True))
    failed = [c.name for c in sec.checks if not c.passed]
    assert sec.passed, failed or sec.error or sec.missing or "no checks"
    for c in sec.checks:
        assert math.isfinite(c.deviation), c
        assert math.isfinite(c.tolerance) and c.tolerance >= 0, c
        assert c.deviation >= 0, c
    return sec


@pytest.fixture
def section_alone() -> Callable[[str], Section]:
    return run_alone
