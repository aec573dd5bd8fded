"""Tests of the depth dispersion of periodic arrays (granstress.transmission.dispersion)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from arrays import TRI_A, honeycomb, load_example, triangular

from granstress.core.errors import InputError
from granstress.model.array import ArrayBuilder, PeriodicArray
from granstress.periodic.analysis import analyze
from granstress.periodic.equilibrium import EquilibriumOperator
from granstress.transmission.dispersion import (
    GROWING,
    PROPAGATING,
    BlochPencil,
    brillouin_zone,
    dispersion,
    layer_frame,
    small_q_rays,
    warnings,
)


def square() -> PeriodicArray:
    b = ArrayBuilder([[1.0, 0.0], [0.0, 1.0]])
    b.add_grain("A", [0.0, 0.0])
    b.add_contact("A", "A", (1, 0), [0.5, 0.0], [1.0, 0.0])
    b.add_contact("A", "A", (0, 1), [0.0, 0.5], [0.0, 1.0])
    return b.build()


def cubic() -> PeriodicArray:
    b = ArrayBuilder(np.eye(3))
    b.add_grain("A", [0.0, 0.0, 0.0])
    for i in range(3):
        o = [0, 0, 0]
        o[i] = 1
        b.add_contact("A", "A", o, 0.5 * np.eye(3)[i], np.eye(3)[i])
    return b.build()


def same_lines(a: np.ndarray, b: np.ndarray, atol: float) -> bool:
    """Whether two sets of unit vectors agree up to sign and order."""
    if len(a) != len(b):
        return False
    used = set()
    for u in a:
        d = [min(np.linalg.norm(u - v), np.linalg.norm(u + v)) for v in b]
        j = int(np.argmin(d))
        if d[j] > atol or j in used:
            return False
        used.add(j)
    return True


# ------------------------------------------------------------------ frame
@pytest.mark.parametrize("layer", [(1, 0), (0, 1), (1, 1), (2, 1), (1, -3)])
def test_layer_frame_geometry(layer):
    a = honeycomb()
    fr = layer_frame(a, layer)
    assert round(abs(np.linalg.det(fr.basis))) == 1
    np.testing.assert_array_equal(fr.basis[0], layer)
    L = fr.layer_vectors[0]
    up = np.array([-L[1], L[0]]) / np.linalg.norm(L)  # L rotated by +90 degrees
    np.testing.assert_allclose(fr.down, -up, atol=1e-12)
    assert fr.spacing == pytest.approx(a.volume / np.linalg.norm(L))
    assert abs(fr.shift[0]) <= 0.5 * np.linalg.norm(L) + 1e-12


def test_layer_frame_rejects_non_primitive():
    with pytest.raises(InputError):
        layer_frame(honeycomb(), (2, 2))


# ------------------------------------------------------------------ roots
@pytest.mark.parametrize("layer", [(1, 0), (1, 1), (2, 1)])
def test_propagating_roots_make_the_bloch_matrix_singular(layer):
    """Independent check of the pencil: E(k) at the real k of a propagating mode."""
    a = honeycomb()
    fr = layer_frame(a, layer)
    op = EquilibriumOperator(a)
    qs = [0.3, -0.7, 1.1]
    D = dispersion(a, qs, layer)
    checked = 0
    for q, row_kz, row_kind in zip(D.q, D.kz, D.kind, strict=True):
        for kz, kind in zip(row_kz, row_kind, strict=True):
            if kind != PROPAGATING:
                continue
            k = q * fr.along[0] + kz.real * fr.down
            s = np.linalg.svd(op.matrix(k, sparse=False), compute_uv=False)
            assert s[-1] < 1e-8 * s[0]
            checked += 1
    assert checked >= len(qs)


def test_quadratic_pencil_matches_linear_one():
    """Contacts spanning two layers need the companion linearisation."""
    a = triangular(**TRI_A)
    pen = BlochPencil(a, layer_frame(a, (2, 1)))
    assert pen.degree == 2
    lam, singular = pen.roots(np.array([0.4]))
    assert not singular
    P = pen.coefficients(np.array([0.4]))
    for lm in lam:
        s = np.linalg.svd(pen.evaluate(P, 1 / lm), compute_uv=False)
        assert s[-1] < 1e-9 * s[0]


# ------------------------------------------------------------------ continuum limit
@pytest.mark.parametrize(
    "name, layer", [("tri", (1, 1)), ("tri", (0, 1)), ("honeycomb", (1, 1)), ("square", (1, 1))]
)
def test_small_q_slopes_reproduce_the_continuum_rays(name, layer):
    a = {"tri": triangular(**TRI_A), "honeycomb": honeycomb(), "square": square()}[name]
    an = analyze(a)
    r = small_q_rays(a, layer, q=1e-4)
    assert same_lines(r["rays"], an.rays, atol=1e-3)
    for t in r["rays"]:
        assert t @ r["frame"].down > 0
    assert np.all(np.abs(r["rates"]) < 1e-6)


def test_honeycomb_layer_along_a_ray():
    """Layer along a1: the 0-degree ray is in the layer; two branches remain."""
    a = honeycomb()
    r = small_q_rays(a, (1, 0), q=1e-4)
    assert len(r["rays"]) == 2
    an = analyze(a)
    assert same_lines(r["rays"], an.rays[np.abs(an.rays[:, 1]) > 0.5], atol=1e-3)
    D = dispersion(a, [0.0, 0.5], (1, 0))
    assert D.singular[0] and not D.singular[1]  # the zigzag layer self-stress at q = 0
    assert D.crossing_unknowns == 2
    assert list(D.kind[1]) == [PROPAGATING, PROPAGATING]


def test_honeycomb_lattice_mode_for_layer_11():
    a = honeycomb()
    r = small_q_rays(a, (1, 1), q=1e-3)
    assert len(r["rays"]) == 3
    assert len(r["lattice_modes"]) == 1
    assert abs(r["lattice_modes"][0]) == pytest.approx(1.0, abs=1e-9)
    # a flat band at the zone edge: the mode alternates in sign from layer to layer
    h = r["frame"].spacing
    for q in (1e-3, 0.5, 1.5):
        kz = dispersion(a, [q], (1, 1)).kz[0]
        assert np.min(np.abs(np.abs(kz.real) - np.pi / h)) < 1e-9
    D = dispersion(a, brillouin_zone(a, 17, (1, 1)), (1, 1))
    assert D.well_posed and D.crossing_unknowns == 4
    assert warnings(D, 100) == []


# ------------------------------------------------------------------ growth
def test_elliptic_spec_triangular_grows_in_proportion_to_q():
    a = load_example("triangular-frictionless.json")
    D = dispersion(a, [1e-3, 2e-3], (1, 0))
    assert np.all(np.sum(D.kind == GROWING, axis=1) == 1)
    assert np.all(np.sum(D.kind == "decaying", axis=1) == 1)
    g = np.nanmax(D.rate, axis=1)
    assert g[1] / g[0] == pytest.approx(2.0, rel=1e-2)
    w = warnings(a, 20)
    assert len(w) == 1 and "grow with depth" in w[0] and "continuum" in w[0]


def test_honeycomb_third_mode_growth_rate_proportional_to_c():
    rates = []
    for c in (0.005, 0.01, 0.02):
        D = dispersion(honeycomb((c, 0.0)), [1e-4], (1, 1))
        assert np.sum(D.kind == GROWING) == 1
        rates.append(float(np.nanmax(D.rate)))
    rates = np.array(rates)
    np.testing.assert_allclose(rates / np.array([0.005, 0.01, 0.02]), rates[0] / 0.005, rtol=0.03)
    assert 2.0 < rates[0] / 0.005 < 3.0
    # the opposite displacement turns the growing mode into a decaying one
    D = dispersion(honeycomb((-0.01, 0.0)), [1e-4], (1, 1))
    assert np.sum(D.kind == GROWING) == 0
    assert float(np.nanmin(D.rate)) == pytest.approx(-rates[1], rel=1e-2)
    assert warnings(honeycomb((0.02, 0.0)), 200, layer=(1, 1), n=9)
    assert not warnings(honeycomb((0.02, 0.0)), 20, layer=(1, 1), n=9)


def test_lattice_scale_growth_of_a_hyperbolic_array():
    """Real continuum rays do not guarantee a stable slab: finite-q modes can grow."""
    a = triangular(**TRI_A)
    assert analyze(a).class_ == "GL"
    w = warnings(a, 30, layer=(1, 0), n=33)
    assert len(w) == 1 and "short wavelengths" in w[0] and "|q|^2" in w[0]
    assert warnings(a, 30, layer=(1, 1), n=33) == []


# ------------------------------------------------------------------ misc
def test_cubic_3d_single_straight_chain_mode():
    D = dispersion(cubic(), [[0.3, 0.7], [1.0, -0.2]], layer=[[1, 0, 0], [0, 1, 0]])
    assert D.crossing_unknowns == 1
    assert np.all(D.kind == PROPAGATING)
    np.testing.assert_allclose(D.kz, 0.0, atol=1e-12)


def test_to_dict():
    a = honeycomb((0.02, 0.0))
    D = dispersion(a, brillouin_zone(a, 9, (1, 1)), (1, 1))
    d = D.to_dict()
    json.dumps(d)
    assert d["crossing_unknowns"] == 4 and d["well_posed"] is False
