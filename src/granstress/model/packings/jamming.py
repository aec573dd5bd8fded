"""Jammed packings of soft frictionless disks and spheres (O'Hern et al. protocol).

The grains are soft frictionless disks (d = 2) or spheres (d = 3) in a periodic
cubic box of side ``L``, a 50:50 mixture of diameters 1 and ``polydispersity``
(1.4 by default). Two grains ``i, j`` at distance ``r < s = R_i + R_j`` repel with
the pair energy

    U(r) = (eps / alpha) (1 - r / s)**alpha,     eps = 1,

``alpha = 2`` (harmonic, ``law="harmonic"``) or ``alpha = 5/2`` (Hertzian,
``law="hertz"``), so that the normal force is ``f = (1 / s) (1 - r / s)**(alpha - 1)``
(O'Hern, Silbert, Liu and Nagel, Phys. Rev. E 68, 011306, 2003). Lengths are in
units of the small diameter, energies in ``eps``, pressures in ``eps / d_small**d``.

Protocol (:func:`jam`): random positions at a packing fraction above jamming;
minimise the energy with FIRE (Bitzek et al. 2006, with the corrections of
Guénolé et al. 2020) and then with Newton steps on the sparse Hessian of the
backbone, which bring the net force on every backbone grain down to round-off;
measure the pressure from the Love-Weber stress of the contact forces,

    sigma = (1 / V) sum_c f_c r_c n_c n_c^T,    p = tr(sigma) / d;

rescale the box affinely and repeat, with a secant step on ``p**(1/(alpha - 1))``
(linear in the packing fraction near jamming) guarded by bisection between
packing fractions known to be below and above the target, until ``p`` is within
``pressure_rtol`` of the target. Rattlers (fewer than d + 1 contacts) are removed
iteratively; the backbone, with its contacts and normal forces, becomes a
:class:`~granstress.model.array.PeriodicArray` through
:func:`granstress.model.packings.spheres.sphere_packing`.

Everything is vectorised over grains and contacts (a periodic ``cKDTree``
neighbour list with a skin, rebuilt when a grain has moved by half the skin);
the Python loops run over minimisation steps only.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

from granstress.core.errors import InputError, SingularSystemError
from granstress.model.packings.spheres import isostatic_contacts

#: Force-law exponents alpha of U = (1 - r/s)**alpha / alpha.
LAWS: dict[str, float] = {"harmonic": 2.0, "hertz": 2.5}

#: Default ratio of the large to the small diameter (50:50 bidisperse mixture).
DEFAULT_POLYDISPERSITY = 1.4

#: Default relative tolerance on the pressure: |p / p_target - 1| <= this.
PRESSURE_RTOL = 1e-3

#: FIRE stops (and Newton takes over) once the largest net force on a grain is below
#: this fraction of the mean contact force: the tightest tolerance ...
FIRE_FTOL = 1e-7

#: ... and the stages on the way there (Newton is tried after each).
FIRE_STAGES = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, FIRE_FTOL)

#: Minimisations to a goal of at least this residual use FIRE alone (Newton steps
#: pay off only near a settled contact network).
NEWTON_GOAL = 1e-3

#: A minimisation down to round-off stops once Newton has brought the residual within
#: this factor of :func:`roundoff_floor`.
ROUNDOFF_GOAL = 10.0

#: FIRE tolerance of the minimisations that search for the pressure (before the
#: final one, which goes down to round-off).
COARSE_FTOL = 1e-2

#: Newton steps stop when the largest net force no longer drops by this factor.
NEWTON_STALL = 0.5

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

#: Largest FIRE time step, in units of 1 / sqrt(2 (d + 1) k_max) (k_max the stiffest
#: contact; unit masses).
DT_FACTOR = 0.5

#: The pressure search ends when the bracket [phi below, phi above] of the target
#: is narrower than this (relative): p(phi) jumps over the target there.
BRACKET_RTOL = 1e-9

#: Largest relative change of the packing fraction in one rescaling.
MAX_STEP = 0.03

#: A state found this many minimisations ago no longer bounds the search.
BRACKET_AGE = 6

#: Neighbour-list skin, in units of the small diameter.
SKIN = 0.3

ProgressFn = Callable[[str, float], None]


# ---------------------------------------------------------------------- results
@dataclass(frozen=True)
class JamResult:
    """A jammed packing and what was measured on it.

    Attributes
    ----------
    pressure : float
        Pressure of the final state (Love-Weber stress of the contact forces).
    target_pressure : float
        The pressure asked for.
    packing_fraction : float
        Volume fraction of all grains, rattlers included.
    grains : int
        Grains in the backbone (rattlers removed).
    rattlers : int
        Grains removed as rattlers.
    contacts : int
        Contacts of the backbone.
    excess_contacts : int
        ``contacts - (d (grains - 1) + 1)``: contacts above the isostatic count of
        frictionless spheres in a fixed periodic box.
    energy : float
        Total pair energy (in units of eps).
    residual : float
        Largest net force on a backbone grain divided by the mean contact force.
    roundoff_residual : float
        The residual that round-off in the positions alone gives: machine epsilon
        times ``L`` times the largest contact stiffness times the largest coordination,
        over the mean contact force.
    iterations : int
        FIRE steps plus Newton steps, over every minimisation.
    minimisations : int
        Minimisations (pressure measurements) of the protocol.
    dimension, law, seed, polydispersity, engine : ...
        The inputs.
    box : float
        Side L of the periodic cubic box.
    friction : float
        Friction coefficient of the contacts (0: frictionless).
    seconds : float
        Wall-clock time.
    positions : ndarray, shape (N, d)
        Every grain's centre in ``[0, L)``, rattlers included.
    radii : ndarray, shape (N,)
    backbone : ndarray of bool, shape (N,)
        False for the rattlers.
    pairs : ndarray of int, shape (C, 2)
        Backbone contacts as grain indices into ``positions``.
    images : ndarray of int, shape (C, d)
        Periodic image of the second grain: its centre is ``positions[j] + images * L``.
    forces : ndarray, shape (C,)
        Normal contact forces, positive compressive.
    """

    pressure: float
    target_pressure: float
    packing_fraction: float
    grains: int
    rattlers: int
    contacts: int
    excess_contacts: int
    energy: float
    residual: float
    roundoff_residual: float
    iterations: int
    minimisations: int
    dimension: int
    law: str
    seed: int
    polydispersity: float
    box: float
    engine: str = "numpy"
    friction: float = 0.0
    seconds: float = 0.0
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    radii: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    backbone: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int), repr=False)
    images: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int), repr=False)
    forces: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def isostatic_contacts(self) -> int:
        """Fewest contacts of a jammed backbone in a fixed box: d (grains - 1) + 1
        frictionless (the rough-grain count of
        :func:`~granstress.model.packings.spheres.isostatic_contacts` with friction)."""
        return isostatic_contacts(self.grains, self.dimension, bool(self.friction))

    @property
    def self_stresses(self) -> int:
        """contacts - d (grains - 1): the self-stresses of the backbone (rank d (N - 1))."""
        return self.contacts - self.dimension * (self.grains - 1)

    @property
    def mean_coordination(self) -> float:
        """2 contacts / grains of the backbone."""
        return 2.0 * self.contacts / self.grains if self.grains else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready scalars (the arrays stay out; the packing itself is the array file)."""
        return {
            "pressure": self.pressure,
            "target_pressure": self.target_pressure,
            "packing_fraction": self.packing_fraction,
            "grains": self.grains,
            "rattlers": self.rattlers,
            "contacts": self.contacts,
            "excess_contacts": self.excess_contacts,
            "isostatic_contacts": self.isostatic_contacts,
            "mean_coordination": self.mean_coordination,
            "energy": self.energy,
            "residual": self.residual,
            "roundoff_residual": self.roundoff_residual,
            "iterations": self.iterations,
            "minimisations": self.minimisations,
            "dimension": self.dimension,
            "law": self.law,
            "seed": self.seed,
            "polydispersity": self.polydispersity,
            "friction": self.friction,
            "box": self.box,
            "engine": self.engine,
            "seconds": self.seconds,
        }

    def to_array(self, description: str | None = None):
        """The backbone as a :class:`~granstress.model.array.PeriodicArray`.

        Parameters
        ----------
        description : str, optional
            Free text; by default one naming the protocol and its parameters.

        Returns
        -------
        PeriodicArray
        """
        from granstress.model.packings.spheres import sphere_packing

        d = self.dimension
        keep = np.flatnonzero(self.backbone)
        new = np.full(len(self.radii), -1, dtype=np.int64)
        new[keep] = np.arange(len(keep))
        i, j = new[self.pairs[:, 0]], new[self.pairs[:, 1]]
        if description is None:
            description = (
                f"jammed {'disks' if d == 2 else 'spheres'} ({self.engine} engine): "
                f"{self.grains} grains, {self.law} law, p = {self.pressure:.4g}, "
                f"phi = {self.packing_fraction:.5f}, size ratio {self.polydispersity:g}, "
                f"seed {self.seed}" + (f", friction {self.friction:g}" if self.friction else "")
            )
        array, _info = sphere_packing(
            np.eye(d) * self.box,
            self.positions[keep],
            self.radii[keep],
            ids=[int(k) for k in keep],
            friction=bool(self.friction),
            keep_rattlers=True,
            contacts=(i, j, self.images),
            forces=self.forces,
            description=description,
        )
        return array


# ---------------------------------------------------------------------- the soft system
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
    """

    radii: np.ndarray
    box: float
    alpha: float
    dimension: int
    skin: float = SKIN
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
        n, m = len(self.radii), len(P)
        # incidence matrix: (B.T @ x)[c] = x[j] - x[i]; B @ f adds +f to j and -f to i
        rows = np.concatenate([P[:, 1], P[:, 0]])
        cols = np.concatenate([np.arange(m), np.arange(m)])
        vals = np.concatenate([np.ones(m), -np.ones(m)])
        self._B = sp.csr_matrix((vals, (rows, cols)), shape=(n, m))
        self._Bt = self._B.T.tocsr()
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

    def fast_forces(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """Net forces (N, d) and the mean contact force, without building the contacts.

        The same forces as :meth:`net_forces`, summed by a sparse product with the
        incidence matrix of the neighbour list (the inner loop of FIRE).
        """
        self.pairs(x)
        dx = self._Bt @ x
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
        F = self._B @ (w[:, None] * dx)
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
    """Grains left after removing rattlers iteratively.

    A rattler has fewer than ``d + 1`` contacts (frictionless spheres); removing it
    removes its contacts, which may make new rattlers. The loop runs over rounds of
    removal, not over grains.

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
    keep = np.ones(n, dtype=bool)
    while True:
        live = keep[i] & keep[j]
        z = np.bincount(i[live], minlength=n) + np.bincount(j[live], minlength=n)
        drop = keep & (z < dimension + 1)
        if not drop.any():
            return keep
        keep &= ~drop


# ---------------------------------------------------------------------- minimisers
@dataclass
class MinimiseStats:
    """Counters of one minimisation."""

    fire_steps: int = 0
    newton_steps: int = 0
    residual: float = float("inf")


def _scale(c: dict[str, np.ndarray]) -> float:
    """Mean contact force (the force unit of the residuals)."""
    return float(np.mean(c["f"])) if len(c["f"]) else 0.0


def fire(
    system: SoftDisks,
    x: np.ndarray,
    ftol: float = FIRE_FTOL,
    max_steps: int = 200_000,
    dt0: float | None = None,
) -> tuple[np.ndarray, int]:
    """FIRE minimisation (semi-implicit Euler, FIRE 2.0 rules, unit masses).

    Parameters
    ----------
    system : SoftDisks
    x : ndarray, shape (N, d)
        Start; not modified.
    ftol : float
        Stop when the largest net force is below ``ftol`` times the mean contact force.
    max_steps : int
    dt0 : float, optional
        Initial time step (default from the stiffest contact).

    Returns
    -------
    x : ndarray, shape (N, d)
    steps : int
    """
    x = x.copy()
    v = np.zeros_like(x)
    alpha0, f_alpha, f_inc, f_dec, n_min = 0.1, 0.99, 1.1, 0.5, 5
    c = system.contacts(x)
    k_max = _max_stiffness(system, c)
    dt_max = DT_FACTOR / math.sqrt(max(k_max, 1e-300) * 2.0 * (system.dimension + 1))
    dt = 0.1 * dt_max if dt0 is None else dt0
    a = alpha0
    n_pos = 0
    F, unit = system.fast_forces(x)
    for step in range(max_steps):
        if unit == 0.0 or np.max(np.abs(F)) <= ftol * unit:
            return x, step
        P = float(np.vdot(F, v))
        if P > 0:
            n_pos += 1
            if n_pos > n_min:
                dt = min(dt * f_inc, dt_max)
                a *= f_alpha
        else:
            n_pos = 0
            dt = max(dt * f_dec, 1e-3 * dt_max)
            a = alpha0
            x -= 0.5 * dt * v
            v[:] = 0.0
        v += dt * F
        vn = math.sqrt(float(np.vdot(v, v)))
        fn = math.sqrt(float(np.vdot(F, F)))
        if fn > 0:
            v = (1.0 - a) * v + (a * vn / fn) * F
        x += dt * v
        F, unit = system.fast_forces(x)
        if step % 500 == 499:  # the stiffness changes as the packing relaxes
            k_max = _max_stiffness(system, system.contacts(x))
            dt_max = DT_FACTOR / math.sqrt(max(k_max, 1e-300) * 2.0 * (system.dimension + 1))
    return x, max_steps


def _max_stiffness(system: SoftDisks, c: dict[str, np.ndarray]) -> float:
    """Largest normal stiffness d f / d r over the contacts (a bound on the spectrum)."""
    if len(c["f"]) == 0:
        return 1.0
    u2 = (system.alpha - 1.0) * c["ov"] ** (system.alpha - 2.0) / c["s"] ** 2
    return float(np.max(u2))


def newton(system: SoftDisks, x: np.ndarray, max_steps: int = 30) -> tuple[np.ndarray, int, float]:
    """Newton steps on the backbone's sparse Hessian, down to round-off.

    Rattlers and their contacts are left out; one backbone grain is held fixed
    (removing the d translations). A step is kept only when it lowers the largest
    net force on a backbone grain; the loop stops when that force no longer drops
    by the factor ``NEWTON_STALL``.

    Parameters
    ----------
    system : SoftDisks
    x : ndarray, shape (N, d)
        A state close to a minimum (after FIRE); not modified.
    max_steps : int

    Returns
    -------
    x : ndarray, shape (N, d)
    steps : int
        Newton steps kept.
    residual : float
        Largest net force on a backbone grain over the mean contact force.
    """
    d = system.dimension
    n = len(system.radii)
    x = x.copy()

    def state(x: np.ndarray):
        c = system.contacts(x)
        keep = backbone_mask(n, c["i"], c["j"], d)
        live = keep[c["i"]] & keep[c["j"]]
        cb = {k: v[live] for k, v in c.items()}
        F = system.net_forces(x, cb)
        F[~keep] = 0.0
        unit = _scale(cb)
        res = float(np.max(np.abs(F))) / unit if unit > 0 else float("inf")
        return cb, keep, F, res

    cb, keep, F, res = state(x)
    steps = 0
    for _ in range(max_steps):
        if not keep.any():
            break
        H = system.hessian(cb)
        free = np.repeat(keep, d)
        first = int(np.flatnonzero(keep)[0])
        free[first * d : first * d + d] = False
        idx = np.flatnonzero(free)
        Hf = H[idx][:, idx].tocsc()
        try:
            dxf = spla.spsolve(Hf, F.ravel()[idx])
        except (RuntimeError, ValueError):
            break
        if not np.all(np.isfinite(dxf)):
            break
        dx = np.zeros(n * d)
        dx[idx] = dxf
        dx = dx.reshape(n, d)
        for t in (1.0, 0.5, 0.25):  # backtracking on the largest net force
            xt = x + t * dx
            system.invalidate()
            cbt, keept, Ft, rest = state(xt)
            if rest < res:
                break
        if not rest < res:
            system.invalidate()
            break
        x, cb, keep, F = xt, cbt, keept, Ft
        steps += 1
        stalled = rest > NEWTON_STALL * res
        res = rest
        if stalled:
            break
    system.invalidate()
    return x, steps, res


def minimise(
    system: SoftDisks,
    x: np.ndarray,
    goal: float = 0.0,
    max_fire: int = 200_000,
) -> tuple[np.ndarray, MinimiseStats]:
    """FIRE and Newton alternately, with FIRE tolerances tightening by tens.

    FIRE relaxes to ``FIRE_STAGES[k]`` (largest net force over the mean contact
    force); Newton steps on the backbone then try to finish (not for a coarse
    ``goal >= NEWTON_GOAL``, where FIRE stops at the goal). The loop ends as soon
    as the residual is at most ``goal``; with ``goal = 0`` it ends once Newton has
    stalled at round-off after FIRE reached ``FIRE_FTOL``.

    Parameters
    ----------
    system : SoftDisks
    x : ndarray, shape (N, d)
    goal : float
        Residual (largest net force on a backbone grain over the mean contact force)
        that is good enough; 0: down to round-off.
    max_fire : int
        FIRE steps allowed per stage.

    Returns
    -------
    x : ndarray, shape (N, d)
    stats : MinimiseStats
    """
    st = MinimiseStats()
    for ftol in FIRE_STAGES:
        if ftol < goal:
            ftol = goal
        x, nf = fire(system, x, ftol=ftol, max_steps=max_fire)
        st.fire_steps += nf
        c = system.contacts(x)
        if len(c["f"]) == 0:  # unjammed
            st.residual = 0.0
            return x, st
        if goal >= NEWTON_GOAL:  # a coarse minimisation: FIRE alone is cheaper
            unit = _scale(c)
            st.residual = float(np.max(np.abs(system.net_forces(x, c)))) / unit
            return x, st
        x, nn, res = newton(system, x)
        st.newton_steps += nn
        st.residual = res
        if res <= goal or (goal == 0.0 and ftol <= FIRE_FTOL):
            return x, st
        if goal == 0.0 and nn > 0 and res <= ROUNDOFF_GOAL * roundoff_floor(system, x):
            return x, st
    return x, st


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


# ---------------------------------------------------------------------- the protocol
def _check_inputs(
    dimension: int, grains: int, pressure: float, polydispersity: float, pressure_rtol: float
) -> None:
    if dimension not in (2, 3):
        raise InputError("dimension", f"must be 2 or 3, got {dimension}")
    if not isinstance(grains, int | np.integer) or grains < 2:
        raise InputError("grains", f"must be an integer >= 2, got {grains}")
    if not (math.isfinite(pressure) and 0.0 < pressure < 1.0):
        raise InputError("pressure", f"must be positive and below 1, got {pressure}")
    if not (math.isfinite(polydispersity) and 1.0 <= polydispersity <= 3.0):
        raise InputError("polydispersity", f"must be in [1, 3], got {polydispersity}")
    if not (0.0 < pressure_rtol < 1.0):
        raise InputError("pressure_rtol", f"must be in (0, 1), got {pressure_rtol}")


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


def jam(
    dimension: int,
    grains: int,
    pressure: float,
    *,
    law: str = "harmonic",
    polydispersity: float = DEFAULT_POLYDISPERSITY,
    seed: int = 0,
    pressure_rtol: float = PRESSURE_RTOL,
    max_minimisations: int = 80,
    progress: ProgressFn | None = None,
    start: tuple[np.ndarray, float] | None = None,
    coarse_ftol: float = COARSE_FTOL,
) -> JamResult:
    """A jammed packing of soft frictionless grains at the pressure ``pressure``.

    Parameters
    ----------
    dimension : int
        2 (disks) or 3 (spheres).
    grains : int
        Number of grains N, rattlers included.
    pressure : float
        Target pressure, ``0 < p < 1`` (units eps / d_small**d).
    law : {"harmonic", "hertz"}
    polydispersity : float
        Large over small diameter of the 50:50 mixture (1: monodisperse).
    seed : int
        Seed of the random initial positions (the result is a function of it).
    pressure_rtol : float
        Stop when ``|p / pressure - 1| <= pressure_rtol``.
    max_minimisations : int
        Give up after this many minimisations.
    progress : callable, optional
        ``progress(stage, fraction)`` after each minimisation.
    start : (positions, box), optional
        Start from this state instead of random positions (e.g. a packing at another
        pressure, for a sequence of decompressions).
    coarse_ftol : float
        FIRE tolerance of the minimisations before the pressure is first reached.

    Returns
    -------
    JamResult

    Raises
    ------
    InputError
        For bad parameters.
    SingularSystemError
        When the protocol does not reach the pressure.
    """
    t0 = time.perf_counter()
    _check_inputs(dimension, grains, pressure, polydispersity, pressure_rtol)
    alpha = law_exponent(law)
    d = dimension
    if start is None:
        radii, x, L = initial_state(d, int(grains), pressure, law, polydispersity, seed)
    else:
        radii = bidisperse_radii(int(grains), polydispersity)
        x, L = np.array(start[0], dtype=float), float(start[1])
    system = SoftDisks(radii, L, alpha, d)
    engine = _NumpyEngine(system, x, coarse_ftol)
    k, iterations, residual = pressure_search(
        engine, pressure, alpha, pressure_rtol, max_minimisations, progress, d
    )
    return _result(
        system,
        engine.x,
        residual,
        pressure,
        iterations,
        k,
        law,
        seed,
        polydispersity,
        time.perf_counter() - t0,
    )


class PressureEngine(Protocol):
    """What :func:`pressure_search` needs from a minimiser (numpy or LAMMPS)."""

    def minimise(self, polish: bool) -> tuple[int, float]:
        """Minimise the energy; ``polish``: down to round-off. Returns (steps, residual)."""
        ...

    def measure(self) -> tuple[float, float, float]:
        """(packing fraction, pressure, mean overlap of the contacts)."""
        ...

    def rescale(self, factor: float) -> None:
        """Multiply the box side and every position by ``factor``."""
        ...


@dataclass
class _NumpyEngine:
    """The numpy minimisers behind :class:`PressureEngine`."""

    system: SoftDisks
    x: np.ndarray
    coarse_ftol: float = COARSE_FTOL

    def minimise(self, polish: bool) -> tuple[int, float]:
        self.x, st = minimise(self.system, self.x, goal=0.0 if polish else self.coarse_ftol)
        return st.fire_steps + st.newton_steps, st.residual

    def measure(self) -> tuple[float, float, float]:
        sy = self.system
        c = sy.contacts(self.x)
        phi = float(np.sum(grain_volumes(sy.radii, sy.dimension)) / sy.box**sy.dimension)
        m = float(np.mean(c["ov"])) if len(c["ov"]) else 0.0
        return phi, sy.pressure(c), m

    def rescale(self, factor: float) -> None:
        self.x = self.x * factor
        self.system.box *= factor
        self.system.invalidate()


def pressure_search(
    engine: PressureEngine,
    pressure: float,
    alpha: float,
    pressure_rtol: float = PRESSURE_RTOL,
    max_minimisations: int = 80,
    progress: ProgressFn | None = None,
    dimension: int = 2,
) -> tuple[int, int, float]:
    """Compress or decompress until the minimised state has the target pressure.

    Coarse minimisations until ``|p / pressure - 1| <= pressure_rtol``, then the
    same state minimised down to round-off and, when its pressure has moved out of
    the tolerance, more round-off minimisations with the secant from there.

    Parameters
    ----------
    engine : PressureEngine
    pressure : float
    alpha : float
        Force-law exponent (the secant works on ``p**(1/(alpha-1))``).
    pressure_rtol : float
    max_minimisations : int
    progress : callable, optional
    dimension : int

    Returns
    -------
    minimisations : int
    iterations : int
        Minimiser steps, in all.
    residual : float
        Residual of the last minimisation.

    Raises
    ------
    SingularSystemError
        When the pressure is not reached.
    """
    d = dimension
    expo = 1.0 / (alpha - 1.0)
    target_x = pressure**expo  # p**(1/(alpha-1)), about linear in phi near jamming
    below: tuple[float, float, int] | None = None  # (phi, p**expo, k) with p < target
    above: tuple[float, float, int] | None = None
    iterations = 0
    history: list[tuple[float, float]] = []
    polish = False  # coarse minimisations until the pressure is first within tolerance
    k = 0
    while k < max_minimisations:
        k += 1
        steps, residual = engine.minimise(polish)
        iterations += steps
        phi, p, m = engine.measure()
        history.append((phi, p))
        if progress is not None:
            progress(
                f"minimisation {k}: phi = {phi:.5f}, p = {p:.3e} (target {pressure:.3e})",
                min(1.0, 1.0 / (1.0 + abs(math.log(max(p, 1e-300) / pressure)))),
            )
        if abs(p / pressure - 1.0) <= pressure_rtol:
            if polish:
                return k, iterations, residual
            # the same state, minimised down to round-off; the coarse pressures are
            # not accurate enough for the secant from now on
            polish = True
            history.clear()
            below = above = None
            continue
        xp = p**expo
        # bracket ends older than BRACKET_AGE minimisations are dropped: the packing
        # rearranges, and an old state says little about the present one
        if below is not None and k - below[2] > BRACKET_AGE:
            below = None
        if above is not None and k - above[2] > BRACKET_AGE:
            above = None
        if p < pressure:
            below = (phi, xp, k) if below is None or phi > below[0] else below
        else:
            above = (phi, xp, k) if above is None or phi < above[0] else above
        if below is not None and above is not None:
            width = (above[0] - below[0]) / above[0]
            if width <= 0.0:  # history dependence: a denser state under the target
                below, above = (None, above) if p >= pressure else (below, None)
            elif polish and width <= BRACKET_RTOL:
                # p(phi) jumps across the target (a rearrangement of the finite
                # packing): the closest state is the answer; its pressure is reported
                return k, iterations, residual
        phi_new = _next_fraction(
            [(h[0], h[1] ** expo) for h in history], target_x, below, above, m, d
        )
        engine.rescale((phi / phi_new) ** (1.0 / d))
    raise SingularSystemError(
        f"the pressure did not reach {pressure:g} within {max_minimisations} minimisations "
        f"(last p = {history[-1][1]:.3g} at phi = {history[-1][0]:.5f})"
    )


def _next_fraction(
    history: list[tuple[float, float]],
    target_x: float,
    below: tuple[float, float, int] | None,
    above: tuple[float, float, int] | None,
    mean_overlap: float,
    d: int,
) -> float:
    """The next packing fraction: secant on ``p**(1/(alpha-1))``, kept in the bracket.

    Parameters
    ----------
    history : list of (phi, p**(1/(alpha-1)))
        Every minimisation so far, last one last.
    target_x : float
        ``p_target**(1/(alpha-1))``.
    below, above : (phi, x, minimisation) or None
        The densest state under the target and the loosest one above it.
    mean_overlap : float
        Mean overlap ``1 - r/s`` of the last state (first step only).
    d : int
    """
    jammed = [h for h in history if h[1] > 0.0]
    phi, xp = history[-1]
    if len(jammed) >= 2 and xp > 0.0 and jammed[-2][1] != jammed[-1][1]:
        (p1, x1), (p2, x2) = jammed[-2], jammed[-1]
        guess = p2 + (target_x - x2) * (p2 - p1) / (x2 - x1)
    elif xp > 0.0:
        # one jammed state: phi_c estimated by undoing the mean overlap
        phi_c = phi * (1.0 - mean_overlap) ** d if mean_overlap > 0 else phi * 0.99
        guess = phi_c + (phi - phi_c) * target_x / xp
    else:  # unjammed: compress
        guess = phi * 1.01
    lo = below[0] if below is not None else 0.0
    hi = above[0] if above is not None else 1.0
    stalled = abs(guess - phi) <= 1e-14 * phi
    if stalled or not (lo < guess < hi):
        if below is not None and above is not None:
            guess = 0.5 * (lo + hi)
        elif above is None:
            guess = max(guess, lo * 1.01)
        else:
            guess = min(guess, hi * 0.999)
    # never more than MAX_STEP (relative) at once
    guess = min(max(guess, phi * (1.0 - MAX_STEP)), phi * (1.0 + MAX_STEP))
    return float(min(max(guess, 1e-3), 0.99))


def _result(
    system: SoftDisks,
    x: np.ndarray,
    residual: float,
    target: float,
    iterations: int,
    minimisations: int,
    law: str,
    seed: int,
    polydispersity: float,
    seconds: float,
) -> JamResult:
    """Backbone, contacts and measurements of the final state."""
    d = system.dimension
    n = len(system.radii)
    L = system.box
    c = system.contacts(x)
    keep = backbone_mask(n, c["i"], c["j"], d)
    live = keep[c["i"]] & keep[c["j"]]
    cb = {k: v[live] for k, v in c.items()}
    xw = np.mod(x, L)
    xw[xw >= L] = 0.0
    i, j = cb["i"], cb["j"]
    images = np.rint((xw[i] + cb["dx"] - xw[j]) / L).astype(np.int64)
    F = system.net_forces(x, cb)
    F[~keep] = 0.0
    unit = _scale(cb)
    res = float(np.max(np.abs(F)) / unit) if unit > 0 else 0.0
    nb = int(keep.sum())
    nc = len(i)
    eps = np.finfo(float).eps
    k_max = _max_stiffness(system, cb)
    z_max = int(np.max(np.bincount(np.concatenate([i, j]), minlength=n))) if nc else 0
    floor = eps * L * k_max * max(z_max, 1) / unit if unit > 0 else 0.0
    phi = float(np.sum(grain_volumes(system.radii, d)) / L**d)
    return JamResult(
        pressure=system.pressure(cb),
        target_pressure=float(target),
        packing_fraction=phi,
        grains=nb,
        rattlers=n - nb,
        contacts=nc,
        excess_contacts=nc - (d * (nb - 1) + 1) if nb else 0,
        energy=system.energy(cb),
        residual=res,
        roundoff_residual=float(floor),
        iterations=int(iterations),
        minimisations=int(minimisations),
        dimension=d,
        law=law,
        seed=int(seed),
        polydispersity=float(polydispersity),
        box=float(L),
        seconds=float(seconds),
        positions=xw,
        radii=system.radii.copy(),
        backbone=keep,
        pairs=np.stack([i, j], axis=1),
        images=images,
        forces=cb["f"].copy(),
    )
