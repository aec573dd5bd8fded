"""The elastic closure of a slab (transmission/elasticslab.py): balance, the minimal
array's stiffness-independent forces, the hyperstatic array's elastic peak, floppy slabs."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.core.errors import AnalysisError, InputError
from granstress.model.array import PeriodicArray
from granstress.model.generators import generate
from granstress.transmission.elasticslab import ElasticSlabResponse, solve_elastic
from granstress.transmission.pointload import respond
from granstress.transmission.slab import build_slab
from granstress.transmission.solvers import solve


def with_stiffness(array: PeriodicArray, k: np.ndarray) -> PeriodicArray:
    return PeriodicArray(
        array.lattice,
        array.names,
        array.centers,
        array.between,
        array.offsets,
        array.points,
        array.normals,
        array.friction,
        array.description,
        **array._extras(stiffness=k),
    )


def scattered(array: PeriodicArray, seed: int) -> PeriodicArray:
    """Stiffnesses spread log-uniformly over a factor 10."""
    rng = np.random.default_rng(seed)
    return with_stiffness(array, 10.0 ** rng.uniform(0.0, 1.0, array.n_contacts))


def balance(resp) -> float:
    """max |E x + F| from the assembled matrix (not the solver's own residual)."""
    s = resp.slab
    E = s.matrix()
    x = resp.x.reshape(-1)
    keep = np.setdiff1d(np.arange(x.size), s.floor_dropped_columns)
    return float(np.max(np.abs(E @ x[keep] + s.load_vector(resp.load))))


@pytest.mark.parametrize(
    ("sides", "floor"), [("periodic", "rough"), ("walls", "rough"), ("walls", "smooth")]
)
def test_elastic_forces_balance_the_load(sides: str, floor: str) -> None:
    slab = build_slab(generate("disks_triangular"), 16, 8, sides=sides, floor=floor)
    resp = solve_elastic(slab, slab.point_load(force=[0.3, -1.0]))
    assert isinstance(resp, ElasticSlabResponse)
    assert balance(resp) < 1e-12 and resp.residual < 1e-12
    if sides == "periodic":  # the supports carry the whole load (walls take a part)
        np.testing.assert_allclose(resp.reaction, [0.3, -1.0], atol=1e-12)
    assert resp.stiffness_source == "uniform" and resp.max_displacement > 0


def test_minimal_array_forces_do_not_depend_on_stiffness() -> None:
    tri = generate("triangular")  # the paper's array: z = 6 = minimal for aspherical grains
    slab = build_slab(tri, 20, 10)
    assert slab.is_square
    rigid = solve(slab)
    scale = float(np.max(np.abs(rigid.x)))
    for arr in (tri, scattered(tri, 1)):
        el = solve_elastic(build_slab(arr, 20, 10))
        assert balance(el) < 1e-12
        np.testing.assert_allclose(el.x, rigid.x, atol=1e-10 * scale)
    # the transmitted force travels down two rays: two peaks below the top layers
    assert max(el.spread.peaks[2:]) == 2


def test_hyperstatic_array_spreads_in_one_peak_growing_linearly() -> None:
    arr = generate("disks_triangular")  # z = 6 > 2d = 4 for frictionless disks
    slab = build_slab(arr, 80, 40)
    assert not slab.is_square
    resp = solve_elastic(slab)
    sp = resp.spread
    assert sp is not None and all(p == 1 for p in sp.peaks[1:])
    layers = [4, 8, 12, 16]  # well above the rigid bottom (about 35 length units down)
    h, w = sp.depths[layers], sp.widths[layers]
    A = np.vstack([h, np.ones_like(h)]).T
    coef, *_ = np.linalg.lstsq(A, w, rcond=None)
    rel = np.sqrt(np.mean((A @ coef - w) ** 2)) / np.mean(w)
    assert coef[0] > 0.3 and rel < 0.03, (coef, rel)
    assert 0.3 < w[-1] / h[-1] < 1.5  # Flamant's half-plane: width = depth


def test_hyperstatic_forces_depend_on_stiffness() -> None:
    arr = generate("disks_triangular")
    a = solve_elastic(build_slab(arr, 20, 10))
    b = solve_elastic(build_slab(scattered(arr, 2), 20, 10))
    assert b.stiffness_source == "file"
    assert balance(b) < 1e-12
    diff = np.max(np.abs(a.x - b.x)) / np.max(np.abs(a.x))
    assert diff > 0.05, diff
    # a uniform change of every stiffness changes nothing
    c = solve_elastic(build_slab(with_stiffness(arr, np.full(arr.n_contacts, 7.0)), 20, 10))
    np.testing.assert_allclose(c.x, a.x, atol=1e-12)


def test_floppy_slab_is_refused_with_its_zero_modes() -> None:
    # frictionless disks on a square lattice: every layer slides along itself
    slab = build_slab(generate("square_disks"), 6, 3)
    with pytest.raises(AnalysisError, match="has 3 zero modes"):
        solve_elastic(slab)
    # a smooth floor under periodic sides lets the whole slab slide
    slab = build_slab(generate("disks_triangular"), 8, 4, floor="smooth")
    with pytest.raises(AnalysisError, match="has 1 zero modes"):
        solve_elastic(slab)


def test_respond_takes_the_elastic_closure() -> None:
    arr = generate("disks_triangular")
    out = respond(arr, 20, 10, closure="elastic", force=[0.0, -1e30])
    d = out.to_dict()
    assert d["closure"] == "elastic" and d["method"] == "elastic-splu"
    assert d["zero_modes"] == 0 and d["stiffness_source"] == "uniform"
    assert d["reaction_error"] < 1e-12 * 1e30
    ref = respond(arr, 20, 10, closure="elastic").to_dict()
    np.testing.assert_allclose(d["max_displacement"], 1e30 * ref["max_displacement"], rtol=1e-12)
    assert d["spread"]["widths"] == pytest.approx(ref["spread"]["widths"], rel=1e-9, abs=1e-6)
    with pytest.raises(InputError, match="closure"):
        respond(arr, 20, 10, closure="soft")
    with pytest.raises(InputError, match="method"):
        respond(arr, 20, 10, closure="elastic", method="fft")


def test_rough_contacts_use_both_stiffnesses() -> None:
    # frictional honeycomb (z = 3, minimal): the Cartesian unknowns of rough contacts
    # get k_n n n + k_t (I - n n); minimal, so the forces stay the rigid closure's
    hc = generate("honeycomb")
    assert hc.friction.all()
    rigid = solve(build_slab(hc, 12, 8, layer=(1, 1)))
    rng = np.random.default_rng(3)
    k = 10.0 ** rng.uniform(0.0, 1.0, (hc.n_contacts, 2))
    for arr in (hc, with_stiffness(hc, k)):
        el = solve_elastic(build_slab(arr, 12, 8, layer=(1, 1)))
        assert balance(el) < 1e-12
        np.testing.assert_allclose(el.x, rigid.x, atol=1e-10 * np.max(np.abs(rigid.x)))
    # hyperstatic disks with walls and a rough floor: k_t does not enter frictionless
    # contacts, k_n does
    disks = generate("disks_triangular")
    a = solve_elastic(build_slab(disks, 10, 5))
    kk = np.stack([np.full(disks.n_contacts, 2.0), np.full(disks.n_contacts, np.nan)], 1)
    kk[0, 0] = 20.0
    b = solve_elastic(build_slab(with_stiffness(disks, kk), 10, 5))
    assert np.max(np.abs(a.x - b.x)) > 1e-3


def test_3d_minimal_slab() -> None:
    fcc = generate("fcc", seed=0)
    slab = build_slab(fcc, 6, 4)
    rigid = solve(slab)
    el = solve_elastic(slab)
    assert el.spread is None  # the spread is measured in 2D
    # soft slab: the balance is at the round-off of displacements of order 1e6
    assert el.residual < 1e-7 and el.max_displacement > 1e3
    np.testing.assert_allclose(el.x, rigid.x, atol=1e-6 * np.max(np.abs(rigid.x)))
