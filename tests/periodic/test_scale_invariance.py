"""Statics is scale-invariant (lengths normalised by the array's own scale, T carries
one power of length); the closed forms never refuse a valid array."""

from __future__ import annotations

import numpy as np
import pytest
from arrays import load_example

from granstress.model.scale import normalise
from granstress.periodic.analysis import analyze
from granstress.periodic.closedforms import closed_form_report


@pytest.mark.parametrize("name", ["mixed-diamond-displaced", "dl-honeycomb-distorted"])
def test_statics_is_scale_invariant_and_T_carries_one_length(name):
    a = load_example(name)
    k = 600
    big = a.transformed(scale=2.0**k)
    norm = normalise(big)
    assert norm.scale != 1.0
    assert np.array_equal(norm.array.lattice * norm.scale, big.lattice)  # exact
    an, an_n = analyze(a), analyze(norm.array)
    assert an_n.class_ == an.class_ and an_n.self_stresses == an.self_stresses
    assert an_n.stress_dimension == an.stress_dimension
    np.testing.assert_allclose(an_n.constitutive_equations, an.constitutive_equations, atol=1e-12)
    np.testing.assert_allclose(an_n.differential_equations, an.differential_equations, atol=1e-12)
    # E(0) is scale-free, the first-order operator (T) has the dimension of a length
    s = 2.0**-3
    small = a.transformed(scale=s)
    G, Gs = (np.array(analyze(x).operator.first_order_real()) for x in (a, small))
    np.testing.assert_allclose(Gs, s * G, atol=1e-14)


def test_a_closed_form_whose_engine_side_runs_out_of_memory():
    a = load_example("triangular-frictionless")
    an = analyze(a)

    class Huge:
        class_, stress_dimension = an.class_, an.stress_dimension
        constitutive_equations = an.constitutive_equations

        @property
        def differential_equations(self):
            raise MemoryError("Unable to allocate 44.0 TiB")

    cf = closed_form_report(a, analysis=Huge())
    assert cf["applies"] is False and cf["engine_differential_equations"] is None
    assert "MemoryError" in cf["note"]
    ok = closed_form_report(a, analysis=an)
    assert ok["applies"] is True and ok["agrees"] is True
