"""``granstress export``: LAMMPS data read back by LAMMPS, VTK read back by meshio."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np
import pytest
from packingfiles import fcc_crystal, jammed_disks, run_lammps

from granstress.cli import main
from granstress.model.io import load_array
from granstress.model.packings.importing import import_packing


def network(array) -> set[tuple]:
    out = set()
    for (g, h), v in zip(array.between, array.branch_vectors, strict=True):
        a, b = array.source_ids[g], array.source_ids[h]
        if (a, *(-v).round(6)) < (b, *v.round(6)):
            a, b, v = b, a, -v
        out.add((a, b, *(v.round(6) + 0.0)))
    return out


def imported(folder: Path, files: dict, capsys) -> Path:
    out = folder / "packing.json"
    assert (
        main(["import", str(files["dump"]), "--contacts", str(files["contacts"]), "-o", str(out)])
        == 0
    )
    capsys.readouterr()
    return out


@pytest.mark.parametrize("maker", [fcc_crystal, jammed_disks])
def test_lammps_data_round_trip_through_lammps(tmp_path: Path, capsys, maker) -> None:
    """Our data file read by LAMMPS (read_data) and dumped again: the same network."""
    files = maker(tmp_path)
    array_file = imported(tmp_path, files, capsys)
    data = tmp_path / "out.data"
    assert main(["export", str(array_file), "--format", "lammps-data", "-o", str(data)]) == 0
    assert "atoms written" in capsys.readouterr().out
    original = load_array(array_file)
    dump = tmp_path / "again.dump"
    dim = original.dimension
    run_lammps(
        f"""
units lj
dimension {dim}
atom_style sphere
boundary p p p
read_data {data}
pair_style zero 1.0
pair_coeff * *
dump d all custom 1 {dump} id radius x y z
dump_modify d format float %.17g
run 0
"""
    )
    again = import_packing(dump)
    assert again.info.grains == original.n_grains
    assert network(again.array) == network(original)
    np.testing.assert_allclose(sorted(again.array.radii), sorted(original.radii))


def test_vtk_export(tmp_path: Path, capsys) -> None:
    files = jammed_disks(tmp_path)
    array_file = imported(tmp_path, files, capsys)
    out = tmp_path / "net.vtu"
    assert main(["export", str(array_file), "-o", str(out)]) == 0
    capsys.readouterr()
    mesh = meshio.read(out)
    arr = load_array(array_file)
    line = [c.type for c in mesh.cells].index("line")
    np.testing.assert_allclose(mesh.cell_data["force"][line], arr.forces)
    seg = mesh.cells[line].data
    np.testing.assert_allclose(
        (mesh.points[seg[:, 1]] - mesh.points[seg[:, 0]])[:, :2], arr.branch_vectors, atol=1e-12
    )


def test_export_errors_write_nothing(tmp_path: Path, capsys) -> None:
    assert main(["lattice", "triangular"]) == 0
    plain = tmp_path / "tri.json"
    plain.write_text(capsys.readouterr().out)
    for argv, message in [
        (["-o", str(tmp_path / "x.data")], "radius: the array has no grain radii"),
        (["-o", str(tmp_path / "x.txt")], "-o: unsupported suffix '.txt'"),
        (["--format", "vtk", "-o", str(tmp_path / "x.data")], "-o: unsupported suffix"),
    ]:
        assert main(["export", str(plain), *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"granstress: error: {message}"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.json"]
