"""Closed forms of Ball & Grinev against the engine: the summary table of docs/examples.md.

For every closed form, random geometries of its family are built with
:mod:`granstress.model.generators`, analysed by the engine, and the distance between
the span of the closed-form equations and the span of the engine's constitutive
equations is measured (:func:`granstress.periodic.closedforms.subspace_distance`: the
sine of the largest principal angle, 1.0 when the dimensions differ).

Usage::

    .venv/bin/python bench/closedforms.py              # 200 seeds per family (about a minute)
    .venv/bin/python bench/closedforms.py --seeds 20   # the tests' size, a few seconds

Prints one Markdown table: closed form, number of geometries, largest and smallest
distance.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from granstress import analyze
from granstress.model import generators as G
from granstress.periodic import closedforms as CF

#: Rows of the table: key -> description.
ROWS = {
    "triangular": "triangular `Tr(P.S) = 0` (tilted and fully random normals)",
    "fcc": "fcc circuits, self-normalised (same)",
    "fcc literal": "fcc circuits, paper's literal scaling (where it exists)",
    "spheres": "cubic / square spheres `span{a_i a_i}`",
    "honeycomb": "honeycomb eq. 13 (midpoint intercell contacts)",
    "diamond eq14": "diamond eq. 14, rank 2, against the engine's two N (mixed)",
    "diamond jittered, torque law": "exact torque law, diamond with jittered contacts (GL)",
    "honeycomb jittered": "honeycomb eq. 13 with jittered contacts (expected not to apply)",
}


def distances(seeds: int, rng_seed: int = 0) -> dict[str, list[float]]:
    """Subspace distance of every closed form to the engine, per family."""
    rng = np.random.default_rng(rng_seed)

    def dist(eqs, a):
        return CF.subspace_distance(eqs, analyze(a).constitutive_equations)

    def renormal(b):
        return G.one_grain_array(b.lattice, b.offsets, b.points, rng.normal(size=b.normals.shape))

    rows: dict[str, list[float]] = {k: [] for k in ROWS}
    for s in range(seeds):
        for a in (G.triangular(seed=s, normal_tilt=0.3), renormal(G.triangular(seed=s))):
            rows["triangular"].append(dist(CF.triangular_law(a), a))
        for a in (G.fcc(seed=s, normal_tilt=0.4), renormal(G.fcc(seed=s))):
            rows["fcc"].append(dist(CF.fcc_circuit_equations(a), a))
            lit = CF.fcc_paper_equations(a)
            if lit is not None:
                rows["fcc literal"].append(dist(lit, a))
        for a in (G.cubic(distortion=0.3, seed=s), G.square_disks(distortion=0.3, seed=s)):
            rows["spheres"].append(dist(CF.cubic_law(a), a))
        a = G.honeycomb(c=rng.uniform(-0.2, 0.2, 2), seed=s, distortion=0.2)
        rows["honeycomb"].append(dist(CF.honeycomb_law(a), a))
        a = G.diamond(c=rng.uniform(-0.2, 0.2, 3), seed=s, distortion=0.2)
        rows["diamond eq14"].append(dist(CF.diamond_law(a), a))
        a = G.diamond(c=rng.uniform(-0.2, 0.2, 3), seed=s, contact_jitter=0.1)
        rows["diamond jittered, torque law"].append(dist(CF.torque_law(a), a))
        a = G.honeycomb(c=rng.uniform(-0.2, 0.2, 2), seed=s, contact_jitter=0.1)
        rows["honeycomb jittered"].append(dist(CF.honeycomb_law(a), a))
    return rows


def table(rows: dict[str, list[float]]) -> str:
    """The Markdown table of the distances."""
    out = ["| closed form | geometries | max distance | min distance |", "|---|---:|---:|---:|"]
    for key, values in rows.items():
        out.append(f"| {ROWS[key]} | {len(values)} | {max(values):.1e} | {min(values):.1e} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=200, help="random geometries per family")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    print(table(distances(args.seeds)))
    print(f"\n{args.seeds} seeds per family, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
