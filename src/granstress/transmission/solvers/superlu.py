"""The SuperLU layer sweep (any sides).

The layer block ``A`` (a W-sized banded, for periodic sides wrap-around, sparse
matrix) is factorised once with SuperLU (COLAMD ordering) and the layers are swept with
that factor, all right-hand sides at once. Non-square layer blocks (walls, free sides)
are solved layer by layer in the least-squares (more equations) or minimum-norm (more
unknowns) sense through an augmented symmetric system, and the conditioning says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import SingularSystemError
from granstress.transmission.loads import Load
from granstress.transmission.slab import Slab
from granstress.transmission.solvers.common import (
    FLOOR_SLIDES,
    SINGULAR_RTOL,
    Progress,
    blocks,
    floor_block,
)

__all__ = ["LayerFactor", "factor_layer", "solve_splu"]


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


def factor_layer(A: sp.csr_array, what: str, reason: str | None = None) -> LayerFactor:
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


def _block_note(kind: str) -> str | None:
    if kind == "lstsq":
        return (
            "the layer block has more equations than unknowns: each layer is solved by "
            "least squares (exact when the load can be carried; see the residual)"
        )
    if kind == "minnorm":
        return (
            "the layer block has more unknowns than equations: the forces are not unique; "
            "each layer takes the minimum-norm forces"
        )
    return None


def _floor_factors(slab: Slab, cond: dict) -> dict[int, tuple[LayerFactor, np.ndarray]]:
    """Factors of the smooth-floor bottom layer blocks and their kept columns, by layer."""
    H = slab.depth
    Cn = slab.layout.n_columns
    out = {}
    for t in range(max(0, H - slab.max_span), H):
        fb = floor_block(slab, t)
        if fb is None:
            continue
        dropped = slab.floor_dropped_columns
        local = dropped[(dropped >= t * Cn) & (dropped < (t + 1) * Cn)] - t * Cn
        keepc = np.setdiff1d(np.arange(Cn), local)
        reason = (
            FLOOR_SLIDES
            if slab.sides == "periodic"
            else "the floor only pushes along its normal and the bottom layer carries a "
            "self-stress of its own; use a rough floor"
        )
        out[t] = (
            factor_layer(fb[:, keepc], "bottom layer block on a smooth floor", reason),
            keepc,
        )
        if out[t][0].kind != "square":
            cond["floor"] = "the smooth-floor bottom layer is solved by least squares"
    return out


def solve_splu(
    slab: Slab, loads: list[Load], progress: Progress | None = None
) -> tuple[np.ndarray, dict]:
    """Contact unknowns of every layer for every load by the SuperLU layer sweep.

    Returns
    -------
    X : ndarray, shape (n_loads, H, n_columns)
    conditioning : dict
        ``layer_block_shape``, ``solver`` (the factor kind), ``condition_estimate``,
        ``max_growth`` and notes on non-square blocks and the floor.

    Raises
    ------
    SingularSystemError
        When a layer block is (numerically) singular.
    """
    blk = blocks(slab)
    H = slab.depth
    fac = factor_layer(blk[0], "layer block")
    cond = {
        "layer_block_shape": list(blk[0].shape),
        "solver": fac.kind,
        "condition_estimate": fac.condition_estimate,
    }
    note = _block_note(fac.kind)
    if note is not None:
        cond["note"] = note
    floor_fac = _floor_factors(slab, cond)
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
                rhs += blk[s] @ X[:, t - s, :].T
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
