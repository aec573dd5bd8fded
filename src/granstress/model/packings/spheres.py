"""Periodic packings of spheres and disks: contacts, rattlers and measured forces.

:func:`sphere_packing` turns grain centres and radii in a periodic cell (any
triclinic cell) into a :class:`~granstress.model.array.PeriodicArray`:

* **Contacts.** Every pair whose centre distance is below the sum of the radii
  plus ``gap`` (a length), images included, is a contact, found by a periodic
  neighbour search (:func:`find_contacts`): the centres are wrapped into the cell,
  the grains within the cutoff of a face get ghost copies on the other side (so a
  triclinic cell is searched in Cartesian coordinates, with the right metric), and
  a ``scipy.spatial.cKDTree`` returns the pairs. The contact point lies on the
  branch vector at the radius-weighted point ``x_g + l r_g / (r_g + r_h)``, the
  normal along the branch vector ``l``, and the cell offset is the periodic image.
  Contacts can also be given (``contacts=(i, j, offsets)``), with measured forces.
* **Rattlers** are removed iteratively, as grains that cannot carry a force with the
  contacts they have (:func:`rattler_threshold`): frictionless spheres need
  ``d + 1`` contacts (their normals pass through the centre; ``d`` of them give
  ``d`` equations in ``d`` unknowns whose only solution with every force
  compressive is zero, since ``d`` vectors cannot positively span R^d); perfectly
  rough grains need 2 (``k`` rough contacts give ``k d`` unknowns against the
  ``d (d + 1) / 2`` force and torque equations, so ``k >= (d + 1) / 2``, i.e.
  ``k >= 2`` in 2D and 3D; two compressive forces along the chord between the two
  contact points balance a grain).
* **Counting** (:class:`PackingInfo`): a rigid packing in a fixed periodic box
  that carries a pressure has at least ``isostatic_contacts`` contacts,
  ``d (N - 1) + 1`` for frictionless spheres (the d(N - 1) non-trivial force
  equations, plus one self-stress for the pressure) and
  ``ceil((N d (d + 1) / 2 - d + 1) / d)`` for perfectly rough ones (d unknowns
  per contact).

The grains keep their file ids (``ids``): they become the grain names and the
``source_ids`` of the array.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray

__all__ = [
    "MAX_OVERLAP",
    "MAX_CANDIDATES_PER_GRAIN",
    "PackingInfo",
    "find_contacts",
    "isostatic_contacts",
    "minimum_image_offsets",
    "rattler_threshold",
    "remove_rattlers",
    "sphere_packing",
    "wrap",
]

#: Largest accepted overlap of two grains relative to the sum of their radii: a
#: larger one means the radii are wrong (diameters read as radii, wrong units).
MAX_OVERLAP = 0.5

#: Largest accepted number of candidate neighbours per grain in the search (pairs
#: within the cutoff ``2 r_max + gap``): more means that everything overlaps.
MAX_CANDIDATES_PER_GRAIN = 200


@dataclass(frozen=True)
class PackingInfo:
    """Counts of a packing's backbone.

    Attributes
    ----------
    grains : int
        Grains kept (the backbone, or all grains with ``keep_rattlers``).
    rattlers : int
        Grains removed as rattlers (0 with ``keep_rattlers``).
    contacts : int
        Contacts kept.
    dimension : int
        d.
    friction : bool
        Perfectly rough grains.
    mean_coordination : float
        ``2 contacts / grains``.
    isostatic_contacts : int
        Contacts of an isostatic rigid packing of ``grains`` grains in a fixed box
        (:func:`~granstress.model.packings.spheres.isostatic_contacts`).
    excess_contacts : int
        ``contacts - isostatic_contacts``.
    force_balance_residual : float or None
        With forces: the largest net force on a grain over the mean contact force
        magnitude.
    kept : numpy.ndarray of int, shape (grains,)
        Index in the input of every grain of the array, in order.
    contact_index : numpy.ndarray of int, shape (contacts,) or None
        With explicit contacts: index in the input contacts of every contact kept.
    """

    grains: int
    rattlers: int
    contacts: int
    dimension: int
    friction: bool
    mean_coordination: float
    isostatic_contacts: int
    excess_contacts: int
    force_balance_residual: float | None
    kept: np.ndarray
    contact_index: np.ndarray | None = None

    def to_dict(self) -> dict:
        """The counts (JSON-ready); ``force_balance_residual`` only with forces."""
        out = {
            "grains": self.grains,
            "rattlers": self.rattlers,
            "contacts": self.contacts,
            "dimension": self.dimension,
            "friction": self.friction,
            "mean_coordination": self.mean_coordination,
            "isostatic_contacts": self.isostatic_contacts,
            "excess_contacts": self.excess_contacts,
        }
        if self.force_balance_residual is not None:
            out["force_balance_residual"] = self.force_balance_residual
        return out


def _mul(x: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``x @ m`` for many rows and a tiny ``m`` (d x d) without BLAS threads.

    (A multi-threaded BLAS call on a (10^6, 3) x (3, 3) product is slower than this
    single pass, and much slower on a busy machine.)
    """
    return np.einsum("ij,jk->ik", x, m)


# ---------------------------------------------------------------------- geometry
def _lattice(lattice) -> np.ndarray:
    try:
        L = np.asarray(lattice, dtype=float)
    except (TypeError, ValueError):
        raise InputError("box", "must be d vectors of d numbers") from None
    if L.ndim != 2 or L.shape[0] != L.shape[1] or L.shape[0] not in (2, 3):
        raise InputError("box", "must be d cell vectors of length d, d = 2 or 3")
    if not np.all(np.isfinite(L)):
        raise InputError("box", "must be finite numbers")
    sv = np.linalg.svd(L, compute_uv=False)
    if sv[0] == 0 or sv[-1] <= 1e-12 * sv[0]:
        raise InputError("box", "the cell vectors are linearly dependent (zero volume)")
    return L


def wrap(lattice: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres wrapped into the cell and the integer cells they came from.

    Parameters
    ----------
    lattice : numpy.ndarray, shape (d, d)
        Cell vectors (rows).
    positions : numpy.ndarray, shape (M, d)
        Centres, anywhere.

    Returns
    -------
    wrapped : numpy.ndarray, shape (M, d)
        ``positions - cells @ lattice``, with fractional coordinates in [0, 1).
    cells : numpy.ndarray of int, shape (M, d)
        The cell of every input centre.
    """
    s = _mul(positions, np.linalg.inv(lattice))
    cells = np.floor(s)
    s = s - cells
    # round-off can give s == 1.0 exactly
    up = s >= 1.0
    if up.any():
        s[up] -= 1.0
        cells[up] += 1.0
    return _mul(s, lattice), cells.astype(np.int64)


def minimum_image_offsets(
    lattice: np.ndarray, positions: np.ndarray, i: np.ndarray, j: np.ndarray
) -> np.ndarray:
    """The cell offset ``n`` of the image of ``j`` nearest to ``i``, per pair.

    Parameters
    ----------
    lattice : numpy.ndarray, shape (d, d)
        Cell vectors (rows).
    positions : numpy.ndarray, shape (M, d)
        Centres.
    i, j : numpy.ndarray of int, shape (C,)
        Pairs.

    Returns
    -------
    numpy.ndarray of int, shape (C, d)
        ``n`` minimising ``|x_j + n @ lattice - x_i|`` (exact in a triclinic cell:
        the fractional rounding is refined over its neighbouring images).
    """
    L = np.asarray(lattice, dtype=float)
    d = L.shape[0]
    ds = _mul(positions[j] - positions[i], np.linalg.inv(L))
    n0 = -np.rint(ds)
    shifts = np.array(np.meshgrid(*[[-1, 0, 1]] * d, indexing="ij")).reshape(d, -1).T
    best = None
    best_len = None
    for sh in shifts:
        n = n0 + sh
        length = np.linalg.norm(_mul(ds + n, L), axis=1)
        if best is None:
            best, best_len = n.copy(), length
        else:
            better = length < best_len - 1e-12 * np.maximum(best_len, 1.0)
            best[better] = n[better]
            best_len = np.where(better, length, best_len)
    return best.astype(np.int64)


def find_contacts(
    lattice, positions, radii, gap: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every pair closer than the sum of the radii plus ``gap``, periodic images included.

    Parameters
    ----------
    lattice : array_like, shape (d, d)
        Cell vectors (rows), any triclinic cell.
    positions : array_like, shape (M, d)
        Centres (wrapped or not).
    radii : array_like, shape (M,)
        Radii.
    gap : float
        Extra distance (length) under which two grains count as touching.

    Returns
    -------
    i, j : numpy.ndarray of int, shape (C,)
        The pairs, each once (``i < j``, or ``i == j`` with a positive offset).
    offsets : numpy.ndarray of int, shape (C, d)
        The cell of ``j``'s image, relative to the *wrapped* centres
        (:func:`wrap`).
    distances : numpy.ndarray, shape (C,)
        Centre distances.

    Raises
    ------
    InputError
        When the pairs within the cutoff are too many (``MAX_CANDIDATES_PER_GRAIN``):
        everything overlaps.
    """
    L = _lattice(lattice)
    d = L.shape[0]
    x = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    M = x.shape[0]
    rc = 2.0 * float(r.max()) + float(gap)
    xw, _ = wrap(L, x)
    Linv = np.linalg.inv(L)
    s = _mul(xw, Linv)
    # distance between the planes s_i = const per unit of s_i is 1 / |Linv[:, i]|
    w = rc * np.linalg.norm(Linv, axis=0)
    K = np.floor(w).astype(int) + 1
    ranges = [np.arange(-k, k + 1) for k in K]
    shifts = np.array(np.meshgrid(*ranges, indexing="ij")).reshape(d, -1).T
    # ghosts: the images whose fractional coordinates lie within w of the cell
    pad_x = [xw]
    pad_orig = [np.arange(M)]
    pad_shift = [np.zeros((M, d), dtype=np.int64)]
    axis_mask = {
        (i, int(k)): (s[:, i] + k >= -w[i]) & (s[:, i] + k <= 1.0 + w[i])
        for i in range(d)
        for k in ranges[i]
    }
    for n in shifts:
        if not n.any():
            continue
        keep = axis_mask[0, int(n[0])]
        for i in range(1, d):
            keep = keep & axis_mask[i, int(n[i])]
        if keep.any():
            idx = np.flatnonzero(keep)
            pad_x.append(_mul(s[idx] + n, L))
            pad_orig.append(idx)
            pad_shift.append(np.broadcast_to(n, (idx.size, d)).astype(np.int64))
    X = np.concatenate(pad_x)
    orig = np.concatenate(pad_orig)
    shift = np.concatenate(pad_shift)
    tree = cKDTree(X, balanced_tree=False, compact_nodes=False)
    # count on a sample first (cheap), so that an absurd file does not exhaust memory
    sample = np.arange(M) if M <= 10_000 else np.random.default_rng(0).choice(M, 10_000)
    count = cKDTree(xw[sample]).count_neighbors(tree, rc) / sample.size
    if count > MAX_CANDIDATES_PER_GRAIN:
        raise InputError(
            "radius",
            f"every grain overlaps many others ({count:.0f} neighbours per grain within "
            f"2 r_max + gap = {rc:.6g}): wrong radii or units?",
        )
    pairs = tree.query_pairs(rc, output_type="ndarray").astype(np.int64)
    # keep the pairs with a grain of the cell; that one is a, the other (an image) b
    p, q = pairs[:, 0], pairs[:, 1]
    p_in, q_in = p < M, q < M
    use = p_in | q_in
    p, q, p_in = p[use], q[use], p_in[use]
    a = np.where(p_in, p, q)
    other = np.where(p_in, q, p)
    b = orig[other]
    n = shift[other]
    dist = np.linalg.norm(X[other] - xw[a], axis=1)
    # canonical: a < b, or a == b with the offset lexicographically positive
    first = np.zeros(a.size, dtype=np.int64)
    for k in range(d - 1, -1, -1):
        first = np.where(n[:, k] != 0, np.sign(n[:, k]), first)
    keep = (a < b) | ((a == b) & (first > 0))
    keep &= dist < r[a] + r[b] + gap
    a, b, n, dist = a[keep], b[keep], n[keep], dist[keep]
    # grouped by grain pair (a, b); the rare pairs with several images keep the
    # (deterministic) order of the tree query
    order = np.argsort(a * np.int64(M) + b, kind="stable")
    return a[order], b[order], n[order], dist[order]


# ---------------------------------------------------------------------- counting
def rattler_threshold(dimension: int, friction: bool) -> int:
    """Fewest contacts a grain needs to carry a force: d + 1 frictionless, 2 rough."""
    return 2 if friction else dimension + 1


def isostatic_contacts(grains: int, dimension: int, friction: bool) -> int:
    """Contacts of an isostatic rigid packing carrying a pressure in a fixed periodic box.

    ``d (N - 1) + 1`` for frictionless spheres; ``ceil((N d (d+1)/2 - d + 1) / d)``
    for perfectly rough ones (d unknowns per contact; force and torque balance of
    every grain, less the d rigid translations, plus one self-stress).
    """
    d = dimension
    if not friction:
        return d * (grains - 1) + 1
    return math.ceil((grains * d * (d + 1) // 2 - d + 1) / d)


def remove_rattlers(
    n_grains: int, i: np.ndarray, j: np.ndarray, threshold: int
) -> tuple[np.ndarray, np.ndarray]:
    """Iteratively drop grains with fewer than ``threshold`` contacts.

    Parameters
    ----------
    n_grains : int
        Grains.
    i, j : numpy.ndarray of int, shape (C,)
        Contacts (a grain touching its own image counts that contact twice).
    threshold : int
        Fewest contacts a kept grain has.

    Returns
    -------
    grain_kept, contact_kept : numpy.ndarray of bool, shapes (n_grains,), (C,)
    """
    alive = np.ones(n_grains, dtype=bool)
    live_c = np.ones(i.size, dtype=bool)
    while True:
        counts = np.bincount(i[live_c], minlength=n_grains) + np.bincount(
            j[live_c], minlength=n_grains
        )
        drop = alive & (counts < threshold)
        if not drop.any():
            return alive, live_c
        alive &= ~drop
        live_c &= alive[i] & alive[j]


def _net_force_residual(array: PeriodicArray) -> float | None:
    f = array.force_vectors
    if f is None or np.isnan(f).any():
        return None
    net = np.zeros((array.n_grains, array.dimension))
    np.add.at(net, array.between[:, 0], -f)
    np.add.at(net, array.between[:, 1], f)
    mean = float(np.mean(np.linalg.norm(f, axis=1)))
    worst = float(np.max(np.linalg.norm(net, axis=1)))
    if mean == 0.0:
        return math.inf if worst > 0 else 0.0
    return worst / mean


# ---------------------------------------------------------------------- the packing
def _check_inputs(lattice, positions, radii, ids):
    L = _lattice(lattice)
    d = L.shape[0]
    try:
        x = np.asarray(positions, dtype=float)
    except (TypeError, ValueError):
        raise InputError("position", "must be numbers") from None
    if x.ndim != 2 or x.shape[1] != d:
        raise InputError("position", f"must be {d} coordinates per grain (dimension {d})")
    M = x.shape[0]
    if M == 0:
        raise InputError("grains", "at least one grain is required")
    bad = ~np.all(np.isfinite(x), axis=1)
    if bad.any():
        raise InputError(f"grains[{int(np.flatnonzero(bad)[0])}].position", "must be finite")
    try:
        r = np.asarray(radii, dtype=float)
    except (TypeError, ValueError):
        raise InputError("radius", "must be numbers") from None
    if r.shape != (M,):
        raise InputError("radius", f"must be one number per grain ({M})")
    bad = ~(np.isfinite(r) & (r > 0))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        who = f"grain {ids[k]!r}" if ids is not None else f"grains[{k}]"
        raise InputError("radius", f"must be positive and finite, got {float(r[k])!r} for {who}")
    if ids is not None:
        ids = [v.item() if isinstance(v, np.generic) else v for v in ids]
        if len(ids) != M:
            raise InputError("id", f"must be one id per grain ({M})")
        names = [str(v) for v in ids]
        if len(set(names)) != M:
            seen: set[str] = set()
            for v in names:
                if v in seen:
                    raise InputError("id", f"duplicate particle id {v}")
                seen.add(v)
    else:
        names = [str(k) for k in range(M)]
    return L, x, r, names, ids


def _explicit_contacts(contacts, M: int, d: int):
    try:
        ci, cj, coff = contacts
        ci = np.asarray(ci)
        cj = np.asarray(cj)
        coff = np.asarray(coff)
    except (TypeError, ValueError):
        raise InputError("contacts", "must be (i, j, offsets)") from None
    C = ci.shape[0] if ci.ndim == 1 else -1
    if C < 0 or cj.shape != (C,) or coff.shape != (C, d):
        raise InputError("contacts", f"must be (i, j, offsets) of shapes (C,), (C,), (C, {d})")
    for name, a in (("i", ci), ("j", cj), ("offsets", coff)):
        if a.size and not np.issubdtype(a.dtype, np.integer):
            raise InputError(f"contacts.{name}", "must be integers")
    ci = ci.astype(np.int64)
    cj = cj.astype(np.int64)
    coff = coff.astype(np.int64)
    out = (ci < 0) | (ci >= M) | (cj < 0) | (cj >= M)
    if out.any():
        raise InputError(f"contacts[{int(np.flatnonzero(out)[0])}]", "unknown grain index")
    return ci, cj, coff


def _dedupe(ci, cj, coff):
    """Index of the first listing of every contact ((i, j, n) and (j, i, -n) are one)."""
    swap = (ci > cj) | ((ci == cj) & (_lex_sign(coff) < 0))
    a = np.where(swap, cj, ci)
    b = np.where(swap, ci, cj)
    n = np.where(swap[:, None], -coff, coff)
    key = np.concatenate([a[:, None], b[:, None], n], axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    return np.sort(first)


def _lex_sign(n: np.ndarray) -> np.ndarray:
    first = np.zeros(n.shape[0], dtype=np.int64)
    for k in range(n.shape[1] - 1, -1, -1):
        first = np.where(n[:, k] != 0, np.sign(n[:, k]), first)
    return first


def sphere_packing(
    lattice,
    positions,
    radii,
    *,
    ids: Sequence[str | int] | None = None,
    gap: float = 0.0,
    friction: bool = False,
    keep_rattlers: bool = False,
    contacts: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    forces: np.ndarray | None = None,
    description: str = "",
) -> tuple[PeriodicArray, PackingInfo]:
    """The array of a periodic packing of spheres (3D) or disks (2D).

    Parameters
    ----------
    lattice : array_like, shape (d, d)
        Cell vectors (rows): the box.
    positions : array_like, shape (M, d)
        Centres, wrapped or not (they are wrapped into the cell).
    radii : array_like, shape (M,)
        Radii, positive.
    ids : sequence of str or int, length M, optional
        File ids of the grains: the grain names are ``str(id)`` and the ids are
        kept as ``source_ids``. By default the names are the indices.
    gap : float
        Pairs closer than the sum of their radii plus ``gap`` touch.
    friction : bool
        Perfectly rough contacts (d unknowns each) instead of frictionless ones.
    keep_rattlers : bool
        Keep every grain and contact (no rattler removal).
    contacts : tuple (i, j, offsets), optional
        The contacts, instead of the search: grain indices ``i``, ``j`` of shape
        ``(C,)`` and the cell offsets ``(C, d)`` of ``j``'s image relative to the
        *given* positions (``x_j + offsets @ lattice - x_i`` is the branch vector).
        A contact listed twice (also from the other side) is kept once.
    forces : array_like, shape (C,) or (C, d), optional
        With ``contacts``: the measured force of every contact, aligned with it;
        ``(C,)`` the normal force (positive when compressive), ``(C, d)`` the force
        that grain ``i`` exerts on grain ``j`` (frictionless packings keep its normal
        component, ``f . l / |l|``).
    description : str
        Free text of the array.

    Returns
    -------
    array : PeriodicArray
        Grains named by their ids with ``radii`` and ``source_ids``, contacts with
        the measured ``forces`` when given.
    info : PackingInfo
        Counts of the backbone.

    Raises
    ------
    InputError
        Bad radii, duplicate ids, everything overlapping, coincident centres, no
        contact left; the message names the field.
    """
    L, x, r, names, ids = _check_inputs(lattice, positions, radii, ids)
    d = L.shape[0]
    M = x.shape[0]
    xw, cells = wrap(L, x)
    contact_index = None
    if contacts is None:
        if forces is not None:
            raise InputError("forces", "measured forces need explicit contacts (contacts=...)")
        if not (math.isfinite(gap) and gap >= 0):
            raise InputError("gap", f"must be a non-negative length, got {gap!r}")
        ci, cj, off, _ = find_contacts(L, xw, r, gap)
    else:
        ci, cj, coff = _explicit_contacts(contacts, M, d)
        first = _dedupe(ci, cj, coff)
        ci, cj, coff = ci[first], cj[first], coff[first]
        contact_index = first
        off = coff + cells[cj] - cells[ci]
        if forces is not None:
            f = np.asarray(forces, dtype=float)
            C0 = len(np.asarray(contacts[0]))
            if f.shape not in ((C0,), (C0, d)):
                raise InputError("forces", f"must have shape ({C0},) or ({C0}, {d})")
            if not np.all(np.isfinite(f)):
                raise InputError("forces", "must be finite numbers")
            forces = f[first]
    if ci.size == 0:
        raise InputError("contacts", "no two grains touch (try a larger gap)")
    branch = xw[cj] + _mul(off.astype(float), L) - xw[ci]
    length = np.linalg.norm(branch, axis=1)
    self_cell = (ci == cj) & ~np.any(off, axis=1)
    if self_cell.any():
        k = int(np.flatnonzero(self_cell)[0])
        raise InputError("contacts", f"grain {names[ci[k]]} touches itself in its own cell")
    overlap = 1.0 - length / (r[ci] + r[cj])
    if overlap.max() > MAX_OVERLAP:
        k = int(np.argmax(overlap))
        raise InputError(
            "radius",
            f"grains {names[ci[k]]} and {names[cj[k]]} overlap by "
            f"{100 * overlap[k]:.0f}% of their radii sum (more than {100 * MAX_OVERLAP:.0f}%): "
            "wrong radii or units?",
        )
    if keep_rattlers:
        g_keep = np.ones(M, dtype=bool)
        c_keep = np.ones(ci.size, dtype=bool)
    else:
        g_keep, c_keep = remove_rattlers(M, ci, cj, rattler_threshold(d, friction))
    if not c_keep.any():
        raise InputError(
            "contacts",
            f"every grain is a rattler (fewer than {rattler_threshold(d, friction)} contacts): "
            "no backbone",
        )
    kept = np.flatnonzero(g_keep)
    new_index = np.full(M, -1, dtype=np.int64)
    new_index[kept] = np.arange(kept.size)
    ci, cj, off, branch = ci[c_keep], cj[c_keep], off[c_keep], branch[c_keep]
    if contact_index is not None:
        contact_index = contact_index[c_keep]
    unit = branch / np.linalg.norm(branch, axis=1)[:, None]
    points = xw[ci] + branch * (r[ci] / (r[ci] + r[cj]))[:, None]
    C = ci.size
    arr_forces = None
    if forces is not None:
        f = forces[c_keep]
        if friction:
            arr_forces = f if f.ndim == 2 else f[:, None] * unit
        else:
            arr_forces = f if f.ndim == 1 else np.einsum("ij,ij->i", f, unit)
    array = PeriodicArray(
        lattice=L,
        names=tuple([names[k] for k in kept.tolist()]),
        centers=xw[kept],
        between=np.stack([new_index[ci], new_index[cj]], axis=1),
        offsets=off,
        points=points,
        normals=unit,
        friction=np.full(C, bool(friction)),
        description=description,
        radii=r[kept],
        source_ids=None if ids is None else tuple([ids[k] for k in kept.tolist()]),
        forces=arr_forces,
    )
    n_kept = int(kept.size)
    iso = isostatic_contacts(n_kept, d, friction)
    info = PackingInfo(
        grains=n_kept,
        rattlers=int(M - n_kept),
        contacts=int(C),
        dimension=d,
        friction=bool(friction),
        mean_coordination=2.0 * C / n_kept,
        isostatic_contacts=iso,
        excess_contacts=int(C - iso),
        force_balance_residual=_net_force_residual(array),
        kept=kept,
        contact_index=contact_index,
    )
    return array, info
