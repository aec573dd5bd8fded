"""Names of a package imported on first use (PEP 562), for the package ``__init__`` files.

A package lists its public names with the module that defines each
(``"name": "granstress.x.y"``, or ``"granstress.x.y:other"`` for a name defined
under another one) and calls :func:`lazy_attributes` once; nothing heavy (numpy,
scipy) is imported until a name is used, so that ``import granstress`` and the
command line start fast.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_attributes"]


def lazy_attributes(
    namespace: dict[str, Any], table: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of a package with lazy names.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``; a name is cached there once imported.
    table : mapping
        Public name -> ``"module"`` or ``"module:attribute"``.

    Returns
    -------
    (callable, callable)
        ``__getattr__`` (raises ``AttributeError`` for a name not in ``table``) and
        ``__dir__``.
    """
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        target = table.get(name)
        if target is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, _, attr = target.partition(":")
        value = getattr(importlib.import_module(module), attr or name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(table))

    return __getattr__, __dir__
