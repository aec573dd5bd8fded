"""Model layer: the periodic array, its builder, generators and file I/O.

:class:`~granstress.model.array.PeriodicArray` is frozen and validated;
:mod:`~granstress.model.generators` builds every array of the paper;
:mod:`~granstress.model.io` reads and writes the JSON contract (``docs/format.md``).
"""

from granstress.model.array import ArrayBuilder, PeriodicArray

__all__ = ["ArrayBuilder", "PeriodicArray"]
