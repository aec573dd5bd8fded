"""The facade respond(): what ``granstress respond`` prints, from the library."""

from __future__ import annotations

import json

import numpy as np
import pytest
from arrays import load_example
from slabcases import triangular

from granstress.cli import main
from granstress.core.errors import InputError, SingularSystemError
from granstress.core.serialize import dumps
from granstress.model.generators import generate
from granstress.model.io import dumps_array
from granstress.transmission import Response, respond


def _cli_json(capsys, path: str, *argv: str) -> tuple[dict, str]:
    assert main(["respond", path, *argv, "--json"]) == 0
    out, err = capsys.readouterr()
    return json.loads(out), err


def _without_timings(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "timings"}


@pytest.mark.parametrize(
    ("make", "kwargs", "argv"),
    [
        (triangular, {}, []),
        (lambda: generate("triangular", seed=3), {}, []),
        (lambda: generate("triangular", seed=3), {"layer": "auto"}, ["--layer", "auto"]),
        (
            lambda: load_example("triangular-frictionless"),
            {"load": "gravity"},
            ["--load", "gravity"],
        ),
    ],
)
def test_respond_equals_the_cli_json(capsys, tmp_path, make, kwargs, argv):
    arr = make()
    path = tmp_path / "a.json"
    path.write_text(dumps_array(arr))
    resp = respond(arr, 40, 12, **kwargs)
    assert isinstance(resp, Response)
    d, err = _cli_json(capsys, str(path), "--width", "40", "--depth", "12", *argv)
    mine = json.loads(dumps(resp))
    assert _without_timings(mine) == _without_timings(d)
    assert set(mine["timings"]) <= set(d["timings"])
    assert mine["law"] == d["law"] == resp.law.to_dict()
    assert mine["warnings"] == d["warnings"] == resp.warnings
    for w in resp.warnings:
        assert f"granstress: warning: {w}" in err
    assert resp.to_dict()["predicted_rays"] == [p.to_dict() for p in resp.predicted_rays]


def test_respond_law_and_warnings_for_a_python_user():
    r = respond(load_example("triangular-frictionless"), 30, 10)
    assert r.law.class_ and r.law.hyperbolic is False and r.law.complex_characteristics > 0
    assert any("elliptic" in w for w in r.warnings)
    ok = respond(triangular(), 60, 20)
    # its rotated normals need one tensile contact per layer (0.54 of the load)
    assert ok.warnings == [ok.response.tension.warning()] and ok.response.tension.in_tension
    assert not ok.law.fragile and len(ok.rays) == 2
    assert ok.layer_choice is None
    auto = respond(generate("triangular", seed=3), 60, 20, layer="auto")
    assert auto.layer_choice is not None and auto.layer_choice.stable
    assert auto.to_dict()["layer_choice"]["layer"] == list(auto.layer_choice.layer)


def test_respond_stream_3d_and_errors():
    st = respond(triangular(), 64, 30, stream_depths=True)
    assert st.response.to_dict()["method"] == "fft-stream" and len(st.rays) == 2
    few = respond(triangular(), 64, 30, stream_depths=True, depths=[5, 17, 29])
    # three kept depths are too few cuts to fit a ray: none is claimed
    assert few.to_dict()["depths"] == [5, 17, 29] and few.rays == []
    cub = respond(generate("cubic"), 12, 8, layer=((1, -1, 0), (0, 1, -1)))
    assert cub.slab.dimension == 3 and cub.warnings == [] and len(cub.predicted_rays) == 3
    with pytest.raises(SingularSystemError, match="parallel to the layers"):
        respond(load_example("honeycomb-frictional"), 40, 10)
    lsq = respond(load_example("honeycomb-frictional"), 40, 20, singular="lstsq")
    assert len(lsq.rays) == 2 and "singular" in lsq.response.conditioning
    with pytest.raises(InputError, match="depths"):
        respond(triangular(), 20, 6, depths=[2])
    with pytest.raises(InputError, match="stream"):
        respond(triangular(), 20, 6, sides="walls", stream_depths=True)
    with pytest.raises(InputError, match="point load"):
        respond(triangular(), 20, 6, load="gravity", at=3)
    with pytest.raises(InputError, match="layer"):
        respond(triangular(), 20, 6, layer="best")
    assert np.isfinite(lsq.to_dict()["residual"])
