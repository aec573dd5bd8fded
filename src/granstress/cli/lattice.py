"""``granstress lattice NAME [--seed S] [--param KEY=VALUE ...] [--KEY VALUE ...]``.

``--supercell n m [l]`` repeats the array on the diagonal supercell; ``--disorder A
--disorder-seed S`` then moves every grain and contact independently
(:func:`granstress.model.generators.disordered_supercell`, amplitude per grain in
units of the primitive cell's length).

Prints the array built by :func:`granstress.model.generators.generate` as JSON (the
contract format) on standard output; ``granstress lattice --list`` lists the
arrays and their parameters. Parameters are given either as ``--param key=value``
(repeatable) or as named options (``--normal-tilt 0.2``, ``--c 0.1,0.05``).
Values are parsed strictly: a float must be a finite number, a vector is ``d``
comma-separated numbers, a matrix is rows separated by ``;`` (or JSON). A bad value
raises :class:`~granstress.core.errors.InputError` naming the option (exit code 2).
"""

from __future__ import annotations

import argparse
import json
import re
from typing import Any

from granstress.cli.common import parse_float, parse_int, parse_ints, write_stdout
from granstress.core.errors import InputError
from granstress.model.generators import (
    DIMENSIONS,
    GENERATORS,
    MAX_DISORDER,
    PARAMETERS,
    Parameter,
    disordered_supercell,
    generate,
    supercell_matrix,
)
from granstress.model.io import dumps_array

#: Every parameter name that some generator accepts (named options), seed excluded.
_NAMED = sorted({p.name for ps in PARAMETERS.values() for p in ps} - {"seed"})


def _opt(name: str) -> str:
    return "--" + name.replace("_", "-")


def parse_value(spec: Parameter, text: str, dimension: int, where: str) -> Any:
    """Parse the text of one parameter value strictly.

    Parameters
    ----------
    spec : Parameter
        The parameter's description.
    text : str
        Its text on the command line.
    dimension : int
        Space dimension of the array (length of vectors, size of matrices).
    where : str
        Name of the option, used in error messages.

    Returns
    -------
    object
        float, int, tuple of floats or tuple of tuples of floats.

    Raises
    ------
    InputError
        Naming ``where``.
    """
    text = text.strip()
    if spec.kind == "float":
        v = parse_float(text, where)
        if spec.minimum is not None and v < spec.minimum:
            raise InputError(where, f"must be >= {spec.minimum}, got {text}")
        if spec.maximum is not None and v >= spec.maximum:
            raise InputError(where, f"must be < {spec.maximum}, got {text}")
        return v
    if spec.kind == "int":
        if not re.fullmatch(r"[-+]?\d+", text):
            raise InputError(where, f"must be an integer, got {text!r}")
        v = parse_int(text, where)
        if spec.minimum is not None and v < spec.minimum:
            raise InputError(where, f"must be >= {int(spec.minimum)}, got {text}")
        return v
    if spec.kind == "vector":
        if text.startswith("["):
            try:
                items = json.loads(text)
            except json.JSONDecodeError:
                raise InputError(where, f"is not valid JSON: {text!r}") from None
            if not isinstance(items, list):
                raise InputError(where, f"must be {dimension} numbers")
            parts = [str(x) for x in items]
        else:
            parts = [x for x in text.split(",")]
        if len(parts) != dimension:
            raise InputError(
                where, f"must be {dimension} comma-separated numbers, got {len(parts)}"
            )
        return tuple(parse_float(x, where) for x in parts)
    if spec.kind == "matrix":
        if text.startswith("["):
            try:
                rows = json.loads(text)
            except json.JSONDecodeError:
                raise InputError(where, f"is not valid JSON: {text!r}") from None
            if not isinstance(rows, list) or not all(isinstance(r, list) for r in rows):
                raise InputError(where, f"must be a {dimension} x {dimension} matrix")
            rows_t = [[str(x) for x in r] for r in rows]
        else:
            rows_t = [r.split(",") for r in text.split(";")]
        if len(rows_t) != dimension or any(len(r) != dimension for r in rows_t):
            raise InputError(
                where, f"must be {dimension} rows of {dimension} numbers ('1,0,0;0,1,0;0,0,1')"
            )
        return tuple(tuple(parse_float(x, where) for x in r) for r in rows_t)
    raise InputError(where, f"unsupported parameter kind {spec.kind!r}")  # pragma: no cover


def _first_line(fn) -> str:
    doc = (fn.__doc__ or "").strip().splitlines()
    return doc[0] if doc else ""


def listing() -> str:
    """Text of ``granstress lattice --list``."""
    lines = []
    for name, fn in GENERATORS.items():
        lines.append(f"{name} (d = {DIMENSIONS[name]}): {_first_line(fn)}")
        for p in PARAMETERS[name]:
            opt = "--seed" if p.name == "seed" else _opt(p.name)
            default = "unset" if p.default is None else json.dumps(p.default)
            default = default.replace("[", "").replace("]", "").replace(" ", "")
            lines.append(f"    {opt} ({p.kind}, default {default}): {p.help}")
    return "\n".join(lines)


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``lattice`` sub-command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The object returned by ``ArgumentParser.add_subparsers``.

    Returns
    -------
    argparse.ArgumentParser
        The new sub-parser.
    """
    p = subparsers.add_parser(
        "lattice",
        help="write a built-in periodic array of the paper as JSON",
        description="Build one of the periodic arrays of Ball & Grinev (or a counting "
        "edge case) and print it as JSON. Random perturbations need --seed; without "
        "it the regular array is built. 'granstress lattice --list' shows the arrays "
        "and their parameters.",
    )
    p.add_argument("name", nargs="?", metavar="NAME", help="array name (see --list)")
    p.add_argument("--list", action="store_true", help="list the arrays and their parameters")
    p.add_argument("--seed", default=None, help="random seed (non-negative integer)")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a generator parameter (repeatable), e.g. --param normal_tilt=0.2",
    )
    p.add_argument("--compact", action="store_true", help="JSON on one line")
    p.add_argument(
        "--supercell",
        nargs="+",
        default=None,
        metavar="N",
        help="repeat the array on the diagonal supercell n m [l] (d positive integers)",
    )
    p.add_argument(
        "--disorder",
        default=None,
        metavar="A",
        help="move every grain and contact independently by A per grain (in primitive "
        f"cell lengths, 0 <= A < {MAX_DISORDER}); needs --disorder-seed",
    )
    p.add_argument(
        "--disorder-seed",
        default=None,
        metavar="S",
        help="random seed of the disorder (non-negative integer)",
    )
    helps = {q.name: q.help for ps in PARAMETERS.values() for q in ps}
    for name in _NAMED:
        takers = ", ".join(n for n, ps in PARAMETERS.items() if any(q.name == name for q in ps))
        p.add_argument(
            _opt(name),
            dest=f"opt_{name}",
            default=None,
            metavar="VALUE",
            help=f"{helps[name]} [{takers}]",
        )
    p.set_defaults(func=run)
    return p


def collect_parameters(
    args: argparse.Namespace,
) -> tuple[str, dict[str, Any], dict[str, str]]:
    """Generator name, parsed keyword parameters and the option that gave each."""
    name = args.name
    if name is None:
        raise InputError("NAME", "give an array name (granstress lattice --list shows them)")
    if name not in GENERATORS:
        raise InputError("NAME", f"unknown array {name!r}; known: {', '.join(GENERATORS)}")
    specs = {p.name: p for p in PARAMETERS[name]}
    d = DIMENSIONS[name]
    raw: dict[str, tuple[str, str]] = {}  # key -> (text, where)

    def put(key: str, text: str, where: str) -> None:
        if key not in specs:
            raise InputError(
                where, f"not a parameter of {name} (parameters: {', '.join(sorted(specs))})"
            )
        if key in raw:
            raise InputError(where, f"{key} given twice (also as {raw[key][1]})")
        raw[key] = (text, where)

    if args.seed is not None:
        put("seed", args.seed, "--seed")
    for item in args.param:
        if "=" not in item:
            raise InputError("--param", f"must be KEY=VALUE, got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip().replace("-", "_")
        put(key, text, f"--param {key}")
    for key in _NAMED:
        text = getattr(args, f"opt_{key}", None)
        if text is not None:
            put(key, text, _opt(key))
    params = {k: parse_value(specs[k], t, d, where) for k, (t, where) in raw.items()}
    return name, params, {k: where for k, (_t, where) in raw.items()}


def _cell_options(args: argparse.Namespace, d: int) -> tuple[Any, float | None, int | None] | None:
    """(S, amplitude, seed) of ``--supercell``/``--disorder``/``--disorder-seed``, or None."""
    sup, amp, seed = args.supercell, args.disorder, args.disorder_seed
    if sup is None and amp is None and seed is None:
        return None
    if amp is None and seed is not None:
        raise InputError("--disorder-seed", "only with --disorder")
    if sup is None:
        diag = [1] * d
    else:
        if len(sup) != d:
            raise InputError("--supercell", f"needs {d} integers for a {d}D array, got {len(sup)}")
        diag = parse_ints(sup, "--supercell")
    try:
        S = supercell_matrix(diag, d)
    except InputError as exc:
        raise InputError("--supercell", exc.message) from None
    if amp is None:
        return S, None, None
    amplitude = parse_value(
        Parameter("disorder", "float", 0.0, "", 0.0, MAX_DISORDER), amp, d, "--disorder"
    )
    if seed is None:
        raise InputError("--disorder-seed", "needed with --disorder (the disorder is random)")
    s = parse_value(Parameter("seed", "int", None, "", 0), seed, d, "--disorder-seed")
    return S, amplitude, s


def run(args: argparse.Namespace) -> int:
    """Run ``granstress lattice``."""
    if args.list:
        write_stdout(listing() + "\n")
        return 0
    name, params, where = collect_parameters(args)
    cell = _cell_options(args, DIMENSIONS[name])
    try:
        array = generate(name, **params)
    except InputError as exc:
        if exc.field in where:  # name the option rather than the keyword
            raise InputError(where[exc.field], exc.message) from None
        raise
    if cell is not None:
        S, amplitude, seed = cell
        if amplitude is None:
            array = array.supercell(S)
        else:
            array = disordered_supercell(array, S, amplitude, seed)
    text = dumps_array(array, indent=None if args.compact else 2)
    write_stdout(text + "\n")
    return 0
