"""Plain tables: one particle per line, ``x y [z] radius``, with the box given apart.

Blank lines and lines starting with ``#`` are skipped. Columns are separated by
white space or commas. The first line may name the columns (``x y z radius`` or
``diameter``, ``id``; a leading ``#`` is allowed); otherwise there are d + 1
columns, ``x y radius`` (2D) or ``x y z radius`` (3D). The box is ``d`` lengths
(an orthogonal box from the origin) or ``d x d`` numbers, the cell vectors row
after row.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from granstress.core.errors import InputError
from granstress.model.packings.raw import RawPacking, read_text

__all__ = ["box_lattice", "read_table"]

_NAMES = {"x", "y", "z", "radius", "diameter", "id"}

#: Peak memory of :func:`read_table` per byte of text (a list of tokens per row): 12
#: traced by ``tracemalloc`` on a table of 2 x 10^5 spheres; 16 leaves a margin.
TABLE_MEMORY_FACTOR = 16


def box_lattice(box: Sequence[float], dimension: int) -> np.ndarray:
    """Cell vectors from ``d`` lengths or ``d * d`` numbers (rows).

    Raises
    ------
    InputError
        Naming ``box``.
    """
    b = np.asarray(list(box), dtype=float)
    d = dimension
    if not np.all(np.isfinite(b)):
        raise InputError("box", "must be finite numbers")
    if b.size == d:
        if not (b > 0).all():
            raise InputError("box", "the box lengths must be positive")
        return np.diag(b)
    if b.size == d * d:
        return b.reshape(d, d)
    raise InputError("box", f"needs {d} lengths or {d * d} numbers (the cell vectors) in {d}D")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_table(
    path: str | os.PathLike[str],
    box: Sequence[float] | None,
    dimension: int | None = None,
) -> RawPacking:
    """A plain table of centres and radii.

    Parameters
    ----------
    path : str or path-like
        The table (gzip or not).
    box : sequence of float
        The box (:func:`box_lattice`); required.
    dimension : int, optional
        2 or 3; by default from the named columns, else from the column count.

    Raises
    ------
    InputError
        No box, a bad header or row, a row with another column count.
    """
    if box is None:
        raise InputError("box", "a table needs the box (--box Lx Ly [Lz], or the cell vectors)")
    lines = read_text(path, TABLE_MEMORY_FACTOR).splitlines()
    rows: list[tuple[int, list[str]]] = []
    names = None
    for k, line in enumerate(lines):
        text = line.strip()
        if not text:
            continue
        tokens = text.lstrip("#").replace(",", " ").split()
        if names is None and not rows and tokens and not any(_is_number(t) for t in tokens):
            low = [t.lower() for t in tokens]
            if set(low) <= _NAMES:
                names = low
                continue
            if not text.startswith("#"):
                raise InputError(f"line {k + 1}", f"unknown column names {' '.join(tokens)!r}")
        if text.startswith("#"):
            continue
        rows.append((k + 1, tokens))
    if not rows:
        raise InputError("file", "no particle lines")
    ncol = len(rows[0][1])
    if names is None:
        d = dimension if dimension is not None else ncol - 1
        if d not in (2, 3) or ncol != d + 1:
            raise InputError(
                "columns",
                f"expected x y radius (2D) or x y z radius (3D), got {ncol} columns"
                + (f" for dimension {dimension}" if dimension else ""),
            )
        names = ["x", "y", "z"][:d] + ["radius"]
    else:
        if len(set(names)) != len(names):
            raise InputError("columns", f"a column is named twice: {' '.join(names)}")
        d = 3 if "z" in names else 2
        if dimension is not None and dimension != d:
            raise InputError("dimension", f"the table has {'x y z' if d == 3 else 'x y'} columns")
        if "x" not in names or "y" not in names:
            raise InputError("columns", f"needs x and y columns, got {' '.join(names)}")
        if "radius" not in names and "diameter" not in names:
            raise InputError("columns", f"needs a radius or diameter column, got {' '.join(names)}")
        ncol = len(names)
    data = np.empty((len(rows), ncol))
    for r, (line_no, tokens) in enumerate(rows):
        if len(tokens) != ncol:
            raise InputError(f"line {line_no}", f"expected {ncol} columns, got {len(tokens)}")
        try:
            data[r] = [float(t) for t in tokens]
        except ValueError:
            raise InputError(f"line {line_no}", "every column must be a number") from None
    col = {n: i for i, n in enumerate(names)}
    pos = data[:, [col[c] for c in ["x", "y", "z"][:d]]]
    radii = data[:, col["radius"]] if "radius" in col else 0.5 * data[:, col["diameter"]]
    if "id" in col:
        idv = data[:, col["id"]]
        if not np.all(np.isfinite(idv) & (idv == np.rint(idv))):
            raise InputError("id", "ids must be integers")
        ids = [int(v) for v in idv]
    else:
        ids = list(range(1, len(rows) + 1))
    L = box_lattice(box, d)
    return RawPacking(
        lattice=L,
        origin=np.zeros(d),
        positions=pos,
        radii=radii,
        ids=ids,
        timestep=None,
        frame=None,
        frames=1,
        format="table",
    )
