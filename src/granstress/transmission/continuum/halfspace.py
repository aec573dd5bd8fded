"""3D: the transmitted normal force below a point load on a half-space (Fourier
route) and the characteristic cone of its roots."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import AnalysisError, InputError
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.transmission.continuum.fourier import _normal_hat, depth_modes
from granstress.transmission.continuum.law import (
    _unit,
    continuum_law,
)
from granstress.transmission.dispersion import frame_from_vectors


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
