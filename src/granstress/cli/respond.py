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
import json
import math
import sys
import time
from typing import Any

import numpy as np

from granstress.core.errors import GranstressError, InputError, SingularSystemError

LOADS = ("point", "distributed", "gravity")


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
    p.add_argument(
        "--method",
        choices=("auto", "fft", "splu", "spsolve"),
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
    p.add_argument("--plot", metavar="PNG", help="write the force-network figure")
    p.add_argument("--json", action="store_true", help="print the machine-readable report")
    p.set_defaults(func=run)
    return p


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


def _layer(values: list[int] | None, d: int):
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
    from granstress.model.io import load_array
    from granstress.transmission.slab import build_slab

    timings: dict[str, float] = {}
    width = _ints(args.width, "width")
    depth = _ints([args.depth], "depth")[0]
    auto_layer = args.layer == ["auto"]
    layer_v = None if auto_layer else _ints(args.layer, "layer")
    force = _floats(args.force, "force")
    at = _ints(args.at, "at")
    at_layer = _ints([args.at_layer], "at-layer")[0]
    depths = _ints(args.depths, "depths")
    if args.plot and args.stream:
        raise InputError("plot", "the figure needs the whole solution: drop --stream")
    if args.depths and not args.stream:
        raise InputError("depths", "only with --stream")
    if args.load != "point" and (args.at or args.at_layer != "0" or args.grain != "0"):
        raise InputError("at", "--at, --at-layer and --grain apply to a point load only")
    if args.stream and args.sides != "periodic":
        raise InputError("stream", "streaming needs periodic sides")
    t0 = time.perf_counter()
    array = load_array(args.file)
    timings["read"] = time.perf_counter() - t0
    d = array.dimension
    if len(width) not in (1, d - 1):
        what = "one number" if d == 2 else "one or two numbers"
        raise InputError("width", f"a {d}D slab takes {what}")
    layer_choice = None
    if auto_layer:
        from granstress.transmission.solve import stable_layer

        t0 = time.perf_counter()
        layer_choice = stable_layer(array)
        layer_v = list(layer_choice.layer)
        timings["choose_layer"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    slab = build_slab(
        array,
        width if len(width) > 1 else width[0],
        depth,
        layer=_layer(layer_v, d),
        sides=args.sides,
        floor=args.floor,
    )
    if args.load == "point":
        grain: int | str = args.grain
        try:
            grain = int(grain)
        except ValueError:
            if grain not in array.names:
                raise InputError("grain", f"unknown grain {grain!r}") from None
        load = slab.point_load(force=force, cell=at, layer=at_layer, grain=grain)
    elif args.load == "distributed":
        load = slab.distributed_load(force)
    else:
        load = slab.gravity(force if force is None or len(force) != 1 else force[0])
    timings["build"] = time.perf_counter() - t0
    singular = "lstsq" if args.least_squares else "raise"
    t0 = time.perf_counter()
    with _Progress() as prog:
        prog.status("solving")
        try:
            if args.stream:
                resp = slab.stream(load, depths=depths, singular=singular, progress=prog)
            else:
                resp = slab.solve(load, method=args.method, singular=singular, progress=prog)
        except SingularSystemError as exc:
            hint = "" if auto_layer else " --layer auto picks a layer vector that avoids it;"
            raise SingularSystemError(
                f"{exc} (on the command line:{hint} --least-squares gives the least-squares forces)"
            ) from None
        timings["solve"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        prog.status("measuring rays")
        report = resp.to_dict()
        timings["measure"] = time.perf_counter() - t0
        if args.plot:
            prog.status("drawing")
            t0 = time.perf_counter()
            _plot(resp, args.plot)
            timings["plot"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    notes = _mode_warnings(array, depth, layer_v, report.get("conditioning") or {})
    timings["dispersion"] = time.perf_counter() - t0
    law, law_notes = _law(array, report.get("predicted_rays") or [])
    report["law"] = law
    notes = law_notes + notes
    report["warnings"] = notes
    if layer_choice is not None:
        report["layer_choice"] = {
            "layer": list(layer_choice.layer),
            "transfer_radius": layer_choice.transfer_radius,
            "stable": layer_choice.stable,
            "candidates": layer_choice.candidates,
        }
    timings["total"] = time.perf_counter() - t_start
    report["timings"] = {**report["timings"], **timings}
    if args.json:
        text = json.dumps(_clean(report), indent=2) + "\n"
    else:
        text = summary(report)
    sys.stdout.write(text)
    sys.stdout.flush()
    for line in notes:
        print(f"granstress: warning: {line}", file=sys.stderr)
    return 0


def _law(array: Any, predicted: list[dict]) -> tuple[dict, list[str]]:
    """The constitutive law of the array as the continuum route sees it, and plain
    warnings when it cannot give rays: not statically determinate, elliptic, or
    fragile (a predicted ray in tension)."""
    from granstress.periodic.analysis import analyze

    an = analyze(array)
    ch = an.characteristics
    law: dict[str, Any] = {"class": an.class_}
    notes: list[str] = []
    if an.class_ in ("hyperstatic", "hypostatic"):
        notes.append(
            f"the array is {an.class_}: statics alone gives no constitutive law, so no "
            "rays are predicted"
        )
    if ch is not None:
        law["hyperbolic"] = bool(ch.hyperbolic)
        law["complex_characteristics"] = int(ch.complex_roots)
        if ch.complex_roots:
            notes.append(
                "the constitutive law is elliptic (complex characteristics): a load "
                "spreads instead of travelling along rays, and a top-loaded slab amplifies "
                "short wavelengths with depth"
            )
    law["fragile"] = any(bool(r.get("tension")) for r in predicted)
    if law["fragile"]:
        notes.append(
            "a predicted ray carries tension under this load: the array is fragile "
            "(rigid grains cannot hold this load with compressive contacts only)"
        )
    return law, notes


#: Warn when some slab mode grows by more than this factor over the depth.
GROWTH_WARNING = 1e3


def _mode_warnings(array: Any, depth: int, layer_v: list[int], conditioning: dict) -> list[str]:
    """Warnings from the Bloch dispersion along the depth (2D): growing modes that
    dominate a slab of this depth, or layers that are singular on their own.

    When the solver measured the layer transfer of every wavenumber of the slab
    (``amplification`` in its conditioning) and it stays below ``GROWTH_WARNING``,
    nothing can dominate and the dispersion is not sampled.
    """
    if array.dimension != 2:
        return []
    amp = conditioning.get("amplification")
    if amp is not None and np.isfinite(amp) and amp < GROWTH_WARNING:
        return []
    from granstress.transmission.dispersion import warnings as mode_warnings

    layer = tuple(layer_v) if layer_v else (1, 0)
    try:
        return list(mode_warnings(array, depth, threshold=GROWTH_WARNING, layer=layer))
    except GranstressError as exc:
        return [f"the dispersion along the depth could not be computed: {exc}"]


def _plot(resp: Any, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granstress.transmission.response import plot_network

    if resp.slab.dimension != 2:
        raise InputError("plot", "the force-network figure is drawn for 2D slabs")
    try:
        fig = plot_network(resp)
        fig.savefig(path, dpi=120)
    except OSError as exc:
        raise InputError("plot", f"cannot write {path!r}: {exc.strerror or exc}") from None
    finally:
        plt.close("all")


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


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
