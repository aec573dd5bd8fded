"""Measured contact forces against the statics of the array.

A packing out of a simulation comes with its contact forces. Rigid-grain statics
says what those forces may be: a periodic force state with no external load is a
*self-stress*, a vector of the right null space of E(0); the macroscopic stress it
carries is its Love-Weber stress. :func:`measured_forces` compares the measured
forces with that:

* **equilibrium residual**: the largest net force (and net torque over the length
  scale) on a grain, ``E(0) x`` per grain, over the mean contact force magnitude;
* **outside the self-stress space**: ``|x - Phi Phi^T x| / |x|`` with ``Phi`` the
  orthonormal self-stress basis of :func:`granstress.periodic.analysis.analyze`
  (0 for forces that balance every grain, 1 for forces orthogonal to every
  self-stress);
* **macroscopic stress**: ``sigma = -(1/V) sum_c l_c (x) f_c`` (tensile positive, the
  convention of :meth:`~granstress.periodic.equilibrium.EquilibriumOperator.stress_map`;
  a compressed packing has a negative-definite sigma) and the pressure
  ``-tr(sigma) / d``;
* **geometry-only prediction**: when the Love-Weber map is injective on the
  self-stresses (no local self-stress, ``local_self_stresses == 0``: the isostatic
  case, e.g. a frictionless jammed backbone with at most d(d+1)/2 contacts beyond
  d(N - 1)), exactly one self-stress carries a given supported macroscopic stress.
  Its forces depend on the geometry alone; the force law, the preparation history
  and the pressure enter only through the measured sigma. That self-stress
  ``Phi c``, with ``c`` the least-squares solution of ``S c = sigma`` (S the stresses
  of the basis), is the prediction; its deviation from the measured forces is
  reported as a relative 2-norm and as the largest per-contact deviation over the
  mean contact force.

Forces are the contact unknowns of ``docs/format.md``: per frictionless contact the
number phi (the force g exerts on h is ``phi * n``, positive compressive), per rough
contact the d-vector g exerts on h.

Large packings: the analysis is that of ``analyze(array, solver=...)`` (sparse
shift-invert for large near-square cells); everything here is a sparse product or
is linear in the number of contacts times the number of self-stresses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import InputError
from granstress.core.linalg import RANK_RTOL, to_mandel
from granstress.model.array import PeriodicArray
from granstress.model.inputs import as_array
from granstress.periodic import analysis as _analysis
from granstress.periodic.analysis import PeriodicAnalysis, analyze
from granstress.periodic.equilibrium import EquilibriumOperator

__all__ = [
    "IncompleteForces",
    "MeasuredForces",
    "force_vector",
    "forces_of",
    "measured_forces",
]


def force_vector(array: PeriodicArray, forces) -> np.ndarray:
    """The measured forces as the unknown vector x of E(0) (column layout).

    Parameters
    ----------
    array : PeriodicArray
        The array.
    forces : array_like or sequence
        Either the flat vector of unknowns, shape (array.n_unknowns,), or one entry
        per contact (length array.n_contacts): a number phi for a frictionless
        contact, a d-vector for a rough one; or the force vectors f that g exerts on
        h, shape (C, d), the form of ``PeriodicArray.forces`` (phi = f . n for a
        frictionless contact). NaN or None marks a missing force.

    Returns
    -------
    ndarray, shape (array.n_unknowns,)

    Raises
    ------
    InputError
        If the forces do not match the contacts (naming the contact), are missing
        for some contact, or are not finite.
    """
    if forces is None:
        raise InputError("contacts[].force", "no measured forces")
    n = array.n_unknowns
    C = array.n_contacts
    d = array.dimension
    off = array.column_offsets
    try:
        flat = np.asarray(forces, dtype=float)
    except (TypeError, ValueError):
        flat = None
    if flat is not None and flat.ndim == 1 and flat.shape[0] == n:
        x = flat.copy()  # the unknowns themselves (phi per contact when all frictionless)
    elif flat is not None and flat.shape == (C, d):
        # force vectors f (the form of PeriodicArray.forces): phi = f . n when frictionless
        fr = array.friction
        x = np.empty(n)
        x[off[:-1][~fr]] = np.einsum("ij,ij->i", flat[~fr], array.normals[~fr])
        cols = off[:-1][fr][:, None] + np.arange(d)[None, :]
        x[cols.reshape(-1)] = flat[fr].reshape(-1)
    else:
        if (flat is not None and flat.ndim != 1) or len(forces) != C:
            raise InputError("contacts[].force", f"{len(forces)} forces given for {C} contacts")
        x = np.empty(n)
        for c, f in enumerate(forces):
            at = f"contacts[{c}].force"
            if f is None:
                raise InputError(at, "missing (give a force for every contact or for none)")
            v = np.asarray(f, dtype=float).reshape(-1)
            want = d if array.friction[c] else 1
            if v.shape != (want,):
                kind = "d numbers (a rough contact)" if want == d else "one number phi"
                raise InputError(at, f"must be {kind}")
            x[off[c] : off[c + 1]] = v
    nan = np.flatnonzero(np.isnan(x))
    if nan.size:
        c = int(np.searchsorted(off, nan[0], side="right") - 1)
        raise InputError(
            f"contacts[{c}].force", "missing (give a force for every contact or for none)"
        )
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        c = int(np.searchsorted(off, bad[0], side="right") - 1)
        raise InputError(f"contacts[{c}].force", "must be finite")
    return x


@dataclass(frozen=True)
class MeasuredForces:
    """Measured contact forces compared with the statics of the array.

    Attributes
    ----------
    forces : ndarray, shape (n,)
        The measured unknowns x (n = unknowns).
    mean_force : float
        Mean contact force magnitude ``<|f_c|>`` over contacts (force units).
    residual : float
        Largest net force or net torque / length scale on a grain, over ``mean_force``.
    residual_force : float
        Largest net force magnitude on a grain (force units).
    residual_torque : float
        Largest net torque magnitude on a grain over the length scale (force units;
        0 when every grain is a sphere).
    outside_self_stresses : float
        ``|x - P x| / |x|``, P the orthogonal projector on the self-stress space.
    stress : ndarray, shape (d, d)
        Love-Weber stress of the measured forces, tensile positive.
    pressure : float
        ``-tr(stress) / d`` (positive for a compressed packing).
    stress_asymmetry : float
        ``|stress - stress^T| / |stress|`` (Frobenius; 0 when torques balance).
    self_stresses : int or None
        Dimension of the self-stress space (None on the stiffness path).
    local_self_stresses : int or None
        Self-stresses with zero macroscopic stress (the kernel of the Love-Weber map;
        None on the stiffness path).
    unique : bool
        Whether the self-stress carrying a given stress is unique
        (``self_stresses > 0`` and ``local_self_stresses == 0``).
    predicted : ndarray or None, shape (n,)
        The geometry-only prediction (when unique).
    prediction_deviation : float or None
        ``|predicted - x| / |x|``.
    prediction_max_deviation : float or None
        Largest ``|predicted_c - f_c|`` over contacts, over ``mean_force``.
    stress_fit_residual : float or None
        ``|sigma - S c| / |sigma|`` (Frobenius; S c symmetric): the part of the
        measured stress that no self-stress carries.
    solver : str
        ``"dense"`` or ``"sparse"``: how the self-stress basis was computed;
        ``"stiffness"`` when the part outside was found without it.
    rtol : float
        Relative tolerance of the analysis' rank decisions.
    """

    forces: np.ndarray
    mean_force: float
    residual: float
    residual_force: float
    residual_torque: float
    outside_self_stresses: float
    stress: np.ndarray
    pressure: float
    stress_asymmetry: float
    self_stresses: int | None
    local_self_stresses: int | None
    unique: bool
    predicted: np.ndarray | None
    prediction_deviation: float | None
    prediction_max_deviation: float | None
    stress_fit_residual: float | None
    solver: str
    rtol: float
    contacts: int | None = None

    def to_dict(self, per_contact: bool = False) -> dict:
        """JSON-ready summary (``docs/format.md``, ``measured_forces``): the
        ``measured_forces`` block of ``analyze --json``.

        Parameters
        ----------
        per_contact : bool
            Also list the measured and the predicted unknowns (``forces``,
            ``predicted_forces``), one number per unknown.
        """
        out = {
            "complete": True,
            "given": self.contacts,
            "contacts": self.contacts,
            "mean_force": self.mean_force,
            "force_balance_residual": self.residual,
            "residual_force": self.residual_force,
            "residual_torque": self.residual_torque,
            "force_outside_self_stresses": self.outside_self_stresses,
            "stress": self.stress.tolist(),
            "pressure": self.pressure,
            "stress_asymmetry": self.stress_asymmetry,
            "self_stresses": self.self_stresses,
            "local_self_stresses": self.local_self_stresses,
            "prediction_unique": self.unique,
            "prediction_deviation": self.prediction_deviation,
            "prediction_max_deviation": self.prediction_max_deviation,
            "stress_fit_residual": self.stress_fit_residual,
            "solver": self.solver,
        }
        if per_contact:
            out["forces"] = self.forces.tolist()
            out["predicted_forces"] = None if self.predicted is None else self.predicted.tolist()
        return out

    def __repr__(self) -> str:
        pred = (
            f"prediction deviation {self.prediction_deviation:.2e}"
            if self.prediction_deviation is not None
            else "no unique prediction"
        )
        return (
            f"<MeasuredForces {self.contacts} contacts, pressure {self.pressure:.4g}, "
            f"residual {self.residual:.1e}, outside self-stresses "
            f"{self.outside_self_stresses:.1e}, {pred}>"
        )


@dataclass(frozen=True)
class IncompleteForces:
    """Forces given on some contacts only: nothing is compared.

    Attributes
    ----------
    given : int
        Contacts with a measured force.
    contacts : int
        Contacts per cell.
    """

    given: int
    contacts: int

    @property
    def complete(self) -> bool:
        """Always False."""
        return False

    def to_dict(self) -> dict:
        """JSON-ready form (``complete`` false, ``given``, ``contacts``)."""
        return {"complete": False, "given": self.given, "contacts": self.contacts}


def forces_of(analysis: PeriodicAnalysis) -> MeasuredForces | IncompleteForces | None:
    """The measured forces of the analysed array compared with its self-stresses.

    The one path from an analysis to its ``measured_forces`` block
    (:attr:`PeriodicAnalysis.measured_forces
    <granstress.periodic.analysis.PeriodicAnalysis.measured_forces>`, ``analyze
    --json``): the forces the array carries, with the analysis' own self-stress basis.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        A computed analysis.

    Returns
    -------
    MeasuredForces, IncompleteForces or None
        None when the array carries no forces; :class:`IncompleteForces` when only
        some contacts carry one.
    """
    array = analysis.input_array
    f = getattr(array, "forces", None)
    if f is None:
        return None
    f = np.asarray(f, dtype=float)
    given = int(np.count_nonzero(~np.isnan(f.reshape(len(f), -1)).any(axis=1)))
    if given < array.n_contacts:
        return IncompleteForces(given, array.n_contacts)
    return measured_forces(array, f, rtol=analysis.rtol, solver=analysis.solver, analysis=analysis)


# PeriodicAnalysis.measured_forces is computed here (this module imports the analysis,
# never the other way round); granstress.periodic imports this module, so the hook
# is in place before any analysis exists.
_analysis.register_block("measured_forces", forces_of)


def _per_contact_norm(array: PeriodicArray, v: np.ndarray) -> np.ndarray:
    """|f_c| for every contact from a vector of unknowns, shape (C,)."""
    col_contact = np.repeat(np.arange(array.n_contacts), array.unknowns_per_contact)
    sq = np.zeros(array.n_contacts)
    np.add.at(sq, col_contact, v * v)
    return np.sqrt(sq)


def measured_forces(
    array: PeriodicArray,
    forces: Sequence | np.ndarray | None = None,
    rtol: float = RANK_RTOL,
    solver: str = "auto",
    projection: str = "auto",
    analysis: PeriodicAnalysis | None = None,
) -> MeasuredForces:
    """Compare measured contact forces with the self-stresses of the array.

    Parameters
    ----------
    array : PeriodicArray, ImportResult, JamResult, str or path-like
        The array, or what stands for one (:func:`granstress.model.inputs.as_array`).
    forces : array_like or sequence, optional
        Per-contact forces (see :func:`force_vector`); default ``array.forces``.
    rtol : float
        Relative tolerance of the analysis' rank decisions.
    solver : {"auto", "dense", "sparse"}
        Passed to :func:`~granstress.periodic.analysis.analyze`.
    projection : {"auto", "basis", "stiffness"}
        How the part outside the self-stress space is found. ``"basis"``: with the
        self-stress basis of the analysis (which also gives the counts and the
        prediction). ``"stiffness"``: without it, as ``x - E^+ E x`` from one sparse
        LU of the stiffness ``E(0) E(0)^T + tau I`` (``tau = (RANK_RTOL * b)^2``, b a
        bound on the largest singular value; the near-null round-off this shift
        amplifies is annihilated by ``E(0)^T``), for packings with many self-stresses;
        the counts are then None and there is no prediction. ``"auto"``: ``"basis"``
        when an analysis is given or when counting allows a unique prediction (at
        most d(d+1)/2 self-stresses: ``unknowns - equations + d <= d(d+1)/2``),
        ``"stiffness"`` otherwise (the prediction cannot be unique then).
    analysis : PeriodicAnalysis, optional
        An analysis of ``array`` to use instead of computing one.

    Returns
    -------
    MeasuredForces

    Raises
    ------
    InputError
        If no forces are given or stored, if they do not fit the contacts, or if
        they are all zero.
    """
    array = as_array(array)
    if forces is None:
        forces = getattr(array, "forces", None)
        if forces is None:
            raise InputError("contacts[].force", "the array carries no measured forces")
    x = force_vector(array, forces)
    fnorm = _per_contact_norm(array, x)
    mean = float(np.mean(fnorm))
    xn = float(np.linalg.norm(x))
    if xn == 0.0:
        raise InputError("contacts[].force", "every measured force is zero")
    d = array.dimension
    op = EquilibriumOperator(array)
    # residual: net force (and torque / ell) on every grain, E(0) x
    r = op.matrix(None, sparse=True) @ x
    M = array.n_grains
    rf = float(np.max(np.linalg.norm(r[: M * d].reshape(M, d), axis=1)))
    nt = array.torque_rows_per_grain
    rt_rows = r[M * d :]
    rt = float(np.max(np.linalg.norm(rt_rows.reshape(-1, nt), axis=1))) if rt_rows.size else 0.0
    resid = max(rf, rt) / mean
    # projection on the self-stress space
    if projection not in ("auto", "basis", "stiffness"):
        raise InputError("projection", f"must be auto, basis or stiffness, got {projection!r}")
    D = d * (d + 1) // 2
    if projection == "auto":
        at_least = array.n_unknowns - array.n_equations + d  # rank <= equations - d
        projection = "basis" if analysis is not None or at_least <= D else "stiffness"
    if projection == "stiffness":
        return _stiffness_result(array, x, op, mean, xn, rf, rt, resid, rtol)
    an = analysis if analysis is not None else analyze(array, rtol=rtol, solver=solver)
    Phi = an.self_stress_basis  # (n, s), orthonormal columns
    c_proj = Phi.T @ x
    outside = float(np.linalg.norm(x - Phi @ c_proj)) / xn
    # macroscopic stress
    L = op.stress_map()  # (d, d, n)
    sigma = np.einsum("ijn,n->ij", L, x)
    snorm = float(np.linalg.norm(sigma))
    asym = float(np.linalg.norm(sigma - sigma.T)) / snorm if snorm > 0 else 0.0
    pressure = float(-np.trace(sigma) / d)
    s = an.self_stresses
    local = an.local_self_stresses
    unique = bool(s > 0 and local == 0)
    predicted = dev = maxdev = fit = None
    if unique:
        S = np.einsum("ijn,ns->sij", L, Phi)  # stresses of the basis, (s, d, d)
        Sm = to_mandel(S).T  # (D, s)
        target = to_mandel(sigma)
        c, *_ = np.linalg.lstsq(Sm, target, rcond=None)
        predicted = Phi @ c
        skew = 0.5 * (sigma - sigma.T)
        miss = np.hypot(np.linalg.norm(Sm @ c - target), np.linalg.norm(skew))
        fit = float(miss / snorm) if snorm else 0.0
        dev = float(np.linalg.norm(predicted - x)) / xn
        maxdev = float(np.max(_per_contact_norm(array, predicted - x))) / mean
    x.setflags(write=False)
    if predicted is not None:
        predicted.setflags(write=False)
    return MeasuredForces(
        forces=x,
        mean_force=mean,
        residual=float(resid),
        residual_force=rf,
        residual_torque=rt,
        outside_self_stresses=outside,
        stress=sigma,
        pressure=pressure,
        stress_asymmetry=asym,
        self_stresses=int(s),
        local_self_stresses=int(local),
        unique=unique,
        predicted=predicted,
        prediction_deviation=dev,
        prediction_max_deviation=maxdev,
        stress_fit_residual=fit,
        solver="sparse" if getattr(an, "sparse", False) else "dense",
        rtol=float(rtol),
        contacts=int(array.n_contacts),
    )


def _stress(op: EquilibriumOperator, x: np.ndarray) -> tuple[np.ndarray, float, float]:
    sigma = np.einsum("ijn,n->ij", op.stress_map(), x)
    snorm = float(np.linalg.norm(sigma))
    asym = float(np.linalg.norm(sigma - sigma.T)) / snorm if snorm > 0 else 0.0
    return sigma, asym, float(-np.trace(sigma) / op.array.dimension)


def _stiffness_result(
    array: PeriodicArray,
    x: np.ndarray,
    op: EquilibriumOperator,
    mean: float,
    xn: float,
    rf: float,
    rt: float,
    resid: float,
    rtol: float,
) -> MeasuredForces:
    """The comparison without the self-stress basis (``projection="stiffness"``)."""
    from scipy.sparse.linalg import norm as spnorm

    from granstress.periodic.bloch import _factor

    E0 = op.matrix(None, sparse=True)
    b = E0 @ x
    bound = float(np.sqrt(spnorm(E0, 1) * spnorm(E0, np.inf)))
    tau = (RANK_RTOL * max(bound, 1.0)) ** 2
    H = (E0 @ E0.T).tocsc()
    lu = _factor(H, tau)
    y = lu.solve(b)
    y = y + lu.solve(b - (H @ y + tau * y))  # one step of iterative refinement
    perp = E0.T @ y  # E^+ E x: the part of x in the row space of E(0)
    sigma, asym, pressure = _stress(op, x)
    x.setflags(write=False)
    return MeasuredForces(
        forces=x,
        mean_force=mean,
        residual=float(resid),
        residual_force=rf,
        residual_torque=rt,
        outside_self_stresses=float(np.linalg.norm(perp)) / xn,
        stress=sigma,
        pressure=pressure,
        stress_asymmetry=asym,
        self_stresses=None,
        local_self_stresses=None,
        unique=False,
        predicted=None,
        prediction_deviation=None,
        prediction_max_deviation=None,
        stress_fit_residual=None,
        solver="stiffness",
        rtol=float(rtol),
        contacts=int(array.n_contacts),
    )
