"""granstress.report.runner: one section at a time, and the report folder written atomically."""

from __future__ import annotations

import json

import pytest

from granstress.core.errors import InputError
from granstress.report.core import Check, Figure, Section, SectionSpec, Settings
from granstress.report.runner import build_report, run_section


def _spec(compute, key="probe") -> SectionSpec:
    return SectionSpec(key, f"Section {key}", "The paper says so.", compute)


def _ok(sec: Section, st: Settings) -> None:
    sec.add(Check("fine", 0.0, 0.0))
    sec.results["quick"] = st.quick


def test_run_section_fills_times_and_catches_errors():
    sec = run_section(_spec(_ok), Settings(quick=True))
    assert sec.passed and sec.results == {"quick": True} and sec.seconds >= 0

    def boom(sec: Section, st: Settings) -> None:
        raise ValueError("no")

    sec = run_section(_spec(boom), Settings())
    assert sec.error == "ValueError: no" and "Traceback" in sec.results["traceback"]

    def needs_a_missing_package(sec: Section, st: Settings) -> None:
        import granstress.periodic.no_such_module  # noqa: F401

    sec = run_section(_spec(needs_a_missing_package), Settings())
    assert not sec.available and "granstress.periodic.no_such_module" in sec.missing
    assert not sec.checks and not sec.error and not sec.passed


def test_build_report_writes_the_given_sections(tmp_path):
    def fig(sec: Section, st: Settings) -> None:
        _ok(sec, st)
        sec.figures.append(Figure("one", "one figure", b"\x89PNG\r\n\x1a\n"))

    out = tmp_path / "rep"
    result = build_report(out, quick=True, seed=3, progress=False, specs=[_spec(fig)])
    assert result.passed and result.out == out
    assert sorted(p.name for p in out.iterdir()) == [
        "figures",
        "report.html",
        "report.md",
        "results.json",
    ]
    assert (out / "figures" / "one.png").read_bytes().startswith(b"\x89PNG")
    doc = json.loads((out / "results.json").read_text())
    assert (doc["seed"], doc["quick"]) == (3, True)
    assert set(doc["environment"]) == {"python", "numpy", "scipy", "matplotlib"}


def test_duplicate_figure_names_are_refused_and_nothing_is_left(tmp_path):
    def fig(sec: Section, st: Settings) -> None:
        _ok(sec, st)
        sec.figures.append(Figure("same", "a", b"png"))

    with pytest.raises(ValueError, match="duplicate figure name"):
        build_report(tmp_path / "rep", progress=False, specs=[_spec(fig, "a"), _spec(fig, "b")])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3"])
def test_a_bad_seed_is_an_input_error(tmp_path, seed):
    with pytest.raises(InputError):
        build_report(tmp_path / "rep", seed=seed, progress=False, specs=[_spec(_ok)])
