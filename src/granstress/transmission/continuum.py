"""Continuum route of stress transmission: point loads on a slab cut from an array.

The macroscopic law of a periodic array (:class:`~granstress.periodic.analysis.PeriodicAnalysis`)
is force balance plus the constitutive equations

    div sigma + f = 0,      N_j : sigma = 0,      sum_b d_b (T_jb : sigma) = s_j,

with ``sigma`` tensile-positive. This module solves it for a point force on the top
of a half-plane (2D, by rays) or a half-space (3D, by a Fourier transform across the
layers).

Conventions (``docs/transmission.md`` has the derivations):

* The top surface is on the side of the layer vector ``L`` rotated by +90 degrees
  (2D), or of ``L_1 x L_2`` (3D); ``down`` points into the slab.
* The load is a unit force ``F`` applied at the centre of one grain; by default
  ``F = down`` (pushing into the slab).
* A ray along the unit vector ``t`` (oriented into the slab) with amplitude ``f``
  carries ``sigma = -f t t delta(n . x) H(t . x)`` (``n`` a unit normal of ``t``):
  ``f > 0`` is compression. Force balance at the load point is
  ``F = sum_i f_i t_i``; ray ``i`` carries the share ``f_i (t_i . down) / (F . down)``
  of the transmitted normal force (the shares sum to 1).
* ``T`` is used with its physical normalisation (not the orthonormalised
  :attr:`PeriodicAnalysis.differential_equations`): ``T_jb = R_x[b] . pinv(S)`` with
  ``R_x[b] = W_x^T G_b Phi`` the first-order reduction on the extra zero modes
  ``W_x`` and ``S`` the Love-Weber map of the self-stresses; the load enters the
  differential law through ``s = V W_x^T F_grain`` (zero for a force through the
  centre of a grain when the extra zero modes are pure counter-rotations).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from granstress.core.errors import AnalysisError, InputError
from granstress.core.linalg import from_mandel, to_mandel
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.periodic.characteristics import continuum_operator
from granstress.transmission.dispersion import frame_from_vectors

#: |t . down| below this makes a ray parallel to the surface (a surface ray).
SURFACE_RAY_TOL = 1e-7

#: Amplitudes below this (relative to |F|) count as zero.
AMPLITUDE_TOL = 1e-10

#: A root k_z of the continuum symbol is real when |Im k_z| <= REAL_KZ_RTOL * |q|.
REAL_KZ_RTOL = 1e-8


# ------------------------------------------------------------------------- the law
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


# --------------------------------------------------------------------- 2D: rays
def _unit(v, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if n == 0 or not np.isfinite(n):
        raise InputError(what, "must be a non-zero finite vector")
    return v / n


@dataclass(frozen=True)
class RaySolution:
    """Rays of a 2D point load (see :func:`solve_rays`)."""

    rays: list[dict]
    elliptic: bool
    complex_roots: int
    residual: float

    @property
    def fragile(self) -> bool:
        """A ray carries tension under the (compressive) load."""
        return any(r["tension"] for r in self.rays)


def solve_rays(
    law: ContinuumLaw,
    layer_vector: Sequence[float],
    load_direction: Sequence[float] | None = None,
    grain: int = 0,
    torque: float | None = None,
) -> RaySolution:
    """Ray amplitudes of a unit point force on the top of a 2D half-plane.

    Unknowns: one amplitude per ray entering the slab and one per ray parallel to
    the surface (a surface ray, whose two half-lines enter force balance and the
    differential law only through their difference; the compressive one is kept).
    Equations: force balance ``sum_i f_i t_i = F`` and, for a differential law, the
    source condition ``sum_i f_i tau_j(t_i) = -s_j``.
    """
    an = law.analysis
    if law.dimension != 2:
        raise AnalysisError("rays are computed for 2D arrays; use surface_response_3d in 3D")
    along, down = frame_from_vectors(layer_vector)
    along = along[0]
    F = down if load_direction is None else _unit(load_direction, "load_direction")
    if F @ down <= AMPLITUDE_TOL:
        raise InputError("load_direction", "must push into the slab (positive along down)")
    ch = an.characteristics
    if ch is None:
        raise AnalysisError("no characteristics for this array")
    if ch.complex_roots > 0:
        return RaySolution([], True, int(ch.complex_roots), float("nan"))
    if len(ch.rays) != ch.degree:
        raise AnalysisError(
            f"{len(ch.rays)} distinct real rays for a law of degree {ch.degree}: "
            "repeated characteristics (parabolic case) are not handled"
        )
    dirs, surface = [], []
    for t in ch.rays:
        t = np.asarray(t, dtype=float) / np.linalg.norm(t)
        c = float(t @ down)
        if abs(c) <= SURFACE_RAY_TOL:
            t = t - (t @ down) * down
            t = t / np.linalg.norm(t)
            if t @ along < 0:
                t = -t
            surface.append(True)
        else:
            t = t if c > 0 else -t
            surface.append(False)
        dirs.append(t)
    if sum(surface) > 1:
        raise AnalysisError("more than one ray parallel to the surface")
    nT = len(law.T)
    rows = 2 + nT
    A = np.zeros((rows, len(dirs)))
    for i, t in enumerate(dirs):
        A[:2, i] = t
        if nT:
            A[2:, i] = law.ray_charge(t)
    rhs = np.concatenate([F, -law.source(F, grain, torque)])
    if A.shape[0] != A.shape[1]:
        raise AnalysisError(f"{len(dirs)} rays for {rows} conditions at the load point")
    sv = np.linalg.svd(A, compute_uv=False)
    if sv[-1] <= 1e-10 * sv[0]:
        raise AnalysisError(
            "the ray amplitudes are not determined by force balance and the law at the "
            "load point (singular ray system)"
        )
    f = np.linalg.solve(A, rhs)
    residual = float(np.max(np.abs(A @ f - rhs)))
    Fd = float(F @ down)
    rays = []
    for t, fi, surf in zip(dirs, f, surface, strict=True):
        if surf:
            if abs(fi) <= AMPLITUDE_TOL:
                continue
            if fi < 0:
                t, fi = -t, -fi
        rays.append(
            {
                "direction": [float(t[0]), float(t[1])],
                "share": float(fi * (t @ down) / Fd),
                "amplitude": float(fi),
                "tension": bool(fi < -AMPLITUDE_TOL),
                "surface": bool(surf),
                "angle_deg": float(np.degrees(np.arctan2(t[1], t[0]))),
            }
        )
    return RaySolution(rays, False, 0, residual)


def predicted_rays(
    analysis: PeriodicAnalysis,
    layer_vector: Sequence[float],
    load_direction: Sequence[float] | None = None,
    *,
    grain: int = 0,
    torque: float | None = None,
) -> list[dict]:
    """Rays of the continuum point-load solution on a 2D half-plane.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        Analysis of a 2D array.
    layer_vector : array_like, shape (2,)
        Cartesian layer vector ``L``; the top is on the side of ``L`` rotated by
        +90 degrees, ``down`` is ``L`` rotated by -90 degrees.
    load_direction : array_like, shape (2,), optional
        Direction of the unit load (default ``down``); it must push into the slab.
    grain : int
        Loaded grain (matters only when a differential law couples to forces).
    torque : float, optional
        Torque applied together with the force.

    Returns
    -------
    list of dict
        One dict per ray carrying force: ``direction`` (unit, into the slab, or
        along the surface for a surface ray), ``share`` (its part of the
        transmitted normal force; the shares sum to 1), ``amplitude`` (``f``,
        compression positive, ``F = sum f t``), ``tension`` (``f < 0``),
        ``surface`` (ray along the top surface, share 0) and ``angle_deg``.
        Empty when the law is elliptic (see :class:`GreensFunction2D`).
    """
    return solve_rays(continuum_law(analysis), layer_vector, load_direction, grain, torque).rays


def _gauss(u: np.ndarray, w: float) -> np.ndarray:
    return np.exp(-0.5 * (u / w) ** 2) / (np.sqrt(2 * np.pi) * w)


def _step(u: np.ndarray, w: float) -> np.ndarray:
    from scipy.special import ndtr

    return ndtr(u / w)


class GreensFunction2D:
    """Point-load solution of the continuum law on a 2D half-plane.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        Analysis of a 2D array with a square law (GL, FPA or DL).
    layer_vector : array_like, shape (2,)
        Cartesian layer vector (see :func:`predicted_rays`).
    load_direction : array_like, optional
        Direction of the unit load, default ``down``.
    width : float
        Gaussian width used by :meth:`stress` and :meth:`normal_force`, measured
        along the layers (default 0.5, in the length unit of the array).
    grain : int
        Loaded grain.
    torque : float, optional
        Torque applied with the force.

    Attributes
    ----------
    rays : list of dict
        As returned by :func:`predicted_rays`.
    elliptic : bool
        The characteristics are complex: no rays; a top-loaded half-plane is then
        ill-posed (one decaying mode per wavenumber for two traction conditions).
    fragile : bool
        Some ray carries tension under the compressive load.
    """

    def __init__(
        self,
        analysis: PeriodicAnalysis,
        layer_vector: Sequence[float],
        load_direction: Sequence[float] | None = None,
        width: float = 0.5,
        grain: int = 0,
        torque: float | None = None,
    ) -> None:
        if width <= 0:
            raise InputError("width", "must be positive")
        self.law = continuum_law(analysis)
        self.width = float(width)
        along, down = frame_from_vectors(layer_vector)
        self.along = along[0]
        self.down = down
        self.load = down if load_direction is None else _unit(load_direction, "load_direction")
        self.grain = grain
        self.torque = torque
        self._sol = solve_rays(self.law, layer_vector, load_direction, grain, torque)
        self.law_class = analysis.class_

    @property
    def rays(self) -> list[dict]:
        """The rays (see :func:`predicted_rays`)."""
        return self._sol.rays

    @property
    def elliptic(self) -> bool:
        """Complex characteristics: no rays, ill-posed top-loaded problem."""
        return self._sol.elliptic

    @property
    def fragile(self) -> bool:
        """A ray carries tension."""
        return self._sol.fragile

    @property
    def surface_rays(self) -> list[dict]:
        """Rays along the top surface (they carry no normal force)."""
        return [r for r in self.rays if r["surface"]]

    def _need_rays(self) -> None:
        if self.elliptic:
            raise AnalysisError(
                "the continuum law is elliptic (complex characteristics): there are no "
                "rays and the top-loaded half-plane is ill-posed; see dispersion.warnings"
            )

    def stress(self, x: np.ndarray) -> np.ndarray:
        """Smoothed tensile-positive stress at points ``x`` (relative to the load point).

        Each ray ``-f t t delta(n.x) H(t.x)`` is replaced by a Gaussian of width
        ``width`` along the layers (``delta(n.x) = delta(s - s_i(z)) / (t . down)``
        at depth ``z``, ``s`` the in-layer coordinate); a surface ray is smoothed by
        a Gaussian in depth and a smoothed step along the surface.

        Parameters
        ----------
        x : array_like, shape (..., 2)

        Returns
        -------
        ndarray, shape (..., 2, 2)
        """
        self._need_rays()
        x = np.asarray(x, dtype=float)
        s = x @ self.along
        z = x @ self.down
        out = np.zeros(x.shape[:-1] + (2, 2))
        w = self.width
        for r in self.rays:
            t = np.array(r["direction"])
            f = r["amplitude"]
            tt = np.outer(t, t)
            if r["surface"]:
                prof = _gauss(z, w) * _step(s * np.sign(t @ self.along), w)
            else:
                c = float(t @ self.down)
                si = z * (t @ self.along) / c
                prof = np.where(z > 0, _gauss(s - si, w) / c, 0.0)
            out = out - f * prof[..., None, None] * tt
        return out

    def ray_positions(self, depth: float) -> list[float]:
        """In-layer positions where the rays entering the slab cross ``depth``."""
        self._need_rays()
        out = []
        for r in self.rays:
            if r["surface"]:
                continue
            t = np.array(r["direction"])
            out.append(float(depth * (t @ self.along) / (t @ self.down)))
        return out

    def normal_force(self, depth: float, s: np.ndarray) -> np.ndarray:
        """Transmitted normal force per unit length on a line at ``depth`` (compression > 0).

        ``p(s) = -sigma_zz`` with ``z`` along ``down``; its integral over ``s`` is
        ``F . down``.
        """
        self._need_rays()
        s = np.asarray(s, dtype=float)
        p = np.zeros_like(s)
        for r, si in zip(
            [r for r in self.rays if not r["surface"]], self.ray_positions(depth), strict=True
        ):
            t = np.array(r["direction"])
            p = p + r["amplitude"] * float(t @ self.down) * _gauss(s - si, self.width)
        return p

    def fourier_normal_force(self, depth: float, n: int = 512, half_width: float | None = None):
        """The same profile from the Fourier route (a check of the ray solution).

        Returns
        -------
        s : ndarray, shape (n,)
        p : ndarray, shape (n,)
        info : dict
            ``residual`` (largest relative boundary-condition misfit) and
            ``ill_posed`` (some wavenumber could not satisfy the top conditions
            with non-growing modes).
        """
        if half_width is None:
            half_width = 2.0 * depth + 10.0 * self.width
        return _fourier_1d(
            self.law,
            self.along,
            self.down,
            self.load,
            depth,
            n,
            half_width,
            self.width,
            self.grain,
            self.torque,
        )

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "class": self.law_class,
            "rays": self.rays,
            "elliptic": self.elliptic,
            "fragile": self.fragile,
            "down": self.down.tolist(),
            "load": self.load.tolist(),
            "width": self.width,
        }


# --------------------------------------------------------------------- Fourier route
@dataclass(frozen=True)
class DepthModes:
    """Continuum modes ``sigma_i exp(i (q.x + k_i z))`` at one in-layer wavevector."""

    kz: np.ndarray  # (m,) complex
    shapes: np.ndarray  # (m, D) complex Mandel stress of each mode
    singular: bool


def depth_modes(law: ContinuumLaw, q: np.ndarray, down: np.ndarray) -> DepthModes:
    """Roots ``k_z`` of ``det Q(q + k_z down) = 0`` and their null vectors.

    ``Q(q + k_z down) = Q(q) + k_z Q_lin(down)`` is a linear pencil in ``k_z``;
    the infinite roots (from the k-independent rows ``N``) are dropped.
    """
    A = law.symbol(q).astype(complex)
    B = law.symbol_linear(down).astype(complex)
    rng = np.random.default_rng(7)
    z = rng.normal() + 1j * rng.normal()
    s = np.linalg.svd(A + z * B, compute_uv=False)
    scale = max(np.linalg.norm(A, 2), np.linalg.norm(B, 2), 1e-300)
    if s[-1] <= 1e-10 * scale:
        D = A.shape[1]
        return DepthModes(np.zeros(0, dtype=complex), np.zeros((0, D), dtype=complex), True)
    w, v = sla.eig(A, -B, homogeneous_eigvals=True)
    alpha, beta = w
    size = np.abs(alpha) + np.abs(beta)
    ok = np.abs(beta) > 1e-10 * size
    kz = alpha[ok] / beta[ok]
    shapes = v[:, ok].T
    return DepthModes(kz, shapes, False)


def _bc_rows(law: ContinuumLaw, shapes: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Top conditions of each mode: traction sigma.up (d rows), flux of T along up."""
    d = law.dimension
    S = from_mandel(shapes, d)  # (m, d, d)
    trac = np.einsum("mab,b->am", S, up)
    if len(law.T):
        flux = np.einsum("jbp,b,mp->jm", law.T, up, shapes)
        return np.vstack([trac, flux])
    return trac


def _normal_hat(
    law: ContinuumLaw,
    q: np.ndarray,
    down: np.ndarray,
    F: np.ndarray,
    src: np.ndarray,
    depth: float,
    retry: bool = True,
) -> tuple[complex, float, bool]:
    """Fourier amplitude of the transmitted normal force at one q, misfit, ill-posed flag."""
    qn = float(np.linalg.norm(q))
    if qn == 0.0:
        return complex(F @ down), 0.0, False
    modes = depth_modes(law, q, down)
    if modes.singular:
        if law.dimension == 2 or not retry:
            return 0j, 1.0, True
        # a degenerate wavevector (e.g. along a surface-ray family): average two
        # neighbours rotated slightly within the layer plane
        e = np.cross(down, q)
        e = e / np.linalg.norm(e)
        vals = [
            _normal_hat(law, q + sgn * 1e-6 * qn * e, down, F, src, depth, retry=False)
            for sgn in (1, -1)
        ]
        return (
            0.5 * (vals[0][0] + vals[1][0]),
            max(vals[0][1], vals[1][1]),
            vals[0][2] or vals[1][2],
        )
    kz = modes.kz
    keep = kz.imag >= -REAL_KZ_RTOL * qn  # real (propagating) or decaying with depth
    ill = bool(np.any(~keep))
    up = -down
    M = _bc_rows(law, modes.shapes[keep], up)
    rhs = np.concatenate([F, -src]).astype(complex)
    if M.shape[1] == 0:
        return 0j, 1.0, True
    amp, *_ = np.linalg.lstsq(M, rhs, rcond=None)
    misfit = float(np.linalg.norm(M @ amp - rhs) / max(np.linalg.norm(rhs), 1e-300))
    szz = np.einsum("mab,a,b->m", from_mandel(modes.shapes[keep], law.dimension), down, down)
    val = -np.sum(amp * szz * np.exp(1j * kz[keep] * depth))
    return complex(val), misfit, ill or misfit > 1e-6


def _fourier_1d(law, along, down, F, depth, n, half_width, width, grain, torque):
    dx = 2.0 * half_width / n
    s = -half_width + dx * np.arange(n)
    qs = 2 * np.pi * np.fft.fftfreq(n, dx)
    src = law.source(F, grain, torque)
    hat = np.zeros(n, dtype=complex)
    worst, ill = 0.0, False
    for i, q in enumerate(qs):
        v, m, bad = _normal_hat(law, q * along, down, F, src, depth)
        hat[i] = v * np.exp(-0.5 * (q * width) ** 2) * np.exp(1j * q * s[0])
        worst = max(worst, m)
        ill = ill or bad
    p = np.real(np.fft.ifft(hat)) / dx
    return s, p, {"residual": worst, "ill_posed": ill}


# --------------------------------------------------------------------- 3D
@dataclass(frozen=True)
class SurfaceResponse3D:
    """Transmitted normal force at one depth below a point load (3D continuum).

    Attributes
    ----------
    x, y : ndarray, shape (n,)
        Grid coordinates along ``along[0]`` and ``along[1]`` (load at the origin).
    pressure : ndarray, shape (n, n)
        ``-sigma_zz`` smoothed by a Gaussian of width ``width``, indexed
        ``[i, j] -> (x[i], y[j])``; compression positive, force per unit area.
    total : float
        Integral of ``pressure`` over the grid (``F . down`` when the whole load
        enters the bulk).
    residual : float
        Largest relative misfit of the top conditions over the wavevectors.
    ill_posed : bool
        Some wavevector needed a mode growing with depth, or the bulk modes could
        not carry the load (surface rays, elliptic law).
    """

    x: np.ndarray
    y: np.ndarray
    pressure: np.ndarray
    depth: float
    width: float
    along: np.ndarray
    down: np.ndarray
    total: float
    residual: float
    ill_posed: bool

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "x": self.x.tolist(),
            "y": self.y.tolist(),
            "pressure": self.pressure.tolist(),
            "depth": self.depth,
            "width": self.width,
            "along": self.along.tolist(),
            "down": self.down.tolist(),
            "total": self.total,
            "residual": self.residual,
            "ill_posed": self.ill_posed,
        }


def characteristic_cone(analysis: PeriodicAnalysis, layer_vectors, n_azimuth: int = 90) -> dict:
    """Characteristic roots ``k_z = s(phi) |q|`` and the ray cone below a 3D point load.

    For every azimuth ``phi`` of the in-layer wavevector ``q = |q| (cos phi, sin phi)``
    (components along the layer basis) the real roots ``s`` of
    ``det Q(q_hat + s down) = 0`` give depth modes ``exp(i |q| (q_hat.x + s z))``.
    By stationary phase, a branch ``omega(q) = s(phi) |q|`` concentrates the
    response at depth ``z`` on the curve ``x = -z grad omega``; ``cone`` lists these
    lateral offsets at unit depth.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        Analysis of a 3D array.
    layer_vectors : array_like, shape (2, 3)
        Cartesian layer vectors; ``down = -(L_1 x L_2)/|L_1 x L_2|``.
    n_azimuth : int
        Number of azimuths in ``[0, 2 pi)``.

    Returns
    -------
    dict
        ``azimuth`` (n,), ``slopes`` (n, m) real roots sorted (NaN where complex or
        absent), ``cone`` (n, m, 2) offsets at unit depth, ``complex_roots`` (n,)
        counts, ``form`` the characteristic form of the analysis.
    """
    law = continuum_law(analysis)
    if law.dimension != 3:
        raise AnalysisError("characteristic_cone is for 3D arrays")
    along, down = frame_from_vectors(layer_vectors)
    phis = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    m = law.dimension + len(law.T)

    def roots(phi: float) -> tuple[np.ndarray, int]:
        qh = np.cos(phi) * along[0] + np.sin(phi) * along[1]
        md = depth_modes(law, qh, down)
        if md.singular:
            return np.zeros(0), 0
        re = md.kz[np.abs(md.kz.imag) <= 1e-7 * (1 + np.abs(md.kz))].real
        return np.sort(re), int(len(md.kz) - len(re))

    slopes = np.full((n_azimuth, m), np.nan)
    ncomplex = np.zeros(n_azimuth, dtype=int)
    for i, phi in enumerate(phis):
        r, c = roots(phi)
        slopes[i, : len(r)] = r[:m]
        ncomplex[i] = c
    # grad omega: omega = s(phi)|q|  ->  grad = s q_hat + s'(phi) phi_hat
    dphi = 1e-5
    cone = np.full((n_azimuth, m, 2), np.nan)
    for i, phi in enumerate(phis):
        r0 = slopes[i]
        rp, _ = roots(phi + dphi)
        rm, _ = roots(phi - dphi)
        qh = np.array([np.cos(phi), np.sin(phi)])
        ph = np.array([-np.sin(phi), np.cos(phi)])
        for j, s in enumerate(r0):
            if not np.isfinite(s) or len(rp) == 0 or len(rm) == 0:
                continue
            sp = rp[np.argmin(np.abs(rp - s))]
            sm = rm[np.argmin(np.abs(rm - s))]
            ds = (sp - sm) / (2 * dphi)
            cone[i, j] = -(s * qh + ds * ph)
    return {
        "azimuth": phis,
        "slopes": slopes,
        "cone": cone,
        "complex_roots": ncomplex,
        "along": along,
        "down": down,
        "form": analysis.characteristic_form,
    }


def surface_response_3d(
    analysis: PeriodicAnalysis,
    layer_vectors,
    depth: float,
    grid: int | tuple[int, float] = 64,
    *,
    load_direction: Sequence[float] | None = None,
    width: float | None = None,
    grain: int = 0,
    torque: Sequence[float] | None = None,
) -> SurfaceResponse3D:
    """Transmitted normal force at ``depth`` below a point load on a 3D half-space.

    For every in-layer wavevector ``q`` of an FFT grid the depth modes
    ``sigma_i exp(i (q.x + k_i z))`` of the continuum law are found
    (:func:`depth_modes`); the modes that do not grow with depth (real ``k_z``, or
    ``Im k_z > 0``) are combined to meet the top conditions ``sigma.up = F`` (and
    ``T . up : sigma = -s`` for a differential law) in the least-squares sense,
    ``-sigma_zz`` is propagated to ``depth``, smoothed by ``exp(-|q|^2 w^2 / 2)``
    and transformed back.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        Analysis of a 3D array with a square law.
    layer_vectors : array_like, shape (2, 3)
        Cartesian layer vectors (the top is on the side of ``L_1 x L_2``).
    depth : float
        Depth below the surface (length units of the array).
    grid : int or (int, float)
        Number of grid points per side, optionally with the half-width of the
        square window (default half-width ``2 * depth + 6 * width``, enough for
        cones with lateral spread up to 2 at unit depth; wider cones wrap around).
    load_direction : array_like, optional
        Direction of the unit load (default ``down``).
    width : float, optional
        Gaussian smoothing width (default two grid spacings).
    grain : int
        Loaded grain.
    torque : array_like, optional
        Torque applied with the force.

    Returns
    -------
    SurfaceResponse3D

    Notes
    -----
    Rays lying in the surface (for example the in-plane chains of a simple cubic
    array) are not modelled: a load component they would carry shows up as a
    boundary misfit (``residual``) and a ``total`` below ``F . down``.
    """
    law = continuum_law(analysis)
    if law.dimension != 3:
        raise AnalysisError("surface_response_3d is for 3D arrays; use GreensFunction2D in 2D")
    along, down = frame_from_vectors(layer_vectors)
    F = down if load_direction is None else _unit(load_direction, "load_direction")
    if isinstance(grid, (tuple, list)):
        n, half = int(grid[0]), float(grid[1])
    else:
        n, half = int(grid), None
    if n < 4:
        raise InputError("grid", "needs at least 4 points per side")
    if half is None:
        w0 = width if width is not None else 0.05 * max(depth, 1.0)
        half = 2.0 * depth + 6.0 * w0
    dx = 2.0 * half / n
    w = 2.0 * dx if width is None else float(width)
    x = -half + dx * np.arange(n)
    qs = 2 * np.pi * np.fft.fftfreq(n, dx)
    src = law.source(F, grain, torque)
    hat = np.zeros((n, n), dtype=complex)
    worst, ill = 0.0, False
    for i, q1 in enumerate(qs):
        for j, q2 in enumerate(qs):
            qc = q1 * along[0] + q2 * along[1]
            v, m, bad = _normal_hat(law, qc, down, F, src, depth)
            hat[i, j] = v * np.exp(-0.5 * (q1**2 + q2**2) * w**2 + 1j * (q1 + q2) * x[0])
            worst = max(worst, m)
            ill = ill or bad
    p = np.real(np.fft.ifft2(hat)) / dx**2
    return SurfaceResponse3D(
        x=x,
        y=x.copy(),
        pressure=p,
        depth=float(depth),
        width=w,
        along=along,
        down=down,
        total=float(np.sum(p) * dx**2),
        residual=worst,
        ill_posed=ill,
    )


#: Tolerance of the span test of :func:`uniaxial_ray_directions`.
SPAN_TOL = 1e-9


def uniaxial_ray_directions(analysis: PeriodicAnalysis, tol: float = SPAN_TOL) -> np.ndarray:
    """Directions ``t_i`` whose uniaxial stresses ``t_i t_i`` span the supported stresses.

    For a 3D GL or FPA law the supported stresses are a 3-dimensional subspace ``S``;
    when ``S = span{t_1 t_1, t_2 t_2, t_3 t_3}`` with independent ``t_i`` (frictionless
    spheres: the contact directions), any supported stress is
    ``sigma = sum_i f_i t_i t_i``, force balance ``div sigma = 0`` reads
    ``t_i . grad f_i = 0`` and the characteristics are the three lines along the
    ``t_i``. Otherwise (a generic 3-dimensional ``S`` holds no uniaxial stress) the
    characteristics of a point load fill a cone (:func:`characteristic_cone`).

    The candidate directions are the contact branch vectors and contact normals of
    the array; a candidate is kept when ``t t`` lies in ``S`` to ``tol`` (Frobenius, for
    unit ``t``), and the kept ones must be three independent directions spanning
    ``S`` to ``tol``. The test is conservative: a uniaxial basis of ``S`` along other
    directions is not searched for.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        Analysis of a 3D array.
    tol : float
        Tolerance of the membership and span tests.

    Returns
    -------
    ndarray, shape (3, 3)
        The unit directions ``t_i`` (rows, sign arbitrary).

    Raises
    ------
    AnalysisError
        When the law is not GL/FPA in 3D or its supported stresses are not spanned by
        three independent uniaxial stresses along contact directions (the message says
        which).
    """
    an = analysis.compute()
    a = an.array
    d = a.dimension
    if d != 3:
        raise AnalysisError("uniaxial_ray_directions is for 3D arrays")
    cls = an.class_
    if cls not in ("GL", "FPA"):
        raise AnalysisError(
            f"the array is {cls}: rays along isolated lines are predicted for 3D GL/FPA "
            "laws only (three supported stress components)"
        )
    D = d * (d + 1) // 2
    S = to_mandel(an.allowed_stresses).reshape(-1, D).T  # (D, s), orthonormal columns
    s = S.shape[1]
    cand = np.vstack([np.asarray(a.branch_vectors, float), np.asarray(a.normals, float)])
    nrm = np.linalg.norm(cand, axis=1)
    cand = cand[nrm > 0] / nrm[nrm > 0, None]
    kept: list[np.ndarray] = []
    for t in cand:
        if any(abs(abs(float(t @ u)) - 1.0) <= tol for u in kept):
            continue
        tt = to_mandel(np.outer(t, t))
        if np.linalg.norm(tt - S @ (S.T @ tt)) <= tol:
            kept.append(t)
    if len(kept) != s:
        raise AnalysisError(
            f"the supported stresses are not spanned by uniaxial stresses t t along "
            f"contact directions ({len(kept)} such directions for {s} stress components): "
            "the characteristics of a point load form a cone (see characteristic_cone), "
            "not isolated rays"
        )
    T = np.array(kept)
    M = np.array([to_mandel(np.outer(t, t)) for t in T]).T  # (D, s)
    sv = np.linalg.svd(M, compute_uv=False)
    if sv[-1] <= tol * sv[0] or abs(np.linalg.det(T)) <= tol:
        raise AnalysisError(
            "the uniaxial stresses along the contact directions are coplanar or "
            "dependent: the rays are not fixed by force balance"
        )
    # span equality: S has dimension s and M spans an s-dimensional subspace of S
    if np.linalg.norm(M - S @ (S.T @ M)) > tol * np.sqrt(s):
        raise AnalysisError("the uniaxial stresses along the contact directions leave S")
    return T


def predicted_rays_3d(
    analysis: PeriodicAnalysis,
    layer_vectors,
    load_direction: Sequence[float] | None = None,
) -> list[dict]:
    """Rays of the continuum point-load solution on a 3D half-space, where they are lines.

    Where the supported stresses are ``span{t_i t_i}`` of three independent directions
    (:func:`uniaxial_ray_directions`), a point force ``F`` on the top is carried by
    three rays from the load point along ``t_i`` (oriented into the slab), with the
    amplitudes fixed uniquely by force balance ``F = sum_i f_i t_i``; ray ``i`` carries
    the share ``f_i (t_i . down) / (F . down)`` of the transmitted normal force.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        Analysis of a 3D array.
    layer_vectors : array_like, shape (2, 3)
        Cartesian layer vectors; ``down = -(L_1 x L_2)/|L_1 x L_2|``.
    load_direction : array_like, shape (3,), optional
        Direction of the unit load (default ``down``); it must push into the slab.

    Returns
    -------
    list of dict
        One dict per ray carrying force: ``direction`` (unit, into the slab, or in the
        surface plane for a surface ray), ``share``, ``amplitude`` (``f``, compression
        positive), ``tension``, ``surface`` (ray parallel to the layers, share 0),
        ``polar_deg`` (angle from ``down``) and ``force_direction`` (the force a ray
        transmits, along ``sign(f) t``). Rays along the surface with zero amplitude are
        left out.

    Raises
    ------
    AnalysisError
        When the characteristics are not three isolated lines (cone-shaped
        characteristics of aspherical grains, DL or mixed laws, no square law).
    InputError
        For a load not pushing into the slab.
    """
    an = analysis.compute()
    if an.array.dimension != 3:
        raise AnalysisError("predicted_rays_3d is for 3D arrays; use predicted_rays in 2D")
    continuum_law(an)  # raises without a square law
    T = uniaxial_ray_directions(an)
    along, down = frame_from_vectors(layer_vectors)
    F = down if load_direction is None else _unit(load_direction, "load_direction")
    Fd = float(F @ down)
    if Fd <= AMPLITUDE_TOL:
        raise InputError("load_direction", "must push into the slab (positive along down)")
    dirs, surface = [], []
    for t in T:
        c = float(t @ down)
        if abs(c) <= SURFACE_RAY_TOL:
            t = t - c * down
            t = t / np.linalg.norm(t)
            surface.append(True)
        else:
            t = t if c > 0 else -t
            surface.append(False)
        dirs.append(t)
    A = np.array(dirs).T
    f = np.linalg.solve(A, F)
    rays = []
    for t, fi, surf in zip(dirs, f, surface, strict=True):
        if surf:
            if abs(fi) <= AMPLITUDE_TOL:
                continue
            if fi < 0:
                t, fi = -t, -fi
        fd = t * np.sign(fi) if fi != 0 else t
        rays.append(
            {
                "direction": [float(v) + 0.0 for v in t],
                "share": float(fi * (t @ down) / Fd),
                "amplitude": float(fi),
                "tension": bool(fi < -AMPLITUDE_TOL),
                "surface": bool(surf),
                "polar_deg": float(np.degrees(np.arccos(np.clip(t @ down, -1.0, 1.0)))),
                "force_direction": [float(v) + 0.0 for v in fd],
            }
        )
    return rays


__all__ = [
    "ContinuumLaw",
    "DepthModes",
    "GreensFunction2D",
    "RaySolution",
    "SurfaceResponse3D",
    "characteristic_cone",
    "continuum_law",
    "depth_modes",
    "predicted_rays",
    "predicted_rays_3d",
    "solve_rays",
    "surface_response_3d",
    "uniaxial_ray_directions",
]
