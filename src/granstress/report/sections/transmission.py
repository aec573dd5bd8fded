"""The stress-transmission section: point-loaded slabs, measured and predicted rays.

For a GL, an FPA and a DL array a finite slab is cut (:mod:`granstress.transmission.slab`),
loaded by a unit point force on the middle grain of the top layer and solved at
the grain level (:mod:`granstress.transmission.solvers`); the rays are measured from the
transmitted contact forces alone (:mod:`granstress.transmission.rays`) and compared with
the rays of the continuum point-load solution of force balance plus the engine's
law (:func:`granstress.transmission.continuum.predicted_rays`). The Bloch modes along the depth
(:mod:`granstress.transmission.dispersion`) show whether downward propagation is stable and,
near q = 0, give the rays a third time.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from granstress.periodic.analysis import analyze
from granstress.report import figures as F
from granstress.report.core import (
    Check,
    Section,
    Settings,
    Table,
    angle_between_lines_deg,
    match_lines,
    optional,
    require,
)
from granstress.transmission.rays import Ray

TRANSMISSION_PAPER = (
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

REQUIRES: tuple[str, ...] = (
    "model.generators",
    "transmission.slab",
    "transmission.solvers",
    "transmission.results",
    "transmission.continuum",
    "plot.network",
)

#: Largest accepted angle (degrees) between a measured and a predicted ray.
ANGLE_TOL_DEG = 1.0
#: Largest accepted difference of load shares.
SHARE_TOL = 0.02
#: Residual of the grain-level equilibrium (units of the load).
RESIDUAL_TOL = 1e-9


def _cases(st: Settings) -> list[dict[str, Any]]:
    """The featured arrays, their layer vector and slab sizes (width, depth)."""
    return [
        {
            "key": "gl",
            "label": "GL: frictionless disks on a sheared square lattice (shear 0.4)",
            "name": "square_disks",
            "params": {"shear": 0.4},
            "layer": (1, 1),
            "size": (60, 30) if st.quick else (480, 240),
            "expect": "GL",
            "figure_size": (60, 30),
        },
        {
            "key": "gl-aspherical",
            "label": "GL: aspherical grains, random triangular (seed 3)",
            "name": "triangular",
            "params": {"seed": 3},
            "layer": "auto",
            "size": (120, 60) if st.quick else (360, 180),
            "expect": "GL",
            "figure_size": (120, 60),
        },
        {
            "key": "fpa",
            "label": "FPA: aspherical frictionless grains, regular triangular lattice",
            "name": "triangular",
            "params": {},
            "layer": (1, 0),
            "size": (100, 25) if st.quick else (960, 240),
            "expect": "FPA",
            "figure_size": (100, 25),
        },
        {
            "key": "dl",
            "label": "DL: frictional grains on the regular honeycomb (c = 0)",
            "name": "honeycomb",
            "params": {},
            "layer": (1, 1),
            "size": (60, 30) if st.quick else (480, 240),
            "expect": "DL",
            "figure_size": (60, 30),
        },
    ]


def _loaded_rays(rays: list[dict]) -> list[dict]:
    """Rays that carry load into the slab (surface rays and zero shares dropped)."""
    out = []
    for r in rays:
        share = r.get(
            "share",
        )
        if (
            r.get(
                "surface",
            )
            or share is None
            or abs(float(share)) < 1e-6
        ):
            continue
        out.append(r)
    return out


def _layer_horizontal(arr: Any, layer: tuple[int, int]) -> Any:
    """The array rotated rigidly so that its layer vector points along +x.

    The statics are invariant under rotation; the figures then show horizontal layers
    and every angle is measured from the layers.
    """
    L = np.asarray(layer, dtype=float) @ arr.lattice
    th = -float(np.arctan2(L[1], L[0]))
    Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return arr.transformed(rotation=Q)


def _wrapped(u: np.ndarray, period: float | None) -> np.ndarray:
    if period is None:
        return u
    return (u + 0.5 * period) % period - 0.5 * period


def compute_transmission(sec: Section, st: Settings) -> None:
    """Slabs of two GL arrays (spheres; aspherical grains), an FPA and a DL array:
    networks, profiles, rays, dispersion."""
    gen = require("model.generators", "GENERATORS")
    slab_mod = require("transmission.slab", "build_slab")
    solvers = require("transmission.solvers", "solve")
    resp_mod = require("plot.network", "plot_network")
    stab = require("transmission.stability", "stable_layer")
    cont = require("transmission.continuum", "predicted_rays")
    disp_mod = optional("transmission.dispersion", "dispersion", "brillouin_zone", "small_q_rays")

    rows = []
    ray_rows = []
    disp_data = []
    sec.text.append(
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
    for case in _cases(st):
        raw = gen.GENERATORS[case["name"]](**case["params"])
        if case["layer"] == "auto":  # the cut whose slab has no growing mode
            case = {**case, "layer": stab.stable_layer(raw).layer}
            case["label"] += f", layers {case['layer']} (stable_layer)"
        arr = _layer_horizontal(raw, case["layer"])
        an = analyze(arr)
        W, H = case["size"]
        slab = slab_mod.build_slab(arr, W, H, layer=case["layer"])
        resp = solvers.solve(slab)
        lv = slab.layer_vectors[0]
        pred_all = cont.predicted_rays(an, lv)
        pred = _loaded_rays(pred_all)
        meas = _loaded_rays([r.to_dict() for r in resp.rays])
        md = np.array([r["direction"] for r in meas]).reshape(-1, 2)
        pdirs = np.array([r["direction"] for r in pred]).reshape(-1, 2)
        pairing, worst_angle = match_lines(md, pdirs)
        share_dev = float(
            "inf",
        )
        if len(meas) == len(pred) and meas:
            share_dev = max(
                abs(float(meas[i]["share"]) - float(pred[j]["share"]))
                for i, j in enumerate(pairing)
            )
        # transmitted load across every cut below the loaded layer (force balance)
        fdir = -slab.up
        sums = []
        for t in range(H):
            fv = resp.cut(t).forces
            sums.append(float(np.sum(fv @ fdir)))
        balance = float(np.max(np.abs(np.array(sums) - 1.0)))
        # predicted directions are the engine's characteristics
        eng = np.array(an.rays).reshape(-1, 2)
        all_pd = np.array([r["direction"] for r in pred_all]).reshape(-1, 2)
        _, char_dev = match_lines(all_pd, eng) if len(all_pd) == len(eng) else ([], np.inf)
        label = case["label"]
        sec.add(
            Check(
                f"{case['key'].upper()} slab: engine class is {case['expect']}",
                0.0 if an.class_ == case["expect"] else 1.0,
                0.0,
                f"engine class: {an.class_}",
            )
        )
        sec.add(
            Check(
                f"{case['key'].upper()} slab: grain-level equilibrium residual",
                float(resp.residual),
                RESIDUAL_TOL,
                "max |E x + F| over every balance equation (units of the load)",
            )
        )
        sec.add(
            Check(
                f"{case['key'].upper()} slab: load transmitted across every cut",
                balance,
                1e-9,
                "max |sum of transmitted normal forces - 1| over cuts",
            )
        )
        sec.add(
            Check(
                f"{case['key'].upper()}: predicted rays along the engine's characteristics",
                char_dev,
                1e-6,
                "max angle (degrees) after matching",
            )
        )
        sec.add(
            Check(
                f"{case['key'].upper()}: measured ray directions = predicted",
                worst_angle,
                ANGLE_TOL_DEG,
                f"max angle (degrees) between matched rays; {len(meas)} measured, "
                f"{len(pred)} predicted",
            )
        )
        sec.add(
            Check(
                f"{case['key'].upper()}: measured load shares = predicted",
                share_dev,
                SHARE_TOL,
                "max |share difference| over matched rays",
            )
        )
        for i, r in enumerate(meas):
            j = pairing[i] if i < len(pairing) else -1
            p = pred[j] if 0 <= j < len(pred) else None
            ray_rows.append(
                [
                    case["key"].upper(),
                    float(np.degrees(np.arctan2(r["direction"][1], r["direction"][0]))),
                    None
                    if p is None
                    else float(np.degrees(np.arctan2(p["direction"][1], p["direction"][0]))),
                    float(r["share"]),
                    None if p is None else float(p["share"]),
                    None
                    if p is None
                    else angle_between_lines_deg(
                        np.array(r["direction"]), np.array(p["direction"])
                    ),
                ]
            )
        for p in pred:
            if not any(pairing[i] == pred.index(p) for i in range(len(meas))):
                ray_rows.append(
                    [
                        case["key"].upper(),
                        None,
                        float(np.degrees(np.arctan2(p["direction"][1], p["direction"][0]))),
                        None,
                        float(p["share"]),
                        None,
                    ]
                )
        rows.append(
            [
                label,
                an.class_,
                f"{W} x {H}",
                slab.n_grains,
                slab.n_unknowns,
                float(resp.residual),
                balance,
                len(meas),
                len(pred),
                worst_angle,
                share_dev,
            ]
        )
        sec.results[case["key"]] = {
            "array": label,
            "class": an.class_,
            "width": W,
            "depth": H,
            "layer": list(case["layer"]),
            "grains": slab.n_grains,
            "unknowns": slab.n_unknowns,
            "residual": float(resp.residual),
            "transmitted_balance": balance,
            "measured_rays": [
                {"direction": list(map(float, r["direction"])), "share": float(r["share"])}
                for r in meas
            ],
            "predicted_rays": [
                {"direction": list(map(float, r["direction"])), "share": float(r["share"])}
                for r in pred
            ],
            "max_angle_deg": worst_angle,
            "max_share_difference": share_dev,
        }
        fig_resp = resp
        if not st.quick:  # draw a slab of moderate size: the chains stay visible
            fw, fh = case["figure_size"]
            fig_resp = solvers.solve(slab_mod.build_slab(arr, fw, fh, layer=case["layer"]))
        sec.figures.append(_network_figure(case, fig_resp, pred, resp_mod))
        sec.figures.append(_profile_figure(case, resp))
        if disp_mod is not None:
            qs = disp_mod.brillouin_zone(arr, st.n(41, 121), case["layer"])
            disp = disp_mod.dispersion(arr, qs, case["layer"])
            sq = disp_mod.small_q_rays(arr, case["layer"])
            sq_rays = np.asarray(sq["rays"]).reshape(-1, 2)
            _, sq_dev = match_lines(sq_rays, eng) if len(sq_rays) == len(eng) else ([], np.inf)
            n_grow = int(np.sum(disp.kind == "growing"))
            sec.add(
                Check(
                    f"{case['key'].upper()}: no slab mode grows with depth",
                    float(n_grow),
                    0.0,
                    "number of growing (q, mode) pairs over the Brillouin zone of the layer",
                )
            )
            sec.add(
                Check(
                    f"{case['key'].upper()}: small-q slab modes give the same rays",
                    sq_dev,
                    1e-2,
                    "max angle (degrees) between the rays of the "
                    "dispersion branches at q = 1e-4 and the characteristics",
                )
            )
            disp_data.append((case, disp))
            sec.results[case["key"]]["dispersion"] = {
                "growing": n_grow,
                "small_q_ray_deviation_deg": sq_dev,
                "well_posed": bool(disp.well_posed),
            }
    if disp_mod is None:
        sec.add(
            Check(
                "granstress.transmission.dispersion available (slab modes)",
                1.0,
                0.0,
                "module missing: no dispersion figure",
            )
        )
    sec.tables.insert(
        0,
        Table(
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
        ),
    )
    sec.tables.insert(
        1,
        Table(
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
            ray_rows,
            key="rays",
        ),
    )
    if disp_mod is not None:
        unstable = _stability(sec, st, gen, disp_mod)
        if unstable is not None:
            disp_data.append(unstable)
    if disp_data:
        sec.figures.append(_dispersion_figure(disp_data))


def _network_figure(case: dict, resp: Any, pred: list[dict], resp_mod: Any):
    """Force network of a slab with the predicted rays drawn on it."""
    s = resp.slab
    W, H = s.width[0], s.depth
    depth_len = H * s.layer_spacing
    fig = F.new_figure(7.6, 5.4)
    ax = fig.add_subplot()
    window = max(8.0, 1.6 * depth_len)
    resp_mod.plot_network(
        resp,
        ax=ax,
        predicted=[Ray.from_mapping(r) for r in pred],
        measured=True,
        window=window,
        max_segments=60_000,
        min_fraction=2e-3,
    )
    ax.set_xlabel("x (lattice spacings)")
    ax.set_ylabel("y (lattice spacings)")
    ax.set_title(f"{case['label']}\n{W} x {H} cells, unit point load", fontsize=9)
    return F.make(
        f"network-{case['key']}",
        f"Force network of the point-loaded slab, {case['label']}: line width and grey "
        "level grow with the contact force (units of the applied load; dotted: tensile), "
        "dashed: predicted rays, dotted: measured rays.",
        fig,
    )


def _profile_figure(case: dict, resp: Any):
    """Transmitted normal force per cell against lateral position, at several depths."""
    s = resp.slab
    H = s.depth
    lp = resp.load_point()
    pos = lp[0]
    fdir = -s.up
    e1 = s.lateral_axes[0]
    Lw = float(np.linalg.norm(s.layer_vectors[0]))
    period = resp.period
    fig = F.new_figure(6.4, 4.0)
    ax = fig.add_subplot()
    ts = sorted({max(1, int(round(x))) for x in np.linspace(0, H - 1, 5)[1:]})
    reach = 0.0
    for i, t in enumerate(ts):
        c = resp.cut(t)
        p, fv, h = c.points, c.forces, c.heights
        u = _wrapped(p @ e1 - pos @ e1, period)
        w = fv @ fdir
        b = np.floor(u / Lw + 0.5).astype(int)
        ub, inv = np.unique(b, return_inverse=True)
        wb = np.bincount(inv, weights=w)
        st = F.style(i)
        depth = float(pos @ s.up - h.mean())
        big = np.abs(wb) > 1e-6 * max(float(np.max(np.abs(wb))), 1e-300)
        if big.any():
            reach = max(reach, float(np.max(np.abs(ub[big] * Lw))))
        ax.plot(
            ub * Lw,
            wb,
            color=st["color"],
            linestyle=st["linestyle"],
            marker=st["marker"],
            markevery=max(1, len(ub) // 25),
            ms=4,
            label=f"depth {depth:.1f}",
        )
    if reach > 0:
        ax.set_xlim(-1.15 * reach - 2 * Lw, 1.15 * reach + 2 * Lw)
    ax.set_xlabel("lateral position from the load (lattice spacings)")
    ax.set_ylabel("transmitted normal force per cell (units of the load)")
    ax.set_title(f"Transmitted force profiles\n{case['label']}", fontsize=9)
    ax.legend(fontsize=8)
    return F.make(
        f"profiles-{case['key']}",
        f"Transmitted force across horizontal cuts at several depths, {case['label']}: the "
        "load travels in peaks that move apart linearly with depth (rays).",
        fig,
    )


def _dispersion_figure(data: list[tuple[dict, Any]]):
    """Re k_z and Im k_z of the slab modes against q for the featured arrays."""
    fig = F.new_figure(4.0 * len(data), 6.0)
    for col, (case, disp) in enumerate(data):
        ax_re = fig.add_subplot(2, len(data), col + 1)
        ax_im = fig.add_subplot(2, len(data), len(data) + col + 1)
        q = disp.q
        h = float(disp.frame.spacing)
        im_max = 0.0
        for j in range(disp.kz.shape[1]):
            st = F.style(j)
            z = disp.kz[:, j]
            re = np.array(z.real, dtype=float)
            # break the line where Re k_z wraps around the zone edge +-pi/h
            jump = np.flatnonzero(np.abs(np.diff(re)) > np.pi / h)
            re_plot = np.insert(re, jump + 1, np.nan)
            q_plot = np.insert(q, jump + 1, np.nan)
            every = max(1, len(q) // 12)
            kw = dict(
                color=st["color"],
                linestyle=st["linestyle"],
                marker=st["marker"],
                markevery=every,
                ms=3.5,
                lw=1.2,
            )
            ax_re.plot(q_plot, re_plot, label=f"mode {j + 1}", **kw)
            ax_im.plot(q, z.imag, **kw)
            finite = np.isfinite(z.imag)
            if finite.any():
                im_max = max(im_max, float(np.max(np.abs(z.imag[finite]))))
        lim = max(0.1, 1.15 * im_max)
        ax_im.set_ylim(-lim, lim)
        ax_re.set_title(case["label"].split(":")[0] + f" (layer {case['layer']})", fontsize=9)
        ax_re.set_ylabel("Re k_z (rad per lattice spacing)", fontsize=8)
        ax_im.set_ylabel("Im k_z (rad per lattice spacing)", fontsize=8)
        ax_im.set_xlabel("q along the layers (rad per lattice spacing)", fontsize=8)
        ax_im.axhline(0.0, color="0.6", lw=0.8)
        if col == 0:
            ax_re.legend(fontsize=7, ncol=2)
    fig.suptitle("Bloch modes of the slabs along the depth (Im k_z < 0: grows with depth)")
    fig.tight_layout()
    return F.make(
        "dispersion",
        "Dispersion of the slab modes of the three featured arrays: real and imaginary "
        "parts of the depth wavevector k_z against the wavenumber q along the layers "
        "(dispersion.py). No mode of the three featured arrays grows with depth (Im k_z "
        "< 0); the last panel, where present, is a random triangular GL array whose slab "
        "modes do grow.",
        fig,
    )


def _stability(sec: Section, st: Settings, gen: Any, disp_mod: Any) -> tuple[dict, Any] | None:
    """Slab modes of other GL arrays: do any grow with depth?

    Returns the dispersion of the first random triangular array with growing modes
    (for the figure), or None.
    """
    rows = []
    n = st.n(6, 60)
    grow = 0
    worst = 0.0
    example = None
    for seed in st.seeds(80, n):
        arr = gen.GENERATORS["triangular"](seed=seed)
        disp = disp_mod.dispersion(arr, disp_mod.brillouin_zone(arr, st.n(33, 65)))
        growing = bool(np.any(disp.kind == "growing"))
        grow += int(growing)
        worst = max(worst, float(np.nanmax(np.abs(disp.lam))))
        if growing and example is None:
            case = {"label": f"GL, unstable: random triangular (seed {seed})", "layer": (1, 0)}
            example = (case, disp_mod.dispersion(arr, disp_mod.brillouin_zone(arr, st.n(41, 121))))
    rows.append(
        [f"random aspherical triangular ({n} seeds)", "GL", "(1, 0)", f"{grow} of {n}", worst]
    )
    for c in ((0.08, 0.03), (0.2, 0.1)):
        arr = gen.GENERATORS["honeycomb"](c=c)
        for layer in ((1, 0), (1, 1)):
            disp = disp_mod.dispersion(
                arr, disp_mod.brillouin_zone(arr, st.n(33, 65), layer), layer
            )
            g = bool(np.any(disp.kind == "growing"))
            rows.append(
                [
                    f"honeycomb, c = {c}",
                    analyze(arr).class_,
                    str(layer),
                    "yes" if g else "no",
                    float(np.nanmax(np.abs(disp.lam))),
                ]
            )
    sec.tables.append(
        Table(
            "Other GL arrays: do slab modes grow with depth (dispersion.py, Brillouin zone "
            "of the layer)?",
            ["array", "class", "layer", "growing modes", "largest |lambda| per layer"],
            rows,
            key="stability",
        )
    )
    sec.results["stability"] = rows
    hc_rows = [
        r
        for r in rows
        if r[0].startswith(
            "honeycomb",
        )
    ]
    hc_grow = sum(r[3] == "yes" for r in hc_rows)
    sec.text.append(
        f"Stability of downward propagation. Of {n} random aspherical triangular arrays "
        f"(GL), {grow} have slab modes that grow with depth (|lambda| > 1 per layer, up to "
        f"{worst:.3g}); so do {hc_grow} of the {len(hc_rows)} honeycomb slabs with a "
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
    return example
