"""``granstress modes FILE [--layer I J] [--depth H] [--plot out.png] [--json]``.

The Bloch modes of a 2D periodic array along the depth of a slab cut with the given
layer vector: for every wavenumber q along the layers, the roots k_z of
det E(q, k_z) = 0, classified as propagating, decaying or growing with depth
(:mod:`granstress.transmission.dispersion`). It tells, before solving any slab, whether a
top-loaded slab is stable, and which rays its small-q branches carry.

The computation, its memory and time estimate, the unit handling and the
stable/unstable verdict are the library's :func:`granstress.transmission.modes.modes`;
this module parses the options and renders the result. A sampling that cannot fit is
refused before anything is computed; a slow one reports progress on standard error.
The figure is written exactly at the path given, after standard output
(:mod:`granstress.cli.common`).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from granstress.cli.common import (
    NEGATIVE_NUMBER,
    Outputs,
    Progress,
    add_no_progress,
    check_plot_path,
    emit,
    parse_int,
    safe_text,
)

__all__ = ["MAX_DEPTH", "MAX_LAYER_INDEX", "register", "run"]

#: Largest ``--depth`` (layers) and ``|I|``, ``|J|`` of ``--layer``
#: (the same as :mod:`granstress.transmission.modes`, kept here so that the parser
#: does not import the library).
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
    add_no_progress(p)
    p.add_argument("--json", action="store_true", help="print the machine-readable report")
    p.set_defaults(func=run)
    return p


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
    from granstress.core.estimates import check_fits
    from granstress.core.serialize import dumps
    from granstress.model.io import load_array
    from granstress.model.scale import normalise
    from granstress.transmission.modes import estimate_modes, modes

    plot_path = check_plot_path(args.plot, "plot", inputs=(args.file,))
    layer = tuple(parse_int(v, "layer", low=-MAX_LAYER_INDEX, high=MAX_LAYER_INDEX)
                  for v in args.layer)  # fmt: skip
    n = parse_int(args.samples, "samples", low=3, high=10**15)
    depth = parse_int(args.depth, "depth", low=1, high=MAX_DEPTH)
    array = load_array(args.file)
    if array.dimension == 2 and abs(math.gcd(*layer)) == 1:
        est = estimate_modes(normalise(array).array, n, layer)
        check_fits(est, "samples", "use fewer --samples")
    else:
        est = None  # refused by the library with the reason
    show = not getattr(args, "no_progress", False)
    with Progress("modes", est, enabled=show, stage="sampling", lead="sampling ") as prog:
        result = modes(array, layer, samples=n, depth=depth, progress=prog)
    report = result.to_dict()
    text = dumps(report) if args.json else _summary(report, result.stability_line())
    with Outputs() as outputs:
        if plot_path is not None:
            title = safe_text(array.description or args.file)
            _plot(result, plot_path, f"{title} (layer {layer[0]} {layer[1]})", outputs)
        emit(text, outputs)
    return 0


def _summary(r: dict, verdict: str) -> str:
    lines = [
        f"slab layers along {r['layer']}: {r['modes']} depth modes per wavenumber",
        verdict,
    ]
    if r["small_q_rays"]:
        lines.append("rays of the small-q branches (into the slab):")
        for t in r["small_q_rays"]:
            ang = math.degrees(math.atan2(t[1], t[0]))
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


def _plot(result: Any, path: Path, title: str, outputs: Outputs) -> None:
    import matplotlib.pyplot as plt

    ax_re, _ = result.plot(title=title)
    fig = ax_re.figure
    try:
        outputs.stage(path, lambda tmp: fig.savefig(tmp, dpi=120, format=path.suffix[1:]), "plot")
    finally:
        plt.close(fig)
