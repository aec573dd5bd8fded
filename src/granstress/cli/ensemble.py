"""``granstress ensemble run|status|rows|export|summary``: ensembles of disordered arrays.

* ``run SPEC.toml --store DIR [--workers N] [--scheduler ADDRESS]``: every
  realisation of the spec as one task on Dask, stored as it completes; rerun on
  the same DIR to finish an interrupted run (a different spec is refused).
* ``status DIR [--json]``: ``{"total", "done", "failed"}``.
* ``rows DIR [--json]``: one record per stored realisation.
* ``export DIR ID -o FILE``: the array of one realisation (contract JSON), rebuilt
  from the stored spec.
* ``summary DIR [--json] [--plot FILE]``: statistics per parameter group and the
  spread against the cell size (:mod:`granstress.ensembles.summary`).

Errors (a bad spec, a wrong store, an unknown id) are one line on standard error
and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path
from typing import Any

from granstress.core.atomic import atomic_output, atomic_path
from granstress.core.errors import InputError
from granstress.core.serialize import dumps
from granstress.ensembles import realisation as R
from granstress.ensembles.runner import run as run_ensemble
from granstress.ensembles.spec import load_spec
from granstress.ensembles.store import DamagedRowsWarning, Store
from granstress.ensembles.summary import summarise
from granstress.model.io import dumps_array

#: Keys of every record of ``ensemble rows --json`` (the parameters are added).
ROW_KEYS = (
    "id",
    "family",
    "kind",
    "index",
    "seed",
    "class",
    "grains",
    "contacts",
    "self_stresses",
    "stress_dimension",
    "local_self_stresses",
    "N",
    "rays",
    "ray_angles_deg",
    "elliptic",
    "rank_gap",
    "build_s",
    "analyze_s",
    "error",
)


def _store(path: str) -> Store:
    st = Store(path)
    st.stored_spec()  # a one-line error when it is not a store (or its spec is damaged)
    return st


def _positive(text: str) -> int:
    try:
        v = int(text, 10)
    except ValueError:
        raise InputError("--workers", f"must be a positive integer, got {text!r}") from None
    if v < 1:
        raise InputError("--workers", f"must be a positive integer, got {text!r}")
    return v


def _outside_store(path: str, store: str | os.PathLike[str], field: str) -> None:
    """Refuse an output inside the store folder (it would damage the store)."""
    where = os.path.realpath(os.path.expanduser(os.fspath(path)))
    root = os.path.realpath(os.fspath(store))
    if where == root or where.startswith(root.rstrip(os.sep) + os.sep):
        raise InputError(
            field, f"{path!r} is inside the store {os.fspath(store)!r}: write it elsewhere"
        )


def _rows_quietly(st: Store) -> list[dict[str, Any]]:
    """The rows, with damaged row files reported on one line of standard error."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DamagedRowsWarning)
        rows = st.rows()
    for w in caught:
        if issubclass(w.category, DamagedRowsWarning):
            print(f"granstress: warning: {w.message}", file=sys.stderr)
    return rows


# ---------------------------------------------------------------------- commands
def cmd_run(args: argparse.Namespace) -> int:
    """``ensemble run``."""
    if not str(args.store).strip():
        raise InputError("--store", "the folder name must not be empty")
    spec = load_spec(args.spec)
    workers = _positive(args.workers) if args.workers is not None else None
    source = Path(args.spec).read_text()
    try:
        res = run_ensemble(
            spec,
            args.store,
            workers=workers,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            source=source,
            notice=lambda text: print(f"granstress: {text}", file=sys.stderr),
        )
    except OSError as exc:
        where = exc.filename or args.store
        raise InputError("--store", f"cannot write {str(where)!r}: {exc.strerror}") from None
    if args.json:
        sys.stdout.write(dumps(res.to_dict()) + "\n")
    else:
        sys.stdout.write(
            f"{res.skipped + res.computed} of {res.total} realisations stored "
            f"({res.computed} now, {res.skipped} before, {res.failed} failed) "
            f"in {res.seconds:.1f} s\n"
        )
    if res.lost:
        print(
            f"granstress: {res.lost} realisations lost with their workers; "
            "run the same command again to finish",
            file=sys.stderr,
        )
        return 1
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    """``ensemble status``."""
    st = _store(args.store)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DamagedRowsWarning)
        s = st.status()
    for w in caught:
        print(f"granstress: warning: {w.message}", file=sys.stderr)
    if args.json:
        sys.stdout.write(dumps(s) + "\n")
    else:
        damaged = f", {s['damaged']} damaged (recomputed by a run)" if s["damaged"] else ""
        sys.stdout.write(f"{s['done']} of {s['total']} done, {s['failed']} failed{damaged}\n")
    return 0


def row_record(row: dict[str, Any], law_sines: list[float] | None = None) -> dict[str, Any]:
    """One record of ``ensemble rows --json``: :data:`ROW_KEYS`, the parameters, and the
    sines of every principal angle to the group's mean law (``law_sines``, largest
    first; null when the realisation has no law)."""
    out = {k: row.get(k) for k in ROW_KEYS}
    out["params"] = row["params"]
    out.update(row["params"])
    out["law_sines"] = law_sines
    return out


def cmd_rows(args: argparse.Namespace) -> int:
    """``ensemble rows``."""
    st = _store(args.store)
    raw = _rows_quietly(st)
    sines = summarise(raw).law_sines() if raw else {}
    rows = [row_record(r, sines.get(r["id"])) for r in raw]
    if args.json:
        sys.stdout.write(dumps(rows) + "\n")
        return 0
    for r in rows:
        angles = ", ".join(f"{a:.2f}" for a in r["ray_angles_deg"] or [])
        what = r["error"] if r["error"] else f"{r['class']} s={r['stress_dimension']}"
        sys.stdout.write(f"{r['id']}\t{r['grains']}\t{what}\t[{angles}]\n")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """``ensemble export``."""
    st = _store(args.store)
    _outside_store(args.output, st.path, "-o")
    task = R.find(st.spec(), args.id)
    with atomic_output(args.output, field="-o", inputs=[st.spec_file]) as fh:
        fh.write(dumps_array(R.build(task)) + "\n")
    return 0


def _group_line(g: dict[str, Any]) -> str:
    params = " ".join(f"{k}={json.dumps(v)}" for k, v in g["params"].items())
    classes = " ".join(f"{k}:{v}" for k, v in g["classes"].items())
    parts = [f"{g['family']} {params} M={g['size']} n={g['realisations']} [{classes}]"]
    if g["elliptic_fraction"] is not None:
        parts.append(f"elliptic {g['elliptic']}/{g['elliptic'] + g['hyperbolic']}")
    if g["ray_spread_deg"] is not None:
        err = g["ray_spread_err_deg"]
        parts.append(f"ray spread {g['ray_spread_deg']:.3g} ± {err:.2g} deg")
    if g["N_spread"] is not None:
        parts.append(f"N spread {g['N_spread']:.3g} ± {g['N_spread_err']:.2g}")
    return ", ".join(parts)


def _fit_line(name: str, fit: dict[str, Any]) -> str:
    if fit["exponent"] is None:
        return f"{name}: fewer than two sizes with a spread"
    return f"{name} ~ M^({fit['exponent']:.3f} ± {fit['exponent_err']:.3f})"


def cmd_summary(args: argparse.Namespace) -> int:
    """``ensemble summary``."""
    st = _store(args.store)
    target = None
    if args.plot is not None:
        from granstress.cli.common import check_plot_path

        if str(args.plot).strip():
            _outside_store(args.plot, st.path, "--plot")
        target = check_plot_path(args.plot, "--plot", inputs=[st.spec_file])
    rows = _rows_quietly(st)
    if args.family:
        known = sorted({r["family"] for r in rows})
        unknown = [f for f in args.family if f not in known]
        if unknown:
            raise InputError("--family", f"no family {unknown[0]!r} in the store ({known})")
        rows = [r for r in rows if r["family"] in args.family]
    summary = summarise(rows)
    data = summary.to_dict()
    if target is not None:
        from granstress.plot.ensembles import plot

        ax = plot(data, quantity=args.quantity)
        fmt = Path(target).suffix.lstrip(".").lower() or None
        with atomic_path(target, field="--plot") as tmp:
            ax.figure.savefig(tmp, dpi=120, bbox_inches="tight", format=fmt)
    if args.json:
        sys.stdout.write(dumps(data) + "\n")
        return 0
    for g in data["groups"]:
        sys.stdout.write(_group_line(g) + "\n")
    for s in data["scaling"]:
        fixed = " ".join(f"{k}={v}" for k, v in s["fixed"].items())
        sys.stdout.write(
            f"{s['family']} {fixed}: {_fit_line('ray spread', s['ray_fit'])}; "
            f"{_fit_line('N spread', s['N_fit'])}\n"
        )
    return 0


# ---------------------------------------------------------------------- parser
def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``ensemble`` sub-command and its own sub-commands.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The object returned by ``ArgumentParser.add_subparsers``.

    Returns
    -------
    argparse.ArgumentParser
        The new sub-parser.
    """
    p = subparsers.add_parser(
        "ensemble",
        help="ensembles of disordered arrays on Dask: run, status, rows, export, summary",
        description="Run an ensemble of disordered arrays (a TOML spec) on a Dask "
        "cluster into a Parquet store, resumable; inspect it and summarise it.",
    )
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True

    r = sub.add_parser("run", help="compute every realisation not yet in the store")
    r.add_argument("spec", metavar="SPEC", help="the TOML spec file")
    r.add_argument("--store", required=True, metavar="DIR", help="the store folder")
    r.add_argument(
        "--workers", default=None, metavar="N", help="worker processes of the local cluster"
    )
    r.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="address of a running Dask scheduler (tcp://host:8786) instead of a local cluster",
    )
    r.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    r.add_argument("--json", action="store_true", help="what the run did, as JSON")
    r.set_defaults(func=cmd_run)

    s = sub.add_parser("status", help="realisations in the spec, done and failed")
    s.add_argument("store", metavar="DIR", help="the store folder")
    s.add_argument("--json", action="store_true", help="JSON {total, done, failed}")
    s.set_defaults(func=cmd_status)

    w = sub.add_parser("rows", help="one record per stored realisation")
    w.add_argument("store", metavar="DIR", help="the store folder")
    w.add_argument("--json", action="store_true", help="a JSON list of records")
    w.set_defaults(func=cmd_rows)

    e = sub.add_parser("export", help="the array of one realisation as contract JSON")
    e.add_argument("store", metavar="DIR", help="the store folder")
    e.add_argument("id", metavar="ID", help="the realisation's id (see ensemble rows)")
    e.add_argument("-o", "--output", required=True, metavar="FILE", help="output JSON file")
    e.set_defaults(func=cmd_export)

    m = sub.add_parser("summary", help="statistics per parameter group and against cell size")
    m.add_argument("store", metavar="DIR", help="the store folder")
    m.add_argument("--json", action="store_true", help="JSON {groups, scaling}")
    m.add_argument("--plot", default=None, metavar="FILE", help="PNG of the spread against M")
    m.add_argument(
        "--family",
        action="append",
        default=[],
        metavar="NAME",
        help="only this family (repeatable)",
    )
    m.add_argument(
        "--quantity",
        default="ray_spread_deg",
        choices=("ray_spread_deg", "N_spread"),
        help="which spread --plot draws",
    )
    m.set_defaults(func=cmd_summary)
    return p
