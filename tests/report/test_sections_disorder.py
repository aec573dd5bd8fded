"""granstress.report.sections.disorder: disordered cells on Dask, class and self-averaging."""

from __future__ import annotations

import numpy as np

from granstress.ensembles.spec import parse_spec
from granstress.ensembles.summary import Group, Summary
from granstress.report.sections import disorder


def test_the_section_passes_alone(section_alone):
    sec = section_alone("disorder")
    assert [t.key for t in sec.tables] == [
        "disorder",
        "disorder_scaling",
        "disorder_angles",
        "disorder_mechanism",
        "disorder_crossover",
    ]
    assert [f.name for f in sec.figures] == [
        "disorder-rays",
        "disorder-law",
        "disorder-mechanism",
        "disorder-band",
    ]
    assert all(f.png[:4] == b"\x89PNG" for f in sec.figures)
    assert sec.results["size"] == "quick"
    size = disorder.SIZES["quick"]
    groups = sec.results["groups"]
    per_cell = {"triangular": 2, "honeycomb": 2, "fcc": 3}
    assert len(groups) == size.cells * sum(
        len(size.amplitudes_3d if d == 3 else size.amplitudes_2d)
        * len(size.sizes_3d if d == 3 else size.sizes_2d)
        for d in per_cell.values()
    )
    assert {disorder.lattice_of(g["family"]) for g in groups} == set(per_cell)
    assert all(g["realisations"] == size.realisations for g in groups)
    assert all(set(g["classes"]) == {"GL"} for g in groups)
    # every principal angle: 3 per fcc realisation, 1 per 2D one
    for g in groups:
        k = 3 if disorder.lattice_of(g["family"]) == "fcc" else 1
        assert {len(v) for v in g["law_sines"].values()} == {k}
    # the findings under their own heading, the class first; no difference from the paper
    assert sec.findings[0].startswith("Class: ") and "stays GL" in sec.findings[0]
    assert any(n.startswith("Median spread ~ M^b") for n in sec.findings)
    assert any(n.startswith("Near-floppy band") for n in sec.findings)
    assert sec.notes == []
    assert {c["predictor"] for c in sec.results["correlations"]} == {
        "e0_smallest",
        "love_weber_rel",
        "law_sensitivity",
    }


def test_the_specs_of_every_size_are_valid_and_grow():
    counts = {}
    for size in ("quick", "default", "full"):
        spec = parse_spec(disorder.spec_text(size, seed=7))
        cells = disorder.SIZES[size].cells
        assert len(spec.families) == 3 * cells
        assert [disorder.lattice_of(f.name) for f in spec.families][::cells] == [
            "triangular",
            "honeycomb",
            "fcc",
        ]
        counts[size] = sum(
            f.realisations * len(f.supercells) * len(f.amplitudes) for f in spec.families
        )
    assert counts["quick"] < counts["default"] < counts["full"]
    # the report's default: at least 24 realisations per point, at least 4 cells per lattice
    assert disorder.SIZES["default"].realisations >= 24 and disorder.SIZES["default"].cells >= 4
    full = parse_spec(disorder.spec_text("full"))
    largest = max(np.prod(s) for s in full.family("honeycomb-3").supercells) * 2
    assert 5e3 < largest <= 1e4  # the documented full size reaches ~10^4 grains
    # no 2D supercell commensurate with the K point
    for size in disorder.SIZES.values():
        assert all(n % 3 for n in size.sizes_2d)


def _group(family, amplitude, size, spread, err):
    return Group(family, "perturbed-supercell", {"amplitude": amplitude, "supercell": [size, 1]},
                 size, 8, 0, {"GL": 8}, 0, 8, [0.0, 90.0], spread, err)  # fmt: skip


def test_crossover_is_linear_response_and_its_extrapolation():
    # spread = 10 A M^-1/2 exactly: linear in A, self-averaging
    groups = [
        _group("tri", a, m, 10 * a * 100 * m**-0.5, 0.05 * 10 * a * 100 * m**-0.5)
        for a in (0.01, 0.1)
        for m in (25, 100, 400)
    ]
    cs, fits = disorder.crossover(Summary(groups, []))
    assert len(cs) == 3 and all(abs(c.ratio - 1) < 1e-12 for c in cs)
    # A_c = 0.01 * 10 / s(0.01) = sqrt(M) / 100, hence exponent +1/2
    for c in cs:
        assert abs(c.amplitude_c - np.sqrt(c.size) / 100) < 1e-12
    # the measured spread crosses 10 degrees between the two amplitudes at M = 25 (2 -> 20
    # degrees) but not at M = 400 (0.5 -> 5 degrees)
    by = {c.size: c for c in cs}
    assert by[25].bracket == (0.01, 0.1) and by[400].bracket is None
    (fit,) = fits
    assert abs(fit.exponent - 0.5) < 1e-9 and fit.quantity == "tri"


def test_verdicts():
    from granstress.ensembles.summary import fit_power_law

    f = fit_power_law([10, 100, 1000], [1.0, 10**-0.5, 0.1], [0.01, 0.01 * 10**-0.5, 0.001])
    assert disorder.verdict(f).startswith("self-averaging")
    f = fit_power_law([10, 100], [1.0, 1.0], [0.1, 0.1])
    assert disorder.verdict(f).startswith("not self-averaging")
    f = fit_power_law([10, 100], [1.0, 0.8], [0.5, 0.5])
    assert disorder.verdict(f).startswith("undecided")


def test_the_documented_full_spec_is_the_sections():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "docs" / "disorder-full.toml"
    assert path.read_text() == disorder.spec_text("full")


def test_primitive_cells_are_the_disorder_free_references():
    prim = {p.family: p for p in disorder.primitives(1)}
    assert {p.class_ for p in prim.values()} == {"GL"}
    assert prim["fcc-2"].rays_deg == () and prim["fcc-2"].separation_deg is None
    # the honeycomb's law has one ray along c (eq. of the friction section: c x sigma x ...)
    c = np.array(disorder.LATTICES[1][2]["c"])
    along_c = np.degrees(np.arctan2(c[1], c[0])) % 180
    assert min(abs(a - along_c) for a in prim["honeycomb-3"].rays_deg) < 1e-6
    assert 0 < prim["honeycomb-3"].separation_deg < prim["triangular-2"].separation_deg <= 90
