"""Start-up time of short commands: ``python bench/startup.py [--repeat N] [--quick]``.

Measures, in one run and interleaved (so that the machine's load affects every
variant alike), the wall time of

* ``python -c pass`` (the interpreter alone: the floor);
* ``python -m granstress --help``;
* ``python -m granstress lattice triangular`` (output to ``/dev/null``);

for the current tree (``src/``) and for the baseline commit :data:`BASELINE`, checked
out as a git worktree (``git worktree add``) and run with its own ``PYTHONPATH``.
Each command is run :data:`REPEAT` times per variant; medians, the interquartile range
and the ratio current / baseline of the medians are reported for the wall time and for
the CPU time of the child (user + system, far less sensitive to the machine's load),
with the load average before and after. Results go to ``bench/results-startup.json``.

The target is ``--help`` and ``lattice`` under 0.35 s on an unloaded machine; on a
loaded one the ratios, measured in the same run, are what compares.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

#: The commit measured as the baseline.
BASELINE = "1b82e12"

#: Runs of every command per variant.
REPEAT = 15

#: The commands (arguments after ``python``).
COMMANDS = {
    "python -c pass": ["-c", "pass"],
    "granstress --help": ["-m", "granstress", "--help"],
    "granstress lattice triangular": ["-m", "granstress", "lattice", "triangular"],
}


def _worktree(commit: str) -> Path:
    """A worktree of ``commit`` under the temporary folder (made once, reused)."""
    where = Path(tempfile.gettempdir()) / f"granstress-startup-{commit}"
    if not (where / "src" / "granstress").is_dir():
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), commit],
            check=True, capture_output=True,
        )  # fmt: skip
    return where


def _time(argv: list[str], src: Path) -> tuple[float, float]:
    """Wall time and CPU time (user + system of the child) of one run."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    env.pop("PYTHONSTARTUP", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, *argv], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        cwd=tempfile.gettempdir(),
    )  # fmt: skip
    dt = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if r.returncode != 0:
        raise RuntimeError(f"{argv} with {src} exited {r.returncode}: {r.stderr.decode()[-300:]}")
    return dt, cpu


def _stats(xs: list[float]) -> dict:
    q = statistics.quantiles(xs, n=4) if len(xs) >= 2 else [xs[0], xs[0], xs[0]]
    return {
        "median_s": statistics.median(xs),
        "q1_s": q[0],
        "q3_s": q[2],
        "min_s": min(xs),
        "runs": len(xs),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--repeat", type=int, default=REPEAT, help=f"runs per command (default {REPEAT})"
    )
    ap.add_argument("--quick", action="store_true", help="3 runs per command (a smoke test)")
    ap.add_argument("--out", default=str(HERE / "results-startup.json"), help="results file")
    args = ap.parse_args(argv)
    repeat = 3 if args.quick else args.repeat
    variants = {"current": ROOT / "src", "baseline": _worktree(BASELINE) / "src"}
    times: dict[str, dict[str, list[float]]] = {v: {c: [] for c in COMMANDS} for v in variants}
    cpus: dict[str, dict[str, list[float]]] = {v: {c: [] for c in COMMANDS} for v in variants}
    load_before = os.getloadavg()
    for src in variants.values():  # warm the file cache and byte-code of both trees
        for cmd in COMMANDS.values():
            _time(cmd, src)
    for _ in range(repeat):
        for cmd_name, cmd in COMMANDS.items():
            for name, src in variants.items():
                wall, cpu = _time(cmd, src)
                times[name][cmd_name].append(wall)
                cpus[name][cmd_name].append(cpu)
    load_after = os.getloadavg()
    results: dict = {
        "benchmark": "start-up of short commands (wall time of a fresh interpreter)",
        "baseline_commit": BASELINE,
        "current_commit": subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
        ).stdout.strip(),  # fmt: skip
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average_before": list(load_before),
        "load_average_after": list(load_after),
        "repeat": repeat,
        "target_s": 0.35,
        "commands": {},
    }
    print(f"load average {load_before[0]:.2f} (before), {load_after[0]:.2f} (after)")
    print(f"{'command':32s} {'wall now':>9s} {'baseline':>9s} {'ratio':>6s}"
          f" {'CPU now':>9s} {'baseline':>9s} {'ratio':>6s}")  # fmt: skip
    for cmd_name in COMMANDS:
        cur = _stats(times["current"][cmd_name])
        base = _stats(times["baseline"][cmd_name])
        ratio = cur["median_s"] / base["median_s"]
        ccur = _stats(cpus["current"][cmd_name])
        cbase = _stats(cpus["baseline"][cmd_name])
        cratio = ccur["median_s"] / cbase["median_s"] if cbase["median_s"] > 0 else None
        results["commands"][cmd_name] = {
            "current": cur, "baseline": base, "ratio": ratio,
            "cpu_current": ccur, "cpu_baseline": cbase, "cpu_ratio": cratio,
        }  # fmt: skip
        print(
            f"{cmd_name:32s} {cur['median_s']:8.3f}s {base['median_s']:8.3f}s {ratio:6.2f}"
            f" {ccur['median_s']:8.3f}s {cbase['median_s']:8.3f}s {cratio or 0:6.2f}"
        )
    floor = results["commands"]["python -c pass"]["current"]["median_s"]
    for cmd_name in COMMANDS:
        if cmd_name != "python -c pass":
            entry = results["commands"][cmd_name]
            entry["current_above_python_s"] = entry["current"]["median_s"] - floor
            entry["baseline_above_python_s"] = entry["baseline"]["median_s"] - floor
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(f"written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
