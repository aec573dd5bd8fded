"""The library's ``modes``: Bloch modes of a cut with its verdict, as the CLI prints it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from arrays import load_example
from slabcases import triangular

from granstress.core.errors import InputError
from granstress.core.serialize import dumps
from granstress.model.generators import generate
from granstress.model.io import dumps_array
from granstress.periodic.analysis import analyze
from granstress.transmission.modes import ModesResult, estimate_modes, modes


def test_an_unstable_and_a_stable_cut_of_the_same_array():
    arr = generate("triangular", seed=3)
    bad = modes(arr, (1, 0), depth=40)
    assert isinstance(bad, ModesResult)
    assert not bad.stable and bad.status == "unstable"
    assert bad.wavenumbers_with_growing_modes > 0 and bad.growth_over_depth > 1e3
    assert bad.stability_line().startswith("unstable: modes grow with depth at ")
    good = modes(arr, (1, 2))
    assert good.stable and good.warnings == [] and good.status.startswith("stable")
    rays = analyze(arr).rays  # the small-q branches carry the periodic analysis' rays
    for t in good.small_q_rays:
        assert max(abs(np.dot(t, r)) for r in rays) > 1 - 1e-6


def test_the_result_prints_a_summary_and_draws(tmp_path):
    res = modes(load_example("honeycomb-frictional"), (1, 1), samples=9)
    text = repr(res)
    assert text.startswith("<ModesResult layer 1 1: stable") and "9 wavenumbers" in text
    assert "deg" in text and "object at 0x" not in text
    ax_re, ax_im = res.plot()
    assert ax_re.figure is ax_im.figure and ax_re.lines
    ax_re.figure.savefig(tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 1000


def test_to_dict_is_the_json_of_the_command(tmp_path, capsys):
    from granstress.cli import main

    arr = generate("triangular", seed=3)
    path = tmp_path / "tri3.json"
    path.write_text(dumps_array(arr))
    assert main(["modes", str(path), "--json", "--samples", "9", "--depth", "40"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert json.loads(dumps(modes(str(path), samples=9, depth=40))) == cli


def test_lengths_come_back_in_the_array_units():
    arr = generate("triangular", seed=3)
    big = arr.transformed(scale=2.0**40)
    one, two = modes(arr, samples=9).to_dict(), modes(big, samples=9).to_dict()
    np.testing.assert_allclose(np.array(two["dispersion"]["q"]) * 2.0**40, one["dispersion"]["q"])
    assert two["well_posed"] == one["well_posed"]
    assert two["dispersion"]["frame"]["spacing"] == pytest.approx(
        one["dispersion"]["frame"]["spacing"] * 2.0**40
    )


def test_bad_arguments_are_input_errors_naming_the_field():
    arr = generate("triangular")
    cases = [
        (dict(layer=(2, 2)), "layer: gcd"),
        (dict(layer=(1,)), "layer:"),
        (dict(layer=(1.5, 0)), "layer: must be an integer"),
        (dict(samples=2), "samples: must be at least 3"),
        (dict(depth=0), "depth: must be at least 1"),
        (dict(samples=10**14), "samples:"),
    ]
    for kwargs, message in cases:
        with pytest.raises(InputError, match=message):
            modes(arr, **kwargs)
    with pytest.raises(InputError, match="2D"):
        modes(generate("fcc"))
    with pytest.raises(InputError):
        modes(42)


def test_modes_estimate_follows_the_pencil_size():
    arr = triangular()
    small = estimate_modes(arr, 65, (1, 0))
    skew = estimate_modes(arr, 65, (-1000, 1))
    assert "pencil size 3)" in small.what and skew.seconds > 100 * small.seconds
