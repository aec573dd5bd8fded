"""Point-load response of a periodic packing of compliant grains, against continuum
elasticity with the packing's own elastic tensor, and the crossover length l*.

Response
--------
A force ``F`` on grain ``G`` is balanced by ``-F / N`` on every grain (the cell is
fixed and carries no net force). The displacements solve ``H u = loads`` with the
stiffness matrix of :mod:`granstress.periodic.elastic` (its factorisation reused);
each contact's normal force changes by ``df_c = -k_c n_c . (u_h - u_g)`` (compressive
positive, along the normal) and its force vector by
``dF_c = df_c n_c + f_c (I - n n) (u_h - u_g) / r_c`` (the second term with the
prestress only).

Coarse-grained stress increment
-------------------------------
Goldhirsch and Goldenberg (Eur. Phys. J. E 9, 245, 2002): with a Gaussian
``phi_W(x) = (2 pi W^2)^(-d/2) exp(-|x|^2 / (2 W^2))``,

    dsigma(x) = - sum_c sym(l_c dF_c^T) int_0^1 phi_W(x - x_g - s l_c) ds,

tensile positive, each bond's contribution spread along the bond. It is evaluated on
a periodic grid of the cell (``grid`` points per lattice vector): every bond is
sampled at :data:`BOND_SAMPLES` points, deposited on the grid by cloud-in-cell, and
convolved with the periodic Gaussian by FFT. The grid spacing must be well below
``W`` (at most ``W / 2`` is enforced).

Continuum prediction
--------------------
The same load as a body force ``b(x) = F phi_W(x - x_G) - F / V`` in the same periodic
cell, in a homogeneous medium with the packing's relaxed elastic tensor ``C``: for
every reciprocal vector ``q != 0``, ``(C_ijkl q_j q_l) u_k = b_i(q)`` and
``sigma_ij = i C_ijkl q_l u_k``, summed by FFT on the same grid (the periodic
anisotropic elastic Green's function). The comparison neglects terms of order
``p / B`` (the difference between stress measures under prestress).

Deviation and l*
----------------
The relative deviation at width ``W`` is
``D(W) = |dsigma - sigma_cont| / |sigma_cont|`` (Frobenius norms summed over the grid
points farther than ``2 W`` from the load), averaged over loads on several grains
and in every direction. ``l*`` is the width at which ``D`` falls to
:data:`CROSSOVER_DEVIATION` (1/2), interpolated linearly in ``log W``: below ``l*``
the response is dominated by the disorder of the packing, beyond it it is
continuum-elastic. Both the exclusion radius and the widths are lengths of the
packing (multiples of the mean branch length); the grid only resolves them (spacing
at most ``W_min / 4``), so ``l*`` does not depend on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granstress.core.errors import AnalysisError, InputError
from granstress.model.inputs import ArrayLike, as_array
from granstress.periodic.elastic import ElasticSystem, elastic, elastic_system

__all__ = [
    "BOND_SAMPLES",
    "CROSSOVER_DEVIATION",
    "CrossoverLength",
    "ElasticResponse",
    "coarse_grained_stress",
    "continuum_stress",
    "crossover_length",
    "elastic_response",
]

#: Points per bond at which its stress is deposited on the grid.
BOND_SAMPLES = 8

#: The deviation D(W) at which l* is read.
CROSSOVER_DEVIATION = 0.5


def _grid_points(lattice: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Cartesian grid points ``(s / n) @ lattice``, shape ``shape + (d,)``."""
    axes = [np.arange(n) / n for n in shape]
    frac = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    return frac @ lattice


def _wavevectors(lattice: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Reciprocal vectors ``2 pi m @ inv(L)^T`` in FFT order, shape ``shape + (d,)``."""
    axes = [np.fft.fftfreq(n, 1.0 / n) for n in shape]
    m = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    return 2 * np.pi * m @ np.linalg.inv(lattice).T


def _deposit(lattice, shape, points: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Cloud-in-cell deposit of ``values`` (P, ...) at ``points`` (P, d) on the periodic
    grid; returns the density (per volume), shape ``shape + values.shape[1:]``."""
    d = lattice.shape[0]
    frac = (points @ np.linalg.inv(lattice)) % 1.0
    pos = frac * np.asarray(shape)
    base = np.floor(pos).astype(np.int64)
    w = pos - base
    out = np.zeros((math.prod(shape),) + values.shape[1:])
    flat_vals = values.reshape(len(values), -1)
    outf = out.reshape(len(out), -1)
    for corner in np.ndindex(*(2,) * d):
        c = np.asarray(corner)
        idx = (base + c) % np.asarray(shape)
        lin = np.ravel_multi_index(tuple(idx.T), shape)
        weight = np.prod(np.where(c == 1, w, 1 - w), axis=1)
        for j in range(flat_vals.shape[1]):
            outf[:, j] += np.bincount(lin, weight * flat_vals[:, j], minlength=len(out))
    voxel = abs(np.linalg.det(lattice)) / math.prod(shape)
    return out.reshape(tuple(shape) + values.shape[1:]) / voxel


def _smooth(density: np.ndarray, lattice, shape, width: float) -> np.ndarray:
    """Periodic convolution of a grid field (leading axes ``shape``) with ``phi_W``."""
    d = len(shape)
    q = _wavevectors(lattice, shape)
    g = np.exp(-0.5 * width**2 * np.sum(q * q, axis=-1))
    axes = tuple(range(d))
    hat = np.fft.fftn(density, axes=axes)
    hat *= g.reshape(g.shape + (1,) * (density.ndim - d))
    return np.real(np.fft.ifftn(hat, axes=axes))


def _bond_density(array, dF: np.ndarray, shape) -> np.ndarray:
    """Unsmoothed density of ``-sym(l dF^T)`` spread along every bond, on the grid."""
    l = array.branch_vectors
    T = -0.5 * (l[:, :, None] * dF[:, None, :] + dF[:, :, None] * l[:, None, :])
    s = (np.arange(BOND_SAMPLES) + 0.5) / BOND_SAMPLES
    start = array.centers[array.between[:, 0]]
    pts = (start[None] + s[:, None, None] * l[None]).reshape(-1, array.dimension)
    vals = np.broadcast_to(T[None] / BOND_SAMPLES, (BOND_SAMPLES,) + T.shape).reshape(
        -1, array.dimension, array.dimension
    )
    return _deposit(array.lattice, shape, pts, vals)


def coarse_grained_stress(
    array: ArrayLike, force_increments: np.ndarray, width: float, grid: int | tuple[int, ...]
) -> np.ndarray:
    """The Goldhirsch-Goldenberg stress field of contact force vectors on a grid.

    Parameters
    ----------
    array : PeriodicArray
        The packing.
    force_increments : ndarray, shape (C, d)
        Force (increment) that ``g`` exerts on ``h`` at every contact.
    width : float
        Gaussian width ``W``.
    grid : int or tuple of int
        Points per lattice vector.

    Returns
    -------
    ndarray, shape grid + (d, d)
        ``-sum_c sym(l_c F_c^T) int phi_W(x - x_g - s l_c) ds`` (tensile positive).
    """
    array = as_array(array)
    shape = _shape(grid, array.dimension)
    _check_width(array, width, shape)
    return _smooth(_bond_density(array, np.asarray(force_increments, float), shape),
                   array.lattice, shape, width)  # fmt: skip


def _continuum_hat(C, lattice, point, force, shape) -> np.ndarray:
    """Fourier-series coefficients of the continuum stress of an unsmoothed point force."""
    d = lattice.shape[0]
    q = _wavevectors(lattice, shape).reshape(-1, d)
    V = abs(np.linalg.det(lattice))
    acoustic = np.einsum("ijkl,mj,ml->mik", C, q, q)
    nz = np.any(q != 0, axis=1)
    ev = np.linalg.eigvalsh(acoustic[nz])
    if np.any(ev[:, 0] <= 1e-12 * np.max(np.abs(ev))):
        raise AnalysisError(
            "the elastic tensor is not positive for every direction of the grid (acoustic "
            "tensor not positive definite): no continuum prediction"
        )
    b = np.zeros((len(q), d), dtype=complex)
    b[nz] = np.exp(-1j * q[nz] @ point)[:, None] * np.asarray(force, float)[None, :] / V
    u = np.zeros_like(b)
    u[nz] = np.linalg.solve(acoustic[nz], b[nz][:, :, None])[:, :, 0]
    sig = 1j * np.einsum("ijkl,ml,mk->mij", C, q, u)
    return sig.reshape(tuple(shape) + (d, d)) * math.prod(shape)


def _gaussian_hat(lattice, shape, width: float) -> np.ndarray:
    q = _wavevectors(lattice, shape)
    g = np.exp(-0.5 * width**2 * np.sum(q * q, axis=-1))
    return g[..., None, None]


def continuum_stress(
    C: np.ndarray,
    lattice: np.ndarray,
    point: np.ndarray,
    force: np.ndarray,
    width: float,
    grid: int | tuple[int, ...],
) -> np.ndarray:
    """Stress of a Gaussian point force balanced uniformly in a periodic elastic cell.

    Parameters
    ----------
    C : ndarray, shape (d, d, d, d)
        Elastic tensor.
    lattice : ndarray, shape (d, d)
        Cell vectors (rows).
    point : ndarray, shape (d,)
        Where the force acts.
    force : ndarray, shape (d,)
        The force ``F``; ``-F / V`` acts on every volume element.
    width : float
        Gaussian width of the force.
    grid : int or tuple of int
        Points per lattice vector.

    Returns
    -------
    ndarray, shape grid + (d, d)

    Raises
    ------
    AnalysisError
        When the acoustic tensor ``C_ijkl q_j q_l`` is not positive definite at a
        wavevector of the grid (a medium unstable to some strain).
    """
    d = lattice.shape[0]
    shape = _shape(grid, d)
    hat = _continuum_hat(np.asarray(C, float), lattice, np.asarray(point, float), force, shape)
    hat = hat * _gaussian_hat(lattice, shape, width)
    return np.real(np.fft.ifftn(hat, axes=tuple(range(d))))


def _shape(grid, d: int) -> tuple[int, ...]:
    shape = (int(grid),) * d if np.ndim(grid) == 0 else tuple(int(g) for g in grid)
    if len(shape) != d or min(shape) < 4:
        raise InputError("grid", f"must be {d} numbers of points, each at least 4")
    return shape


def _check_width(array, width: float, shape) -> None:
    if not (math.isfinite(width) and width > 0):
        raise InputError("coarse-grain", f"must be a positive length, got {width!r}")
    h = np.max(np.linalg.norm(array.lattice, axis=1) / np.asarray(shape))
    if h > 0.5 * width:
        raise InputError(
            "coarse-grain",
            f"width {width:.4g} is below twice the grid spacing {h:.4g}: use a wider "
            "Gaussian or a finer grid",
        )


def _distances(lattice, shape, point) -> np.ndarray:
    """Minimal-image distance of every grid point from ``point``."""
    x = _grid_points(lattice, shape) - point
    inv = np.linalg.inv(lattice)
    frac = x @ inv
    frac -= np.round(frac)
    best = np.full(shape, np.inf)
    d = lattice.shape[0]
    for shift in np.ndindex(*(3,) * d):
        s = np.asarray(shift) - 1
        best = np.minimum(best, np.linalg.norm((frac + s) @ lattice, axis=-1))
    return best


@dataclass(frozen=True, eq=False)
class ElasticResponse:
    """Response of a periodic packing to a point force (:func:`elastic_response`).

    Attributes
    ----------
    grain : int
        The loaded grain.
    force : ndarray, shape (d,)
        The force on it (``-force / N`` on every grain balances it).
    prestress : bool
        Whether the stiffness matrix includes the prestress term.
    stiffness_source : str
        ``law``, ``file`` or ``uniform``.
    displacements : ndarray, shape (N, d)
        Grain displacements (zero mean).
    contact_force_increments : ndarray, shape (C,)
        Change of every contact's normal force, compressive positive, in the
        array's contact order.
    force_vector_increments : ndarray, shape (C, d)
        Change of the force vector ``g`` exerts on ``h``.
    residual : float
        ``max |H u - loads|`` over ``|F|``.
    width : float or None
        Coarse-graining width ``W`` (None: no field computed).
    grid : tuple of int or None
        Grid points per lattice vector.
    stress_increment, continuum_stress : ndarray or None
        Coarse-grained and continuum stress fields, shape grid + (d, d).
    distances : ndarray or None
        Bin centres (distance from the loaded grain).
    relative_deviation : ndarray or None
        ``|dsigma - sigma_cont| / |sigma_cont|`` (rms in each distance bin).
    deviation : float or None
        The same over every grid point farther than ``2 W`` from the load.
    """

    grain: int
    force: np.ndarray
    prestress: bool
    stiffness_source: str
    displacements: np.ndarray
    contact_force_increments: np.ndarray
    force_vector_increments: np.ndarray
    residual: float
    width: float | None = None
    grid: tuple[int, ...] | None = None
    stress_increment: np.ndarray | None = None
    continuum_stress: np.ndarray | None = None
    distances: np.ndarray | None = None
    relative_deviation: np.ndarray | None = None
    deviation: float | None = None

    def to_dict(self, fields: bool = True) -> dict:
        """JSON-ready form (``docs/format.md``); ``fields=False`` drops the grids."""
        out = {
            "closure": "elastic",
            "grain": self.grain,
            "force": self.force,
            "prestress": self.prestress,
            "stiffness_source": self.stiffness_source,
            "residual": self.residual,
            "contact_force_increments": self.contact_force_increments,
            "displacements": self.displacements,
        }
        if self.width is not None:
            out["coarse_grain"] = {
                "width": self.width,
                "grid": list(self.grid),
                "distances": self.distances,
                "relative_deviation": self.relative_deviation,
                "deviation": self.deviation,
            }
            if fields:
                out["coarse_grain"]["stress_increment"] = self.stress_increment
                out["coarse_grain"]["continuum_stress"] = self.continuum_stress
        return out

    def __repr__(self) -> str:
        df = self.contact_force_increments
        text = (
            f"ElasticResponse(grain {self.grain}, |F| = {np.linalg.norm(self.force):.4g}, "
            f"{len(df)} contacts, max |df| = {np.max(np.abs(df)):.4g}"
        )
        if self.deviation is not None:
            text += f", W = {self.width:.4g}, deviation {self.deviation:.3g}"
        return text + ")"


def _grain_index(array, grain: int | str) -> int:
    if isinstance(grain, str):
        try:
            return array.index(grain)
        except KeyError:
            raise InputError("point-force", f"unknown grain {grain!r}") from None
    g = int(grain)
    if not 0 <= g < array.n_grains:
        raise InputError("point-force", f"grain index {g} outside 0..{array.n_grains - 1}")
    return g


def _increments(sysm: ElasticSystem, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    arr = sysm.array
    l = arr.branch_vectors
    r = np.linalg.norm(l, axis=1)
    n = l / r[:, None]
    du = u[arr.between[:, 1]] - u[arr.between[:, 0]]
    along = np.einsum("ij,ij->i", du, n)
    df = -sysm.stiffness * along
    dF = df[:, None] * n
    if sysm.prestress:
        dF = dF + (sysm.forces / r)[:, None] * (du - along[:, None] * n)
    return df, dF


def _default_grid(array, width: float) -> tuple[int, ...]:
    """Points per lattice vector: spacing at most W / 4, at least 16 points."""
    lengths = np.linalg.norm(array.lattice, axis=1)
    return tuple(max(16, int(2 ** math.ceil(math.log2(4 * L / width)))) for L in lengths)


def elastic_response(
    array: ArrayLike,
    grain: int | str,
    force,
    *,
    prestress: bool = True,
    coarse_grain: float | None = None,
    grid: int | tuple[int, ...] | None = None,
    bins: int = 16,
    system: ElasticSystem | None = None,
    elastic_tensor: np.ndarray | None = None,
) -> ElasticResponse:
    """Response of a periodic packing to a point force on one grain.

    Parameters
    ----------
    array : PeriodicArray, import or jam result, or path
        A rigid packing of frictionless spheres or disks.
    grain : int or str
        Index or name of the loaded grain.
    force : array_like, shape (d,)
        The force ``F``; ``-F / N`` acts on every grain.
    prestress : bool
        Include the prestress term of the stiffness matrix.
    coarse_grain : float, optional
        Gaussian width ``W`` of the stress field and of the continuum comparison.
    grid : int or tuple of int, optional
        Grid points per lattice vector (default: spacing at most ``W / 4``).
    bins : int
        Distance bins of the deviation profile.
    system : ElasticSystem, optional
        The assembled (and possibly factorised) system of ``array``, reused.
    elastic_tensor : ndarray, optional
        The packing's relaxed elastic tensor, reused for the continuum prediction.

    Returns
    -------
    ElasticResponse

    Raises
    ------
    AnalysisError
        For a packing that is not rigid (zero or unstable modes), or a continuum
        prediction that does not exist.
    InputError
        For a bad grain, force, width or grid.
    """
    array = as_array(array) if system is None else system.array
    sysm = elastic_system(array, prestress=prestress) if system is None else system
    d, N = array.dimension, array.n_grains
    F = np.asarray(force, dtype=float).reshape(-1)
    if F.shape != (d,) or not np.all(np.isfinite(F)):
        raise InputError("point-force", f"the force must be {d} finite numbers")
    if not np.any(F):
        raise InputError("point-force", "the force is zero")
    g = _grain_index(array, grain)
    loads = np.tile(-F / N, (N, 1))
    loads[g] += F
    u = sysm.solve(loads)
    res = float(np.max(np.abs((sysm.matrix @ u.reshape(-1)).reshape(N, d) - loads)))
    df, dF = _increments(sysm, u)
    out = {
        "grain": g,
        "force": F,
        "prestress": sysm.prestress,
        "stiffness_source": sysm.stiffness_source,
        "displacements": u,
        "contact_force_increments": df,
        "force_vector_increments": dF,
        "residual": res / float(np.linalg.norm(F)),
    }
    if coarse_grain is None:
        return ElasticResponse(**out)
    W = float(coarse_grain)
    shape = _default_grid(array, W) if grid is None else _shape(grid, d)
    _check_width(array, W, shape)
    if elastic_tensor is None:
        C = elastic(array, system=sysm).elastic_tensor
    else:
        C = np.asarray(elastic_tensor, dtype=float)
    sig = _smooth(_bond_density(array, dF, shape), array.lattice, shape, W)
    cont = continuum_stress(C, array.lattice, array.centers[g], F, W, shape)
    dist = _distances(array.lattice, shape, array.centers[g])
    err = np.sum((sig - cont) ** 2, axis=(-2, -1))
    ref = np.sum(cont**2, axis=(-2, -1))
    far = dist > 2 * W
    dev = float(np.sqrt(err[far].sum() / ref[far].sum())) if far.any() else None
    edges = np.linspace(0.0, float(dist.max()) * (1 + 1e-12), bins + 1)
    which = np.digitize(dist.ravel(), edges) - 1
    e_b = np.bincount(which, err.ravel(), minlength=bins)[:bins]
    r_b = np.bincount(which, ref.ravel(), minlength=bins)[:bins]
    with np.errstate(invalid="ignore", divide="ignore"):
        prof = np.sqrt(np.where(r_b > 0, e_b / r_b, np.nan))
    return ElasticResponse(
        **out,
        width=W,
        grid=shape,
        stress_increment=sig,
        continuum_stress=cont,
        distances=0.5 * (edges[1:] + edges[:-1]),
        relative_deviation=prof,
        deviation=dev,
    )


@dataclass(frozen=True, eq=False)
class CrossoverLength:
    """The length l* beyond which the response is continuum-elastic.

    Attributes
    ----------
    widths : ndarray
        Coarse-graining widths ``W`` (lengths of the packing).
    deviations : ndarray
        ``D(W)``: mean over the loads of the relative deviation beyond ``2 W``.
    spread : ndarray
        Standard error of that mean over the loads.
    l_star : float or None
        Width where ``D`` crosses :data:`CROSSOVER_DEVIATION`; None when it does not
        within the widths (``below``: already continuum at the smallest width).
    status : str
        ``crossed``, ``below`` (D < threshold at every width) or ``above``.
    branch_length : float
        Mean branch length (the unit of the widths).
    loads : int
        Number of point loads averaged.
    """

    widths: np.ndarray
    deviations: np.ndarray
    spread: np.ndarray
    l_star: float | None
    status: str
    branch_length: float
    loads: int

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "widths": self.widths,
            "deviations": self.deviations,
            "spread": self.spread,
            "l_star": self.l_star,
            "status": self.status,
            "threshold": CROSSOVER_DEVIATION,
            "branch_length": self.branch_length,
            "loads": self.loads,
        }


def crossover_length(
    array: ArrayLike,
    *,
    widths=None,
    loads: int = 4,
    seed: int = 0,
    prestress: bool = False,
    system: ElasticSystem | None = None,
) -> CrossoverLength:
    """Estimate l* of a packing from point loads on a few grains.

    Parameters
    ----------
    array : PeriodicArray, import or jam result, or path
        A rigid packing.
    widths : array_like, optional
        Widths ``W`` in units of the mean branch length (default from 1 up to
        ``L / 6`` in factors of sqrt(2), ``L`` the shortest cell vector).
    loads : int
        Grains loaded (chosen at random with ``seed``), each in the d axis directions.
    seed : int
        Seed of the choice of grains.
    prestress : bool
        Include the prestress term (default False). The coarse-grained stress
        increment ``-sym(l dF^T)`` and the energy-based tensor ``C`` differ at the level
        of the prestress, which near jamming shifts ``G`` by several times ``p``, a
        large fraction of ``G`` itself: with the prestress the deviation measured
        includes that mismatch, not only the disorder.
    system : ElasticSystem, optional
        Reused system.

    Returns
    -------
    CrossoverLength
    """
    array = as_array(array) if system is None else system.array
    sysm = elastic_system(array, prestress=prestress) if system is None else system
    C = elastic(array, system=sysm).elastic_tensor
    if C is None:
        raise AnalysisError("the packing is not rigid: no elastic tensor, no l*")
    d, N = array.dimension, array.n_grains
    a = float(np.mean(np.linalg.norm(array.branch_vectors, axis=1)))
    L = float(np.min(np.linalg.norm(array.lattice, axis=1)))
    if widths is None:
        w = a
        ws = []
        while w <= L / 6:
            ws.append(w)
            w *= math.sqrt(2)
        Ws = np.array(ws)
    else:
        Ws = a * np.asarray(widths, dtype=float)
    if len(Ws) == 0:
        raise InputError("widths", "the cell is too small for any coarse-graining width")
    shape = _default_grid(array, float(Ws.min()))
    axes = tuple(range(d))
    gauss = [_gaussian_hat(array.lattice, shape, W) for W in Ws]
    rng = np.random.default_rng(seed)
    grains = rng.choice(N, size=min(loads, N), replace=False)
    devs = np.zeros((len(grains) * d, len(Ws)))
    row = 0
    for g in grains:
        dist = _distances(array.lattice, shape, array.centers[g])
        for axis in range(d):
            F = np.zeros(d)
            F[axis] = 1.0
            loads_ = np.tile(-F / N, (N, 1))
            loads_[g] += F
            u = sysm.solve(loads_)
            _, dF = _increments(sysm, u)
            sig_hat = np.fft.fftn(_bond_density(array, dF, shape), axes=axes)
            cont_hat = _continuum_hat(C, array.lattice, array.centers[g], F, shape)
            for j, W in enumerate(Ws):
                diff = np.real(np.fft.ifftn((sig_hat - cont_hat) * gauss[j], axes=axes))
                cont = np.real(np.fft.ifftn(cont_hat * gauss[j], axes=axes))
                far = dist > 2 * W
                devs[row, j] = math.sqrt(np.sum(diff[far] ** 2) / np.sum(cont[far] ** 2))
            row += 1
    mean = devs.mean(axis=0)
    spread = devs.std(axis=0, ddof=1) / math.sqrt(len(devs)) if len(devs) > 1 else 0 * mean
    below = mean < CROSSOVER_DEVIATION
    if below.all():
        l_star, status = None, "below"
    elif not below.any():
        l_star, status = None, "above"
    else:
        j = int(np.flatnonzero(~below)[-1])  # last width above the threshold
        if j + 1 < len(Ws) and below[j + 1 :].all():
            x0, x1 = math.log(Ws[j]), math.log(Ws[j + 1])
            y0, y1 = math.log(mean[j]), math.log(mean[j + 1])
            t = (math.log(CROSSOVER_DEVIATION) - y0) / (y1 - y0)
            l_star, status = float(math.exp(x0 + t * (x1 - x0))), "crossed"
        else:
            l_star, status = None, "above"
    return CrossoverLength(Ws, mean, spread, l_star, status, a, len(devs))
