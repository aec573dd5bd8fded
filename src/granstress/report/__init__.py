"""The paper, reproduced: ``granstress reproduce`` and the report it writes.

Each section takes one claim of Ball & Grinev, *The stress transmission
universality classes of periodic granular arrays*, states it, recomputes it with
granstress, and decides PASS or FAIL from a measured deviation and a stated
tolerance. :func:`build_report` writes ``report.html`` (self-contained),
``report.md`` with ``figures/*.png`` and ``results.json``.

Examples
--------
>>> from granstress.report import build_report
>>> result = build_report("granstress-report", quick=True)  # doctest: +SKIP
>>> result.passed  # doctest: +SKIP
True
"""

from __future__ import annotations

from granstress.report import sections as _s
from granstress.report import transmission as _t
from granstress.report.core import Check, Figure, Section, Settings, Table
from granstress.report.runner import ReportResult, SectionSpec, build_report, run_section

#: Every section of the report, in order.
SECTIONS: tuple[SectionSpec, ...] = (
    SectionSpec(
        "counting",
        "Counting: minimal coordination and supported stresses",
        _s.COUNTING_PAPER,
        ("model.generators",),
        _s.compute_counting,
    ),
    SectionSpec(
        "triangular",
        "2D frictionless aspherical grains: Tr(P.S) = 0",
        _s.TRIANGULAR_PAPER,
        ("model.generators", "periodic.closedforms"),
        _s.compute_triangular,
    ),
    SectionSpec(
        "fcc",
        "3D distorted fcc: the six circuit equations",
        _s.FCC_PAPER,
        ("model.generators", "periodic.closedforms"),
        _s.compute_fcc,
    ),
    SectionSpec(
        "cubic",
        "Frictionless spheres on sheared cubic lattices: FPA iff orthogonal",
        _s.CUBIC_PAPER,
        ("model.generators",),
        _s.compute_cubic,
    ),
    SectionSpec(
        "friction",
        "Frictional honeycomb and diamond: DL at c = 0, linear law at c != 0",
        _s.FRICTION_PAPER,
        ("model.generators", "periodic.closedforms"),
        _s.compute_friction,
    ),
    SectionSpec(
        "classes",
        "Universality classes: N:sigma + div T:sigma = 0",
        _s.CLASSES_PAPER,
        ("model.generators", "periodic.closedforms"),
        _s.compute_classes,
    ),
    SectionSpec(
        "transmission",
        "Stress transmission: point-loaded slabs, rays and slab modes",
        _t.TRANSMISSION_PAPER,
        _t.REQUIRES,
        _t.compute_transmission,
    ),
    SectionSpec(
        "mohr",
        "Discussion: mu of eq. 16 and the Mohr-Coulomb angle",
        _s.MOHR_PAPER,
        ("periodic.mohr", "model.generators"),
        _s.compute_mohr,
    ),
)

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
