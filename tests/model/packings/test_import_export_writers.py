"""The exporters write through the one atomic-write helper: refusals and no half files."""

from __future__ import annotations

import os
from pathlib import Path

import meshio
import numpy as np
import pytest

from granstress.core.errors import InputError
from granstress.model.packings.export import packing_vtk, write_lammps_data
from granstress.model.packings.importing import import_packing
from granstress.model.packings.spheres import find_contacts, sphere_packing


def disks():
    a1, a2 = np.array([1.0, 0.0]), np.array([0.5, np.sqrt(3) / 2])
    pos = np.array([i * a1 + j * a2 for i in range(3) for j in range(3)])
    L = np.array([3 * a1, 3 * a2])
    r = np.full(9, 0.5)
    i, j, off, _ = find_contacts(L, pos, r, 1e-9)
    return sphere_packing(L, pos, r, contacts=(i, j, off), forces=np.ones(i.size))[0]


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.mark.parametrize("writer", ["lammps", "vtk"])
def test_an_input_is_never_overwritten(tmp_path: Path, writer: str) -> None:
    """The target given as one of the inputs (also through a hard link) is refused."""
    target = tmp_path / ("in.data" if writer == "lammps" else "in.vtu")
    target.write_text("the input\n")
    link = tmp_path / ("link.data" if writer == "lammps" else "link.vtu")
    os.link(target, link)
    for path in (target, link):
        with pytest.raises(InputError) as info:
            if writer == "lammps":
                write_lammps_data(disks(), path, inputs=[target], field="-o")
            else:
                packing_vtk(disks(), path, inputs=[target], field="-o")
        assert str(info.value).startswith("-o: ") and "\n" not in str(info.value)
    assert target.read_text() == "the input\n"
    assert leftovers(tmp_path) == []


def test_folders_and_read_only_files_are_refused(tmp_path: Path) -> None:
    folder = tmp_path / "out.data"
    folder.mkdir()
    with pytest.raises(InputError, match="folder"):
        write_lammps_data(disks(), folder)
    locked = tmp_path / "locked.data"
    locked.write_text("kept\n")
    locked.chmod(0o444)
    try:
        with pytest.raises(InputError, match="read-only"):
            write_lammps_data(disks(), locked)
        assert locked.read_text() == "kept\n" and (locked.stat().st_mode & 0o777) == 0o444
    finally:
        locked.chmod(0o644)
    with pytest.raises(InputError, match="density"):
        write_lammps_data(disks(), tmp_path / "x.data", density=float("nan"))
    assert leftovers(tmp_path) == []


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "net.vtu"
    packing_vtk(disks(), out)
    before = out.read_bytes()

    def broken(path, mesh, **kwargs):
        Path(path).write_bytes(b"half a file")
        raise RuntimeError("the writer broke")

    monkeypatch.setattr(meshio, "write", broken)
    with pytest.raises(RuntimeError, match="the writer broke"):
        packing_vtk(disks(), out)
    assert out.read_bytes() == before
    assert leftovers(tmp_path) == []


def test_an_exported_data_file_imports_as_the_same_packing(tmp_path: Path) -> None:
    arr = disks()
    out = tmp_path / "disks.data"
    summary = write_lammps_data(arr, out)
    assert summary["atoms"] == 9
    back = import_packing(out, dimension=2, gap=1e-9, keep_rattlers=True)
    assert back.info.contacts == arr.n_contacts == 27
    np.testing.assert_allclose(back.raw.radii, 0.5)
