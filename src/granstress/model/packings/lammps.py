"""LAMMPS files: text dumps, data files (``atom_style sphere``) and ``dump local`` contacts.

Dumps (``dump custom``, plain or gzip-compressed)
    Frames start with ``ITEM: TIMESTEP``; :func:`read_dump` reads one (``frame``,
    0 the first, negative from the end, default the last). Columns are found by
    name: ``id``, ``radius`` or ``diameter``, and the centre as ``x y z``,
    ``xu yu zu`` (unwrapped) or ``xs ys zs`` / ``xsu ysu zsu`` (scaled).

Boxes
    ``ITEM: BOX BOUNDS pp pp pp`` gives ``lo hi`` per axis. A triclinic box,
    ``ITEM: BOX BOUNDS xy xz yz pp pp pp``, gives the *bounding box* and the tilts,
    ``xlo_bound xhi_bound xy`` / ``ylo_bound yhi_bound xz`` / ``zlo_bound zhi_bound yz``,
    converted as the LAMMPS manual (Howto triclinic) says::

        xlo = xlo_bound - min(0, xy, xz, xy + xz)    xhi = xhi_bound - max(0, xy, xz, xy + xz)
        ylo = ylo_bound - min(0, yz)                 yhi = yhi_bound - max(0, yz)

    and the cell vectors are ``a = (xhi - xlo, 0, 0)``, ``b = (xy, yhi - ylo, 0)``,
    ``c = (xz, yz, zhi - zlo)``. A general triclinic box
    (``ITEM: BOX BOUNDS abc origin pp pp pp``) lists ``ax ay az originx`` and so on.
    A boundary flag other than ``pp`` (``f``, ``s``, ``m``) is refused: granstress
    needs a periodic packing.

Data files
    The header's ``N atoms``, ``xlo xhi`` ... ``xy xz yz`` (or ``avec``, ``bvec``,
    ``cvec``, ``abc origin``) and the ``Atoms`` section of ``atom_style sphere``:
    ``id type diameter density x y z [ix iy iz]``. Data files hold no boundary
    flags; the box is taken as periodic.

Contacts (``dump local``)
    Entries of ``compute property/local patom1 patom2`` followed by
    ``compute pair/local dist fx fy fz`` (after an optional ``index`` column), the
    force being the force on ``patom1`` (from ``patom2``). The force that
    ``patom1`` exerts on ``patom2`` is its opposite, so the normal force of the
    contact, positive when compressive, is ``-F . n`` with ``n`` the unit vector
    from ``patom1`` to (the image of) ``patom2`` (:func:`contacts_from_local`).
"""

from __future__ import annotations

import io
import math
import os
import warnings
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import InputError
from granstress.model.packings.raw import RawPacking, read_text
from granstress.model.packings.spheres import minimum_image_offsets

__all__ = [
    "LocalContacts",
    "box_from_bounds",
    "contacts_from_local",
    "read_data",
    "read_dump",
    "read_dump_local",
]

#: Relative tolerance between a ``dump local`` distance and the distance of the
#: nearest image of the two centres (dumps are often written with 6 digits).
DISTANCE_RTOL = 1e-4

#: Largest image flag of a data file accepted (LAMMPS stores image flags in 10 bits
#: per axis by default, 21 with ``-DLAMMPS_BIGBIG``: at most 2^20 in magnitude).
MAX_IMAGE = 2**20

_POSITION_SETS = (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs"), ("xsu", "ysu", "zsu"))


# ---------------------------------------------------------------------- boxes
def box_from_bounds(header: str, rows: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
    """Cell vectors and origin of a dump's ``ITEM: BOX BOUNDS`` block.

    Parameters
    ----------
    header : str
        The text after ``ITEM: BOX BOUNDS`` (``pp pp pp``, ``xy xz yz pp pp pp``,
        ``abc origin pp pp pp``).
    rows : list of 3 lists of numbers
        The three lines that follow.

    Returns
    -------
    lattice : numpy.ndarray, shape (3, 3)
        Rows a, b, c.
    origin : numpy.ndarray, shape (3,)
        The box corner.

    Raises
    ------
    InputError
        On a non-periodic boundary or malformed bounds.
    """
    words = header.split()
    flags = [w for w in words if w not in ("xy", "xz", "yz", "abc", "origin")]
    _check_periodic(flags)
    general = "abc" in words
    tilted = "xy" in words
    need = 4 if general else (3 if tilted else 2)
    if len(rows) != 3 or any(len(r) != need for r in rows):
        raise InputError("box", f"ITEM: BOX BOUNDS needs 3 lines of {need} numbers")
    if not all(np.isfinite(v) for r in rows for v in r):
        raise InputError("box", "the box bounds must be finite numbers")
    if general:
        lattice = np.array([r[:3] for r in rows], dtype=float)
        origin = np.array([r[3] for r in rows], dtype=float)
        return lattice, origin
    xlo_b, xhi_b = rows[0][:2]
    ylo_b, yhi_b = rows[1][:2]
    zlo, zhi = rows[2][:2]
    xy, xz, yz = (rows[0][2], rows[1][2], rows[2][2]) if tilted else (0.0, 0.0, 0.0)
    xlo = xlo_b - min(0.0, xy, xz, xy + xz)
    xhi = xhi_b - max(0.0, xy, xz, xy + xz)
    ylo = ylo_b - min(0.0, yz)
    yhi = yhi_b - max(0.0, yz)
    lattice = np.array([[xhi - xlo, 0.0, 0.0], [xy, yhi - ylo, 0.0], [xz, yz, zhi - zlo]])
    if not (lattice[0, 0] > 0 and lattice[1, 1] > 0 and lattice[2, 2] > 0):
        raise InputError("box", "every box length (hi - lo) must be positive")
    return lattice, np.array([xlo, ylo, zlo])


def _check_periodic(flags: list[str]) -> None:
    """Refuse anything but three periodic boundaries (``pp pp pp``).

    A partially periodic box (a wall along one axis, ``pp pp ff``) is refused too:
    its contacts with the walls are not in the file, so the periodic analysis of
    such a packing would be that of another packing.
    """
    if len(flags) != 3:
        raise InputError(
            "box",
            f"ITEM: BOX BOUNDS must name the boundary of each of the 3 axes (pp pp pp), got "
            f"{' '.join(flags) or 'none'}",
        )
    for axis, flag in zip("xyz", flags, strict=True):
        if flag != "pp":
            raise InputError(
                "box",
                f"boundary {flag!r} along {axis} is not periodic (granstress needs a periodic "
                "packing: boundary p p p)",
            )


# ---------------------------------------------------------------------- numbers
def _floats(lines: list[str], first: int, columns: list[str], want: list[int]) -> np.ndarray:
    """The columns ``want`` of a block of rows as floats, ``(rows, len(want))``.

    A fast path parses the whole block at once; on any irregularity the rows are
    read one by one to name the first bad line (``first`` is its 1-based number).
    """
    ncol = len(columns)
    n = len(lines)
    fast = _arrow_floats(lines, ncol)
    if fast is not None:
        return fast[:, want]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            flat = np.fromstring("\n".join(lines), dtype=float, sep=" ")
        except ValueError:
            flat = np.empty(0)
    if flat.size == n * ncol:
        return flat.reshape(n, ncol)[:, want]
    out = np.empty((n, len(want)))
    for k, line in enumerate(lines):
        tokens = line.split()
        if len(tokens) != ncol:
            raise InputError(
                f"line {first + k}",
                f"expected {ncol} columns ({' '.join(columns)}), got {len(tokens)}",
            )
        for c, w in enumerate(want):
            try:
                out[k, c] = float(tokens[w])
            except ValueError:
                raise InputError(
                    f"line {first + k}", f"column {columns[w]!r} is not a number: {tokens[w]!r}"
                ) from None
    return out


def _arrow_floats(lines: list[str], ncol: int) -> np.ndarray | None:
    """A block of single-space separated numbers parsed by pyarrow's CSV reader.

    None when the block is not exactly that (padded columns, a non-number, a short
    row): the caller then parses it itself.
    """
    if len(lines) < 10_000:
        return None
    import pyarrow as pa
    import pyarrow.csv as pacsv

    names = [f"c{k}" for k in range(ncol + 1)]
    try:
        table = pacsv.read_csv(
            io.BytesIO("\n".join(lines).encode()),
            read_options=pacsv.ReadOptions(column_names=names[:ncol]),
            parse_options=pacsv.ParseOptions(delimiter=" "),
            convert_options=pacsv.ConvertOptions(
                column_types={name: pa.float64() for name in names}
            ),
        )
    except (pa.ArrowInvalid, pa.ArrowTypeError, UnicodeError):
        return None
    if table.num_rows != len(lines) or table.num_columns != ncol:
        return None
    if any(table.column(k).null_count for k in range(ncol)):
        return None
    return np.column_stack([table.column(k).to_numpy() for k in range(ncol)])


def _ids(values: np.ndarray, where: str) -> list[int]:
    """Atom ids as ints: integers of at most 2^53 in magnitude (read as float64 exactly)."""
    ok = np.isfinite(values) & (values == np.rint(values)) & (np.abs(values) <= 2.0**53)
    if not np.all(ok):
        bad = float(values[np.flatnonzero(~ok)[0]])
        raise InputError(where, f"ids must be integers of at most 2^53, got {bad!r}")
    return [int(v) for v in values]


# ---------------------------------------------------------------------- dumps
@dataclass(frozen=True)
class _Frame:
    timestep: int
    count: int
    box_header: str
    box_rows: list[list[float]]
    columns: list[str]
    rows: list[str]
    first_row_line: int


def _frame_starts(lines: list[str]) -> list[int]:
    """Line indices of the ``ITEM: TIMESTEP`` lines."""
    if len(lines) < 1000:
        return [k for k, line in enumerate(lines) if line.startswith("ITEM: TIMESTEP")]
    # a large file: look only at the item lines (a fast C-level filter first)
    items = [k for k, line in enumerate(lines) if line[:1] == "I"]
    return [k for k in items if lines[k].startswith("ITEM: TIMESTEP")]


def _parse_frame(
    lines: list[str], s: int, kind: str, index: int, next_start: int | None = None
) -> _Frame:
    """The frame starting at line ``s`` (``kind``: ``ATOMS`` or ``ENTRIES``), the next
    frame starting at line ``next_start`` (None for the last)."""
    count_item = "ITEM: NUMBER OF ATOMS" if kind == "ATOMS" else "ITEM: NUMBER OF ENTRIES"
    where = f"frame {index}"

    def line(k: int) -> str:
        if k >= len(lines):
            raise InputError("file", f"truncated: {where} ends at line {len(lines)}")
        return lines[k]

    try:
        timestep = int(line(s + 1).split()[0])
    except (ValueError, IndexError):
        raise InputError(f"line {s + 2}", "the time step must be an integer") from None
    k = s + 2
    count = None
    box_header = None
    box_rows: list[list[float]] = []
    while True:
        text = line(k)
        if text.startswith(count_item):
            tokens = line(k + 1).split()
            try:
                count = int(tokens[0]) if len(tokens) == 1 else None
            except ValueError:
                count = None
            if count is None:
                raise InputError(
                    f"line {k + 2}",
                    f"the count must be an integer, got {line(k + 1)[:40]!r}",
                )
            if count < 0:
                raise InputError(f"line {k + 2}", "the count must not be negative")
            k += 2
        elif text.startswith("ITEM: BOX BOUNDS"):
            box_header = text[len("ITEM: BOX BOUNDS") :]
            try:
                box_rows = [[float(v) for v in line(k + 1 + r).split()] for r in range(3)]
            except ValueError:
                raise InputError(f"line {k + 2}", "box bounds must be numbers") from None
            if any(line(k + 1 + r).startswith("ITEM:") for r in range(3)):
                raise InputError(f"line {k + 2}", "ITEM: BOX BOUNDS needs 3 lines of bounds")
            k += 4
        elif text.startswith(f"ITEM: {kind}"):
            columns = text[len(f"ITEM: {kind}") :].split()
            break
        elif text.startswith("ITEM: TIMESTEP"):
            raise InputError(f"line {k + 1}", f"{where} has no ITEM: {kind} section")
        elif text.startswith("ITEM:"):
            k += 2  # ITEM: TIME and other single-value items
        else:
            raise InputError(f"line {k + 1}", f"unexpected text {text[:40]!r}")
    if count is None:
        raise InputError("file", f"{where} has no {count_item}")
    if box_header is None:
        raise InputError("file", f"{where} has no ITEM: BOX BOUNDS")
    start = k + 1
    end = len(lines) if next_start is None else next_start
    if end < start + count:
        got = next(
            (i for i, r in enumerate(lines[start:end]) if r.startswith("ITEM:")), end - start
        )
        raise InputError("file", f"truncated: {where} has {got} of {count} {kind.lower()} lines")
    rows = lines[start : start + count]
    extra = next((i for i in range(start + count, end) if lines[i].strip()), None)
    if extra is not None:
        more = sum(1 for i in range(start + count, end) if lines[i].strip())
        raise InputError(
            f"line {extra + 1}",
            f"{where} has {more} more {kind.lower()} lines than its count "
            f"({count + more} lines, {count_item} {count})",
        )
    return _Frame(timestep, count, box_header, box_rows, columns, rows, start + 1)


def _select(starts: list[int], frame: int | None, what: str) -> tuple[int, int]:
    n = len(starts)
    k = -1 if frame is None else int(frame)
    if not -n <= k < n:
        raise InputError(
            "frame", f"{what} has {n} frames (0 to {n - 1}, or -1 for the last), got {k}"
        )
    k %= n
    return k, starts[k]


def read_dump(path: str | os.PathLike[str], frame: int | None = None) -> RawPacking:
    """One frame of a LAMMPS text dump (gzip or not).

    Parameters
    ----------
    path : str or path-like
        The dump.
    frame : int, optional
        Frame index, 0 the first, negative from the end; default the last.

    Returns
    -------
    RawPacking
        3D (a 2D simulation's dump has z = 0; see
        :func:`~granstress.model.packings.raw.to_dimension`).

    Raises
    ------
    InputError
        Not a dump, truncated, missing columns, non-periodic box.
    """
    lines = read_text(path).splitlines()
    starts = _frame_starts(lines)
    if not starts:
        raise InputError("file", "no 'ITEM: TIMESTEP' line: not a LAMMPS text dump")
    k, s = _select(starts, frame, "the dump")
    fr = _parse_frame(lines, s, "ATOMS", k, starts[k + 1] if k + 1 < len(starts) else None)
    if fr.count == 0:
        raise InputError("file", f"frame {k} has no atoms")
    lattice, origin = box_from_bounds(fr.box_header, fr.box_rows)
    cols = fr.columns
    pos_names = next((p for p in _POSITION_SETS if all(c in cols for c in p)), None)
    if pos_names is None:
        raise InputError(
            "columns",
            f"no x y z, xu yu zu or xs ys zs columns (the dump has: {' '.join(cols)})",
        )
    if "radius" in cols:
        rad_col, factor = cols.index("radius"), 1.0
    elif "diameter" in cols:
        rad_col, factor = cols.index("diameter"), 0.5
    else:
        raise InputError(
            "columns", f"no radius or diameter column (the dump has: {' '.join(cols)})"
        )
    want = [cols.index(c) for c in pos_names] + [rad_col]
    has_id = "id" in cols
    if has_id:
        want.append(cols.index("id"))
    data = _floats(fr.rows, fr.first_row_line, cols, want)
    pos = data[:, :3]
    if pos_names[0].startswith("xs"):
        pos = origin + pos @ lattice
    radii = factor * data[:, 3]
    ids = _ids(data[:, 4], "id") if has_id else list(range(1, fr.count + 1))
    return RawPacking(
        lattice=lattice,
        origin=origin,
        positions=pos,
        radii=radii,
        ids=ids,
        timestep=fr.timestep,
        frame=k,
        frames=len(starts),
        format="lammps-dump",
    )


# ---------------------------------------------------------------------- data files
_SECTIONS = {
    "Atoms",
    "Velocities",
    "Masses",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "Atom Type Labels",
}


def read_data(path: str | os.PathLike[str]) -> RawPacking:
    """A LAMMPS data file of ``atom_style sphere`` (gzip or not).

    Parameters
    ----------
    path : str or path-like
        The data file.

    Returns
    -------
    RawPacking
        Radii are half the diameter column.

    Raises
    ------
    InputError
        Missing header values or ``Atoms`` section, another atom style, truncation.
    """
    raw_lines = read_text(path).splitlines()
    header: dict[str, list[float]] = {}
    n_atoms = None
    k = 1  # the first line is a comment
    while k < len(raw_lines):
        text = raw_lines[k].split("#")[0].strip()
        if text in _SECTIONS or (text and text.split()[0] in _SECTIONS):
            break
        if text:
            words = text.split()
            nums: list[float] = []
            for w in words:
                try:
                    nums.append(float(w))
                except ValueError:
                    break
            key = " ".join(words[len(nums) :])
            if key == "atoms":
                n_atoms = _count(nums, k + 1)
            elif key:
                header[key] = nums
        k += 1
    if n_atoms is None:
        raise InputError("file", "no 'N atoms' line in the header: not a LAMMPS data file")
    lattice, origin = _data_box(header)
    # find the Atoms section
    atoms_at = None
    style = None
    for j in range(k, len(raw_lines)):
        parts = raw_lines[j].split("#", 1)
        if parts[0].strip() == "Atoms":
            atoms_at = j
            style = (parts[1].strip() or None) if len(parts) > 1 else None
            break
    if atoms_at is None:
        raise InputError("file", "no Atoms section")
    if style is not None and style.split()[0] != "sphere":
        raise InputError(
            "Atoms",
            f"atom_style {style!r} has no diameter column (granstress reads atom_style sphere)",
        )
    j = atoms_at + 1
    while j < len(raw_lines) and not raw_lines[j].strip():
        j += 1
    rows = [r.split("#")[0] for r in raw_lines[j : j + n_atoms]]
    if n_atoms == 0:
        raise InputError("file", "the header says 0 atoms")
    if len(rows) < n_atoms or any(not r.strip() or r.strip() in _SECTIONS for r in rows):
        got = next((i for i, r in enumerate(rows) if not r.strip()), len(rows))
        raise InputError("file", f"truncated: the Atoms section has {got} of {n_atoms} atoms")
    after = j + n_atoms
    while after < len(raw_lines) and not raw_lines[after].split("#")[0].strip():
        after += 1
    if after < len(raw_lines) and raw_lines[after].split("#")[0].strip() not in _SECTIONS:
        raise InputError(
            f"line {after + 1}",
            f"the Atoms section has more lines than the header's {n_atoms} atoms",
        )
    ncol = len(rows[0].split())
    if ncol not in (7, 10):
        raise InputError(
            f"line {j + 1}",
            f"atom_style sphere has 7 columns (id type diameter density x y z) or 10 "
            f"(with image flags), got {ncol}",
        )
    names = ["id", "type", "diameter", "density", "x", "y", "z", "ix", "iy", "iz"][:ncol]
    want = [0, 2, 4, 5, 6] + ([7, 8, 9] if ncol == 10 else [])
    data = _floats(rows, j + 1, names, want)
    pos = data[:, 2:5]
    if ncol == 10:
        image = data[:, 5:8]
        bad = ~(np.isfinite(image) & (image == np.rint(image))) | (np.abs(image) > MAX_IMAGE)
        if bad.any():
            r, c = (int(v) for v in np.argwhere(bad)[0])
            raise InputError(
                f"line {j + 1 + r}",
                f"image flag {names[7 + c]} must be an integer of at most {MAX_IMAGE} in "
                f"magnitude, got {rows[r].split()[7 + c]!r}",
            )
        pos = pos + image @ lattice
    return RawPacking(
        lattice=lattice,
        origin=origin,
        positions=pos,
        radii=0.5 * data[:, 1],
        ids=_ids(data[:, 0], "id"),
        timestep=None,
        frame=None,
        frames=1,
        format="lammps-data",
    )


def _count(nums: list[float], line: int) -> int:
    """The ``N atoms`` count of a data file's header (line ``line``)."""
    if len(nums) != 1 or not math.isfinite(nums[0]) or nums[0] != int(nums[0]) or nums[0] < 0:
        shown = " ".join(repr(v) for v in nums) or "nothing"
        raise InputError(f"line {line}", f"'N atoms' needs one non-negative integer, got {shown}")
    return int(nums[0])


def _header_numbers(header: dict[str, list[float]], key: str, n: int, default=None) -> list:
    """The ``n`` numbers of the header line ``key`` (``default`` when it is absent)."""
    if key not in header:
        if default is None:
            raise InputError("box", "the header needs 'xlo xhi' and 'ylo yhi' lines")
        return default
    nums = header[key]
    if len(nums) != n or not all(math.isfinite(v) for v in nums):
        raise InputError("box", f"the header line '{key}' needs {n} finite numbers, got {nums}")
    return nums


def _data_box(header: dict[str, list[float]]) -> tuple[np.ndarray, np.ndarray]:
    if all(key in header for key in ("avec", "bvec", "cvec")):
        lattice = np.array(
            [_header_numbers(header, key, 3) for key in ("avec", "bvec", "cvec")], dtype=float
        )
        origin = np.array(_header_numbers(header, "abc origin", 3, [0.0, 0.0, 0.0]), dtype=float)
        return lattice, origin
    xlo, xhi = _header_numbers(header, "xlo xhi", 2)
    ylo, yhi = _header_numbers(header, "ylo yhi", 2)
    zlo, zhi = _header_numbers(header, "zlo zhi", 2, [-0.5, 0.5])
    xy, xz, yz = _header_numbers(header, "xy xz yz", 3, [0.0, 0.0, 0.0])
    lattice = np.array([[xhi - xlo, 0.0, 0.0], [xy, yhi - ylo, 0.0], [xz, yz, zhi - zlo]])
    if not (lattice[0, 0] > 0 and lattice[1, 1] > 0 and lattice[2, 2] > 0):
        raise InputError("box", "every box length (hi - lo) must be positive")
    return lattice, np.array([xlo, ylo, zlo])


# ---------------------------------------------------------------------- dump local
@dataclass(frozen=True)
class LocalContacts:
    """Entries of a ``dump local`` contact file (one frame).

    Attributes
    ----------
    atom1, atom2 : numpy.ndarray of int, shape (E,)
        Atom ids (``patom1``, ``patom2``).
    distance : numpy.ndarray, shape (E,)
        Centre distance.
    force_on_1 : numpy.ndarray, shape (E, 3)
        Force on ``atom1`` from ``atom2``.
    timestep : int
        The frame's time step.
    frame : int
        Index of the frame.
    """

    atom1: np.ndarray
    atom2: np.ndarray
    distance: np.ndarray
    force_on_1: np.ndarray
    timestep: int
    frame: int


def read_dump_local(
    path: str | os.PathLike[str], timestep: int | None = None, frame: int | None = None
) -> LocalContacts:
    """The contacts of a ``dump local`` file (patom1 patom2 dist fx fy fz).

    Parameters
    ----------
    path : str or path-like
        The file (gzip or not).
    timestep : int, optional
        Read the frame of this time step (an error if there is none).
    frame : int, optional
        Otherwise this frame (default the last).

    Raises
    ------
    InputError
        Not a dump local file, too few columns, no frame at ``timestep``.
    """
    lines = read_text(path).splitlines()
    starts = _frame_starts(lines)
    if not starts:
        raise InputError("contacts", "no 'ITEM: TIMESTEP' line: not a LAMMPS dump local file")
    if timestep is not None:
        steps = []
        for s in starts:
            try:
                steps.append(int(lines[s + 1].split()[0]))
            except (IndexError, ValueError):
                steps.append(None)
        if timestep not in steps:
            shown = ", ".join(str(t) for t in steps[:8]) + (", ..." if len(steps) > 8 else "")
            raise InputError("contacts", f"no frame at time step {timestep} (the file has {shown})")
        k = len(steps) - 1 - steps[::-1].index(timestep)
        s = starts[k]
    else:
        k, s = _select(starts, frame, "the contact file")
    try:
        nxt = starts[k + 1] if k + 1 < len(starts) else None
        fr = _parse_frame(lines, s, "ENTRIES", k, nxt)
    except InputError as exc:
        raise InputError("contacts", f"{exc.field}: {exc.message}") from None
    cols = list(fr.columns)
    skip = 1 if cols and cols[0] == "index" else 0
    if len(cols) - skip < 6:
        raise InputError(
            "contacts",
            "needs the columns patom1 patom2 dist fx fy fz (after index), got "
            f"{' '.join(cols) or 'none'}",
        )
    want = list(range(skip, skip + 6))
    try:
        data = _floats(fr.rows, fr.first_row_line, cols, want)
    except InputError as exc:
        raise InputError("contacts", f"{exc.field}: {exc.message}") from None
    return LocalContacts(
        atom1=np.asarray(_ids(data[:, 0], "contacts"), dtype=np.int64),
        atom2=np.asarray(_ids(data[:, 1], "contacts"), dtype=np.int64),
        distance=data[:, 2],
        force_on_1=data[:, 3:6],
        timestep=fr.timestep,
        frame=k,
    )


def contacts_from_local(
    raw: RawPacking, local: LocalContacts, gap: float = 0.0
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray, int]:
    """The contacts and forces of ``local`` on the grains of ``raw``.

    Entries whose distance is at least the sum of the radii plus ``gap`` (pairs
    within the pair cutoff that do not touch) are dropped.

    Parameters
    ----------
    raw : RawPacking
        The grains (2D or 3D).
    local : LocalContacts
        The entries.
    gap : float
        As in :func:`~granstress.model.packings.spheres.sphere_packing`.

    Returns
    -------
    contacts : tuple (i, j, offsets)
        Grain indices and the image offsets, relative to ``raw.positions``.
    forces : numpy.ndarray, shape (C, d)
        The force that grain ``i`` exerts on grain ``j`` (``-force_on_1``).
    dropped : int
        Entries dropped as not touching.

    Raises
    ------
    InputError
        Unknown atom ids, or a distance that matches no image of the two centres.
    """
    d = raw.dimension
    index = {v: k for k, v in enumerate(raw.ids)}
    try:
        i = np.array([index[v] for v in local.atom1.tolist()], dtype=np.int64)
        j = np.array([index[v] for v in local.atom2.tolist()], dtype=np.int64)
    except KeyError as exc:
        raise InputError("contacts", f"atom id {exc.args[0]} is not in the packing file") from None
    off = minimum_image_offsets(raw.lattice, raw.positions, i, j)
    branch = raw.positions[j] + off @ raw.lattice - raw.positions[i]
    length = np.linalg.norm(branch, axis=1)
    bad = np.abs(length - local.distance) > DISTANCE_RTOL * np.maximum(local.distance, 1e-300)
    if bad.any():
        e = int(np.flatnonzero(bad)[0])
        raise InputError(
            "contacts",
            f"entry {e} (atoms {int(local.atom1[e])} and {int(local.atom2[e])}): distance "
            f"{float(local.distance[e])!r} does not match the positions "
            f"({float(length[e])!r}); wrong frame or file?",
        )
    touch = length < raw.radii[i] + raw.radii[j] + gap
    forces = -local.force_on_1[:, :d]
    return (i[touch], j[touch], off[touch]), forces[touch], int(np.count_nonzero(~touch))
