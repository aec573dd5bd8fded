"""One layer basis: the depth modes (``layer_frame``) and the slab solver
(``layer_basis``) cut every array with the same stacking vector."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.model.generators import DIMENSIONS, GENERATORS, generate
from granstress.transmission.dispersion import layer_frame
from granstress.transmission.slab import layer_basis

LAYERS_2D = [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (3, -2), (-5, 3), (-1000, 1)]
LAYERS_3D = [((1, 0, 0), (0, 1, 0)), ((1, 1, 0), (0, 0, 1)), ((1, 0, 1), (0, 1, 1)),
             ((2, 1, 0), (0, 0, 1))]  # fmt: skip


def _cases():
    for name in GENERATORS:
        for layer in LAYERS_2D if DIMENSIONS[name] == 2 else LAYERS_3D:
            yield name, layer


@pytest.mark.parametrize(("name", "layer"), list(_cases()))
def test_modes_and_slabs_pick_the_same_stacking_vector(name, layer):
    array = generate(name)
    frame = layer_frame(array, layer)
    U = layer_basis(array, layer)
    np.testing.assert_array_equal(frame.basis, U)
    assert round(abs(np.linalg.det(U))) == 1
    np.testing.assert_array_equal(U[:-1], np.atleast_2d(layer))
    M = U[-1] @ array.lattice
    np.testing.assert_allclose(frame.stacking, M)
    assert frame.spacing > 0  # the stacking vector is on the top side of the layers
    # reduced: its in-layer part is within half a layer vector of the normal
    Lc = U[:-1] @ array.lattice
    coef = np.linalg.lstsq(Lc.T, M - (M @ frame.down) * frame.down, rcond=None)[0]
    assert np.all(np.abs(coef) <= 0.5 + 1e-9)
