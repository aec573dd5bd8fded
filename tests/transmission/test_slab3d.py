"""Rays of 3D slabs: measured from the grain-level forces, predicted by the continuum."""

from __future__ import annotations

import json

import numpy as np
import pytest

from granstress.cli import main
from granstress.core.errors import AnalysisError
from granstress.model.generators import generate
from granstress.model.io import dumps_array
from granstress.periodic.analysis import analyze
from granstress.transmission.continuum import predicted_rays_3d, uniaxial_ray_directions
from granstress.transmission.rays import Ray
from granstress.transmission.slab import build_slab
from granstress.transmission.solvers import fourier_layers, solve

LAYERS_111 = ((1, -1, 0), (0, 1, -1))


def angle_between(u, v) -> float:
    u = np.asarray(u) / np.linalg.norm(u)
    v = np.asarray(v) / np.linalg.norm(v)
    return float(np.degrees(np.arccos(np.clip(u @ v, -1.0, 1.0))))


def nearest(rays: list[Ray], t: np.ndarray) -> Ray:
    return min(rays, key=lambda r: angle_between(r.direction, t))


def check_rays(resp, expected: np.ndarray, shares: np.ndarray, tol_deg: float = 0.1) -> None:
    """Measured and predicted rays along ``expected`` (unit, into the slab) with
    ``shares``; every measured ray transmits force along itself."""
    rays, pred = resp.rays, resp.predicted_rays
    assert len(rays) == len(expected), resp.ray_measurement
    assert len(pred) == len(expected), resp.predicted_rays_note
    for t, sh in zip(expected, shares, strict=True):
        m, p = nearest(rays, t), nearest(pred, t)
        assert angle_between(m.direction, t) < tol_deg
        assert angle_between(p.direction, t) < 1e-9
        assert abs(m.share - sh) < 1e-3 and abs(p.share - sh) < 1e-12
        assert abs(m.share - p.share) < 1e-3
        assert abs(abs(np.dot(m.force_direction, t)) - 1.0) < 1e-9
        assert np.dot(m.force_direction, t) * np.sign(sh) > 0  # compression along t
    assert abs(sum(r.share for r in rays) - 1.0) < 1e-9


def into(slab, vectors: np.ndarray) -> np.ndarray:
    t = np.array([v / np.linalg.norm(v) for v in vectors])
    return t * np.sign(t @ -slab.up)[:, None]


def shares_by_force_balance(slab, t: np.ndarray, F: np.ndarray) -> np.ndarray:
    down = -slab.up
    f = np.linalg.solve(t.T, F)
    return f * (t @ down) / (F @ down)


# ---------------------------------------------------------------- simple cubic
def test_cubic_111_three_rays_along_the_cube_axes():
    s = build_slab(generate("cubic"), 30, 30, layer=LAYERS_111)
    r = solve(s)
    assert r.residual < 1e-13
    assert np.allclose(s.up, np.ones(3) / np.sqrt(3))
    t = into(s, np.eye(3))
    check_rays(r, t, np.full(3, 1.0 / 3.0))
    meas = r.ray_measurement
    assert meas.cuts_used >= 10 and meas.note is None
    for m in r.rays:
        assert m.fit_rms < 1e-9 and m.offset < 1e-9
        assert m.polar_deg == pytest.approx(np.degrees(np.arccos(1 / np.sqrt(3))), abs=0.1)
    assert r.predicted_rays_note is None
    d = r.to_dict()
    assert len(d["rays"]) == 3 and len(d["predicted_rays"]) == 3
    assert d["predicted_rays_note"] is None


def test_cubic_001_single_ray_straight_down():
    """Layers along (001): the x and y chains lie in the layers (least-squares forces);
    a vertical load goes straight down one chain."""
    s = build_slab(generate("cubic"), 12, 10)
    r = solve(s, singular="lstsq")
    assert r.residual < 1e-12
    check_rays(r, np.array([-s.up]), np.array([1.0]), tol_deg=1e-6)
    pred = predicted_rays_3d(analyze(s.array), s.layer_vectors)
    assert len(pred) == 1 and not pred[0]["surface"]


def test_cubic_oblique_load_tension_ray_and_superposition():
    s = build_slab(generate("cubic", shear=0.3), 30, 30, layer=LAYERS_111)
    F2 = np.array([0.3, -0.2, -1.0])
    l1, l2 = s.point_load(), s.point_load(F2)
    r1, r2, rsum, r12 = solve(s, [l1, l2, l1 + 2.0 * l2, s.point_load(-s.up + 2.0 * F2)])
    assert np.allclose(rsum.x, r1.x + 2.0 * r2.x, atol=1e-12)
    assert np.allclose(r12.x, rsum.x, atol=1e-12)
    t = into(s, s.array.lattice)
    down = -s.up
    expect = shares_by_force_balance(s, t, F2)
    assert expect.min() < 0  # one ray in tension under this load
    check_rays(r2, t, expect)
    # the ray amplitudes f_i = share (F . down) / (t_i . down) add up
    for ti in t:

        def amp(resp, F, ti=ti):
            return nearest(resp.rays, ti).share * (F @ down) / (ti @ down)

        a1 = amp(r1, -s.up)
        a2 = amp(r2, F2)
        a12 = amp(r12, -s.up + 2.0 * F2)
        assert a12 == pytest.approx(a1 + 2.0 * a2, abs=1e-9)
    # two point loads at different cells: not a single point load, no rays
    r3 = solve(s, l1 + s.point_load(cell=(3, 4)))
    assert r3.rays == [] and "single point load" in r3.ray_measurement.note
    assert r3.predicted_rays == []


# ---------------------------------------------------------------- sheared cubic
def test_sheared_cubic_rays_along_the_lattice_vectors():
    arr = generate("cubic", shear=0.3)
    assert analyze(arr).class_ == "GL"
    s = build_slab(arr, 30, 30, layer=LAYERS_111)
    assert fourier_layers(s).conditioning["transfer_radius"] == pytest.approx(1.0, abs=1e-9)
    r = solve(s)
    assert r.residual < 1e-13
    t = into(s, arr.lattice)
    sh = shares_by_force_balance(s, t, -s.up)
    assert np.ptp(sh) > 0.05  # unequal shares
    check_rays(r, t, sh)
    T = uniaxial_ray_directions(analyze(arr))
    for ti in t:
        assert min(angle_between(ti, v) for v in np.vstack([T, -T])) < 1e-9


# ---------------------------------------------------------------- no rays
def test_narrow_slab_and_cone_notes():
    r = solve(build_slab(generate("cubic"), 4, 10, layer=LAYERS_111))
    assert r.rays == [] and "widen the slab" in r.ray_measurement.note
    an = analyze(generate("fcc"))
    with pytest.raises(AnalysisError, match="cone"):
        predicted_rays_3d(an, np.eye(3)[:2])
    s = build_slab(generate("fcc"), 6, 3)
    rf = solve(s, singular="lstsq")
    assert rf.predicted_rays == [] and "cone" in rf.predicted_rays_note
    # three layers: too shallow to measure rays, and the measurement says why
    assert rf.ray_measurement.rays == [] and rf.ray_measurement.cuts_used < 3
    assert "widen the slab" in rf.ray_measurement.note


# ---------------------------------------------------------------- command line
def test_respond_cli_cubic_111(tmp_path, capsys):
    path = tmp_path / "cubic.json"
    path.write_text(dumps_array(generate("cubic")))
    rc = main(
        [
            "respond",
            str(path),
            "--width",
            "30",
            "--depth",
            "30",
            "--layer",
            *(str(v) for v in np.ravel(LAYERS_111)),
            "--json",
        ]
    )
    out, err = capsys.readouterr()
    assert rc == 0, err
    d = json.loads(out)
    assert len(d["rays"]) == 3 and len(d["predicted_rays"]) == 3
    for m in d["rays"]:
        p = min(d["predicted_rays"], key=lambda p: angle_between(p["direction"], m["direction"]))
        assert angle_between(p["direction"], m["direction"]) < 0.1
        assert abs(m["share"] - p["share"]) < 1e-3
