"""Benchmark of ensemble throughput: realisations per second of ``granstress ensemble run``
on a local Dask cluster with 1 and 2 workers, against the same realisations computed
one after the other in this process, numpy single-threaded like the workers (the
baseline, measured in the same run).

Alone: ``.venv/bin/python bench/ensembles.py [--quick] [--out FILE]``. The spec is
disordered triangular and honeycomb supercells (``--quick``: smaller and fewer). The
cluster times include starting the cluster and writing every row to the store, so
the ratio to the baseline is what a user gets; the store of every run is compared
with the baseline's rows (they must be identical).

Printed: a Markdown table (wall time, realisations per second, ratio to the baseline,
and the busy time: the sum of the realisations' own build and analysis times, so that
wall time minus busy time per worker is the cluster's overhead).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

# The baseline runs numpy single-threaded, like the cluster's workers (Dask sets these
# for the processes it starts): the comparison is per core, and the rows are identical.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

SPEC = """
[[family]]
name = "tri"
kind = "perturbed-supercell"
array = "triangular"
array_params = {{ seed = 2 }}
supercells = {tri}
amplitudes = [0.02, 0.1]
realisations = {n}
seed = 1

[[family]]
name = "honey"
kind = "perturbed-supercell"
array = "honeycomb"
array_params = {{ c = [0.2, -0.1], seed = 3 }}
supercells = {honey}
amplitudes = [0.05]
realisations = {n}
seed = 2
"""


def spec_text(quick: bool) -> str:
    """The benchmark's spec."""
    if quick:
        return SPEC.format(tri="[[5, 5], [11, 11]]", honey="[[5, 5]]", n=4)
    return SPEC.format(tri="[[5, 5], [11, 11], [29, 29]]", honey="[[7, 7], [13, 13]]", n=8)


def run(quick: bool) -> list[dict]:
    """Time the baseline and the cluster runs; one row per configuration."""
    from granstress.ensembles import realisation as R
    from granstress.ensembles.runner import run as run_ensemble
    from granstress.ensembles.spec import parse_spec
    from granstress.ensembles.store import TIMING_COLUMNS, Store

    spec = parse_spec(spec_text(quick))
    tasks = R.tasks(spec)

    def strip(rows: list[dict]) -> list[dict]:
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]

    def busy(rows: list[dict]) -> float:
        return float(sum((r["build_s"] or 0.0) + (r["analyze_s"] or 0.0) for r in rows))

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        st = Store(tmp)
        st.open(spec, len(tasks))
        for t in tasks:
            st.write(R.compute(t))
        base_s = time.perf_counter() - t0
        got = st.rows()
        want = strip(got)
    rows = [
        {
            "configuration": "serial, in process (baseline)",
            "realisations": len(tasks),
            "seconds": base_s,
            "per_second": len(tasks) / base_s,
            "ratio": 1.0,
            "busy_s": busy(got),
            "identical": True,
        }
    ]
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_ensemble(spec, tmp, workers=workers, progress=False)
            sec = time.perf_counter() - t0
            got = Store(tmp).rows()
            same = strip(got) == want
        rows.append(
            {
                "configuration": f"LocalCluster, {workers} worker{'s' if workers > 1 else ''}",
                "realisations": len(tasks),
                "seconds": sec,
                "per_second": len(tasks) / sec,
                "ratio": base_s / sec,
                "busy_s": busy(got),
                "identical": same,
            }
        )
    return rows


def table(rows: list[dict]) -> str:
    """Markdown table of the rows."""
    out = [
        "| configuration | realisations | wall (s) | realisations/s | speed vs baseline "
        "| busy (s) | same rows |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['configuration']} | {r['realisations']} | {r['seconds']:.1f} "
            f"| {r['per_second']:.2f} | {r['ratio']:.2f} | {r['busy_s']:.1f} "
            f"| {'yes' if r['identical'] else 'NO'} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table, write the JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smaller spec")
    ap.add_argument("--out", default=None, help="write the rows as JSON here")
    args = ap.parse_args(argv)
    rows = run(args.quick)
    print(table(rows))
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1))
    return 0 if all(r["identical"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
