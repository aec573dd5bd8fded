"""granstress.report.figures: a finished matplotlib figure becomes a report Figure."""

from __future__ import annotations

from granstress.plot.figures import new_figure
from granstress.report.core import Figure
from granstress.report.figures import make


def test_make_wraps_the_png_of_a_figure():
    fig = new_figure(2.0, 2.0)
    fig.add_subplot().plot([0, 1], [1, 0])
    f = make("a-figure", "A caption", fig)
    assert isinstance(f, Figure)
    assert (f.name, f.caption, f.filename) == ("a-figure", "A caption", "figures/a-figure.png")
    assert f.png.startswith(b"\x89PNG\r\n\x1a\n")
