"""The measured baseline: the whole sparse slab system with
:func:`scipy.sparse.linalg.spsolve` (COLAMD ordering)."""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import SingularSystemError
from granstress.transmission.loads import Load
from granstress.transmission.slab import Slab

__all__ = ["solve_spsolve"]


def solve_spsolve(slab: Slab, loads: list[Load]) -> tuple[np.ndarray, dict]:
    """Contact unknowns of every layer for every load from the whole sparse system.

    Returns
    -------
    X : ndarray, shape (n_loads, H, n_columns)
    info : dict
        ``nnz`` of the matrix and ``assemble_s``, the seconds spent assembling it.

    Raises
    ------
    SingularSystemError
        When the system is not square or singular.
    """
    t0 = time.perf_counter()
    K = slab.matrix()
    t_asm = time.perf_counter() - t0
    F = np.stack([slab.load_vector(ld) for ld in loads], axis=1)
    if K.shape[0] != K.shape[1]:
        raise SingularSystemError(
            f"the slab system is not square ({K.shape[0]} equations, {K.shape[1]} unknowns): "
            "spsolve needs a square system; use method='splu' (least squares per layer)"
        )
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
