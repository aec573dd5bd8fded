"""The figure of the depth modes: Re k_z and Im k_z against q."""

from __future__ import annotations

import numpy as np
from arrays import honeycomb, load_example

from granstress.plot.modes import plot_modes
from granstress.transmission.dispersion import brillouin_zone, dispersion


def _new_axes(n: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure()
    FigureCanvasAgg(fig)
    return fig.subplots(1, n) if n > 1 else fig.add_subplot()


def test_plot_modes_labels_styles_and_given_axes():
    a = honeycomb((0.02, 0.0))
    D = dispersion(a, brillouin_zone(a, 9, (1, 1)), (1, 1))
    ax_re, ax_im = plot_modes(D)
    assert ax_re.get_ylabel() == "Re k_z" and "Im k_z" in ax_im.get_ylabel()
    assert ax_re.get_xlabel().startswith("q")
    styles = {ln.get_linestyle() for ln in ax_re.get_lines()}
    assert len(styles) > 1
    ax = _new_axes()
    assert plot_modes(D, ax) == (ax, ax)
    assert len(ax.get_lines()) == 2 * D.lam.shape[1]
    pair = _new_axes(2)
    out = plot_modes(D, pair, title="x" * 150)
    assert out == (pair[0], pair[1])
    assert pair[0].figure._suptitle.get_text().count("\n") >= 1  # wrapped, not cut


def test_wraps_are_broken_and_round_off_is_zero():
    hc = load_example("honeycomb-frictional")
    D = dispersion(hc, brillouin_zone(hc, 65, (1, 1)), (1, 1))
    ax_re, ax_im = plot_modes(D)
    h = D.frame.spacing
    for ln in ax_re.get_lines():
        y = np.asarray(ln.get_ydata(), dtype=float)
        ok = np.isfinite(y[:-1]) & np.isfinite(y[1:])
        assert np.all(np.abs(np.diff(y)[ok]) <= np.pi / h)  # no vertical spike at the edge
    for ln in ax_im.get_lines():
        y = np.asarray(ln.get_ydata(), dtype=float)
        assert np.all(y[np.isfinite(y)] == 0.0)  # 1e-13 round-off is drawn as 0
    assert any("all modes real" in t.get_text() for t in ax_im.texts)
