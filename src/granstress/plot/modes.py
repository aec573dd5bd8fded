"""Bloch modes of a slab along its depth: Re k_z and Im k_z against q."""

from __future__ import annotations

import textwrap
from typing import Any

import numpy as np

from granstress.transmission.dispersion import Dispersion

__all__ = ["IMAG_RTOL", "plot_modes"]

#: ``|Im k_z|`` below this fraction of the zone edge ``pi/h`` is drawn as 0 (round-off).
IMAG_RTOL = 1e-9

_STYLES = ["-", "--", ":", "-."]
_MARKERS = ["o", "s", "^", "v", "D", "x", "+", "*"]
_GREYS = ["0.0", "0.35", "0.6"]


def _broken_at_wraps(q: np.ndarray, re: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Insert NaN where Re k_z jumps across the zone edge +-pi/h (a wrap, not a step).

    Parameters
    ----------
    q, re : ndarray, shape (nq,)
    h : float
        Layer spacing.

    Returns
    -------
    q, re : ndarray, shape (nq + number of wraps,)
    """
    jump = np.flatnonzero(np.abs(np.diff(re)) > np.pi / h)
    return np.insert(q.astype(float), jump + 1, np.nan), np.insert(re, jump + 1, np.nan)


def _clipped_imag(kz: np.ndarray, h: float) -> tuple[np.ndarray, bool]:
    """Im k_z with round-off (below :data:`IMAG_RTOL` of pi/h) set to 0, and whether
    every finite value is then 0 (all modes real)."""
    im = np.array(kz.imag, dtype=float)
    tol = IMAG_RTOL * np.pi / h
    small = np.isfinite(im) & (np.abs(im) < tol)
    im[small] = 0.0
    finite = np.isfinite(im)
    return im, bool(not np.any(im[finite]))


def _new_axes() -> tuple[Any, Any]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.9), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2, sharex=True)
    return axes[0], axes[1]


def plot_modes(disp: Dispersion, ax: Any = None, title: str | None = None) -> tuple[Any, Any]:
    """Draw Re k_z and Im k_z of the depth modes against q (q component 0 in 3D).

    Re k_z is broken where a branch wraps around the zone edge ``+-pi/h`` (no vertical
    spikes); ``|Im k_z|`` below :data:`IMAG_RTOL` of ``pi/h`` is round-off and drawn as
    0, and a panel whose modes are all real says so.

    Parameters
    ----------
    disp : Dispersion
        The modes, from :func:`granstress.transmission.dispersion.dispersion`.
    ax : matplotlib Axes or pair of Axes, optional
        A pair gets Re k_z and Im k_z in separate panels; a single Axes gets both (Re
        solid, Im dashed). A new figure with two panels (Agg canvas, no pyplot) is made
        when omitted.
    title : str, optional
        Figure title (wrapped, never cut).

    Returns
    -------
    tuple of Axes
        ``(ax_re, ax_im)``, the axes drawn on (the same axes twice for a single one).
    """
    if ax is None:
        ax_re, ax_im = _new_axes()
    elif isinstance(ax, (list, tuple, np.ndarray)):
        ax_re, ax_im = ax[0], ax[1]
    else:
        ax_re = ax_im = ax
    single = ax_re is ax_im
    h = float(disp.frame.spacing)
    qx = disp.q if disp.q.ndim == 1 else disp.q[:, 0]
    every = max(1, len(qx) // 12)
    all_real = True
    for j in range(disp.lam.shape[1]):
        z = disp.kz[:, j]
        kw = {
            "marker": _MARKERS[j % len(_MARKERS)],
            "markevery": every,
            "color": _GREYS[j % len(_GREYS)],
            "markersize": 4,
        }
        ls = _STYLES[j % len(_STYLES)]
        q_re, re = _broken_at_wraps(qx, np.array(z.real, dtype=float), h)
        ax_re.plot(q_re, re, linestyle=ls, label=f"mode {j + 1}", **kw)
        im, real = _clipped_imag(z, h)
        all_real &= real
        ax_im.plot(
            qx,
            im,
            linestyle="--" if single else ls,
            label=None if single else f"mode {j + 1}",
            **kw,
        )
    _label(ax_re, ax_im, single, all_real)
    if title:
        ax_re.figure.suptitle(textwrap.fill(title, 100), fontsize=9)
    return ax_re, ax_im


def _label(ax_re: Any, ax_im: Any, single: bool, all_real: bool) -> None:
    ax_re.set_xlabel("q (along the layers)")
    ax_im.set_xlabel("q (along the layers)")
    if single:
        ax_re.set_ylabel("Re k_z (solid), Im k_z (dashed)")
    else:
        ax_re.set_ylabel("Re k_z")
        ax_im.set_ylabel("Im k_z  (< 0: grows with depth)")
        ax_im.axhline(0.0, color="0.5", linewidth=0.8)
        if all_real:
            ax_im.set_ylim(-1.0, 1.0)
            ax_im.text(
                0.5,
                0.62,
                "all modes real: Im k_z = 0\n(no mode grows or decays with depth)",
                transform=ax_im.transAxes,
                ha="center",
                va="center",
                fontsize=9,
            )
    ax_re.legend(fontsize="small")
