"""Running the report: sections in order, progress on standard error, atomic output.

:func:`build_report` computes every section, renders ``report.html``,
``report.md``, ``figures/*.png`` and ``results.json`` into a hidden temporary folder
next to the destination (``.DIR.tmp-XXXX``) and moves it into place only at the end,
so an interrupted, terminated or failed run never leaves a half-written report nor
its temporary folder.

The destination is checked twice: before the run and again at the moment of the
move (another program may have created it meanwhile). It is written only if it is
missing, an empty folder (the report's files are moved into it) or a previous report
of ours (``results.json`` written by ``granstress reproduce`` and nothing but the
report's files); anything else is refused and never removed. Paths that must never be
replaced are refused outright: an empty path, the current folder or a folder above
it, ``/``, the home folder or a folder above it, special file systems and paths
below a file.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import platform
import shutil
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from granstress.core.errors import GranstressError, InputError
from granstress.core.estimates import TEMPORARY_LOCK, register_temporary, release_temporary
from granstress.report import sections as registry
from granstress.report.core import (
    GENERATOR_TAG,
    Section,
    SectionSpec,
    Settings,
)
from granstress.report.render import RunInfo, render_html, render_json, render_markdown


@dataclass
class ReportResult:
    """Outcome of :func:`build_report`.

    Attributes
    ----------
    out : Path
        The report folder.
    sections : list of Section
        Computed sections.
    seconds : float
        Total wall time.
    """

    out: Path
    sections: list[Section]
    seconds: float

    @property
    def passed(self) -> bool:
        """Whether every section passed."""
        return all(s.passed for s in self.sections)


def run_section(spec: SectionSpec, settings: Settings) -> Section:
    """Compute one section, turning a missing package and errors into a failing section.

    Parameters
    ----------
    spec : SectionSpec
        What to compute.
    settings : Settings
        Sizes and seed of the run.

    Returns
    -------
    Section
        Filled; ``available`` is False when the computation imports a package that is
        not installed (``missing`` names it), ``error`` holds what else it raised.
    """
    sec = Section(spec.key, spec.title, spec.paper)
    t0 = time.perf_counter()
    try:
        spec.compute(sec, settings)
    except ModuleNotFoundError as exc:
        sec.available = False
        sec.missing = f"{exc.name or 'a module'} ({exc})"
    except Exception as exc:  # a failing computation must not stop the report
        sec.error = f"{type(exc).__name__}: {exc}"
        sec.results["traceback"] = traceback.format_exc(limit=8)
    sec.seconds = time.perf_counter() - t0
    return sec


class _Progress:
    """A rich progress bar on a terminal, one plain line per step otherwise."""

    def __init__(self, total: int, enabled: bool = True) -> None:
        from rich.console import Console

        self.console = Console(stderr=True)
        self.enabled = enabled
        self.total = total
        self.done = 0
        self._bar = None
        if enabled and self.console.is_terminal:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
            )

            self._bar = Progress(
                TextColumn("[bold]reproduce[/bold] {task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                console=self.console,
                transient=False,
            )
            self._task = self._bar.add_task("", total=total)
            self._bar.start()

    def start(self, what: str) -> None:
        if self._bar is not None:
            short = what if len(what) <= 36 else what[:35] + "…"
            self._bar.update(self._task, description=short)

    def finish(self, what: str, outcome: str, seconds: float) -> None:
        self.done += 1
        if self._bar is not None:
            self._bar.update(self._task, advance=1)
            self._bar.console.print(f"  {what}: {outcome} ({seconds:.1f} s)", highlight=False)
        elif self.enabled:
            print(
                f"[{self.done}/{self.total}] {what}: {outcome} ({seconds:.1f} s)",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


class ReportWriteError(GranstressError):
    """The report could not be written (full disk, permissions): exit code 1."""

    exit_code = 1


#: What a report folder holds: these entries, ``figures/`` holding PNG files only.
REPORT_ENTRIES = frozenset({"report.html", "report.md", "results.json", "figures"})

#: Folders of special file systems where no report is written.
SPECIAL_ROOTS = ("/proc", "/sys", "/dev")


def _shown(path: Path | str) -> str:
    return str(path).encode("utf-8", "backslashreplace").decode("utf-8")


def not_a_report(folder: Path) -> str | None:
    """Why ``folder`` is not a granstress report that may be replaced (None: it is one).

    A report of ours holds ``results.json`` written by ``granstress reproduce``, and
    nothing but ``report.html``, ``report.md``, ``results.json`` and ``figures/*.png``;
    anything else (a note of the user, a sub-folder) makes it someone else's folder.
    """
    try:
        entries = {e.name: e for e in os.scandir(folder)}
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    extra = sorted(set(entries) - REPORT_ENTRIES)
    if extra:
        shown = ", ".join(_shown(n) for n in extra[:3]) + (", ..." if len(extra) > 3 else "")
        return f"holds files that are not part of a granstress report ({shown})"
    res = entries.get("results.json")
    try:
        ok = res is not None and res.is_file(follow_symlinks=False)
        doc = json.loads(Path(res.path).read_text(encoding="utf-8")) if ok else None
        ok = ok and isinstance(doc, dict) and doc.get("generator") == GENERATOR_TAG
    except (OSError, ValueError):
        ok = False
    if not ok:
        return "does not hold a granstress report"
    figs = entries.get("figures")
    if figs is not None:
        if not figs.is_dir(follow_symlinks=False):
            return "holds a 'figures' that is not a folder"
        try:
            bad = [
                e.name
                for e in os.scandir(figs.path)
                if not (e.name.endswith(".png") and e.is_file(follow_symlinks=False))
            ]
        except OSError as exc:
            return f"cannot be read ({exc.strerror or exc})"
        if bad:
            return f"holds files that are not part of a granstress report (figures/{bad[0]})"
    for name in ("report.html", "report.md", "results.json"):
        e = entries.get(name)
        if e is not None and not e.is_file(follow_symlinks=False):
            return f"holds a {name!r} that is not a regular file"
    return None


def _is_empty_dir(path: Path) -> bool:
    try:
        with os.scandir(path) as it:
            return next(it, None) is None
    except OSError:
        return False


def check_destination_path(out: str | os.PathLike[str]) -> Path:
    """The absolute report folder for ``--out``, or an InputError for a path that must
    never be replaced: empty, the current folder or one above it, ``/``, the home
    folder or one above it, a special file system, or below a file.

    Parameters
    ----------
    out : path-like

    Returns
    -------
    Path
        Absolute, with ``~`` expanded.

    Raises
    ------
    InputError
    """
    text = os.fspath(out)
    if not text.strip():
        raise InputError("--out", "must not be empty (name the report folder)")
    if "\0" in text:
        raise InputError("--out", "must not contain a NUL character")
    path = Path(os.path.abspath(Path(text).expanduser()))
    real = Path(os.path.realpath(path))
    cwd = Path(os.path.realpath(os.getcwd()))
    home = Path(os.path.realpath(Path("~").expanduser()))
    if real == Path(real.anchor):
        raise InputError("--out", f"refusing to replace the root folder {_shown(real)}")
    if real == cwd or real in cwd.parents:
        raise InputError(
            "--out", f"{_shown(text)!r} is the current folder or holds it; name a new folder"
        )
    if real == home or real in home.parents:
        raise InputError(
            "--out", f"{_shown(text)!r} is the home folder or holds it; name a new folder"
        )
    for root in SPECIAL_ROOTS:
        if str(real) == root or str(real).startswith(root + os.sep):
            raise InputError("--out", f"cannot write under {root} (a special file system)")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError("--out", f"{_shown(parent)} is a file, not a folder")
            break
    return path


def _check_destination(out: Path) -> None:
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise InputError("--out", f"{_shown(out)} exists and is not a folder")
    if out.is_dir() and not _is_empty_dir(out):
        why = not_a_report(out)
        if why is not None:
            raise InputError("--out", f"{_shown(out)} exists and {why}; choose another folder")


def _environment() -> dict[str, str]:
    import matplotlib
    import numpy
    import scipy

    return {
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "matplotlib": matplotlib.__version__,
    }


def write_report(folder: Path, sections: list[Section], info: RunInfo) -> None:
    """Write every file of the report into ``folder`` (which must exist)."""
    figs = folder / "figures"
    figs.mkdir(exist_ok=True)
    names: set[str] = set()
    for s in sections:
        for f in s.figures:
            if f.name in names:
                raise ValueError(f"duplicate figure name {f.name!r}")
            names.add(f.name)
            (folder / f.filename).write_bytes(f.png)
    (folder / "report.md").write_text(render_markdown(sections, info), encoding="utf-8")
    (folder / "report.html").write_text(render_html(sections, info), encoding="utf-8")
    (folder / "results.json").write_text(render_json(sections, info), encoding="utf-8")


def build_report(
    out: str | os.PathLike[str],
    quick: bool = False,
    full: bool = False,
    seed: int = 2024,
    progress: bool = True,
    specs: Sequence[SectionSpec] | None = None,
) -> ReportResult:
    """Compute every section and write the report folder.

    Parameters
    ----------
    out : path
        Destination folder (replaced if it holds a previous report).
    quick : bool
        Smaller ensembles and slabs (well under 30 s).
    full : bool
        The full size of the disorder study (see :class:`Settings`).
    seed : int
        Base seed of every random ensemble (non-negative).
    progress : bool
        Show progress on standard error.
    specs : sequence of SectionSpec, optional
        Sections to compute (default: all, :data:`granstress.report.sections.SECTIONS`).

    Returns
    -------
    ReportResult

    Raises
    ------
    InputError
        Bad seed or destination.
    """
    from granstress import __version__

    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError("--seed", f"must be a non-negative integer, got {seed!r}")
    if specs is None:
        specs = registry.SECTIONS
    out = check_destination_path(out)
    _check_destination(out)
    settings = Settings(quick=quick, seed=seed, full=full)
    t0 = time.perf_counter()
    created: list[Path] = []
    tmp: Path | None = None
    bar = None
    try:
        with _signals_blocked():
            created = _make_parents(out.parent)
            tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
            register_temporary(tmp, folder=True)
        tmp.chmod(0o777 & ~_umask())
        bar = _Progress(len(specs) + 1, enabled=progress)
        sections: list[Section] = []
        for spec in specs:
            bar.start(spec.title)
            sec = run_section(spec, settings)
            sections.append(sec)
            detail = sec.status if sec.available else f"{sec.status}: {sec.missing}"
            if sec.error:
                detail = f"FAIL: {sec.error}"
            bar.finish(spec.title, detail, sec.seconds)
        bar.start("writing the report")
        t1 = time.perf_counter()
        info = RunInfo(
            version=__version__,
            quick=quick,
            seed=seed,
            created=datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
            seconds=time.perf_counter() - t0,
            environment=_environment(),
        )
        try:
            write_report(tmp, sections, info)
        except OSError as exc:
            raise ReportWriteError(
                f"--out: cannot write the report beside {_shown(out)}: {exc.strerror or exc}"
            ) from None
        with _signals_blocked(), TEMPORARY_LOCK:
            _move_into_place(tmp, out)
            release_temporary(tmp)
            tmp = None
            created = []
        bar.finish("writing the report", _shown(out), time.perf_counter() - t1)
    except BaseException:
        with _signals_blocked(), TEMPORARY_LOCK:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
                release_temporary(tmp)
            for folder in reversed(created):
                with contextlib.suppress(OSError):
                    folder.rmdir()
        raise
    finally:
        if bar is not None:
            bar.close()
    return ReportResult(out, sections, time.perf_counter() - t0)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP while a folder is created, moved or removed, so
    that a signal cannot leave it half-done; they are delivered right after."""
    sigs = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    except (AttributeError, OSError, ValueError):  # pragma: no cover - not POSIX
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; returns those created (outermost first)."""
    missing = []
    p = folder
    while not p.exists():
        missing.append(p)
        p = p.parent
    made = []
    try:
        for m in reversed(missing):
            m.mkdir()
            made.append(m)
    except OSError as exc:
        for m in reversed(made):
            with contextlib.suppress(OSError):
                m.rmdir()
        why = exc.strerror or exc
        raise InputError("--out", f"cannot create {_shown(folder)}: {why}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError("--out", f"cannot write in {_shown(folder)}: permission denied")
    return made


_RENAME_NOREPLACE = 1


def _rename_noreplace(src: Path, dst: Path) -> None:
    """Rename ``src`` to ``dst`` only if ``dst`` does not exist (atomically where the
    kernel offers ``renameat2(RENAME_NOREPLACE)``).

    Raises
    ------
    FileExistsError
        ``dst`` exists.
    """
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (AttributeError, OSError):  # pragma: no cover - no renameat2
        fn = None
    if fn is not None:
        at_fdcwd = -100
        rc = fn(at_fdcwd, os.fsencode(src), at_fdcwd, os.fsencode(dst), _RENAME_NOREPLACE)
        if rc == 0:
            return
        err = ctypes.get_errno()
        if err not in (errno.ENOSYS, errno.EINVAL):
            raise OSError(err, os.strerror(err), str(dst))
    # fallback (file systems without RENAME_NOREPLACE): rename refuses a non-empty dst
    if os.path.lexists(dst):
        raise FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), str(dst))
    os.rename(src, dst)


def _remove_report(folder: Path) -> None:
    """Remove a report folder of ours entry by entry (never anything else in it)."""
    figs = folder / "figures"
    if figs.is_dir():
        for e in os.scandir(figs):
            if e.name.endswith(".png") and e.is_file(follow_symlinks=False):
                with contextlib.suppress(OSError):
                    os.unlink(e.path)
        with contextlib.suppress(OSError):
            figs.rmdir()
    for name in ("report.html", "report.md", "results.json"):
        with contextlib.suppress(FileNotFoundError):
            (folder / name).unlink()
    try:
        folder.rmdir()
    except OSError:
        print(
            f"granstress: warning: the previous report was kept at {_shown(folder)} "
            "(something else was written into it)",
            file=sys.stderr,
        )


def _refuse(out: Path, why: str) -> InputError:
    return InputError(
        "--out", f"{_shown(out)} {why}; the report was not written (choose another folder)"
    )


def _move_into_place(tmp: Path, out: Path) -> None:
    """Put the finished report ``tmp`` at ``out``, checking ``out`` again now.

    * ``out`` missing: ``tmp`` is renamed to it (never over something that appears).
    * ``out`` an empty folder: the report's entries are moved into it.
    * ``out`` a previous report of ours: it is moved aside, checked again, replaced,
      then removed entry by entry.
    * anything else (a file, a folder of someone else, also one that appeared while the
      report was being made): refused; nothing is removed.
    """
    try:
        _rename_noreplace(tmp, out)
        return
    except FileExistsError:
        pass
    except OSError as exc:
        if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
            raise ReportWriteError(
                f"--out: cannot move the report to {_shown(out)}: {exc.strerror or exc}"
            ) from None
    if out.is_symlink() or not out.is_dir():
        raise _refuse(out, "exists and is not a folder")
    if _is_empty_dir(out):
        moved: list[str] = []
        try:
            for name in sorted(os.listdir(tmp)):
                _rename_noreplace(tmp / name, out / name)
                moved.append(name)
        except OSError:
            for name in moved:
                with contextlib.suppress(OSError):
                    _rename_noreplace(out / name, tmp / name)
            raise _refuse(out, "was written to while the report was moved into it") from None
        tmp.rmdir()
        return
    why = not_a_report(out)
    if why is not None:
        raise _refuse(out, f"exists and {why}")
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
    old.rmdir()
    try:
        _rename_noreplace(out, old)
    except OSError:
        raise _refuse(out, "changed while the report was moved into place") from None
    why = not_a_report(old)
    if why is not None:  # replaced between the check and the move: put it back
        _rename_noreplace(old, out)
        raise _refuse(out, f"exists and {why}")
    try:
        _rename_noreplace(tmp, out)
    except OSError:
        try:
            _rename_noreplace(old, out)
        except OSError:
            raise _refuse(
                out, f"appeared while the report was moved; the previous report is at {old}"
            ) from None
        raise _refuse(out, "appeared while the report was moved into place") from None
    _remove_report(old)
