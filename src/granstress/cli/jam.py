"""``granstress jam --dimension D --grains N --pressure P -o OUT.json [options]``.

Generates a jammed packing of soft frictionless disks (D = 2) or spheres (D = 3)
at the pressure P (O'Hern et al. protocol, :mod:`granstress.model.packings.jamming`)
and writes its backbone (rattlers removed) with the measured normal contact forces
as an array file. ``--engine lammps`` runs the same protocol in LAMMPS
(:mod:`granstress.model.packings.lammps_engine`, the ``lammps`` extra) and, with
``--friction MU``, makes frictional DEM packings.

Standard output: a short summary, or with ``--json`` the
:meth:`~granstress.model.packings.jamming.JamResult.to_dict` of the result
(``pressure``, ``packing_fraction``, ``grains``, ``rattlers``, ``contacts``,
``excess_contacts``, ...). Progress goes to standard error: a rich status line on a
terminal, one plain line per minimisation for more than ``PLAIN_PROGRESS_GRAINS``
grains otherwise, nothing with ``--no-progress``. The file is written atomically
after the whole packing is made: a failure leaves nothing behind.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time
from collections.abc import Iterator
from typing import Any

from granstress.core.errors import InputError
from granstress.core.serialize import dumps
from granstress.model.io import dumps_array
from granstress.model.packings.export import atomic_path
from granstress.model.packings.jamming import (
    DEFAULT_POLYDISPERSITY,
    LAWS,
    JamResult,
    ProgressFn,
    jam,
)

#: Without a terminal, runs with more grains than this report one line per minimisation.
PLAIN_PROGRESS_GRAINS = 2000


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def _nonnegative(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"must be a non-negative number, got {text!r}")
    return v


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
    p.add_argument("--grains", type=int, required=True, metavar="N", help="number of grains")
    p.add_argument(
        "--pressure",
        type=_positive,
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
        type=_positive,
        default=DEFAULT_POLYDISPERSITY,
        metavar="X",
        help=f"large over small diameter, 1 <= X <= 3 (default {DEFAULT_POLYDISPERSITY})",
    )
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument(
        "--engine",
        choices=("numpy", "lammps"),
        default="numpy",
        help="numpy (built in, default) or lammps (the granstress[lammps] extra)",
    )
    p.add_argument(
        "--friction",
        type=_nonnegative,
        default=0.0,
        metavar="MU",
        help="friction coefficient of a frictional DEM packing (--engine lammps only)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress output on stderr")
    p.set_defaults(func=run)
    return p


@contextlib.contextmanager
def progress_reporter(grains: int, enabled: bool = True, stream: Any = None) -> Iterator:
    """A ``progress(stage, fraction)`` callback on standard error (or None).

    A rich status line when the stream is a terminal; one plain line per
    minimisation, with the elapsed time, for more than ``PLAIN_PROGRESS_GRAINS``
    grains; nothing otherwise.
    """
    out = sys.stderr if stream is None else stream
    tty = bool(getattr(out, "isatty", lambda: False)())
    if not enabled or not (tty or grains > PLAIN_PROGRESS_GRAINS):
        yield None
        return
    t0 = time.perf_counter()
    if not tty:

        def plain(stage: str, fraction: float) -> None:
            print(
                f"granstress jam: {stage} ({time.perf_counter() - t0:.1f} s)",
                file=out,
                flush=True,
            )

        yield plain
        return
    from rich.console import Console

    console = Console(file=out, highlight=False)
    with console.status(f"jamming {grains} grains") as status:

        def live(stage: str, fraction: float) -> None:
            status.update(f"jamming {grains} grains: {stage}, {time.perf_counter() - t0:.1f} s")

        yield live


def make_packing(args: argparse.Namespace, progress: ProgressFn | None) -> JamResult:
    """Run the engine the options name."""
    if args.friction and args.engine != "lammps":
        raise InputError("--friction", "frictional packings need --engine lammps")
    kwargs = dict(
        law=args.law, polydispersity=args.polydispersity, seed=args.seed, progress=progress
    )
    if args.engine == "lammps":
        from granstress.model.packings.lammps_engine import jam_lammps

        return jam_lammps(
            args.dimension, args.grains, args.pressure, friction=args.friction, **kwargs
        )
    return jam(args.dimension, args.grains, args.pressure, **kwargs)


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
    if not args.output.endswith(".json"):
        raise InputError("--output", f"must be a .json file, got {args.output!r}")
    show = not args.no_progress
    with progress_reporter(args.grains, enabled=show) as progress:
        result = make_packing(args, progress)
    text = dumps_array(result.to_array())
    report = dumps(result) if args.json else summary(result, args.output)
    with atomic_path(args.output) as tmp:
        tmp.write_text(text if text.endswith("\n") else text + "\n")
    sys.stdout.write(report)
    sys.stdout.flush()
    return 0
