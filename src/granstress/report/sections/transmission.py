"""The stress-transmission section: point-loaded slabs, measured and predicted rays.

For a GL, an FPA and a DL array a finite slab is cut (:mod:`granstress.transmission.slab`),
loaded by a unit point force on the middle grain of the top layer and solved at
the grain level (:mod:`granstress.transmission.solvers`); the rays are measured from the
transmitted contact forces alone (:mod:`granstress.transmission.rays`) and compared with
the rays of the continuum point-load solution of force balance plus the engine's
law (:func:`granstress.transmission.continuum.predicted_rays`). The Bloch modes along the depth
(:mod:`granstress.transmission.dispersion`) show whether downward propagation is stable and,
near q = 0, give the rays a third time.

The science is :func:`transmit` (one featured slab: its response, rays and modes) and
:func:`stability` (do the slab modes of other GL arrays grow with depth?); the
``*_checks`` functions make the checks, the formatting functions the tables, text and
figures (drawn by :mod:`granstress.plot.slabs`), and :func:`compute` fills the section.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from granstress.model import generators
from granstress.model.array import PeriodicArray
from granstress.periodic.analysis import PeriodicAnalysis, analyze
from granstress.plot import slabs as plots
from granstress.report import figures as F
from granstress.report.core import (
    Check,
    Figure,
    Section,
    Settings,
    Table,
    angle_between_lines_deg,
    match_lines,
)
from granstress.transmission import continuum, dispersion
from granstress.transmission.dispersion import Dispersion
from granstress.transmission.rays import Ray
from granstress.transmission.slab import build_slab
from granstress.transmission.slabresponse import SlabResponse
from granstress.transmission.solvers import solve
from granstress.transmission.stability import stable_layer

PAPER = (
    "Introduction: 'photoelastic visualization experiments show that stresses in "
    "granular media concentrate along stress paths or force chains'. Discussion: 'the "
    "geometrical arrangement of grains and their contacts, assumed known, directly "
    "restricts the form of stress tensor that the material can support ... the "
    "restrictions found on the stress tensor are no more than that required to solve "
    "for the resulting stress distribution'. The paper solves no boundary-value problem "
    "itself; this section tests that consequence: with force balance, the law (GL, FPA "
    "or DL) determines how a point load on a slab is carried, along the characteristics "
    "(rays) of the equations when they are hyperbolic."
)

#: Largest accepted angle (degrees) between a measured and a predicted ray.
ANGLE_TOL_DEG = 1.0
#: Largest accepted difference of load shares.
SHARE_TOL = 0.02
#: Residual of the grain-level equilibrium (units of the load).
RESIDUAL_TOL = 1e-9
#: Largest accepted deviation of the load transmitted across a cut from 1.
BALANCE_TOL = 1e-9
#: Largest accepted angle (degrees) between the predicted rays and the characteristics.
CHARACTERISTIC_TOL_DEG = 1e-6
#: Largest accepted angle (degrees) between the small-q mode rays and the characteristics.
SMALL_Q_TOL_DEG = 1e-2
#: Rays with a smaller share than this carry no load.
MIN_SHARE = 1e-6


# -------------------------------------------------------------------- cases
@dataclass(frozen=True)
class SlabCase:
    """A featured array and the slab cut from it.

    Attributes
    ----------
    key : str
        Identifier (``"gl"``): results key and figure-name suffix.
    label : str
        Description of the array.
    name : str
        Generator of :data:`granstress.model.generators.GENERATORS`.
    params : dict
        Its parameters.
    layer : tuple of int or "auto"
        Layer vector (lattice coordinates); ``"auto"``: the one
        :func:`granstress.transmission.stability.stable_layer` picks.
    size : tuple of int
        Slab width and depth (cells) of the computation.
    expect : str
        The class the engine must find.
    figure_size : tuple of int
        Width and depth of the slab drawn in a full run (the quick run draws ``size``).
    """

    key: str
    label: str
    name: str
    params: dict[str, Any]
    layer: tuple[int, int] | str
    size: tuple[int, int]
    expect: str
    figure_size: tuple[int, int]

    @property
    def tag(self) -> str:
        """The key in capitals, as the checks and tables name the slab."""
        return self.key.upper()


def cases(st: Settings) -> list[SlabCase]:
    """The featured arrays, their layer vector and slab sizes (width, depth)."""
    quick = st.quick
    return [
        SlabCase(
            "gl",
            "GL: frictionless disks on a sheared square lattice (shear 0.4)",
            "square_disks",
            {"shear": 0.4},
            (1, 1),
            (60, 30) if quick else (480, 240),
            "GL",
            (60, 30),
        ),
        SlabCase(
            "gl-aspherical",
            "GL: aspherical grains, random triangular (seed 3)",
            "triangular",
            {"seed": 3},
            "auto",
            (120, 60) if quick else (360, 180),
            "GL",
            (120, 60),
        ),
        SlabCase(
            "fpa",
            "FPA: aspherical frictionless grains, regular triangular lattice",
            "triangular",
            {},
            (1, 0),
            (100, 25) if quick else (960, 240),
            "FPA",
            (100, 25),
        ),
        SlabCase(
            "dl",
            "DL: frictional grains on the regular honeycomb (c = 0)",
            "honeycomb",
            {},
            (1, 1),
            (60, 30) if quick else (480, 240),
            "DL",
            (60, 30),
        ),
    ]


# ------------------------------------------------------------------ science
def layer_horizontal(arr: PeriodicArray, layer: tuple[int, int]) -> PeriodicArray:
    """The array rotated rigidly so that its layer vector points along +x.

    The statics are invariant under rotation; the figures then show horizontal layers
    and every angle is measured from the layers.
    """
    L = np.asarray(layer, dtype=float) @ arr.lattice
    th = -float(np.arctan2(L[1], L[0]))
    Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return arr.transformed(rotation=Q)


def featured_array(case: SlabCase) -> tuple[SlabCase, PeriodicArray]:
    """The case with its layer resolved and its array with horizontal layers."""
    raw = generators.GENERATORS[case.name](**case.params)
    if case.layer == "auto":  # the cut whose slab has no growing mode
        layer = stable_layer(raw).layer
        case = replace(case, layer=layer, label=f"{case.label}, layers {layer} (stable_layer)")
    return case, layer_horizontal(raw, case.layer)


def loaded_rays(rays: Iterable[Ray]) -> list[Ray]:
    """Rays that carry load into the slab (surface rays and zero shares dropped)."""
    return [
        r
        for r in rays
        if not r.surface and r.share is not None and abs(float(r.share)) >= MIN_SHARE
    ]


def _directions(rays: Sequence[Ray]) -> np.ndarray:
    return np.array([r.direction for r in rays], dtype=float).reshape(-1, 2)


@dataclass(frozen=True)
class RayComparison:
    """Measured against predicted rays that carry load.

    Attributes
    ----------
    measured, predicted : list of Ray
    pairing : list of int
        ``pairing[i]``: the predicted ray matched to measured ray ``i`` (-1: none).
    max_angle : float
        Largest angle (degrees) between matched rays (inf when the counts differ).
    share_difference : float
        Largest |share difference| over matched rays (inf when the counts differ).
    """

    measured: list[Ray]
    predicted: list[Ray]
    pairing: list[int]
    max_angle: float
    share_difference: float

    def partner(self, i: int) -> Ray | None:
        """The predicted ray matched to measured ray ``i``, or None."""
        j = self.pairing[i] if i < len(self.pairing) else -1
        return self.predicted[j] if 0 <= j < len(self.predicted) else None

    @property
    def unmatched(self) -> list[Ray]:
        """Predicted rays matched to no measured ray."""
        used = set(self.pairing[: len(self.measured)])
        return [p for j, p in enumerate(self.predicted) if j not in used]


def compare_rays(measured: Sequence[Ray], predicted: Sequence[Ray]) -> RayComparison:
    """Pair the measured with the predicted rays minimising the worst angle."""
    pairing, worst = match_lines(_directions(measured), _directions(predicted))
    share = float("inf")
    if len(measured) == len(predicted) and measured:
        share = max(
            abs(float(measured[i].share) - float(predicted[j].share)) for i, j in enumerate(pairing)
        )
    return RayComparison(list(measured), list(predicted), pairing, worst, share)


def transmitted_balance(resp: SlabResponse) -> float:
    """max over the cuts below the loaded layer of |transmitted normal force - 1|."""
    down = -resp.slab.up
    sums = np.array([float(np.sum(resp.cut(t).forces @ down)) for t in range(resp.slab.depth)])
    return float(np.max(np.abs(sums - 1.0)))


def ray_deviation(rays: np.ndarray, an: PeriodicAnalysis) -> float:
    """Largest angle (degrees) between matched rays and the engine's characteristics."""
    return match_lines(np.asarray(rays, dtype=float).reshape(-1, 2), _engine_rays(an))[1]


def _engine_rays(an: PeriodicAnalysis) -> np.ndarray:
    return np.array(an.rays).reshape(-1, 2)


@dataclass(frozen=True)
class SlabModes:
    """Bloch modes of a slab along its depth.

    Attributes
    ----------
    dispersion : Dispersion
        Over the Brillouin zone of the layer.
    growing : int
        (q, mode) pairs that grow with depth.
    small_q_deviation : float
        Largest angle (degrees) between the rays of the branches at q = 1e-4 and the
        engine's characteristics.
    """

    dispersion: Dispersion
    growing: int
    small_q_deviation: float


def slab_modes(
    arr: PeriodicArray, layer: tuple[int, int], an: PeriodicAnalysis, st: Settings
) -> SlabModes:
    """The depth modes of the slab of ``arr`` with layer vector ``layer``."""
    disp = dispersion.dispersion(arr, dispersion.brillouin_zone(arr, st.n(41, 121), layer), layer)
    sq = dispersion.small_q_rays(arr, layer)
    return SlabModes(
        disp, int(np.sum(disp.kind == "growing")), ray_deviation(np.asarray(sq["rays"]), an)
    )


@dataclass(frozen=True)
class SlabTransmission:
    """A point-loaded slab of a featured array, solved and compared with the continuum.

    Attributes
    ----------
    case : SlabCase
        With its layer resolved.
    class_ : str
        Engine class of the array.
    response : SlabResponse
        Grain-level solution of the slab of ``case.size``.
    figure_response : SlabResponse
        The slab drawn (``response`` in a quick run).
    balance : float
        See :func:`transmitted_balance`.
    characteristic_deviation : float
        Largest angle (degrees) between every predicted ray and the characteristics.
    rays : RayComparison
        Measured against predicted rays that carry load.
    modes : SlabModes
    """

    case: SlabCase
    class_: str
    response: SlabResponse
    figure_response: SlabResponse
    balance: float
    characteristic_deviation: float
    rays: RayComparison
    modes: SlabModes


def transmit(case: SlabCase, st: Settings) -> SlabTransmission:
    """Solve the point-loaded slab of one featured array and compare its rays."""
    case, arr = featured_array(case)
    an = analyze(arr)
    slab = build_slab(arr, *case.size, layer=case.layer)
    resp = solve(slab)
    every = [Ray.from_mapping(r) for r in continuum.predicted_rays(an, slab.layer_vectors[0])]
    fig_resp = resp
    if not st.quick:  # draw a slab of moderate size: the chains stay visible
        fig_resp = solve(build_slab(arr, *case.figure_size, layer=case.layer))
    return SlabTransmission(
        case=case,
        class_=an.class_,
        response=resp,
        figure_response=fig_resp,
        balance=transmitted_balance(resp),
        characteristic_deviation=ray_deviation(_directions(every), an),
        rays=compare_rays(loaded_rays(resp.rays), loaded_rays(every)),
        modes=slab_modes(arr, case.layer, an, st),
    )


@dataclass(frozen=True)
class StabilityRow:
    """Do the slab modes of one array and layer grow with depth?"""

    array: str
    class_: str
    layer: str
    growing: str
    largest: float

    def cells(self) -> list[Any]:
        """The row of the stability table (also its record in ``results.json``)."""
        return [self.array, self.class_, self.layer, self.growing, self.largest]


@dataclass(frozen=True)
class StabilitySurvey:
    """Slab modes of other GL arrays: random triangular ones and displaced honeycombs.

    Attributes
    ----------
    n : int
        Random aspherical triangular arrays.
    growing : int
        Of them, those with modes that grow with depth.
    worst : float
        Largest |lambda| per layer over them.
    rows : list of StabilityRow
    example : tuple of (str, Dispersion) or None
        The first random array with growing modes: its title and modes.
    """

    n: int
    growing: int
    worst: float
    rows: list[StabilityRow]
    example: tuple[str, Dispersion] | None

    @property
    def honeycombs(self) -> list[StabilityRow]:
        """The rows of the displaced honeycombs."""
        return [r for r in self.rows if r.array.startswith("honeycomb")]


def _random_triangular(st: Settings) -> StabilitySurvey:
    """The survey of the random aspherical triangular arrays alone (one row)."""
    n = st.n(6, 60)
    grow, worst, example = 0, 0.0, None
    for seed in st.seeds(80, n):
        arr = generators.GENERATORS["triangular"](seed=seed)
        disp = dispersion.dispersion(arr, dispersion.brillouin_zone(arr, st.n(33, 65)))
        growing = bool(np.any(disp.kind == "growing"))
        grow += int(growing)
        worst = max(worst, float(np.nanmax(np.abs(disp.lam))))
        if growing and example is None:
            fine = dispersion.dispersion(arr, dispersion.brillouin_zone(arr, st.n(41, 121)))
            example = ("GL, unstable (layer (1, 0))", fine)
    row = StabilityRow(
        f"random aspherical triangular ({n} seeds)", "GL", "(1, 0)", f"{grow} of {n}", worst
    )
    return StabilitySurvey(n, grow, worst, [row], example)


def _honeycomb_rows(st: Settings) -> list[StabilityRow]:
    """Two honeycombs with a displaced intracell contact, cut along (1, 0) and (1, 1)."""
    rows = []
    for c in ((0.08, 0.03), (0.2, 0.1)):
        arr = generators.GENERATORS["honeycomb"](c=c)
        for layer in ((1, 0), (1, 1)):
            zone = dispersion.brillouin_zone(arr, st.n(33, 65), layer)
            disp = dispersion.dispersion(arr, zone, layer)
            rows.append(
                StabilityRow(
                    f"honeycomb, c = {c}",
                    analyze(arr).class_,
                    str(layer),
                    "yes" if np.any(disp.kind == "growing") else "no",
                    float(np.nanmax(np.abs(disp.lam))),
                )
            )
    return rows


def stability(st: Settings) -> StabilitySurvey:
    """Do the slab modes of random triangular arrays and displaced honeycombs grow?"""
    survey = _random_triangular(st)
    return replace(survey, rows=survey.rows + _honeycomb_rows(st))


# ------------------------------------------------------------------- checks
def slab_checks(t: SlabTransmission) -> list[Check]:
    """Class, equilibrium, load balance, characteristics, ray directions and shares."""
    k, r = t.case.tag, t.rays
    return [
        Check(
            f"{k} slab: engine class is {t.case.expect}",
            0.0 if t.class_ == t.case.expect else 1.0,
            0.0,
            f"engine class: {t.class_}",
        ),
        Check(
            f"{k} slab: grain-level equilibrium residual",
            float(t.response.residual),
            RESIDUAL_TOL,
            "max |E x + F| over every balance equation (units of the load)",
        ),
        Check(
            f"{k} slab: load transmitted across every cut",
            t.balance,
            BALANCE_TOL,
            "max |sum of transmitted normal forces - 1| over cuts",
        ),
        Check(
            f"{k}: predicted rays along the engine's characteristics",
            t.characteristic_deviation,
            CHARACTERISTIC_TOL_DEG,
            "max angle (degrees) after matching",
        ),
        Check(
            f"{k}: measured ray directions = predicted",
            r.max_angle,
            ANGLE_TOL_DEG,
            f"max angle (degrees) between matched rays; {len(r.measured)} measured, "
            f"{len(r.predicted)} predicted",
        ),
        Check(
            f"{k}: measured load shares = predicted",
            r.share_difference,
            SHARE_TOL,
            "max |share difference| over matched rays",
        ),
    ]


def mode_checks(t: SlabTransmission) -> list[Check]:
    """No growing slab mode; the small-q modes give the characteristics."""
    k = t.case.tag
    return [
        Check(
            f"{k}: no slab mode grows with depth",
            float(t.modes.growing),
            0.0,
            "number of growing (q, mode) pairs over the Brillouin zone of the layer",
        ),
        Check(
            f"{k}: small-q slab modes give the same rays",
            t.modes.small_q_deviation,
            SMALL_Q_TOL_DEG,
            "max angle (degrees) between the rays of the "
            "dispersion branches at q = 1e-4 and the characteristics",
        ),
    ]


# --------------------------------------------------------------- formatting
TEXT = (
    "Each slab is periodic along its layers, free on top and held by fixed supports "
    "under the bottom layer; a unit force pushes on the first grain of the middle "
    "cell of the top layer, perpendicular to the layers. The grain-level forces "
    "come from the exact solution of every grain's force and torque balance (no "
    "continuum assumption); the rays are measured from the transmitted contact "
    "forces alone (`response.measure_rays`: angular distribution of the "
    "transmitted load seen from the load point, one cluster per peak, straight-line "
    "fit of each cluster's signed first moment against depth, its share of the "
    "load). The random aspherical GL array is cut along the layer vector that "
    "`solve.stable_layer` picks: most cuts of such arrays amplify short wavelengths "
    "with depth (see the stability table below). The "
    "predicted rays are those of the continuum point-load solution of force balance "
    "plus the engine's law (`continuum.predicted_rays`). Lengths are in units of "
    "the lattice spacing, forces in units of the applied load."
)


def _angle(r: Ray) -> float:
    return float(np.degrees(np.arctan2(r.direction[1], r.direction[0])))


def _ray_record(r: Ray) -> dict[str, Any]:
    return {"direction": list(map(float, r.direction)), "share": float(r.share)}


def results(t: SlabTransmission) -> dict[str, Any]:
    """One slab's numbers for ``results.json``."""
    s, r, m = t.response.slab, t.rays, t.modes
    return {
        "array": t.case.label,
        "class": t.class_,
        "width": t.case.size[0],
        "depth": t.case.size[1],
        "layer": list(t.case.layer),
        "grains": s.n_grains,
        "unknowns": s.n_unknowns,
        "residual": float(t.response.residual),
        "transmitted_balance": t.balance,
        "measured_rays": [_ray_record(x) for x in r.measured],
        "predicted_rays": [_ray_record(x) for x in r.predicted],
        "max_angle_deg": r.max_angle,
        "max_share_difference": r.share_difference,
        "dispersion": {
            "growing": m.growing,
            "small_q_ray_deviation_deg": m.small_q_deviation,
            "well_posed": bool(m.dispersion.well_posed),
        },
    }


def slabs_table(ts: Sequence[SlabTransmission]) -> Table:
    """One row per slab: size, equilibrium, load balance and ray agreement."""
    rows = [
        [
            t.case.label,
            t.class_,
            f"{t.case.size[0]} x {t.case.size[1]}",
            t.response.slab.n_grains,
            t.response.slab.n_unknowns,
            float(t.response.residual),
            t.balance,
            len(t.rays.measured),
            len(t.rays.predicted),
            t.rays.max_angle,
            t.rays.share_difference,
        ]
        for t in ts
    ]
    return Table(
        "Point-loaded slabs: size, grain-level equilibrium and rays",
        [
            "array",
            "class",
            "cells W x H",
            "grains",
            "unknowns",
            "residual",
            "load balance error",
            "measured rays",
            "predicted rays",
            "max angle (deg)",
            "max share difference",
        ],
        rows,
        key="slabs",
    )


def ray_rows(k: str, r: RayComparison) -> list[list[Any]]:
    """Measured rays with their matched prediction, then the unmatched predictions,
    as rows of the rays table of the slab named ``k``."""
    rows: list[list[Any]] = []
    for i, m in enumerate(r.measured):
        p = r.partner(i)
        if p is None:
            rows.append([k, _angle(m), None, float(m.share), None, None])
            continue
        diff = angle_between_lines_deg(np.array(m.direction), np.array(p.direction))
        rows.append([k, _angle(m), _angle(p), float(m.share), float(p.share), diff])
    rows += [[k, None, _angle(p), None, float(p.share), None] for p in r.unmatched]
    return rows


def rays_table(ts: Sequence[SlabTransmission]) -> Table:
    """Every measured and predicted ray of the slabs."""
    return Table(
        "Rays: measured from the contact forces against the continuum prediction "
        "(angles from the x axis, pointing into the slab)",
        [
            "array",
            "measured (deg)",
            "predicted (deg)",
            "measured share",
            "predicted share",
            "difference (deg)",
        ],
        [row for t in ts for row in ray_rows(t.case.tag, t.rays)],
        key="rays",
    )


def stability_table(s: StabilitySurvey) -> Table:
    """Growing slab modes of the other GL arrays."""
    return Table(
        "Other GL arrays: do slab modes grow with depth (dispersion.py, Brillouin zone "
        "of the layer)?",
        ["array", "class", "layer", "growing modes", "largest |lambda| per layer"],
        [r.cells() for r in s.rows],
        key="stability",
    )


def stability_text(s: StabilitySurvey) -> str:
    """What the survey found and why the featured GL slab is the sheared square one."""
    hc = s.honeycombs
    hc_grow = sum(r.growing == "yes" for r in hc)
    return (
        f"Stability of downward propagation. Of {s.n} random aspherical triangular arrays "
        f"(GL), {s.growing} have slab modes that grow with depth (|lambda| > 1 per layer, "
        f"up to {s.worst:.3g}); so do {hc_grow} of the {len(hc)} honeycomb slabs with a "
        "displaced intracell contact (GL) in the table. For those the top-loaded slab "
        "problem is unstable: the "
        "grain-level response of a deep slab is dominated by the growing modes rather "
        "than by the rays of the continuum solution, and the slab solver refuses deep "
        "slabs as ill-conditioned. The paper's classification says which law holds; "
        "whether a top-loaded slab of such an array transmits its load along that law's "
        "rays is a further, dynamical-stability question that it does not address. The "
        "featured GL example is therefore the sheared square array of disks, none of whose "
        "slab modes grows (checked above)."
    )


def network_figure(t: SlabTransmission) -> Figure:
    """Force network of a slab with the predicted rays drawn on it."""
    label = t.case.label
    ax = plots.plot_slab_network(t.figure_response, predicted=t.rays.predicted, title=label)
    return F.make(
        f"network-{t.case.key}",
        f"Force network of the point-loaded slab, {label}: line width and grey "
        "level grow with the contact force (units of the applied load; dotted: tensile), "
        "dashed: predicted rays, dotted: measured rays.",
        ax.figure,
    )


def profile_figure(t: SlabTransmission) -> Figure:
    """Transmitted normal force per cell against lateral position, at several depths."""
    label = t.case.label
    ax = plots.plot_profiles(t.response, depths=4, title=label)
    return F.make(
        f"profiles-{t.case.key}",
        f"Transmitted force across horizontal cuts at several depths, {label}: the "
        "load travels in peaks that move apart linearly with depth (rays).",
        ax.figure,
    )


def dispersion_figure(ts: Sequence[SlabTransmission], s: StabilitySurvey) -> Figure:
    """Re k_z and Im k_z of the slab modes of the featured arrays (and an unstable one)."""
    panels = [
        (f"{t.case.label.split(':')[0]} (layer {t.case.layer})", t.modes.dispersion) for t in ts
    ]
    if s.example is not None:
        panels.append(s.example)
    axes = plots.plot_dispersion_panels(
        panels, title="Bloch modes of the slabs along the depth (Im k_z < 0: grows with depth)"
    )
    return F.make(
        "dispersion",
        "Dispersion of the slab modes of the three featured arrays: real and imaginary "
        "parts of the depth wavevector k_z against the wavenumber q along the layers "
        "(dispersion.py). No mode of the three featured arrays grows with depth (Im k_z "
        "< 0); the last panel, where present, is a random triangular GL array whose slab "
        "modes do grow.",
        axes[0, 0].figure,
    )


def compute(sec: Section, st: Settings) -> None:
    """Slabs of two GL arrays (spheres; aspherical grains), an FPA and a DL array:
    networks, profiles, rays, dispersion; the stability of other GL arrays."""
    sec.text.append(TEXT)
    ts = []
    for case in cases(st):
        t = transmit(case, st)
        ts.append(t)
        sec.checks += slab_checks(t) + mode_checks(t)
        sec.results[t.case.key] = results(t)
        sec.figures += [network_figure(t), profile_figure(t)]
    sec.tables += [slabs_table(ts), rays_table(ts)]
    survey = stability(st)
    sec.tables.append(stability_table(survey))
    sec.results["stability"] = [r.cells() for r in survey.rows]
    sec.text.append(stability_text(survey))
    sec.figures.append(dispersion_figure(ts, survey))
