"""Command-line interface: a thin layer over the library.

Each sub-command lives in its own module exposing ``register(subparsers)``, which
adds a parser whose ``func(args) -> int`` runs the command. Errors of the
:class:`~granstress.core.errors.GranstressError` family become a one-line message on
standard error and exit code 2; nothing is written to standard output then.
"""

from __future__ import annotations

import argparse
import sys

from granstress.core.errors import GranstressError

#: Sub-commands and the modules that define them, in the order shown by
#: ``granstress --help`` (``import`` is a Python keyword, hence ``importer``).
COMMANDS = (
    ("analyze", "analyze"),
    ("lattice", "lattice"),
    ("import", "importer"),
    ("export", "export"),
    ("jam", "jam"),
    ("respond", "respond"),
    ("modes", "modes"),
    ("ensemble", "ensemble"),
    ("reproduce", "reproduce"),
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit code 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available sub-command registered."""
    import importlib

    from granstress import __version__

    p = _Parser(
        prog="granstress",
        description="Statics of rigid-grain packings: supported stresses, constitutive "
        "laws and stress transmission of periodic granular arrays.",
    )
    p.add_argument("--version", action="version", version=f"granstress {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for _command, module in COMMANDS:
        try:
            mod = importlib.import_module(f".{module}", __name__)
        except ModuleNotFoundError as exc:  # a command module not in this build
            if exc.name == f"{__name__}.{module}":
                continue
            raise
        mod.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``granstress`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except GranstressError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"granstress: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("granstress: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
