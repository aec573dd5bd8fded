"""The contact network of one periodic cell, its measured forces and its rays.

:func:`plot_array` draws what a :class:`~granstress.model.array.PeriodicArray`
holds: the cell outline, the grains (disks of their radius when the array has
radii, dots otherwise) and every contact as a segment between the two grain
centres (to the periodic image of ``h``, so segments that cross the cell's edge run
out of it), with line widths proportional to the measured contact-force magnitude
when the array carries forces. :func:`plot_analysis` adds the characteristic
(ray) directions of the analysis as dashed lines through the cell centre, and the
class in the title. Both are what ``PeriodicArray.plot()`` and
``PeriodicAnalysis.plot()`` draw.

matplotlib is imported inside the functions (Agg canvas, no pyplot state).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.periodic.analysis import PeriodicAnalysis

__all__ = ["MAX_WIDTH", "MIN_WIDTH", "contact_widths", "plot_analysis", "plot_array", "png"]

#: Line width (points) of a contact without force, and of the weakest drawn force.
MIN_WIDTH = 0.4
#: Line width (points) of the largest contact force.
MAX_WIDTH = 4.0


def _new_axes(figsize: tuple[float, float] = (5.5, 5.0)) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def contact_widths(array: PeriodicArray) -> np.ndarray | None:
    """Line width of every contact: ``MIN_WIDTH + (MAX_WIDTH - MIN_WIDTH) |f| / max |f|``.

    Parameters
    ----------
    array : PeriodicArray

    Returns
    -------
    ndarray, shape (C,), or None
        None when the array carries no forces; contacts without a measured force
        (NaN) get ``MIN_WIDTH``.
    """
    fv = array.force_vectors
    if fv is None:
        return None
    mag = np.linalg.norm(np.asarray(fv, dtype=float), axis=1)
    known = np.isfinite(mag)
    top = float(mag[known].max()) if known.any() else 0.0
    out = np.full(array.n_contacts, MIN_WIDTH)
    if top > 0:
        out[known] = MIN_WIDTH + (MAX_WIDTH - MIN_WIDTH) * mag[known] / top
    return out


def _check_2d(array: PeriodicArray) -> None:
    if array.dimension != 2:
        raise InputError("plot", f"draws 2D arrays, got a {array.dimension}D array")


def plot_array(
    array: PeriodicArray,
    ax: Any = None,
    forces: bool = True,
    rays: Sequence[Sequence[float]] | np.ndarray | None = None,
    grains: bool = True,
    title: str | None = None,
) -> Any:
    """Draw the contact network of one cell of a 2D array.

    Parameters
    ----------
    array : PeriodicArray
        A 2D array (an import or jam result's ``array``).
    ax : matplotlib.axes.Axes, optional
        Draw here; default a new figure (Agg canvas, no pyplot state).
    forces : bool
        Line widths from the measured forces when the array carries them (the
        largest force :data:`MAX_WIDTH` points wide); False: every contact
        :data:`MIN_WIDTH` wide.
    rays : array_like, shape (r, 2), optional
        Directions drawn as dashed lines through the cell centre (the
        characteristic directions of an analysis).
    grains : bool
        Draw the grains (disks of their radius, or dots).
    title : str, optional
        Default: the counts (grains, contacts, coordination).

    Returns
    -------
    matplotlib.axes.Axes
        The axes; ``ax.collections[0]`` holds one segment per contact.

    Raises
    ------
    InputError
        For a 3D array.
    """
    _check_2d(array)
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle, Polygon

    if ax is None:
        ax = _new_axes()
    g, h = array.between[:, 0], array.between[:, 1]
    start = array.centers[g]
    end = array.centers[h] + array.translations
    segs = np.stack([start, end], axis=1)
    widths = contact_widths(array) if forces else None
    lw = widths if widths is not None else np.full(array.n_contacts, MIN_WIDTH * 2)
    lc = LineCollection(segs, linewidths=lw, colors="0.15", capstyle="round", zorder=2)
    lc.set_label("contacts" + (" (width: |f|)" if widths is not None else ""))
    ax.add_collection(lc)
    L = array.lattice
    corners = np.array([np.zeros(2), L[0], L[0] + L[1], L[1]])
    ax.add_patch(Polygon(corners, closed=True, fill=False, ec="0.6", lw=0.8, ls=":", zorder=1))
    if grains:
        radii = array.radii
        if radii is not None and np.isfinite(radii).all():
            disks = [Circle(tuple(c), float(r)) for c, r in zip(array.centers, radii, strict=True)]
            ax.add_collection(
                PatchCollection(disks, facecolors="0.92", edgecolors="0.55", lw=0.5, zorder=0)
            )
        else:
            ax.plot(array.centers[:, 0], array.centers[:, 1], "o", color="0.3", ms=4, zorder=3)
    pts = np.vstack([corners, segs.reshape(-1, 2)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if radii_pad := (float(np.nanmax(array.radii)) if array.radii is not None else 0.0):
        lo, hi = lo - radii_pad, hi + radii_pad
    if rays is not None and len(rays):
        mid = 0.5 * (L[0] + L[1])
        reach = 0.5 * float(np.linalg.norm(hi - lo))
        for i, t in enumerate(np.asarray(rays, dtype=float)):
            t = t / np.linalg.norm(t)
            a, b = mid - reach * t, mid + reach * t
            ax.plot(
                [a[0], b[0]],
                [a[1], b[1]],
                "--",
                color="tab:red",
                lw=1.3,
                zorder=4,
                label="characteristic (ray) direction" if i == 0 else None,
            )
        ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    pad = 0.03 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title is None:
        title = (
            f"{array.n_grains} grains, {array.n_contacts} contacts, z = {array.coordination:.3g}"
        )
    ax.set_title(title, fontsize=10)
    return ax


def plot_analysis(
    analysis: PeriodicAnalysis,
    ax: Any = None,
    forces: bool = True,
    rays: bool = True,
    grains: bool = True,
) -> Any:
    """Draw the analysed array: its network, measured forces and characteristic rays.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        The analysis of a 2D array.
    ax : matplotlib.axes.Axes, optional
        Draw here; default a new figure.
    forces : bool
        Line widths from the measured forces (when the array carries them).
    rays : bool
        Draw :attr:`~granstress.periodic.analysis.PeriodicAnalysis.characteristic_directions`.
    grains : bool
        Draw the grains.

    Returns
    -------
    matplotlib.axes.Axes
    """
    array = analysis.input_array
    _check_2d(array)
    title = f"class {analysis.class_}: {array.n_grains} grains, {array.n_contacts} contacts"
    mf = analysis.measured_forces if forces else None
    if getattr(mf, "pressure", None) is not None:  # complete measured forces
        title += f", p = {mf.pressure:.3g}"
    directions = analysis.characteristic_directions if rays else None
    return plot_array(array, ax=ax, forces=forces, rays=directions, grains=grains, title=title)


def png(ax: Any, dpi: int = 90) -> bytes:
    """The figure of ``ax`` as PNG bytes (for ``_repr_png_``)."""
    import io

    buf = io.BytesIO()
    ax.figure.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
