"""``granstress respond FILE --width W --depth H [--layer I J] [--json]``: a finite slab
cut from a periodic array, under a load.

Defaults follow the contract: ``W`` cells along the layer vector ``I a_0 + J a_1``
(default the first lattice vector), periodic sides, ``H`` layers, free top, fixed rough
supports, a unit point force on the first grain of the middle cell of the top layer,
perpendicular to the layers and into the slab. Options choose the load (``--load``,
``--force``, ``--at``, ``--grain``), the boundaries (``--sides``, ``--floor``), the
solver (``--method``, ``--least-squares``), a streaming solve that keeps only the
transmitted profiles at a few depths (``--stream``) and a figure (``--plot``).

Output: a readable summary, or with ``--json`` one JSON object (at least ``grains``,
``unknowns``, ``residual``, ``rays``, ``predicted_rays``, ``timings``). Everything is
computed before anything is written; errors become one line on standard error and
exit code 2 (see :func:`granstress.cli.main`). A progress display appears on standard
error only when it is a terminal.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

from granstress.core.errors import GranstressError, InputError, SingularSystemError
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.io import load_array
from granstress.plot.network import plot_network
from granstress.transmission import Response, SlabResponse, StreamResponse, respond
from granstress.transmission.facade import LOADS
from granstress.transmission.solvers import METHODS


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``respond`` sub-command.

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
        "respond",
        help="forces in a finite slab of a periodic array under a load",
        description="Solve a finite slab cut from a periodic array (periodic along the "
        "layers, free top, fixed supports) under a point, distributed or gravity load; "
        "report the residual, the rays measured from the contact forces and the rays "
        "predicted by the continuum theory.",
    )
    p.add_argument("file", metavar="FILE", help="array file (JSON or TOML); '-' reads stdin")
    _add_slab_options(p)
    _add_load_options(p)
    _add_solver_options(p)
    p.add_argument("--plot", metavar="PNG", help="write the force-network figure")
    p.add_argument("--json", action="store_true", help="print the machine-readable report")
    p.set_defaults(func=run)
    return p


def _add_slab_options(p: argparse.ArgumentParser) -> None:
    """Size, layer vector and boundaries of the slab."""
    p.add_argument(
        "--width",
        required=True,
        nargs="+",
        metavar="W",
        help="cells along the layer vector (3D: one or two numbers)",
    )
    p.add_argument("--depth", required=True, metavar="H", help="number of layers")
    p.add_argument(
        "--layer",
        nargs="+",
        metavar="I",
        help="layer vector in lattice coordinates: 2D 'I J' (default 1 0); "
        "3D two vectors 'I J K I2 J2 K2' (default 1 0 0 0 1 0); 2D 'auto' picks the "
        "layer vector (|I|, |J| <= 3) whose slab has no mode growing with depth",
    )
    p.add_argument(
        "--sides",
        choices=("periodic", "walls", "free"),
        default="periodic",
        help="lateral boundaries (walls and free: 2D)",
    )
    p.add_argument(
        "--floor",
        choices=("rough", "smooth"),
        default="rough",
        help="support contacts as in the array (rough) or frictionless",
    )


def _add_load_options(p: argparse.ArgumentParser) -> None:
    """Kind, force and place of the load."""
    p.add_argument(
        "--load",
        choices=LOADS,
        default="point",
        help="point force (default), distributed top load, or self-weight",
    )
    p.add_argument(
        "--force",
        nargs="+",
        metavar="F",
        help="force vector (point: the force; distributed: the total; "
        "gravity: the weight of each grain); default unit, into the slab",
    )
    p.add_argument(
        "--at",
        nargs="+",
        metavar="CELL",
        help="lateral cell of the point force (default the middle cell)",
    )
    p.add_argument(
        "--at-layer",
        default="0",
        metavar="T",
        help="layer of the point force, from the top (default 0)",
    )
    p.add_argument(
        "--grain",
        default="0",
        metavar="G",
        help="grain of the cell (name or index) taking the point force (default 0)",
    )


def _add_solver_options(p: argparse.ArgumentParser) -> None:
    """Solver, singular systems and streaming."""
    p.add_argument(
        "--method",
        choices=METHODS,
        default="auto",
        help="solver (auto: fft for periodic sides, else splu)",
    )
    p.add_argument(
        "--least-squares",
        action="store_true",
        help="solve a singular layer block by least squares instead of failing",
    )
    p.add_argument(
        "--stream",
        action="store_true",
        help="keep only the profiles at a few depths (memory grows with the width)",
    )
    p.add_argument(
        "--depths", nargs="+", metavar="T", help="layers whose transmitted profile --stream keeps"
    )


# ---------------------------------------------------------------------- parsing
def _numbers(values: list[str] | None, field: str, integer: bool) -> list | None:
    """Parse option values as finite numbers (whole numbers with ``integer``)."""
    if values is None:
        return None
    unparsable = "integers" if integer else "numbers"
    invalid = "integers" if integer else "finite numbers"
    out = []
    for v in values:
        try:
            f = float(v)
        except ValueError:
            raise InputError(field, f"must be {unparsable}, got {v!r}") from None
        if not math.isfinite(f) or (integer and f != int(f)):
            raise InputError(field, f"must be {invalid}, got {v!r}")
        out.append(int(f) if integer else f)
    return out


def _ints(values: list[str] | None, field: str) -> list[int] | None:
    return _numbers(values, field, integer=True)


def _floats(values: list[str] | None, field: str) -> list[float] | None:
    return _numbers(values, field, integer=False)


def _layer(values: list[int] | None, d: int) -> tuple | None:
    if values is None:
        return None
    if d == 2:
        if len(values) != 2:
            raise InputError("layer", "a 2D layer vector is two integers I J")
        return tuple(values)
    if len(values) != 6:
        raise InputError("layer", "3D layers need two integer vectors: I J K I2 J2 K2")
    return (tuple(values[:3]), tuple(values[3:]))


class _Progress:
    """A rich progress bar on standard error, shown only when it is a terminal."""

    def __init__(self) -> None:
        self.bar = None
        self.task = None
        if sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TimeElapsedColumn(),
                console=Console(stderr=True),
                transient=True,
            )

    def __enter__(self) -> _Progress:
        if self.bar is not None:
            self.bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()

    def status(self, text: str) -> None:
        """Show the current stage."""
        if self.bar is None:
            return
        if self.task is None:
            self.task = self.bar.add_task(text, total=1.0)
        self.bar.update(self.task, description=text)

    def __call__(self, stage: str, fraction: float) -> None:
        if self.bar is None:
            return
        if self.task is None:
            self.task = self.bar.add_task(stage, total=1.0)
        self.bar.update(self.task, description=stage, completed=fraction)


# ---------------------------------------------------------------------- run
def _check_options(args: argparse.Namespace) -> None:
    """Combinations of options that make no sense, refused before reading the file."""
    if args.plot and args.stream:
        raise InputError("plot", "the figure needs the whole solution: drop --stream")
    if args.depths and not args.stream:
        raise InputError("depths", "only with --stream")
    if args.load != "point" and (args.at or args.at_layer != "0" or args.grain != "0"):
        raise InputError("at", "--at, --at-layer and --grain apply to a point load only")
    if args.stream and args.sides != "periodic":
        raise InputError("stream", "streaming needs periodic sides")


def _grain(value: str, array: PeriodicArray) -> int | str:
    try:
        return int(value)
    except ValueError:
        if value not in array.names:
            raise InputError("grain", f"unknown grain {value!r}") from None
        return value


def _parse(args: argparse.Namespace) -> dict[str, Any]:
    """The numeric option values, checked in the order of the options."""
    auto_layer = args.layer == ["auto"]
    return {
        "width": _ints(args.width, "width"),
        "depth": _ints([args.depth], "depth")[0],
        "auto_layer": auto_layer,
        "layer": None if auto_layer else _ints(args.layer, "layer"),
        "force": _floats(args.force, "force"),
        "at": _ints(args.at, "at"),
        "at_layer": _ints([args.at_layer], "at-layer")[0],
        "depths": _ints(args.depths, "depths"),
    }


def _respond(
    args: argparse.Namespace, o: dict[str, Any], array: PeriodicArray, prog: _Progress
) -> Response:
    """Call :func:`granstress.transmission.respond` with the parsed options."""
    d = array.dimension
    width = o["width"]
    if len(width) not in (1, d - 1):
        what = "one number" if d == 2 else "one or two numbers"
        raise InputError("width", f"a {d}D slab takes {what}")
    auto_layer = o["auto_layer"]
    force = o["force"]
    if args.load == "gravity" and force is not None and len(force) == 1:
        force = force[0]
    try:
        return respond(
            array,
            width if len(width) > 1 else width[0],
            o["depth"],
            layer="auto" if auto_layer else _layer(o["layer"], d),
            sides=args.sides,
            floor=args.floor,
            load=args.load,
            force=force,
            at=o["at"],
            at_layer=o["at_layer"],
            grain=_grain(args.grain, array) if args.load == "point" else 0,
            method=args.method,
            singular="lstsq" if args.least_squares else "raise",
            stream_depths=args.stream,
            depths=o["depths"],
            progress=prog,
        )
    except SingularSystemError as exc:
        hint = "" if auto_layer else " --layer auto picks a layer vector that avoids it;"
        raise SingularSystemError(
            f"{exc} (on the command line:{hint} --least-squares gives the least-squares forces)"
        ) from None


def run(args: argparse.Namespace) -> int:
    """Run ``granstress respond``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        0 on success (errors are raised as GranstressError).
    """
    t_start = time.perf_counter()
    opts = _parse(args)
    _check_options(args)
    t0 = time.perf_counter()
    array = load_array(args.file)
    t_read = time.perf_counter() - t0
    with _Progress() as prog:
        resp = _respond(args, opts, array, prog)
        resp.timings = {"read": t_read, **resp.timings}
        if args.plot:
            prog.status("drawing")
            t0 = time.perf_counter()
            _plot(resp.response, args.plot)
            resp.timings["plot"] = time.perf_counter() - t0
    resp.timings["total"] = time.perf_counter() - t_start
    sys.stdout.write(dumps(resp) if args.json else summary(resp.to_dict()))
    sys.stdout.flush()
    for line in resp.warnings:
        print(f"granstress: warning: {line}", file=sys.stderr)
    return 0


def _plot(resp: SlabResponse | StreamResponse, path: str) -> None:
    if resp.slab.dimension != 2:
        raise InputError("plot", "the force-network figure is drawn for 2D slabs")
    ax = plot_network(resp)
    try:
        ax.figure.savefig(path, dpi=120)
    except OSError as exc:
        raise InputError("plot", f"cannot write {path!r}: {exc.strerror or exc}") from None


def _vec(v: Any) -> str:
    return "(" + ", ".join(f"{x:+.4f}" for x in v) + ")"


def summary(r: dict) -> str:
    """Readable summary of a ``respond`` report."""
    from io import StringIO

    from rich.console import Console
    from rich.table import Table

    buf = StringIO()
    con = Console(file=buf, width=100, force_terminal=False, color_system=None)
    w = " x ".join(str(x) for x in r["width"])
    con.print(
        f"slab {w} cells x {r['depth']} layers, layer vector {r['layer']}, "
        f"sides {r['sides']}, floor {r['floor']}"
    )
    con.print(
        f"grains {r['grains']}, unknowns {r['unknowns']}, equations {r['equations']}"
        f" ({'square' if r['square'] else 'not square'}), solver {r['method']}"
    )
    con.print(f"residual max|E x + F| = {r['residual']:.3g}")
    cond = r.get("conditioning", {})
    for key in ("singular", "ill_conditioned", "note", "floor"):
        if cond.get(key):
            con.print(f"note: {cond[key]}")
    if "transfer_radius" in cond:
        con.print(
            f"layer transfer radius {cond['transfer_radius']:.6g} "
            f"(amplification over the depth {cond['amplification']:.3g})"
        )
    t = Table(title="rays", show_header=True)
    t.add_column("")
    t.add_column("direction (into the slab)")
    t.add_column("share", justify="right")
    for ray in r["rays"]:
        t.add_row("measured", _vec(ray["direction"]), f"{ray['share']:.4f}")
    for ray in r["predicted_rays"]:
        sh = ray.get("share")
        t.add_row("predicted", _vec(ray["direction"]), "-" if sh is None else f"{sh:.4f}")
    if r["rays"] or r["predicted_rays"]:
        con.print(t)
    note = r.get("ray_details", {}).get("note")
    if note:
        con.print(f"rays: {note}")
    pnote = r.get("predicted_rays_note")
    if pnote:
        con.print(f"predicted rays: {pnote}")
    tm = r.get("timings", {})
    con.print("timings (s): " + ", ".join(f"{k} {v:.3g}" for k, v in tm.items()))
    return buf.getvalue()


__all__ = ["register", "run", "summary", "GranstressError"]
