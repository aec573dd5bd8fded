"""Pieces shared by the slab solvers: options, load lists, layer blocks, residuals.

The sparse layer blocks of a slab are cached here, keyed weakly by the slab (a
:class:`weakref.WeakKeyDictionary`): they belong to the solvers, not to the slab, and
go away with it.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import InputError
from granstress.transmission.loads import Load
from granstress.transmission.slab import Slab

__all__ = [
    "FLOOR_SLIDES",
    "MAX_AMPLIFICATION",
    "METHODS",
    "SINGULAR_RTOL",
    "Progress",
    "as_loads",
    "blocks",
    "floor_block",
    "partial_residual",
    "residual",
]

METHODS = ("auto", "fft", "splu", "spsolve")

#: A layer block whose smallest singular value, relative to the largest, is below this
#: is singular.
SINGULAR_RTOL = 1e-11
#: The slab is ill-conditioned (refused) when the layer transfer amplifies some
#: wavenumber by more than this over the depth of the slab.
MAX_AMPLIFICATION = 1e10

Progress = Callable[[str, float], None]

FLOOR_SLIDES = (
    "with periodic sides the whole slab can slide along a smooth floor (nothing takes a "
    "force along the layers) and the bottom layer carries a matching self-stress; use a "
    "rough floor, or the least-squares solution for loads perpendicular to the floor"
)


# --------------------------------------------------------------------- helpers
def as_loads(slab: Slab, load: Load | Sequence[Load] | None) -> tuple[list[Load], bool]:
    """The loads as a list, and whether a single load (or none: the default point load)
    was given.

    Raises
    ------
    InputError
        For anything but a Load or a non-empty sequence of Load.
    """
    if load is None:
        return [slab.point_load()], True
    if isinstance(load, Load):
        return [load], True
    loads = list(load)
    if not loads or not all(isinstance(x, Load) for x in loads):
        raise InputError("load", "must be a Load or a non-empty sequence of Load")
    return loads, False


_BLOCKS: weakref.WeakKeyDictionary[Slab, dict[int, sp.csr_array]] = weakref.WeakKeyDictionary()
_FLOOR_BLOCKS: weakref.WeakKeyDictionary[Slab, dict[int, sp.csr_array]] = (
    weakref.WeakKeyDictionary()
)


def blocks(slab: Slab) -> dict[int, sp.csr_array]:
    """Sparse layer blocks ``{s: B_s}`` (s = 0 is A) in the full column numbering.

    Returns
    -------
    dict of int to scipy.sparse.csr_array
        Each of shape (rows per layer, columns per layer); cached per slab.
    """
    out = _BLOCKS.get(slab)
    if out is not None:
        return out
    r, c, dep, v = slab.layer_entries()
    R, Cn = slab.rows_per_layer, slab.layout.n_columns
    out = {}
    for s in range(slab.max_span + 1):
        m = dep == s
        out[s] = sp.coo_array((v[m], (r[m], c[m])), shape=(R, Cn)).tocsr()
        out[s].sum_duplicates()
    _BLOCKS[slab] = out
    return out


def floor_block(slab: Slab, layer: int) -> sp.csr_array | None:
    """Diagonal block of a smooth-floor layer in the full column numbering."""
    if slab.floor != "smooth" or layer < slab.depth - slab.max_span:
        return None
    cache = _FLOOR_BLOCKS.setdefault(slab, {})
    if layer in cache:
        return cache[layer]
    r, c, dep, v = slab.layer_entries()
    lay = slab.layout
    sup = slab.support_mask(layer)
    inst_of_col = np.repeat(np.arange(lay.n_instances), np.diff(lay.first_col))
    keep = (dep == 0) & ~sup[inst_of_col[c]]
    fr, fc, fdep, fv = slab.floor_entries(layer)
    fm = fdep == 0
    R, Cn = slab.rows_per_layer, lay.n_columns
    A = sp.coo_array(
        (
            np.concatenate([v[keep], fv[fm]]),
            (np.concatenate([r[keep], fr[fm]]), np.concatenate([c[keep], fc[fm]])),
        ),
        shape=(R, Cn),
    ).tocsr()
    A.sum_duplicates()
    cache[layer] = A
    return A


def residual(slab: Slab, x: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``max |E x + F|`` per right-hand side, matrix-free over the layers.

    Parameters
    ----------
    slab : Slab
    x : ndarray (nrhs, H, n_columns)
        Solutions in the full column numbering (dropped floor columns zero).
    F : ndarray (nrhs, H, rows per layer)
        Loads.

    Returns
    -------
    ndarray (nrhs,)
    """
    if slab.sides == "periodic" and slab.floor == "rough":
        return _pattern_residual(slab, x, F)
    blk = blocks(slab)
    bt = {s: b.T.tocsr() for s, b in blk.items()}
    H = slab.depth
    out = np.zeros(x.shape[0])
    for k in range(x.shape[0]):
        xk = np.ascontiguousarray(x[k])  # (H, Cn)
        res = xk @ bt[0]
        res += F[k]
        for s in range(1, slab.max_span + 1):
            if s < H:
                res[s:] += xk[: H - s] @ bt[s]
        for t in range(max(0, H - slab.max_span), H):
            fb = floor_block(slab, t)
            if fb is not None:
                res[t] += fb @ xk[t] - blk[0] @ xk[t]
        out[k] = float(np.max(np.abs(res))) if res.size else 0.0
    return out


def _pattern_residual(slab: Slab, x: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Residual of a periodic slab from the cell pattern: one dense product per
    (depth, lateral) offset of the pattern and a shifted add, vectorised over the slab."""
    pat = slab.pattern
    E, U = slab.rows_per_cell, slab.cell.n_unknowns
    H, W = slab.depth, slab.width
    keys = np.concatenate([pat.dep[:, None], pat.lat], axis=1)
    uk, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    dense = np.zeros((len(uk), U, E))
    np.add.at(dense, (inv, pat.col, pat.row), pat.value)
    out = np.zeros(x.shape[0])
    lat_axes = tuple(range(1, 1 + slab.n_lat))
    chunk = max(1, (1 << 16) // max(1, slab.n_cells_layer))  # layers per cache-sized block
    for k in range(x.shape[0]):
        X = x[k].reshape(H, -1, U)
        Fk = F[k].reshape(H, *W, E)
        worst = 0.0
        for a in range(0, H, chunk):
            b = min(H, a + chunk)
            res = Fk[a:b].copy()
            for key, M in zip(uk, dense, strict=True):
                dep = int(key[0])
                t0 = max(a, dep)
                if t0 >= b:
                    continue
                # einsum, not BLAS: threaded tall-skinny products stall on a busy machine
                src = X[t0 - dep : b - dep].reshape(-1, U)
                y = np.einsum("nb,ba->na", src, M).reshape(b - t0, *W, E)
                shift = tuple(int(v) for v in key[1:])
                if any(shift):
                    y = np.roll(y, shift, axis=lat_axes)
                res[t0 - a :] += y
            worst = max(worst, float(np.max(np.abs(res))) if res.size else 0.0)
        out[k] = worst
    return out


def partial_residual(
    slab: Slab, layers: np.ndarray, X: np.ndarray, F: np.ndarray | None, check: np.ndarray, smx: int
) -> float:
    """max |residual| of the layers in ``check`` whose coupled layers are all known
    (``F`` holds the loads of ``layers``)."""
    if F is None:
        return 0.0
    blk = blocks(slab)
    pos = {int(t): i for i, t in enumerate(layers)}
    H = slab.depth
    worst = 0.0
    for t in check:
        t = int(t)
        if any(t - s >= 0 and (t - s) not in pos for s in range(smx + 1)):
            continue
        fb = floor_block(slab, t)
        r = (fb if fb is not None else blk[0]) @ X[pos[t]] + F[pos[t]].reshape(-1)
        for s in range(1, smx + 1):
            if t - s >= 0:
                r += blk[s] @ X[pos[t - s]]
        worst = max(worst, float(np.max(np.abs(r))) if r.size else 0.0)
    del H
    return worst
