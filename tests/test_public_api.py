"""The public surface: every name of every ``__all__`` resolves, and the documentation
imports granstress only through public paths.

A path is public when no part of the module's name starts with an underscore and the
imported name is in the module's own ``__all__`` or in its package's ``__all__`` (or is
itself a public submodule). ``import granstress.x.y`` needs a public module name.
"""

from __future__ import annotations

import ast
import importlib
import re
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The packages whose ``__all__`` is the public surface.
PACKAGES = (
    "granstress",
    "granstress.core",
    "granstress.model",
    "granstress.model.packings",
    "granstress.periodic",
    "granstress.transmission",
    "granstress.ensembles",
    "granstress.plot",
    "granstress.report",
    "granstress.cli",
)


def documents() -> list[Path]:
    docs = sorted(p for p in (ROOT / "docs").glob("*") if p.suffix in (".md", ".py"))
    examples = sorted(p for p in (ROOT / "examples").rglob("*") if p.suffix in (".md", ".py"))
    return [ROOT / "README.md", *docs, *examples]


_IMPORT = re.compile(
    r"^\s*(?:>>>\s*|\.\.\.\s*)?"
    r"((?:from\s+granstress\S*\s+import\s+.+)|(?:import\s+granstress\S*.*))$"
)


def import_lines(text: str) -> list[tuple[int, str]]:
    """``(line number, statement)`` of every granstress import in a text (code blocks,
    doctest lines and Python files alike); parenthesised imports are joined."""
    out = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        m = _IMPORT.match(lines[i])
        if m:
            stmt = m.group(1)
            start = i
            while stmt.count("(") > stmt.count(")") and i + 1 < len(lines):
                i += 1
                stmt += " " + lines[i].strip()
            out.append((start + 1, stmt.split("#")[0].strip()))
        i += 1
    return out


def _public_module(name: str) -> bool:
    return all(not part.startswith("_") for part in name.split("."))


def _all_of(module) -> set[str]:
    return set(getattr(module, "__all__", ()) or ())


def problems(stmt: str) -> list[str]:
    """Why a granstress import statement is not public (empty when it is)."""
    try:
        tree = ast.parse(textwrap.dedent(stmt))
    except SyntaxError:
        return [f"not a Python import: {stmt!r}"]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if not alias.name.startswith("granstress"):
                    continue
                if not _public_module(alias.name):
                    out.append(f"{alias.name} is a private module")
                    continue
                try:
                    importlib.import_module(alias.name)
                except ImportError as exc:
                    out.append(f"{alias.name} cannot be imported ({exc})")
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("granstress"):
            mod_name = node.module
            if not _public_module(mod_name):
                out.append(f"{mod_name} is a private module")
                continue
            try:
                mod = importlib.import_module(mod_name)
            except ImportError as exc:
                out.append(f"{mod_name} cannot be imported ({exc})")
                continue
            package = mod_name if hasattr(mod, "__path__") else mod_name.rpartition(".")[0]
            allowed = _all_of(mod) | _all_of(importlib.import_module(package))
            for alias in node.names:
                x = alias.name
                sub = f"{mod_name}.{x}"
                if x in allowed:
                    continue
                if not x.startswith("_") and hasattr(mod, "__path__"):
                    try:
                        importlib.import_module(sub)
                        continue  # a public submodule
                    except ImportError:
                        pass
                out.append(f"{x} is not public in {mod_name} (not in its or its package's __all__)")
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_every_name_in_all_resolves(package):
    mod = importlib.import_module(package)
    names = getattr(mod, "__all__", None)
    assert names, f"{package} has no __all__"
    assert len(names) == len(set(names)), f"{package}.__all__ lists a name twice"
    missing = [n for n in names if not hasattr(mod, n)]
    assert not missing, f"{package}.__all__ names that do not resolve: {missing}"


def test_the_main_jobs_are_at_the_top():
    import granstress as gs

    jobs = ("load_array", "import_packing", "jam", "analyze", "respond", "run_ensemble")
    for name in (*jobs, "modes", "elastic", "bloch_scan", "measured_forces"):
        assert name in gs.__all__ and callable(getattr(gs, name))


def test_import_granstress_loads_no_numpy():
    import subprocess
    import sys

    code = "import sys, granstress; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("doc", documents(), ids=lambda p: str(p.relative_to(ROOT)))
def test_documented_imports_are_public(doc):
    bad = []
    for line, stmt in import_lines(doc.read_text()):
        bad += [f"{doc.relative_to(ROOT)}:{line}: {why}" for why in problems(stmt)]
    assert not bad, "documented imports that are not public:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "stmt",
    [
        "from granstress.model.packings.jamming import _scale",
        "from granstress.periodic.analysis import weakref",
        "from granstress.periodic._nowhere import analyze",
        "import granstress.core._private",
        "from granstress.model.packings import no_such_name",
    ],
)
def test_the_check_refuses_non_public_paths(stmt):
    assert problems(stmt)


@pytest.mark.parametrize(
    "stmt",
    [
        "from granstress.periodic.analysis import analyze",
        "from granstress.model import generators",
        "from granstress.model.packings import import_packing",
        "import granstress.plot.arrays",
        "from granstress import analyze, respond",
    ],
)
def test_the_check_accepts_public_paths(stmt):
    assert problems(stmt) == []


def test_import_lines_are_found_in_blocks_and_doctests():
    text = (
        "```python\nfrom granstress.model.io import (\n    load_array,\n)\n```\n"
        ">>> import granstress.plot\n"
    )
    found = import_lines(text)
    assert [s for _, s in found] == [
        "from granstress.model.io import ( load_array, )",
        "import granstress.plot",
    ]
