"""The one conversion of granstress results into strict JSON.

Results are typed (dataclasses) inside the library; they become JSON only at the
edges (the CLI's ``--json``, ``results.json`` of the report) through
:func:`to_jsonable` and :func:`dumps`.

Rules
-----
- an object with a ``to_dict()`` method is converted through it; any other
  dataclass field by field;
- numpy arrays become nested lists, numpy scalars Python numbers, tuples lists;
- non-finite floats (NaN, +-inf) become ``null``: the output is strict JSON;
- complex numbers become ``{"re": x, "im": y}``;
- paths become strings; mapping keys become strings.

Examples
--------
>>> import numpy as np
>>> to_jsonable({"a": np.arange(2), "b": float("nan"), "c": (1, 2)})
{'a': [0, 1], 'b': None, 'c': [1, 2]}
>>> dumps({"x": np.float64(0.5)}, indent=None)
'{"x": 0.5}'
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from os import PathLike
from typing import Any

import numpy as np

__all__ = ["dumps", "to_jsonable"]


def to_jsonable(x: Any) -> Any:
    """Convert ``x`` into values that :func:`json.dumps` writes as strict JSON.

    Parameters
    ----------
    x : Any
        A result object, mapping, sequence, numpy value or plain value.

    Returns
    -------
    Any
        Nested ``dict`` / ``list`` of ``str``, ``int``, ``float``, ``bool`` and ``None``.

    Raises
    ------
    TypeError
        For an object with no JSON meaning (a function, a set, ...).
    """
    if x is None or isinstance(x, str):
        return x
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, complex | np.complexfloating):
        return {"re": to_jsonable(float(np.real(x))), "im": to_jsonable(float(np.imag(x)))}
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, Mapping):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [to_jsonable(v) for v in x]
    if isinstance(x, PathLike):
        return str(x)
    to_dict = getattr(x, "to_dict", None)
    if callable(to_dict):
        return to_jsonable(to_dict())
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: to_jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)}
    raise TypeError(f"{type(x).__name__} has no JSON form")


def dumps(x: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``x`` (see :func:`to_jsonable`), newline-terminated when indented.

    Parameters
    ----------
    x : Any
        What to write.
    indent : int or None
        Indentation; ``None`` writes one line without a trailing newline.

    Returns
    -------
    str
    """
    text = json.dumps(to_jsonable(x), indent=indent, allow_nan=False)
    return text + "\n" if indent is not None else text
