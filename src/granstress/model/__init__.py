"""Model layer: the periodic array, its builder, generators and file I/O.

:class:`~granstress.model.array.PeriodicArray` is frozen and validated;
:mod:`~granstress.model.generators` builds every array of the paper;
:mod:`~granstress.model.io` reads and writes the JSON contract (``docs/format.md``).
"""

from granstress.model.array import ArrayBuilder, PeriodicArray

#: Public names imported on first use (the file readers load pydantic):
#: name -> ``"module"`` or ``"module:name"``.
_LAZY = {
    "ArrayLike": "granstress.model.inputs",
    "as_array": "granstress.model.inputs",
    "array_from_dict": "granstress.model.io",
    "array_to_dict": "granstress.model.io",
    "dumps_array": "granstress.model.io",
    "load_array": "granstress.model.io",
    "loads_array": "granstress.model.io",
    "write_array": "granstress.model.io",
}

__all__ = ["ArrayBuilder", "PeriodicArray", *_LAZY]


def __getattr__(name: str):  # noqa: ANN202 (PEP 562: imported on first use)
    target = _LAZY.get(name)
    if target is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    module, _, attr = target.partition(":")
    value = getattr(importlib.import_module(module), attr or name)
    globals()[name] = value
    return value


def __dir__():  # noqa: ANN202
    return sorted(set(globals()) | set(_LAZY))
