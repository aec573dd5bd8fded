"""docs/tour.md, executed: every session's Python blocks run in an empty folder.

Each ``## `` section of the page is one session (its blocks share one namespace, the
sessions none). The folder holds the packing of ``tests/data`` and the ``examples/``
folder. With ``GRANSTRESS_TOUR_FIGURES=DIR`` the figures the sessions write
(``tour-*.png``) are copied into DIR (``docs/figures`` for the page).
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "tour.md"
FIGURES_ENV = "GRANSTRESS_TOUR_FIGURES"

_BLOCK = re.compile(r"^```python\n(.*?)^```", re.MULTILINE | re.DOTALL)


def sessions() -> list[tuple[str, str]]:
    """``(title, code)`` of every section of the page that holds Python."""
    out = []
    for part in re.split(r"^## ", PAGE.read_text(), flags=re.MULTILINE)[1:]:
        title = part.splitlines()[0].strip()
        code = "\n".join(_BLOCK.findall(part))
        if code.strip():
            out.append((title, code))
    return out


def test_the_page_has_five_sessions_with_figures_on_the_page():
    found = sessions()
    assert len(found) == 5
    text = PAGE.read_text()
    for _title, code in found:
        (png,) = re.findall(r'savefig\("(tour-[a-z]+\.png)"', code)
        assert f"](figures/{png})" in text
        assert (ROOT / "docs" / "figures" / png).is_file()


def _folder(tmp_path: Path) -> Path:
    for name in ("jammed-disks.dump", "jammed-disks.contacts"):
        shutil.copy(ROOT / "tests" / "data" / name, tmp_path / name)
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    return tmp_path


@pytest.mark.slow
@pytest.mark.parametrize("index", range(5), ids=[t.split(".")[0] for t, _ in sessions()])
def test_session_runs(index, tmp_path, monkeypatch):
    title, code = sessions()[index]
    target = os.environ.get(FIGURES_ENV)
    target = Path(target).resolve() if target else None  # before leaving this folder
    monkeypatch.chdir(_folder(tmp_path))
    ns: dict = {"__name__": "tour"}
    exec(compile(code, f"{PAGE.name}: {title}", "exec"), ns)  # noqa: S102
    (png,) = re.findall(r'savefig\("(tour-[a-z]+\.png)"', code)
    assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # what the sessions show, checked
    if index == 0:
        assert ns["an"].class_ == "hyperstatic"
        assert ns["an"].self_stresses == ns["res"].array.n_contacts - 2 * 63
    elif index == 1:
        mf = ns["mf"]
        assert mf.residual < 1e-8 and mf.outside_self_stresses < 1e-8
        assert mf.pressure == pytest.approx(1e-3, rel=2e-2)
    elif index == 2:
        measured = sorted(round(r.angle_deg) for r in ns["r"].rays)
        predicted = sorted(round(r.angle_deg) for r in ns["r"].predicted_rays)
        assert measured == predicted == [-120, -30]
        assert sorted(r.share for r in ns["r"].rays) == pytest.approx([0.25, 0.75], abs=1e-6)
    elif index == 3:
        assert ns["run"].failed == 0 and ns["run"].total == 8
    else:
        assert ns["scan"].rigid_in_box
    if target is not None:
        target.mkdir(parents=True, exist_ok=True)
        shutil.copy(tmp_path / png, target / png)
