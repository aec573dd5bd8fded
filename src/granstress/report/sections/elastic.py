"""Compliant grains: elastic moduli of jammed packings and the force-law question.

The science is :func:`moduli_rows` (jammed disk packings of both laws over a range of
pressures, their elastic tensors with and without the prestress term),
:func:`exponent_fits` (least-squares power laws with standard errors, against O'Hern
et al.) and :func:`law_sensitivity_rows` (the point-load response with the packing's
own stiffnesses and with stiffnesses scattered by a factor 10, and the part of their
difference in the local self-stresses); :func:`compute` fills the section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import AnalysisError
from granstress.core.linalg import subspaces
from granstress.model.compliance import Interaction, with_interaction
from granstress.model.generators import generate
from granstress.model.packings.jamming import jam
from granstress.periodic.elastic import elastic
from granstress.periodic.equilibrium import EquilibriumOperator
from granstress.plot import figures as plots
from granstress.report import figures as F
from granstress.report.core import Check, Figure, Section, Settings, Table, flag_check
from granstress.transmission.elastic import elastic_response

PAPER = (
    "'If we admit that grains have some compliance then the intergranular forces ... "
    "must also be consistent with being calculated from the displacements of grains', "
    "and the results 'suggest that the detail of conservative repulsive force laws used "
    "may not always be significant'. Jammed packings near the isostatic point: B ~ p^0, "
    "G ~ p^(1/2), G/B ~ Delta z for harmonic grains (O'Hern et al., PRE 68, 011306)."
)

#: Expected exponents (O'Hern et al.): B ~ p^b, G ~ p^g, and G/B ~ Delta z^1.
EXPECTED = {"harmonic": {"B": 0.0, "G": 0.5}, "hertz": {"B": 1.0 / 3.0, "G": 2.0 / 3.0}}
#: Tolerance of an exponent check: max(3 standard errors, this).
EXPONENT_SLACK = 0.15


@dataclass(frozen=True)
class ModuliRow:
    """Elastic moduli of one jammed packing."""

    law: str
    pressure: float
    seed: int
    grains: int
    delta_z: float  # 2 (C - C_iso) / N, C_iso = d (N - 1) + 1 (fixed cell)
    bulk: float
    shear: float
    shear_no_prestress: float
    bulk_no_prestress: float
    pressure_measured: float


def settings_sizes(st: Settings) -> tuple[int, tuple[float, ...], int]:
    """Grains, pressures and seeds of the run."""
    if st.quick:
        return 32, (1e-2, 1e-3), 2
    return 64, (1e-2, 1e-3, 1e-4), 2


def packing(law: str, pressure: float, seed: int, grains: int):
    """A jammed disk packing with its law attached."""
    arr = jam(2, grains, pressure, law=law, seed=seed).to_array()
    return with_interaction(arr, Interaction(law))


def moduli_rows(st: Settings) -> tuple[list[ModuliRow], dict]:
    """B and G of jammed packings of both laws (with and without the prestress)."""
    grains, pressures, n_seeds = settings_sizes(st)
    rows, arrays = [], {}
    for law in ("harmonic", "hertz"):
        for p in pressures:
            for seed in st.seeds(13 if law == "harmonic" else 14, n_seeds):
                arr = packing(law, p, seed, grains)
                on, off = elastic(arr), elastic(arr, prestress=False)
                dz = 2 * on.excess_contacts / on.grains
                rows.append(
                    ModuliRow(
                        law, p, seed, on.grains, dz,
                        float("nan") if on.bulk_modulus is None else on.bulk_modulus,
                        float("nan") if on.shear_modulus is None else on.shear_modulus,
                        float("nan") if off.shear_modulus is None else off.shear_modulus,
                        float("nan") if off.bulk_modulus is None else off.bulk_modulus,
                        on.pressure,
                    )
                )  # fmt: skip
                arrays[(law, p, seed)] = arr
    return rows, arrays


def power_fit(x, y) -> tuple[float, float]:
    """Slope of log y against log x and its standard error (least squares)."""
    x, y = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    A = np.stack([x, np.ones_like(x)], axis=1)
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    n = len(x)
    if n <= 2:
        return float(coef[0]), float("nan")
    resid = y - A @ coef
    s2 = float(resid @ resid) / (n - 2)
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(math.sqrt(cov[0, 0]))


def exponent_fits(rows: list[ModuliRow]) -> list[dict]:
    """Exponents of B and G (no prestress) against p, and of G/B against Delta z."""
    out = []
    for law in ("harmonic", "hertz"):
        r = [x for x in rows if x.law == law and x.shear_no_prestress > 0 and x.delta_z > 0]
        p = [x.pressure_measured for x in r]
        for what, vals, against, expected in (
            ("B", [x.bulk_no_prestress for x in r], p, EXPECTED[law]["B"]),
            ("G", [x.shear_no_prestress for x in r], p, EXPECTED[law]["G"]),
            (
                "G/B vs Delta z",
                [x.shear_no_prestress / x.bulk_no_prestress for x in r],
                [x.delta_z for x in r],
                1.0,
            ),
        ):
            slope, err = power_fit(against, vals)
            out.append({"law": law, "quantity": what, "exponent": slope, "error": err,
                        "expected": expected, "packings": len(r)})  # fmt: skip
    return out


def local_self_stresses(arr) -> np.ndarray:
    """Orthonormal basis of the self-stresses that carry no macroscopic stress."""
    E = EquilibriumOperator(arr).matrix(None, sparse=False)
    null = subspaces(E, "E(0)").right_null  # (C, S)
    l = arr.branch_vectors
    n = arr.normals
    # macroscopic stress of a unit phi on each contact: sym(n l^T), 3 components in 2D
    shear = 0.5 * (n[:, 0] * l[:, 1] + n[:, 1] * l[:, 0])
    M = np.stack([n[:, 0] * l[:, 0], n[:, 1] * l[:, 1], shear])
    sub = subspaces(M @ null, "macroscopic stress of the self-stresses")
    return null @ sub.right_null


def law_sensitivity_rows(arrays: dict, st: Settings) -> list[dict]:
    """Response with own and scattered stiffnesses; the local self-stress part of the
    difference (prestress off: the difference is then exactly a self-stress)."""
    rows = []
    rng = st.rng(15)
    for (law, p, seed), arr in arrays.items():
        try:
            own = elastic_response(arr, 0, [0.0, -1.0], prestress=False)
        except AnalysisError:  # zero modes without the prestress: no response
            continue
        k = arr.stiffness[:, 0] * 10.0 ** rng.uniform(-0.5, 0.5, arr.n_contacts)
        scattered = type(arr)(
            arr.lattice, arr.names, arr.centers, arr.between, arr.offsets, arr.points,
            arr.normals, arr.friction, arr.description, radii=arr.radii, stiffness=k,
        )  # fmt: skip
        other = elastic_response(scattered, 0, [0.0, -1.0], prestress=False)
        diff = other.contact_force_increments - own.contact_force_increments
        scale = float(np.linalg.norm(own.contact_force_increments))
        Q = local_self_stresses(arr)
        E = EquilibriumOperator(arr).matrix(None, sparse=False)
        rows.append({
            "law": law, "pressure": p, "seed": seed,
            "delta_z": 2 * (arr.n_contacts - 2 * arr.n_grains + 1) / arr.n_grains,
            "local_self_stresses": int(Q.shape[1]),
            "difference": float(np.linalg.norm(diff)) / scale,
            "local_part": float(np.linalg.norm(Q.T @ diff)) / scale,
            "balance_of_difference": float(np.max(np.abs(E @ diff))) / scale,
        })  # fmt: skip
    return rows


def moduli_figure(rows: list[ModuliRow]) -> Figure:
    """Left: B and G (no prestress) against p; right: G/B against Delta z."""
    fig = plots.new_figure(9.6, 4.0)
    left, right = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for law, marker in (("harmonic", "o"), ("hertz", "s")):
        r = [x for x in rows if x.law == law and x.shear_no_prestress > 0 and x.delta_z > 0]
        p = np.array([x.pressure_measured for x in r])
        left.loglog(p, [x.bulk_no_prestress for x in r], marker, label=f"B, {law}")
        left.loglog(p, [x.shear_no_prestress for x in r], marker, mfc="none", label=f"G, {law}")
        right.loglog([x.delta_z for x in r],
                     [x.shear_no_prestress / x.bulk_no_prestress for x in r], marker,
                     label=law)  # fmt: skip
    dz = np.array([x.delta_z for x in rows if x.delta_z > 0])
    if dz.size:
        line = np.array([dz.min(), dz.max()])
        right.loglog(line, 0.3 * line, "k--", label="slope 1")
    left.set_xlabel("pressure p")
    left.set_ylabel("modulus")
    left.legend(fontsize=7)
    right.set_xlabel("Delta z")
    right.set_ylabel("G / B")
    right.legend(fontsize=7)
    fig.subplots_adjust(wspace=0.35, bottom=0.15)
    return F.make(
        "elastic-moduli",
        "Jammed disk packings: bulk (filled) and shear (open) moduli without the prestress "
        "term against the pressure (left), and G/B against the excess coordination with "
        "the expected slope 1 (right).",
        fig,
    )


def response_figure(arrays: dict) -> tuple[Figure, dict]:
    """Coarse-grained stress increment against the continuum Green's function along the
    line through the load, for a triangular spring crystal and a jammed packing."""
    crystal = generate("disks_triangular").supercell(np.diag([16, 16]))
    cases = [("triangular spring crystal", crystal, 2.0)]
    key = min((k for k in arrays if k[0] == "harmonic"), key=lambda k: -k[1], default=None)
    if key is not None:
        cases.append((f"jammed harmonic, p = {key[1]:g}", arrays[key], 1.0))
    fig = plots.new_figure(9.6, 3.8)
    out = {}
    for j, (label, arr, W) in enumerate(cases):
        ax = fig.add_subplot(1, len(cases), j + 1)
        try:
            res = elastic_response(arr, 0, [0.0, -1.0], prestress=False, coarse_grain=W)
        except AnalysisError as exc:
            ax.set_title(f"{label}: {exc}"[:60], fontsize=8)
            continue
        n1 = res.grid[1]
        frac = (arr.centers[0] @ np.linalg.inv(arr.lattice)) % 1.0
        col = int(round(frac[0] * res.grid[0])) % res.grid[0]
        y = np.arange(n1) / n1 * np.linalg.norm(arr.lattice[1])
        ax.plot(y, res.stress_increment[col, :, 1, 1], "o", ms=3, label="coarse-grained")
        ax.plot(y, res.continuum_stress[col, :, 1, 1], "-", label="continuum (own C)")
        ax.axvline(frac[1] * np.linalg.norm(arr.lattice[1]), color="0.6", lw=0.8)
        ax.set_title(f"{label}, W = {W:g}: deviation {res.deviation:.2g}", fontsize=8)
        ax.set_xlabel("position along the second cell vector (grey: the load)")
        ax.set_ylabel("sigma_yy increment")
        ax.legend(fontsize=7)
        out[label] = res.deviation
    fig.subplots_adjust(wspace=0.35, bottom=0.15)
    return (
        F.make(
            "elastic-response",
            "Stress increment sigma_yy under a unit downward force on one grain (balanced "
            "by -F/N on every grain, fixed cell; no prestress), coarse-grained with a "
            "Gaussian of width W, along the column of grid points through the load, against "
            "the periodic elastic Green's function of the packing's own elastic tensor.",
            fig,
        ),
        out,
    )


def _lowered(rows: list[ModuliRow]) -> int:
    """Packings whose G is lower with the prestress than without."""
    return sum(1 for r in rows if r.shear < r.shear_no_prestress)


def _median_drop(rows: list[ModuliRow]) -> float:
    """Median of (G without prestress - G with it) / p."""
    return float(np.nanmedian([(r.shear_no_prestress - r.shear) / r.pressure for r in rows]))


def compute(sec: Section, st: Settings) -> None:
    """Moduli against pressure and Delta z, exponent fits, the force-law comparison."""
    rows, arrays = moduli_rows(st)
    sec.tables.append(
        Table(
            "Jammed disk packings: bulk and shear moduli (G with and without the prestress)",
            ["law", "p", "seed", "N", "Delta z", "B", "G", "G (no prestress)", "G/B"],
            [
                [
                    r.law,
                    r.pressure,
                    r.seed,
                    r.grains,
                    r.delta_z,
                    r.bulk,
                    r.shear,
                    r.shear_no_prestress,
                    r.shear / r.bulk,
                ]
                for r in rows
            ],  # fmt: skip
            key="moduli",
        )
    )
    fits = exponent_fits(rows)
    sec.figures.append(moduli_figure(rows))
    sec.tables.append(
        Table(
            "Power-law exponents (least squares in log-log, standard errors), no prestress",
            ["law", "quantity", "exponent", "error", "expected", "packings"],
            [
                [f["law"], f["quantity"], f["exponent"], f["error"], f["expected"], f["packings"]]
                for f in fits
            ],  # fmt: skip
            key="exponents",
        )
    )
    for f in fits:
        err = f["error"] if math.isfinite(f["error"]) else 0.0
        sec.checks.append(
            Check(
                f"{f['law']}: exponent of {f['quantity']} against O'Hern et al.",
                abs(f["exponent"] - f["expected"]),
                max(3 * err, EXPONENT_SLACK),
                f"fitted {f['exponent']:.3f} +- {err:.3f}, expected {f['expected']:.3f}",
            )
        )
    negative = [r for r in rows if r.shear < 0]
    sec.findings.append(
        f"With the prestress term, {len(negative)} of {len(rows)} packings have a negative "
        f"isotropic shear projection G (the prestress lowers G in {_lowered(rows)} of them, "
        f"by {_median_drop(rows):.2g} times p in the median): small packings jammed in a "
        "fixed cell can be unstable to shear of the cell although their stiffness matrix "
        "is positive definite (Dagois-Bohy et al., PRL 109, 095703, 2012). The exponent "
        "fits use the moduli without the prestress term."
    )
    fig, devs = response_figure(arrays)
    sec.figures.append(fig)
    sec.results["response_deviation"] = devs
    sens = law_sensitivity_rows(arrays, st)
    skipped = len(arrays) - len(sens)
    if skipped:
        sec.notes.append(
            f"{skipped} of {len(arrays)} packings have zero modes without the prestress "
            "term (not rigid): they are left out of the force-law comparison."
        )
    sec.tables.append(
        Table(
            "Point-load response (unit force on grain 0) with the packing's stiffnesses and "
            "with stiffnesses scattered by a factor 10: the difference (relative to the "
            "response) and its part in the local self-stresses",
            ["law", "p", "seed", "Delta z", "local self-stresses", "difference", "local part"],
            [
                [
                    r["law"],
                    r["pressure"],
                    r["seed"],
                    r["delta_z"],
                    r["local_self_stresses"],
                    r["difference"],
                    r["local_part"],
                ]
                for r in sens
            ],  # fmt: skip
            key="law_sensitivity",
        )
    )
    worst = max(r["balance_of_difference"] for r in sens)
    sec.checks.append(
        Check(
            "the difference of two responses to the same load is a self-stress",
            worst,
            1e-9,
            "max |E(0) (df' - df)| / |df| over the packings",
        )
    )
    sec.checks.append(
        flag_check(
            "the local part is zero without local self-stresses",
            all(r["local_part"] < 1e-9 for r in sens if r["local_self_stresses"] == 0),
        )
    )
    dz = np.array([r["delta_z"] for r in sens])
    loc = np.array([r["local_part"] for r in sens])
    ok = (dz > 0) & (loc > 0)
    slope, err = power_fit(dz[ok], loc[ok]) if ok.sum() > 2 else (float("nan"), float("nan"))
    sec.text.append(
        "Stiffnesses come from each packing's own law (stiffness_source 'law'); the "
        "elastic tensor is that of granstress.periodic.elastic (affine strain of cell and "
        "grains, non-affine relaxation). Scattering every stiffness by a random factor in "
        f"[10^-0.5, 10^0.5] changes the response force increments by a part that grows "
        f"with Delta z as Delta z^({slope:.2f} +- {err:.2f}) in its local-self-stress "
        "component: the force law does not matter for a packing without local self-stresses "
        "and matters increasingly away from jamming."
    )
    sec.notes.append(
        "Not in this section: l* against Delta z (the crossover estimator "
        "transmission.elastic.crossover_length needs cells much larger than these), the "
        "vibrational density of states, and slabs of hyperstatic arrays."
    )
    sec.results.update(
        moduli=[r.__dict__ for r in rows],
        exponents=fits,
        law_sensitivity=sens,
        local_part_exponent=slope,
        local_part_exponent_error=err,
        negative_shear=len(negative),
    )
