"""``granstress modes FILE [--layer I J] [--depth H] [--plot out.png] [--json]``.

The Bloch modes of a 2D periodic array along the depth of a slab cut with the given
layer vector: for every wavenumber q along the layers, the roots k_z of
det E(q, k_z) = 0, classified as propagating, decaying or growing with depth
(:mod:`granstress.transmission.dispersion`). It tells, before solving any slab, whether a
top-loaded slab is stable, and which rays its small-q branches carry.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from granstress.core.errors import AnalysisError, InputError
from granstress.core.serialize import dumps
from granstress.model.array import PeriodicArray
from granstress.model.io import load_array
from granstress.plot.modes import plot_modes
from granstress.transmission.dispersion import (
    Dispersion,
    brillouin_zone,
    dispersion,
    small_q_rays,
    warnings,
)
from granstress.transmission.stability import layer_verdict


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
    p.add_argument("--samples", default="65", metavar="N", help="wavenumbers (default 65)")
    p.add_argument(
        "--depth", default="100", metavar="H", help="slab depth for the warnings (layers)"
    )
    p.add_argument("--plot", metavar="PNG", help="draw Re k_z and Im k_z against q")
    p.add_argument("--json", action="store_true", help="print the machine-readable report")
    p.set_defaults(func=run)
    return p


def _int(value: str, field: str, low: int) -> int:
    try:
        v = int(value)
    except ValueError:
        raise InputError(field, f"must be an integer, got {value!r}") from None
    if v < low:
        raise InputError(field, f"must be at least {low}, got {v}")
    return v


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
    layer = tuple(_int(v, "layer", -(10**6)) for v in args.layer)
    n = _int(args.samples, "samples", 3)
    depth = _int(args.depth, "depth", 1)
    array = load_array(args.file)
    if array.dimension != 2:
        raise InputError("file", "granstress modes samples 2D arrays (3D: use the library)")
    if np.gcd(*layer) != 1:
        raise InputError("layer", f"gcd(I, J) must be 1, got {layer}")
    disp = dispersion(array, brillouin_zone(array, n, layer), layer)
    report = _report(array, disp, layer, depth)
    if args.plot:
        _plot(disp, args.plot, array.description or args.file, layer)
    sys.stdout.write(dumps(report) if args.json else _summary(report))
    return 0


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


def _plot(disp: Dispersion, path: str, title: str, layer: tuple) -> None:
    ax_re, _ = plot_modes(disp, title=f"{title} (layer {layer[0]} {layer[1]})")
    try:
        ax_re.figure.savefig(path, dpi=120)
    except OSError as exc:
        raise InputError("plot", f"cannot write {path!r}: {exc.strerror or exc}") from None
