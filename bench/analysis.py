"""Benchmark of the periodic analysis of large cells: ``python bench/analysis.py``.

``PeriodicAnalysis(array, solver="sparse")`` on disordered cells, first-order part
(differential law, characteristics) included, each case in its own process (peak RSS
of that process). Two solvers for the null spaces of E(0), measured in the same run:

* **lu**: the landed solver, :func:`granstress.core.linalg.sparse_subspaces` (one
  sparse LU of E(0) itself, block inverse iteration, gap-based rank decision);
* **lanczos**: the baseline, the previous solver (shift-invert Lanczos on the augmented
  matrix ``[[0, E], [E^T, 0]]`` with a fixed relative tolerance), kept below as
  :func:`lanczos_subspaces`, run up to a size cap.

Cells (``disordered``): supercells of the regular arrays of
:mod:`granstress.model.generators` with every grain centre and contact point moved by up
to ``amplitude`` (per grain, in units of the *primitive* cell's length scale) and every
frictionless normal tilted by about ``amplitude`` radians; an isostatic simple cubic
network of spheres (two contacts removed: rectangular E(0), one self-stress). Small
cells are also checked against the dense SVD (class and law).

Options: ``--quick`` (a minute), ``--repeat R`` (each case R times; min and max are
reported), ``--write`` (results to ``bench/results-analysis.json``; without it nothing
is written), ``--out FILE`` (results to FILE).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))


# ------------------------------------------------------------------ the baseline
def lanczos_subspaces(A, what: str, rtol: float = 1e-8, k0: int = 8, max_k=None, **_ignored):
    """The previous sparse solver, verbatim: shift-invert Lanczos on ``[[0, A], [A^T, 0]]``
    (one LU of the shifted augmented matrix in ``eigsh``, a second one for two steps of
    inverse iteration), rank = #{|eigenvalue| > rtol * max(s_max, 1)}."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import ArpackNoConvergence, eigsh, splu

    from granstress.core.linalg import RankDecision, Subspaces, orth

    A = sp.csr_array(A, dtype=float)
    m, n = A.shape
    B = sp.block_array([[None, A], [A.T, None]], format="csc")
    N = m + n
    smax = float(abs(eigsh(B, k=1, which="LA", return_eigenvectors=False, tol=1e-6)[0]))
    tol = rtol * max(smax, 1.0)
    tau = -0.5 * tol
    k = min(k0, N - 2)
    max_k = N - 2 if max_k is None else min(max_k, N - 2)
    while True:
        try:
            vals, vecs = eigsh(
                B, k=k, sigma=tau, which="LM", tol=1e-10, maxiter=500,
                ncv=min(N - 1, max(2 * k + 1, 24)),
            )  # fmt: skip
        except ArpackNoConvergence as exc:
            vals, vecs = exc.eigenvalues, exc.eigenvectors
            if len(vals) == 0 or np.all(np.abs(vals) <= tol):
                raise ValueError(f"{what}: the sparse eigensolver did not converge") from None
        order = np.argsort(np.abs(vals))
        vals, vecs = vals[order], vecs[:, order]
        zero = np.abs(vals) <= tol
        if not np.all(zero) or k >= max_k:
            break
        k = min(2 * k, max_k)
    nz = int(np.count_nonzero(zero))
    Z = vecs[:, zero]
    if nz:
        lu = splu((B - tau * sp.eye_array(N, format="csc")).tocsc())
        for _ in range(2):
            Z, _r = np.linalg.qr(lu.solve(Z))
    left, _ = orth(Z[:m], "left null", rtol=1e-6) if nz else (np.zeros((m, 0)), None)
    right, _ = orth(Z[m:], "right null", rtol=1e-6) if nz else (np.zeros((n, 0)), None)
    rank = n - right.shape[1]
    kept = float(np.min(np.abs(vals[~zero]))) if np.any(~zero) else None
    dropped = float(np.max(np.abs(vals[zero]))) if nz else (0.0 if rank < min(m, n) else None)
    dec = RankDecision(f"{what} (sparse)", rank, min(m, n), tol, kept, dropped, rtol)
    if right.shape[1] - left.shape[1] != n - m:
        raise ValueError(f"{what}: inconsistent sparse null spaces")
    return Subspaces(dec, right, left, np.zeros((m, 0)))


# ------------------------------------------------------------------------ cells
def disordered(name: str, diag: list[int], amplitude: float, seed: int):
    """Supercell ``diag`` of the regular array ``name`` with every grain and contact moved
    independently (:func:`granstress.model.generators.disordered_supercell`: the amplitude
    is per grain, in units of the primitive cell's length scale)."""
    from granstress.model.generators import disordered_supercell, generate

    return disordered_supercell(generate(name), diag, amplitude, seed)


def cubic_network(n: int, seed: int):
    """n^3 spheres at randomly moved simple cubic sites, nearest-neighbour contacts,
    two contacts removed: 3 N - 2 = 3 (N - 1) + 1 contacts (isostatic in the box, like
    a jammed backbone), rank 3 (N - 1), one self-stress."""
    from granstress.model.array import PeriodicArray

    rng = np.random.default_rng(seed)
    d = 3
    sites = np.array(np.meshgrid(*[np.arange(n)] * d, indexing="ij")).reshape(d, -1).T
    flat = lambda s: (s[:, 0] * n + s[:, 1]) * n + s[:, 2]  # noqa: E731
    centers = sites + 0.2 * rng.uniform(-1, 1, size=sites.shape)
    g, h, off = [], [], []
    for ax in range(d):
        t = sites.copy()
        t[:, ax] += 1
        g.append(flat(sites))
        h.append(flat(t % n))
        off.append(t // n)
    g, h, off = np.concatenate(g), np.concatenate(h), np.concatenate(off)
    keep = np.sort(rng.permutation(len(g))[2:])
    g, h, off = g[keep], h[keep], off[keep]
    lat = n * np.eye(d)
    branch = centers[h] + off @ lat - centers[g]
    return PeriodicArray(
        lat, tuple(f"g{i}" for i in range(n**d)), centers.astype(float),
        np.stack([g, h], 1), off, centers[g] + 0.5 * branch, branch,
        np.zeros(len(g), dtype=bool), f"cubic sphere network {n}^3, two contacts removed",
    )  # fmt: skip


def make(case: dict):
    if case["array"] == "cubic-network":
        return cubic_network(case["n"], case["seed"])
    return disordered(case["array"], case["diag"], case["amplitude"], case["seed"])


# ------------------------------------------------------------------------ a case
def run_case(case: dict) -> dict:
    """One analysis in this process; returns its numbers."""
    import granstress.periodic.analysis as pa

    arr = make(case)
    if case["solver"] == "lanczos":
        pa.sparse_subspaces = lanczos_subspaces
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0, c0 = time.perf_counter(), time.process_time()
    an = pa.PeriodicAnalysis(arr, solver="dense" if case["solver"] == "dense" else "sparse")
    an.compute()
    t1 = time.perf_counter()
    _ = an.differential_equations, an.characteristic_form, an.rays, an.force_balance_check
    t2, c2 = time.perf_counter(), time.process_time()
    dec = an.rank_decisions[0]
    N = an.constitutive_equations
    out = {
        **case,
        "grains": arr.n_grains,
        "contacts": arr.n_contacts,
        "unknowns": arr.n_unknowns,
        "equations": arr.n_equations,
        "wall_s": t2 - t0,
        "cpu_s": c2 - c0,
        "null_spaces_s": t1 - t0,
        "first_order_s": t2 - t1,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "rss_growth_mb": (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024,
        "class": an.class_,
        "self_stresses": an.self_stresses,
        "stress_dimension": an.stress_dimension,
        "smallest_kept": dec.smallest_kept,
        "largest_dropped": dec.largest_dropped,
        "gap_ratio": dec.gap_ratio if np.isfinite(dec.gap_ratio) else None,
        "residual": dec.residual,
        "clear": dec.clear,
        "law": np.einsum("aij,akl->ijkl", N, N).ravel().tolist(),
    }
    if case.get("decision"):
        # the previous rule: rank = #{s > 1e-8 * max(s_max, 1)}
        out["old_tolerance"] = 1e-8 * max(dec.s_max or 0.0, 1.0)
    return out


def child(case: dict, timeout: float) -> dict:
    """run_case in a fresh interpreter (clean peak RSS)."""
    try:
        proc = subprocess.run(
            [sys.executable, __file__, "--case", json.dumps(case)],
            capture_output=True, text=True, timeout=timeout, check=False,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return {**case, "error": f"over {timeout:.0f} s"}
    if proc.returncode != 0:
        return {**case, "error": proc.stderr.strip().splitlines()[-1][:200]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def plan(quick: bool) -> list[tuple[dict, tuple[str, ...]]]:
    """(cell, solvers) in order; the baseline only where it ends in about a minute."""
    tri = [(20, ("lu", "lanczos", "dense")), (40, ("lu", "lanczos")), (80, ("lu", "lanczos"))]
    fcc = [(4, ("lu", "lanczos", "dense")), (8, ("lu", "lanczos"))]
    if not quick:
        tri += [(120, ("lu", "lanczos")), (160, ("lu",)), (224, ("lu",)), (316, ("lu",))]
        fcc += [(10, ("lu", "lanczos")), (12, ("lu", "lanczos")), (16, ("lu",)), (21, ("lu",))]
    out = []
    for n, solvers in tri:
        cell = {"array": "triangular", "diag": [n, n + 1], "amplitude": 0.1, "seed": 1}
        out.append((cell, solvers))
    for n, solvers in fcc:
        cell = {"array": "fcc", "diag": [n, n, n + 1], "amplitude": 0.05, "seed": 1}
        out.append((cell, solvers))
    hc = 40 if quick else 160
    out.append(
        ({"array": "honeycomb", "diag": [hc, hc + 1], "amplitude": 0.05, "seed": 1}, ("lu",))
    )
    for n in (10,) if quick else (10, 22):
        out.append(({"array": "cubic-network", "n": n, "seed": 1}, ("lu",)))
    return out


def table(rows: list[dict]) -> str:
    """Markdown table: one line per cell, the baseline's time and the ratio beside."""
    head = (
        "| cell | grains | unknowns | time (s) | CPU (s) | first order (s) | peak RSS (MB) "
        "| baseline (s) | baseline / new | class (new) | class (baseline) | self-stresses "
        "| smallest kept | largest dropped | gap | residual |"
    )
    out = [head, "|" + "---|" * 16]
    by_cell: dict[str, dict[str, list[dict]]] = {}
    for r in rows:
        by_cell.setdefault(r["cell"], {}).setdefault(r["solver"], []).append(r)
    for name, solvers in by_cell.items():
        new = [r for r in solvers.get("lu", []) if "error" not in r]
        base = [r for r in solvers.get("lanczos", []) if "error" not in r]
        if not new:
            continue
        r = new[0]

        def span(rs: list[dict], key: str) -> str:
            v = [x[key] for x in rs]
            return f"{min(v):.3g}" if len(v) == 1 else f"{min(v):.3g}-{max(v):.3g}"

        bt = span(base, "wall_s") if base else ""
        ratio = (
            f"{min(x['wall_s'] for x in base) / min(x['wall_s'] for x in new):.1f}x" if base else ""
        )
        bclass = base[0]["class"] if base else ""
        peak = max(x["peak_rss_mb"] for x in new)
        err = [x["error"] for x in solvers.get("lanczos", []) if "error" in x]
        if err and not base:
            bt = f"({err[0]})"
        out.append(
            f"| {name} | {r['grains']:,} | {r['unknowns']:,} | {span(new, 'wall_s')} | "
            f"{span(new, 'cpu_s')} | {r['first_order_s']:.2g} | {peak:.0f} | "
            f"{bt} | {ratio} | {r['class']} | {bclass} | {r['self_stresses']} | "
            f"{r['smallest_kept']:.1e} | {r['largest_dropped']:.1e} | "
            f"{(r['gap_ratio'] or float('inf')):.1e} | {r['residual']:.1e} |"
        )
    return "\n".join(out)


def _e(v: float | None) -> str:
    return "none" if v is None else f"{v:.2e}"


def robustness(sizes: tuple[int, ...], seeds: int, timeout: float) -> list[dict]:
    """The rank decision over realisations and sizes of the disordered triangular cell
    (unknowns = equations, so generically exactly 2 self-stresses, class GL): class,
    the values either side of the gap, and whether the smallest kept value lies below
    the previous fixed tolerance ``1e-8 * max(s_max, 1)`` (which would have dropped it
    and called the cell DL)."""
    rows = []
    for n in sizes:
        for seed in range(seeds):
            cell = {"array": "triangular", "diag": [n, n + 1], "amplitude": 0.1, "seed": seed}
            r = child({**cell, "solver": "lu", "decision": True}, timeout)
            r["cell"] = f"triangular {n}x{n + 1} amp 0.1 seed {seed}"
            r.pop("law", None)
            rows.append(r)
            msg = r.get("error") or (
                f"{r['class']}, kept {_e(r['smallest_kept'])}, dropped "
                f"{_e(r['largest_dropped'])}, old tolerance {r['old_tolerance']:.2e}, "
                f"{r['cpu_s']:.1f} s CPU"
            )
            print(f"  {r['cell']:40s} {msg}", file=sys.stderr, flush=True)
    return rows


def robustness_table(rows: list[dict]) -> str:
    out = [
        "| cell | grains | class | self-stresses | smallest kept | largest dropped | gap "
        "| residual | old fixed tolerance | old rule's class |",
        "|" + "---|" * 10,
    ]
    for r in rows:
        if "error" in r:
            out.append(f"| {r['cell']} | | ({r['error']}) |" + " |" * 7)
            continue
        kept = r["smallest_kept"]
        old = "DL" if kept is not None and kept <= r["old_tolerance"] else r["class"]
        out.append(
            f"| {r['cell']} | {r['grains']:,} | {r['class']} | {r['self_stresses']} | "
            f"{_e(kept)} | {_e(r['largest_dropped'])} | {_e(r['gap_ratio'])} | "
            f"{r['residual']:.1e} | {r['old_tolerance']:.2e} | {old} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small cells only (about a minute)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per case (spread reported)")
    ap.add_argument("--write", action="store_true", help="write bench/results-analysis.json")
    ap.add_argument("--out", help="write the results to this file")
    ap.add_argument("--timeout", type=float, default=400.0, help="seconds per case")
    ap.add_argument(
        "--robustness",
        action="store_true",
        help="the rank decision over 5 realisations of disordered triangular cells up to "
        "1e5 grains (writes bench/results-analysis-robustness.json with --write)",
    )
    ap.add_argument("--case", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.case:
        print(json.dumps(run_case(json.loads(args.case))))
        return 0
    if args.robustness:
        sizes = (20, 40) if args.quick else (40, 80, 160, 316)
        rows = robustness(sizes, 5, args.timeout)
        print(robustness_table(rows))
        if args.write or args.out:
            out = Path(args.out) if args.out else HERE / "results-analysis-robustness.json"
            out.write_text(json.dumps(rows, indent=1))
            print(f"results written to {out}")
        return 0
    print(
        f"# periodic analysis of large cells ({'quick' if args.quick else 'full'}), "
        f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}",
        flush=True,
    )
    rows = []
    for cell, solvers in plan(args.quick):
        name = (
            f"{cell['array']} {'x'.join(map(str, cell['diag']))} amp {cell['amplitude']}"
            if "diag" in cell
            else f"cubic sphere network {cell['n']}^3 - 2 contacts"
        )
        dense_law = None
        for solver in solvers:
            for _ in range(args.repeat if solver == "lu" else 1):
                r = child({**cell, "solver": solver}, args.timeout)
                r["cell"] = name
                rows.append(r)
                msg = r.get("error") or (
                    f"{r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU, {r['class']}, "
                    f"gap {r['gap_ratio'] or float('inf'):.1e}"
                )
                print(f"  {name:40s} {solver:8s} {msg}", file=sys.stderr, flush=True)
                if "error" in r:
                    break
            if solver == "dense" and "error" not in r:
                dense_law = np.array(r["law"])
        if dense_law is not None:
            for r in rows:
                if r["cell"] == name and r["solver"] != "dense" and "error" not in r:
                    r["law_difference_vs_dense"] = float(
                        np.max(np.abs(np.array(r["law"]) - dense_law))
                    )
    for r in rows:
        r.pop("law", None)
    print(table(rows))
    checks = [r for r in rows if "law_difference_vs_dense" in r]
    for r in checks:
        print(
            f"\n{r['cell']}: {r['solver']} vs dense SVD, largest difference of the law "
            f"projectors {r['law_difference_vs_dense']:.1e}",
            end="",
        )
    print()
    out = Path(args.out) if args.out else (HERE / "results-analysis.json" if args.write else None)
    if out is not None:
        out.write_text(json.dumps(rows, indent=1))
        print(f"results written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
