"""``granstress respond``: JSON contract, options, figure, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from granstress.cli import main
from granstress.model.array import ArrayBuilder
from granstress.model.io import dumps_array

SPEC = Path(__file__).resolve().parents[2] / "examples"


def _spec(name: str) -> str:
    path = SPEC / f"{name}.json"
    return str(path)


@pytest.fixture
def tri_file(tmp_path) -> str:
    """Regular triangular FPA array (exact force chains at 60 and 150 degrees)."""
    lat = np.array([[1.0, 0.0], [-0.5, np.sqrt(3) / 2]])
    b = ArrayBuilder(lat)
    b.add_grain("A", [0.0, 0.0])
    for k, off in enumerate(([1, 0], [0, 1], [-1, -1])):
        R = np.array(off) @ lat
        a = 0.3 * (1, -1, 0)[k]
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        b.add_contact("A", "A", off, 0.5 * R, rot @ R)
    path = tmp_path / "tri.json"
    path.write_text(dumps_array(b.build()))
    return str(path)


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(["respond", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def run_json(capsys, *argv: str) -> dict:
    rc, out, err = run(capsys, *argv, "--json")
    assert rc == 0, err
    return json.loads(out)


def test_json_contract_fields(capsys, tri_file):
    d = run_json(capsys, tri_file, "--width", "120", "--depth", "40")
    for key in ("grains", "unknowns", "residual", "rays", "predicted_rays", "timings"):
        assert key in d
    assert d["grains"] == 120 * 40
    assert d["unknowns"] == d["equations"] == 3 * 120 * 40
    assert d["residual"] < 1e-12
    assert len(d["rays"]) == 2
    assert abs(sum(r["share"] for r in d["rays"]) - 1.0) < 1e-9
    for r in d["rays"]:
        assert np.isclose(np.linalg.norm(r["direction"]), 1.0)
        assert r["direction"][1] < 0  # into the slab (the top is +y for layers along a_0)
    dirs = sorted(tuple(np.round(r["direction"], 6)) for r in d["rays"])
    assert np.allclose(dirs, [(-0.5, -np.sqrt(3) / 2), (np.sqrt(3) / 2, -0.5)], atol=1e-6)
    assert len(d["predicted_rays"]) >= 2
    assert d["timings"]["total"] > 0
    assert d["load"]["points"][0]["cell"] == [60]


def test_honeycomb_layers_along_a_ray_fail_in_one_line(capsys):
    rc, out, err = run(capsys, _spec("honeycomb-frictional"), "--width", "40", "--depth", "10")
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert "parallel to the layers" in err
    d = run_json(
        capsys, _spec("honeycomb-frictional"), "--width", "40", "--depth", "20", "--least-squares"
    )
    assert len(d["rays"]) == 2
    d = run_json(
        capsys, _spec("honeycomb-frictional"), "--width", "60", "--depth", "30", "--layer", "1", "1"
    )
    assert len(d["rays"]) == 3 and d["residual"] < 1e-12


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--width", "0", "--depth", "5"], "width"),
        (["--width", "x", "--depth", "5"], "width"),
        (["--width", "10", "--depth", "2.5"], "depth"),
        (["--width", "10", "--depth", "5", "--layer", "2", "2"], "layer"),
        (["--width", "10", "--depth", "5", "--layer", "1"], "layer"),
        (["--width", "10", "--depth", "5", "--force", "1"], "force"),
        (["--width", "10", "--depth", "5", "--force", "1", "nan"], "force"),
        (["--width", "10", "--depth", "5", "--at", "10"], "at"),
        (["--width", "10", "--depth", "5", "--at-layer", "7"], "layer"),
        (["--width", "10", "--depth", "5", "--grain", "Z"], "grain"),
        (["--width", "10", "--depth", "5", "--stream", "--plot", "x.png"], "plot"),
        (["--width", "10", "--depth", "5", "--load", "gravity", "--at", "3"], "at"),
    ],
)
def test_bad_input_is_one_line_and_nothing_on_stdout(capsys, tri_file, argv, field):
    rc, out, err = run(capsys, tri_file, *argv)
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granstress: error:")
    assert field in lines[0]


def test_missing_file(capsys, tmp_path):
    rc, out, err = run(capsys, str(tmp_path / "nope.json"), "--width", "5", "--depth", "3")
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1


def test_loads_boundaries_and_methods(capsys, tri_file):
    g = run_json(capsys, tri_file, "--width", "20", "--depth", "6", "--load", "gravity")
    assert np.allclose(g["reaction"], [0.0, -120.0])
    assert g["rays"] == []
    dl = run_json(
        capsys,
        tri_file,
        "--width",
        "20",
        "--depth",
        "6",
        "--load",
        "distributed",
        "--force",
        "0",
        "-3",
    )
    assert np.allclose(dl["reaction"], [0.0, -3.0])
    p = run_json(
        capsys,
        tri_file,
        "--width",
        "30",
        "--depth",
        "6",
        "--force",
        "0.2",
        "-1",
        "--at",
        "4",
        "--at-layer",
        "2",
        "--method",
        "spsolve",
    )
    assert p["method"] == "spsolve" and p["residual"] < 1e-12
    assert np.allclose(p["reaction"], [0.2, -1.0])
    w = run_json(capsys, tri_file, "--width", "40", "--depth", "6", "--sides", "walls")
    assert w["method"] == "splu" and "minimum-norm" in w["conditioning"]["note"]
    rc, out, err = run(capsys, tri_file, "--width", "20", "--depth", "6", "--floor", "smooth")
    assert rc == 2 and "smooth floor" in err


def test_stream_mode(capsys, tri_file):
    d = run_json(
        capsys,
        tri_file,
        "--width",
        "200",
        "--depth",
        "60",
        "--stream",
        "--depths",
        "10",
        "20",
        "30",
        "40",
        "50",
    )
    assert d["method"] == "fft-stream" and d["depths"] == [10, 20, 30, 40, 50]
    assert d["residual"] < 1e-12
    assert len(d["rays"]) == 2


def test_three_dimensional_slab(capsys):
    d = run_json(
        capsys,
        _spec("cubic-spheres"),
        "--width",
        "6",
        "7",
        "--depth",
        "4",
        "--layer",
        "1",
        "-1",
        "0",
        "0",
        "1",
        "-1",
    )
    assert d["grains"] == 6 * 7 * 4 and d["residual"] < 1e-12
    assert np.allclose(d["reaction"], -np.array(d["up"]))


def test_plot_and_summary(capsys, tri_file, tmp_path):
    png = tmp_path / "net.png"
    rc, out, err = run(capsys, tri_file, "--width", "60", "--depth", "20", "--plot", str(png))
    assert rc == 0, err
    assert png.exists() and png.stat().st_size > 5000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "residual" in out and "measured" in out and "predicted" in out
    # no progress display when stderr is not a terminal (only the tension warning)
    assert [ln for ln in err.splitlines() if "carry tension" not in ln] == []


def test_growing_modes_are_warned_about(capsys, tmp_path, tri_file):
    """A slab whose layer transfer amplifies some wavenumber gets a plain warning on
    stderr and in the JSON; a stable slab gets none."""
    from granstress.model.generators import generate

    unstable = tmp_path / "unstable.json"
    unstable.write_text(dumps_array(generate("triangular", seed=3)))
    rc, out, err = run(capsys, str(unstable), "--width", "60", "--depth", "40", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["conditioning"]["amplification"] > 1e3
    assert d["warnings"] and "grow with depth" in d["warnings"][0]
    assert "granstress: warning:" in err
    d = run_json(capsys, tri_file, "--width", "60", "--depth", "40")
    assert [w for w in d["warnings"] if "carry tension" not in w] == []


def test_layer_auto(capsys, tmp_path):
    from granstress.model.generators import generate

    path = tmp_path / "tri3.json"
    path.write_text(dumps_array(generate("triangular", seed=3)))
    d = run_json(capsys, str(path), "--width", "120", "--depth", "60", "--layer", "auto")
    assert d["layer_choice"]["stable"] is True
    assert d["layer"] == d["layer_choice"]["layer"] != [1, 0]
    assert [w for w in d["warnings"] if "carry tension" not in w] == []
    assert len(d["rays"]) == 2 and d["residual"] < 1e-10


def test_elliptic_and_fragile_laws_are_named(capsys, tmp_path):
    """The spec triangular example has an elliptic law; a triangular array with a
    tensile ray (shares from force balance: one negative) is fragile."""
    from arrays import triangular

    rc, out, err = run(
        capsys, _spec("triangular-frictionless"), "--width", "40", "--depth", "8", "--json"
    )
    assert rc == 0
    d = json.loads(out)
    assert d["law"]["class"] == "GL" and d["law"]["hyperbolic"] is False
    assert d["predicted_rays"] == []
    assert any("elliptic" in w for w in d["warnings"])
    tri_b = triangular(
        dp=[[0.0, 0.03], [-0.027, -0.089], [-0.045, -0.099]],
        dn=[[0.018, 0.402], [-0.148, -0.186], [0.147, 0.107]],
    )
    path = tmp_path / "tri_b.json"
    path.write_text(dumps_array(tri_b))
    d = run_json(capsys, str(path), "--width", "48", "--depth", "16")
    assert d["law"]["fragile"] is True
    assert any(r["tension"] for r in d["predicted_rays"])
    assert any("fragile" in w for w in d["warnings"])
