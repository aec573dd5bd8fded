"""Run an ensemble on Dask: one task per realisation, stored as each completes.

:func:`run` opens the store (refusing a different spec), skips the realisations
already stored, submits the others to a Dask ``distributed`` cluster (a
``LocalCluster`` of worker processes by default, or any running scheduler) and
writes every result to the store the moment it arrives (``as_completed``), so a
killed run loses only what was in flight and the same command finishes the rest.
A progress bar (rich) goes to standard error.

Before anything starts, every family's largest realisation is estimated
(:func:`realisation_estimate`) and refused when it cannot fit in memory
(:func:`granstress.core.estimates.check_fits`); the local cluster gets at most one
worker per core and per share of the available memory (:func:`cap_workers`). A
running scheduler is reached within :data:`CONNECT_TIMEOUT` seconds and must have
a worker within :data:`WORKER_WAIT` seconds; when every worker is gone for that
long in the middle of a run (killed), the run ends and reports the realisations it
did not store as lost (the same command computes them).
"""

from __future__ import annotations

import logging
import math
import os
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from granstress.core.errors import GranstressError, InputError
from granstress.core.estimates import Estimate, available_memory, check_fits, format_bytes
from granstress.ensembles.realisation import compute, realisations, tasks
from granstress.ensembles.spec import Jammed, Spec
from granstress.ensembles.store import Store, _key

#: Seconds to reach a running scheduler.
CONNECT_TIMEOUT = 10.0

#: Seconds to wait for a first worker, or without any worker in the middle of a run.
WORKER_WAIT = 30.0

#: Memory of a worker process before it computes anything (the interpreter, numpy,
#: scipy, granstress), bytes.
WORKER_BASE_BYTES = 250e6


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


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return default_workers()


def realisation_estimate(spec: Spec) -> list[tuple[str, Estimate]]:
    """Memory and time of every family's largest realisation (a rough guide).

    The analysis of n unknowns is dense below a few thousand (8 n^2 bytes a few
    times over), and one sparse LU beyond, whose fill grows like log n in 2D and
    n^(1/3) in 3D (about 2 kB per unknown and per unit of that growth).

    Returns
    -------
    list of (field, Estimate)
        The spec field to blame (``family[i].supercells``) and the estimate.
    """
    from granstress.model import generators
    from granstress.model.io import array_from_dict

    out = []
    for i, f in enumerate(spec.families):
        if isinstance(f, Jammed):
            d = f.dimension
            n_grains = float(max(f.grains))
            n = n_grains * d
            field = f"family[{i}].grains"
            what = f"a jammed packing of {max(f.grains):g} grains"
        else:
            base = (
                array_from_dict(spec.arrays[f.name])
                if f.name in spec.arrays
                else generators.generate(f.array, **dict(f.array_params))
            )
            d = base.dimension
            cells = max(math.prod(c) for c in f.supercells)
            n = float(base.n_unknowns) * cells
            n_grains = float(base.n_grains) * cells
            field = f"family[{i}].supercells"
            what = f"a supercell of {n_grains:.3g} grains ({n:.3g} unknowns)"
        if n <= 2000:
            nbytes = 6 * 8.0 * n * n
            seconds = 1e-9 * n**3
        else:
            growth = math.log2(n) if d == 2 else n ** (1.0 / 3.0)
            nbytes = 2000.0 * n * growth + 200.0 * n_grains
            seconds = 2e-6 * n * growth**2
        out.append((field, Estimate(what, nbytes, seconds)))
    return out


def check_resources(spec: Spec, workers: int = 1, available: int | None = None) -> float:
    """Refuse a spec whose largest realisation cannot fit; the largest estimate (bytes).

    Raises
    ------
    InputError
        Naming the family's field, with the estimate and the available memory.
    """
    avail = available_memory() if available is None else available
    largest = 0.0
    for field, est in realisation_estimate(spec):
        check_fits(
            Estimate(est.what, est.bytes + WORKER_BASE_BYTES, est.seconds),
            field,
            hint="use smaller cells or fewer grains",
            available=avail,
        )
        largest = max(largest, est.bytes)
    return largest


def cap_workers(requested: int, per_worker: float, available: int | None = None) -> tuple[int, str]:
    """The workers a local cluster can have: at most one per core and per share of
    the available memory.

    Returns
    -------
    int
        The count.
    str
        Why it is smaller than ``requested`` (empty when it is not).
    """
    avail = available_memory() if available is None else available
    cores = _cores()
    by_memory = max(1, int(avail // (per_worker + WORKER_BASE_BYTES))) if avail else requested
    n = max(1, min(requested, cores, by_memory))
    if n >= requested:
        return requested, ""
    why = (
        f"--workers {requested} capped to {n}: this machine has {cores} core(s) and "
        f"{format_bytes(avail) if avail else 'unknown'} of memory available "
        f"(about {format_bytes(per_worker + WORKER_BASE_BYTES)} per worker)"
    )
    return n, why


def _connect(scheduler: str):
    """A client of the running scheduler at ``scheduler`` with at least one worker."""
    import threading

    import dask
    from distributed import Client

    timeout = f"{CONNECT_TIMEOUT:g}s"
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            with dask.config.set({"distributed.comm.timeouts.connect": timeout}):
                box["client"] = Client(scheduler, timeout=timeout)
        except BaseException as exc:  # noqa: BLE001 - reported below
            box["error"] = exc

    # a peer that accepts and stays silent can stall the handshake past Client's own
    # timeout: the connection gets a hard deadline in a thread of its own
    th = threading.Thread(target=connect, daemon=True)
    th.start()
    th.join(CONNECT_TIMEOUT + 5.0)
    client = box.get("client")
    if client is None:
        exc = box.get("error") or TimeoutError("no answer")
        why = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise EnsembleError(
            f"--scheduler: cannot reach a Dask scheduler at {scheduler!r} within "
            f"{CONNECT_TIMEOUT:g} s ({why})"
        ) from None
    try:
        client.wait_for_workers(1, timeout=WORKER_WAIT)
    except Exception:  # noqa: BLE001 - TimeoutError, or the scheduler went away
        _quiet_close(client)
        raise EnsembleError(
            f"--scheduler: the scheduler at {scheduler!r} has no worker after "
            f"{WORKER_WAIT:g} s (start some with: dask worker {scheduler})"
        ) from None
    return client


def _quiet_close(*things) -> None:
    """Close clients and clusters with SIGINT held back, without tracebacks."""
    blocked = hasattr(signal, "pthread_sigmask")
    if blocked:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        for t in things:
            if t is None:
                continue
            try:
                t.close()
            except BaseException:  # noqa: BLE001 - closing after an interrupt
                pass
    finally:
        if blocked:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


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
    notice: Callable[[str], None] | None = None,
) -> RunResult:
    """Compute every realisation of ``spec`` not yet in ``store``.

    Parameters
    ----------
    spec : Spec
        The validated spec.
    store : str, path or Store
        The store folder (created if needed).
    workers : int, optional
        Worker processes of the local cluster (default :func:`default_workers`;
        capped by :func:`cap_workers`); not allowed with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) to run on instead
        of a local cluster.
    progress : bool
        Show a progress bar on standard error.
    source : str, optional
        The spec's text, kept with a new store.
    notice : callable, optional
        Called with a sentence when the run changes what was asked (workers capped).

    Returns
    -------
    RunResult

    Raises
    ------
    InputError
        A bad worker count, a store of a different spec, or a realisation that cannot
        fit in memory.
    EnsembleError
        When the cluster cannot be reached or has no worker.
    """
    t0 = time.perf_counter()
    if workers is not None and scheduler is not None:
        raise InputError("--workers", "not with --scheduler (the cluster has its workers)")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise InputError("--workers", f"must be a positive integer, got {workers!r}")
    if scheduler is not None and not str(scheduler).strip():
        raise InputError("--scheduler", "the address must not be empty")
    st = store if isinstance(store, Store) else Store(store)
    everything = realisations(spec)
    largest = check_resources(spec)
    st.open(spec, len(everything), source)
    st._clean()
    done = st.done_ids()
    todo = [r for r in everything if r.id not in done]
    skipped = len(everything) - len(todo)
    if not todo:
        return RunResult(len(everything), skipped, 0, 0, 0, 0, time.perf_counter() - t0)

    from distributed import LocalCluster, wait

    cluster = client = None
    n = 0
    if scheduler is None:
        n = int(workers) if workers is not None else default_workers()
        n, why = cap_workers(n, largest)
        if why and notice is not None:
            notice(why)
        from distributed import Client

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
        client = _connect(scheduler)
    computed = failed = lost = 0
    bar = _Bar(progress, len(everything), skipped, f"ensemble {st.path.name}")
    try:
        n_workers = len(client.scheduler_info().get("workers", {})) if scheduler else n
        digest = spec.digest()[:12]
        work = tasks(spec, todo)
        keys = [f"granstress-{digest}-{_key(t.realisation.id)}" for t in work]
        pending = set(client.map(compute, work, key=keys, pure=False))
        alone_since: float | None = None
        while pending:
            try:
                finished, pending = wait(pending, timeout=2.0, return_when="FIRST_COMPLETED")
            except TimeoutError:
                finished = set()
            for fut in finished:
                try:
                    # bounded: a result held by a worker that died is rescheduled by the
                    # client and would be waited for forever when no worker is left
                    row = fut.result(timeout=WORKER_WAIT)
                except Exception:  # noqa: BLE001 - a dead worker: retried by a rerun
                    lost += 1
                    continue
                finally:
                    fut.release()
                st.write(row)
                computed += 1
                failed += row.get("error") is not None
                bar.advance(failed)
            if not pending or finished:
                alone_since = None
                continue
            if client.scheduler_info().get("workers"):
                alone_since = None
            elif alone_since is None:
                alone_since = time.monotonic()
            elif time.monotonic() - alone_since > WORKER_WAIT:
                lost += len(pending)  # every worker gone: what is left is reported lost
                for fut in pending:
                    fut.release()
                pending = set()
    finally:
        bar.close()
        _quiet_close(client, cluster)
    return RunResult(
        len(everything), skipped, computed, failed, lost, n_workers, time.perf_counter() - t0
    )
