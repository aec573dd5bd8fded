"""Jamming times: ``python bench/jam.py [--quick] [--sizes N ...] [--out FILE]``.

Every case makes a jammed packing at a target pressure twice, on the same initial
state (same seed): with the numpy engine (:func:`granstress.model.packings.jamming.jam`,
FIRE plus Newton down to round-off) and, as the baseline in the same run, with the
LAMMPS engine (:func:`granstress.model.packings.lammps_engine.jam_lammps`, LAMMPS's
own FIRE, in-process on one core). It reports the wall-clock time, the minimiser
steps, the residual reached (largest net force on a grain over the mean contact force)
beside its round-off estimate, the excess contacts, and the ratio numpy / LAMMPS time.

Targets (issue 8): 10^3 disks at p = 1e-4 in under 30 s, 10^4 in minutes. The default
cases are 10^3 and 10^4 disks (harmonic, p = 1e-4) and 10^3 spheres (Hertzian,
p = 1e-4). ``--quick``: 10^3 disks only. The table is printed in Markdown; the numbers
are written as JSON only with ``--out FILE`` (after every case, so that an interrupted
run keeps what it measured; ``bench/results-jam.json`` holds the committed ones).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

from granstress.model.packings import jamming as J  # noqa: E402
from granstress.model.packings import lammps_engine as E  # noqa: E402

#: (dimension, grains, pressure, law, engines)
CASES = (
    (2, 1000, 1e-4, "harmonic", ("numpy", "lammps")),
    (3, 1000, 1e-4, "hertz", ("numpy", "lammps")),
    (2, 10000, 1e-4, "harmonic", ("numpy", "lammps")),
)


def one(engine: str, d: int, n: int, p: float, law: str, seed: int) -> dict:
    """Time one packing."""
    t0 = time.perf_counter()
    if engine == "numpy":
        r = J.jam(d, n, p, law=law, seed=seed)
    else:
        r = E.jam_lammps(d, n, p, law=law, seed=seed)
    seconds = time.perf_counter() - t0
    return {
        "engine": engine,
        "dimension": d,
        "grains": n,
        "pressure_target": p,
        "law": law,
        "seed": seed,
        "seconds": seconds,
        "pressure": r.pressure,
        "packing_fraction": r.packing_fraction,
        "iterations": r.iterations,
        "minimisations": r.minimisations,
        "residual": r.residual,
        "roundoff_residual": r.roundoff_residual,
        "backbone": r.grains,
        "rattlers": r.rattlers,
        "excess_contacts": r.excess_contacts,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10^3 disks only")
    ap.add_argument("--sizes", type=int, nargs="*", help="2D harmonic cases of these sizes")
    ap.add_argument("--small", action="store_true", help="the 10^3 cases (2D and 3D) only")
    ap.add_argument("--engines", nargs="*", choices=("numpy", "lammps"), help="only these")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", metavar="FILE", help="write the numbers as JSON here")
    args = ap.parse_args(argv)
    cases = CASES[:1] if args.quick else CASES[:2] if args.small else CASES
    if args.sizes:
        cases = tuple((2, n, 1e-4, "harmonic", ("numpy", "lammps")) for n in args.sizes)
    rows = []
    print(
        "| case | engine | seconds | steps | minimisations | residual | round-off | "
        "excess contacts | phi | numpy / LAMMPS |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for d, n, p, law, engines in cases:
        if args.engines:
            engines = tuple(e for e in engines if e in args.engines)
        got = {}
        for engine in engines:
            row = one(engine, d, n, p, law, args.seed)
            got[engine] = row
            rows.append(row)
        ratio = (
            got["numpy"]["seconds"] / got["lammps"]["seconds"]
            if "numpy" in got and "lammps" in got
            else None
        )
        for engine, row in got.items():
            rt = f"{ratio:.2f}" if ratio is not None and engine == "numpy" else ""
            print(
                f"| {n} {'disks' if d == 2 else 'spheres'}, {law}, p = {p:g} | {engine} | "
                f"{row['seconds']:.2f} | {row['iterations']} | {row['minimisations']} | "
                f"{row['residual']:.1e} | {row['roundoff_residual']:.1e} | "
                f"{row['excess_contacts']} | {row['packing_fraction']:.5f} | {rt} |",
                flush=True,
            )
        if ratio is not None:
            got["numpy"]["numpy_over_lammps"] = ratio
        if args.out:
            write(args, rows)
    return 0


def write(args: argparse.Namespace, rows: list[dict]) -> None:
    """Write the cases measured so far as JSON."""
    if args.out:
        meta = {
            "python": sys.version.split()[0],
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "load_average": os.getloadavg(),
            "command": "python bench/jam.py " + " ".join(sys.argv[1:]),
        }
        Path(args.out).write_text(json.dumps({"meta": meta, "cases": rows}, indent=2) + "\n")


if __name__ == "__main__":
    sys.exit(main())
