"""Running the report: sections in order, progress on standard error, atomic output.

:func:`build_report` computes every section, renders ``report.html``,
``report.md``, ``figures/*.png`` and ``results.json`` into a temporary folder next
to the destination and moves it into place only at the end, so an interrupted or
failed run never leaves a half-written report. An existing destination is replaced
only if it is empty or holds a previous report (a ``results.json`` written by
``granstress reproduce``); anything else is refused.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
import tempfile
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from granstress.core.errors import InputError
from granstress.report import sections as registry
from granstress.report.core import (
    GENERATOR_TAG,
    Section,
    SectionSpec,
    Settings,
    Unavailable,
    require,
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
    """Compute one section, turning missing modules and errors into a failing section.

    Parameters
    ----------
    spec : SectionSpec
        What to compute.
    settings : Settings
        Sizes and seed of the run.

    Returns
    -------
    Section
        Filled; ``available`` is False when a module of ``spec.requires`` is missing,
        ``error`` holds what the computation raised.
    """
    sec = Section(spec.key, spec.title, spec.paper, spec.requires)
    t0 = time.perf_counter()
    try:
        for mod in spec.requires:
            require(mod)
        spec.compute(sec, settings)
    except Unavailable as exc:
        sec.available = False
        sec.missing = exc.what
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


def _check_destination(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} exists and is not a folder")
    if out.is_dir():
        entries = list(out.iterdir())
        if not entries:
            return
        res = out / "results.json"
        try:
            doc = json.loads(res.read_text(encoding="utf-8"))
            ok = isinstance(doc, dict) and doc.get("generator") == GENERATOR_TAG
        except (OSError, ValueError):
            ok = False
        if not ok:
            raise InputError(
                "--out",
                f"{out} exists and does not hold a granstress report; choose another folder",
            )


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
    out = Path(out).expanduser().absolute()
    _check_destination(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    settings = Settings(quick=quick, seed=seed)
    t0 = time.perf_counter()
    bar = _Progress(len(specs) + 1, enabled=progress)
    sections: list[Section] = []
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        tmp.chmod(0o777 & ~_umask())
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
        write_report(tmp, sections, info)
        _move_into_place(tmp, out)
        bar.finish("writing the report", str(out), time.perf_counter() - t1)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        bar.close()
    return ReportResult(out, sections, time.perf_counter() - t0)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _move_into_place(tmp: Path, out: Path) -> None:
    """Replace ``out`` by ``tmp`` (renames on the same file system)."""
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        old.rmdir()
        os.replace(out, old)
    try:
        os.replace(tmp, out)
    except BaseException:
        if old is not None:
            os.replace(old, out)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
