"""2D frictionless aspherical grains on a triangular lattice: Tr(P.S) = 0 (eqs. 6-8).

The science is :func:`ensemble` (the closed form of ``closedforms`` against the
engine over random arrays, and the chirality of P) and :func:`fpa_special_case`
(the twist of the normals tuned until Tr P = 0); the ``*_checks`` functions make
the checks, the ``*_table`` functions and :func:`fpa_figure` the formatting, and
:func:`compute` fills the section.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import permutations
from typing import Any

import numpy as np
from scipy.optimize import brentq

from granstress.model import generators
from granstress.model.array import PeriodicArray
from granstress.periodic import closedforms
from granstress.periodic.analysis import PeriodicAnalysis, analyze
from granstress.plot import figures as plots
from granstress.report import figures as F
from granstress.report.core import Check, Figure, Section, Settings, Table, count_check
from granstress.report.sections.common import ROUNDOFF_TOL, SUBSPACE_TOL, dist, tally

PAPER = (
    "Section 3, frictionless aspherical grains on a triangular lattice: with lattice "
    "vectors a1 + a2 + a3 = 0 and normals rescaled to m1 + m2 + m3 = 0, 'the "
    "constitutive equation restricting the stress tensor can be written explicitly as "
    "Trace(P.S) = 0' (eq. 6) with the order parameter 'P = R.m2 R.a1 - R.m1 R.a2' "
    "(eq. 7), R a rotation by pi/2. 'The order parameter P is intrinsically chiral, "
    "with its sign sensitive to how we index contacts round the grain. If the isotropic "
    "part of P happens to vanish, then our constitutive equation reduces to Fixed "
    "Principal Axes (FPA)'; 'Trace P = m2.a1 - m1.a2 = 0' (eq. 8) is a special case."
)

#: Arrays of the ensemble shown in the samples table.
N_SAMPLES = 8
#: Range of the common twist of the normals searched for Tr P = 0 (rad).
TWIST_RANGE = 1.2
#: Detuning of the twist after which the array must be GL again (rad).
DETUNE = 0.05

_MIRROR = np.diag([1.0, -1.0])


# ------------------------------------------------------------------ science
def triangular_array(seed: int, twist: float = 0.0) -> PeriodicArray:
    """A random triangular array of the ensemble (distortion 0.3, tilt 0.6, jitter 0.1).

    Parameters
    ----------
    seed : int
        Seed of the geometry.
    twist : float
        Common twist of the contact normals (rad).

    Returns
    -------
    PeriodicArray
    """
    return generators.triangular(
        distortion=0.3, normal_tilt=0.6, point_jitter=0.1, twist=twist, seed=seed
    )


def perm_sign(p: tuple[int, ...]) -> int:
    """Sign (+1 or -1) of a permutation of ``range(len(p))``."""
    s = 1
    q = list(p)
    for i in range(len(q)):
        while q[i] != i:
            j = q[i]
            q[i], q[j] = q[j], q[i]
            s = -s
    return s


def isotropic_closed_form(P: np.ndarray) -> float:
    """Distance of the isotropic stress from the law Tr(P.sigma) = 0: |Tr P| / (sqrt2 |sym P|).

    Parameters
    ----------
    P : ndarray, shape (2, 2)
        Order parameter (eq. 7).

    Returns
    -------
    float
    """
    return abs(float(np.trace(P))) / (np.sqrt(2.0) * float(np.linalg.norm(0.5 * (P + P.T))))


@dataclass(frozen=True)
class ArrayComparison:
    """The closed form of one array against the engine.

    Attributes
    ----------
    seed : int
    subspace_distance : float
        Between span sym(P) and the engine's constitutive equation.
    eq6_residual : float
        max |Tr(P.sigma)| / (|P| |sigma|) over the engine's supported stresses.
    isotropic_residual : float
        The engine's.
    isotropic_closed : float
        :func:`isotropic_closed_form`.
    trace_over_norm : float
        Tr P / |P|.
    chirality : float
        ``closedforms.chirality``.
    class_ : str
        Engine's class.
    """

    seed: int
    subspace_distance: float
    eq6_residual: float
    isotropic_residual: float
    isotropic_closed: float
    trace_over_norm: float
    chirality: float
    class_: str


def compare(seed: int, arr: PeriodicArray, an: PeriodicAnalysis) -> ArrayComparison:
    """Compare eqs. 6-8 for ``arr`` with its analysis ``an``."""
    P = closedforms.triangular_order_parameter(arr)
    nP = float(np.linalg.norm(P))
    eq6 = 0.0
    for sig in an.allowed_stresses:
        eq6 = max(eq6, abs(float(np.trace(P @ sig))) / (nP * np.linalg.norm(sig)))
    return ArrayComparison(
        seed=seed,
        subspace_distance=dist(closedforms.triangular_law(arr), an.constitutive_equations),
        eq6_residual=eq6,
        isotropic_residual=an.isotropic_residual,
        isotropic_closed=isotropic_closed_form(P),
        trace_over_norm=float(np.trace(P)) / nP,
        chirality=closedforms.chirality(arr),
        class_=an.class_,
    )


@dataclass(frozen=True)
class Relabelling:
    """How P, the engine's law and the chirality respond to relabelling and mirroring.

    Attributes
    ----------
    sign_deviation : float
        max |P' - sign(perm) P| / |P| over the five non-trivial relabellings.
    odd_change : float
        min |P' - P| / |P| over the odd relabellings.
    engine_distance : float
        max subspace distance between the engine's laws of relabelled and original.
    mirror_sum : float
        |chi(mirror image) + chi|.
    """

    sign_deviation: float
    odd_change: float
    engine_distance: float
    mirror_sum: float


def relabel(arr: PeriodicArray, an: PeriodicAnalysis) -> Relabelling:
    """Relabel the three contacts of ``arr`` in every order and take its mirror image."""
    P = closedforms.triangular_order_parameter(arr)
    nP = float(np.linalg.norm(P))
    worst_perm = 0.0
    min_flip = np.inf
    worst_engine = 0.0
    for perm in permutations(range(3)):
        if perm == (0, 1, 2):
            continue
        rel = arr.permuted([0], list(perm))
        Pp = closedforms.triangular_order_parameter(rel)
        sgn = perm_sign(perm)
        worst_perm = max(worst_perm, float(np.linalg.norm(Pp - sgn * P)) / nP)
        if sgn < 0:
            min_flip = min(min_flip, float(np.linalg.norm(Pp - P)) / nP)
        worst_engine = max(
            worst_engine, dist(analyze(rel).constitutive_equations, an.constitutive_equations)
        )
    mir = arr.transformed(rotation=_MIRROR)
    mirror = abs(closedforms.chirality(mir) + closedforms.chirality(arr))
    return Relabelling(worst_perm, float(min_flip), worst_engine, mirror)


@dataclass
class TriangularEnsemble:
    """Eqs. 6-8 and the chirality of P over an ensemble of random arrays.

    Attributes
    ----------
    n : int
        Arrays.
    classes : dict of str to int
        Engine classes found.
    comparisons : list of ArrayComparison
        One per array.
    relabellings : list of Relabelling
        For the first arrays.
    """

    n: int
    classes: dict[str, int] = field(default_factory=dict)
    comparisons: list[ArrayComparison] = field(default_factory=list)
    relabellings: list[Relabelling] = field(default_factory=list)

    @property
    def worst_subspace(self) -> float:
        """max subspace distance between closed form and engine."""
        return max((c.subspace_distance for c in self.comparisons), default=0.0)

    @property
    def worst_eq6(self) -> float:
        """max relative Tr(P.sigma) on supported stresses."""
        return max((c.eq6_residual for c in self.comparisons), default=0.0)

    @property
    def worst_isotropic(self) -> float:
        """max |engine's isotropic residual - closed form|."""
        return max(
            (abs(c.isotropic_residual - c.isotropic_closed) for c in self.comparisons),
            default=0.0,
        )

    @property
    def min_trace(self) -> float:
        """min |Tr P| / |P|."""
        return min((abs(c.trace_over_norm) for c in self.comparisons), default=np.inf)

    @property
    def worst_sign(self) -> float:
        """max |P' - sgn P| / |P| over relabellings."""
        return max((r.sign_deviation for r in self.relabellings), default=0.0)

    @property
    def min_flip(self) -> float:
        """min |P' - P| / |P| over odd relabellings."""
        return min((r.odd_change for r in self.relabellings), default=np.inf)

    @property
    def worst_engine_relabelling(self) -> float:
        """max distance between the engine's laws of relabelled arrays."""
        return max((r.engine_distance for r in self.relabellings), default=0.0)

    @property
    def worst_mirror(self) -> float:
        """max |chi(mirror) + chi|."""
        return max((r.mirror_sum for r in self.relabellings), default=0.0)


def ensemble(st: Settings) -> TriangularEnsemble:
    """Compare the closed form with the engine on random triangular arrays.

    Parameters
    ----------
    st : Settings

    Returns
    -------
    TriangularEnsemble
    """
    n = st.n(20, 2000)
    n_relabel = st.n(5, 200)
    out = TriangularEnsemble(n)
    for i, seed in enumerate(st.seeds(10, n)):
        arr = triangular_array(seed)
        an = analyze(arr)
        tally(out.classes, an.class_)
        out.comparisons.append(compare(seed, arr, an))
        if i < n_relabel:
            out.relabellings.append(relabel(arr, an))
    return out


def _trace_ratio(seed: int, twist: float) -> float:
    """Tr P / |P| of the ensemble's array ``seed`` at a given twist."""
    P = closedforms.triangular_order_parameter(triangular_array(seed, twist))
    return float(np.trace(P) / np.linalg.norm(P))


def tune_twist(seed: int) -> float | str:
    """The twist nearest zero, within +-:data:`TWIST_RANGE`, where Tr P = 0.

    Parameters
    ----------
    seed : int
        Seed of the geometry.

    Returns
    -------
    float or str
        The twist (rad), or why there is none.
    """

    def tr(tw: float) -> float:
        return _trace_ratio(seed, tw)

    grid = np.linspace(-TWIST_RANGE, TWIST_RANGE, 49)
    vals = np.array([tr(t) for t in grid])
    idx = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)
    if len(idx) == 0:
        return "no root of Tr P in the twist range"
    for k in idx[np.argsort(np.abs(grid[idx]))]:
        # Tr P / |P| also changes sign where the orientation of the normal triangle
        # flips (a jump, not a root): keep only true roots
        cand = brentq(tr, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
        if abs(tr(cand)) < 1e-10:
            return float(cand)
    return "Tr P changes sign only by jumps here"


@dataclass(frozen=True)
class TunedArray:
    """The engine on one geometry at the twist where Tr P = 0, and detuned.

    Attributes
    ----------
    seed : int
    twist : float or None
        The tuned twist (rad); None when there is no root.
    trace_over_norm : float or None
        Tr P / |P| at the tuned twist.
    isotropic_residual : float or None
        The engine's, at the tuned twist.
    class_tuned, class_detuned : str
        The engine's classes at the twist and at twist + :data:`DETUNE`.
    reason : str
        Why there is no root (empty when there is one).
    """

    seed: int
    twist: float | None = None
    trace_over_norm: float | None = None
    isotropic_residual: float | None = None
    class_tuned: str = ""
    class_detuned: str = ""
    reason: str = ""

    @property
    def mismatches(self) -> int:
        """0, 1 or 2: the tuned array not FPA, the detuned one not GL."""
        return int(self.class_tuned != "FPA") + int(self.class_detuned != "GL")


@dataclass(frozen=True)
class TwistSweep:
    """Isotropic residual of one geometry over a range of twists around its root.

    Attributes
    ----------
    twist, engine, closed : ndarray, shape (n,)
        Twists (rad), the engine's residual and the closed form.
    root : float
        Twist where Tr P = 0.
    seed : int
    """

    twist: np.ndarray
    engine: np.ndarray
    closed: np.ndarray
    root: float
    seed: int


@dataclass(frozen=True)
class FpaCase:
    """The FPA special case over several geometries.

    Attributes
    ----------
    n : int
        Geometries tried.
    arrays : list of TunedArray
    sweep : TwistSweep or None
        Around the root of the first geometry, when it has one.
    """

    n: int
    arrays: list[TunedArray]
    sweep: TwistSweep | None

    @property
    def tuned(self) -> list[TunedArray]:
        """The geometries with a root."""
        return [a for a in self.arrays if a.twist is not None]

    @property
    def worst_isotropic(self) -> float:
        """max engine isotropic residual at the tuned twists."""
        return max((float(a.isotropic_residual) for a in self.tuned), default=0.0)

    @property
    def class_mismatches(self) -> int:
        """Number of engine classes that are not FPA at the root or not GL detuned."""
        return sum(a.mismatches for a in self.tuned)


def tuned_array(seed: int) -> TunedArray:
    """Tune the twist of geometry ``seed`` to Tr P = 0 and ask the engine there."""
    t0 = tune_twist(seed)
    if isinstance(t0, str):
        return TunedArray(seed, reason=t0)
    an0 = analyze(triangular_array(seed, t0))
    an1 = analyze(triangular_array(seed, t0 + DETUNE))
    return TunedArray(
        seed, t0, _trace_ratio(seed, t0), an0.isotropic_residual, an0.class_, an1.class_
    )


def twist_sweep(seed: int, root: float, n: int) -> TwistSweep:
    """The engine's and the closed-form isotropic residual within 0.6 rad of the root."""
    tws = np.linspace(root - 0.6, root + 0.6, n)
    eng, clo = [], []
    for tw in tws:
        a = triangular_array(seed, tw)
        P = closedforms.triangular_order_parameter(a)
        eng.append(analyze(a).isotropic_residual)
        clo.append(isotropic_closed_form(P))
    return TwistSweep(tws, np.array(eng), np.array(clo), root, seed)


def fpa_special_case(st: Settings) -> FpaCase:
    """Tune the common twist of the normals until Tr P = 0 on several geometries.

    Parameters
    ----------
    st : Settings

    Returns
    -------
    FpaCase
    """
    n = st.n(4, 40)
    arrays = [tuned_array(seed) for seed in st.seeds(11, n)]
    first = arrays[0]
    sweep = None
    if first.twist is not None:
        sweep = twist_sweep(first.seed, first.twist, st.n(25, 61))
    return FpaCase(n, arrays, sweep)


# ------------------------------------------------------------------- checks
def ensemble_checks(e: TriangularEnsemble) -> list[Check]:
    """Eqs. 6-8 and the chirality of P against the engine."""
    return [
        Check(
            "eq. 6-7: span of sym(P) = engine's constitutive equation",
            e.worst_subspace,
            SUBSPACE_TOL,
            f"max subspace distance over {e.n} arrays",
        ),
        Check(
            "eq. 6: Tr(P.sigma) = 0 on every supported stress",
            e.worst_eq6,
            ROUNDOFF_TOL,
            "max |Tr(P.sigma)| / (|P| |sigma|) over the engine's supported stresses",
        ),
        Check(
            "eq. 8: engine's isotropic residual = |Tr P| / (sqrt2 |sym P|)",
            e.worst_isotropic,
            ROUNDOFF_TOL,
            "max absolute difference over the ensemble",
        ),
        Check(
            "chirality: P -> sign(permutation) P under relabelling of the contacts",
            e.worst_sign,
            ROUNDOFF_TOL,
            "max |P' - sgn P| / |P| over the 5 non-trivial relabellings",
        ),
        Check(
            "chirality is a real sign flip: odd relabellings change P",
            max(0.0, 1.0 - e.min_flip),
            0.0,
            "1 - min |P' - P| / |P| over odd relabellings, clipped at 0 (|P'-P| = 2|P| ideally)",
        ),
        Check(
            "the engine's law does not depend on the labelling",
            e.worst_engine_relabelling,
            SUBSPACE_TOL,
            "max subspace distance between N of relabelled and original arrays",
        ),
        Check(
            "label-free chirality sign(a1 x a2) Tr P / |sym P| flips under a mirror image",
            e.worst_mirror,
            ROUNDOFF_TOL,
            "max |chi(mirror) + chi|",
        ),
    ]


def fpa_checks(f: FpaCase, min_trace: float) -> list[Check]:
    """The FPA special case: Tr P = 0 gives FPA, and random arrays are not there."""
    n_roots = len(f.tuned)
    return [
        Check(
            "Tr P = 0 (eq. 8) makes the engine support the isotropic stress (FPA)",
            f.worst_isotropic,
            1e-9,
            f"max engine isotropic residual at the tuned twist, {f.n} geometries",
        ),
        count_check(
            "Tr P = 0 reached by tuning the twist (geometries with a root)",
            min(n_roots, 1),
            1,
            f"{n_roots} of {f.n} geometries have a root of Tr P for |twist| <= {TWIST_RANGE:g} rad",
        ),
        Check(
            "engine class: FPA at Tr P = 0, GL once detuned",
            float(f.class_mismatches),
            0.0,
            "number of mismatches",
        ),
        Check(
            "FPA is a special case: no random array of the ensemble has Tr P = 0",
            0.0 if min_trace > 1e-9 else 1.0,
            0.0,
            f"min |Tr P|/|P| over the ensemble = {min_trace:.3g} (> 1e-9, i.e. not zero to "
            "round-off, passes)",
        ),
    ]


# --------------------------------------------------------------- formatting
def ensemble_results(e: TriangularEnsemble) -> dict[str, Any]:
    """The ensemble's numbers for ``results.json``."""
    return dict(
        ensemble=e.n,
        classes=e.classes,
        max_subspace_distance=e.worst_subspace,
        max_eq6_residual=e.worst_eq6,
        max_isotropic_mismatch=e.worst_isotropic,
        min_relative_trace_P=e.min_trace,
        max_relabelling_deviation=e.worst_sign,
        min_odd_relabelling_change=e.min_flip,
        max_engine_relabelling_distance=e.worst_engine_relabelling,
        max_mirror_chirality_sum=e.worst_mirror,
    )


def ensemble_text(e: TriangularEnsemble) -> str:
    """What the ensemble is."""
    return (
        f"Ensemble: {e.n} random triangular arrays (`generators.triangular`, distortion 0.3, "
        "normal tilt 0.6 rad, contact points jittered by 0.1, seeded). For each, the "
        "engine's constitutive equation N (the complement of the supported stresses) is "
        "compared with the closed form sym(P)/|sym(P)| of `closedforms.triangular_law`, "
        "and Tr(P.sigma) is evaluated on the engine's supported stresses. Engine classes "
        f"found: {', '.join(f'{k}: {v}' for k, v in sorted(e.classes.items()))}."
    )


def samples_table(e: TriangularEnsemble) -> Table:
    """The first arrays of the ensemble."""
    return Table(
        "First arrays of the ensemble: the closed form against the engine",
        [
            "seed",
            "Tr P / |P|",
            "isotropic residual (engine)",
            "|Tr P| / (sqrt2 |sym P|)",
            "subspace distance",
            "chirality",
            "class",
        ],
        [
            [
                c.seed,
                c.trace_over_norm,
                c.isotropic_residual,
                c.isotropic_closed,
                c.subspace_distance,
                c.chirality,
                c.class_,
            ]
            for c in e.comparisons[:N_SAMPLES]
        ],
        key="triangular_samples",
    )


def fpa_rows(f: FpaCase) -> list[list[Any]]:
    """Rows of the FPA table (also written to ``results.json``)."""
    rows: list[list[Any]] = []
    for a in f.arrays:
        if a.twist is None:
            rows.append([a.seed, None, None, None, a.reason])
        else:
            rows.append(
                [
                    a.seed,
                    a.twist,
                    a.trace_over_norm,
                    a.isotropic_residual,
                    f"{a.class_tuned}; twist + {DETUNE:g}: {a.class_detuned}",
                ]
            )
    return rows


def fpa_table(rows: list[list[Any]]) -> Table:
    """The FPA special case, one row per geometry."""
    return Table(
        "FPA special case: the common twist of the normals tuned (root finding on the "
        "closed form) until Tr P = 0, then the engine asked",
        ["seed", "twist (rad)", "Tr P / |P|", "isotropic residual (engine)", "engine class"],
        rows,
        key="fpa_tuned",
        shown=8,
    )


def fpa_figure(sweep: TwistSweep) -> Figure:
    """The isotropic residual against the twist, engine and closed form."""
    ax = plots.twist_residuals(sweep.twist, sweep.engine, sweep.closed, sweep.root, sweep.seed)
    return F.make(
        "triangular-fpa",
        "Distance of the isotropic stress from the engine's supported stresses "
        "(markers) and the closed form |Tr P|/(sqrt2 |sym P|) (line) as the normals "
        "are twisted together; it vanishes only at Tr P = 0 (FPA).",
        ax.figure,
    )


def compute(sec: Section, st: Settings) -> None:
    """Tr(P.S) = 0 against the engine, chirality of P, the FPA special case."""
    e = ensemble(st)
    sec.results.update(ensemble_results(e))
    sec.text.append(ensemble_text(e))
    sec.tables.append(samples_table(e))
    sec.checks += ensemble_checks(e)

    f = fpa_special_case(st)
    rows = fpa_rows(f)
    sec.tables.append(fpa_table(rows))
    sec.results["fpa_tuned"] = rows
    sec.checks += fpa_checks(f, e.min_trace)
    if f.sweep is not None:
        sec.figures.append(fpa_figure(f.sweep))
