"""granstress.plot.figures: lazy matplotlib, one axes per function, PNG output."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from granstress.plot import figures as plots

PNG = b"\x89PNG\r\n\x1a\n"


def test_importing_the_module_does_not_import_matplotlib():
    code = (
        "import sys; import granstress.plot.figures; "
        "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'); "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_style_cycles_and_keeps_series_apart():
    n = len(plots.STYLES)
    assert plots.style(0) == plots.style(n)
    seen = {(s["linestyle"], s["marker"]) for s in map(plots.style, range(n))}
    assert len(seen) == n
    assert set(plots.style(3)) == {"color", "linestyle", "marker"}


def test_new_figure_has_an_agg_canvas_and_renders_reproducibly():
    fig = plots.new_figure(3.0, 2.0)
    assert tuple(fig.get_size_inches()) == (3.0, 2.0)
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1])
    a, b = plots.to_png(fig), plots.to_png(fig)
    assert a[:8] == PNG
    assert a == b
    assert b"Software" not in a


def _sweeps():
    ss = np.linspace(-1, 1, 5)
    return {2: (list(ss), list(ss**2)), 3: ([], [])}, {2: (ss, ss**2), 3: (ss, ss)}


CASES = {
    "polar_rays": (
        lambda ax: plots.polar_rays(
            [("a", np.array([0.0, 60.0])), ("b", np.zeros(0))], "rays", ax=ax
        ),
        {"projection": "polar"},
    ),
    "twist_residuals": (
        lambda ax: plots.twist_residuals(
            np.linspace(-0.5, 0.5, 7), np.full(7, 1e-3), np.full(7, 2e-3), 0.1, 3, ax=ax
        ),
        {},
    ),
    "shear_residuals": (lambda ax: plots.shear_residuals(*_sweeps(), ax=ax), {}),
    "mu_against_ratio": (
        lambda ax: plots.mu_against_ratio(
            (np.linspace(1, 4, 10), np.linspace(0, 1, 10)),
            [1.0, 2.0],
            [0.0, 0.35],
            [0.0, 0.35],
            ax=ax,
        ),
        {},
    ),
    "mohr_circle": (lambda ax: plots.mohr_circle(3.0, float(np.arcsin(0.5)), ax=ax), {}),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_each_plot_draws_into_a_new_figure_or_the_given_axes(name):
    draw, subplot = CASES[name]
    ax = draw(None)
    assert ax.has_data()
    assert plots.to_png(ax.figure)[:8] == PNG
    fig = plots.new_figure()
    given = fig.add_subplot(1, 2, 2, **subplot)
    assert draw(given) is given
    assert len(fig.axes) == 1
    assert given.lines


def test_the_legend_names_every_series():
    ax = plots.polar_rays([("a", np.array([10.0])), ("b", np.zeros(0))])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["a", "b: none"]
    engine, closed = _sweeps()
    ax = plots.shear_residuals(engine, closed)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["2D engine (square disks)", "2D closed form, span{a_i a_i}"]


def test_polar_legend_entries_show_marker_and_line_and_differ():
    series = [(f"s{i}", np.array([10.0 * i, 10.0 * i + 70.0])) for i in range(len(plots.STYLES))]
    ax = plots.polar_rays(series)
    handles = ax.get_legend().legend_handles
    keys = []
    for h in handles:
        assert h.get_marker() not in (None, "", "None", " "), h.get_label()
        assert h.get_linestyle() not in ("None", "", " "), h.get_label()
        keys.append((str(h.get_linestyle()), h.get_marker(), h.get_color()))
    assert len(set(keys)) == len(series)
