"""Reading and writing periodic arrays (the file format of ``docs/format.md``).

Reading is strict. A document is first checked against a typed schema (pydantic, strict
mode: no coercion of strings to numbers, booleans are not numbers, integers are not
booleans, ``1.0`` is not an integer, NaN and infinities are rejected), then for
consistency (dimension, lattice, grain names, contacts). Every problem raises
:class:`~granstress.core.errors.InputError` whose message is one line naming the field by
its index path::

    contacts[2].normal: must not be the zero vector
    contacts[0].offset[1]: must be an integer, got 1.5
    lattice: lattice vectors are linearly dependent
    contacts[1].between[0]: unknown grain 'Q'
    grains[1].name: duplicate grain name 'A'
    file: not valid JSON (line 3, column 5: Expecting ',' delimiter)

Only the first problem found is reported.

Unknown fields
--------------
Unknown *top-level* fields are allowed and ignored: the contract says fields may be
added, and files may carry metadata (units, provenance). Unknown fields *inside a
grain or a contact* are rejected (``contacts[0].frition: unknown field``), because a
misspelt optional field such as ``friction`` would otherwise silently change the
physics of the array.

Formats
-------
JSON (the contract) and TOML with the same schema (``[[grains]]`` and
``[[contacts]]`` arrays of tables), read with :mod:`tomllib`. Text must be UTF-8; a
leading byte-order mark is tolerated. Duplicate keys in a JSON object are rejected.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import sys
import tomllib
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO, TypeVar

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import GEOMETRY_RTOL, PeriodicArray
from granstress.model.interaction import Interaction

if TYPE_CHECKING:
    from granstress.model.schema import _ArrayDoc, _ContactDoc

__all__ = [
    "FORMATS",
    "array_from_dict",
    "array_to_dict",
    "dumps_array",
    "load_array",
    "loads_array",
    "write_array",
]

#: Formats understood by :func:`loads_array`.
FORMATS = ("json", "toml")

#: Largest accepted magnitude of a cell offset.
MAX_OFFSET = 10**9

#: Normals shorter than this are taken as the zero vector (same rule as the model).
ZERO_NORMAL = 1e-12

_T = TypeVar("_T")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_MAX_SHOWN = 40


# ---------------------------------------------------------------------- writing
def _grain_items(array: PeriodicArray) -> Iterator[dict[str, Any]]:
    """The grain objects of an array's document, in order."""
    radii = None if array.radii is None else array.radii.tolist()
    sids = array.source_ids
    for i, (n, c) in enumerate(zip(array.names, array.centers.tolist(), strict=True)):
        grain: dict[str, Any] = {"name": n, "center": c}
        if radii is not None and not math.isnan(radii[i]):
            grain["radius"] = radii[i]
        if sids is not None and sids[i] is not None:
            grain["source_id"] = sids[i]
        yield grain


def _contact_items(array: PeriodicArray) -> Iterator[dict[str, Any]]:
    """The contact objects of an array's document, in order."""
    names = array.names
    forces = None if array.forces is None else array.forces.tolist()
    phis = None if array.forces is None else array.normal_forces.tolist()
    stiff = None if array.stiffness is None else array.stiffness.tolist()
    rows = zip(
        array.between.tolist(),
        array.offsets.tolist(),
        array.points.tolist(),
        array.normals.tolist(),
        array.friction.tolist(),
        strict=True,
    )
    for c, ((g, h), o, p, n, f) in enumerate(rows):
        con: dict[str, Any] = {
            "between": [names[g], names[h]],
            "offset": o,
            "point": p,
            "normal": n,
            "friction": f,
        }
        if forces is not None:
            if f:
                if not any(math.isnan(v) for v in forces[c]):
                    con["force"] = forces[c]
            elif not math.isnan(phis[c]):
                con["force"] = phis[c]
        if stiff is not None:
            con["stiffness"] = stiff[c] if f else stiff[c][0]
        yield con


def _head(array: PeriodicArray) -> dict[str, Any]:
    """The top-level fields before ``grains`` (``interaction`` only when set)."""
    head: dict[str, Any] = {
        "description": array.description,
        "dimension": array.dimension,
        "lattice": array.lattice.tolist(),
    }
    if array.interaction is not None:
        head["interaction"] = array.interaction.to_dict()
    return head


def array_to_dict(array: PeriodicArray) -> dict:
    """The JSON-ready dict of an array, in the contract's field order.

    Parameters
    ----------
    array : PeriodicArray
        The array.

    Returns
    -------
    dict
        Plain lists, ``int``, ``float``, ``bool`` and ``str`` only; reading it back
        with :func:`array_from_dict` gives an equal array.
    """
    return {
        **_head(array),
        "grains": list(_grain_items(array)),
        "contacts": list(_contact_items(array)),
    }


def write_array(array: PeriodicArray, stream: TextIO, chunk: int = 4096) -> None:
    """Write an array as compact JSON, piece by piece (large packings).

    The text is exactly ``dumps_array(array, indent=None)``, without holding the
    whole document in memory.

    Parameters
    ----------
    array : PeriodicArray
        The array.
    stream : text file
        Where to write.
    chunk : int
        Grains or contacts encoded per piece.
    """
    stream.write(json.dumps(_head(array))[:-1])
    for key, items in (("grains", _grain_items(array)), ("contacts", _contact_items(array))):
        stream.write(f", {json.dumps(key)}: [")
        first = True
        while True:
            piece = list(itertools.islice(items, chunk))
            if not piece:
                break
            if not first:
                stream.write(", ")
            stream.write(json.dumps(piece)[1:-1])
            first = False
        stream.write("]")
    stream.write("}")


def dumps_array(array: PeriodicArray, indent: int | None = 2) -> str:
    """JSON text of an array.

    Parameters
    ----------
    array : PeriodicArray
        The array.
    indent : int or None
        Indentation passed to :func:`json.dumps`.

    Returns
    -------
    str
        The JSON document.
    """
    return json.dumps(array_to_dict(array), indent=indent)


# ---------------------------------------------------------------------- messages
def _oneline(text: object) -> str:
    """Collapse all whitespace runs (newlines included) into single spaces."""
    return " ".join(str(text).split())


def _fail(field: str, message: str) -> InputError:
    """An :class:`InputError` with a guaranteed one-line text."""
    return InputError(_oneline(field) or "file", _oneline(message))


def _quote(name: str) -> str:
    """Short, escaped, quoted form of a user-supplied string."""
    if len(name) > _MAX_SHOWN:
        name = name[: _MAX_SHOWN - 3] + "..."
    return repr(name)


def _describe(value: Any) -> str:
    """How a JSON value reads in a message (``1.5``, ``"1"``, ``true``, ``a list``)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        text = str(value)
        return text if len(text) <= _MAX_SHOWN else text[:20] + "... (a huge integer)"
    if isinstance(value, float):
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "Infinity" if value > 0 else "-Infinity"
        return repr(value)
    if isinstance(value, str):
        text = value if len(value) <= _MAX_SHOWN else value[: _MAX_SHOWN - 3] + "..."
        return json.dumps(text)
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, Mapping):
        return "an object"
    return f"a {type(value).__name__}"


def _path(loc: tuple[int | str, ...]) -> str:
    """``('contacts', 2, 'offset', 1)`` -> ``contacts[2].offset[1]``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif _IDENT.fullmatch(part):
            out += f".{part}" if out else part
        else:
            out += f"[{json.dumps(part[:_MAX_SHOWN])}]"
    return out or "file"


def _schema_message(err: Mapping[str, Any]) -> str:
    """Plain-language message of one pydantic error."""
    kind = err.get("type", "")
    value = err.get("input")
    got = f", got {_describe(value)}"
    if kind == "missing":
        return "required field is missing"
    if kind == "extra_forbidden":
        loc = err.get("loc", ())
        from granstress.model.schema import _ALLOWED_FIELDS

        allowed = _ALLOWED_FIELDS.get(str(loc[0]) if loc else "", "")
        return f"unknown field (allowed: {allowed})" if allowed else "unknown field"
    if kind.startswith("int_"):
        return "must be an integer" + got
    if kind == "finite_number":
        return "must be a finite number (no NaN or inf)" + got
    if kind.startswith("float_"):
        if isinstance(value, int) and not isinstance(value, bool):
            return "number out of range" + got
        return "must be a number" + got
    if kind.startswith("bool_"):
        return "must be true or false" + got
    if kind.startswith("string_"):
        return "must be a string" + got
    if kind.startswith("list_"):
        return "must be a list" + got
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return "must be an object" + got
    return str(err.get("msg", "invalid value"))


# ---------------------------------------------------------------------- checks
def _check_length(field: str, seq: list, d: int, what: str = "length") -> None:
    if len(seq) != d:
        raise _fail(field, f"must have {what} {d} (dimension {d}), got {len(seq)}")


def _check_lattice(doc: _ArrayDoc) -> tuple[np.ndarray, float]:
    """The lattice as a ``(d, d)`` array and its length scale ``|det|^(1/d)``."""
    d = doc.dimension
    if len(doc.lattice) != d:
        raise _fail(
            "lattice", f"must have {d} lattice vectors (dimension {d}), got {len(doc.lattice)}"
        )
    for i, row in enumerate(doc.lattice):
        _check_length(f"lattice[{i}]", row, d)
    lattice = np.array(doc.lattice, dtype=float)
    sv = np.linalg.svd(lattice, compute_uv=False)
    if not np.all(np.isfinite(sv)):
        raise _fail("lattice", "entries are too large")
    if sv[0] == 0 or sv[-1] <= 1e-12 * sv[0]:
        raise _fail("lattice", "lattice vectors are linearly dependent (singular lattice)")
    return lattice, float(np.prod(sv)) ** (1.0 / d)


def _check_grains(doc: _ArrayDoc) -> dict[str, int]:
    """Grain name -> index, after checking names, centres and the optional fields."""
    d = doc.dimension
    if not doc.grains:
        raise _fail("grains", "at least one grain is required")
    index: dict[str, int] = {}
    for i, grain in enumerate(doc.grains):
        if grain.name == "":
            raise _fail(f"grains[{i}].name", "must be a non-empty string")
        if grain.name in index:
            raise _fail(
                f"grains[{i}].name",
                f"duplicate grain name {_quote(grain.name)} (also grains[{index[grain.name]}])",
            )
        index[grain.name] = i
        _check_length(f"grains[{i}].center", grain.center, d)
        if grain.radius is not None and not grain.radius > 0:
            raise _fail(f"grains[{i}].radius", f"must be positive, got {_describe(grain.radius)}")
    return index


def _unit_normal(at: str, normal: list[float]) -> np.ndarray:
    """The normal of one contact, normalised; zero and overflowing normals are errors."""
    nrm = np.array(normal, dtype=float)
    norm = float(np.linalg.norm(nrm))
    if not math.isfinite(norm):
        raise _fail(f"{at}.normal", "entries are too large")
    if norm <= ZERO_NORMAL:
        raise _fail(f"{at}.normal", "must not be the zero vector")
    return nrm / norm


def _check_force(at: str, con: _ContactDoc, d: int) -> None:
    """The optional measured force: a number (frictionless) or a d-vector (friction)."""
    if con.force is None:
        return
    if con.friction:
        if not isinstance(con.force, list):
            raise _fail(f"{at}.force", f"must be {d} numbers (a frictional contact)")
        _check_length(f"{at}.force", con.force, d)
    elif isinstance(con.force, list):
        raise _fail(f"{at}.force", "must be one number phi (a frictionless contact)")


def _check_stiffness(at: str, con: _ContactDoc) -> None:
    """The optional stiffness: ``k_n``, or ``[k_n, k_t]`` for a rough contact."""
    if con.stiffness is None:
        return
    if isinstance(con.stiffness, list):
        if not con.friction:
            raise _fail(f"{at}.stiffness", "must be one number k_n (a frictionless contact)")
        _check_length(f"{at}.stiffness", con.stiffness, 2, "length")


def _check_contact(
    at: str, con: _ContactDoc, index: Mapping[str, int], d: int
) -> tuple[int, int, np.ndarray]:
    """Grain indices ``(g, h)`` and unit normal ``(d,)`` of one contact, after its checks."""
    if len(con.between) != 2:
        raise _fail(f"{at}.between", f"must name exactly 2 grains [g, h], got {len(con.between)}")
    gh = []
    for side, name in enumerate(con.between):
        if name not in index:
            raise _fail(f"{at}.between[{side}]", f"unknown grain {_quote(name)}")
        gh.append(index[name])
    _check_length(f"{at}.offset", con.offset, d)
    for j, v in enumerate(con.offset):
        if abs(v) > MAX_OFFSET:
            raise _fail(f"{at}.offset[{j}]", f"out of range (|n| <= {MAX_OFFSET}), got {v}")
    _check_length(f"{at}.point", con.point, d)
    _check_length(f"{at}.normal", con.normal, d)
    normal = _unit_normal(at, con.normal)
    g, h = gh
    if g == h and not any(con.offset):
        raise _fail(
            f"{at}.offset",
            f"grain {_quote(con.between[0])} cannot touch itself in its own cell (offset 0)",
        )
    _check_force(at, con, d)
    _check_stiffness(at, con)
    return g, h, normal


def _check_listed_once(
    contacts: list[_ContactDoc], between: np.ndarray, lattice: np.ndarray, scale: float
) -> None:
    """No contact is listed twice, including from the other side.

    ``(g, h, n, p)`` and ``(h, g, -n, p - n @ lattice)`` are the same contact; two
    entries with the same grains and offset and points closer than
    ``GEOMETRY_RTOL * scale`` are a repetition.
    """
    seen: dict[tuple, list[tuple[int, np.ndarray]]] = {}
    for c, con in enumerate(contacts):
        g, h = int(between[c, 0]), int(between[c, 1])
        off = tuple(con.offset)
        point = np.array(con.point, dtype=float)
        neg = tuple(-v for v in off)
        if (h, g, neg) < (g, h, off):
            key = (h, g, neg)
            point = point - np.array(off, dtype=float) @ lattice
        else:
            key = (g, h, off)
        for other, p in seen.get(key, []):
            if np.linalg.norm(point - p) <= GEOMETRY_RTOL * scale:
                raise _fail(
                    f"contacts[{c}]",
                    f"same contact as contacts[{other}] (same grains, offset and point; "
                    "each contact is listed once)",
                )
        seen.setdefault(key, []).append((c, point))


def _build(doc: _ArrayDoc) -> PeriodicArray:
    """Consistency checks with exact field paths, then the model."""
    d = doc.dimension
    if d not in (2, 3):
        raise _fail("dimension", f"must be 2 or 3, got {_describe(d)}")
    lattice, scale = _check_lattice(doc)
    index = _check_grains(doc)
    if not doc.contacts:
        raise _fail("contacts", "at least one contact is required")
    C = len(doc.contacts)
    between = np.empty((C, 2), dtype=np.int64)
    normals = np.empty((C, d))
    for c, con in enumerate(doc.contacts):
        g, h, normals[c] = _check_contact(f"contacts[{c}]", con, index, d)
        between[c] = (g, h)
    _check_listed_once(doc.contacts, between, lattice, scale)
    radii = None
    if any(g.radius is not None for g in doc.grains):
        radii = np.array([np.nan if g.radius is None else g.radius for g in doc.grains])
    source_ids = None
    if any(g.source_id is not None for g in doc.grains):
        source_ids = tuple(g.source_id for g in doc.grains)
    forces = None
    if any(con.force is not None for con in doc.contacts):
        if not any(con.friction for con in doc.contacts):
            forces = np.array([np.nan if con.force is None else con.force for con in doc.contacts])
        else:
            forces = np.full((C, d), np.nan)
            for c, con in enumerate(doc.contacts):
                if con.force is None:
                    continue
                forces[c] = con.force if con.friction else con.force * normals[c]
    stiffness = None
    if any(con.stiffness is not None for con in doc.contacts):
        stiffness = np.empty((C, 2))
        for c, con in enumerate(doc.contacts):
            if con.stiffness is None:
                raise _fail(
                    f"contacts[{c}].stiffness",
                    "required field is missing (other contacts have one: give every "
                    "contact a stiffness, or none)",
                )
            k = con.stiffness
            stiffness[c] = k if isinstance(k, list) else (k, k)
    interaction = None
    if doc.interaction is not None:
        it = doc.interaction
        interaction = Interaction(it.law, it.exponent, it.energy_scale, it.tangential_ratio)
    try:
        return PeriodicArray(
            lattice=lattice,
            names=tuple(g.name for g in doc.grains),
            centers=np.array([g.center for g in doc.grains], dtype=float).reshape(-1, d),
            between=between,
            offsets=np.array([con.offset for con in doc.contacts], dtype=np.int64),
            points=np.array([con.point for con in doc.contacts], dtype=float),
            normals=normals,
            friction=np.array([con.friction for con in doc.contacts], dtype=bool),
            description=doc.description,
            radii=radii,
            source_ids=source_ids,
            forces=forces,
            stiffness=stiffness,
            interaction=interaction,
        )
    except InputError as exc:  # the model's own (coarser) checks
        raise _fail(exc.field, exc.message) from exc


# ---------------------------------------------------------------------- reading
def _guard(fn: Callable[[], _T]) -> _T:
    """Run a reading step; anything but an InputError becomes ``InputError("file", ...)``."""
    try:
        return fn()
    except InputError:
        raise
    except RecursionError as exc:
        raise _fail("file", "nested too deeply") from exc
    except Exception as exc:
        raise _fail("file", f"could not be read ({type(exc).__name__}: {exc})") from exc


def _from_dict(data: object) -> PeriodicArray:
    if not isinstance(data, Mapping):
        raise _fail("file", f"the top level must be an object, got {_describe(data)}")
    from pydantic import ValidationError

    from granstress.model.schema import _ArrayDoc

    try:
        doc = _ArrayDoc.model_validate(dict(data))
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        first = errors[0] if errors else {"loc": (), "msg": str(exc)}
        raise _fail(*_located_message(first)) from None
    return _build(doc)


#: Fields that take one of several types, and what they must be.
_UNION_FIELDS = {
    "force": "must be a number (frictionless contact) or d numbers (frictional contact)",
    "source_id": "must be a string or an integer",
    "stiffness": "must be a number k_n or, for a rough contact, the pair [k_n, k_t]",
}


def _located_message(err: Mapping[str, Any]) -> tuple[str, str]:
    """Field path and message of one pydantic error.

    For a field of several types pydantic adds the type tried to the location
    (``force.float``); the tag is dropped, and an error on the field itself says
    which types it takes.
    """
    loc = tuple(err.get("loc", ()))
    for i, part in enumerate(loc[:-1]):
        if part in _UNION_FIELDS and isinstance(loc[i + 1], str):
            loc = loc[: i + 1] + loc[i + 2 :]
            if len(loc) == i + 1:
                return _path(loc), f"{_UNION_FIELDS[part]}, got {_describe(err.get('input'))}"
            break
    return _path(loc), _schema_message(err)


def array_from_dict(data: Mapping[str, Any]) -> PeriodicArray:
    """Validate a parsed document and build the array.

    Parameters
    ----------
    data : mapping
        A document as produced by :func:`json.loads` (or :func:`array_to_dict`):
        plain ``list``, ``int``, ``float``, ``bool`` and ``str`` values. Tuples and
        numpy arrays are not accepted (strict schema).

    Returns
    -------
    PeriodicArray
        The validated array.

    Raises
    ------
    InputError
        On the first problem found, with the field's index path.
    """
    return _guard(lambda: _from_dict(data))


class _DuplicateKeyError(Exception):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKeyError(key)
        out[key] = value
    return out


def _parse(text: str | bytes, fmt: str) -> object:
    if isinstance(text, bytes | bytearray):
        try:
            text = bytes(text).decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise _fail("file", f"not valid UTF-8 text (byte {exc.start})") from None
    elif text.startswith("\ufeff"):
        text = text[1:]
    if fmt == "json":
        try:
            return json.loads(text, object_pairs_hook=_no_duplicates)
        except json.JSONDecodeError as exc:
            raise _fail(
                "file", f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
            ) from None
        except _DuplicateKeyError as exc:
            raise _fail("file", f"duplicate key {_quote(exc.key)} in a JSON object") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _fail("file", f"not valid TOML ({exc})") from None


def loads_array(text: str | bytes, fmt: str = "json") -> PeriodicArray:
    """Parse and validate an array document.

    Parameters
    ----------
    text : str or bytes
        The document (bytes are decoded as UTF-8).
    fmt : {"json", "toml"}
        Its format.

    Returns
    -------
    PeriodicArray
        The validated array.

    Raises
    ------
    InputError
        On unparsable text or the first problem found in the document.
    """
    if fmt not in FORMATS:
        raise _fail("format", f"must be one of {', '.join(FORMATS)}, got {_describe(fmt)}")
    return _guard(lambda: _from_dict(_parse(text, fmt)))


def _format_of(path: Path) -> str:
    return "toml" if path.suffix.lower() == ".toml" else "json"


def load_array(path: str | os.PathLike[str], fmt: str | None = None) -> PeriodicArray:
    """Read an array file.

    Parameters
    ----------
    path : str or path-like
        The file; ``"-"`` reads standard input.
    fmt : {"json", "toml"}, optional
        Format; by default TOML for a ``.toml`` suffix and JSON otherwise (JSON for
        standard input).

    Returns
    -------
    PeriodicArray
        The validated array.

    Raises
    ------
    InputError
        ``file: cannot read ...`` when the file cannot be read, otherwise as
        :func:`loads_array`.
    """
    shown = os.fspath(path)

    def read() -> tuple[bytes | str, str]:
        if shown == "-":
            stream = getattr(sys.stdin, "buffer", sys.stdin)
            return stream.read(), fmt or "json"
        p = Path(path)
        try:
            return p.read_bytes(), fmt or _format_of(p)
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            raise _fail("file", f"cannot read {shown!r}: {reason}") from None

    raw, kind = _guard(read)
    return loads_array(raw, kind)
