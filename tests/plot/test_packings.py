"""granstress.plot.packings: the force-law figures draw their data."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from granstress.plot import packings
from granstress.plot.figures import new_figure, to_png


def test_importing_the_module_does_not_import_matplotlib():
    code = (
        "import sys; import granstress.plot.packings; "
        "sys.exit(1 if any(m.split('.')[0] == 'matplotlib' for m in sys.modules) else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_distance_against_excess_draws_every_point_with_a_floor():
    series = {"harmonic": ([0.0, 0.1, 0.3], [0.0, 0.05, 0.3]), "hertz": ([0.2], [0.2])}
    ax = packings.prediction_distance_against_excess(series, floor=1e-15)
    lines = ax.get_lines()
    assert len(lines) == 2
    y = lines[0].get_ydata()
    assert np.allclose(y, [1e-15, 0.05, 0.3])  # zero drawn at the floor (log axis)
    assert ax.get_yscale() == "log"
    assert to_png(ax.figure)[:4] == b"\x89PNG"


def test_scaling_plot_draws_fits_into_a_given_axes():
    ax0 = new_figure().add_subplot()
    p = [1e-2, 1e-3, 1e-4]
    series = {"harmonic": (p, [0.6, 0.2, 0.06], [0.02, 0.02, 0.01])}
    ax = packings.excess_coordination_against_pressure(series, {"harmonic": (0.5, 6.0)}, ax=ax0)
    assert ax is ax0
    fit = [ln for ln in ax.get_lines() if ln.get_label().startswith("harmonic: p^")]
    assert len(fit) == 1
    x, y = fit[0].get_data()
    assert np.allclose(y, 6.0 * np.asarray(x) ** 0.5)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
