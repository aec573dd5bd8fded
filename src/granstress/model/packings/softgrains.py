"""The soft frictionless grains of the jamming protocol and their energy.

Grains are soft disks (d = 2) or spheres (d = 3) in a periodic cubic box of side
``L``, a 50:50 mixture of diameters 1 and ``polydispersity``. Two grains ``i, j``
at distance ``r < s = R_i + R_j`` repel with the pair energy

    U(r) = (eps / alpha) (1 - r / s)**alpha,     eps = 1,

``alpha = 2`` (harmonic) or ``alpha = 5/2`` (Hertzian), so that the normal force is
``f = (1 / s) (1 - r / s)**(alpha - 1)`` (O'Hern, Silbert, Liu and Nagel, Phys. Rev.
E 68, 011306, 2003). Lengths are in units of the small diameter, energies in
``eps``, pressures in ``eps / d_small**d``.

:class:`SoftDisks` holds the radii and the box with a periodic ``cKDTree``
neighbour list (with a skin, rebuilt when a grain has moved by half the skin) and
gives forces, contacts, energy, Love-Weber pressure and the sparse Hessian,
vectorised over contacts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from granstress.core.errors import InputError
from granstress.model.packings.spheres import rattler_threshold, remove_rattlers

#: Force-law exponents alpha of U = (1 - r/s)**alpha / alpha.
LAWS: dict[str, float] = {"harmonic": 2.0, "hertz": 2.5}

#: Default ratio of the large to the small diameter (50:50 bidisperse mixture).
DEFAULT_POLYDISPERSITY = 1.4

#: Two grains are in contact when their overlap ``1 - r/s`` exceeds this (named
#: threshold of the contact decision; zero: any overlap counts).
CONTACT_OVERLAP_TOL = 0.0

#: Jamming packing fractions of the bidisperse 1:1.4 mixture (d = 2, 3; O'Hern et al.
#: 2003 find 0.842 and 0.648 for large systems), used for the first guess only ...
JAMMING_FRACTION = {2: 0.842, 3: 0.648}

#: ... with ``p = c (phi - phi_J)**(alpha - 1)`` and these prefactors c (law, d).
PRESSURE_PREFACTOR = {
    ("harmonic", 2): 0.3,
    ("harmonic", 3): 0.3,
    ("hertz", 2): 0.2,
    ("hertz", 3): 0.2,
}

#: Neighbour-list skin, in units of the small diameter.
SKIN = 0.3


def law_exponent(law: str) -> float:
    """The exponent alpha of a force law name.

    Raises
    ------
    InputError
        For an unknown law.
    """
    try:
        return LAWS[law]
    except KeyError:
        raise InputError("law", f"must be one of {', '.join(LAWS)}, got {law!r}") from None


def bidisperse_radii(n: int, ratio: float = DEFAULT_POLYDISPERSITY) -> np.ndarray:
    """Radii of a 50:50 mixture of diameters 1 and ``ratio``.

    Parameters
    ----------
    n : int
        Number of grains; the first ``n // 2`` are small.
    ratio : float
        Large over small diameter, ``>= 1``.

    Returns
    -------
    ndarray, shape (n,)
    """
    r = np.full(n, 0.5)
    r[n // 2 :] = 0.5 * ratio
    return r


def grain_volumes(radii: np.ndarray, d: int) -> np.ndarray:
    """Areas (d = 2) or volumes (d = 3) of the grains."""
    return np.pi * radii**2 if d == 2 else 4.0 / 3.0 * np.pi * radii**3


@dataclass
class SoftDisks:
    """Positions, radii and box of a soft-grain system, with a neighbour list.

    Parameters
    ----------
    radii : ndarray, shape (N,)
    box : float
        Side of the periodic cubic box.
    alpha : float
        Force-law exponent.
    dimension : int
    skin : float
        Neighbour-list skin.
    compiled : bool
        FIRE runs the compiled loops of :mod:`~granstress.model.packings.jamkernels`
        (the ``numba`` engine) rather than numpy (the ``numpy`` engine).
    """

    radii: np.ndarray
    box: float
    alpha: float
    dimension: int
    skin: float = SKIN
    compiled: bool = True
    _pairs: np.ndarray | None = None
    _ref: np.ndarray | None = None
    rebuilds: int = 0

    def __post_init__(self) -> None:
        self.radii = np.asarray(self.radii, dtype=float)
        self._sig_max = 2.0 * float(self.radii.max())

    # -- neighbour list
    def _build(self, x: np.ndarray) -> None:
        L = self.box
        cut = self._sig_max + self.skin
        if L <= 2.0 * cut:
            raise InputError(
                "grains", f"too few grains: the box ({L:.3g}) must exceed twice the cutoff"
            )
        xw = np.mod(x, L)
        xw[xw >= L] = 0.0  # mod can round up to L
        tree = cKDTree(xw, boxsize=L)
        P = tree.query_pairs(cut, output_type="ndarray").astype(np.int64).reshape(-1, 2)
        self._pairs = P
        self._pi = np.ascontiguousarray(P[:, 0])
        self._pj = np.ascontiguousarray(P[:, 1])
        self._B = None  # the incidence matrix of the numpy path, built when asked for
        self._inv_s = 1.0 / (self.radii[P[:, 0]] + self.radii[P[:, 1]])
        self._ref = x.copy()
        self.rebuilds += 1

    def pairs(self, x: np.ndarray) -> np.ndarray:
        """Candidate pairs (i < j) within the cutoff plus the skin, rebuilt when needed."""
        if self._ref is None or self._ref.shape != x.shape:
            self._build(x)
        else:
            disp = np.max(np.sum((x - self._ref) ** 2, axis=1))
            if disp > (0.5 * self.skin) ** 2:
                self._build(x)
        assert self._pairs is not None
        return self._pairs

    def neighbours(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The neighbour list for the compiled loops: ``(i, j, 1 / s, reference positions)``.

        Rebuilt when needed (as :meth:`pairs`); the reference positions are those of
        the last rebuild (a grain farther than half the skin from its reference
        position makes the list stale).
        """
        self.pairs(x)
        assert self._ref is not None
        return self._pi, self._pj, self._inv_s, self._ref

    def _incidence(self) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        if self._B is None:
            P = self._pairs
            n, m = len(self.radii), len(P)
            # incidence matrix: (B.T @ x)[c] = x[j] - x[i]; B @ f adds +f to j and -f to i
            rows = np.concatenate([P[:, 1], P[:, 0]])
            cols = np.concatenate([np.arange(m), np.arange(m)])
            vals = np.concatenate([np.ones(m), -np.ones(m)])
            self._B = sp.csr_matrix((vals, (rows, cols)), shape=(n, m))
            self._Bt = self._B.T.tocsr()
        return self._B, self._Bt

    def fast_forces(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """Net forces (N, d) and the mean contact force, without building the contacts.

        The same forces as :meth:`net_forces`, summed by a sparse product with the
        incidence matrix of the neighbour list (the inner loop of FIRE).
        """
        self.pairs(x)
        B, Bt = self._incidence()
        dx = Bt @ x
        dx -= self.box * np.rint(dx / self.box)
        r = np.sqrt(np.einsum("ij,ij->i", dx, dx))
        ov = 1.0 - r * self._inv_s
        np.maximum(ov, 0.0, out=ov)
        if self.alpha == 2.0:
            f = ov * self._inv_s
        else:
            f = ov ** (self.alpha - 1.0) * self._inv_s
        nc = np.count_nonzero(ov)
        fmean = float(f.sum()) / nc if nc else 0.0
        with np.errstate(invalid="ignore", divide="ignore"):
            w = np.where(ov > 0.0, f / r, 0.0)
        F = B @ (w[:, None] * dx)
        return F, fmean

    def invalidate(self) -> None:
        """Forget the neighbour list (after the box or the positions were rescaled)."""
        self._ref = None

    # -- contacts and forces
    def contacts(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Overlapping pairs and their geometry.

        Returns
        -------
        dict
            ``i, j`` (C,), ``dx`` (C, d) the branch vector from i to the nearest image
            of j, ``r`` (C,), ``s`` (C,) the contact distance, ``ov`` (C,) the overlap
            ``1 - r/s``, ``f`` (C,) the normal force.
        """
        P = self.pairs(x)
        i, j = P[:, 0], P[:, 1]
        dx = x[j] - x[i]
        dx -= self.box * np.round(dx / self.box)
        r = np.sqrt(np.einsum("ij,ij->i", dx, dx))
        s = self.radii[i] + self.radii[j]
        ov = 1.0 - r / s
        m = ov > CONTACT_OVERLAP_TOL
        i, j, dx, r, s, ov = i[m], j[m], dx[m], r[m], s[m], ov[m]
        f = ov ** (self.alpha - 1.0) / s
        return {"i": i, "j": j, "dx": dx, "r": r, "s": s, "ov": ov, "f": f}

    def net_forces(self, x: np.ndarray, c: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """Net force on every grain, shape (N, d)."""
        if c is None:
            c = self.contacts(x)
        n = len(self.radii)
        fv = (c["f"] / c["r"])[:, None] * c["dx"]  # force on j from i
        F = np.empty((n, self.dimension))
        for a in range(self.dimension):
            F[:, a] = np.bincount(c["j"], fv[:, a], minlength=n) - np.bincount(
                c["i"], fv[:, a], minlength=n
            )
        return F

    def energy(self, c: dict[str, np.ndarray]) -> float:
        """Total pair energy."""
        return float(np.sum(c["ov"] ** self.alpha) / self.alpha)

    def pressure(self, c: dict[str, np.ndarray]) -> float:
        """Love-Weber pressure ``sum f r / (d V)``."""
        return float(np.sum(c["f"] * c["r"]) / (self.dimension * self.box**self.dimension))

    def hessian(self, c: dict[str, np.ndarray]) -> sp.csr_matrix:
        """Sparse Hessian of the energy, shape (N d, N d)."""
        d = self.dimension
        n = len(self.radii)
        nrm = c["dx"] / c["r"][:, None]
        u1 = -c["f"]  # dU/dr
        u2 = (self.alpha - 1.0) * c["ov"] ** (self.alpha - 2.0) / c["s"] ** 2
        nn = nrm[:, :, None] * nrm[:, None, :]
        K = u2[:, None, None] * nn + (u1 / c["r"])[:, None, None] * (np.eye(d) - nn)
        a = np.arange(d)
        ri = (c["i"][:, None] * d + a)[:, :, None] + 0 * a
        rj = (c["j"][:, None] * d + a)[:, :, None] + 0 * a
        ci = np.swapaxes(ri, 1, 2)
        cj = np.swapaxes(rj, 1, 2)
        rows = np.concatenate([ri, rj, ri, rj]).ravel()
        cols = np.concatenate([ci, cj, cj, ci]).ravel()
        vals = np.concatenate([K, K, -K, -K]).ravel()
        return sp.csr_matrix((vals, (rows, cols)), shape=(n * d, n * d))


def backbone_mask(n: int, i: np.ndarray, j: np.ndarray, dimension: int) -> np.ndarray:
    """Grains left after removing rattlers iteratively (frictionless grains).

    The rattler rule of imported packings,
    :func:`~granstress.model.packings.spheres.remove_rattlers` with
    :func:`~granstress.model.packings.spheres.rattler_threshold`: a rattler has fewer
    than ``d + 1`` contacts; removing it removes its contacts, which may make new
    rattlers.

    Parameters
    ----------
    n : int
        Number of grains.
    i, j : ndarray of int, shape (C,)
        Contacts.
    dimension : int

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    keep, _ = remove_rattlers(n, i, j, rattler_threshold(dimension, False))
    return keep


def _scale(c: dict[str, np.ndarray]) -> float:
    """Mean contact force (the force unit of the residuals)."""
    return float(np.mean(c["f"])) if len(c["f"]) else 0.0


def _max_stiffness(system: SoftDisks, c: dict[str, np.ndarray]) -> float:
    """Largest normal stiffness d f / d r over the contacts (a bound on the spectrum)."""
    if len(c["f"]) == 0:
        return 1.0
    u2 = (system.alpha - 1.0) * c["ov"] ** (system.alpha - 2.0) / c["s"] ** 2
    return float(np.max(u2))


def roundoff_floor(system: SoftDisks, x: np.ndarray) -> float:
    """Residual that round-off of the positions alone can cause.

    Machine epsilon times the box side times the largest contact stiffness times
    the largest coordination, over the mean contact force.
    """
    c = system.contacts(x)
    if len(c["f"]) == 0:
        return 0.0
    n = len(system.radii)
    z_max = int(np.max(np.bincount(np.concatenate([c["i"], c["j"]]), minlength=n)))
    unit = _scale(c)
    eps = np.finfo(float).eps
    return float(eps * system.box * _max_stiffness(system, c) * max(z_max, 1) / unit)


def box_for_fraction(radii: np.ndarray, dimension: int, phi: float) -> float:
    """Side of the cubic box in which the grains fill the fraction ``phi``."""
    return float((np.sum(grain_volumes(radii, dimension)) / phi) ** (1.0 / dimension))


def initial_state(
    dimension: int,
    grains: int,
    pressure: float,
    law: str,
    polydispersity: float = DEFAULT_POLYDISPERSITY,
    seed: int = 0,
    fraction: float | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Radii, random positions and box of the protocol's first state.

    The packing fraction is the first guess ``phi_J + (p / c)**(1/(alpha-1))``
    (:data:`JAMMING_FRACTION`, :data:`PRESSURE_PREFACTOR`) unless ``fraction`` is given.

    Returns
    -------
    radii : ndarray, shape (N,)
    positions : ndarray, shape (N, d)
        Uniform in the box (seeded by ``seed``).
    box : float
    """
    d = dimension
    alpha = law_exponent(law)
    radii = bidisperse_radii(int(grains), polydispersity)
    if fraction is None:
        key = (law, d)
        fraction = JAMMING_FRACTION[d] + (pressure / PRESSURE_PREFACTOR[key]) ** (1 / (alpha - 1))
    L = box_for_fraction(radii, d, fraction)
    x = np.random.default_rng(seed).uniform(0.0, L, size=(int(grains), d))
    return radii, x, L


def _check_inputs(
    dimension: int, grains: int, pressure: float, polydispersity: float, pressure_rtol: float
) -> None:
    if dimension not in (2, 3):
        raise InputError("dimension", f"must be 2 or 3, got {dimension}")
    if isinstance(grains, bool) or not isinstance(grains, int | np.integer) or grains < 2:
        raise InputError("grains", f"must be an integer >= 2, got {grains}")
    if not (math.isfinite(pressure) and 0.0 < pressure < 1.0):
        raise InputError("pressure", f"must be positive and below 1, got {pressure}")
    if not (math.isfinite(polydispersity) and 1.0 <= polydispersity <= 3.0):
        raise InputError("polydispersity", f"must be in [1, 3], got {polydispersity}")
    if not (0.0 < pressure_rtol < 1.0):
        raise InputError("pressure_rtol", f"must be in (0, 1), got {pressure_rtol}")
