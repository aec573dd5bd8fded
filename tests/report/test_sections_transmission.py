"""granstress.report.sections.transmission: point-loaded slabs, rays and slab modes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from granstress.model import generators
from granstress.report.core import Settings
from granstress.report.sections import transmission as T
from granstress.transmission.rays import Ray

KEYS = ["gl", "gl-aspherical", "fpa", "dl"]


def test_the_section_passes_alone(section_alone):
    sec = section_alone("transmission")
    assert [f.name for f in sec.figures] == [
        *(f"{kind}-{k}" for k in KEYS for kind in ("network", "profiles")),
        "dispersion",
    ]
    assert all(f.png.startswith(b"\x89PNG") for f in sec.figures)
    assert [t.key for t in sec.tables] == ["slabs", "rays", "stability"]
    names = [c.name for c in sec.checks]
    assert len(names) == 8 * len(KEYS) == len(set(names))
    for k in KEYS:
        assert f"{k.upper()}: measured ray directions = predicted" in names
        assert f"{k.upper()}: no slab mode grows with depth" in names
        r = sec.results[k]
        # every measured ray is a predicted one, and together they carry the load
        assert len(r["measured_rays"]) == len(r["predicted_rays"]) >= 1
        assert abs(sum(x["share"] for x in r["measured_rays"]) - 1.0) < T.SHARE_TOL
        assert r["max_angle_deg"] <= T.ANGLE_TOL_DEG
        assert r["dispersion"]["growing"] == 0 and r["dispersion"]["well_posed"]
    # the aspherical GL slab is cut along the layer that stable_layer picks, not (1, 0)
    assert sec.results["gl-aspherical"]["layer"] != [1, 0]
    assert "stable_layer" in sec.results["gl-aspherical"]["array"]
    stab = sec.results["stability"]
    assert stab[0][0].startswith("random aspherical triangular") and len(stab) == 5
    assert len(sec.text) == 2 and sec.text[1].startswith("Stability of downward propagation")


def _ray(angle_deg: float, share: float | None, **kw) -> Ray:
    a = np.radians(angle_deg)
    return Ray((float(np.cos(a)), float(np.sin(a))), share, **kw)


def test_loaded_rays_drop_surface_rays_and_zero_shares():
    rays = [_ray(-60, 0.5), _ray(0, 0.0, surface=True), _ray(-120, 1e-9), _ray(-90, None)]
    assert T.loaded_rays(rays) == rays[:1]


def test_rays_are_paired_as_lines_and_mismatched_counts_fail():
    measured = [_ray(-119.5, 0.49), _ray(-60.2, 0.51)]
    predicted = [_ray(-60.0, 0.5), _ray(-120.0, 0.5)]
    c = T.compare_rays(measured, predicted)
    assert c.pairing == [1, 0] and c.unmatched == []
    assert c.max_angle == pytest.approx(0.5)
    assert c.share_difference == pytest.approx(0.01)
    rows = T.ray_rows("X", c)
    assert [r[2] for r in rows] == pytest.approx([-120.0, -60.0])
    assert {r[0] for r in rows} == {"X"} and rows[0][5] == pytest.approx(0.5)
    one = T.compare_rays(measured[:1], predicted)
    assert np.isinf(one.max_angle) and np.isinf(one.share_difference)
    assert one.partner(0) is None and one.unmatched == predicted
    rows = T.ray_rows("X", one)
    assert len(rows) == 3 and rows[0][2] is None and rows[1][1] is None


def test_layer_horizontal_turns_the_layer_vector_along_x():
    arr = generators.GENERATORS["honeycomb"]()
    rot = T.layer_horizontal(arr, (1, 1))
    L = np.array([1.0, 1.0]) @ rot.lattice
    assert abs(L[1]) < 1e-12 * np.linalg.norm(L) and L[0] > 0
    assert np.linalg.norm(L) == pytest.approx(np.linalg.norm(np.array([1.0, 1.0]) @ arr.lattice))


@pytest.fixture(scope="module")
def small_dl() -> T.SlabTransmission:
    case = next(c for c in T.cases(Settings(quick=True)) if c.key == "dl")
    return T.transmit(replace(case, size=(24, 12)), Settings(quick=True))


def test_a_small_slab_balances_and_its_checks_pass(small_dl):
    t = small_dl
    assert t.class_ == "DL" and t.figure_response is t.response
    assert t.balance < T.BALANCE_TOL
    checks = T.slab_checks(t) + T.mode_checks(t)
    assert len(checks) == 8 and all(c.passed for c in checks), [str(c) for c in checks]
    rec = T.results(t)
    assert (rec["width"], rec["depth"], rec["layer"]) == (24, 12, [1, 1])
    assert rec["grains"] == t.response.slab.n_grains
    assert T.slabs_table([t]).rows[0][:3] == [t.case.label, "DL", "24 x 12"]


def test_a_wrong_expected_class_fails_its_check(small_dl):
    wrong = replace(small_dl, case=replace(small_dl.case, expect="FPA"))
    first = T.slab_checks(wrong)[0]
    assert not first.passed and first.name == "DL slab: engine class is FPA"
    assert all(c.passed for c in T.slab_checks(wrong)[1:])


def test_the_figures_of_a_slab_keep_their_names(small_dl):
    assert T.network_figure(small_dl).name == "network-dl"
    assert T.profile_figure(small_dl).name == "profiles-dl"


def test_a_full_run_draws_a_slab_of_the_figure_size():
    case = next(c for c in T.cases(Settings()) if c.key == "gl")
    assert case.size == (480, 240) and case.figure_size == (60, 30)
    t = T.transmit(replace(case, size=(30, 12), figure_size=(16, 8)), Settings())
    assert (t.response.slab.width[0], t.response.slab.depth) == (30, 12)
    assert (t.figure_response.slab.width[0], t.figure_response.slab.depth) == (16, 8)
    assert len(t.modes.dispersion.q) == 121
    assert all(c.passed for c in T.slab_checks(t) + T.mode_checks(t))
