"""Benchmark of the periodic analysis of large cells: dense SVD against sparse
shift-invert Lanczos (``PeriodicAnalysis(solver=...)``), on n x (n+1) supercells of a
random GL triangular array. Run by ``bench/run.py``; alone: ``python bench/analysis.py``.

Both solvers run in this process on the same arrays; the dense one stops at the size
where it takes about a minute. Printed: Markdown table with the time ratio and the
largest difference between the two constitutive-law projectors.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))


def run(quick: bool) -> list[dict]:
    """Time both solvers; returns one row per cell size."""
    import numpy as np

    from granstress.model.generators import generate
    from granstress.periodic.analysis import analyze

    base = generate("triangular", seed=3)
    sizes = (10, 20, 30) if quick else (10, 20, 40, 80, 120)
    dense_cap = 20 if quick else 40
    rows = []
    for n in sizes:
        arr = base.supercell(np.diag([n, n + 1]))
        t0 = time.perf_counter()
        sp = analyze(arr, solver="sparse")
        ts = time.perf_counter() - t0
        row = {
            "cells": n * (n + 1),
            "unknowns": arr.n_unknowns,
            "sparse_s": ts,
            "class": sp.class_,
            "self_stresses": sp.self_stresses,
            "gap_ratio": sp.rank_decisions[0].gap_ratio,
        }
        if n <= dense_cap:
            t0 = time.perf_counter()
            de = analyze(arr, solver="dense")
            row["dense_s"] = time.perf_counter() - t0
            Pd = np.einsum("aij,akl->ijkl", de.constitutive_equations, de.constitutive_equations)
            Ps = np.einsum("aij,akl->ijkl", sp.constitutive_equations, sp.constitutive_equations)
            row["law_difference"] = float(np.max(np.abs(Pd - Ps)))
            row["same_class"] = de.class_ == sp.class_
        rows.append(row)
        print(f"  analysis {arr.n_unknowns:>7,d} unknowns: sparse {ts:.2f} s", file=sys.stderr)
    return rows


def table(rows: list[dict]) -> str:
    """Markdown table of the rows."""
    out = [
        "| unknowns | sparse (s) | dense (s) | dense / sparse | law difference | class | gap |",
        "|---:|---:|---:|---:|---:|---|---:|",
    ]
    for r in rows:
        d = r.get("dense_s")
        dense = "" if d is None else f"{d:.3g}"
        ratio = "" if d is None else f"{d / r['sparse_s']:.2g}x"
        diff = "" if d is None else f"{r['law_difference']:.1e}"
        out.append(
            f"| {r['unknowns']} | {r['sparse_s']:.3g} | {dense} | {ratio} | {diff} | "
            f"{r['class']} | {r['gap_ratio']:.1e} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(HERE / "results-analysis.json"))
    args = ap.parse_args(argv)
    rows = run(args.quick)
    print(table(rows))
    Path(args.out).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
