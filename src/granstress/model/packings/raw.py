"""What a packing file holds before the contacts are found: box, centres, radii, ids.

Every reader (:mod:`~granstress.model.packings.lammps`,
:mod:`~granstress.model.packings.gsd`, :mod:`~granstress.model.packings.table`)
returns a :class:`RawPacking`; :func:`to_dimension` makes it 2D or 3D.
"""

from __future__ import annotations

import gzip
import math
import os
import re
import stat
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from granstress.core.errors import InputError
from granstress.core.estimates import Estimate, check_fits, format_bytes

__all__ = [
    "INPUT_LIMIT",
    "INPUT_LIMIT_VARIABLE",
    "READ_CHUNK",
    "TEXT_MEMORY_FACTOR",
    "RawPacking",
    "input_limit",
    "read_text",
    "to_dimension",
]

#: Most bytes of text (after gzip decompression) a reader accepts by default: about
#: 4 x 10^7 atoms of a LAMMPS dump. A gzip bomb, ``/dev/zero`` or an endless pipe is
#: refused once this much has been read.
INPUT_LIMIT = 4 * 2**30

#: Environment variable that replaces :data:`INPUT_LIMIT` (``16G``, ``500M``, bytes).
INPUT_LIMIT_VARIABLE = "GRANSTRESS_INPUT_LIMIT"

#: Peak memory of reading and parsing a text file, in bytes per byte of text (the
#: bytes, the decoded text, its list of lines and the parsed columns): the peak
#: traced by ``tracemalloc`` while :func:`~granstress.model.packings.lammps.read_dump`
#: read dumps of 10^5 and 10^6 atoms was 4.5 and 4.0 times the file size; 6 leaves a
#: margin.
TEXT_MEMORY_FACTOR = 6

#: Parsing speed of the readers assumed by the time estimate (bytes of text per
#: second; about 2e6 was measured on a busy machine under tracemalloc, so this is an
#: upper bound of the time).
TEXT_BYTES_PER_SECOND = 2e6

#: Bytes read at a time (a buffer of this size is allocated for every read).
READ_CHUNK = 4 * 2**20
_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}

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


def input_limit() -> int:
    """Most bytes of text a reader accepts (after decompression).

    Returns
    -------
    int
        :data:`INPUT_LIMIT`, or ``GRANSTRESS_INPUT_LIMIT`` when that is set to a size
        (bytes, or a number with a ``K``/``M``/``G``/``T`` suffix).

    Raises
    ------
    InputError
        ``GRANSTRESS_INPUT_LIMIT`` is set but is not a positive size.
    """
    text = os.environ.get(INPUT_LIMIT_VARIABLE)
    if not text:
        return INPUT_LIMIT
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([KMGT]?)(?:i?B)?\s*", text, re.I)
    value = float(m.group(1)) * _UNITS[m.group(2).upper()] if m else 0.0
    if not (math.isfinite(value) and value >= 1):
        raise InputError(
            INPUT_LIMIT_VARIABLE, f"must be a size in bytes (such as 8G), got {text!r}"
        )
    return int(value)


def _limit_error(limit: int, compressed: bool) -> InputError:
    after = " after decompression" if compressed else ""
    return InputError(
        "file",
        f"more than {format_bytes(limit)} of text{after}, the input limit (set "
        f"{INPUT_LIMIT_VARIABLE}, e.g. {INPUT_LIMIT_VARIABLE}=16G, to raise it)",
    )


def _check_memory(size: int, factor: float) -> None:
    """Refuse a text of ``size`` bytes whose parsing cannot fit in memory."""
    check_fits(
        Estimate(
            f"reading {format_bytes(size)} of text",
            float(factor * size + 2 * READ_CHUNK),
            size / TEXT_BYTES_PER_SECOND,
        ),
        "file",
        "convert the file to a binary format (GSD) or split it",
    )


class _Prefixed:
    """A binary stream read from ``head`` first, then from ``rest`` (a pipe has no seek)."""

    def __init__(self, head: bytes, rest) -> None:
        self.head = head
        self.rest = rest

    def read(self, n: int = -1) -> bytes:
        if self.head:
            out, self.head = (self.head, b"") if n < 0 else (self.head[:n], self.head[n:])
            return out
        return self.rest.read(n)


def read_text(path: str | os.PathLike[str], memory_factor: float = TEXT_MEMORY_FACTOR) -> str:
    """The text of a file, gunzipped when it is gzip-compressed, read in bounded chunks.

    At most :func:`input_limit` bytes of text are read (a gzip bomb, ``/dev/zero``
    or an endless pipe is refused after that many), a NUL byte ends the reading (not
    text), and a text whose parsing needs more memory than the machine has
    (``memory_factor`` times its size, plus two read buffers of :data:`READ_CHUNK`)
    is refused before it is parsed
    (:func:`granstress.core.estimates.check_fits`).

    Parameters
    ----------
    path : str or path-like
        The file (plain or gzip-compressed text; a pipe or device is read as a
        stream).
    memory_factor : float
        Peak bytes of the caller's parse per byte of text (default
        :data:`TEXT_MEMORY_FACTOR`, the LAMMPS readers').

    Raises
    ------
    InputError
        ``file: cannot read ...``, ``file: not a text file ...``, ``file: broken gzip
        data ...``, ``file: more than ... of text ...`` (the input limit) or the memory
        estimate.
    """
    p = Path(path)
    limit = input_limit()
    try:
        fh = open(p, "rb")
    except OSError as exc:
        raise InputError("file", f"cannot read {str(p)!r}: {exc.strerror or exc}") from None
    with fh:
        try:
            head = fh.read(2)
            size = os.fstat(fh.fileno()).st_size
        except OSError as exc:
            raise InputError("file", f"cannot read {str(p)!r}: {exc.strerror or exc}") from None
        compressed = head == b"\x1f\x8b"
        if not compressed and stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            if size > limit:
                raise _limit_error(limit, False)
            _check_memory(size, memory_factor)
        buf = bytearray()
        checked = 0

        def take(chunk: bytes) -> None:
            nonlocal checked
            nul = chunk.find(b"\0")
            if nul >= 0:
                raise InputError("file", f"not a text file (a NUL byte at offset {len(buf) + nul})")
            buf.extend(chunk)
            if len(buf) > limit:
                raise _limit_error(limit, compressed)
            if len(buf) >= 2 * max(checked, READ_CHUNK):
                _check_memory(len(buf), memory_factor)  # unknown size: checked as it grows
                checked = len(buf)

        try:
            if compressed:
                stream = gzip.GzipFile(fileobj=_Prefixed(head, fh), mode="rb")
            else:
                stream = fh
                take(head)
            while chunk := stream.read(min(READ_CHUNK, limit + 1 - len(buf))):
                take(chunk)
        except (OSError, EOFError, zlib.error) as exc:
            if compressed:
                raise InputError("file", f"broken gzip data ({exc})") from None
            raise InputError("file", f"cannot read {str(p)!r}: {exc}") from None
    if checked != len(buf):
        _check_memory(len(buf), memory_factor)
    try:
        return buf.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError("file", f"not a text file (byte {exc.start} is not UTF-8)") from None
