"""3D: rays along isolated lines, where the supported stresses are spanned by three
uniaxial stresses along contact directions (frictionless spheres)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from granstress.core.errors import AnalysisError, InputError
from granstress.core.linalg import to_mandel
from granstress.periodic.analysis import PeriodicAnalysis
from granstress.transmission.continuum.law import (
    AMPLITUDE_TOL,
    SURFACE_RAY_TOL,
    _unit,
    continuum_law,
)
from granstress.transmission.dispersion import frame_from_vectors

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
    characteristics of a point load fill a cone
    (:func:`~granstress.transmission.continuum.halfspace.characteristic_cone`).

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
