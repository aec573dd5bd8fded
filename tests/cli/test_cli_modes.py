"""``granstress modes``: depth modes of a slab before solving it."""

from __future__ import annotations

import json

import numpy as np
from arrays import load_example

from granstress.cli import main
from granstress.model.generators import generate
from granstress.model.io import dumps_array
from granstress.periodic.analysis import analyze


def _write(tmp_path, name, array) -> str:
    path = tmp_path / f"{name}.json"
    path.write_text(dumps_array(array))
    return str(path)


def test_stable_and_unstable_cuts(tmp_path, capsys):
    path = _write(tmp_path, "tri3", generate("triangular", seed=3))
    assert main(["modes", path, "--json", "--depth", "40"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["well_posed"] is False and d["growth_over_depth"] > 1e3
    assert d["warnings"]
    png = tmp_path / "m.png"
    assert main(["modes", path, "--layer", "1", "2", "--json", "--plot", str(png)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["well_posed"] is True and d["warnings"] == []
    assert png.stat().st_size > 10_000
    # the small-q branches carry the rays of the periodic analysis
    rays = analyze(generate("triangular", seed=3)).rays
    for t in d["small_q_rays"]:
        assert max(abs(np.dot(t, r)) for r in rays) > 1 - 1e-6


def test_honeycomb_three_rays(tmp_path, capsys):
    path = _write(tmp_path, "hc", load_example("honeycomb-frictional"))
    assert main(["modes", path, "--layer", "1", "1"]) == 0
    out = capsys.readouterr().out
    assert "stable: no mode grows" in out
    assert out.count(" deg") == 3


def test_bad_input(tmp_path, capsys):
    path = _write(tmp_path, "tri", generate("triangular"))
    assert main(["modes", path, "--layer", "2", "2"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("granstress: error: layer:")
    fcc = _write(tmp_path, "fcc", generate("fcc"))
    assert main(["modes", fcc]) == 2
    assert "2D" in capsys.readouterr().err
