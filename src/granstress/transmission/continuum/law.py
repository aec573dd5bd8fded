"""The continuum law of an analysed array: force balance plus the constitutive
equations, with the physical normalisation of ``T``, and the tolerances of the route."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granstress.core.errors import AnalysisError, InputError
from granstress.core.linalg import to_mandel
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.periodic.characteristics import continuum_operator

#: |t . down| below this makes a ray parallel to the surface (a surface ray).
SURFACE_RAY_TOL = 1e-7

#: Amplitudes below this (relative to |F|) count as zero.
AMPLITUDE_TOL = 1e-10

#: A root k_z of the continuum symbol is real when |Im k_z| <= REAL_KZ_RTOL * |q|.
REAL_KZ_RTOL = 1e-8


@dataclass(frozen=True)
class ContinuumLaw:
    """Force balance plus the constitutive law with physical normalisation.

    Attributes
    ----------
    dimension : int
        d.
    N : ndarray, shape (nN, D)
        Mandel coordinates of the linear constitutive equations ``N_j : sigma = 0``.
    T : ndarray, shape (nT, d, D)
        Mandel coordinates of ``T_jb``; the law reads
        ``sum_b d_b (T_jb : sigma) = s_j delta(x)`` for a load on one grain.
    zero_modes : ndarray, shape (equations, nT)
        The extra zero modes ``W_x`` (beyond translations).
    volume : float
        Cell volume V.
    """

    dimension: int
    N: np.ndarray
    T: np.ndarray
    zero_modes: np.ndarray
    volume: float
    analysis: PeriodicAnalysis = field(repr=False)

    @property
    def square(self) -> bool:
        """Whether force balance plus the law has as many equations as stress components."""
        d = self.dimension
        return d + len(self.N) + len(self.T) == d * (d + 1) // 2

    def symbol(self, k: np.ndarray) -> np.ndarray:
        """The continuum symbol Q(k) (rows: force balance, N, T)."""
        return continuum_operator(np.asarray(k, dtype=float), self.N, self.T, self.dimension)

    def symbol_linear(self, k: np.ndarray) -> np.ndarray:
        """The part of Q(k) linear in k (the N rows set to zero)."""
        return continuum_operator(
            np.asarray(k, dtype=float), np.zeros_like(self.N), self.T, self.dimension
        )

    def source(
        self, force: np.ndarray, grain: int = 0, torque: float | np.ndarray | None = None
    ) -> np.ndarray:
        """``s = V W_x^T F`` for a force (and torque) on one grain of a cell.

        Parameters
        ----------
        force : array_like, shape (d,)
            The applied force.
        grain : int
            Index of the loaded grain.
        torque : float or array_like, optional
            Applied torque (scalar in 2D, 3-vector in 3D).

        Returns
        -------
        ndarray, shape (nT,)
        """
        if len(self.T) == 0:
            return np.zeros(0)
        a = self.analysis.array
        d = a.dimension
        if not 0 <= grain < a.n_grains:
            raise InputError("grain", f"must be a grain index in [0, {a.n_grains})")
        forces = np.zeros((a.n_grains, d))
        forces[grain] = force
        torques = None
        if torque is not None:
            nt = a.torque_rows_per_grain
            torques = np.zeros((a.n_grains, nt))
            torques[grain] = np.atleast_1d(np.asarray(torque, dtype=float))
        F = self.analysis.operator.load_vector(forces, torques)
        return self.volume * (self.zero_modes.T @ F)

    def ray_charge(self, t: np.ndarray) -> np.ndarray:
        """``tau_j(t) = sum_b t_b T_jb : (t t)``: the differential-law flux of a unit ray."""
        if len(self.T) == 0:
            return np.zeros(0)
        tt = to_mandel(np.outer(t, t))
        return np.einsum("jbp,b,p->j", self.T, t, tt)

    def characteristic_residual(self, t: np.ndarray) -> float:
        """``max_j |sum_b n_b T_jb : (t t)|`` and ``|N : t t|`` for a 2D ray (should be 0)."""
        t = np.asarray(t, dtype=float)
        tt = to_mandel(np.outer(t, t))
        out = 0.0
        if len(self.N):
            out = max(out, float(np.max(np.abs(self.N @ tt))))
        if len(self.T) and self.dimension == 2:
            n = np.array([-t[1], t[0]])
            out = max(out, float(np.max(np.abs(np.einsum("jbp,b,p->j", self.T, n, tt)))))
        return out


def continuum_law(analysis: PeriodicAnalysis) -> ContinuumLaw:
    """The continuum law of an analysed array with the physical normalisation of T.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        A computed analysis (``compute()`` is called if needed).

    Returns
    -------
    ContinuumLaw

    Raises
    ------
    AnalysisError
        For hyperstatic or hypostatic arrays (no square law).
    """
    an = analysis.compute()
    if an.class_ in ("hyperstatic", "hypostatic"):
        raise AnalysisError(f"no continuum law for a {an.class_} array")
    a = an.array
    d = a.dimension
    D = d * (d + 1) // 2
    N = np.array([to_mandel(m) for m in an.constitutive_equations]).reshape(-1, D)
    Wx = an.extra_zero_modes
    nx = Wx.shape[1]
    if nx == 0:
        T = np.zeros((0, d, D))
    else:
        Lw = an.operator.stress_map()
        S = to_mandel(np.einsum("ijn,ns->sij", Lw, an.self_stress_basis)).T.reshape(D, -1)
        P = np.linalg.pinv(S)  # (s, D): stress (Mandel) -> self-stress amplitudes
        R = an.first_order[:, d:, :]  # (d, nx, s)
        T = np.einsum("bjs,sp->jbp", R, P)
        A = np.array([to_mandel(m) for m in an.allowed_stresses]).reshape(-1, D)
        T = np.einsum("jbp,pq->jbq", T, A.T @ A)
    law = ContinuumLaw(d, N, T, Wx, a.volume, an)
    if not law.square:
        raise AnalysisError(
            f"force balance plus the law has {d + len(N) + len(T)} equations for {D} "
            "stress components; the continuum route needs a square system"
        )
    return law


def _unit(v, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if n == 0 or not np.isfinite(n):
        raise InputError(what, "must be a non-zero finite vector")
    return v / n
