"""granstress.plot.slabs: network, profiles and mode panels of point-loaded slabs."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from arrays import honeycomb
from slabcases import triangular

from granstress.plot import slabs
from granstress.plot.figures import new_figure
from granstress.transmission.dispersion import brillouin_zone, dispersion
from granstress.transmission.rays import Ray
from granstress.transmission.slab import build_slab
from granstress.transmission.solvers import solve


@pytest.fixture(scope="module")
def resp():
    return solve(build_slab(triangular(), 30, 10))


def test_importing_the_module_does_not_import_matplotlib():
    code = (
        "import sys; import granstress.plot.slabs; "
        "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'); "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_network_into_a_new_and_a_given_axes(resp):
    pred = [Ray.from_mapping(r.to_dict()) for r in resp.predicted_rays]
    ax = slabs.plot_slab_network(resp, predicted=pred, title="FPA triangle")
    assert ax.figure.get_size_inches() == pytest.approx([7.6, 5.4])
    assert ax.get_title() == "FPA triangle\n30 x 10 cells, unit point load"
    assert ax.collections and ax.get_xlabel() == "x (lattice spacings)"
    assert {"measured ray", "predicted ray"} <= set(ax.get_legend_handles_labels()[1])
    given = new_figure(3, 3).add_subplot()
    assert slabs.plot_slab_network(resp, ax=given) is given
    assert given.get_title() == "30 x 10 cells, unit point load"
    assert "predicted ray" not in given.get_legend_handles_labels()[1]


def test_profiles_carry_the_whole_load_at_every_depth(resp):
    ax = slabs.plot_profiles(resp, title="FPA")
    lines = ax.get_lines()
    assert len(lines) == 4 and ax.get_title() == "Transmitted force profiles\nFPA"
    depths = [float(ln.get_label().split()[1]) for ln in lines]
    assert depths == sorted(depths) and depths[0] > 0
    for ln in lines:
        x, w = ln.get_xdata(), ln.get_ydata()
        assert np.sum(w) == pytest.approx(1.0, abs=1e-9)  # force balance across the cut
        assert np.all(np.diff(x) > 0)
    lo, hi = ax.get_xlim()
    assert lo == pytest.approx(-hi)  # centred on the load
    given = new_figure(3, 3).add_subplot()
    assert slabs.plot_profiles(resp, ax=given, depths=2) is given
    assert len(given.get_lines()) == 2


def _disp(c):
    a = honeycomb(c)
    return dispersion(a, brillouin_zone(a, 17, (1, 1)), (1, 1))


def test_mode_panels_one_column_per_slab():
    real, grows = _disp((0.0, 0.0)), _disp((0.2, 0.1))
    assert np.any(grows.kind == "growing")
    axes = slabs.plot_dispersion_panels([("DL", real), ("GL", grows)], title="modes")
    assert axes.shape == (2, 2)
    assert [a.get_title() for a in axes[0]] == ["DL", "GL"]
    assert axes[0, 0].get_legend() is not None and axes[0, 1].get_legend() is None
    assert axes[0, 0].figure._suptitle.get_text() == "modes"
    # real modes: the panel says so; growing ones: Im k_z range symmetric around 0
    assert any("all modes real" in t.get_text() for t in axes[1, 0].texts)
    assert not axes[1, 1].texts
    im = np.abs(grows.kz.imag[np.isfinite(grows.kz.imag)])
    assert axes[1, 1].get_ylim() == pytest.approx((-1.15 * im.max(), 1.15 * im.max()))
    assert min(min(ln.get_ydata()) for ln in axes[1, 1].get_lines()) < 0  # a growing branch
    fig = new_figure(4, 6)
    given = fig.subplots(2, 1)
    out = slabs.plot_dispersion_panels([("DL", real)], ax=given)
    assert out.shape == (2, 1) and out[0, 0] is given[0] and out[1, 0] is given[1]
    assert len(given[0].get_lines()) == real.kz.shape[1]
