"""Figures of the report: a matplotlib figure rendered into a report :class:`Figure`.

The drawing is in the plot layer (:mod:`granstress.plot.figures`,
:mod:`granstress.plot.slabs`, ...); the sections call it and this module turns the
finished figure into PNG bytes held by :class:`~granstress.report.core.Figure`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from granstress.plot.figures import to_png
from granstress.report.core import Figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure as MplFigure

__all__ = ["make"]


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
