"""Principal-stress ratios, the paper's friction coefficient and Mohr-Coulomb.

Sign convention: granstress stresses are tensile-positive, so a compressed packing
has negative principal stresses. The functions here work with magnitudes: for a
state whose principal stresses share a sign, ``s1 >= s2 > 0`` denote the larger
and smaller magnitudes (in 3D the largest and smallest, as in Mohr-Coulomb). The
ratio ``r = s1 / s2 >= 1``.

Paper eq. 16 defines

    mu = (s1 - s2) / (2 sqrt(s1 s2)) = (r - 1) / (2 sqrt(r)),

inverted by ``r = (mu + sqrt(1 + mu^2))^2``. The Mohr circle of the state has
centre ``(s1 + s2)/2`` and radius ``(s1 - s2)/2``; the line through the origin
tangent to it makes the angle phi with ``sin(phi) = (s1 - s2)/(s1 + s2) =
(r - 1)/(r + 1)`` (cohesionless Mohr-Coulomb). Then ``cos(phi) = 2 sqrt(r)/(r + 1)``
and ``tan(phi) = (r - 1)/(2 sqrt(r)) = mu``: the paper's mu is the Mohr-Coulomb
friction coefficient ``tan(phi)`` of the state, mobilised on the planes at
``45 deg - phi/2`` from the major principal axis (``r = tan^2(45 deg + phi/2)``).

For a 2D linear law ``N : sigma = 0`` (GL or FPA) the ratio is not fixed: it
depends on the orientation of the principal axes. :func:`law_friction` gives the
range: with ``N = n0 I + nu (e e - e' e')`` (``nu >= 0``), principal axes at angle
theta to e give ``sin(phi) = |n0| / (nu |cos 2 theta|)``. The smallest mobilised
angle, ``sin(phi_min) = |n0| / nu``, is reached with the principal axes along the
eigenvectors of N, the major one along the eigenvector of smaller ``|eigenvalue|``;
at that state the characteristic rays of the law lie at ``+-(45 deg - phi_min/2)``
from the major axis, i.e. along its Mohr-Coulomb slip lines. No state with
principal stresses of one sign exists when ``|n0| > nu`` (N definite, elliptic). In
FPA (``n0 = 0``) phi_min = 0 (isotropic states) and every anisotropic state has
its principal axes fixed at 45 degrees to the eigenvectors of N, along the rays,
with any ratio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granstress.core.errors import InputError

__all__ = [
    "LawFriction",
    "angle_from_ratio",
    "law_friction",
    "mu_from_angle",
    "mu_from_ratio",
    "mu_from_stress",
    "principal_magnitudes",
    "ratio_for_orientation",
    "ratio_from_angle",
    "ratio_from_mu",
]


def _pos(name: str, x) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError(name, "must be finite and > 0")
    return a


def principal_magnitudes(sigma) -> tuple[float, float]:
    """Largest and smallest principal-stress magnitudes ``(s1, s2)`` of a state.

    Parameters
    ----------
    sigma : array_like, shape (d, d)
        Symmetric stress (tensile-positive); its principal stresses must all have
        the same sign (all compressive or all tensile) and be non-zero.

    Returns
    -------
    s1, s2 : float
        ``s1 >= s2 > 0``.

    Raises
    ------
    InputError
        If the principal stresses do not share a sign (mu and phi are undefined).
    """
    S = np.asarray(sigma, dtype=float)
    if S.ndim != 2 or S.shape[0] != S.shape[1]:
        raise InputError("sigma", "must be a square matrix")
    w = np.linalg.eigvalsh(0.5 * (S + S.T))
    scale = float(np.max(np.abs(w)))
    if scale == 0 or not (np.all(w < -1e-14 * scale) or np.all(w > 1e-14 * scale)):
        raise InputError("sigma", "principal stresses must be non-zero and of one sign")
    m = np.abs(w)
    return float(m.max()), float(m.min())


def mu_from_ratio(r):
    """Paper eq. 16 from the ratio ``r = s1/s2``: ``(r - 1)/(2 sqrt(r))``.

    Parameters
    ----------
    r : float or array_like
        Ratio of principal-stress magnitudes (> 0; ``r < 1`` gives ``-mu(1/r)``).

    Returns
    -------
    float or ndarray
    """
    r = _pos("ratio", r)
    return (r - 1.0) / (2.0 * np.sqrt(r))


def ratio_from_mu(mu):
    """Inverse of :func:`mu_from_ratio`: ``r = (mu + sqrt(1 + mu^2))^2``."""
    mu = np.asarray(mu, dtype=float)
    return (mu + np.sqrt(1.0 + mu * mu)) ** 2


def mu_from_stress(sigma) -> float:
    """Paper eq. 16 for a stress tensor: ``(s1 - s2)/(2 sqrt(s1 s2))`` on magnitudes."""
    s1, s2 = principal_magnitudes(sigma)
    return (s1 - s2) / (2.0 * np.sqrt(s1 * s2))


def angle_from_ratio(r):
    """Mohr-Coulomb friction angle of a state: ``asin((r - 1)/(r + 1))`` (radians)."""
    r = _pos("ratio", r)
    return np.arcsin((r - 1.0) / (r + 1.0))


def ratio_from_angle(phi):
    """Ratio of a state at friction angle phi: ``(1 + sin phi)/(1 - sin phi)``."""
    phi = np.asarray(phi, dtype=float)
    if np.any(np.abs(phi) >= np.pi / 2):
        raise InputError("phi", "must lie in (-pi/2, pi/2)")
    s = np.sin(phi)
    return (1.0 + s) / (1.0 - s)


def mu_from_angle(phi):
    """``tan(phi)``, equal to :func:`mu_from_ratio` of :func:`ratio_from_angle`."""
    return np.tan(np.asarray(phi, dtype=float))


@dataclass(frozen=True)
class LawFriction:
    """Friction mobilised by the states of a 2D linear law ``N : sigma = 0``.

    Attributes
    ----------
    fpa : bool
        ``Tr N = 0`` (isotropic stress allowed).
    elliptic : bool
        N definite: no state with principal stresses of one sign.
    sin_phi_min : float
        ``|n0| / nu`` (inf for a multiple of the identity).
    phi_min : float
        Smallest mobilised Mohr-Coulomb angle (radians; nan when elliptic).
    mu_min : float
        ``tan(phi_min)`` (nan when elliptic).
    ratio_min : float
        Smallest principal ratio ``s1/s2`` (nan when elliptic).
    major_axis : ndarray
        Unit major principal direction of the minimal state (the eigenvector of N
        of smaller ``|eigenvalue|``). In FPA: one of the two fixed principal axes.
    ray_half_angle : float
        ``pi/4 - phi_min/2``: half the angle between the characteristic rays,
        measured from ``major_axis`` (nan when elliptic).
    """

    fpa: bool
    elliptic: bool
    sin_phi_min: float
    phi_min: float
    mu_min: float
    ratio_min: float
    major_axis: np.ndarray
    ray_half_angle: float


def law_friction(N, tol: float = 1e-10) -> LawFriction:
    """Range of principal ratios allowed by a 2D linear law ``N : sigma = 0``.

    Parameters
    ----------
    N : array_like, shape (2, 2) or (1, 2, 2)
        The constitutive equation (any normalisation; only its symmetric part
        counts).
    tol : float
        Relative tolerance for ``Tr N = 0`` and for N being a multiple of I.

    Returns
    -------
    LawFriction
    """
    N = np.asarray(N, dtype=float).reshape(2, 2)
    N = 0.5 * (N + N.T)
    scale = float(np.linalg.norm(N))
    if scale == 0:
        raise InputError("N", "must not be zero")
    N = N / scale
    n0 = 0.5 * float(np.trace(N))
    w, V = np.linalg.eigh(N)  # ascending
    nu = 0.5 * float(w[1] - w[0])
    fpa = abs(n0) <= tol
    if nu <= tol:
        return LawFriction(False, True, np.inf, np.nan, np.nan, np.nan, V[:, 0], np.nan)
    sin_phi = abs(n0) / nu if not fpa else 0.0
    elliptic = sin_phi > 1.0
    major = V[:, int(np.argmin(np.abs(w)))]
    if elliptic:
        return LawFriction(fpa, True, sin_phi, np.nan, np.nan, np.nan, major, np.nan)
    phi = float(np.arcsin(sin_phi))
    return LawFriction(
        fpa,
        False,
        sin_phi,
        phi,
        float(np.tan(phi)),
        float((1 + sin_phi) / (1 - sin_phi)) if sin_phi < 1 else np.inf,
        major,
        float(np.pi / 4 - phi / 2),
    )


def ratio_for_orientation(N, theta: float) -> float:
    """Principal ratio ``s1/s2`` (signed) allowed by ``N : sigma = 0`` at axis angle theta.

    With ``e1 = (cos theta, sin theta)`` and ``e2`` perpendicular, ``N : sigma =
    s1 e1.N.e1 + s2 e2.N.e2 = 0`` fixes ``s1/s2 = -(e2.N.e2)/(e1.N.e1)``. A positive
    value is a state of one sign (compressive or tensile); a negative one mixes
    tension and compression.

    Parameters
    ----------
    N : array_like, shape (2, 2) or (1, 2, 2)
    theta : float
        Angle of the principal direction e1 (radians).

    Returns
    -------
    float
        ``s1/s2``; ``inf`` when ``e1.N.e1 = 0`` (s2 = 0), ``nan`` when both vanish
        (any ratio).
    """
    N = np.asarray(N, dtype=float).reshape(2, 2)
    N = 0.5 * (N + N.T) / max(float(np.linalg.norm(N)), 1e-300)
    e1 = np.array([np.cos(theta), np.sin(theta)])
    e2 = np.array([-e1[1], e1[0]])
    n11 = float(e1 @ N @ e1)
    n22 = float(e2 @ N @ e2)
    if abs(n11) <= 1e-14:
        return np.nan if abs(n22) <= 1e-14 else np.inf
    return -n22 / n11
