"""``granstress reproduce``: the report, its files, its verdicts and its exit codes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import granstress.report as report
import granstress.report.sections as registry
from granstress.cli import main
from granstress.report import Section, SectionSpec, Settings, run_section
from granstress.report.core import Check, subspace_distance

#: Sections the report must contain, in order.
SECTION_KEYS = [
    "counting",
    "triangular",
    "fcc",
    "cubic",
    "friction",
    "classes",
    "transmission",
    "mohr",
    "disorder",
    "forcelaws",
    "elastic",
]


def _strict_json(path: Path) -> dict:
    def bad(x: str) -> None:
        raise ValueError(f"non-finite number {x} in {path}")

    return json.loads(path.read_text(encoding="utf-8"), parse_constant=bad)


def test_every_section_passes(quick_report):
    out, rc = quick_report
    doc = _strict_json(out / "results.json")
    assert doc["generator"] == "granstress reproduce"
    assert doc["quick"] is True
    keys = [s["key"] for s in doc["sections"]]
    assert keys == SECTION_KEYS
    failed = {
        s["key"]: [c["name"] for c in s["checks"] if not c["passed"]] or s["missing"] or s["error"]
        for s in doc["sections"]
        if not s["passed"]
    }
    assert not failed, failed
    for s in doc["sections"]:
        assert s["status"] == "PASS"
        assert s["available"] and not s["error"]
        assert len(s["checks"]) >= 3, s["key"]
        for c in s["checks"]:
            assert c["deviation"] <= c["tolerance"], (s["key"], c)
    assert doc["passed"] is True
    assert rc == 0


def test_files_are_there(quick_report):
    out, _ = quick_report
    for name in ("report.html", "report.md", "results.json"):
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 1000, name
    md = (out / "report.md").read_text(encoding="utf-8")
    refs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(refs) >= 8
    for ref in refs:
        assert not re.match(r"[a-z]+://", ref), ref
        p = out / ref
        assert p.is_file(), ref
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", ref
    doc = _strict_json(out / "results.json")
    figs = [f["file"] for s in doc["sections"] for f in s["figures"]]
    assert sorted(figs) == sorted(refs)
    # the required figure kinds
    names = " ".join(figs)
    for kind in ("network-", "profiles-", "ray-directions", "dispersion"):
        assert kind in names, kind
    # no temporary folders left next to the report
    assert not [p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]


def test_html_is_self_contained(quick_report):
    out, _ = quick_report
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.lstrip().startswith("<!DOCTYPE html>")
    assert "http://" not in html and "https://" not in html
    refs = re.findall(r"""\b(?:src|href|action|srcset)\s*=\s*("[^"]*"|'[^']*'|[^\s>]+)""", html)
    assert refs
    for ref in refs:
        value = ref.strip("\"'")
        assert value.startswith(("data:image/png;base64,", "#")), value[:80]
    assert "@import" not in html and "url(" not in html
    imgs = re.findall(r"<img [^>]*>", html)
    assert len(imgs) >= 8
    assert all('src="data:image/png;base64,' in tag for tag in imgs)
    assert "<style>" in html and "<script" not in html
    for key in SECTION_KEYS:
        assert f'id="{key}"' in html


def test_results_hold_the_reported_numbers(quick_report):
    out, _ = quick_report
    doc = _strict_json(out / "results.json")
    sec = {s["key"]: s for s in doc["sections"]}
    tri = sec["triangular"]["results"]
    assert tri["max_subspace_distance"] < 1e-9
    counting = {r["array"].split(" (")[0]: r for r in sec["counting"]["results"]["counting"]}
    assert counting["triangular"]["z_m_paper"] == 6
    assert counting["fcc"]["z_m_paper"] == 12
    assert counting["honeycomb"]["z_m_paper"] == 3
    assert counting["diamond"]["z_m_paper"] == 4
    fr = sec["friction"]["results"]
    assert fr["diamond_stress_dimensions"] == {"4": fr["ensemble"]}
    assert set(fr["diamond_classes"]) == {"mixed"}
    tr = sec["transmission"]["results"]
    for key in ("gl", "fpa", "dl"):
        shares = [r["share"] for r in tr[key]["measured_rays"]]
        assert abs(sum(shares) - 1.0) < 0.02
    md = (out / "report.md").read_text(encoding="utf-8")
    for s in doc["sections"]:
        assert s["title"] in md
        for c in s["checks"]:
            assert c["name"].replace("|", "\\|") in md


def _spec(compute) -> SectionSpec:
    return SectionSpec("probe", "A probe section", "The paper says so.", compute)


def test_sections_fail_on_a_failing_check_error_or_missing_module():
    def failing(sec: Section, st: Settings) -> None:
        sec.add(Check("ok", 0.0, 1e-9))
        sec.add(Check("bad", 1e-3, 1e-9))

    def boom(sec: Section, st: Settings) -> None:
        raise RuntimeError("broken computation")

    def empty(sec: Section, st: Settings) -> None:
        pass

    def nan(sec: Section, st: Settings) -> None:
        sec.add(Check("nan", float("nan"), 1.0))

    st = Settings(quick=True)
    assert not run_section(_spec(failing), st).passed
    s = run_section(_spec(boom), st)
    assert not s.passed and "broken computation" in s.error
    assert not run_section(_spec(empty), st).passed
    assert not run_section(_spec(nan), st).passed

    def needs_a_missing_package(sec: Section, st: Settings) -> None:
        import no_such_module_xyz  # noqa: F401

    s = run_section(_spec(needs_a_missing_package), st)
    assert not s.available and s.status == "FAIL (not available)"
    assert "no_such_module_xyz" in s.missing


@pytest.mark.slow
def test_a_wrong_closed_form_makes_the_section_fail(monkeypatch):
    import granstress.periodic.closedforms as cf

    def wrong(array):
        return np.array([[[1.0, 0.0], [0.0, 0.0]]])

    monkeypatch.setattr(cf, "triangular_law", wrong)
    spec = next(s for s in report.SECTIONS if s.key == "triangular")
    sec = run_section(spec, Settings(quick=True))
    assert not sec.passed
    failed = [c.name for c in sec.checks if not c.passed]
    assert any("sym(P)" in n for n in failed)


def test_exit_code_1_when_a_claim_fails_and_the_report_is_still_written(
    tmp_path, monkeypatch, capsys
):
    def failing(sec: Section, st: Settings) -> None:
        sec.add(Check("a claim that does not hold", 0.5, 1e-9))

    monkeypatch.setattr(registry, "SECTIONS", (_spec(failing),))
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 1
    doc = _strict_json(out / "results.json")
    assert doc["passed"] is False
    assert doc["sections"][0]["status"] == "FAIL"
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "FAIL" in html and "a claim that does not hold" in html
    assert "FAIL" in capsys.readouterr().err


def test_bad_input_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--seed", "-1", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--seed", "abc", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    f = tmp_path / "a-file"
    f.write_text("keep me")
    assert main(["reproduce", "--quick", "--out", str(f), "--no-progress"]) == 2
    assert f.read_text() == "keep me"
    d = tmp_path / "not-a-report"
    d.mkdir()
    (d / "notes.txt").write_text("keep me too")
    assert main(["reproduce", "--quick", "--out", str(d), "--no-progress"]) == 2
    assert (d / "notes.txt").read_text() == "keep me too"
    err = capsys.readouterr().err
    assert "granstress: error: --out" in err
    assert not (tmp_path / "x").exists()


def test_output_is_replaced_atomically(tmp_path, monkeypatch):
    def ok(sec: Section, st: Settings) -> None:
        sec.add(Check("fine", 0.0, 0.0))

    def interrupted(sec: Section, st: Settings) -> None:
        raise KeyboardInterrupt

    out = tmp_path / "rep"
    monkeypatch.setattr(registry, "SECTIONS", (_spec(ok),))
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    first = (out / "results.json").read_text()
    # a second run replaces a previous report
    assert main(["reproduce", "--out", str(out), "--no-progress", "--seed", "7"]) == 0
    assert _strict_json(out / "results.json")["seed"] == 7
    second = (out / "results.json").read_text()
    assert second != first
    # an interrupted run leaves the previous report untouched and no temporary folder
    monkeypatch.setattr(registry, "SECTIONS", (_spec(ok), _spec(interrupted)))
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 130
    assert (out / "results.json").read_text() == second
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]
    # ... and a fresh destination is not created at all
    assert main(["reproduce", "--out", str(tmp_path / "new"), "--no-progress"]) == 130
    assert not (tmp_path / "new").exists()


def test_progress_is_one_line_per_step_without_a_terminal(tmp_path, monkeypatch, capsys):
    def ok(sec: Section, st: Settings) -> None:
        sec.add(Check("fine", 0.0, 0.0))

    monkeypatch.setattr(registry, "SECTIONS", (_spec(ok), _spec(ok)))
    assert main(["reproduce", "--out", str(tmp_path / "rep")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("[")]
    assert [ln.split("]")[0] for ln in lines] == ["[1/3", "[2/3", "[3/3"]


def test_subspace_distance():
    a = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    b = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0]])
    assert subspace_distance(a, b) < 1e-15
    assert subspace_distance(a, a[:1]) == 1.0
    c = np.array([[1.0, 0.0, 1e-3]])
    assert abs(subspace_distance(a[:1], c) - 1e-3) < 1e-8


def test_full_and_quick_exclude_each_other_and_full_reaches_the_disorder_study(capsys):
    from granstress.cli import main
    from granstress.report.core import Settings
    from granstress.report.sections.disorder import SIZES, size_of

    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--quick", "--full", "--out", "x"])
    assert exc.value.code == 2 and "not allowed with" in capsys.readouterr().err
    assert size_of(Settings(full=True)) == "full" and size_of(Settings()) == "default"
    assert size_of(Settings(quick=True, full=True)) == "quick"
    assert max(SIZES["full"].sizes_2d) > max(SIZES["default"].sizes_2d)
