"""The elastic closure of a slab: compliant grains in a slab cut from a periodic array.

Where the statics of a slab do not determine its contact forces (a hyperstatic array:
more contact unknowns than balance equations), the forces follow from the
displacements of compliant grains. :func:`solve_elastic` solves the stiffness system
of the same slab as the rigid closure (:func:`~granstress.transmission.slab.build_slab`:
the same layer vector, periodic sides, free top, fixed supports under the bottom
layer, the same loads) and returns a :class:`ElasticSlabResponse`, a
:class:`~granstress.transmission.slabresponse.SlabResponse` whose contact unknowns are
the elastic forces, so that rays, transmitted profiles, figures and the JSON work
unchanged.

Stiffness system
----------------
With ``E`` the slab's equilibrium matrix (:meth:`~granstress.transmission.slab.Slab.matrix`:
``E x + F = 0``, rows the balance equations of the slab's grains, columns the contact
unknowns), its transpose is the compatibility operator: ``E^T u`` is the relative
displacement of the two grains of every contact at the contact point (rotations
enter through the torque rows, in units of the array's length scale), opposite in
sign to the force convention (a force pushing the grains apart is compressive
positive). The contact law is ``x = -S E^T u`` with ``S`` block-diagonal per contact:

* a frictionless contact (one unknown along its normal): ``k_n``;
* a rough contact (the Cartesian components of its force): ``k_n n n^T + k_t (I - n n^T)``;
* a support of a smooth floor (one unknown along ``up``): ``k_n``.

Balance then reads ``K u = F`` with ``K = E S E^T``, symmetric and positive
semi-definite, on the grains' displacements (and rotations of grains with torque
equations). Support grains and wall grains have no equations: their displacement is
zero (the bottom as in the rigid closure); contacts above the top are dropped (free
top). The contact forces are ``x = -S E^T u`` and balance the load exactly
(``E x + F = -(K u - F)``, after :data:`REFINE_STEPS` steps of iterative
refinement) to the round-off of the displacements, about ``eps k max|u|``: small
for stiff slabs (``1e-15`` for the hyperstatic disks), larger for the soft slabs of
arrays at minimal coordination (``2e-9`` of the unit load on a 6 x 6 x 4 slab of
the distorted fcc array, whose largest displacement is ``2.4e6``). For a square,
non-singular ``E``
(an array at minimal coordination) ``x = -E^{-1} F`` whatever the stiffnesses: the
elastic closure then gives the rigid closure's forces.

Stiffnesses come from :func:`granstress.model.compliance.contact_stiffness` (``law``,
``file`` or unit springs, ``uniform``); ``stiffness_source`` says which.

Prestress
---------
The slab closure omits the prestress term ``-(f / r) (I - n n)`` of the periodic
analysis (:mod:`granstress.periodic.elastic`): a slab cut from a prestressed array is
not in equilibrium at its free top, so the periodic forces are no reference state of
the slab; the slab is taken stress-free before the load (``K = E S E^T``).

Zero modes: rank decision
-------------------------
The eigenvalues of ``K`` are divided by the Gershgorin bound ``max_i sum_j |K_ij|``;
a relative eigenvalue of at most :data:`ZERO_MODE_RTOL` ``= 1e-12`` is a zero mode (a
motion of the grains that no contact resists and the supports do not pin). The
eigenvalues of ``K = (E S^1/2)(E S^1/2)^T`` are the squared singular values of
``E S^1/2``, so this is a relative singular value of ``1e-6``; the eigenvalues of
true zero modes come out at round-off (``1e-16`` to ``1e-19`` relative, measured on
the floppy slabs of frictionless disks on a square lattice), four orders below it.
The tolerance is tighter than ``RANK_RTOL = 1e-8`` on purpose: the softest mode of a
slab at minimal coordination has a small relative eigenvalue that falls with the
depth, about as ``H^-4`` (measured on the triangular array of aspherical grains:
``6.2e-8``, ``4.3e-9``, ``2.8e-10`` for 10, 20 and 40 layers, independent of the
width), so slabs of such arrays deeper than about 150 layers reach the tolerance and
are refused; their forces do not depend on the stiffnesses anyway, and the rigid
closure gives them exactly. Up to :data:`DENSE_MODES_LIMIT` unknowns every
eigenvalue is computed (dense); beyond, the smallest by shift-invert Lanczos about 0 with the
sparse LU of ``K``, in growing blocks until one above the tolerance is found. The
decision (:class:`~granstress.core.linalg.RankDecision`) reports the gap (smallest
relative eigenvalue kept, largest dropped). A slab with zero modes is floppy: it is
refused with their count, never given a number from a singular solve.

Spread of the transmitted force (2D)
------------------------------------
:meth:`ElasticSlabResponse.spread` measures, below every layer, the profile of the
transmitted force component along the load (per lateral cell-width bin): its centred
width ``w = sqrt(sum p (x - x0)^2 / sum p)`` (``x0`` the lateral position of the load,
distances wrapped over the period) and its number of peaks (local maxima of at least
:data:`PEAK_RTOL` times the largest bin). An elastic medium spreads a point load in
one peak whose width grows linearly with depth (Flamant: ``w = h`` in an isotropic
half-plane); a minimal array sends it down rays (one peak per ray).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import AnalysisError, InputError
from granstress.core.linalg import RankDecision, decide_rank, smallest_eigenvalues, sparse_lu
from granstress.model.compliance import contact_stiffness
from granstress.transmission.loads import Load
from granstress.transmission.slab import Slab
from granstress.transmission.slabresponse import SlabResponse
from granstress.transmission.solvers.common import Progress, as_loads, residual

__all__ = [
    "DENSE_MODES_LIMIT",
    "PEAK_RTOL",
    "REFINE_STEPS",
    "ZERO_MODE_RTOL",
    "ElasticSlabResponse",
    "Spread",
    "slab_stiffness",
    "solve_elastic",
    "stiffness_modes",
]

#: Relative eigenvalue of the slab stiffness matrix (over its Gershgorin bound) at or
#: below which a mode is a zero mode (see the module docstring).
ZERO_MODE_RTOL = 1e-12

#: Steps of iterative refinement of the solve (``u += K^-1 (F - K u)``): the soft modes
#: of deep slabs at minimal coordination make ``K`` ill-conditioned, and each step
#: brings the force balance ``E x + F = F - K u`` back towards round-off.
REFINE_STEPS = 2

#: A local maximum of a transmitted profile counts as a peak when it carries at least
#: this share of the largest bin.
PEAK_RTOL = 0.05

#: Up to this many unknowns the zero modes come from every eigenvalue of ``K`` (dense);
#: beyond, from the smallest by shift-invert (a slab's K is banded and sparse: the
#: dense eigensolver took seconds at 400 unknowns on a loaded machine).
DENSE_MODES_LIMIT = 64

#: Smallest eigenvalues computed at a time on the sparse path of the zero-mode count.
SPARSE_MODES = 8

#: Relative accuracy of the eigenvalues on the sparse path (shift-invert Lanczos).
SPARSE_MODES_RTOL = 1e-8


# ---------------------------------------------------------------- spread
@dataclass(frozen=True)
class Spread:
    """Width and peaks of the transmitted force below the layers of a 2D slab.

    Attributes
    ----------
    layers : list of int
        Layers (from the top) above the cuts.
    depths : ndarray, shape (n,)
        Distance of every cut below the load point, along ``up``.
    widths : ndarray, shape (n,)
        Centred width of the profile of the force component along the load.
    peaks : list of int
        Local maxima of each profile carrying at least :data:`PEAK_RTOL` of its
        largest bin.
    """

    layers: list[int]
    depths: np.ndarray
    widths: np.ndarray
    peaks: list[int]

    def slope(self, first: int = 1, last: int | None = None) -> tuple[float, float]:
        """Least-squares slope of width against depth over ``layers[first:last]``
        and the relative rms residual of the straight line (NaN with fewer than 3)."""
        d = self.depths[first:last]
        w = self.widths[first:last]
        if len(d) < 3:
            return float("nan"), float("nan")
        A = np.vstack([d, np.ones_like(d)]).T
        coef, *_ = np.linalg.lstsq(A, w, rcond=None)
        rel = float(np.sqrt(np.mean((A @ coef - w) ** 2)) / np.mean(np.abs(w)))
        return float(coef[0]), rel

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``spread`` of ``respond --closure elastic --json``)."""
        H = len(self.layers)
        slope, rel = self.slope(1, max(H // 2 + 1, min(H, 4)))
        return {
            "layers": list(self.layers),
            "depths": self.depths.tolist(),
            "widths": self.widths.tolist(),
            "peaks": list(self.peaks),
            "slope": None if np.isnan(slope) else slope,
            "slope_relative_residual": None if np.isnan(rel) else rel,
            "slope_layers": "1 .. H/2",
        }


def _count_peaks(p: np.ndarray, periodic: bool) -> int:
    """Local maxima of a profile of at least PEAK_RTOL times its largest value."""
    if p.size == 0 or np.max(p) <= 0:
        return 0
    top = float(np.max(p))
    left = np.roll(p, 1) if periodic else np.concatenate([[-np.inf], p[:-1]])
    right = np.roll(p, -1) if periodic else np.concatenate([p[1:], [-np.inf]])
    # plateaus count once: strictly above the left neighbour, at least the right one
    peak = (p > left) & (p >= right) & (p >= PEAK_RTOL * top)
    return int(np.count_nonzero(peak))


# ---------------------------------------------------------------- response
@dataclass(eq=False)
class ElasticSlabResponse(SlabResponse):
    """A slab of compliant grains under one load (:func:`solve_elastic`).

    The contact unknowns ``x`` are the elastic contact forces, in the column order of
    the rigid closure; everything a :class:`SlabResponse` measures works unchanged.

    Attributes
    ----------
    displacements : ndarray, shape (H, cells per layer, rows per cell)
        Displacement of every grain (and rotation times the array's length scale for
        grains with torque equations), in the row order of the slab's equations.
    stiffness_source : str
        ``law``, ``file`` or ``uniform`` (:mod:`granstress.model.compliance`).
    zero_mode_decision : RankDecision or None
        The rank decision on the stiffness matrix (no zero modes: full rank).
    """

    displacements: np.ndarray | None = None
    stiffness_source: str = "uniform"
    zero_mode_decision: RankDecision | None = None

    closure = "elastic"

    def rescaled(self, load: Load, e: int) -> ElasticSlabResponse:
        """This response times ``2**e`` (forces and displacements), see
        :meth:`SlabResponse.rescaled`."""
        new = super().rescaled(load, e)
        new.displacements = None if self.displacements is None else np.ldexp(self.displacements, e)
        return new

    @property
    def max_displacement(self) -> float:
        """Largest displacement magnitude of a grain (translations only)."""
        if self.displacements is None or self.displacements.size == 0:
            return 0.0
        d = self.slab.dimension
        M = self.slab.cell.n_grains
        u = self.displacements[..., : M * d].reshape(-1, d)
        return float(np.max(np.linalg.norm(u, axis=1)))

    @cached_property
    def spread(self) -> Spread | None:
        """Width and peaks of the transmitted force below every layer (2D, a single
        point load), see the module docstring; ``None`` otherwise."""
        s = self.slab
        lp = self.load_point()
        if s.dimension != 2 or lp is None:
            return None
        pos, F = lp
        fn = float(np.linalg.norm(F))
        if fn == 0.0:
            return None
        along = F / fn
        p0 = self.load.single_point
        layers = np.arange(p0.layer, s.depth)
        prof = self.transmitted_profile(layers)
        e1 = s.lateral_axes[0]
        L = float(np.linalg.norm(s.layer_vectors[0]))
        x0 = float(pos @ e1)
        xc = prof.centers[:, 0]
        periodic = s.sides == "periodic"
        P = s.width[0] * L
        dx = xc - x0
        if periodic:
            dx = (dx + P / 2) % P - P / 2
        h0 = float(pos @ s.up)
        widths, peaks = [], []
        for i in range(len(layers)):
            p = prof.forces[i] @ along
            tot = float(p.sum())
            w = float(np.sqrt(max(float(p @ dx**2) / tot, 0.0))) if tot > 0 else float("nan")
            widths.append(w)
            peaks.append(_count_peaks(p, periodic))
        return Spread(
            [int(t) for t in layers], h0 - np.asarray(prof.heights), np.array(widths), peaks
        )

    def to_dict(self, predicted: bool = True) -> dict[str, Any]:
        """JSON-ready summary: that of :class:`SlabResponse` with ``closure``,
        ``stiffness_source``, ``prestress`` (false: omitted in slabs), ``zero_modes``,
        their rank decision, ``max_displacement`` and ``spread``."""
        out = super().to_dict(predicted)
        dec = self.zero_mode_decision
        out["closure"] = "elastic"
        out["stiffness_source"] = self.stiffness_source
        out["prestress"] = False
        out["zero_modes"] = 0 if dec is None else dec.size - dec.rank
        out["zero_mode_decision"] = None if dec is None else dec.to_dict()
        out["max_displacement"] = self.max_displacement
        sp_ = self.spread
        out["spread"] = None if sp_ is None else sp_.to_dict()
        return out


# ---------------------------------------------------------------- assembly
def _contact_blocks(slab: Slab) -> np.ndarray:
    """Stiffness block of every contact of the cell in its own columns, (C, d', d')
    padded to (C, d, d): ``k_n`` (frictionless) or ``k_n n n + k_t (I - n n)`` (rough)."""
    c = slab.cell
    d = slab.dimension
    k, _ = contact_stiffness(c)
    kn = np.asarray(k[:, 0], dtype=float)
    kt = np.asarray(k[:, 1], dtype=float)
    bad = ~(np.isfinite(kn) & (kn > 0)) | (c.friction & ~(np.isfinite(kt) & (kt > 0)))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"contacts[{i}].stiffness", "must be positive and finite")
    n = c.normals
    nn = n[:, :, None] * n[:, None, :]
    out = np.zeros((c.n_contacts, d, d))
    out[:, 0, 0] = kn
    rough = np.asarray(c.friction, dtype=bool)
    if rough.any():
        out[rough] = kn[rough, None, None] * nn[rough] + kt[rough, None, None] * (
            np.eye(d)[None] - nn[rough]
        )
    return out


def slab_stiffness(slab: Slab) -> tuple[sp.csr_array, sp.csr_array, str]:
    """The contact stiffness ``S`` (on the columns of ``slab.matrix()``), the
    equilibrium matrix ``E`` and the stiffness source.

    Returns
    -------
    S : scipy.sparse.csr_array, shape (unknowns, unknowns)
    E : scipy.sparse.csr_array, shape (equations, unknowns)
    source : str
    """
    blk = _contact_blocks(slab)
    _, source = contact_stiffness(slab.cell)
    lay = slab.layout
    dp = slab.cell.unknowns_per_contact[lay.contact]
    H, Cn = slab.depth, lay.n_columns
    rows, cols, vals = [], [], []
    for m in np.unique(dp):
        inst = np.flatnonzero(dp == m)
        a, b = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
        r = lay.first_col[inst][:, None, None] + a[None]
        q = lay.first_col[inst][:, None, None] + b[None]
        v = blk[lay.contact[inst]][:, :m, :m]
        rows.append(r.ravel())
        cols.append(q.ravel())
        vals.append(v.ravel())
    r1, c1, v1 = (np.concatenate(z) for z in (rows, cols, vals))
    t = np.arange(H)[:, None]
    R = (t * Cn + r1[None]).ravel()
    Q = (t * Cn + c1[None]).ravel()
    V = np.broadcast_to(v1, (H, len(v1))).copy()
    if slab.floor == "smooth":
        # a support of a smooth floor: one unknown along up, its normal stiffness
        inst_of = np.repeat(np.arange(lay.n_instances), np.diff(lay.first_col))
        comp_r = r1 - lay.first_col[inst_of[r1]]
        comp_c = c1 - lay.first_col[inst_of[c1]]
        kn = blk[lay.contact[inst_of[r1]], 0, 0]
        for tt in range(max(0, H - slab.max_span), H):
            sup = slab.support_mask(tt)[inst_of[r1]]
            diag0 = (comp_r == 0) & (comp_c == 0)
            V[tt] = np.where(sup, np.where(diag0, kn, 0.0), V[tt])
    n_all = H * Cn
    S = sp.coo_array((V.ravel(), (R, Q)), shape=(n_all, n_all)).tocsr()
    dropped = slab.floor_dropped_columns
    if len(dropped):
        keep = np.setdiff1d(np.arange(n_all), dropped)
        S = S[keep][:, keep]
    S.eliminate_zeros()
    return sp.csr_array(S), slab.matrix(), source


def _lu(K: sp.csc_array, scale: float):
    """Sparse LU of the symmetric ``K`` (symmetric mode, minimum degree on ``K + K^T``);
    an exactly singular ``K`` falls back to :func:`~granstress.core.linalg.sparse_lu`."""
    from scipy.sparse.linalg import splu

    try:
        return splu(
            K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
    except RuntimeError:
        return sparse_lu(K, max(scale, 1e-300))


def stiffness_modes(
    K: sp.csc_array, lu=None, rtol: float = ZERO_MODE_RTOL
) -> tuple[RankDecision, int, float]:
    """The zero-mode rank decision on a stiffness matrix (see the module docstring).

    Parameters
    ----------
    K : sparse array, shape (n, n)
        Symmetric positive semi-definite.
    lu : SuperLU, optional
        Its factorisation (for the sparse path); computed when needed.
    rtol : float
        Relative eigenvalue at or below which a mode is a zero mode.

    Returns
    -------
    decision : RankDecision
        ``size - rank`` is the number of zero modes.
    unstable : int
        Relative eigenvalues below ``-rtol`` (none for ``E S E^T`` beyond round-off).
    scale : float
        The Gershgorin bound the eigenvalues were divided by.
    """
    n = K.shape[0]
    top = float(np.max(abs(K).sum(axis=1), initial=0.0))
    if n == 0:
        return RankDecision("slab stiffness matrix", 0, 0, 0.0, None, None, rtol), 0, top
    if n <= DENSE_MODES_LIMIT:
        lam = np.linalg.eigvalsh(K.toarray())
    else:
        lu = _lu(K, top) if lu is None else lu
        lam = smallest_eigenvalues(
            K, lu.solve, rtol * top, block=SPARSE_MODES, rtol=SPARSE_MODES_RTOL
        )
    rel = lam / top if top > 0 else np.zeros_like(lam)
    unstable = int(np.count_nonzero(rel < -rtol))
    mags = np.sort(np.abs(rel))[::-1]
    what = "slab stiffness matrix E S E^T / Gershgorin bound"
    dec = decide_rank(mags, what, len(mags), rtol)
    if n > DENSE_MODES_LIMIT:  # only the smallest were computed: every other one is kept
        dec = RankDecision(
            what + " (sparse)",
            n - (len(mags) - dec.rank),
            n,
            dec.tolerance,
            dec.smallest_kept,
            dec.largest_dropped,
            rtol,
        )
    return dec, unstable, top


# ---------------------------------------------------------------- solve
def solve_elastic(
    slab: Slab,
    load: Load | None = None,
    progress: Progress | None = None,
) -> ElasticSlabResponse:
    """Contact forces of a slab of compliant grains under a load.

    Parameters
    ----------
    slab : Slab
        From :func:`~granstress.transmission.slab.build_slab` (any sides and floor).
    load : Load, optional
        Default: :meth:`Slab.point_load` with its defaults.
    progress : callable, optional
        ``progress(stage, fraction)``.

    Returns
    -------
    ElasticSlabResponse
        ``method`` ``"elastic-splu"``; ``conditioning`` holds the zero-mode decision
        and the Gershgorin bound of ``K``.

    Raises
    ------
    AnalysisError
        When the slab has zero modes (floppy: motions no contact resists and the
        supports do not pin), with their count.
    InputError
        For a bad load or non-positive stiffnesses.
    """
    loads, _ = as_loads(slab, load)
    if len(loads) != 1:
        raise InputError("load", "the elastic closure solves one load at a time")
    ld = loads[0]
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    S, E, source = slab_stiffness(slab)
    K = sp.csc_array(E @ S @ E.T)
    K.sum_duplicates()
    timings["assemble"] = time.perf_counter() - t0
    if progress is not None:
        progress("factorising", 0.0)
    t1 = time.perf_counter()
    top = float(np.max(abs(K).sum(axis=1), initial=0.0))
    lu = _lu(K, top) if K.shape[0] > DENSE_MODES_LIMIT else None
    timings["factorize"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    dec, unstable, top = stiffness_modes(K, lu)
    timings["zero_modes"] = time.perf_counter() - t1
    zero = dec.size - dec.rank
    if zero or unstable:
        raise AnalysisError(
            f"the slab is floppy: its stiffness matrix has {zero} zero modes (motions no "
            "contact resists and the supports do not pin; relative eigenvalue at most "
            f"{dec.rtol:g}, gap {_gap(dec)}); no response from a singular solve"
        )
    if lu is None:
        lu = _lu(K, top)
    t1 = time.perf_counter()
    F = slab.load_vector(ld)
    u = lu.solve(F)
    for _ in range(REFINE_STEPS):  # iterative refinement: E x + F = F - K u
        u += lu.solve(F - K @ u)
    x = -(S @ (E.T @ u))
    timings["solve"] = time.perf_counter() - t1
    X = slab.expand(x).reshape(slab.depth, -1)
    t1 = time.perf_counter()
    res = residual(slab, X[None], F.reshape(1, slab.depth, -1))
    timings["residual"] = time.perf_counter() - t1
    timings["solve_total"] = time.perf_counter() - t0
    cond = {
        "closure": "elastic",
        "stiffness_scale": top,
        "zero_modes": zero,
        "zero_mode_decision": dec.to_dict(),
        "nnz": int(K.nnz),
    }
    if progress is not None:
        progress("factorising", 1.0)
    return ElasticSlabResponse(
        slab,
        ld,
        X,
        float(res[0]),
        "elastic-splu",
        cond,
        timings,
        displacements=u.reshape(slab.depth, slab.n_cells_layer, slab.rows_per_cell),
        stiffness_source=source,
        zero_mode_decision=dec,
    )


def _gap(dec: RankDecision) -> str:
    def num(v: float | None) -> str:
        return "-" if v is None else f"{v:.3g}"

    return f"{num(dec.largest_dropped)} dropped, {num(dec.smallest_kept)} kept"
