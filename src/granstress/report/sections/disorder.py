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
from granstress.ensembles.runner import default_workers, run
from granstress.ensembles.spec import parse_spec
from granstress.ensembles.store import Store
from granstress.ensembles.summary import Fit, Group, Summary, fit_power_law, summarise
from granstress.model import generators
from granstress.periodic.analysis import analyze
from granstress.plot.ensembles import plot as plot_spread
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

#: (family, generator, parameters of the primitive cell) of the study.
LATTICES: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("triangular", "triangular", {"seed": 2}),
    ("honeycomb", "honeycomb", {"c": [0.2, -0.1], "seed": 3}),
    ("fcc", "fcc", {"seed": 2}),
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
        Supercells n x n x n of fcc (odd: the X and L points).
    amplitudes : tuple of float
        Disorder amplitudes per grain, in primitive cell lengths.
    realisations : int
        Per cell size and amplitude.
    """

    sizes_2d: tuple[int, ...]
    sizes_3d: tuple[int, ...]
    amplitudes: tuple[float, ...]
    realisations: int


#: The studies: ``quick`` (seconds), ``default`` (the report), ``full`` (documented:
#: M from 25 to 9800 grains in 2D, 27 to 3375 in 3D, five amplitudes, 24 realisations;
#: hours on two cores).
SIZES: dict[str, StudySize] = {
    "quick": StudySize((5, 7), (3,), (0.02, 0.1), 4),
    "default": StudySize((5, 11, 29), (3, 5), (0.005, 0.02, 0.1), 6),
    "full": StudySize((5, 10, 20, 40, 70), (3, 5, 9, 15), (0.005, 0.01, 0.02, 0.05, 0.1), 24),
}


def size_of(st: Settings) -> str:
    """``"quick"``, ``"default"`` or ``"full"``, from the settings."""
    if st.quick:
        return "quick"
    return "full" if st.full else "default"


# ------------------------------------------------------------------ science
def spec_text(size: str, seed: int = 2024) -> str:
    """The TOML spec of one study.

    Parameters
    ----------
    size : {"quick", "default", "full"}
    seed : int
        The family seeds are ``seed + 1, seed + 2, ...``.

    Returns
    -------
    str
    """
    sz = SIZES[size]
    out = [f"# The disorder study of granstress reproduce, size {size!r}."]
    for i, (family, gen, params) in enumerate(LATTICES):
        d = 3 if gen == "fcc" else 2
        sizes = sz.sizes_3d if d == 3 else sz.sizes_2d
        cells = ", ".join("[" + ", ".join([str(n)] * d) + "]" for n in sizes)
        par = ", ".join(f"{k} = {v}" for k, v in params.items())
        amps = ", ".join(repr(float(a)) for a in sz.amplitudes)
        out += [
            "",
            "[[family]]",
            f'name = "{family}"',
            'kind = "perturbed-supercell"',
            f'array = "{gen}"',
            f"array_params = {{ {par} }}",
            f"supercells = [{cells}]",
            f"amplitudes = [{amps}]",
            f"realisations = {sz.realisations}",
            f"seed = {seed + i + 1}",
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
    """The law of a lattice's primitive cell (the disorder-free reference).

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


def primitives() -> list[Primitive]:
    """The class and rays of every lattice's primitive cell."""
    out = []
    for family, gen, params in LATTICES:
        an = analyze(generators.generate(gen, **params))
        ch = an.characteristics
        rays = tuple(float(a) for a in ch.angles_deg) if ch is not None else ()
        out.append(Primitive(family, an.class_, rays))
    return out


# ------------------------------------------------------------------- checks
def disorder_checks(s: Study) -> list[Check]:
    """What must hold of every disordered cell, and of the ensemble machinery.

    Parameters
    ----------
    s : Study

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
    return [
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
            "realisations of another class, over every lattice, size and amplitude",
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
            "every spread has a finite bootstrap error",
            bad_err == 0,
            f"{bad_err} spreads without one",
        ),
    ]


# --------------------------------------------------------------- formatting
def _pm(v: float | None, e: float | None, fmt: str = ".3g") -> str:
    if v is None:
        return "-"
    return f"{v:{fmt}}" if e is None else f"{v:{fmt}} ± {e:.2g}"


def groups_table(s: Study) -> Table:
    """One row per lattice, amplitude and cell size."""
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
                ", ".join(f"{a:.1f}" for a in g.ray_mean_deg) or "-",
                _pm(g.ray_spread_deg, g.ray_spread_err_deg),
                _pm(g.N_spread, g.N_spread_err),
            ]
        )
    return Table(
        "Disordered supercells: classes, elliptic 2D laws and the spreads of the ray angles "
        "(degrees) and of N (rms sine of the angle to the mean law), with bootstrap errors",
        [
            "lattice",
            "amplitude",
            "supercell",
            "M",
            "realisations",
            "classes",
            "elliptic",
            "mean rays (deg)",
            "ray spread (deg)",
            "N spread",
        ],
        rows,
        key="disorder",
    )


def verdict(fit: Fit) -> str:
    """Whether a fitted exponent is consistent (within 2 sigma) with -1/2, with 0, both."""
    if fit.exponent is None or fit.exponent_err is None:
        return "no fit"
    half = abs(fit.exponent + 0.5) <= 2 * fit.exponent_err
    zero = abs(fit.exponent) <= 2 * fit.exponent_err
    if half and zero:
        return "undecided (-1/2 and 0 both within 2 sigma)"
    if half:
        return "self-averaging (-1/2 within 2 sigma)"
    if zero:
        return "not self-averaging (0 within 2 sigma)"
    return "neither -1/2 nor 0 within 2 sigma"


def scaling_table(s: Study) -> Table:
    """Fitted exponents of the spreads against M, per lattice and amplitude."""
    rows = []
    for se in s.summary.series:
        rays = any(g.elliptic + g.hyperbolic for g in se.groups)
        rows.append(
            [
                se.family,
                se.fixed.get("amplitude"),
                ", ".join(str(g.size) for g in se.groups),
                _pm(se.ray.exponent, se.ray.exponent_err, ".2f") if rays else "-",
                verdict(se.ray) if rays else "no rays (3D)",
                _pm(se.law.exponent, se.law.exponent_err, ".2f"),
                verdict(se.law),
            ]
        )
    return Table(
        "Spread against cell size: exponent b of spread ~ M^b (weighted log-log fit, "
        "error scaled by sqrt(chi2/dof) when above 1); self-averaging is b = -1/2",
        ["lattice", "amplitude", "M", "b (rays)", "rays", "b (N)", "N"],
        rows,
        key="disorder_scaling",
    )


def crossover_table(cs: list[Crossover], fits: list[Fit]) -> Table:
    """Linear response in the amplitude, per 2D lattice and size."""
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
        "Crossover: (spread/amplitude at the largest amplitude) over (spread/amplitude at "
        "the smallest), 1 in linear response; and the amplitude A_c at which the linear "
        f"extrapolation of the small-amplitude spread reaches {CROSSOVER_DEG:g} degrees, the "
        "consecutive amplitudes between which the measured spread crosses it, and the "
        "exponent of A_c against M (+1/2 if the small-amplitude spread self-averages)",
        [
            "lattice",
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


def figures(s: Study) -> list[Figure]:
    """Ray spread (2D lattices) and N spread (all) against M, with error bars and fits."""
    data = s.summary.to_dict()
    two_d = {"groups": [], "scaling": [x for x in data["scaling"] if x["family"] != "fcc"]}
    rays = plot_spread(two_d, quantity="ray_spread_deg")
    law = plot_spread(data, quantity="N_spread")
    return [
        F.make(
            "disorder-rays",
            "Spread of the ray angles of disordered 2D cells against the number of grains "
            "per cell, per lattice and amplitude (bootstrap error bars, fitted power law; "
            "dotted: M^(-1/2))",
            rays.figure,
        ),
        F.make(
            "disorder-law",
            "Spread of the law N (rms sine of the angle to the mean law) against M, per "
            "lattice and amplitude",
            law.figure,
        ),
    ]


def findings(
    s: Study, cs: list[Crossover], fits: list[Fit], prim: list[Primitive] | None = None
) -> list[str]:
    """The plain statement of what was found, from the numbers."""
    ok = [r for r in s.rows if r["error"] is None]
    classes = sorted({r["class"] for r in ok})
    out = [
        f"Class: {len(ok)} disordered cells of {len(LATTICES)} lattices "
        f"(M = {min(r['grains'] for r in ok)} to {max(r['grains'] for r in ok)} grains) are "
        f"{', '.join(classes)}: "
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
                rays = " and ".join(f"{a:.1f}" for a in p.rays_deg)
                parts.append(
                    f"{p.family} {p.class_}, rays at {rays} deg ({p.separation_deg:.1f} apart)"
                )
        out.append(
            "Primitive cells (no disorder): "
            + "; ".join(parts)
            + ". Two rays close together are near the parabolic boundary, beyond which a "
            "small change of N makes the law elliptic."
        )
    ell = []
    for se in s.summary.series:
        if se.family == "fcc":
            continue
        fr = [f"{g.elliptic}/{g.elliptic + g.hyperbolic}" for g in se.groups]
        ell.append(f"{se.family} at amplitude {se.fixed['amplitude']:g}: {', '.join(fr)}")
    out.append(
        "Elliptic 2D laws (no rays), by increasing M: " + "; ".join(ell) + "."
        if ell
        else "No 2D cells."
    )
    sc = []
    for se in s.summary.series:
        rays = (
            f"rays b = {_pm(se.ray.exponent, se.ray.exponent_err, '.2f')} ({verdict(se.ray)}), "
            if any(g.elliptic + g.hyperbolic for g in se.groups)
            else ""
        )
        sc.append(
            f"{se.family} at amplitude {se.fixed['amplitude']:g}: {rays}"
            f"N b = {_pm(se.law.exponent, se.law.exponent_err, '.2f')} ({verdict(se.law)})"
        )
    out.append("Spread ~ M^b: " + "; ".join(sc) + ".")
    cross = []
    for f in fits:
        cross.append(f"{f.quantity}: A_c ~ M^({_pm(f.exponent, f.exponent_err, '.2f')})")
    lin = [f"{c.family} M={c.size}: {_pm(c.ratio, c.ratio_err, '.2f')}" for c in cs if c.ratio]
    if lin:
        out.append(
            "Linear response in the amplitude (ratio 1) "
            + (
                "holds"
                if all(abs(c.ratio - 1) <= 2 * c.ratio_err for c in cs if c.ratio)
                else "fails"
            )  # fmt: skip
            + " between the smallest and largest amplitude: "
            + "; ".join(lin)
            + ". "
            + (
                "Crossover amplitude (linear extrapolation of the small-amplitude spread to "
                f"{CROSSOVER_DEG:g} degrees): " + "; ".join(cross) + "."
                if cross
                else ""
            )
        )
    size = SIZES[s.size]
    out.append(
        f"Study size {s.size!r}: {size.realisations} realisations per point, amplitudes "
        f"{', '.join(f'{a:g}' for a in size.amplitudes)}, {len(s.rows)} cells on "
        f"{s.workers} Dask workers in {s.seconds:.1f} s. These are small cells and few "
        "realisations: the errors say how far the exponents are determined. The full "
        "study (M up to 9800 grains in 2D) is `spec_text('full')` of this module, run "
        "with `granstress ensemble run` (see docs/ensembles.md)."
    )
    return out


TEXT = (
    "Each lattice's primitive cell (a fixed random geometry) is repeated on n x n "
    "(n x n x n) supercells and every grain centre, contact point and normal of the big "
    "cell is moved independently (`granstress lattice NAME --supercell ... --disorder A "
    "--disorder-seed S`): by up to A primitive cell lengths per coordinate, normals by "
    "about A radians. Every realisation is one task of a `granstress ensemble` run on a "
    "local Dask cluster; the statistics are those of `granstress ensemble summary`. The "
    "spread of the ray angles is their standard deviation about the mean pair of rays "
    "(rays are lines, paired with the mean pair), that of N the rms sine of the angle "
    "between a cell's law and the mean law. Errors are bootstrap standard errors; "
    "exponents come from weighted log-log fits. Nothing is tuned: the findings below "
    "are whatever the numbers are."
)


def compute(sec: Section, st: Settings) -> None:
    """Run the study, check it, tabulate and plot it, and state what was found."""
    s = study(st)
    cs, fits = crossover(s.summary)
    prim = primitives()
    sec.text.append(TEXT)
    sec.checks += disorder_checks(s)
    sec.tables += [groups_table(s), scaling_table(s), crossover_table(cs, fits)]
    sec.figures += figures(s)
    sec.notes += findings(s, cs, fits, prim)
    sec.results["size"] = s.size
    sec.results["study"] = {
        "lattices": [f for f, _, _ in LATTICES],
        "sizes_2d": list(SIZES[s.size].sizes_2d),
        "sizes_3d": list(SIZES[s.size].sizes_3d),
        "amplitudes": list(SIZES[s.size].amplitudes),
        "realisations": SIZES[s.size].realisations,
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


__all__ = [
    "LATTICES",
    "SIZES",
    "Crossover",
    "Primitive",
    "Study",
    "StudySize",
    "compute",
    "crossover",
    "disorder_checks",
    "findings",
    "primitives",
    "spec_text",
    "study",
]
