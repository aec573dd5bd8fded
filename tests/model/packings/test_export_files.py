"""Writing packings back: VTK networks and LAMMPS data files."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np
import pytest

from granstress.core.errors import InputError
from granstress.model.packings.export import (
    lammps_box,
    packing_vtk,
    write_lammps_data,
    write_vtk_network,
)
from granstress.model.packings.spheres import find_contacts, sphere_packing


def triangular_with_forces(n: int = 3):
    a1, a2 = np.array([1.0, 0.0]), np.array([0.5, np.sqrt(3) / 2])
    pos = np.array([i * a1 + j * a2 for i in range(n) for j in range(n)])
    L = np.array([n * a1, n * a2])
    r = np.full(n * n, 0.5)
    i, j, off, _ = find_contacts(L, pos, r, 1e-9)
    forces = 1.0 + 0.1 * np.arange(i.size)
    return sphere_packing(L, pos, r, contacts=(i, j, off), forces=forces)


@pytest.mark.parametrize("suffix", [".vtu", ".vtk"])
def test_vtk_network_round_trip(tmp_path: Path, suffix: str) -> None:
    arr, _ = triangular_with_forces()
    out = tmp_path / f"net{suffix}"
    summary = packing_vtk(arr, out)
    mesh = meshio.read(out)
    lines = next(c.data for c in mesh.cells if c.type == "line")
    assert lines.shape == (arr.n_contacts, 2) == (27, 2)
    force = mesh.cell_data["force"][[c.type for c in mesh.cells].index("line")]
    np.testing.assert_allclose(force, arr.normal_forces)
    # every line is a contact: its length is the branch vector's, 1 for this crystal
    seg = mesh.points[lines[:, 1]] - mesh.points[lines[:, 0]]
    np.testing.assert_allclose(np.linalg.norm(seg, axis=1), 1.0)
    np.testing.assert_allclose(seg[:, :2], arr.branch_vectors)
    # image points carry the radius of the grain they copy
    image = mesh.point_data["image"].astype(bool)
    assert summary["points"] == arr.n_grains + int(image.sum())
    np.testing.assert_allclose(mesh.point_data["radius"], 0.5)
    np.testing.assert_array_equal(mesh.points[:, 2], 0.0)
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_generic_writer_checks_shapes_and_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "x.vtu"
    with pytest.raises(InputError, match="segments"):
        write_vtk_network(out, np.zeros((3, 3)), None, [[0, 5]], None)
    with pytest.raises(InputError, match="values"):
        write_vtk_network(out, np.zeros((3, 3)), None, [[0, 1]], [1.0, 2.0])
    assert not list(tmp_path.iterdir())
    write_vtk_network(out, np.eye(3), [1.0, 2.0, 3.0], [[0, 1], [1, 2]], [[1.0, 0, 0], [0, 1.0, 0]])
    mesh = meshio.read(out)
    line = [c.type for c in mesh.cells].index("line")
    np.testing.assert_allclose(mesh.cell_data["force"][line], [[1, 0, 0], [0, 1, 0]])


@pytest.mark.parametrize("seed", range(4))
def test_lammps_box_is_the_same_cell_rotated(seed: int) -> None:
    rng = np.random.default_rng(seed)
    d = 2 + seed % 2
    L = rng.normal(size=(d, d)) * 3
    Q, U, box = lammps_box(L)
    np.testing.assert_allclose(Q @ Q.T, np.eye(d), atol=1e-12)
    assert abs(round(np.linalg.det(U))) == 1
    np.testing.assert_allclose(box, (U @ L) @ Q.T, atol=1e-9)
    assert np.allclose(box, np.tril(box))
    assert (np.diag(box) > 0).all()
    for i in range(1, d):
        for j in range(i):
            assert abs(box[i, j]) <= 0.5 * box[j, j] + 1e-12


def test_lammps_data_needs_radii(tmp_path: Path) -> None:
    from granstress.model.generators import triangular

    with pytest.raises(InputError, match="radius"):
        write_lammps_data(triangular(), tmp_path / "x.data")
    assert not list(tmp_path.iterdir())
