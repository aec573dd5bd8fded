"""2D: the rays of a point load on a half-plane and its smoothed Green's function."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import AnalysisError, InputError
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.transmission.continuum.fourier import _fourier_1d
from granstress.transmission.continuum.law import (
    AMPLITUDE_TOL,
    SURFACE_RAY_TOL,
    ContinuumLaw,
    _unit,
    continuum_law,
)
from granstress.transmission.dispersion import frame_from_vectors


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
