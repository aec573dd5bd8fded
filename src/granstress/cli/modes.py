"""``granstress modes FILE [--layer I J] [--depth H] [--plot out.png] [--json]``.

The Bloch modes of a 2D periodic array along the depth of a slab cut with the given
layer vector: for every wavenumber q along the layers, the roots k_z of
det E(q, k_z) = 0, classified as propagating, decaying or growing with depth
(:mod:`granstress.transmission.dispersion`). It tells, before solving any slab, whether a
top-loaded slab is stable, and which rays its small-q branches carry.

The memory and time of the sampling are estimated before anything is computed
(:func:`estimate_modes`) and a sampling that cannot fit is refused; a slow one reports
progress on standard error. Lengths are normalised by the array's own scale
(:func:`granstress.model.scale.normalise`) and the wavenumbers, ``k_z`` and layer
geometry of the report turned back into the array's units. The figure is written
exactly at the path given, after standard output (:mod:`granstress.cli.output`).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from granstress.cli.output import (
    FIGURE_SUFFIXES,
    Outputs,
    check_output_path,
    safe_text,
    write_stdout,
)
from granstress.core.errors import AnalysisError, InputError
from granstress.core.estimates import Estimate, check_fits, format_seconds
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.io import load_array
from granstress.model.scale import normalise
from granstress.plot.modes import plot_modes
from granstress.transmission.dispersion import (
    Dispersion,
    brillouin_zone,
    dispersion,
    layer_frame,
    small_q_rays,
    warnings,
)
from granstress.transmission.stability import layer_verdict

#: Largest ``--depth`` (layers) and ``|I|``, ``|J|`` of ``--layer``.
MAX_DEPTH = 10**9
MAX_LAYER_INDEX = 10**6


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``modes`` sub-command.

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
        "modes",
        help="Bloch modes along the depth of a slab (dispersion): stable or growing",
        description="Bloch modes of a 2D periodic array along the depth of a slab cut "
        "with layer vector I a0 + J a1: propagating, decaying and growing modes for "
        "every wavenumber along the layers, the rays of the small-q branches, and "
        "whether a top-loaded slab of the given depth is dominated by growing modes.",
    )
    p.add_argument("file", metavar="FILE", help="array file (JSON or TOML)")
    p.add_argument("--layer", nargs=2, metavar=("I", "J"), default=["1", "0"], help="layer vector")
    p._negative_number_matcher = NEGATIVE_NUMBER  # type: ignore[attr-defined]
    p.add_argument("--samples", default="65", metavar="N", help="wavenumbers (default 65)")
    p.add_argument(
        "--depth", default="100", metavar="H", help="slab depth for the warnings (layers)"
    )
    p.add_argument(
        "--plot",
        metavar="PNG",
        help="draw Re k_z and Im k_z against q, exactly at this path (.png, .pdf or .svg)",
    )
    p.add_argument(
        "--no-progress", action="store_true", help="no progress output on standard error"
    )
    p.add_argument("--json", action="store_true", help="print the machine-readable report")
    p.set_defaults(func=run)
    return p


#: What argparse reads as a negative number rather than an option.
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _int(value: str, field: str, low: int, high: int) -> int:
    """A whole number in ``[low, high]`` (``1e6`` is accepted as one million)."""
    try:
        v = int(value)
    except ValueError:
        try:
            f = float(value)
        except ValueError:
            raise InputError(field, f"must be an integer, got {safe_text(value)!r}") from None
        if not math.isfinite(f) or f != int(f):
            raise InputError(field, f"must be an integer, got {safe_text(value)!r}") from None
        v = int(f)
    if v < low:
        raise InputError(field, f"must be at least {low}, got {v}")
    if v > high:
        shown = str(v) if len(str(v)) <= 20 else f"a {len(str(v))}-digit number"
        raise InputError(field, f"must be at most {high}, got {shown}")
    return v


def estimate_modes(array: PeriodicArray, samples: int, layer: tuple[int, int] = (1, 0)) -> Estimate:
    """Memory and time of sampling ``samples`` wavenumbers: one eigenproblem of the
    layer pencil each, of size ``m`` = (largest number of layers a contact crosses) x
    (unknowns per cell), costing about ``m**3``.

    Parameters
    ----------
    array : PeriodicArray
    samples : int
    layer : (int, int)

    Returns
    -------
    Estimate
    """
    frame = layer_frame(array, layer)
    spans = np.abs(array.with_basis(frame.basis).offsets[:, -1])
    m = float(max(int(spans.max(initial=1)), 1) * array.n_unknowns)
    n = float(samples)
    nbytes = n * (400.0 + 64.0 * m) + 100.0 * m**2
    seconds = n * (1.5e-3 + 1.5e-9 * m**3)
    return Estimate(f"{samples} wavenumbers (pencil size {m:.0f})", nbytes, seconds)


class _Heartbeat:
    """Plain progress lines on standard error while a slow sampling runs."""

    def __init__(self, estimate: Estimate, enabled: bool, every: float = 10.0) -> None:
        self.estimate = estimate
        self.every = every
        self.on = enabled and estimate.slow
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = time.perf_counter()
        self.stage = "sampling"

    def _say(self, text: str) -> None:
        try:
            print(f"granstress modes: {text}", file=sys.stderr, flush=True)
        except (OSError, ValueError):
            pass

    def _beat(self) -> None:
        while not self._stop.wait(self.every):
            elapsed = format_seconds(time.perf_counter() - self._t0)
            self._say(f"{self.stage} ({elapsed} elapsed)")

    def __enter__(self) -> _Heartbeat:
        if self.on:
            est = self.estimate
            self._say(f"sampling {est.what}: {est.describe()} estimated")
            self._thread = threading.Thread(target=self._beat, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)


def _units_back(report: dict[str, Any], scale: float) -> None:
    """Wavenumbers, k_z and the layer geometry of a report in the array's units."""
    disp = report["dispersion"]
    disp["q"] = [q / scale for q in disp["q"]]
    disp["kz"] = [[None if z is None else [z[0] / scale, z[1] / scale] for z in row]
                  for row in disp["kz"]]  # fmt: skip
    frame = disp.get("frame", {})
    for key in ("layer_vectors", "stacking"):
        if key in frame:
            frame[key] = (np.asarray(frame[key], dtype=float) * scale).tolist()
    if "spacing" in frame:
        frame["spacing"] = float(frame["spacing"]) * scale


def _report(
    array: PeriodicArray, disp: Dispersion, layer: tuple[int, int], depth: int
) -> dict[str, Any]:
    """The machine-readable report of ``granstress modes``."""
    try:
        sq = small_q_rays(array, layer)
        rays = [np.asarray(t).tolist() for t in sq["rays"]]
    except AnalysisError as exc:
        rays = []
        sq = {"note": str(exc)}
    counts = disp.counts()
    growing = sum(c["growing"] > 0 for c in counts)
    report: dict[str, Any] = {
        "layer": list(layer),
        "depth": depth,
        "modes": int(disp.crossing_unknowns),
        "well_posed": bool(disp.well_posed),
        "wavenumbers_with_growing_modes": int(growing),
        "max_growth_per_layer": float(np.nanmax(np.abs(disp.lam), initial=1.0)),
        "growth_over_depth": float(np.max(disp.growth_factor(depth))),
        "small_q_rays": rays,
        "warnings": warnings(disp, depth),
        "dispersion": disp.to_dict(),
    }
    if "note" in sq:
        report["small_q_note"] = sq["note"]
    report["layer_block"] = layer_verdict(array, disp, layer).to_dict()
    return report


def run(args: argparse.Namespace) -> int:
    """Run ``granstress modes``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        0 on success (errors are raised as GranstressError).
    """
    plot_path = None if args.plot is None else check_output_path(args.plot, "plot", FIGURE_SUFFIXES)
    layer = tuple(_int(v, "layer", -MAX_LAYER_INDEX, MAX_LAYER_INDEX) for v in args.layer)
    n = _int(args.samples, "samples", 3, 10**15)
    depth = _int(args.depth, "depth", 1, MAX_DEPTH)
    array = load_array(args.file)
    if array.dimension != 2:
        raise InputError("file", "granstress modes samples 2D arrays (3D: use the library)")
    if np.gcd(*layer) != 1:
        raise InputError("layer", f"gcd(I, J) must be 1, got {layer}")
    norm = normalise(array)
    arr = norm.array
    est = estimate_modes(arr, n, layer)
    check_fits(est, "samples", "use fewer --samples")
    with _Heartbeat(est, enabled=not getattr(args, "no_progress", False)) as beat:
        disp = dispersion(arr, brillouin_zone(arr, n, layer), layer)
        beat.stage = "rays and layer verdict"
        report = _report(arr, disp, layer, depth)
    if norm.scale != 1.0:
        _units_back(report, norm.scale)
    text = dumps(report) if args.json else _summary(report)
    outputs = Outputs()
    try:
        if plot_path is not None:
            title = safe_text(array.description or args.file)
            shown = disp if norm.scale == 1.0 else _dispersion_back(disp, norm.scale)
            _plot(shown, plot_path, title, layer, outputs)
        write_stdout(text)
        outputs.commit()
    finally:
        outputs.discard()
    return 0


def _dispersion_back(disp: Dispersion, scale: float) -> Dispersion:
    """The dispersion with q and k_z in the array's units (for the figure)."""
    return dataclasses.replace(disp, q=disp.q / scale, kz=disp.kz / scale)


def _stability_line(r: dict) -> str:
    if not r["well_posed"]:
        return (
            f"unstable: modes grow with depth at {r['wavenumbers_with_growing_modes']} "
            f"sampled wavenumbers (up to x{r['max_growth_per_layer']:.3g} per layer, "
            f"x{r['growth_over_depth']:.3g} over {r['depth']} layers)"
        )
    if r["layer_block"]["singular_at_zero"]:
        return (
            "stable in depth: no mode grows with depth; but the layer block is singular "
            "at q = 0, so a slab cut along these layers has no unique forces"
        )
    return "stable: no mode grows with depth"


def _summary(r: dict) -> str:
    lines = [
        f"slab layers along {r['layer']}: {r['modes']} depth modes per wavenumber",
        _stability_line(r),
    ]
    if r["small_q_rays"]:
        lines.append("rays of the small-q branches (into the slab):")
        for t in r["small_q_rays"]:
            ang = np.degrees(np.arctan2(t[1], t[0]))
            lines.append(f"  ({t[0]:+.4f}, {t[1]:+.4f})   {ang:8.3f} deg")
    elif "small_q_note" in r:
        lines.append(f"no small-q rays: {r['small_q_note']}")
    for w in r["warnings"]:
        lines.append(f"warning: {w}")
    reason = r["layer_block"]["singular_reason"]
    if reason:
        lines.append(
            f"note: {reason}. granstress respond refuses these layers: "
            "--layer auto picks a layer vector that avoids it; "
            "--least-squares gives the least-squares forces"
        )
    return "\n".join(lines) + "\n"


def _plot(disp: Dispersion, path: Path, title: str, layer: tuple, outputs: Outputs) -> None:
    import matplotlib.pyplot as plt

    ax_re, _ = plot_modes(disp, title=f"{title} (layer {layer[0]} {layer[1]})")
    fig = ax_re.figure
    try:
        outputs.stage(path, lambda tmp: fig.savefig(tmp, dpi=120, format=path.suffix[1:]), "plot")
    finally:
        plt.close(fig)
