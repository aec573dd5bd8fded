"""Start-up time of short commands: ``python bench/startup.py [--repeat N] [--quick]``.

Measures, in one run and interleaved (so that the machine's load affects every
variant alike), the wall time of

* ``python -c pass`` (the interpreter alone: the floor);
* ``python -m granstress --help``;
* ``python -m granstress lattice triangular`` (output to ``/dev/null``);

for the current tree (``src/``) and for the baseline commit :data:`BASELINE`, checked
out as a git worktree (``git worktree add``) and run with its own ``PYTHONPATH``.
Each command is run :data:`REPEAT` times per variant; medians, the interquartile range
and the ratio current / baseline of the medians are reported, with the load average
before and after. Results go to ``bench/results-startup.json``.

The target is ``--help`` and ``lattice`` under 0.35 s on an unloaded machine; on a
loaded one the ratios, measured in the same run, are what compares.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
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


def _time(argv: list[str], src: Path) -> float:
    env = {**os.environ, "PYTHONPATH": str(src)}
    env.pop("PYTHONSTARTUP", None)
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, *argv], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        cwd=tempfile.gettempdir(),
    )  # fmt: skip
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{argv} with {src} exited {r.returncode}: {r.stderr.decode()[-300:]}")
    return dt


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
    load_before = os.getloadavg()
    for src in variants.values():  # warm the file cache and byte-code of both trees
        for cmd in COMMANDS.values():
            _time(cmd, src)
    for _ in range(repeat):
        for cmd_name, cmd in COMMANDS.items():
            for name, src in variants.items():
                times[name][cmd_name].append(_time(cmd, src))
    load_after = os.getloadavg()
    results: dict = {
        "benchmark": "start-up of short commands (wall time of a fresh interpreter)",
        "baseline_commit": BASELINE,
        "current_commit": subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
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
    print(f"{'command':32s} {'current':>10s} {'baseline':>10s} {'ratio':>7s}")
    for cmd_name in COMMANDS:
        cur = _stats(times["current"][cmd_name])
        base = _stats(times["baseline"][cmd_name])
        ratio = cur["median_s"] / base["median_s"]
        results["commands"][cmd_name] = {"current": cur, "baseline": base, "ratio": ratio}
        print(f"{cmd_name:32s} {cur['median_s']:9.3f}s {base['median_s']:9.3f}s {ratio:7.2f}")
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
