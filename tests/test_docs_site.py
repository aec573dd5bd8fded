"""The documentation site (mkdocs.yml: docs/ plus the API reference from the docstrings)
builds in strict mode, shows what it should, and fails on a broken reference."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

#: Each build of the site takes tens of seconds.
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("core", "model", "periodic", "transmission", "plot", "report", "cli")

#: Names each API page must document, in any module of its layer (modules inside a
#: layer may be renamed; the names may not disappear).
DOCUMENTED = {
    "core": ("GranstressError", "InputError", "to_jsonable"),
    "model": ("PeriodicArray", "ArrayBuilder", "load_array", "generate"),
    "periodic": ("PeriodicAnalysis", "analyze"),
    "transmission": ("Slab", "build_slab"),
    "report": ("build_report",),
    "cli": ("main",),
}


def _mkdocs() -> str:
    exe = Path(sys.executable).with_name("mkdocs")
    assert exe.exists(), "mkdocs is not installed (it is in the test and docs extras)"
    return str(exe)


def _build(config_dir: Path, site: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [_mkdocs(), "build", "--strict", "--site-dir", str(site)],
        cwd=config_dir,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    r = _build(ROOT, out)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def test_strict_build_has_no_warning(site):
    assert (site / "index.html").exists()


@pytest.mark.parametrize("layer", LAYERS)
def test_api_page_renders_its_layer(site, layer):
    html = (site / "api" / f"{layer}.html").read_text()
    assert f'id="granstress.{layer}"' in html
    for name in DOCUMENTED.get(layer, ()):
        assert re.search(rf'id="granstress\.{layer}(\.\w+)*\.{name}"', html), name
    # Sphinx roles of the docstrings became links, not literal text.
    assert not re.search(r":(class|func|meth|mod|attr|data|exc):<code>", html)


def test_docstring_sections_render(site):
    html = (site / "api" / "model.html").read_text()
    assert "Parameters:" in html and "<code>lattice</code>" in html
    # A role of a docstring in one layer links into the page of another.
    cli = (site / "api" / "cli.html").read_text()
    assert 'href="core.html#granstress.core.errors.GranstressError"' in cli


def test_every_prose_page_is_built_and_in_the_nav(site):
    pages = sorted(p.stem for p in (ROOT / "docs").glob("*.md"))
    assert "index" in pages and "theory" in pages
    nav = (site / "index.html").read_text()
    for stem in pages:
        assert (site / f"{stem}.html").exists(), stem
        assert f'href="{stem}.html"' in nav or stem == "index", f"{stem}.md is not in the nav"


def _copy_project(tmp_path: Path) -> Path:
    """mkdocs.yml and docs/ copied, src/ linked, so pages can be added freely."""
    shutil.copy(ROOT / "mkdocs.yml", tmp_path / "mkdocs.yml")
    shutil.copytree(ROOT / "docs", tmp_path / "docs", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "granstress").symlink_to(ROOT / "src" / "granstress")
    return tmp_path


def _add_page(root: Path, name: str, text: str) -> None:
    (root / "docs" / name).write_text(text)
    config = yaml.safe_load((root / "mkdocs.yml").read_text())
    config["nav"].append({"Broken": name})
    (root / "mkdocs.yml").write_text(yaml.safe_dump(config, sort_keys=False))


def test_build_fails_on_broken_links_and_references(tmp_path):
    root = _copy_project(tmp_path)
    pkg = root / "src" / "brokenpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(
        '"""A package whose docstring names :func:`brokenpkg.no_such_function`."""\n'
    )
    _add_page(
        root,
        "broken.md",
        "# Broken\n\n"
        "[a page](no-such-page.md), [a heading](theory.md#no-such-heading),\n"
        "[an object][granstress.core.errors.NoSuchError].\n\n"
        "::: brokenpkg\n",
    )
    r = _build(root, tmp_path / "site")
    out = r.stdout + r.stderr
    assert r.returncode != 0, out
    for culprit in (
        "no-such-page.md",
        "no-such-heading",
        "granstress.core.errors.NoSuchError",
        "brokenpkg.no_such_function",
    ):
        assert culprit in out, culprit


def test_build_fails_on_unknown_api_identifier(tmp_path):
    root = _copy_project(tmp_path)
    _add_page(root, "broken.md", "# Broken\n\n::: granstress.core.no_such_module\n")
    r = _build(root, tmp_path / "site")
    out = r.stdout + r.stderr
    assert r.returncode != 0, out
    assert "granstress.core.no_such_module" in out
