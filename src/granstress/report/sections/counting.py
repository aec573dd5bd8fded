"""Counting: the minimal coordination z_m and the number of supported stresses.

The science is :func:`count_arrays` (the engine's counts of generator arrays
against the paper's formula) and :func:`m_independence` (the same count on
supercells, exact and disordered); :func:`counting_checks` and
:func:`m_independence_checks` turn them into checks, the ``*_table`` functions
into tables, and :func:`compute` fills the section.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.model import generators
from granstress.model.array import PeriodicArray
from granstress.periodic.analysis import analyze
from granstress.report.core import Check, Section, Settings, Table, count_check, flag_check

PAPER = (
    "Section 2: 'The number of unknowns per grain is z d'/2, where d' = d for grains "
    "with friction and d' = 1 for grains without, and the required force and torque "
    "give d + (d^2 - d)/2 constraints. The minimal coordination number ... is thus "
    "z_m = (d^2 + d)/d'. Without friction this gives z_m = 6, 12 in d = 2, 3 ... With "
    "friction ... z_m = 3, 4.' Frictionless spherical grains 'exhibit minimal "
    "coordination number equal to twice the dimension of space'. For M grains per cell "
    "at k = 0 'the intergranular forces will be constrained by (M - 1)d equations of "
    "force balance rather than M d ... at minimal coordination we have precisely d "
    "degrees of freedom corresponding to macroscopically uniform stress'; the anomalous "
    "honeycomb and diamond lattices (two grains related by a reflection) have "
    "(d^2 + d)/2."
)

#: (label, generator, parameters, d', spheres) of the counting table.
COUNT_ROWS: tuple[tuple[str, str, dict[str, Any], str, bool], ...] = (
    ("triangular (2D, frictionless aspherical)", "triangular", {}, "1", False),
    ("fcc (3D, frictionless aspherical)", "fcc", {}, "1", False),
    ("honeycomb (2D, frictional)", "honeycomb", {}, "d", False),
    ("diamond (3D, frictional)", "diamond", {}, "d", False),
    ("square disks (2D, frictionless spheres)", "square_disks", {"shear": 0.3}, "1", True),
    ("sheared cubic (3D, frictionless spheres)", "cubic", {"shear": 0.3}, "1", True),
    ("disks on a triangle (2D, spheres, z > 2d)", "disks_triangular", {}, "1", True),
    ("square aspherical (2D, frictionless, z < 6)", "square_aspherical", {}, "1", False),
)

#: (label, generator, parameters, paper's class) of the M-independence table.
M_CASES: tuple[tuple[str, str, dict[str, Any], str], ...] = (
    ("triangular", "triangular", {}, "GL"),
    ("fcc", "fcc", {}, "GL"),
    ("sheared square disks", "square_disks", {"shear": 0.3}, "GL"),
    ("sheared cubic", "cubic", {"shear": 0.3}, "GL"),
    ("honeycomb, c != 0", "honeycomb", {"c": (0.06, -0.04)}, "GL"),
    ("honeycomb, c = 0", "honeycomb", {}, "DL"),
    ("diamond, c = 0", "diamond", {}, "DL"),
)

#: Amplitude of the disorder applied to supercells, per grain, in units of the primitive
#: cell's length V**(1/d).
DISORDER = 0.03


# ------------------------------------------------------------------ science
def paper_zm(d: int, dprime: str, spheres: bool) -> float:
    """z_m of the paper: (d^2 + d)/d' for aspherical grains, 2d for frictionless spheres."""
    if spheres:
        return 2.0 * d
    dp = d if dprime == "d" else 1
    return (d * d + d) / dp


def paper_constraints(d: int, spheres: bool) -> int:
    """Balance equations per grain: d + (d^2 - d)/2, or d for spheres."""
    return d if spheres else d + (d * d - d) // 2


@dataclass(frozen=True)
class CountRow:
    """The engine's counts for one array against the paper's formula.

    Attributes
    ----------
    label : str
        Which array.
    d : int
        Dimension.
    dprime : str
        ``"d"`` (friction) or ``"1"`` (frictionless).
    M : int
        Grains per cell.
    unknowns, equations : int
        Contact-force unknowns and balance equations per cell (engine).
    constraints_paper : int
        Balance equations per grain (paper).
    z : float
        Coordination number.
    zm_engine, zm_paper : float
        Minimal coordination from the engine's counts and from the paper's formula.
    self_stresses, stress_dimension : int
        Engine.
    class_ : str
        Engine's class.
    """

    label: str
    d: int
    dprime: str
    M: int
    unknowns: int
    equations: int
    constraints_paper: int
    z: float
    zm_engine: float
    zm_paper: float
    self_stresses: int
    stress_dimension: int
    class_: str


def count_arrays(st: Settings) -> list[CountRow]:
    """The counts of every array of :data:`COUNT_ROWS` (random geometries, seeded).

    Parameters
    ----------
    st : Settings

    Returns
    -------
    list of CountRow
    """
    rows = []
    seeds = st.seeds(1, len(COUNT_ROWS))
    for (label, name, params, dprime, spheres), seed in zip(COUNT_ROWS, seeds, strict=True):
        arr = generators.GENERATORS[name](**params, seed=seed)
        an = analyze(arr)
        d = arr.dimension
        rows.append(
            CountRow(
                label=label,
                d=d,
                dprime="d" if dprime == "d" else "1",
                M=arr.n_grains,
                unknowns=an.unknowns,
                equations=an.equations,
                constraints_paper=paper_constraints(d, spheres),
                z=arr.coordination,
                zm_engine=arr.minimal_coordination,
                zm_paper=paper_zm(d, dprime, spheres),
                self_stresses=an.self_stresses,
                stress_dimension=an.stress_dimension,
                class_=an.class_,
            )
        )
    return rows


def perturbed(
    array: PeriodicArray,
    rng: np.random.Generator,
    amplitude: float,
    length: float | None = None,
) -> PeriodicArray:
    """A copy of ``array`` with every grain and contact moved independently.

    :func:`granstress.model.generators.disorder`: grain centres and contact points
    move by ``amplitude`` per grain in units of ``length`` (the primitive cell's
    length ``V**(1/d)``; default the length per grain of ``array``), whatever the
    size of the supercell. Contacts between two spheres stay sphere contacts (point at
    the middle of the new branch vector, normal along it); frictionless normals tilt
    by about ``amplitude`` radians. Applied to a supercell, this turns it into a
    genuinely disordered cell of M grains.

    Parameters
    ----------
    array : PeriodicArray
    rng : numpy.random.Generator
    amplitude : float
    length : float, optional

    Returns
    -------
    PeriodicArray
    """
    return generators.disorder(array, amplitude, rng, length=length)


def supercells(d: int, quick: bool) -> list[np.ndarray]:
    """Supercell matrices S of the M-independence count, by increasing |det S|.

    Parameters
    ----------
    d : int
        Dimension.
    quick : bool
        Fewer and smaller supercells.

    Returns
    -------
    list of ndarray, shape (d, d), integer
    """
    if d == 2:
        mats = [np.eye(2), [[2, 0], [0, 1]], [[1, 1], [-1, 2]]]
        if not quick:
            mats += [[[2, 0], [0, 2]], [[2, 1], [-1, 2]], [[3, 0], [0, 2]]]
    else:
        mats = [np.eye(3), np.diag([2, 1, 1])]
        if not quick:
            mats += [[[1, 1, 0], [0, 1, 1], [1, 0, 2]], np.diag([2, 2, 1]), np.diag([2, 2, 2])]
    return [np.asarray(m, dtype=np.int64) for m in mats]


@dataclass(frozen=True)
class CellCount:
    """The engine's counts on one supercell, exact or disordered.

    Attributes
    ----------
    label : str
        Which array.
    supercell : str
        The rows of S.
    kind : str
        ``"exact"`` or ``"disordered"``.
    M, unknowns, equations, self_stresses, stress_dimension : int
        Engine.
    paper : int or str
        The paper's count of supported stresses, or ``"not generic"``.
    class_ : str
        Engine's class.
    """

    label: str
    supercell: str
    kind: str
    M: int
    unknowns: int
    equations: int
    self_stresses: int
    stress_dimension: int
    paper: int | str
    class_: str


@dataclass(frozen=True)
class MIndependence:
    """Supported stresses of M-grain cells against the paper's count.

    Attributes
    ----------
    cells : list of CellCount
        Every supercell of every array, exact then disordered.
    worst_exact : float
        max |stress dim. - paper| over exact supercells.
    worst_disordered : float
        max |stress dim. - d| over generic disordered cells.
    worst_square : float
        max |unknowns - equations|.
    """

    cells: list[CellCount]
    worst_exact: float
    worst_disordered: float
    worst_square: float


def _has_self_chain(arr: PeriodicArray) -> bool:
    """Whether a sphere touches its own periodic image."""
    g = arr.between[:, 0]
    return bool(np.any(arr.is_sphere[g] & (g == arr.between[:, 1])))


def m_independence(st: Settings) -> MIndependence:
    """Count the supported stresses of :data:`M_CASES` on supercells, exact and disordered.

    Parameters
    ----------
    st : Settings

    Returns
    -------
    MIndependence
    """
    rng = st.rng(2)
    cells = []
    worst_exact = worst_dis = worst_square = 0.0
    for (label, name, params, paper_class), seed in zip(
        M_CASES, st.seeds(3, len(M_CASES)), strict=True
    ):
        base = generators.GENERATORS[name](**params, seed=seed)
        d = base.dimension
        expected = d * (d + 1) // 2 if paper_class == "DL" else d
        for S in supercells(d, st.quick):
            sup = base.supercell(S)
            self_chain = _has_self_chain(sup)
            dis = perturbed(sup, rng, DISORDER, base.length_scale)
            for kind, arr in (("exact", sup), ("disordered", dis)):
                an = analyze(arr)
                want: int | str = expected if kind == "exact" else d
                if kind == "disordered" and self_chain:
                    # a sphere touching its own periodic image carries force only along
                    # that lattice vector whatever the disorder: not a generic array
                    want = "not generic"
                elif kind == "exact":
                    worst_exact = max(worst_exact, abs(an.stress_dimension - int(want)))
                else:
                    worst_dis = max(worst_dis, abs(an.stress_dimension - int(want)))
                worst_square = max(worst_square, abs(an.unknowns - an.equations))
                cells.append(
                    CellCount(
                        label=label,
                        supercell=" ".join(str(list(map(int, r))) for r in S),
                        kind=kind,
                        M=arr.n_grains,
                        unknowns=an.unknowns,
                        equations=an.equations,
                        self_stresses=an.self_stresses,
                        stress_dimension=an.stress_dimension,
                        paper=want,
                        class_=an.class_,
                    )
                )
    return MIndependence(cells, worst_exact, worst_dis, worst_square)


# ------------------------------------------------------------------- checks
def counting_checks(rows: list[CountRow]) -> list[Check]:
    """z_m of the engine against the paper, and the consequence of z against z_m.

    Parameters
    ----------
    rows : list of CountRow

    Returns
    -------
    list of Check
        Two per array.
    """
    checks = []
    for r in rows:
        checks.append(
            Check(
                f"z_m of {r.label}: engine vs paper formula",
                abs(r.zm_engine - r.zm_paper),
                1e-12,
                "engine: 2 x equations / (M <d'>); paper: (d^2+d)/d', or 2d for spheres",
            )
        )
        if abs(r.z - r.zm_paper) < 1e-12:
            checks.append(
                count_check(
                    f"{r.label} at z = z_m: unknowns = equations",
                    r.unknowns,
                    r.equations,
                    "per cell, from the engine",
                )
            )
        else:
            want = "hyperstatic" if r.z > r.zm_paper else "hypostatic"
            checks.append(
                flag_check(
                    f"{r.label}: z = {r.z:g} vs z_m = {r.zm_paper:g} gives {want}",
                    r.class_ == want,
                    f"engine class: {r.class_}",
                )
            )
    return checks


def m_independence_checks(m: MIndependence) -> list[Check]:
    """The paper's count of supported stresses on M-grain cells.

    Parameters
    ----------
    m : MIndependence

    Returns
    -------
    list of Check
    """
    return [
        Check(
            "supported stresses of exact supercells = paper's count (d, or (d^2+d)/2 for DL)",
            m.worst_exact,
            0.0,
            "max over arrays and supercells of |stress dim. - paper|",
        ),
        Check(
            "supported stresses of disordered M-grain cells = d",
            m.worst_disordered,
            0.0,
            "max over arrays and supercells of |stress dim. - d|",
        ),
        Check(
            "every M-grain cell stays at minimal coordination (unknowns = equations)",
            m.worst_square,
            0.0,
            "max |unknowns - equations|",
        ),
    ]


# --------------------------------------------------------------- formatting
COUNTING_TEXT = (
    "Every array of the table is drawn at random (distorted lattice, tilted normals, "
    "moved contact points) by `granstress.model.generators` and analysed by the engine, "
    "which counts the force and torque balance equations that are not identically "
    "zero (torque rows of spheres drop out) and the contact-force unknowns. The "
    "paper's formula is evaluated from d, the friction and the grain shape alone."
)

M_TEXT = (
    "For the second table each array is repeated on supercells S (M = |det S| times "
    "its grains) and, separately, the supercell is disordered by moving every grain "
    "and contact of the big cell independently, which removes any symmetry between "
    "the copies. The paper's count is d for a generic minimal array and (d^2+d)/2 for "
    "the centrosymmetric two-grain frictional cells; disordering them makes them "
    "generic (d). Self-stresses beyond the stress dimension are local (they carry no "
    "macroscopic stress): exact supercells fold Bloch solutions of the primitive "
    "cell onto k = 0. Disordered sphere cells in which a sphere touches its own "
    "periodic image are marked 'not generic' and not checked: such a contact can only "
    "push along the lattice vector that joins the images, so the chain of images stays "
    "straight whatever the disorder, and the engine rightly finds fewer supported "
    "stresses (class `degenerate`)."
)


def counting_table(rows: list[CountRow]) -> Table:
    """The counting table: one row per array."""
    return Table(
        "Counting per cell: the engine on generator arrays (random geometries, seeded) "
        "against the paper's formula",
        [
            "array",
            "d",
            "d'",
            "M",
            "unknowns",
            "equations",
            "unknowns/grain = z d'/2",
            "constraints/grain (paper)",
            "z",
            "z_m (engine)",
            "z_m (paper)",
            "self-stresses",
            "stress dim.",
            "class",
        ],
        [
            [
                r.label,
                r.d,
                r.dprime,
                r.M,
                r.unknowns,
                r.equations,
                r.unknowns / r.M,
                r.constraints_paper,
                r.z,
                r.zm_engine,
                r.zm_paper,
                r.self_stresses,
                r.stress_dimension,
                r.class_,
            ]
            for r in rows
        ],
        key="counting",
    )


def counting_results(rows: list[CountRow]) -> list[dict[str, Any]]:
    """The counting table as records of ``results.json``."""
    return [
        {
            "array": r.label,
            "d": r.d,
            "M": r.M,
            "unknowns": r.unknowns,
            "equations": r.equations,
            "z": r.z,
            "z_m_engine": r.zm_engine,
            "z_m_paper": r.zm_paper,
            "self_stresses": r.self_stresses,
            "stress_dimension": r.stress_dimension,
            "class": r.class_,
        }
        for r in rows
    ]


def _join(vals: list[Any]) -> str:
    return ", ".join(str(v) for v in vals)


def m_independence_table(m: MIndependence) -> Table:
    """One row per array and kind of cell; every supercell's numbers are in results.json."""
    grouped: dict[tuple[str, str], list[CellCount]] = {}
    for c in m.cells:
        grouped.setdefault((c.label, c.kind), []).append(c)
    rows = [
        [
            label,
            kind,
            _join([c.M for c in cs]),
            _join([c.self_stresses for c in cs]),
            _join([c.stress_dimension for c in cs]),
            _join([c.paper for c in cs]),
            _join(sorted({c.class_ for c in cs})),
        ]
        for (label, kind), cs in grouped.items()
    ]
    return Table(
        "k = 0 count of macroscopic stress degrees of freedom for M grains per cell: "
        "supercells S of generator arrays (listed in the order of increasing |det S|), "
        "exact and with every grain and contact moved independently (disordered, "
        f"amplitude {DISORDER:g} per grain, in primitive cell lengths)",
        [
            "array",
            "cell",
            "M (grains per cell)",
            "self-stresses",
            "stress dim. (engine)",
            "paper",
            "classes",
        ],
        rows,
        key="m_independence",
    )


def m_independence_results(m: MIndependence) -> list[dict[str, Any]]:
    """Every supercell's counts as records of ``results.json``.

    The key ``"cell"`` holds the kind of cell (exact or disordered) and
    ``"supercell"`` the rows of S, as in earlier reports.
    """
    return [
        {
            "array": c.label,
            "supercell": c.supercell,
            "cell": c.kind,
            "M": c.M,
            "unknowns": c.unknowns,
            "equations": c.equations,
            "self_stresses": c.self_stresses,
            "stress_dimension": c.stress_dimension,
            "paper": c.paper,
            "class": c.class_,
        }
        for c in m.cells
    ]


def compute(sec: Section, st: Settings) -> None:
    """Counting table (z_m) and the M-independence of the number of supported stresses."""
    rows = count_arrays(st)
    sec.checks += counting_checks(rows)
    sec.tables.append(counting_table(rows))
    sec.results["counting"] = counting_results(rows)
    sec.text.append(COUNTING_TEXT)

    m = m_independence(st)
    sec.tables.append(m_independence_table(m))
    sec.results["m_independence"] = m_independence_results(m)
    sec.text.append(M_TEXT)
    sec.checks += m_independence_checks(m)
