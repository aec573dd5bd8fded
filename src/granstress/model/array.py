"""Periodic arrays of rigid grains: grains, contacts and the lattice.

The model layer is immutable: a :class:`PeriodicArray` is built once (from Python
through :class:`ArrayBuilder`, or from a file through :mod:`granstress.model.io`) and
validated on construction; its numpy arrays are read-only.

Conventions (see ``docs/theory.md``):

* ``lattice[i]`` is the i-th lattice vector (rows), absolute coordinates.
* A contact ``(g, h, offset n)`` joins grain ``g`` of cell 0 to grain ``h`` of the
  cell translated by ``R_n = n @ lattice``. Its ``point`` is given in the frame where
  ``g`` sits in cell 0 and its ``normal`` points out of ``g`` towards ``h``.
* The unknown of a contact is the force ``f`` that ``g`` exerts on ``h``: ``phi * n``
  (frictionless, ``phi > 0`` compressive) or an arbitrary d-vector (perfect friction).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.model.interaction import Interaction
from granstress.model.sizes import check_supercell

#: Relative tolerance (in units of the array's length scale) under which a contact
#: normal line is taken to pass through the grain centre (sphere detection) and
#: under which two points coincide.
GEOMETRY_RTOL = 1e-9


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def _as_float(value, name: str, shape: tuple[int, int]) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, "must be numbers") from None
    if a.shape != shape:
        raise InputError(name, f"must have shape {shape}")
    return a


def _finite(name: str, a: np.ndarray) -> None:
    if not np.all(np.isfinite(a)):
        raise InputError(name, "must contain finite numbers (no NaN or inf)")


#: Relative tolerance under which a frictionless contact's measured force vector is
#: taken to lie along its normal (in units of the largest measured force).
FORCE_ALONG_NORMAL_RTOL = 1e-9


def _check_radii(value, M: int) -> np.ndarray | None:
    """Radii ``(M,)``: positive and finite, or NaN for a grain without one."""
    if value is None:
        return None
    try:
        r = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError("grains[].radius", "must be numbers") from None
    if r.shape != (M,):
        raise InputError("grains[].radius", f"must be {M} numbers, one per grain")
    given = ~np.isnan(r)
    bad = given & ~(np.isfinite(r) & (r > 0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"grains[{i}].radius", f"must be a positive number, got {float(r[i])!r}")
    return r


def _check_source_ids(value, M: int) -> tuple[str | int | None, ...] | None:
    """Source ids: one string, integer or None per grain."""
    if value is None:
        return None
    ids = tuple(value)
    if len(ids) != M:
        raise InputError("grains[].source_id", f"must be {M} ids, one per grain")
    if set(map(type, ids)) <= {int, str, type(None)}:
        return ids
    ids = tuple(v.item() if isinstance(v, np.integer) else v for v in ids)
    for i, v in enumerate(ids):
        if v is not None and (isinstance(v, bool) or not isinstance(v, str | int)):
            raise InputError(f"grains[{i}].source_id", "must be a string or an integer")
    return ids


def _check_forces(value, friction: np.ndarray, normals: np.ndarray) -> np.ndarray | None:
    """Measured forces, ``(C,)`` (all frictionless) or ``(C, d)``; NaN where not given."""
    if value is None:
        return None
    C, d = normals.shape
    try:
        f = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError("contacts[].force", "must be numbers") from None
    if f.shape == (C,):
        if friction.any():
            c = int(np.flatnonzero(friction)[0])
            raise InputError(
                f"contacts[{c}].force",
                f"must be {d} numbers (a frictional contact); give forces of shape (C, d)",
            )
        bad = np.isinf(f)
        if bad.any():
            raise InputError(f"contacts[{int(np.flatnonzero(bad)[0])}].force", "must be finite")
        return f
    if f.shape != (C, d):
        raise InputError("contacts[].force", f"must have shape ({C},) or ({C}, {d})")
    nan = np.isnan(f)
    partial = nan.any(axis=1) & ~nan.all(axis=1)
    bad = np.isinf(f).any(axis=1) | partial
    if bad.any():
        raise InputError(f"contacts[{int(np.flatnonzero(bad)[0])}].force", "must be finite")
    given = ~nan.all(axis=1)
    fl = ~friction & given
    if fl.any():
        scale = float(np.max(np.abs(f[given]))) if given.any() else 0.0
        along = np.einsum("ij,ij->i", f[fl], normals[fl])
        off = np.linalg.norm(f[fl] - along[:, None] * normals[fl], axis=1)
        wrong = off > FORCE_ALONG_NORMAL_RTOL * max(scale, np.finfo(float).tiny)
        if wrong.any():
            c = int(np.flatnonzero(fl)[np.flatnonzero(wrong)[0]])
            raise InputError(
                f"contacts[{c}].force",
                "a frictionless contact's force must lie along its normal",
            )
    return f


def _check_stiffness(value, friction: np.ndarray) -> np.ndarray | None:
    """Contact stiffnesses ``(C, 2)``: ``k_n`` and ``k_t`` (NaN for a frictionless contact).

    Accepts ``(C,)`` (``k_n``; rough contacts get ``k_t = k_n``) or ``(C, 2)``.
    """
    if value is None:
        return None
    C = friction.shape[0]
    try:
        k = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError("contacts[].stiffness", "must be numbers") from None
    if k.shape == (C,):
        k = np.stack([k, np.where(friction, k, np.nan)], axis=1)
    elif k.shape == (C, 2):
        k[~friction, 1] = np.nan
    else:
        raise InputError("contacts[].stiffness", f"must have shape ({C},) or ({C}, 2)")
    need = np.stack([np.ones(C, dtype=bool), friction], axis=1)
    bad = need & ~(np.isfinite(k) & (k > 0))
    if bad.any():
        c, j = (int(v) for v in np.argwhere(bad)[0])
        what = "normal stiffness k_n" if j == 0 else "tangential stiffness k_t"
        raise InputError(
            f"contacts[{c}].stiffness",
            f"the {what} must be a positive finite number, got {float(k[c, j])!r}",
        )
    return k


@dataclass(frozen=True, eq=False)
class PeriodicArray:
    """An immutable periodic array of rigid grains.

    Parameters
    ----------
    lattice : array_like, shape (d, d)
        Lattice vectors, one per row.
    names : sequence of str
        Unique grain names.
    centers : array_like, shape (M, d)
        Grain reference points (centres of mass) in cell 0.
    between : array_like of int, shape (C, 2)
        Grain indices ``(g, h)`` of each contact.
    offsets : array_like of int, shape (C, d)
        Cell offset of ``h`` for each contact.
    points : array_like, shape (C, d)
        Contact points in the frame of ``g`` in cell 0.
    normals : array_like, shape (C, d)
        Contact normals (normalised on construction), from ``g`` towards ``h``.
    friction : array_like of bool, shape (C,)
        ``True`` for perfectly rough contacts.
    description : str
        Free text.
    radii : array_like, shape (M,), optional
        Radii of spheres or disks (information only; NaN where a grain has none).
    source_ids : sequence of (str, int or None), length M, optional
        Each grain's id in the file it was imported from (information only).
    forces : array_like, shape (C,) or (C, d), optional
        Measured contact forces in the sign convention of the unknown: shape
        ``(C,)``, the number ``phi`` of each contact (``f = phi * normal``, positive
        when compressive; every contact frictionless); shape ``(C, d)``, the force
        ``f`` that ``g`` exerts on ``h`` (frictionless rows must lie along the
        normal). NaN where a contact has no measured force.
    stiffness : array_like, shape (C,) or (C, 2), optional
        Contact stiffnesses: the normal stiffness ``k_n`` of every contact, or the
        pairs ``(k_n, k_t)`` (``k_t`` the tangential stiffness of a perfectly rough
        contact, ignored for frictionless ones). Stored as ``(C, 2)`` with ``k_t``
        NaN for frictionless contacts; given as ``(C,)``, rough contacts get
        ``k_t = k_n``. Every value must be positive and finite.
    interaction : Interaction, optional
        The pair law of the grains (:class:`~granstress.model.interaction.Interaction`);
        :func:`granstress.model.compliance.with_interaction` attaches it together with
        the stiffnesses it gives.

    Raises
    ------
    InputError
        If any field is malformed; the message names the field.
    """

    lattice: np.ndarray
    names: tuple[str, ...]
    centers: np.ndarray
    between: np.ndarray
    offsets: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    friction: np.ndarray
    description: str = ""
    radii: np.ndarray | None = None
    source_ids: tuple[str | int | None, ...] | None = None
    forces: np.ndarray | None = None
    stiffness: np.ndarray | None = None
    interaction: Interaction | None = None
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            lat = np.asarray(self.lattice, dtype=float)
        except (TypeError, ValueError):
            raise InputError("lattice", "must be d lattice vectors of d numbers") from None
        if lat.ndim != 2 or lat.shape[0] != lat.shape[1] or lat.shape[0] not in (2, 3):
            raise InputError("lattice", "must be d lattice vectors of length d, d = 2 or 3")
        d = lat.shape[0]
        _finite("lattice", lat)
        sv = np.linalg.svd(lat, compute_uv=False)
        if sv[-1] <= 1e-12 * sv[0] or sv[0] == 0:
            raise InputError("lattice", "lattice vectors are linearly dependent (singular lattice)")
        names = tuple(self.names)
        if len(names) == 0:
            raise InputError("grains", "at least one grain is required")
        seen: dict[str, int] = {nm: i for i, nm in enumerate(names)}
        if len(seen) != len(names) or set(map(type, names)) != {str} or "" in seen:
            seen = {}
            for i, nm in enumerate(names):  # find the first bad name
                if not isinstance(nm, str) or nm == "":
                    raise InputError(f"grains[{i}].name", "must be a non-empty string")
                if nm in seen:
                    raise InputError(f"grains[{i}].name", f"duplicate grain name {nm!r}")
                seen[nm] = i
        cen = _as_float(self.centers, "grains[].center", (len(names), d))
        _finite("grains[].center", cen)
        C = len(self.between)
        if C == 0:
            raise InputError("contacts", "at least one contact is required")
        try:
            bet = np.asarray(self.between).reshape(C, 2)
        except ValueError:
            raise InputError("contacts[].between", "must be pairs of grains") from None
        if not np.issubdtype(bet.dtype, np.integer):
            raise InputError("contacts[].between", "must be grain indices")
        off = np.asarray(self.offsets)
        if off.shape != (C, d):
            raise InputError("contacts[].offset", f"must be {d} integers")
        if off.dtype == bool or not np.issubdtype(off.dtype, np.number):
            raise InputError("contacts[].offset", "must be integers")
        if not np.all(np.isfinite(off)) or not np.all(np.equal(np.mod(off, 1), 0)):
            bad = int(np.flatnonzero(~np.all(np.equal(np.mod(off, 1), 0), axis=1))[0])
            raise InputError(f"contacts[{bad}].offset", "must be integers")
        off = off.astype(np.int64)
        pts = _as_float(self.points, "contacts[].point", (C, d))
        nrm = _as_float(self.normals, "contacts[].normal", (C, d))
        bad_p = ~np.all(np.isfinite(pts), axis=1)
        bad_n = ~np.all(np.isfinite(nrm), axis=1)
        if bad_p.any() or bad_n.any():
            c = int(np.flatnonzero(bad_p | bad_n)[0])
            what = "point" if bad_p[c] else "normal"
            raise InputError(f"contacts[{c}].{what}", "must contain finite numbers (no NaN or inf)")
        out = (bet < 0) | (bet >= len(names))
        if out.any():
            c, side = (int(v) for v in np.argwhere(out)[0])
            raise InputError(f"contacts[{c}].between[{side}]", "unknown grain index")
        nn = np.linalg.norm(nrm, axis=1)
        zero = nn <= 1e-12
        selfc = (bet[:, 0] == bet[:, 1]) & ~np.any(off, axis=1)
        if zero.any() or selfc.any():
            c = int(np.flatnonzero(zero | selfc)[0])
            if zero[c]:
                raise InputError(f"contacts[{c}].normal", "must not be the zero vector")
            raise InputError(
                f"contacts[{c}]", "a grain cannot touch itself in its own cell (offset 0)"
            )
        fr_raw = np.asarray(self.friction)
        if fr_raw.shape != (C,) or fr_raw.dtype != bool:
            raise InputError("contacts[].friction", f"must be {C} booleans")
        fr = fr_raw
        unit = nrm / nn[:, None]
        radii = _check_radii(self.radii, len(names))
        sids = _check_source_ids(self.source_ids, len(names))
        forces = _check_forces(self.forces, fr, unit)
        stiffness = _check_stiffness(self.stiffness, fr)
        if self.interaction is not None and not isinstance(self.interaction, Interaction):
            raise InputError("interaction", "must be an Interaction record")
        object.__setattr__(self, "lattice", _readonly(lat))
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "centers", _readonly(cen))
        object.__setattr__(self, "between", _readonly(bet))
        object.__setattr__(self, "offsets", _readonly(off))
        object.__setattr__(self, "points", _readonly(pts))
        object.__setattr__(self, "normals", _readonly(unit))
        object.__setattr__(self, "friction", _readonly(fr))
        object.__setattr__(self, "radii", None if radii is None else _readonly(radii))
        object.__setattr__(self, "source_ids", sids)
        object.__setattr__(self, "forces", None if forces is None else _readonly(forces))
        object.__setattr__(self, "stiffness", None if stiffness is None else _readonly(stiffness))
        object.__setattr__(self, "_index", seen)

    # ------------------------------------------------------------------ basics
    @property
    def dimension(self) -> int:
        """Space dimension d."""
        return int(self.lattice.shape[0])

    @property
    def n_grains(self) -> int:
        """Number of grains per cell, M."""
        return len(self.names)

    @property
    def n_contacts(self) -> int:
        """Number of contacts per cell, C."""
        return int(self.between.shape[0])

    @property
    def volume(self) -> float:
        """Cell volume (area in 2D)."""
        return float(abs(np.linalg.det(self.lattice)))

    @property
    def length_scale(self) -> float:
        """Characteristic length ``V**(1/d)`` used to non-dimensionalise torques."""
        return self.volume ** (1.0 / self.dimension)

    def index(self, name: str) -> int:
        """Index of the grain called ``name``."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"unknown grain {name!r}") from None

    # ----------------------------------------------------------- derived geometry
    @cached_property
    def translations(self) -> np.ndarray:
        """Cartesian cell translations ``R_n = n @ lattice`` of every contact, (C, d)."""
        return _readonly(self.offsets @ self.lattice)

    @cached_property
    def branch_vectors(self) -> np.ndarray:
        """Branch vectors ``l = x_h + R_n - x_g`` of every contact, (C, d)."""
        g, h = self.between[:, 0], self.between[:, 1]
        return _readonly(self.centers[h] + self.translations - self.centers[g])

    @cached_property
    def arms_g(self) -> np.ndarray:
        """Contact point relative to the centre of ``g``, (C, d)."""
        return _readonly(self.points - self.centers[self.between[:, 0]])

    @cached_property
    def arms_h(self) -> np.ndarray:
        """Contact point relative to the centre of ``h`` (in h's own cell), (C, d)."""
        return _readonly(self.points - self.translations - self.centers[self.between[:, 1]])

    @cached_property
    def unknowns_per_contact(self) -> np.ndarray:
        """d' of every contact: d for perfect friction, 1 for frictionless."""
        return _readonly(np.where(self.friction, self.dimension, 1).astype(np.int64))

    @cached_property
    def column_offsets(self) -> np.ndarray:
        """First column of each contact in the equilibrium matrix, length C + 1."""
        return _readonly(np.concatenate([[0], np.cumsum(self.unknowns_per_contact)]))

    @cached_property
    def is_sphere(self) -> np.ndarray:
        """Per grain: every contact frictionless with its normal line through the centre.

        Such grains (spheres, disks) have identically zero torque equations, which
        are dropped. The test uses ``GEOMETRY_RTOL * length_scale``.
        """
        tol = GEOMETRY_RTOL * self.length_scale
        sph = np.ones(self.n_grains, dtype=bool)
        n = self.normals
        for arms, col in ((self.arms_g, 0), (self.arms_h, 1)):
            mom = _cross_norm(arms, n)
            bad = self.friction | (mom > tol)
            np.logical_and.at(sph, self.between[:, col], ~bad)
        return _readonly(sph)

    @property
    def n_unknowns(self) -> int:
        """Contact-force unknowns per cell."""
        return int(self.column_offsets[-1])

    @property
    def torque_rows_per_grain(self) -> int:
        """(d^2 - d)/2: 1 in 2D, 3 in 3D."""
        d = self.dimension
        return d * (d - 1) // 2

    @property
    def n_equations(self) -> int:
        """Force and torque balance equations per cell that are not identically zero."""
        d = self.dimension
        return self.n_grains * d + int(np.count_nonzero(~self.is_sphere)) * (d * (d - 1) // 2)

    @property
    def coordination(self) -> float:
        """Mean number of contacts per grain (each contact counts for both grains)."""
        return 2.0 * self.n_contacts / self.n_grains

    @property
    def minimal_coordination(self) -> float:
        """z_m = (d^2 + d)/d' for the grains at hand (2d for frictionless spheres).

        For a mixture the value is the one that makes unknowns equal equations,
        ``2 * equations / (mean d' * M)``.
        """
        dprime = float(np.mean(self.unknowns_per_contact))
        return 2.0 * self.n_equations / (self.n_grains * dprime)

    @property
    def force_vectors(self) -> np.ndarray | None:
        """Measured force ``f`` that ``g`` exerts on ``h``, ``(C, d)``; None without forces.

        NaN rows for contacts without a measured force.
        """
        if self.forces is None:
            return None
        if self.forces.ndim == 1:
            return self.forces[:, None] * self.normals
        return self.forces

    @property
    def normal_forces(self) -> np.ndarray | None:
        """Measured normal force ``f . normal`` of every contact, ``(C,)``; None without forces.

        Positive when compressive (``g`` pushes ``h`` away).
        """
        if self.forces is None:
            return None
        if self.forces.ndim == 1:
            return self.forces
        return np.einsum("ij,ij->i", self.forces, self.normals)

    def _extras(self, **changes) -> dict:
        """The optional fields as keyword arguments, with ``changes`` applied."""
        out = {
            "radii": self.radii,
            "source_ids": self.source_ids,
            "forces": self.forces,
            "stiffness": self.stiffness,
            "interaction": self.interaction,
        }
        out.update(changes)
        return out

    # ------------------------------------------------------------ transformations
    def transformed(
        self,
        rotation: np.ndarray | None = None,
        shift: Sequence[float] | None = None,
        scale: float = 1.0,
    ) -> PeriodicArray:
        """A rigidly rotated, translated and uniformly scaled copy.

        Forces are kept. With ``scale = s`` the stiffnesses are divided by ``|s|``
        and the interaction's energy scale multiplied by ``|s|``, so that every
        contact's relative deformation ``f / (k r)`` (and the law's overlap
        ``1 - r / s``) is unchanged: the scaled copy is the same physical state in
        other units of length. Energies then scale as ``|s|``, elastic moduli as
        ``|s|**(1 - d)``.
        """
        d = self.dimension
        a = abs(float(scale))
        Q = np.eye(d) if rotation is None else np.asarray(rotation, dtype=float)
        s = np.zeros(d) if shift is None else np.asarray(shift, dtype=float)
        return PeriodicArray(
            lattice=scale * self.lattice @ Q.T,
            names=self.names,
            centers=scale * self.centers @ Q.T + s,
            between=self.between,
            offsets=self.offsets,
            points=scale * self.points @ Q.T + s,
            normals=self.normals @ Q.T,
            friction=self.friction,
            description=self.description,
            **self._extras(
                radii=None if self.radii is None else a * self.radii,
                stiffness=None if self.stiffness is None or a == 0 else self.stiffness / a,
                interaction=(
                    None if self.interaction is None or a == 0 else self.interaction.scaled(a)
                ),
                forces=(
                    self.forces
                    if self.forces is None or self.forces.ndim == 1
                    else self.forces @ Q.T
                ),
            ),
        )

    def with_basis(self, U: np.ndarray) -> PeriodicArray:
        """Same array described with the lattice basis ``U @ lattice`` (U unimodular)."""
        U = np.asarray(U)
        if U.shape != (self.dimension,) * 2 or round(abs(np.linalg.det(U))) != 1:
            raise InputError("basis", "must be a unimodular integer matrix")
        Uinv = np.rint(np.linalg.inv(U)).astype(np.int64)
        # R = n @ L = n @ Uinv @ (U @ L)
        return PeriodicArray(
            lattice=U @ self.lattice,
            names=self.names,
            centers=self.centers,
            between=self.between,
            offsets=self.offsets @ Uinv,
            points=self.points,
            normals=self.normals,
            friction=self.friction,
            description=self.description,
            **self._extras(),
        )

    def permuted(self, grain_perm: Sequence[int], contact_perm: Sequence[int]) -> PeriodicArray:
        """Relabel grains (new grain i is old ``grain_perm[i]``) and reorder contacts."""
        gp = np.asarray(grain_perm)
        cp = np.asarray(contact_perm)
        inv = np.empty_like(gp)
        inv[gp] = np.arange(len(gp))
        return PeriodicArray(
            lattice=self.lattice,
            names=tuple(self.names[i] for i in gp),
            centers=self.centers[gp],
            between=inv[self.between[cp]],
            offsets=self.offsets[cp],
            points=self.points[cp],
            normals=self.normals[cp],
            friction=self.friction[cp],
            description=self.description,
            **self._extras(
                radii=None if self.radii is None else self.radii[gp],
                source_ids=(
                    None if self.source_ids is None else tuple(self.source_ids[i] for i in gp)
                ),
                forces=None if self.forces is None else self.forces[cp],
                stiffness=None if self.stiffness is None else self.stiffness[cp],
            ),
        )

    def flipped(self, contacts: Sequence[int]) -> PeriodicArray:
        """Describe the given contacts from the other side: (g, h, n) -> (h, g, -n).

        The physical array is unchanged; the unknown of a flipped contact changes sign.
        """
        idx = np.asarray(contacts, dtype=np.int64)
        bet = self.between.copy()
        off = self.offsets.copy()
        pts = self.points.copy()
        nrm = self.normals.copy()
        bet[idx] = bet[idx][:, ::-1]
        pts[idx] = pts[idx] - self.translations[idx]
        off[idx] = -off[idx]
        nrm[idx] = -nrm[idx]
        forces = self.forces
        if forces is not None and forces.ndim == 2:
            # f is the force g exerts on h; described from h it is the force h exerts
            # on g, -f. A frictionless phi keeps its value: -phi * n = phi * (-n).
            forces = forces.copy()
            forces[idx] = -forces[idx]
        return PeriodicArray(
            self.lattice,
            self.names,
            self.centers,
            bet,
            off,
            pts,
            nrm,
            self.friction,
            self.description,
            **self._extras(forces=forces),
        )

    def supercell(self, S: np.ndarray) -> PeriodicArray:
        """The same physical array on the supercell with lattice ``S @ lattice``.

        ``S`` is a non-singular integer d x d matrix; the new cell holds
        ``|det S|`` copies of every grain and contact.
        """
        S = np.asarray(S, dtype=np.int64)
        d = self.dimension
        det = int(round(abs(np.linalg.det(S))))
        if S.shape != (d, d) or det == 0:
            raise InputError("supercell", "must be a non-singular integer matrix")
        check_supercell(self, S)  # the memory estimate, before anything is allocated
        new_lat = S @ self.lattice
        Sinv = np.linalg.inv(S.astype(float))
        # integer translations t (in old lattice coords) inside the supercell:
        # fractional coords of t in the new basis are t @ Sinv, in [0, 1).
        rng = [
            range(
                int(np.floor(min(0, S[:, i].min() * d))) - 1,
                int(np.ceil(max(0, S[:, i].max() * d))) + 2,
            )
            for i in range(d)
        ]
        grid = np.array(np.meshgrid(*rng, indexing="ij")).reshape(d, -1).T
        frac = grid @ Sinv
        inside = np.all((frac > -1e-9) & (frac < 1 - 1e-9), axis=1)
        ts = grid[inside]
        assert len(ts) == det
        lo = grid.min(axis=0)
        table = np.full(tuple(grid.max(axis=0) - lo + 1), -1, dtype=np.int64)
        table[tuple((ts - lo).T)] = np.arange(det)
        M = self.n_grains
        C = self.n_contacts
        names = tuple(f"{nm}@{','.join(map(str, t))}" for t in ts for nm in self.names)
        centers = (self.centers[None, :, :] + (ts @ self.lattice)[:, None, :]).reshape(-1, d)
        target = ts[:, None, :] + self.offsets[None, :, :]  # old-lattice cell of h
        cell = np.floor(target @ Sinv + 1e-9).astype(np.int64)  # supercell offset
        rem = target - cell @ S  # h's copy inside the supercell
        j = table[tuple((rem - lo).reshape(-1, d).T)].reshape(det, C)
        ti = np.arange(det)[:, None]
        bet = np.stack([ti * M + self.between[None, :, 0], j * M + self.between[None, :, 1]], -1)
        bet = bet.reshape(-1, 2)
        off = cell.reshape(-1, d)
        pts = (self.points[None, :, :] + (ts @ self.lattice)[:, None, :]).reshape(-1, d)
        nrm = np.tile(self.normals, (det, 1))
        fr = np.tile(self.friction, det)
        reps = (det,) + (1,) * (0 if self.forces is None else self.forces.ndim - 1)
        return PeriodicArray(
            new_lat,
            names,
            centers,
            bet,
            off,
            pts,
            nrm,
            fr,
            self.description,
            **self._extras(
                radii=None if self.radii is None else np.tile(self.radii, det),
                source_ids=None if self.source_ids is None else self.source_ids * det,
                forces=None if self.forces is None else np.tile(self.forces, reps),
                stiffness=None if self.stiffness is None else np.tile(self.stiffness, (det, 1)),
            ),
        )

    # ------------------------------------------------------------------ display
    def __repr__(self) -> str:
        d = self.dimension
        spheres = int(np.count_nonzero(self.is_sphere))
        rough = int(np.count_nonzero(self.friction))
        kinds = []
        if spheres:
            kinds.append(f"{spheres} sphere(s)" if d == 3 else f"{spheres} disk(s)")
        if rough:
            kinds.append(f"{rough} rough contact(s)")
        extra = f" ({', '.join(kinds)})" if kinds else ""
        forces = ", with forces" if self.forces is not None else ""
        desc = f": {self.description[:60]}" if self.description else ""
        return (
            f"<PeriodicArray {d}D, {self.n_grains} grains, {self.n_contacts} contacts{extra}, "
            f"z = {self.coordination:.4g} (z_m {self.minimal_coordination:.4g}), "
            f"{self.n_unknowns} unknowns / {self.n_equations} equations{forces}{desc}>"
        )

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Draw the contact network of the cell (2D), measured forces as line widths.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Draw here (default: a new figure, no pyplot state).
        **kwargs
            Passed to :func:`granstress.plot.arrays.plot_array` (``forces``, ``rays``,
            ``grains``, ``title``).

        Returns
        -------
        matplotlib.axes.Axes
        """
        # The plot layer sits above this one; it is looked up by name when drawing.
        import importlib

        return importlib.import_module("granstress.plot.arrays").plot_array(self, ax=ax, **kwargs)

    def _repr_png_(self) -> bytes | None:
        """The network picture of :meth:`plot`, for notebooks (2D arrays)."""
        if self.dimension != 2:
            return None
        import importlib

        return importlib.import_module("granstress.plot.arrays").png(self.plot())


def _cross_norm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if a.shape[1] == 2:
        return np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    return np.linalg.norm(np.cross(a, b), axis=1)


class ArrayBuilder:
    """Mutable builder for :class:`PeriodicArray` (add grains and contacts, then ``build``).

    Examples
    --------
    >>> b = ArrayBuilder([[1.0, 0.0], [0.0, 1.0]])
    >>> b.add_grain("A", [0.0, 0.0])
    >>> b.add_contact("A", "A", [1, 0], point=[0.5, 0.0], normal=[1.0, 0.0])
    >>> b.add_contact("A", "A", [0, 1], point=[0.0, 0.5], normal=[0.0, 1.0])
    >>> arr = b.build()
    >>> arr.n_unknowns, arr.n_equations
    (2, 2)
    """

    def __init__(self, lattice: Sequence[Sequence[float]], description: str = "") -> None:
        self.lattice = np.asarray(lattice, dtype=float)
        self.description = description
        self._names: list[str] = []
        self._centers: list[Sequence[float]] = []
        self._contacts: list[
            tuple[str, str, Sequence[int], Sequence[float], Sequence[float], bool]
        ] = []

    def add_grain(self, name: str, center: Sequence[float]) -> None:
        """Add a grain with its centre in cell 0."""
        self._names.append(name)
        self._centers.append(center)

    def add_contact(
        self,
        g: str,
        h: str,
        offset: Sequence[int],
        point: Sequence[float],
        normal: Sequence[float],
        friction: bool = False,
    ) -> None:
        """Add a contact between grain ``g`` (cell 0) and ``h`` (cell ``offset``)."""
        self._contacts.append((g, h, offset, point, normal, friction))

    def build(self) -> PeriodicArray:
        """Validate and freeze."""
        index = {n: i for i, n in enumerate(self._names)}
        bet = []
        for c, (g, h, *_rest) in enumerate(self._contacts):
            for side, nm in ((0, g), (1, h)):
                if nm not in index:
                    raise InputError(f"contacts[{c}].between[{side}]", f"unknown grain {nm!r}")
            bet.append((index[g], index[h]))
        d = self.lattice.shape[0] if self.lattice.ndim == 2 else 0
        C = len(self._contacts)
        return PeriodicArray(
            lattice=self.lattice,
            names=tuple(self._names),
            centers=np.asarray(self._centers, dtype=float).reshape(len(self._names), -1),
            between=np.asarray(bet, dtype=np.int64).reshape(C, 2),
            offsets=np.asarray([c[2] for c in self._contacts]).reshape(C, d),
            points=np.asarray([c[3] for c in self._contacts], dtype=float).reshape(C, -1),
            normals=np.asarray([c[4] for c in self._contacts], dtype=float).reshape(C, -1),
            friction=np.asarray([bool(c[5]) for c in self._contacts], dtype=bool).reshape(C),
            description=self.description,
        )
