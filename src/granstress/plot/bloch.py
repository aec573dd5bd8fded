"""The smallest singular value of E(k) over the Brillouin zone (a Bloch scan)."""

from __future__ import annotations

from typing import Any

import numpy as np

from granstress.periodic.bloch import BlochScan

__all__ = ["plot_bloch"]


def _new_axes() -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def _log_values(scan: BlochScan) -> np.ndarray:
    """log10 s_min per point, zero modes clipped to one decade below the tolerance;
    NaN where nothing is left (k = 0 of a cell whose only zero modes are translations)."""
    s = np.asarray(scan.smallest, dtype=float)
    floor = float(np.log10(scan.tolerance)) - 1.0
    v = np.full(s.shape, np.nan)
    ok = np.isfinite(s)
    v[ok] = np.log10(np.maximum(s[ok], 10.0**floor))
    return v


def plot_bloch(scan: BlochScan, ax: Any = None, title: str | None = None) -> Any:
    """Draw the smallest singular value s_min(k) of a :class:`BlochScan`.

    2D: an image of ``log10 s_min`` over the fractional wavevectors (q1, q2), with
    the flagged Bloch zero modes (k != 0) marked by crosses and k = 0 by a circle.
    3D: a histogram of ``log10 s_min`` over the grid points k != 0, with the
    zero-mode tolerance as a vertical line.

    Parameters
    ----------
    scan : BlochScan
        The scan.
    ax : matplotlib Axes, optional
        Where to draw; a new figure (Agg canvas, no pyplot state) when None.
    title : str, optional
        Axes title (default: the grid and the verdict).

    Returns
    -------
    matplotlib Axes
    """
    if ax is None:
        ax = _new_axes()
    vals = _log_values(scan)
    N = scan.grid
    verdict = "rigid tiling" if scan.rigid_tiling else f"{len(scan.flagged)} flagged point(s)"
    if scan.dimension == 2:
        q = scan.fractional
        lo, hi = q.min(axis=0) - 0.5 / N, q.max(axis=0) + 0.5 / N
        img = vals.reshape(N, N).T  # rows: q2, columns: q1
        import matplotlib as mpl

        cmap = mpl.colormaps["viridis"].with_extremes(bad="white")
        im = ax.imshow(
            np.ma.masked_invalid(img),
            origin="lower",
            extent=(lo[0], hi[0], lo[1], hi[1]),
            cmap=cmap,
            interpolation="nearest",
            aspect="auto",
        )
        ax.figure.colorbar(im, ax=ax, label=r"$\log_{10} s_{\min}(k)$")
        f = scan.flagged
        if len(f):
            ax.plot(q[f, 0], q[f, 1], "x", color="red", ms=7, mew=1.5, label="Bloch zero mode")
            ax.legend(loc="upper right", fontsize="small")
        ax.plot([0.0], [0.0], "o", mfc="none", mec="0.5", ms=8)
        ax.set_xlabel(r"$q_1$ ($k = q_1 b_1 + q_2 b_2$)")
        ax.set_ylabel(r"$q_2$")
    else:
        away = vals[scan.away & np.isfinite(vals)]
        bins = max(10, min(60, int(np.sqrt(len(away))) * 2))
        ax.hist(away, bins=bins, color="0.4")
        ax.axvline(np.log10(scan.tolerance), color="red", ls="--", label="zero-mode tolerance")
        ax.set_xlabel(r"$\log_{10} s_{\min}(k)$, $k \neq 0$")
        ax.set_ylabel("grid points")
        ax.legend(loc="upper right", fontsize="small")
    ax.set_title(title if title is not None else f"Bloch scan, {N}^{scan.dimension}: {verdict}")
    return ax
