"""What every command shares: numbers, files, ``--json``, progress and the error style.

The one error style is documented in ``docs/cli.md``: a failure is one line on
standard error, ``granstress: error: FIELD: PROBLEM`` (exit code 2 for bad input),
written by :func:`granstress.cli.main` from an
:class:`~granstress.core.errors.InputError` raised here. Number options are parsed by
one family of functions (:func:`parse_int`, :func:`parse_float` and their list forms),
called in a command's ``run`` (not as argparse ``type=``, whose errors would take
argparse's own style), so that every number error reads the same:
``must be an integer, got 'x'``, ``must be a number, got 'x'``, ``must be finite``,
``must be at least L``, ``must be at most H``.

Files: :func:`check_output_path` (the suffix, then the filesystem checks of
:mod:`granstress.core.atomic`: not an input, not a folder, FIFO or read-only file),
:func:`check_plot_path` (a figure written exactly at the path given),
:class:`Outputs` (files staged, committed after standard output was written), and
:func:`emit` (standard output, then the files: when printing fails, as on a closed
pipe, ``/dev/full`` or a closed standard output, no output file is left).

Progress: :class:`Progress`, one reporter for every command, on standard error only:
a rich bar on a terminal; on anything else plain lines, only for work estimated to be
slow; nothing with ``--no-progress``.

This module imports neither numpy nor rich at import time (``granstress --help``
stays fast).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import threading
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from granstress.cli.output import (
    FIGURE_SUFFIXES,
    OutputError,
    Outputs,
    check_output_path,
    safe_text,
    write_stdout,
)
from granstress.core.errors import InputError

__all__ = [
    "FIGURE_SUFFIXES",
    "HEARTBEAT",
    "NEGATIVE_NUMBER",
    "OutputError",
    "Outputs",
    "Progress",
    "check_output_path",
    "check_plot_path",
    "emit",
    "option_type",
    "parse_float",
    "parse_floats",
    "parse_int",
    "parse_ints",
    "print_json",
    "safe_text",
    "write_stdout",
]

#: What argparse reads as a negative number rather than an option (``-1e3``).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

#: Seconds between two plain progress lines.
HEARTBEAT = 10.0


# ---------------------------------------------------------------------- numbers
def _shown(value: int | float | str) -> str:
    text = str(value)
    return text if len(text) <= 20 else f"a {len(text)}-digit number"


def _bounds(v: float, field: str, low: float | None, high: float | None) -> None:
    if low is not None and v < low:
        raise InputError(field, f"must be at least {low}, got {_shown(v)}")
    if high is not None and v > high:
        raise InputError(field, f"must be at most {high}, got {_shown(v)}")


def parse_int(
    text: str | int, field: str, *, low: int | None = None, high: int | None = None
) -> int:
    """A whole number from the command line (``1e6`` is read as one million).

    Parameters
    ----------
    text : str or int
        The option's text.
    field : str
        The option's name in the message (``"depth"``).
    low, high : int, optional
        Inclusive bounds.

    Returns
    -------
    int

    Raises
    ------
    InputError
        ``must be an integer``, ``must be at least``, ``must be at most``.
    """
    if isinstance(text, bool):
        raise InputError(field, f"must be an integer, got {text!r}")
    if isinstance(text, int):
        v = text
    else:
        s = str(text).strip()
        try:
            v = int(s, 10)
        except ValueError:
            try:
                f = float(s)
            except ValueError:
                raise InputError(field, f"must be an integer, got {safe_text(s)!r}") from None
            if not math.isfinite(f) or f != int(f):
                raise InputError(field, f"must be an integer, got {safe_text(s)!r}") from None
            v = int(f)
    _bounds(v, field, low, high)
    return v


def parse_float(
    text: str | float,
    field: str,
    *,
    low: float | None = None,
    high: float | None = None,
    positive: bool = False,
) -> float:
    """A finite number from the command line.

    Parameters
    ----------
    text : str or float
        The option's text.
    field : str
        The option's name in the message.
    low, high : float, optional
        Inclusive bounds.
    positive : bool
        Refuse zero and negative numbers (``must be positive``).

    Returns
    -------
    float

    Raises
    ------
    InputError
        ``must be a number``, ``must be finite``, ``must be positive``, the bounds.
    """
    s = str(text).strip()
    try:
        v = float(s)
    except (ValueError, OverflowError):
        raise InputError(field, f"must be a number, got {safe_text(s)!r}") from None
    if not math.isfinite(v):
        raise InputError(field, f"must be finite, got {safe_text(s)!r}")
    if positive and not v > 0:
        raise InputError(field, f"must be positive, got {safe_text(s)}")
    _bounds(v, field, low, high)
    return v


def parse_ints(
    values: Iterable[str] | None, field: str, *, low: int | None = None, high: int | None = None
) -> list[int] | None:
    """:func:`parse_int` of every value (None stays None)."""
    if values is None:
        return None
    return [parse_int(v, field, low=low, high=high) for v in values]


def parse_floats(
    values: Iterable[str] | None,
    field: str,
    *,
    low: float | None = None,
    high: float | None = None,
    positive: bool = False,
) -> list[float] | None:
    """:func:`parse_float` of every value (None stays None)."""
    if values is None:
        return None
    return [parse_float(v, field, low=low, high=high, positive=positive) for v in values]


def option_type(parse: Any, **bounds: Any) -> Any:
    """An argparse ``type=`` made of one of the parsers above, for options that argparse
    itself must refuse (its usage error, exit code 2, the same problem text).

    Parameters
    ----------
    parse : callable
        :func:`parse_int` or :func:`parse_float`.
    **bounds
        Their keyword arguments (``low=0``).

    Returns
    -------
    callable
        ``type(text)``, raising :class:`argparse.ArgumentTypeError`.
    """

    def convert(text: str) -> Any:
        try:
            return parse(text, "", **bounds)
        except InputError as exc:
            raise argparse.ArgumentTypeError(exc.message) from None

    convert.__name__ = getattr(parse, "__name__", "number")
    return convert


# ---------------------------------------------------------------------- files
def check_plot_path(
    path: str | os.PathLike[str] | None,
    field: str = "plot",
    suffixes: Sequence[str] = FIGURE_SUFFIXES,
    inputs: Iterable[object] = (),
) -> Path | None:
    """Check a figure's path before any work: written exactly there, or refused.

    Parameters
    ----------
    path : path-like or None
        The path given (None: no figure).
    field : str
        Option name for messages.
    suffixes : sequence of str
        Accepted suffixes; the format follows the suffix (no other name is written:
        ``noext`` is refused, not turned into ``noext.png``).
    inputs : iterable of path-like
        Input files the figure must not be.

    Returns
    -------
    Path or None

    Raises
    ------
    InputError
        An empty path, no suffix or one matplotlib is not asked to write here
        (``.txt``, ``.json``), and the checks of :func:`check_output_path`.
    """
    if path is None:
        return None
    return check_output_path(path, field, suffixes, inputs)


def emit(text: str, outputs: Outputs | None = None) -> None:
    """Write a command's standard output, then move its staged files into place.

    When standard output cannot be written (closed, full, a closed pipe) the staged
    files are removed and the :class:`OutputError` propagates: a failed command leaves
    no output file.

    Parameters
    ----------
    text : str
        The whole output (a newline is added when missing).
    outputs : Outputs, optional
        The staged files.
    """
    try:
        write_stdout(text if text.endswith("\n") else text + "\n")
        if outputs is not None:
            outputs.commit()
    finally:
        if outputs is not None:
            outputs.discard()


def print_json(result: Any, outputs: Outputs | None = None, indent: int | None = 2) -> None:
    """Print a result as JSON through the one converter (:mod:`granstress.core.serialize`),
    then commit ``outputs`` (see :func:`emit`)."""
    from granstress.core.serialize import dumps

    emit(dumps(result, indent=indent), outputs)


# ---------------------------------------------------------------------- progress
class Progress:
    """The progress of one command on standard error.

    On a terminal a rich bar (removed when done); on anything else, plain lines
    ``granstress CMD: ...`` only when ``plain`` (by default: an estimate that says the
    work is slow): the estimate, each new stage, and every :data:`HEARTBEAT` seconds
    the stage, its fraction and the elapsed time. Nothing when not ``enabled``
    (``--no-progress``).

    Use as a context manager; the object is a ``progress(stage, fraction)`` callback.

    Parameters
    ----------
    command : str
        The command's name, in the plain lines.
    estimate : Estimate, optional
        Memory and time of the work (:mod:`granstress.core.estimates`).
    enabled : bool
        False for ``--no-progress``.
    plain : bool, optional
        Whether plain lines are written off a terminal (default: ``estimate.slow``).
    stream : file object, optional
        Standard error by default.
    every : float
        Seconds between plain heartbeat lines.
    stage : str
        The first stage (``"sampling"``).
    lead : str
        Words before the estimate in its line (``"sampling "``).
    """

    def __init__(
        self,
        command: str,
        estimate: Any = None,
        enabled: bool = True,
        plain: bool | None = None,
        stream: Any = None,
        every: float = HEARTBEAT,
        stage: str = "starting",
        lead: str = "",
    ) -> None:
        self.command = command
        self.estimate = estimate
        self.stream = stream
        self.every = every
        self.bar: Any = None
        self.task: Any = None
        self.plain = False
        self.stage = stage
        self.lead = lead
        self.fraction = 0.0
        self._t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if not enabled:
            return
        out = self._stream()
        if _isatty(out):
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TimeElapsedColumn(),
                console=Console(file=out),
                transient=True,
            )
        elif plain if plain is not None else bool(getattr(estimate, "slow", False)):
            self.plain = True

    def _stream(self) -> Any:
        return self.stream if self.stream is not None else sys.stderr

    @property
    def elapsed(self) -> float:
        """Seconds since the reporter was made."""
        return time.perf_counter() - self._t0

    def __enter__(self) -> Progress:
        if self.bar is not None:
            self.bar.start()
        if self.plain:
            est = self.estimate
            if est is not None:
                self.say(f"{self.lead}{est.what}: {est.describe()} estimated")
            self._thread = threading.Thread(target=self._beat, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        if self.bar is not None:
            try:
                self.bar.stop()
            except (OSError, ValueError):  # pragma: no cover - stderr went away
                pass

    def say(self, text: str) -> None:
        """One plain line on standard error (never fails)."""
        try:
            print(f"granstress {self.command}: {text}", file=self._stream(), flush=True)
        except (OSError, ValueError, AttributeError):
            pass

    def _line(self) -> None:
        from granstress.core.estimates import format_seconds

        done = f"{self.fraction:.0%}, " if self.fraction > 0 else ""
        self.say(f"{self.stage} ({done}{format_seconds(self.elapsed)} elapsed)")

    def _beat(self) -> None:
        while not self._stop.wait(self.every):
            self._line()

    def status(self, text: str) -> None:
        """Show the current stage."""
        self(text, 0.0)

    def __call__(self, stage: str, fraction: float = 0.0) -> None:
        new_stage = stage != self.stage
        self.stage, self.fraction = stage, float(fraction)
        if self.plain and new_stage:
            self._line()
        if self.bar is None:
            return
        if self.task is None:
            self.task = self.bar.add_task(stage, total=1.0)
        self.bar.update(self.task, description=stage, completed=fraction)


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, OSError, ValueError):
        return False


def add_no_progress(p: argparse.ArgumentParser) -> None:
    """The ``--no-progress`` option."""
    p.add_argument(
        "--no-progress", action="store_true", help="no progress output on standard error"
    )
