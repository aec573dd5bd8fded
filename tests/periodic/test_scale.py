"""The analysis of an array does not depend on its length unit, however extreme."""

from __future__ import annotations

import numpy as np
import pytest
from arrays import load_example

from granstress.periodic.analysis import PeriodicAnalysis


def _projector(basis: np.ndarray) -> np.ndarray:
    """Orthogonal projector on the span of the flattened matrices of ``basis``."""
    basis = np.asarray(basis)
    if len(basis) == 0:
        return np.zeros((0, 0))
    q, _ = np.linalg.qr(basis.reshape(len(basis), -1).T)
    return q @ q.T


@pytest.mark.parametrize(
    "name", ["gl-triangular-aspherical", "mixed-diamond-displaced", "honeycomb-frictional"]
)
@pytest.mark.parametrize("scale", [1e160, 1e-150, 3.7e30])
def test_extreme_length_units_give_the_same_statics(name: str, scale: float) -> None:
    a = load_example(name)
    ref = PeriodicAnalysis(a, solver="dense").compute()
    big = PeriodicAnalysis(a.transformed(scale=scale), solver="dense").compute()
    assert big.length_unit != 1.0
    assert big.input_array.lattice[0, 0] == pytest.approx(scale * a.lattice[0, 0])
    assert np.max(np.abs(big.array.lattice)) < 2.0
    assert (big.class_, big.self_stresses, big.zero_modes, big.stress_dimension) == (
        ref.class_,
        ref.self_stresses,
        ref.zero_modes,
        ref.stress_dimension,
    )
    for attr in ("allowed_stresses", "constitutive_equations", "differential_equations"):
        p, q = _projector(getattr(ref, attr)), _projector(getattr(big, attr))
        assert p.shape == q.shape and np.allclose(p, q, atol=1e-9), attr


def test_unit_sized_arrays_are_analysed_as_given() -> None:
    a = load_example("gl-triangular-aspherical")
    an = PeriodicAnalysis(a).compute()
    assert an.length_unit == 1.0 and an.array is a and an.input_array is a
