"""``granstress import FILE -o OUT.json [--json] [options]``: a real packing as an array.

Reads a LAMMPS text dump, a LAMMPS data file (``atom_style sphere``), a HOOMD GSD
file or a plain table (:mod:`granstress.model.packings.importing`), finds the contacts
(or reads them, with their forces, from a LAMMPS ``dump local`` file), removes the
rattlers and writes the array (the contract's JSON, with ``radius``,
``source_id`` and ``force``). ``--json`` prints the counts; with measured forces it
adds how well they balance (``force_balance_residual``) and how far they are from the
self-stresses of the backbone (``force_outside_self_stresses``,
:func:`force_outside_self_stresses`).
"""

from __future__ import annotations

import argparse

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from granstress.cli.common import (
    Outputs,
    check_output_path,
    option_type,
    parse_float,
    parse_int,
    write_stdout,
)
from granstress.core.errors import InputError
from granstress.core.linalg import RANK_RTOL, subspaces
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.compliance import Interaction, stiffness_source, with_interaction
from granstress.model.io import dumps_array, write_array
from granstress.model.packings.importing import FORMATS, import_packing
from granstress.periodic.equilibrium import EquilibriumOperator

__all__ = ["force_outside_self_stresses", "measured_unknowns", "register", "run"]

#: Cells with at most this many unknowns get the self-stress basis from a dense SVD.
DENSE_UNKNOWNS = 400

#: Arrays with more contacts than this are written as compact JSON (one line).
COMPACT_CONTACTS = 20000


def measured_unknowns(array: PeriodicArray) -> np.ndarray | None:
    """The measured forces as a vector of unknowns (column order of E), or None.

    ``phi`` for a frictionless contact, the d components of ``f`` for a rough one;
    None without forces or when some contact has none.
    """
    if array.forces is None:
        return None
    f = array.force_vectors
    if np.isnan(f).any():
        return None
    phi = array.normal_forces
    if array.friction.all():
        return f.reshape(-1)
    if not array.friction.any():
        return np.asarray(phi, dtype=float)
    return np.concatenate(
        [f[c] if array.friction[c] else phi[c : c + 1] for c in range(array.n_contacts)]
    )


def force_outside_self_stresses(array: PeriodicArray, rtol: float = RANK_RTOL) -> float | None:
    """Relative norm of the part of the measured forces outside the self-stress space.

    The self-stresses are the null space of E(0) (periodic force states with no
    load). Balanced forces lie in it, so the value is 0 up to round-off; it is
    ``|x - P x| / |x|`` with ``P`` the projection onto the null space.

    Small cells (at most ``DENSE_UNKNOWNS`` unknowns) take the self-stress basis of a
    dense SVD with the rank tolerance ``rtol``; larger ones project onto the row
    space of E(0) with a sparse solve (the d force rows of grain 0 dropped, which
    removes the translations and leaves the row space unchanged), or sparse least
    squares when that system is singular.

    Parameters
    ----------
    array : PeriodicArray
        An array with measured forces.
    rtol : float
        Rank tolerance of the dense path.

    Returns
    -------
    float or None
        None without forces.
    """
    x = measured_unknowns(array)
    if x is None:
        return None
    norm = float(np.linalg.norm(x))
    if norm == 0.0:
        return 0.0
    op = EquilibriumOperator(array)
    if array.n_unknowns <= DENSE_UNKNOWNS:
        null = subspaces(op.matrix(None, sparse=False), "E(0)", rtol).right_null
        outside = x - null @ (null.T @ x)
        return float(np.linalg.norm(outside)) / norm
    E = sp.csr_array(op.matrix(None, sparse=True))
    d = array.dimension
    Er = E[d:, :]
    A = (Er @ Er.T).tocsc()
    b = Er @ x
    try:
        with np.errstate(all="ignore"):
            z = spla.splu(A).solve(b)
        row = Er.T @ z
        ok = np.all(np.isfinite(row)) and np.linalg.norm(Er @ (x - row)) <= 1e-8 * max(
            float(np.linalg.norm(b)), 1e-300
        )
    except RuntimeError:
        ok = False
    if not ok:
        z = spla.lsqr(Er.T, x, atol=1e-14, btol=1e-14, iter_lim=20 * A.shape[0])[0]
        row = Er.T @ z
    return float(np.linalg.norm(row)) / norm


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
