"""What a user may pass where an array is expected.

Every public entry point that works on an array
(:func:`~granstress.periodic.analysis.analyze`,
:func:`~granstress.transmission.pointload.respond`, and to come the Bloch scan, the
modes, the elastic analysis) starts with :func:`as_array`, so that each accepts the same things:

* a :class:`~granstress.model.array.PeriodicArray`, as it is;
* an import result (:class:`~granstress.model.packings.importing.ImportResult`): its
  ``array``;
* a jam result (:class:`~granstress.model.packings.jamming.JamResult`): its backbone,
  ``to_array()``;
* a path (``str`` or path-like): an array file (``.json``, ``.toml``, or any file
  whose text starts with ``{``) through :func:`granstress.model.io.load_array`, or a
  simulation file (LAMMPS dump or data, HOOMD GSD; the format named by
  :func:`~granstress.model.packings.importing.detect_format`) through
  :func:`~granstress.model.packings.importing.import_packing` with its defaults.

Anything else is refused with an :class:`~granstress.core.errors.InputError` that
names the argument and the type received, never a ``TypeError`` from deep inside.

Examples
--------
>>> from granstress.model.inputs import as_array
>>> as_array(42, what="input")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
granstress.core.errors.InputError: input: expected a PeriodicArray, ...; got int
"""

from __future__ import annotations

import os
import weakref
from pathlib import Path
from typing import Any

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray

__all__ = ["ArrayLike", "as_array"]

#: What :func:`as_array` accepts (for type hints): an array, an import or jam result,
#: or a path.
ArrayLike = Any

#: Suffixes of array files (the JSON contract and its TOML spelling).
ARRAY_SUFFIXES = (".json", ".toml")


def _is_array_file(path: Path) -> bool:
    """Whether ``path`` names an array file rather than a simulation file."""
    if path.suffix.lower() in ARRAY_SUFFIXES:
        return True
    from granstress.model.packings.importing import detect_format

    if detect_format(path) != "table":
        return False
    # neither suffix nor magic bytes name it: JSON text starts with "{"
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return False
    return head.lstrip()[:1] == b"{"


def _from_path(obj: str | os.PathLike[str], what: str) -> PeriodicArray:
    from granstress.model.io import load_array

    shown = os.fspath(obj)
    if isinstance(shown, bytes):
        raise InputError(what, "a path must be text, got bytes")
    if shown == "-":
        return load_array(shown)
    path = Path(shown)
    if not path.exists():
        raise InputError(what, f"cannot read {shown!r}: no such file")
    if path.is_dir():
        raise InputError(what, f"cannot read {shown!r}: a directory, not a file")
    if _is_array_file(path):
        return load_array(path)
    from granstress.model.packings.importing import import_packing

    return import_packing(path).array


#: id(jam result) -> its backbone array, while the result is alive: the same result
#: gives the same array object (so the analysis cache recognises it).
_BACKBONES: dict[int, PeriodicArray] = {}


def _backbone(result: Any) -> PeriodicArray:
    key = id(result)
    array = _BACKBONES.get(key)
    if array is None:
        array = result.to_array()
        _BACKBONES[key] = array
        weakref.finalize(result, _BACKBONES.pop, key, None)
    return array


def _jam_result_type() -> type | None:
    import importlib

    for module in ("granstress.model.packings.jamresult", "granstress.model.packings.jamming"):
        try:
            return importlib.import_module(module).JamResult
        except (ImportError, AttributeError):
            continue
    return None  # pragma: no cover - one of them defines it


def as_array(obj: ArrayLike, *, what: str = "array") -> PeriodicArray:
    """The :class:`~granstress.model.array.PeriodicArray` that ``obj`` stands for.

    Parameters
    ----------
    obj : PeriodicArray, ImportResult, JamResult, str or path-like
        See the module notes; a path is read (an array file) or imported (a
        simulation file).
    what : str
        Name of the argument, used in the error message.

    Returns
    -------
    PeriodicArray

    Raises
    ------
    InputError
        ``<what>: expected ...; got <type>`` for anything else, and the reader's own
        error (naming the field) for a file that cannot be read.
    """
    if isinstance(obj, PeriodicArray):
        return obj
    from granstress.model.packings.importing import ImportResult

    if isinstance(obj, ImportResult):
        return obj.array
    jam = _jam_result_type()
    if jam is not None and isinstance(obj, jam):
        return _backbone(obj)
    if isinstance(obj, str | os.PathLike):
        return _from_path(obj, what)
    raise InputError(
        what,
        "expected a PeriodicArray, an import or jam result, or a path to an array or "
        f"packing file; got {type(obj).__name__}",
    )
