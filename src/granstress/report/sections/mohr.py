"""Discussion: mu of eq. 16 and the Mohr-Coulomb angle.

The science is :func:`ratio_rows` (eq. 16 against ``periodic.mohr`` and a direct
search over planes) and :func:`law_rows` (the friction the 2D linear laws of the
built-in arrays mobilise, and their rays against the slip lines); the ``*_checks``
functions make the checks, the formatting functions the tables and
:func:`mohr_figure`, and :func:`compute` fills the section.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from granstress.model import generators
from granstress.periodic import mohr
from granstress.periodic.analysis import analyze
from granstress.plot import figures as plots
from granstress.report import figures as F
from granstress.report.core import Check, Figure, Section, Settings, Table, match_lines

PAPER = (
    "Discussion: if the current stress itself sets the contact geometry, 'in two "
    "dimensions we then require to make one scalar equation out of the stress tensor "
    "alone, and assuming it to be independent of the magnitude of the stress this must "
    "reduce to a condition on the ratio of the principal stress components, "
    "sigma1/sigma2 = constant. This is of precisely the same form as classical "
    "considerations of limiting internal friction: mu = sigma_shear/sigma_normal = "
    "(sigma1 - sigma2)/(2 sqrt(sigma1 sigma2))' (eq. 16). 'In three dimensions we "
    "require three equations, which cannot be imposed on the only two principle stress "
    "ratios available.'"
)

#: Principal stress ratios s1/s2 of the first table.
RATIOS: tuple[float, ...] = (1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0, 20.0)
#: Ratio of the Mohr circle drawn.
CIRCLE_RATIO = 3.0


# ------------------------------------------------------------------ science
def eq16(s1: float | np.ndarray, s2: float | np.ndarray = 1.0) -> float | np.ndarray:
    """The paper's mu = (s1 - s2) / (2 sqrt(s1 s2)) (eq. 16), as printed.

    Parameters
    ----------
    s1, s2 : float or ndarray, shape (n,)
        Principal stresses (positive).

    Returns
    -------
    float or ndarray, shape (n,)
    """
    return (s1 - s2) / (2.0 * np.sqrt(s1 * s2))


def max_obliquity(sigma: np.ndarray) -> tuple[float, float]:
    """Largest |tau|/|sigma_n| over the planes of a 2D compressive stress, by search.

    Parameters
    ----------
    sigma : ndarray, shape (2, 2)

    Returns
    -------
    ratio : float
    theta : float
        Plane-normal angle (radians) where it is reached.
    """

    def neg(theta: float) -> float:
        n = np.array([np.cos(theta), np.sin(theta)])
        t = sigma @ n
        sn = float(n @ t)
        tau = float(np.array([-n[1], n[0]]) @ t)
        return -abs(tau) / abs(sn)

    grid = np.linspace(0, np.pi, 721)
    vals = np.array([neg(t) for t in grid])
    k = int(np.argmin(vals))
    res = minimize_scalar(
        neg,
        bounds=(grid[max(k - 1, 0)], grid[min(k + 1, 720)]),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return -float(res.fun), float(res.x)


@dataclass(frozen=True)
class RatioRow:
    """eq. 16 at one principal ratio, four ways.

    Attributes
    ----------
    ratio : float
        s1/s2.
    mu16 : float
        eq. 16 as printed.
    mu_module : float
        ``mohr.mu_from_ratio``.
    phi : float
        Mohr-Coulomb angle (rad), ``mohr.angle_from_ratio``.
    search : float
        Largest |tau|/|sigma_n| over the planes of a randomly rotated stress.
    mu_tensor : float
        ``mohr.mu_from_stress`` of that rotated stress.
    """

    ratio: float
    mu16: float
    mu_module: float
    phi: float
    search: float
    mu_tensor: float

    @property
    def tan_phi(self) -> float:
        """tan of the Mohr-Coulomb angle."""
        return float(np.tan(self.phi))


def ratio_rows(st: Settings) -> list[RatioRow]:
    """eq. 16 against ``periodic.mohr`` and a search over planes, for :data:`RATIOS`.

    Parameters
    ----------
    st : Settings
        Its random stream 70 rotates the stresses.

    Returns
    -------
    list of RatioRow
    """
    rng = st.rng(70)
    rows = []
    for r in RATIOS:
        s1, s2 = r, 1.0
        th = rng.uniform(0, np.pi)
        Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        sigma = -Q @ np.diag([s1, s2]) @ Q.T  # compressive, tensile-positive convention
        rows.append(
            RatioRow(
                ratio=r,
                mu16=float(eq16(s1, s2)),
                mu_module=float(mohr.mu_from_ratio(r)),
                phi=float(mohr.angle_from_ratio(r)),
                search=max_obliquity(sigma)[0],
                mu_tensor=float(mohr.mu_from_stress(sigma)),
            )
        )
    return rows


def law_cases(st: Settings) -> list[tuple[str, str, dict[str, Any]]]:
    """(label, generator, parameters) of the 2D arrays whose linear laws are examined.

    Parameters
    ----------
    st : Settings
        Its seed draws the random triangular array.

    Returns
    -------
    list of (str, str, dict)
    """
    return [
        ("triangular (regular)", "triangular", {}),
        ("triangular (random)", "triangular", {"seed": st.seed}),
        ("honeycomb, c = (0.08, 0.03)", "honeycomb", {"c": (0.08, 0.03)}),
        ("square disks, sheared 0.4", "square_disks", {"shear": 0.4}),
        ("square disks", "square_disks", {}),
    ]


@dataclass(frozen=True)
class LawRow:
    """The friction a 2D linear law mobilises at its minimal state.

    Attributes
    ----------
    label, class_ : str
    elliptic : bool
        The law has no rays (nothing else is computed).
    fpa : bool
    phi_min : float
        Smallest mobilised Mohr-Coulomb angle (rad).
    mu_min, ratio_min : float
        Its friction coefficient and principal ratio.
    rays_deg : ndarray, shape (n_rays,)
        The engine's ray angles (degrees).
    ray_deviation : float
        Angle (degrees) between the engine's rays and the slip lines.
    support_distance : float
        Distance of the minimal state from the engine's supported stresses.
    mu_deviation : float
        |mu (eq. 16) of the minimal state - mu_min|.
    """

    label: str
    class_: str
    elliptic: bool
    fpa: bool = False
    phi_min: float = float("nan")
    mu_min: float = float("nan")
    ratio_min: float = float("nan")
    rays_deg: np.ndarray | None = None
    ray_deviation: float = float("nan")
    support_distance: float = float("nan")
    mu_deviation: float = float("nan")


def law_row(label: str, name: str, params: dict[str, Any]) -> LawRow | None:
    """The minimal state of the law of one built-in array (None when not GL or FPA)."""
    an = analyze(generators.GENERATORS[name](**params))
    if an.class_ not in ("GL", "FPA"):
        return None
    lf = mohr.law_friction(an.constitutive_equations[0])
    if lf.elliptic:
        return LawRow(label, an.class_, elliptic=True)
    e = np.asarray(lf.major_axis, dtype=float)
    ep = np.array([-e[1], e[0]])
    # the minimal state: principal axes along e (major) and e'
    ratio = 1.0 if lf.fpa else float(lf.ratio_min)
    sig = -(ratio * np.outer(e, e) + np.outer(ep, ep))
    P = an.allowed_stresses.reshape(an.stress_dimension, -1)
    v = sig.reshape(-1) / np.linalg.norm(sig)
    half = float(lf.ray_half_angle)
    pred = np.array([np.cos(half) * e + s * np.sin(half) * ep for s in (1.0, -1.0)])
    _, dev = match_lines(an.rays, pred)
    return LawRow(
        label,
        an.class_,
        elliptic=False,
        fpa=bool(lf.fpa),
        phi_min=lf.phi_min,
        mu_min=lf.mu_min,
        ratio_min=lf.ratio_min,
        rays_deg=an.characteristics.angles_deg,
        ray_deviation=dev,
        support_distance=float(np.linalg.norm(v - P.T @ (P @ v))),
        mu_deviation=abs(float(mohr.mu_from_stress(sig)) - float(lf.mu_min)),
    )


def law_rows(st: Settings) -> list[LawRow]:
    """:func:`law_row` of every array of :func:`law_cases` with a GL or FPA law.

    Parameters
    ----------
    st : Settings

    Returns
    -------
    list of LawRow
    """
    rows = [law_row(label, name, params) for label, name, params in law_cases(st)]
    return [r for r in rows if r is not None]


# ------------------------------------------------------------------- checks
def ratio_checks(rows: list[RatioRow]) -> list[Check]:
    """eq. 16 = tan phi = mohr.py = the search over planes = mu of a rotated tensor."""
    return [
        Check(
            "eq. 16 = tan of the Mohr-Coulomb angle",
            _identity_deviation(rows),
            1e-12,
            "max |mu - tan phi| / max(1, mu)",
        ),
        Check(
            "mohr.py's mu = eq. 16 as printed",
            max(abs(r.mu_module - r.mu16) / max(1.0, r.mu16) for r in rows),
            1e-12,
            "max relative difference",
        ),
        Check(
            "eq. 16 = the largest shear-to-normal ratio over all planes",
            _search_deviation(rows),
            1e-9,
            "max relative difference to a numerical search over plane angles",
        ),
        Check(
            "mu from a rotated stress tensor = eq. 16 of its principal values",
            max(abs(r.mu_tensor - r.mu16) / max(1.0, r.mu16) for r in rows),
            1e-12,
            "max relative difference",
        ),
    ]


def _identity_deviation(rows: list[RatioRow]) -> float:
    return max(abs(r.mu16 - r.tan_phi) / max(1.0, r.mu16) for r in rows)


def _search_deviation(rows: list[RatioRow]) -> float:
    return max(abs(r.search - r.tan_phi) / max(1.0, r.tan_phi) for r in rows)


def law_checks(rows: list[LawRow]) -> list[Check]:
    """The minimal state is supported, its mu is tan(phi_min), rays = slip lines."""
    laws = [r for r in rows if not r.elliptic]
    if not laws:
        return []
    return [
        Check(
            "the minimal state of each law is supported by the engine",
            max(r.support_distance for r in laws),
            1e-9,
            "max distance of the state from the supported stresses",
        ),
        Check(
            "its mu (eq. 16) = tan(phi_min) of mohr.law_friction",
            max(r.mu_deviation for r in laws),
            1e-10,
            "max absolute difference",
        ),
        Check(
            "engine rays = Mohr-Coulomb slip lines of the minimal state",
            max((r.ray_deviation for r in laws if not r.fpa), default=0.0),
            1e-6,
            "max angle (degrees), GL laws",
        ),
    ]


# --------------------------------------------------------------- formatting
TEXT = (
    "The first table evaluates eq. 16 as printed and the Mohr-Coulomb construction of "
    "`granstress.periodic.mohr` (the line through the origin tangent to the Mohr circle, sin "
    "phi = (s1-s2)/(s1+s2)) for a range of principal ratios, and searches numerically "
    "over all plane orientations of a randomly rotated compressive stress for the "
    "largest shear-to-normal traction ratio. The second applies the construction to "
    "the linear laws of the built-in 2D arrays: a law N:sigma = 0 fixes the ratio "
    "once the principal axes are fixed; along the eigenvectors of N it is smallest, "
    "and the engine's characteristic rays then coincide with the Mohr-Coulomb slip "
    "lines of that state (FPA laws mobilise no friction at the isotropic state)."
)


def ratio_table(rows: list[RatioRow]) -> Table:
    """One row per principal ratio."""
    return Table(
        "Principal stress ratio, the paper's mu (eq. 16) and the Mohr-Coulomb angle",
        [
            "s1/s2",
            "mu, eq. 16",
            "mohr.mu_from_ratio",
            "phi (deg), sin phi = (s1-s2)/(s1+s2)",
            "tan phi",
            "max |tau|/|sigma_n| (search over planes)",
            "mohr.mu_from_stress (rotated tensor)",
        ],
        [
            [r.ratio, r.mu16, r.mu_module, np.degrees(r.phi), r.tan_phi, r.search, r.mu_tensor]
            for r in rows
        ],
        key="mohr",
    )


def law_cells(rows: list[LawRow]) -> list[list[Any]]:
    """Rows of the law table (also written to ``results.json``)."""
    out: list[list[Any]] = []
    for r in rows:
        if r.elliptic:
            out.append([r.label, r.class_, None, None, None, "elliptic: no rays", None])
        else:
            rays = ", ".join(f"{x:.2f}" for x in r.rays_deg)
            out.append(
                [
                    r.label,
                    r.class_,
                    np.degrees(r.phi_min),
                    r.mu_min,
                    r.ratio_min,
                    rays,
                    r.ray_deviation,
                ]
            )
    return out


def law_table(cells: list[list[Any]]) -> Table:
    """The 2D linear laws of the built-in arrays."""
    return Table(
        "The 2D linear laws of built-in arrays: smallest mobilised Mohr-Coulomb angle "
        "(principal axes along the eigenvectors of N) and the angle between the "
        "engine's rays and the slip lines at +-(45 - phi/2) degrees from the major axis",
        [
            "array",
            "class",
            "phi_min (deg)",
            "mu_min",
            "s1/s2",
            "engine rays (deg)",
            "ray vs slip line (deg)",
        ],
        cells,
        key="law_friction",
    )


def mohr_figure(rows: list[RatioRow]) -> Figure:
    """Left: mu against the ratio; right: a Mohr circle and its tangent."""
    fig = plots.new_figure(9.6, 4.0)
    rr = np.linspace(1.0, 20.0, 400)
    plots.mu_against_ratio(
        (rr, (rr - 1) / (2 * np.sqrt(rr))),
        [r.ratio for r in rows],
        [r.tan_phi for r in rows],
        [r.search for r in rows],
        ax=fig.add_subplot(1, 2, 1),
    )
    phi0 = float(mohr.angle_from_ratio(CIRCLE_RATIO))
    plots.mohr_circle(CIRCLE_RATIO, phi0, ax=fig.add_subplot(1, 2, 2))
    return F.make(
        "mohr",
        "Left: the paper's mu (eq. 16) against tan phi of the Mohr-Coulomb angle and a "
        "direct search over planes. Right: the Mohr circle of s1/s2 = 3 and the "
        "tangent from the origin.",
        fig,
    )


def compute(sec: Section, st: Settings) -> None:
    """mu of eq. 16 against the Mohr-Coulomb angle (mohr.py) and a direct search."""
    rows = ratio_rows(st)
    sec.tables.append(ratio_table(rows))
    sec.checks += ratio_checks(rows)

    laws = law_rows(st)
    cells = law_cells(laws)
    sec.tables.append(law_table(cells))
    sec.text.append(TEXT)
    sec.checks += law_checks(laws)
    sec.results.update(
        ratios=list(RATIOS),
        max_identity_deviation=_identity_deviation(rows),
        max_search_deviation=_search_deviation(rows),
        law_rows=cells,
    )
    sec.figures.append(mohr_figure(rows))
