"""Disordered arrays: does the class stay GL, and does the law self-average?

The paper ends with "Work on disordered arrays of rigid grains is in progress". A
disordered packing is a periodic array with a large cell of M grains, every
contact different. This section builds such cells as disordered supercells of the
triangular (frictionless aspherical), honeycomb (frictional, c != 0) and fcc
arrays (:func:`granstress.model.generators.disordered_supercell`, amplitude per
grain in primitive cell lengths), runs many realisations per cell size and
amplitude as one ensemble on a local Dask cluster (:mod:`granstress.ensembles`),
and measures: the class of every cell; how often the 2D law is elliptic (no rays);
the spread of the ray angles and of the law N against M, with bootstrap errors and
a fitted exponent (self-averaging is M^(-1/2)); and, per size, how far the spread
is from linear response in the amplitude, with the amplitude at which the linear
extrapolation reaches :data:`CROSSOVER_DEG` degrees.

The science is :func:`study` (the ensemble and its summary) and :func:`crossover`;
:func:`disorder_checks` makes the checks, the ``*_table`` functions and
:func:`figures` the formatting, :func:`findings` the plain statement of what was
found, and :func:`compute` fills the section. :data:`SIZES` holds the quick, the
default and the documented full study (``granstress ensemble run`` on
:func:`spec_text` of ``"full"``).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.ensembles import realisation as R
from granstress.ensembles.mechanism import PREDICTOR_NAMES
from granstress.ensembles.runner import default_workers, run
from granstress.ensembles.spec import parse_spec
from granstress.ensembles.statistics import MedianCI
from granstress.ensembles.store import Store
from granstress.ensembles.summary import (
    Fit,
    Group,
    LatticeSeries,
    Summary,
    fit_power_law,
    lattice_of,
    summarise,
)
from granstress.model import generators
from granstress.periodic.analysis import PeriodicAnalysis, analyze
from granstress.periodic.bloch import bloch_line
from granstress.report import figures as F
from granstress.report.core import Check, Figure, Section, Settings, Table, count_check, flag_check

PAPER = (
    "Abstract: 'The corresponding coefficients [of the constitutive equations] depend "
    "crucially upon geometrical disorder of the grain contacts.' Conclusion: 'Work on "
    "disordered arrays of rigid grains is in progress.' For a generic array at minimal "
    "coordination with M grains per cell, the k = 0 count leaves exactly d supported "
    "stresses (Section 2), so the law stays linear (GL) whatever the disorder; whether "
    "its coefficients self-average as M grows is the open question."
)

#: (lattice, generator, parameters of its primitive cells, the cells' seeds): every
#: lattice is studied on several primitive cells (fixed random geometries, one per
#: seed), each a family ``LATTICE-SEED`` of the ensemble.
LATTICES: tuple[tuple[str, str, dict[str, Any], tuple[int, ...]], ...] = (
    ("triangular", "triangular", {}, (2, 3, 4, 5)),
    ("honeycomb", "honeycomb", {"c": [0.2, -0.1]}, (3, 4, 5, 6)),
    ("fcc", "fcc", {}, (2, 3, 4, 5)),
)

#: Spread of the ray angles (degrees) that defines the crossover amplitude.
CROSSOVER_DEG = 10.0

#: Tolerance on stored against recomputed N entries and ray angles (another process
#: may use another number of BLAS threads).
REPRODUCE_TOL = 1e-9


@dataclass(frozen=True)
class StudySize:
    """Sizes of one study.

    Attributes
    ----------
    sizes_2d : tuple of int
        Supercells n x n of the 2D lattices (no multiples of 3: the K point).
    sizes_3d : tuple of int
        Supercells n x n x n of fcc (the study's fcc cells have no Bloch zero mode on
        the 4^3 grid, so even sizes are allowed).
    amplitudes_2d, amplitudes_3d : tuple of float
        Disorder amplitudes per grain, in primitive cell lengths.
    realisations : int
        Per primitive cell, cell size and amplitude.
    cells : int
        Primitive cells per lattice (the first seeds of :data:`LATTICES`).
    """

    sizes_2d: tuple[int, ...]
    sizes_3d: tuple[int, ...]
    amplitudes_2d: tuple[float, ...]
    amplitudes_3d: tuple[float, ...]
    realisations: int
    cells: int

    @property
    def amplitudes(self) -> tuple[float, ...]:
        """Every amplitude of the study, sorted."""
        return tuple(sorted(set(self.amplitudes_2d) | set(self.amplitudes_3d)))


#: The studies: ``quick`` (seconds; 2 cells, 4 realisations: for tests), ``default``
#: (the report: 4 cells per lattice, 24 realisations per point), ``full`` (documented,
#: ``--full``: M from 25 to 9800 grains in 2D, 27 to 729 in 3D, five amplitudes).
SIZES: dict[str, StudySize] = {
    "quick": StudySize((5, 7), (3,), (0.02, 0.1), (0.02,), 4, 2),
    "default": StudySize((5, 8), (3, 4), (0.02, 0.1), (0.005, 0.02), 24, 4),
    "full": StudySize(
        (5, 10, 20, 40, 70),
        (3, 5, 7, 9),
        (0.005, 0.01, 0.02, 0.05, 0.1),
        (0.005, 0.01, 0.02, 0.05, 0.1),
        24,
        4,
    ),
}


def size_of(st: Settings) -> str:
    """``"quick"``, ``"default"`` or ``"full"``, from the settings."""
    if st.quick:
        return "quick"
    return "full" if st.full else "default"


# ------------------------------------------------------------------ science
def spec_text(size: str | StudySize, seed: int = 2024) -> str:
    """The TOML spec of one study.

    Parameters
    ----------
    size : {"quick", "default", "full"} or StudySize
    seed : int
        The family seeds are ``seed + 1, seed + 2, ...``.

    Returns
    -------
    str
    """
    sz = SIZES[size] if isinstance(size, str) else size
    name = size if isinstance(size, str) else "custom"
    out = [f"# The disorder study of granstress reproduce, size {name!r}."]
    i = 0
    for lattice, gen, params, seeds in LATTICES:
        d = 3 if gen == "fcc" else 2
        sizes = sz.sizes_3d if d == 3 else sz.sizes_2d
        amplitudes = sz.amplitudes_3d if d == 3 else sz.amplitudes_2d
        cells = ", ".join("[" + ", ".join([str(n)] * d) + "]" for n in sizes)
        amps = ", ".join(repr(float(a)) for a in amplitudes)
        for cell_seed in seeds[: sz.cells]:
            i += 1
            par = ", ".join(f"{k} = {v}" for k, v in {**params, "seed": cell_seed}.items())
            out += [
                "",
                "[[family]]",
                f'name = "{lattice}-{cell_seed}"',
                'kind = "perturbed-supercell"',
                f'array = "{gen}"',
                f"array_params = {{ {par} }}",
                f"supercells = [{cells}]",
                f"amplitudes = [{amps}]",
                f"realisations = {sz.realisations}",
                f"seed = {seed + i}",
            ]
    return "\n".join(out) + "\n"


@dataclass
class Study:
    """The ensemble of one study and its summary.

    Attributes
    ----------
    size : str
    rows : list of dict
        The stored rows (timings included).
    summary : Summary
    workers : int
    seconds : float
    reproduced : float
        Largest difference between stored and recomputed N entries and ray angles
        (degrees) over the re-checked realisations.
    rechecked : int
    """

    size: str
    rows: list[dict[str, Any]]
    summary: Summary
    workers: int
    seconds: float
    reproduced: float
    rechecked: int


def _difference(a: dict[str, Any], b: dict[str, Any]) -> float:
    if a.get("class") != b.get("class") or len(a.get("N") or []) != len(b.get("N") or []):
        return float("inf")
    dn = np.max(np.abs(np.subtract(a["N"], b["N"]))) if a.get("N") else 0.0
    ra, rb = a.get("ray_angles_deg") or [], b.get("ray_angles_deg") or []
    if len(ra) != len(rb):
        return float("inf")
    dr = np.max(np.abs(((np.subtract(ra, rb) + 90.0) % 180.0) - 90.0)) if ra else 0.0
    return float(max(dn, dr))


def study(st: Settings, size: str | None = None, workers: int | None = None) -> Study:
    """Run the study on a local Dask cluster (a temporary store) and summarise it.

    Parameters
    ----------
    st : Settings
        Its seed seeds the families.
    size : str, optional
        Key of :data:`SIZES` (default from ``st.quick``).
    workers : int, optional
        Worker processes (default :func:`granstress.ensembles.runner.default_workers`).

    Returns
    -------
    Study
    """
    size = size or size_of(st)
    spec = parse_spec(spec_text(size, st.seed))
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="granstress-disorder-") as tmp:
        res = run(spec, tmp, workers=workers or default_workers(), progress=False)
        rows = Store(tmp).rows()
    seconds = time.perf_counter() - t0
    # recompute one realisation of each lattice here (a random one of its smallest cells,
    # so that the check stays cheap): the stored rows are a function of the spec alone
    by_id = {r["id"]: r for r in rows}
    rng = st.rng(90)
    pick = []
    for family in sorted({r["family"] for r in rows}):
        mine = [r for r in rows if r["family"] == family]
        small = min(r["grains"] or 0 for r in mine)
        ids = sorted(r["id"] for r in mine if (r["grains"] or 0) == small)
        pick.append(ids[int(rng.integers(len(ids)))])
    worst = 0.0
    for rid in pick:
        again = R.compute(R.find(spec, rid))
        again["params"] = by_id[rid]["params"]
        worst = max(worst, _difference(by_id[rid], again))
    return Study(size, rows, summarise(rows), res.workers, seconds, worst, len(pick))


@dataclass(frozen=True)
class Crossover:
    """Linear response in the amplitude, per lattice and cell size.

    Attributes
    ----------
    family : str
    size : int
        M.
    amplitudes : tuple of float
        The smallest and largest amplitude of the study.
    ratio, ratio_err : float or None
        ``(s(A_hi) / A_hi) / (s(A_lo) / A_lo)`` of the ray spreads s: 1 in linear
        response, and its error.
    amplitude_c, amplitude_c_err : float or None
        ``A_lo * CROSSOVER_DEG / s(A_lo)``: the amplitude at which the linearly
        extrapolated spread reaches :data:`CROSSOVER_DEG`, and its error.
    spread_hi : float or None
        The measured spread at ``A_hi`` (degrees).
    bracket : tuple of float or None
        The consecutive amplitudes between which the measured spread crosses
        :data:`CROSSOVER_DEG` (None when it does not within the study).
    """

    family: str
    size: int
    amplitudes: tuple[float, float]
    ratio: float | None
    ratio_err: float | None
    amplitude_c: float | None
    amplitude_c_err: float | None
    spread_hi: float | None
    bracket: tuple[float, float] | None = None


def crossover(summary: Summary) -> tuple[list[Crossover], list[Fit]]:
    """Per 2D lattice and size, the departure from linear response, and the fit of the
    crossover amplitude against M.

    Parameters
    ----------
    summary : Summary

    Returns
    -------
    list of Crossover
    list of Fit
        ``amplitude_c`` against M, one per lattice (``quantity`` is the family).
    """
    out: list[Crossover] = []
    fits: list[Fit] = []
    by: dict[tuple[str, int], dict[float, Group]] = {}
    for g in summary.groups:
        if "amplitude" in g.params and g.elliptic + g.hyperbolic:
            by.setdefault((g.family, g.size), {})[float(g.params["amplitude"])] = g
    for family in sorted({f for f, _ in by}):
        pts = []
        for (fam, M), gs in sorted(by.items()):
            if fam != family or len(gs) < 2:
                continue
            lo, hi = min(gs), max(gs)
            slo, shi = gs[lo].ray_spread_deg, gs[hi].ray_spread_deg
            elo, ehi = gs[lo].ray_spread_err_deg, gs[hi].ray_spread_err_deg
            ratio = ratio_err = ac = ac_err = None
            if slo and shi and elo is not None and ehi is not None and lo > 0:
                ratio = (shi / hi) / (slo / lo)
                ratio_err = ratio * float(np.hypot(elo / slo, ehi / shi))
                ac = lo * CROSSOVER_DEG / slo
                ac_err = ac * elo / slo
                pts.append((M, ac, ac_err))
            amps = sorted(gs)
            spreads = [gs[a].ray_spread_deg for a in amps]
            bracket = None
            for a0, a1, s0, s1 in zip(amps, amps[1:], spreads, spreads[1:], strict=False):
                if s0 is not None and s1 is not None and s0 < CROSSOVER_DEG <= s1:
                    bracket = (a0, a1)
                    break
            out.append(Crossover(family, M, (lo, hi), ratio, ratio_err, ac, ac_err, shi, bracket))
        if pts:
            fits.append(
                fit_power_law([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts], family)
            )
    return out, fits


@dataclass(frozen=True)
class Primitive:
    """The law of one primitive cell (the disorder-free reference of a family).

    Attributes
    ----------
    family : str
    class_ : str
    rays_deg : tuple of float
        2D ray angles (degrees), empty in 3D or for an elliptic law.
    """

    family: str
    class_: str
    rays_deg: tuple[float, ...]

    @property
    def separation_deg(self) -> float | None:
        """Angle between the two rays (degrees, at most 90), or None."""
        if len(self.rays_deg) != 2:
            return None
        d = abs(self.rays_deg[1] - self.rays_deg[0]) % 180.0
        return min(d, 180.0 - d)


def primitives(cells: int | None = None) -> list[Primitive]:
    """The class and rays of the primitive cells of the study (the first ``cells``
    seeds of every lattice; default all)."""
    out = []
    for lattice, gen, params, seeds in LATTICES:
        for seed in seeds[:cells]:
            an = analyze(generators.generate(gen, **{**params, "seed": seed}))
            ch = an.characteristics
            rays = tuple(float(a) for a in ch.angles_deg) if ch is not None else ()
            out.append(Primitive(f"{lattice}-{seed}", an.class_, rays))
    return out


@dataclass(frozen=True)
class Band:
    """The near-floppy band of one fcc primitive cell and its supercells.

    Attributes
    ----------
    family : str
    t : tuple of float
        Positions along q = t (1, 1, 1).
    values : tuple of float
        s_min(E(k)) of the primitive cell there (its own torque scale).
    supercells : tuple of int
        n of the perfect n x n x n supercells checked.
    supercell_smallest : tuple of float
        The smallest non-zero singular value of each supercell's E(0).
    band_minimum : tuple of float
        The band's minimum over the supercell's points q = (j/n)(1, 1, 1), torque rows
        scaled by 1/n as in the supercell: equal to ``supercell_smallest``.
    """

    family: str
    t: tuple[float, ...]
    values: tuple[float, ...]
    supercells: tuple[int, ...]
    supercell_smallest: tuple[float, ...]
    band_minimum: tuple[float, ...]

    @property
    def mismatch(self) -> float:
        """Largest relative difference between the supercells' value and the band's."""
        return max(
            (
                abs(a - b) / b
                for a, b in zip(self.supercell_smallest, self.band_minimum, strict=True)
            ),
            default=float("inf"),
        )


def band(sizes: tuple[int, ...] = (3, 4)) -> Band:
    """The body-diagonal band of the first fcc cell, linked to its perfect supercells."""
    lattice, gen, params, seeds = next(x for x in LATTICES if x[1] == "fcc")
    prim = generators.generate(gen, **{**params, "seed": seeds[0]})
    t = np.linspace(0.0, 1.0, 25)
    line = bloch_line(prim, t=t)
    sup, mins = [], []
    for n in sizes:
        an = PeriodicAnalysis(generators.disordered_supercell(prim, [n] * 3, 0.0, 0)).compute()
        sup.append(float(an.rank_decisions[0].smallest_kept))
        mins.append(float(bloch_line(prim, t=np.arange(1, n) / n, torque_scale=1.0 / n)
                          .singular_values.min()))  # fmt: skip
    return Band(
        f"{lattice}-{seeds[0]}",
        tuple(t.tolist()),
        tuple(line.singular_values.tolist()),
        tuple(sizes),
        tuple(sup),
        tuple(mins),
    )


# ------------------------------------------------------------------- checks
def disorder_checks(s: Study, b: Band | None = None) -> list[Check]:
    """What must hold of every disordered cell, and of the ensemble machinery.

    Parameters
    ----------
    s : Study
    b : Band, optional

    Returns
    -------
    list of Check
    """
    ok = [r for r in s.rows if r["error"] is None]
    failed = len(s.rows) - len(ok)
    off_square = max((abs(r["unknowns"] - r["equations"]) for r in ok), default=0)
    not_gl = sum(1 for r in ok if r["class"] != "GL" or r["stress_dimension"] != r["dimension"])
    unclear = sum(1 for r in ok if not r["rank_clear"])
    need = [g for g in s.summary.groups if g.hyperbolic > 1 or len(g.N_mean) and g.ok > 1]
    bad_err = sum(
        1
        for g in need
        for v, e in ((g.ray_spread_deg, g.ray_spread_err_deg), (g.N_spread, g.N_spread_err))
        if v is not None and (e is None or not np.isfinite(e))
    )
    angles = sum(
        1
        for g in s.summary.groups
        for sn in g.law_sines
        if len(sn) != len(g.params["supercell"]) * (len(g.params["supercell"]) - 1) // 2
    ) + sum(g.ok - len(g.law_sines) for g in s.summary.groups)
    out = [
        count_check("every realisation computed", failed, 0, f"{len(s.rows)} realisations"),
        count_check(
            "every disordered cell at minimal coordination (unknowns = equations)",
            off_square,
            0,
            "max |unknowns - equations|",
        ),
        count_check(
            "every disordered cell is GL (stress dimension d)",
            not_gl,
            0,
            "realisations of another class, over every lattice, cell, size and amplitude",
        ),
        count_check(
            "every rank decision had a clear singular-value gap",
            unclear,
            0,
            "realisations with a gap ratio below 1/sqrt(rtol)",
        ),
        Check(
            "stored rows are reproduced by recomputing them in this process",
            s.reproduced,
            REPRODUCE_TOL,
            f"max |N| and ray-angle (deg) difference over {s.rechecked} realisations",
        ),
        flag_check(
            "every rms spread has a finite bootstrap error",
            bad_err == 0,
            f"{bad_err} spreads without one",
        ),
        count_check(
            "every realisation has all d(d-1)/2 principal angles to its mean law",
            angles,
            0,
            "realisations with another number of angles",
        ),
    ]
    if b is not None:
        out.append(
            Check(
                "the supercells' smallest singular value is the primitive cell's band",
                b.mismatch,
                1e-8,
                f"relative difference, {b.family}, perfect n^3 supercells n = "
                f"{', '.join(map(str, b.supercells))} against q = (j/n)(1, 1, 1)",
            )
        )
    return out


# --------------------------------------------------------------- formatting
def _pm(v: float | None, e: float | None, fmt: str = ".3g") -> str:
    if v is None:
        return "-"
    return f"{v:{fmt}}" if e is None else f"{v:{fmt}} ± {e:.2g}"


def _ci(m: MedianCI | None, fmt: str = ".3g") -> str:
    if m is None:
        return "-"
    return f"{m.median:{fmt}} [{m.lo:{fmt}}, {m.hi:{fmt}}]"


def groups_table(s: Study) -> Table:
    """One row per primitive cell, amplitude and cell size."""
    rows = []
    for g in sorted(s.summary.groups, key=lambda g: (g.family, g.params["amplitude"], g.size)):
        rows.append(
            [
                g.family,
                g.params["amplitude"],
                "x".join(map(str, g.params["supercell"])),
                g.size,
                g.ok,
                ", ".join(f"{k} {v}" for k, v in g.classes.items()),
                f"{g.elliptic}/{g.elliptic + g.hyperbolic}" if g.hyperbolic + g.elliptic else "-",
                _ci(g.ray_median),
                _ci(g.N_median),
                ", ".join(f"{x:.3g}" for x in g.N_angles_rms) or "-",
                _pm(g.N_spread, g.N_spread_err),
            ]
        )
    return Table(
        "Disordered supercells, per primitive cell: classes, elliptic 2D laws, the median "
        "over realisations of the worse ray's deviation (degrees) and of the sine of the "
        "largest principal angle to the mean law, each with its order-statistic interval "
        "(68 %, distribution-free); the rms sine of every principal angle; the rms sine of "
        "the largest with its bootstrap standard error (descriptive)",
        [
            "cell",
            "amplitude",
            "supercell",
            "M",
            "realisations",
            "classes",
            "elliptic",
            "ray median (deg)",
            "N median",
            "rms sines (all angles)",
            "rms N spread",
        ],
        rows,
        key="disorder",
    )


def verdict(fit: Fit) -> str:
    """Whether a fitted exponent is consistent (within 2 sigma) with -1/2, with 0, both."""
    return fit.verdict


def _short(v: str) -> str:
    return v.split(" (")[0]


def _cell_verdicts(ls: LatticeSeries, sep: str) -> str:
    """Each cell's own verdict (N, and rays in 2D)."""
    out = []
    for c, v in ls.per_cell.items():
        rays = f" / {_short(v['rays'])}" if "rays" in v else ""
        out.append(f"{c}{sep}{_short(v['N'])}{rays}")
    return "; ".join(out)


def _exp(fit: Fit) -> str:
    return _pm(fit.exponent, fit.exponent_err, ".2f")


def scaling_table(s: Study) -> Table:
    """Per lattice and amplitude, pooled over its cells: the exponents of the median
    spreads, their split-half verdicts, and each cell's own verdict."""
    rows = []
    for ls in s.summary.lattices:
        per = _cell_verdicts(ls, ": ")
        rows.append(
            [
                ls.lattice,
                ls.fixed.get("amplitude"),
                len(ls.cells),
                ", ".join(map(str, ls.sizes)),
                ", ".join(map(str, ls.realisations)),
                _exp(ls.ray_median.fit) if ls.ray_median else "-",
                ls.ray_median.verdict if ls.ray_median else "no rays (3D)",
                _exp(ls.law_median.fit),
                ls.law_median.verdict,
                "yes" if ls.cells_agree else "no",
                per,
            ]
        )
    return Table(
        "Spread against cell size, over the primitive cells of each lattice: exponent b of "
        "median ~ M^b (weighted log-log fit, errors from the medians' intervals, scaled by "
        "sqrt(chi2/dof) when above 1); the verdict (-1/2 self-averaging, 0 none, within 2 "
        "sigma) is 'undetermined' when the two halves of the sample (even and odd "
        "realisations) disagree; then whether every cell alone reaches it (N / rays)",
        [
            "lattice",
            "amplitude",
            "cells",
            "M",
            "realisations",
            "b (rays)",
            "rays",
            "b (N)",
            "N",
            "cells agree",
            "per cell (N / rays)",
        ],
        rows,
        key="disorder_scaling",
    )


def angles_table(s: Study) -> Table:
    """Every principal angle to the mean law, pooled over cells, per size."""
    rows = []
    for ls in s.summary.lattices:
        for M, n, angles in zip(ls.sizes, ls.realisations, ls.angle_medians, strict=True):
            rows.append(
                [ls.lattice, ls.fixed.get("amplitude"), M, n, "; ".join(_ci(m) for m in angles)]
            )
    return Table(
        "Every principal angle between a realisation's law and its cell's mean law "
        "(d(d-1)/2: one in 2D, three in 3D): the median sine of each, largest first, with "
        "its 68 % order-statistic interval, pooled over the lattice's primitive cells",
        ["lattice", "amplitude", "M", "realisations", "median sines (largest first)"],
        rows,
        key="disorder_angles",
    )


def mechanism_table(s: Study) -> Table:
    """Spearman correlations of each mechanism with the rotation, per lattice."""
    rows = []
    by: dict[tuple[str, Any], dict[str, Any]] = {}
    for c in s.summary.correlations:
        by.setdefault((c.lattice, c.amplitude), {})[c.result.predictor] = c.result
    for (lattice, amp), res in sorted(by.items(), key=lambda x: (x[0][0], x[0][1] or -1)):
        row: list[Any] = [lattice, "all" if amp is None else amp]
        for p in PREDICTOR_NAMES:
            r = res.get(p)
            row.append(
                "-" if r is None or r.rho is None else f"{r.rho:+.2f} (p={r.p_value:.1g}, n={r.n})"
            )
        rows.append(row)
    return Table(
        "Which mechanism goes with the rotation: Spearman's rank correlation (p-value, "
        "pairs) of the sine of the largest principal angle to the mean law with the "
        "smallest non-zero singular value of E(0), the smallest relative singular value of "
        "the Love-Weber map on the self-stresses, and the law's sensitivity (norm of dP_N/dn, "
        "cells of at most 800 unknowns), per realisation, pooled over cells and sizes",
        ["lattice", "amplitude", *PREDICTOR_NAMES.values()],
        rows,
        key="disorder_mechanism",
    )


def crossover_table(cs: list[Crossover], fits: list[Fit]) -> Table:
    """Linear response in the amplitude, per 2D primitive cell and size."""
    fit_of = {f.quantity: f for f in fits}
    rows = [
        [
            c.family,
            c.size,
            f"{c.amplitudes[0]:g} -> {c.amplitudes[1]:g}",
            _pm(c.ratio, c.ratio_err, ".2f"),
            _pm(c.spread_hi, None),
            _pm(c.amplitude_c, c.amplitude_c_err, ".3f"),
            f"{c.bracket[0]:g} - {c.bracket[1]:g}" if c.bracket else "not within the study",
            _pm(fit_of[c.family].exponent, fit_of[c.family].exponent_err, ".2f")
            if c.family in fit_of
            else "-",
        ]
        for c in cs
    ]
    return Table(
        "Crossover: (rms ray spread/amplitude at the largest amplitude) over (the same at "
        "the smallest), 1 in linear response; and the amplitude A_c at which the linear "
        f"extrapolation of the small-amplitude spread reaches {CROSSOVER_DEG:g} degrees, the "
        "consecutive amplitudes between which the measured spread crosses it, and the "
        "exponent of A_c against M (+1/2 if the small-amplitude spread self-averages)",
        [
            "cell",
            "M",
            "amplitudes",
            "ratio",
            "spread at A_hi (deg)",
            "A_c (extrapolated)",
            "measured crossing",
            "A_c ~ M^",
        ],
        rows,
        key="disorder_crossover",
    )


def _spread_figure(lattices: list[LatticeSeries], which: str, label: str):
    from granstress.plot.figures import new_figure

    fig = new_figure()
    ax = fig.add_subplot()
    for ls in lattices:
        rf = ls.ray_median if which == "rays" else ls.law_median
        if rf is None or not rf.fit.sizes:
            continue
        M = np.array(rf.fit.sizes)
        y = np.array(rf.fit.values)
        e = np.array(rf.fit.errors)
        lo = y * (1 - np.exp(-e / y))
        hi = y * (np.exp(e / y) - 1)
        name = f"{ls.lattice}, A = {ls.fixed.get('amplitude'):g}"
        line = ax.errorbar(M, y, yerr=[lo, hi], marker="o", capsize=3, label=name)
        if rf.fit.exponent is not None:
            xs = np.geomspace(M.min(), M.max(), 20)
            ax.plot(xs, rf.fit.prefactor * xs**rf.fit.exponent, ls="--",
                    color=line[0].get_color(), lw=0.8)  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("grains per cell M")
    ax.set_ylabel(label)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    return fig


def _mechanism_figure(s: Study):
    from granstress.plot.figures import new_figure

    fig = new_figure(4.0 * len(PREDICTOR_NAMES), 3.6)
    axes = fig.subplots(1, len(PREDICTOR_NAMES))
    amps = sorted({g.params["amplitude"] for g in s.summary.groups})
    for ax, (p, name) in zip(np.atleast_1d(axes), PREDICTOR_NAMES.items(), strict=True):
        for lattice in sorted({lattice_of(g.family) for g in s.summary.groups}):
            for amp in amps:
                gs = [
                    g
                    for g in s.summary.groups
                    if lattice_of(g.family) == lattice and g.params["amplitude"] == amp
                ]
                x = [v for g in gs for v in g.mechanism.get(p, [])]
                y = [sn[0] for g in gs for sn in g.law_sines]
                xy = [(a, b) for a, b in zip(x, y, strict=True) if a is not None and a > 0]
                if xy:
                    ax.scatter(*zip(*xy, strict=True), s=6, alpha=0.6,
                               label=f"{lattice}, A = {amp:g}")  # fmt: skip
        ax.set_xscale("log")
        ax.set_xlabel(name)
        ax.set_ylabel("sine of the largest angle to the mean law")
    np.atleast_1d(axes)[0].legend(fontsize=6)
    return fig


def _band_figure(b: Band):
    from granstress.plot.figures import new_figure

    fig = new_figure()
    ax = fig.add_subplot()
    ax.plot(b.t, b.values, marker=".", label=f"{b.family} primitive cell, s_min(E(k))")
    for n, v in zip(b.supercells, b.supercell_smallest, strict=True):
        ax.axhline(n * v, ls=":", lw=0.8)
        ax.annotate(f"{n}^3 supercell x {n}", (0.5, n * v), fontsize=7)
    ax.set_yscale("log")
    ax.set_xlabel("q = t (1, 1, 1)")
    ax.set_ylabel("smallest singular value")
    ax.legend(fontsize=7)
    return fig


def figures(s: Study, b: Band | None = None) -> list[Figure]:
    """The median spreads against M (pooled over cells), the mechanism, the band."""
    two_d = [x for x in s.summary.lattices if x.ray_median is not None]
    out = [
        F.make(
            "disorder-rays",
            "Median over realisations of the worse ray's deviation (degrees) of disordered "
            "2D cells against the grains per cell M, pooled over four primitive cells per "
            "lattice, per amplitude (68 % order-statistic intervals; dashed: fitted power law)",
            _spread_figure(two_d, "rays", "median ray deviation (degrees)"),
        ),
        F.make(
            "disorder-law",
            "Median sine of the largest principal angle between a realisation's law N and its "
            "cell's mean law, against M, per lattice and amplitude (pooled over cells)",
            _spread_figure(s.summary.lattices, "law", "median sine of the largest angle"),
        ),
        F.make(
            "disorder-mechanism",
            "Per realisation: the rotation of the law (sine of its largest principal angle to "
            "the mean law) against the three candidate mechanisms",
            _mechanism_figure(s),
        ),
    ]
    if b is not None:
        out.append(
            F.make(
                "disorder-band",
                "The near-floppy band of the fcc primitive cell: s_min(E(k)) along "
                "q = t (1, 1, 1), flat; dotted: n times the smallest non-zero singular value "
                "of the perfect n^3 supercells (their torque rows are n times smaller)",
                _band_figure(b),
            )
        )
    return out


def _corr(s: Study, lattice: str, amp: Any, p: str):
    for c in s.summary.correlations:
        if c.lattice == lattice and c.amplitude == amp and c.result.predictor == p:
            return c.result
    return None


def findings(
    s: Study,
    cs: list[Crossover],
    fits: list[Fit],
    prim: list[Primitive] | None = None,
    b: Band | None = None,
) -> list[str]:
    """The plain statement of what was found, from the numbers."""
    ok = [r for r in s.rows if r["error"] is None]
    classes = sorted({r["class"] for r in ok})
    cells = sorted({r["family"] for r in ok})
    out = [
        f"Class: {len(ok)} disordered cells of {len(LATTICES)} lattices on {len(cells)} "
        f"primitive cells (M = {min(r['grains'] for r in ok)} to "
        f"{max(r['grains'] for r in ok)} grains) are {', '.join(classes)}: "
        + (
            "the class stays GL at every size and amplitude studied."
            if classes == ["GL"]
            else "not every cell is GL."
        )
    ]
    if prim:
        parts = []
        for p in prim:
            if p.separation_deg is None:
                parts.append(f"{p.family} {p.class_} (no rays)")
            else:
                parts.append(f"{p.family} {p.class_}, rays {p.separation_deg:.1f} deg apart")
        out.append(
            "Primitive cells (no disorder): " + "; ".join(parts) + ". Two rays close "
            "together are near the parabolic boundary, beyond which a small change of N "
            "makes the law elliptic."
        )
    ell = []
    for se in s.summary.series:
        if lattice_of(se.family) == "fcc":
            continue
        fr = [f"{g.elliptic}/{g.elliptic + g.hyperbolic}" for g in se.groups]
        ell.append(f"{se.family} at {se.fixed['amplitude']:g}: {', '.join(fr)}")
    if ell:
        out.append("Elliptic 2D laws (no rays), by increasing M: " + "; ".join(ell) + ".")
    sc = []
    for ls in s.summary.lattices:
        rays = (
            f"rays b = {_exp(ls.ray_median.fit)} ({ls.ray_median.verdict}), "
            if ls.ray_median
            else ""
        )
        cells_say = (
            "every cell alone agrees"
            if ls.cells_agree
            else "the cells differ: " + _cell_verdicts(ls, " ")
        )
        sc.append(
            f"{ls.lattice} at amplitude {ls.fixed['amplitude']:g} ({len(ls.cells)} cells, "
            f"{min(ls.realisations)}-{max(ls.realisations)} realisations per size): {rays}"
            f"N b = {_exp(ls.law_median.fit)} ({ls.law_median.verdict}); {cells_say}"
        )
    out.append("Median spread ~ M^b, over the primitive cells: " + "; ".join(sc) + ".")
    ang = []
    for ls in s.summary.lattices:
        if ls.angle_medians and len(ls.angle_medians[-1]) > 1:
            ang.append(
                f"{ls.lattice} at {ls.fixed['amplitude']:g}, M = {ls.sizes[-1]}: "
                + ", ".join(f"{m.median:.3g}" for m in ls.angle_medians[-1])
            )
    if ang:
        out.append(
            "Principal angles to the mean law (median sines, largest first): "
            + "; ".join(ang)
            + ". Where the first is much larger than the others, one direction of the law "
            "rotates rather than the whole law being randomised."
        )
    mech = []
    for lattice in sorted({c.lattice for c in s.summary.correlations}):
        parts = []
        for p, name in PREDICTOR_NAMES.items():
            r = _corr(s, lattice, None, p)
            if r is not None and r.rho is not None:
                parts.append(f"{name} rho = {r.rho:+.2f} (p = {r.p_value:.1g}, n = {r.n})")
        if parts:
            mech.append(f"{lattice}: " + ", ".join(parts))
    if mech:
        out.append(
            "Mechanism (Spearman rank correlation with the sine of the largest angle, all "
            "amplitudes and sizes pooled; per amplitude in the table): " + "; ".join(mech) + "."
        )
    if b is not None:
        flat = max(b.values[1:-1]) / min(b.values[1:-1])
        out.append(
            f"Near-floppy band: the {b.family} primitive cell has s_min(E(k)) = "
            f"{min(b.values[1:-1]):.3g} to {max(b.values[1:-1]):.3g} along q = t (1, 1, 1) "
            f"(flat to a factor {flat:.3f}), against {b.values[0]:.3g} at k = 0 beyond the "
            "translations; its perfect n^3 supercells have their smallest non-zero singular "
            "value exactly at the band's points q = (j/n)(1, 1, 1): "
            + ", ".join(
                f"{v:.3g} (n = {n})"
                for n, v in zip(b.supercells, b.supercell_smallest, strict=True)
            )
            + ", i.e. the band value divided by n, since their torque rows are divided by a "
            "length n times the cell's (check above)."
        )
    lin = [f"{c.family} M={c.size}: {_pm(c.ratio, c.ratio_err, '.2f')}" for c in cs if c.ratio]
    if lin:
        out.append(
            "Linear response in the amplitude (ratio of rms ray spread per amplitude, 1 in "
            "linear response): " + "; ".join(lin) + "."
        )
    size = SIZES[s.size]
    out.append(
        f"Study size {s.size!r}: {size.cells} primitive cells per lattice, "
        f"{size.realisations} realisations per point, {len(s.rows)} cells on "
        f"{s.workers} Dask workers in {s.seconds:.1f} s. The larger study of docs/ensembles.md "
        "(`granstress ensemble run docs/disorder-study.toml`) and the full one "
        "(`granstress reproduce --full`, docs/disorder-full.toml) reach larger cells."
    )
    return out


TEXT = (
    "Each lattice is studied on several primitive cells (fixed random geometries, one per "
    "seed). Each primitive cell is repeated on n x n (n x n x n) supercells and every grain "
    "centre, contact point and normal of the big cell is moved independently (`granstress "
    "lattice NAME --seed SEED --supercell ... --disorder A --disorder-seed S`): by up to A "
    "primitive cell lengths per coordinate, normals by about A radians. Every realisation "
    "is one task of a `granstress ensemble` run on a local Dask cluster; the statistics "
    "are those of `granstress ensemble summary`. Per realisation: every principal angle "
    "between its law and its cell's mean law, and three candidate mechanisms of the "
    "rotation (the smallest non-zero singular value of E(0), the smallest relative "
    "singular value of the Love-Weber map on the self-stresses, and the norm of the "
    "derivative of the law with respect to the normals, exact, checked against finite "
    "differences in the tests). The spreads are medians over realisations with "
    "distribution-free order-statistic intervals (valid for the heavy-tailed, bimodal "
    "spreads found here, where a bootstrap over a few realisations is not); every verdict "
    "on an exponent is checked on the two halves of the sample. Nothing is tuned: the "
    "findings below are whatever the numbers are."
)


def compute(sec: Section, st: Settings) -> None:
    """Run the study, check it, tabulate and plot it, and state what was found."""
    s = study(st)
    cs, fits = crossover(s.summary)
    prim = primitives(SIZES[s.size].cells)
    b = band((3,) if s.size == "quick" else (3, 4))
    sec.text.append(TEXT)
    sec.checks += disorder_checks(s, b)
    sec.tables += [
        groups_table(s),
        scaling_table(s),
        angles_table(s),
        mechanism_table(s),
        crossover_table(cs, fits),
    ]
    sec.figures += figures(s, b)
    sec.findings += findings(s, cs, fits, prim, b)
    not_gl = sorted({r["class"] for r in s.rows if r["error"] is None} - {"GL"})
    if not_gl:
        sec.notes.append(
            "The paper's count leaves d supported stresses (GL) for a generic array at "
            f"minimal coordination; some disordered cells here are {', '.join(not_gl)}."
        )
    size = SIZES[s.size]
    sec.results["size"] = s.size
    sec.results["study"] = {
        "lattices": [x[0] for x in LATTICES],
        "cells": size.cells,
        "sizes_2d": list(size.sizes_2d),
        "sizes_3d": list(size.sizes_3d),
        "amplitudes_2d": list(size.amplitudes_2d),
        "amplitudes_3d": list(size.amplitudes_3d),
        "realisations": size.realisations,
        "workers": s.workers,
        "seconds": s.seconds,
    }
    sec.results.update(s.summary.to_dict())
    sec.results["crossover"] = [
        {
            "family": c.family,
            "size": c.size,
            "amplitudes": list(c.amplitudes),
            "ratio": c.ratio,
            "ratio_err": c.ratio_err,
            "amplitude_c": c.amplitude_c,
            "amplitude_c_err": c.amplitude_c_err,
            "bracket": list(c.bracket) if c.bracket else None,
        }
        for c in cs
    ]
    sec.results["crossover_fits"] = [f.to_dict() for f in fits]
    sec.results["primitive"] = [
        {"family": p.family, "class": p.class_, "rays_deg": list(p.rays_deg)} for p in prim
    ]
    sec.results["band"] = {
        "family": b.family,
        "t": list(b.t),
        "smallest_singular_values": list(b.values),
        "supercells": list(b.supercells),
        "supercell_smallest": list(b.supercell_smallest),
        "band_minimum": list(b.band_minimum),
    }


__all__ = [
    "LATTICES",
    "SIZES",
    "Band",
    "Crossover",
    "Primitive",
    "Study",
    "StudySize",
    "band",
    "compute",
    "crossover",
    "disorder_checks",
    "findings",
    "primitives",
    "spec_text",
    "study",
]
