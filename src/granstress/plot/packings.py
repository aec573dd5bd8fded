"""Figures of jammed packings: forces against geometry, coordination against pressure.

matplotlib is imported inside the functions (through :mod:`granstress.plot.figures`);
each function draws one axes, into ``ax`` when given, otherwise into a new figure, and
returns the axes. Series are told apart by marker and line style as well as grey level.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from granstress.plot.figures import new_figure, style

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["excess_coordination_against_pressure", "prediction_distance_against_excess"]


def _axes(ax: Axes | None, width: float = 6.4, height: float = 4.2) -> Axes:
    return ax if ax is not None else new_figure(width, height).add_subplot()


def prediction_distance_against_excess(
    series: Mapping[str, tuple[Sequence[float], Sequence[float]]],
    floor: float = 1e-16,
    title: str = "",
    ax: Axes | None = None,
) -> Axes:
    """Distance between measured forces and the geometry-only prediction.

    Parameters
    ----------
    series : mapping of str to (excess, distance)
        Per force law: the excess coordination ``z - z_iso`` of every packing and the
        relative distance ``|f - f_geometry| / |f|`` of its forces (log scale; values
        below ``floor`` are drawn at ``floor``).
    floor : float
        Smallest distance drawn.
    title : str
    ax : matplotlib axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    for k, (label, (dz, dist)) in enumerate(series.items()):
        st = style(k)
        y = np.maximum(np.asarray(dist, dtype=float), floor)
        ax.plot(
            np.asarray(dz, dtype=float),
            y,
            linestyle="none",
            marker=st["marker"],
            color=st["color"],
            markerfacecolor="none" if k % 2 else st["color"],
            label=label,
        )
    ax.set_yscale("log")
    ax.set_xlabel("excess coordination z - z_iso")
    ax.set_ylabel("|f - f_geometry| / |f|")
    if title:
        ax.set_title(title)
    ax.legend(frameon=False)
    return ax


def excess_coordination_against_pressure(
    series: Mapping[str, tuple[Sequence[float], Sequence[float], Sequence[float]]],
    fits: Mapping[str, tuple[float, float]] | None = None,
    title: str = "",
    ax: Axes | None = None,
) -> Axes:
    """Excess coordination against pressure, log-log, with error bars and fitted laws.

    Parameters
    ----------
    series : mapping of str to (pressure, mean, standard error)
        Per force law: the mean excess coordination over seeds at each pressure.
    fits : mapping of str to (exponent, prefactor), optional
        Fitted power laws ``dz = prefactor * p**exponent`` drawn as lines.
    title : str
    ax : matplotlib axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    for k, (label, (p, mean, err)) in enumerate(series.items()):
        st = style(k)
        p = np.asarray(p, dtype=float)
        ax.errorbar(
            p,
            np.asarray(mean, dtype=float),
            yerr=np.asarray(err, dtype=float),
            linestyle="none",
            marker=st["marker"],
            color=st["color"],
            capsize=3,
            label=label,
        )
        if fits and label in fits:
            b, a = fits[label]
            grid = np.geomspace(p.min(), p.max(), 20)
            ax.plot(
                grid,
                a * grid**b,
                linestyle=st["linestyle"],
                color=st["color"],
                label=f"{label}: p^{b:.2f}",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("pressure p")
    ax.set_ylabel("excess coordination z - z_iso")
    if title:
        ax.set_title(title)
    ax.legend(frameon=False)
    return ax
