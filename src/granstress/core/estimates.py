"""Memory and time of a computation, estimated before anything is allocated.

A command that can be asked for an arbitrarily large computation (``respond --width
1e12``, ``modes --samples 1e11``) builds an :class:`Estimate` from the sizes it was
given and calls :func:`check_fits` before allocating: a computation that needs more
memory than the machine has available, or longer than :data:`MAX_SECONDS`, is refused
with the estimate in the message (an :class:`~granstress.core.errors.InputError`,
exit code 2 on the command line), never with a ``MemoryError`` after minutes of work.

The available memory is read from ``/proc/meminfo`` (``MemAvailable``), else from
``os.sysconf`` (free physical pages), and can be lowered by the environment variable
``GRANSTRESS_MEMORY_LIMIT`` (bytes, or a number with a ``K``/``M``/``G``/``T`` suffix).

The temporary files and folders a command writes before moving them into place are
registered here (:func:`register_temporary`), so that a terminating signal can remove
them even while the interpreter is busy in a long numerical call.
"""

from __future__ import annotations

import math
import os
import threading
from dataclasses import dataclass

from granstress.core.errors import InputError

__all__ = [
    "MAX_SECONDS",
    "MEMORY_SHARE",
    "PROGRESS_AFTER",
    "Estimate",
    "available_memory",
    "check_fits",
    "format_bytes",
    "format_seconds",
    "register_temporary",
    "release_temporary",
    "remove_temporaries",
]

#: Longest computation accepted, in estimated seconds (one week).
MAX_SECONDS = 7 * 24 * 3600.0

#: Share of the available memory a computation may plan to use.
MEMORY_SHARE = 0.9

#: Estimated seconds above which a command reports progress on standard error.
PROGRESS_AFTER = 3.0

_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def _parse_size(text: str) -> int | None:
    t = text.strip().upper().removesuffix("B").removesuffix("I")
    unit = t[-1:] if t[-1:] in _UNITS and t[-1:] else ""
    try:
        value = float(t[: len(t) - len(unit)] if unit else t)
    except ValueError:
        return None
    if not math.isfinite(value) or value <= 0:
        return None
    return int(value * _UNITS[unit])


def available_memory() -> int | None:
    """Bytes of memory available to a new computation, or None when unknown.

    Returns
    -------
    int or None
        ``MemAvailable`` of ``/proc/meminfo`` (Linux), else free physical pages times
        the page size, capped by ``GRANSTRESS_MEMORY_LIMIT`` when it is set.
    """
    found: int | None = None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    found = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        found = None
    if found is None:
        try:
            found = int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
        except (AttributeError, OSError, ValueError):
            found = None
    limit = os.environ.get("GRANSTRESS_MEMORY_LIMIT")
    if limit:
        cap = _parse_size(limit)
        if cap is not None:
            found = cap if found is None else min(found, cap)
    return found


def format_bytes(n: float) -> str:
    """``1.5 GiB``-style size (``inf`` for a size too large to count)."""
    if not math.isfinite(n):
        return "an unbounded amount of memory"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if abs(n) < 1024 or unit == "EiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} EiB"  # pragma: no cover


def format_seconds(s: float) -> str:
    """``12 s``, ``3.5 min``, ``2.1 h``, ``4.2 days`` or ``6.3 years``."""
    if not math.isfinite(s):
        return "forever"
    if s < 90:
        return f"{s:.2g} s" if s < 10 else f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.2g} min"
    if s < 2 * 86400:
        return f"{s / 3600:.2g} h"
    if s < 2 * 365 * 86400:
        return f"{s / 86400:.3g} days"
    return f"{s / (365.25 * 86400):.3g} years"


@dataclass(frozen=True)
class Estimate:
    """What a computation needs, estimated from its sizes.

    Attributes
    ----------
    what : str
        The computation in words (``"a 1000 x 1000 slab (3e+06 unknowns)"``).
    bytes : float
        Peak memory beyond the interpreter's own (may be ``inf``).
    seconds : float
        Wall time on one core of a typical machine (a rough guide).
    """

    what: str
    bytes: float
    seconds: float

    @property
    def slow(self) -> bool:
        """Whether the computation is expected to take more than :data:`PROGRESS_AFTER`."""
        return self.seconds > PROGRESS_AFTER

    def describe(self) -> str:
        """``about 2.3 GiB and 40 s``."""
        return f"about {format_bytes(self.bytes)} and {format_seconds(self.seconds)}"


def check_fits(
    estimate: Estimate, field: str, hint: str = "", available: int | None = None
) -> None:
    """Refuse a computation that cannot fit in memory or would take too long.

    Parameters
    ----------
    estimate : Estimate
    field : str
        Option to blame (``"width"``).
    hint : str
        What to do instead (``"use a smaller --width or --depth"``).
    available : int, optional
        Bytes available (default :func:`available_memory`).

    Raises
    ------
    InputError
        The estimate exceeds :data:`MEMORY_SHARE` of the available memory, or
        :data:`MAX_SECONDS`.
    """
    avail = available_memory() if available is None else available
    tail = f"; {hint}" if hint else ""
    if not math.isfinite(estimate.bytes) or (
        avail is not None and estimate.bytes > MEMORY_SHARE * avail
    ):
        have = "unknown" if avail is None else format_bytes(avail)
        raise InputError(
            field,
            f"{estimate.what} needs {estimate.describe()}, but this machine has {have} of "
            f"memory available{tail}",
        )
    if not math.isfinite(estimate.seconds) or estimate.seconds > MAX_SECONDS:
        raise InputError(
            field,
            f"{estimate.what} would take {format_seconds(estimate.seconds)} "
            f"({format_bytes(estimate.bytes)} of memory){tail}",
        )


# ---------------------------------------------------------------------- temporaries
#: Temporary files and folders of the running command (path -> True for a folder),
#: removed by :func:`remove_temporaries` when a signal ends the command while the
#: interpreter is inside a long numerical call. Guarded by :data:`TEMPORARY_LOCK`,
#: which is also held while a temporary is moved into place.
_TEMPORARY: dict[str, bool] = {}

#: Held while a temporary is created, moved into place or removed.
TEMPORARY_LOCK = threading.RLock()


def register_temporary(path: str | os.PathLike[str], folder: bool = False) -> None:
    """Record a temporary file or folder that the command removes unless it keeps it."""
    with TEMPORARY_LOCK:
        _TEMPORARY[os.fspath(path)] = folder


def release_temporary(path: str | os.PathLike[str]) -> None:
    """Forget a temporary (it was moved into place or removed)."""
    with TEMPORARY_LOCK:
        _TEMPORARY.pop(os.fspath(path), None)


def remove_temporaries() -> None:
    """Remove every registered temporary (last resort of a terminating signal)."""
    import shutil

    with TEMPORARY_LOCK:
        for path, folder in list(_TEMPORARY.items()):
            try:
                if folder:
                    shutil.rmtree(path, ignore_errors=True)
                else:
                    os.unlink(path)
            except OSError:
                pass
            _TEMPORARY.pop(path, None)
