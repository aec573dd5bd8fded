"""granstress.report.sections.fcc: the six circuit equations of distorted fcc."""

from __future__ import annotations

from granstress.report.core import Settings
from granstress.report.sections import fcc


def test_the_section_passes_alone(section_alone):
    sec = section_alone("fcc")
    assert sec.results["stress_dimensions"] == {3: 10}
    assert len(sec.tables[0].rows) == fcc.N_SAMPLES


def test_one_array_has_three_independent_circuit_equations():
    c = fcc.compare(11)
    assert c.rank == 3 and c.stress_dimension == 3
    assert c.singular_values.shape == (6,) and c.singular_values[0] == 1.0
    assert c.distance < 1e-9 and c.circuit_residual < 1e-10


def test_the_note_appears_only_where_the_paper_scaling_is_missing():
    e = fcc.ensemble(Settings(quick=True))
    assert (fcc.scaling_note(e) is None) == (e.n_paper == e.n)
    e.comparisons = [c for c in e.comparisons if c.paper_distance is not None]
    e.n = len(e.comparisons)
    assert fcc.scaling_note(e) is None
