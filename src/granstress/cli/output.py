"""Writing a command's outputs: files exactly at the path given, and standard output.

Every file a command writes goes through :class:`Outputs`: the path is checked first
(:func:`check_output_path`: not empty, a supported suffix, not an input, an existing
folder that is not a file or on ``/proc``, ``/sys`` or ``/dev``), the content is
written through the one atomic-write helper (:mod:`granstress.core.atomic`) to a
hidden temporary file beside it (``.NAME.tmp-XXXX.SUFFIX``) and moved into place by
:meth:`Outputs.commit` only after standard output was written. A failure at any
point removes the temporary files, so a failed command leaves nothing half-written
and no file behind.

:func:`write_stdout` writes the text of a command; a closed or full standard output
(``>&-``, ``> /dev/full``, a closed pipe) becomes an :class:`OutputError` (exit code
1, an environment failure), and standard output is then pointed at ``/dev/null`` so
that the interpreter's final flush cannot print a traceback.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from granstress.core import atomic
from granstress.core.errors import GranstressError, InputError

__all__ = [
    "FIGURE_SUFFIXES",
    "OutputError",
    "Outputs",
    "check_output_path",
    "safe_text",
    "stdout_closed",
    "write_stdout",
]

#: Suffixes of figure files (the format follows the suffix).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")

#: Folders of special file systems where no new output file is written.
SPECIAL_ROOTS = atomic.SPECIAL_ROOTS


class OutputError(GranstressError):
    """An output could not be written (full disk, closed standard output): exit code 1."""

    exit_code = 1


def safe_text(text: str) -> str:
    """``text`` with lone surrogates (undecodable bytes of a file) escaped as ``\\udcff``.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
        Encodable as UTF-8 (for terminals, files and figure titles).
    """
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def check_output_path(
    path: str | os.PathLike[str],
    field: str,
    suffixes: Sequence[str],
    inputs: Iterable[object] = (),
    devices: bool = False,
) -> Path:
    """Check that an output file can be written exactly at ``path``.

    The suffix is checked here; everything else (inputs, folders, devices, read-only
    files, special file systems) by :func:`granstress.core.atomic.check_output_path`.

    Parameters
    ----------
    path : path-like
        The path given on the command line.
    field : str
        Option name for the error message (``"plot"``).
    suffixes : sequence of str
        Accepted suffixes, lower case with the dot (``(".png", ".pdf")``).
    inputs : iterable of path-like
        The command's input files, which the output must not be.
    devices : bool
        Accept a character device or a stream named through ``/dev`` (``/dev/null``,
        ``/dev/stdout``) whatever its name, written straight through (for outputs of
        one format; a figure's format follows its suffix).

    Returns
    -------
    Path
        The absolute path.

    Raises
    ------
    InputError
        An empty path, a folder, a missing or unsupported suffix, a parent folder that
        does not exist or is a file, a special file system, an input, a read-only
        file, or an existing path that is not a regular file or a character device.
    """
    text = os.fspath(path)
    allowed = ", ".join(suffixes)
    if devices and text.strip() and "\0" not in text:
        try:
            target = atomic.check_output_path(text, inputs, field=field)
        except InputError:
            target = None
        if target is not None and target.direct:
            return target.path
    if not text.strip():
        raise InputError(field, f"the file name must not be empty (use a name ending in {allowed})")
    if "\0" in text:
        raise InputError(field, "the file name must not contain a NUL character")
    p = Path(text).expanduser()
    if text.endswith(("/", os.sep)) or p.is_dir():
        raise InputError(field, f"{safe_text(text)!r} is a folder, not a file name")
    suffix = p.suffix.lower()
    if not suffix:
        raise InputError(field, f"{safe_text(text)!r} has no suffix: name the format ({allowed})")
    if suffix not in suffixes:
        raise InputError(
            field, f"unsupported suffix {safe_text(p.suffix)!r} (supported: {allowed})"
        )
    target = atomic.check_output_path(text, inputs, field=field)
    return target.path if target.direct else Path(os.path.abspath(p))


class Outputs:
    """The files of one command, staged beside their destination, committed together.

    Use as a context manager: leaving the block by an exception (including an
    interrupt or a termination signal turned into one) removes every staged file.
    Each file goes through :class:`granstress.core.atomic.AtomicFile`.

    Examples
    --------
    >>> with Outputs() as out:  # doctest: +SKIP
    ...     out.stage(path, lambda tmp: fig.savefig(tmp))
    ...     write_stdout(text)
    ...     out.commit()
    """

    def __init__(self) -> None:
        self._staged: list[atomic.AtomicFile] = []

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.discard()

    @property
    def paths(self) -> list[Path]:
        """Destinations staged so far."""
        return [f.target.path for f in self._staged]

    def stage(
        self,
        path: str | os.PathLike[str],
        write: Callable[[Path], object],
        field: str = "output",
        inputs: Iterable[object] = (),
    ) -> None:
        """Write a file into a hidden temporary beside ``path`` (same suffix).

        Parameters
        ----------
        path : path-like
            Destination (checked by :func:`check_output_path`).
        write : callable
            ``write(tmp_path)`` writes the whole file at ``tmp_path``.
        field : str
            Option name for error messages.
        inputs : iterable of path-like
            Input files the destination must not be.

        Raises
        ------
        OutputError
            The file system refused the write (full disk, permissions).
        InputError
            A device refused the write (``/dev/full``), or a refused destination.
        """
        staged = atomic.AtomicFile(path, inputs=inputs, field=field)
        self._staged.append(staged)
        try:
            write(staged.path)
        except OSError as exc:
            raise _output_error(staged.wrap(exc)) from None

    def commit(self) -> None:
        """Move every staged file into place (renames within each folder)."""
        while self._staged:
            try:
                self._staged[0].commit()
            except atomic.WriteError as exc:
                raise _output_error(exc) from None
            self._staged.pop(0)

    def discard(self) -> None:
        """Remove the staged temporary files (nothing is moved into place)."""
        while self._staged:
            self._staged.pop().discard()


def _output_error(exc: GranstressError) -> GranstressError:
    """A regular file's write failure as an :class:`OutputError` (exit 1); a device's
    refusal stays an input error (exit 2)."""
    if isinstance(exc, atomic.WriteError):
        return OutputError(str(exc))
    return exc


_STDOUT_CLOSED = False


def stdout_closed() -> bool:
    """Whether standard output was closed when the command started (``>&-``)."""
    return _STDOUT_CLOSED


def mark_stdout_closed() -> None:
    """Record that standard output was closed at start-up (see :func:`granstress.cli.main`)."""
    global _STDOUT_CLOSED
    _STDOUT_CLOSED = True


def silence_stdout() -> None:
    """Point file descriptor 1 at ``/dev/null`` after a failed write, so that the
    interpreter's final flush of the unwritten buffer succeeds quietly."""
    with contextlib.suppress(OSError, ValueError):
        fd = os.open(os.devnull, os.O_WRONLY)
        if fd != 1:
            os.dup2(fd, 1)
            os.close(fd)


def stdout_error(exc: BaseException) -> OutputError:
    """The one-line error for a failed write to standard output."""
    code = getattr(exc, "errno", None)
    if code == errno.EPIPE:
        why = "the reader closed the pipe"
    elif code == errno.EBADF or isinstance(exc, ValueError):
        why = "it is closed"
    else:
        why = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
    return OutputError(f"cannot write to standard output: {why}")


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output and flush it.

    Parameters
    ----------
    text : str
        Lone surrogates are escaped (``\\udcff``).

    Raises
    ------
    OutputError
        Standard output is closed, full or a closed pipe.
    """
    if _STDOUT_CLOSED or sys.stdout is None:
        raise OutputError("cannot write to standard output: it is closed")
    try:
        raw = getattr(sys.stdout, "buffer", None)
        if isinstance(raw, io.RawIOBase):
            # unbuffered (PYTHONUNBUFFERED=1, python -u): the text layer writes through
            # to the file and ignores a partial write to a pipe, so loop until all of
            # it is written or the write fails
            sys.stdout.flush()
            data = memoryview(safe_text(text).encode(sys.stdout.encoding or "utf-8"))
            while data:
                n = raw.write(data)
                if not n:
                    raise OSError(errno.EAGAIN, "standard output accepts no more data")
                data = data[n:]
        else:
            sys.stdout.write(safe_text(text))
            sys.stdout.flush()
    except (OSError, ValueError) as exc:
        silence_stdout()
        raise stdout_error(exc) from None
