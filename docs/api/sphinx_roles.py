"""Griffe extension of the documentation site (loaded by mkdocs.yml, not part of the package).

The docstrings are numpydoc and cross-reference with Sphinx roles
(:class:`~granstress.core.errors.InputError`, :func:`analyze`, :mod:`...`), which
mkdocstrings would print as literal text, unchecked. This extension rewrites every
role into a mkdocs-autorefs link before the docstrings are parsed:

* a target inside granstress becomes ``[`title`][full.path]``; a short name is
  resolved in the scope of the documented object, as Sphinx does. An identifier that
  names nothing rendered is a warning of mkdocs-autorefs, so ``mkdocs build --strict``
  fails on it;
* in the modules listed in ``lenient`` the link is optional instead: it links when the
  target exists and is plain code otherwise (no warning);
* a target outside granstress (``json.dumps``, ``numpy``...) becomes plain code, since
  the site links no external inventory (it is built offline).

Module attributes documented the Sphinx way, by ``#:`` comment lines just above the
assignment (``GENERATORS``, ``COMMANDS``...), get those lines as their docstring, so
they are rendered and can be linked to.

It also keeps re-exports (``from granstress.model.array import PeriodicArray`` in
``granstress.model``, or any granstress name a module lists in ``__all__``) from
being rendered a second time: they are documented where they are defined, and links
to the re-exported path still resolve to that place.
"""

from __future__ import annotations

import builtins
import re
import sys
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):`([^`]+)`")
EXPLICIT_TITLE = re.compile(r"^(.*?)\s*<([^<>]+)>$")
THIRD_PARTY = {"numpy", "scipy", "matplotlib", "pydantic", "rich", "sympy", "pytest"}


class SphinxRoles(griffe.Extension):
    """Sphinx roles into autorefs links, ``#:`` comments into docstrings, re-exports hidden."""

    def __init__(self, lenient: list[str] | None = None) -> None:
        super().__init__()
        self.lenient = tuple(lenient or ())

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        self.loader = loader
        self._walk(pkg, loader.modules_collection)

    def _walk(self, obj: griffe.Object, collection: Any) -> None:
        for member in list(obj.members.values()):
            if member.is_alias:
                self._hide_reexport(obj, member)
                continue
            if member.is_attribute and member.docstring is None and obj.is_module:
                self._comment_docstring(member)
            self._walk(member, collection)
        if obj.docstring is not None and ":`" in obj.docstring.value:
            lenient = any(obj.path == p or obj.path.startswith(p + ".") for p in self.lenient)

            def link(match: re.Match[str]) -> str:
                return self._link(match[1], obj, collection, lenient)

            obj.docstring.value = ROLE.sub(link, obj.docstring.value)

    def _comment_docstring(self, attr: griffe.Object) -> None:
        lines, n = attr.module.lines, (attr.lineno or 1) - 2
        comment: list[str] = []
        while n >= 0 and lines[n].lstrip().startswith("#:"):
            comment.insert(0, lines[n].lstrip()[2:].strip())
            n -= 1
        if comment:
            attr.docstring = griffe.Docstring(
                "\n".join(comment),
                lineno=n + 2,
                endlineno=attr.lineno - 1,
                parent=attr,
                parser=self.loader.docstring_parser,
                parser_options=self.loader.docstring_options,
            )

    @staticmethod
    def _hide_reexport(module: griffe.Object, alias: griffe.Alias) -> None:
        target = alias.target_path
        if not target.startswith("granstress.") or target.rsplit(".", 1)[-1].startswith("_"):
            return  # outside the package, or a private object published under a new name
        if target.rsplit(".", 1)[0] == module.path:
            return  # a submodule imported into its package is not a re-export
        alias.public = False

    @staticmethod
    def _link(text: str, obj: griffe.Object, collection: Any, lenient: bool) -> str:
        explicit = EXPLICIT_TITLE.match(text)
        if explicit:
            title, target = explicit[1], explicit[2]
        else:
            target = text.lstrip("~")
            title = target.rsplit(".", 1)[-1] if text.startswith("~") else target
        target = target.lstrip("~").removesuffix("()")
        path = _resolve(target, obj, collection)
        if path is None:
            return f"`{title}`"
        try:
            path = collection[path].canonical_path
        except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            pass  # unknown: left for mkdocs-autorefs to report
        if lenient:
            return f'<autoref identifier="{path}" optional><code>{title}</code></autoref>'
        return f"[`{title}`][{path}]"


def _resolve(target: str, obj: griffe.Object, collection: Any) -> str | None:
    """The full path of ``target`` as seen from ``obj``; None outside granstress."""
    if target.startswith("."):  # Sphinx's ``.name``: from the current module, then upwards
        scope = obj.module.path
        while scope:
            try:
                return collection[f"{scope}{target}"].path
            except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
                scope = scope.rpartition(".")[0]
        return f"{obj.module.path}{target}"
    head, _, rest = target.partition(".")
    if head == "granstress":
        return target
    try:
        resolved = obj.resolve(head)
    except griffe.NameResolutionError:
        if head in sys.stdlib_module_names or head in THIRD_PARTY or hasattr(builtins, head):
            return None
        return target  # unknown short name: a broken reference
    if not resolved.startswith("granstress"):
        return None
    return f"{resolved}.{rest}" if rest else resolved
