"""``granstress import --law``: the pair law and its contact stiffnesses in the array."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from packingfiles import hex_crystal

from granstress.cli import main
from granstress.model.io import load_array


@pytest.fixture(scope="module")
def crystal(tmp_path_factory) -> dict:
    return hex_crystal(tmp_path_factory.mktemp("hex"))


@pytest.mark.parametrize(("law", "eps"), [("harmonic", 2.0), ("hertz", 1.0)])
def test_law_stiffness_from_radii_and_overlaps(tmp_path: Path, crystal, capsys, law, eps):
    out = tmp_path / "a.json"
    argv = ["import", str(crystal["dump"]), "-o", str(out), "--json", "--law", law]
    if eps != 1.0:
        argv += ["--energy-scale", str(eps)]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["stiffness_source"] == "law"
    arr = load_array(out)
    assert arr.interaction.law == law and arr.interaction.energy_scale == eps
    s = 1.001  # diameter 1 + 1e-3, spacing 1
    delta = 1 - 1 / s
    expected = eps / s**2 if law == "harmonic" else 1.5 / s**2 * delta**0.5
    np.testing.assert_allclose(arr.stiffness[:, 0], expected, rtol=1e-9)
    raw = json.loads(out.read_text())
    assert raw["interaction"]["law"] == law and "stiffness" in raw["contacts"][0]


def test_without_law_the_source_is_uniform(crystal, capsys):
    assert main(["import", str(crystal["dump"]), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stiffness_source"] == "uniform"


def test_law_errors_are_one_line(tmp_path: Path, crystal, capsys):
    out = tmp_path / "a.json"
    # second neighbours touch with a wide gap: they do not overlap, no stiffness
    rc = main(["import", str(crystal["dump"]), "-o", str(out), "--law", "hertz", "--gap", "0.8"])
    err = capsys.readouterr().err
    assert rc == 2 and "do not overlap" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    for bad in ("0", "-1", "nan"):
        with pytest.raises(SystemExit) as exc:
            main(["import", str(crystal["dump"]), "--json", "--law=hertz", "--energy-scale=" + bad])
        assert exc.value.code == 2
        assert "--energy-scale" in capsys.readouterr().err
