"""``granstress import FILE -o OUT.json [--json] [options]``: a real packing as an array.

Reads a LAMMPS text dump, a LAMMPS data file (``atom_style sphere``), a HOOMD GSD
file or a plain table (:mod:`granstress.model.packings.importing`), finds the contacts
(or reads them, with their forces, from a LAMMPS ``dump local`` file), removes the
rattlers and writes the array (the contract's JSON, with ``radius``,
``source_id`` and ``force``). ``--json`` prints the counts; with measured forces it
adds how well they balance (``force_balance_residual``) and how far they are from the
self-stresses of the backbone (``force_outside_self_stresses``, computed by
:func:`granstress.periodic.forces.measured_forces`).
"""

from __future__ import annotations

import argparse

import numpy as np

from granstress.cli.common import (
    Outputs,
    check_output_path,
    option_type,
    parse_float,
    parse_int,
    write_stdout,
)
from granstress.core.errors import InputError
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.compliance import Interaction, stiffness_source, with_interaction
from granstress.model.io import dumps_array, write_array
from granstress.model.packings.importing import FORMATS, import_packing

__all__ = ["force_outside_self_stresses", "register", "run"]

#: Arrays with more contacts than this are written as compact JSON (one line).
COMPACT_CONTACTS = 20000


def force_outside_self_stresses(array: PeriodicArray) -> float | None:
    """The measured forces' part outside the self-stress space, ``|x - P x| / |x|``
    (:func:`granstress.periodic.forces.measured_forces`, the one path for measured
    forces, as in ``analyze --json``); None without forces on every contact or when
    every force is zero (nothing to compare)."""
    from granstress.periodic.forces import measured_forces

    if array.forces is None or np.isnan(array.force_vectors).any():
        return None
    try:
        return float(measured_forces(array).outside_self_stresses)
    except InputError:  # every force zero
        return None


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``import`` sub-command.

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
        "import",
        help="a packing from LAMMPS, HOOMD or a table as an array (contacts, rattlers, forces)",
        description="Read a periodic sphere or disk packing (LAMMPS text dump or data "
        "file, HOOMD GSD, plain table), find its contacts or read them with their forces "
        "from a LAMMPS dump local file, remove the rattlers and write the array as JSON.",
    )
    p.add_argument("file", metavar="FILE", help="the packing file (gzip-compressed text too)")
    p.add_argument(
        "-o", "--output", metavar="OUT.json", default=None, help="write the array here (JSON)"
    )
    p.add_argument("--json", action="store_true", help="print the counts as JSON")
    p.add_argument(
        "--format",
        choices=FORMATS,
        default=None,
        help="the file's format (default: from the suffix, else from the contents)",
    )
    p.add_argument(
        "--frame",
        type=option_type(parse_int),
        default=None,
        metavar="K",
        help="frame of a dump or GSD file: 0 the first, negative from the end (default -1, "
        "the last)",
    )
    p.add_argument(
        "--box",
        nargs="+",
        type=option_type(parse_float),
        default=None,
        metavar="L",
        help="box of a table: d lengths (Lx Ly [Lz]) or the d x d cell vectors, row by row",
    )
    p.add_argument(
        "--dimension",
        type=int,
        choices=(2, 3),
        default=None,
        help="2 or 3 (default: 2 when every z is equal, as 2D LAMMPS and HOOMD files write z = 0)",
    )
    p.add_argument(
        "--gap",
        type=option_type(parse_float, low=0.0),
        default=0.0,
        metavar="X",
        help="pairs closer than the sum of their radii plus X touch (default 0)",
    )
    p.add_argument(
        "--contacts",
        metavar="FILE",
        default=None,
        help="LAMMPS dump local file of patom1 patom2 dist fx fy fz: the contacts and "
        "their measured forces",
    )
    p.add_argument(
        "--friction",
        action="store_true",
        help="perfectly rough grains (d force unknowns per contact; rattlers: fewer than 2 "
        "contacts)",
    )
    p.add_argument(
        "--keep-rattlers",
        action="store_true",
        help="keep every grain (no rattler removal)",
    )
    p.add_argument(
        "--law",
        choices=("harmonic", "hertz"),
        default=None,
        help="attach this pair law U = (eps/a)(1 - r/s)^a and the contact stiffnesses it "
        "gives from the radii and overlaps (docs/elastic.md)",
    )
    p.add_argument(
        "--energy-scale",
        type=option_type(parse_float, positive=True),
        default=1.0,
        metavar="E",
        help="energy scale eps of --law (default 1)",
    )
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``granstress import``."""
    if args.output is None and not args.json:
        raise InputError("-o", "give the output file (-o OUT.json), or --json for the counts")
    inputs = (args.file, args.contacts)
    out_path = None
    if args.output is not None:
        out_path = check_output_path(args.output, "-o", (".json",), inputs, devices=True)
    result = import_packing(
        args.file,
        args.format,
        frame=args.frame,
        box=args.box,
        dimension=args.dimension,
        gap=args.gap,
        contacts=args.contacts,
        friction=args.friction,
        keep_rattlers=args.keep_rattlers,
    )
    array = result.array
    if args.law is not None:
        array = with_interaction(array, Interaction(args.law, energy_scale=args.energy_scale))
    report = result.to_dict()
    report["stiffness_source"] = stiffness_source(array)
    if result.array.forces is not None:
        report["force_outside_self_stresses"] = force_outside_self_stresses(result.array)
    with Outputs() as outputs:
        if out_path is not None:
            outputs.stage(out_path, lambda tmp: _write(array, tmp), "-o", inputs)
        if args.json:
            write_stdout(dumps(report) + "\n")
        else:
            write_stdout(_summary(report, args.output) + "\n")
        outputs.commit()
    return 0


def _write(array: PeriodicArray, path) -> None:
    """The array as JSON: indented, or compact and streamed above ``COMPACT_CONTACTS``."""
    with open(path, "w", encoding="utf-8") as fh:
        if array.n_contacts > COMPACT_CONTACTS:
            write_array(array, fh)
        else:
            fh.write(dumps_array(array, indent=2))
        fh.write("\n")


def _summary(report: dict, output: str | None) -> str:
    lines = [
        f"{report['grains']} grains ({report['rattlers']} rattlers removed), "
        f"{report['contacts']} contacts, {report['dimension']}D, "
        f"mean coordination {report['mean_coordination']:.4g}",
        f"isostatic contacts {report['isostatic_contacts']}, excess {report['excess_contacts']}",
    ]
    if "force_balance_residual" in report:
        lines.append(
            f"measured forces: balance residual {report['force_balance_residual']:.3g}, "
            f"outside the self-stresses {report['force_outside_self_stresses']:.3g}"
        )
    if output is not None:
        lines.append(f"written to {output}")
    return "\n".join(lines)
