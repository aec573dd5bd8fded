"""Figures of point-loaded 2D slabs: the force network, transmitted-force profiles and
the Bloch modes of several slabs side by side.

Each function follows ``plot(..., ax=None)``: it draws into the given axes, or into a
new figure (Agg canvas, no pyplot state) when ``ax`` is ``None``, and returns the
axes; the figure is ``.figure`` of them. matplotlib is imported inside the functions.
Lengths are in units of the lattice spacing, forces in units of the applied load.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from granstress.plot.figures import new_figure, style
from granstress.plot.modes import plot_modes
from granstress.plot.network import plot_network
from granstress.transmission.dispersion import Dispersion
from granstress.transmission.rays import Ray, wrap_lateral
from granstress.transmission.slabresponse import SlabResponse

__all__ = ["plot_dispersion_panels", "plot_profiles", "plot_slab_network"]


def plot_slab_network(
    resp: SlabResponse,
    ax: Any = None,
    predicted: Sequence[Ray] = (),
    title: str | None = None,
) -> Any:
    """The force network of a point-loaded slab around the load, with its rays.

    :func:`granstress.plot.network.plot_network` on one axes, limited to a window of
    1.6 times the slab's depth (at least 8) on either side of the load and to the
    60 000 strongest contacts above 0.2 % of the largest force; measured rays wide
    light grey, ``predicted`` dashed.

    Parameters
    ----------
    resp : SlabResponse
        A solved, point-loaded 2D slab.
    ax : matplotlib Axes, optional
        Default: a new 7.6 x 5.4 inch figure.
    predicted : sequence of Ray
        Rays drawn dashed from the load point.
    title : str, optional
        First line of the title; the second gives the slab's size.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        ax = new_figure(7.6, 5.4).add_subplot()
    s = resp.slab
    plot_network(
        resp,
        ax=ax,
        predicted=list(predicted),
        measured=True,
        window=max(8.0, 1.6 * s.depth * s.layer_spacing),
        max_segments=60_000,
        min_fraction=2e-3,
    )
    ax.set_xlabel("x (lattice spacings)")
    ax.set_ylabel("y (lattice spacings)")
    size = f"{s.width[0]} x {s.depth} cells, unit point load"
    ax.set_title(size if title is None else f"{title}\n{size}", fontsize=9)
    return ax


def _cell_sums(resp: SlabResponse, t: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Transmitted normal force across the cut below layer ``t``, summed per cell.

    Returns
    -------
    x : ndarray, shape (n,)
        Lateral cell centres relative to the load (the load's cell at 0).
    w : ndarray, shape (n,)
        Force along ``-up`` per cell.
    depth : float
        Mean depth of the cut below the load point.
    """
    s = resp.slab
    pos = resp.load_point()[0]
    e1 = s.lateral_axes[0]
    cell = float(np.linalg.norm(s.layer_vectors[0]))
    c = resp.cut(t)
    u = wrap_lateral(c.points @ e1 - pos @ e1, resp.period)
    b = np.floor(u / cell + 0.5).astype(int)
    ub, inv = np.unique(b, return_inverse=True)
    w = np.bincount(inv, weights=c.forces @ -s.up)
    return ub * cell, w, float(pos @ s.up - c.heights.mean())


def plot_profiles(
    resp: SlabResponse,
    ax: Any = None,
    depths: int = 4,
    title: str | None = None,
) -> Any:
    """Transmitted normal force per cell against the lateral position, at a few depths.

    The cuts are spread evenly below the loaded layer down to the bottom; the force
    across each is summed per cell width, centred on the load's cell. The lateral
    range is that of the non-zero cells, with a margin.

    Parameters
    ----------
    resp : SlabResponse
        A solved, point-loaded 2D slab.
    ax : matplotlib Axes, optional
        Default: a new 6.4 x 4 inch figure.
    depths : int
        Number of cuts (fewer on a shallow slab).
    title : str, optional
        Second line of the title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        ax = new_figure(6.4, 4.0).add_subplot()
    H = resp.slab.depth
    cell = float(np.linalg.norm(resp.slab.layer_vectors[0]))
    ts = sorted({max(1, int(round(x))) for x in np.linspace(0, H - 1, depths + 1)[1:]})
    reach = 0.0
    for i, t in enumerate(ts):
        x, w, depth = _cell_sums(resp, t)
        big = np.abs(w) > 1e-6 * max(float(np.max(np.abs(w))), 1e-300)
        if big.any():
            reach = max(reach, float(np.max(np.abs(x[big]))))
        ax.plot(
            x,
            w,
            **style(i),
            markevery=max(1, len(x) // 25),
            ms=4,
            label=f"depth {depth:.1f}",
        )
    if reach > 0:
        ax.set_xlim(-1.15 * reach - 2 * cell, 1.15 * reach + 2 * cell)
    ax.set_xlabel("lateral position from the load (lattice spacings)")
    ax.set_ylabel("transmitted normal force per cell (units of the load)")
    head = "Transmitted force profiles"
    ax.set_title(head if title is None else f"{head}\n{title}", fontsize=9)
    ax.legend(fontsize=8)
    return ax


def plot_dispersion_panels(
    panels: Sequence[tuple[str, Dispersion]],
    ax: Any = None,
    title: str | None = None,
) -> np.ndarray:
    """Re k_z (top row) and Im k_z (bottom row) of the slab modes of several slabs.

    One column per slab, each drawn by :func:`granstress.plot.modes.plot_modes`; the
    Im k_z axis is symmetric about 0 and the mode legend is shown in the first column.

    Parameters
    ----------
    panels : sequence of (str, Dispersion)
        Column title and the modes of one slab.
    ax : ndarray of matplotlib Axes, shape (2, len(panels)), optional
        Default: a new figure, 4 inches wide per column.
    title : str, optional
        Figure title.

    Returns
    -------
    ndarray of matplotlib Axes, shape (2, len(panels))
    """
    n = len(panels)
    own = ax is None
    if own:
        ax = new_figure(4.0 * n, 6.0).subplots(2, n, squeeze=False)
    axes = np.asarray(ax, dtype=object).reshape(2, n)
    for col, (head, disp) in enumerate(panels):
        ax_re, ax_im = plot_modes(disp, ax=(axes[0, col], axes[1, col]))
        if not ax_im.texts:  # some mode is complex: symmetric range around 0
            im = np.abs(disp.kz.imag)
            im_max = float(np.max(im[np.isfinite(im)], initial=0.0))
            lim = max(0.1, 1.15 * im_max)
            ax_im.set_ylim(-lim, lim)
        ax_re.set_title(head, fontsize=9)
        ax_re.set_xlabel("")
        ax_re.set_ylabel("Re k_z (rad per lattice spacing)", fontsize=8)
        ax_im.set_ylabel("Im k_z (rad per lattice spacing)", fontsize=8)
        ax_im.set_xlabel("q along the layers (rad per lattice spacing)", fontsize=8)
        if col == 0:
            ax_re.legend(fontsize=7, ncol=2)
        elif ax_re.get_legend() is not None:
            ax_re.get_legend().remove()
    fig = axes[0, 0].figure
    if title:
        fig.suptitle(title)
    if own:
        fig.tight_layout()
    return axes
