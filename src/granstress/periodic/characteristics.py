"""Characteristics of force balance plus a constitutive law, at leading order in k.

The continuum operator acting on the Mandel coordinates of sigma is

    Q(k) = [ sigma -> sigma.k            (d rows, force balance, degree 1 in k)
             sigma -> N_j : sigma        (k-independent rows)
             sigma -> sum_b k_b T_jb : sigma  (differential law, degree 1 in k) ]

and ``det Q(k)`` is a homogeneous form of degree ``m = d + #T`` in k. Its real
zeros are the characteristic wavevectors; in 2D the stress-transmission rays are
the directions ``t`` perpendicular to them (a force chain along ``t`` carries a
uniaxial stress ``t t`` with ``(t t).k = 0``). A 2D form with non-real roots makes
the problem (partly) elliptic.

Numerical rule: a root ``s`` of the binary form in a chart is taken as real when
``|Im s| <= REAL_ROOT_TOL * (1 + |s|)``.

The type of a 2D law (hyperbolic, elliptic, partly elliptic, parabolic) is decided
in one place, :attr:`Characteristics2D.type`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from itertools import combinations_with_replacement
from typing import Any

import numpy as np

from granstress.core.linalg import sym_basis

__all__ = [
    "REAL_ROOT_TOL",
    "CharacteristicForm",
    "Characteristics2D",
    "characteristic_det",
    "characteristic_form",
    "characteristics_2d",
    "continuum_operator",
]

#: Tolerance for deciding that a root of the characteristic form is real.
REAL_ROOT_TOL = 1e-6


def continuum_operator(k: np.ndarray, N: np.ndarray, T: np.ndarray, d: int) -> np.ndarray:
    """Q(k), shape (d + nN + nT, D).

    Parameters
    ----------
    k : (d,) wavevector
    N : (nN, D) Mandel coordinates of the constitutive equations
    T : (nT, d, D) differential constitutive equations, ``sum_b k_b T[j, b] : sigma``
    """
    B = sym_basis(d)  # (D, d, d)
    fb = np.einsum("pab,b->ap", B, k)  # (d, D)
    rows = [fb]
    if len(N):
        rows.append(np.asarray(N).reshape(-1, B.shape[0]))
    if len(T):
        rows.append(np.einsum("jbp,b->jp", np.asarray(T), k))
    return np.vstack(rows)


def characteristic_det(k: np.ndarray, N: np.ndarray, T: np.ndarray, d: int) -> float:
    """det Q(k) (0 when Q is not square)."""
    Q = continuum_operator(np.asarray(k, float), N, T, d)
    if Q.shape[0] != Q.shape[1]:
        return 0.0
    return float(np.linalg.det(Q))


@dataclass(frozen=True, repr=False)
class Characteristics2D:
    """Characteristic directions of a 2D law.

    Attributes
    ----------
    degree : int
        Degree of the form det Q(k).
    coefficients : ndarray
        ``c_j`` of ``det Q(cos a, sin a) = sum_j c_j cos^(m-j) a sin^j a`` (max |c| = 1).
    wavevectors : ndarray (r, 2)
        Unit real characteristic wavevectors.
    rays : ndarray (r, 2)
        Unit ray directions t (perpendicular to the wavevectors), angle in [0, pi):
        the ``characteristic_directions`` of the analysis.
    complex_characteristics : int
        Number of non-real roots (elliptic part); the ``complex_characteristics`` of
        ``analyze --json`` (formerly the attribute ``complex_roots``, still readable).
    max_imag : float
        Largest |Im| among the roots accepted as real.
    """

    degree: int
    coefficients: np.ndarray
    wavevectors: np.ndarray
    rays: np.ndarray
    complex_characteristics: int
    max_imag: float

    @property
    def complex_roots(self) -> int:
        """Former name of ``complex_characteristics``."""
        return self.complex_characteristics

    @property
    def hyperbolic(self) -> bool:
        """All roots real and distinct directions present."""
        return self.complex_characteristics == 0 and len(self.rays) == self.degree

    @property
    def type(self) -> str:
        """``"hyperbolic"`` (every characteristic real and distinct), ``"elliptic"``
        (none real), ``"partly elliptic"`` (some real, some complex) or ``"parabolic"``
        (every root real, some repeated)."""
        n_real = len(self.rays)
        if self.hyperbolic:
            return "hyperbolic"
        if self.complex_characteristics == 0:
            return "parabolic"
        return "elliptic" if n_real == 0 else "partly elliptic"

    def describe(self) -> str:
        """One line: the type and the count of real and complex characteristics."""
        n_real = len(self.rays)
        c = self.complex_characteristics
        kind = self.type
        if kind == "hyperbolic":
            return f"hyperbolic: {n_real} real characteristic direction(s)"
        if kind == "elliptic":
            return f"elliptic: no real characteristics ({c} complex roots)"
        if kind == "partly elliptic":
            return (
                f"partly elliptic: {n_real} real characteristic direction(s), {c} complex root(s)"
            )
        return f"parabolic: {n_real} distinct real direction(s) for degree {self.degree}"

    @property
    def angles_deg(self) -> np.ndarray:
        """Ray angles in degrees, in [0, 180)."""
        return np.degrees(np.arctan2(self.rays[:, 1], self.rays[:, 0])) % 180.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the names of ``analyze --json``)."""
        return {
            "degree": self.degree,
            "type": self.type,
            "hyperbolic": self.hyperbolic,
            "characteristic_directions": self.rays.tolist(),
            "ray_angles_deg": self.angles_deg.tolist(),
            "complex_characteristics": int(self.complex_characteristics),
            "coefficients": self.coefficients.tolist(),
            "max_imag": self.max_imag,
        }

    def __repr__(self) -> str:
        angles = ", ".join(f"{a:.3f}" for a in self.angles_deg)
        return (
            f"<Characteristics2D degree {self.degree}, {self.type}: rays at [{angles}] deg, "
            f"{self.complex_characteristics} complex>"
        )


def _canonical(t: np.ndarray) -> np.ndarray:
    """Unit vector of the line through t with angle in [0, pi) (angles within 1e-9
    of pi are folded to 0)."""
    t = t / np.linalg.norm(t)
    ang = np.arctan2(t[1], t[0]) % np.pi
    if np.pi - ang < 1e-9:
        ang = 0.0
    return np.array([np.cos(ang), np.sin(ang)])


def characteristics_2d(N: np.ndarray, T: np.ndarray) -> Characteristics2D | None:
    """Rays of a 2D law (None when the system force balance + law is not square)."""
    d = 2
    nN = len(N)
    nT = len(T)
    if d + nN + nT != 3:
        return None
    m = d + nT

    def f(a: float) -> float:
        return characteristic_det(np.array([np.cos(a), np.sin(a)]), N, T, d)

    # coefficients of the binary form from m + 1 samples
    angs = np.pi * (np.arange(m + 1) + 0.5) / (m + 1)
    V = np.array([[np.cos(a) ** (m - j) * np.sin(a) ** j for j in range(m + 1)] for a in angs])
    vals = np.array([f(a) for a in angs])
    c = np.linalg.solve(V, vals)
    scale = np.max(np.abs(c))
    if scale == 0 or not np.isfinite(scale):
        return Characteristics2D(m, c, np.zeros((0, 2)), np.zeros((0, 2)), 0, 0.0)
    c = c / scale
    # chart: rotate so that the direction alpha + pi/2 is far from a root
    grid = np.linspace(0, np.pi, 181)[:-1]
    fv = np.array([abs(f(a)) for a in grid])
    alpha = grid[int(np.argmax(fv))] - np.pi / 2
    # p(s) = f_rot(1, s) where k = rot(alpha) @ (1, s)
    samples = np.linspace(-1.0, 1.0, m + 1)
    pv = []
    for s in samples:
        kk = np.array([1.0, s])
        ca, sa = np.cos(alpha), np.sin(alpha)
        kr = np.array([ca * kk[0] - sa * kk[1], sa * kk[0] + ca * kk[1]])
        pv.append(characteristic_det(kr, N, T, d))
    poly = np.polyfit(samples, np.array(pv) / scale, m)
    roots = np.roots(poly)
    wv, rays = [], []
    n_complex = 0
    max_im = 0.0
    for s in roots:
        if abs(s.imag) <= REAL_ROOT_TOL * (1 + abs(s)):
            max_im = max(max_im, abs(s.imag))
            kk = np.array([1.0, s.real])
            ca, sa = np.cos(alpha), np.sin(alpha)
            kr = np.array([ca * kk[0] - sa * kk[1], sa * kk[0] + ca * kk[1]])
            kr /= np.linalg.norm(kr)
            wv.append(kr)
            rays.append(_canonical(np.array([-kr[1], kr[0]])))
        else:
            n_complex += 1
    order = np.argsort([np.arctan2(r[1], r[0]) for r in rays]) if rays else []
    rays_a = np.array(rays).reshape(-1, 2)[order] if rays else np.zeros((0, 2))
    wv_a = np.array(wv).reshape(-1, 2)[order] if wv else np.zeros((0, 2))
    return Characteristics2D(m, c, wv_a, rays_a, n_complex, max_im)


def monomials(d: int, m: int) -> list[tuple[int, ...]]:
    """Exponent tuples of the homogeneous monomials of degree m in d variables."""
    out = []
    for combo in combinations_with_replacement(range(d), m):
        e = [0] * d
        for i in combo:
            e[i] += 1
        out.append(tuple(e))
    return out


@dataclass(frozen=True, eq=False, repr=False)
class CharacteristicForm(Mapping):
    """det Q(k) as a homogeneous polynomial in k: the characteristic cone in 3D.

    Reads also as the mapping ``{"degree", "terms", "fit_residual"}`` of
    ``analyze --json`` (``form["terms"]``, ``form.get("degree")``).

    Attributes
    ----------
    degree : int
        Degree m = d + (number of differential equations).
    terms : dict
        Monomial (``"kx^2 ky"``) -> coefficient, normalised to max |c| = 1; terms
        below 1e-12 are left out.
    fit_residual : float
        Relative residual of the least-squares fit on random unit vectors.
    dimension : int
        d.
    """

    degree: int
    terms: dict[str, float]
    fit_residual: float
    dimension: int = 3

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``characteristic_form`` of ``analyze --json``)."""
        return {"degree": self.degree, "terms": dict(self.terms), "fit_residual": self.fit_residual}

    def __getitem__(self, key: str) -> Any:
        return self.to_dict()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(("degree", "terms", "fit_residual"))

    def __len__(self) -> int:
        return 3

    def __call__(self, k: np.ndarray) -> float:
        """The form at the wavevector ``k`` (shape (d,))."""
        names = ("kx", "ky", "kz")
        k = np.asarray(k, dtype=float)
        total = 0.0
        for label, c in self.terms.items():
            v = c
            for factor in label.split():
                name, _, power = factor.partition("^")
                v *= k[names.index(name)] ** (int(power) if power else 1)
            total += v
        return float(total)

    def polynomial(self) -> str:
        """The form as text, ``+0.5000 kx^2 ...`` (``"0"`` when it vanishes)."""
        return " ".join(f"{c:+.4f} {m}" for m, c in self.terms.items()) or "0"

    def __repr__(self) -> str:
        return (
            f"<CharacteristicForm degree {self.degree}, {len(self.terms)} terms, "
            f"fit residual {self.fit_residual:.1e}>"
        )


def characteristic_form(
    N: np.ndarray, T: np.ndarray, d: int, seed: int = 0
) -> CharacteristicForm | None:
    """Coefficients of det Q(k) as a homogeneous polynomial (3D cone; 2D too).

    Returns a :class:`CharacteristicForm` (``degree`` m, ``terms``
    ``{"kx^a ky^b kz^c": coeff}`` with the coefficients normalised to max |c| = 1,
    fitted by least squares on random unit vectors (seeded), and the relative fit
    residual); None when force balance and the law do not form a square system.
    """
    D = d * (d + 1) // 2
    nN, nT = len(N), len(T)
    if d + nN + nT != D:
        return None
    m = d + nT
    mons = monomials(d, m)
    rng = np.random.default_rng(seed)
    K = rng.normal(size=(3 * len(mons), d))
    K /= np.linalg.norm(K, axis=1)[:, None]
    A = np.array([[np.prod(k ** np.array(e)) for e in mons] for k in K])
    b = np.array([characteristic_det(k, N, T, d) for k in K])
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    resid = float(np.linalg.norm(A @ coef - b) / max(np.linalg.norm(b), 1e-300))
    sc = np.max(np.abs(coef))
    if sc > 0:
        coef = coef / sc
    names = ("kx", "ky", "kz")
    terms = {}
    for e, cval in zip(mons, coef, strict=True):
        if abs(cval) > 1e-12:
            label = " ".join(f"{names[i]}^{p}" if p > 1 else names[i] for i, p in enumerate(e) if p)
            terms[label] = float(cval)
    return CharacteristicForm(m, terms, resid, d)
