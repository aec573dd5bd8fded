"""Frictionless spheres on sheared cubic (3D) and square (2D) lattices: FPA iff orthogonal.

The science is :func:`cases` (the arrays), :func:`compare` (the engine's supported
stresses against span{a_i a_i}) and :func:`isotropic_closed_form`; :func:`checks`
makes the checks, :func:`table` and :func:`shear_figure` the formatting, and
:func:`compute` fills the section.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.model import generators
from granstress.model.array import ArrayBuilder, PeriodicArray
from granstress.periodic.analysis import analyze
from granstress.plot import figures as plots
from granstress.report import figures as F
from granstress.report.core import Check, Figure, Section, Settings, Table
from granstress.report.sections.common import ROUNDOFF_TOL, SUBSPACE_TOL, dist, mandel

PAPER = (
    "Section 4: 'For frictionless spheres the simplest periodic lattice of minimal "
    "coordination number, 2d, is a cubic array, sheared over in the general case. For "
    "this arrangement it is obvious that the system can support only normal stresses "
    "along the symmetry axes. When these are at right angles this corresponds to Fixed "
    "Principle Axis behaviour, but not otherwise.'"
)

#: Shears of the sweep shown in the table.
SHOWN_SHEARS = (0.0, 0.5, 1.0)


# ------------------------------------------------------------------ science
def isotropic_closed_form(a: np.ndarray) -> float:
    """Distance of the unit isotropic stress from span{a_i a_i} (Frobenius).

    Parameters
    ----------
    a : ndarray, shape (d, d)
        Lattice vectors, one per row.

    Returns
    -------
    float
    """
    d = a.shape[1]
    B = mandel(np.array([np.outer(v, v) for v in a]))
    Q, _ = np.linalg.qr(B.T)
    iso = mandel(np.eye(d)[None])[0] / np.sqrt(d)
    return float(np.linalg.norm(iso - Q @ (Q.T @ iso)))


def closed_form_sweep(d: int, shears: np.ndarray) -> np.ndarray:
    """:func:`isotropic_closed_form` of the unit square (d = 2) or cube (d = 3) sheared.

    Parameters
    ----------
    d : int
    shears : ndarray, shape (n,)

    Returns
    -------
    ndarray, shape (n,)
    """
    out = []
    for s in shears:
        if d == 2:
            a = np.array([[1.0, 0.0], [s, 1.0]])
        else:
            a = np.eye(3)
            a[2, 0] = s
        out.append(isotropic_closed_form(a))
    return np.array(out)


def _rectangular_disks(L: np.ndarray) -> PeriodicArray:
    """One disk per cell of the 2D lattice ``L`` (rows), touching its four neighbours."""
    b = ArrayBuilder(L, "disks on a rotated rectangular lattice")
    b.add_grain("A", [0.0, 0.0])
    for i in range(2):
        b.add_contact("A", "A", np.eye(2, dtype=int)[i], 0.5 * L[i], L[i])
    return b.build()


def cases(st: Settings) -> list[tuple[str, float | None, PeriodicArray]]:
    """The arrays: shear sweeps, random strains, rotated rectangular lattices.

    Parameters
    ----------
    st : Settings

    Returns
    -------
    list of (label, shear or None, PeriodicArray)
    """
    out: list[tuple[str, float | None, PeriodicArray]] = []
    for s in np.linspace(-1.0, 1.0, st.n(9, 41)):
        out.append(
            (f"square disks, shear {s:.3g}", float(s), generators.square_disks(shear=float(s)))
        )
        out.append((f"cubic, shear {s:.3g}", float(s), generators.cubic(shear=float(s))))
    rng = st.rng(30)
    for k, seed in enumerate(st.seeds(31, st.n(4, 100))):
        out.append(
            (
                f"cubic, random strain (seed {seed})",
                None,
                generators.cubic(distortion=0.3, seed=seed),
            )
        )
        out.append(
            (
                f"square disks, random strain (seed {seed})",
                None,
                generators.square_disks(distortion=0.3, seed=seed),
            )
        )
        # orthogonal but rectangular and rotated axes
        lens = rng.uniform(0.6, 1.6, size=3)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        out.append(
            (
                f"cubic, rotated rectangular #{k}",
                None,
                generators.cubic(lattice=np.diag(lens) @ Q.T),
            )
        )
        th = rng.uniform(0, np.pi)
        R2 = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        out.append(
            (f"rectangular disks, rotated #{k}", None, _rectangular_disks(np.diag(lens[:2]) @ R2.T))
        )
    return out


@dataclass(frozen=True)
class AxesComparison:
    """The engine's supported stresses of one sphere array against span{a_i a_i}.

    Attributes
    ----------
    label : str
    shear : float or None
        Shear of a sweep array (None otherwise).
    d, stress_dimension : int
    orthogonal : bool
        Whether the lattice vectors are orthogonal.
    isotropic_residual : float
        The engine's.
    isotropic_closed : float
        :func:`isotropic_closed_form`.
    distance : float
        Subspace distance between span{a_i a_i} and the supported stresses.
    class_ : str
        Engine's class.
    """

    label: str
    shear: float | None
    d: int
    stress_dimension: int
    orthogonal: bool
    isotropic_residual: float
    isotropic_closed: float
    distance: float
    class_: str

    @property
    def mismatches(self) -> int:
        """0, 1 or 2: FPA not iff orthogonal; a class other than FPA and GL."""
        fpa = self.class_ == "FPA"
        return int(self.orthogonal != fpa) + int(self.class_ not in ("FPA", "GL"))


def compare(label: str, shear: float | None, arr: PeriodicArray) -> AxesComparison:
    """Compare the engine on ``arr`` with the normal stresses along its axes."""
    an = analyze(arr)
    a = arr.translations
    axes = np.array([np.outer(v, v) for v in a])
    G = a @ a.T
    return AxesComparison(
        label=label,
        shear=shear,
        d=arr.dimension,
        stress_dimension=an.stress_dimension,
        orthogonal=bool(np.max(np.abs(G - np.diag(np.diag(G)))) <= 1e-12 * np.max(np.abs(G))),
        isotropic_residual=an.isotropic_residual,
        isotropic_closed=isotropic_closed_form(a),
        distance=dist(axes, an.allowed_stresses),
        class_=an.class_,
    )


def sweep(comparisons: list[AxesComparison]) -> dict[int, tuple[list[float], list[float]]]:
    """Shears and engine isotropic residuals of the sweep arrays, per dimension."""
    out: dict[int, tuple[list[float], list[float]]] = {2: ([], []), 3: ([], [])}
    for c in comparisons:
        if c.shear is not None:
            out[c.d][0].append(float(c.label.rsplit(" ", 1)[1]))
            out[c.d][1].append(c.isotropic_residual)
    return out


# ------------------------------------------------------------------- checks
def checks(comparisons: list[AxesComparison]) -> list[Check]:
    """Supported stresses = span{a_i a_i}; the closed form; FPA iff orthogonal."""
    return [
        Check(
            "supported stresses = span of the normal stresses a_i a_i along the axes",
            max(c.distance for c in comparisons),
            SUBSPACE_TOL,
            "max subspace distance",
        ),
        Check(
            "isotropic residual: engine = closed form for span{a_i a_i}",
            max(abs(c.isotropic_closed - c.isotropic_residual) for c in comparisons),
            ROUNDOFF_TOL,
            "max absolute difference",
        ),
        Check(
            "FPA if and only if the axes are orthogonal (otherwise GL)",
            float(sum(c.mismatches for c in comparisons)),
            0.0,
            "number of arrays where the engine's class disagrees",
        ),
    ]


# --------------------------------------------------------------- formatting
TEXT = (
    "{n} arrays: shear sweeps of the square (2D) and simple cubic (3D) sphere "
    "lattices, random affine strains, and orthogonal rectangular lattices in random "
    "orientations. The supported stresses of the engine are compared with the "
    "normal stresses along the axes, span{{a_i a_i}}; the distance of the isotropic "
    "stress from that span is evaluated in closed form and compared with the engine's "
    "isotropic residual."
)


def table(comparisons: list[AxesComparison]) -> Table:
    """Every array but the sweep shears other than :data:`SHOWN_SHEARS`."""
    rows = [
        [
            c.label,
            c.d,
            c.stress_dimension,
            c.orthogonal,
            c.isotropic_residual,
            c.isotropic_closed,
            c.distance,
            c.class_,
        ]
        for c in comparisons
        if c.shear is None or abs(float(c.label.rsplit(" ", 1)[1])) in SHOWN_SHEARS
    ]
    return Table(
        "Frictionless spheres on cubic (3D) and square (2D) lattices: the engine's "
        "supported stresses against span{a_i a_i}",
        [
            "array",
            "d",
            "stress dim.",
            "orthogonal axes",
            "isotropic residual (engine)",
            "closed form",
            "distance to span{a_i a_i}",
            "class",
        ],
        rows,
        key="cubic",
        shown=16,
    )


def results(comparisons: list[AxesComparison]) -> dict[str, Any]:
    """The section's numbers for ``results.json``."""
    curves = sweep(comparisons)
    return dict(
        cases=len(comparisons),
        max_subspace_distance=max(c.distance for c in comparisons),
        max_isotropic_mismatch=max(
            abs(c.isotropic_closed - c.isotropic_residual) for c in comparisons
        ),
        fpa_mismatches=sum(c.mismatches for c in comparisons),
        shear_sweep={
            str(d): {"shear": c[0], "isotropic_residual": c[1]} for d, c in curves.items()
        },
    )


def shear_figure(comparisons: list[AxesComparison]) -> Figure:
    """The isotropic residual against the shear, engine and closed form."""
    ss = np.linspace(-1, 1, 201)
    closed = {d: (ss, closed_form_sweep(d, ss)) for d in (2, 3)}
    ax = plots.shear_residuals(sweep(comparisons), closed)
    return F.make(
        "cubic-shear",
        "Distance of the isotropic stress from the supported stresses versus shear: "
        "zero (FPA) only for orthogonal axes; markers: engine, lines: span{a_i a_i}.",
        ax.figure,
    )


def compute(sec: Section, st: Settings) -> None:
    """Sheared cubic / square arrays of frictionless spheres: supported stresses, FPA."""
    comparisons = [compare(label, shear, arr) for label, shear, arr in cases(st)]
    sec.tables.append(table(comparisons))
    sec.results.update(results(comparisons))
    sec.text.append(TEXT.format(n=len(comparisons)))
    sec.checks += checks(comparisons)
    sec.figures.append(shear_figure(comparisons))
