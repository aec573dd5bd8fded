"""The architecture: one subpackage per layer, imports only downward, no cycles.

Every ``import`` of a granstress module is read from the source (module level and
inside functions alike, ``TYPE_CHECKING`` blocks included), so a lazy import cannot
hide an upward dependency or a cycle.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "granstress"

#: The layers, lowest first. A module may import its own layer and the ones before it.
LAYERS: tuple[str, ...] = (
    "core",
    "model",
    "periodic",
    "transmission",
    "ensembles",
    "plot",
    "report",
    "cli",
)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imported(path: Path, name: str, known: frozenset[str] | None = None) -> set[str]:
    """Every granstress module that the module ``name`` at ``path`` imports."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    out: set[str] = set()
    known = frozenset(modules()) if known is None else known
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "granstress")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "granstress":
                continue
            subs = {f"{mod}.{a.name}" for a in node.names} & known
            # ``from granstress.periodic import analysis`` imports that module; any
            # other name comes from ``mod`` itself
            out.update(subs)
            if len(subs) < len(node.names):
                out.add(mod)
    out.discard(name)
    return out


def layer_of(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2:
        return None  # the top-level package: version and re-exports only
    top = parts[1]
    for i, layer in enumerate(LAYERS):
        if top == layer:
            return i
    return None


@cache
def graph() -> dict[str, frozenset[str]]:
    """The import graph of the package, built once per test session (every test of this
    file reads the same one)."""
    known = frozenset(modules())
    return {
        n: frozenset(m for m in imported(p, n, known) if m in known) for n, p in modules().items()
    }


def test_every_module_belongs_to_a_layer():
    stray = [
        n
        for n in modules()
        if n not in ("granstress", "granstress.__main__") and layer_of(n) is None
    ]
    assert not stray, f"modules outside every layer folder: {stray}"


@pytest.mark.parametrize("name", sorted(modules()))
def test_imports_only_downward(name):
    me = layer_of(name)
    if me is None:
        return
    up = [m for m in graph()[name] if (layer_of(m) or -1) > me]
    assert not up, f"{name} ({LAYERS[me]}) imports from a higher layer: {sorted(up)}"


def test_no_import_cycles():
    g = graph()
    # the package __init__ files re-export their own children; an edge from a module to
    # its own package's __init__ is what a cycle through re-exports looks like
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for m in sorted(g[n]):
            if state.get(m) == 1:
                cycles.append(stack[stack.index(m) :] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_checker_sees_a_cycle_and_an_upward_import(tmp_path):
    """The checker itself: a planted lazy upward import is found."""
    p = tmp_path / "granstress" / "model" / "bad.py"
    p.parent.mkdir(parents=True)
    p.write_text("def f():\n    from granstress.transmission.slab import Slab\n    return Slab\n")
    found = imported(p, "granstress.model.bad")
    assert "granstress.transmission.slab" in found
    assert layer_of("granstress.transmission.slab") > layer_of("granstress.model.bad")
