"""Writing packings back: LAMMPS data files and VTK networks (ParaView, OVITO).

* :func:`write_vtk_network` is the generic writer: points with a radius, segments
  with a value (a force), through ``meshio``; the format follows the suffix
  (``.vtu`` XML unstructured grid, ``.vtk`` legacy).
* :func:`packing_vtk` writes an array's contact network with it: grains as points
  (their radius), contacts as lines (their measured normal force, when the array
  has forces) from the grain's centre to the centre of the image it touches; a
  contact across the cell boundary ends at an image point (``image = 1``).
* :func:`write_lammps_data` writes a LAMMPS data file, ``atom_style sphere``
  (``id type diameter density x y z``), with the box rotated to LAMMPS's
  convention (a along x, b in the xy plane) and its tilts reduced.

Every writer goes through the one atomic-write helper
(:func:`granstress.core.atomic.atomic_path`): the target is checked first (not one
of the ``inputs``, not a folder, a FIFO or a read-only file), the file is written to
a temporary in the target's folder and moved into place only when it is complete, so
a failed write leaves nothing behind and the file it would have replaced as it was.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from granstress.core.atomic import atomic_path
from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray

__all__ = [
    "lammps_box",
    "packing_vtk",
    "write_lammps_data",
    "write_vtk_network",
]


def _pad3(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 2 and a.shape[1] == 2:
        return np.hstack([a, np.zeros((a.shape[0], 1))])
    return a


def write_vtk_network(
    path: str | os.PathLike[str],
    points: np.ndarray,
    radii: np.ndarray | None,
    segments: np.ndarray,
    values: np.ndarray | None = None,
    *,
    value_name: str = "force",
    point_data: Mapping[str, np.ndarray] | None = None,
    segment_data: Mapping[str, np.ndarray] | None = None,
    inputs: Iterable[Any] = (),
    field: str = "output",
) -> None:
    """Write points and segments (a force network) as a VTK file, atomically.

    Parameters
    ----------
    path : str or path-like
        Output file; ``.vtu`` (XML, the default for any other suffix) or ``.vtk``
        (legacy).
    points : numpy.ndarray, shape (P, d)
        Point coordinates, d = 2 (written with z = 0) or 3.
    radii : numpy.ndarray, shape (P,), optional
        Radius of every point (point data ``radius``; ParaView's point Gaussian /
        OVITO's radius property).
    segments : numpy.ndarray of int, shape (S, 2)
        Point indices of every segment (VTK lines).
    values : numpy.ndarray, shape (S,) or (S, d), optional
        Value of every segment (cell data ``value_name``; vectors padded to 3D).
    value_name : str
        Name of ``values``.
    point_data, segment_data : mapping of str to numpy.ndarray, optional
        Further arrays, shape ``(P, ...)`` and ``(S, ...)``.
    inputs : iterable of path-like
        Files the output must not be (the command's inputs).
    field : str
        The option named in errors about the output.

    Raises
    ------
    InputError
        On shapes that do not match, non-finite coordinates, or an output the
        atomic-write helper refuses (an input, a folder, a read-only file).
    WriteError
        The file system refused the write (nothing was replaced).
    """
    import meshio

    pts = _pad3(points)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError("points", "must be (P, 2) or (P, 3) coordinates")
    P = pts.shape[0]
    if not np.all(np.isfinite(pts)):
        raise InputError("points", "every coordinate must be finite")
    seg = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    if seg.size and (seg.min() < 0 or seg.max() >= P):
        raise InputError("segments", "must index the points")
    S = seg.shape[0]
    pdata: dict[str, np.ndarray] = {}
    if radii is not None:
        r = np.asarray(radii, dtype=float)
        if r.shape != (P,):
            raise InputError("radii", f"must be one radius per point ({P})")
        pdata["radius"] = r
    for name, arr in (point_data or {}).items():
        a = np.asarray(arr)
        if a.shape[:1] != (P,):
            raise InputError(f"point_data.{name}", f"must have {P} rows")
        pdata[name] = _pad3(a)
    sdata: dict[str, np.ndarray] = {}
    if values is not None:
        v = np.asarray(values, dtype=float)
        if v.shape[:1] != (S,):
            raise InputError("values", f"must have one value per segment ({S})")
        sdata[value_name] = _pad3(v)
    for name, arr in (segment_data or {}).items():
        a = np.asarray(arr)
        if a.shape[:1] != (S,):
            raise InputError(f"segment_data.{name}", f"must have {S} rows")
        sdata[name] = _pad3(a)
    # grains as vertex cells too, so that cell data exists for every block
    cells = [("vertex", np.arange(P, dtype=np.int64)[:, None]), ("line", seg)]
    cell_data = {
        name: [np.full((P, *a.shape[1:]), np.nan), a.astype(float)] for name, a in sdata.items()
    }
    mesh = meshio.Mesh(pts, cells, point_data=pdata, cell_data=cell_data)
    fmt = "vtk" if Path(path).suffix.lower() == ".vtk" else "vtu"
    with atomic_path(path, inputs=inputs, field=field) as tmp:
        if fmt == "vtk":
            meshio.write(tmp, mesh, file_format="vtk", binary=True)
        else:
            meshio.write(tmp, mesh, file_format="vtu")


def packing_vtk(
    array: PeriodicArray,
    path: str | os.PathLike[str],
    *,
    inputs: Iterable[Any] = (),
    field: str = "output",
) -> dict:
    """Write the contact network of an array as VTK (grains, contacts, forces).

    Parameters
    ----------
    array : PeriodicArray
        The packing; radii and forces are written when it has them.
    path : str or path-like
        Output file (``.vtu`` or ``.vtk``).
    inputs, field
        As in :func:`write_vtk_network`.

    Returns
    -------
    dict
        ``points`` (grains plus image points), ``grains``, ``segments``.
    """
    M = array.n_grains
    d = array.dimension
    ends = array.centers[array.between[:, 1]] + array.translations
    crosses = np.any(array.offsets != 0, axis=1)
    n_img = int(np.count_nonzero(crosses))
    end_index = array.between[:, 1].copy()
    end_index[crosses] = M + np.arange(n_img)
    points = np.vstack([array.centers, ends[crosses]]).reshape(-1, d)
    image = np.r_[np.zeros(M, dtype=np.int64), np.ones(n_img, dtype=np.int64)]
    grain = np.r_[np.arange(M), array.between[crosses, 1]]
    radii = None
    if array.radii is not None:
        radii = np.r_[array.radii, array.radii[array.between[crosses, 1]]]
    segments = np.stack([array.between[:, 0], end_index], axis=1)
    values = array.normal_forces
    write_vtk_network(
        path,
        points,
        radii,
        segments,
        values,
        value_name="force",
        point_data={"image": image, "grain": grain},
        segment_data={"normal": array.normals, "friction": array.friction.astype(np.int64)},
        inputs=inputs,
        field=field,
    )
    return {"points": int(points.shape[0]), "grains": M, "segments": int(segments.shape[0])}


# ---------------------------------------------------------------------- LAMMPS data
def lammps_box(lattice: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The LAMMPS form of a cell: a rotation, a reduced basis and the box numbers.

    LAMMPS boxes have ``a = (lx, 0, 0)``, ``b = (xy, ly, 0)``, ``c = (xz, yz, lz)``
    with positive ``lx, ly, lz``, and (by default) tilts of at most half a length.

    Parameters
    ----------
    lattice : numpy.ndarray, shape (d, d)
        Cell vectors (rows), d = 2 or 3.

    Returns
    -------
    Q : numpy.ndarray, shape (d, d)
        Orthogonal map of coordinates, ``x_lammps = x @ Q.T`` (a reflection when
        the cell is left-handed).
    U : numpy.ndarray of int, shape (d, d)
        Unimodular basis change: the LAMMPS cell is ``U @ lattice`` (rotated).
    box : numpy.ndarray, shape (d, d)
        The rotated, reduced cell: lower-triangular rows ``(a, b, c)``.
    """
    L = np.asarray(lattice, dtype=float)
    d = L.shape[0]
    # QR of L.T: L.T = q r, so L = r.T q.T; with Q = q.T, L @ Q.T = r.T lower triangular
    q, r = np.linalg.qr(L.T)
    signs = np.sign(np.diag(r))
    signs[signs == 0] = 1.0
    q = q * signs
    Q = q.T
    box = L @ Q.T  # Q is a reflection for a left-handed cell: the mirror packing
    U = np.eye(d, dtype=np.int64)
    # reduce tilts: b -= round(xy / lx) a; c -= round(yz / ly) b; c -= round(xz / lx) a
    for i in range(1, d):
        for j in range(i - 1, -1, -1):
            k = int(np.rint(box[i, j] / box[j, j]))
            if k:
                box[i] -= k * box[j]
                U[i] -= k * U[j]
    box[np.abs(box) < 1e-15 * np.abs(box).max()] = 0.0
    return Q, U, np.tril(box)


def write_lammps_data(
    array: PeriodicArray,
    path: str | os.PathLike[str],
    *,
    density: float = 1.0,
    inputs: Iterable[Any] = (),
    field: str = "output",
) -> dict:
    """Write a packing as a LAMMPS data file (``atom_style sphere``), atomically.

    Parameters
    ----------
    array : PeriodicArray
        A sphere or disk packing (with ``radii``).
    path : str or path-like
        Output file.
    density : float
        The density column of every atom (positive and finite).
    inputs : iterable of path-like
        Files the output must not be (the command's inputs).
    field : str
        The option named in errors about the output.

    Returns
    -------
    dict
        ``atoms`` and the box numbers written.

    Raises
    ------
    InputError
        When the array has no radii (or one that is not positive and finite), a
        density that is not positive and finite, or an output the atomic-write
        helper refuses.
    WriteError
        The file system refused the write (nothing was replaced).
    """
    if array.radii is None or not np.all(np.isfinite(array.radii) & (array.radii > 0)):
        raise InputError("radius", "every grain needs a radius to be written as LAMMPS spheres")
    if not (np.isfinite(density) and density > 0):
        raise InputError("density", f"must be positive and finite, got {density!r}")
    d = array.dimension
    Q, U, box = lammps_box(array.lattice)
    x = array.centers @ Q.T
    # wrap into the LAMMPS cell (origin 0)
    s = x @ np.linalg.inv(box)
    s -= np.floor(s)
    x = s @ box
    ids = _lammps_ids(array)
    a = box[0]
    b = box[1]
    c = box[2] if d == 3 else np.array([0.0, 0.0, 1.0])
    lx, ly, lz = a[0], b[1], c[2] if d == 3 else 1.0
    xy = b[0]
    xz, yz = (c[0], c[1]) if d == 3 else (0.0, 0.0)
    lines = [
        f"LAMMPS data file (atom_style sphere) written by granstress: {array.description}".strip(),
        "",
        f"{array.n_grains} atoms",
        "1 atom types",
        "",
        f"0.0 {_num(lx)} xlo xhi",
        f"0.0 {_num(ly)} ylo yhi",
        f"0.0 {_num(lz)} zlo zhi" if d == 3 else "-0.5 0.5 zlo zhi",
    ]
    if xy != 0 or xz != 0 or yz != 0:
        lines.append(f"{_num(xy)} {_num(xz)} {_num(yz)} xy xz yz")
    lines += ["", "Atoms # sphere", ""]
    z = x[:, 2] if d == 3 else np.zeros(array.n_grains)
    lines += [
        f"{i} 1 {_num(2.0 * r)} {_num(density)} {_num(px)} {_num(py)} {_num(pz)}"
        for i, r, px, py, pz in zip(ids, array.radii, x[:, 0], x[:, 1], z, strict=True)
    ]
    with atomic_path(path, inputs=inputs, field=field) as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    return {
        "atoms": array.n_grains,
        "box": [float(lx), float(ly), float(lz)],
        "tilt": [float(xy), float(xz), float(yz)],
    }


def _lammps_ids(array: PeriodicArray) -> list[int]:
    """Positive integer atom ids: the source ids when they all are, else 1..M."""
    sids = array.source_ids
    if sids is not None and all(
        isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in sids
    ):
        if len(set(sids)) == len(sids):
            return [int(v) for v in sids]
    return list(range(1, array.n_grains + 1))


def _num(x: float) -> str:
    """Shortest exact text of a float."""
    return repr(float(x))
