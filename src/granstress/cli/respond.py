"""``granstress respond FILE --width W --depth H [--layer I J] [--json]``: a finite slab
cut from a periodic array, under a load.

Defaults follow the contract: ``W`` cells along the layer vector ``I a_0 + J a_1``
(default the first lattice vector), periodic sides, ``H`` layers, free top, fixed rough
supports, a unit point force on the first grain of the middle cell of the top layer,
perpendicular to the layers and into the slab. Options choose the load (``--load``,
``--force``, ``--at``, ``--grain``), the boundaries (``--sides``, ``--floor``), the
solver (``--method``, ``--least-squares``), a streaming solve that keeps only the
transmitted profiles at a few depths (``--stream``), a figure (``--plot``) and a VTK
file of the force network (``--vtk``).

Output: a readable summary, or with ``--json`` one JSON object (at least ``grains``,
``unknowns``, ``residual``, ``rays``, ``predicted_rays``, ``timings``, and
``tension``: the contacts in tension). Everything is computed before anything is
written; the memory and time of the solve are estimated first and a slab that cannot
fit is refused; files are written exactly at the paths given, only after standard
output was written (:mod:`granstress.cli.output`). Errors become one line on standard
error and exit code 2 (see :func:`granstress.cli.main`). Progress appears on standard
error: a rich bar on a terminal, plain lines otherwise when the solve is expected to
take more than a few seconds (not with ``--no-progress``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

from granstress.cli.common import (
    NEGATIVE_NUMBER,
    Outputs,
    Progress,
    add_no_progress,
    check_output_path,
    check_plot_path,
    parse_floats,
    parse_int,
    parse_ints,
    safe_text,
    write_stdout,
)
from granstress.core.errors import GranstressError, InputError, SingularSystemError
from granstress.core.estimates import Estimate, check_fits
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.io import load_array
from granstress.plot.network import plot_network
from granstress.transmission import Response, SlabResponse, StreamResponse, respond
from granstress.transmission.pointload import LOADS, estimate_respond
from granstress.transmission.solvers import METHODS

#: Suffixes of ``--vtk`` (XML unstructured grid or legacy VTK).
VTK_SUFFIXES = (".vtu", ".vtk")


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
    _add_elastic_options(p)
    p.add_argument(
        "--plot",
        metavar="PNG",
        help="write the force-network figure exactly at this path (.png, .pdf or .svg)",
    )
    p.add_argument(
        "--vtk",
        metavar="FILE",
        help="write the slab's force network for ParaView/OVITO (.vtu or .vtk): both ends "
        "of every contact, with its force, normal force and tension flag",
    )
    add_no_progress(p)
    p.add_argument("--json", action="store_true", help="print the machine-readable report")
    # negative numbers in exponent notation (--force 0 -1e3) are values, not options
    p._negative_number_matcher = NEGATIVE_NUMBER  # type: ignore[attr-defined]
    p.set_defaults(func=run)
    return p


def _add_slab_options(p: argparse.ArgumentParser) -> None:
    """Size, layer vector and boundaries of the slab."""
    p.add_argument(
        "--width",
        nargs="+",
        metavar="W",
        help="cells along the layer vector (3D: one or two numbers)",
    )
    p.add_argument("--depth", metavar="H", help="number of layers")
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


def _add_elastic_options(p: argparse.ArgumentParser) -> None:
    """Compliant grains: the elastic response of a periodic packing (docs/elastic.md)."""
    p.add_argument(
        "--closure",
        choices=("rigid", "elastic"),
        default="rigid",
        help="rigid (default): forces from the statics of a slab; elastic: compliant grains, "
        "the stiffness system of the slab (with --width and --depth) or the response of the "
        "periodic cell to --point-force",
    )
    p.add_argument(
        "--point-force",
        nargs="+",
        metavar="X",
        help="--closure elastic: GRAIN FX FY [FZ], a force on one grain (name or index), "
        "balanced by -F/N on every grain",
    )
    p.add_argument(
        "--coarse-grain",
        metavar="W",
        default=None,
        help="--closure elastic: Gaussian width of the coarse-grained stress increment and "
        "of the continuum comparison",
    )
    p.add_argument(
        "--no-prestress",
        action="store_true",
        help="--closure elastic: drop the prestress term of the stiffness matrix",
    )


def _run_elastic(args: argparse.Namespace) -> int:
    """``respond --closure elastic --point-force G FX FY [FZ]``: the periodic cell."""
    from granstress.transmission.elastic import elastic_response

    for name in ("width", "depth", "layer", "plot", "vtk", "stream"):
        if getattr(args, name, None):
            raise InputError(
                name.replace("_", "-"),
                "not with --closure elastic --point-force (the response of the periodic "
                "cell; a slab of compliant grains needs --width and --depth)",
            )
    if not args.point_force:
        raise InputError("point-force", "--closure elastic needs --point-force GRAIN FX FY [FZ]")
    array = load_array(args.file)
    d = array.dimension
    if len(args.point_force) != d + 1:
        raise InputError("point-force", f"give GRAIN and {d} force components")
    force = parse_floats(args.point_force[1:], "point-force")
    width = None
    if args.coarse_grain is not None:
        width = parse_floats([args.coarse_grain], "coarse-grain")[0]
    resp = elastic_response(
        array,
        _grain(args.point_force[0], array),
        force,
        prestress=not args.no_prestress,
        coarse_grain=width,
    )
    if args.json:
        text = dumps(resp)
    else:
        df = resp.contact_force_increments
        lines = [
            f"elastic response of the periodic cell: force {_vec(resp.force)} on grain "
            f"{resp.grain}, -F/N on every grain (stiffness {resp.stiffness_source}, prestress "
            f"{'on' if resp.prestress else 'off'})",
            f"{len(df)} contact force increments: largest compression {df.max():.4g}, "
            f"largest decrease {df.min():.4g}; residual {resp.residual:.2g}",
        ]
        if resp.deviation is not None:
            lines.append(
                f"coarse-grained at W = {resp.width:g} on a {'x'.join(map(str, resp.grid))} "
                f"grid: relative deviation from the continuum beyond 2W {resp.deviation:.3g}"
            )
        text = "\n".join(lines) + "\n"
    write_stdout(text if text.endswith("\n") else text + "\n")
    return 0


# ---------------------------------------------------------------------- parsing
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


# ---------------------------------------------------------------------- run
def _check_options(args: argparse.Namespace) -> None:
    """Combinations of options that make no sense, refused before reading the file."""
    if args.plot is not None and args.stream:
        raise InputError("plot", "the figure needs the whole solution: drop --stream")
    if args.vtk is not None and args.stream:
        raise InputError("vtk", "the force network needs the whole solution: drop --stream")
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


#: Largest magnitude of an integer option (sizes beyond it cannot be estimated in floats;
#: the estimate refuses far smaller slabs).
BIG = 10**15


def _parse(args: argparse.Namespace) -> dict[str, Any]:
    """The numeric option values, checked in the order of the options."""
    auto_layer = args.layer == ["auto"]
    return {
        "width": parse_ints(args.width, "width", low=-BIG, high=BIG),
        "depth": parse_int(args.depth, "depth", low=-BIG, high=BIG),
        "auto_layer": auto_layer,
        "layer": None if auto_layer else parse_ints(args.layer, "layer", low=-BIG, high=BIG),
        "force": parse_floats(args.force, "force"),
        "at": parse_ints(args.at, "at", low=-BIG, high=BIG),
        "at_layer": parse_int(args.at_layer, "at-layer", low=-BIG, high=BIG),
        "depths": parse_ints(args.depths, "depths", low=-BIG, high=BIG),
    }


def _respond(
    args: argparse.Namespace, o: dict[str, Any], array: PeriodicArray, prog: Progress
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
            closure=args.closure,
        )
    except SingularSystemError as exc:
        hint = "" if auto_layer else " --layer auto picks a layer vector that avoids it;"
        if array.n_unknowns > array.n_equations:
            hint += (
                " --closure elastic gives the forces of compliant grains in this slab "
                "(--closure elastic --point-force GRAIN FX FY: in the periodic cell);"
            )
        raise SingularSystemError(
            f"{exc} (on the command line:{hint} --least-squares gives the least-squares forces)"
        ) from None


def _estimate(args: argparse.Namespace, o: dict[str, Any], array: PeriodicArray) -> Estimate:
    """Memory and time of the whole command: the solve, and the figure or VTK file."""
    width = o["width"]
    est = estimate_respond(
        array,
        width if len(width) > 1 else width[0],
        o["depth"],
        sides=args.sides,
        method="spsolve" if args.closure == "elastic" else args.method,
        stream_depths=args.stream,
        n_depths=16 if o["depths"] is None else len(o["depths"]),
    )
    cells = math.prod(float(w) for w in width) * float(o["depth"])
    contacts = cells * array.n_contacts
    extra_b = extra_s = 0.0
    if args.plot is not None:  # matplotlib: a few objects per drawn contact
        extra_b += 2000.0 * contacts
        extra_s += 3e-5 * contacts
    if args.vtk is not None:  # two points and one segment per contact, a few arrays
        extra_b += 400.0 * contacts
        extra_s += 2e-6 * contacts
    return Estimate(est.what, est.bytes + extra_b, est.seconds + extra_s)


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
    slab = args.width is not None or args.depth is not None
    if args.closure == "elastic" and not slab:
        return _run_elastic(args)
    for name in ("point_force", "coarse_grain", "no_prestress"):
        if getattr(args, name) not in (None, False):
            why = (
                "not with --width/--depth (the periodic cell's option; the slab closure "
                "omits the prestress and takes --force, --at, --grain)"
                if args.closure == "elastic"
                else "only with --closure elastic"
            )
            raise InputError(name.replace("_", "-"), why)
    for name in ("width", "depth"):
        if getattr(args, name) is None:
            raise InputError(name, f"required for a slab (--closure {args.closure})")
    t_start = time.perf_counter()
    plot_path = check_plot_path(args.plot, "plot", inputs=(args.file,))
    vtk_path = (
        None if args.vtk is None else check_output_path(args.vtk, "vtk", VTK_SUFFIXES, (args.file,))
    )
    if plot_path is not None and plot_path == vtk_path:
        raise InputError("vtk", "--plot and --vtk name the same file")
    opts = _parse(args)
    _check_options(args)
    t0 = time.perf_counter()
    array = load_array(args.file)
    t_read = time.perf_counter() - t0
    est = _estimate(args, opts, array)
    hint = "use a smaller --width or --depth" + (
        "" if args.stream or args.sides != "periodic" else " (or --stream)"
    )
    check_fits(est, "width", hint)
    outputs = Outputs()
    try:
        with Progress("respond", est, enabled=not args.no_progress) as prog:
            resp = _respond(args, opts, array, prog)
            resp.timings = {"read": t_read, **resp.timings}
            if plot_path is not None:
                prog.status("drawing")
                t0 = time.perf_counter()
                _plot(resp.response, plot_path, outputs)
                resp.timings["plot"] = time.perf_counter() - t0
            if vtk_path is not None:
                prog.status("writing the VTK file")
                t0 = time.perf_counter()
                _vtk(resp, vtk_path, outputs)
                resp.timings["vtk"] = time.perf_counter() - t0
            resp.timings["total"] = time.perf_counter() - t_start
            text = dumps(resp) if args.json else summary(resp.to_dict())
        # files are moved into place only once standard output was written
        write_stdout(text)
        outputs.commit()
    finally:
        outputs.discard()
    for line in resp.warnings:
        print(f"granstress: warning: {safe_text(line)}", file=sys.stderr)
    return 0


def _plot(resp: SlabResponse | StreamResponse, path: Path, outputs: Outputs) -> None:
    if resp.slab.dimension != 2:
        raise InputError("plot", "the force-network figure is drawn for 2D slabs")
    import matplotlib.pyplot as plt

    ax = plot_network(resp)
    fig = ax.figure
    try:
        outputs.stage(path, lambda tmp: fig.savefig(tmp, dpi=120, format=path.suffix[1:]), "plot")
    finally:
        plt.close(fig)


def network_arrays(resp: Response) -> dict[str, Any]:
    """The force network of a solved slab as VTK-ready arrays (array units).

    Returns
    -------
    dict
        ``points`` (2 S, d): both ends of every contact (grain centres, support and
        wall grains outside the slab included); ``radii`` (2 S,) or None; ``segments``
        (S, 2); ``force`` (S, d), the force of the first grain on the second;
        ``normal_force`` (S,), compressive positive; ``tension`` (S,) 1 where the
        contact pulls; ``layer`` (S,).
    """
    import numpy as np

    r = resp.response
    s = r.slab
    geo = s.instance_geometry
    lay = s.layout
    H, n = s.depth, lay.n_instances
    shift = np.arange(H)[:, None, None] * s.stack_vector[None, None, :]
    g = (geo["g_center"][None] - shift).reshape(-1, s.dimension)
    h = (geo["h_center"][None] - shift).reshape(-1, s.dimension)
    pts = np.empty((2 * H * n, s.dimension))
    pts[0::2], pts[1::2] = g, h
    pts *= resp.length_unit
    radii = None
    radii_cell = s.array.radii
    if radii_cell is not None:
        rad = np.empty(2 * H * n)
        rad[0::2] = np.tile(radii_cell[geo["g"]], H)
        rad[1::2] = np.tile(radii_cell[geo["h"]], H)
        radii = rad * resp.length_unit
    seg = np.arange(2 * H * n, dtype=np.int64).reshape(-1, 2)
    force = r.contact_forces.reshape(-1, s.dimension)
    starts = lay.first_col[:-1]
    fn = np.concatenate([np.add.reduceat(r.x[t] * r._normal_weights(t), starts) for t in range(H)])
    tol = r.tension.tolerance * r.tension.load
    return {
        "points": pts,
        "radii": radii,
        "segments": seg,
        "force": force,
        "normal_force": fn,
        "tension": (fn < -tol).astype(np.int8),
        "layer": np.repeat(np.arange(H, dtype=np.int32), n),
    }


def _vtk(resp: Response, path: Path, outputs: Outputs) -> None:
    from granstress.model.packings.export import write_vtk_network

    net = network_arrays(resp)

    def write(tmp: Path) -> None:
        write_vtk_network(
            tmp,
            net["points"],
            net["radii"],
            net["segments"],
            net["force"],
            value_name="force",
            segment_data={
                "normal_force": net["normal_force"],
                "tension": net["tension"],
                "layer": net["layer"],
            },
        )

    outputs.stage(path, write, "vtk")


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
    if r.get("closure") == "elastic":
        con.print(
            f"closure elastic: compliant grains (stiffness {r['stiffness_source']}, no "
            f"prestress), {r['zero_modes']} zero modes, largest displacement "
            f"{r['max_displacement']:.4g}"
        )
        spread = r.get("spread")
        if spread and len(spread["layers"]) > 1:
            peaks = spread["peaks"][1:]
            one = all(p == 1 for p in peaks)
            slope = spread["slope"]
            con.print(
                "transmitted force: "
                + ("a single peak" if one else f"up to {max(peaks)} peaks")
                + f" below every layer; width {spread['widths'][-1]:.4g} at depth "
                f"{spread['depths'][-1]:.4g}"
                + ("" if slope is None else f", width/depth slope {slope:.3g} (layers 1 .. H/2)")
            )
    ten = r.get("tension")
    if ten:
        where = "" if ten.get("layers") == "all" else " (kept layers)"
        con.print(
            f"contacts in tension{where}: {ten['in_tension']} of {ten['contacts']} "
            f"({ten['share']:.1%}), largest tensile force {ten['max_tensile_relative']:.3g} "
            "x the load"
        )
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
