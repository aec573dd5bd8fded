"""granstress.report.sections.cubic: frictionless spheres, FPA iff orthogonal axes."""

from __future__ import annotations

import numpy as np

from granstress.model import generators
from granstress.report.sections import cubic


def test_the_section_passes_alone(section_alone):
    sec = section_alone("cubic")
    assert [f.name for f in sec.figures] == ["cubic-shear"]
    assert sec.results["fpa_mismatches"] == 0


def test_the_closed_form_vanishes_only_for_orthogonal_axes():
    assert cubic.isotropic_closed_form(np.eye(3)) < 1e-15
    assert cubic.isotropic_closed_form(np.diag([1.0, 2.0])) < 1e-15
    sweep = cubic.closed_form_sweep(2, np.array([-0.5, 0.0, 0.5]))
    assert sweep[1] < 1e-15 and sweep[0] > 0.1
    assert sweep[0] == sweep[2]


def test_a_sheared_lattice_is_gl_and_an_orthogonal_one_fpa():
    c = cubic.compare("s", 0.4, generators.cubic(shear=0.4))
    assert (c.orthogonal, c.class_, c.mismatches) == (False, "GL", 0)
    c = cubic.compare("o", None, generators.square_disks())
    assert (c.orthogonal, c.class_, c.mismatches) == (True, "FPA", 0)
    assert c.distance < 1e-9
