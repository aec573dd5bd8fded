"""Command-line interface: a thin layer over the library.

Each sub-command lives in its own module exposing ``register(subparsers)``, which
adds a parser whose ``func(args) -> int`` runs the command.

:func:`main` is the only place that turns failures into exit codes, each with a
one-line message on standard error and never a traceback:

* 2: bad input (a :class:`~granstress.core.errors.GranstressError`, a usage error);
* 1: an environment failure: a full disk, a closed or full standard output
  (:class:`~granstress.cli.output.OutputError`), not enough memory, any other
  operating-system error, or an unexpected internal error (``GRANSTRESS_DEBUG=1``
  shows its traceback);
* 130: interrupted (SIGINT, also during start-up); 143 and 129: SIGTERM and SIGHUP,
  after removing what the command had begun to write.

Numpy's floating-point warnings are never printed: the commands check their results
for overflow themselves.
"""

from __future__ import annotations

import os
import signal
import sys


# Installed before anything heavy is imported (this module imports numpy only inside
# main()): an interrupt during start-up prints one line and exits 130.
def _interrupted_at_startup(signum, frame) -> None:  # pragma: no cover - exits
    try:
        os.write(2, b"granstress: interrupted\n")
    except OSError:
        pass
    os._exit(130)


def _is_console() -> bool:
    """Whether this process is the ``granstress`` console script or ``python -m granstress``."""
    main_mod = sys.modules.get("__main__")
    spec = getattr(main_mod, "__spec__", None)
    if getattr(spec, "name", None) in ("granstress.__main__", "granstress.cli.__main__"):
        return True
    return os.path.basename(sys.argv[0] if sys.argv else "").startswith("granstress")


if _is_console() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
    signal.signal(signal.SIGINT, _interrupted_at_startup)

import argparse  # noqa: E402

from granstress.core.errors import GranstressError  # noqa: E402

__all__ = ["COMMANDS", "HELP", "build_parser", "command_of", "main"]

#: Sub-commands and the modules that define them, in the order shown by
#: ``granstress --help`` (``import`` is a Python keyword, hence ``importer``).
COMMANDS = (
    ("analyze", "analyze"),
    ("lattice", "lattice"),
    ("import", "importer"),
    ("export", "export"),
    ("jam", "jam"),
    ("respond", "respond"),
    ("elastic", "elastic"),
    ("modes", "modes"),
    ("ensemble", "ensemble"),
    ("reproduce", "reproduce"),
)

#: Exit codes of the signals that end a command (128 + signal number).
SIGNAL_EXIT = {signal.SIGTERM: 143, signal.SIGHUP: 129}


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived: unwinds the command so that its clean-up runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit code 2), and whose
    help and version text fail like any output when standard output cannot take them
    (``--help > /dev/full``, ``>&-``: one line, exit code 1), where argparse itself
    would ignore the error and exit 0."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def _print_message(self, message: str, file=None) -> None:  # type: ignore[override]
        if not message:
            return
        if file is sys.stdout:
            from granstress.cli.output import write_stdout

            write_stdout(message)
            return
        try:
            (file or sys.stderr).write(message)
            (file or sys.stderr).flush()
        except (AttributeError, OSError, ValueError):
            pass


#: The one-line help of each command in ``granstress --help``, so that the list is
#: shown without importing the command modules (a command missing here is imported to
#: be listed; tests/cli/test_startup.py checks that these match the modules' own).
HELP = {
    "analyze": "supported stresses, constitutive law and class of a periodic array",
    "lattice": "write a built-in periodic array of the paper as JSON",
    "import": "a packing from LAMMPS, HOOMD or a table as an array (contacts, rattlers, forces)",
    "export": "write an array as a LAMMPS data file or a VTK contact network",
    "jam": "generate a jammed packing of soft disks or spheres at a given pressure",
    "respond": "forces in a finite slab of a periodic array under a load",
    "elastic": "elastic tensor, bulk and shear moduli of a packing of compliant grains",
    "modes": "Bloch modes along the depth of a slab (dispersion): stable or growing",
    "ensemble": "ensembles of disordered arrays on Dask: run, status, rows, export, summary",
    "reproduce": "recompute the paper's claims and write an HTML/Markdown report",
}

#: :func:`build_parser`'s default: every command module imported and registered.
ALL = "*"


def command_of(argv: list[str]) -> str | None:
    """The sub-command named in ``argv`` (None for none or an unknown one).

    The top-level options (``--help``, ``--version``) take no value, so the command is
    the first argument that is not an option.
    """
    names = {name for name, _module in COMMANDS}
    for arg in argv:
        if arg == "--":
            return None
        if arg.startswith("-"):
            continue
        return arg if arg in names else None
    return None


def build_parser(command: str | None = ALL) -> argparse.ArgumentParser:
    """The top-level parser.

    Parameters
    ----------
    command : str or None
        :data:`ALL` (default): every sub-command fully registered (each command module
        imported); a command's name: that one fully, the others listed by name and
        :data:`HELP` only; None: only the list (``granstress --help`` imports no
        command module).

    Returns
    -------
    argparse.ArgumentParser
    """
    import importlib

    from granstress import __version__

    p = _Parser(
        prog="granstress",
        description="Statics of rigid-grain packings: supported stresses, constitutive "
        "laws and stress transmission of periodic granular arrays.",
    )
    p.add_argument("--version", action="version", version=f"granstress {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in COMMANDS:
        if command == ALL or command == name or name not in HELP:
            importlib.import_module(f".{module}", __name__).register(sub)
        else:
            sub.add_parser(name, help=HELP[name], add_help=False)
    return p


class _ClosedStream:
    """Standard output when it was closed at start-up: every write fails (EBADF)."""

    encoding = "utf-8"
    errors = "strict"

    def write(self, text: str) -> int:
        raise OSError(9, "standard output is closed")

    def flush(self) -> None:
        return None

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:
        raise OSError(9, "standard output is closed")


def _guard_std_streams() -> None:
    """Closed descriptors 0-2 get ``/dev/null`` (so no file the command opens takes
    their number); a closed standard output is remembered and every write to it fails;
    lone surrogates in text output are escaped instead of failing."""
    from granstress.cli import output

    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            new = os.open(os.devnull, os.O_RDWR)
            if new != fd:
                os.dup2(new, fd)
                os.close(new)
            if fd == 1:
                output.mark_stdout_closed()
                sys.stdout = _ClosedStream()  # type: ignore[assignment]
            elif fd == 2:
                sys.stderr = open(os.devnull, "w")  # noqa: SIM115
    for stream in (sys.stdout, sys.stderr):
        reconf = getattr(stream, "reconfigure", None)
        if reconf is not None:
            try:
                reconf(errors="backslashreplace")
            except (ValueError, OSError):
                pass


def _say(text: str) -> None:
    from granstress.cli.output import safe_text

    try:
        print(f"granstress: {safe_text(text)}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _first_line(exc: BaseException) -> str:
    text = str(exc)
    return text.splitlines()[0] if text.strip() else type(exc).__name__


def _os_error(exc: OSError) -> str:
    from granstress.cli.output import stdout_error

    if isinstance(exc, BrokenPipeError) or exc.filename is None:
        # a write without a file name is a write to standard output or error
        return str(stdout_error(exc))
    what = exc.strerror or type(exc).__name__
    return f"{what}: {exc.filename}"


def _install_signals() -> dict:
    """SIGINT raises KeyboardInterrupt, SIGTERM and SIGHUP raise :class:`Terminated`
    (main thread only; a signal ignored by the parent, as under ``nohup``, stays
    ignored); returns the previous handlers."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}

    def terminate(signum, frame):
        raise Terminated(signum)

    old = {}
    for sig, handler in (
        (signal.SIGINT, signal.default_int_handler),
        (signal.SIGTERM, terminate),
        (signal.SIGHUP, terminate),
    ):
        if signal.getsignal(sig) is signal.SIG_IGN:  # nohup, background jobs: keep ignoring
            continue
        old[sig] = signal.signal(sig, handler)
    return old


#: Seconds a signal gives the command to unwind (and clean up) by itself before the
#: watchdog removes its temporaries and exits: the interpreter runs signal handlers
#: only between bytecodes, not inside a long LAPACK call.
SIGNAL_GRACE = 2.0


def _start_watchdog():
    """Wake a thread on SIGINT/SIGTERM/SIGHUP (``signal.set_wakeup_fd``); if the command
    has not finished :data:`SIGNAL_GRACE` seconds later, the thread removes the
    registered temporaries, prints the one-line message and exits with the signal's
    code. Returns the function that stops it."""
    import threading

    from granstress.core.estimates import remove_temporaries

    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    r, w = os.pipe()
    os.set_blocking(w, False)
    try:
        old_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    except (ValueError, OSError):  # pragma: no cover
        os.close(r)
        os.close(w)
        return lambda: None
    done = threading.Event()
    codes = {int(signal.SIGINT): 130, **{int(k): v for k, v in SIGNAL_EXIT.items()}}

    def watch() -> None:
        while True:
            try:
                data = os.read(r, 64)
            except OSError:
                return
            if not data or done.is_set():
                return
            for sig in data:
                if sig not in codes:
                    continue
                if done.wait(SIGNAL_GRACE):
                    return
                remove_temporaries()
                word = "interrupted" if sig == signal.SIGINT else "terminated"
                try:
                    os.write(2, f"granstress: {word}\n".encode())
                finally:
                    os._exit(codes[sig])

    thread = threading.Thread(target=watch, name="granstress-signals", daemon=True)
    thread.start()

    def stop() -> None:
        done.set()
        try:
            signal.set_wakeup_fd(old_fd)
        except (ValueError, OSError):  # pragma: no cover
            pass
        os.close(w)
        thread.join(timeout=1.0)
        os.close(r)

    return stop


def _no_watchdog() -> None:
    return None


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``granstress`` console script.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code (see the module docstring).
    """
    console = _is_console()
    old: dict = {}
    stop = _no_watchdog
    code = 1
    try:
        try:
            old = _install_signals()
            if old:
                stop = _start_watchdog()
            code = _main(argv)
        finally:
            if console:  # from here on a signal exits at once, with one line
                _exit_on_signals(old)
            stop()
    except KeyboardInterrupt:
        code = _signalled(signal.SIGINT)
    except Terminated as exc:
        code = _signalled(exc.signum)
    finally:
        if not console:
            for sig, handler in old.items():
                if handler is not None:
                    signal.signal(sig, handler)
    if console:
        _finish(code)  # pragma: no cover - exits the process
    return code


def _finish(code: int) -> None:  # pragma: no cover - exits the process
    """End the console script: run the exit hooks (atexit, other threads) while a signal
    still exits with one line and its code (:func:`_exit_on_signals`), then leave without
    the interpreter's shutdown, where Python restores the default handlers and a late
    SIGTERM or SIGINT would end the process with no word."""
    import threading

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    me = threading.current_thread()
    for thread in threading.enumerate():
        if thread is not me and not thread.daemon:
            thread.join()
    try:
        import atexit

        atexit._run_exitfuncs()
    except BaseException:  # noqa: BLE001 - the exit code is already decided
        pass
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    os._exit(code)


def _signal_code(signum: int) -> int:
    return 130 if signum == signal.SIGINT else SIGNAL_EXIT.get(signum, 128 + signum)


def _signalled(signum: int) -> int:
    """The one line of a command ended by a signal; returns its exit code."""
    _say("interrupted" if signum == signal.SIGINT else "terminated")
    return _signal_code(signum)


def _exit_on_signals(handled: dict) -> None:
    """After the command (console script only): SIGINT, SIGTERM and SIGHUP, unless
    ignored from the start, remove the registered temporaries, write one line and exit
    with the signal's code at once, so that a signal just after the output, or during
    the interpreter's shutdown, never prints a traceback."""

    def leave(signum, frame):  # pragma: no cover - exits the process
        try:
            from granstress.core.estimates import remove_temporaries

            remove_temporaries()
        except BaseException:  # noqa: BLE001 - exiting regardless
            pass
        word = b"interrupted" if signum == signal.SIGINT else b"terminated"
        try:
            os.write(2, b"granstress: " + word + b"\n")
        finally:
            os._exit(_signal_code(signum))

    for sig in handled:
        try:
            signal.signal(sig, leave)
        except (ValueError, OSError):  # pragma: no cover - not the main thread
            pass


def _main(argv: list[str] | None) -> int:
    import warnings

    _guard_std_streams()
    from granstress.cli.output import silence_stdout

    argv = sys.argv[1:] if argv is None else list(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            parser = build_parser(command_of(argv))
            args = parser.parse_args(argv)
            if not getattr(args, "func", None):
                parser.print_help(sys.stderr)
                return 2
            import numpy as np  # the commands' numerics: imported once a command runs

            with np.errstate(all="ignore"):
                rc = int(args.func(args) or 0)
            if sys.stdout is not None:
                sys.stdout.flush()
            return rc
        except GranstressError as exc:
            _say(f"error: {_first_line(exc)}")
            return int(getattr(exc, "exit_code", 2))
        except MemoryError as exc:
            _say(f"error: not enough memory ({_first_line(exc)})")
            return 1
        except OSError as exc:
            silence_stdout()
            _say(f"error: {_os_error(exc)}")
            return 1
        except RecursionError as exc:
            _say(f"error: input too deeply nested ({_first_line(exc)})")
            return 2
        except Exception as exc:
            if os.environ.get("GRANSTRESS_DEBUG"):
                raise
            _say(
                f"error: internal error ({type(exc).__name__}: {_first_line(exc)}); "
                "GRANSTRESS_DEBUG=1 shows the traceback"
            )
            return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
