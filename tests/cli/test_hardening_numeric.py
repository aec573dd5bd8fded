"""Numeric range: lengths normalised by the array's own scale (statics is
scale-invariant, T carries one power of length), loads normalised likewise, overflow
refused, no numpy warnings; the closed forms never refuse a valid array."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from arrays import load_example
from slabcases import triangular

from granstress.cli import main
from granstress.core.errors import InputError
from granstress.model.io import dumps_array
from granstress.model.scale import MAX_LENGTH_RATIO, normalise


def _file(tmp_path: Path, name: str, doc: dict | str) -> Path:
    p = tmp_path / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return p


def _json(capsys, argv: list[str]) -> tuple[dict, str]:
    assert main([*argv, "--json"]) == 0, capsys.readouterr().err
    out, err = capsys.readouterr()
    return json.loads(out), err


# ------------------------------------------------------------------ scale invariance
def test_respond_on_an_array_scaled_by_1e160(capsys, tmp_path):
    a = triangular()
    base, _ = _json(capsys, ["respond", str(_file(tmp_path, "a.json", dumps_array(a))),
                             "--width", "30", "--depth", "10"])  # fmt: skip
    for s in (1e160, 1e-160):
        path = _file(tmp_path, "s.json", dumps_array(a.transformed(scale=s)))
        d, err = _json(capsys, ["respond", str(path), "--width", "30", "--depth", "10"])
        assert "RuntimeWarning" not in err and "Traceback" not in err
        assert d["residual_relative"] < 1e-12
        assert d["max_force"] == pytest.approx(base["max_force"], rel=1e-9)
        assert d["tension"]["in_tension"] == base["tension"]["in_tension"]
        for r0, r1 in zip(base["rays"], d["rays"], strict=True):
            np.testing.assert_allclose(r1["direction"], r0["direction"], atol=1e-9)
        assert d["layer_spacing"] == pytest.approx(base["layer_spacing"] * s, rel=1e-12)


def test_modes_on_an_array_scaled_by_1e160_counts_as_the_original(capsys, tmp_path):
    a = load_example("triangular-frictionless")
    base, _ = _json(capsys, ["modes", str(_file(tmp_path, "a.json", dumps_array(a)))])
    path = _file(tmp_path, "s.json", dumps_array(a.transformed(scale=1e160)))
    d, err = _json(capsys, ["modes", str(path)])
    assert err == ""
    for key in ("modes", "well_posed", "wavenumbers_with_growing_modes"):
        assert d[key] == base[key], key
    assert d["max_growth_per_layer"] == pytest.approx(base["max_growth_per_layer"], rel=1e-9)
    q0, q1 = np.array(base["dispersion"]["q"]), np.array(d["dispersion"]["q"])
    np.testing.assert_allclose(q1 * 1e160, q0, rtol=1e-9)  # in the array's units


@pytest.mark.parametrize(
    ("where", "value"), [("tiny lattice, far point", 1.0), ("a 1e308 point", 1e308)]
)
def test_geometry_beyond_float64_is_refused(capsys, tmp_path, where, value):
    doc = json.loads(dumps_array(load_example("triangular-frictionless")))
    if where.startswith("tiny"):
        doc["lattice"] = [[x * 1e-300 for x in row] for row in doc["lattice"]]
        for c in doc["contacts"]:
            c["point"] = [x * 1e-300 for x in c["point"]]
    doc["contacts"][0]["point"] = [value, 0.0]
    path = _file(tmp_path, "far.json", doc)
    for argv in (["respond", str(path), "--width", "10", "--depth", "4"], ["modes", str(path)]):
        assert main(argv) == 2
        out, err = capsys.readouterr()
        assert out == "" and len(err.strip().splitlines()) == 1
        assert err.startswith("granstress: error: contacts[0].point: lies ")
        assert "lattice spacings from the origin" in err
    with pytest.raises(InputError, match="lattice spacings"):
        normalise(
            load_example("triangular-frictionless").transformed(shift=[MAX_LENGTH_RATIO * 10] * 2)
        )
    assert normalise(load_example("triangular-frictionless")).scale == 1.0


def test_a_1e308_force_is_a_true_result_not_a_false_success(capsys, tmp_path):
    path = _file(tmp_path, "a.json", dumps_array(triangular()))
    unit, _ = _json(capsys, ["respond", str(path), "--width", "30", "--depth", "10"])
    for force, size in ((["0", "-1e308"], 1e308), (["0", "-1e-300"], 1e-300)):
        d, err = _json(
            capsys, ["respond", str(path), "--width", "30", "--depth", "10", "--force", *force]
        )
        assert "RuntimeWarning" not in err
        assert d["residual_relative"] < 1e-12 and d["residual"] > 0
        assert d["max_force"] == pytest.approx(unit["max_force"] * size, rel=1e-12)
        assert len(d["rays"]) == len(unit["rays"]) == 2
        t, t0 = d["tension"], unit["tension"]
        assert t["in_tension"] == t0["in_tension"]
        assert t["max_tensile_relative"] == pytest.approx(t0["max_tensile_relative"], rel=1e-12)


def test_forces_that_overflow_are_refused(capsys, tmp_path):
    path = _file(tmp_path, "a.json", dumps_array(triangular()))
    # gravity of 1e308 per grain: the support reactions exceed float64
    argv = ["respond", str(path), "--width", "30", "--depth", "10", "--load", "gravity"]
    assert main([*argv, "--force", "1e308"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("granstress: error: force: ") and "float64" in err


def test_numpy_warnings_never_reach_the_user(tmp_path):
    a = load_example("triangular-frictionless").transformed(scale=1e160)
    path = _file(tmp_path, "big.json", dumps_array(a))
    r = subprocess.run(
        [sys.executable, "-m", "granstress", "analyze", str(path)], capture_output=True,
        timeout=120,
    )  # fmt: skip
    err = r.stderr.decode()
    assert "Warning" not in err and "Traceback" not in err
    assert r.returncode in (0, 2) and len(err.strip().splitlines()) <= 1


# ------------------------------------------------------------------ closed forms
def _triangular_doc(**changes) -> dict:
    doc = json.loads(dumps_array(load_example("triangular-frictionless")))
    if "offset" in changes:
        doc["contacts"][2]["offset"] = changes["offset"]
    if "normals" in changes:
        for c, n in zip(doc["contacts"], changes["normals"], strict=True):
            c["normal"] = n
    return doc


@pytest.mark.parametrize(
    ("changes", "why"),
    [
        ({"offset": [2, 1]}, "the three lattice vectors do not close a triangle"),
        ({"normals": [[1, 0], [-1, 0], [1, 0]]}, "two of the three normals are parallel"),
    ],
)
def test_analyze_reports_a_closed_form_that_does_not_apply(capsys, tmp_path, changes, why):
    path = _file(tmp_path, "a.json", _triangular_doc(**changes))
    d, err = _json(capsys, ["analyze", str(path)])
    cf = d["closed_form"]
    assert cf["kind"] == "triangular" and cf["applies"] is False and why in cf["note"]
    assert d["class"]  # the analysis itself is reported
    assert main(["analyze", str(path)]) == 0
    assert "does not apply" in capsys.readouterr().out.replace("\n", " ")


def test_analyze_refuses_geometry_beyond_float64(capsys, tmp_path):
    doc = json.loads(dumps_array(load_example("triangular-frictionless")))
    doc["contacts"][0]["point"] = [1e308, 0.0]
    assert main(["analyze", str(_file(tmp_path, "p.json", doc))]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("granstress: error: contacts[0].point: lies 9.53e+307")
