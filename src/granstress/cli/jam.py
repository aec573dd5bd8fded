"""``granstress jam --dimension D --grains N --pressure P -o OUT.json [options]``.

Generates a jammed packing of soft frictionless disks (D = 2) or spheres (D = 3)
at the pressure P (O'Hern et al. protocol, :func:`granstress.model.packings.jamming.jam`,
which also picks the engine and checks friction) and writes its backbone (rattlers
removed) with the measured normal contact forces, the interaction record and the
law's contact stiffnesses as an array file. ``--engine lammps`` runs the same protocol
in LAMMPS (:mod:`granstress.model.packings.lammps_engine`, the ``lammps`` extra) and,
with ``--friction MU``, makes frictional DEM packings.

The output path is checked before any work (a missing folder, a path under a file,
a folder, a special file system: one line, exit code 2), and so is the request
(:func:`~granstress.model.packings.jamming.check_jam_request`: the pressure floor,
the memory estimate). The search is bounded (``--max-minimisations``,
``--max-seconds``); reaching a bound is a one-line error with what was reached.

Standard output: a short summary, or with ``--json`` the
:meth:`~granstress.model.packings.jamming.JamResult.to_dict` of the result
(``pressure``, ``packing_fraction``, ``grains``, ``rattlers``, ``contacts``,
``excess_contacts``, ...). Progress goes to standard error: a bar on a terminal,
one plain line per minimisation (with an estimate of the time left) for more than
``PLAIN_PROGRESS_GRAINS`` grains otherwise, nothing with ``--no-progress``. The file
is written atomically (mode ``0o666 & ~umask``, as ``import`` writes) after the whole
packing is made: a failure leaves nothing behind.
"""

from __future__ import annotations

import argparse

from granstress.cli.common import (
    Outputs,
    Progress,
    add_no_progress,
    check_output_path,
    parse_float,
    parse_int,
    write_stdout,
)
from granstress.core.serialize import dumps
from granstress.model.packings.jamming import (
    DEFAULT_POLYDISPERSITY,
    ENGINES,
    LAWS,
    MAX_MINIMISATIONS,
    MAX_SECONDS,
    JamResult,
    check_jam_request,
    jam,
    jam_estimate,
)

#: Without a terminal, runs with more grains than this report one line per minimisation.
PLAIN_PROGRESS_GRAINS = 2000


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``jam`` sub-command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction

    Returns
    -------
    argparse.ArgumentParser
    """
    p = subparsers.add_parser(
        "jam",
        help="generate a jammed packing of soft disks or spheres at a given pressure",
        description="Jammed packing of soft frictionless disks/spheres (50:50 bidisperse) "
        "compressed or decompressed to a target pressure and minimised to force balance "
        "at round-off; writes the backbone with its contact forces.",
    )
    p.add_argument("--dimension", type=int, choices=(2, 3), required=True, help="2 or 3")
    p.add_argument("--grains", required=True, metavar="N", help="number of grains")
    p.add_argument(
        "--pressure",
        required=True,
        metavar="P",
        help="target pressure, in units of eps / d_small^D (0 < P < 1)",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT.json", help="array file")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument(
        "--law", choices=tuple(LAWS), default="harmonic", help="force law (default harmonic)"
    )
    p.add_argument(
        "--polydispersity",
        default=str(DEFAULT_POLYDISPERSITY),
        metavar="X",
        help=f"large over small diameter, 1 <= X <= 3 (default {DEFAULT_POLYDISPERSITY})",
    )
    p.add_argument("--seed", default="0", metavar="S", help="random seed (default 0)")
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="numba",
        help="numba (compiled, default), numpy (the same in pure numpy) or lammps "
        "(the granstress[lammps] extra)",
    )
    p.add_argument(
        "--friction",
        default="0",
        metavar="MU",
        help="friction coefficient of a frictional DEM packing (--engine lammps only)",
    )
    p.add_argument(
        "--max-minimisations",
        default=str(MAX_MINIMISATIONS),
        metavar="K",
        help=f"bound of the pressure search: minimisations (default {MAX_MINIMISATIONS})",
    )
    p.add_argument(
        "--max-seconds",
        default=f"{MAX_SECONDS:g}",
        metavar="T",
        help=f"bound of the pressure search: wall-clock seconds (default {MAX_SECONDS:g})",
    )
    add_no_progress(p)
    p.set_defaults(func=run)
    return p


def jam_request(args: argparse.Namespace) -> dict:
    """The options parsed into the arguments of :func:`jam`, checked
    (:func:`check_jam_request`) before any work."""
    req = dict(
        dimension=args.dimension,
        grains=parse_int(args.grains, "--grains", low=2),
        pressure=parse_float(args.pressure, "--pressure", positive=True),
        law=args.law,
        polydispersity=parse_float(args.polydispersity, "--polydispersity", positive=True),
        engine=args.engine,
        friction=parse_float(args.friction, "--friction", low=0.0),
    )
    check_jam_request(**req)
    return req | dict(
        seed=parse_int(args.seed, "--seed", low=0),
        max_minimisations=parse_int(args.max_minimisations, "--max-minimisations", low=1),
        max_seconds=parse_float(args.max_seconds, "--max-seconds", positive=True),
    )


def make_packing(args: argparse.Namespace, progress=None) -> JamResult:
    """Parse the options, check the request and run :func:`jam`."""
    return jam(**jam_request(args), progress=progress)


def summary(result: JamResult, path: str) -> str:
    """A few readable lines about the packing written."""
    r = result
    kind = "disks" if r.dimension == 2 else "spheres"
    return (
        f"granstress jam: {r.grains} {kind} in the backbone ({r.rattlers} rattlers removed), "
        f"{r.contacts} contacts ({r.excess_contacts:+d} over isostatic), written to {path}\n"
        f"  law {r.law}, engine {r.engine}"
        + (f", friction {r.friction:g}" if r.friction else "")
        + f": p = {r.pressure:.4g} (target {r.target_pressure:.4g}), "
        f"phi = {r.packing_fraction:.5f}, force residual {r.residual:.1e}, "
        f"{r.iterations} iterations, {r.seconds:.1f} s\n"
    )


def run(args: argparse.Namespace) -> int:
    """Run ``granstress jam``.

    Returns
    -------
    int
        0 on success (errors are raised as GranstressError).
    """
    target = check_output_path(args.output, "-o", (".json",))
    req = jam_request(args)
    grains = req["grains"]
    with Progress(
        "jam",
        estimate=jam_estimate(args.dimension, grains),
        enabled=not args.no_progress,
        plain=grains > PLAIN_PROGRESS_GRAINS,
        stage="starting",
    ) as progress:
        result = jam(**req, progress=progress)
    from granstress.model.io import dumps_array

    text = dumps_array(result.to_array())
    text = text if text.endswith("\n") else text + "\n"
    report = dumps(result) if args.json else summary(result, args.output)
    with Outputs() as outputs:
        outputs.stage(target, lambda tmp: tmp.write_text(text), "-o")
        write_stdout(report if report.endswith("\n") else report + "\n")
        outputs.commit()
    return 0
