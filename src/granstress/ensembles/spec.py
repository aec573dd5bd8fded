"""The ensemble spec: a TOML file of ``[[family]]`` tables, validated strictly.

Example::

    [[family]]
    name = "tri"
    kind = "perturbed-supercell"
    array = "triangular"              # a built-in lattice or an array file
    array_params = { seed = 2 }       # parameters of the built-in generator
    supercells = [[5, 5], [10, 10]]   # diagonals of the supercells
    amplitudes = [0.02, 0.1]          # disorder per grain, primitive cell lengths
    realisations = 8
    seed = 1

    [[family]]
    name = "jam"
    kind = "jammed"
    dimension = 2
    grains = [64, 128]
    pressures = [1e-3]
    law = "harmonic"
    realisations = 4
    seed = 7

Every problem is an :class:`~granstress.core.errors.InputError` naming the field
(``family[0].amplitudes[1]: must be >= 0, got -0.1``), on one line.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import re
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from granstress.core.errors import InputError
from granstress.model import generators
from granstress.model.io import array_to_dict, load_array

#: Version of the canonical spec stored with an ensemble.
SPEC_FORMAT = 1

#: The module the ``jammed`` kind builds its packings with.
JAMMING_MODULE = "granstress.model.packings.jamming"

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


class _Base(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class _Family(_Base):
    name: str
    realisations: int = Field(ge=1, le=1_000_000)
    seed: int = Field(default=0, ge=0, lt=2**63)

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not _NAME.fullmatch(v):
            raise ValueError("must be 1-64 letters, digits, '_', '.', '-' (starting alnum)")
        return v


class PerturbedSupercell(_Family):
    """A lattice (built-in or file) on supercells, disordered at several amplitudes.

    Attributes
    ----------
    array : str
        A built-in lattice name (``granstress lattice --list``) or an array file.
    array_params : dict
        Parameters of the built-in generator (not allowed with a file).
    supercells : list of list of int
        Diagonals of the supercells (d positive integers each).
    amplitudes : list of float
        Disorder amplitudes per grain, in primitive cell lengths, in [0, 0.5).
    """

    kind: Literal["perturbed-supercell"]
    array: str
    array_params: dict[str, Any] = Field(default_factory=dict)
    supercells: list[list[Annotated[int, Field(ge=1, le=100_000)]]] = Field(min_length=1)
    amplitudes: list[Annotated[float, Field(ge=0.0, lt=generators.MAX_DISORDER)]] = Field(
        min_length=1
    )


class Jammed(_Family):
    """Jammed soft-sphere packings (:mod:`granstress.model.packings.jamming`).

    Attributes
    ----------
    dimension : int
        2 or 3.
    grains : list of int
        Numbers of grains.
    pressures : list of float
        Target pressures, in (0, 1).
    law : str
        ``"harmonic"`` or ``"hertz"``.
    """

    kind: Literal["jammed"]
    dimension: Literal[2, 3]
    grains: list[Annotated[int, Field(ge=4, le=1_000_000)]] = Field(min_length=1)
    pressures: list[Annotated[float, Field(gt=0.0, lt=1.0)]] = Field(min_length=1)
    law: Literal["harmonic", "hertz"] = "harmonic"


Family = Annotated[PerturbedSupercell | Jammed, Field(discriminator="kind")]


class _SpecDoc(_Base):
    family: list[Family] = Field(min_length=1)


class Spec:
    """A validated ensemble spec.

    Parameters
    ----------
    families : list of PerturbedSupercell or Jammed
        The families, in the order of the file.
    base : pathlib.Path
        Folder that relative array paths are resolved against.
    files : dict
        Array file path as written in the spec -> SHA-256 of its content (what a
        changed file changes in the canonical spec).
    arrays : dict
        Family name -> its base array read from a file, as a contract document
        (kept with the store, sent to the workers).
    """

    def __init__(
        self,
        families: list[PerturbedSupercell | Jammed],
        base: Path,
        files: dict[str, str],
        arrays: dict[str, dict[str, Any]] | None = None,
    ) -> None:
        self.families = families
        self.base = base
        self.files = files
        self.arrays = dict(arrays or {})

    def family(self, name: str) -> PerturbedSupercell | Jammed:
        """The family called ``name``."""
        for f in self.families:
            if f.name == name:
                return f
        raise InputError("family", f"no family {name!r} in the spec")

    def canonical(self) -> dict[str, Any]:
        """The spec as plain data (what the store keeps and compares).

        Returns
        -------
        dict
            ``{"format", "families": [...], "files": {path: sha256}}``.
        """
        return {
            "format": SPEC_FORMAT,
            "families": [f.model_dump(mode="json") for f in self.families],
            "files": dict(sorted(self.files.items())),
        }

    def digest(self) -> str:
        """SHA-256 of the canonical spec (hex)."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


# ---------------------------------------------------------------------- messages
def _message(err: dict[str, Any]) -> str:
    kind = err.get("type", "")
    value = err.get("input")
    got = f", got {value!r}" if not isinstance(value, dict | list) else ""
    if kind == "missing":
        return "required field is missing"
    if kind == "extra_forbidden":
        return "unknown field"
    if kind == "union_tag_invalid" or kind == "union_tag_not_found":
        return "kind must be 'perturbed-supercell' or 'jammed'" + (
            f", got {err.get('input', {}).get('kind')!r}" if isinstance(value, dict) else ""
        )
    msg = str(err.get("msg", "invalid value"))
    msg = msg.removeprefix("Value error, ")
    return " ".join((msg[0].lower() + msg[1:] + got).split()) if msg else "invalid value"


def _field_of(err: dict[str, Any]) -> str:
    loc = tuple(err.get("loc", ()))
    # family, i, <tag>, field... : drop the tag pydantic adds for tagged unions
    if len(loc) >= 3 and loc[0] == "family" and loc[2] in ("perturbed-supercell", "jammed"):
        loc = loc[:2] + loc[3:]
    if err.get("type", "").startswith("union_tag"):
        loc = (*loc, "kind")
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "spec"


# ---------------------------------------------------------------------- semantics
def _check_family(
    i: int,
    f: PerturbedSupercell | Jammed,
    base: Path,
    files: dict[str, str],
    arrays: dict[str, dict[str, Any]],
) -> None:
    at = f"family[{i}]"
    if isinstance(f, Jammed):
        _distinct(f"{at}.grains", f.grains, "a number of grains", str)
        _distinct(f"{at}.pressures", f.pressures, "a pressure", _printed)
        try:
            mod = importlib.import_module(JAMMING_MODULE)
        except ImportError:
            mod = None
        if mod is None or not hasattr(mod, "jam"):
            raise InputError(f"{at}.kind", f"jammed needs {JAMMING_MODULE}")
        return
    if f.array in generators.GENERATORS:
        d = generators.DIMENSIONS[f.array]
        params = dict(f.array_params)
        try:
            generators.generate(f.array, **params)
        except InputError as exc:
            raise InputError(f"{at}.array_params.{exc.field}", exc.message) from None
        except TypeError as exc:
            raise InputError(f"{at}.array_params", str(exc)) from None
    else:
        path = (base / f.array).resolve()
        if not path.is_file():
            known = ", ".join(generators.GENERATORS)
            raise InputError(
                f"{at}.array", f"{f.array!r} is neither a built-in lattice ({known}) nor a file"
            )
        if f.array_params:
            raise InputError(f"{at}.array_params", "only for a built-in lattice, not a file")
        try:
            arr = load_array(path)
        except InputError as exc:
            raise InputError(f"{at}.array", f"{f.array}: {exc}") from None
        d = arr.dimension
        files[f.array] = hashlib.sha256(path.read_bytes()).hexdigest()
        arrays[f.name] = array_to_dict(arr)
    for j, s in enumerate(f.supercells):
        if len(s) != d:
            raise InputError(
                f"{at}.supercells[{j}]", f"must be {d} integers for a {d}D array, got {len(s)}"
            )
    if len({tuple(s) for s in f.supercells}) != len(f.supercells):
        raise InputError(f"{at}.supercells", "a supercell is listed twice")
    _distinct(f"{at}.amplitudes", f.amplitudes, "an amplitude", _printed)


def _printed(v: float) -> str:
    """A value as it appears in a realisation's id (``%g``, 6 significant digits)."""
    return f"{v:g}"


def _distinct(field: str, values: list[Any], what: str, shown) -> None:
    """Refuse two entries that would name the same realisations."""
    seen: dict[str, int] = {}
    for j, v in enumerate(values):
        key = shown(v)
        if key in seen:
            same = "listed twice" if values[seen[key]] == v else "equal to 6 significant digits"
            raise InputError(
                f"{field}[{j}]",
                f"{what} {v!r} is {same} ([{seen[key]}] is {values[seen[key]]!r}): two entries "
                "would be the same realisations",
            )
        seen[key] = j


def parse_spec(text: str, base: str | Path = ".") -> Spec:
    """Validate the text of a TOML spec.

    Parameters
    ----------
    text : str
        TOML.
    base : str or pathlib.Path
        Folder against which relative array paths are resolved.

    Returns
    -------
    Spec

    Raises
    ------
    InputError
        Naming the field, on one line.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("spec", f"not valid TOML: {' '.join(str(exc).split())}") from None
    if "family" in data and isinstance(data["family"], dict):
        raise InputError("family", "must be a list of [[family]] tables")
    try:
        doc = _SpecDoc.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise InputError(_field_of(err), _message(err)) from None
    names = [f.name for f in doc.family]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise InputError(f"family[{i}].name", f"{n!r} is used by another family")
    base = Path(base)
    files: dict[str, str] = {}
    arrays: dict[str, dict[str, Any]] = {}
    for i, f in enumerate(doc.family):
        _check_family(i, f, base, files, arrays)
    return Spec(list(doc.family), base, files, arrays)


def spec_from_canonical(canonical: dict[str, Any], arrays: dict[str, Any] | None = None) -> Spec:
    """The spec kept with a store (:meth:`Spec.canonical`), without re-reading files.

    Parameters
    ----------
    canonical : dict
        ``Spec.canonical()``.
    arrays : dict, optional
        ``Spec.arrays``.

    Returns
    -------
    Spec
        With the same digest.
    """
    try:
        doc = _SpecDoc.model_validate({"family": canonical["families"]})
    except (KeyError, TypeError, ValidationError) as exc:
        raise InputError(
            "store", f"the stored spec is not valid ({exc.__class__.__name__})"
        ) from None
    return Spec(list(doc.family), Path("."), dict(canonical.get("files", {})), arrays)


def load_spec(path: str | Path) -> Spec:
    """Read and validate a TOML spec file (relative array paths: from its folder).

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    Spec

    Raises
    ------
    InputError
        Field ``spec`` when the file cannot be read, else naming the field.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise InputError("spec", f"cannot read {str(p)!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputError("spec", f"{str(p)!r} is not a text file") from None
    return parse_spec(text, p.parent)
