"""Force laws: harmonic and Hertzian jammed packings against the geometry-only statics.

The paper suggests that for "computer simulations of quasi-static interacting
particles" "the detail of conservative repulsive force laws used may not always be
significant". Near isostaticity the statics decide the forces: a frictionless jammed
backbone in a fixed periodic box has rank d (N - 1), so ``Nc - d (N - 1)``
self-stresses, and when these are at most d (d + 1) / 2 (no local self-stress) the
measured macroscopic stress fixes every contact force whatever the law.

The science is :func:`packing_ensemble` (harmonic and Hertzian packings of
:func:`granstress.model.packings.jamming.jam`, several seeds, each seed decompressed
from 1e-2 down to 1e-5), :func:`measure` (self-stresses from
:func:`granstress.periodic.analysis.analyze` with the sparse solver, the residual and
the geometry-only prediction of :func:`granstress.periodic.forces.measured_forces`;
beyond the isostatic case, the least-norm self-stress carrying the measured stress)
and :func:`scaling_fit` (the O'Hern et al. exponent of the excess coordination against
pressure, with its error bar). :func:`forcelaw_checks` makes the checks and
:func:`compute` fills the section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstress.core.linalg import to_mandel
from granstress.model.packings.jamming import LAWS, JamResult, jam
from granstress.periodic.analysis import analyze
from granstress.periodic.equilibrium import EquilibriumOperator
from granstress.periodic.forces import measured_forces
from granstress.plot.packings import (
    excess_coordination_against_pressure,
    prediction_distance_against_excess,
)
from granstress.report.core import Check, Section, Settings, Table, count_check, flag_check
from granstress.report.figures import make

PAPER = (
    "Section 6 (discussion): the results bear on 'computer simulations of quasi-static "
    "interacting particles', suggesting that 'the detail of conservative repulsive "
    "force laws used may not always be significant'; the coefficients 'depend "
    "crucially upon geometrical disorder'. Tested here on jammed packings of soft "
    "frictionless disks (O'Hern, Silbert, Liu and Nagel, PRE 68, 011306, 2003)."
)

#: Pressures of the ensemble, from the most compressed to the least.
PRESSURES = (1e-2, 1e-3, 1e-4, 1e-5)
QUICK_PRESSURES = (1e-2, 1e-3)

#: O'Hern et al.: dz ~ (phi - phi_c)^(1/2) for both laws and p ~ (phi - phi_c)^(alpha-1),
#: so dz ~ p^(1 / (2 (alpha - 1))): 1/2 harmonic, 1/3 Hertzian.
EXPECTED_EXPONENT = {law: 1.0 / (2.0 * (a - 1.0)) for law, a in LAWS.items()}

#: Pressures enter the fit of the exponent only where p N^2 is at least this (below,
#: the finite packing is within a few contacts of isostatic: Goodrich, Liu and Nagel,
#: PRL 109, 095704, 2012).
SCALING_MIN_PN2 = 0.5

#: The fitted exponent must be within this many standard errors of the expected one ...
SCALING_SIGMAS = 3.0
#: ... or within this absolute distance (finite-size corrections at N ~ 100).
SCALING_ABS = 0.1

#: Force balance and the self-stress space: round-off tolerance of the checks.
ROUNDOFF = 1e-8


# ------------------------------------------------------------------ science
@dataclass(frozen=True)
class PackingMeasure:
    """One jammed packing and what the statics say about its forces.

    Attributes
    ----------
    law, seed, pressure : str, int, float
        How it was made (``pressure`` is the target).
    result : JamResult
    self_stresses : int
        From the analysis of the backbone (sparse solver).
    counted_self_stresses : int
        ``contacts - d (grains - 1)``.
    local_self_stresses : int
    residual : float
        Force-balance residual of the measured forces.
    outside : float
        Part of the measured forces outside the self-stress space.
    distance : float
        ``|f - f_geometry| / |f|``: the geometry-only prediction when it is unique,
        otherwise the least-norm self-stress carrying the measured stress.
    unique : bool
        Whether the prediction is unique (no local self-stress).
    """

    law: str
    seed: int
    pressure: float
    result: JamResult = field(repr=False)
    self_stresses: int
    counted_self_stresses: int
    local_self_stresses: int
    residual: float
    outside: float
    distance: float
    unique: bool

    @property
    def excess_coordination(self) -> float:
        """``2 (Nc - Nc_iso) / N``: z - z_iso with the finite-size isostatic count."""
        r = self.result
        return 2.0 * r.excess_contacts / r.grains


def least_norm_distance(array, x: np.ndarray, an) -> float:
    """Distance of the forces ``x`` from the least-norm self-stress carrying their stress.

    With ``Phi`` the self-stress basis and ``S`` its stresses, ``c = pinv(S) sigma``; for
    a unique prediction (no local self-stress) this is the prediction itself.
    """
    L = EquilibriumOperator(array).stress_map()
    sigma = np.einsum("ijn,n->ij", L, x)
    Phi = an.self_stress_basis
    Sm = to_mandel(np.einsum("ijn,ns->sij", L, Phi)).T
    c, *_ = np.linalg.lstsq(Sm, to_mandel(0.5 * (sigma + sigma.T)), rcond=None)
    return float(np.linalg.norm(Phi @ c - x) / np.linalg.norm(x))


def measure(result: JamResult, law: str, seed: int, pressure: float) -> PackingMeasure:
    """The statics of one packing's backbone and its measured forces."""
    array = result.to_array()
    an = analyze(array, solver="sparse")
    mf = measured_forces(array, solver="sparse")
    if mf.unique and mf.prediction_deviation is not None:
        distance = mf.prediction_deviation
    else:
        distance = least_norm_distance(array, np.asarray(mf.forces), an)
    d = result.dimension
    return PackingMeasure(
        law=law,
        seed=seed,
        pressure=pressure,
        result=result,
        self_stresses=int(an.self_stresses),
        counted_self_stresses=result.contacts - d * (result.grains - 1),
        local_self_stresses=int(an.local_self_stresses),
        residual=float(mf.residual),
        outside=float(mf.outside_self_stresses),
        distance=float(distance),
        unique=bool(mf.unique),
    )


def packing_ensemble(st: Settings) -> list[PackingMeasure]:
    """Harmonic and Hertzian 2D packings over seeds, each seed decompressed step by step.

    Quick: 32 disks at 1e-2 and 1e-3, one seed; default: 100 disks at 1e-2 ... 1e-5,
    three seeds.
    """
    n = st.n(32, 100)
    pressures = QUICK_PRESSURES if st.quick else PRESSURES
    out = []
    for law in LAWS:
        for seed in st.seeds(71, st.n(1, 3)):
            start = None
            for p in pressures:
                r = jam(2, n, p, law=law, seed=seed, start=start)
                start = (r.positions, r.box)
                out.append(measure(r, law, seed, p))
    return out


@dataclass(frozen=True)
class ScalingFit:
    """Power-law fit ``dz = a p^b`` of the excess coordination of one law.

    Attributes
    ----------
    law : str
    pressures, mean, error : list of float
        Per pressure: mean excess coordination over seeds and its standard error.
    used : list of bool
        Pressures in the fit (p N^2 >= SCALING_MIN_PN2 and dz > 0).
    exponent, exponent_error : float
        b and its standard error (nan without two usable pressures).
    prefactor : float
    expected : float
    """

    law: str
    pressures: list[float]
    mean: list[float]
    error: list[float]
    used: list[bool]
    exponent: float
    exponent_error: float
    prefactor: float
    expected: float


def scaling_fit(rows: list[PackingMeasure], law: str) -> ScalingFit:
    """Weighted least-squares slope of log dz against log p, with its error bar.

    The standard error of each mean enters as the weight of its logarithm
    (``se / mean``, at least 5 % so that a pressure with identical seeds does not
    dominate); the slope error is scaled by ``sqrt(chi^2 / dof)`` when that exceeds 1.
    """
    mine = [r for r in rows if r.law == law]
    ps = sorted({r.pressure for r in mine}, reverse=True)
    mean, err, used = [], [], []
    for p in ps:
        z = np.array([r.excess_coordination for r in mine if r.pressure == p])
        n_b = np.mean([r.result.grains for r in mine if r.pressure == p])
        m = float(z.mean())
        e = float(z.std(ddof=1) / math.sqrt(len(z))) if len(z) > 1 else 0.0
        mean.append(m)
        err.append(e)
        used.append(bool(m > 0 and p * n_b**2 >= SCALING_MIN_PN2))
    x = np.log([p for p, u in zip(ps, used, strict=True) if u])
    y = np.log([m for m, u in zip(mean, used, strict=True) if u])
    sy = np.array([max(e / m, 0.05) for m, e, u in zip(mean, err, used, strict=True) if u])
    expected = EXPECTED_EXPONENT[law]
    if len(x) < 2:
        return ScalingFit(law, ps, mean, err, used, math.nan, math.nan, math.nan, expected)
    w = 1.0 / sy**2
    A = np.stack([np.ones_like(x), x], axis=1)
    cov = np.linalg.inv(A.T @ (w[:, None] * A))
    coef = cov @ (A.T @ (w * y))
    dof = len(x) - 2
    scale = 1.0
    if dof > 0:
        chi2 = float(np.sum(w * (y - A @ coef) ** 2))
        scale = max(1.0, math.sqrt(chi2 / dof))
    b_err = float(math.sqrt(cov[1, 1]) * scale)
    return ScalingFit(
        law, ps, mean, err, used, float(coef[1]), b_err, float(math.exp(coef[0])), expected
    )


def law_collapse(rows: list[PackingMeasure]) -> tuple[float, int]:
    """How well the two laws' distances collapse onto one curve of the excess coordination.

    Every Hertzian packing with a non-unique prediction whose excess coordination lies
    within the harmonic packings' range is compared with the harmonic curve (linear
    interpolation of log distance in z - z_iso, harmonic points sorted).

    Returns
    -------
    median : float
        Median ``|log(d_hertz / d_harmonic(z))|`` (nan without points).
    points : int
        Hertzian packings compared.
    """
    harm = sorted(
        (r.excess_coordination, r.distance) for r in rows if r.law == "harmonic" and not r.unique
    )
    if len(harm) < 2:
        return math.nan, 0
    hz = np.array([h[0] for h in harm])
    hd = np.log([h[1] for h in harm])
    diffs = [
        abs(math.log(r.distance) - float(np.interp(r.excess_coordination, hz, hd)))
        for r in rows
        if r.law == "hertz" and not r.unique and hz[0] <= r.excess_coordination <= hz[-1]
    ]
    return (float(np.median(diffs)) if diffs else math.nan), len(diffs)


#: The two laws' distances at equal excess coordination agree within this factor
#: (median over the Hertzian packings).
COLLAPSE_FACTOR = 2.0


# ------------------------------------------------------------------ checks
def forcelaw_checks(
    rows: list[PackingMeasure], fits: list[ScalingFit], st: Settings
) -> list[Check]:
    """Counts, round-off statics, the geometry-only prediction and the O'Hern scaling."""
    checks = [
        count_check(
            "self-stresses of every jammed backbone = Nc - d(N - 1) (sparse analysis)",
            sum(r.self_stresses != r.counted_self_stresses for r in rows),
            0,
            f"packings where the analysis' count differs, of {len(rows)}",
        ),
        Check(
            "measured forces balance every grain at round-off",
            max(r.residual for r in rows),
            ROUNDOFF,
            "largest net force on a grain over the mean contact force, worst packing",
        ),
        Check(
            "measured forces lie in the self-stress space",
            max(r.outside for r in rows),
            ROUNDOFF,
            "|f - P f| / |f|, P the projector on the self-stresses, worst packing",
        ),
    ]
    unique = [r for r in rows if r.unique]
    if unique:
        checks.append(
            Check(
                "no local self-stress: the forces are the geometry-only prediction, for either law",
                max(r.distance for r in unique),
                ROUNDOFF,
                f"|f - f_geometry| / |f|, worst of {len(unique)} such packings",
            )
        )
    collapse, points = law_collapse(rows)
    if points >= 3:
        checks.append(
            Check(
                "at equal excess coordination the forces of both laws are as far from the "
                "geometry-only statics",
                collapse,
                math.log(COLLAPSE_FACTOR),
                f"median |log(d_hertz / d_harmonic)| at the same z - z_iso over {points} "
                f"Hertzian packings (harmonic curve interpolated); tolerance "
                f"log {COLLAPSE_FACTOR:g}",
            )
        )
    for law in LAWS:
        mine = sorted((r for r in rows if r.law == law), key=lambda r: -r.pressure)
        by_p: dict[float, list[float]] = {}
        for r in mine:
            by_p.setdefault(r.pressure, []).append(r.excess_coordination)
        means = [float(np.mean(v)) for _, v in sorted(by_p.items(), reverse=True)]
        checks.append(
            flag_check(
                f"{law}: the excess coordination falls with the pressure",
                all(a >= b for a, b in zip(means[:-1], means[1:], strict=True))
                and means[0] > means[-1],
                "mean z - z_iso over seeds at 1e-2 >= 1e-3 >= ..., the first above the last",
            )
        )
    if not st.quick:
        for fit in fits:
            tol = max(SCALING_SIGMAS * fit.exponent_error, SCALING_ABS)
            checks.append(
                Check(
                    f"{fit.law}: z - z_iso ~ p^{fit.expected:.3g} (O'Hern et al.)",
                    abs(fit.exponent - fit.expected),
                    tol,
                    f"|fitted - expected| exponent; fitted {fit.exponent:.3f} +- "
                    f"{fit.exponent_error:.3f} over p N^2 >= {SCALING_MIN_PN2:g}; tolerance "
                    f"max({SCALING_SIGMAS:g} sigma, {SCALING_ABS:g})",
                )
            )
    return checks


# ------------------------------------------------------------------ formatting
TEXT = (
    "Jammed packings of soft frictionless bidisperse disks (granstress jam, numpy "
    "engine: FIRE and Newton to force balance at round-off, the O'Hern protocol to the "
    "target pressure), harmonic U = (1 - r/s)^2 / 2 and Hertzian U = (1 - r/s)^(5/2) / "
    "(5/2), each seed decompressed from the highest pressure to the lowest. For every "
    "backbone (rattlers removed) the analysis counts the self-stresses, and the "
    "measured forces are compared with the geometry-only statics: when there is no "
    "local self-stress (at most d(d+1)/2 = 3 self-stresses in 2D) the measured "
    "macroscopic stress fixes the forces whatever the law; beyond, the distance is to "
    "the least-norm self-stress that carries the measured stress, which is where the "
    "force law (and the history) start to matter."
)


def ensemble_table(rows: list[PackingMeasure]) -> Table:
    """One row per packing."""
    return Table(
        "Jammed packings: counts and the distance of the measured forces from the "
        "geometry-only statics",
        [
            "law",
            "p",
            "seed",
            "grains",
            "rattlers",
            "contacts",
            "excess contacts",
            "self-stresses",
            "local",
            "z - z_iso",
            "phi",
            "residual",
            "|f - f_geometry| / |f|",
            "unique",
        ],
        [
            [
                r.law,
                r.pressure,
                r.seed,
                r.result.grains,
                r.result.rattlers,
                r.result.contacts,
                r.result.excess_contacts,
                r.self_stresses,
                r.local_self_stresses,
                round(r.excess_coordination, 4),
                round(r.result.packing_fraction, 5),
                r.residual,
                r.distance,
                r.unique,
            ]
            for r in rows
        ],
        key="forcelaw_packings",
        shown=24,
    )


def scaling_table(fits: list[ScalingFit]) -> Table:
    """Fitted exponents against O'Hern et al."""
    return Table(
        "Excess coordination against pressure: fitted exponent b of z - z_iso ~ p^b",
        ["law", "expected b", "fitted b", "error", "pressures fitted"],
        [
            [
                f.law,
                round(f.expected, 4),
                f.exponent,
                f.exponent_error,
                ", ".join(f"{p:g}" for p, u in zip(f.pressures, f.used, strict=True) if u),
            ]
            for f in fits
        ],
        key="forcelaw_scaling",
    )


def results(rows: list[PackingMeasure], fits: list[ScalingFit]) -> dict[str, Any]:
    """Every number of the section."""
    return {
        "packings": [
            {
                "law": r.law,
                "pressure_target": r.pressure,
                "seed": r.seed,
                **r.result.to_dict(),
                "self_stresses": r.self_stresses,
                "local_self_stresses": r.local_self_stresses,
                "excess_coordination": r.excess_coordination,
                "force_residual": r.residual,
                "outside_self_stresses": r.outside,
                "prediction_distance": r.distance,
                "prediction_unique": r.unique,
            }
            for r in rows
        ],
        "scaling": [
            {
                "law": f.law,
                "pressures": f.pressures,
                "mean_excess_coordination": f.mean,
                "standard_error": f.error,
                "fitted": f.used,
                "exponent": f.exponent,
                "exponent_error": f.exponent_error,
                "prefactor": f.prefactor,
                "expected_exponent": f.expected,
            }
            for f in fits
        ],
    }


def figures(rows: list[PackingMeasure], fits: list[ScalingFit]) -> list:
    """The distance against the excess coordination, and the scaling with pressure."""
    series = {
        law: (
            [r.excess_coordination for r in rows if r.law == law],
            [r.distance for r in rows if r.law == law],
        )
        for law in LAWS
    }
    ax = prediction_distance_against_excess(series, title="forces against the geometry")
    out = [
        make(
            "forcelaws-distance",
            "Distance between the measured forces and the geometry-only prediction "
            "(least-norm self-stress carrying the measured stress) against the excess "
            "coordination, harmonic and Hertzian packings",
            ax.figure,
        )
    ]
    ser = {f.law: (f.pressures, f.mean, f.error) for f in fits}
    good = {f.law: (f.exponent, f.prefactor) for f in fits if math.isfinite(f.exponent)}
    ax = excess_coordination_against_pressure(ser, good, title="O'Hern scaling")
    out.append(
        make(
            "forcelaws-scaling",
            "Mean excess coordination over seeds against pressure, with standard errors "
            "and the fitted power laws",
            ax.figure,
        )
    )
    return out


def compute(sec: Section, st: Settings) -> None:
    """Generate the packings, measure them, fit the scaling, check, format."""
    rows = packing_ensemble(st)
    fits = [scaling_fit(rows, law) for law in LAWS]
    sec.text.append(TEXT)
    sec.tables.append(ensemble_table(rows))
    sec.tables.append(scaling_table(fits))
    sec.figures += figures(rows, fits)
    sec.results.update(results(rows, fits))
    sec.checks += forcelaw_checks(rows, fits, st)
    n_unique = sum(r.unique for r in rows)
    collapse, points = law_collapse(rows)
    sec.results["law_collapse"] = {"median_abs_log_ratio": collapse, "points": points}
    note = (
        f"{n_unique} of {len(rows)} packings have no local self-stress; their forces "
        "equal the geometry-only prediction to round-off, for both laws. Further from "
        "isostatic the forces move away from the least-norm self-stress carrying the "
        "measured stress"
    )
    if points:
        note += (
            f"; at the same excess coordination the Hertzian packings are as far from it "
            f"as the harmonic ones (median factor {math.exp(collapse):.2f} over {points} "
            "packings): the law enters through how far from isostatic the packing is at "
            "a given pressure, not through the forces at a given geometry."
        )
    sec.notes.append(note if note.endswith(".") else note + ".")
    if st.quick:
        sec.notes.append(
            "Quick run: two pressures and one seed, too few for the scaling exponents, "
            "which are fitted but not checked."
        )
