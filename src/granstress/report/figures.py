"""Figures of the report: a matplotlib figure rendered into a report :class:`Figure`.

The drawing is in :mod:`granstress.plot.figures`; this module turns a finished
figure into PNG bytes held by :class:`~granstress.report.core.Figure`.
:func:`new_figure` and :func:`style` are the plot layer's, named here for
:mod:`granstress.report.sections.transmission`, which draws its own axes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from granstress.plot.figures import new_figure, style, to_png
from granstress.report.core import Figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure as MplFigure

__all__ = ["make", "new_figure", "style"]


def make(name: str, caption: str, fig: MplFigure) -> Figure:
    """Render ``fig`` into a report :class:`~granstress.report.core.Figure`.

    Parameters
    ----------
    name : str
        File stem (``figures/<name>.png``).
    caption : str
        Caption shown under the figure.
    fig : matplotlib.figure.Figure
        The finished figure.

    Returns
    -------
    Figure
    """
    return Figure(name=name, caption=caption, png=to_png(fig))
