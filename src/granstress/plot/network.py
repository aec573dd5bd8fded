"""The force network of a 2D slab response and its transmitted-force profiles.

:func:`plot_network` also draws what a user has before any slab: an array, an
import or jam result, or an analysis (the contact network of one cell,
:mod:`granstress.plot.arrays`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.plot.arrays import plot_analysis, plot_array
from granstress.transmission.rays import Ray, dot_last, wrap_lateral
from granstress.transmission.slabresponse import SlabResponse

__all__ = ["plot_network"]


@dataclass(frozen=True)
class _Network:
    """Contact segments of a response in the slab frame (x along the layers, y up)."""

    segs: np.ndarray  # (n, 2, 2), weakest first
    strength: np.ndarray  # (n,) |f| / max |f|
    tensile: np.ndarray  # (n,) bool
    fmax: float
    x0: float  # lateral position of the load (0 without a point load)
    rot: np.ndarray  # (2, 2): rows along the layers and up

    def frame(self, v: np.ndarray) -> np.ndarray:
        """Cartesian vectors in the slab frame, relative to nothing (no shift)."""
        return np.einsum("...d,kd->...k", v, self.rot)


def _segments(
    resp: SlabResponse, window: float | None, max_segments: int, min_fraction: float
) -> _Network:
    """The contacts to draw: between grain centres (supports: down to the contact point),
    unwrapped around the load point, the strongest ``max_segments`` above ``min_fraction``."""
    s = resp.slab
    geo = s.instance_geometry
    f = resp.contact_forces  # (H, n, 2)
    mag = np.linalg.norm(f, axis=-1)
    fmax = float(mag.max()) if mag.size else 1.0
    fmax = fmax if fmax > 0 else 1.0
    H = s.depth
    e1 = s.lateral_axes[0]
    rot = np.vstack([e1, s.up])

    def frame(v: np.ndarray) -> np.ndarray:
        return np.einsum("...d,kd->...k", v, rot)

    shift = frame(np.arange(H)[:, None, None] * s.stack_vector[None, None, :])
    a = frame(geo["g_center"])[None] - shift
    b = frame(geo["h_center"])[None] - shift
    sup = (np.arange(H)[:, None] + geo["span"][None, :]) >= H
    sup &= geo["span"][None, :] > 0
    pt = frame(geo["point"])[None] - shift
    low_is_g = geo["owner_is_h"][None, :, None]
    a = np.where(sup[..., None] & low_is_g, pt, a)
    b = np.where(sup[..., None] & ~low_is_g, pt, b)
    comp = np.einsum("tnd,nd->tn", f, (geo["h_center"] - geo["g_center"]))
    lp = resp.load_point()
    mask = mag > min_fraction * fmax
    x0 = 0.0
    if lp is not None:
        x0 = float(lp[0] @ e1)
        if resp.period is not None:  # unwrap around the load point: centred on it
            mid = 0.5 * (a[..., 0] + b[..., 0])
            du = wrap_lateral(mid - x0, resp.period) - (mid - x0)
            a = a + du[..., None] * np.array([1.0, 0.0])
            b = b + du[..., None] * np.array([1.0, 0.0])
        if window is not None:
            mask &= np.abs(0.5 * (a[..., 0] + b[..., 0]) - x0) <= window
    a = a - np.array([x0, 0.0])
    b = b - np.array([x0, 0.0])
    idx = np.argwhere(mask)
    if len(idx) > max_segments:
        idx = idx[np.argsort(-mag[mask])[:max_segments]]
    segs = np.stack([a[idx[:, 0], idx[:, 1]], b[idx[:, 0], idx[:, 1]]], axis=1)
    m = mag[idx[:, 0], idx[:, 1]] / fmax
    tens = comp[idx[:, 0], idx[:, 1]] < 0
    order = np.argsort(m)
    return _Network(segs[order], m[order], tens[order], fmax, x0, rot)


def _draw_segments(ax: Any, net: _Network) -> None:
    import matplotlib
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection

    cmap = matplotlib.colormaps["Greys"]
    m = net.strength
    lc = LineCollection(
        net.segs,
        linewidths=0.3 + 3.2 * m,
        colors=cmap(0.25 + 0.75 * m),
        linestyles=["dotted" if x else "solid" for x in net.tensile],
    )
    ax.add_collection(lc)
    sm = ScalarMappable(
        cmap=matplotlib.colors.ListedColormap(cmap(np.linspace(0.25, 1, 256))),
        norm=matplotlib.colors.Normalize(0, net.fmax),
    )
    ax.figure.colorbar(sm, ax=ax, label="contact force magnitude |f| (dotted: tensile)", shrink=0.8)


def _extent(resp: SlabResponse, net: _Network) -> tuple[float, float, float, float]:
    """(xlo, xhi, bottom, top) of the drawn network and the slab outline."""
    s = resp.slab
    top = float(s.cell_origin(np.zeros(1, dtype=int), 0) @ s.up + s.layer_spacing)
    bottom = float(s.cell_origin(np.zeros(1, dtype=int), s.depth - 1) @ s.up)
    segs = net.segs
    heights = np.concatenate([segs[..., 1].ravel(), [top, bottom]]) if len(segs) else None
    if heights is not None:
        top, bottom = float(heights.max()), float(heights.min())
    if len(segs):
        xs = segs[..., 0]
        return float(xs.min()) - 1.0, float(xs.max()) + 1.0, bottom, top
    return -1.0, 1.0, bottom, top


def _draw_load_and_rays(
    ax: Any,
    resp: SlabResponse,
    net: _Network,
    extent: tuple[float, float, float, float],
    predicted: Sequence[Ray],
    measured: bool,
) -> None:
    """The load arrow, the measured rays (wide, light grey) and the predicted (dashed)."""
    lp = resp.load_point()
    xlo, xhi, bottom, top = extent
    pos = net.frame(lp[0]) - np.array([net.x0, 0.0])
    F = net.frame(lp[1])
    L = max(1.0, 0.08 * (top - bottom))
    fhat = F / max(np.linalg.norm(F), 1e-300)
    ax.annotate(
        "",
        xy=pos,
        xytext=pos - L * fhat,
        arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.5},
        annotation_clip=False,
    )
    depth_len = pos[1] - bottom

    def ray(dvec: Sequence[float], style: str, color: str, lw: float, label: str | None):
        d2 = net.frame(np.asarray(dvec, dtype=float))
        if -d2[1] <= 1e-9:  # along the surface: draw along it up to the picture's edge
            end = pos + d2 * (xhi - xlo)
        else:
            end = pos + d2 * depth_len / -d2[1]
        ax.plot([pos[0], end[0]], [pos[1], end[1]], style, color=color, lw=lw, label=label)

    if measured:
        for i, r in enumerate(resp.rays):
            ray(r.direction, "-", "0.6", 3.0, "measured ray" if i == 0 else None)
    for i, r in enumerate(predicted):
        ray(r.direction, "--", "black", 1.0, "predicted ray" if i == 0 else None)
    if predicted or (measured and resp.rays):
        ax.legend(loc="lower right", fontsize=8, framealpha=0.9)


def _draw_profiles(profile_ax: Any, resp: SlabResponse, x0: float, depths: int) -> None:
    """Load-direction component of the transmitted force per cell, at a few depths."""
    s = resp.slab
    H = s.depth
    lp = resp.load_point()
    e1 = s.lateral_axes[0]
    n = max(1, min(depths, H))
    start = 0 if lp is None else resp.load.single_point.layer
    ts = np.unique(np.linspace(start, H - 1, n + 1)[1:].round().astype(int))
    fdir = (lp[1] / np.linalg.norm(lp[1])) if lp is not None else -s.up
    styles = ["-", "--", "-.", ":"]
    Lw = float(np.linalg.norm(s.layer_vectors[0]))
    for i, tt in enumerate(ts):
        c = resp.cut(int(tt))
        u = dot_last(c.points, e1)
        if lp is not None:
            u = wrap_lateral(u - x0, resp.period)
        w = dot_last(c.forces, fdir)
        # sum per cell-width bin for a readable curve
        ub, inv = np.unique(np.floor(u / Lw).astype(int), return_inverse=True)
        wb = np.bincount(inv, weights=w)
        label = (
            f"below layer {tt} (depth {lp[0] @ s.up - c.heights.mean():.3g})"
            if lp is not None
            else f"below layer {tt}"
        )
        profile_ax.plot(
            (ub + 0.5) * Lw,
            wb,
            styles[i % 4],
            color=str(0.6 * i / max(1, len(ts) - 1)),
            label=label,
        )
    profile_ax.set_xlabel(
        "lateral position relative to the load" if lp is not None else "lateral position"
    )
    profile_ax.set_ylabel("transmitted force along the load, per cell")
    profile_ax.set_title("transmitted force profiles")
    profile_ax.legend(fontsize=8)


def plot_network(
    resp: SlabResponse | PeriodicArray | PeriodicAnalysis | Any,
    ax: Any = None,
    predicted: Sequence[Ray] | bool | None = True,
    measured: bool = True,
    profile_ax: Any = None,
    depths: int = 4,
    window: float | None = None,
    max_segments: int = 200_000,
    min_fraction: float = 1e-3,
) -> Any:
    """Draw the force network of a 2D slab response (and the transmitted profiles).

    The slab is drawn with its layers horizontal (x along the layer vector, y along the
    layer normal). Contacts are drawn between grain centres (supports: down to the
    contact point), the line width growing with the force magnitude and the shade from
    light to dark grey (tensile contacts dotted). Predicted rays are dashed black lines
    from the load point, measured rays wide light-grey lines under them. When
    ``profile_ax`` is given, or no ``ax`` is given (a two-panel figure is made), the
    load-direction component of the transmitted force at a few depths is plotted
    against the lateral position.

    Given an array (or an import or jam result, a path: anything
    :func:`granstress.model.inputs.as_array` takes) or an analysis instead of a slab
    response, draws the contact network of one cell
    (:func:`~granstress.plot.arrays.plot_array`,
    :func:`~granstress.plot.arrays.plot_analysis`: measured forces as line widths, the
    analysis' rays dashed); the slab options do not apply then.

    Parameters
    ----------
    resp : SlabResponse, PeriodicArray, PeriodicAnalysis, ImportResult or JamResult
        A solved 2D slab, or what stands for an array.
    ax : matplotlib Axes, optional
        Axes of the network; default a new two-panel figure (Agg canvas, no pyplot).
    predicted : sequence of Ray or bool
        Rays to draw dashed (``True``: ``resp.predicted_rays``).
    measured : bool
        Draw the measured rays.
    profile_ax : matplotlib Axes, optional
        Axes of the profiles.
    depths : int
        Number of profiles.
    window : float, optional
        Half-width (length units) of the drawn region around the load point.
    max_segments : int
        At most this many contacts, the strongest first.
    min_fraction : float
        Contacts below this fraction of the largest force are not drawn.

    Returns
    -------
    matplotlib.axes.Axes
        The axes of the network (``.figure`` is the figure).

    Raises
    ------
    InputError
        For a 3D slab or array.
    """
    if isinstance(resp, PeriodicAnalysis):
        return plot_analysis(resp, ax=ax)
    if not isinstance(resp, SlabResponse):
        from granstress.model.inputs import as_array

        return plot_array(as_array(resp, what="resp"), ax=ax)
    s = resp.slab
    if s.dimension != 2:
        raise InputError("plot", "plot_network draws 2D slabs")
    own = ax is None
    if own:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(12, 5.5))
        FigureCanvasAgg(fig)
        ax, profile_ax = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.6, 1.0]})
    net = _segments(resp, window, max_segments, min_fraction)
    _draw_segments(ax, net)
    extent = _extent(resp, net)
    xlo, xhi, bottom, top = extent
    ax.axhline(top, color="0.75", lw=0.8)
    ax.axhline(bottom, color="0.75", lw=0.8)
    lp = resp.load_point()
    if lp is not None:
        pr = resp.predicted_rays if predicted is True else list(predicted or [])
        _draw_load_and_rays(ax, resp, net, extent, pr, measured)
    pad = 0.05 * (top - bottom) + 0.5
    ax.set_xlim(xlo, xhi)
    ax.set_ylim(bottom - pad, top + pad + (0.1 * (top - bottom) if lp is not None else 0.0))
    ax.set_aspect("equal")
    ax.set_xlabel("position along the layers" + (" from the load" if lp is not None else ""))
    ax.set_ylabel("height above the bottom layer")
    ax.set_title(f"force network: {s.width[0]} x {s.depth} cells, max |f| = {net.fmax:.3g}")
    if profile_ax is not None:
        _draw_profiles(profile_ax, resp, net.x0, depths)
    if own:
        ax.figure.tight_layout()
    return ax
