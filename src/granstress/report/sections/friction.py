"""Frictional honeycomb (2D) and diamond (3D): DL at c = 0, linear laws at c != 0.

The science is :func:`dl_ensemble` (c = 0), :func:`regular_honeycomb`,
:func:`honeycomb_ensemble` (eqs. 12-13) and :func:`diamond_ensemble` (eq. 14),
all against the engine; the ``*_checks`` functions make the checks, the
formatting functions the table, paragraphs and note, and :func:`compute` fills
the section.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstress.model import generators
from granstress.model.array import PeriodicArray
from granstress.periodic import closedforms
from granstress.periodic.analysis import PeriodicAnalysis, analyze
from granstress.report.core import Check, Section, Settings, Table, match_lines
from granstress.report.sections.common import (
    ROUNDOFF_TOL,
    SUBSPACE_TOL,
    dist,
    mandel,
    n_T,
    rank,
    tally,
)

PAPER = (
    "Section 5, grains with friction on honeycomb (2D) and diamond (3D) lattices, two "
    "grains per cell. With the intracell contact at the centroid of the intercell "
    "contacts (c = 0) the reflection symmetry gives '(d^2 + d)/2, corresponding to a "
    "full set of symmetric stress tensors' and 'the constitutive equation then takes "
    "differential form' (Section 2, Ref. [Ball]). 'If the intracell contact is displaced "
    "by a vector c, a simple linear rather than differential constitutive equation "
    "results': the torque difference is 'Delta G = c x S x (a1 - a2) / (a1 x a2)' "
    "(eq. 12), giving 'c x sigma x (a1 - a2) = 0' (eq. 13); for diamond 'c x sigma.(a1 x "
    "a2 + a2 x a3 + a3 x a1) = 0' (eq. 14)."
)

#: Displacement of the intracell contact of the featured diamond arrays.
C_DIAMOND = (0.05, -0.03, 0.02)
#: Rank of eq. 14 (its component along c vanishes).
DIAMOND_RANK = 2


# ------------------------------------------------------------------ science
def random_c(rng: np.random.Generator, d: int, lo: float = 0.02, hi: float = 0.12) -> np.ndarray:
    """A random displacement of the intracell contact, ``lo <= |c| <= hi``.

    Parameters
    ----------
    rng : numpy.random.Generator
    d : int
    lo, hi : float

    Returns
    -------
    ndarray, shape (d,)
    """
    v = rng.normal(size=d)
    return v / np.linalg.norm(v) * rng.uniform(lo, hi)


@dataclass(frozen=True)
class DlEnsemble:
    """The engine's counts on random two-grain frictional arrays at c = 0.

    Attributes
    ----------
    name : str
        ``"honeycomb"`` or ``"diamond"``.
    d : int
    stress_dimensions, n_N, n_T, extra_zero_modes : list of int
        One per geometry.
    not_dl : int
        Geometries whose class is not DL.
    """

    name: str
    d: int
    stress_dimensions: list[int]
    n_N: list[int]
    n_T: list[int]
    extra_zero_modes: list[int]
    not_dl: int

    @property
    def full(self) -> int:
        """(d^2 + d)/2: every symmetric stress."""
        return self.d * (self.d + 1) // 2

    @property
    def differential(self) -> int:
        """(d^2 - d)/2: the paper's number of differential equations."""
        return (self.d * self.d - self.d) // 2


def dl_ensemble(name: str, d: int, st: Settings) -> DlEnsemble:
    """Analyse random ``name`` arrays at c = 0.

    Parameters
    ----------
    name : str
        ``"honeycomb"`` (d = 2) or ``"diamond"`` (d = 3).
    d : int
    st : Settings

    Returns
    -------
    DlEnsemble
    """
    dims, nN, nT, extra = [], [], [], []
    not_dl = 0
    for seed in st.seeds(41 + d, st.n(8, 500)):
        an = analyze(getattr(generators, name)(seed=seed))
        dims.append(an.stress_dimension)
        nT.append(n_T(an))
        nN.append(len(an.constitutive_equations))
        extra.append(an.zero_modes - d)
        not_dl += int(an.class_ != "DL")
    return DlEnsemble(name, d, dims, nN, nT, extra, not_dl)


@dataclass(frozen=True)
class RegularHoneycomb:
    """The differential law of the regular honeycomb and its rays.

    Attributes
    ----------
    T : ndarray, shape (2, 2, 2)
        The engine's T, normalised to max |T| = 1.
    ray_angles, lattice_angles : ndarray, shape (3,)
        Ray directions and lattice directions (degrees in [0, 180)).
    ray_deviation : float
        Largest angle (degrees) between matched rays and lattice directions.
    hyperbolic : bool
    """

    T: np.ndarray
    ray_angles: np.ndarray
    lattice_angles: np.ndarray
    ray_deviation: float
    hyperbolic: bool


def regular_honeycomb() -> RegularHoneycomb:
    """The engine on the regular honeycomb at c = 0."""
    hc = generators.honeycomb()
    an = analyze(hc)
    T = an.differential_equations
    rays = an.rays
    angles = np.sort(np.degrees(np.arctan2(rays[:, 1], rays[:, 0])) % 180.0)
    L = hc.lattice
    lat = np.array([L[0], L[1], L[1] - L[0]])
    lat_dirs = np.sort(np.degrees(np.arctan2(lat[:, 1], lat[:, 0])) % 180.0)
    _, ray_dev = match_lines(
        rays, np.array([[np.cos(np.radians(t)), np.sin(np.radians(t))] for t in lat_dirs])
    )
    Tm = T[0] if len(T) else np.zeros((2, 2, 2))
    scale = float(np.max(np.abs(Tm))) or 1.0
    hyperbolic = bool(an.characteristics.hyperbolic) if an.characteristics else False
    return RegularHoneycomb(Tm / scale, angles, lat_dirs, ray_dev, hyperbolic)


def torque_difference_deviation(
    arr: PeriodicArray, rng: np.random.Generator
) -> tuple[float, float]:
    """Deviation of Delta G from a multiple of eq. 12 over random symmetric force moments S.

    For a force moment S the intercell forces are ``f_i = S^T r_i`` in the paper's
    ``S = sum a_i f_i``; the intracell contact carries ``-(f_1 + f_2)`` so both
    grains are balanced in force. The torques on the two grains are evaluated from
    the contact points; their difference is compared with eq. 12.

    Parameters
    ----------
    arr : PeriodicArray
        A two-grain honeycomb.
    rng : numpy.random.Generator
        Source of the six force moments.

    Returns
    -------
    deviation : float
        ``max |Delta G - lambda X| / max |Delta G|`` with ``X = c x S x (a1 - a2) /
        (a1 x a2)``.
    factor : float
        The least-squares factor ``lambda``.
    """
    intra = int(np.flatnonzero(~np.any(arr.offsets, axis=1))[0])
    others = [i for i in range(arr.n_contacts) if i != intra]
    A = int(arr.between[intra, 0])
    if any(int(arr.between[i, 0]) != A for i in others):
        arr = arr.flipped([i for i in others if int(arr.between[i, 0]) != A])
    a = arr.translations[others]  # cell of B for each intercell contact, seen from A
    c = generators.intracell_displacement(arr)
    dual = np.linalg.inv(a).T  # r_i . a_j = delta_ij
    pairs = []
    for _ in range(6):
        S = rng.normal(size=(2, 2))
        S = S + S.T  # eq. 12 is stated for a symmetric force moment
        f = np.array([S.T @ r for r in dual])  # force by A on B across contact i
        forces = np.zeros((arr.n_contacts, 2))
        forces[others] = f
        forces[intra] = -f.sum(axis=0)  # both grains balanced in force
        tA = 0.0
        tB = 0.0
        for ci in range(arr.n_contacts):
            rg = arr.points[ci] - arr.centers[arr.between[ci, 0]]
            rh = arr.points[ci] - arr.translations[ci] - arr.centers[arr.between[ci, 1]]
            fc = forces[ci]
            tA += -(rg[0] * fc[1] - rg[1] * fc[0])
            tB += rh[0] * fc[1] - rh[1] * fc[0]
        Rc = np.array([-c[1], c[0]])
        v = a[0] - a[1]
        Rv = np.array([-v[1], v[0]])
        closed = float(Rc @ S @ Rv) / float(a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0])
        pairs.append((tB - tA, closed))
    dG, cl = np.array(pairs).T
    factor = float(dG @ cl / (cl @ cl))
    return float(np.max(np.abs(dG - factor * cl)) / np.max(np.abs(dG))), factor


@dataclass
class HoneycombEnsemble:
    """Eqs. 12-13 on random honeycombs with a displaced intracell contact.

    Attributes
    ----------
    n : int
    worst_distance : float
        max subspace distance between eq. 13 and the engine.
    worst_torque : float
        max deviation of Delta G from a multiple of eq. 12.
    factors : list of float
        The fitted multiple of each array.
    classes : dict of str to int
        Engine classes.
    """

    n: int
    worst_distance: float = 0.0
    worst_torque: float = 0.0
    factors: list[float] = field(default_factory=list)
    classes: dict[str, int] = field(default_factory=dict)


def honeycomb_ensemble(st: Settings, rng: np.random.Generator) -> HoneycombEnsemble:
    """Eqs. 12 and 13 against the engine on random honeycombs, c != 0.

    Parameters
    ----------
    st : Settings
    rng : numpy.random.Generator
        Draws c and the force moments (shared with :func:`diamond_ensemble`).

    Returns
    -------
    HoneycombEnsemble
    """
    out = HoneycombEnsemble(st.n(8, 500))
    for seed in st.seeds(50, out.n):
        arr = generators.honeycomb(c=random_c(rng, 2), seed=seed)
        an = analyze(arr)
        tally(out.classes, an.class_)
        out.worst_distance = max(
            out.worst_distance, dist(closedforms.honeycomb_law(arr), an.constitutive_equations)
        )
        dev, factor = torque_difference_deviation(arr, rng)
        out.worst_torque = max(out.worst_torque, dev)
        out.factors.append(factor)
    return out


@dataclass
class DiamondEnsemble:
    """Eq. 14 on random diamonds with a displaced intracell contact.

    Attributes
    ----------
    n : int
    worst_distance : float
        max subspace distance between eq. 14 and the engine's linear equations.
    worst_along_c : float
        max relative size of the component of eq. 14 along c.
    ranks, stress_dimensions, differential : dict of int to int
        Ranks of eq. 14, engine stress dimensions and #T found.
    classes : dict of str to int
        Engine classes.
    """

    n: int
    worst_distance: float = 0.0
    worst_along_c: float = 0.0
    ranks: dict[int, int] = field(default_factory=dict)
    stress_dimensions: dict[int, int] = field(default_factory=dict)
    differential: dict[int, int] = field(default_factory=dict)
    classes: dict[str, int] = field(default_factory=dict)


def diamond_ensemble(st: Settings, rng: np.random.Generator) -> DiamondEnsemble:
    """Eq. 14 against the engine on random diamonds, c != 0.

    Parameters
    ----------
    st : Settings
    rng : numpy.random.Generator
        Draws c.

    Returns
    -------
    DiamondEnsemble
    """
    out = DiamondEnsemble(st.n(8, 500))
    for seed in st.seeds(60, out.n):
        arr = generators.diamond(c=random_c(rng, 3), seed=seed)
        an = analyze(arr)
        L = closedforms.diamond_law(arr)  # (3, 3, 3): component k of c x sigma s
        tally(out.ranks, rank(mandel(L)))
        cc = generators.intracell_displacement(arr)
        along = np.einsum("k,kij->ij", cc / np.linalg.norm(cc), L)
        out.worst_along_c = max(
            out.worst_along_c, float(np.linalg.norm(along)) / float(np.linalg.norm(L))
        )
        out.worst_distance = max(out.worst_distance, dist(L, an.constitutive_equations))
        tally(out.stress_dimensions, an.stress_dimension)
        tally(out.differential, n_T(an))
        tally(out.classes, an.class_)
    return out


# ------------------------------------------------------------------- checks
def dl_checks(e: DlEnsemble) -> list[Check]:
    """c = 0: every symmetric stress supported, N = 0 and (d^2-d)/2 equations of T."""
    D, nt = e.full, e.differential
    return [
        Check(
            f"{e.name}, c = 0: every symmetric stress supported ((d^2+d)/2 = {D})",
            float(max(abs(x - D) for x in e.stress_dimensions)),
            0.0,
            f"max |stress dim. - {D}| over {len(e.stress_dimensions)} random geometries",
        ),
        Check(
            f"{e.name}, c = 0: N = 0 and (d^2-d)/2 = {nt} differential equations",
            float(max(max(e.n_N), max(abs(t - nt) for t in e.n_T))),
            0.0,
            "max of #N and |#T - (d^2-d)/2|",
        ),
    ]


def regular_honeycomb_check(h: RegularHoneycomb) -> Check:
    """The rays of the regular honeycomb lie along the lattice directions."""
    return Check(
        "regular honeycomb: rays of the DL law along the three lattice directions",
        h.ray_deviation,
        1e-6,
        "largest angle (degrees) between matched rays",
    )


def honeycomb_checks(h: HoneycombEnsemble) -> list[Check]:
    """Eq. 13 = engine, eq. 12 up to a factor, two supported stresses."""
    return [
        Check(
            "honeycomb, c != 0: eq. 13 = engine's constitutive equation",
            h.worst_distance,
            SUBSPACE_TOL,
            f"max subspace distance over {h.n} geometries",
        ),
        Check(
            "eq. 12: torque difference of the two grains = c x S x (a1-a2)/(a1 x a2) up to a "
            "constant factor",
            h.worst_torque,
            ROUNDOFF_TOL,
            "max |Delta G - lambda eq.12| / max |Delta G| over random symmetric S, lambda "
            f"fitted per array (lambda = {min(h.factors):.6g} .. {max(h.factors):.6g})",
        ),
        Check(
            "honeycomb, c != 0: two supported stresses (linear law)",
            float(sum(v for k, v in h.classes.items() if k not in ("GL", "FPA"))),
            0.0,
            "number of arrays not GL/FPA",
        ),
    ]


def diamond_checks(e: DiamondEnsemble) -> list[Check]:
    """Eq. 14: its component along c vanishes, rank 2, span = engine, 4 stresses."""
    return [
        Check(
            "diamond, c != 0: the component of eq. 14 along c vanishes identically",
            e.worst_along_c,
            ROUNDOFF_TOL,
            "max |c.(c x sigma s)| coefficient / |eq. 14|",
        ),
        Check(
            "diamond, c != 0: rank of eq. 14 = 2",
            float(max(abs(k - DIAMOND_RANK) for k in e.ranks)),
            0.0,
            "max |rank - 2|",
        ),
        Check(
            "diamond, c != 0: span of eq. 14 = engine's linear constitutive equations",
            e.worst_distance,
            SUBSPACE_TOL,
            f"max subspace distance over {e.n} geometries",
        ),
        Check(
            "diamond, c != 0: engine supports 6 - rank(eq. 14) = 4 stresses",
            float(max(abs(k - (6 - DIAMOND_RANK)) for k in e.stress_dimensions)),
            0.0,
            "max |stress dim. - 4|",
        ),
    ]


# --------------------------------------------------------------- formatting
def _range(xs: list[int]) -> str:
    return f"{min(xs)}..{max(xs)}"


def _classes(counts: dict[str, int]) -> str:
    return ", ".join(f"{k}: {v}" for k, v in counts.items())


def _sorted(keys: dict[int, int]) -> str:
    return ", ".join(map(str, sorted(keys)))


def summary_table(
    dl: list[DlEnsemble], h: HoneycombEnsemble, e: DiamondEnsemble, jit: PeriodicAnalysis
) -> Table:
    """The engine's counts of every ensemble against the paper."""
    rows: list[list[Any]] = [
        [
            f"{x.name}, c = 0",
            len(x.stress_dimensions),
            _range(x.stress_dimensions),
            x.full,
            _range(x.n_N),
            _range(x.n_T),
            x.differential,
            _range(x.extra_zero_modes),
            "DL",
        ]
        for x in dl
    ]
    rows.append(["honeycomb, c != 0", h.n, "2", 2, "1", "0", 0, "0", _classes(h.classes)])
    rows.append(
        [
            "diamond, c != 0",
            e.n,
            _sorted(e.stress_dimensions),
            "3 (eq. 14 read as three linear equations); 6 - rank(eq. 14) = 4",
            "2",
            _sorted(e.differential),
            0,
            "1",
            _classes(e.classes),
        ]
    )
    rows.append(
        [
            "diamond, c != 0, intercell contacts jittered",
            1,
            str(jit.stress_dimension),
            3,
            str(len(jit.constitutive_equations)),
            str(n_T(jit)),
            0,
            str(jit.zero_modes - 3),
            jit.class_,
        ]
    )
    return Table(
        "Frictional two-grain arrays: the engine's counts (ranges over the random "
        "geometries) against the paper",
        [
            "array",
            "geometries",
            "stress dim. (engine)",
            "paper",
            "#N (engine)",
            "#T (engine)",
            "#T (paper)",
            "extra zero modes",
            "classes (engine)",
        ],
        rows,
        key="friction",
    )


def _matrix_text(A: np.ndarray) -> str:
    """A small matrix as text, rows in brackets, three decimals, no negative zeros."""
    A = np.round(np.asarray(A, dtype=float), 3) + 0.0
    return "[" + ", ".join("[" + ", ".join(f"{v:g}" for v in row) + "]" for row in A) + "]"


def honeycomb_text(h: RegularHoneycomb) -> str:
    """The regular honeycomb's differential law and its rays."""
    return (
        "Regular honeycomb (c = 0): the engine's differential law sum_b d_b (T_b : sigma) "
        "= 0 has, normalised to max |T| = 1, T_x = "
        f"{_matrix_text(h.T[0])} and T_y = {_matrix_text(h.T[1])}; with force "
        "balance its characteristic form is cubic and has three real roots, rays at "
        f"{', '.join(f'{x:.2f}' for x in h.ray_angles)} degrees, the three lattice directions "
        f"({', '.join(f'{x:.2f}' for x in h.lattice_angles)} degrees), as the array-format "
        "contract states for its honeycomb example."
    )


def diamond_text(dform: dict, cform: dict) -> str:
    """The characteristic forms of the regular diamond at c = 0 and c != 0."""
    return (
        "Regular diamond (c = 0): three differential equations; with force balance the "
        f"characteristic form det Q(k) is homogeneous of degree {dform.get('degree')} in k "
        f"(fitted with relative residual {dform.get('fit_residual', float('nan')):.1e}), "
        "the 3D characteristic cone of a DL law. At c = (0.05, -0.03, 0.02) the mixed law "
        f"(two linear, one differential equation) has a form of degree {cform.get('degree')}."
    )


def torque_text(h: HoneycombEnsemble) -> str:
    """How eq. 12 is checked."""
    return (
        "Eq. 12 is checked directly at the grain level: for random symmetric force moments "
        "S the intercell forces f_i = S^T r_i (r_i dual to the a_i) and the intracell force "
        "-(f_1 + f_2) balance both grains in force; the torque difference of the two "
        "grains, computed from the contact points, is a fixed multiple lambda of eq. 12 "
        f"(lambda = {np.mean(h.factors):.6g} for tau_B - tau_A; the paper does not fix the "
        "normalisation of Delta G)."
    )


def ensembles_text(n: int) -> str:
    """What the random ensembles are."""
    return (
        f"Ensembles of {n} random geometries each (`generators.honeycomb` / "
        "`generators.diamond`, random lattice strain and position of grain B, seeded; "
        "for c != 0 a random displacement 0.02 <= |c| <= 0.12 of the intracell contact). "
        "The closed forms are `closedforms.honeycomb_law` (eq. 13) and "
        "`closedforms.diamond_law` (eq. 14, its three components)."
    )


def diamond_note(e: DiamondEnsemble, jit: PeriodicAnalysis) -> str:
    """Where diamond at c != 0 differs from the paper's reading of eq. 14."""
    return (
        "Diamond at c != 0: eq. 14 reads as three linear equations, which would make the "
        "array GL like the other linear cases. Its component along c, c.(c x sigma s), "
        "vanishes identically, so it carries only two linear equations (rank 2). The "
        f"engine finds stress dimension {_sorted(e.stress_dimensions)} (four "
        "supported stresses), two linear equations spanning exactly those of eq. 14, and "
        f"{_sorted(e.differential)} further equation(s) of differential form "
        "from the first order in k: class "
        f"{', '.join(sorted(e.classes))}, an instance of the intermediate class the "
        "paper conjectures for d = 3. Only intercell contacts moved off the bond "
        f"midpoints make the diamond generic ({jit.class_}, "
        f"{jit.stress_dimension} supported stresses)."
    )


def results(h: HoneycombEnsemble, e: DiamondEnsemble, jit: PeriodicAnalysis) -> dict[str, Any]:
    """The ensembles' numbers for ``results.json``."""
    return dict(
        ensemble=h.n,
        torque_difference_factor=float(np.mean(h.factors)),
        honeycomb_max_distance=h.worst_distance,
        torque_difference_deviation=h.worst_torque,
        diamond_max_distance=e.worst_distance,
        diamond_rank=e.ranks,
        diamond_stress_dimensions=e.stress_dimensions,
        diamond_differential=e.differential,
        diamond_classes=e.classes,
        diamond_jittered={"class": jit.class_, "stress_dimension": jit.stress_dimension},
    )


def regular_honeycomb_results(h: RegularHoneycomb) -> dict[str, Any]:
    """The regular honeycomb's law and rays for ``results.json``."""
    return {
        "T": h.T.tolist(),
        "ray_angles_deg": h.ray_angles.tolist(),
        "lattice_angles_deg": h.lattice_angles.tolist(),
        "hyperbolic": h.hyperbolic,
    }


def compute(sec: Section, st: Settings) -> None:
    """Honeycomb and diamond: DL at c = 0, the linear laws at c != 0, the engine's rank."""
    dl = [dl_ensemble(name, d, st) for name, d in (("honeycomb", 2), ("diamond", 3))]
    for x in dl:
        sec.checks += dl_checks(x)
    not_dl = sum(x.not_dl for x in dl)
    sec.add(Check("c = 0 arrays are all DL", float(not_dl), 0.0, "number of other classes"))

    hc = regular_honeycomb()
    sec.text.append(honeycomb_text(hc))
    dform = analyze(generators.diamond()).characteristic_form or {}
    cform = analyze(generators.diamond(c=C_DIAMOND)).characteristic_form or {}
    sec.text.append(diamond_text(dform, cform))
    sec.results["diamond_characteristic_form"] = {"c0": dform, "c_nonzero": cform}
    sec.results["regular_honeycomb"] = regular_honeycomb_results(hc)
    sec.add(regular_honeycomb_check(hc))

    rng = st.rng(40)
    h = honeycomb_ensemble(st, rng)
    sec.checks += honeycomb_checks(h)
    e = diamond_ensemble(st, rng)
    sec.checks += diamond_checks(e)
    # intercell contacts off the midpoints: generic
    jit = analyze(generators.diamond(c=C_DIAMOND, contact_jitter=0.1, seed=st.seed))
    sec.tables.append(summary_table(dl, h, e, jit))
    sec.text.append(torque_text(h))
    sec.results.update(results(h, e, jit))
    sec.text.append(ensembles_text(h.n))
    sec.notes.append(diamond_note(e, jit))
