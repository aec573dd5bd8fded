"""Figures of ensembles: the spread of the ray angles or of N against the cell size.

matplotlib is imported inside the functions (through
:func:`granstress.plot.figures.new_figure`), so importing this module does not
import it. :func:`plot` draws one axes, into ``ax`` when given, and returns it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from granstress.ensembles.summary import Summary
from granstress.plot.figures import _axes, style

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["QUANTITIES", "plot"]

#: Quantity -> (key of the fit in a series of the summary, axis label).
QUANTITIES: dict[str, tuple[str, str]] = {
    "ray_spread_deg": ("ray_fit", "spread of the ray angles (degrees)"),
    "N_spread": ("N_fit", "spread of N (rms sine of the angle to the mean law)"),
}


def _label(series: Mapping[str, Any]) -> str:
    fixed = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                      for k, v in series["fixed"].items())  # fmt: skip
    return f"{series['family']}, {fixed}" if fixed else str(series["family"])


def plot(
    summary: Summary | Mapping[str, Any],
    quantity: str = "ray_spread_deg",
    ax: Axes | None = None,
    reference: bool = True,
) -> Axes:
    """Spread against the number of grains per cell M, log-log, with error bars and fits.

    Parameters
    ----------
    summary : Summary or dict
        :func:`granstress.ensembles.summary.summarise`, or its ``to_dict()``.
    quantity : {"ray_spread_deg", "N_spread"}
        Which spread.
    ax : matplotlib.axes.Axes, optional
        Draw here (default: a new figure).
    reference : bool
        Also draw the self-averaging slope ``M**(-1/2)`` through the first point.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity must be one of {sorted(QUANTITIES)}, got {quantity!r}")
    data = summary.to_dict() if isinstance(summary, Summary) else summary
    key, ylabel = QUANTITIES[quantity]
    ax = _axes(ax, 6.4, 4.4)
    drawn = 0
    first: tuple[float, float] | None = None
    largest = 0.0
    for i, s in enumerate(data["scaling"]):
        fit = s[key]
        M = np.asarray(fit["sizes"], float)
        y = np.asarray(fit["values"], float)
        e = np.asarray(fit["errors"], float)
        ok = (M > 0) & (y > 0)
        if not np.any(ok):
            continue
        st = style(i)
        label = _label(s)
        if fit["exponent"] is not None:
            label += f": exponent {fit['exponent']:.2f} ± {fit['exponent_err']:.2f}"
        ax.errorbar(
            M[ok], y[ok], yerr=np.minimum(e[ok], 0.999 * y[ok]), color=st["color"],
            marker=st["marker"], linestyle="none", capsize=3, label=label,
        )  # fmt: skip
        if fit["exponent"] is not None:
            xs = np.geomspace(M[ok].min(), M[ok].max(), 20)
            ax.plot(xs, fit["prefactor"] * xs ** fit["exponent"], color=st["color"],
                    linestyle=st["linestyle"])  # fmt: skip
        if first is None:
            first = (float(M[ok][0]), float(y[ok][0]))
        largest = max(largest, float(M[ok].max()))
        drawn += 1
    if reference and first is not None:
        m0, y0 = first
        xs = np.geomspace(m0, max(largest, 4 * m0), 10)
        ax.plot(xs, y0 * (xs / m0) ** -0.5, color="0.6", linestyle=":", label="M^(-1/2)")
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(ScalarFormatter())
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("grains per cell M")
    ax.set_ylabel(ylabel)
    if drawn > 4:  # many series: the legend beside the axes, not over the points
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    elif drawn:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no spread to show", transform=ax.transAxes, ha="center")
    return ax
