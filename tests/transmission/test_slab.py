"""Finite slabs: geometry, counts, solvers, equilibrium, superposition, rays, stresses."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load_example

from granstress.core.errors import InputError, SingularSystemError
from granstress.model import generators as G
from granstress.model.array import ArrayBuilder, PeriodicArray
from granstress.periodic.analysis import analyze
from granstress.transmission.response import plot_network
from granstress.transmission.slab import build_slab, layer_basis
from granstress.transmission.solve import fourier_layers, solve


# ---------------------------------------------------------------- arrays
def square_disks() -> PeriodicArray:
    """Frictionless disks on a square lattice (z = 4 = 2d)."""
    b = ArrayBuilder([[1.0, 0.0], [0.0, 1.0]])
    b.add_grain("A", [0.0, 0.0])
    b.add_contact("A", "A", [1, 0], [0.5, 0.0], [1.0, 0.0])
    b.add_contact("A", "A", [0, 1], [0.0, 0.5], [0.0, 1.0])
    return b.build()


def triangular(tilt: float = 0.3) -> PeriodicArray:
    """Regular triangular lattice, frictionless aspherical grain, normals tilted by
    ``tilt * (1, -1, 0)`` (FPA, rays along lattice directions: exact force chains)."""
    lat = np.array([[1.0, 0.0], [-0.5, np.sqrt(3) / 2]])
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0])
    for k, off in enumerate(([1, 0], [0, 1], [-1, -1])):
        R = np.array(off) @ lat
        a = tilt * (1, -1, 0)[k]
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        b.add_contact("A", "A", off, 0.5 * R, rot @ R)
    return b.build()


def gl_triangular() -> PeriodicArray:
    """A distorted triangular GL array with real characteristics (fixed numbers)."""
    b = ArrayBuilder(
        [[0.8921830456675396, 0.07839370089538053], [-0.505400170729175, 0.8453434233807171]]
    )
    b.add_grain("A", [0.0, 0.0])
    pts = [
        [0.4120654142974777, 0.06265456558861172],
        [-0.29133288337244717, 0.4117945307399248],
        [-0.19171741920704594, -0.46880576009663105],
    ]
    nrm = [
        [0.9993601252763035, 0.035767862778353955],
        [-0.5267564712885315, 0.8500162468774667],
        [-0.36293674204007914, -0.9318137803645818],
    ]
    for off, p, n in zip(([1, 0], [0, 1], [-1, -1]), pts, nrm, strict=True):
        b.add_contact("A", "A", off, p, n)
    return b.build()


def fcc(rng: np.random.Generator) -> PeriodicArray:
    """One aspherical frictionless grain on a distorted fcc lattice (z = 12)."""
    base = 0.5 * np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    lat = base @ (np.eye(3) + 0.1 * rng.normal(size=(3, 3))).T
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0, 0.0])
    for off in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 0], [0, -1, 1], [1, 0, -1]):
        R = np.array(off) @ lat
        n = R / np.linalg.norm(R) + 0.2 * rng.normal(size=3)
        b.add_contact("A", "A", off, 0.5 * R + 0.03 * rng.normal(size=3), n)
    return b.build()


def angle_between(u, v) -> float:
    u = np.asarray(u) / np.linalg.norm(u)
    v = np.asarray(v) / np.linalg.norm(v)
    return float(np.degrees(np.arccos(np.clip(u @ v, -1.0, 1.0))))


def match_rays(measured: list[dict], expected: list[np.ndarray], tol_deg: float) -> None:
    assert len(measured) == len(expected), measured
    for e in expected:
        best = min(angle_between(r["direction"], e) for r in measured)
        assert best < tol_deg, (best, measured, e)


# ---------------------------------------------------------------- geometry
@pytest.mark.parametrize("layer", [(1, 0), (0, 1), (1, 1), (2, 1), (1, -2), (3, 2), (-1, 0)])
def test_layer_basis_2d(layer):
    arr = triangular()
    U = layer_basis(arr, layer)
    assert abs(round(np.linalg.det(U))) == 1
    assert U[0].tolist() == list(layer)
    L, M = U @ arr.lattice
    assert L[0] * M[1] - L[1] * M[0] > 0  # M on the side of L rotated by +90 degrees
    assert abs(M @ L) <= 0.5 * (L @ L) + 1e-12
    s = build_slab(arr, 7, 3, layer=layer)
    assert np.allclose(s.layer_vectors[0], layer[0] * arr.lattice[0] + layer[1] * arr.lattice[1])
    assert s.layer_spacing > 0


def test_layer_basis_3d_and_rejections(rng):
    arr = fcc(rng)
    for layer in (((1, 0, 0), (0, 1, 0)), ((1, -1, 0), (0, 1, -1)), ((1, 1, 0), (0, 0, 1))):
        U = layer_basis(arr, layer)
        assert abs(round(np.linalg.det(U))) == 1
        assert U[:2].tolist() == [list(v) for v in layer]
        Lc = U @ arr.lattice
        assert np.cross(Lc[0], Lc[1]) @ Lc[2] > 0
    with pytest.raises(InputError, match="primitive"):
        layer_basis(arr, ((2, 0, 0), (0, 1, 0)))
    with pytest.raises(InputError, match="gcd"):
        layer_basis(triangular(), (2, 2))
    with pytest.raises(InputError):
        build_slab(triangular(), 0, 3)
    with pytest.raises(InputError):
        build_slab(triangular(), 5, 0)
    with pytest.raises(InputError, match="exceed"):
        build_slab(triangular(), 2, 3)
    with pytest.raises(InputError):
        build_slab(triangular(), 5, 3, sides="open")


def _generator_arrays() -> list[tuple[str, PeriodicArray]]:
    return [(name, G.generate(name)) for name in G.GENERATORS]


def test_square_counts_for_every_generator_array():
    """Unknowns = equations for the slab exactly when the periodic array is at minimal
    coordination, for every generator array and several layer vectors."""
    arrays = _generator_arrays() + [
        (n, load_example(n))
        for n in ("triangular-frictionless", "honeycomb-frictional", "cubic-spheres")
    ]
    n_square = 0
    for name, arr in arrays:
        layers = [None, (1, 1), (2, 1)] if arr.dimension == 2 else [None, ((1, -1, 0), (0, 1, -1))]
        for layer in layers:
            s = build_slab(arr, 6 if arr.dimension == 2 else (5, 6), 4, layer=layer)
            cells = s.n_cells
            assert s.n_unknowns == cells * arr.n_unknowns, name
            assert s.n_equations == cells * arr.n_equations, name
            minimal = arr.n_unknowns == arr.n_equations
            assert s.is_square == minimal, name
            K = s.matrix()
            assert K.shape == (s.n_equations, s.n_unknowns)
            # every unknown appears in some equation, every equation has an unknown
            assert np.all(np.diff(K.indptr) > 0)
            assert np.all(np.bincount(K.indices, minlength=K.shape[1]) > 0)
            n_square += minimal
    assert n_square >= 6


# ---------------------------------------------------------------- solvers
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
    r = s.solve(load)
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


# ---------------------------------------------------------------- physics
def test_square_disks_transmit_straight_down():
    s = build_slab(square_disks(), 24, 12)
    with pytest.raises(SingularSystemError, match="parallel to the layers"):
        s.solve()
    with pytest.raises(SingularSystemError):
        s.solve(method="splu")
    r = s.solve(singular="lstsq")
    assert r.residual < 1e-12
    assert len(r.rays) == 1
    assert np.allclose(r.rays[0]["direction"], [0.0, -1.0], atol=1e-10)
    assert abs(r.rays[0]["share"] - 1.0) < 1e-10
    # every vertical contact under the load carries the unit load, nothing else does
    f = r.contact_forces
    assert abs(np.max(np.abs(f[..., 1])) - 1.0) < 1e-12
    assert np.max(np.abs(f[..., 0])) < 1e-12


def test_square_disks_on_diagonal_layers_split_the_load():
    s = build_slab(square_disks(), 40, 12, layer=(1, 1))
    r = s.solve()
    match_rays(r.rays, [np.array([1.0, 0.0]), np.array([0.0, -1.0])], 1e-6)
    assert all(abs(x["share"] - 0.5) < 1e-9 for x in r.rays)


def test_honeycomb_spec_example():
    """Rays along the three lattice directions: with layers along a_0 the 0-degree ray
    runs in the layers, whose block is then singular; the least-squares response and
    the (1, 1) layers show the other rays."""
    arr = load_example("honeycomb-frictional")
    an = analyze(arr)
    assert len(an.rays) == 3
    s = build_slab(arr, 60, 30)
    with pytest.raises(SingularSystemError, match="parallel to the layers"):
        s.solve()
    r = s.solve(singular="lstsq")
    a1 = arr.lattice[1] / np.linalg.norm(arr.lattice[1])
    a2 = arr.lattice[1] - arr.lattice[0]
    a2 = a2 / np.linalg.norm(a2)
    match_rays(r.rays, [-a1, -a2], 0.01)
    assert abs(sum(x["share"] for x in r.rays) - 1.0) < 1e-3
    s11 = build_slab(arr, 60, 30, layer=(1, 1))
    r11 = s11.solve()
    assert r11.residual < 1e-12
    a0 = arr.lattice[0] / np.linalg.norm(arr.lattice[0])
    match_rays(r11.rays, [-t if t @ s11.up > 0 else t for t in (a0, a1, a2)], 1e-6)
    assert abs(sum(x["share"] for x in r11.rays) - 1.0) < 1e-9
    pred = r11.predicted_rays
    if pred and all(p.get("share") is not None for p in pred):
        for m in r11.rays:
            p = min(pred, key=lambda p: angle_between(p["direction"], m["direction"]))
            assert abs(p["share"] - m["share"]) < 1e-3


def test_regular_triangular_chains_and_shares():
    """Rays along the bond a_0 + a_1 (60 deg) and the zig-zag a_1 - a_0 (150 deg); a unit
    vertical load splits as 3/4 and 1/4 of its vertical component (orthogonal rays)."""
    s = build_slab(triangular(), 200, 60)
    r = s.solve()
    an = analyze(s.array)
    expected = [(-t if t @ s.up > 0 else t) for t in an.rays]
    match_rays(r.rays, expected, 1e-6)
    lat = s.array.lattice
    bonds = [lat[0] + lat[1], lat[1] - lat[0]]
    for e in expected:
        assert min(min(angle_between(e, v), angle_between(e, -v)) for v in bonds) < 1e-6
    shares = sorted(x["share"] for x in r.rays)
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
    r = s.solve()
    expected = [(-t if t @ s.up > 0 else t) for t in an.rays]
    match_rays(r.rays, expected, 0.02)
    for m in r.rays:  # the cluster's force is along its ray (uniaxial ray stress)
        assert min(angle_between(m["force_direction"], e) for e in expected) < 0.02
    assert abs(sum(x["share"] for x in r.rays) - 1.0) < 1e-6
    # load shares: grain level against the continuum amplitudes (F = sum f_i t_i)
    pred = r.predicted_rays
    assert len(pred) == 2
    for m in r.rays:
        p = min(pred, key=lambda p: angle_between(p["direction"], m["direction"]))
        assert angle_between(p["direction"], m["direction"]) < 0.02
        assert abs(p["share"] - m["share"]) < 1e-4


def test_unstable_transfer_is_refused_with_a_reason():
    """The spec triangular example is elliptic: the downward problem amplifies short
    wavelengths layer after layer."""
    arr = load_example("triangular-frictionless")
    assert len(analyze(arr).rays) == 0
    s = build_slab(arr, 24, 60)
    with pytest.raises(SingularSystemError, match="ill-conditioned.*amplifies"):
        s.solve()
    r = build_slab(arr, 24, 4).solve()
    assert r.conditioning["transfer_radius"] > 1.0
    assert r.residual < 1e-10 * max(1.0, float(np.max(np.abs(r.x))))


def test_three_dimensional_slabs(rng):
    s = build_slab(load_example("cubic-spheres"), (8, 7), 6, layer=((1, -1, 0), (0, 1, -1)))
    r = s.solve()
    assert r.residual < 1e-13
    assert np.allclose(r.reaction, -s.up, atol=1e-12)
    prof = r.transmitted_profile([2, 5])
    assert prof["forces"].shape == (2, 56, 3)
    assert np.allclose(prof["forces"].sum(axis=1), -s.up, atol=1e-12)
    with pytest.raises(SingularSystemError, match="parallel"):
        build_slab(load_example("cubic-spheres"), 6, 4).solve()
    sf = build_slab(fcc(rng), 6, 3)
    rf = sf.solve(sf.gravity())
    assert rf.residual < 1e-11 * max(1.0, float(np.max(np.abs(rf.x))))
    assert np.allclose(rf.reaction, -sf.up * sf.n_grains, atol=1e-9)


def test_streaming_keeps_the_requested_layers_exactly():
    s = build_slab(triangular(), 64, 30)
    full = s.solve()
    st = s.stream(depths=[5, 17, 29])
    for t in (5, 17, 29):
        assert np.allclose(st.layer_unknowns(t), full.x[t], atol=1e-13)
    assert st.residual < 1e-12
    assert np.allclose(st.totals[-1], [0.0, -1.0])
    d = st.to_dict()
    assert d["depths"] == [5, 17, 29]
    st2 = s.stream(s.gravity(), n_depths=5)
    assert len(st2.depths) == 5 and st2.residual < 1e-11


def test_side_walls_and_free_sides():
    arr = triangular()
    sp = build_slab(arr, 40, 8)
    sw = build_slab(arr, 40, 8, sides="walls")
    sf = build_slab(arr, 40, 8, sides="free")
    assert sw.n_unknowns > sp.n_unknowns == sp.n_equations > sf.n_unknowns
    rw = sw.solve()
    assert rw.method == "splu" and rw.residual < 1e-13
    assert "minimum-norm" in rw.conditioning["note"]
    rf = sf.solve()  # the rays stay inside: least squares is exact
    assert rf.residual < 1e-12 and "least squares" in rf.conditioning["note"]
    assert np.allclose(rf.reaction, [0.0, -1.0])
    # a narrow free-sided slab: the 150-degree ray runs out of the side, the load cannot be
    # carried and the residual says so
    narrow = build_slab(arr, 12, 8, sides="free").solve()
    assert narrow.residual > 1e-3
    r_sq = build_slab(square_disks(), 12, 6, sides="free").solve()
    assert r_sq.residual < 1e-13
    assert np.allclose(r_sq.rays[0]["direction"], [0.0, -1.0])
    with pytest.raises(InputError):
        build_slab(load_example("cubic-spheres"), 4, 3, sides="walls")


def test_smooth_floor():
    s = build_slab(square_disks(), 10, 5, floor="smooth")
    assert s.is_square
    with pytest.raises(SingularSystemError, match="singular"):
        s.solve(method="splu")
    r = s.solve(singular="lstsq")  # a load perpendicular to the floor is carried
    assert r.residual < 1e-12
    assert np.allclose(r.reaction, [0.0, -1.0], atol=1e-12)
    sup = r.cut(s.depth - 1)[1]
    assert np.allclose(sup[:, 0], 0.0, atol=1e-12)  # a smooth floor pushes along up only
    # diagonal layers: the chains reach the floor at 45 degrees, which a smooth floor
    # cannot hold; the least-squares residual says so
    s11 = build_slab(square_disks(), 10, 5, layer=(1, 1), floor="smooth")
    with pytest.raises(SingularSystemError, match="slide"):
        s11.solve()
    assert s11.solve(singular="lstsq").residual > 0.1
    h = load_example("honeycomb-frictional")
    sh = build_slab(h, 10, 4, layer=(1, 1), floor="smooth")
    assert sh.n_unknowns < sh.n_equations  # frictional supports lose their tangential part
    rh = sh.solve(singular="lstsq")
    assert "least squares" in rh.conditioning["floor"]
    with pytest.raises(InputError, match="adjacent"):
        build_slab(gl_triangular(), 10, 4, layer=(1, 2), floor="smooth")


def test_stress_windows_and_gaussian_field():
    s = build_slab(triangular(), 24, 16)
    r = s.solve(s.distributed_load([0.0, -1.0]))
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
    assert gs.shape == (16, 24, 1) and np.all(gs >= 0)


def test_load_validation():
    s = build_slab(triangular(), 10, 5)
    with pytest.raises(InputError, match="at"):
        s.point_load(cell=10)
    with pytest.raises(InputError, match="layer"):
        s.point_load(layer=5)
    with pytest.raises(InputError, match="force"):
        s.point_load([1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="grain"):
        s.point_load(grain=3)
    with pytest.raises(InputError, match="method"):
        s.solve(method="magic")
    assert s.point_load().single_point.cell == (5,)
    assert (s.point_load() + s.point_load()).kind == "points"


def test_plot_network_draws_two_panels(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    s = build_slab(triangular(), 40, 12)
    r = s.solve()
    fig = plot_network(r)
    assert len(fig.axes) >= 2
    out = tmp_path / "net.png"
    fig.savefig(out)
    assert out.stat().st_size > 1000


def test_unseen_random_gl_arrays_agree_with_the_continuum():
    """Random GL triangular arrays (generator seeds 0..39), each cut along the layer
    vector chosen by ``stable_layer`` and about 40 lattice spacings deep: the rays
    measured from the grain-level forces against the continuum prediction.

    A ray carries the uniaxial stress t t, so the force its contacts transmit is along
    t (``force_direction``); the track of its first moment (``direction``) is fitted
    independently. Rays at grazing angles to the layers spread into fans and can split
    into extra clusters: at most a few of the arrays may show such a split.
    """
    from granstress.model.generators import generate
    from granstress.transmission.solve import stable_layer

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
        r = build_slab(arr, W, H, layer=choice.layer).solve()
        assert r.residual < 1e-10
        pred, meas = r.predicted_rays, r.rays
        assert len(pred) == 2 and abs(sum(p["share"] for p in pred) - 1) < 1e-12
        if len(meas) != len(pred):
            n_split += 1
            continue
        for m in meas:
            p = min(pred, key=lambda p: angle_between(p["direction"], m["direction"]))
            assert angle_between(m["force_direction"], p["direction"]) < 0.2
            assert abs(m["share"] - p["share"]) < 2e-3
            track_err.append(angle_between(m["direction"], p["direction"]))
    assert n_stable >= 25
    assert n_split <= 0.15 * n_stable
    assert max(track_err) < 0.25
    assert np.median(track_err) < 0.01


def test_stable_layer_avoids_singular_and_growing_layers():
    from granstress.model.generators import generate
    from granstress.transmission.solve import stable_layer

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
