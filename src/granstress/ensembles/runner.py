"""Run an ensemble on Dask: one task per realisation, stored as each completes.

:func:`run` opens the store (refusing a different spec), skips the realisations
already stored, submits the others to a Dask ``distributed`` cluster (a
``LocalCluster`` of worker processes by default, or any running scheduler) and
writes every result to the store the moment it arrives (``as_completed``), so a
killed run loses only what was in flight and the same command finishes the rest.
A progress bar (rich) goes to standard error.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from dataclasses import dataclass
from typing import Any

from granstress.core.errors import GranstressError, InputError
from granstress.ensembles.realisation import compute, realisations, tasks
from granstress.ensembles.spec import Spec
from granstress.ensembles.store import Store, _key


class EnsembleError(GranstressError):
    """The ensemble could not be run (no cluster, a lost connection)."""


@dataclass(frozen=True)
class RunResult:
    """What one run did.

    Attributes
    ----------
    total : int
        Realisations of the spec.
    skipped : int
        Already in the store when the run started.
    computed : int
        Stored by this run.
    failed : int
        Of those, realisations whose computation raised (stored with ``error``).
    lost : int
        Tasks whose worker died (not stored; a rerun retries them).
    workers : int
        Workers of the cluster.
    seconds : float
        Wall time.
    """

    total: int
    skipped: int
    computed: int
    failed: int
    lost: int
    workers: int
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "total": self.total,
            "skipped": self.skipped,
            "computed": self.computed,
            "failed": self.failed,
            "lost": self.lost,
            "workers": self.workers,
            "seconds": self.seconds,
        }


def default_workers() -> int:
    """Worker processes of the default local cluster: the CPU count."""
    return max(1, os.cpu_count() or 1)


class _Bar:
    """A rich progress bar on standard error (or nothing)."""

    def __init__(self, enabled: bool, total: int, done: int, label: str) -> None:
        self.bar = None
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.bar = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("failed {task.fields[failed]}"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=Console(file=sys.stderr),
            transient=False,
        )
        self.bar.start()
        self.task = self.bar.add_task(label, total=total, completed=done, failed=0)

    def advance(self, failed: int) -> None:
        if self.bar is not None:
            self.bar.update(self.task, advance=1, failed=failed)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def run(
    spec: Spec,
    store: str | os.PathLike[str] | Store,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    source: str | None = None,
) -> RunResult:
    """Compute every realisation of ``spec`` not yet in ``store``.

    Parameters
    ----------
    spec : Spec
        The validated spec.
    store : str, path or Store
        The store folder (created if needed).
    workers : int, optional
        Worker processes of the local cluster (default :func:`default_workers`);
        not allowed with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) to run on instead
        of a local cluster.
    progress : bool
        Show a progress bar on standard error.
    source : str, optional
        The spec's text, kept with a new store.

    Returns
    -------
    RunResult

    Raises
    ------
    InputError
        A bad worker count, or a store of a different spec.
    EnsembleError
        When the cluster cannot be reached.
    """
    t0 = time.perf_counter()
    if workers is not None and scheduler is not None:
        raise InputError("--workers", "not with --scheduler (the cluster has its workers)")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise InputError("--workers", f"must be a positive integer, got {workers!r}")
    st = store if isinstance(store, Store) else Store(store)
    everything = realisations(spec)
    st.open(spec, len(everything), source)
    st._clean()
    done = st.done_ids()
    todo = [r for r in everything if r.id not in done]
    skipped = len(everything) - len(todo)
    if not todo:
        return RunResult(len(everything), skipped, 0, 0, 0, 0, time.perf_counter() - t0)

    from distributed import Client, LocalCluster, as_completed

    cluster = None
    try:
        if scheduler is None:
            n = int(workers) if workers is not None else default_workers()
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                # no dashboard; the scheduler's small HTTP server on a free port
                scheduler_kwargs={"dashboard_address": ":0"},
                silence_logs=logging.CRITICAL,
            )
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise EnsembleError(
                    f"--scheduler: cannot reach a Dask scheduler at {scheduler!r} "
                    f"({' '.join(str(exc).split())[:200]})"
                ) from None
    except ValueError as exc:
        raise InputError("--scheduler", " ".join(str(exc).split())) from None
    computed = failed = lost = 0
    bar = _Bar(progress, len(everything), skipped, f"ensemble {st.path.name}")
    try:
        n_workers = len(client.scheduler_info().get("workers", {})) if scheduler else n
        digest = spec.digest()[:12]
        work = tasks(spec, todo)
        keys = [f"granstress-{digest}-{_key(t.realisation.id)}" for t in work]
        futures = client.map(compute, work, key=keys, pure=False)
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception:  # noqa: BLE001 - a dead worker: retried by a rerun
                lost += 1
                continue
            finally:
                fut.release()
            st.write(row)
            computed += 1
            failed += row.get("error") is not None
            bar.advance(failed)
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return RunResult(
        len(everything), skipped, computed, failed, lost, n_workers, time.perf_counter() - t0
    )
