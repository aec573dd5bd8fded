"""Tensile contacts in slab responses: how many contacts pull and how hard, for the
reference array, its flipped normals, a streamed solve and gravity."""

from __future__ import annotations

import numpy as np
import pytest
from slabcases import triangle_array, triangular

from granstress.transmission import respond
from granstress.transmission.slabresponse import TENSION_RTOL


def _normal_forces(resp) -> np.ndarray:
    r = resp.response
    starts = r.slab.layout.first_col[:-1]
    return np.stack(
        [np.add.reduceat(r.x[t] * r._normal_weights(t), starts) for t in range(r.slab.depth)]
    )


@pytest.mark.parametrize("flip", [False, True])
def test_contacts_that_point_the_wrong_way_are_reported_in_tension(flip):
    up = respond(triangle_array(False), 40, 12)
    resp = respond(triangle_array(flip), 40, 12)
    t = resp.response.tension
    fn = _normal_forces(resp)
    tol = TENSION_RTOL * t.load
    assert t.contacts == fn.size == 40 * 12 * 3
    assert t.in_tension == int(np.count_nonzero(fn < -tol))
    assert t.max_tensile_force == pytest.approx(max(0.0, float(-fn.min())), abs=1e-15)
    # reversing every normal turns each compressive contact into a tensile one
    n_comp = int(np.count_nonzero(_normal_forces(up) > tol))
    n_tens = int(np.count_nonzero(_normal_forces(up) < -tol))
    assert t.in_tension == (n_comp if flip else n_tens) > 0
    assert any("carry tension" in w for w in resp.warnings)
    assert "cohesionless packing" in t.warning()
    if flip:
        assert t.in_tension > up.response.tension.in_tension and t.relative > 0.5
    d = resp.to_dict()["tension"]
    assert d["share"] == pytest.approx(t.in_tension / t.contacts)
    assert d["max_tensile_relative"] == pytest.approx(t.relative)


def test_a_streamed_response_counts_the_kept_layers(tmp_path):
    resp = respond(triangle_array(True), 40, 30, stream_depths=True, depths=[0, 10, 20])
    t = resp.response.tension
    kept = len(resp.response.layers)
    assert 3 <= kept < 30 and t.layers == "kept" and t.contacts == kept * 40 * 3
    assert t.in_tension > 0
    assert "of the kept layers" in t.warning()


def test_gravity_and_the_rotated_normals_of_the_reference_array():
    g = respond(triangle_array(False), 30, 10, load="gravity")
    assert g.response.tension.load == pytest.approx(30 * 10)  # the total weight
    r = respond(triangular(), 40, 12)  # normals rotated away from the bonds
    assert r.response.tension.in_tension == 12  # one tensile contact per layer
    assert r.response.tension.relative == pytest.approx(0.5397, abs=1e-3)
    assert "12 of 1440 contacts" in r.response.tension.warning()
