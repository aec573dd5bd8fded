"""The paper, reproduced: ``granstress reproduce`` and the report it writes.

Each section takes one claim of Ball & Grinev, *The stress transmission
universality classes of periodic granular arrays*, states it, recomputes it with
granstress, and decides PASS or FAIL from a measured deviation and a stated
tolerance. :func:`build_report` writes ``report.html`` (self-contained),
``report.md`` with ``figures/*.png`` and ``results.json``.

The sections and their registry :data:`SECTIONS` are in
:mod:`granstress.report.sections`, the building blocks in
:mod:`granstress.report.core`, the run in :mod:`granstress.report.runner`; this
module only re-exports them.

Examples
--------
>>> from granstress.report import build_report
>>> result = build_report("granstress-report", quick=True)  # doctest: +SKIP
>>> result.passed  # doctest: +SKIP
True
"""

from __future__ import annotations

from granstress.report.core import Check, Figure, Section, SectionSpec, Settings, Table
from granstress.report.runner import ReportResult, build_report, run_section
from granstress.report.sections import SECTIONS

__all__ = [
    "SECTIONS",
    "Check",
    "Figure",
    "ReportResult",
    "Section",
    "SectionSpec",
    "Settings",
    "Table",
    "build_report",
    "run_section",
]
