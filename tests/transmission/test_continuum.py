"""Tests of the continuum route of stress transmission (granstress.transmission.continuum).

The point-load predictions are checked against force balance, against the Fourier
route (an independent solution of the same continuum problem) and against a small
finite slab solved at the grain level (a compact solver local to this file).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from arrays import S3, TRI_A, honeycomb, load_example, triangular

from granstress.core.errors import AnalysisError, InputError
from granstress.core.linalg import to_mandel
from granstress.model.array import ArrayBuilder, PeriodicArray
from granstress.periodic.analysis import analyze
from granstress.transmission.continuum import (
    GreensFunction2D,
    characteristic_cone,
    continuum_law,
    predicted_rays,
    surface_response_3d,
)
from granstress.transmission.dispersion import layer_frame

# ------------------------------------------------------------------ arrays
#: a GL array whose vertical point load needs a tensile ray for layer (1, 0)
TRI_B = dict(
    dp=[[0.0, 0.03], [-0.027, -0.089], [-0.045, -0.099]],
    dn=[[0.018, 0.402], [-0.148, -0.186], [0.147, 0.107]],
)


def disks(a1, a2) -> PeriodicArray:
    """Frictionless disks touching along two lattice vectors (z = 4)."""
    a1, a2 = np.asarray(a1, float), np.asarray(a2, float)
    b = ArrayBuilder([a1, a2])
    b.add_grain("A", [0.0, 0.0])
    b.add_contact("A", "A", (1, 0), a1 / 2, a1)
    b.add_contact("A", "A", (0, 1), a2 / 2, a2)
    return b.build()


def spheres(lat) -> PeriodicArray:
    """Frictionless spheres touching along three lattice vectors (z = 6)."""
    lat = np.asarray(lat, float)
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0, 0.0])
    for i in range(3):
        o = [0, 0, 0]
        o[i] = 1
        b.add_contact("A", "A", o, lat[i] / 2, lat[i])
    return b.build()


# ------------------------------------------------------------ grain-level slab
def slab_ray_forces(array, layer, load, rays_at, W=32, H=10, cut=4, grain=0, torque=0.0, half=1.5):
    """Downward force through a cut of a finite periodic slab, summed near given positions.

    ``W`` cells along the layer (periodic), ``H`` layers, free top, supported bottom;
    a unit force (and torque) on ``grain`` of the middle top cell. ``rays_at(depth)``
    gives the in-layer positions (relative to the loaded grain) at which to sum the
    transmitted normal force within ``+-half`` (``half=None``: every contact counts
    for the nearest position). Returns (depth, sums, max residual, total).
    """
    fr = layer_frame(array, layer)
    b = array.with_basis(fr.basis)
    L, M = b.lattice
    eL, down = fr.along[0], fr.down
    Mg = b.n_grains
    ns = ~b.is_sphere
    nrow = Mg * 2 + int(ns.sum())
    tstart = np.full(Mg, -1)
    tstart[ns] = 2 * Mg + np.arange(int(ns.sum()))
    ell = b.length_scale

    def row(i, j, g, comp):
        base = (j * W + i % W) * nrow
        return base + (2 * g + comp if comp < 2 else tstart[g])

    rows, cols, vals, info = [], [], [], []
    col = 0
    for j in range(-3, H):
        for i in range(W):
            for c in range(b.n_contacts):
                g, h = b.between[c]
                nL, nM = b.offsets[c]
                jg, jh = j, j + nM
                inside = [0 <= jg < H, 0 <= jh < H]
                if not any(inside) or max(jg, jh) >= H:
                    continue
                if not all(inside) and min(jg, jh) >= 0:
                    continue
                P = b.points[c] + i * L + j * M
                dirs = np.eye(2) if b.friction[c] else b.normals[c][None, :]
                for dv in dirs:
                    for ii, jj, gg, sgn in ((i, jg, g, -1.0), (i + nL, jh, h, 1.0)):
                        if not 0 <= jj < H:
                            continue
                        cen = b.centers[gg] + ii * L + jj * M
                        for comp in range(2):
                            rows.append(row(ii, jj, gg, comp))
                            cols.append(col)
                            vals.append(sgn * dv[comp])
                        if ns[gg]:
                            r = (P - cen) / ell
                            rows.append(row(ii, jj, gg, 2))
                            cols.append(col)
                            vals.append(sgn * (r[0] * dv[1] - r[1] * dv[0]))
                    info.append((col, jg, jh, P, dv))
                    col += 1
    A = sp.csc_matrix((vals, (rows, cols)), shape=(W * H * nrow, col))
    assert A.shape[0] == A.shape[1]
    F = np.zeros(A.shape[0])
    i0, j0 = W // 2, H - 1
    ld = down if load is None else np.asarray(load, float) / np.linalg.norm(load)
    F[row(i0, j0, grain, 0)], F[row(i0, j0, grain, 1)] = ld
    if torque and ns[grain]:
        F[row(i0, j0, grain, 2)] = torque / ell
    x = spl.spsolve(A, -F)
    res = float(np.max(np.abs(A @ x + F)))
    origin = b.centers[grain] + i0 * L + j0 * M
    Lw = W * np.linalg.norm(L)
    s, fd, z = [], [], []
    for c, jg, jh, P, dv in info:
        if min(jg, jh) < cut <= max(jg, jh):
            f = x[c] * dv
            fd.append(f @ down if jg > jh else -(f @ down))
            s.append(((P - origin) @ eL + Lw / 2) % Lw - Lw / 2)
            z.append((P - origin) @ down)
    s, fd = np.array(s), np.array(fd)
    depth = float(np.mean(z))
    pos = np.array(rays_at(depth))
    if half is None:  # every contact counts for the nearest ray
        near = np.argmin(np.abs(s[:, None] - pos[None, :]), axis=1)
        sums = [float(fd[near == i].sum()) for i in range(len(pos))]
    else:
        sums = [float(fd[np.abs(s - p) < half].sum()) for p in pos]
    return depth, sums, res, float(fd.sum())


# ------------------------------------------------------------------ GL
def test_gl_two_rays_force_balance_and_shares():
    a = triangular(**TRI_A)
    an = analyze(a)
    assert an.class_ == "GL"
    fr = layer_frame(a, (1, 1))
    load = np.array([0.2, -1.0])
    rays = predicted_rays(an, fr.layer_vectors[0], load)
    assert len(rays) == 2
    F = load / np.linalg.norm(load)
    t = np.array([r["direction"] for r in rays])
    f = np.array([r["amplitude"] for r in rays])
    np.testing.assert_allclose(f @ t, F, atol=1e-12)
    assert sum(r["share"] for r in rays) == pytest.approx(1.0, abs=1e-12)
    N = an.constitutive_equations[0]
    for r in rays:
        d = np.array(r["direction"])
        assert d @ fr.down > 0  # into the slab
        assert abs(np.sum(N * np.outer(d, d))) < 1e-7  # a characteristic
        assert r["share"] == pytest.approx(r["amplitude"] * (d @ fr.down) / (F @ fr.down))
        assert not r["tension"] and not r["surface"]


def test_gl_shares_match_grain_level_slab():
    a = triangular(**TRI_A)
    an = analyze(a)
    fr = layer_frame(a, (1, 1))
    G = GreensFunction2D(an, fr.layer_vectors[0])
    depth, sums, res, total = slab_ray_forces(
        a, (1, 1), None, G.ray_positions, W=48, H=24, cut=4, half=None
    )
    assert res < 1e-10 and total == pytest.approx(1.0, abs=1e-9)
    pred = [r["share"] for r in G.rays]
    np.testing.assert_allclose(sums, pred, atol=5e-3)


def test_gl_fragile_tension_ray_matches_slab():
    a = triangular(**TRI_B)
    an = analyze(a)
    fr = layer_frame(a, (1, 0))
    G = GreensFunction2D(an, fr.layer_vectors[0])
    assert G.fragile
    tension = [r for r in G.rays if r["tension"]]
    assert len(tension) == 1 and tension[0]["share"] < -0.4
    depth, sums, res, _ = slab_ray_forces(
        a, (1, 0), None, G.ray_positions, W=48, H=16, cut=3, half=None
    )
    np.testing.assert_allclose(sums, [r["share"] for r in G.rays], atol=2e-3)


def test_mirror_symmetric_array_gives_equal_shares():
    alpha = 0.5
    a1, a2 = [np.sin(alpha), np.cos(alpha)], [-np.sin(alpha), np.cos(alpha)]
    a = disks(a1, a2)
    an = analyze(a)
    assert an.class_ == "GL"  # rhombic: isotropic stress not supported
    L = np.array(a1) - np.array(a2)  # horizontal layer, mirror axis vertical
    rays = predicted_rays(an, L)
    assert len(rays) == 2
    s = sorted(r["share"] for r in rays)
    assert s[0] == pytest.approx(0.5, abs=1e-12) and s[1] == pytest.approx(0.5, abs=1e-12)
    d = np.array([r["direction"] for r in rays])
    assert d[0, 0] == pytest.approx(-d[1, 0]) and d[0, 1] == pytest.approx(d[1, 1])
    # an oblique load breaks the symmetry
    rays_o = predicted_rays(an, L, [0.3, -1.0])
    assert abs(rays_o[0]["share"] - rays_o[1]["share"]) > 0.1


def test_fpa_ray_along_surface_carries_tangential_load():
    a = disks([1.0, 0.0], [0.0, 1.0])
    an = analyze(a)
    assert an.class_ == "FPA"
    rays = predicted_rays(an, [1.0, 0.0])
    assert len(rays) == 1 and rays[0]["share"] == pytest.approx(1.0)
    np.testing.assert_allclose(rays[0]["direction"], [0.0, -1.0], atol=1e-12)
    rays = predicted_rays(an, [1.0, 0.0], [-0.5, -1.0])
    surf = [r for r in rays if r["surface"]]
    assert len(surf) == 1 and surf[0]["share"] == 0.0
    np.testing.assert_allclose(surf[0]["direction"], [-1.0, 0.0], atol=1e-12)
    assert surf[0]["amplitude"] == pytest.approx(0.5 / np.sqrt(1.25))


# ------------------------------------------------------------------ DL
def test_dl_honeycomb_three_rays_extra_condition():
    a = honeycomb()
    an = analyze(a)
    assert an.class_ == "DL"
    law = continuum_law(an)
    fr = layer_frame(a, (1, 1))  # no ray parallel to this surface
    rays = predicted_rays(an, fr.layer_vectors[0])
    assert len(rays) == 3 and not any(r["surface"] for r in rays)
    t = np.array([r["direction"] for r in rays])
    f = np.array([r["amplitude"] for r in rays])
    np.testing.assert_allclose(f @ t, fr.down, atol=1e-12)
    # force balance alone leaves one free amplitude ...
    assert np.linalg.matrix_rank(t.T) == 2
    # ... fixed by the source condition sum_i f_i tau(t_i) = 0 of the differential law
    tau = np.array([law.ray_charge(ti)[0] for ti in t])
    assert abs(f @ tau) < 1e-12 and np.max(np.abs(tau)) > 0.1
    for ti in t:
        assert law.characteristic_residual(ti) < 1e-10
    shares = sorted(r["share"] for r in rays)
    np.testing.assert_allclose(shares, [1 / 6, 1 / 6, 2 / 3], atol=1e-10)


@pytest.mark.parametrize(
    "load, grain, torque",
    [([0.3, -1.0], 0, None), ([0.3, -1.0], 1, None), (None, 0, 0.2), (None, 1, 0.2)],
)
def test_dl_extra_condition_matches_grain_level_slab(load, grain, torque):
    a = honeycomb()
    an = analyze(a)
    fr = layer_frame(a, (1, 1))
    G = GreensFunction2D(an, fr.layer_vectors[0], load, grain=grain, torque=torque)
    Fd = float(G.load @ fr.down)
    depth, sums, res, total = slab_ray_forces(
        a,
        (1, 1),
        load,
        G.ray_positions,
        W=24,
        H=10,
        cut=4,
        grain=grain,
        torque=torque or 0.0,
    )
    assert res < 1e-10
    pred = [r["share"] * Fd for r in G.rays if not r["surface"]]
    np.testing.assert_allclose(sums, pred, atol=1e-6)


def test_dl_source_of_centred_force_vanishes_and_torque_does_not():
    an = analyze(honeycomb())
    law = continuum_law(an)
    assert abs(law.source(np.array([0.3, -1.0]), 0)[0]) < 1e-12
    s_a = law.source(np.zeros(2), 0, 1.0)[0]
    s_b = law.source(np.zeros(2), 1, 1.0)[0]
    assert abs(s_a) > 0.1 and s_a == pytest.approx(-s_b)


def test_dl_surface_ray_for_layer_along_a_ray():
    an = analyze(honeycomb())
    L = [S3, 0.0]  # the 0-degree ray lies in the surface
    rays = predicted_rays(an, L)
    assert len(rays) == 2  # vertical load: the surface ray carries nothing
    np.testing.assert_allclose(sorted(r["share"] for r in rays), [0.5, 0.5], atol=1e-12)
    rays = predicted_rays(an, L, [0.3, -1.0])
    surf = [r for r in rays if r["surface"]]
    inner = [r for r in rays if not r["surface"]]
    assert len(surf) == 1 and len(inner) == 2
    assert surf[0]["share"] == 0.0 and surf[0]["amplitude"] > 0
    assert sum(r["share"] for r in inner) == pytest.approx(1.0)
    t = np.array([r["direction"] for r in rays])
    f = np.array([r["amplitude"] for r in rays])
    np.testing.assert_allclose(f @ t, np.array([0.3, -1.0]) / np.hypot(0.3, 1.0), atol=1e-12)


def test_physical_T_spans_the_analysis_law():
    an = analyze(honeycomb())
    law = continuum_law(an)
    T_an = np.array([[to_mandel(m) for m in Tj] for Tj in an.differential_equations])
    a = law.T.reshape(len(law.T), -1)
    b = T_an.reshape(len(T_an), -1)
    # same row space
    assert np.linalg.matrix_rank(np.vstack([a, b]), tol=1e-8) == 1


# ------------------------------------------------------------------ elliptic
def test_elliptic_spec_triangular_has_no_rays():
    a = load_example("triangular-frictionless.json")
    an = analyze(a)
    assert np.all(np.linalg.eigvalsh(an.constitutive_equations[0]) < 0)
    assert predicted_rays(an, a.lattice[0]) == []
    G = GreensFunction2D(an, a.lattice[0])
    assert G.elliptic and not G.fragile and G.rays == []
    with pytest.raises(AnalysisError, match="elliptic"):
        G.stress(np.array([0.0, -1.0]))
    _, _, info = G.fourier_normal_force(2.0, n=64, half_width=10.0)
    assert info["ill_posed"] and info["residual"] > 0.1


def test_spec_honeycomb_rays_along_lattice_directions():
    a = load_example("honeycomb-frictional.json")
    an = analyze(a)
    rays = predicted_rays(an, a.lattice[0] + a.lattice[1])
    assert len(rays) == 3
    ang = sorted(np.degrees(np.arctan2(r["direction"][1], r["direction"][0])) % 180 for r in rays)
    np.testing.assert_allclose(ang, [0.0, 60.0, 120.0], atol=1e-6)
    assert sum(r["share"] for r in rays) == pytest.approx(1.0)


# ------------------------------------------------------------------ fields
@pytest.mark.slow
@pytest.mark.parametrize("which", ["gl", "dl", "dl-oblique"])
def test_fourier_route_reproduces_ray_profile(which):
    if which == "gl":
        a, layer, load = triangular(**TRI_A), (1, 1), None
    else:
        a, layer = honeycomb(), (1, 1)
        load = None if which == "dl" else [0.3, -1.0]
    an = analyze(a)
    fr = layer_frame(a, layer)
    G = GreensFunction2D(an, fr.layer_vectors[0], load, width=0.4)
    s, p, info = G.fourier_normal_force(5.0, n=512, half_width=30.0)
    assert not info["ill_posed"]
    np.testing.assert_allclose(p, G.normal_force(5.0, s), atol=1e-9)
    assert np.sum(p) * (s[1] - s[0]) == pytest.approx(float(G.load @ fr.down), abs=1e-9)


def test_smoothed_stress_is_a_sum_of_uniaxial_rays():
    an = analyze(triangular(**TRI_A))
    fr = layer_frame(triangular(**TRI_A), (1, 1))
    G = GreensFunction2D(an, fr.layer_vectors[0], width=0.3)
    r0 = G.rays[0]
    t = np.array(r0["direction"])
    x = 4.0 * t  # on the first ray, far from the second
    sig = G.stress(x)
    assert np.allclose(sig, sig.T)
    w, v = np.linalg.eigh(sig)
    # uniaxial compression along t: one eigenvalue ~0, the other negative
    assert w[0] < 0 and abs(w[1]) < 1e-6 * abs(w[0])
    assert abs(abs(v[:, 0] @ t) - 1) < 1e-9
    assert np.allclose(G.stress(np.array([[0.0, 0.0], [0.5, 0.5]]) @ np.eye(2) - 5 * fr.down), 0.0)


def test_input_errors():
    an = analyze(triangular(**TRI_A))
    with pytest.raises(InputError):
        predicted_rays(an, [0.0, 0.0])
    with pytest.raises(InputError):
        predicted_rays(an, [1.0, 0.0], [0.0, 1.0])  # pulls out of the slab
    with pytest.raises(InputError):
        GreensFunction2D(an, [1.0, 0.0], width=0.0)


# ------------------------------------------------------------------ 3D
@pytest.mark.slow
def test_3d_cubic_vertical_load_goes_straight_down():
    an = analyze(spheres(np.eye(3)))
    R = surface_response_3d(an, np.eye(3)[:2], depth=2.0, grid=(32, 4.0), width=0.3)
    assert not R.ill_posed and R.total == pytest.approx(1.0, abs=1e-9)
    i, j = np.unravel_index(np.argmax(R.pressure), R.pressure.shape)
    assert abs(R.x[i]) < 1e-12 and abs(R.y[j]) < 1e-12
    assert R.pressure.max() == pytest.approx(1 / (2 * np.pi * 0.3**2), rel=1e-3)


@pytest.mark.slow
def test_3d_sheared_cubic_three_rays_by_force_balance():
    lat = np.array([[1.0, 0.0, 0.0], [0.3, 1.0, 0.0], [0.2, 0.1, 1.0]])
    an = analyze(spheres(lat))
    assert an.class_ == "GL"
    Lv = np.array([lat[0] - lat[1], lat[1] - lat[2]])
    depth, w, n, half = 2.0, 0.35, 48, 6.0
    R = surface_response_3d(an, Lv, depth=depth, grid=(n, half), width=w)
    assert not R.ill_posed and R.residual < 1e-10
    t = np.array([v / np.linalg.norm(v) for v in lat])
    t = t * np.sign(t @ R.down)[:, None]
    f = np.linalg.solve(t.T, R.down)
    X, Y = np.meshgrid(R.x, R.y, indexing="ij")
    expect = np.zeros_like(X)
    for ti, fi in zip(t, f, strict=True):
        pos = depth * (R.along @ ti) / (ti @ R.down)
        expect += (
            fi
            * (ti @ R.down)
            * np.exp(-((X - pos[0]) ** 2 + (Y - pos[1]) ** 2) / (2 * w * w))
            / (2 * np.pi * w * w)
        )
    np.testing.assert_allclose(R.pressure, expect, atol=1e-4 * expect.max())
    cone = characteristic_cone(an, Lv, n_azimuth=8)
    pts = cone["cone"][np.isfinite(cone["cone"][..., 0])]
    targets = np.array([(R.along @ ti) / (ti @ R.down) for ti in t])
    for p in pts:
        assert np.min(np.linalg.norm(targets - p, axis=1)) < 1e-4


def test_3d_rejects_2d_and_vice_versa():
    an2 = analyze(triangular(**TRI_A))
    with pytest.raises(AnalysisError):
        surface_response_3d(an2, [[1.0, 0.0]], depth=1.0)
    an3 = analyze(spheres(np.eye(3)))
    with pytest.raises(AnalysisError):
        predicted_rays(an3, [1.0, 0.0, 0.0])
