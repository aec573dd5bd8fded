"""Figures of the report (matplotlib, Agg canvas, no pyplot state).

Every figure is made to print in grey: sequential colour maps (``Greys``,
``viridis``) and series told apart by line style and marker as well as by colour.
Lengths are in units of the lattice spacing, forces in units of the applied load.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure as MplFigure

from granstress.report.core import Figure

#: (line style, marker) pairs that keep series apart in grey print.
STYLES: tuple[tuple[str, str], ...] = (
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
    """Keyword arguments (colour, line style, marker) of series ``i``."""
    ls, mk = STYLES[i % len(STYLES)]
    return {"color": GREYS[i % len(GREYS)], "linestyle": ls, "marker": mk}


def new_figure(width: float = 6.4, height: float = 4.0, **kwargs: Any) -> MplFigure:
    """A matplotlib figure with an Agg canvas attached (independent of pyplot)."""
    fig = MplFigure(figsize=(width, height), dpi=100, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def to_png(fig: MplFigure, dpi: int = 100) -> bytes:
    """PNG bytes of a figure (no metadata, so that runs are reproducible)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    return buf.getvalue()


def make(name: str, caption: str, fig: MplFigure) -> Figure:
    """Render ``fig`` into a report :class:`~granstress.report.core.Figure`."""
    return Figure(name=name, caption=caption, png=to_png(fig))


def polar_rays(
    series: Sequence[tuple[str, np.ndarray]],
    title: str = "",
) -> MplFigure:
    """Polar plot of ray directions (lines through the origin, defined up to sign).

    Parameters
    ----------
    series : sequence of (label, angles in degrees)
        One entry per array.
    title : str
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure(6.4, 6.4)
    ax = fig.add_subplot(projection="polar")
    n = max(len(series), 1)
    for i, (label, angles) in enumerate(series):
        st = style(i)
        r = 1.0 - 0.6 * i / n
        first = True
        for a in np.atleast_1d(angles):
            th = np.radians([a, a + 180.0])
            ax.plot(
                [th[0], 0, th[1]],
                [r, 0, r],
                color=st["color"],
                linestyle=st["linestyle"],
                linewidth=1.6,
                label=label if first else None,
            )
            ax.plot(th, [r, r], linestyle="none", marker=st["marker"], color=st["color"], ms=7)
            first = False
        if first:  # no rays: show the entry in the legend anyway
            ax.plot([], [], color=st["color"], linestyle=st["linestyle"], label=f"{label}: none")
    ax.set_rticks([])
    ax.set_thetagrids(range(0, 360, 30), labels=[f"{t}°" for t in range(0, 360, 30)])
    ax.set_title(title or "ray direction angle (degrees from the x axis)", pad=18)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2, fontsize=8, frameon=False)
    return fig
