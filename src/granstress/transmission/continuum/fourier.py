"""The Fourier route: depth modes of the continuum law at one in-layer wavevector and
the transmitted normal force they carry below a point load (an independent check of the
rays in 2D, the solution itself in 3D)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from granstress.core.linalg import from_mandel
from granstress.transmission.continuum.law import (
    REAL_KZ_RTOL,
    ContinuumLaw,
)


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
