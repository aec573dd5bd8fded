"""granstress.report.sections.counting: z_m and the number of supported stresses."""

from __future__ import annotations

import numpy as np

from granstress.model import generators
from granstress.report.core import Settings
from granstress.report.sections import counting


def test_the_section_passes_alone(section_alone):
    sec = section_alone("counting")
    assert [t.key for t in sec.tables] == ["counting", "m_independence"]
    assert len(sec.checks) == 2 * len(counting.COUNT_ROWS) + 3


def test_the_paper_formula():
    assert [counting.paper_zm(d, "1", False) for d in (2, 3)] == [6, 12]
    assert [counting.paper_zm(d, "d", False) for d in (2, 3)] == [3, 4]
    assert [counting.paper_zm(d, "1", True) for d in (2, 3)] == [4, 6]
    assert counting.paper_constraints(3, False) == 6
    assert counting.paper_constraints(3, True) == 3


def test_counts_follow_the_table_of_arrays():
    rows = counting.count_arrays(Settings(quick=True))
    assert [r.label for r in rows] == [c[0] for c in counting.COUNT_ROWS]
    by = {r.label.split(" (")[0]: r for r in rows}
    assert by["triangular"].zm_engine == by["triangular"].zm_paper == 6
    assert by["disks on a triangle"].class_ == "hyperstatic"
    assert counting.counting_results(rows)[0]["z_m_paper"] == 6


def test_perturbed_moves_every_grain_and_keeps_the_contacts():
    base = generators.square_disks(shear=0.3).supercell(np.diag([2, 1]))
    moved = counting.perturbed(base, np.random.default_rng(0), 0.03)
    assert moved.n_grains == base.n_grains and moved.n_contacts == base.n_contacts
    assert np.all(np.abs(moved.centers - base.centers) > 0)
    np.testing.assert_array_equal(moved.between, base.between)


def test_supercells_grow_with_the_full_run():
    for d in (2, 3):
        quick, full = counting.supercells(d, True), counting.supercells(d, False)
        assert len(full) > len(quick) and all(s.shape == (d, d) for s in full)
        dets = [abs(round(np.linalg.det(s))) for s in quick]
        assert dets == sorted(dets)
