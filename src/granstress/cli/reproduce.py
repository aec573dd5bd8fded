"""``granstress reproduce``: recompute every claim of the paper and write a report.

Writes ``DIR/report.html`` (self-contained), ``DIR/report.md`` with
``DIR/figures/*.png`` and ``DIR/results.json``. Exit code 0 when every section
passes, 1 when some claim fails (the report is still written) or the report cannot be
written (full disk), 2 on bad input (an unsafe or foreign ``--out``), 130 on SIGINT,
143 on SIGTERM and 129 on SIGHUP (the hidden temporary folder is removed; a previous
report stays as it was). See :mod:`granstress.report.runner` for the safety rules.
"""

from __future__ import annotations

import argparse
import sys

from granstress.cli.common import option_type, parse_int


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` sub-command."""
    p = subparsers.add_parser(
        "reproduce",
        help="recompute the paper's claims and write an HTML/Markdown report",
        description="Recompute every claim of Ball & Grinev with granstress and write "
        "DIR/report.html (self-contained), DIR/report.md with DIR/figures/*.png and "
        "DIR/results.json. Exit code 0 when every section passes, 1 when some claim "
        "fails (the report is still written), 2 on bad input.",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default="granstress-report",
        help="report folder (default: ./granstress-report); written if it is new or "
        "empty, replaced if it holds a previous report and nothing else, refused otherwise "
        "(also '', '.', '/', the home folder and folders holding the current one)",
    )
    size = p.add_mutually_exclusive_group()
    size.add_argument(
        "--quick", action="store_true", help="smaller ensembles and slabs (under 30 s)"
    )
    size.add_argument(
        "--full",
        action="store_true",
        help="the full disorder study (cells to about 10^4 grains; an hour or more)",
    )
    p.add_argument(
        "--seed",
        type=option_type(parse_int, low=0),
        default=2024,
        metavar="S",
        help="base random seed (default 2024)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress output on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from granstress.report import build_report

    result = build_report(
        args.out,
        quick=args.quick,
        full=args.full,
        seed=args.seed,
        progress=not args.no_progress,
    )
    n_fail = sum(not s.passed for s in result.sections)
    if n_fail:
        print(
            f"granstress reproduce: {n_fail} of {len(result.sections)} sections FAIL; "
            f"report in {result.out}",
            file=sys.stderr,
        )
        return 1
    print(f"granstress reproduce: all {len(result.sections)} sections pass; report in "
          f"{result.out}", file=sys.stderr)  # fmt: skip
    return 0
