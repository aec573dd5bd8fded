"""What the entry points accept in place of an array (granstress.model.inputs)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import granstress as gs
from granstress.model.inputs import as_array

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
EXAMPLE = ROOT / "examples" / "gl-triangular-aspherical.json"


def test_an_array_passes_through():
    a = gs.load_array(EXAMPLE)
    assert as_array(a) is a


def test_analyze_a_json_path_str_and_pathlike():
    by_str = gs.analyze(str(EXAMPLE))
    by_path = gs.analyze(EXAMPLE)
    direct = gs.analyze(gs.load_array(EXAMPLE))
    assert by_str.class_ == by_path.class_ == direct.class_ == "GL"
    assert by_str.to_dict() == direct.to_dict()


def test_analyze_an_import_result_and_a_dump_path():
    res = gs.import_packing(DATA / "jammed-disks.dump")
    an = gs.analyze(res)
    assert an.array is res.array or an.input_array is res.array
    by_path = gs.analyze(str(DATA / "jammed-disks.dump"))
    assert by_path.class_ == an.class_ == "hyperstatic"
    # 149 contacts, 64 grains: C - d (N - 1) self-stresses in the periodic box
    assert an.self_stresses == by_path.self_stresses == 149 - 2 * 63


def test_a_dump_without_a_json_suffix_that_holds_json_is_read_as_an_array(tmp_path):
    p = tmp_path / "array.txt"
    shutil.copy(EXAMPLE, p)
    assert gs.analyze(p).class_ == "GL"


def test_a_jam_result_gives_its_backbone_once():
    j = gs.jam(2, 16, 1e-3, seed=2)
    a = as_array(j)
    assert as_array(j) is a  # the same object: the analysis cache recognises it
    an = gs.analyze(j)
    assert an.input_array is a
    assert an.array.n_grains == j.grains and an.array.n_contacts == j.contacts
    assert an.measured_forces is not None and an.measured_forces.residual < 1e-8


@pytest.mark.parametrize("bad", [42, 1.5, None, [1, 2], b"array.json", {"lattice": []}])
def test_anything_else_is_an_input_error_naming_the_argument_and_type(bad):
    with pytest.raises(gs.InputError) as err:
        gs.analyze(bad)
    assert err.value.field == "array"
    assert type(bad).__name__ in str(err.value)


def test_respond_refuses_a_number_with_an_input_error():
    with pytest.raises(gs.InputError, match="^array: .*got int$"):
        gs.respond(42, 4, 4)


def test_missing_file_and_folder_are_input_errors(tmp_path):
    with pytest.raises(gs.InputError, match="no such file"):
        gs.analyze(tmp_path / "missing.json")
    with pytest.raises(gs.InputError, match="a directory"):
        gs.analyze(tmp_path)


def test_respond_takes_a_path():
    r = gs.respond(str(EXAMPLE), 8, 8)
    assert r.law.class_ == "GL"


def test_the_other_periodic_entry_points_take_the_same_inputs():
    from granstress.periodic import closed_form_report

    res = gs.import_packing(DATA / "jammed-disks.dump", contacts=DATA / "jammed-disks.contacts")
    mf = gs.measured_forces(res)
    assert mf.contacts == res.array.n_contacts and mf.residual < 1e-8
    assert gs.PeriodicAnalysis(res).compute().self_stresses == 149 - 2 * 63
    assert closed_form_report(str(EXAMPLE)).kind == "triangular"
    for call in (gs.measured_forces, gs.PeriodicAnalysis, closed_form_report):
        with pytest.raises(gs.InputError, match="got int$"):
            call(3)


def test_modes_and_elastic_refuse_a_number_the_same_way():
    with pytest.raises(gs.InputError, match="^array: .*got int$"):
        gs.modes(42, (1, 0))
    with pytest.raises(gs.InputError, match="^array: .*got int$"):
        gs.elastic(42)


def test_the_bloch_scan_takes_the_same_inputs():
    res = gs.import_packing(DATA / "jammed-disks.dump", contacts=DATA / "jammed-disks.contacts")
    from_result = gs.bloch_scan(res, 2)
    from_array = gs.bloch_scan(res.array, 2)
    assert from_result.to_dict() == from_array.to_dict()
    with pytest.raises(gs.InputError, match="^array: .*got int$"):
        gs.bloch_scan(42, 2)
