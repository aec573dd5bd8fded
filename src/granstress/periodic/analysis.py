"""Analysis of a periodic array at k = 0 and at first order in k.

:class:`PeriodicAnalysis` follows a configure / ``compute()`` / read-properties
pattern::

    an = PeriodicAnalysis(array).compute()
    an.class_, an.allowed_stresses, an.constitutive_equations, an.rays

What it computes (``docs/theory.md`` has the derivations):

* counts (unknowns, equations, coordination, z_m);
* the k = 0 self-stresses (right null space of E(0)) and zero modes (left null
  space; the d rigid translations among them);
* the Love-Weber stresses of the self-stresses, the supported stress subspace and
  its Frobenius-orthogonal complement N_j (the linear constitutive equations);
* the class;
* the first-order reduction ``W^T G_b Phi`` of ``E(k) = E(0) - i k.G + O(k^2)`` on
  the k = 0 null spaces: its translation rows are macroscopic force balance, its
  extra rows (zero modes beyond translations) give the differential law
  ``sum_b T_jb : d_b sigma = 0``;
* the characteristics of force balance plus the law.

:func:`analyze` computes the analysis of an array once and hands out the same object
while it is in use (see its notes). Long analyses report their stages through an
optional ``progress(stage, fraction)`` callback.
"""

from __future__ import annotations

import weakref
from collections import deque
from collections.abc import Callable
from functools import cached_property
from typing import Any

import numpy as np

from granstress.core.errors import AnalysisError
from granstress.core.linalg import (
    RANK_RTOL,
    SPARSE_ANALYSIS_LIMIT,
    RankDecision,
    complement,
    from_mandel,
    orth,
    sparse_subspaces,
    subspaces,
    to_mandel,
)
from granstress.core.serialize import to_jsonable
from granstress.model.array import PeriodicArray
from granstress.model.inputs import ArrayLike, as_array
from granstress.model.scale import normalise
from granstress.periodic.characteristics import (
    CharacteristicForm,
    Characteristics2D,
    characteristic_form,
    characteristics_2d,
)
from granstress.periodic.classes import CLASSES, meaning
from granstress.periodic.equilibrium import EquilibriumOperator

__all__ = [
    "CLASSES",
    "RECENT",
    "STAGES",
    "PeriodicAnalysis",
    "Progress",
    "analyze",
    "cached_analyses",
    "clear_cache",
    "register_block",
]

#: The result blocks other modules of this layer add to an analysis, in the order of
#: :meth:`PeriodicAnalysis.to_dict`: name -> ``fn(analysis)`` giving a result with
#: ``to_dict()`` or None (then the block is left out). Registered on import by
#: :mod:`granstress.periodic.closedforms` (``closed_form``) and
#: :mod:`granstress.periodic.forces` (``measured_forces``), which import this module
#: (so this one cannot import them); :mod:`granstress.periodic` imports both.
_BLOCKS: dict[str, Callable[[PeriodicAnalysis], Any]] = {}
_BLOCK_ORDER = ("closed_form", "measured_forces")


def register_block(name: str, fn: Callable[[PeriodicAnalysis], Any]) -> None:
    """Register how the block ``name`` of :meth:`PeriodicAnalysis.to_dict` is computed.

    Parameters
    ----------
    name : {"closed_form", "measured_forces"}
        The block.
    fn : callable
        ``fn(analysis)``: the block's typed result (with ``to_dict()``), or None.
    """
    if name not in _BLOCK_ORDER:
        raise ValueError(f"unknown analysis block {name!r}")
    _BLOCKS[name] = fn


#: ``progress(stage, fraction)``: the stage being computed and the fraction done (0 to 1).
Progress = Callable[[str, float], None]

#: Stages reported to a progress callback, in order, with the fraction done when each
#: starts (the null spaces of E(0) are nearly all of the work of a large cell).
STAGES = (("E(0)", 0.0), ("null spaces", 0.05), ("stresses", 0.9), ("done", 1.0))
_STAGE_START = dict(STAGES)


class PeriodicAnalysis:
    """k = 0 and first-order analysis of a periodic array.

    Parameters
    ----------
    array : PeriodicArray, ImportResult, JamResult, str or path-like
        The array, or what stands for one (:func:`granstress.model.inputs.as_array`).
    rtol : float
        Relative tolerance of every rank decision (default ``RANK_RTOL``).
    solver : {"auto", "dense", "sparse"}
        Null spaces of E(0) by a dense SVD, or from one sparse LU of E(0)
        (:func:`granstress.core.linalg.sparse_subspaces`) for large cells; ``"auto"`` takes
        the sparse path above ``SPARSE_ANALYSIS_LIMIT`` unknowns when unknowns and
        equations differ by at most ``max(64, unknowns / 4)`` (imported packings, whose
        self-stresses number ``contacts - d (grains - 1)``, included).
    progress : callable, optional
        ``progress(stage, fraction)``, called by :meth:`compute` when each stage of
        :data:`STAGES` starts (``"E(0)"``, ``"null spaces"``, ``"stresses"``,
        ``"done"``) with the fraction of the work done, between 0 and 1.
    """

    def __init__(
        self,
        array: ArrayLike,
        rtol: float = RANK_RTOL,
        solver: str = "auto",
        progress: Progress | None = None,
    ) -> None:
        if solver not in ("auto", "dense", "sparse"):
            raise AnalysisError(f"solver must be auto, dense or sparse, got {solver!r}")
        # Statics is scale-invariant: an array far from unit size (beyond 2**16 either
        # way, e.g. one written in metres at 1e160) is analysed in units of its own
        # scale, exactly (a power of two), so that no product over- or underflows.
        # ``array`` is then the normalised array and ``length_unit`` its unit.
        array = as_array(array)
        norm = normalise(array, field="array")
        #: The array as given.
        self.input_array = array
        #: Length unit of :attr:`array` in the units of :attr:`input_array` (1.0 for
        #: arrays within 2**16 of unit size, which are analysed as given).
        self.length_unit = norm.scale
        self.array = norm.array
        self.rtol = rtol
        self.solver = solver
        self.progress = progress
        self.operator = EquilibriumOperator(self.array)
        self._done = False

    #: Column ordering of the sparse LU: ``"dissection"`` (geometric nested dissection
    #: on the grain positions, :func:`granstress.core.linalg.nested_dissection`),
    #: ``"colamd"``, or ``"auto"``: dissection for square 3D cells of frictionless
    #: aspherical grains (15-30 % less fill and time than COLAMD on fcc cells), COLAMD
    #: otherwise (as good in 2D, and 2 to 4 times less fill on sphere networks).
    ordering = "auto"

    def _dissection(self) -> bool:
        a = self.array
        if self.ordering == "auto":
            return bool(
                a.dimension == 3
                and a.n_unknowns == a.n_equations
                and not a.is_sphere.any()
                and not a.friction.any()
            )
        return self.ordering == "dissection"

    def _row_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """Fractional cell coordinates of the grain of every row of E(0), shape
        (equations, d), and the lengths of the cell vectors, shape (d,)."""
        a = self.array
        d = a.dimension
        grain = np.empty(a.n_equations, dtype=np.int64)
        grain[: a.n_grains * d] = np.repeat(np.arange(a.n_grains), d)
        ts = self.operator.torque_row_start
        ns = np.flatnonzero(ts >= 0)
        for comp in range(a.torque_rows_per_grain):
            grain[ts[ns] + comp] = ns
        frac = np.mod(a.centers @ np.linalg.inv(a.lattice), 1.0)
        return frac[grain], np.linalg.norm(a.lattice, axis=1)

    def _report(self, stage: str) -> None:
        if self.progress is not None:
            self.progress(stage, _STAGE_START[stage])

    def compute(self) -> PeriodicAnalysis:
        """Run the analysis (idempotent); returns self."""
        if self._done:
            return self
        self._report("E(0)")
        a = self.array
        d = a.dimension
        D = d * (d + 1) // 2
        # the sparse path targets large near-square cells; strongly hyper- or
        # hypostatic cells have large null spaces, which a dense SVD handles better
        sparse = self.solver == "sparse" or (
            self.solver == "auto"
            and a.n_unknowns > SPARSE_ANALYSIS_LIMIT
            and abs(a.n_unknowns - a.n_equations) <= max(64, a.n_unknowns // 4)
        )
        self.sparse = sparse
        sub = None
        if sparse:
            E0 = self.operator.matrix(None, sparse=True)
            self._report("null spaces")
            try:
                coords, scale = self._row_positions()
                sub = sparse_subspaces(
                    E0,
                    "E(0)",
                    self.rtol,
                    translations=d,
                    row_coords=coords if self._dissection() else None,
                    cell_scale=scale,
                )
            except ValueError as exc:
                if self.solver == "sparse":
                    raise AnalysisError(str(exc)) from None
                self.sparse = sparse = False  # auto: fall back to the dense SVD
        if sub is None:
            E0 = self.operator.matrix(None, sparse=False)
            self._report("null spaces")
            sub = subspaces(E0, "E(0)", self.rtol)
        self._report("stresses")
        self._e0 = sub
        self.self_stress_basis: np.ndarray = sub.right_null
        self.zero_mode_basis: np.ndarray = sub.left_null
        # rigid translations among the zero modes
        U = np.zeros((a.n_equations, d))
        for comp in range(d):
            U[comp : a.n_grains * d : d, comp] = 1.0 / np.sqrt(a.n_grains)
        self.translation_basis = U
        W = sub.left_null
        Wx = W - U @ (U.T @ W)
        Wx, self._dec_extra = orth(Wx, "zero modes beyond translations", self.rtol)
        self.extra_zero_modes: np.ndarray = Wx
        # stresses of the self-stresses, dimensionless: sigma * V / ell
        L = self.operator.stress_map()  # (d, d, n)
        self._stress_scale = a.volume / a.length_scale
        Phi = self.self_stress_basis
        S_full = np.einsum("ijn,ns->sij", L, Phi) * self._stress_scale  # (s, d, d)
        self.self_stress_asymmetry = (
            float(np.max(np.abs(S_full - np.swapaxes(S_full, 1, 2)))) if len(S_full) else 0.0
        )
        Sm = to_mandel(S_full).T.reshape(D, -1)  # (D, s)
        allowed, self._dec_stress = orth(Sm, "Love-Weber map on self-stresses", self.rtol)
        self._allowed_m = allowed
        self._constit_m = complement(allowed, D)
        self._Sm = Sm
        # isotropic stress supported?
        iso = to_mandel(np.eye(d)) / np.sqrt(d)
        self.isotropic_residual = float(np.linalg.norm(iso - allowed @ (allowed.T @ iso)))
        self._done = True
        self._report("done")
        return self

    # ------------------------------------------------------------------ counts
    def _need(self) -> None:
        if not self._done:
            raise AnalysisError("call compute() first")

    @property
    def unknowns(self) -> int:
        """Contact-force unknowns per cell."""
        return self.array.n_unknowns

    @property
    def equations(self) -> int:
        """Balance equations per cell that are not identically zero."""
        return self.array.n_equations

    @property
    def rank(self) -> int:
        """Rank of E(0)."""
        self._need()
        return self._e0.decision.rank

    @property
    def self_stresses(self) -> int:
        """Dimension of the k = 0 self-stress space: unknowns - rank."""
        return self.unknowns - self.rank

    @property
    def zero_modes(self) -> int:
        """Dimension of the k = 0 zero modes (translations included): equations - rank."""
        return self.equations - self.rank

    @property
    def stress_dimension(self) -> int:
        """Dimension of the supported macroscopic stress subspace."""
        self._need()
        return self._dec_stress.rank

    @property
    def local_self_stresses(self) -> int:
        """Self-stresses with zero macroscopic stress (kernel of the Love-Weber map)."""
        return self.self_stresses - self.stress_dimension

    @property
    def isotropic_supported(self) -> bool:
        """Whether the isotropic stress lies in the supported subspace."""
        self._need()
        return bool(self.isotropic_residual < self.rtol)

    @property
    def allowed_stresses(self) -> np.ndarray:
        """Frobenius-orthonormal basis of supported stresses, (stress_dimension, d, d)."""
        self._need()
        return from_mandel(self._allowed_m.T, self.array.dimension)

    @property
    def constitutive_equations(self) -> np.ndarray:
        """Frobenius-orthonormal N_j with N_j : sigma = 0 on supported sigma, (n, d, d)."""
        self._need()
        return from_mandel(self._constit_m.T, self.array.dimension)

    @property
    def warnings(self) -> list[str]:
        """Plain sentences, one per rank decision that is not clear (see
        :meth:`granstress.core.linalg.RankDecision.warning`); empty when all are."""
        out = []
        for dec in self.rank_decisions:
            w = dec.warning()
            if w is not None:
                out.append(w)
        return out

    @property
    def rank_decisions(self) -> list[RankDecision]:
        """Every rank decision taken, with its singular-value gap."""
        self._need()
        out = [self._e0.decision, self._dec_extra, self._dec_stress]
        if self.extra_zero_modes.shape[1]:
            _ = self._differential_mandel
            out.append(self._dec_T)
        return out

    @property
    def class_(self) -> str:
        """GL, FPA, DL, mixed, hyperstatic, hypostatic (or degenerate, see docs)."""
        self._need()
        d = self.array.dimension
        D = d * (d + 1) // 2
        if self.unknowns > self.equations:
            return "hyperstatic"
        if self.unknowns < self.equations:
            return "hypostatic"
        s = self.stress_dimension
        if s == D:
            return "DL"
        if s == d:
            return "FPA" if self.isotropic_supported else "GL"
        if s > d:
            return "mixed"
        return "degenerate"

    # ------------------------------------------------------------ first order
    @cached_property
    def first_order(self) -> np.ndarray:
        """Reduced first-order operator, shape (d, zero_modes, self_stresses).

        ``R[b] = W^T G_b Phi`` with ``W = [translations | extra zero modes]`` and
        ``E(k) = E(0) - i sum_b k_b G_b + O(k^2)``. The solvability condition of the
        O(k) problem on a k = 0 self-stress ``Phi c`` is ``sum_b k_b R[b] c = 0``.
        """
        self._need()
        G = self.operator.first_order_real(sparse=self.sparse)
        W = np.hstack([self.translation_basis, self.extra_zero_modes])
        return np.array([W.T @ Gb @ self.self_stress_basis for Gb in G])

    @cached_property
    def differential_equations(self) -> np.ndarray:
        """T_j (differential constitutive law), shape (n_T, d, d, d).

        ``T[j, b]`` is a symmetric d x d matrix; the law reads
        ``sum_b d/dx_b (T[j, b] : sigma) = 0``. Orthonormal in the flattened
        Frobenius sense; empty for arrays without zero modes beyond translations.
        """
        Tm = self._differential_mandel
        d = self.array.dimension
        return from_mandel(Tm, d) if len(Tm) else np.zeros((0, d, d, d))

    @cached_property
    def _differential_mandel(self) -> np.ndarray:
        self._need()
        d = self.array.dimension
        D = d * (d + 1) // 2
        nx = self.extra_zero_modes.shape[1]
        if nx == 0:
            return np.zeros((0, d, D))
        R = self.first_order[:, d:, :]  # (d, nx, s)
        # sigma (Mandel, dimensionless) = Sm c  ->  c = pinv(Sm) sigma (on supported sigma)
        P = np.linalg.pinv(self._Sm)  # (s, D)
        T = np.einsum("bjs,sp->jbp", R, P) * self.array.length_scale  # (nx, d, D)
        # restrict to supported stresses (the N rows take care of the rest)
        Pa = self._allowed_m @ self._allowed_m.T
        T = np.einsum("jbp,pq->jbq", T, Pa)
        flat = T.reshape(nx, -1)
        Q, dec = orth(flat.T, "differential law", self.rtol)
        self._dec_T = dec
        return Q.T.reshape(-1, d, D)

    @property
    def force_balance_check(self) -> float:
        """Max deviation between translation rows of the reduction and sigma.k.

        The translation rows must reproduce macroscopic force balance: for every
        self-stress, ``u_a^T G_b Phi = -V sigma_ab / sqrt(M)``. Returns the largest
        relative mismatch (a round-off-sized number when the engine is consistent).
        """
        a = self.array
        d = a.dimension
        R = self.first_order[:, :d, :]  # (b, a, s)
        L = self.operator.stress_map()
        sig = np.einsum("ijn,ns->sij", L, self.self_stress_basis)  # (s, d, d)
        pred = -a.volume * np.einsum("sab->bas", sig) / np.sqrt(a.n_grains)
        den = max(float(np.max(np.abs(pred))) if pred.size else 0.0, 1e-300)
        return float(np.max(np.abs(R - pred))) / den if pred.size else 0.0

    # ------------------------------------------------------------ characteristics
    @cached_property
    def characteristics(self) -> Characteristics2D | None:
        """2D characteristic directions (None in 3D or when the law is not square)."""
        if self.array.dimension != 2 or self.class_ in ("hyperstatic", "hypostatic"):
            return None
        return characteristics_2d(self._constit_m.T, self._differential_mandel)

    @property
    def characteristic_directions(self) -> np.ndarray:
        """2D ray directions t (unit, up to sign), shape (r, 2); empty if none (and in
        3D). The ``characteristic_directions`` of ``analyze --json``."""
        ch = self.characteristics
        return ch.rays if ch is not None else np.zeros((0, self.array.dimension))

    @property
    def rays(self) -> np.ndarray:
        """Former name of :attr:`characteristic_directions` (the same array)."""
        return self.characteristic_directions

    @property
    def class_meaning(self) -> str:
        """One line: what :attr:`class_` means (:mod:`granstress.periodic.classes`)."""
        return meaning(self.class_)

    @cached_property
    def characteristic_form(self) -> CharacteristicForm | None:
        """det Q(k) as a homogeneous polynomial (the 3D characteristic cone)."""
        if self.class_ in ("hyperstatic", "hypostatic"):
            return None
        return characteristic_form(
            self._constit_m.T, self._differential_mandel, self.array.dimension
        )

    def _block(self, name: str) -> Any:
        fn = _BLOCKS.get(name)
        if fn is None:  # pragma: no cover - granstress.periodic registers both
            raise AnalysisError(f"the {name} block is not available (import granstress.periodic)")
        return fn(self)

    @cached_property
    def closed_form(self) -> Any:
        """The paper's closed form for this array compared with the analysis
        (:class:`~granstress.periodic.closedforms.ClosedFormComparison`)."""
        self._need()
        return self._block("closed_form")

    @cached_property
    def measured_forces(self) -> Any:
        """The contact forces the array carries against its self-stresses
        (:class:`~granstress.periodic.forces.MeasuredForces`), an
        :class:`~granstress.periodic.forces.IncompleteForces` when only some contacts
        carry one, None without forces."""
        self._need()
        return self._block("measured_forces")

    # ------------------------------------------------------------------ display
    def __repr__(self) -> str:
        a = self.array
        head = f"<PeriodicAnalysis {a.dimension}D, {a.n_grains} grains, {a.n_contacts} contacts"
        if not self._done:
            return head + ", not computed>"
        gaps = [d.gap_ratio for d in self.rank_decisions if d.gap_ratio is not None]
        gap = f", smallest gap ratio {min(gaps):.1e}" if gaps else ""
        unclear = sum(1 for d in self.rank_decisions if not d.clear)
        warn = f", {unclear} unclear rank decision(s)" if unclear else ""
        rays = ""
        if a.dimension == 2 and self.characteristics is not None:
            ang = ", ".join(f"{x:.1f}" for x in self.characteristics.angles_deg)
            rays = f", rays at [{ang}] deg"
        return (
            f"{head}: class {self.class_}, {self.self_stresses} self-stress(es), "
            f"{self.zero_modes} zero mode(s), stress dimension {self.stress_dimension}"
            f"{rays}{gap}{warn}>"
        )

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Draw the contact network of the cell with the measured forces (line widths)
        and the characteristic rays (:func:`granstress.plot.arrays.plot_analysis`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Draw here (default: a new figure, no pyplot state).
        **kwargs
            Passed to :func:`granstress.plot.arrays.plot_analysis`.

        Returns
        -------
        matplotlib.axes.Axes
        """
        # The plot layer sits above this one; it is looked up by name when drawing.
        import importlib

        return importlib.import_module("granstress.plot.arrays").plot_analysis(
            self, ax=ax, **kwargs
        )

    def _repr_png_(self) -> bytes | None:
        """The network picture of :meth:`plot`, for notebooks (2D arrays)."""
        if self.array.dimension != 2 or not self._done:
            return None
        import importlib

        return importlib.import_module("granstress.plot.arrays").png(self.plot())

    # ------------------------------------------------------------------ output
    def to_dict(self, blocks: bool = True) -> dict:
        """The contract fields of ``analyze --json`` and more (JSON-ready, through
        :func:`granstress.core.serialize.to_jsonable`: non-finite numbers are None).

        Parameters
        ----------
        blocks : bool
            Include the ``closed_form`` block and, when the array carries forces, the
            ``measured_forces`` block (as ``analyze --json`` does); False gives the
            analysis alone.

        Returns
        -------
        dict
            The fields of ``docs/format.md`` (``analyze --json``) but ``bloch_scan``.
        """
        self._need()
        a = self.array
        out = {
            "dimension": a.dimension,
            "grains": a.n_grains,
            "contacts": a.n_contacts,
            "coordination": a.coordination,
            "minimal_coordination": a.minimal_coordination,
            "unknowns": self.unknowns,
            "equations": self.equations,
            "self_stresses": self.self_stresses,
            "zero_modes": self.zero_modes,
            "stress_dimension": self.stress_dimension,
            "class": self.class_,
            "allowed_stresses": self.allowed_stresses.tolist(),
            "constitutive_equations": self.constitutive_equations.tolist(),
            "characteristic_directions": (
                self.characteristic_directions.tolist() if a.dimension == 2 else []
            ),
            # extensions
            "spheres": int(np.count_nonzero(a.is_sphere)),
            "rank": self.rank,
            "local_self_stresses": self.local_self_stresses,
            "isotropic_supported": bool(self.isotropic_supported),
            "isotropic_residual": self.isotropic_residual,
            "differential_equations": self.differential_equations.tolist(),
            "rank_decisions": [r.to_dict() for r in self.rank_decisions],
        }
        warnings = self.warnings
        if warnings:
            out["warnings"] = warnings
        ch = self.characteristics
        if ch is not None:
            out["ray_angles_deg"] = ch.angles_deg.tolist()
            out["hyperbolic"] = ch.hyperbolic
            out["complex_characteristics"] = ch.complex_characteristics
        form = self.characteristic_form
        if form is not None:
            out["characteristic_form"] = form.to_dict()
        if blocks:
            cf = self.closed_form
            if cf is not None:
                out["closed_form"] = cf.to_dict()
            mf = self.measured_forces
            if mf is not None:
                out["measured_forces"] = mf.to_dict()
        return to_jsonable(out)


# ---------------------------------------------------------------------- cache
#: How many of the most recently computed analyses the cache keeps alive.
RECENT = 8

#: array -> {(rtol, solver): weak reference to its analysis}. Keys are weak (arrays
#: are hashed by identity), so an entry goes when its array is garbage-collected;
#: values are weak, so the cache never keeps an array alive through its analysis.
_CACHE: weakref.WeakKeyDictionary[PeriodicArray, dict[tuple[float, str], weakref.ref]] = (
    weakref.WeakKeyDictionary()
)
#: The last RECENT analyses computed, held so that callers that drop the analysis
#: between calls (the slab, the continuum law and the command line each ask for it)
#: reuse it instead of recomputing.
_RECENT: deque[PeriodicAnalysis] = deque(maxlen=RECENT)


def analyze(
    array: ArrayLike,
    rtol: float = RANK_RTOL,
    solver: str = "auto",
    progress: Progress | None = None,
) -> PeriodicAnalysis:
    """``PeriodicAnalysis(array, rtol, solver, progress).compute()``, computed once.

    Parameters
    ----------
    array : PeriodicArray, ImportResult, JamResult, str or path-like
        The array, or what stands for one (:func:`granstress.model.inputs.as_array`:
        an import or jam result, the path of an array or simulation file).
    rtol : float
        Relative tolerance of every rank decision.
    solver : {"auto", "dense", "sparse"}
        See :class:`PeriodicAnalysis`.
    progress : callable, optional
        ``progress(stage, fraction)`` while the analysis is computed (not called when
        it comes from the cache).

    Returns
    -------
    PeriodicAnalysis
        The computed analysis; the same object for the same array and options as
        long as it is in use.

    Notes
    -----
    Arrays are immutable, so the analysis of one array object with the same options
    never changes. This module keeps it (weakly, by array identity) and returns the
    same object while anything holds it or while it is among the last
    :data:`RECENT` analyses computed; it is forgotten when its array is
    garbage-collected. :func:`clear_cache` forgets everything.
    """
    array = as_array(array)
    key = (float(rtol), solver)
    per_array = _CACHE.setdefault(array, {})
    ref = per_array.get(key)
    an = ref() if ref is not None else None
    if an is None:
        an = PeriodicAnalysis(array, rtol, solver, progress).compute()
        an.progress = None  # the caller's callback is not kept with the cached analysis
        per_array[key] = weakref.ref(an)
        _RECENT.append(an)
    return an


def cached_analyses() -> int:
    """Number of analyses the cache can still hand out (alive and recorded)."""
    return sum(1 for per in _CACHE.values() for ref in per.values() if ref() is not None)


def clear_cache() -> None:
    """Forget every cached analysis (the objects already handed out stay valid)."""
    _RECENT.clear()
    _CACHE.clear()
