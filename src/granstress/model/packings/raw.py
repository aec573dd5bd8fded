"""What a packing file holds before the contacts are found: box, centres, radii, ids.

Every reader (:mod:`~granstress.model.packings.lammps`,
:mod:`~granstress.model.packings.gsd`, :mod:`~granstress.model.packings.table`)
returns a :class:`RawPacking`; :func:`to_dimension` makes it 2D or 3D.
"""

from __future__ import annotations

import gzip
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from granstress.core.errors import InputError

__all__ = ["RawPacking", "read_text", "to_dimension"]

#: Relative tolerance (in units of the box size) under which all z coordinates
#: are taken as equal: the file is a 2D packing written with z = 0.
FLAT_RTOL = 1e-9


@dataclass(frozen=True)
class RawPacking:
    """Particles in a periodic box, as read from a file.

    Attributes
    ----------
    lattice : numpy.ndarray, shape (D, D)
        Cell vectors (rows), D = 2 or 3 (3 for LAMMPS and HOOMD files before
        :func:`to_dimension`).
    origin : numpy.ndarray, shape (D,)
        Corner of the box (information only: contacts do not depend on it).
    positions : numpy.ndarray, shape (M, D)
        Centres.
    radii : numpy.ndarray, shape (M,)
        Radii.
    ids : list of int or str
        File ids of the particles.
    timestep : int or None
        The frame's time step, when the file has one.
    frame : int or None
        Index of the frame read (0 the first), when the file has frames.
    frames : int
        Frames in the file.
    format : str
        ``lammps-dump``, ``lammps-data``, ``gsd`` or ``table``.
    """

    lattice: np.ndarray
    origin: np.ndarray
    positions: np.ndarray
    radii: np.ndarray
    ids: list
    timestep: int | None
    frame: int | None
    frames: int
    format: str

    @property
    def dimension(self) -> int:
        """D."""
        return int(self.lattice.shape[0])


def to_dimension(raw: RawPacking, dimension: int | None) -> RawPacking:
    """The packing in ``dimension`` 2 or 3 (None: 2 when every z is equal, else 3).

    Raises
    ------
    InputError
        ``dimension`` is 2 but the z coordinates differ or the box is tilted out
        of the xy plane.
    """
    if dimension not in (None, 2, 3):
        raise InputError("dimension", f"must be 2 or 3, got {dimension!r}")
    if raw.dimension == 2:
        if dimension == 3:
            raise InputError("dimension", "the file holds a 2D packing (no z coordinates)")
        return raw
    z = raw.positions[:, 2]
    size = float(np.abs(raw.lattice).max())
    flat = z.size == 0 or float(z.max() - z.min()) <= FLAT_RTOL * size
    if dimension is None:
        dimension = 2 if flat else 3
    if dimension == 3:
        return raw
    if not flat:
        raise InputError(
            "dimension",
            f"2 needs every z equal (2D files carry z = 0), z spans {float(z.min())!r} "
            f"to {float(z.max())!r}",
        )
    L = raw.lattice
    if np.any(np.abs(L[:2, 2]) > FLAT_RTOL * size) or np.any(np.abs(L[2, :2]) > FLAT_RTOL * size):
        raise InputError("box", "a 2D packing needs a box with no tilt out of the xy plane")
    return replace(
        raw,
        lattice=np.ascontiguousarray(L[:2, :2]),
        origin=raw.origin[:2].copy(),
        positions=np.ascontiguousarray(raw.positions[:, :2]),
    )


def read_text(path: str | os.PathLike[str]) -> str:
    """The text of a file, gunzipped when it is gzip-compressed.

    Raises
    ------
    InputError
        ``file: cannot read ...`` or ``file: not text ...``.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError("file", f"cannot read {str(p)!r}: {exc.strerror or exc}") from None
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise InputError("file", f"broken gzip data ({exc})") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError("file", f"not a text file (byte {exc.start} is not UTF-8)") from None
