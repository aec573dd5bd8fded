"""Resource estimates against what the work really takes, measured in the same run.

``python bench/estimates.py [--quick] [--out bench/results-estimates.json]``

For each estimate made before a computation starts (the refusals of
:func:`granstress.core.estimates.check_fits` rest on them) the script runs the
computation and prints measured / estimated for the peak memory (traced by
``tracemalloc``) and the wall time, with the load average beside them:

* reading a text file (LAMMPS dump, table): ``TEXT_MEMORY_FACTOR`` /
  ``TABLE_MEMORY_FACTOR`` times the size;
* the periodic contact search of an import (:func:`search_estimate`) on jittered
  simple cubic and square lattices with cutoffs of 1 to 6 spacings;
* supercells (:func:`granstress.model.sizes.supercell_estimate`);
* Bloch scans (:func:`granstress.periodic.bloch.bloch_scan_estimate`), dense and
  sparse.

Times are taken without ``tracemalloc`` (a second run), memory with it. A ratio
below 1 means the estimate is conservative.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from granstress.model.generators import generate, supercell_matrix
from granstress.model.packings.importing import search_estimate
from granstress.model.packings.lammps import read_dump
from granstress.model.packings.raw import (
    READ_CHUNK,
    TEXT_BYTES_PER_SECOND,
    TEXT_MEMORY_FACTOR,
    RawPacking,
)
from granstress.model.packings.spheres import find_contacts
from granstress.model.packings.table import TABLE_MEMORY_FACTOR, read_table
from granstress.model.sizes import supercell_estimate
from granstress.periodic.bloch import bloch_scan, bloch_scan_estimate


def measure(fn) -> tuple[float, float]:
    """(peak traced bytes, seconds) of ``fn()``: the time from an untraced run."""
    t = time.perf_counter()
    fn()
    seconds = time.perf_counter() - t
    tracemalloc.start()
    try:
        fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return float(peak), seconds


def row(kind: str, case: str, est_bytes: float, est_s: float, peak: float, secs: float) -> dict:
    out = {
        "kind": kind,
        "case": case,
        "estimated_bytes": est_bytes,
        "measured_bytes": peak,
        "memory_ratio": peak / est_bytes,
        "estimated_seconds": est_s,
        "measured_seconds": secs,
        "time_ratio": secs / est_s if est_s > 0 else None,
        "load_average": os.getloadavg()[0],
    }
    tr = "-" if out["time_ratio"] is None else f"{out['time_ratio']:.2f}"
    print(
        f"| {kind} | {case} | {peak / 2**20:.1f} / {est_bytes / 2**20:.1f} MiB = "
        f"{out['memory_ratio']:.2f} | {secs:.2f} / {est_s:.2f} s = {tr} | "
        f"{out['load_average']:.1f} |",
        flush=True,
    )
    return out


def reading(folder: Path, n: int) -> list[dict]:
    rng = np.random.default_rng(0)
    L = n ** (1 / 3)
    x = (rng.random((n, 3)) * L).tolist()
    dump = folder / "r.dump"
    with open(dump, "w") as fh:
        fh.write(
            f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n"
            f"0 {L!r}\n0 {L!r}\n0 {L!r}\nITEM: ATOMS id type radius x y z\n"
        )
        for k, (a, b, c) in enumerate(x):
            fh.write(f"{k + 1} 1 0.3 {a!r} {b!r} {c!r}\n")
    table = folder / "r.txt"
    with open(table, "w") as fh:
        for a, b, c in x:
            fh.write(f"{a!r} {b!r} {c!r} 0.3\n")
    out = []
    for kind, path, factor, fn in (
        ("read", dump, TEXT_MEMORY_FACTOR, lambda: read_dump(dump)),
        ("read", table, TABLE_MEMORY_FACTOR, lambda: read_table(table, [L, L, L])),
    ):
        size = path.stat().st_size
        peak, secs = measure(fn)
        est_bytes = factor * size + 2 * READ_CHUNK
        est_s = size / TEXT_BYTES_PER_SECOND
        out.append(row(kind, f"{path.suffix} of {n} atoms", est_bytes, est_s, peak, secs))
    return out


def searches(quick: bool) -> list[dict]:
    cases = [(3, 20, 0.51), (3, 20, 1.5), (2, 100, 0.51), (2, 100, 3.0)]
    if not quick:
        cases += [(3, 40, 0.51), (2, 300, 0.51), (3, 8, 1.5), (2, 20, 3.0)]
    out = []
    for d, n, rad in cases:
        g = np.array(list(itertools.product(range(n), repeat=d)), dtype=float)
        g += 0.01 * np.random.default_rng(0).random(g.shape)
        L = np.eye(d) * n
        r = np.full(len(g), rad)
        raw = RawPacking(L, np.zeros(d), g, r, list(range(len(g))), None, None, 1, "table")
        est = search_estimate(raw)
        peak, secs = measure(lambda L=L, g=g, r=r: find_contacts(L, g, r))
        case = f"{d}D, {len(g)} grains, cutoff {2 * rad:g}"
        out.append(row("contact search", case, est.bytes, est.seconds, peak, secs))
    return out


def supercells(quick: bool) -> list[dict]:
    cases = [("square_disks", 60), ("fcc", 12), ("honeycomb", 40)]
    if not quick:
        cases += [("square_disks", 200), ("fcc", 24), ("diamond", 16)]
    out = []
    for name, n in cases:
        a = generate(name)
        S = supercell_matrix([n] * a.dimension, a.dimension)
        est = supercell_estimate(a, S)
        peak, secs = measure(lambda a=a, S=S: a.supercell(S))
        case = f"{name} x {n}^{a.dimension}"
        out.append(row("supercell", case, est.bytes, est.seconds, peak, secs))
    return out


def scans(quick: bool) -> list[dict]:
    cases = [("disks_triangular", 1, 16), ("disks_triangular", 12, 4)]
    if not quick:
        cases += [("disks_triangular", 24, 4), ("fcc", 1, 8)]
    out = []
    for name, n, N in cases:
        a = generate(name)
        if n > 1:
            a = a.supercell(supercell_matrix([n] * a.dimension, a.dimension))
        est = bloch_scan_estimate(a, N)
        peak, secs = measure(lambda a=a, N=N: bloch_scan(a, N))
        case = f"{name} x {n}^{a.dimension} ({a.n_unknowns} unknowns), {N}^{a.dimension} grid"
        out.append(row("Bloch scan", case, est.bytes, est.seconds, peak, secs))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="the smaller cases only")
    p.add_argument("--out", default=None, help="write the rows as JSON here")
    args = p.parse_args(argv)
    print("| estimate | case | memory measured / estimated | time measured / estimated | load |")
    print("|---|---|---|---|---|")
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        rows += reading(Path(tmp), 20_000 if args.quick else 200_000)
    rows += searches(args.quick)
    rows += supercells(args.quick)
    rows += scans(args.quick)
    if args.out:
        doc = {"command": " ".join(["python", "bench/estimates.py", *sys.argv[1:]]), "rows": rows}
        Path(args.out).write_text(json.dumps(doc, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
