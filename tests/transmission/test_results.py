"""Slab responses: cut profiles, transmitted profiles, stresses and grain sums."""

from __future__ import annotations

import numpy as np
import pytest
from slabcases import triangular

from granstress.transmission.slab import build_slab
from granstress.transmission.slabresponse import CutProfile, TransmittedProfile
from granstress.transmission.solvers import solve


def test_stress_windows_and_gaussian_field():
    s = build_slab(triangular(), 24, 16)
    r = solve(s, s.distributed_load([0.0, -1.0]))
    win = r.stress_windows((4, 4))
    sig = win["sigma"]
    assert sig.shape == (4, 6, 2, 2)
    width = s.width[0] * np.linalg.norm(s.layer_vectors[0])
    bulk = sig[1:]  # below the top window: uniform, sigma . up = traction
    assert np.allclose(bulk[..., 1, 1], -1.0 / width, atol=1e-12)
    assert np.allclose(bulk[..., 0, 1], 0.0, atol=1e-12)
    assert np.allclose(bulk, np.swapaxes(bulk, -1, -2), atol=1e-12)
    field = r.stress_field(2.0)
    V = s.cell.volume
    total_w = sig.sum(axis=(0, 1)) * 16 * V
    total_g = field["sigma"].sum(axis=(0, 1)) * V
    assert np.allclose(total_w, total_g, atol=1e-10)
    gs = r.grain_force_sum()
    assert gs.shape == (16, 24, 1)
    # a uniform load on a laterally periodic slab: every grain of a layer carries the same
    # force sum, the same in every layer below the top; a top grain lacks the contacts
    # above it, which carry half of a bulk grain's sum
    assert np.allclose(gs, gs[:, :1], rtol=1e-10, atol=0.0)
    assert gs[1, 0, 0] > 0 and np.allclose(gs[1:], gs[1, 0, 0], rtol=1e-10, atol=0.0)
    assert gs[0, 0, 0] == pytest.approx(0.5 * gs[1, 0, 0], rel=1e-10)


def test_cut_profiles_add_up_to_the_load():
    s = build_slab(triangular(), 20, 8)
    r = solve(s)
    c = r.cut(3)
    assert isinstance(c, CutProfile) and c.layer == 3
    assert c.points.shape == c.forces.shape and c.heights.shape == (len(c.points),)
    assert np.allclose(c.total, [0.0, -1.0], atol=1e-12)
    assert np.isfinite(c.height)
    assert [x.layer for x in r.cuts([1, 5])] == [1, 5]
    prof = r.transmitted_profile([2, 6])
    assert isinstance(prof, TransmittedProfile) and prof.layers == [2, 6]
    assert prof.forces.shape == (2, 20, 2) and prof.centers.shape == (20, 1)
    assert np.allclose(prof.forces.sum(axis=1), [0.0, -1.0], atol=1e-12)
    assert set(prof.to_dict()) == {"layers", "heights", "forces", "centers"}
    assert set(c.to_dict()) == {"layer", "points", "forces", "heights"}
