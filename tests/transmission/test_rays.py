"""Rays measured from the grain-level forces of 2D slabs against the continuum, and the
typed ray results."""

from __future__ import annotations

import json

import numpy as np
import pytest
from arrays import load_example
from slabcases import angle_between, gl_triangular, match_rays, square_disks, triangular

from granstress.core.errors import SingularSystemError
from granstress.core.serialize import dumps
from granstress.model.generators import generate
from granstress.periodic.analysis import analyze
from granstress.transmission.rays import Ray, RayMeasurement
from granstress.transmission.slab import build_slab
from granstress.transmission.solvers import fourier_layers, solve
from granstress.transmission.stability import stable_layer


def test_square_disks_transmit_straight_down():
    s = build_slab(square_disks(), 24, 12)
    with pytest.raises(SingularSystemError, match="parallel to the layers"):
        solve(s)
    with pytest.raises(SingularSystemError):
        solve(s, method="splu")
    r = solve(s, singular="lstsq")
    assert r.residual < 1e-12
    assert len(r.rays) == 1
    assert np.allclose(r.rays[0].direction, [0.0, -1.0], atol=1e-10)
    assert abs(r.rays[0].share - 1.0) < 1e-10
    # every vertical contact under the load carries the unit load, nothing else does
    f = r.contact_forces
    assert abs(np.max(np.abs(f[..., 1])) - 1.0) < 1e-12
    assert np.max(np.abs(f[..., 0])) < 1e-12


def test_square_disks_on_diagonal_layers_split_the_load():
    s = build_slab(square_disks(), 40, 12, layer=(1, 1))
    r = solve(s)
    match_rays(r.rays, [np.array([1.0, 0.0]), np.array([0.0, -1.0])], 1e-6)
    assert all(abs(x.share - 0.5) < 1e-9 for x in r.rays)


def test_honeycomb_spec_example():
    """Rays along the three lattice directions: with layers along a_0 the 0-degree ray
    runs in the layers, whose block is then singular; the least-squares response and
    the (1, 1) layers show the other rays."""
    arr = load_example("honeycomb-frictional")
    an = analyze(arr)
    assert len(an.rays) == 3
    s = build_slab(arr, 60, 30)
    with pytest.raises(SingularSystemError, match="parallel to the layers"):
        solve(s)
    r = solve(s, singular="lstsq")
    a1 = arr.lattice[1] / np.linalg.norm(arr.lattice[1])
    a2 = arr.lattice[1] - arr.lattice[0]
    a2 = a2 / np.linalg.norm(a2)
    match_rays(r.rays, [-a1, -a2], 0.01)
    assert abs(sum(x.share for x in r.rays) - 1.0) < 1e-3
    s11 = build_slab(arr, 60, 30, layer=(1, 1))
    r11 = solve(s11)
    assert r11.residual < 1e-12
    a0 = arr.lattice[0] / np.linalg.norm(arr.lattice[0])
    match_rays(r11.rays, [-t if t @ s11.up > 0 else t for t in (a0, a1, a2)], 1e-6)
    assert abs(sum(x.share for x in r11.rays) - 1.0) < 1e-9
    pred = r11.predicted_rays
    if pred and all(p.share is not None for p in pred):
        for m in r11.rays:
            p = min(pred, key=lambda p: angle_between(p.direction, m.direction))
            assert abs(p.share - m.share) < 1e-3


def test_regular_triangular_chains_and_shares():
    """Rays along the bond a_0 + a_1 (60 deg) and the zig-zag a_1 - a_0 (150 deg); a unit
    vertical load splits as 3/4 and 1/4 of its vertical component (orthogonal rays)."""
    s = build_slab(triangular(), 200, 60)
    r = solve(s)
    an = analyze(s.array)
    expected = [(-t if t @ s.up > 0 else t) for t in an.rays]
    match_rays(r.rays, expected, 1e-6)
    lat = s.array.lattice
    bonds = [lat[0] + lat[1], lat[1] - lat[0]]
    for e in expected:
        assert min(min(angle_between(e, v), angle_between(e, -v)) for v in bonds) < 1e-6
    shares = sorted(x.share for x in r.rays)
    assert np.allclose(shares, [0.25, 0.75], atol=1e-9)
    chain = np.sort(np.linalg.norm(r.contact_forces, axis=-1).ravel())[-1]
    assert abs(chain - np.sqrt(3) / 2) < 1e-9  # the 60-degree chain carries cos(30 deg)


def test_gl_triangular_ray_angles_match_analysis():
    arr = gl_triangular()
    an = analyze(arr)
    assert an.class_ == "GL" and len(an.rays) == 2
    s = build_slab(arr, 300, 80, layer=(1, 2))
    fl = fourier_layers(s)
    assert abs(fl.conditioning["transfer_radius"] - 1.0) < 1e-9
    r = solve(s)
    expected = [(-t if t @ s.up > 0 else t) for t in an.rays]
    match_rays(r.rays, expected, 0.02)
    for m in r.rays:  # the cluster's force is along its ray (uniaxial ray stress)
        assert min(angle_between(m.force_direction, e) for e in expected) < 0.02
    assert abs(sum(x.share for x in r.rays) - 1.0) < 1e-6
    # load shares: grain level against the continuum amplitudes (F = sum f_i t_i)
    pred = r.predicted_rays
    assert len(pred) == 2
    for m in r.rays:
        p = min(pred, key=lambda p: angle_between(p.direction, m.direction))
        assert angle_between(p.direction, m.direction) < 0.02
        assert abs(p.share - m.share) < 1e-4


@pytest.mark.slow
def test_unseen_random_gl_arrays_agree_with_the_continuum():
    """Random GL triangular arrays (generator seeds 0..39), each cut along the layer
    vector chosen by ``stable_layer`` and about 40 lattice spacings deep: the rays
    measured from the grain-level forces against the continuum prediction.

    A ray carries the uniaxial stress t t, so the force its contacts transmit is along
    t (``force_direction``); the track of its first moment (``direction``) is fitted
    independently. Rays at grazing angles to the layers spread into fans and can split
    into extra clusters: at most a few of the arrays may show such a split.
    """
    n_stable = n_split = 0
    track_err = []
    for seed in range(40):
        arr = generate("triangular", seed=seed)
        choice = stable_layer(arr)
        if not choice.stable:
            continue
        n_stable += 1
        L = np.array(choice.layer) @ arr.lattice
        h = arr.volume / np.linalg.norm(L)
        H = int(np.ceil(40.0 / h))
        W = int(np.ceil(320.0 / np.linalg.norm(L)))
        r = solve(build_slab(arr, W, H, layer=choice.layer))
        assert r.residual < 1e-10
        pred, meas = r.predicted_rays, r.rays
        assert len(pred) == 2 and abs(sum(p.share for p in pred) - 1) < 1e-12
        if len(meas) != len(pred):
            n_split += 1
            continue
        for m in meas:
            p = min(pred, key=lambda p: angle_between(p.direction, m.direction))
            assert angle_between(m.force_direction, p.direction) < 0.2
            assert abs(m.share - p.share) < 2e-3
            track_err.append(angle_between(m.direction, p.direction))
    assert n_stable >= 25
    assert n_split <= 0.15 * n_stable
    assert max(track_err) < 0.25
    assert np.median(track_err) < 0.01


def test_ray_to_dict_writes_the_set_fields_in_order():
    r = Ray((0.0, -1.0), 1.0, angle_deg=-90.0, force_direction=(0.0, -1.0), fit_rms=0.0, cuts=3)
    assert list(r.to_dict()) == [
        "direction",
        "share",
        "angle_deg",
        "force_direction",
        "fit_rms",
        "cuts",
    ]
    assert r.to_dict()["direction"] == [0.0, -1.0]
    assert r.brief() == {"direction": [0.0, -1.0], "share": 1.0}
    p = {
        "direction": [0.6, -0.8],
        "share": 0.5,
        "amplitude": 0.6,
        "tension": False,
        "surface": False,
        "angle_deg": -53.1,
    }
    assert Ray.from_mapping(p).to_dict() == p
    assert list(Ray.from_mapping(p).to_dict()) == list(p)
    with pytest.raises(TypeError, match="not fields"):
        Ray.from_mapping({**p, "colour": 1})


def test_ray_measurement_to_dict_keeps_the_json_of_respond():
    r = solve(build_slab(triangular(), 120, 40))
    meas = r.ray_measurement
    assert isinstance(meas, RayMeasurement) and all(isinstance(x, Ray) for x in meas.rays)
    d = meas.to_dict()
    assert list(d) == ["rays", "unassigned", "cuts_used"]
    assert d["rays"][0]["direction"] == list(meas.rays[0].direction)
    assert json.loads(dumps(meas)) == json.loads(dumps(d))
    few = RayMeasurement([], note="too few", cuts_used=2)
    assert list(few.to_dict()) == ["rays", "note", "cuts_used"]
    none3d = RayMeasurement([], note="none", unassigned=1.0, cuts_used=5, weights="normal")
    assert list(none3d.to_dict()) == ["rays", "unassigned", "cuts_used", "weights", "note"]
    assert r.to_dict()["predicted_rays"] == [p.to_dict() for p in r.predicted_rays]
