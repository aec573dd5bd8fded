"""Universality classes: every built-in array, N:sigma + div T:sigma = 0 (eq. 15).

The science is :func:`paper_class` (the class from the paper's counting and
closed forms, independent of the engine) and :func:`classify` (the engine's
counts and class of one array); :func:`checks` makes the checks, :func:`table`
and :func:`rays_figure` the formatting, and :func:`compute` fills the section.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.model import generators
from granstress.model.array import PeriodicArray
from granstress.periodic import closedforms
from granstress.periodic.analysis import analyze
from granstress.plot import figures as plots
from granstress.report import figures as F
from granstress.report.core import Check, Figure, Section, Settings, Table
from granstress.report.sections.common import mandel, n_T, rank

PAPER = (
    "Discussion: 'we find a general universality class GL of mechanical constitutive "
    "equation which is simple linear in the stress components ... Two further "
    "universality classes have been found. The first is where by symmetry of the "
    "granular array there is no coupling ... to Trace sigma, equivalent to FPA ... The "
    "second class, DL, is where by internal symmetry of the granular array some of the "
    "constitutive equations become differential. All of the above behaviour is summed "
    "up by the general form N:sigma + div T:sigma + ... = 0 (eq. 15). The nul space of "
    "N acting on sigma corresponds to allowed macroscopic stress fields; when this "
    "includes pure isotropic stress we have the special class FPA. When the nul space "
    "is degenerately large, T becomes crucial and we have DL behaviour ... the "
    "existence of mixed cases in three dimensions (and higher) is conjectured.'"
)


def class_cases(st: Settings) -> list[tuple[str, str, dict[str, Any]]]:
    """(label, generator, parameters) of the universality-class table.

    Parameters
    ----------
    st : Settings
        Its seed draws the random arrays.

    Returns
    -------
    list of (str, str, dict)
    """
    s = st.seed
    return [
        ("triangular (regular, tilted normals)", "triangular", {}),
        ("triangular (random)", "triangular", {"seed": s}),
        ("fcc (regular, tilted normals)", "fcc", {}),
        ("fcc (random)", "fcc", {"seed": s}),
        ("cubic spheres", "cubic", {}),
        ("cubic spheres, sheared 0.4", "cubic", {"shear": 0.4}),
        ("honeycomb, c = 0", "honeycomb", {}),
        ("honeycomb, c = 0 (random)", "honeycomb", {"seed": s}),
        ("honeycomb, c = (0.08, 0.03)", "honeycomb", {"c": (0.08, 0.03)}),
        ("diamond, c = 0", "diamond", {}),
        ("diamond, c = (0.05, -0.03, 0.02)", "diamond", {"c": (0.05, -0.03, 0.02)}),
        ("disks on a triangular lattice", "disks_triangular", {}),
        ("square aspherical", "square_aspherical", {}),
        ("square disks", "square_disks", {}),
        ("square disks, sheared 0.4", "square_disks", {"shear": 0.4}),
    ]


# ------------------------------------------------------------------ science
def _closed_form_equations(arr: PeriodicArray, kind: str) -> np.ndarray:
    """The linear equations of the closed form of ``kind``, shape (m, d, d)."""
    if kind == "triangular":
        return closedforms.triangular_law(arr)
    if kind == "fcc":
        return closedforms.fcc_circuit_equations(arr)
    if kind == "cubic":
        return closedforms.cubic_law(arr)
    if kind == "honeycomb":
        return closedforms.honeycomb_law(arr)
    return closedforms.diamond_law(arr)


def paper_class(arr: PeriodicArray, kind: str | None) -> str:
    """The class the paper's counting and closed forms give for an array.

    From the coordination against z_m (hyper/hypostatic), then the closed form:
    no linear equation -> DL; as many independent linear equations as (d^2-d)/2 ->
    GL, or FPA when they all vanish on the isotropic stress; fewer -> mixed.

    Parameters
    ----------
    arr : PeriodicArray
    kind : str or None
        ``closedforms.detect_kind`` of the array (None: no closed form).

    Returns
    -------
    str
        A class name, or ``"?"`` when no closed form applies.
    """
    d = arr.dimension
    sph = bool(np.all(arr.is_sphere))
    zm = 2.0 * d if sph else (d * d + d) / (d if np.all(arr.friction) else 1)
    if arr.coordination > zm + 1e-12:
        return "hyperstatic"
    if arr.coordination < zm - 1e-12:
        return "hypostatic"
    if kind is None:
        return "?"
    M = mandel(_closed_form_equations(arr, kind))
    scale = float(np.max(np.abs(M))) if M.size else 0.0
    if scale < 1e-12:
        return "DL"
    if rank(M / scale) < (d * d - d) // 2:
        return "mixed"
    iso = mandel(np.eye(d)[None])[0]
    on_iso = float(np.max(np.abs(M @ iso))) / (scale * np.sqrt(d))
    return "FPA" if on_iso < 1e-9 else "GL"


@dataclass(frozen=True)
class ClassRow:
    """The engine's counts and class of one array, and the paper's class.

    Attributes
    ----------
    label : str
    d, M, unknowns, equations : int
    z : float
    self_stresses, local_self_stresses, stress_dimension, n_N, n_T : int
    isotropic_residual : float
    rays : ndarray of shape (n_rays,) or None
        Ray angles (degrees) of 2D arrays with a law; None otherwise.
    class_ : str
        Engine's class.
    paper : str
        :func:`paper_class`, or ``"?"``.
    listed : bool
        Whether the array is one of :func:`class_cases` (the checks of the laws
        look at those only; any other generator counts as a disagreement).
    """

    label: str
    d: int
    M: int
    unknowns: int
    equations: int
    z: float
    self_stresses: int
    local_self_stresses: int
    stress_dimension: int
    n_N: int
    n_T: int
    isotropic_residual: float
    rays: np.ndarray | None
    class_: str
    paper: str
    listed: bool

    @property
    def rays_text(self) -> str:
        """Ray angles as text (``-`` when not computed, ``none`` when there are none)."""
        if self.rays is None:
            return "-"
        return ", ".join(f"{x:.1f}" for x in self.rays) or "none"


def classify(label: str, arr: PeriodicArray, with_paper: bool = True) -> ClassRow:
    """The engine's class of ``arr`` and, when ``with_paper``, the paper's.

    Parameters
    ----------
    label : str
    arr : PeriodicArray
    with_paper : bool
        Derive the paper's class and the rays (otherwise ``"?"`` and None); the
        array is then one of :func:`class_cases`.

    Returns
    -------
    ClassRow
    """
    an = analyze(arr)
    d = arr.dimension
    paper = paper_class(arr, closedforms.detect_kind(arr)) if with_paper else "?"
    rays = None
    if with_paper and d == 2 and an.class_ not in ("hyperstatic", "hypostatic"):
        ch = an.characteristics
        rays = ch.angles_deg if ch is not None else np.zeros(0)
    return ClassRow(
        label=label,
        d=d,
        M=arr.n_grains,
        unknowns=an.unknowns,
        equations=an.equations,
        z=arr.coordination,
        self_stresses=an.self_stresses,
        local_self_stresses=an.local_self_stresses,
        stress_dimension=an.stress_dimension,
        n_N=len(an.constitutive_equations),
        n_T=n_T(an),
        isotropic_residual=an.isotropic_residual,
        rays=rays,
        class_=an.class_,
        paper=paper,
        listed=with_paper,
    )


def classify_all(st: Settings) -> list[ClassRow]:
    """:func:`class_cases`, then every generator they leave out (with paper class ``"?"``).

    Parameters
    ----------
    st : Settings

    Returns
    -------
    list of ClassRow
    """
    rows = []
    seen = set()
    for label, name, params in class_cases(st):
        seen.add(name)
        rows.append(classify(label, generators.GENERATORS[name](**params)))
    for name in sorted(set(generators.GENERATORS) - seen):
        # any generator added later still appears in the table (and fails the check)
        rows.append(classify(name, generators.GENERATORS[name](), with_paper=False))
    return rows


# ------------------------------------------------------------------- checks
def checks(rows: list[ClassRow]) -> list[Check]:
    """Engine = paper; the general form; GL/FPA linear, DL differential, mixed both."""
    mismatches = sum(r.paper != r.class_ for r in rows)
    rows = [r for r in rows if r.listed]
    form_dev = 0
    for r in rows:
        if r.unknowns == r.equations and r.local_self_stresses == 0:
            form_dev = max(form_dev, abs(r.n_N + r.n_T - (r.d * r.d - r.d) // 2))
    gl_T = max((r.n_T for r in rows if r.class_ in ("GL", "FPA")), default=0)
    dl_N = max((r.n_N for r in rows if r.class_ == "DL"), default=0)
    mixed_bad = sum(int(r.n_N == 0 or r.n_T == 0) for r in rows if r.class_ == "mixed")
    fpa_bad = max((r.isotropic_residual for r in rows if r.class_ == "FPA"), default=0.0)
    return [
        Check(
            "engine class = class from the paper's counting and closed forms",
            float(mismatches),
            0.0,
            "number of arrays that disagree",
        ),
        Check(
            "general form: #N + #T = (d^2-d)/2 at minimal coordination",
            float(form_dev),
            0.0,
            "max |#N + #T - (d^2-d)/2|",
        ),
        Check("GL and FPA laws are purely linear (T = 0)", float(gl_T), 0.0, "max #T"),
        Check("DL laws are purely differential (N = 0)", float(dl_N), 0.0, "max #N"),
        Check(
            "mixed laws have both linear and differential equations",
            float(mixed_bad),
            0.0,
            "number of mixed arrays lacking one kind",
        ),
        Check(
            "FPA: the isotropic stress lies in the null space of N",
            fpa_bad,
            1e-9,
            "max isotropic residual over FPA arrays",
        ),
    ]


# --------------------------------------------------------------- formatting
TEXT = (
    "The engine computes N as the complement of the supported stresses at k = 0 and "
    "T from the first order in k of the Bloch equilibrium equations restricted to "
    "the extra zero modes (zero modes beyond rigid translations). The 'paper' column "
    "is derived independently: coordination against z_m gives hyper/hypostatic; "
    "otherwise the closed form of `granstress.periodic.closedforms` for that kind of array "
    "gives the number of independent linear equations (none: DL; fewer than "
    "(d^2-d)/2: mixed) and whether they vanish on the isotropic stress (FPA)."
)

#: (column of the table, key of results.json) of the classes table.
COLUMNS: tuple[tuple[str, str], ...] = (
    ("array", "array"),
    ("d", "d"),
    ("M", "M"),
    ("unknowns", "unknowns"),
    ("equations", "equations"),
    ("z", "z"),
    ("self-stresses", "self_stresses"),
    ("stress dim.", "stress_dimension"),
    ("#N", "n_N"),
    ("#T", "n_T"),
    ("isotropic residual", "isotropic_residual"),
    ("rays (deg)", "rays_deg"),
    ("class (engine)", "class"),
    ("class (paper)", "paper_class"),
)


def _cells(r: ClassRow) -> list[Any]:
    return [
        r.label,
        r.d,
        r.M,
        r.unknowns,
        r.equations,
        r.z,
        r.self_stresses,
        r.stress_dimension,
        r.n_N,
        r.n_T,
        r.isotropic_residual,
        r.rays_text,
        r.class_,
        r.paper,
    ]


def table(rows: list[ClassRow]) -> Table:
    """One row per built-in array."""
    return Table(
        "Every built-in array (`generators.GENERATORS`, default or stated parameters): "
        "the engine's counts and class, against the class the paper's counting and "
        "closed forms give",
        [c for c, _ in COLUMNS],
        [_cells(r) for r in rows],
        key="classes",
    )


def results(rows: list[ClassRow]) -> list[dict[str, Any]]:
    """The classes table as records of ``results.json``."""
    keys = [k for _, k in COLUMNS]
    return [dict(zip(keys, _cells(r), strict=True)) for r in rows]


def rays_figure(rows: list[ClassRow]) -> Figure | None:
    """Polar plot of the ray directions of the 2D arrays with a law (None if there are none)."""
    polar = [(r.label, r.rays) for r in rows if r.rays is not None]
    if not polar:
        return None
    ax = plots.polar_rays(polar, "Characteristic (ray) directions of the 2D arrays")
    return F.make(
        "ray-directions",
        "Ray directions of the 2D built-in arrays (characteristics of force balance "
        "plus the engine's law, leading order in k; lines through the origin, "
        "angles from the x axis). Elliptic arrays have none.",
        ax.figure,
    )


def compute(sec: Section, st: Settings) -> None:
    """Every built-in array: class, counts, #N, #T, rays; the general form eq. 15."""
    rows = classify_all(st)
    sec.tables.append(table(rows))
    sec.results["classes"] = results(rows)
    sec.text.append(TEXT)
    sec.checks += checks(rows)
    fig = rays_figure(rows)
    if fig is not None:
        sec.figures.append(fig)
