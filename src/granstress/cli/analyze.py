"""``granstress analyze FILE [--json] [--rtol X] [--solver S] [--bloch-scan N] ...``.

The k = 0 and first-order analysis. The default output is a readable summary (rich
tables): counts, class, the allowed stresses and constitutive equations, the
characteristic (ray) directions, the differential law and the rank decisions with
their singular-value gaps. ``--json`` prints
:meth:`~granstress.periodic.analysis.PeriodicAnalysis.to_dict` instead.

This module only parses and renders: everything shown is computed by the library.
``--json`` is :meth:`~granstress.periodic.analysis.PeriodicAnalysis.to_dict` (the
analysis, its ``closed_form`` block and, when the array carries measured contact
forces, its ``measured_forces`` block,
:attr:`~granstress.periodic.analysis.PeriodicAnalysis.measured_forces`) written by
:func:`granstress.core.serialize.dumps`; ``--bloch-scan N`` adds a ``bloch_scan``
block (:func:`granstress.periodic.bloch.bloch_scan`) and ``--bloch-plot FILE`` draws
it.

Progress goes to standard error, never to standard output: a rich status line when
standard error is a terminal, one plain line per stage for big cells (more than
``SPARSE_ANALYSIS_LIMIT`` unknowns) otherwise, nothing with ``--no-progress``.

The whole output is built before anything is written, so a failure leaves standard
output empty. Every failure raises a :class:`~granstress.core.errors.GranstressError`
(turned into a one-line message and exit code 2 by :func:`granstress.cli.main`).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from rich import box
from rich.console import Console, RenderableType
from rich.table import Table
from rich.text import Text

from granstress.cli.common import Outputs, check_plot_path, emit, parse_float, parse_int
from granstress.cli.common import Progress as ScanProgress
from granstress.core.errors import AnalysisError, GranstressError, InputError
from granstress.core.linalg import RANK_RTOL, SPARSE_ANALYSIS_LIMIT, RankDecision
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.io import load_array
from granstress.model.scale import normalise
from granstress.periodic.analysis import PeriodicAnalysis, Progress, analyze
from granstress.periodic.bloch import MAX_GRID, BlochScan, bloch_scan, check_bloch_scan
from granstress.periodic.forces import IncompleteForces, MeasuredForces

_T = TypeVar("_T")

_AXES = "xyz"


# ---------------------------------------------------------------------- parser
def _options(args: argparse.Namespace) -> tuple[float, int | None]:
    """``--rtol`` (a number in (0, 1)) and ``--bloch-scan`` (an integer from 1 to
    ``MAX_GRID``), parsed in the one style of :mod:`granstress.cli.common`."""
    rtol = parse_float(args.rtol, "--rtol", positive=True)
    if not rtol < 1.0:
        raise InputError("--rtol", f"must be below 1, got {args.rtol}")
    grid = getattr(args, "bloch_scan", None)
    if grid is not None:
        grid = parse_int(grid, "--bloch-scan", low=1, high=MAX_GRID)
    return rtol, grid


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``analyze`` sub-command.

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
        "analyze",
        help="supported stresses, constitutive law and class of a periodic array",
        description="Analyse a periodic array at k = 0 and at first order in k: "
        "self-stresses, supported stresses, constitutive equations, class and "
        "characteristic (ray) directions.",
    )
    p.add_argument(
        "file",
        metavar="FILE",
        help="array file (JSON, or TOML with a .toml suffix); '-' reads JSON from standard input",
    )
    p.add_argument("--json", action="store_true", help="print the machine-readable report (JSON)")
    p.add_argument(
        "--rtol",
        default=RANK_RTOL,
        metavar="X",
        help=f"relative tolerance of every rank decision, 0 < X < 1 (default {RANK_RTOL:g})",
    )
    p.add_argument(
        "--solver",
        choices=("auto", "dense", "sparse"),
        default="auto",
        help="null spaces of E(0): dense SVD, or one sparse LU with block inverse iteration "
        "for large cells (default auto: sparse above 2000 unknowns when E(0) is near square)",
    )
    p.add_argument(
        "--bloch-scan",
        default=None,
        metavar="N",
        help="smallest singular value of E(k) on an N^d Brillouin-zone grid and the "
        f"Bloch zero modes away from k = 0 (1 <= N <= {MAX_GRID})",
    )
    p.add_argument(
        "--bloch-plot",
        default=None,
        metavar="FILE",
        help="draw the Bloch scan into FILE (PNG, PDF or SVG by suffix; needs --bloch-scan)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress output on stderr")
    p.set_defaults(func=run)
    return p


def _guarded(what: str, fn: Callable[[], _T]) -> _T:
    """Run ``fn``; errors outside the GranstressError family become AnalysisError."""
    try:
        return fn()
    except GranstressError:
        raise
    except Exception as exc:
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise AnalysisError(f"{what} failed ({type(exc).__name__}: {detail})") from exc


def run(args: argparse.Namespace) -> int:
    """Run ``granstress analyze``.

    Parameters
    ----------
    args : argparse.Namespace
        ``file``, ``json``, ``rtol``, ``solver`` and ``no_progress``.

    Returns
    -------
    int
        0 on success (errors are raised as GranstressError).
    """
    rtol, grid = _options(args)
    array = load_array(args.file)
    normalise(array)  # refuses a geometry float64 cannot resolve (a 1e308 contact point)
    plot_to = getattr(args, "bloch_plot", None)
    if plot_to is not None and grid is None:
        raise InputError("--bloch-plot", "needs --bloch-scan N")
    plot_path = check_plot_path(plot_to, "--bloch-plot", inputs=(args.file,))
    scan_estimate = None
    if grid is not None:  # a scan that cannot fit is refused before the analysis
        scan_estimate = check_bloch_scan(
            array, grid, _bloch_solver(args.solver), field="--bloch-scan"
        )
    show = not getattr(args, "no_progress", False)
    with progress_reporter(array, enabled=show) as progress:
        an = _guarded(
            "analysis",
            lambda: analyze(array, rtol=rtol, solver=args.solver, progress=progress),
        )
        _guarded("closed-form check", lambda: an.closed_form)
    _guarded("measured forces", lambda: an.measured_forces)
    scan = None
    if grid is not None:
        # a slow scan says its estimate and then its progress on standard error
        with ScanProgress(
            "analyze", estimate=scan_estimate, enabled=show, stage="Bloch scan"
        ) as scan_progress:
            scan = _guarded(
                "Bloch scan",
                lambda: bloch_scan(
                    array, grid, solver=_bloch_solver(args.solver), progress=scan_progress
                ),
            )
    if args.json:
        text = _guarded("writing the report", lambda: json_report(an, bloch=scan))
    else:
        text = _guarded("writing the summary", lambda: summary(an, source=args.file, bloch=scan))
    with Outputs() as outputs:
        if plot_path is not None and scan is not None:
            save_bloch_plot(scan, plot_path, outputs)
        for w in an.warnings:
            print(f"granstress: warning: {w}", file=sys.stderr)
        emit(text, outputs)
    return 0


def _bloch_solver(solver: str) -> str:
    return solver if solver in ("dense", "sparse") else "auto"


def save_bloch_plot(scan: BlochScan, path: Path, outputs: Outputs) -> None:
    """Draw the scan and stage it at ``path`` (format from the suffix, checked by
    :func:`granstress.cli.common.check_plot_path`); ``outputs`` moves it into place
    after standard output was written."""
    from granstress.plot.bloch import plot_bloch

    ax = _guarded("drawing the Bloch scan", lambda: plot_bloch(scan))
    fmt = path.suffix.lower().lstrip(".")
    outputs.stage(path, lambda tmp: ax.figure.savefig(tmp, format=fmt, dpi=120), "--bloch-plot")


# ---------------------------------------------------------------------- progress
@contextlib.contextmanager
def progress_reporter(
    array: PeriodicArray, enabled: bool = True, stream: Any = None
) -> Iterator[Progress | None]:
    """A progress callback for :func:`~granstress.periodic.analysis.analyze`, on stderr.

    Parameters
    ----------
    array : PeriodicArray
        The array about to be analysed (its size decides whether to report).
    enabled : bool
        False: no progress at all (``--no-progress``).
    stream : file-like, optional
        Where to write; standard error by default.

    Yields
    ------
    callable or None
        ``progress(stage, fraction)``, or None when nothing is shown: a rich status
        line when the stream is a terminal; one line per stage, with the elapsed
        time, when the cell has more than ``SPARSE_ANALYSIS_LIMIT`` unknowns;
        nothing otherwise.
    """
    out = sys.stderr if stream is None else stream
    tty = bool(getattr(out, "isatty", lambda: False)())
    if not enabled or not (tty or array.n_unknowns > SPARSE_ANALYSIS_LIMIT):
        yield None
        return
    size = f"{array.n_unknowns} unknowns, {array.n_equations} equations"
    t0 = time.perf_counter()
    if not tty:

        def plain(stage: str, fraction: float) -> None:
            elapsed = time.perf_counter() - t0
            print(
                f"granstress analyze: {stage} ({fraction:.0%}, {elapsed:.1f} s; {size})",
                file=out,
                flush=True,
            )

        yield plain
        return
    console = Console(file=out, highlight=False)
    with console.status(f"analysing ({size})") as status:

        def live(stage: str, fraction: float) -> None:
            elapsed = time.perf_counter() - t0
            status.update(f"analysing ({size}): {stage}, {fraction:.0%}, {elapsed:.1f} s")

        yield live


# ---------------------------------------------------------------------- JSON
def json_report(an: PeriodicAnalysis, bloch: BlochScan | None = None) -> str:
    """The ``--json`` report: ``an.to_dict()`` (plus ``bloch_scan`` when given),
    written by :func:`granstress.core.serialize.dumps` (non-finite numbers are
    ``null``), indented, with a final newline."""
    report = an.to_dict()
    if bloch is not None:
        report["bloch_scan"] = bloch.to_dict()
    return dumps(report)


# ---------------------------------------------------------------------- summary
def _num(v: float, digits: int = 4) -> str:
    """Fixed-point entry with the round-off noise shown as 0."""
    v = float(v)
    if abs(v) < 0.5 * 10.0**-digits:
        v = 0.0
    return f"{v: .{digits}f}"


def _sci(v: float | None) -> str:
    if v is None:
        return "-"
    if not math.isfinite(v):
        return "inf" if v > 0 else str(v)
    return f"{v:.1e}"


def matrix_text(m: np.ndarray, digits: int = 4) -> str:
    """A small matrix as aligned rows ``[ a  b ]`` (plain text)."""
    m = np.atleast_2d(np.asarray(m, dtype=float))
    cells = [[_num(v, digits) for v in row] for row in m]
    width = max(len(c) for row in cells for c in row)
    return "\n".join("[" + " ".join(c.rjust(width) for c in row) + " ]" for row in cells)


def _heading(title: str) -> Text:
    return Text(f"\n{title}", style="bold")


def _table(*, show_header: bool = True) -> Table:
    return Table(box=box.SIMPLE, show_header=show_header, pad_edge=True)


def _counts(an: PeriodicAnalysis) -> list[RenderableType]:
    a = an.array
    d = a.dimension
    D = d * (d + 1) // 2
    spheres = int(np.count_nonzero(a.is_sphere))
    rough = int(np.count_nonzero(a.friction))
    t = _table(show_header=False)
    t.add_column("quantity", style="bold", no_wrap=True)
    t.add_column("value", justify="right", no_wrap=True)
    t.add_column("note", style="dim")
    t.add_row("dimension", str(d), "")
    t.add_row("grains", str(a.n_grains), f"{spheres} sphere(s) without torque balance")
    t.add_row("contacts", str(a.n_contacts), f"{rough} with perfect friction")
    t.add_row("coordination z", f"{a.coordination:.4g}", "contacts per grain")
    zm_rule = "2d (frictionless spheres)" if bool(a.is_sphere.all()) else "(d^2+d)/d'"
    t.add_row("minimal coordination z_m", f"{a.minimal_coordination:.4g}", zm_rule)
    t.add_row("unknowns", str(an.unknowns), "contact force components")
    t.add_row("equations", str(an.equations), "force and torque balance")
    t.add_row("rank of E(0)", str(an.rank), "")
    t.add_row("self-stresses", str(an.self_stresses), f"{an.local_self_stresses} local")
    extra = an.zero_modes - d
    t.add_row("zero modes", str(an.zero_modes), f"{d} translations + {extra} more")
    t.add_row("stress dimension", str(an.stress_dimension), f"of {D}")
    iso = "yes" if an.isotropic_supported else "no"
    t.add_row("isotropic stress supported", iso, f"residual {an.isotropic_residual:.2e}")
    cls = an.class_
    t.add_row(Text("class", style="bold"), Text(cls, style="bold"), an.class_meaning)
    return [_heading("Counts (per cell)"), t]


def _matrices(title: str, label: str, mats: np.ndarray, empty: str) -> list[RenderableType]:
    if len(mats) == 0:
        return [_heading(title), Text(f"  {empty}")]
    t = _table(show_header=False)
    t.add_column("name", style="bold", no_wrap=True)
    t.add_column("matrix", no_wrap=True)
    for j, m in enumerate(mats, start=1):
        t.add_row(f"{label}_{j}", matrix_text(m))
    return [_heading(title), t]


def _characteristics(an: PeriodicAnalysis) -> list[RenderableType]:
    a = an.array
    out: list[RenderableType] = [_heading("Characteristic (ray) directions")]
    if an.class_ in ("hyperstatic", "hypostatic"):
        out.append(Text("  not defined (unknowns != equations)"))
        return out
    ch = an.characteristics if a.dimension == 2 else None
    if ch is not None:
        if len(ch.rays):
            # show t = (cos a, sin a) with the angle a in [0, 180): rays have no sign
            angles = sorted(round(float(x), 3) % 180.0 for x in ch.angles_deg)
            t = _table()
            t.add_column("ray", justify="right", no_wrap=True)
            t.add_column("direction t", no_wrap=True)
            t.add_column("angle (deg)", justify="right", no_wrap=True)
            for i, ang in enumerate(angles, start=1):
                r = np.radians(ang)
                t.add_row(str(i), f"({_num(np.cos(r))}, {_num(np.sin(r))})", f"{ang:.3f}")
            out.append(t)
        else:
            out.append(Text("  none (no real characteristic)"))
        out.append(Text(f"  type (degree {ch.degree} in k): {ch.describe()}"))
        return out
    form = an.characteristic_form
    if form is None:
        out.append(Text("  none (force balance and the law do not form a square system)"))
        return out
    out.append(
        Text(f"  characteristic form of degree {form.degree}: det Q(k) = {form.polynomial()}")
    )
    out.append(Text(f"  (fit residual {form.fit_residual:.1e})", style="dim"))
    return out


def _differential(an: PeriodicAnalysis) -> list[RenderableType]:
    T = an.differential_equations
    if len(T) == 0:
        return []
    d = an.array.dimension
    t = _table(show_header=False)
    t.add_column("name", style="bold", no_wrap=True)
    t.add_column("matrix", no_wrap=True)
    for j in range(len(T)):
        for b in range(d):
            t.add_row(f"T_{j + 1},{_AXES[b]}", matrix_text(T[j, b]))
    return [_heading("Differential law: sum_b d/dx_b (T_jb : sigma) = 0"), t]


def _rank_table(decisions: Iterable[RankDecision], rtol: float) -> list[RenderableType]:
    t = _table()
    t.add_column("matrix", ratio=1, min_width=16)
    for name in ("rank", "tolerance", "smallest kept", "largest dropped", "gap", "clear"):
        t.add_column(name, justify="right", no_wrap=True)
    for dec in decisions:
        t.add_row(
            dec.what,
            f"{dec.rank}/{dec.size}",
            _sci(dec.tolerance),
            _sci(dec.smallest_kept),
            _sci(dec.largest_dropped),
            _sci(dec.gap_ratio),
            "yes" if dec.clear else Text("NO", style="bold yellow"),
        )
    return [_heading(f"Rank decisions (rtol {rtol:g})"), t]


def _note_lines(notes: Any) -> list[str]:
    if notes is None:
        return []
    if isinstance(notes, str):
        return [notes] if notes.strip() else []
    if isinstance(notes, Mapping):
        return [f"{k}: {v}" for k, v in notes.items()]
    if isinstance(notes, Iterable):
        return [str(n) for n in notes]
    return [str(notes)]


def _forces_section(mf: MeasuredForces | IncompleteForces) -> list[RenderableType]:
    out: list[RenderableType] = [_heading("Measured forces")]
    if isinstance(mf, IncompleteForces):
        out.append(
            Text(
                f"  forces given on {mf.given} of {mf.contacts} contacts only: "
                "not compared with the self-stresses"
            )
        )
        return out
    t = _table(show_header=False)
    t.add_column("quantity", style="bold", no_wrap=True)
    t.add_column("value", justify="right", no_wrap=True)
    t.add_column("note", style="dim")
    t.add_row("mean contact force", f"{mf.mean_force:.4g}", "force units")
    t.add_row("force balance residual", _sci(mf.residual), "largest net force on a grain / mean")
    t.add_row(
        "outside the self-stresses",
        _sci(mf.outside_self_stresses),
        "relative norm of the part orthogonal to every self-stress",
    )
    t.add_row("pressure", f"{mf.pressure:.4g}", "-tr(sigma)/d of the Love-Weber stress")
    if mf.unique:
        t.add_row(
            "prediction deviation",
            _sci(mf.prediction_deviation),
            "geometry-only forces vs measured, relative norm",
        )
        t.add_row(
            "largest deviation",
            _sci(mf.prediction_max_deviation),
            "per contact, over the mean force",
        )
    else:
        why = (
            "no self-stress"
            if mf.self_stresses == 0
            else f"{mf.local_self_stresses} local self-stress(es): not unique"
        )
        t.add_row("geometry-only prediction", "-", why)
    out += [t, Text("  sigma (tensile positive):"), Text(matrix_text(mf.stress, 6))]
    return out


def _bloch_section(scan: BlochScan) -> list[RenderableType]:
    d = scan.dimension
    out: list[RenderableType] = [_heading(f"Bloch scan ({scan.grid}^{d} points)")]
    t = _table(show_header=False)
    t.add_column("quantity", style="bold", no_wrap=True)
    t.add_column("value", justify="right", no_wrap=True)
    t.add_column("note", style="dim")
    t.add_row(
        "rigid in the box",
        "yes" if scan.rigid_in_box else "no",
        f"{int(scan.zero_modes[scan.at_zero])} zero mode(s) at k = 0 beyond translations",
    )
    t.add_row(
        "rigid as a tiling",
        "yes" if scan.rigid_tiling else Text("NO", style="bold yellow"),
        f"{len(scan.flagged)} point(s) k != 0 with a Bloch zero mode",
    )
    c = scan.counting_zero_modes
    if c:
        beyond = scan.min_beyond_counting
        t.add_row(
            "zero modes forced by counting",
            str(c),
            f"at every k != 0 (equations - unknowns); {len(scan.beyond_counting)} point(s) "
            f"with more, smallest value above them {_sci(beyond)}",
        )
    i = scan.min_away_index
    if i is not None:
        q = ", ".join(f"{v:g}" for v in scan.fractional[i])
        t.add_row("min s_min(k), k != 0", _sci(scan.min_away), f"at q = ({q})")
    t.add_row("s_min(k) on q = (t, ..., t)", "", scan.diagonal_summary())  # near-floppy band
    t.add_row(
        "tolerance",
        _sci(scan.tolerance),
        f"gap: kept {_sci(scan.smallest_kept)}, dropped {_sci(scan.largest_dropped)}",
    )
    out.append(t)
    shown = scan.beyond_counting if c else scan.flagged
    for j in shown[:8]:
        q = ", ".join(f"{v:g}" for v in scan.fractional[j])
        n = int(scan.zero_modes[j])
        out.append(
            Text(f"  {n} zero mode(s) at q = ({q}): s_min = {_sci(float(scan.smallest[j]))}")
        )
    if len(shown) > 8:
        out.append(Text(f"  ... and {len(shown) - 8} more (see --json)"))
    if not scan.clear:
        out.append(
            Text(
                f"  warning: narrow singular-value gap around the zero-mode tolerance "
                f"(ratio {_sci(scan.gap_ratio)})",
                style="yellow",
            )
        )
    return out


def summary(
    an: PeriodicAnalysis,
    source: str = "",
    console: Console | None = None,
    notes: Any = None,
    bloch: BlochScan | None = None,
) -> str:
    """The readable summary of an analysis, rendered to a string.

    Parameters
    ----------
    an : PeriodicAnalysis
        A computed analysis.
    source : str
        Where the array came from (shown in the heading).
    console : rich.console.Console, optional
        Console whose settings (width, colour) are used; by default one on
        standard output, which emits no colour codes when that is not a terminal.
    notes : str, list or mapping, optional
        Lines shown under Notes, after those of the closed-form comparison.
    bloch : BlochScan, optional
        A Bloch scan (a section of its own).

    Returns
    -------
    str
        The rendered text, ready to be written at once.
    """
    con = console if console is not None else Console(highlight=False)
    a = an.array
    head = Text("granstress analyze", style="bold")
    if source:
        head.append(f"  {source}")
    parts: list[RenderableType] = [head]
    if a.description:
        parts.append(Text(a.description, style="italic"))
    parts += _counts(an)
    parts += _matrices(
        "Allowed stresses (Frobenius-orthonormal basis)", "sigma", an.allowed_stresses, "none"
    )
    parts += _matrices(
        "Constitutive equations N_j : sigma = 0",
        "N",
        an.constitutive_equations,
        "none (every symmetric stress is supported)",
    )
    parts += _characteristics(an)
    parts += _differential(an)
    parts += _rank_table(an.rank_decisions, an.rtol)
    parts.append(
        Text(f"  first-order force balance check: {an.force_balance_check:.1e} (relative)")
    )
    # each unclear rank decision once (the table marks it; this line says why)
    for w in an.warnings:
        parts.append(Text(f"  warning: {w}; the result depends on --rtol", style="yellow"))
    forces = an.measured_forces
    if forces is not None:
        parts += _forces_section(forces)
    if bloch is not None:
        parts += _bloch_section(bloch)
    cf = an.closed_form
    notes = (cf.notes() if cf is not None else []) + _note_lines(notes)
    if notes:
        parts.append(_heading("Notes"))
        parts.extend(Text(f"  {line}") for line in notes)
    with con.capture() as cap:
        for part in parts:
            con.print(part)
    return cap.get()
