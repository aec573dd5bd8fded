"""Linear elasticity of a packing of compliant frictionless spheres or disks.

The grains sit in a fixed periodic cell; contact ``c`` joins ``g`` and the image of
``h`` at branch vector ``l_c`` (length ``r_c``, unit ``n_c = l_c / r_c``), with
normal stiffness ``k_c`` and compressive normal force ``f_c`` (positive when the
grains push each other apart). Its energy ``U_c(r)`` has ``U_c' = -f_c`` and
``U_c'' = k_c`` at ``r_c``: the interaction law itself when the array carries one
(:mod:`granstress.model.compliance`; stiffnesses and forces from the law), else a
harmonic spring of stiffness ``k_c`` whose rest length makes its force the measured
``f_c`` (``f_c = 0`` without measured forces).

Stiffness (dynamical) matrix
----------------------------
For a relative displacement ``delta`` of the two grains,
``|l + delta| = r + n.delta + (|delta|^2 - (n.delta)^2) / (2 r) + O(delta^3)``, so
the second-order energy of the contact is ``(1/2) delta^T K_c delta`` with

    K_c = k_c n n^T - (f_c / r_c) (I - n n^T),

the contact-stiffness term and the prestress term (which softens the transverse
directions of compressed contacts). ``prestress=False`` keeps ``k_c n n^T`` only. The
``(N d) x (N d)`` matrix ``H`` is assembled from these blocks (sparse). The d
translations are exact zero modes; the others are counted on ``H`` with grain 0
pinned (``H_r``, whose null space is that of ``H`` modulo translations).

Zero modes: rank decision
-------------------------
The eigenvalues of ``H_r`` are divided by the Gershgorin bound
``max_i sum_j |H_ij|`` (at least the largest eigenvalue, and within a small factor of
it); a relative eigenvalue of magnitude at most ``RANK_RTOL = 1e-8`` is a zero mode. Up to
:data:`DENSE_MODES_LIMIT` unknowns every eigenvalue is computed (dense); beyond, the
smallest-magnitude ones by shift-invert Lanczos about 0 with the sparse LU of
``H_r`` (in blocks of :data:`SPARSE_MODES` until one above the tolerance is found).
The decision (:class:`~granstress.core.linalg.RankDecision`) reports the gap: the
smallest relative eigenvalue kept and the largest dropped. Eigenvalues below
``-RANK_RTOL`` are unstable modes (the prestress is then not at an energy minimum).
An array with zero or unstable modes is not rigid: it gets their counts, and no
number from a singular solve.

Elastic tensor
--------------
The lattice and every grain position are mapped by ``F = I + eps`` (eps symmetric):
``l_c -> F l_c``. The grains then relax by non-affine displacements ``u``. To second
order, with ``delta_c = eps l_c + u_h - u_g``,

    U(eps, u) = U(0) + sum_c U_c' n_c.(eps l_c) + (1/2) sum_c delta_c^T K_c delta_c

(the term linear in ``u`` is minus the net force on the grains, zero in equilibrium;
its size is reported as ``force_balance_residual``). The first term is
``V sigma:eps`` with the Love-Weber stress ``sigma = -(1/V) sum_c f_c n_c l_c^T``
(tensile positive). Minimising over ``u`` (one sparse solve with ``H_r`` for the
``d (d + 1) / 2`` strain directions) gives
``(V / 2) eps:C:eps = (1/2) sum_c (eps l_c)^T K_c (eps l_c) - (1/2) b^T H^+ b``,
``b`` the forces of the affine strain on the grains. ``C`` is assembled from this
quadratic form on a Frobenius-orthonormal basis of symmetric strains, so it has the
minor and major symmetries; ``V`` is the cell volume before the strain, and ``C``
includes the prestress terms (with ``prestress=False`` only ``k n n`` per contact).
The affine tensor drops the relaxation. Isotropic projections:
``B = C_iijj / d^2``, ``G = (C_ijij - C_iijj / d) / (d^2 + d - 2)``
(for ``C = lambda I I + 2 mu I_sym``: ``B = lambda + 2 mu / d``, ``G = mu``).

Units: ``C`` is energy per volume. Scaling every length by ``s`` with
:meth:`~granstress.model.array.PeriodicArray.transformed` (forces kept, stiffnesses
divided by ``s``) multiplies ``C``, ``B``, ``G`` and the pressure by ``s**(1 - d)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import AnalysisError, InputError
from granstress.core.linalg import (
    RANK_RTOL,
    RankDecision,
    decide_rank,
    smallest_eigenvalues,
    sparse_lu,
    sym_basis,
)
from granstress.model.array import GEOMETRY_RTOL, PeriodicArray
from granstress.model.compliance import contact_stiffness, law_forces
from granstress.model.inputs import ArrayLike, as_array

__all__ = [
    "DENSE_MODES_LIMIT",
    "DOS_DENSE_LIMIT",
    "DensityOfStates",
    "density_of_states",
    "ElasticResult",
    "ElasticSystem",
    "bulk_modulus",
    "elastic",
    "elastic_system",
    "shear_modulus",
]

#: Up to this many unknowns (``d (N - 1)``) the zero modes come from every eigenvalue
#: of the pinned stiffness matrix (dense); beyond, from the smallest by shift-invert.
DENSE_MODES_LIMIT = 1500

#: Block of smallest eigenvalues computed at a time on the sparse path.
SPARSE_MODES = 8

#: Up to this many unknowns (N d) the density of states has every mode (dense);
#: beyond, the lowest :data:`DOS_SPARSE_MODES` by shift-invert.
DOS_DENSE_LIMIT = 10_000

#: Lowest modes of the sparse density of states.
DOS_SPARSE_MODES = 200

#: Relative accuracy of the eigenvalues of the sparse path (shift-invert Lanczos).
SPARSE_MODES_RTOL = 1e-8


def bulk_modulus(C: np.ndarray) -> float:
    """``C_iijj / d^2``, the isotropic bulk projection of an elastic tensor."""
    d = C.shape[0]
    return float(np.einsum("iijj->", C)) / d**2


def shear_modulus(C: np.ndarray) -> float:
    """``(C_ijij - C_iijj / d) / (d^2 + d - 2)``, the isotropic shear projection."""
    d = C.shape[0]
    return float(np.einsum("ijij->", C) - np.einsum("iijj->", C) / d) / (d * d + d - 2)


def _check_geometry(array: PeriodicArray) -> None:
    """Frictionless contacts along the branch vector (spheres or disks) only."""
    if array.friction.any():
        c = int(np.flatnonzero(array.friction)[0])
        raise AnalysisError(
            f"contacts[{c}].friction: the elastic analysis is for frictionless spheres or "
            "disks (rough contacts are not supported)"
        )
    l = array.branch_vectors
    r = np.linalg.norm(l, axis=1)
    off = np.linalg.norm(l - np.einsum("ij,ij->i", l, array.normals)[:, None] * array.normals, 1)
    bad = off > 1e3 * GEOMETRY_RTOL * np.maximum(r, array.length_scale * 1e-12)
    if bad.any():
        c = int(np.flatnonzero(bad)[0])
        raise AnalysisError(
            f"contacts[{c}].normal: not along the branch vector; the elastic analysis is for "
            "spheres or disks (central contacts)"
        )


@dataclass(frozen=True, eq=False)
class ElasticSystem:
    """The stiffness matrix of a packing and what the elastic analyses reuse.

    Attributes
    ----------
    array : PeriodicArray
        The packing.
    prestress : bool
        Whether ``K_c`` includes ``-(f_c / r_c) (I - n n)``.
    stiffness : ndarray, shape (C,)
        Normal stiffness ``k_c`` used.
    forces : ndarray, shape (C,)
        Compressive normal forces ``f_c`` of the prestress (zeros for
        ``prestress_forces == "none"``).
    stiffness_source : str
        ``law``, ``file`` or ``uniform``.
    prestress_forces : str
        Where ``forces`` come from: ``law``, ``file`` (measured) or ``none``.
    blocks : ndarray, shape (C, d, d)
        ``K_c``.
    matrix : scipy.sparse.csr_array, shape (N d, N d)
        ``H``.
    """

    array: PeriodicArray
    prestress: bool
    stiffness: np.ndarray
    forces: np.ndarray
    stiffness_source: str
    prestress_forces: str
    blocks: np.ndarray
    matrix: sp.csr_array
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def dimension(self) -> int:
        """d."""
        return self.array.dimension

    @property
    def unknowns(self) -> int:
        """``d (N - 1)``: displacements with grain 0 pinned."""
        return self.dimension * (self.array.n_grains - 1)

    @property
    def pinned(self) -> sp.csc_array:
        """``H_r``: ``H`` without grain 0's rows and columns."""
        if "pinned" not in self._cache:
            d = self.dimension
            self._cache["pinned"] = sp.csc_array(self.matrix[d:, d:])
        return self._cache["pinned"]

    @property
    def scale(self) -> float:
        """Gershgorin bound ``max_i sum_j |H_ij|`` on the largest eigenvalue of ``H``
        (at least ``lambda_max``, and at most ``2 z_max k_max``)."""
        if "scale" not in self._cache:
            self._cache["scale"] = float(np.max(abs(self.matrix).sum(axis=1), initial=0.0))
        return self._cache["scale"]

    def lu(self):
        """The sparse LU of ``H_r`` (computed once).

        Symmetric mode (no pivoting off the diagonal) with the minimum-degree
        ordering of ``H_r + H_r^T``; an exactly singular matrix falls back to
        :func:`~granstress.core.linalg.sparse_lu` (partial pivoting, perturbed).
        """
        if "lu" not in self._cache:
            from scipy.sparse.linalg import splu

            try:
                lu = splu(
                    self.pinned,
                    permc_spec="MMD_AT_PLUS_A",
                    diag_pivot_thresh=0.0,
                    options={"SymmetricMode": True},
                )
            except RuntimeError:
                lu = sparse_lu(self.pinned, max(self.scale, 1e-300))
            self._cache["lu"] = lu
        return self._cache["lu"]

    def modes(self, rtol: float = RANK_RTOL) -> tuple[RankDecision, int]:
        """The rank decision on ``H_r`` and the number of unstable (negative) modes."""
        key = ("modes", rtol)
        if key in self._cache:
            return self._cache[key]
        n = self.unknowns
        if n == 0:
            out = (RankDecision("pinned stiffness matrix", 0, 0, 0.0, None, None, rtol), 0)
            self._cache[key] = out
            return out
        top = self.scale
        if n <= DENSE_MODES_LIMIT:
            lam = np.linalg.eigvalsh(self.pinned.toarray())
        else:
            lam = self._smallest(rtol * top)
        rel = lam / top if top > 0 else np.zeros_like(lam)
        unstable = int(np.count_nonzero(rel < -rtol))
        mags = np.sort(np.abs(rel))[::-1]
        dec = decide_rank(mags, "pinned stiffness matrix H_r / Gershgorin bound", n, rtol)
        if n > DENSE_MODES_LIMIT:
            # only the smallest eigenvalues were computed: every other one is kept
            dec = RankDecision(
                "pinned stiffness matrix H_r / Gershgorin bound (sparse)",
                n - (len(mags) - dec.rank),
                n,
                dec.tolerance,
                dec.smallest_kept,
                dec.largest_dropped,
                rtol,
            )
        out = (dec, unstable)
        self._cache[key] = out
        return out

    def _smallest(self, cut: float) -> np.ndarray:
        """Smallest-magnitude eigenvalues of ``H_r`` by shift-invert Lanczos about 0
        (with :meth:`lu`), in growing blocks until one has magnitude above ``cut``."""
        return smallest_eigenvalues(
            self.pinned, self.lu().solve, cut, block=SPARSE_MODES, rtol=SPARSE_MODES_RTOL
        )

    def solve(self, loads: np.ndarray) -> np.ndarray:
        """Displacements ``u`` with ``H u = loads`` for balanced loads.

        Parameters
        ----------
        loads : ndarray, shape (N, d) or (N, d, m)
            Forces on the grains; each column must sum to zero over the grains.

        Returns
        -------
        ndarray, same shape
            Displacements with zero mean (the translation fixed).

        Raises
        ------
        AnalysisError
            When the packing has zero or unstable modes (not rigid).
        """
        dec, unstable = self.modes()
        zero = dec.size - dec.rank
        if zero or unstable:
            raise AnalysisError(
                f"the packing is not rigid: {zero} zero modes and {unstable} unstable modes "
                "beyond the translations; no response from a singular solve"
            )
        d, N = self.dimension, self.array.n_grains
        b = np.asarray(loads, dtype=float)
        shape = b.shape
        flat = b.reshape(N * d, -1)
        x = np.zeros_like(flat)
        if N > 1:
            x[d:] = self.lu().solve(np.ascontiguousarray(flat[d:]))
        u = x.reshape(shape)
        return u - u.mean(axis=0, keepdims=True)


def elastic_system(array: ArrayLike, *, prestress: bool = True) -> ElasticSystem:
    """Assemble the stiffness matrix of a packing.

    Parameters
    ----------
    array : PeriodicArray
        Frictionless spheres or disks (contacts along the branch vectors).
    prestress : bool
        Include the prestress term ``-(f / r) (I - n n)`` of every contact.

    Returns
    -------
    ElasticSystem

    Raises
    ------
    AnalysisError
        For rough contacts or contacts off the branch vector.
    InputError
        For stored stiffnesses that disagree with the array's law, or an incomplete
        set of measured forces.
    """
    array = as_array(array)
    _check_geometry(array)
    k2, source = contact_stiffness(array)
    k = np.ascontiguousarray(k2[:, 0])
    C, d, N = array.n_contacts, array.dimension, array.n_grains
    if source == "law":
        f = law_forces(array, array.interaction)
        fsource = "law"
    elif array.forces is not None:
        f = np.asarray(array.normal_forces, dtype=float)
        if np.isnan(f).any():
            c = int(np.flatnonzero(np.isnan(f))[0])
            raise InputError(
                f"contacts[{c}].force",
                "missing: the prestress needs every contact's force (or none)",
            )
        fsource = "file"
    else:
        f = np.zeros(C)
        fsource = "none"
    l = array.branch_vectors
    r = np.linalg.norm(l, axis=1)
    n = l / r[:, None]
    nn = n[:, :, None] * n[:, None, :]
    K = k[:, None, None] * nn
    if prestress:
        K = K - (f / r)[:, None, None] * (np.eye(d)[None] - nn)
    g, h = array.between[:, 0], array.between[:, 1]
    ii, jj = np.meshgrid(np.arange(d), np.arange(d), indexing="ij")
    rows, cols, vals = [], [], []
    for a, b, sign in ((g, g, 1.0), (h, h, 1.0), (g, h, -1.0), (h, g, -1.0)):
        rows.append((a[:, None, None] * d + ii[None]).ravel())
        cols.append((b[:, None, None] * d + jj[None]).ravel())
        vals.append((sign * K).ravel())
    H = sp.coo_array(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(N * d,) * 2
    ).tocsr()
    H.sum_duplicates()
    return ElasticSystem(array, prestress, k, f, source, fsource, K, H)


@dataclass(frozen=True, eq=False)
class ElasticResult:
    """The elastic response of a periodic packing (:func:`elastic`).

    Attributes
    ----------
    dimension, grains, contacts : int
        d, N, C.
    excess_contacts : int
        ``C - (d (N - 1) + 1)``: contacts above the isostatic count.
    volume : float
        Cell volume V.
    stiffness_source : str
        ``law``, ``file`` or ``uniform`` (:mod:`granstress.model.compliance`).
    prestress : bool
        Whether the prestress terms are included.
    prestress_forces : str
        Where the contact forces came from: ``law``, ``file`` or ``none``.
    stress : ndarray, shape (d, d)
        Love-Weber stress of the contact forces (tensile positive).
    pressure : float
        ``-tr(stress) / d``.
    force_balance_residual : float
        Largest net force on a grain over the mean contact force (0 without forces).
    zero_modes : int
        Zero modes beyond the d translations.
    unstable_modes : int
        Negative eigenvalues of the stiffness matrix (beyond the tolerance).
    rigid : bool
        No zero and no unstable modes: the elastic tensor exists.
    zero_mode_decision : RankDecision
        The decision, with its gap.
    affine_elastic_tensor : ndarray, shape (d, d, d, d)
        C without the non-affine relaxation.
    elastic_tensor : ndarray or None
        The relaxed C; None when not rigid.
    bulk_modulus, shear_modulus : float or None
        Isotropic projections of ``elastic_tensor``.
    affine_bulk_modulus, affine_shear_modulus : float
        The same of ``affine_elastic_tensor``.
    """

    dimension: int
    grains: int
    contacts: int
    excess_contacts: int
    volume: float
    stiffness_source: str
    prestress: bool
    prestress_forces: str
    stress: np.ndarray
    pressure: float
    force_balance_residual: float
    zero_modes: int
    unstable_modes: int
    rigid: bool
    zero_mode_decision: RankDecision
    affine_elastic_tensor: np.ndarray
    elastic_tensor: np.ndarray | None
    bulk_modulus: float | None
    shear_modulus: float | None
    affine_bulk_modulus: float
    affine_shear_modulus: float

    def to_dict(self) -> dict:
        """JSON-ready form (``docs/format.md``)."""
        return {
            "dimension": self.dimension,
            "grains": self.grains,
            "contacts": self.contacts,
            "excess_contacts": self.excess_contacts,
            "volume": self.volume,
            "stiffness_source": self.stiffness_source,
            "prestress": self.prestress,
            "prestress_forces": self.prestress_forces,
            "stress": self.stress,
            "pressure": self.pressure,
            "force_balance_residual": self.force_balance_residual,
            "zero_modes": self.zero_modes,
            "unstable_modes": self.unstable_modes,
            "rigid": self.rigid,
            "zero_mode_decision": self.zero_mode_decision.to_dict(),
            "elastic_tensor": self.elastic_tensor,
            "affine_elastic_tensor": self.affine_elastic_tensor,
            "bulk_modulus": self.bulk_modulus,
            "shear_modulus": self.shear_modulus,
            "affine_bulk_modulus": self.affine_bulk_modulus,
            "affine_shear_modulus": self.affine_shear_modulus,
        }

    def __repr__(self) -> str:
        head = (
            f"ElasticResult({self.dimension}D, {self.grains} grains, {self.contacts} contacts, "
            f"excess {self.excess_contacts}, stiffness {self.stiffness_source}, "
            f"prestress {'on' if self.prestress else 'off'}, p = {self.pressure:.4g}"
        )
        if not self.rigid:
            return head + f", not rigid: {self.zero_modes} zero, {self.unstable_modes} unstable)"
        ratio = self.shear_modulus / self.bulk_modulus if self.bulk_modulus else float("nan")
        return head + (
            f", B = {self.bulk_modulus:.4g}, G = {self.shear_modulus:.4g}, G/B = {ratio:.4g})"
        )


def _tensor(gram: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """``C_ijkl = sum_mn G_mn E_m,ij E_n,kl`` (symmetrised against round-off)."""
    g = 0.5 * (gram + gram.T)
    return np.einsum("mn,mij,nkl->ijkl", g, basis, basis)


def elastic(
    array: ArrayLike, *, prestress: bool = True, system: ElasticSystem | None = None
) -> ElasticResult:
    """The elastic tensor of a periodic packing in its fixed cell.

    Parameters
    ----------
    array : PeriodicArray, import or jam result, or path
        Frictionless spheres or disks (anything :func:`granstress.model.inputs.as_array`
        accepts); stiffnesses from the array's law, its ``stiffness`` field, or unit
        springs (``stiffness_source``).
    prestress : bool
        Include the prestress terms (default); ``False`` keeps ``k n n`` only.
    system : ElasticSystem, optional
        An already assembled system of ``array`` (reused, with its factorisation).

    Returns
    -------
    ElasticResult
        See the module docstring for the definitions.

    Examples
    --------
    >>> from granstress.model.generators import generate
    >>> res = elastic(generate("disks_triangular"))   # unit springs, unit triangular lattice
    >>> round(res.bulk_modulus, 6), round(res.shear_modulus, 6)   # sqrt(3)/2, sqrt(3)/4
    (0.866025, 0.433013)
    """
    array = as_array(array) if system is None else system.array
    sysm = elastic_system(array, prestress=prestress) if system is None else system
    d, N, C = array.dimension, array.n_grains, array.n_contacts
    V = array.volume
    l = array.branch_vectors
    r = np.linalg.norm(l, axis=1)
    n = l / r[:, None]
    f = sysm.forces
    stress = -np.einsum("c,ci,cj->ij", f, n, l) / V
    stress = 0.5 * (stress + stress.T) + 0.0
    net = np.zeros((N, d))
    np.add.at(net, array.between[:, 0], -f[:, None] * n)
    np.add.at(net, array.between[:, 1], f[:, None] * n)
    fmean = float(np.mean(np.abs(f)))
    residual = float(np.max(np.linalg.norm(net, axis=1))) / fmean if fmean > 0 else 0.0
    E = sym_basis(d)  # (D, d, d)
    D = E.shape[0]
    el = np.einsum("mij,cj->mci", E, l)  # affine relative displacement of each contact
    Kel = np.einsum("cij,mcj->mci", sysm.blocks, el)
    A = np.einsum("mci,nci->mn", el, Kel)
    b = np.zeros((D, N, d))
    g, h = array.between[:, 0], array.between[:, 1]
    for m in range(D):
        np.add.at(b[m], h, Kel[m])
        np.add.at(b[m], g, -Kel[m])
    C_aff = _tensor(A / V, E)
    dec, unstable = sysm.modes()
    zero = dec.size - dec.rank
    rigid = zero == 0 and unstable == 0
    C_full = None
    if rigid:
        u = sysm.solve(np.moveaxis(b, 0, -1))  # (N, d, D)
        relax = np.einsum("mgi,gin->mn", b, u)
        C_full = _tensor((A - relax) / V, E)
    return ElasticResult(
        dimension=d,
        grains=N,
        contacts=C,
        excess_contacts=C - (d * (N - 1) + 1),
        volume=V,
        stiffness_source=sysm.stiffness_source,
        prestress=sysm.prestress,
        prestress_forces=sysm.prestress_forces,
        stress=stress,
        pressure=-float(np.trace(stress)) / d + 0.0,
        force_balance_residual=residual,
        zero_modes=zero,
        unstable_modes=unstable,
        rigid=rigid,
        zero_mode_decision=dec,
        affine_elastic_tensor=C_aff,
        elastic_tensor=C_full,
        bulk_modulus=None if C_full is None else bulk_modulus(C_full),
        shear_modulus=None if C_full is None else shear_modulus(C_full),
        affine_bulk_modulus=bulk_modulus(C_aff),
        affine_shear_modulus=shear_modulus(C_aff),
    )


@dataclass(frozen=True, eq=False)
class DensityOfStates:
    """Vibrational modes of a packing (unit mass per grain) and their density.

    Attributes
    ----------
    frequencies : ndarray
        ``omega = sqrt(lambda)`` of the stiffness matrix ``H``, ascending, the d
        translations left out (negative eigenvalues give NaN); every mode
        (``complete``) or the lowest ones.
    complete : bool
        Every mode was computed (dense).
    method : str
        ``dense`` or ``shift-invert``.
    edges, density : ndarray
        Histogram of the frequencies: ``density`` integrates to 1 over ``edges``
        (complete), or to the fraction of the ``d (N - 1)`` modes computed.
    omega_star : float or None
        The lowest frequency at which the density reaches half its largest value
        (complete spectra only): the onset of the plateau of excess modes, which
        scales with Delta z near jamming (Silbert, Liu and Nagel, PRL 95, 098301).
    """

    frequencies: np.ndarray
    complete: bool
    method: str
    edges: np.ndarray
    density: np.ndarray
    omega_star: float | None

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "modes": len(self.frequencies),
            "complete": self.complete,
            "method": self.method,
            "omega_star": self.omega_star,
            "edges": self.edges,
            "density": self.density,
            "frequencies": self.frequencies,
        }


def density_of_states(
    array: ArrayLike,
    *,
    prestress: bool = True,
    bins: int | None = None,
    system: ElasticSystem | None = None,
) -> DensityOfStates:
    """Vibrational density of states of a packing (unit masses).

    Parameters
    ----------
    array : PeriodicArray, import or jam result, or path
        Frictionless spheres or disks.
    prestress : bool
        Include the prestress term.
    bins : int, optional
        Histogram bins (equal widths from 0 to the largest frequency computed); by
        default one per 20 modes, between 5 and 50.
    system : ElasticSystem, optional
        Reused system.

    Returns
    -------
    DensityOfStates
        Every mode up to :data:`DOS_DENSE_LIMIT` unknowns, else the lowest
        :data:`DOS_SPARSE_MODES` (by shift-invert about a small negative shift, with
        a sparse LU of the shifted matrix).
    """
    from scipy.sparse.linalg import eigsh

    sysm = elastic_system(array, prestress=prestress) if system is None else system
    H = sysm.matrix
    n, d = H.shape[0], sysm.dimension
    total = n - d
    if n <= DOS_DENSE_LIMIT:
        lam = np.linalg.eigvalsh(H.toarray())
        complete, method = True, "dense"
    else:
        k = min(DOS_SPARSE_MODES + d, n - 1)
        shift = -1e-6 * sysm.scale
        lam = eigsh(H, k=k, sigma=shift, which="LM", return_eigenvectors=False, tol=1e-8)
        complete, method = False, "shift-invert"
    lam = np.sort(lam)[d:]  # the translations: the d smallest
    with np.errstate(invalid="ignore"):
        omega = np.where(lam >= 0, np.sqrt(np.abs(lam)), np.nan)
    good = omega[np.isfinite(omega)]
    top = float(good.max()) if good.size else 1.0
    if bins is None:
        bins = int(np.clip(good.size // 20, 5, 50))
    edges = np.linspace(0.0, top * (1 + 1e-12), bins + 1)
    counts, _ = np.histogram(good, edges)
    density = counts / (total * np.diff(edges))
    star = None
    if complete and density.max() > 0:
        j = int(np.flatnonzero(density >= 0.5 * density.max())[0])
        star = float(0.5 * (edges[j] + edges[j + 1]))
    return DensityOfStates(omega, complete, method, edges, density, star)
