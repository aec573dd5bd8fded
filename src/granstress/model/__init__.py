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


from granstress.core.lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _LAZY)
