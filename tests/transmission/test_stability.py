"""Layer choice and stability: stable_layer, singular layer blocks at q = 0, growth
warnings."""

from __future__ import annotations

from arrays import load_example

from granstress.model.generators import generate
from granstress.transmission.dispersion import brillouin_zone, dispersion
from granstress.transmission.slab import build_slab
from granstress.transmission.solvers import fourier_layers
from granstress.transmission.stability import (
    layer_block_singularity,
    layer_verdict,
    mode_warnings,
    stable_layer,
)


def test_stable_layer_avoids_singular_and_growing_layers():
    hc = load_example("honeycomb-frictional")
    choice = stable_layer(hc)
    first = next(c for c in choice.candidates if c["layer"] == [1, 0])
    assert first["transfer_radius"] == float("inf")  # a ray runs inside the layers
    assert choice.stable and choice.layer != (1, 0)
    tri = generate("triangular", seed=3)  # grows with depth on (1, 0)
    choice = stable_layer(tri)
    grow = next(c for c in choice.candidates if c["layer"] == [1, 0])
    assert grow["transfer_radius"] > 1.1
    assert choice.stable
    s = build_slab(tri, 64, 200, layer=choice.layer)
    assert fourier_layers(s).conditioning["amplification"] < 1 + 1e-4


def test_singular_at_zero_is_decided_once_for_modes_and_respond():
    """Honeycomb cut along a_0: no mode grows, yet the layer block is singular at q = 0
    (a ray runs in the layers); the solver refuses it for the same reason."""
    import pytest

    from granstress.core.errors import SingularSystemError

    hc = load_example("honeycomb-frictional")
    why = layer_block_singularity(hc, (1, 0))
    assert why is not None and "parallel to the layers" in why and "q = 0" in why
    with pytest.raises(SingularSystemError, match="parallel to the layers"):
        fourier_layers(build_slab(hc, 40, 10))
    disp = dispersion(hc, brillouin_zone(hc, 33, (1, 0)), (1, 0))
    v = layer_verdict(hc, disp, (1, 0))
    assert not v.grows and not v.solvable
    assert v.to_dict()["singular_at_zero"] is True
    assert layer_block_singularity(hc, (1, 1)) is None
    assert layer_verdict(
        hc, dispersion(hc, brillouin_zone(hc, 33, (1, 1)), (1, 1)), (1, 1)
    ).solvable


def test_mode_warnings_skip_stable_slabs_and_name_growth():
    tri = generate("triangular", seed=3)
    assert mode_warnings(tri, 40, [1, 0], {"amplification": 1.0}) == []
    w = mode_warnings(tri, 40, [1, 0], {"amplification": 1e6})
    assert w and "grow with depth" in w[0]
    assert mode_warnings(generate("cubic"), 10, None, {}) == []
