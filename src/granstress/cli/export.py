"""``granstress export FILE --format lammps-data|vtk -o OUT``: an array back out.

``lammps-data`` writes a LAMMPS data file of ``atom_style sphere`` (the array needs
grain radii: an imported or generated sphere packing); ``vtk`` writes the contact
network for ParaView or OVITO: grains as points with their radius, contacts as
lines with their measured normal force (``.vtu`` XML, or ``.vtk`` legacy).
The format follows the suffix of OUT when ``--format`` is not given.
"""

from __future__ import annotations

import argparse

from granstress.cli.output import Outputs, check_output_path, write_stdout
from granstress.core.errors import InputError
from granstress.model.io import load_array
from granstress.model.packings.export import packing_vtk, write_lammps_data

__all__ = ["EXPORT_FORMATS", "register", "run"]

#: Export formats and the suffixes of their files.
EXPORT_FORMATS = {"lammps-data": (".data", ".lmp"), "vtk": (".vtu", ".vtk")}


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``export`` sub-command.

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
        "export",
        help="write an array as a LAMMPS data file or a VTK contact network",
        description="Write an array (JSON) as a LAMMPS data file (atom_style sphere) or "
        "as a VTK file of its contact network (grains as points with their radius, "
        "contacts as lines with their force) for ParaView or OVITO.",
    )
    p.add_argument(
        "file",
        metavar="FILE",
        help="array file (JSON, or TOML with a .toml suffix); '-' reads JSON from standard input",
    )
    p.add_argument(
        "--format",
        choices=tuple(EXPORT_FORMATS),
        default=None,
        help="lammps-data (.data, .lmp) or vtk (.vtu, .vtk); default from the suffix of OUT",
    )
    p.add_argument("-o", "--output", metavar="OUT", required=True, help="the file to write")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``granstress export``."""
    suffixes = tuple(s for group in EXPORT_FORMATS.values() for s in group)
    fmt = args.format
    if fmt is not None:
        suffixes = EXPORT_FORMATS[fmt]
    out = check_output_path(args.output, "-o", suffixes, (args.file,))
    if fmt is None:
        fmt = next(f for f, sx in EXPORT_FORMATS.items() if out.suffix.lower() in sx)
    array = load_array(args.file)
    if fmt == "lammps-data" and array.radii is None:
        raise InputError(
            "radius", "the array has no grain radii (lammps-data writes spheres: import a packing)"
        )
    summary: dict = {}
    with Outputs() as outputs:

        def write(tmp) -> None:
            if fmt == "vtk":
                summary.update(packing_vtk(array, tmp))
            else:
                summary.update(write_lammps_data(array, tmp))

        outputs.stage(out, write, "-o", (args.file,))
        if fmt == "vtk":
            text = (
                f"{summary['grains']} grains ({summary['points'] - summary['grains']} image "
                f"points), {summary['segments']} contacts written to {args.output}"
            )
        else:
            text = f"{summary['atoms']} atoms written to {args.output}"
        write_stdout(text + "\n")
        outputs.commit()
    return 0
