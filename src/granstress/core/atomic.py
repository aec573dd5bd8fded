"""The one way granstress writes a file: completely, or not at all.

Every writer (command outputs, figures, exporters, the ensemble store, the report)
goes through :func:`atomic_output` (a file object) or :func:`atomic_path` (a path for
writers that take one, such as ``savefig`` or Parquet). Both

* check the target first (:func:`check_output_path`): it must not be one of the
  command's inputs (the same file, also through another name or a hard link), a
  folder, a FIFO, a block device or a socket, a read-only file, or a new file under
  ``/proc``, ``/sys`` or ``/dev``; its folder must exist and be writable;
* write a regular file into a hidden temporary in the target's folder
  (``.NAME.tmp-XXXXXXXX.SUFFIX``, the same suffix so that format-by-suffix writers
  work), registered with :func:`granstress.core.estimates.register_temporary` so that
  a terminating signal removes it, then ``fsync`` it and move it into place with
  ``os.replace`` only when the block succeeds; any error (a full disk, an interrupt,
  a bug) removes the temporary and leaves the existing file as it was;
* keep the permission bits of a file they replace (a new file gets
  ``0o666 & ~umask``, as ``open`` would give it, or ``perm``), and replace the file a
  symbolic link points to rather than the link;
* write a character device (``/dev/null``, a terminal, ``/dev/stdout``) straight
  through, never replacing the node; so do targets named through ``/dev`` or
  ``/proc`` that are pipes or files (``/dev/stdout`` of a redirected command). A
  device that refuses the write (``/dev/full``) is a one-line
  :class:`~granstress.core.errors.InputError` naming the field.

A write that fails on a regular file (full disk, quota) raises :class:`WriteError`
(exit code 1 on the command line: an environment failure), with the target's name,
never the temporary's.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from granstress.core.errors import GranstressError, InputError
from granstress.core.estimates import TEMPORARY_LOCK, register_temporary, release_temporary

__all__ = [
    "SPECIAL_ROOTS",
    "TEMPORARY_MARK",
    "AtomicFile",
    "OutputTarget",
    "WriteError",
    "atomic_output",
    "atomic_path",
    "check_output_path",
]

#: Folders of special file systems: no new file is created there.
SPECIAL_ROOTS = ("/proc", "/sys", "/dev")

#: Marker in the names of temporaries (``.NAME.tmp-XXXXXXXX.SUFFIX``).
TEMPORARY_MARK = ".tmp-"


class WriteError(GranstressError):
    """A regular file could not be written (full disk, quota, permissions): exit code 1."""

    exit_code = 1


def _show(path: str | os.PathLike[str]) -> str:
    """A path for a message (lone surrogates escaped)."""
    return repr(os.fspath(path).encode("utf-8", "backslashreplace").decode("utf-8"))


def _special(path: str) -> str | None:
    for root in SPECIAL_ROOTS:
        if path == root or path.startswith(root + os.sep):
            return root
    return None


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@dataclass(frozen=True)
class OutputTarget:
    """Where an output goes, as checked by :func:`check_output_path`.

    Attributes
    ----------
    given : str
        The path as given (for messages).
    path : Path
        The file written: the absolute path, the target of a symbolic link resolved.
    direct : bool
        Written straight through (a character device, or a stream named through
        ``/dev`` or ``/proc``) rather than through a temporary and a rename.
    mode : int or None
        Permission bits of the file it replaces (None: a new file).
    """

    given: str
    path: Path
    direct: bool
    mode: int | None


def _kind(st: os.stat_result) -> str | None:
    m = st.st_mode
    if stat.S_ISDIR(m):
        return "a folder"
    if stat.S_ISFIFO(m):
        return "a FIFO (named pipe)"
    if stat.S_ISBLK(m):
        return "a block device"
    if stat.S_ISSOCK(m):
        return "a socket"
    if stat.S_ISREG(m) or stat.S_ISCHR(m):
        return None
    return "not a regular file"  # pragma: no cover - doors, event ports


def _same_as_input(st: os.stat_result, inputs: Iterable[Any]) -> str | None:
    for item in inputs:
        if item is None:
            continue
        try:
            name = os.fspath(item)
        except TypeError:
            continue
        if not name or name == "-":
            continue
        try:
            other = os.stat(name)
        except (OSError, ValueError):
            continue
        if (other.st_dev, other.st_ino) == (st.st_dev, st.st_ino):
            return name
    return None


def check_output_path(
    path: str | os.PathLike[str], inputs: Iterable[Any] = (), *, field: str = "output"
) -> OutputTarget:
    """Check, before any work, that an output can be written at ``path``.

    Parameters
    ----------
    path : path-like
        The path given (``-o``).
    inputs : iterable of path-like
        The command's input files; the output must not be any of them (``-`` and
        None are skipped).
    field : str
        Option name for the error message (``"-o"``).

    Returns
    -------
    OutputTarget
        Where and how the file will be written.

    Raises
    ------
    InputError
        An empty path or one with a NUL character; a folder, FIFO, block device or
        socket; one of the inputs; a read-only file; a missing folder, a folder that
        is a file, one that cannot be written, or a new file under ``/proc``, ``/sys``
        or ``/dev``.
    """
    try:
        text = os.fspath(path)
    except TypeError:
        raise InputError(field, f"expected a file name, got {type(path).__name__}") from None
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if not text.strip():
        raise InputError(field, "the file name must not be empty")
    if "\0" in text:
        raise InputError(field, "the file name must not contain a NUL character")
    expanded = os.path.expanduser(text)
    absolute = os.path.abspath(expanded)
    through_special = _special(absolute) is not None
    if text.endswith(("/", os.sep)):
        raise InputError(field, f"{_show(text)} is a folder, not a file name")
    try:
        st: os.stat_result | None = os.stat(expanded)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        parent = _show(os.path.dirname(absolute))
        raise InputError(field, f"{parent} is a file, not a folder") from None
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            raise InputError(field, f"the file name is too long ({len(text)} characters)") from None
        raise InputError(field, f"cannot use {_show(text)}: {exc.strerror or exc}") from None
    if st is not None:
        same = _same_as_input(st, inputs)
        if same is not None:
            raise InputError(
                field, f"{_show(text)} is the input {_show(same)}: refusing to overwrite an input"
            )
        kind = _kind(st)
        direct_stream = through_special and stat.S_ISFIFO(st.st_mode)
        if kind is not None and not direct_stream:
            raise InputError(field, f"{_show(text)} is {kind}, not a file to write")
        if stat.S_ISCHR(st.st_mode) or (through_special and not stat.S_ISDIR(st.st_mode)):
            if not os.access(expanded, os.W_OK):
                raise InputError(field, f"cannot write {_show(text)}: permission denied")
            return OutputTarget(text, Path(absolute), True, None)
        real = os.path.realpath(expanded)
        if not os.access(real, os.W_OK) or not st.st_mode & 0o222:  # root: no write bit
            raise InputError(field, f"{_show(text)} is read-only: not replaced")
        final = Path(real)
        mode: int | None = stat.S_IMODE(st.st_mode)
    else:
        real_parent = os.path.realpath(os.path.dirname(absolute))
        final = Path(real_parent) / os.path.basename(absolute)
        root = _special(real_parent) or _special(absolute)
        if root is not None:
            raise InputError(field, f"cannot write under {root} (a special file system)")
        if len(os.path.basename(absolute).encode("utf-8", "surrogateescape")) > 255:
            raise InputError(field, f"the file name is too long ({len(text)} characters)")
        parent_text = os.path.dirname(absolute)
        if not os.path.exists(real_parent):
            raise InputError(field, f"folder {_show(parent_text)} does not exist")
        if not os.path.isdir(real_parent):
            raise InputError(field, f"{_show(parent_text)} is a file, not a folder")
        mode = None
    if not os.access(final.parent, os.W_OK | os.X_OK):
        raise InputError(field, f"cannot write in {_show(str(final.parent))}: permission denied")
    return OutputTarget(text, final, False, mode)


class AtomicFile:
    """One output staged in a temporary beside its target, moved into place by
    :meth:`commit` or removed by :meth:`discard`.

    :func:`atomic_output` and :func:`atomic_path` are the usual way in; this class is
    for commands that stage several files and move them together after standard
    output was written.

    Parameters
    ----------
    path : path-like
        The target.
    perm : int, optional
        Permission bits of the new file (default: those of the file it replaces, else
        ``0o666 & ~umask``).
    inputs : iterable of path-like
        Input files that the target must not be.
    field : str
        Option name for messages.
    """

    def __init__(
        self,
        path: str | os.PathLike[str] | OutputTarget,
        *,
        perm: int | None = None,
        inputs: Iterable[Any] = (),
        field: str = "output",
    ) -> None:
        self.target = (
            path if isinstance(path, OutputTarget) else check_output_path(path, inputs, field=field)
        )
        self.field = field
        self.perm = perm
        self.tmp: Path | None = None
        if self.target.direct:
            return
        final = self.target.path
        with TEMPORARY_LOCK:
            try:
                fd, name = tempfile.mkstemp(
                    prefix=f".{final.stem[:100]}{TEMPORARY_MARK}", suffix=final.suffix,
                    dir=final.parent,
                )  # fmt: skip
            except OSError as exc:
                raise self._error(exc) from None
            os.close(fd)
            self.tmp = Path(name)
            register_temporary(self.tmp)

    @property
    def path(self) -> Path:
        """Where to write: the temporary (or the device itself)."""
        return self.tmp if self.tmp is not None else self.target.path

    def _error(self, exc: BaseException) -> GranstressError:
        why = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        text = f"cannot write {_show(self.target.given)}: {why}"
        if self.target.direct:
            return InputError(self.field, text)
        return WriteError(f"{self.field}: {text}")

    def wrap(self, exc: OSError) -> GranstressError:
        """The one-line error for an operating-system error while writing."""
        return self._error(exc)

    def commit(self) -> None:
        """fsync the temporary, give it its permission bits and move it into place."""
        if self.tmp is None:
            return
        try:
            bits = self.perm
            if bits is None:
                bits = self.target.mode if self.target.mode is not None else 0o666 & ~_umask()
            os.chmod(self.tmp, bits)
            with open(self.tmp, "rb") as fh:
                os.fsync(fh.fileno())
            with TEMPORARY_LOCK:
                os.replace(self.tmp, self.target.path)
                release_temporary(self.tmp)
                self.tmp = None
        except OSError as exc:
            self.discard()
            raise self._error(exc) from None
        with contextlib.suppress(OSError):  # make the rename itself durable
            dfd = os.open(self.target.path.parent, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)

    def discard(self) -> None:
        """Remove the temporary (the target stays as it was)."""
        if self.tmp is None:
            return
        with TEMPORARY_LOCK:
            with contextlib.suppress(OSError):
                self.tmp.unlink()
            release_temporary(self.tmp)
            self.tmp = None


#: Errors of a write that carry no file name but can only come from the file written.
_WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS})


def _about(exc: OSError, path: Path) -> bool:
    """Whether ``exc`` is the failure to write ``path``."""
    if exc.filename is not None:
        try:
            return os.fspath(exc.filename) == os.fspath(path)
        except TypeError:  # pragma: no cover
            return False
    return exc.errno in _WRITE_ERRNOS


@contextlib.contextmanager
def atomic_path(
    path: str | os.PathLike[str] | OutputTarget,
    *,
    perm: int | None = None,
    inputs: Iterable[Any] = (),
    field: str = "output",
) -> Iterator[Path]:
    """A path to write the whole file at, moved onto ``path`` when the block succeeds.

    Parameters
    ----------
    path : path-like or OutputTarget
        The target (checked by :func:`check_output_path` unless already an
        :class:`OutputTarget`).
    perm : int, optional
        Permission bits (default: kept from the file replaced, else ``0o666 & ~umask``).
    inputs : iterable of path-like
        Input files the target must not be.
    field : str
        Option name for messages.

    Yields
    ------
    Path
        The temporary (same folder and suffix), or the device for a direct target.

    Raises
    ------
    InputError
        A target refused by :func:`check_output_path`, or a device that refused the write.
    WriteError
        The file system refused the write; nothing was replaced.
    """
    out = AtomicFile(path, perm=perm, inputs=inputs, field=field)
    try:
        yield out.path
    except OSError as exc:
        out.discard()
        if _about(exc, out.path):
            raise out.wrap(exc) from None
        raise
    except BaseException:
        out.discard()
        raise
    out.commit()


@contextlib.contextmanager
def atomic_output(
    path: str | os.PathLike[str] | OutputTarget,
    mode: str = "w",
    *,
    perm: int | None = None,
    inputs: Iterable[Any] = (),
    field: str = "output",
    encoding: str = "utf-8",
) -> Iterator[IO[Any]]:
    """An open file whose content replaces ``path`` only when the block succeeds.

    Parameters
    ----------
    path : path-like or OutputTarget
        The target (see :func:`check_output_path`).
    mode : {"w", "wb"}
        Text (UTF-8) or binary.
    perm : int, optional
        Permission bits (default: kept from the file replaced, else ``0o666 & ~umask``).
    inputs : iterable of path-like
        Input files the target must not be.
    field : str
        Option name for messages.
    encoding : str
        Encoding of a text file.

    Yields
    ------
    file object

    Raises
    ------
    InputError
        A target refused by :func:`check_output_path`, or a device that refused the
        write (``/dev/full``).
    WriteError
        The file system refused the write (full disk); nothing was replaced.

    Examples
    --------
    >>> with atomic_output("out.json") as fh:  # doctest: +SKIP
    ...     fh.write(text)
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    out = AtomicFile(path, perm=perm, inputs=inputs, field=field)
    kwargs: dict[str, Any] = {} if mode == "wb" else {"encoding": encoding, "newline": ""}
    try:
        fh = open(out.path, mode, **kwargs)  # noqa: SIM115 - closed below
    except OSError as exc:
        out.discard()
        raise out.wrap(exc) from None
    try:
        try:
            yield fh
        finally:
            fh.close()
    except OSError as exc:
        out.discard()
        if _about(exc, out.path):
            raise out.wrap(exc) from None
        raise
    except BaseException:
        out.discard()
        raise
    out.commit()
