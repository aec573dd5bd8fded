"""Typed results of the periodic layer: what the command line prints, the Python
result holds, under the same names; the characteristic forms, the closed-form
comparison and the class meanings."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import granstress as gs
from granstress.cli import main
from granstress.periodic.characteristics import characteristic_det
from granstress.periodic.classes import CLASS_MEANINGS, CLASSES
from granstress.periodic.closedforms import ClosedFormComparison, closed_form_report
from granstress.periodic.forces import IncompleteForces, MeasuredForces

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
DATA = ROOT / "tests" / "data"


@pytest.fixture(scope="module")
def packing_file(tmp_path_factory):
    res = gs.import_packing(DATA / "jammed-disks.dump", contacts=DATA / "jammed-disks.contacts")
    path = tmp_path_factory.mktemp("packing") / "packing.json"
    from granstress.model.io import dumps_array

    path.write_text(dumps_array(res.array))
    return path


def _cli_json(path, capsys) -> dict:
    assert main(["analyze", str(path), "--json", "--no-progress"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("name", ["gl-triangular-aspherical", "mixed-diamond-displaced"])
def test_to_dict_is_the_cli_json(name, capsys):
    path = EXAMPLES / f"{name}.json"
    assert gs.analyze(path).to_dict() == _cli_json(path, capsys)


def test_measured_forces_block_in_python_and_cli(packing_file, capsys):
    an = gs.analyze(packing_file)
    d = an.to_dict()
    assert d == _cli_json(packing_file, capsys)
    mf = an.measured_forces
    assert isinstance(mf, MeasuredForces)
    assert d["measured_forces"] == mf.to_dict()
    assert d["measured_forces"]["complete"] is True
    assert d["measured_forces"]["given"] == d["contacts"] == 149
    # the dump's forces are a balanced self-stress of the imported network
    assert mf.residual < 1e-8 and mf.outside_self_stresses < 1e-8
    assert "measured_forces" not in an.to_dict(blocks=False)
    assert "closed_form" not in an.to_dict(blocks=False)


def test_partial_forces_are_an_incomplete_block(packing_file, tmp_path):
    doc = json.loads(packing_file.read_text())
    del doc["contacts"][3]["force"]
    p = tmp_path / "partial.json"
    p.write_text(json.dumps(doc))
    mf = gs.analyze(p).measured_forces
    assert isinstance(mf, IncompleteForces) and not mf.complete
    assert mf.to_dict() == {"complete": False, "given": 148, "contacts": 149}


def test_new_and_former_names_read_the_same_values():
    an = gs.analyze(EXAMPLES / "gl-triangular-aspherical.json")
    assert an.rays is an.characteristic_directions
    ch = an.characteristics
    assert ch.complex_roots == ch.complex_characteristics == 0
    d = an.to_dict()
    assert d["characteristic_directions"] == an.characteristic_directions.tolist()
    assert d["complex_characteristics"] == ch.complex_characteristics


@pytest.mark.parametrize(
    "name, kind",
    [
        ("gl-triangular-aspherical", "hyperbolic"),
        ("dl-honeycomb-distorted", "hyperbolic"),
        ("triangular-frictionless", "elliptic"),
    ],
)
def test_the_type_of_a_2d_law(name, kind):
    ch = gs.analyze(EXAMPLES / f"{name}.json").characteristics
    assert ch.type == kind
    assert ch.describe().startswith(kind)
    assert ch.to_dict()["type"] == kind
    assert (ch.complex_characteristics == 0) == (kind == "hyperbolic")


def test_characteristic_form_is_det_q_up_to_its_scale():
    an = gs.analyze(EXAMPLES / "mixed-diamond-displaced.json")
    form = an.characteristic_form
    assert form.degree == 4 and form.dimension == 3
    assert dict(form) == form.to_dict() and form["degree"] == 4
    N, T = an._constit_m.T, an._differential_mandel
    rng = np.random.default_rng(5)
    ratios = []
    for k in rng.normal(size=(6, 3)):
        det = characteristic_det(k, N, T, 3)
        ratios.append(form(k) / det)
    assert np.ptp(ratios) < 1e-9 * abs(np.mean(ratios))  # one constant: the normalisation
    assert "CharacteristicForm degree 4" in repr(form)


def test_closed_form_comparison_reads_as_its_dict():
    cf = closed_form_report(gs.load_array(EXAMPLES / "gl-triangular-aspherical.json"))
    assert isinstance(cf, ClosedFormComparison)
    assert dict(cf) == cf.to_dict()
    assert cf["kind"] == cf.kind == "triangular" and cf.agrees
    assert "chirality" in cf and cf["chirality"] == cf.extras["chirality"]
    assert cf.notes()[0].startswith("closed form (triangular")
    none = closed_form_report(gs.load_array(EXAMPLES / "hyperstatic-triangular-disks.json"))
    assert none.kind is None and not none.applies and none.notes() == []


def test_every_class_has_a_meaning():
    assert set(CLASS_MEANINGS) == set(CLASSES)
    an = gs.analyze(EXAMPLES / "fpa-square-disks.json")
    assert an.class_meaning == CLASS_MEANINGS["FPA"].meaning
    assert CLASS_MEANINGS["hyperstatic"].statically_determinate is False


def test_repr_before_and_after_compute():
    a = gs.load_array(EXAMPLES / "gl-triangular-aspherical.json")
    fresh = gs.PeriodicAnalysis(a)
    assert repr(fresh).endswith("not computed>")
    text = repr(fresh.compute())
    assert "class GL" in text and "rays at [14.6, 103.6] deg" in text
