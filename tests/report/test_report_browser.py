"""The HTML report renders in a real headless Chromium (offline) into a non-blank page.

Skipped when Chromium is not installed, unless ``CI`` is set: CI installs it
(``.ci/run``) and a missing browser there is a failure.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        exe = shutil.which(name)
        if exe:
            return exe
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


def _ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


@pytest.fixture(scope="session")
def chromium() -> str:
    exe = _chromium()
    if exe is None:
        if _ci():
            pytest.fail("chromium is not installed (CI installs it through .ci/run)")
        pytest.skip("chromium is not installed")
    return exe


@pytest.fixture(scope="session")
def quick_report_html(quick_report: tuple[Path, int]) -> Path:
    """The ``reproduce --quick`` report of the session (tests/conftest.py)."""
    return quick_report[0] / "report.html"


def _screenshot(exe: str, page: Path, shot: Path, profile: Path) -> subprocess.CompletedProcess:
    cmd = [
        exe,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        f"--screenshot={shot}",
        "--window-size=1200,2000",
        page.resolve().as_uri(),
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)


def test_report_renders_non_blank(chromium, quick_report_html, tmp_path):
    import matplotlib.image as mpimg

    shot = tmp_path / "report.png"
    r = _screenshot(chromium, quick_report_html, shot, tmp_path / "profile")
    assert shot.is_file() and shot.stat().st_size > 0, r.stderr[-2000:]
    img = mpimg.imread(shot)
    assert img.shape[0] >= 1000 and img.shape[1] >= 1000
    rgb = np.asarray(img[..., :3], dtype=float)
    if rgb.max() > 1.0:
        rgb = rgb / 255.0
    grey = rgb.mean(axis=-1)
    non_white = float(np.mean(grey < 0.97))
    levels = np.unique(np.round(grey * 255).astype(int), return_counts=True)
    distinct = int(np.sum(levels[1] > 50))
    assert non_white > 0.03, f"page looks blank: {non_white:.3%} non-white pixels"
    assert distinct >= 8, f"only {distinct} grey levels on the page"
    # text is drawn: there are dark pixels, not only light shading
    assert float(np.mean(grey < 0.3)) > 0.002


def test_figures_render_in_the_browser(chromium, quick_report_html, tmp_path):
    """The embedded figures decode: a page holding only the report's images is not blank."""
    import re

    import matplotlib.image as mpimg

    html = quick_report_html.read_text(encoding="utf-8")
    imgs = re.findall(r'<img [^>]*src="(data:image/png;base64,[^"]+)"', html)
    assert imgs
    page = tmp_path / "figures.html"
    page.write_text(
        "<!DOCTYPE html><html><body style='margin:0;background:#fff'>"
        + "".join(f'<img style="width:1180px;display:block" src="{src}">' for src in imgs[:3])
        + "</body></html>",
        encoding="utf-8",
    )
    shot = tmp_path / "figures.png"
    r = _screenshot(chromium, page, shot, tmp_path / "profile")
    assert shot.is_file(), r.stderr[-2000:]
    grey = np.asarray(mpimg.imread(shot)[..., :3], dtype=float).mean(axis=-1)
    assert float(np.mean(grey < 0.97)) > 0.02
    assert len(np.unique(np.round(grey * 255))) >= 16
