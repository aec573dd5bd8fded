"""The FFT layer solver of periodic slabs.

The layer block ``A`` is block-circulant along the periodic direction(s): a real FFT
block-diagonalises it into one small ``E x U`` system per wavenumber ``q`` (E
equations and U unknowns per cell). Each symbol ``A(q)`` is inverted once; the sweep
down the layers carries only the components of the contacts that reach the next layer
(``y_t``, a few per cell) with the transfer matrices ``T_s(q) = -A(q)^{-1} B_s(q)``,
vectorised over wavenumbers and right-hand sides. The whole solution is then rebuilt in
one vectorised step and one inverse FFT. Cost ``O(N (log W + U^2))``, memory ``O(N)``
(``O(W)`` when streaming).

Conditioning. The singular values of every symbol ``A(q)`` decide whether the layer
block is singular (a self-stress lives inside a layer: typically a characteristic runs
parallel to the layers) and estimate its condition number; the spectral radius of the
layer transfer at every ``q`` above one means the response of some wavenumber grows
from layer to layer and the slab is ill-conditioned by ``radius**H``. Both raise
:class:`~granstress.core.errors.SingularSystemError` with the reason in words, unless
``singular="lstsq"`` asks for a least-squares solution.

The per-slab :class:`FourierLayers` are cached here, keyed weakly by the slab.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import InputError, SingularSystemError
from granstress.transmission.loads import Load
from granstress.transmission.slab import CellPattern, Slab
from granstress.transmission.solvers.common import (
    FLOOR_SLIDES,
    MAX_AMPLIFICATION,
    SINGULAR_RTOL,
    Progress,
)

__all__ = [
    "FourierLayers",
    "fourier_layers",
    "layer_symbols",
    "qgrid",
    "singular_reason",
    "solve_fft",
    "stream_fft",
]

_FOURIER: weakref.WeakKeyDictionary[Slab, dict[tuple, FourierLayers]] = weakref.WeakKeyDictionary()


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


def qgrid(width: tuple[int, ...]) -> tuple[tuple[int, ...], np.ndarray]:
    """Integer wavenumbers of the rfftn grid, shape (nq, n_lat), and its shape."""
    axes = [np.fft.fftfreq(w, 1.0 / w) for w in width[:-1]]
    axes.append(np.arange(width[-1] // 2 + 1, dtype=float))
    qshape = tuple(len(a) for a in axes)
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(width))
    return qshape, grid


def layer_symbols(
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
    """Symbols, inverses and transfer matrices of a periodic slab (cached per slab).

    Parameters
    ----------
    slab : Slab
        A slab with periodic sides.
    singular : {"raise", "lstsq"}
        Raise on a singular or ill-conditioned slab, or take the pseudo-inverse.
    max_amplification : float or None
        Largest accepted amplification of the layer transfer over the depth.

    Returns
    -------
    FourierLayers

    Raises
    ------
    InputError
        For a slab whose sides are not periodic.
    SingularSystemError
        When the layer block is singular or the transfer amplifies beyond
        ``max_amplification`` over the depth and ``singular == "raise"``.
    """
    key = (singular, max_amplification)
    cache = _FOURIER.setdefault(slab, {})
    if key in cache:
        return cache[key]
    if slab.sides != "periodic":
        raise InputError("method", "the FFT solver needs periodic sides")
    E, U = slab.rows_per_cell, slab.cell.n_unknowns
    qshape, qg = qgrid(slab.width)
    syms = layer_symbols(slab.pattern, qg, slab.width, E, U, slab.max_span)
    cond, singular_block = _block_conditioning(slab, syms[0], qg, singular)
    if singular_block:
        G = -_pinv_batch(syms[0], SINGULAR_RTOL)
    else:
        G = -np.linalg.inv(syms[0])
    # columns reaching lower layers
    D = np.unique(slab.pattern.col[slab.pattern.dep > 0])
    TU = [G @ syms[s][:, :, D] for s in range(1, slab.max_span + 1)]
    TD = [t[:, D, :] for t in TU]
    if len(D) and slab.max_span:
        cond.update(_transfer_radius(slab, TD, qg))
        limit = np.inf if max_amplification is None else max_amplification
        if cond["amplification"] > limit and not singular_block:
            why = _ill_conditioned(slab, qg, cond)
            cond["ill_conditioned"] = why
            if singular == "raise":
                raise SingularSystemError(why)
    fl = FourierLayers(qshape, syms[0], G, D, TD, TU, cond)
    if slab.floor == "smooth":
        _floor_fourier(slab, fl, qg, syms, singular)
    cache[key] = fl
    return fl


def _block_conditioning(
    slab: Slab, A: np.ndarray, qg: np.ndarray, singular: str
) -> tuple[dict, bool]:
    """Singular values of the symbols ``A(q)`` (nq, E, U): conditioning entries and
    whether the layer block is singular (raises when ``singular == "raise"``)."""
    E, U = A.shape[1:]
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
        why = singular_reason(slab, qg[iq], rel[iq], E, U)
        cond["singular"] = why
        if singular == "raise":
            raise SingularSystemError(why)
    return cond, bool(singular_block)


def _transfer_radius(slab: Slab, TD: list[np.ndarray], qg: np.ndarray) -> dict:
    """Spectral radius of the layer transfer (companion matrix for spans > 1) at every
    wavenumber: the largest, where it is reached and the amplification over the depth."""
    nD = TD[0].shape[1]
    smx = slab.max_span
    comp = np.zeros((len(qg), nD * smx, nD * smx), dtype=complex)
    for s in range(smx):
        comp[:, :nD, s * nD : (s + 1) * nD] = TD[s]
    if smx > 1:
        comp[:, nD:, : nD * (smx - 1)] = np.eye(nD * (smx - 1))
    rad = np.max(np.abs(np.linalg.eigvals(comp)), axis=1)
    jq = int(np.argmax(rad))
    rho = float(rad[jq])
    amp = float(np.exp(min(700.0, slab.depth * np.log(max(rho, 1e-300)))))
    return {
        "transfer_radius": rho,
        "transfer_radius_wavenumber": qg[jq].astype(int).tolist(),
        "amplification": amp,
    }


def _ill_conditioned(slab: Slab, qg: np.ndarray, cond: dict) -> str:
    q = np.asarray(cond["transfer_radius_wavenumber"], dtype=float)
    rho, amp = cond["transfer_radius"], cond["amplification"]
    return (
        f"the slab is ill-conditioned: the layer transfer amplifies wavenumber "
        f"{_qtext(slab, q)} by {rho:.4g} per layer, {amp:.3g} over "
        f"{slab.depth} layers (downward propagation is unstable there: the array "
        "has no real characteristic for that wavelength or an unstable one); "
        "use fewer layers"
    )


def _qtext(slab: Slab, q: np.ndarray) -> str:
    parts = [f"{int(v)}/{w}" for v, w in zip(q, slab.width, strict=True)]
    lam = [f"{w / abs(v):.4g}" if v else "inf" for v, w in zip(q, slab.width, strict=True)]
    return f"q = ({', '.join(parts)}) (wavelength {', '.join(lam)} cells)"


def singular_reason(
    slab: Slab, q: np.ndarray, rel: float, E: int, U: int, where: str | None = None
) -> str:
    """Why the layer block of a slab is singular, in words.

    Parameters
    ----------
    slab : Slab
    q : ndarray of int, shape (d - 1,)
        The wavenumber where it is singular.
    rel : float
        Smallest relative singular value there.
    E, U : int
        Equations and unknowns per cell.
    where : str, optional
        How to name the wavenumber (default ``q = (i/W) (wavelength ...)``).
    """
    if E != U:
        return (
            f"the layer block is not square ({E} equations, {U} unknowns per cell): "
            "the array is not at minimal coordination"
        )
    where = _qtext(slab, q) if where is None else where
    head = f"the layer block is singular at {where} (relative singular value {rel:.2g})"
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
    fpat = slab.floor_pattern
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
    Ab = layer_symbols(p, qg, slab.width, slab.rows_per_cell, U, 0)[0]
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
            v = slab.uniform_rows(u) * n
            if u.layers is None:
                uni[:, :, k] += v
            else:
                for t in u.layers:
                    uni[int(t), :, k] += v
        for p in ld.points:
            t, flat, rows, vals = slab.point_rows(p)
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
    _, qg = qgrid(slab.width)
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
    qshape, qg = qgrid(slab.width)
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
    _, qg = qgrid(slab.width)
    Fh = _rhs_hat(slab, loads, qg)
    H = slab.depth
    out = np.empty((len(loads), H, slab.layout.n_columns))
    qshape, _ = qgrid(slab.width)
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


# --------------------------------------------------------------------- entry points
def solve_fft(
    slab: Slab,
    loads: list[Load],
    singular: str,
    max_amplification: float | None,
    progress: Progress | None = None,
) -> tuple[np.ndarray, dict, dict[str, float]]:
    """Contact unknowns of every layer for every load by the FFT sweep.

    Returns
    -------
    X : ndarray, shape (n_loads, H, n_columns)
    conditioning : dict
    timings : dict of str to float
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    fl = fourier_layers(slab, singular, max_amplification)
    t1 = time.perf_counter()
    timings["factorize"] = t1 - t0
    Y = _fft_sweep(slab, loads, fl, progress=progress)
    t2 = time.perf_counter()
    timings["sweep"] = t2 - t1
    X = _fft_expand_all(slab, loads, fl, Y)
    del Y
    timings["expand"] = time.perf_counter() - t2
    return X, dict(fl.conditioning), timings


def _needed_layers(depths: np.ndarray, smx: int) -> list[int]:
    """Layers whose unknowns a streamed solve keeps: a cut below t is crossed by
    contacts of layers t - s_max + 1 .. t, and the residual of a layer needs the layers
    up to s_max above it."""
    return sorted({int(t - k) for t in depths for k in range(2 * smx + 1) if t - k >= 0})


def stream_fft(
    slab: Slab,
    load: Load,
    depths: np.ndarray,
    singular: str,
    max_amplification: float | None,
    progress: Progress | None = None,
) -> tuple[np.ndarray, np.ndarray, dict, dict[str, float]]:
    """Streaming FFT sweep keeping only the layers that the cuts below ``depths`` need.

    Returns
    -------
    layers : ndarray of int
        Kept layers.
    X : ndarray, shape (len(layers), n_columns)
        Their contact unknowns.
    conditioning : dict
    timings : dict of str to float
    """
    t0 = time.perf_counter()
    fl = fourier_layers(slab, singular, max_amplification)
    timings = {"factorize": time.perf_counter() - t0}
    need = np.array(_needed_layers(depths, slab.max_span), dtype=int)
    want_states = {int(t) - 1 for t in need if t >= 1}
    windows: dict[int, list[np.ndarray]] = {}

    def on_layer(t: int, window: list[np.ndarray]) -> None:
        if t in want_states:
            windows[t] = [w.copy() for w in window]

    t1 = time.perf_counter()
    _fft_sweep(slab, [load], fl, progress=progress, on_layer=on_layer)
    timings["sweep"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    _, qg = qgrid(slab.width)
    Fh = _rhs_hat(slab, [load], qg)
    X = np.zeros((len(need), slab.layout.n_columns))
    for i, t in enumerate(need):
        t = int(t)

        def state(u: int, t: int = t) -> np.ndarray:
            return windows[t - 1][-(t - u)]

        X[i] = _expand_layers(slab, fl, Fh, state, np.array([t]))[0, 0]
    timings["expand"] = time.perf_counter() - t2
    return need, X, dict(fl.conditioning), timings
