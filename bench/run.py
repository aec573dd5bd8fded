"""Benchmarks of the finite-slab solvers: ``python bench/run.py [--quick]``.

Every case runs in its own process (clean memory) and reports its time, its peak
resident memory and how much that grew during the case (``resource.getrusage``;
``tracemalloc`` is not used because its hooks slow the many small allocations of the
layer sweep several-fold). Cases:

* ``fft``: 2D triangular slabs (W = H), unit point load, FFT layer solver, residual of
  every equation and the measured rays included;
* ``splu``: the same with the SuperLU layer sweep;
* ``spsolve``: the baseline, ``scipy.sparse.linalg.spsolve`` (COLAMD) of the whole
  system, matrix assembly and residual included, up to a size cap;
* ``stream``: streaming FFT solve keeping 16 transmitted profiles (memory ~ width);
* ``fft3d`` / ``spsolve3d``: 3D fcc slabs (W x W x 20 layers, close-packed layers);
  the layer transfer of this array grows (see ``docs/benchmarks.md``), so these run
  with the amplification check off and report the residual relative to the forces;
* ``cubic3d``: simple cubic spheres on (111) layers (a well-conditioned 3D slab);
* ``cli``: the whole ``granstress respond ... --json`` command, interpreter start-up
  included.

The table is printed in Markdown (speed-ups against spsolve at equal size, time per
grain) and the raw numbers are written to ``bench/results.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))

FCC_LAYER = ((-1, 0, 1), (-1, 1, 0))
FCC_DEPTH = 20


# ------------------------------------------------------------------ arrays
def triangular():
    """The regular triangular array of the generators (``granstress lattice triangular``)."""
    from granstress.model.generators import generate

    return generate("triangular")


def fcc():
    """The regular fcc array of aspherical frictionless grains (z = 12, GL)."""
    from granstress.model.generators import generate

    return generate("fcc")


def cubic():
    """Frictionless spheres on a simple cubic lattice (z = 6 = 2d, FPA)."""
    from granstress.model.generators import generate

    return generate("cubic")


CUBIC_LAYER = ((1, -1, 0), (0, 1, -1))  # (111) layers: no force chain lies in a layer


# ------------------------------------------------------------------ one case
def run_case(kind: str, n: int) -> dict:
    """Run one case in this process and return its numbers.

    The array is built and the modules are imported before the clock starts; the time
    covers cutting the slab, solving, the residual of every equation and (2D) the rays.
    Memory: peak resident set of the process, and its growth during the case.
    """
    import numpy as np

    from granstress.transmission import build_slab, solve, stream  # imported before timing

    arr = cubic() if kind == "cubic3d" else fcc() if kind.endswith("3d") else triangular()
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    t0 = time.perf_counter()
    out: dict = {"kind": kind, "n_target": n}
    if kind in ("fft", "splu", "spsolve", "stream"):
        w = int(round(math.sqrt(n)))
        slab = build_slab(arr, w, w)
        out.update(width=w, depth=w)
        if kind == "stream":
            r = stream(slab, n_depths=16)
        else:
            r = solve(slab, method=kind)
        t1 = time.perf_counter()
        rays = r.rays
        t2 = time.perf_counter()
        out.update(
            grains=slab.n_grains,
            unknowns=slab.n_unknowns,
            residual=r.residual,
            solve_s=t1 - t0,
            rays_s=t2 - t1,
            total_s=t2 - t0,
            timings=r.timings,
            rays=[[round(v, 6) for v in x.direction] + [round(x.share, 6)] for x in rays],
        )
    elif kind == "cubic3d":
        w = int(round(n ** (1 / 3)))
        slab = build_slab(arr, w, w, layer=CUBIC_LAYER)
        out.update(width=w, depth=w)
        r = solve(slab)
        t1 = time.perf_counter()
        out.update(
            grains=slab.n_grains,
            unknowns=slab.n_unknowns,
            residual=r.residual,
            amplification=r.conditioning.get("amplification"),
            solve_s=t1 - t0,
            total_s=t1 - t0,
            timings=r.timings,
        )
    elif kind in ("fft3d", "spsolve3d"):
        w = max(3, int(round(math.sqrt(n / FCC_DEPTH))))
        slab = build_slab(arr, w, FCC_DEPTH, layer=FCC_LAYER)
        out.update(width=w, depth=FCC_DEPTH)
        r = solve(slab, method="fft" if kind == "fft3d" else "spsolve", max_amplification=None)
        t1 = time.perf_counter()
        out.update(
            grains=slab.n_grains,
            unknowns=slab.n_unknowns,
            residual=r.residual,
            max_unknown=float(np.max(np.abs(r.x))),
            amplification=r.conditioning.get("amplification"),
            solve_s=t1 - t0,
            total_s=t1 - t0,
            timings=r.timings,
        )
    else:
        raise SystemExit(f"unknown case {kind}")
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out["peak_rss_mb"] = rss1
    out["rss_growth_mb"] = rss1 - rss0
    return out


def _child(kind: str, n: int, timeout: float) -> dict | None:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--case", kind, str(n)]
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        return {"kind": kind, "n_target": n, "error": f"timed out after {timeout:.0f} s"}
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        tail = err.strip().splitlines()[-1:] or ["failed"]
        return {"kind": kind, "n_target": n, "error": tail[0]}
    d = json.loads(out.strip().splitlines()[-1])
    d["process_wall_s"] = wall
    return d


def _cli(n: int, stream: bool, path: str) -> dict:
    w = int(round(math.sqrt(n)))
    exe = Path(sys.executable).with_name("granstress")
    cmd = [
        str(exe) if exe.exists() else sys.executable,
        *([] if exe.exists() else ["-m", "granstress.cli"]),
        "respond",
        path,
        "--width",
        str(w),
        "--depth",
        str(w),
        "--json",
    ]
    if stream:
        cmd.append("--stream")
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        return {"kind": "cli-stream" if stream else "cli", "n_target": n, "error": p.stderr.strip()}
    d = json.loads(p.stdout)
    return {
        "kind": "cli-stream" if stream else "cli",
        "n_target": n,
        "grains": d["grains"],
        "width": w,
        "depth": w,
        "total_s": wall,
        "residual": d["residual"],
        "command": " ".join(
            ["granstress", "respond", "triangular.json", *cmd[cmd.index("--width") :]]
        ),
        "rays": [[round(v, 6) for v in x["direction"]] + [round(x["share"], 6)] for x in d["rays"]],
    }


# ------------------------------------------------------------------ plan
def plan(quick: bool) -> list[tuple[str, int, float]]:
    """(kind, grains, timeout) of every case, smallest first within a kind."""
    if quick:
        sizes = [10_000, 100_000, 1_000_000]
        return (
            [("fft", n, 60) for n in sizes]
            + [("splu", n, 60) for n in sizes[:2]]
            + [("spsolve", n, 60) for n in sizes[:2]]
            + [("stream", 10_000_000, 60)]
            + [("fft3d", n, 60) for n in (2_000, 100_000)]
            + [("spsolve3d", 2_000, 60)]
        )
    sizes = [10_000, 100_000, 360_000, 1_000_000, 3_600_000, 10_000_000]
    return (
        [("fft", n, 300) for n in sizes]
        + [("splu", n, 300) for n in sizes[:4]]
        + [("spsolve", n, 300) for n in sizes[:3]]
        + [("stream", n, 600) for n in (1_000_000, 10_000_000, 100_000_000)]
        + [("fft3d", n, 300) for n in (2_000, 10_000, 100_000, 1_000_000)]
        + [("spsolve3d", n, 300) for n in (2_000, 10_000)]
        + [("cubic3d", 1_000_000, 300)]
    )


def _fmt_mem(d: dict) -> str:
    tm = d.get("rss_growth_mb")
    return "-" if tm is None else f"{tm:.0f}"


def table(results: list[dict]) -> str:
    """Markdown table of the results with speed-ups against spsolve."""
    base = {
        (r["kind"], r.get("grains")): r
        for r in results
        if r["kind"] in ("spsolve", "spsolve3d") and "error" not in r
    }
    lines = [
        "| case | grains | W x H | time (s) | us/grain | speed-up vs spsolve | "
        "memory growth (MB) | peak RSS (MB) | residual |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in results:
        if "error" in r:
            lines.append(f"| {r['kind']} | ~{r['n_target']:.0e} | | {r['error']} | | | | | |")
            continue
        g = r.get("grains", r["n_target"])
        t = r["total_s"]
        b = base.get(("spsolve3d" if r["kind"] == "fft3d" else "spsolve", g))
        sp = (
            f"{b['total_s'] / t:.0f}x"
            if b is not None and r["kind"] in ("fft", "splu", "fft3d")
            else ""
        )
        shape = f"{r.get('width')} x {r.get('depth')}"
        if r["kind"] in ("fft3d", "spsolve3d", "cubic3d"):
            shape = f"{r['width']}^2 x {r['depth']}"
        res = r.get("residual")
        if r.get("max_unknown", 1.0) > 1.0:  # report the residual relative to the forces
            res = res / r["max_unknown"]
        rss = f"{r['peak_rss_mb']:.0f}" if "peak_rss_mb" in r else "-"
        res_s = "" if res is None else f"{res:.1e}"
        lines.append(
            f"| {r['kind']} | {g:.3g} | {shape} | {t:.3g} | {1e6 * t / g:.3g} | {sp} | "
            f"{_fmt_mem(r)} | {rss} | {res_s} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a ~30 s version")
    ap.add_argument("--case", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    ap.add_argument(
        "--out",
        default=str(HERE / "results.json"),
        help="raw results (JSON); the analysis part goes to <stem>-analysis.json beside it",
    )
    ap.add_argument("--no-cli", action="store_true", help="skip the command-line cases")
    args = ap.parse_args(argv)
    if args.case:
        print(json.dumps(run_case(args.case[0], int(float(args.case[1])))))
        return 0
    t_all = time.perf_counter()
    print(
        f"# granstress slab benchmarks ({'quick' if args.quick else 'full'}), "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.2f}",
        flush=True,
    )
    results = []
    for kind, n, timeout in plan(args.quick):
        r = _child(kind, n, timeout)
        results.append(r)
        msg = r.get("error") or f"{r['total_s']:.3f} s, residual {r.get('residual', 0):.1e}"
        print(f"  {kind:10s} {n:>11,d} grains: {msg}", file=sys.stderr, flush=True)
    if not args.no_cli:
        from granstress.model.io import dumps_array

        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "triangular.json")
            Path(path).write_text(dumps_array(triangular()))
            for n, stream in ((1_000_000, False), (10_000_000, True)):
                r = _cli(n, stream, path)
                results.append(r)
                msg = r.get("error") or f"{r['total_s']:.3f} s"
                print(f"  {r['kind']:10s} {n:>11,d} grains: {msg}", file=sys.stderr, flush=True)
    print()
    print(table(results))
    cli = [r for r in results if r["kind"].startswith("cli") and "error" not in r]
    for r in cli:
        print(f"\n`{r['command']}`: {r['total_s']:.2f} s wall (whole command)")
    print("\n## Periodic analysis of large cells (dense SVD vs sparse Lanczos)\n")
    sys.stdout.flush()
    # the analysis results go beside --out (results-analysis.json by default), so that
    # --out elsewhere never overwrites the committed bench/results-analysis.json
    out = Path(args.out)
    analysis_out = out.with_name(f"{out.stem}-analysis{out.suffix or '.json'}")
    subprocess.run(
        [
            sys.executable,
            str(HERE / "analysis.py"),
            *(["--quick"] if args.quick else []),
            "--out",
            str(analysis_out),
        ],
        check=False,
    )
    print(f"\nbenchmark wall time {time.perf_counter() - t_all:.0f} s")
    Path(args.out).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
