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

The modules: :mod:`~granstress.transmission.continuum.law` (the law and the
tolerances), :mod:`~granstress.transmission.continuum.halfplane` (2D rays and the
Green's function), :mod:`~granstress.transmission.continuum.fourier` (depth modes, the
Fourier route), :mod:`~granstress.transmission.continuum.halfspace` (3D response and
characteristic cone) and :mod:`~granstress.transmission.continuum.rays3d` (3D rays along
lines). Every public name is importable from this package.
"""

from __future__ import annotations

from granstress.transmission.continuum.fourier import DepthModes, depth_modes
from granstress.transmission.continuum.halfplane import (
    GreensFunction2D,
    RaySolution,
    predicted_rays,
    solve_rays,
)
from granstress.transmission.continuum.halfspace import (
    SurfaceResponse3D,
    characteristic_cone,
    surface_response_3d,
)
from granstress.transmission.continuum.law import (
    AMPLITUDE_TOL,
    REAL_KZ_RTOL,
    SURFACE_RAY_TOL,
    ContinuumLaw,
    continuum_law,
)
from granstress.transmission.continuum.rays3d import (
    SPAN_TOL,
    predicted_rays_3d,
    uniaxial_ray_directions,
)

__all__ = [
    "AMPLITUDE_TOL",
    "REAL_KZ_RTOL",
    "SPAN_TOL",
    "SURFACE_RAY_TOL",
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
