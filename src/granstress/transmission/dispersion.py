"""Finite-k dispersion of a periodic array along the depth of a layered slab.

A slab is cut from the array along lattice planes ("layers"). For a wavevector
component ``q`` along the layers, the Bloch modes of the periodic array along the
depth are the solutions of ``E(k) x = 0`` with ``k = q + k_z * down``. In the layer
basis ``(L_1, ..., L_{d-1}, M)`` of :meth:`PeriodicArray.with_basis` (``M`` the
stacking vector, pointing to the top side), the phase of a contact copy in the cell
at ``R = sum_i n_i L_i + n_M M`` is ``exp(-i q.(sum_i n_i L_i)) * lam**n_M`` with

    lam = exp(-i k.M) = exp(-i q.M_par) * exp(i k_z h),

the factor by which a mode is multiplied one layer deeper (``h`` is the layer
spacing, ``M_par`` the in-layer part of ``M``). ``E`` is therefore a Laurent
polynomial in ``lam``. Multiplying the column of a contact with ``n_M > 0`` by
``lam**(-n_M)`` (which moves no finite non-zero root) leaves a polynomial in
``mu = 1/lam`` of degree ``max |n_M|``; its roots are found from a companion
linearisation with the QZ algorithm (``scipy.linalg.eig`` on the pencil),
dropping the roots at 0 and infinity that come from the rank-deficient leading and
trailing coefficients. A pencil that is singular (``det E(q, lam) = 0`` for every
``lam``, e.g. at ``q = 0`` when a layer carries a self-stress of its own) is
flagged rather than solved.

Classification, per layer: ``rate = ln|lam|``; ``|rate| <= tol`` propagating,
``rate < -tol`` decaying with depth, ``rate > tol`` growing with depth. The growth
rate per unit depth is ``ln|lam| / h = -Im k_z``.

For a top-loaded slab of an array at minimal coordination the equilibrium equations
can be marched downwards layer by layer: the forces in the contacts that cross one
cut determine those of the next. The top surface fixes all of them (they vanish
above the top layer; the load enters as a source), so every Bloch mode is excited
in general and the response is stable only when no mode grows with depth. See
``docs/transmission.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from granstress.core.errors import AnalysisError, InputError
from granstress.model.array import PeriodicArray
from granstress.periodic.equilibrium import EquilibriumOperator
from granstress.transmission.slab import layer_basis

#: Default tolerance on ``|ln|lam||`` (per layer) under which a mode is propagating.
PROPAGATING_TOL = 1e-6

#: Roots of the linearised pencil with ``|alpha|`` or ``|beta|`` below this fraction
#: of ``|alpha| + |beta|`` are taken as the spurious roots at 0 or infinity.
INFINITE_ROOT_RTOL = 1e-10

#: A pencil whose smallest singular value at two random ``mu`` (modulus 0.7 to 1.3)
#: falls below this fraction of its norm is treated as singular.
SINGULAR_PENCIL_RTOL = 1e-9

PROPAGATING = "propagating"
DECAYING = "decaying"
GROWING = "growing"


# --------------------------------------------------------------------- layer frame
@dataclass(frozen=True, eq=False)
class LayerFrame:
    """Geometry of a layered slab cut from a periodic array.

    Attributes
    ----------
    basis : ndarray of int, shape (d, d)
        Unimodular ``U``; rows ``0 .. d-2`` are the layer vectors and row ``d-1``
        the stacking vector ``M`` in lattice coordinates (``U @ lattice``).
    layer_vectors : ndarray, shape (d - 1, d)
        Cartesian layer vectors.
    stacking : ndarray, shape (d,)
        Cartesian stacking vector ``M`` (positive component along ``up``), reduced
        so that its in-layer part is as short as possible.
    along : ndarray, shape (d - 1, d)
        Orthonormal in-layer basis; ``q`` components refer to it.
    down : ndarray, shape (d,)
        Unit vector into the slab. 2D: the first layer vector rotated by -90
        degrees (the top is on the side of ``L`` rotated by +90 degrees). 3D:
        ``-(L_1 x L_2)/|L_1 x L_2|``.
    spacing : float
        Layer spacing ``h = M . up``.
    """

    basis: np.ndarray
    layer_vectors: np.ndarray
    stacking: np.ndarray
    along: np.ndarray
    down: np.ndarray
    spacing: float

    @property
    def dimension(self) -> int:
        """Space dimension d."""
        return int(self.down.shape[0])

    @property
    def shift(self) -> np.ndarray:
        """In-layer part of the stacking vector, components along :attr:`along`."""
        return self.along @ self.stacking

    @property
    def period(self) -> float:
        """2D: length of the layer vector (the in-layer period)."""
        return float(np.linalg.norm(self.layer_vectors[0]))

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "basis": self.basis.tolist(),
            "layer_vectors": self.layer_vectors.tolist(),
            "stacking": self.stacking.tolist(),
            "along": self.along.tolist(),
            "down": self.down.tolist(),
            "spacing": self.spacing,
        }


def frame_from_vectors(layer_vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-layer orthonormal basis and the downward unit normal of Cartesian layer vectors.

    Parameters
    ----------
    layer_vectors : array_like, shape (d - 1, d) or (d,) in 2D
        Cartesian layer vectors.

    Returns
    -------
    along : ndarray, shape (d - 1, d)
    down : ndarray, shape (d,)
    """
    Lv = np.atleast_2d(np.asarray(layer_vectors, dtype=float))
    d = Lv.shape[1]
    if d == 2:
        if Lv.shape[0] != 1:
            raise InputError("layer_vector", "2D needs one layer vector")
        n = np.linalg.norm(Lv[0])
        if n == 0:
            raise InputError("layer_vector", "must not be the zero vector")
        e = Lv[0] / n
        return e[None, :], np.array([e[1], -e[0]])
    if d == 3:
        if Lv.shape[0] != 2:
            raise InputError("layer_vectors", "3D needs two layer vectors")
        up = np.cross(Lv[0], Lv[1])
        nu = np.linalg.norm(up)
        if nu <= 1e-12 * np.linalg.norm(Lv[0]) * np.linalg.norm(Lv[1]):
            raise InputError("layer_vectors", "must be linearly independent")
        up = up / nu
        e1 = Lv[0] / np.linalg.norm(Lv[0])
        e2 = np.cross(up, e1)
        return np.array([e1, e2]), -up
    raise InputError("layer_vectors", "dimension must be 2 or 3")


def layer_frame(array: PeriodicArray, layer: Sequence = (1, 0)) -> LayerFrame:
    """The layer basis of a slab cut from ``array``.

    Parameters
    ----------
    array : PeriodicArray
        The periodic array.
    layer : sequence
        2D: integers ``(I, J)`` with ``gcd(I, J) = 1``: the layer vector is
        ``I * lattice[0] + J * lattice[1]``. 3D: two integer triples spanning a
        primitive lattice plane.

    Returns
    -------
    LayerFrame

    Raises
    ------
    InputError
        If the layer vectors are not primitive.
    """
    d = array.dimension
    rows = np.atleast_2d(np.asarray(layer))
    if rows.shape != (d - 1, d) or not np.all(np.equal(np.mod(rows, 1), 0)):
        raise InputError("layer", f"must be {d - 1} integer vector(s) of length {d}")
    rows = rows.astype(np.int64)
    # the one layer basis, shared with the slab solver: the same stacking vector M
    U = layer_basis(array, rows[0] if d == 2 else rows)
    lat = array.lattice
    Lc = U[:-1] @ lat
    along, down = frame_from_vectors(Lc)
    M = U[-1] @ lat
    return LayerFrame(
        basis=U,
        layer_vectors=Lc,
        stacking=M,
        along=along,
        down=down,
        spacing=float(-(M @ down)),
    )


# --------------------------------------------------------------------- the pencil
def _q_vector(q, d: int) -> np.ndarray:
    qv = np.atleast_1d(np.asarray(q, dtype=float))
    if qv.shape != (d - 1,):
        raise InputError("q", f"each q must have {d - 1} component(s)")
    return qv


class BlochPencil:
    """The matrix polynomial ``E_s(q, mu) = sum_j mu**j P_j(q)``, ``mu = 1/lam``.

    Parameters
    ----------
    array : PeriodicArray
        The periodic array (unknowns must equal equations).
    frame : LayerFrame
        The layer basis, from :func:`layer_frame`.
    """

    def __init__(self, array: PeriodicArray, frame: LayerFrame) -> None:
        if array.n_unknowns != array.n_equations:
            raise AnalysisError(
                "the depth dispersion needs a square equilibrium matrix "
                f"(unknowns {array.n_unknowns} != equations {array.n_equations})"
            )
        self.array = array
        self.frame = frame
        self.layered = array.with_basis(frame.basis)
        self.operator = EquilibriumOperator(self.layered)
        nM = self.layered.offsets[:, -1]
        col_contact = np.repeat(np.arange(array.n_contacts), self.layered.unknowns_per_contact)
        #: power of lam removed from every column
        self.column_shift = np.maximum(nM, 0)[col_contact]
        #: polynomial degree in mu
        self.degree = int(np.max(np.abs(nM))) if nM.size else 0
        #: number of contact unknowns that cross a cut between two layers
        self.crossing_unknowns = int(np.sum(np.abs(nM) * self.layered.unknowns_per_contact))

    def _k(self, q: np.ndarray, theta: float) -> np.ndarray:
        """Real Cartesian k with in-layer part q and exp(-i k.M) = exp(i theta)."""
        f = self.frame
        A = np.vstack([f.layer_vectors, f.stacking])
        rhs = np.concatenate([f.layer_vectors @ (q @ f.along), [-theta]])
        return np.linalg.solve(A, rhs)

    def scaled_matrix(self, q, lam: complex) -> np.ndarray:
        """``E(k) diag(lam**-shift)`` at unimodular ``lam`` (real k)."""
        qv = _q_vector(q, self.array.dimension)
        k = self._k(qv, float(np.angle(lam)))
        E = np.asarray(self.operator.matrix(k, sparse=False), dtype=complex)
        lam_u = np.exp(1j * np.angle(lam))
        return E * lam_u ** (-self.column_shift)[None, :]

    def coefficients(self, q) -> list[np.ndarray]:
        """``[P_0, ..., P_r]`` at in-layer wavevector ``q`` (exact up to round-off)."""
        p = self.degree + 1
        lams = np.exp(2j * np.pi * np.arange(p) / p)
        Es = np.array([self.scaled_matrix(q, lam) for lam in lams])
        return [np.tensordot(lams**j, Es, axes=(0, 0)) / p for j in range(p)]

    @staticmethod
    def evaluate(P: list[np.ndarray], mu: complex) -> np.ndarray:
        """``sum_j mu**j P_j``."""
        out = np.zeros_like(P[0])
        for j, Pj in enumerate(P):
            out = out + (mu**j) * Pj
        return out

    def is_singular(self, P: list[np.ndarray], seed: int = 12345) -> bool:
        """Whether ``det E_s(mu)`` vanishes identically (tested at two random mu)."""
        rng = np.random.default_rng(seed)
        norm = sum(np.linalg.norm(Pj, 2) for Pj in P)
        if norm == 0:
            return True
        for _ in range(2):
            mu = np.exp(2j * np.pi * rng.random()) * (0.7 + 0.6 * rng.random())
            s = np.linalg.svd(self.evaluate(P, mu), compute_uv=False)
            if s[-1] > SINGULAR_PENCIL_RTOL * norm:
                return False
        return True

    def roots(self, q) -> tuple[np.ndarray, bool]:
        """Finite non-zero ``lam`` of ``det E(q, lam) = 0`` and the singular flag."""
        P = self.coefficients(q)
        if self.is_singular(P):
            return np.zeros(0, dtype=complex), True
        n = P[0].shape[0]
        r = len(P) - 1
        if r == 0:
            return np.zeros(0, dtype=complex), False
        scale = max(np.linalg.norm(Pj, 2) for Pj in P)
        P = [Pj / scale for Pj in P]
        if r == 1:
            A, B = P[0], -P[1]
        else:
            A = np.zeros((n * r, n * r), dtype=complex)
            B = np.eye(n * r, dtype=complex)
            for i in range(r - 1):
                A[i * n : (i + 1) * n, (i + 1) * n : (i + 2) * n] = np.eye(n)
            for j in range(r):
                A[(r - 1) * n :, j * n : (j + 1) * n] = -P[j]
            B[(r - 1) * n :, (r - 1) * n :] = P[r]
        (alpha, beta) = sla.eig(A, B, right=False, homogeneous_eigvals=True)
        size = np.abs(alpha) + np.abs(beta)
        ok = (np.abs(alpha) > INFINITE_ROOT_RTOL * size) & (
            np.abs(beta) > INFINITE_ROOT_RTOL * size
        )
        mu = alpha[ok] / beta[ok]
        return 1.0 / mu, False


# --------------------------------------------------------------------- dispersion
@dataclass(frozen=True, eq=False)
class Dispersion:
    """Bloch modes of a periodic array along the depth of a slab.

    Attributes
    ----------
    q : ndarray, shape (nq,) in 2D or (nq, 2) in 3D
        In-layer wavevector (radians per unit length, components along
        ``frame.along``).
    lam : ndarray of complex, shape (nq, m)
        Per-layer factor ``exp(-i k.M)`` of each mode (NaN where a q has fewer
        modes). ``|lam| > 1``: the mode grows with depth.
    kz : ndarray of complex, shape (nq, m)
        Depth wavevector ``k_z`` (along ``frame.down``): real part in
        ``(-pi/h, pi/h]``, imaginary part ``-ln|lam|/h``.
    kind : ndarray of str, shape (nq, m)
        ``"propagating"``, ``"decaying"``, ``"growing"`` or ``""`` (no mode).
    singular : ndarray of bool, shape (nq,)
        Pencils that vanish identically (no discrete modes; see module notes).
    frame : LayerFrame
        The slab geometry.
    crossing_unknowns : int
        Contact unknowns crossing a cut between layers, per cell: the number of
        top boundary conditions of the marching problem.
    tol : float
        Classification tolerance on ``|ln|lam||``.
    description : str
        The array's description.
    array : PeriodicArray or None
        The array (used by :func:`warnings` to probe small q).
    """

    q: np.ndarray
    lam: np.ndarray
    kz: np.ndarray
    kind: np.ndarray
    singular: np.ndarray
    frame: LayerFrame
    crossing_unknowns: int
    tol: float = PROPAGATING_TOL
    description: str = field(default="")
    array: PeriodicArray | None = field(default=None, repr=False, compare=False)

    @property
    def rate(self) -> np.ndarray:
        """Growth rate per unit depth ``ln|lam| / h`` (positive: grows), (nq, m)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log(np.abs(self.lam)) / self.frame.spacing

    @property
    def n_modes(self) -> np.ndarray:
        """Number of modes found at every q."""
        return np.sum(self.kind != "", axis=1)

    def counts(self) -> list[dict]:
        """Per q: how many modes propagate, decay and grow."""
        out = []
        for row, sing in zip(self.kind, self.singular, strict=True):
            out.append(
                {
                    PROPAGATING: int(np.sum(row == PROPAGATING)),
                    DECAYING: int(np.sum(row == DECAYING)),
                    GROWING: int(np.sum(row == GROWING)),
                    "singular": bool(sing),
                }
            )
        return out

    @property
    def well_posed(self) -> bool:
        """No mode grows with depth at any sampled q (singular q are skipped)."""
        return not bool(np.any(self.kind == GROWING))

    def growth_factor(self, depth: int) -> np.ndarray:
        """Largest ``|lam|**depth`` over the modes at every q (1 when nothing grows).

        Parameters
        ----------
        depth : int
            Number of layers.
        """
        a = np.abs(self.lam)
        a = np.where(np.isfinite(a), a, 0.0)
        m = np.max(a, axis=1, initial=1.0)
        with np.errstate(over="ignore"):
            return np.maximum(m, 1.0) ** depth

    def to_dict(self) -> dict:
        """JSON-ready form (complex numbers as [re, im])."""

        def cplx(z: np.ndarray) -> list:
            return [
                [None if not np.isfinite(v) else [float(v.real), float(v.imag)] for v in row]
                for row in z
            ]

        return {
            "q": self.q.tolist(),
            "lam": cplx(self.lam),
            "kz": cplx(self.kz),
            "kind": self.kind.tolist(),
            "singular": self.singular.tolist(),
            "frame": self.frame.to_dict(),
            "crossing_unknowns": self.crossing_unknowns,
            "well_posed": self.well_posed,
            "tol": self.tol,
        }


def _track(prev: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Order ``new`` to follow ``prev`` (NaN entries allowed); returns the padded row."""
    m = len(prev)
    out = np.full(m, np.nan + 0j)
    if len(new) == 0:
        return out
    valid = np.flatnonzero(np.isfinite(prev))
    if len(valid) == 0:
        out[: len(new)] = new
        return out
    cost = np.abs(prev[valid][:, None] - new[None, :])
    from scipy.optimize import linear_sum_assignment  # lazy: slow import

    r, c = linear_sum_assignment(cost)
    used = set()
    for i, j in zip(r, c, strict=True):
        out[valid[i]] = new[j]
        used.add(j)
    rest = [new[j] for j in range(len(new)) if j not in used]
    free = [i for i in range(m) if not np.isfinite(out[i])]
    for i, v in zip(free, rest, strict=False):
        out[i] = v
    return out


def dispersion(
    array: PeriodicArray,
    qs,
    layer: Sequence = (1, 0),
    tol: float = PROPAGATING_TOL,
) -> Dispersion:
    """Bloch modes along the depth for every in-layer wavevector in ``qs``.

    Parameters
    ----------
    array : PeriodicArray
        The array (unknowns = equations).
    qs : array_like
        2D: wavenumbers along the layer vector, shape (nq,). 3D: shape (nq, 2),
        components along ``layer_frame(array, layer).along``.
    layer : sequence
        Lattice indices of the layer vector(s) (see :func:`layer_frame`).
    tol : float
        Propagating when ``|ln|lam|| <= tol`` per layer.

    Returns
    -------
    Dispersion
        Modes are followed from one q to the next (in the order given) by
        matching ``lam``.
    """
    frame = layer_frame(array, layer)
    pencil = BlochPencil(array, frame)
    d = array.dimension
    qa = np.asarray(qs, dtype=float)
    qa = qa.reshape(-1) if d == 2 else qa.reshape(-1, d - 1)
    rows, sing = [], []
    for q in qa:
        lam, s = pencil.roots(np.atleast_1d(q))
        rows.append(lam)
        sing.append(s)
    m = max((len(r) for r in rows), default=0)
    lam_t = np.full((len(qa), m), np.nan + 0j)
    prev = np.full(m, np.nan + 0j)
    for i, r in enumerate(rows):
        if len(r) == 0:
            continue
        if not np.any(np.isfinite(prev)):
            order = np.lexsort((np.angle(r), np.abs(r)))
            row = np.full(m, np.nan + 0j)
            row[: len(r)] = r[order]
        else:
            row = _track(prev, r)
        lam_t[i] = row
        prev = np.where(np.isfinite(row), row, prev)
    h = frame.spacing
    shift = frame.shift
    qM = qa * shift[0] if d == 2 else qa @ shift
    with np.errstate(divide="ignore", invalid="ignore"):
        re = (np.angle(lam_t) + qM[:, None]) / h
        re = (re + np.pi / h) % (2 * np.pi / h) - np.pi / h
        im = -np.log(np.abs(lam_t)) / h
        kz = re + 1j * im
        rate = np.log(np.abs(lam_t))
    kind = np.full(lam_t.shape, "", dtype=object)
    fin = np.isfinite(lam_t)
    kind[fin & (np.abs(rate) <= tol)] = PROPAGATING
    kind[fin & (rate < -tol)] = DECAYING
    kind[fin & (rate > tol)] = GROWING
    return Dispersion(
        q=qa,
        lam=lam_t,
        kz=kz,
        kind=kind.astype(str),
        singular=np.array(sing, dtype=bool),
        frame=frame,
        crossing_unknowns=pencil.crossing_unknowns,
        tol=tol,
        description=array.description,
        array=array,
    )


def brillouin_zone(array: PeriodicArray, n: int = 65, layer: Sequence = (1, 0)) -> np.ndarray:
    """``n`` wavenumbers spanning ``[-pi/|L|, pi/|L|]`` along a 2D layer (endpoints kept)."""
    if array.dimension != 2:
        raise AnalysisError("brillouin_zone samples 2D layers only; pass q vectors in 3D")
    frame = layer_frame(array, layer)
    P = frame.period
    return np.linspace(-np.pi / P, np.pi / P, n)


def small_q_rays(
    array: PeriodicArray, layer: Sequence = (1, 0), q: float = 1e-4, rtol: float = 0.05
) -> dict:
    """Ray directions from the continuum branches of the 2D dispersion near q = 0.

    A branch with ``Re k_z(q) ~ s q`` corresponds to plane waves with wavevector
    along ``along + s * down``; the ray ``t`` is perpendicular to it,
    ``t ~ -s * along + down`` (unit, into the slab). Branches are read at ``q`` and
    ``2 q``; a root ``lam(q)`` belongs to a continuum branch when ``lam(2q)`` has a
    root within ``rtol * |lam(q)**2 - 1| + 10 q**2`` of ``lam(q)**2`` (``k_z``
    linear in q); the other roots are lattice modes without a continuum limit.

    Parameters
    ----------
    array : PeriodicArray
        A 2D array.
    layer : sequence
        Layer indices.
    q : float
        Small wavenumber at which slopes are read.
    rtol : float
        Relative tolerance of the linear-scaling test.

    Returns
    -------
    dict
        ``rays`` (r, 2) unit directions into the slab, ``slopes`` (r,) ``dk_z/dq``,
        ``rates`` (r,) growth rates per unit depth of those branches at ``q``,
        ``lattice_modes`` the ``lam`` of the other modes, ``frame``.
    """
    if array.dimension != 2:
        raise AnalysisError("small_q_rays is 2D only")
    f = layer_frame(array, layer)
    pencil = BlochPencil(array, f)
    lam1, sing1 = pencil.roots(np.array([q]))
    lam2, sing2 = pencil.roots(np.array([2 * q]))
    if sing1 or sing2:
        raise AnalysisError(f"the layer pencil is singular at q = {q}")
    h = f.spacing
    shift = f.shift[0]
    rays, slopes, rates, other = [], [], [], []
    for lam in lam1:
        # a continuum branch has k_z linear in q, i.e. lam(2q) ~ lam(q)**2
        target = lam * lam
        j = int(np.argmin(np.abs(lam2 - target))) if len(lam2) else -1
        kz = (np.angle(lam) + q * shift) / h - 1j * np.log(np.abs(lam)) / h
        kz = complex((kz.real + np.pi / h) % (2 * np.pi / h) - np.pi / h, kz.imag)
        linear = j >= 0 and abs(lam2[j] - target) <= rtol * abs(target - 1) + 10 * q * q
        if linear and abs(kz.real) * h < 0.5:
            sl = kz.real / q
            t = -sl * f.along[0] + f.down
            rays.append(t / np.linalg.norm(t))
            slopes.append(sl)
            rates.append(-kz.imag)
        else:
            other.append(complex(lam))
    order = np.argsort(slopes)
    return {
        "rays": np.array(rays).reshape(-1, 2)[order],
        "slopes": np.array(slopes)[order],
        "rates": np.array(rates)[order],
        "lattice_modes": other,
        "frame": f,
    }


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def warnings(
    source: Dispersion | PeriodicArray,
    depth: int,
    threshold: float = 1e3,
    layer: Sequence = (1, 0),
    n: int = 65,
    tol: float = PROPAGATING_TOL,
) -> list[str]:
    """Plain-language warnings about modes that grow with depth in a slab.

    Parameters
    ----------
    source : Dispersion or PeriodicArray
        A computed dispersion, or a 2D array (then the layer's Brillouin zone is
        sampled with ``n`` wavenumbers).
    depth : int
        Number of layers of the slab.
    threshold : float
        Warn when some mode grows by more than this factor over ``depth`` layers.
    layer, n, tol
        Used only when ``source`` is an array.

    Returns
    -------
    list of str
        Empty when the slab response is not dominated by growing modes.
    """
    if isinstance(source, PeriodicArray):
        disp = dispersion(source, brillouin_zone(source, n, layer), layer, tol)
    else:
        disp = source
    out: list[str] = []
    qabs = np.abs(disp.q) if disp.q.ndim == 1 else np.linalg.norm(disp.q, axis=1)
    sing_q = disp.singular & (qabs > 0)
    if np.any(sing_q):
        out.append(
            f"the layer equations are singular at {int(np.sum(sing_q))} sampled q != 0 (e.g. "
            f"q = {_fmt(float(np.ravel(disp.q[sing_q])[0]))}): the depth modes are not "
            "defined there (a self-stress or mechanism of a single layer)"
        )
    growth = disp.growth_factor(depth)
    worst = int(np.argmax(growth))
    gmax = float(growth[worst])
    if not np.isfinite(gmax) or gmax > threshold:
        lam_row = np.abs(disp.lam[worst])
        j = int(np.nanargmax(lam_row))
        n_grow = int(np.max(np.sum(disp.kind == GROWING, axis=1)))
        qv = disp.q[worst]
        qtxt = _fmt(float(qv)) if np.ndim(qv) == 0 else "(" + ", ".join(_fmt(v) for v in qv) + ")"
        gtxt = "more than 1e308" if not np.isfinite(gmax) else _fmt(gmax)
        msg = (
            f"{n_grow} of the {disp.lam.shape[1]} depth modes grow with depth: the worst "
            f"(mode {j + 1} at q = {qtxt}, |lam| = {_fmt(float(lam_row[j]))} per layer) "
            f"grows by a factor {gtxt} over {depth} layers. The response of a "
            "top-loaded slab of this depth is dominated by modes that grow with depth, "
            "not by the rays of the load: the top-loaded problem is unstable"
        )
        out.append(msg + _growth_character(disp, qabs))
    return out


def _growth_character(disp: Dispersion, qabs: np.ndarray) -> str:
    """Whether the growth survives the continuum limit (rate ~ |q| or a constant).

    The largest growth rate is probed at two small wavenumbers ``q0`` and ``2 q0``
    along the direction of the worst sampled q; ``rate ~ q**p`` with ``p < 1.5``
    means the leading-order continuum law is itself ill-posed.
    """
    if disp.array is None:
        return ""
    f = disp.frame
    d = f.dimension
    worst = int(np.argmax(disp.growth_factor(1)))
    qw = np.atleast_1d(disp.q[worst]).astype(float)
    nq = float(np.linalg.norm(qw))
    direction = qw / nq if nq > 0 else np.eye(d - 1)[0]
    period = float(np.max(np.linalg.norm(f.layer_vectors, axis=1)))
    q0 = 1e-3 * np.pi / period
    probe = np.array([q0 * direction, 2 * q0 * direction])
    probe = probe[:, 0] if d == 2 else probe
    small = dispersion(disp.array, probe, f.basis[:-1] if d == 3 else f.basis[0], disp.tol)
    r = np.nanmax(np.where(np.isfinite(small.lam), small.rate, np.nan), axis=1)
    if np.all(r > 0):
        p = np.log(r[1] / r[0]) / np.log(2.0)
        if p < 1.5:
            return (
                f"; the growth rate scales as |q|^{p:.2g} as q -> 0, so the leading-order "
                "continuum law itself is ill-posed for a top load (elliptic, or a "
                "near-degenerate differential law)"
            )
        return (
            f"; the growth rate vanishes as |q|^{p:.2g} as q -> 0: it comes from "
            "corrections beyond the leading-order continuum law and is strongest at "
            "short wavelengths (lattice scale)"
        )
    return (
        "; no mode grows as q -> 0: the growth is confined to short wavelengths "
        "(lattice-scale modes)"
    )


__all__ = [
    "DECAYING",
    "GROWING",
    "PROPAGATING",
    "BlochPencil",
    "Dispersion",
    "LayerFrame",
    "brillouin_zone",
    "dispersion",
    "frame_from_vectors",
    "layer_frame",
    "small_q_rays",
    "warnings",
]
