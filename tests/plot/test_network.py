"""The force-network figure of a 2D slab response."""

from __future__ import annotations

import pytest
from slabcases import triangular

from granstress.core.errors import InputError
from granstress.model.generators import generate
from granstress.plot.network import plot_network
from granstress.transmission.slab import build_slab
from granstress.transmission.solvers import solve


def test_plot_network_draws_two_panels(tmp_path):
    s = build_slab(triangular(), 40, 12)
    r = solve(s)
    ax = plot_network(r)
    fig = ax.figure
    assert len(fig.axes) >= 2
    out = tmp_path / "net.png"
    fig.savefig(out)
    assert out.stat().st_size > 1000


def test_plot_network_draws_into_a_given_ax():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    r = solve(build_slab(triangular(), 30, 10))
    fig = Figure()
    FigureCanvasAgg(fig)
    ax, pax = fig.subplots(1, 2)
    out = plot_network(r, ax=ax, profile_ax=pax, predicted=r.predicted_rays, window=8.0)
    assert out is ax
    assert ax.collections and pax.lines
    labels = ax.get_legend_handles_labels()[1]
    assert "measured ray" in labels and "predicted ray" in labels


def test_no_pyplot_state_and_3d_refused():
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    plot_network(solve(build_slab(triangular(), 20, 6)))
    assert plt.get_fignums() == before
    s3 = build_slab(generate("cubic"), 6, 3, layer=((1, -1, 0), (0, 1, -1)))
    with pytest.raises(InputError, match="2D"):
        plot_network(solve(s3))
