"""Building blocks of the reproduction report: checks, tables, figures, sections.

A :class:`Section` holds, for one claim of Ball & Grinev, what the paper states,
what granstress computed (paragraphs, tables, figures, a dict of numbers) and a
list of :class:`Check` objects. Every check compares a measured deviation with a
tolerance; a section passes when it is available, raised no error, has at least
one check and every check passes. Nothing here decides a verdict by itself: the
deviations come from the computations in :mod:`granstress.report.sections` and
:mod:`granstress.report.sections.transmission`. A :class:`SectionSpec` says how to compute
one section; the registry of them is :data:`granstress.report.sections.SECTIONS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import permutations
from typing import Any

import numpy as np

from granstress.core.linalg import span_distance
from granstress.core.serialize import to_jsonable

#: Report format version written into ``results.json``.
REPORT_FORMAT = 1

#: Marker written into ``results.json`` (used to recognise a previous report folder).
GENERATOR_TAG = "granstress reproduce"


@dataclass
class Check:
    """One pass/fail comparison: ``deviation <= tolerance``.

    Attributes
    ----------
    name : str
        What is compared (one line).
    deviation : float
        The measured deviation (non-negative; ``nan`` counts as a failure).
    tolerance : float
        The largest deviation accepted.
    detail : str
        How the deviation is measured.
    """

    name: str
    deviation: float
    tolerance: float
    detail: str = ""

    @property
    def passed(self) -> bool:
        """Whether the deviation is finite and within the tolerance."""
        d = float(self.deviation)
        return math.isfinite(d) and d <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "name": self.name,
            "deviation": float(self.deviation),
            "tolerance": float(self.tolerance),
            "passed": self.passed,
            "detail": self.detail,
        }


def count_check(name: str, measured: float, expected: float, detail: str = "") -> Check:
    """An exact comparison of two counts (deviation ``|measured - expected|``, tolerance 0)."""
    return Check(name, abs(float(measured) - float(expected)), 0.0, detail)


def flag_check(name: str, ok: bool, detail: str = "") -> Check:
    """A yes/no outcome as a check (deviation 0 when ``ok``, 1 otherwise, tolerance 0)."""
    return Check(name, 0.0 if ok else 1.0, 0.0, detail)


@dataclass
class Table:
    """A table of the report.

    Attributes
    ----------
    caption : str
        One-line caption.
    columns : list of str
        Column headers.
    rows : list of list
        Cells: str, int, float, bool or None.
    key : str
        Identifier used in ``results.json``.
    shown : int or None
        Render only the first ``shown`` rows (results.json keeps every row).
    """

    caption: str
    columns: list[str]
    rows: list[list[Any]]
    key: str = ""
    shown: int | None = None

    @property
    def display_rows(self) -> list[list[Any]]:
        """The rows shown in the HTML and Markdown reports (all of them in results.json)."""
        return self.rows if self.shown is None else self.rows[: self.shown]

    @property
    def display_caption(self) -> str:
        """Caption, saying how many rows are left out of the rendered table."""
        hidden = len(self.rows) - len(self.display_rows)
        if hidden <= 0:
            return self.caption
        shown = len(self.display_rows)
        return f"{self.caption} (first {shown} of {len(self.rows)} rows; all in results.json)"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (cells as numbers where they are numbers)."""
        return {
            "key": self.key,
            "caption": self.caption,
            "columns": list(self.columns),
            "rows": [[to_jsonable(c) for c in r] for r in self.rows],
        }


@dataclass
class Figure:
    """A figure rendered to PNG.

    Attributes
    ----------
    name : str
        File stem (``figures/<name>.png``); letters, digits, ``-`` and ``_``.
    caption : str
        Caption shown under the figure.
    png : bytes
        The image.
    """

    name: str
    caption: str
    png: bytes

    @property
    def filename(self) -> str:
        """Path of the PNG relative to the report folder."""
        return f"figures/{self.name}.png"


@dataclass
class Section:
    """One claim of the paper and its reproduction.

    Attributes
    ----------
    key : str
        Identifier (``"counting"``).
    title : str
        Heading.
    paper : str
        What the paper states (quotation or paraphrase with equation numbers).
    text : list of str
        Paragraphs describing what was computed.
    notes : list of str
        Plain statements where the computation differs from the paper's wording.
    tables, figures, checks : lists
        Computed content.
    results : dict
        Every number of the section (strict JSON after
        :func:`granstress.core.serialize.to_jsonable`).
    available : bool
        False when a package the computation imports is not installed (the runner
        catches the ``ModuleNotFoundError``).
    missing : str
        What is missing (when not available).
    error : str
        Error raised by the computation, if any.
    seconds : float
        Wall time of the computation.
    """

    key: str
    title: str
    paper: str
    text: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    findings: list[str] = field(default_factory=list)  # shown under their own heading
    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    results: dict[str, Any] = field(default_factory=dict)
    available: bool = True
    missing: str = ""
    error: str = ""
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        """Available, no error, at least one check, every check passed."""
        return (
            self.available
            and not self.error
            and len(self.checks) > 0
            and all(c.passed for c in self.checks)
        )

    @property
    def status(self) -> str:
        """``PASS``, ``FAIL`` or ``FAIL (not available)``."""
        if not self.available:
            return "FAIL (not available)"
        return "PASS" if self.passed else "FAIL"

    def add(self, check: Check) -> Check:
        """Append a check and return it."""
        self.checks.append(check)
        return check

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (figures by file name)."""
        return {
            "key": self.key,
            "title": self.title,
            "status": self.status,
            "passed": self.passed,
            "available": self.available,
            "missing": self.missing,
            "error": self.error,
            "paper": self.paper,
            "text": list(self.text),
            "notes": list(self.notes),
            "checks": [c.to_dict() for c in self.checks],
            "tables": [t.to_dict() for t in self.tables],
            "figures": [{"file": f.filename, "caption": f.caption} for f in self.figures],
            "results": to_jsonable(self.results),
            "seconds": self.seconds,
        }


@dataclass(frozen=True)
class Settings:
    """Sizes of the computations of one report run.

    Attributes
    ----------
    quick : bool
        Smaller ensembles and slabs.
    seed : int
        Base seed of every random ensemble.
    full : bool
        The full size of the studies that have one (the disorder study: cells to about
        10^4 grains, an hour or more on two cores); the other sections run their default.
    """

    quick: bool = False
    seed: int = 2024
    full: bool = False

    def n(self, quick: int, full: int) -> int:
        """``quick`` or ``full`` depending on the run."""
        return quick if self.quick else full

    def rng(self, stream: int) -> np.random.Generator:
        """A generator for one independent random stream of the run."""
        return np.random.default_rng([self.seed, stream])

    def seeds(self, stream: int, n: int) -> list[int]:
        """``n`` generator seeds for one ensemble (non-negative integers)."""
        return [int(s) for s in self.rng(stream).integers(0, 2**31 - 1, size=n)]


@dataclass(frozen=True)
class SectionSpec:
    """A section of the report: its heading, the paper's claim and how to compute it.

    Attributes
    ----------
    key : str
        Identifier.
    title : str
        Heading.
    paper : str
        What the paper states.
    compute : callable
        ``compute(section, settings)`` fills the section.
    """

    key: str
    title: str
    paper: str
    compute: Callable[[Section, Settings], None]


# ------------------------------------------------------------------ numerics
def subspace_distance(A: np.ndarray, B: np.ndarray) -> float:
    """Distance between the spans of the rows of A and of B (sine of the largest principal
    angle; 1 when the dimensions differ): :func:`granstress.core.linalg.span_distance` with
    its rank tolerance.

    Parameters
    ----------
    A, B : ndarray, shape (m, n) and (p, n)
        Spanning vectors, one per row.

    Returns
    -------
    float
    """
    return span_distance(A, B)[0]


def angle_between_lines_deg(u: np.ndarray, v: np.ndarray) -> float:
    """Angle in degrees, in [0, 90], between the lines spanned by two 2D vectors."""
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    c = abs(float(u @ v)) / max(float(np.linalg.norm(u) * np.linalg.norm(v)), 1e-300)
    s = abs(float(u[0] * v[1] - u[1] * v[0])) / max(
        float(np.linalg.norm(u) * np.linalg.norm(v)), 1e-300
    )
    return float(np.degrees(np.arctan2(s, c)))


def match_lines(measured: np.ndarray, predicted: np.ndarray) -> tuple[list[int], float]:
    """Pair measured with predicted 2D directions (lines) minimising the worst angle.

    Parameters
    ----------
    measured, predicted : ndarray, shape (m, 2) and (p, 2)

    Returns
    -------
    pairing : list of int
        ``pairing[i]`` is the index of the predicted line matched to measured line i
        (-1 when there are more measured than predicted lines).
    worst : float
        Largest angle (degrees) over the matched pairs; ``inf`` when the counts
        differ or either list is empty.
    """
    m, p = len(measured), len(predicted)
    if m == 0 or p == 0 or m != p:
        return [-1] * m, float("inf")
    best: tuple[float, tuple[int, ...]] = (float("inf"), tuple(range(p)))
    for perm in permutations(range(p)):
        w = max(angle_between_lines_deg(measured[i], predicted[j]) for i, j in enumerate(perm))
        if w < best[0]:
            best = (w, perm)
    return list(best[1]), best[0]


def fmt(x: Any, digits: int = 3) -> str:
    """Human-readable form of a table cell or number."""
    if x is None:
        return "-"
    if isinstance(x, bool | np.bool_):
        return "yes" if x else "no"
    if isinstance(x, int | np.integer):
        return str(int(x))
    if isinstance(x, float | np.floating):
        v = float(x)
        if not math.isfinite(v):
            return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
        if v == 0.0:
            return "0"
        if abs(v) >= 1e4 or abs(v) < 1e-3:
            return f"{v:.{max(digits - 1, 1)}e}"
        return f"{v:.{digits}g}" if abs(v) >= 1 else f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return str(x)
