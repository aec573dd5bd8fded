"""Whether a periodic array can carry a compressive stress with every contact pushing.

Rigid grains without cohesion only push: a self-stress is physical when every
frictionless contact carries phi > 0 and the Love-Weber stress is negative
definite. :func:`compression_margin` finds the best such state by linear
programming.
"""

from __future__ import annotations

import numpy as np

from granstress.periodic.analysis import PeriodicAnalysis

__all__ = ["compression_margin", "supports_compression"]


def compression_margin(analysis: PeriodicAnalysis, max_iter: int = 200) -> float:
    """Largest margin t of a compressive self-stress with every contact pushing.

    Maximises t over self-stresses ``x = Phi c`` (``|c_i| <= 1``, ``Phi`` the
    orthonormal self-stress basis) subject to ``phi_j >= t`` on frictionless
    contacts, ``f_j . n_j >= t`` on frictional ones (perfect friction: no Coulomb
    bound) and ``v . sigma v <= -t`` for every unit v (sigma the dimensionless
    Love-Weber stress ``sigma V / ell``), by linear programming with cutting planes
    on the eigenvectors of sigma.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        A computed analysis.
    max_iter : int
        Cutting-plane iterations.

    Returns
    -------
    float
        The margin: ``> 0`` when such a state exists, 0 (the zero state) when not,
        ``-inf`` without self-stresses.
    """
    from scipy.optimize import linprog

    an = analysis.compute()
    a = an.array
    d = a.dimension
    Phi = an.self_stress_basis
    s = Phi.shape[1]
    if s == 0:
        return float("-inf")
    # push rows: phi (frictionless) or f.n (frictional), each as a row acting on x
    rows = []
    for ci in range(a.n_contacts):
        j0 = a.column_offsets[ci]
        if a.friction[ci]:
            r = np.zeros(a.n_unknowns)
            r[j0 : j0 + d] = a.normals[ci]
        else:
            r = np.zeros(a.n_unknowns)
            r[j0] = 1.0
        rows.append(r)
    push = np.array(rows) @ Phi  # (C, s)
    L = an.operator.stress_map() * (a.volume / a.length_scale)  # (d, d, n)
    Ls = np.einsum("ijn,ns->sij", L, Phi)  # (s, d, d)
    Ls = 0.5 * (Ls + np.swapaxes(Ls, 1, 2))
    # initial cuts: the coordinate axes
    cuts = [np.eye(d)[i] for i in range(d)]
    best = -np.inf
    for _ in range(max_iter):
        # variables (c, t); maximise t
        A_ub = [np.concatenate([-push[j], [1.0]]) for j in range(len(push))]
        for v in cuts:
            A_ub.append(np.concatenate([np.einsum("i,sij,j->s", v, Ls, v), [1.0]]))
        res = linprog(
            np.concatenate([np.zeros(s), [-1.0]]),
            A_ub=np.array(A_ub),
            b_ub=np.zeros(len(A_ub)),
            bounds=[(-1.0, 1.0)] * s + [(None, 1.0)],
            method="highs",
        )
        if res.status != 0:
            return best
        c = res.x[:s]
        sig = np.einsum("s,sij->ij", c, Ls)
        w, V = np.linalg.eigh(sig)
        exact = min(float(np.min(push @ c)), float(-w[-1]))
        best = max(best, exact)
        if res.x[s] - exact <= 1e-12 * max(1.0, abs(res.x[s])):
            return best
        cuts.append(V[:, -1])
    return best


def supports_compression(analysis: PeriodicAnalysis, tol: float = 1e-9) -> bool:
    """Whether the array carries a negative-definite stress with every contact pushing.

    Parameters
    ----------
    analysis : PeriodicAnalysis
        A computed (or computable) analysis.
    tol : float
        Margin threshold (see :func:`compression_margin`).

    Returns
    -------
    bool
    """
    return compression_margin(analysis) > tol
