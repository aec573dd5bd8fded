"""granstress.report.render: the HTML page, the Markdown file and results.json."""

from __future__ import annotations

import json

from granstress.report.core import Check, Figure, Section, Table
from granstress.report.render import RunInfo, render_html, render_json, render_markdown

PNG = b"\x89PNG\r\n\x1a\nfake"


def _info() -> RunInfo:
    return RunInfo("0.0.test", True, 7, "2000-01-01 00:00:00 UTC", 1.5, {"python": "3"})


def _sections() -> list[Section]:
    good = Section("good", "A `claim` that holds", "The paper says `x`.")
    good.text.append("Computed with `code`.")
    good.tables.append(Table("numbers", ["a", "b"], [["x|y", 1.5]], key="numbers"))
    good.figures.append(Figure("good-fig", "a figure", PNG))
    good.notes.append("differs a little")
    good.add(Check("holds", 1e-12, 1e-9, "how"))
    good.results["value"] = float("nan")
    bad = Section("bad", "A claim that fails", "The paper says y.")
    bad.add(Check("fails", 1.0, 1e-9))
    gone = Section("gone", "Not available", "z", available=False, missing="granstress.x")
    return [good, bad, gone]


def test_html_is_one_self_contained_page():
    html = render_html(_sections(), _info())
    assert html.startswith("<!DOCTYPE html>") and html.rstrip().endswith("</body></html>")
    assert "<style>" in html and "<script" not in html and "http" not in html
    assert 'src="data:image/png;base64,' in html
    for key in ("good", "bad", "gone"):
        assert f'id="{key}"' in html and f'href="#{key}"' in html
    assert "<code>claim</code>" in html
    assert "2 of 3 sections FAIL." in html
    assert "FAIL: 1 of 1 checks failed; first: fails" in html
    assert "Not available: granstress.x" in html
    assert "Where this differs from the paper." in html
    assert "granstress 0.0.test" in html


def test_markdown_refers_to_the_figure_files_and_escapes_cells():
    md = render_markdown(_sections(), _info())
    assert "![a figure](figures/good-fig.png)" in md
    assert "x\\|y" in md
    assert "## 1. A `claim` that holds — PASS" in md
    assert "## 3. Not available — FAIL (not available)" in md
    assert "**PASS: 1 checks passed; largest relative deviation: holds" in md


def test_results_json_is_strict_and_complete():
    text = render_json(_sections(), _info())
    assert text.endswith("\n")
    doc = json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    assert list(doc) == [
        "generator",
        "format",
        "version",
        "quick",
        "seed",
        "created",
        "seconds",
        "environment",
        "passed",
        "sections",
    ]
    assert doc["generator"] == "granstress reproduce" and doc["passed"] is False
    good = doc["sections"][0]
    assert good["results"] == {"value": None}
    assert good["tables"][0]["rows"] == [["x|y", 1.5]]
    assert [s["status"] for s in doc["sections"]] == ["PASS", "FAIL", "FAIL (not available)"]
