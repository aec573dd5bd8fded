"""granstress.report.core: checks, tables, sections, settings and the numerics they use."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from granstress.core.serialize import dumps
from granstress.report.core import (
    Check,
    Figure,
    Section,
    SectionSpec,
    Settings,
    Table,
    angle_between_lines_deg,
    count_check,
    flag_check,
    fmt,
    match_lines,
    subspace_distance,
)


def test_a_check_passes_only_with_a_finite_deviation_within_its_tolerance():
    assert Check("a", 0.0, 0.0).passed
    assert Check("a", 1e-10, 1e-9).passed
    assert Check("a", 1e-9, 1e-9).passed
    assert not Check("a", 2e-9, 1e-9).passed
    assert not Check("a", float("nan"), 1.0).passed
    assert not Check("a", float("inf"), float("inf")).passed
    d = Check("a", np.float64(0.5), 1, "how").to_dict()
    assert d == {"name": "a", "deviation": 0.5, "tolerance": 1.0, "passed": True, "detail": "how"}
    assert type(d["deviation"]) is float


def test_count_and_flag_checks_are_exact():
    assert count_check("n", 3, 3).passed
    c = count_check("n", 2, 3)
    assert not c.passed and c.deviation == 1.0 and c.tolerance == 0.0
    assert flag_check("f", True).passed
    assert not flag_check("f", False).passed


def test_a_table_shows_its_first_rows_and_keeps_all_in_json():
    t = Table("cap", ["x", "y"], [[i, np.float64(i / 2)] for i in range(5)], key="k", shown=2)
    assert t.display_rows == [[0, 0.0], [1, 0.5]]
    assert t.display_caption == "cap (first 2 of 5 rows; all in results.json)"
    d = t.to_dict()
    assert d["key"] == "k" and len(d["rows"]) == 5
    assert type(d["rows"][1][1]) is float
    assert Table("cap", ["x"], [[1]]).display_caption == "cap"


def test_a_section_passes_when_available_without_error_and_with_passing_checks():
    s = Section("k", "T", "P")
    assert not s.passed  # no check
    s.add(Check("ok", 0.0, 0.0))
    assert s.passed and s.status == "PASS"
    s.error = "boom"
    assert not s.passed and s.status == "FAIL"
    s.error = ""
    s.available = False
    assert s.status == "FAIL (not available)"


def test_a_section_is_strict_json():
    s = Section("k", "T", "P")
    s.add(Check("ok", 0.0, 0.0))
    s.figures.append(Figure("fig-1", "caption", b"png"))
    s.results.update(
        nan=float("nan"), arr=np.arange(3), z=1 + 2j, counts={3: np.int64(2)}, t=(1, 2)
    )
    d = json.loads(dumps(s.to_dict()))
    assert d["results"] == {
        "nan": None,
        "arr": [0, 1, 2],
        "z": {"re": 1.0, "im": 2.0},
        "counts": {"3": 2},
        "t": [1, 2],
    }
    assert d["figures"] == [{"file": "figures/fig-1.png", "caption": "caption"}]
    assert list(d) == [
        "key",
        "title",
        "status",
        "passed",
        "available",
        "missing",
        "error",
        "paper",
        "text",
        "notes",
        "checks",
        "tables",
        "figures",
        "results",
        "seconds",
    ]


def test_settings_give_independent_reproducible_streams():
    quick, full = Settings(quick=True), Settings()
    assert quick.n(2, 9) == 2 and full.n(2, 9) == 9
    assert quick.seeds(5, 4) == full.seeds(5, 4)
    assert quick.seeds(5, 4) != quick.seeds(6, 4)
    assert Settings(seed=1).seeds(5, 4) != quick.seeds(5, 4)
    assert all(isinstance(s, int) and s >= 0 for s in quick.seeds(1, 10))
    assert quick.rng(3).normal() == full.rng(3).normal()


def test_a_section_spec_holds_what_the_runner_needs():
    def compute(sec: Section, st: Settings) -> None:
        pass

    spec = SectionSpec("k", "T", "P", compute)
    assert (spec.key, spec.title, spec.paper, spec.compute) == ("k", "T", "P", compute)


def test_subspace_distance_is_cores_span_distance():
    a = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [1.0, 1.0, 0.0]])
    q = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0]]) / np.sqrt(2.0)
    assert subspace_distance(a, q) < 1e-14
    # a small tilt out of the plane: the sine of the angle
    tilted = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1e-3]])
    assert subspace_distance(a, tilted) == pytest.approx(np.sin(np.arctan(1e-3)), rel=1e-8)
    assert subspace_distance(np.zeros((0, 3)), np.zeros((0, 3))) == 0.0
    assert subspace_distance(a, a[:1]) == 1.0


def test_angles_between_lines_and_their_matching():
    assert angle_between_lines_deg([1, 0], [-1, 0]) == pytest.approx(0.0, abs=1e-12)
    assert angle_between_lines_deg([1, 0], [0, 3]) == pytest.approx(90.0)
    assert angle_between_lines_deg([1, 0], [1, 1]) == pytest.approx(45.0)
    measured = np.array([[0.0, 1.0], [1.0, 0.01]])
    predicted = np.array([[1.0, 0.0], [0.0, -1.0]])
    pairing, worst = match_lines(measured, predicted)
    assert pairing == [1, 0]
    assert worst == pytest.approx(math.degrees(math.atan(0.01)))
    assert match_lines(measured, predicted[:1]) == ([-1, -1], float("inf"))
    assert match_lines(np.zeros((0, 2)), predicted)[1] == float("inf")


@pytest.mark.parametrize(
    ("x", "text"),
    [
        (None, "-"),
        (True, "yes"),
        (np.bool_(False), "no"),
        (np.int64(12), "12"),
        (0.0, "0"),
        (float("nan"), "nan"),
        (float("-inf"), "-inf"),
        (1.5e-5, "1.50e-05"),
        (123456.0, "1.23e+05"),
        (3.14159, "3.14"),
        (0.25, "0.25"),
        ("text", "text"),
    ],
)
def test_fmt(x, text):
    assert fmt(x) == text
