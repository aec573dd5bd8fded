"""Reading any supported packing file and turning it into an array.

:func:`detect_format` names the format of a file from its suffix, else from its
contents; :func:`load_packing` reads it (:class:`~granstress.model.packings.raw.RawPacking`);
:func:`import_packing` finds or reads the contacts and builds the array with
:func:`~granstress.model.packings.spheres.sphere_packing`.

Formats: ``lammps-dump`` (text dump, ``.dump``, ``.lammpstrj``), ``lammps-data``
(``.data``, ``.lmp``), ``gsd`` (HOOMD, ``.gsd``) and ``table`` (anything else that
is text: ``x y [z] radius``, with a box). A ``.gz`` suffix is looked through.
"""

from __future__ import annotations

import gzip
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.model.packings.gsd import read_gsd
from granstress.model.packings.lammps import (
    contacts_from_local,
    read_data,
    read_dump,
    read_dump_local,
)
from granstress.model.packings.raw import RawPacking, to_dimension
from granstress.model.packings.spheres import PackingInfo, sphere_packing
from granstress.model.packings.table import read_table

__all__ = ["FORMATS", "ImportResult", "detect_format", "import_packing", "load_packing"]

#: Packing file formats, as ``--format`` names them.
FORMATS = ("lammps-dump", "lammps-data", "gsd", "table")

_SUFFIXES = {
    ".gsd": "gsd",
    ".dump": "lammps-dump",
    ".lammpstrj": "lammps-dump",
    ".data": "lammps-data",
    ".lmp": "lammps-data",
}

#: The first 8 bytes of every GSD file (its magic number, little endian).
_GSD_MAGIC = bytes.fromhex("df65df65df65df65")
_ATOMS_LINE = re.compile(rb"^\s*\d+\s+atoms\s*$", re.MULTILINE)


def detect_format(path: str | os.PathLike[str]) -> str:
    """The format of a packing file: from its suffix, else from its first bytes.

    Raises
    ------
    InputError
        ``file: cannot read ...``.
    """
    p = Path(path)
    suffixes = [s.lower() for s in p.suffixes]
    if suffixes and suffixes[-1] == ".gz":
        suffixes = suffixes[:-1]
    if suffixes and suffixes[-1] in _SUFFIXES:
        return _SUFFIXES[suffixes[-1]]
    try:
        with open(p, "rb") as fh:
            head = fh.read(65536)
    except OSError as exc:
        raise InputError("file", f"cannot read {str(p)!r}: {exc.strerror or exc}") from None
    if head[:8] == _GSD_MAGIC:
        return "gsd"
    if head[:2] == b"\x1f\x8b":
        try:
            with gzip.open(p, "rb") as fh:
                head = fh.read(65536)
        except (OSError, EOFError):
            return "table"
    if head.lstrip().startswith(b"ITEM: TIMESTEP"):
        return "lammps-dump"
    if _ATOMS_LINE.search(head) and (b"xlo xhi" in head or b"avec" in head):
        return "lammps-data"
    return "table"


def load_packing(
    path: str | os.PathLike[str],
    fmt: str | None = None,
    *,
    frame: int | None = None,
    box: Sequence[float] | None = None,
    dimension: int | None = None,
) -> RawPacking:
    """Read a packing file.

    Parameters
    ----------
    path : str or path-like
        The file.
    fmt : str, optional
        One of :data:`FORMATS`; by default :func:`detect_format`.
    frame : int, optional
        Frame of a dump or GSD file (0 the first, negative from the end; default the
        last).
    box : sequence of float, optional
        The box of a table (lengths or cell vectors); not used by the other formats.
    dimension : int, optional
        2 or 3; by default 2 when every z coordinate is equal (2D simulations write
        z = 0), else 3.

    Returns
    -------
    RawPacking

    Raises
    ------
    InputError
        On the first problem, naming the field.
    """
    if not Path(path).exists():
        raise InputError("file", f"cannot read {os.fspath(path)!r}: no such file")
    kind = fmt or detect_format(path)
    if kind not in FORMATS:
        raise InputError("format", f"must be one of {', '.join(FORMATS)}, got {kind!r}")
    if frame is not None and kind in ("lammps-data", "table") and frame not in (0, -1):
        raise InputError("frame", f"a {kind} file has one frame")
    if box is not None and kind != "table":
        raise InputError("box", f"only for tables (a {kind} file has its own box)")
    if kind == "lammps-dump":
        raw = read_dump(path, frame)
    elif kind == "lammps-data":
        raw = read_data(path)
    elif kind == "gsd":
        raw = read_gsd(path, frame)
    else:
        raw = read_table(path, box, dimension)
    return to_dimension(raw, dimension)


@dataclass(frozen=True)
class ImportResult:
    """An imported packing.

    Attributes
    ----------
    array : PeriodicArray
        The backbone (or every grain with ``keep_rattlers``).
    info : PackingInfo
        Its counts.
    raw : RawPacking
        What the file held.
    contact_entries : int or None
        Entries of the contact file (None when the contacts were searched).
    not_touching : int or None
        Contact-file entries dropped because the two grains do not touch.
    """

    array: PeriodicArray
    info: PackingInfo
    raw: RawPacking
    contact_entries: int | None = None
    not_touching: int | None = None

    def to_dict(self) -> dict:
        """The counts and where they came from (JSON-ready)."""
        out = dict(self.info.to_dict())
        out["format"] = self.raw.format
        out["particles"] = int(self.raw.positions.shape[0])
        if self.raw.frame is not None:
            out["frame"] = self.raw.frame
            out["frames"] = self.raw.frames
        if self.raw.timestep is not None:
            out["timestep"] = self.raw.timestep
        if self.contact_entries is not None:
            out["contact_entries"] = self.contact_entries
            out["not_touching"] = self.not_touching
        return out


def import_packing(
    path: str | os.PathLike[str],
    fmt: str | None = None,
    *,
    frame: int | None = None,
    box: Sequence[float] | None = None,
    dimension: int | None = None,
    gap: float = 0.0,
    contacts: str | os.PathLike[str] | None = None,
    friction: bool = False,
    keep_rattlers: bool = False,
) -> ImportResult:
    """Read a packing file and build its array.

    Parameters
    ----------
    path, fmt, frame, box, dimension
        As in :func:`load_packing`.
    gap : float
        Pairs closer than the sum of their radii plus ``gap`` touch.
    contacts : str or path-like, optional
        A LAMMPS ``dump local`` contact file (patom1 patom2 dist fx fy fz); its frame
        is the one at the packing's time step when the packing file has one, else its
        last. The contacts and their forces then come from it.
    friction : bool
        Perfectly rough grains.
    keep_rattlers : bool
        Keep every grain.

    Returns
    -------
    ImportResult

    Raises
    ------
    InputError
        On the first problem, naming the field.
    """
    raw = load_packing(path, fmt, frame=frame, box=box, dimension=dimension)
    name = Path(path).name
    where = f"frame {raw.frame}" if raw.frame is not None else ""
    if raw.timestep is not None:
        where += f", time step {raw.timestep}"
    description = f"imported from {name} ({raw.format}{', ' + where if where else ''})"
    if contacts is None:
        array, info = sphere_packing(
            raw.lattice,
            raw.positions,
            raw.radii,
            ids=raw.ids,
            gap=gap,
            friction=friction,
            keep_rattlers=keep_rattlers,
            description=description,
        )
        return ImportResult(array, info, raw)
    if not (np.isfinite(gap) and gap >= 0):
        raise InputError("gap", f"must be a non-negative length, got {gap!r}")
    local = read_dump_local(contacts, timestep=raw.timestep)
    pairs, forces, dropped = contacts_from_local(raw, local, gap)
    if pairs[0].size == 0:
        raise InputError("contacts", "no entry of the contact file is a touching pair")
    array, info = sphere_packing(
        raw.lattice,
        raw.positions,
        raw.radii,
        ids=raw.ids,
        friction=friction,
        keep_rattlers=keep_rattlers,
        contacts=pairs,
        forces=forces,
        description=description + f"; contacts and forces from {Path(contacts).name}",
    )
    return ImportResult(array, info, raw, int(local.atom1.size), dropped)
