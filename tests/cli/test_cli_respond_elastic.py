"""``granstress respond --closure elastic``: the response of a periodic packing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from granstress.cli import main
from granstress.model.generators import disordered_supercell, generate
from granstress.model.io import dumps_array
from granstress.transmission.elastic import elastic_response


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(["respond", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture()
def cell(tmp_path: Path) -> Path:
    path = tmp_path / "tri.json"
    arr = disordered_supercell(generate("disks_triangular"), [8, 8], 0.1, 1)
    path.write_text(dumps_array(arr))
    return path


def test_json_is_the_library_response(cell: Path, capsys) -> None:
    argv = [str(cell), "--closure", "elastic", "--point-force", "3", "0", "-1"]
    rc, out, err = run(capsys, *argv, "--coarse-grain", "1.0", "--json")
    assert rc == 0, err
    doc = json.loads(out)
    lib = elastic_response(str(cell), 3, [0.0, -1.0], coarse_grain=1.0)
    np.testing.assert_allclose(doc["contact_force_increments"], lib.contact_force_increments)
    assert len(doc["contact_force_increments"]) == 192 and len(doc["displacements"]) == 64
    assert doc["closure"] == "elastic" and doc["coarse_grain"]["width"] == 1.0
    rc, out, err = run(capsys, *argv, "--no-prestress")
    assert rc == 0 and "prestress off" in out and "contact force increments" in out


def test_hyperstatic_rigid_closure_names_the_elastic_one(cell: Path, capsys) -> None:
    rc, out, err = run(capsys, str(cell), "--width", "4", "--depth", "4")
    assert rc == 2 and "--closure elastic" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--closure", "elastic"], "point-force: --closure elastic needs"),
        (["--closure", "elastic", "--point-force", "0", "1"], "point-force: give GRAIN and 2"),
        (["--closure", "elastic", "--point-force", "99", "1", "0"], "point-force: grain index"),
        (["--closure", "elastic", "--point-force", "0", "0", "0"], "point-force: the force is"),
        (["--closure", "elastic", "--point-force", "0", "1", "x"], "point-force"),
        (["--point-force", "0", "1", "0"], "point-force: only with --closure elastic"),
        (["--no-prestress", "--width", "2", "--depth", "2"], "no-prestress: only with"),
        ([], "width: required"),
    ],
)
def test_bad_options_are_one_line_errors(cell: Path, capsys, extra, message) -> None:
    rc, out, err = run(capsys, str(cell), *extra)
    assert rc == 2 and out == ""
    assert err.startswith(f"granstress: error: {message}"), err
    assert len(err.strip().splitlines()) == 1


def test_floppy_packing_gets_its_zero_modes(tmp_path: Path, capsys) -> None:
    path = tmp_path / "sq.json"
    path.write_text(dumps_array(generate("square_disks").supercell(np.diag([3, 3]))))
    rc, out, err = run(capsys, str(path), "--closure", "elastic", "--point-force", "0", "1", "0")
    assert rc == 2 and "not rigid: 4 zero modes" in err
