"""Jamming benchmark: ``python bench/jam.py [--quick] [--cases ...] [--seeds ...] [--out FILE]``.

Every case makes jammed packings at a target pressure from the same initial states
(the same seeds) with every engine, in the same run:

* ``numba``: the built-in protocol with the compiled FIRE loop (the default engine of
  :func:`granstress.model.packings.jamming.jam`);
* ``numpy``: the same protocol in pure numpy (small cases only, unless asked for);
* ``lammps``: the LAMMPS engine as it is set up now (:class:`~granstress.model.packings.
  lammps_engine.LammpsSettings`: CG for the coarse minimisations, FIRE with the time
  step set from the stiffest contact for the polish);
* ``lammps-fire``: LAMMPS FIRE for every minimisation, same time step;
* ``lammps-default``: LAMMPS FIRE with LAMMPS's default time step 0.005 (the
  engine's previous setting);
* ``base``: with ``--baseline-src PATH``, the ``jam`` of another source tree (an older
  commit checked out with ``git worktree``) in a subprocess, on the same seeds.

It reports wall-clock and CPU seconds (the CPU seconds of this process: LAMMPS runs
in it), the minimiser steps, minimisations, the residual reached, the excess contacts
and the packing fraction, the ratios to the ``lammps`` row of the same case and seed,
and the machine's load average before and after each row: on a shared machine compare
ratios measured in the same run, not absolute times.

``--collapse``: the finite-size collapse of Goodrich et al. (PRL 109, 095704, 2012):
the excess contacts per grain times N, ``Delta z N = 2 (C - C_iso)``, against
``p N**2``, for N = 256 .. 4096 (``--collapse-sizes``) over pressures and seeds, with
the numba engine; written to ``--out`` and drawn with ``--figure``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

from granstress.model.packings import jamming as J  # noqa: E402

#: (dimension, grains, pressure, law)
CASES = {
    "disks-1e3": (2, 1000, 1e-4, "harmonic"),
    "spheres-1e3": (3, 1000, 1e-4, "hertz"),
    "disks-1e4": (2, 10000, 1e-4, "harmonic"),
    "spheres-1e4": (3, 10000, 1e-4, "harmonic"),
    "spheres-hertz-1e4": (3, 10000, 1e-4, "hertz"),
}

ENGINES = ("numba", "numpy", "lammps", "lammps-fire", "lammps-default", "base")

BASE_CODE = """
import json, os, sys, time
from granstress.model.packings.jamming import jam
d, n, p, law, seed = json.loads(sys.argv[1])
t0 = time.perf_counter()
r = jam(d, n, p, law=law, seed=seed)
t = os.times()
print(json.dumps({"seconds": time.perf_counter() - t0, "cpu": t.user + t.system,
    "pressure": r.pressure, "packing_fraction": r.packing_fraction,
    "iterations": r.iterations, "minimisations": r.minimisations, "residual": r.residual,
    "backbone": r.grains, "excess_contacts": r.excess_contacts}))
"""


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


def one(engine: str, d: int, n: int, p: float, law: str, seed: int, base_src: str | None) -> dict:
    """One packing with one engine; the numbers of the row."""
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), _cpu()
    if engine == "base":
        env = dict(os.environ, PYTHONPATH=str(base_src), OPENBLAS_NUM_THREADS="1")
        out = subprocess.run(
            [sys.executable, "-c", BASE_CODE, json.dumps([d, n, p, law, seed])],
            capture_output=True,
            text=True,
            env=env,
            check=True,
        )
        got = json.loads(out.stdout.strip().splitlines()[-1])
        seconds, cpu = got.pop("seconds"), got.pop("cpu")
    else:
        if engine.startswith("lammps"):
            from granstress.model.packings import lammps_engine as E

            settings = {
                "lammps": E.LammpsSettings(),
                "lammps-fire": E.LammpsSettings(coarse_style="fire"),
                "lammps-default": E.LammpsSettings(coarse_style="fire", timestep=0.005),
            }[engine]
            r = E.jam_lammps(d, n, p, law=law, seed=seed, settings=settings)
        else:
            r = J.jam(d, n, p, law=law, seed=seed, engine=engine)
        seconds, cpu = time.perf_counter() - t0, _cpu() - c0
        got = {
            "pressure": r.pressure,
            "packing_fraction": r.packing_fraction,
            "iterations": r.iterations,
            "minimisations": r.minimisations,
            "residual": r.residual,
            "backbone": r.grains,
            "excess_contacts": r.excess_contacts,
        }
    return {
        "engine": engine,
        "dimension": d,
        "grains": n,
        "pressure_target": p,
        "law": law,
        "seed": seed,
        "seconds": seconds,
        "cpu_seconds": cpu,
        "load_before": load0,
        "load_after": os.getloadavg()[0],
        **got,
    }


def collapse(sizes: list[int], pressures: list[float], seeds: list[int], rows: list) -> None:
    """Delta z N against p N**2 (2D harmonic disks, numba engine)."""
    print("| N | p | seed | p N^2 | Delta z N | phi | seconds |")
    print("|---|---|---|---|---|---|---|")
    for n in sizes:
        for p in pressures:
            for seed in seeds:
                t0 = time.perf_counter()
                r = J.jam(2, n, p, seed=seed)
                dz_n = 2.0 * r.excess_contacts * n / r.grains
                row = {
                    "grains": n,
                    "pressure_target": p,
                    "pressure": r.pressure,
                    "seed": seed,
                    "backbone": r.grains,
                    "excess_contacts": r.excess_contacts,
                    "delta_z_N": dz_n,
                    "p_N2": r.pressure * n * n,
                    "packing_fraction": r.packing_fraction,
                    "seconds": time.perf_counter() - t0,
                    "load": os.getloadavg()[0],
                }
                rows.append(row)
                print(
                    f"| {n} | {p:g} | {seed} | {row['p_N2']:.3g} | {dz_n:.3g} | "
                    f"{r.packing_fraction:.5f} | {row['seconds']:.1f} |",
                    flush=True,
                )


def figure(rows: list[dict], path: str) -> None:
    """The collapse: mean Delta z N (with its standard error) against p N^2 per N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for n in sorted({r["grains"] for r in rows}):
        pts = {}
        for r in rows:
            if r["grains"] == n:
                pts.setdefault(r["pressure_target"], []).append(r)
        xs, ys, es = [], [], []
        for _p, group in sorted(pts.items()):
            xs.append(np.mean([g["p_N2"] for g in group]))
            v = np.array([g["delta_z_N"] for g in group])
            ys.append(v.mean())
            es.append(v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else 0.0)
        ax.errorbar(xs, ys, yerr=es, marker="o", ls="-", capsize=2, label=f"N = {n}")
    lo, hi = min(r["p_N2"] for r in rows), max(r["p_N2"] for r in rows)
    xx = np.logspace(np.log10(lo), np.log10(hi))
    ax.plot(xx, 2.0 * np.sqrt(xx), "k--", lw=0.8, label="slope 1/2")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("p N²")
    ax.set_ylabel("Δz N")
    ax.set_title("2D harmonic disks: finite-size collapse")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10^3 disks, numba and lammps")
    ap.add_argument("--cases", nargs="*", choices=tuple(CASES), help="cases (default 10^3)")
    ap.add_argument("--engines", nargs="*", choices=ENGINES, help="engines")
    ap.add_argument("--seeds", type=int, nargs="*", default=[1, 2, 3])
    ap.add_argument("--baseline-src", metavar="PATH", help="src folder of the base engine")
    ap.add_argument("--collapse", action="store_true", help="the finite-size collapse")
    ap.add_argument("--collapse-sizes", type=int, nargs="*", default=[256, 1024, 4096])
    ap.add_argument("--collapse-pressures", type=float, nargs="*", default=[1e-5, 1e-4, 1e-3])
    ap.add_argument("--figure", metavar="PNG", help="draw the collapse here")
    ap.add_argument("--out", metavar="FILE", help="write the numbers as JSON here")
    args = ap.parse_args(argv)
    rows: list[dict] = []
    if args.collapse:
        collapse(args.collapse_sizes, args.collapse_pressures, args.seeds, rows)
        write(args, rows)
        if args.figure:
            figure(rows, args.figure)
        return 0
    names = ["disks-1e3"] if args.quick else (args.cases or ["disks-1e3", "spheres-1e3"])
    engines = args.engines or (
        ("numba", "lammps") if args.quick else ("numba", "numpy", "lammps", "lammps-fire")
    )
    if "base" in engines and not args.baseline_src:
        ap.error("the base engine needs --baseline-src")
    print(
        "| case | seed | engine | seconds | CPU s | steps | minimisations | residual | "
        "excess | phi | CPU / lammps | load |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        d, n, p, law = CASES[name]
        for seed in args.seeds:
            got = {}
            for engine in sorted(engines, key=lambda e: e != "lammps"):  # the reference first
                if engine == "numpy" and n > 1000 and not args.engines:
                    continue
                row = one(engine, d, n, p, law, seed, args.baseline_src)
                row["case"] = name
                got[engine] = row
                rows.append(row)
                ref = got.get("lammps")
                ratio = row["cpu_seconds"] / ref["cpu_seconds"] if ref else None
                if ratio is not None:
                    row["cpu_over_lammps"] = ratio
                print(
                    f"| {name} | {seed} | {engine} | {row['seconds']:.1f} | "
                    f"{row['cpu_seconds']:.1f} | {row['iterations']} | {row['minimisations']} | "
                    f"{row['residual']:.1e} | {row['excess_contacts']} | "
                    f"{row['packing_fraction']:.5f} | "
                    f"{'' if ratio is None else f'{ratio:.2f}'} | {row['load_after']:.1f} |",
                    flush=True,
                )
                write(args, rows)
    return 0


def write(args: argparse.Namespace, rows: list[dict]) -> None:
    """Write the rows measured so far as JSON."""
    if args.out:
        meta = {
            "python": sys.version.split()[0],
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "load_average": os.getloadavg(),
            "command": "python bench/jam.py " + " ".join(sys.argv[1:]),
        }
        Path(args.out).write_text(json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    sys.exit(main())
