"""The figure of a Bloch scan: log10 s_min(k) over the zone (2D) or its histogram (3D)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from granstress.model.generators import cubic, square_disks
from granstress.periodic.bloch import bloch_scan
from granstress.plot.bloch import plot_bloch


def _new_axes():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure()
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def test_2d_image_marks_the_flagged_points() -> None:
    scan = bloch_scan(square_disks(), 6)
    ax = plot_bloch(scan)
    (im,) = ax.get_images()
    data = im.get_array()
    assert data.shape == (6, 6)
    # the floppy lines q1 = 0 and q2 = 0 sit at the clipped floor, the rest well above
    q = np.arange(6) - 3
    floor = np.log10(scan.tolerance) - 1.0
    assert np.allclose(data[q == 0, :][:, q != 0], floor)
    assert np.all(data[q != 0, :][:, q != 0] > -1.0)
    assert bool(data.mask[3, 3])  # k = 0: nothing beyond the translations, left blank
    crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and len(crosses[0].get_xdata()) == len(scan.flagged) == 10
    assert "10 flagged" in ax.get_title()


def test_3d_histogram_into_given_axes() -> None:
    scan = bloch_scan(cubic(), 4)
    ax = _new_axes()
    assert plot_bloch(scan, ax, title="cubic") is ax
    assert ax.get_title() == "cubic"
    counts = sum(p.get_height() for p in ax.patches)
    assert counts == int(np.count_nonzero(scan.away))


def test_module_imports_without_matplotlib() -> None:
    code = (
        "import sys; sys.modules['matplotlib'] = None; "
        "import granstress.plot.bloch, granstress.cli.analyze"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
