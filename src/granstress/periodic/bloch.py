"""Rigidity of the periodic tiling: E(k) over a Brillouin-zone grid.

An array that is rigid in its periodic box (no zero mode of E(0) beyond the d
rigid translations) need not be rigid as an infinite periodic tiling: a
displacement field modulated by ``exp(i k.R)`` with k away from 0 may cost nothing
(Dennis, Hagh and Corwin, arXiv 2201.02456). Such a *Bloch zero mode* lives in a
supercell whose reciprocal lattice contains k, so it is a zero mode of E(0) of
that supercell.

Which singular values
---------------------
``E(k)`` (``equations x unknowns``, :mod:`granstress.periodic.equilibrium`) maps
contact forces to the net force and torque on every grain. Its conjugate
transpose ``E(k)^H`` is the compatibility matrix: it maps grain displacements and
rotations (with the Bloch phase) to the relative motion at every contact along the
unknowns. A *zero mode* (floppy mode, mechanism) is a displacement field that moves
no contact: a vector of the null space of ``E(k)^H``, the left null space of
``E(k)``. The right null space of ``E(k)`` holds the Bloch self-stresses instead,
which are not floppy modes. So the rigidity of the tiling is measured by the
smallest singular value *on the displacement side*,

    s_min(k) = sqrt(lambda_min(E(k) E(k)^H)),

which is the smallest of the m = equations singular values of E(k), counting
``m - n`` exact zeros when E(k) has fewer columns n than rows (hypostatic cells).
``E(k) E(k)^H`` is the Bloch stiffness matrix of the array with unit contact
stiffness. At k = 0 the d rigid translations are always zero modes; they are
dropped there (the value reported at k = 0 is the (d+1)-th smallest), so a
positive ``s_min(0)`` means rigid in the box. Near k = 0 the acoustic branch makes
``s_min(k)`` of order ``|k|``; on an ``N^d`` grid the points closest to 0 are at
``|k| ~ 2 pi / (N a)``.

Every point with a singular value at or below ``tolerance = BLOCH_RTOL * max(s_max,
1)`` (s_max the largest singular value of E(0), the rule of
:func:`granstress.core.linalg.decide_rank`) counts as a zero mode; the scan reports
the gap around that threshold (largest value counted as zero, smallest counted as
non-zero, over the whole grid).

Methods
-------
Small cells (at most ``DENSE_LIMIT`` unknowns, or ``solver="dense"``): a dense SVD of
E(k). Large cells: ``H = E E^H`` is sparse Hermitian (m x m); the few eigenvalues
closest to 0 come from shift-invert Lanczos (one sparse LU of ``H + tau I`` with a
symmetric minimum-degree ordering, ``tau = tolerance^2``), and the singular values are then
recomputed as those of ``E^H V`` on the Lanczos vectors V (Rayleigh-Ritz on E^H
itself), so that their accuracy is round-off times s_max instead of its square root.
Time reversal, ``E(-k) = conj(E(k))``, halves the work: ``s(k) = s(-k)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import AnalysisError, InputError
from granstress.core.estimates import Estimate, check_fits
from granstress.model.array import PeriodicArray
from granstress.model.inputs import as_array
from granstress.periodic.equilibrium import DENSE_LIMIT, EquilibriumOperator

__all__ = [
    "BLOCH_RTOL",
    "BlochLine",
    "BlochScan",
    "bloch_line",
    "bloch_scan",
    "bloch_scan_estimate",
    "check_bloch_scan",
    "displacement_singular_values",
]

#: Relative tolerance under which a singular value of E(k) counts as a zero mode.
BLOCH_RTOL = 1e-8

#: Smallest singular values computed at every wavevector (more at k = 0, where the d
#: translations come on top).
N_VALUES = 4

#: Largest grid size N accepted (N^d points).
MAX_GRID = 64


@dataclass(frozen=True)
class BlochScan:
    """Smallest singular values of E(k) over an ``N^d`` Brillouin-zone grid.

    Attributes
    ----------
    grid : int
        N, points per reciprocal direction.
    dimension : int
        d.
    fractional : ndarray, shape (P, d)
        Wavevectors in reciprocal-lattice coordinates, ``k = fractional @ B`` with
        ``B = 2 pi inv(lattice)^T``; each component is ``j/N`` for
        ``j = -floor(N/2) .. N - 1 - floor(N/2)``, in C order (last index fastest).
    wavevectors : ndarray, shape (P, d)
        Cartesian k of every point.
    singular_values : ndarray, shape (P, n_values)
        The smallest displacement-side singular values at every point, ascending
        (at k = 0, after dropping the d translations).
    zero_modes : ndarray of int, shape (P,)
        Singular values at or below ``tolerance`` at every point (a lower bound when
        all ``n_values`` computed values are below it).
    tolerance : float
        ``rtol * max(s_max, 1)``.
    rtol : float
        The relative tolerance (``BLOCH_RTOL`` by default).
    s_max : float
        Largest singular value of E(0).
    solver : str
        ``"dense"`` or ``"sparse"``.
    counting_zero_modes : int
        ``max(equations - unknowns, 0)``: zero modes that counting alone forces at
        every k != 0 (E(k) has fewer columns than rows). A frictionless sphere
        packing with the fixed-box isostatic count ``d(N - 1) + 1`` of contacts has
        ``d - 1`` of them: first-order rigidity of the tiling needs ``d N`` contacts.
    """

    grid: int
    dimension: int
    fractional: np.ndarray
    wavevectors: np.ndarray
    singular_values: np.ndarray
    zero_modes: np.ndarray
    tolerance: float
    rtol: float
    s_max: float
    solver: str
    counting_zero_modes: int = 0

    @property
    def smallest(self) -> np.ndarray:
        """s_min(k) at every point, shape (P,)."""
        return self.singular_values[:, 0]

    @property
    def at_zero(self) -> int:
        """Index of k = 0 in the grid."""
        return int(np.flatnonzero(~np.any(self.fractional, axis=1))[0])

    @property
    def away(self) -> np.ndarray:
        """Mask of the points with k != 0."""
        return np.any(self.fractional, axis=1)

    @property
    def flagged(self) -> np.ndarray:
        """Indices of the points k != 0 with a Bloch zero mode."""
        return np.flatnonzero(self.away & (self.zero_modes > 0))

    @property
    def beyond_counting(self) -> np.ndarray:
        """Indices of the points k != 0 with more zero modes than counting forces."""
        return np.flatnonzero(self.away & (self.zero_modes > self.counting_zero_modes))

    @property
    def min_beyond_counting(self) -> float | None:
        """Smallest singular value above the counting zeros over k != 0 (None if not computed)."""
        c = self.counting_zero_modes
        if c >= self.singular_values.shape[1] or not np.any(self.away):
            return None
        v = self.singular_values[self.away, c]
        return float(np.min(v)) if np.all(np.isfinite(v)) else None

    @property
    def rigid_in_box(self) -> bool:
        """No zero mode of E(0) beyond the translations."""
        return bool(self.zero_modes[self.at_zero] == 0)

    @property
    def rigid_tiling(self) -> bool:
        """No zero mode anywhere on the grid (k = 0 beyond translations included)."""
        return bool(not np.any(self.zero_modes > 0))

    @property
    def min_away(self) -> float:
        """Smallest s_min(k) over the points k != 0 (inf on a 1-point grid)."""
        m = self.away
        return float(np.min(self.smallest[m])) if np.any(m) else float("inf")

    @property
    def min_away_index(self) -> int | None:
        """Index of the point k != 0 where :attr:`min_away` is reached."""
        m = np.flatnonzero(self.away)
        return int(m[np.argmin(self.smallest[m])]) if m.size else None

    @property
    def largest_dropped(self) -> float | None:
        """Largest singular value counted as zero, over the grid (None if none)."""
        s = self.singular_values
        z = s[s <= self.tolerance]
        return float(np.max(z)) if z.size else None

    @property
    def smallest_kept(self) -> float | None:
        """Smallest singular value counted as non-zero, over the grid (None if none)."""
        s = self.singular_values
        z = s[s > self.tolerance]
        return float(np.min(z)) if z.size else None

    @property
    def gap_ratio(self) -> float:
        """smallest_kept / largest_dropped (inf when one of them is missing or 0)."""
        k, dr = self.smallest_kept, self.largest_dropped
        if k is None or dr is None or dr == 0:
            return float("inf")
        return k / dr

    @property
    def clear(self) -> bool:
        """Whether the gap is wide (ratio above ``1/sqrt(rtol)``)."""
        return bool(self.gap_ratio > 1.0 / np.sqrt(self.rtol))

    @property
    def diagonal(self) -> np.ndarray:
        """Indices of the grid points on the body diagonal q = (t, ..., t), k != 0,
        by increasing t (where a near-floppy band of fcc cells lies)."""
        f = self.fractional
        on = self.away & np.all(np.isclose(f, f[:, :1]), axis=1)
        idx = np.flatnonzero(on)
        return idx[np.argsort(f[idx, 0])]

    def diagonal_summary(self) -> str:
        """One line: s_min(k) on the body diagonal (min, max; or that it has no point)."""
        idx = self.diagonal
        if not idx.size:
            return "no grid point with k != 0 on q = (t, ..., t)"
        v = self.smallest[idx]
        return f"{float(np.min(v)):.3g} to {float(np.max(v)):.3g} over {idx.size} point(s)"

    def image(self) -> np.ndarray:
        """s_min(k) as an array of shape (N,) * d, axes the reciprocal directions."""
        return self.smallest.reshape((self.grid,) * self.dimension)

    def to_dict(self, points: bool = True) -> dict:
        """JSON-ready form (``docs/format.md``, ``bloch_scan``).

        Parameters
        ----------
        points : bool
            Include the per-point lists (``fractional_wavevectors``,
            ``smallest_singular_values``).
        """
        r = self.gap_ratio
        i = self.min_away_index
        out = {
            "grid": self.grid,
            "points": int(len(self.fractional)),
            "solver": self.solver,
            "rtol": self.rtol,
            "tolerance": self.tolerance,
            "s_max": self.s_max,
            "rigid_in_box": self.rigid_in_box,
            "rigid_tiling": self.rigid_tiling,
            "zero_modes_at_k0": int(self.zero_modes[self.at_zero]),
            "smallest_at_k0": float(self.smallest[self.at_zero]),
            "min_singular_value": None if i is None else float(self.smallest[i]),
            "min_singular_value_at": None if i is None else self.fractional[i].tolist(),
            "flagged_points": int(len(self.flagged)),
            "counting_zero_modes": self.counting_zero_modes,
            "flagged_beyond_counting": int(len(self.beyond_counting)),
            "min_singular_value_beyond_counting": self.min_beyond_counting,
            "flagged": [
                {
                    "fractional": self.fractional[j].tolist(),
                    "wavevector": self.wavevectors[j].tolist(),
                    "zero_modes": int(self.zero_modes[j]),
                    "singular_value": float(self.smallest[j]),
                }
                for j in self.flagged
            ],
            "smallest_kept": self.smallest_kept,
            "largest_dropped": self.largest_dropped,
            "gap_ratio": None if not np.isfinite(r) else r,
            "clear": self.clear,
            "diagonal": {
                "t": self.fractional[self.diagonal, 0].tolist(),
                "smallest_singular_values": self.smallest[self.diagonal].tolist(),
            },
        }
        if points:
            out["fractional_wavevectors"] = self.fractional.tolist()
            out["smallest_singular_values"] = self.smallest.tolist()
        return out


def reciprocal(array: PeriodicArray) -> np.ndarray:
    """Reciprocal lattice vectors (rows) ``B = 2 pi inv(lattice)^T``.

    ``a_i . b_j = 2 pi delta_ij``, so ``exp(-i k.R_n) = exp(-2 pi i q.n)`` for
    ``k = q @ B``.
    """
    return 2.0 * np.pi * np.linalg.inv(array.lattice).T


def grid_points(N: int, d: int) -> np.ndarray:
    """Fractional wavevectors of the ``N^d`` grid, shape (N^d, d) (see :class:`BlochScan`)."""
    j = np.arange(N) - N // 2
    mesh = np.meshgrid(*([j] * d), indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1) / N


def _dense_values(E: np.ndarray, m: int) -> np.ndarray:
    """All m displacement-side singular values of a dense E (ascending)."""
    s = np.linalg.svd(E, compute_uv=False) if E.size else np.zeros(0)
    s = np.concatenate([s, np.zeros(max(m - len(s), 0))])
    return np.sort(s)


def _factor(H: sp.csc_array, tau: float):
    """Sparse LU of the Hermitian positive semi-definite ``H + tau I``.

    A symmetric fill-reducing ordering (minimum degree on ``A^T + A``) and no
    pivoting (the matrix is positive definite): on the 2D and 3D contact networks of
    packings this gives far less fill than the default column ordering (tens of
    times faster at 10^4 grains). An exactly singular factor (a zero mode below
    round-off of the shift) is retried with a shift 100 times larger.
    """
    from scipy.sparse.linalg import splu

    m = H.shape[0]
    eye = sp.eye_array(m, format="csc", dtype=H.dtype)
    for _ in range(4):
        try:
            return splu(
                (H + tau * eye).tocsc(),
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError:
            tau *= 100.0
    raise AnalysisError("Bloch scan: E(k) E(k)^H + tau I stays singular; use the dense solver")


def _sparse_values(E: sp.csr_array, p: int, tau: float) -> np.ndarray:
    """The p smallest displacement-side singular values of a sparse E (ascending)."""
    from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigsh

    m = E.shape[0]
    want = p
    EH = E.conj().T.tocsr()
    H = (E @ EH).tocsc()
    lu = _factor(H, tau)
    op = LinearOperator((m, m), matvec=lu.solve, dtype=H.dtype)
    # a few more than asked for, so that the ones returned are the smallest; a fixed
    # start vector makes the result reproducible
    p = min(p + max(4, p // 2), m - 2)
    v0 = np.cos(np.arange(m) * 0.7 + 0.3).astype(H.dtype)
    try:
        theta, V = eigsh(
            op, k=p, which="LM", tol=1e-8, maxiter=2000, ncv=min(m, max(2 * p + 1, 20)), v0=v0
        )
    except ArpackNoConvergence as exc:
        theta, V = exc.eigenvalues, exc.eigenvectors
        if V is None or V.shape[1] == 0:
            raise AnalysisError(
                "Bloch scan: the sparse eigensolver did not converge; use the dense solver"
            ) from None
    # The (near-)zero eigenvectors, lambda = 1/theta - tau below 100 tau, get two
    # steps of inverse iteration, which takes them from the Lanczos accuracy to
    # round-off; the others are only made orthogonal to them (inverse iteration
    # would amplify the zero-mode round-off in them by 1/tau). Then Rayleigh-Ritz
    # on E^H itself: the singular values of E^H V are accurate to round-off times
    # s_max, not its square root.
    lam = 1.0 / np.real(np.asarray(theta)) - tau
    near = lam <= 100.0 * tau
    Z, R = V[:, near], V[:, ~near]
    if Z.shape[1]:
        for _ in range(2):
            Z, _r = np.linalg.qr(lu.solve(Z))
        R = R - Z @ (Z.conj().T @ R)
    V = np.hstack([Z, np.linalg.qr(R)[0]]) if R.shape[1] else Z
    s = np.linalg.svd(EH @ V, compute_uv=False)
    return np.sort(s)[:want]


def displacement_singular_values(
    array: PeriodicArray,
    k=None,
    n_values: int = N_VALUES,
    solver: str = "auto",
    tau: float | None = None,
) -> np.ndarray:
    """The ``n_values`` smallest singular values of E(k) on the displacement side.

    Parameters
    ----------
    array : PeriodicArray
        The array.
    k : array_like of length d, optional
        Cartesian wavevector (default 0). At k = 0 the d translations are *not*
        dropped here.
    n_values : int
        How many (ascending).
    solver : {"auto", "dense", "sparse"}
        Dense SVD, or sparse shift-invert Lanczos on ``E E^H`` (``auto``: sparse above
        ``DENSE_LIMIT`` unknowns).
    tau : float, optional
        Shift of the sparse path (default ``(BLOCH_RTOL * max(b, 1))^2`` with b the
        bound ``sqrt(|E|_1 |E|_inf)`` on the largest singular value).

    Returns
    -------
    ndarray, shape (min(n_values, equations),)
    """
    op = EquilibriumOperator(array)
    m = array.n_equations
    dense = solver == "dense" or (solver == "auto" and array.n_unknowns <= DENSE_LIMIT)
    if dense or m <= n_values + 2:
        return _dense_values(op.matrix(k, sparse=False), m)[:n_values]
    E = op.matrix(k, sparse=True)
    if tau is None:
        from scipy.sparse.linalg import norm as spnorm

        bound = float(np.sqrt(spnorm(E, 1) * spnorm(E, np.inf)))
        tau = (BLOCH_RTOL * max(bound, 1.0)) ** 2
    return _sparse_values(E, n_values, tau)[:n_values]


def _canonical(j: np.ndarray, N: int) -> np.ndarray:
    """Index of the representative of every grid point under k -> -k."""
    d = j.shape[1]
    idx = np.ravel_multi_index(tuple((j % N).T), (N,) * d)
    neg = np.ravel_multi_index(tuple((-j % N).T), (N,) * d)
    return np.minimum(idx, neg), idx


#: Cost model of one wavevector of the scan: the complex dense SVD runs at about
#: _DENSE_FLOPS (16 m n min(m, n) flops, values only), the sparse path costs
#: _SPARSE_SECONDS plus _SPARSE_ENTRY_SECONDS per entry of the LU factors of E E^H,
#: whose fill over E E^H is about 0.5 log2(m) in 2D (measured 2.6, 3.9 and 5.4 on
#: jammed disk packings of 63, 252 and 1020 grains, m = 126 to 2040) and assumed to
#: grow as 0.5 m^(1/3) in 3D (nested-dissection fill). With one BLAS thread on a
#: busy machine (load average 14-16 on 2 cores) whole scans of those packings took
#: 0.5 to 2 times the estimate (64 disks, 16^2 grid: 5.0 s against 2.5 s; 252 disks,
#: 4^2: 1.3 s against 1.5 s; 1020 disks, 2^2: 1.8 s against 2.7 s).
_DENSE_FLOPS = 2e9
#: Fixed cost of a point (building E(k), the loop): 2-3 ms measured on a one-grain cell.
_POINT_SECONDS = 3e-3
#: Fixed memory of a scan (its Python objects; 0.1 to 0.2 MiB traced for one-grain cells).
_SCAN_BYTES = 2.0**19
_SPARSE_SECONDS = 0.03
_SPARSE_ENTRY_SECONDS = 4e-6


def _distinct_points(N: int, d: int) -> int:
    """Grid points computed by the scan: one of every pair k, -k."""
    j = np.rint(grid_points(N, d) * N).astype(np.int64)
    return int(np.unique(_canonical(j, N)[0]).size)


def bloch_scan_estimate(
    array: PeriodicArray, N: int, solver: str = "auto", n_values: int = N_VALUES
) -> Estimate:
    """Memory and time of :func:`bloch_scan`, before it starts.

    The scan computes one point of every pair ``k, -k`` of the ``N^d`` grid; each is
    a dense SVD of the ``m x n`` complex E(k) (memory ``3 x 16 m n`` bytes: the
    matrix, the copy LAPACK works on and its workspace) or, on the sparse path, a
    sparse LU of ``E E^H`` and a few Lanczos vectors (the LU's size from the
    pattern of ``E(0) E(0)^T`` and the fill model above). Points are computed one
    after the other, so the memory is that of one point plus the results.

    Parameters
    ----------
    array : PeriodicArray
        The array.
    N : int
        Grid points per reciprocal direction.
    solver : {"auto", "dense", "sparse"}
        As in :func:`bloch_scan`.
    n_values : int
        Singular values kept per point.

    Returns
    -------
    Estimate
    """
    d = array.dimension
    m = array.n_equations
    n = array.n_unknowns
    P = _distinct_points(int(N), d)
    dense = solver == "dense" or (solver == "auto" and n <= DENSE_LIMIT)
    if dense or m <= n_values + d + 2:
        per_bytes = 3.0 * 16.0 * m * n
        per_seconds = 16.0 * m * n * min(m, n) / _DENSE_FLOPS + _POINT_SECONDS
        how = f"dense SVDs of {m} x {n}"
    else:
        E0 = EquilibriumOperator(array).matrix(None, sparse=True)
        nnz_h = float((E0 @ E0.T).nnz)
        fill = 0.5 * math.log2(max(m, 2)) if d == 2 else 0.5 * m ** (1.0 / 3.0)
        lu = max(fill, 1.0) * nnz_h
        vectors = 2 * (n_values + d) + 20
        per_bytes = 40.0 * lu + 32.0 * nnz_h + 3.0 * 16.0 * m * vectors
        per_seconds = _SPARSE_SECONDS + _SPARSE_ENTRY_SECONDS * lu
        how = f"sparse LUs of {m} x {m} (about {lu:.3g} entries)"
    results = float(N) ** d * (n_values + 2 * d) * 8.0 * 2
    what = f"a Bloch scan of {P} wavevectors ({N}^{d} grid, {how})"
    return Estimate(what, per_bytes + results + _SCAN_BYTES, (P + 1) * per_seconds)


def check_bloch_scan(
    array: PeriodicArray,
    N: int,
    solver: str = "auto",
    n_values: int = N_VALUES,
    field: str = "bloch_scan",
) -> Estimate:
    """Refuse a Bloch scan that cannot fit or would take too long; else its estimate.

    :func:`bloch_scan` calls it first; a command calls it before its other work, so
    that a scan it would refuse is refused before an analysis of minutes.

    Parameters
    ----------
    array, N, solver, n_values
        As in :func:`bloch_scan_estimate`.
    field : str
        The field (option) named by the error.

    Returns
    -------
    Estimate
        The estimate (``estimate.slow``: worth a line on standard error).

    Raises
    ------
    InputError
        With the estimate and the memory available
        (:func:`granstress.core.estimates.check_fits`).
    """
    est = bloch_scan_estimate(array, N, solver, n_values)
    check_fits(est, field, "use a smaller grid (or the sparse solver for a large cell)")
    return est


def bloch_scan(
    array: PeriodicArray,
    N: int,
    rtol: float = BLOCH_RTOL,
    solver: str = "auto",
    n_values: int = N_VALUES,
    progress: Callable[[str, float], None] | None = None,
) -> BlochScan:
    """Smallest singular values of E(k) over an ``N^d`` Brillouin-zone grid.

    Parameters
    ----------
    array : PeriodicArray, import or jam result, or path
        The array (anything :func:`~granstress.model.inputs.as_array` accepts).
    N : int
        Grid points per reciprocal direction (1 <= N <= ``MAX_GRID``); k = 0 is always
        on the grid.
    rtol : float
        Relative tolerance of the zero-mode decision (default ``BLOCH_RTOL``).
    solver : {"auto", "dense", "sparse"}
        See :func:`displacement_singular_values`.
    n_values : int
        Singular values kept per point (at least 1).
    progress : callable, optional
        ``progress(stage, fraction)``, called after every computed wavevector
        (``"Bloch scan"``, the fraction of the distinct points done).

    Returns
    -------
    BlochScan

    Raises
    ------
    InputError
        For a grid size or tolerance out of range, or an unknown solver; a scan
        that cannot fit in the memory available or would take longer than
        :data:`~granstress.core.estimates.MAX_SECONDS` (:func:`bloch_scan_estimate`,
        checked before anything is computed).
    """
    if isinstance(N, bool) or not isinstance(N, int | np.integer) or not 1 <= N <= MAX_GRID:
        raise InputError(
            "bloch_scan", f"grid size must be an integer from 1 to {MAX_GRID}, got {N!r}"
        )
    if not 0.0 < rtol < 1.0:
        raise InputError("rtol", f"must be positive and below 1, got {rtol!r}")
    if solver not in ("auto", "dense", "sparse"):
        raise InputError("solver", f"must be auto, dense or sparse, got {solver!r}")
    n_values = max(int(n_values), 1)
    N = int(N)
    array = as_array(array)
    check_bloch_scan(array, N, solver, n_values)
    a = array
    d = a.dimension
    m = a.n_equations
    op = EquilibriumOperator(a)
    dense = solver == "dense" or (solver == "auto" and a.n_unknowns <= DENSE_LIMIT)
    if dense or m <= n_values + d + 2:
        dense = True
        s_max = float(np.linalg.norm(op.matrix(None, sparse=False), 2)) if a.n_unknowns else 0.0
    else:
        from scipy.sparse.linalg import eigsh

        E0 = op.matrix(None, sparse=True)
        H0 = (E0 @ E0.T).tocsc()
        lam = eigsh(H0, k=1, which="LA", return_eigenvectors=False, tol=1e-6)
        s_max = float(np.sqrt(max(lam[0], 0.0)))
    tol = rtol * max(s_max, 1.0)
    tau = tol**2  # shift of the sparse path: below every eigenvalue that is not a zero mode
    frac = grid_points(N, d)
    j = np.rint(frac * N).astype(np.int64)
    rep, idx = _canonical(j, N)
    B = reciprocal(a)
    kvec = frac @ B
    P = len(frac)
    distinct = int(np.unique(rep).size)
    vals = np.full((P, n_values), np.nan)
    by_index = {int(i): p for p, i in enumerate(idx)}
    done: dict[int, np.ndarray] = {}
    for p in range(P):
        r = int(rep[p])
        if r in done:
            vals[p] = done[r]
            continue
        q = by_index[r]
        at0 = not np.any(j[q])
        want = n_values + (d if at0 else 0)
        k = None if at0 else kvec[q]
        if dense:
            s = _dense_values(op.matrix(k, sparse=False), m)[:want]
        else:
            s = _sparse_values(op.matrix(k, sparse=True), want, tau)[:want]
        if at0:
            s = s[d:]
        row = np.full(n_values, np.nan)
        row[: len(s)] = s
        done[r] = row
        vals[p] = row
        if progress is not None:
            progress("Bloch scan", len(done) / distinct)
    zero = np.sum(np.nan_to_num(vals, nan=np.inf) <= tol, axis=1).astype(np.int64)
    return BlochScan(
        grid=N,
        dimension=d,
        fractional=frac,
        wavevectors=kvec,
        singular_values=vals,
        zero_modes=zero,
        tolerance=float(tol),
        rtol=float(rtol),
        s_max=s_max,
        solver="dense" if dense else "sparse",
        counting_zero_modes=max(m - a.n_unknowns, 0),
    )


@dataclass(frozen=True)
class BlochLine:
    """The smallest singular values of E(k) along a line ``q = t * direction``.

    Attributes
    ----------
    direction : ndarray, shape (d,)
        The line's direction in reciprocal-lattice coordinates (``(1, 1, 1)``:
        the body diagonal, ``k = t (b1 + b2 + b3)``).
    t : ndarray, shape (P,)
        Positions along the line, in [0, 1] (``t = 0`` is k = 0; ``t = 1`` is a
        reciprocal lattice vector, equivalent to k = 0).
    singular_values : ndarray, shape (P,)
        s_min(k) on the displacement side; at k = 0 (and at any t equivalent to it)
        the smallest after dropping the d translations.
    torque_scale : float
        Factor on the torque rows (1: the array's own E(k); ``1/n`` reproduces the
        torque rows of an ``n x n x n`` supercell, whose length scale is n times
        the cell's, so that the values are those of the supercell's E(0)).
    """

    direction: np.ndarray
    t: np.ndarray
    singular_values: np.ndarray
    torque_scale: float = 1.0

    @property
    def flatness(self) -> float:
        """max/min of s_min over the points with k != 0 (1 for a perfectly flat band)."""
        ok = (self.t % 1.0) != 0
        v = self.singular_values[ok]
        return float(np.max(v) / np.min(v)) if v.size and np.min(v) > 0 else float("inf")

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "direction": self.direction.tolist(),
            "t": self.t.tolist(),
            "smallest_singular_values": self.singular_values.tolist(),
            "torque_scale": self.torque_scale,
            "flatness": self.flatness,
        }

    def __repr__(self) -> str:
        v = self.singular_values[(self.t % 1.0) != 0]
        lo = f"{np.min(v):.3g}" if v.size else "-"
        hi = f"{np.max(v):.3g}" if v.size else "-"
        return (
            f"BlochLine(q = t*{tuple(float(x) for x in self.direction)}, {len(self.t)} points, "
            f"s_min {lo} to {hi} away from k = 0)"
        )


def bloch_line(
    array: PeriodicArray,
    direction=None,
    t=None,
    torque_scale: float = 1.0,
) -> BlochLine:
    """s_min(k) of E(k) along ``q = t * direction`` (reciprocal-lattice coordinates).

    A flat low line is a *near-floppy band*: a displacement field modulated along
    that direction that costs almost nothing at every wavelength, which a supercell
    commensurate with the line carries as a small singular value of its E(0).

    Parameters
    ----------
    array : PeriodicArray
        A cell small enough for dense SVDs (a primitive cell).
    direction : array_like of length d, optional
        Default: all ones (the body diagonal, q ~ (1, 1, 1) in 3D).
    t : array_like, optional
        Positions along the line (default 33 points from 0 to 1).
    torque_scale : float
        Factor on the torque rows (see :class:`BlochLine`).

    Returns
    -------
    BlochLine

    Raises
    ------
    InputError
        A direction of the wrong length or zero, or a non-positive torque scale.
    """
    a = array
    d = a.dimension
    direction = np.ones(d) if direction is None else np.asarray(direction, dtype=float)
    if direction.shape != (d,) or not np.all(np.isfinite(direction)) or not np.any(direction):
        raise InputError("direction", f"must be {d} finite numbers, not all zero")
    if not (np.isfinite(torque_scale) and torque_scale > 0):
        raise InputError("torque_scale", f"must be positive, got {torque_scale!r}")
    t = np.linspace(0.0, 1.0, 33) if t is None else np.asarray(t, dtype=float).ravel()
    op = EquilibriumOperator(a)
    m = a.n_equations
    scale = np.ones(m)
    scale[a.n_grains * d :] = torque_scale
    B = reciprocal(a)
    vals = np.empty(len(t))
    for i, ti in enumerate(t):
        q = ti * direction
        at0 = bool(np.allclose(q, np.rint(q), rtol=0.0, atol=1e-12))
        E = op.matrix(None if at0 else q @ B, sparse=False)
        s = _dense_values(scale[:, None] * E, m)
        vals[i] = s[d] if at0 else s[0]
    return BlochLine(direction, t, vals, float(torque_scale))
