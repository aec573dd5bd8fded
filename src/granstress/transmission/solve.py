"""Solvers of the slab system ``A x_t + sum_s B_s x_{t-s} + F_t = 0`` (see :mod:`.slab`).

Three methods, all returning the same :class:`~granstress.response.SlabResponse`:

``"fft"`` (periodic sides, the default there)
    The layer block ``A`` is block-circulant along the periodic direction(s): a real
    FFT block-diagonalises it into one small ``E x U`` system per wavenumber ``q`` (E
    equations and U unknowns per cell). Each symbol ``A(q)`` is inverted once; the sweep
    down the layers carries only the components of the contacts that reach the next
    layer (``y_t``, a few per cell) with the transfer matrices
    ``T_s(q) = -A(q)^{-1} B_s(q)``, vectorised over wavenumbers and right-hand sides.
    The whole solution is then rebuilt in one vectorised step and one inverse FFT.
    Cost ``O(N (log W + U^2))``, memory ``O(N)`` (``O(W)`` when streaming).
``"splu"`` (any sides)
    ``A`` (a W-sized banded, for periodic sides wrap-around, sparse matrix) is factorised
    once with SuperLU (COLAMD ordering) and the layers are swept with that factor,
    all right-hand sides at once. Non-square layer blocks (walls, free sides) are solved
    layer by layer in the least-squares (more equations) or minimum-norm (more
    unknowns) sense through an augmented symmetric system, and the response says so.
``"spsolve"``
    The whole sparse system with :func:`scipy.sparse.linalg.spsolve` (COLAMD): the
    measured baseline.

Conditioning. The FFT path computes the singular values of every symbol ``A(q)``: the
smallest relative one decides whether the layer block is singular (a self-stress lives
inside a layer: typically a characteristic runs parallel to the layers) and estimates
its condition number; and the spectral radius of the layer transfer at every ``q``:
a radius above one means the response of some wavenumber grows from layer to layer
(elliptic or unstable downward propagation) and the slab is ill-conditioned by
``radius**H``. Both raise :class:`~granstress.errors.SingularSystemError` with the
reason in words, unless ``singular="lstsq"`` asks for a least-squares solution.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import InputError, SingularSystemError
from granstress.transmission.slab import CellPattern, Load, Slab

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
def _loads(slab: Slab, load: Load | Sequence[Load] | None) -> tuple[list[Load], bool]:
    if load is None:
        return [slab.point_load()], True
    if isinstance(load, Load):
        return [load], True
    loads = list(load)
    if not loads or not all(isinstance(x, Load) for x in loads):
        raise InputError("load", "must be a Load or a non-empty sequence of Load")
    return loads, False


def _blocks(slab: Slab) -> dict[int, sp.csr_array]:
    """Sparse layer blocks ``{s: B_s}`` (s = 0 is A) in the full column numbering."""
    key = "blocks"
    if key in slab._cache:
        return slab._cache[key]
    r, c, dep, v = slab.layer_entries()
    R, Cn = slab.rows_per_layer, slab.layout.n_columns
    out = {}
    for s in range(slab.max_span + 1):
        m = dep == s
        out[s] = sp.coo_array((v[m], (r[m], c[m])), shape=(R, Cn)).tocsr()
        out[s].sum_duplicates()
    slab._cache[key] = out
    return out


def _floor_block(slab: Slab, layer: int) -> sp.csr_array | None:
    """Diagonal block of a smooth-floor layer in the full column numbering."""
    if slab.floor != "smooth" or layer < slab.depth - slab.max_span:
        return None
    key = ("floor_block", layer)
    if key in slab._cache:
        return slab._cache[key]
    r, c, dep, v = slab.layer_entries()
    lay = slab.layout
    sup = slab.support_mask(layer)
    inst_of_col = np.repeat(np.arange(lay.n_instances), np.diff(lay.first_col))
    keep = (dep == 0) & ~sup[inst_of_col[c]]
    fr, fc, fdep, fv = slab._floor_entries(layer)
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
    slab._cache[key] = A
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
    blocks = _blocks(slab)
    bt = {s: b.T.tocsr() for s, b in blocks.items()}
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
            fb = _floor_block(slab, t)
            if fb is not None:
                res[t] += fb @ xk[t] - blocks[0] @ xk[t]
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


# --------------------------------------------------------------------- FFT path
@dataclass
class FourierLayers:
    """Per-wavenumber symbols and transfer of a periodic slab.

    Attributes
    ----------
    qshape : tuple of int
        Shape of the real-FFT wavenumber grid.
    A : ndarray (nq, E, U)
        Symbols of the layer block.
    G : ndarray (nq, U, E)
        ``-A(q)^{-1}`` (pseudo-inverse when least squares was asked for).
    D : ndarray of int
        Cell columns that reach lower layers (the state of the sweep).
    TD : list of ndarray (nq, |D|, |D|)
        Reduced transfer ``G[:, D] B_s[:, :, D]`` for s = 1 .. s_max.
    TU : list of ndarray (nq, U, |D|)
        Full transfer ``G B_s[:, :, D]``.
    conditioning : dict
        Smallest relative singular value, condition estimate, transfer radius.
    """

    qshape: tuple[int, ...]
    A: np.ndarray
    G: np.ndarray
    D: np.ndarray
    TD: list
    TU: list
    conditioning: dict
    floor_G: np.ndarray | None = None
    floor_TU: list | None = None


def _qgrid(width: tuple[int, ...]) -> tuple[tuple[int, ...], np.ndarray]:
    """Integer wavenumbers of the rfftn grid, shape (nq, n_lat), and its shape."""
    axes = [np.fft.fftfreq(w, 1.0 / w) for w in width[:-1]]
    axes.append(np.arange(width[-1] // 2 + 1, dtype=float))
    qshape = tuple(len(a) for a in axes)
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(width))
    return qshape, grid


def _symbols(
    pat: CellPattern,
    qgrid: np.ndarray,
    width: tuple[int, ...],
    rows: int,
    columns: int,
    n_dep: int,
) -> list[np.ndarray]:
    """``[A_0(q), ..., A_{n_dep}(q)]`` of a cell pattern, each (nq, rows, columns):
    ``A_s(q) = sum of the entries of depth offset s times exp(-2 pi i q . lat / W)``."""
    E = rows
    W = np.array(width, dtype=float)
    keys = np.concatenate([pat.dep[:, None], pat.lat], axis=1)
    uk, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    dense = np.zeros((len(uk), E, columns))
    np.add.at(dense, (inv, pat.row, pat.col), pat.value)
    phase = np.exp(-2j * np.pi * (qgrid / W) @ uk[:, 1:].T)  # (nq, K)
    out = []
    for s in range(n_dep + 1):
        m = uk[:, 0] == s
        out.append(np.einsum("qk,kab->qab", phase[:, m], dense[m]))
    return out


def _pinv_batch(A: np.ndarray, rtol: float) -> np.ndarray:
    U, s, Vh = np.linalg.svd(A, full_matrices=False)
    keep = s > rtol * s[:, :1]
    sinv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.einsum("qji,qj,qkj->qik", Vh.conj(), sinv, U.conj())


def fourier_layers(
    slab: Slab, singular: str = "raise", max_amplification: float | None = MAX_AMPLIFICATION
) -> FourierLayers:
    """Symbols, inverses and transfer matrices of a periodic slab (cached on the slab).

    Raises
    ------
    SingularSystemError
        When the layer block is singular or the transfer amplifies beyond
        :data:`MAX_AMPLIFICATION` over the depth and ``singular == "raise"``.
    """
    key = ("fourier", singular, max_amplification)
    if key in slab._cache:
        return slab._cache[key]
    if slab.sides != "periodic":
        raise InputError("method", "the FFT solver needs periodic sides")
    c = slab.cell
    U = c.n_unknowns
    E = slab.rows_per_cell
    qshape, qg = _qgrid(slab.width)
    syms = _symbols(slab.pattern, qg, slab.width, E, U, slab.max_span)
    A = syms[0]
    sv = np.linalg.svd(A, compute_uv=False)  # (nq, min(E, U))
    smax = float(sv.max())
    rel = sv.min(axis=1) / smax
    iq = int(np.argmin(rel))
    cond = {
        "layer_block_shape": [E, U],
        "smallest_singular_value": float(sv.min()),
        "largest_singular_value": smax,
        "condition_estimate": float(smax / max(sv.min(), 1e-300)),
        "worst_wavenumber": qg[iq].astype(int).tolist(),
    }
    singular_block = E != U or rel[iq] < SINGULAR_RTOL
    if singular_block:
        why = _why_singular(slab, qg[iq], rel[iq], E, U)
        cond["singular"] = why
        if singular == "raise":
            raise SingularSystemError(why)
        G = -_pinv_batch(A, SINGULAR_RTOL)
    else:
        G = -np.linalg.inv(A)
    # columns reaching lower layers
    D = np.unique(slab.pattern.col[slab.pattern.dep > 0])
    TD, TU = [], []
    for s in range(1, slab.max_span + 1):
        Bd = syms[s][:, :, D]
        TU.append(G @ Bd)
        TD.append(TU[-1][:, D, :])
    # transfer radius (companion matrix for spans > 1)
    nD = len(D)
    smx = slab.max_span
    if nD and smx:
        comp = np.zeros((len(qg), nD * smx, nD * smx), dtype=complex)
        for s in range(smx):
            comp[:, :nD, s * nD : (s + 1) * nD] = TD[s]
        if smx > 1:
            comp[:, nD:, : nD * (smx - 1)] = np.eye(nD * (smx - 1))
        rad = np.max(np.abs(np.linalg.eigvals(comp)), axis=1)
        jq = int(np.argmax(rad))
        rho = float(rad[jq])
        amp = float(np.exp(min(700.0, slab.depth * np.log(max(rho, 1e-300)))))
        cond.update(
            transfer_radius=rho,
            transfer_radius_wavenumber=qg[jq].astype(int).tolist(),
            amplification=amp,
        )
        limit = np.inf if max_amplification is None else max_amplification
        if amp > limit and not singular_block:
            why = (
                f"the slab is ill-conditioned: the layer transfer amplifies wavenumber "
                f"{_qtext(slab, qg[jq])} by {rho:.4g} per layer, {amp:.3g} over "
                f"{slab.depth} layers (downward propagation is unstable there: the array "
                "has no real characteristic for that wavelength or an unstable one); "
                "use fewer layers"
            )
            cond["ill_conditioned"] = why
            if singular == "raise":
                raise SingularSystemError(why)
    fl = FourierLayers(qshape, A, G, D, TD, TU, cond)
    if slab.floor == "smooth":
        _floor_fourier(slab, fl, qg, syms, singular)
    slab._cache[key] = fl
    return fl


def _qtext(slab: Slab, q: np.ndarray) -> str:
    parts = [f"{int(v)}/{w}" for v, w in zip(q, slab.width, strict=True)]
    lam = [f"{w / abs(v):.4g}" if v else "inf" for v, w in zip(q, slab.width, strict=True)]
    return f"q = ({', '.join(parts)}) (wavelength {', '.join(lam)} cells)"


def _why_singular(slab: Slab, q: np.ndarray, rel: float, E: int, U: int) -> str:
    if E != U:
        return (
            f"the layer block is not square ({E} equations, {U} unknowns per cell): "
            "the array is not at minimal coordination"
        )
    head = f"the layer block is singular at {_qtext(slab, q)} (relative singular value {rel:.2g})"
    if not np.any(q):
        return (
            head + ": each layer carries a self-stress uniform along it, so the load does "
            "not fix the forces; a characteristic (ray) runs parallel to the layers. "
            "Choose another layer vector, or ask for the least-squares solution"
        )
    return (
        head + ": the layers carry a self-stress of that wavelength, so the load does not "
        "fix the forces (a characteristic of the discrete array runs parallel to the "
        "layers at that wavelength). Choose another width or layer vector"
    )


def _floor_fourier(
    slab: Slab, fl: FourierLayers, qg: np.ndarray, syms: list, singular: str
) -> None:
    """Symbols of the bottom layer with a smooth floor (spans of one layer only)."""
    c = slab.cell
    U = c.n_unknowns
    pat = slab.pattern
    fpat = slab._floor_pattern
    cross = slab.contact_geometry["span"] > 0
    # original entries of non-crossing contacts plus floor entries of crossing ones,
    # both on the owner layer (dep = 0); the floor pattern's columns are remapped to
    # the original column numbering (component 0 of each contact).
    keep = (pat.dep == 0) & ~cross[pat.entry_contact]
    fk = (fpat.dep == 0) & cross[fpat.entry_contact]
    col = np.concatenate([pat.col[keep], c.column_offsets[fpat.entry_contact[fk]] + fpat.comp[fk]])

    n = len(col)
    p = CellPattern(
        np.concatenate([pat.row[keep], fpat.row[fk]]),
        col,
        np.zeros(n, dtype=np.int64),
        np.concatenate([pat.lat[keep], fpat.lat[fk]]),
        np.zeros(n, dtype=np.int64),
        np.concatenate([pat.value[keep], fpat.value[fk]]),
        np.concatenate([pat.entry_contact[keep], fpat.entry_contact[fk]]),
        np.ones(n, bool),
    )
    Ab = _symbols(p, qg, slab.width, slab.rows_per_cell, U, 0)[0]
    # columns actually present
    dp = c.unknowns_per_contact
    active = np.ones(U, dtype=bool)
    for ci in np.flatnonzero(cross & (dp > 1)):
        active[c.column_offsets[ci] + 1 : c.column_offsets[ci + 1]] = False
    Aa = Ab[:, :, active]
    E = slab.rows_per_cell
    if Aa.shape[2] == E:
        sv = np.linalg.svd(Aa, compute_uv=False)
        rel = sv.min(axis=1) / sv.max()
        iq = int(np.argmin(rel))
        if rel[iq] < SINGULAR_RTOL:
            why = f"the bottom layer on a smooth floor is singular at {_qtext(slab, qg[iq])}: " + (
                FLOOR_SLIDES
                if not np.any(qg[iq])
                else "the floor only pushes along its normal and the bottom layer carries a "
                "self-stress of that wavelength; use a rough floor"
            )
            fl.conditioning["floor"] = why
            if singular == "raise":
                raise SingularSystemError(why)
            Ga = -_pinv_batch(Aa, SINGULAR_RTOL)
        else:
            Ga = -np.linalg.inv(Aa)
    else:
        Ga = -_pinv_batch(Aa, SINGULAR_RTOL)
        fl.conditioning["floor"] = (
            f"the smooth floor leaves {Aa.shape[2]} unknowns for {E} equations per bottom "
            "cell: the bottom layer is solved by least squares"
        )
    G = np.zeros((len(qg), U, E), dtype=complex)
    G[:, active, :] = Ga
    fl.floor_G = G
    fl.floor_TU = [G @ syms[s][:, :, fl.D] for s in range(1, slab.max_span + 1)]


@dataclass
class _RhsHat:
    """Fourier transforms of loads: point layers in full, uniform terms at q = 0 only."""

    points: dict[int, np.ndarray]  # t -> (nq, E, nrhs)
    uniform: np.ndarray  # (H, E, nrhs): the q = 0 coefficient of uniform terms
    uniform_layers: np.ndarray  # layers with a uniform term

    def __post_init__(self) -> None:
        self.uniform_mask = np.zeros(len(self.uniform), dtype=bool)
        self.uniform_mask[self.uniform_layers] = True

    def add_to(self, t: int, G: np.ndarray, out: np.ndarray) -> None:
        """out += G @ F_t, G (nq, a, E), out (nq, a, nrhs)."""
        if t in self.points:
            out += G @ self.points[t]
        if self.uniform_mask[t]:
            out[0] += G[0] @ self.uniform[t]


def _rhs_hat(slab: Slab, loads: list[Load], qg: np.ndarray) -> _RhsHat:
    """Fourier transforms of the loads (memory: point layers and O(H) for uniform terms)."""
    E = slab.rows_per_cell
    W = np.array(slab.width, dtype=float)
    nq = len(qg)
    nr = len(loads)
    pts: dict[int, np.ndarray] = {}
    uni = np.zeros((slab.depth, E, nr))
    n = slab.n_cells_layer
    for k, ld in enumerate(loads):
        for u in ld.uniform:
            v = slab._uniform_rows(u) * n
            if u.layers is None:
                uni[:, :, k] += v
            else:
                for t in u.layers:
                    uni[int(t), :, k] += v
        for p in ld.points:
            t, flat, rows, vals = slab._point_rows(p)
            cell = np.array(np.unravel_index(flat, slab.width), dtype=float)
            ph = np.exp(-2j * np.pi * (qg / W) @ cell)
            if t not in pts:
                pts[t] = np.zeros((nq, E, nr), dtype=complex)
            pts[t][:, rows, k] += ph[:, None] * vals[None, :]
    layers = np.flatnonzero(np.any(uni != 0, axis=(1, 2)))
    return _RhsHat(pts, uni, layers)


def _fft_sweep(
    slab: Slab,
    loads: list[Load],
    fl: FourierLayers,
    progress: Progress | None = None,
    on_layer: Callable[[int, list], None] | None = None,
) -> np.ndarray | None:
    """Sweep the reduced state ``y_t`` (nq, |D|, nrhs) down the layers.

    ``y_t = sum_s T_s y_{t-s} + G_D F_t``. Returns the stacked states (H, nq, |D|, nrhs),
    or, when ``on_layer`` is given, calls ``on_layer(t, window)`` after every layer with
    the last ``s_max`` states (newest last) and stores nothing.
    """
    H = slab.depth
    _, qg = _qgrid(slab.width)
    nq = len(qg)
    nD = len(fl.D)
    nr = len(loads)
    smx = slab.max_span
    Fh = _rhs_hat(slab, loads, qg)
    GD = fl.G[:, fl.D, :]
    GDf = fl.floor_G[:, fl.D, :] if fl.floor_G is not None else None
    store = on_layer is None
    Y = np.zeros((H, nq, nD, nr), dtype=complex) if store else None
    if nD == 0 or smx == 0:
        for t in range(H):
            if on_layer is not None:
                on_layer(t, [])
        return Y
    window = [np.zeros((nq, nD, nr), dtype=complex) for _ in range(smx)]
    small = nD <= 6
    if small:  # elementwise products beat batched tiny matmuls
        Ts = [[[fl.TD[s][:, a, b, None] for b in range(nD)] for a in range(nD)] for s in range(smx)]
    step = max(1, H // 100)
    for t in range(H):
        y = np.zeros((nq, nD, nr), dtype=complex)
        for s in range(1, min(smx, t) + 1):
            prev = window[-s]
            if small:
                Tsa = Ts[s - 1]
                for a in range(nD):
                    row = Tsa[a]
                    acc = y[:, a, :]
                    for b in range(nD):
                        acc += row[b] * prev[:, b, :]
            else:
                y += fl.TD[s - 1] @ prev
        Fh.add_to(t, GDf if (GDf is not None and t == H - 1) else GD, y)
        window = window[1:] + [y]
        if store:
            Y[t] = y
        else:
            on_layer(t, window)
        if progress is not None and (t % step == 0 or t == H - 1):
            progress("sweep", (t + 1) / H)
    return Y


def _expand_layers(
    slab: Slab,
    fl: FourierLayers,
    Fh: _RhsHat,
    get_state: Callable[[int], np.ndarray],
    layers: np.ndarray,
) -> np.ndarray:
    """Contact unknowns of some layers, (nrhs, len(layers), n_columns).

    ``x_t = sum_s G B_s y_{t-s} + G F_t``; ``get_state(t)`` returns ``y_t``.
    """
    qshape, qg = _qgrid(slab.width)
    H = slab.depth
    nq = len(qg)
    U = slab.cell.n_unknowns
    nr = Fh.uniform.shape[2]
    nl = len(layers)
    Xh = np.zeros((nl, nq, U, nr), dtype=complex)
    for i, t in enumerate(layers):
        t = int(t)
        floor = fl.floor_G is not None and t == H - 1
        for s in range(1, slab.max_span + 1):
            if t - s >= 0:
                TU = fl.floor_TU[s - 1] if floor else fl.TU[s - 1]
                Xh[i] += TU @ get_state(t - s)
        Fh.add_to(t, fl.floor_G if floor else fl.G, Xh[i])
    Xh = Xh.reshape((nl, *qshape, U, nr))
    X = np.fft.irfftn(Xh, s=slab.width, axes=tuple(range(1, 1 + slab.n_lat)))
    return np.moveaxis(X, -1, 0).reshape(nr, nl, -1)


def _fft_expand_all(
    slab: Slab, loads: list[Load], fl: FourierLayers, Y: np.ndarray, chunk: int | None = None
) -> np.ndarray:
    """Contact unknowns of every layer from the stacked states, (nrhs, H, n_columns)."""
    if chunk is None:  # blocks of layers that fit in cache
        chunk = max(1, (1 << 17) // max(1, slab.n_cells_layer * len(loads)))
    _, qg = _qgrid(slab.width)
    Fh = _rhs_hat(slab, loads, qg)
    H = slab.depth
    out = np.empty((len(loads), H, slab.layout.n_columns))
    qshape, _ = _qgrid(slab.width)
    U = slab.cell.n_unknowns
    nr = len(loads)
    nD = len(fl.D)
    for a in range(0, H, chunk):
        ls = np.arange(a, min(H, a + chunk))
        # layout (layer, unknown, rhs, wavenumber): the FFT axis last and contiguous
        Xh = np.zeros((len(ls), U, nr, len(qg)), dtype=complex)
        for s in range(1, slab.max_span + 1):
            src = ls - s
            ok = np.flatnonzero(src >= 0)
            if not len(ok):
                continue
            Ys = np.moveaxis(Y[src[ok]], 1, -1)  # (l, D, nr, nq)
            TU = fl.TU[s - 1]
            for ia in range(U):
                acc = Xh[ok, ia]
                for b in range(nD):
                    acc += TU[:, ia, b] * Ys[:, b]
                Xh[ok, ia] = acc
        if fl.floor_G is not None and H - 1 in ls:
            i = int(np.flatnonzero(ls == H - 1)[0])
            acc = np.zeros((len(qg), U, nr), dtype=complex)
            for s in range(1, slab.max_span + 1):
                if H - 1 - s >= 0:
                    acc += fl.floor_TU[s - 1] @ Y[H - 1 - s]
            Xh[i] = np.moveaxis(acc, 0, -1)
        for i, t in enumerate(ls):
            t = int(t)
            if t in Fh.points or Fh.uniform_mask[t]:
                floor = fl.floor_G is not None and t == H - 1
                acc = np.zeros((len(qg), U, nr), dtype=complex)
                Fh.add_to(t, fl.floor_G if floor else fl.G, acc)
                Xh[i] += np.moveaxis(acc, 0, -1)
        Xh = Xh.reshape(len(ls), U, nr, *qshape)
        lat_axes = tuple(range(3, 3 + slab.n_lat))
        X = np.fft.irfftn(Xh, s=slab.width, axes=lat_axes)  # (l, U, nr, *W)
        X = X.reshape(len(ls), U, nr, -1)
        out[:, ls, :] = np.transpose(X, (2, 0, 3, 1)).reshape(nr, len(ls), -1)
    return out


# --------------------------------------------------------------------- SuperLU path
@dataclass
class LayerFactor:
    """Factorised layer block for the SuperLU sweep."""

    kind: str  # "square", "lstsq" (more equations) or "minnorm" (more unknowns)
    lu: object
    shape: tuple[int, int]
    condition_estimate: float | None

    def solve(self, b: np.ndarray) -> np.ndarray:
        """x = A^{-1} b (or its least-squares / minimum-norm version), b (R, nrhs)."""
        R, Cn = self.shape
        if self.kind == "square":
            return self.lu.solve(b)
        if self.kind == "lstsq":
            z = self.lu.solve(np.vstack([b, np.zeros((Cn, b.shape[1]))]))
            return z[R:]
        z = self.lu.solve(np.vstack([np.zeros((Cn, b.shape[1])), b]))
        return z[:Cn]


def _factor(A: sp.csr_array, what: str, reason: str | None = None) -> LayerFactor:
    import scipy.sparse.linalg as spla  # only the SuperLU paths need it

    R, Cn = A.shape
    A = sp.csc_array(A)
    try:
        if R == Cn:
            lu = spla.splu(A, permc_spec="COLAMD")
            kind = "square"
        elif R > Cn:
            K = sp.block_array([[sp.eye_array(R), A], [A.T, None]], format="csc")
            lu = spla.splu(K, permc_spec="COLAMD")
            kind = "lstsq"
        else:
            K = sp.block_array([[sp.eye_array(Cn), A.T], [A, None]], format="csc")
            lu = spla.splu(K, permc_spec="COLAMD")
            kind = "minnorm"
    except RuntimeError as exc:
        raise SingularSystemError(
            f"the {what} is singular ({exc}): "
            + (
                reason
                or (
                    "a layer carries a self-stress of its own, so the load does not fix the "
                    "forces (for periodic sides a characteristic runs parallel to the layers); "
                    "choose another layer vector"
                )
            )
        ) from None
    fac = LayerFactor(kind, lu, (R, Cn), None)
    if kind == "square" and R:
        try:
            op = spla.LinearOperator(
                (R, R), matvec=lu.solve, rmatvec=lambda v: lu.solve(v, trans="T"), dtype=float
            )
            inv1 = spla.onenormest(op)
            fac.condition_estimate = float(inv1 * spla.norm(A, 1))
        except Exception:  # estimate only
            fac.condition_estimate = None
        if fac.condition_estimate is not None and fac.condition_estimate > 1.0 / SINGULAR_RTOL:
            raise SingularSystemError(
                f"the {what} is numerically singular (condition estimate "
                f"{fac.condition_estimate:.3g}): "
                + (
                    reason
                    or (
                        "a layer (almost) carries a self-stress of its own, typically because a "
                        "characteristic runs parallel to the layers"
                    )
                )
            )
    return fac


def _splu_solve(
    slab: Slab, loads: list[Load], progress: Progress | None = None
) -> tuple[np.ndarray, dict]:
    blocks = _blocks(slab)
    H = slab.depth
    fac = _factor(blocks[0], "layer block")
    cond = {
        "layer_block_shape": list(blocks[0].shape),
        "solver": fac.kind,
        "condition_estimate": fac.condition_estimate,
    }
    if fac.kind == "lstsq":
        cond["note"] = (
            "the layer block has more equations than unknowns: each layer is solved by "
            "least squares (exact when the load can be carried; see the residual)"
        )
    elif fac.kind == "minnorm":
        cond["note"] = (
            "the layer block has more unknowns than equations: the forces are not unique; "
            "each layer takes the minimum-norm forces"
        )
    floor_fac = {}
    for t in range(max(0, H - slab.max_span), H):
        fb = _floor_block(slab, t)
        if fb is not None:
            dropped = slab._floor_dropped_columns
            local = dropped[
                (dropped >= t * slab.layout.n_columns) & (dropped < (t + 1) * slab.layout.n_columns)
            ]
            local = local - t * slab.layout.n_columns
            keepc = np.setdiff1d(np.arange(slab.layout.n_columns), local)
            reason = (
                FLOOR_SLIDES
                if slab.sides == "periodic"
                else "the floor only pushes along its normal and the bottom layer carries a "
                "self-stress of its own; use a rough floor"
            )
            floor_fac[t] = (
                _factor(fb[:, keepc], "bottom layer block on a smooth floor", reason),
                keepc,
            )
            if floor_fac[t][0].kind != "square":
                cond["floor"] = "the smooth-floor bottom layer is solved by least squares"
    nr = len(loads)
    F = np.stack([slab.load_array(ld).reshape(H, -1) for ld in loads])  # (nr, H, R)
    Cn = slab.layout.n_columns
    X = np.zeros((nr, H, Cn))
    growth = 0.0
    x0n = None
    step = max(1, H // 100)
    for t in range(H):
        rhs = F[:, t, :].T.copy()  # (R, nr)
        for s in range(1, slab.max_span + 1):
            if t - s >= 0:
                rhs += blocks[s] @ X[:, t - s, :].T
        if t in floor_fac:
            f, keepc = floor_fac[t]
            X[:, t, keepc] = -f.solve(rhs).T
        else:
            X[:, t, :] = -fac.solve(rhs).T
        nrm = float(np.max(np.abs(X[:, t, :]))) if Cn else 0.0
        if x0n is None and nrm > 0:
            x0n = nrm
        if x0n:
            growth = max(growth, nrm / x0n)
        if progress is not None and (t % step == 0 or t == H - 1):
            progress("sweep", (t + 1) / H)
    cond["max_growth"] = growth
    return X, cond


# --------------------------------------------------------------------- spsolve
def _spsolve(slab: Slab, loads: list[Load]) -> tuple[np.ndarray, dict]:
    t0 = time.perf_counter()
    K = slab.matrix()
    t_asm = time.perf_counter() - t0
    F = np.stack([slab.load_vector(ld) for ld in loads], axis=1)
    if K.shape[0] != K.shape[1]:
        raise SingularSystemError(
            f"the slab system is not square ({K.shape[0]} equations, {K.shape[1]} unknowns): "
            "spsolve needs a square system; use method='splu' (least squares per layer)"
        )
    import warnings

    import scipy.sparse.linalg as spla

    with warnings.catch_warnings():
        warnings.simplefilter("error", spla.MatrixRankWarning)
        try:
            x = spla.spsolve(sp.csc_array(K), -F, permc_spec="COLAMD")
        except (spla.MatrixRankWarning, RuntimeError) as exc:
            raise SingularSystemError(
                f"the slab system is singular ({exc}): a layer carries a self-stress of its "
                "own (for periodic sides a characteristic runs parallel to the layers)"
            ) from None
    x = np.asarray(x).reshape(K.shape[1], -1).T
    if not np.all(np.isfinite(x)):
        raise SingularSystemError(
            "the slab system is singular (spsolve returned non-finite values)"
        )
    full = slab.expand(x)
    return full.reshape(len(loads), slab.depth, -1), {"nnz": int(K.nnz), "assemble_s": t_asm}


# --------------------------------------------------------------------- public
def solve(
    slab: Slab,
    load: Load | Sequence[Load] | None = None,
    method: str = "auto",
    singular: str = "raise",
    progress: Progress | None = None,
    max_amplification: float | None = MAX_AMPLIFICATION,
):
    """Solve a slab under one load or several (vectorised over the loads).

    Parameters
    ----------
    slab : Slab
    load : Load or sequence of Load, optional
        Default: :meth:`Slab.point_load` with its defaults.
    method : {"auto", "fft", "splu", "spsolve"}
        ``auto`` picks ``fft`` for periodic sides and ``splu`` otherwise.
    singular : {"raise", "lstsq"}
        What to do with a singular or ill-conditioned layer block: raise
        :class:`SingularSystemError` (default) or, with the FFT solver, take the
        least-squares (pseudo-inverse) solution per wavenumber.
    progress : callable, optional
        ``progress(stage, fraction)`` during long sweeps.
    max_amplification : float or None
        Refuse (FFT solver) a slab whose layer transfer amplifies some wavenumber by more
        than this over its depth; ``None`` solves anyway (the conditioning is reported).

    Returns
    -------
    SlabResponse or list of SlabResponse
        One response per load (a list when a sequence was given).
    """
    from granstress.transmission.response import SlabResponse

    if method not in METHODS:
        raise InputError("method", f"must be one of {', '.join(METHODS)}")
    if singular not in ("raise", "lstsq"):
        raise InputError("singular", "must be 'raise' or 'lstsq'")
    loads, one = _loads(slab, load)
    if method == "auto":
        method = "fft" if slab.sides == "periodic" else "splu"
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    if method == "fft":
        fl = fourier_layers(slab, singular, max_amplification)
        t1 = time.perf_counter()
        timings["factorize"] = t1 - t0
        Y = _fft_sweep(slab, loads, fl, progress=progress)
        t2 = time.perf_counter()
        timings["sweep"] = t2 - t1
        X = _fft_expand_all(slab, loads, fl, Y)
        del Y
        timings["expand"] = time.perf_counter() - t2
        cond = dict(fl.conditioning)
    elif method == "splu":
        X, cond = _splu_solve(slab, loads, progress)
        timings["factorize_and_sweep"] = time.perf_counter() - t0
    else:
        X, cond = _spsolve(slab, loads)
        timings["assemble"] = cond.pop("assemble_s")
        timings["spsolve"] = time.perf_counter() - t0 - timings["assemble"]
    t3 = time.perf_counter()
    F = np.stack([slab.load_array(ld).reshape(slab.depth, -1) for ld in loads])
    res = residual(slab, X, F)
    timings["residual"] = time.perf_counter() - t3
    timings["solve_total"] = time.perf_counter() - t0
    out = [
        SlabResponse(slab, ld, X[k], float(res[k]), method, cond, dict(timings))
        for k, ld in enumerate(loads)
    ]
    return out[0] if one else out


def stream(
    slab: Slab,
    load: Load | None = None,
    depths: Sequence[int] | None = None,
    n_depths: int = 16,
    singular: str = "raise",
    progress: Progress | None = None,
    max_amplification: float | None = MAX_AMPLIFICATION,
):
    """Streaming FFT solve: memory grows with the width only.

    Only the transmitted-force profiles at chosen depths are kept (and the contact
    forces of those layers), plus the total force crossing every cut. The residual is
    evaluated on the kept layers (each with the layers above it that it couples to).

    Parameters
    ----------
    slab : Slab
        A slab with periodic sides.
    load : Load, optional
        Default: the default point load.
    depths : sequence of int, optional
        Layers (from the top) whose cut below is recorded; default ``n_depths`` layers
        evenly spread from the load down to the bottom.
    n_depths : int
        Number of default depths.
    singular : {"raise", "lstsq"}
    progress : callable, optional
    max_amplification : float or None
        As in :func:`solve`.

    Returns
    -------
    StreamResponse
    """
    from granstress.transmission.response import StreamResponse

    loads, _ = _loads(slab, load)
    if len(loads) != 1:
        raise InputError("load", "streaming solves one load at a time")
    H = slab.depth
    if depths is None:
        depths = np.unique(np.linspace(0, H - 1, min(n_depths, H)).round().astype(int))
    depths = np.unique(np.asarray(depths, dtype=int))
    if depths.size and (depths.min() < 0 or depths.max() >= H):
        raise InputError("depths", f"must be layers in 0..{H - 1}")
    t0 = time.perf_counter()
    fl = fourier_layers(slab, singular, max_amplification)
    timings = {"factorize": time.perf_counter() - t0}
    smx = slab.max_span
    # a cut below t is crossed by contacts of layers t - s_max + 1 .. t; the residual of
    # a layer needs the layers up to s_max above it
    need = sorted({int(t - k) for t in depths for k in range(2 * smx + 1) if t - k >= 0})
    need_arr = np.array(need, dtype=int)
    want_states = {t - 1 for t in need if t >= 1}
    windows: dict[int, list[np.ndarray]] = {}

    def on_layer(t: int, window: list[np.ndarray]) -> None:
        if t in want_states:
            windows[t] = [w.copy() for w in window]

    t1 = time.perf_counter()
    _fft_sweep(slab, loads, fl, progress=progress, on_layer=on_layer)
    timings["sweep"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    _, qg = _qgrid(slab.width)
    Fh = _rhs_hat(slab, loads, qg)
    X = np.zeros((len(need_arr), slab.layout.n_columns))
    for i, t in enumerate(need_arr):
        t = int(t)

        def state(u: int, t: int = t) -> np.ndarray:
            return windows[t - 1][-(t - u)]

        X[i] = _expand_layers(slab, fl, Fh, state, np.array([t]))[0, 0]
    timings["expand"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    F_need = slab.load_array(loads[0], need_arr) if len(need_arr) else None
    res = _partial_residual(slab, need_arr, X, F_need, depths, smx)
    timings["residual"] = time.perf_counter() - t3
    # force crossing every cut = load on the layers above it (force balance), a check
    F_layers = np.zeros((H, slab.dimension))
    for u in loads[0].uniform:
        f = np.asarray(u.force) * len(u.grains) * slab.n_cells_layer
        F_layers[slice(None) if u.layers is None else list(u.layers)] += f
    for p in loads[0].points:
        F_layers[p.layer] += np.asarray(p.force)
    total = np.cumsum(F_layers, axis=0)
    timings["solve_total"] = time.perf_counter() - t0
    return StreamResponse(
        slab, loads[0], need_arr, X, depths, total, res, dict(fl.conditioning), timings
    )


def _partial_residual(
    slab: Slab, layers: np.ndarray, X: np.ndarray, F: np.ndarray | None, check: np.ndarray, smx: int
) -> float:
    """max |residual| of the layers in ``check`` whose coupled layers are all known
    (``F`` holds the loads of ``layers``)."""
    if F is None:
        return 0.0
    blocks = _blocks(slab)
    pos = {int(t): i for i, t in enumerate(layers)}
    H = slab.depth
    worst = 0.0
    for t in check:
        t = int(t)
        if any(t - s >= 0 and (t - s) not in pos for s in range(smx + 1)):
            continue
        fb = _floor_block(slab, t)
        r = (fb if fb is not None else blocks[0]) @ X[pos[t]] + F[pos[t]].reshape(-1)
        for s in range(1, smx + 1):
            if t - s >= 0:
                r += blocks[s] @ X[pos[t - s]]
        worst = max(worst, float(np.max(np.abs(r))) if r.size else 0.0)
    del H
    return worst


@dataclass(frozen=True)
class LayerChoice:
    """Outcome of :func:`stable_layer`.

    Attributes
    ----------
    layer : tuple of int
        The chosen layer vector (lattice coordinates).
    transfer_radius : float
        Largest |eigenvalue| of the layer transfer over the sampled wavenumbers
        (1 means no mode grows with depth).
    candidates : list of dict
        Every layer vector tried, with its transfer radius (inf when its layer block
        is singular) and ``steepness``, the smallest |sin| of the angle between a ray
        of the law and the layer.
    """

    layer: tuple[int, ...]
    transfer_radius: float
    candidates: list

    @property
    def stable(self) -> bool:
        """No mode grows with depth (radius within 1e-6 of 1 or below)."""
        return self.transfer_radius <= 1.0 + STABLE_RADIUS_TOL


#: Transfer radii up to 1 + this count as neutral (no growth with depth).
STABLE_RADIUS_TOL = 1e-6


def stable_layer(array, max_index: int = 3, width: int = 64) -> LayerChoice:
    """Choose the 2D layer vector whose top-loaded slab is best conditioned.

    Tries every primitive layer vector ``(I, J)`` with ``|I|, |J| <= max_index`` (one
    of each pair of opposite vectors), measures the spectral radius of the layer
    transfer of a periodic slab ``width`` cells wide (all its wavenumbers), and
    picks, among the neutral ones (radius 1: no mode grows with depth), the one whose
    rays cross the layers most steeply (largest smallest ``|sin|`` of the angle between
    a ray and the layer; ties go to the smaller indices). When no candidate is
    neutral the smallest radius wins, and :attr:`LayerChoice.stable` is False.

    Parameters
    ----------
    array : PeriodicArray
        A 2D array.
    max_index : int
        Largest |I|, |J| tried.
    width : int
        Cells along the layer in the test slab (its wavenumber sampling).

    Returns
    -------
    LayerChoice
    """
    from granstress.transmission.slab import build_slab

    if array.dimension != 2:
        raise InputError("layer", "automatic layer choice is implemented for 2D arrays")
    if max_index < 1:
        raise InputError("max_index", "must be at least 1")
    cands = []
    for i in range(0, max_index + 1):
        for j in range(-max_index, max_index + 1):
            if (i == 0 and j <= 0) or math.gcd(i, j) != 1:
                continue
            cands.append((i, j))
    cands.sort(key=lambda v: (abs(v[0]) + abs(v[1]), -v[0], -v[1]))
    from granstress.periodic.analysis import analyze

    rays = analyze(array).rays
    tried = []
    for v in cands:
        slab = build_slab(array, width, 2, layer=v)
        try:
            fl = fourier_layers(slab, singular="raise", max_amplification=None)
            rad = float(fl.conditioning["transfer_radius"])
        except SingularSystemError:
            rad = float("inf")
        L = np.asarray(v, dtype=float) @ array.lattice
        L /= np.linalg.norm(L)
        steep = min((abs(L[0] * t[1] - L[1] * t[0]) for t in rays), default=1.0)
        tried.append({"layer": list(v), "transfer_radius": rad, "steepness": float(steep)})
    radii = [t["transfer_radius"] for t in tried]
    neutral = [k for k, r in enumerate(radii) if r <= 1 + STABLE_RADIUS_TOL]
    if neutral:
        # among neutral slabs prefer rays that cross the layers steeply: a ray at a
        # grazing angle to the layers spreads into a fan (strong lattice dispersion)
        best = max(neutral, key=lambda k: (round(tried[k]["steepness"], 6), -k))
    else:
        best = int(np.argmin(radii))
    return LayerChoice(tuple(cands[best]), tried[best]["transfer_radius"], tried)
