"""Solvers of the slab system: FFT, SuperLU and spsolve agree, balance every grain,
superpose; conditioning, streaming, walls and floors."""

from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest
from arrays import load_example
from slabcases import fcc, gl_triangular, square_disks, triangular

from granstress.core.errors import InputError, SingularSystemError
from granstress.periodic.analysis import analyze
from granstress.transmission.slab import build_slab
from granstress.transmission.solvers import common, fourier, fourier_layers, solve, stream


def _cases(rng):
    return [
        ("triangular", triangular(), 16, 9, None),
        ("gl-triangular", gl_triangular(), 14, 8, (1, 2)),
        ("honeycomb", load_example("honeycomb-frictional"), 12, 7, (1, 1)),
        ("fcc", fcc(rng), (5, 6), 3, None),
        ("cubic-111", load_example("cubic-spheres"), 6, 4, ((1, -1, 0), (0, 1, -1))),
    ]


def test_fast_solvers_equal_spsolve_and_balance_every_grain(rng):
    for name, arr, W, H, layer in _cases(rng):
        s = build_slab(arr, W, H, layer=layer)
        d = arr.dimension
        f2 = np.zeros(d)
        f2[0], f2[-1] = 0.4, -1.0
        loads = [s.point_load(), s.point_load(f2, layer=1, grain=arr.n_grains - 1), s.gravity()]
        K = s.matrix()
        sols = {}
        for method in ("fft", "splu", "spsolve"):
            rs = solve(s, loads, method=method)
            X = np.array([r.x for r in rs])
            scale = max(1.0, float(np.max(np.abs(X))))
            for r in rs:
                assert r.residual < 1e-12 * scale, (name, method, r.residual)
                # independent check with the assembled matrix: every grain balanced
                full = K @ r.x.reshape(-1) + s.load_vector(r.load)
                assert np.max(np.abs(full)) < 1e-12 * scale, (name, method)
            sols[method] = X
        scale = float(np.max(np.abs(sols["spsolve"])))
        for method in ("fft", "splu"):
            assert np.max(np.abs(sols[method] - sols["spsolve"])) < 1e-10 * scale, (name, method)


def test_transmitted_force_equals_load_above_every_cut():
    s = build_slab(triangular(), 20, 10)
    load = s.point_load([0.3, -1.0], layer=2) + s.gravity(0.5) + s.distributed_load([0.0, -2.0])
    r = solve(s, load)
    totals = r.layer_totals()
    expected = np.zeros(2)
    per_layer = 0.5 * s.n_cells_layer * np.array([0.0, -1.0])
    for t in range(s.depth):
        expected = expected + per_layer + ([0.3, -1.0] if t == 2 else 0.0)
        if t == 0:
            expected = expected + np.array([0.0, -2.0])
        assert np.allclose(totals[t], expected, atol=1e-12)
    assert np.allclose(r.reaction, expected, atol=1e-12)
    d = r.to_dict()
    assert d["reaction_error"] < 1e-12


def test_superposition(rng):
    for name, arr, W, H, layer in _cases(rng)[:3]:
        s = build_slab(arr, W, H, layer=layer)
        l1 = s.point_load()
        l2 = s.point_load([0.5, -0.2], cell=1, layer=3, torque=[0.1] if arr.n_grains == 1 else None)
        l3 = s.gravity()
        r1, r2, r3, r4 = solve(s, [l1, l2, l3, l1 + 2.0 * l2 - 0.5 * l3])
        assert np.allclose(r4.x, r1.x + 2.0 * r2.x - 0.5 * r3.x, atol=1e-11), name
        assert r4.load.kind == "mixed"


def test_unstable_transfer_is_refused_with_a_reason():
    """The spec triangular example is elliptic: the downward problem amplifies short
    wavelengths layer after layer."""
    arr = load_example("triangular-frictionless")
    assert len(analyze(arr).rays) == 0
    s = build_slab(arr, 24, 60)
    with pytest.raises(SingularSystemError, match="ill-conditioned.*amplifies"):
        solve(s)
    r = solve(build_slab(arr, 24, 4))
    assert r.conditioning["transfer_radius"] > 1.0
    assert r.residual < 1e-10 * max(1.0, float(np.max(np.abs(r.x))))


def test_three_dimensional_slabs(rng):
    s = build_slab(load_example("cubic-spheres"), (8, 7), 6, layer=((1, -1, 0), (0, 1, -1)))
    r = solve(s)
    assert r.residual < 1e-13
    assert np.allclose(r.reaction, -s.up, atol=1e-12)
    prof = r.transmitted_profile([2, 5])
    assert prof.forces.shape == (2, 56, 3)
    assert np.allclose(prof.forces.sum(axis=1), -s.up, atol=1e-12)
    with pytest.raises(SingularSystemError, match="parallel"):
        solve(build_slab(load_example("cubic-spheres"), 6, 4))
    sf = build_slab(fcc(rng), 6, 3)
    rf = solve(sf, sf.gravity())
    assert rf.residual < 1e-11 * max(1.0, float(np.max(np.abs(rf.x))))
    assert np.allclose(rf.reaction, -sf.up * sf.n_grains, atol=1e-9)


def test_streaming_keeps_the_requested_layers_exactly():
    s = build_slab(triangular(), 64, 30)
    full = solve(s)
    st = stream(s, depths=[5, 17, 29])
    for t in (5, 17, 29):
        assert np.allclose(st.layer_unknowns(t), full.x[t], atol=1e-13)
    assert st.residual < 1e-12
    assert np.allclose(st.totals[-1], [0.0, -1.0])
    d = st.to_dict()
    assert d["depths"] == [5, 17, 29]
    st2 = stream(s, s.gravity(), n_depths=5)
    assert len(st2.depths) == 5 and st2.residual < 1e-11


def test_side_walls_and_free_sides():
    arr = triangular()
    sp = build_slab(arr, 40, 8)
    sw = build_slab(arr, 40, 8, sides="walls")
    sf = build_slab(arr, 40, 8, sides="free")
    assert sw.n_unknowns > sp.n_unknowns == sp.n_equations > sf.n_unknowns
    rw = solve(sw)
    assert rw.method == "splu" and rw.residual < 1e-13
    assert "minimum-norm" in rw.conditioning["note"]
    rf = solve(sf)  # the rays stay inside: least squares is exact
    assert rf.residual < 1e-12 and "least squares" in rf.conditioning["note"]
    assert np.allclose(rf.reaction, [0.0, -1.0])
    # a narrow free-sided slab: the 150-degree ray runs out of the side, the load cannot be
    # carried and the residual says so
    narrow = solve(build_slab(arr, 12, 8, sides="free"))
    assert narrow.residual > 1e-3
    r_sq = solve(build_slab(square_disks(), 12, 6, sides="free"))
    assert r_sq.residual < 1e-13
    assert np.allclose(r_sq.rays[0].direction, [0.0, -1.0])
    with pytest.raises(InputError):
        build_slab(load_example("cubic-spheres"), 4, 3, sides="walls")


def test_smooth_floor():
    s = build_slab(square_disks(), 10, 5, floor="smooth")
    assert s.is_square
    with pytest.raises(SingularSystemError, match="singular"):
        solve(s, method="splu")
    r = solve(s, singular="lstsq")  # a load perpendicular to the floor is carried
    assert r.residual < 1e-12
    assert np.allclose(r.reaction, [0.0, -1.0], atol=1e-12)
    sup = r.cut(s.depth - 1).forces
    assert np.allclose(sup[:, 0], 0.0, atol=1e-12)  # a smooth floor pushes along up only
    # diagonal layers: the chains reach the floor at 45 degrees, which a smooth floor
    # cannot hold; the least-squares residual says so
    s11 = build_slab(square_disks(), 10, 5, layer=(1, 1), floor="smooth")
    with pytest.raises(SingularSystemError, match="slide"):
        solve(s11)
    assert solve(s11, singular="lstsq").residual > 0.1
    h = load_example("honeycomb-frictional")
    sh = build_slab(h, 10, 4, layer=(1, 1), floor="smooth")
    assert sh.n_unknowns < sh.n_equations  # frictional supports lose their tangential part
    rh = solve(sh, singular="lstsq")
    assert "least squares" in rh.conditioning["floor"]
    with pytest.raises(InputError, match="adjacent"):
        build_slab(gl_triangular(), 10, 4, layer=(1, 2), floor="smooth")


def test_bad_method_is_refused():
    s = build_slab(triangular(), 10, 5)
    with pytest.raises(InputError, match="method"):
        solve(s, method="magic")
    with pytest.raises(InputError, match="singular"):
        solve(s, singular="maybe")


def test_solver_caches_belong_to_the_solvers_and_go_with_the_slab():
    s = build_slab(triangular(), 16, 6)
    fl = fourier_layers(s)
    assert fourier_layers(s) is fl
    solve(s, method="splu")
    assert s in fourier._FOURIER and s in common._BLOCKS
    alive = weakref.ref(s)
    del s, fl
    gc.collect()
    # the caches hold the slab weakly: nothing else keeps it, so it is gone from both
    assert alive() is None
    assert all(k is not None for k in fourier._FOURIER.keys())
    assert all(k is not None for k in common._BLOCKS.keys())
