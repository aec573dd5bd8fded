"""Benchmark of the elastic tensor of large packings: ``python bench/elastic.py``.

Cells: disordered triangular supercells of frictionless disks with unit springs
(``generators.disordered_supercell(generate("disks_triangular"), [n, n], 0.1, seed)``,
z = 6, hyperstatic and rigid), ``n^2`` disks; with ``--packing FILE`` also that file
(for example a jammed packing written by ``granstress jam``).

For each cell, in the same process and on the same pinned stiffness matrix ``H_r``:

* **elastic**: :func:`granstress.periodic.elastic.elastic` end to end (assembly,
  zero-mode decision by shift-invert Lanczos with the symmetric-mode LU, the
  relaxation solve, the tensor);
* **lu+solve**: the landed factorisation and the ``d (d + 1) / 2`` right-hand sides
  of the relaxation alone;
* **spsolve** (the baseline): ``scipy.sparse.linalg.spsolve(H_r, rhs)`` on the same
  matrix and right-hand sides (SuperLU, COLAMD ordering, partial pivoting), with the
  largest difference of its relaxation from the landed one;
* **response**: :func:`granstress.transmission.elastic.elastic_response` to a point
  force with the factorisation reused, alone and with the coarse-grained stress and
  the continuum comparison at ``W = 2``.

Printed: wall seconds, the ratios spsolve / lu+solve, and the 1-minute load average
before and after each case (the machine is shared: compare ratios, not seconds).

Options: ``--sizes n [n ...]`` (default ``32 100 316``: about 10^3, 10^4, 10^5
disks), ``--quick`` (``32 100``), ``--packing FILE``, ``--write`` (results to
``bench/results-elastic.json``), ``--out FILE``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))


def _load() -> float:
    return float(os.getloadavg()[0])


def case(name: str, array) -> dict:
    """Time the elastic tensor of one array against spsolve on the same system."""
    from scipy.sparse.linalg import spsolve

    from granstress.core.linalg import sym_basis
    from granstress.periodic.elastic import elastic, elastic_system

    load0 = _load()
    t0 = time.perf_counter()
    res = elastic(array)
    t_elastic = time.perf_counter() - t0
    # the relaxation system alone: a fresh system, its LU and the solve
    sysm = elastic_system(array)
    d, N = array.dimension, array.n_grains
    E = sym_basis(d)
    l = array.branch_vectors
    el = np.einsum("mij,cj->mci", E, l)
    Kel = np.einsum("cij,mcj->mci", sysm.blocks, el)
    b = np.zeros((len(E), N, d))
    g, h = array.between[:, 0], array.between[:, 1]
    for m in range(len(E)):
        np.add.at(b[m], h, Kel[m])
        np.add.at(b[m], g, -Kel[m])
    rhs = np.ascontiguousarray(np.moveaxis(b, 0, -1).reshape(N * d, -1)[d:])
    A = sysm.pinned
    t0 = time.perf_counter()
    x = sysm.lu().solve(rhs)
    t_lu = time.perf_counter() - t0
    t0 = time.perf_counter()
    y = spsolve(A.tocsc(), rhs)
    t_sp = time.perf_counter() - t0
    diff = float(np.max(np.abs(x - y)) / max(np.max(np.abs(y)), 1e-300))
    # the point-load response with the same factorisation, and with its stress field
    from granstress.transmission.elastic import elastic_response

    t0 = time.perf_counter()
    elastic_response(array, 0, [0.0, -1.0], system=sysm)
    t_resp = time.perf_counter() - t0
    t0 = time.perf_counter()
    elastic_response(array, 0, [0.0, -1.0], system=sysm, coarse_grain=2.0,
                     elastic_tensor=res.elastic_tensor)  # fmt: skip
    t_cg = time.perf_counter() - t0
    load1 = _load()
    out = {
        "case": name,
        "grains": N,
        "contacts": array.n_contacts,
        "unknowns": int(A.shape[0]),
        "elastic_s": t_elastic,
        "lu_solve_s": t_lu,
        "spsolve_s": t_sp,
        "ratio_spsolve_over_lu_solve": t_sp / t_lu,
        "relative_difference": diff,
        "response_s": t_resp,
        "response_coarse_grained_s": t_cg,
        "bulk_modulus": res.bulk_modulus,
        "shear_modulus": res.shear_modulus,
        "zero_modes": res.zero_modes,
        "smallest_kept": res.zero_mode_decision.smallest_kept,
        "load_before": load0,
        "load_after": load1,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    print(
        f"{name:>28s} {N:>7d} grains  elastic {t_elastic:7.2f} s  lu+solve {t_lu:6.2f} s  "
        f"spsolve {t_sp:7.2f} s  ratio {t_sp / t_lu:5.2f}  diff {diff:.1e}  "
        f"response {t_resp:.2f} s (W = 2: {t_cg:.2f} s)  "
        f"B {res.bulk_modulus:.4f} G {res.shear_modulus:.4f}  load {load0:.1f}->{load1:.1f}",
        flush=True,
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[32, 100, 316])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--packing", default=None)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    from granstress.model.generators import disordered_supercell, generate
    from granstress.model.io import load_array

    sizes = [32, 100] if args.quick else args.sizes
    rows = []
    print(f"cpus {os.cpu_count()}, load average {os.getloadavg()}", flush=True)
    if args.packing:
        rows.append(case(Path(args.packing).name, load_array(args.packing)))
    for n in sizes:
        arr = disordered_supercell(generate("disks_triangular"), [n, n], 0.1, args.seed)
        rows.append(case(f"disordered triangular {n}x{n}", arr))
    out = args.out or (str(HERE / "results-elastic.json") if args.write else None)
    if out:
        Path(out).write_text(json.dumps({"cpus": os.cpu_count(), "cases": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
