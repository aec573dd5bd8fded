"""Benchmark of the Bloch scan and of the measured-forces check on jammed packings:
``python bench/bloch.py``.

Packings: harmonic jammed disk packings (``granstress.model.packings.jamming.jam``,
d = 2, p = 1e-3, seed 1) of 300 and 1000 grains, and the 10 x 1 supercell of the
1000-grain one (9740 grains: a jammed configuration of 10^4 grains without 25 minutes of
jamming on a shared machine; ``--quick`` leaves it out), with their contact forces, or
the packing files given with ``--packing FILE`` (repeatable). A failure of one stage is
recorded in the row (``forces_error``) and the rest still runs.
Measured in the same run:

* **forces**: ``measured_forces(packing, solver="sparse")`` (the sparse analysis of
  E(0) included) and the prediction error of the forces (self-stresses outnumber the
  stresses above isostaticity, so the check reports the part outside the self-stresses);
* **per k**: the smallest displacement-side singular values of E(k) at one generic
  wavevector, by the landed sparse path (LU of ``E E^H + tau I`` with a symmetric
  minimum-degree ordering, shift-invert Lanczos, Rayleigh-Ritz on ``E^H``) against two
  baselines: the same path with SuperLU's default column ordering (COLAMD, what
  ``splu`` does unasked), and a dense SVD of E(k) (up to 1000 unknowns); ratios reported;
* **scan**: ``bloch_scan(packing, 4)`` (16 points, 10 distinct under k -> -k).

BLAS runs on one thread (``OPENBLAS_NUM_THREADS=1`` unless set): on a shared,
oversubscribed machine OpenBLAS threads spinning in ARPACK's many small BLAS calls make
the sparse path some 30 times slower (measured: 3.6 s against 0.1 s for one wavevector
of a 288-grain packing under a load of 12 on 2 cores). The dense baseline then runs on
one thread too.

``--survey`` instead runs the physics survey of ``docs/forces.md``: 64-disk harmonic
packings, seeds 0-7 at p = 1e-2, 1e-3, 1e-4, 1e-5, each with its excess contacts,
measured-forces check and an 8 x 8 Bloch scan (first-order tiling rigidity against the
counting ``Nc >= 2N``), one JSON row per packing and a summary per pressure.

Options: ``--quick`` (300 and 1000 grains), ``--survey``, ``--packing FILE``,
``--write`` (results to ``bench/results-bloch.json``; without it nothing is written).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))


def colamd_values(E, p: int, tau: float) -> np.ndarray:
    """The baseline: the landed sparse path with SuperLU's default ordering (COLAMD)."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import LinearOperator, eigsh, splu

    m = E.shape[0]
    EH = E.conj().T.tocsr()
    H = (E @ EH).tocsc()
    lu = splu((H + tau * sp.eye_array(m, format="csc", dtype=H.dtype)).tocsc())
    op = LinearOperator((m, m), matvec=lu.solve, dtype=H.dtype)
    k = min(p + 4, m - 2)
    v0 = np.cos(np.arange(m) * 0.7 + 0.3).astype(H.dtype)
    _theta, V = eigsh(op, k=k, which="LM", tol=1e-8, ncv=max(2 * k + 1, 20), v0=v0)
    return np.sort(np.linalg.svd(EH @ V, compute_uv=False))[:p]


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def run_case(source: int | str, baselines: bool, supercell: int = 1) -> dict:
    from granstress.model.io import load_array
    from granstress.model.packings.jamming import jam
    from granstress.periodic.bloch import BLOCH_RTOL, _sparse_values, bloch_scan
    from granstress.periodic.equilibrium import EquilibriumOperator
    from granstress.periodic.forces import measured_forces

    if isinstance(source, int):
        res, t_jam = timed(lambda: jam(2, source, 1e-3, seed=1))
        a = res.to_array()
        if supercell > 1:
            a = a.supercell(np.diag([supercell, 1]))
    else:
        a, t_jam = load_array(source), None
    d = a.dimension
    row: dict = {
        "source": source if supercell == 1 else f"{source} x {supercell}",
        "grains": a.n_grains,
        "contacts": a.n_contacts,
        "excess_contacts": a.n_contacts - (d * (a.n_grains - 1) + 1),
        "jam_s": t_jam,
    }
    from granstress.core.errors import GranstressError

    try:
        mf, row["forces_s"] = timed(lambda: measured_forces(a, solver="sparse"))
        row.update(
            self_stresses=mf.self_stresses,
            force_balance_residual=mf.residual,
            force_outside_self_stresses=mf.outside_self_stresses,
            prediction_unique=mf.unique,
        )
    except GranstressError as exc:  # the sparse analysis of E(0) may refuse a cell
        row["forces_error"] = str(exc)
    B = 2 * np.pi * np.linalg.inv(a.lattice).T
    k = np.array([0.31, 0.17, 0.23][:d]) @ B
    E = EquilibriumOperator(a).matrix(k, sparse=True)
    tau = BLOCH_RTOL**2 * 4.0  # (rtol * s_max)^2 with s_max about 2 for disks
    s_sparse, row["per_k_sparse_s"] = timed(lambda: _sparse_values(E, 4, tau))
    row["per_k_smallest"] = float(s_sparse[0])
    if baselines:
        s_col, row["per_k_colamd_s"] = timed(lambda: colamd_values(E, 4, tau))
        row["colamd_over_sparse"] = row["per_k_colamd_s"] / row["per_k_sparse_s"]
        row["colamd_agrees"] = bool(np.allclose(s_col, s_sparse, rtol=1e-8, atol=1e-14))
        if a.n_unknowns <= 1000:
            Ed = E.toarray()
            sd, row["per_k_dense_s"] = timed(lambda: np.linalg.svd(Ed, compute_uv=False))
            sd = np.sort(np.concatenate([sd, np.zeros(max(Ed.shape[0] - len(sd), 0))]))[:4]
            row["dense_over_sparse"] = row["per_k_dense_s"] / row["per_k_sparse_s"]
            row["dense_max_difference"] = float(np.max(np.abs(sd - s_sparse)))
    scan, row["scan_4x4_s"] = timed(lambda: bloch_scan(a, 4, solver="sparse"))
    row.update(
        scan_rigid_in_box=scan.rigid_in_box,
        scan_rigid_tiling=scan.rigid_tiling,
        scan_counting_zero_modes=scan.counting_zero_modes,
        scan_min_away=scan.min_away,
        scan_gap_ratio=scan.gap_ratio if np.isfinite(scan.gap_ratio) else None,
    )
    return row


def survey() -> list[dict]:
    """Tiling rigidity and measured forces of small jammed packings over pressures."""
    from granstress.model.packings.jamming import jam
    from granstress.periodic.analysis import analyze
    from granstress.periodic.bloch import bloch_scan
    from granstress.periodic.forces import measured_forces

    rows = []
    for p in (1e-2, 1e-3, 1e-4, 1e-5):
        for seed in range(8):
            a = jam(2, 64, p, seed=seed).to_array()
            an = analyze(a)
            mf = measured_forces(a, analysis=an)
            s = bloch_scan(a, 8)
            row = {
                "pressure": p,
                "seed": seed,
                "grains": a.n_grains,
                "excess_contacts": a.n_contacts - (2 * (a.n_grains - 1) + 1),
                "zero_modes_beyond_translations": an.zero_modes - 2,
                "prediction_unique": mf.unique,
                "prediction_deviation": mf.prediction_deviation,
                "force_balance_residual": mf.residual,
                "counting_zero_modes": s.counting_zero_modes,
                "flagged_beyond_counting": len(s.beyond_counting),
                "rigid_tiling": s.rigid_tiling,
                "min_beyond_counting": s.min_beyond_counting,
                "tolerance": s.tolerance,
            }
            rows.append(row)
            print(json.dumps(row), flush=True)
    for p in sorted({r["pressure"] for r in rows}, reverse=True):
        rs = [r for r in rows if r["pressure"] == p]
        rigid = sum(r["rigid_tiling"] for r in rs)
        by_count = sum(r["excess_contacts"] >= 1 for r in rs)
        beyond = sum(r["flagged_beyond_counting"] > 0 for r in rs)
        devs = [r["prediction_deviation"] for r in rs if r["prediction_deviation"] is not None]
        print(
            f"p = {p:g}: rigid tilings {rigid}/{len(rs)} (Nc >= 2N: {by_count}), modes beyond "
            f"counting in {beyond}, unique predictions {len(devs)}, largest deviation "
            f"{max(devs) if devs else float('nan'):.1e}"
        )
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="300 and 1000 grains")
    ap.add_argument("--packing", action="append", default=[], help="a packing file (repeatable)")
    ap.add_argument("--write", action="store_true", help="write bench/results-bloch.json")
    ap.add_argument("--survey", action="store_true", help="the tiling-rigidity survey")
    args = ap.parse_args()
    if args.survey:
        survey()
        return 0
    cases: list[tuple[int | str, int]] = [(300, 1), (1000, 1)]
    if not args.quick:
        cases.append((1000, 10))
    if args.packing:
        cases = [(f, 1) for f in args.packing]
    rows = []
    for n, sup in cases:
        row = run_case(n, baselines=True, supercell=sup)
        rows.append(row)
        print(json.dumps(row), flush=True)
    for r in rows:
        forces = f"{r['forces_s']:.2f} s" if "forces_s" in r else "failed"
        line = (
            f"{r['grains']} grains: forces {forces}, per k {r['per_k_sparse_s']:.2f} s"
            f" (COLAMD x{r.get('colamd_over_sparse', float('nan')):.1f}"
        )
        if "dense_over_sparse" in r:
            line += f", dense SVD x{r['dense_over_sparse']:.1f}"
        line += f"), 4x4 scan {r['scan_4x4_s']:.1f} s"
        print(line)
    if args.write:
        out = HERE / "results-bloch.json"
        out.write_text(json.dumps({"rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
