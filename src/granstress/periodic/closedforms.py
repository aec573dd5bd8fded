"""Closed-form constitutive laws of Ball & Grinev, to be checked against the engine.

Every law is returned as a stack of symmetric matrices ``N_j`` (shape ``(n, d, d)``)
with ``N_j : sigma = 0`` for every supported stress; a one-matrix law is
Frobenius-normalised. The general engine (:class:`~granstress.periodic.analysis.PeriodicAnalysis`)
is the authority: :func:`subspace_distance` compares the span of a closed form with
the engine's ``constitutive_equations`` and :func:`closed_form_report` does it for
any array of a recognised kind.

Notation (the paper's): ``a_i`` is the lattice vector spanned by contact pair i
(the cell translation ``R_i`` of the contact), ``n_i`` its normal, ``m_i`` rescaled
normals, ``S = sum_i phi_i a_i n_i`` the force moment of the cell at k = 0 (``S``
is ``-V sigma`` in granstress's tensile-positive convention; the laws are
homogeneous so the sign does not matter). ``R`` is the rotation by +pi/2,
``R (x, y) = (-y, x)``, and in 2D ``x cross y = x_1 y_2 - x_2 y_1 = (R x) . y``;
``x cross S cross y`` means ``(R x) . S . (R y)``.

Laws:

* triangular (2D, one aspherical frictionless grain, z = 6): ``Tr(P.S) = 0``
  with ``P = R m2 (R a1) - R m1 (R a2)`` (paper eqs. 6-7), ``a1 + a2 + a3 = 0``,
  ``m1 + m2 + m3 = 0``; FPA iff ``Tr P = m2.a1 - m1.a2 = 0``.
* fcc (3D, one aspherical frictionless grain, z = 12): six tetrahedron-circuit
  equations (paper eq. 10), here self-normalised; rank 3.
* cubic / square disks (frictionless spheres, z = 2d): supported stresses
  ``span{a_i a_i}``.
* honeycomb (2D, two frictional grains, z = 3): ``c x sigma x (a1 - a2) = 0``
  (paper eq. 13).
* diamond (3D, two frictional grains, z = 4): ``c x sigma.(a1 x a2 + a2 x a3 +
  a3 x a1) = 0`` (paper eq. 14): three components but only two independent ones.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.core.linalg import RANK_RTOL, from_mandel, orth, to_mandel
from granstress.model.array import PeriodicArray
from granstress.model.generators import intracell_displacement
from granstress.model.inputs import as_array
from granstress.periodic import analysis as _analysis

__all__ = [
    "PAPER_EQUATIONS",
    "ClosedFormComparison",
    "chirality",
    "closed_form_report",
    "compare_closed_form",
    "cubic_law",
    "cubic_supported_stresses",
    "detect_kind",
    "diamond_law",
    "fcc_circuit_equations",
    "fcc_paper_equations",
    "fcc_paper_scaling",
    "honeycomb_law",
    "normal_triangle",
    "order_parameter",
    "rotate90",
    "subspace_distance",
    "tetrahedron",
    "torque_law",
    "triangular_geometry",
    "triangular_law",
    "triangular_order_parameter",
]


# ------------------------------------------------------------------- helpers
def rotate90(v: np.ndarray) -> np.ndarray:
    """Rotation by +pi/2 of 2D vectors (..., 2): ``(x, y) -> (-y, x)``."""
    v = np.asarray(v, dtype=float)
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _sym(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + np.swapaxes(A, -1, -2))


#: Below this Frobenius norm a dimensionless closed-form matrix counts as zero.
ZERO_TOL = 1e-12


def _normalise(N: np.ndarray) -> np.ndarray:
    """N / |N|_F for a dimensionless N; exactly zero when |N|_F <= ZERO_TOL."""
    nrm = float(np.linalg.norm(N))
    return N / nrm if nrm > ZERO_TOL else np.zeros_like(N)


def _cross2(x: np.ndarray, y: np.ndarray) -> float:
    return float(x[0] * y[1] - x[1] * y[0])


def subspace_distance(A: np.ndarray, B: np.ndarray, rtol: float = RANK_RTOL) -> float:
    """Distance between the spans of two stacks of symmetric matrices.

    The spectral norm of the difference of the orthogonal projectors (Frobenius
    geometry), i.e. the sine of the largest principal angle; 1.0 when the spans
    have different dimensions.

    Parameters
    ----------
    A, B : ndarray, shape (n, d, d) and (m, d, d)
        Matrices (only their symmetric parts matter).
    rtol : float
        Rank tolerance of each span.

    Returns
    -------
    float
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    QA, _ = orth(to_mandel(A).T if len(A) else np.zeros((0, 0)), "span A", rtol)
    QB, _ = orth(to_mandel(B).T if len(B) else np.zeros((0, 0)), "span B", rtol)
    ka = QA.shape[1] if QA.size else 0
    kb = QB.shape[1] if QB.size else 0
    if ka != kb:
        return 1.0
    if ka == 0:
        return 0.0
    return float(np.linalg.norm(QA @ QA.T - QB @ QB.T, 2))


def _rank(Ns: np.ndarray, rtol: float = RANK_RTOL) -> int:
    """Rank of a stack of dimensionless symmetric matrices (absolute rule of linalg)."""
    if len(Ns) == 0:
        return 0
    return orth(to_mandel(np.asarray(Ns)).T, "closed form", rtol)[1].rank


# ---------------------------------------------------------------- triangular
def normal_triangle(a: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Rescale three 2D normals into a closed triangle ``m1 + m2 + m3 = 0``.

    ``m_i = alpha_i n_i`` with ``alpha`` the null vector of ``[n1 n2 n3]``,
    normalised to ``|alpha| = 1`` with the sign making ``sum_i m_i . a_i > 0``
    (independent of how the contacts are labelled).

    Parameters
    ----------
    a : ndarray, shape (3, 2)
        Lattice vectors of the contact pairs.
    n : ndarray, shape (3, 2)
        Normals.

    Returns
    -------
    ndarray, shape (3, 2)
        The vectors m_i.
    """
    n = np.asarray(n, dtype=float)
    _, s, vt = np.linalg.svd(n.T)
    if s[-1] <= 1e-12 * s[0]:
        raise InputError("contacts[].normal", "two of the three normals are parallel")
    alpha = vt[-1]
    m = alpha[:, None] * n
    if np.sum(np.einsum("ij,ij->i", m, a)) < 0:
        m = -m
    return m


def order_parameter(a: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Order parameter ``P = R m2 (R a1) - R m1 (R a2)`` of paper eq. 7 (dyadics).

    Parameters
    ----------
    a, m : ndarray, shape (3, 2)
        Lattice vectors (``a1 + a2 + a3 = 0``) and rescaled normals
        (``m1 + m2 + m3 = 0``); only the first two of each enter.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    Ra, Rm = rotate90(a), rotate90(m)
    return np.outer(Rm[1], Ra[0]) - np.outer(Rm[0], Ra[1])


def triangular_geometry(array: PeriodicArray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectors ``a_i, n_i, m_i`` of a one-grain, three-contact frictionless 2D array.

    Contacts are described from the other side where needed
    (:meth:`PeriodicArray.flipped`) so that ``a1 + a2 + a3 = 0``; the physical
    array and the law are unchanged by this.

    Parameters
    ----------
    array : PeriodicArray

    Returns
    -------
    a, n, m : ndarray, shape (3, 2) each
    """
    if array.dimension != 2 or array.n_grains != 1 or array.n_contacts != 3:
        raise InputError("array", "the triangular law needs d = 2, one grain, three contacts")
    if np.any(array.friction):
        raise InputError("contacts[].friction", "the triangular law is for frictionless grains")
    off = array.offsets
    for signs in ((1, 1, 1), (1, 1, -1), (1, -1, 1), (-1, 1, 1)):
        if not np.any(np.asarray(signs) @ off):
            flip = [i for i, s in enumerate(signs) if s < 0]
            arr = array.flipped(flip) if flip else array
            a = arr.translations.astype(float)
            n = arr.normals.astype(float)
            return a, n, normal_triangle(a, n)
    raise InputError("contacts[].offset", "the three lattice vectors do not close a triangle")


def triangular_order_parameter(array: PeriodicArray) -> np.ndarray:
    """The order parameter P (paper eq. 7) of a triangular array, shape (2, 2)."""
    a, _, m = triangular_geometry(array)
    return order_parameter(a, m)


def triangular_law(array: PeriodicArray) -> np.ndarray:
    """``Tr(P.S) = 0`` as a normalised symmetric matrix, shape (1, 2, 2)."""
    P = triangular_order_parameter(array) / array.length_scale
    return _normalise(_sym(P))[None]


def chirality(array: PeriodicArray) -> float:
    """Label-independent chirality of a triangular array.

    ``chi = sign(a1 x a2) (Tr P / 2) / nu``, with ``nu`` half the difference of the
    eigenvalues of ``sym P``. Tr P changes sign under an odd relabelling of the
    contacts, as does ``a1 x a2``, so chi does not depend on the labelling; under a
    mirror image of the array it changes sign (a pseudoscalar). chi = 0 exactly for
    FPA, in particular for every mirror-symmetric array; ``|chi| < 1`` exactly when
    N is indefinite (hyperbolic), and then ``|chi| = sin(phi_min)``, the smallest
    Mohr-Coulomb angle mobilised by the states the law allows
    (:func:`granstress.periodic.mohr.law_friction`).

    Parameters
    ----------
    array : PeriodicArray

    Returns
    -------
    float
    """
    a, _, m = triangular_geometry(array)
    Ps = _sym(order_parameter(a, m))
    w = np.linalg.eigvalsh(Ps)
    nu = 0.5 * float(w[1] - w[0])
    half_trace = 0.5 * float(np.trace(Ps))
    if nu <= ZERO_TOL * float(np.linalg.norm(Ps)):
        return float(np.sign(_cross2(a[0], a[1])) * np.sign(half_trace) * np.inf)
    return float(np.sign(_cross2(a[0], a[1])) * half_trace / nu)


# ------------------------------------------------------------------------ fcc
def tetrahedron(offsets: np.ndarray) -> dict:
    """Faces, opposite edges and vertex stars of six contact pairs forming a tetrahedron.

    Parameters
    ----------
    offsets : ndarray of int, shape (6, 3)
        Cell offsets of the six contact pairs.

    Returns
    -------
    dict
        ``faces``: four index triples whose lattice vectors close (up to signs);
        ``opposite``: edge -> the edge sharing no face with it;
        ``stars``: four index triples of the edges meeting at a vertex.

    Raises
    ------
    InputError
        If the six lattice vectors are not the edges of a tetrahedron.
    """
    off = np.asarray(offsets)
    faces = []
    for tri in combinations(range(6), 3):
        for s in ((1, 1, 1), (1, 1, -1), (1, -1, 1), (-1, 1, 1)):
            if not np.any(np.asarray(s) @ off[list(tri)]):
                faces.append(tri)
                break
    if len(faces) != 4 or sorted(sum((list(f) for f in faces), [])) != sorted(list(range(6)) * 2):
        raise InputError("contacts[].offset", "the six lattice vectors are not tetrahedron edges")
    opposite = {}
    for i in range(6):
        near = {j for f in faces if i in f for j in f}
        (o,) = set(range(6)) - near
        opposite[i] = o
    stars = []
    for tri in combinations(range(6), 3):
        if tri in faces:
            continue
        if all(opposite[i] != j for i, j in combinations(tri, 2)):
            stars.append(tri)
    return {"faces": faces, "opposite": opposite, "stars": stars}


def _fcc_geometry(array: PeriodicArray) -> tuple[np.ndarray, np.ndarray, dict]:
    if array.dimension != 3 or array.n_grains != 1 or array.n_contacts != 6:
        raise InputError("array", "the fcc law needs d = 3, one grain, six contacts")
    if np.any(array.friction):
        raise InputError("contacts[].friction", "the fcc law is for frictionless grains")
    return array.translations.astype(float), array.normals.astype(float), tetrahedron(array.offsets)


def _circuits(tet: dict) -> list[tuple[int, int, int, int, int, int]]:
    """(x, y, z, w, diagonal, other diagonal) for each choice of diagonal."""
    out = []
    for e5 in range(6):
        f1, f2 = (f for f in tet["faces"] if e5 in f)
        x, y = (i for i in f1 if i != e5)
        z, w = (i for i in f2 if i != e5)
        out.append((x, y, z, w, e5, tet["opposite"][e5]))
    return out


def fcc_circuit_equations(array: PeriodicArray) -> np.ndarray:
    """The six circuit equations of paper eq. 10, self-normalised, shape (6, 3, 3).

    For the circuit 1, 2, 3, 4 enclosing triangles (1, 2, 5) and (3, 4, 5), with
    6 the remaining edge, ``(a1 x a2) . S . (n3 x n4)`` and ``(a3 x a4) . S .
    (n1 x n2)`` both pick out ``phi_6`` alone from ``S = sum_i phi_i a_i n_i``:

        (a1 x a2) S (n3 x n4) / ([a1 a2 a6] [n6 n3 n4])
          = (a3 x a4) S (n1 x n2) / ([a3 a4 a6] [n6 n1 n2]) = phi_6,

    ``[x y z]`` the triple product. Each returned matrix is the symmetric part of
    the difference, Frobenius-normalised. The normalisation needs no rescaling of
    the normals and holds identically for every ``phi``; the equations are
    invariant under reversing any ``a_i`` or ``n_i``.

    Parameters
    ----------
    array : PeriodicArray

    Returns
    -------
    ndarray, shape (6, 3, 3)
    """
    a, n, tet = _fcc_geometry(array)
    out = []
    for x, y, z, w, _e5, e6 in _circuits(tet):
        ua = np.cross(a[x], a[y])
        va = np.cross(n[z], n[w])
        ub = np.cross(a[z], a[w])
        vb = np.cross(n[x], n[y])
        X = np.outer(ua, va) / ((ua @ a[e6]) * (n[e6] @ va)) - np.outer(ub, vb) / (
            (ub @ a[e6]) * (n[e6] @ vb)
        )
        out.append(_normalise(_sym(X) * array.length_scale))
    return np.array(out)


def fcc_paper_scaling(array: PeriodicArray) -> np.ndarray | None:
    """Scale factors of the normals in the paper's literal convention, if they exist.

    The paper orders the three edges at each vertex so that ``a.a' x a'' = 6V``
    and asks for ``m_i = lambda_i n_i`` with ``m.m' x m'' = 1`` for the
    corresponding triples. With the edges at each vertex in index order this is
    ``prod_{i at v} lambda_i [n n' n'']_v = sign [a a' a'']_v`` for the four
    vertices v: always solvable in magnitude (4 equations, 6 unknowns), but in sign
    only if ``prod_v sign([a a' a'']_v [n n' n'']_v) = +1`` (each lambda appears at
    two vertices). Otherwise no real scaling exists.

    Parameters
    ----------
    array : PeriodicArray

    Returns
    -------
    ndarray, shape (6,), or None
        The minimum-norm (in log |lambda|) solution, or None when no real scaling
        exists.
    """
    a, n, tet = _fcc_geometry(array)
    stars = tet["stars"]
    Ta = np.array([np.linalg.det(a[list(s)]) for s in stars])
    Tn = np.array([np.linalg.det(n[list(s)]) for s in stars])
    if np.prod(np.sign(Ta) * np.sign(Tn)) < 0:
        return None
    A = np.zeros((4, 6))
    for v, s in enumerate(stars):
        A[v, list(s)] = 1.0
    logmag = np.linalg.lstsq(A, -np.log(np.abs(Tn)), rcond=None)[0]
    # signs over GF(2): sum_{i at v} b_i = [target sign of v negative]
    target = (np.sign(Ta) * np.sign(Tn) < 0).astype(int)
    bits = None
    for mask in range(64):
        b = np.array([(mask >> i) & 1 for i in range(6)])
        if np.all((A.astype(int) @ b) % 2 == target):
            bits = b
            break
    if bits is None:  # pragma: no cover - excluded by the parity test above
        return None
    return np.exp(logmag) * np.where(bits == 1, -1.0, 1.0)


def fcc_paper_equations(array: PeriodicArray) -> np.ndarray | None:
    """Paper eq. 10 literally, ``(a1 x a2 m3 x m4 - a3 x a4 m1 x m2) : S = 0``.

    Uses the ``m_i`` of :func:`fcc_paper_scaling` and the lattice vectors as they
    are; each equation Frobenius-normalised (symmetric part).

    Returns
    -------
    ndarray, shape (6, 3, 3), or None
        None when the paper's scaling of the normals does not exist.
    """
    lam = fcc_paper_scaling(array)
    if lam is None:
        return None
    a, n, tet = _fcc_geometry(array)
    m = lam[:, None] * n
    out = []
    for x, y, z, w, _e5, _e6 in _circuits(tet):
        X = np.outer(np.cross(a[x], a[y]), np.cross(m[z], m[w])) - np.outer(
            np.cross(a[z], a[w]), np.cross(m[x], m[y])
        )
        out.append(_normalise(_sym(X) / np.linalg.norm(X)))
    return np.array(out)


# --------------------------------------------------------------------- spheres
def _sphere_geometry(array: PeriodicArray) -> np.ndarray:
    d = array.dimension
    if array.n_grains != 1 or array.n_contacts != d or not bool(array.is_sphere[0]):
        raise InputError("array", "the sphere law needs one frictionless sphere with d contacts")
    return array.translations.astype(float)


def cubic_supported_stresses(array: PeriodicArray) -> np.ndarray:
    """Supported stresses ``a_i a_i / |a_i|^2`` of spheres on a (sheared) cubic lattice.

    Parameters
    ----------
    array : PeriodicArray
        One frictionless sphere with d contacts (cubic in 3D, square in 2D).

    Returns
    -------
    ndarray, shape (d, d, d)
    """
    a = _sphere_geometry(array)
    return np.array([np.outer(v, v) / (v @ v) for v in a])


def cubic_law(array: PeriodicArray) -> np.ndarray:
    """Constitutive equations of spheres on a cubic lattice: complement of ``a_i a_i``.

    Returns
    -------
    ndarray, shape (d(d-1)/2, d, d)
        Frobenius-orthonormal N_j.
    """
    d = array.dimension
    S = to_mandel(cubic_supported_stresses(array)).T
    Q, _ = np.linalg.qr(S, mode="complete")
    return from_mandel(Q[:, d:].T, d)


# ---------------------------------------------------------------- two grains
def _two_grain_geometry(array: PeriodicArray) -> dict:
    """Intercell contacts oriented from the intracell contact's first grain A to B."""
    d = array.dimension
    if array.n_grains != 2 or array.n_contacts != d + 1 or not np.all(array.friction):
        raise InputError("array", "needs two frictional grains with d + 1 contacts")
    c = intracell_displacement(array)  # also validates the layout
    intra = int(np.flatnonzero(~np.any(array.offsets, axis=1))[0])
    A = int(array.between[intra, 0])
    others = [i for i in range(array.n_contacts) if i != intra]
    flip = [i for i in others if array.between[i, 0] != A]
    arr = array.flipped(flip) if flip else array
    return {
        "c": c,
        "a": arr.translations[others].astype(float),
        "p": arr.points[others].astype(float),
        "p0": arr.points[intra].astype(float),
    }


def _dual(a: np.ndarray) -> np.ndarray:
    """Dual vectors r_i with r_i . a_j = delta_ij (rows)."""
    return np.linalg.inv(a).T


def torque_law(array: PeriodicArray) -> np.ndarray:
    """Exact k = 0 torque balance of grain A of a honeycomb/diamond array.

    With S symmetric, the intercell forces are ``f_i = S r_i`` (``r_i`` dual to the
    ``a_i``) and the intracell force is ``-sum f_i``; the torque on A vanishes iff
    ``sum_i (p_i - p0) x S r_i = 0``. This makes no assumption on where the
    contacts are. It reduces to the paper's laws when every intercell contact is
    paired symmetrically (``p_i - a_i/2`` the same for all i, e.g. bond midpoints).

    Returns
    -------
    ndarray, shape (1, 2, 2) in 2D, (3, 3, 3) in 3D
        Symmetric parts, dimensionless (lengths in units of ``array.length_scale``);
        normalised in 2D (zero when the law vanishes), unnormalised in 3D (the
        span is what counts).
    """
    g = _two_grain_geometry(array)
    ell = array.length_scale
    r = _dual(g["a"]) * ell
    arms = (g["p"] - g["p0"]) / ell
    if array.dimension == 2:
        N = sum(np.outer(rotate90(x), ri) for x, ri in zip(arms, r, strict=True))
        return _normalise(_sym(N))[None]
    eps = _levi_civita()
    N = np.einsum("abc,ib,id->acd", eps, arms, r)
    return _sym(N)


def _levi_civita() -> np.ndarray:
    eps = np.zeros((3, 3, 3))
    eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1.0
    eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1.0
    return eps


def honeycomb_law(array: PeriodicArray) -> np.ndarray:
    """Paper eq. 13, ``c x sigma x (a1 - a2) = 0``, shape (1, 2, 2).

    ``a_i`` are the cell translations of the two intercell contacts described from
    A to B (A the first grain of the intracell contact); reversing both changes
    nothing, reversing one would give ``a1 + a2`` and a wrong law. ``c`` is
    :func:`~granstress.model.generators.intracell_displacement`. Zero at ``c = 0``.
    """
    if array.dimension != 2:
        raise InputError("dimension", "the honeycomb law is two-dimensional")
    g = _two_grain_geometry(array)
    ell = array.length_scale
    a1, a2 = g["a"] / ell
    N = np.outer(rotate90(g["c"] / ell), rotate90(a1 - a2))
    return _normalise(_sym(N))[None]


def diamond_law(array: PeriodicArray) -> np.ndarray:
    """Paper eq. 14, ``c x sigma.(a1 x a2 + a2 x a3 + a3 x a1) = 0``, shape (3, 3, 3).

    Component ``k`` is ``eps_kbc c_b sigma_cd s_d`` with ``s = a1 x a2 + a2 x a3 +
    a3 x a1`` (a_i oriented from A to B). The three matrices span only two
    dimensions: ``c . (c x sigma s) = 0`` for every sigma.

    Returns
    -------
    ndarray, shape (3, 3, 3)
        Symmetric parts, unnormalised, dimensionless (lengths in units of
        ``array.length_scale``).
    """
    if array.dimension != 3:
        raise InputError("dimension", "the diamond law is three-dimensional")
    g = _two_grain_geometry(array)
    ell = array.length_scale
    a = g["a"] / ell
    s = np.cross(a[0], a[1]) + np.cross(a[1], a[2]) + np.cross(a[2], a[0])
    N = np.einsum("kbc,b,d->kcd", _levi_civita(), g["c"] / ell, s)
    return _sym(N)


# ---------------------------------------------------------------------- report
def detect_kind(array: PeriodicArray) -> str | None:
    """Which closed form applies: triangular, fcc, cubic, honeycomb, diamond or None."""
    d = array.dimension
    C = array.n_contacts
    if array.n_grains == 1 and not np.any(array.friction):
        if bool(array.is_sphere[0]) and C == d:
            return "cubic"
        if d == 2 and C == 3 and not bool(array.is_sphere[0]):
            return "triangular"
        if d == 3 and C == 6 and not bool(array.is_sphere[0]):
            try:
                tetrahedron(array.offsets)
            except InputError:
                return None
            return "fcc"
    if array.n_grains == 2 and C == d + 1 and np.all(array.friction):
        try:
            intracell_displacement(array)
        except InputError:
            return None
        return "honeycomb" if d == 2 else "diamond"
    return None


@dataclass(frozen=True)
class _ClosedForm:
    """The paper's closed form for one array: equations ``(n, d, d)``, the paper's
    equation in words, the paper's count of equations and kind-specific numbers."""

    equations: np.ndarray
    paper: str
    expected: int
    extra: dict[str, Any]


#: The paper's closed form of every kind, in words.
PAPER_EQUATIONS = {
    "triangular": "Tr(P.S) = 0, P = R m2 R a1 - R m1 R a2 (eqs. 6-7)",
    "fcc": "(a1 x a2 m3 x m4 - a3 x a4 m1 x m2) : S = 0, six circuits (eq. 10)",
    "cubic": "only normal stresses along the lattice axes (span of a_i a_i)",
    "honeycomb": "c x sigma x (a1 - a2) = 0 (eq. 13)",
    "diamond": "c x sigma.(a1 x a2 + a2 x a3 + a3 x a1) = 0 (eq. 14)",
}


def _triangular_form(array: PeriodicArray, engine_N: np.ndarray, rtol: float) -> _ClosedForm:
    P = triangular_order_parameter(array)
    tr = float(np.trace(P))
    extra = {
        "order_parameter": P.tolist(),
        "trace_P": tr,
        "relative_trace_P": tr / float(np.linalg.norm(_sym(P))),
        "chirality": chirality(array),
    }
    paper = PAPER_EQUATIONS["triangular"]
    return _ClosedForm(triangular_law(array), paper, 1, extra)


def _fcc_form(array: PeriodicArray, engine_N: np.ndarray, rtol: float) -> _ClosedForm:
    paper_eqs = fcc_paper_equations(array)
    scaling = None if paper_eqs is None else fcc_paper_scaling(array)
    extra = {
        "paper_scaling_exists": paper_eqs is not None,
        "paper_scaling": None if scaling is None else scaling.tolist(),
        "paper_equations_distance": None
        if paper_eqs is None
        else subspace_distance(paper_eqs, engine_N, rtol),
    }
    paper = PAPER_EQUATIONS["fcc"]
    return _ClosedForm(fcc_circuit_equations(array), paper, 3, extra)


def _cubic_form(array: PeriodicArray, engine_N: np.ndarray, rtol: float) -> _ClosedForm:
    d = array.dimension
    G = array.translations @ array.translations.T
    ortho = bool(np.max(np.abs(G - np.diag(np.diag(G)))) <= 1e-12 * np.max(np.abs(G)))
    extra = {"orthogonal_axes": ortho, "supported": cubic_supported_stresses(array).tolist()}
    paper = PAPER_EQUATIONS["cubic"]
    return _ClosedForm(cubic_law(array), paper, d * (d - 1) // 2, extra)


def _two_grain_form(array: PeriodicArray, engine_N: np.ndarray, rtol: float) -> _ClosedForm:
    """Honeycomb (eq. 13) or diamond (eq. 14), with the exact torque law beside it."""
    honeycomb = array.dimension == 2
    gen = torque_law(array)
    c = intracell_displacement(array)
    extra: dict[str, Any] = {"c": c.tolist(), "general_equations": gen.tolist()}
    if not honeycomb:
        extra["general_rank"] = _rank(gen, rtol)
    extra["general_distance"] = subspace_distance(gen, engine_N, rtol)
    displaced = not np.allclose(c, 0.0, atol=1e-12 * array.length_scale)
    if honeycomb:
        paper = PAPER_EQUATIONS["honeycomb"]
        return _ClosedForm(honeycomb_law(array), paper, 1 if displaced else 0, extra)
    paper = PAPER_EQUATIONS["diamond"]
    return _ClosedForm(diamond_law(array), paper, 3 if displaced else 0, extra)


_FORMS = {
    "triangular": _triangular_form,
    "fcc": _fcc_form,
    "cubic": _cubic_form,
    "honeycomb": _two_grain_form,
    "diamond": _two_grain_form,
}


def _note(kind: str, form: _ClosedForm, an: Any, distance: float) -> str:
    """The plain-language comparison of the closed form with the engine."""
    x = form.extra
    if kind == "triangular":
        note = (
            "One linear equation N ~ sym(P); FPA iff Tr P = 0. Tr P / |sym P| = "
            f"{x['relative_trace_P']:.3g}; chirality (= sin of the smallest mobilised "
            f"friction angle when hyperbolic) {x['chirality']:.3g}."
        )
    elif kind == "fcc":
        note = (
            "Six self-normalised circuit equations, three independent. The paper's "
            "scaling m.m'xm''=1 at every vertex "
            + ("exists here and its literal equations agree too." if x["paper_scaling_exists"]
               else "does not exist for these normals (sign obstruction), but the "
               "self-normalised equations still hold.")
        )  # fmt: skip
    elif kind == "cubic":
        note = "FPA iff the axes are orthogonal: " + (
            "they are." if x["orthogonal_axes"] else "they are not."
        )
    elif kind == "honeycomb":
        note = (
            "c = 0: no linear equation (DL)."
            if form.expected == 0
            else f"One linear equation; the engine finds class {an.class_}."
        )
    else:
        n_T = len(an.differential_equations)
        engine = (
            f"the engine finds class {an.class_}: {an.stress_dimension} supported stresses, "
            f"{len(an.constitutive_equations)} linear and {n_T} differential equation(s)"
        )
        if form.expected == 0:
            note = f"c = 0: no linear equation; {engine}."
        else:
            note = (
                "The three components of c x (sigma s) satisfy c.(c x sigma s) = 0, so "
                "eq. 14 gives at most two independent linear equations, not the three of "
                f"a GL law; {engine}."
            )
    if kind in ("honeycomb", "diamond") and form.expected and distance >= 1e-8:
        note += (
            f" Here the closed form does not describe the engine's law (distance {distance:.2g}):"
            " it assumes the intercell contacts at the bond midpoints; the exact torque"
            f" balance of the two grains does (distance {x['general_distance']:.2g})."
        )
    return note


#: Failures of a closed form's own geometry (or of its size) that mean "this closed
#: form does not apply to this array", never that the array is invalid.
_NOT_APPLICABLE = (InputError, ArithmeticError, ValueError, np.linalg.LinAlgError, MemoryError)


def _engine_summary(an: Any, square: bool) -> tuple[dict, str | None]:
    """The engine's side of the comparison; a part the engine cannot give (e.g. not
    enough memory for the first-order terms of a huge cell) becomes None and a note."""
    out: dict = {"engine_class": an.class_, "engine_stress_dimension": an.stress_dimension}
    problem = None
    try:
        out["engine_equations"] = np.asarray(an.constitutive_equations).tolist()
    except _NOT_APPLICABLE as exc:
        out["engine_equations"] = None
        problem = f"the engine's equations are not available ({type(exc).__name__}: {exc})"
    try:
        out["engine_differential_equations"] = len(an.differential_equations) if square else 0
    except _NOT_APPLICABLE as exc:
        out["engine_differential_equations"] = None
        problem = problem or (
            f"the engine's differential terms are not available ({type(exc).__name__}: {exc})"
        )
    return out, problem


def _not_applicable(out: dict, why: str) -> dict:
    out.update(
        paper_equation=PAPER_EQUATIONS.get(out["kind"]), equations=[], rank=0,
        expected_rank=None, distance=None, agrees=None, applies=False, note=why,
    )  # fmt: skip
    return out


#: The fields of :class:`ClosedFormComparison` in the order of ``analyze --json``.
_FIELDS = (
    "kind",
    "engine_class",
    "engine_stress_dimension",
    "engine_equations",
    "engine_differential_equations",
    "paper_equation",
    "equations",
    "rank",
    "expected_rank",
    "distance",
    "agrees",
    "applies",
    "note",
)


@dataclass(frozen=True, eq=False, repr=False)
class ClosedFormComparison(Mapping):
    """The paper's closed form for one array compared with the engine.

    Reads also as the mapping of ``analyze --json``'s ``closed_form`` block
    (``cmp["distance"]``, ``cmp.get("kind")``); the fields are those of
    ``docs/format.md``.

    Attributes
    ----------
    kind : str or None
        ``"triangular"``, ``"fcc"``, ``"cubic"``, ``"honeycomb"``, ``"diamond"`` or
        None (no closed form applies).
    engine_class : str
    engine_stress_dimension : int
    engine_equations : list or None
        The engine's constitutive equations N (d x d lists).
    engine_differential_equations : int or None
        How many differential equations the engine finds.
    paper_equation : str or None
        The paper's closed form, in words.
    equations : list
        The closed form's equations (d x d lists).
    rank : int
        Their rank.
    expected_rank : int or None
        What the paper's counting gives.
    distance : float or None
        :func:`subspace_distance` between the closed form and the engine's N.
    agrees : bool or None
        ``distance < 1e-8``.
    applies : bool
        Whether a closed form was compared.
    note : str
        Plain language.
    extras : dict
        Kind-specific numbers (``chirality``, ``c``, ``paper_scaling``, ...).
    """

    kind: str | None
    engine_class: str
    engine_stress_dimension: int
    engine_equations: list | None
    engine_differential_equations: int | None
    paper_equation: str | None
    equations: list
    rank: int
    expected_rank: int | None
    distance: float | None
    agrees: bool | None
    applies: bool
    note: str
    extras: dict[str, Any]

    @classmethod
    def _from_dict(cls, out: dict) -> ClosedFormComparison:
        extras = {k: v for k, v in out.items() if k not in _FIELDS}
        return cls(**{k: out[k] for k in _FIELDS}, extras=extras)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``closed_form`` block of ``analyze --json``)."""
        out = {k: getattr(self, k) for k in _FIELDS}
        out.update(self.extras)
        return out

    def __getitem__(self, key: str) -> Any:
        if key in _FIELDS:
            return getattr(self, key)
        return self.extras[key]

    def __iter__(self) -> Iterator[str]:
        return iter((*_FIELDS, *self.extras))

    def __len__(self) -> int:
        return len(_FIELDS) + len(self.extras)

    def __repr__(self) -> str:
        if not self.applies:
            return f"<ClosedFormComparison {self.kind}: does not apply>"
        return (
            f"<ClosedFormComparison {self.kind}: rank {self.rank} "
            f"(paper {self.expected_rank}), distance {self.distance:.1e}, "
            f"{'agrees' if self.agrees else 'differs'}>"
        )

    def notes(self) -> list[str]:
        """Plain-language lines comparing the closed form with the engine (empty when
        no closed form applies)."""
        if self.kind is None:
            return []
        lines = [f"closed form ({self.kind}, {self.paper_equation}): {self.note}"]
        if self.distance is not None:
            lines.append(
                f"closed form rank {self.rank} (paper's count {self.expected_rank}), "
                f"subspace distance to the engine's N: {self.distance:.1e}"
            )
        return lines


def compare_closed_form(
    array: PeriodicArray, rtol: float = RANK_RTOL, analysis: Any = None
) -> ClosedFormComparison:
    """Compare the paper's closed form for this array with the engine (see
    :func:`closed_form_report`).

    Parameters
    ----------
    array : PeriodicArray
    rtol : float
        Rank tolerance for the engine and for the closed form's rank.
    analysis : PeriodicAnalysis, optional
        The engine's analysis of ``array`` with this ``rtol``.

    Returns
    -------
    ClosedFormComparison
    """
    return ClosedFormComparison._from_dict(_report(as_array(array), rtol, analysis))


def closed_form_report(
    array: PeriodicArray, rtol: float = RANK_RTOL, analysis: Any = None
) -> ClosedFormComparison:
    """Compare the paper's closed form for this array with the engine.

    The closed forms are an extra: when none applies, or the one that seems to apply
    cannot be formed for this array (its three lattice vectors do not close a
    triangle, two normals are parallel, the cell is too large), the report says so
    (``applies`` false, ``note`` why) and never raises for a valid array.

    Parameters
    ----------
    array : PeriodicArray
    rtol : float
        Rank tolerance for the engine and for the closed form's rank.
    analysis : PeriodicAnalysis, optional
        The engine's analysis of ``array`` with this ``rtol``; by default
        :func:`~granstress.periodic.analysis.analyze` (computed once per array).

    Returns
    -------
    ClosedFormComparison
        A typed result that reads as the mapping of ``analyze --json``:
        ``kind``, ``applies``, ``paper_equation``, ``equations`` (list of d x d lists),
        ``rank``, ``expected_rank`` (what the paper's counting gives),
        ``engine_class``, ``engine_stress_dimension``, ``engine_equations``,
        ``engine_differential_equations``, ``distance`` (:func:`subspace_distance`
        between the closed form and the engine's N), ``agrees`` (distance < 1e-8),
        ``note`` (plain language) and kind-specific extras (``docs/format.md``).
    """
    return compare_closed_form(array, rtol, analysis)


def _report(array: PeriodicArray, rtol: float, analysis: Any) -> dict:
    an = analysis if analysis is not None else _analysis.analyze(array, rtol)
    square = an.class_ not in ("hyperstatic", "hypostatic")
    try:
        kind = detect_kind(array)
    except _NOT_APPLICABLE:
        kind = None
    engine, problem = _engine_summary(an, square)
    out: dict = {"kind": kind, **engine}
    if kind is None:
        return _not_applicable(out, "No closed form of the paper applies to this array.")
    if problem is not None:
        return _not_applicable(
            out, f"The {kind} closed form is not compared with the engine: {problem}."
        )
    engine_N = an.constitutive_equations
    try:
        form = _FORMS[kind](array, engine_N, rtol)
        dist = subspace_distance(form.equations, engine_N, rtol)
        rank = _rank(form.equations, rtol)
        note = _note(kind, form, an, dist)
    except _NOT_APPLICABLE as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return _not_applicable(
            out,
            f"The paper's {kind} closed form does not apply to this array ({why}); "
            "the analysis above does not depend on it.",
        )
    out.update(
        paper_equation=form.paper,
        equations=np.asarray(form.equations).tolist(),
        rank=rank,
        expected_rank=form.expected,
        distance=dist,
        agrees=bool(dist < 1e-8),
        applies=True,
        note=note,
        **form.extra,
    )
    return out


def _closed_form_of(analysis: Any) -> ClosedFormComparison:
    return compare_closed_form(analysis.input_array, analysis.rtol, analysis)


# PeriodicAnalysis.closed_form is computed here (this module imports the analysis,
# never the other way round); granstress.periodic imports this module.
_analysis.register_block("closed_form", _closed_form_of)
