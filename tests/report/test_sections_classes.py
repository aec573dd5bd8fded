"""granstress.report.sections.classes: every built-in array and its universality class."""

from __future__ import annotations

import pytest

from granstress.model import generators
from granstress.periodic import closedforms
from granstress.report.core import Settings
from granstress.report.sections import classes


def test_the_section_passes_alone(section_alone):
    sec = section_alone("classes")
    assert [f.name for f in sec.figures] == ["ray-directions"]
    assert {r["array"] for r in sec.results["classes"]} >= {
        c[0] for c in classes.class_cases(Settings())
    }


@pytest.mark.parametrize(
    ("name", "params", "expected"),
    [
        ("triangular", {}, "FPA"),
        ("triangular", {"seed": 2024}, "GL"),
        ("square_disks", {}, "FPA"),
        ("honeycomb", {}, "DL"),
        ("diamond", {"c": (0.05, -0.03, 0.02)}, "mixed"),
        ("disks_triangular", {}, "hyperstatic"),
        ("square_aspherical", {}, "hypostatic"),
    ],
)
def test_the_paper_class_without_the_engine(name, params, expected):
    arr = generators.GENERATORS[name](**params)
    assert classes.paper_class(arr, closedforms.detect_kind(arr)) == expected


def test_a_generator_left_out_of_the_cases_counts_as_a_disagreement():
    row = classes.classify("x", generators.triangular(), with_paper=False)
    assert (row.paper, row.listed, row.rays_text) == ("?", False, "-")
    listed = classes.classify("y", generators.triangular())
    checks = classes.checks([listed, row])
    assert checks[0].deviation == 1.0 and all(c.passed for c in checks[1:])
