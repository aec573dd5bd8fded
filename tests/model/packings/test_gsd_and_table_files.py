"""HOOMD GSD files written with the gsd package, and plain tables."""

from __future__ import annotations

import itertools
from pathlib import Path

import gsd.hoomd
import numpy as np
import pytest

from granstress.core.errors import InputError
from granstress.model.packings.gsd import box_vectors, read_gsd
from granstress.model.packings.importing import detect_format, import_packing


def write_gsd(path: Path, frames: list[tuple[np.ndarray, np.ndarray, list, int]]) -> None:
    """Frames of (positions (N, 3), diameters (N,), box [Lx Ly Lz xy xz yz], dimensions)."""
    with gsd.hoomd.open(str(path), mode="w") as traj:
        for step, (pos, diam, box, dims) in enumerate(frames):
            f = gsd.hoomd.Frame()
            f.configuration.step = 10 * step
            f.configuration.box = box
            f.configuration.dimensions = dims
            f.particles.N = len(pos)
            f.particles.types = ["A"]
            f.particles.typeid = np.zeros(len(pos), dtype=np.uint32)
            f.particles.position = pos.astype(np.float32)
            f.particles.diameter = diam.astype(np.float32)
            traj.append(f)


def hoomd_wrap(pos: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Positions wrapped into HOOMD's centred box (fractional -1/2 .. 1/2)."""
    s = pos @ np.linalg.inv(L)
    s -= np.rint(s)
    return s @ L


def triangular_2d(nx: int, ny: int, xy_cells: int) -> tuple[np.ndarray, list]:
    """Triangular crystal, distance 1, box Lx = nx, Ly = ny sqrt(3) with a tilt of
    xy_cells lattice spacings (dimensionless xy = xy_cells / Ly)."""
    a1, a2 = np.array([1.0, 0.0, 0.0]), np.array([0.5, np.sqrt(3) / 2, 0.0])
    pts = [i * a1 + j * a2 for i in range(nx) for j in range(2 * ny)]
    Lx, Ly = float(nx), ny * np.sqrt(3)
    box = [Lx, Ly, 0.0, xy_cells / Ly, 0.0, 0.0]
    L = box_vectors(box)[:2, :2]
    pos = np.array(pts)
    pos[:, :2] = hoomd_wrap(pos[:, :2], L)
    return pos, box


def fcc_3d(n: int) -> tuple[np.ndarray, list]:
    """fcc (distance 1) of n^3 cubic cells in a box tilted by one cell: xy = xz = 1/n."""
    a = np.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a
    cells = np.array(list(itertools.product(range(n), repeat=3)), dtype=float) * a
    pos = (cells[:, None, :] + basis[None]).reshape(-1, 3)
    box = [n * a, n * a, n * a, 1.0 / n, 1.0 / n, -1.0 / n]
    return hoomd_wrap(pos, box_vectors(box)), box


def test_box_tilts_are_dimensionless() -> None:
    L = box_vectors([2.0, 3.0, 4.0, 0.5, 0.25, -0.5])
    np.testing.assert_allclose(L, [[2, 0, 0], [1.5, 3, 0], [1.0, -2.0, 4]])


def test_2d_gsd_triangular_crystal(tmp_path: Path) -> None:
    pos, box = triangular_2d(4, 3, 2)
    path = tmp_path / "tri.gsd"
    write_gsd(path, [(pos, np.full(len(pos), 1.0 + 1e-4), box, 2)])
    assert detect_format(path) == "gsd"
    res = import_packing(path)
    assert res.info.dimension == 2
    assert res.info.grains == 24 and res.info.contacts == 72
    np.testing.assert_allclose(res.array.lattice, [[4.0, 0.0], [2.0, 3 * np.sqrt(3)]], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(res.array.branch_vectors, axis=1), 1.0, atol=1e-6)
    assert res.array.source_ids == tuple(range(24))


def test_3d_gsd_fcc_with_three_tilts_and_frames(tmp_path: Path) -> None:
    pos, box = fcc_3d(2)
    path = tmp_path / "fcc.gsd"
    d = np.full(len(pos), 1.0 + 1e-4)
    # frame 0 exact contacts; frame 1 shrunk grains (no contact)
    write_gsd(path, [(pos, d, box, 3), (pos, 0.9 * d, box, 3)])
    res = import_packing(path, frame=0)
    assert res.info.contacts == 12 * 32 // 2
    assert res.raw.timestep == 0 and res.raw.frames == 2
    with pytest.raises(InputError, match="no two grains touch"):
        import_packing(path)  # the last frame
    assert read_gsd(path, frame=-1).timestep == 10
    with pytest.raises(InputError, match="frame: the file has 2 frames"):
        read_gsd(path, frame=5)


def test_truncated_gsd_is_an_input_error(tmp_path: Path) -> None:
    pos, box = fcc_3d(2)
    path = tmp_path / "fcc.gsd"
    write_gsd(path, [(pos, np.ones(len(pos)), box, 3)])
    cut = tmp_path / "cut.gsd"
    cut.write_bytes(path.read_bytes()[:200])
    with pytest.raises(InputError) as exc:
        import_packing(cut)
    assert exc.value.field == "file"


# ---------------------------------------------------------------------- tables
def test_table_square_crystal_with_box(tmp_path: Path) -> None:
    rows = [f"{i} {j} 0.5" for i in range(5) for j in range(4)]
    path = tmp_path / "sq.txt"
    path.write_text("# a square crystal\n" + "\n".join(rows) + "\n")
    res = import_packing(path, box=[5.0, 4.0], gap=1e-9)
    assert res.info.grains == 20 and res.info.contacts == 40  # 4 per disk
    # the same crystal in a sheared cell [[5, 0], [1, 4]]
    sheared = import_packing(path, box=[5.0, 0.0, 1.0, 4.0], gap=1e-9)
    assert sheared.info.contacts == 40
    with pytest.raises(InputError, match="box: a table needs the box"):
        import_packing(path)


def test_table_with_named_columns_3d(tmp_path: Path) -> None:
    path = tmp_path / "fcc.csv"
    pos, _ = fcc_3d(2)
    a = 2 * np.sqrt(2.0)
    s = pos @ np.linalg.inv(np.eye(3) * a)
    pos = (s - np.floor(s)) * a
    lines = ["id,diameter,x,y,z"] + [
        f"{100 + k},1.0001,{p[0]!r},{p[1]!r},{p[2]!r}" for k, p in enumerate(pos.tolist())
    ]
    path.write_text("\n".join(lines) + "\n")
    res = import_packing(path, box=[a, a, a])
    assert res.info.dimension == 3 and res.info.contacts == 192
    assert res.array.source_ids[0] == 100


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("0 0 0.5\n1 0\n", "line 2"),
        ("x y radius\n0 0 a\n", "line 2"),
        ("x y q\n0 0 1\n", "line 1"),
        ("x radius\n0 1\n", "columns"),
        ("0 0 0.5 1 2\n", "columns"),
    ],
)
def test_bad_tables(tmp_path: Path, text: str, field: str) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InputError) as exc:
        import_packing(path, box=[4.0, 4.0])
    assert exc.value.field == field
