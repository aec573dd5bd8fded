"""The contact network of a cell: PeriodicArray.plot, PeriodicAnalysis.plot, plot_network."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import granstress as gs
from granstress.plot import plot_network
from granstress.plot.arrays import MAX_WIDTH, MIN_WIDTH, contact_widths

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"


@pytest.fixture(scope="module")
def packing():
    return gs.import_packing(
        DATA / "jammed-disks.dump", contacts=DATA / "jammed-disks.contacts"
    ).array


def _network(ax):
    from matplotlib.collections import LineCollection

    (lc,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    return lc


def test_array_plot_draws_one_segment_per_contact_with_force_widths(packing):
    ax = packing.plot()
    lc = _network(ax)
    segs = lc.get_segments()
    assert len(segs) == packing.n_contacts
    # each segment joins the two centres (h in its periodic image): its length is the
    # branch vector's
    lengths = np.array([np.linalg.norm(s[1] - s[0]) for s in segs])
    assert np.allclose(lengths, np.linalg.norm(packing.branch_vectors, axis=1))
    widths = np.asarray(lc.get_linewidths())
    mag = np.linalg.norm(packing.force_vectors, axis=1)
    # widths are affine in |f|: the strongest contact is MAX_WIDTH wide
    assert widths[np.argmax(mag)] == pytest.approx(MAX_WIDTH)
    assert np.allclose(widths, MIN_WIDTH + (MAX_WIDTH - MIN_WIDTH) * mag / mag.max())
    assert np.corrcoef(widths, mag)[0, 1] > 0.999


def test_without_forces_every_contact_is_as_wide():
    a = gs.load_array(ROOT / "examples" / "fpa-square-disks.json")
    assert contact_widths(a) is None
    widths = np.asarray(_network(a.plot()).get_linewidths())
    assert len(set(widths.tolist())) == 1


def test_analysis_plot_draws_the_rays_over_the_network():
    an = gs.analyze(ROOT / "examples" / "gl-triangular-aspherical.json")
    ax = an.plot()
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert len(dashed) == len(an.characteristic_directions) == 2
    for ln, t in zip(dashed, an.characteristic_directions, strict=True):
        x, y = ln.get_xdata(), ln.get_ydata()
        d = np.array([x[1] - x[0], y[1] - y[0]])
        assert abs(abs(d @ t) / np.linalg.norm(d) - 1) < 1e-12  # drawn along t
    assert "class GL" in ax.get_title()
    assert len(_network(ax).get_segments()) == an.array.n_contacts


def test_plot_network_takes_arrays_results_and_analyses(packing):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    assert plot_network(packing, ax=ax) is ax
    assert len(_network(ax).get_segments()) == packing.n_contacts
    res = gs.import_packing(DATA / "jammed-disks.dump")
    assert len(_network(plot_network(res)).get_segments()) == res.array.n_contacts
    an = gs.analyze(res)
    assert "hyperstatic" in plot_network(an).get_title()


def test_reprs_summarise_and_pngs_are_pictures(packing):
    r = repr(packing)
    assert r.startswith("<PeriodicArray 2D, 64 grains, 149 contacts") and "with forces" in r
    an = gs.analyze(packing)
    ra = repr(an)
    assert "class hyperstatic" in ra and f"{an.self_stresses} self-stress" in ra
    assert "gap ratio" in ra
    assert packing._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    assert an._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"


def test_3d_arrays_are_refused_with_an_input_error():
    a = gs.load_array(ROOT / "examples" / "cubic-spheres.json")
    with pytest.raises(gs.InputError, match="2D"):
        a.plot()
    assert a._repr_png_() is None


def test_no_pyplot_state(packing):
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    packing.plot()
    gs.analyze(packing).plot()
    assert plt.get_fignums() == before
