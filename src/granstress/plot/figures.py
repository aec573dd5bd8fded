"""Figures of the reproduction report (matplotlib, Agg canvas, no pyplot state).

Every figure is made to print in grey: sequential colour maps (``Greys``,
``viridis``) and series told apart by line style and marker as well as by colour.
Lengths are in units of the lattice spacing, forces in units of the applied load.

matplotlib is imported inside the functions, so importing this module does not
import it. Each ``plot``-style function draws one axes: into ``ax`` when given,
otherwise into a new figure (:func:`new_figure`), and returns the axes; the figure
is ``ax.figure`` and :func:`to_png` renders it.

Examples
--------
>>> import numpy as np
>>> from granstress.plot.figures import polar_rays, to_png
>>> ax = polar_rays([("honeycomb", np.array([0.0, 60.0, 120.0]))])
>>> to_png(ax.figure)[:4]
b'\\x89PNG'
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure as MplFigure

__all__ = [
    "GREYS",
    "STYLES",
    "mohr_circle",
    "mu_against_ratio",
    "new_figure",
    "polar_rays",
    "shear_residuals",
    "style",
    "to_png",
    "twist_residuals",
]

#: (line style, marker) pairs that keep series apart in grey print.
STYLES: tuple[tuple[Any, str], ...] = (
    ("-", "o"),
    ("--", "s"),
    (":", "^"),
    ("-.", "D"),
    ((0, (5, 1, 1, 1, 1, 1)), "v"),
    ((0, (1, 3)), "x"),
    ((0, (8, 3)), "P"),
    ((0, (3, 1, 1, 1)), "*"),
)

#: Grey levels (dark to light) matching :data:`STYLES`.
GREYS: tuple[str, ...] = ("0.0", "0.35", "0.55", "0.2", "0.45", "0.65", "0.1", "0.3")


def style(i: int) -> dict[str, Any]:
    """Keyword arguments (colour, line style, marker) of series ``i``.

    Parameters
    ----------
    i : int
        Index of the series (cycles through :data:`STYLES`).

    Returns
    -------
    dict
        ``color``, ``linestyle`` and ``marker``.
    """
    ls, mk = STYLES[i % len(STYLES)]
    return {"color": GREYS[i % len(GREYS)], "linestyle": ls, "marker": mk}


def new_figure(width: float = 6.4, height: float = 4.0, **kwargs: Any) -> MplFigure:
    """A matplotlib figure with an Agg canvas attached (independent of pyplot).

    Parameters
    ----------
    width, height : float
        Size in inches (100 dpi).
    **kwargs
        Passed to :class:`matplotlib.figure.Figure`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def to_png(fig: MplFigure, dpi: int = 100) -> bytes:
    """PNG bytes of a figure (no metadata, so that runs are reproducible).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : int

    Returns
    -------
    bytes
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    return buf.getvalue()


def _axes(ax: Axes | None, width: float, height: float, **subplot: Any) -> Axes:
    """``ax``, or the axes of a new figure of the given size."""
    if ax is not None:
        return ax
    return new_figure(width, height).add_subplot(**subplot)


def polar_rays(
    series: Sequence[tuple[str, np.ndarray]],
    title: str = "",
    ax: Axes | None = None,
) -> Axes:
    """Polar plot of ray directions (lines through the origin, defined up to sign).

    Parameters
    ----------
    series : sequence of (str, ndarray of shape (n_rays,))
        One entry per array: its label and its ray angles in degrees from the x axis.
    title : str
        Axes title.
    ax : matplotlib axes with polar projection, optional
        Where to draw (default: a new 6.4 x 6.4 in figure).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax, 6.4, 6.4, projection="polar")
    n = max(len(series), 1)
    for i, (label, angles) in enumerate(series):
        st = style(i)
        r = 1.0 - 0.6 * i / n
        first = True
        for a in np.atleast_1d(angles):
            th = np.radians([a, a + 180.0])
            # one line through the origin, its two ends marked (so that the legend
            # entry shows both the line style and the marker of the series)
            ax.plot(
                [th[0], 0, th[1]],
                [r, 0, r],
                color=st["color"],
                linestyle=st["linestyle"],
                marker=st["marker"],
                markevery=[0, 2],
                ms=7,
                linewidth=1.6,
                label=label if first else None,
            )
            first = False
        if first:  # no rays: show the entry in the legend anyway
            ax.plot(
                [],
                [],
                color=st["color"],
                linestyle=st["linestyle"],
                marker=st["marker"],
                label=f"{label}: none",
            )
    ax.set_rticks([])
    ax.set_thetagrids(range(0, 360, 30), labels=[f"{t}°" for t in range(0, 360, 30)])
    ax.set_title(title or "ray direction angle (degrees from the x axis)", pad=18)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2, fontsize=8, frameon=False)
    return ax


def twist_residuals(
    twist: np.ndarray,
    engine: np.ndarray,
    closed: np.ndarray,
    root: float,
    seed: int,
    ax: Axes | None = None,
) -> Axes:
    """Isotropic residual of a triangular array against the common twist of its normals.

    Parameters
    ----------
    twist : ndarray, shape (n,)
        Twist angles (rad).
    engine : ndarray, shape (n,)
        The engine's isotropic residual at each twist (markers).
    closed : ndarray, shape (n,)
        The closed form ``|Tr P| / (sqrt2 |sym P|)`` at each twist (line).
    root : float
        The twist where ``Tr P = 0`` (vertical line).
    seed : int
        Seed of the geometry (in the title).
    ax : matplotlib axes, optional
        Where to draw (default: a new 6.4 x 4 in figure).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax, 6.4, 4.0)
    ax.semilogy(
        twist,
        np.maximum(closed, 1e-17),
        "-",
        color="0.4",
        lw=2.5,
        label="closed form |Tr P| / (sqrt2 |sym P|), eq. 8",
    )
    ax.semilogy(
        twist,
        np.maximum(engine, 1e-17),
        linestyle="none",
        marker="o",
        mfc="none",
        color="0.0",
        label="engine: distance of isotropic stress to supported",
    )
    ax.axvline(root, color="0.5", ls=":", label=f"Tr P = 0 at twist {root:.4f} rad")
    ax.set_xlabel("common twist of the contact normals (rad)")
    ax.set_ylabel("isotropic residual (dimensionless)")
    ax.set_title(f"Triangular array (seed {seed}): FPA exactly where Tr P = 0")
    ax.legend(fontsize=8)
    return ax


def shear_residuals(
    engine: Mapping[int, tuple[Sequence[float], Sequence[float]]],
    closed: Mapping[int, tuple[np.ndarray, np.ndarray]],
    ax: Axes | None = None,
) -> Axes:
    """Isotropic residual of sphere lattices against their shear, engine and closed form.

    Parameters
    ----------
    engine : mapping of int to (sequence of float, sequence of float)
        Per dimension (2: square disks, 3: cubic spheres), the shears and the
        engine's isotropic residuals (markers); an empty sweep is left out.
    closed : mapping of int to (ndarray of shape (m,), ndarray of shape (m,))
        Per dimension, a fine grid of shears and the closed-form residual (line).
    ax : matplotlib axes, optional
        Where to draw (default: a new 6.4 x 4 in figure).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax, 6.4, 4.0)
    for i, (d, (shear, residual)) in enumerate(engine.items()):
        if not len(shear):
            continue
        stl = style(i)
        ax.plot(
            shear,
            residual,
            label=f"{d}D engine ({'square disks' if d == 2 else 'cubic spheres'})",
            linestyle="none",
            marker=stl["marker"],
            color=stl["color"],
            mfc="none",
        )
        ss, cl = closed[d]
        ax.plot(
            ss,
            cl,
            linestyle=stl["linestyle"],
            color=stl["color"],
            label=f"{d}D closed form, span{{a_i a_i}}",
        )
    ax.set_xlabel("shear of the lattice (units of the lattice spacing)")
    ax.set_ylabel("isotropic residual (dimensionless)")
    ax.set_title("Spheres on a sheared cubic lattice: FPA only when orthogonal")
    ax.legend(fontsize=8)
    return ax


def mu_against_ratio(
    curve: tuple[np.ndarray, np.ndarray],
    ratios: Sequence[float],
    tan_phi: Sequence[float],
    search: Sequence[float],
    ax: Axes | None = None,
) -> Axes:
    """The friction coefficient of eq. 16 against the principal stress ratio.

    Parameters
    ----------
    curve : (ndarray of shape (m,), ndarray of shape (m,))
        Ratios and eq. 16 on a fine grid (line).
    ratios : sequence of float, length n
        The ratios of the table.
    tan_phi : sequence of float, length n
        tan of the Mohr-Coulomb angle at each ratio (circles).
    search : sequence of float, length n
        Largest shear-to-normal ratio found by a search over planes (crosses).
    ax : matplotlib axes, optional
        Where to draw (default: a new 6.4 x 4 in figure).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax, 6.4, 4.0)
    ax.plot(curve[0], curve[1], "-", color="0.2", label="eq. 16")
    ax.plot(
        ratios,
        tan_phi,
        linestyle="none",
        marker="o",
        mfc="none",
        color="0.0",
        label="tan phi, Mohr-Coulomb (mohr.py)",
    )
    ax.plot(
        ratios,
        search,
        linestyle="none",
        marker="x",
        color="0.45",
        label="max |tau|/|sigma_n| (search)",
    )
    ax.set_xlabel("principal stress ratio s1/s2 (dimensionless)")
    ax.set_ylabel("friction coefficient mu (dimensionless)")
    ax.legend(fontsize=8)
    ax.set_title("mu of eq. 16 is tan of the Mohr-Coulomb angle")
    return ax


def mohr_circle(ratio: float, phi: float, ax: Axes | None = None) -> Axes:
    """The Mohr circle of principal stresses ``ratio`` and 1 and its tangent from the origin.

    Parameters
    ----------
    ratio : float
        Principal stress ratio s1/s2 (> 1); stresses in units of s2.
    phi : float
        Mohr-Coulomb angle (rad) of that ratio: the slope angle of the tangent.
    ax : matplotlib axes, optional
        Where to draw (default: a new 4.8 x 4 in figure).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax, 4.8, 4.0)
    cen, rad = (ratio + 1) / 2, (ratio - 1) / 2
    t = np.linspace(0, np.pi, 200)
    ax.plot(cen + rad * np.cos(t), rad * np.sin(t), "-", color="0.0", label="Mohr circle")
    xs = np.linspace(0, ratio + 0.3, 10)
    ax.plot(
        xs, np.tan(phi) * xs, "--", color="0.4", label=f"tangent, phi = {np.degrees(phi):.2f} deg"
    )
    xt = cen * np.cos(phi) ** 2
    ax.plot(
        [xt],
        [np.tan(phi) * xt],
        marker="s",
        color="0.2",
        linestyle="none",
        label="plane of limiting friction",
    )
    ax.set_xlabel("normal stress |sigma_n| (units of s2)")
    ax.set_ylabel("shear stress |tau| (units of s2)")
    ax.set_aspect("equal")
    ax.set_xlim(0, ratio + 0.3)
    ax.set_ylim(0, rad * 2.0)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"s1/s2 = {ratio:g}")
    return ax
