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
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granstress.core.errors import InputError
from granstress.core.estimates import Estimate, check_fits
from granstress.model.array import PeriodicArray
from granstress.model.packings.gsd import read_gsd
from granstress.model.packings.lammps import (
    contacts_from_local,
    read_data,
    read_dump,
    read_dump_local,
)
from granstress.model.packings.raw import RawPacking, to_dimension
from granstress.model.packings.spheres import (
    MAX_CANDIDATES_PER_GRAIN,
    PackingInfo,
    sphere_packing,
)
from granstress.model.packings.table import read_table

__all__ = [
    "FORMATS",
    "MAX_LENGTH",
    "ImportResult",
    "check_lengths",
    "detect_format",
    "import_packing",
    "load_packing",
    "search_estimate",
]

#: Largest (and, inverted, smallest) box size accepted: the contact search squares
#: distances, which overflow (or underflow to subnormal numbers) in float64 beyond
#: about 1e154 (below 1e-154).
MAX_LENGTH = 1e150

#: Largest distance of a grain centre from the box corner, in box sizes (as
#: :data:`granstress.model.scale.MAX_LENGTH_RATIO`): beyond it float64 keeps too few
#: digits of the centre for its contacts.
MAX_CENTRE_RATIO = 1e9

#: Cost model of the periodic contact search
#: (:func:`~granstress.model.packings.spheres.find_contacts`), per ghost copy of a
#: grain (its coordinates, origin, shift and tree node; bytes and seconds), per
#: candidate pair within the cutoff, and per mask operation (image cell times grain).
#: Fitted to the peak traced memory and the time of the search on 2D and 3D lattices
#: of 36 to 90,000 grains with cutoffs of 1 to 6 spacings (measured memory 0.3 to
#: 1.1 times the estimate, time 0.35 to 1.0, at a load average of 12 on 2 cores).
_GHOST_BYTES = 320.0
_PAIR_BYTES = 100.0
_GHOST_SECONDS = 1e-5
_PAIR_SECONDS = 1e-6
_MASK_SECONDS = 1e-8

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
    check_lengths(raw, gap)
    if contacts is None:
        check_fits(search_estimate(raw, gap), "file", "a smaller packing, or check the radii")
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


def _finite_box(raw: RawPacking) -> np.ndarray | None:
    """The inverse cell of ``raw``, or None for a cell the array builder refuses
    (not finite, or linearly dependent vectors: it names the problem)."""
    L = np.asarray(raw.lattice, dtype=float)
    if not np.all(np.isfinite(L)):
        return None
    sv = np.linalg.svd(L, compute_uv=False)
    if not sv[-1] > 1e-12 * sv[0]:
        return None
    inv = np.linalg.inv(L)
    return inv if np.all(np.isfinite(inv)) else None


def check_lengths(raw: RawPacking, gap: float = 0.0) -> None:
    """Refuse lengths the contact search cannot represent in float64.

    Parameters
    ----------
    raw : RawPacking
        The packing as read.
    gap : float
        The contact gap.

    Raises
    ------
    InputError
        ``box``: the box is larger than :data:`MAX_LENGTH` or smaller than its
        inverse; ``radius``: a radius (plus the gap) beyond :data:`MAX_LENGTH`;
        ``position``: a centre more than :data:`MAX_CENTRE_RATIO` box sizes from the
        box.
    """
    L = np.asarray(raw.lattice, dtype=float)
    if not np.all(np.isfinite(L)):
        return  # the array builder names it
    size = float(np.abs(L).max())
    if not 1.0 / MAX_LENGTH <= size <= MAX_LENGTH:
        raise InputError(
            "box",
            f"a box of size {size:.3g} is out of the range the contact search can square in "
            f"float64 ({1 / MAX_LENGTH:.0e} to {MAX_LENGTH:.0e}): write the file in other "
            "length units",
        )
    r = np.asarray(raw.radii, dtype=float)
    with np.errstate(all="ignore"):
        big = r + gap > MAX_LENGTH
    if big.any():
        k = int(np.flatnonzero(big)[0])
        raise InputError(
            "radius",
            f"particle {raw.ids[k]!r} has radius {float(r[k])!r}, beyond the {MAX_LENGTH:.0e} "
            "the contact search can square in float64",
        )
    x = np.asarray(raw.positions, dtype=float)
    if x.size:
        with np.errstate(all="ignore"):
            far = np.max(np.abs(x - raw.origin), axis=1) / size
        bad = np.flatnonzero(far > MAX_CENTRE_RATIO)
        if bad.size:
            k = int(bad[0])
            raise InputError(
                "position",
                f"particle {raw.ids[k]!r} lies {float(far[k]):.3g} box sizes from the box (at "
                f"most {MAX_CENTRE_RATIO:.0e}; float64 cannot place its contacts)",
            )


def search_estimate(raw: RawPacking, gap: float = 0.0) -> Estimate:
    """Memory and time of the periodic contact search of ``raw``, before it starts.

    The search (:func:`~granstress.model.packings.spheres.find_contacts`) pads the
    cell with ghost copies of every grain within the cutoff ``r_c = 2 r_max + gap``
    of a face and queries every pair of the padded set closer than ``r_c``. With
    ``w_i = r_c |B_i|`` (``B`` the inverse cell, so ``w_i`` is the cutoff in units
    of the distance between the faces ``i``) there are about ``M prod(1 + 2 w_i)``
    points and ``prod(2 floor(w_i) + 3)`` image cells, and every point has about
    ``M V_d(r_c) / V`` neighbours within the cutoff (``V_d`` the volume of the
    d-ball, ``V`` the cell's). A radius far larger than the grain spacing (a wrong
    unit, a damaged row) makes these numbers explode; the estimate reports them.

    Parameters
    ----------
    raw : RawPacking
        The packing (2D or 3D).
    gap : float
        The contact gap.

    Returns
    -------
    Estimate
        ``inf`` bytes when the cutoff is not finite. A cell the builder refuses (not
        finite, singular) gets a zero estimate (the builder names the problem).

    Raises
    ------
    InputError
        ``radius``: about ``2 MAX_CANDIDATES_PER_GRAIN`` neighbours per grain or more
        within the cutoff, which the search would refuse after building the ghosts.
    """
    M = int(raw.positions.shape[0])
    d = raw.dimension
    inv = _finite_box(raw)
    r = np.asarray(raw.radii, dtype=float)
    if inv is None or M == 0 or r.shape != (M,) or not np.all(np.isfinite(r)):
        return Estimate("the contact search", 0.0, 0.0)
    with np.errstate(all="ignore"):
        rc = 2.0 * float(r.max()) + float(gap)
        if not (math.isfinite(rc) and rc > 0):
            return Estimate("the contact search", 0.0, 0.0)
        volume = abs(float(np.linalg.det(raw.lattice)))
        ball = math.pi ** (d / 2) / math.gamma(d / 2 + 1) * rc**d
        neighbours = M * ball / volume
        w = rc * np.linalg.norm(inv, axis=0)
        cells = float(np.prod(2.0 * np.floor(w) + 3.0))
        ghosts = M * float(np.prod(1.0 + 2.0 * w))
    what = (
        f"the contact search of {M} grains (cutoff 2 r_max + gap = {rc:.6g}: {ghosts:.3g} "
        f"ghost points, {neighbours:.3g} neighbours per grain)"
    )
    if not math.isfinite(neighbours) or neighbours > 2 * MAX_CANDIDATES_PER_GRAIN:
        k = int(np.argmax(r))
        raise InputError(
            "radius",
            f"{what}: every grain would overlap hundreds of others (the largest radius is "
            f"{float(r[k])!r}, particle {raw.ids[k]!r}): wrong radii or units?",
        )
    pairs = ghosts * max(neighbours, 1.0) / 2.0
    nbytes = ghosts * _GHOST_BYTES + pairs * _PAIR_BYTES + M * d * cells
    seconds = ghosts * _GHOST_SECONDS + pairs * _PAIR_SECONDS + cells * M * _MASK_SECONDS
    return Estimate(what, nbytes, seconds)
