"""What makes a realisation's law rotate: three candidate mechanisms, per cell.

For one analysed cell (:class:`granstress.periodic.analysis.PeriodicAnalysis`):

* the smallest non-zero singular value of E(0) (the analysis' own rank decision
  on E(0), `Mechanism.e0_smallest`; E(0) is dimensionless, torque rows being
  divided by the cell's length scale) and the same relative to the largest;
* the smallest relative singular value of the Love-Weber map on the self-stresses
  (`Mechanism.love_weber_rel`): the map from an orthonormal basis of the
  self-stresses to their stresses (Mandel coordinates), its smallest kept singular
  value over its largest. Small means that some combination of self-stresses
  carries almost no macroscopic stress, so that the supported stress space - and
  its complement, the law - turns easily;
* the law's sensitivity (`Mechanism.law_sensitivity`): the operator norm of
  the derivative of the law's projector P_N (Mandel coordinates, Frobenius norm)
  with respect to the contact normals, every frictionless contact's normal turned
  in its tangent plane, the rotations measured by their Euclidean norm over all
  contacts (radians). It is computed exactly from one dense SVD of E(0)
  (:func:`law_jacobian`), for cells of at most :data:`DENSE_LIMIT` unknowns (None
  beyond).

The derivative: the self-stresses Phi span the null space of E(0). Turning the
normals by dn changes E(0) by dE (E(0) is linear in the normals of frictionless
contacts; frictional contacts do not depend on them) and the Love-Weber map by dL.
While the zero modes are the d rigid translations (which annihilate every
equilibrium matrix), the null space follows as dPhi = -E(0)^+ dE Phi, the
stresses as dS = dL Phi + L dPhi, and the projector P onto their range as
dP = (1 - P) dS S^+ + its transpose; dP_N = -dP. Each elementary rotation (one
contact, one tangent direction) makes dE a single column, so the whole Jacobian
costs one solve with E(0)^+ per contact direction. ``tests/ensembles`` checks
every directional derivative against central finite differences of the analysis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.linalg import to_mandel

#: Cells with more unknowns than this get no law sensitivity (a dense SVD of E(0)).
DENSE_LIMIT = 800


@dataclass(frozen=True)
class Mechanism:
    """The candidate mechanisms of one cell.

    Attributes
    ----------
    e0_smallest : float or None
        Smallest singular value of E(0) counted as non-zero (absolute; E(0) is
        dimensionless).
    e0_smallest_rel : float or None
        The same over the largest singular value of E(0).
    love_weber_rel : float or None
        Smallest kept over largest singular value of the Love-Weber map on an
        orthonormal basis of the self-stresses.
    law_sensitivity : float or None
        Operator norm of dP_N / dn (per radian of normal rotation, Euclidean over
        all contacts); None for cells beyond :data:`DENSE_LIMIT` unknowns.
    """

    e0_smallest: float | None
    e0_smallest_rel: float | None
    love_weber_rel: float | None
    law_sensitivity: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the columns of the ensemble rows)."""
        from granstress.core.serialize import to_jsonable

        return to_jsonable(
            {
                "e0_smallest": self.e0_smallest,
                "e0_smallest_rel": self.e0_smallest_rel,
                "love_weber_rel": self.love_weber_rel,
                "law_sensitivity": self.law_sensitivity,
            }
        )


def _mandel_stresses(L: np.ndarray, Phi: np.ndarray) -> np.ndarray:
    """Love-Weber stresses of the columns of Phi, Mandel coordinates, shape (D, s)."""
    S = np.einsum("ijn,ns->sij", L, Phi)
    return to_mandel(S).T


def _tangents(normals: np.ndarray) -> np.ndarray:
    """An orthonormal basis of each unit normal's tangent plane, shape (C, d-1, d)."""
    n = np.asarray(normals, dtype=float)
    C, d = n.shape
    if d == 2:
        return np.stack([-n[:, 1], n[:, 0]], axis=1)[:, None, :]
    # the coordinate axis least aligned with n, made orthogonal to it; then n x t1
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    t1 = axis - np.einsum("cd,cd->c", axis, n)[:, None] * n
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(n, t1)
    return np.stack([t1, t2], axis=1)


def _columns(an, contacts: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """dE(0) columns: the equilibrium column of contact ``contacts[m]`` with its force
    direction replaced by ``dirs[m]``, shape (equations, m)."""
    a = an.array
    d = a.dimension
    ell = a.length_scale
    ts = an.operator.torque_row_start
    out = np.zeros((a.n_equations, len(contacts)))
    cols = np.arange(len(contacts))
    g, h = a.between[contacts, 0], a.between[contacts, 1]
    for comp in range(d):
        np.add.at(out, (g * d + comp, cols), -dirs[:, comp])
        np.add.at(out, (h * d + comp, cols), dirs[:, comp])
    rg = a.arms_g[contacts] / ell
    rh = a.arms_h[contacts] / ell
    if d == 2:
        tg = -(rg[:, 0] * dirs[:, 1] - rg[:, 1] * dirs[:, 0])[:, None]
        th = (rh[:, 0] * dirs[:, 1] - rh[:, 1] * dirs[:, 0])[:, None]
    else:
        tg = -np.cross(rg, dirs)
        th = np.cross(rh, dirs)
    for comp in range(tg.shape[1]):
        sg, sh = ts[g], ts[h]
        mg, mh = sg >= 0, sh >= 0
        np.add.at(out, (sg[mg] + comp, cols[mg]), tg[mg, comp])
        np.add.at(out, (sh[mh] + comp, cols[mh]), th[mh, comp])
    return out


@dataclass(frozen=True)
class LawJacobian:
    """The derivative of the law's projector with respect to the normals.

    Attributes
    ----------
    matrix : ndarray, shape (D*D, m)
        Column m: d(P_N)/d(theta_m), flattened (Mandel coordinates), for the
        elementary rotation m (contact ``contacts[m]`` turned along ``directions[m]``).
    contacts : ndarray of int, shape (m,)
    directions : ndarray, shape (m, d)
        Unit tangent vectors.
    """

    matrix: np.ndarray
    contacts: np.ndarray
    directions: np.ndarray

    @property
    def norm(self) -> float:
        """Operator norm (largest singular value); 0 without columns."""
        if self.matrix.size == 0:
            return 0.0
        return float(np.linalg.svd(self.matrix, compute_uv=False)[0])

    def directional(self, dn: np.ndarray) -> np.ndarray:
        """dP_N along the normal rotation ``dn`` (C, d; the tangent parts are used).

        Returns
        -------
        ndarray, shape (D, D)
        """
        dn = np.asarray(dn, dtype=float)
        coef = np.einsum("md,md->m", dn[self.contacts], self.directions)
        D = int(round(np.sqrt(self.matrix.shape[0])))
        return (self.matrix @ coef).reshape(D, D)


def law_jacobian(an, svd: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> LawJacobian:
    """The exact derivative of P_N with respect to every frictionless contact's normal.

    Parameters
    ----------
    an : PeriodicAnalysis
        A computed analysis (dense E(0): keep to cells of a few thousand unknowns).
    svd : tuple of ndarray, optional
        ``numpy.linalg.svd`` of the dense E(0), when already computed.

    Returns
    -------
    LawJacobian
    """
    a = an.array
    d = a.dimension
    D = d * (d + 1) // 2
    U, s, Vt = svd if svd is not None else np.linalg.svd(an.operator.matrix(None, sparse=False))
    r = an.rank
    Phi = Vt[r:].T
    L = an.operator.stress_map()
    Sm = _mandel_stresses(L, Phi)  # (D, ns)
    k = an.stress_dimension
    Us, ss, Vs = np.linalg.svd(Sm, full_matrices=False)
    Ak = Us[:, :k]
    P = Ak @ Ak.T
    Splus = Vs[:k].T @ np.diag(1.0 / ss[:k]) @ Ak.T  # (ns, D)
    fl = np.flatnonzero(~a.friction)
    if len(fl) == 0 or k == 0:
        return LawJacobian(np.zeros((D * D, 0)), np.zeros(0, int), np.zeros((0, d)))
    tang = _tangents(a.normals[fl])  # (Cf, d-1, d)
    contacts = np.repeat(fl, d - 1)
    dirs = tang.reshape(-1, d)
    cols = _columns(an, contacts, dirs)  # (neq, m)
    # E(0)^+ of the columns
    X = Vt[:r].T @ ((U[:, :r].T @ cols) / s[:r, None])  # (n, m)
    # stress tensor per direction: -L.X - (l (x) e)/V, times Phi[j, :]
    lv = a.branch_vectors[contacts]
    T = -np.einsum("ijn,nm->mij", L, X) - np.einsum("mi,mj->mij", lv, dirs) / a.volume
    Tm = to_mandel(T)  # (m, D)
    j = a.column_offsets[contacts]
    arow = (np.eye(D) - P) @ Tm.T  # (D, m)
    brow = Phi[j] @ Splus  # (m, D)
    dP = np.einsum("pm,mq->mpq", arow, brow)
    dP = dP + np.swapaxes(dP, 1, 2)
    J = -dP.reshape(len(contacts), D * D).T  # dP_N = -dP
    return LawJacobian(J, contacts, dirs)


def law_projector(an) -> np.ndarray:
    """P_N: the projector onto the law's span (Mandel coordinates), shape (D, D)."""
    N = np.asarray(an.constitutive_equations, dtype=float)
    if len(N) == 0:
        d = an.array.dimension
        D = d * (d + 1) // 2
        return np.zeros((D, D))
    M = to_mandel(N).reshape(len(N), -1)
    return M.T @ M


def mechanism(an, sensitivity: bool = True) -> Mechanism:
    """The candidate mechanisms of an analysed cell.

    Parameters
    ----------
    an : PeriodicAnalysis
        Computed.
    sensitivity : bool
        Compute the law's sensitivity (only for cells of at most
        :data:`DENSE_LIMIT` unknowns).

    Returns
    -------
    Mechanism
    """
    dec = an.rank_decisions[0]
    e0 = dec.smallest_kept
    smax = dec.s_max
    dense = an.array.n_unknowns <= DENSE_LIMIT
    svd = None
    if dense and (smax is None or (sensitivity and an.self_stresses > 0)):
        svd = np.linalg.svd(an.operator.matrix(None, sparse=False))
        smax = float(svd[1][0]) if len(svd[1]) else None
    e0_rel = e0 / smax if e0 is not None and smax else None
    Sm = _mandel_stresses(an.operator.stress_map(), an.self_stress_basis)
    k = an.stress_dimension
    lw = None
    if k > 0 and Sm.size:
        sv = np.linalg.svd(Sm, compute_uv=False)
        lw = float(sv[k - 1] / sv[0]) if sv[0] > 0 else None
    sens = None
    if sensitivity and dense and an.self_stresses > 0:
        sens = law_jacobian(an, svd).norm
    return Mechanism(
        float(e0) if e0 is not None else None,
        float(e0_rel) if e0_rel is not None else None,
        lw,
        sens,
    )


#: The mechanisms in words, by their row column.
PREDICTOR_NAMES: dict[str, str] = {
    "e0_smallest": "smallest non-zero singular value of E(0)",
    "love_weber_rel": "smallest relative singular value of the Love-Weber map",
    "law_sensitivity": "the law's sensitivity to the normals",
}
