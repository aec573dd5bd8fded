"""``granstress elastic``: the library's elastic analysis on the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from granstress.cli import main
from granstress.model.generators import disordered_supercell, generate
from granstress.model.io import dumps_array
from granstress.periodic.elastic import elastic


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(["elastic", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture()
def tri(tmp_path: Path) -> Path:
    path = tmp_path / "tri.json"
    path.write_text(dumps_array(disordered_supercell(generate("disks_triangular"), [4, 4], 0.1, 1)))
    return path


def test_json_is_the_library_result(tri: Path, capsys) -> None:
    rc, out, err = run(capsys, str(tri), "--json")
    assert rc == 0, err
    doc = json.loads(out)
    lib = elastic(str(tri))
    np.testing.assert_allclose(doc["elastic_tensor"], lib.elastic_tensor, rtol=1e-12)
    assert doc["bulk_modulus"] == pytest.approx(lib.bulk_modulus)
    assert doc["stiffness_source"] == "uniform" and doc["prestress"] is True
    assert doc["zero_modes"] == 0 and doc["excess_contacts"] == 48 - 31


def test_summary_and_no_prestress(tri: Path, capsys) -> None:
    rc, out, _ = run(capsys, str(tri))
    assert rc == 0 and "bulk modulus B = " in out and "G/B = " in out
    rc, out, _ = run(capsys, str(tri), "--no-prestress", "--json")
    assert rc == 0 and json.loads(out)["prestress"] is False


def test_floppy_and_bad_input(tmp_path: Path, capsys) -> None:
    floppy = tmp_path / "sq.json"
    floppy.write_text(dumps_array(generate("square_disks").supercell(np.diag([3, 3]))))
    rc, out, err = run(capsys, str(floppy), "--json")
    assert rc == 0
    doc = json.loads(out)
    assert doc["zero_modes"] == 4 and doc["elastic_tensor"] is None and not doc["rigid"]
    rc, out, _ = run(capsys, str(floppy))
    assert "not rigid" in out
    asph = tmp_path / "asph.json"
    asph.write_text(dumps_array(generate("triangular")))
    rc, out, err = run(capsys, str(asph))
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "branch vector" in err
    doc = json.loads(floppy.read_text())
    doc["contacts"][0]["stiffness"] = 0.0
    for c in doc["contacts"][1:]:
        c["stiffness"] = 1.0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    rc, out, err = run(capsys, str(bad))
    assert rc == 2 and err.startswith("granstress: error: contacts[0].stiffness:")
    rc, out, err = run(capsys, str(tmp_path / "missing.json"))
    assert rc == 2 and "cannot read" in err


def test_dos_option(tri: Path, capsys) -> None:
    rc, out, _ = run(capsys, str(tri), "--dos", "--json")
    assert rc == 0
    dos = json.loads(out)["density_of_states"]
    assert dos["complete"] and dos["modes"] == 2 * 16 - 2 and dos["omega_star"] > 0
    rc, out, _ = run(capsys, str(tri), "--dos")
    assert "omega* = " in out
