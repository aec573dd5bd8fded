"""Finite slabs cut from a periodic array: geometry, boundary conditions, loads, assembly.

A slab is ``W`` cells along a layer vector ``L = I a_0 + J a_1`` (in 3D: ``W_1 x W_2``
cells along two layer vectors), periodic along the layers, and ``H`` layers of cells
stacked along the remaining vector ``M`` of a unimodular basis ``(L, M)``; the top is on
the side of ``L`` rotated by +90 degrees (3D: of ``L_1 x L_2``). Layers are numbered
from the top: layer 0 is the top layer, layer ``H - 1`` the bottom one.

Boundary conditions
-------------------
* Free top: contacts to grains above the slab are dropped.
* Fixed supports under the bottom layer: a contact whose other grain would lie below
  the slab keeps its unknown and carries the reaction; the support grain has no
  equations. ``floor="smooth"`` makes every support contact frictionless with its
  force along the floor normal (1 unknown); ``floor="rough"`` (default) keeps the
  contact as it is in the array.
* Sides: ``"periodic"`` (default); ``"walls"`` (2D): contacts crossing a side become
  wall reactions (the grain beyond has no equations); ``"free"`` (2D): contacts
  crossing a side are dropped.

Unknowns and equations
----------------------
Every contact of the slab is *owned* by the layer of its upper grain (for a contact
inside a layer, by the layer of its first grain). The unknowns of layer ``t`` are the
contacts it owns; its equations are the balance equations of its grains. Each layer
then involves its own unknowns and those of the layers above it (contacts reaching down
into it), never those below, so the slab system

    A x_t + sum_{s >= 1} B_s x_{t-s} + F_t = 0,    t = 0 .. H-1,

is block lower triangular with the same square diagonal block ``A`` on every layer
(translation invariance). With periodic sides, a slab at minimal coordination has
exactly ``W H`` times the per-cell counts: unknowns = equations.

Column order inside a layer: owner cell (row-major over the lateral cells), then the
owner cell's contact unknowns in the order of the periodic array. Row order: cell, then
the cell's balance equations (see :mod:`granstress.periodic.equilibrium`). The global order is
layer-major from the top.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from granstress.core.errors import InputError
from granstress.core.linalg import ext_gcd
from granstress.model.array import PeriodicArray
from granstress.periodic.equilibrium import EquilibriumOperator
from granstress.transmission.loads import Load, PointForce, UniformForce

SIDES = ("periodic", "walls", "free")
FLOORS = ("rough", "smooth")


# ------------------------------------------------------------------ layer basis
def layer_basis(array: PeriodicArray, layer: Sequence | None = None) -> np.ndarray:
    """Unimodular integer basis ``U`` whose rows are the layer vector(s) and ``M``.

    Parameters
    ----------
    array : PeriodicArray
        The periodic array (2D or 3D).
    layer : sequence, optional
        2D: ``(I, J)`` with ``gcd(I, J) = 1`` (default ``(1, 0)``). 3D: two integer
        3-vectors ``((I, J, K), (I', J', K'))`` spanning a primitive lattice plane
        (default ``((1, 0, 0), (0, 1, 0))``).

    Returns
    -------
    ndarray of int, shape (d, d)
        ``U`` with ``|det U| = 1``; ``U @ array.lattice`` has the layer vector(s) first
        and, last, the stacking vector ``M`` on the top side of the layers, reduced to be
        as close as possible to the layer normal.

    Raises
    ------
    InputError
        If the layer vector(s) are not primitive.
    """
    d = array.dimension
    lat = array.lattice
    if d == 2:
        lv = (1, 0) if layer is None else layer
        try:
            I, J = (int(v) for v in np.asarray(lv).reshape(-1))
        except (TypeError, ValueError):
            raise InputError("layer", "must be two integers I J") from None
        if np.any(np.asarray(lv, dtype=float).reshape(-1) != [I, J]):
            raise InputError("layer", "must be two integers I J")
        g, x, y = ext_gcd(I, J)
        if g != 1:
            raise InputError("layer", f"gcd(I, J) must be 1, got ({I}, {J})")
        U = np.array([[I, J], [-y, x]], dtype=np.int64)  # I x - J (-y) = 1
        L = U[0] @ lat
        up = np.array([-L[1], L[0]])
        if (U[1] @ lat) @ up < 0:
            U[1] = -U[1]
        M = U[1] @ lat
        m = int(round(float(M @ L) / float(L @ L)))
        U[1] -= m * U[0]
        return U
    lv = ((1, 0, 0), (0, 1, 0)) if layer is None else layer
    try:
        V = np.asarray(lv, dtype=float).reshape(2, 3)
    except ValueError:
        raise InputError("layer", "3D slabs need two integer 3-vectors (6 integers)") from None
    if np.any(V != np.round(V)):
        raise InputError("layer", "layer vectors must be integers")
    V = V.astype(np.int64)
    c = np.cross(V[0], V[1])
    g1, x0, y0 = ext_gcd(int(c[0]), int(c[1]))
    g, x1, y1 = ext_gcd(g1, int(c[2]))
    if g != 1:
        raise InputError(
            "layer",
            "the two layer vectors must span a primitive lattice plane (gcd of "
            f"their cross product {c.tolist()} must be 1)",
        )
    m = np.array([x0 * x1, y0 * x1, y1], dtype=np.int64)
    U = np.vstack([V, m])
    up = np.cross(V[0] @ lat, V[1] @ lat)
    if (U[2] @ lat) @ up < 0:
        U[2] = -U[2]
    P = np.vstack([V[0] @ lat, V[1] @ lat])
    coef, *_ = np.linalg.lstsq(P.T, U[2] @ lat, rcond=None)
    U[2] -= np.rint(coef).astype(np.int64) @ V
    return U


# ------------------------------------------------------------------ pattern
@dataclass(frozen=True)
class CellPattern:
    """The equilibrium matrix of one layer cell, relative to the owner cell.

    Entry ``e`` puts ``value[e]`` in row ``row[e]`` of the cell at lateral offset
    ``lat[e]`` and depth offset ``dep[e] >= 0`` (layers below) from the owner cell of the
    unknown, column ``col[e]`` of that owner cell.
    """

    row: np.ndarray
    col: np.ndarray  # column of the cell (periodic array numbering)
    comp: np.ndarray  # component of the contact's unknown (0 .. d'-1)
    lat: np.ndarray  # (E, n_lat) int
    dep: np.ndarray  # (E,) int >= 0
    value: np.ndarray
    entry_contact: np.ndarray  # contact of each entry
    entry_owner_end: np.ndarray  # True where the entry belongs to the owner grain

    @property
    def max_span(self) -> int:
        """Largest number of layers a contact reaches down (s_max)."""
        return int(self.dep.max()) if self.dep.size else 0


def _cell_pattern(cell: PeriodicArray, n_lat: int) -> tuple[CellPattern, dict]:
    """Pattern of the cell array (basis already (L..., M)) and per-contact geometry."""
    op = EquilibriumOperator(cell)
    b = op.cell_pattern  # COO pattern of one cell (row, col, value for both ends)
    off = cell.offsets
    nv = off[:, -1]
    nl = off[:, :n_lat]
    C = cell.n_contacts
    owner_is_h = nv > 0
    # offsets of the g and h ends relative to the owner cell (lateral, depth)
    g_lat = np.where(owner_is_h[:, None], -nl, 0)
    g_dep = np.where(owner_is_h, nv, 0)
    h_lat = np.where(owner_is_h[:, None], 0, nl)
    h_dep = np.where(owner_is_h, 0, -nv)
    ce = b.contact_of_entry
    rows = np.concatenate([b.rows_g, b.rows_h])
    cols = np.concatenate([b.cols, b.cols])
    vals = np.concatenate([b.vals_g, b.vals_h])
    con = np.concatenate([ce, ce])
    lat = np.concatenate([g_lat[ce], h_lat[ce]])
    dep = np.concatenate([g_dep[ce], h_dep[ce]])
    owner_end = np.concatenate([~owner_is_h[ce], owner_is_h[ce]])
    comp = cols - cell.column_offsets[con]
    keep = vals != 0.0
    pat = CellPattern(
        rows[keep],
        cols[keep],
        comp[keep],
        lat[keep].reshape(-1, n_lat),
        dep[keep],
        vals[keep],
        con[keep],
        owner_end[keep],
    )
    geo = {
        "owner_is_h": owner_is_h,
        "span": np.abs(nv),
        "g_lat": g_lat.reshape(C, n_lat),
        "g_dep": g_dep,
        "h_lat": h_lat.reshape(C, n_lat),
        "h_dep": h_dep,
    }
    return pat, geo


# ------------------------------------------------------------------ slab
@dataclass(frozen=True)
class LayerLayout:
    """Unknowns (contact instances) of one layer; the same for every layer.

    Attributes
    ----------
    contact : ndarray (n,)
        Contact index (in the periodic array) of every instance of the layer.
    owner : ndarray (n, n_lat)
        Lateral index of the owner cell (may lie outside ``[0, W)`` for wall contacts).
    first_col : ndarray (n + 1,)
        First column of every instance in the layer; the last entry is the number of
        columns of a layer.
    """

    contact: np.ndarray
    owner: np.ndarray
    first_col: np.ndarray

    @property
    def n_columns(self) -> int:
        """Unknowns per layer (before floor modifications)."""
        return int(self.first_col[-1])

    @property
    def n_instances(self) -> int:
        """Contacts per layer."""
        return len(self.contact)


@dataclass(eq=False)
class Slab:
    """A finite slab cut from a periodic array (see the module docstring).

    Use :func:`build_slab` to create one. Attributes are read-only by convention.

    Attributes
    ----------
    array : PeriodicArray
        The periodic array as given.
    cell : PeriodicArray
        The same array in the basis ``(L..., M)`` (``basis @ array.lattice``).
    basis : ndarray of int (d, d)
        The unimodular basis ``U``.
    width : tuple of int
        Cells along each layer vector.
    depth : int
        Number of layers ``H``.
    sides, floor : str
        Boundary conditions.
    """

    array: PeriodicArray
    cell: PeriodicArray
    basis: np.ndarray
    width: tuple[int, ...]
    depth: int
    sides: str = "periodic"
    floor: str = "rough"

    # ---------------------------------------------------------------- geometry
    @property
    def dimension(self) -> int:
        """Space dimension d."""
        return self.array.dimension

    @property
    def n_lat(self) -> int:
        """Number of lateral (layer) directions, d - 1."""
        return self.dimension - 1

    @property
    def layer_vectors(self) -> np.ndarray:
        """Cartesian layer vector(s), shape (d - 1, d)."""
        return self.cell.lattice[: self.n_lat]

    @property
    def layer_indices(self) -> np.ndarray:
        """Integer layer vector(s) in the basis of the array, shape (d - 1, d)."""
        return self.basis[: self.n_lat]

    @property
    def stack_vector(self) -> np.ndarray:
        """Cartesian stacking vector M (from one layer to the layer above it)."""
        return self.cell.lattice[-1]

    @cached_property
    def up(self) -> np.ndarray:
        """Unit normal of the layers pointing to the top (out of the slab)."""
        L = self.layer_vectors
        n = np.array([-L[0, 1], L[0, 0]]) if self.dimension == 2 else np.cross(L[0], L[1])
        return n / np.linalg.norm(n)

    @cached_property
    def lateral_axes(self) -> np.ndarray:
        """Orthonormal in-layer axes, shape (d - 1, d): ``L/|L|`` (3D: and ``up x L/|L|``)."""
        e1 = self.layer_vectors[0] / np.linalg.norm(self.layer_vectors[0])
        if self.dimension == 2:
            return e1[None, :]
        return np.vstack([e1, np.cross(self.up, e1)])

    @property
    def layer_spacing(self) -> float:
        """Distance between consecutive layers, ``M . up``."""
        return float(self.stack_vector @ self.up)

    @property
    def n_cells_layer(self) -> int:
        """Cells per layer, prod(width)."""
        return int(np.prod(self.width))

    @property
    def n_cells(self) -> int:
        """Cells of the slab."""
        return self.n_cells_layer * self.depth

    @property
    def n_grains(self) -> int:
        """Grains of the slab."""
        return self.n_cells * self.cell.n_grains

    @property
    def rows_per_cell(self) -> int:
        """Balance equations per cell."""
        return self.cell.n_equations

    @property
    def rows_per_layer(self) -> int:
        """Balance equations per layer."""
        return self.n_cells_layer * self.rows_per_cell

    def cell_origin(self, lateral: np.ndarray, layer: np.ndarray) -> np.ndarray:
        """Cartesian origin of cells: ``sum_k i_k L_k + (H - 1 - t) M``.

        Parameters
        ----------
        lateral : array_like of int, shape (..., d - 1)
        layer : array_like of int, shape (...)
        """
        lateral = np.asarray(lateral)
        layer = np.asarray(layer)
        return (
            lateral @ self.layer_vectors + (self.depth - 1 - layer)[..., None] * self.stack_vector
        )

    # ------------------------------------------------------------ pattern etc.
    @cached_property
    def _pattern_geo(self) -> tuple[CellPattern, dict]:
        return _cell_pattern(self.cell, self.n_lat)

    @property
    def pattern(self) -> CellPattern:
        """Equilibrium pattern of one cell relative to its owner cells."""
        return self._pattern_geo[0]

    @property
    def contact_geometry(self) -> dict:
        """Per contact: ``owner_is_h``, ``span`` (layers crossed), end offsets."""
        return self._pattern_geo[1]

    @property
    def max_span(self) -> int:
        """Largest number of layers crossed by one contact."""
        return int(self.contact_geometry["span"].max())

    @cached_property
    def layout(self) -> LayerLayout:
        """Contact instances (unknowns) of one layer."""
        geo = self.contact_geometry
        C = self.cell.n_contacts
        W = np.array(self.width)
        dp = self.cell.unknowns_per_contact
        if self.sides == "periodic":
            grid = np.stack(
                np.meshgrid(*[np.arange(w) for w in self.width], indexing="ij"), -1
            ).reshape(-1, self.n_lat)
            owner = np.repeat(grid, C, axis=0)
            contact = np.tile(np.arange(C), len(grid))
        else:
            pad = int(np.max(np.abs(self.cell.offsets[:, :-1]))) if C else 0
            rng = np.arange(-pad, int(W[0]) + pad)
            owner = np.repeat(rng[:, None], C, axis=0)
            contact = np.tile(np.arange(C), len(rng))
            gl = owner + geo["g_lat"][contact]
            hl = owner + geo["h_lat"][contact]
            gin = np.all((gl >= 0) & (gl < W), axis=1)
            hin = np.all((hl >= 0) & (hl < W), axis=1)
            keep = (gin | hin) if self.sides == "walls" else (gin & hin)
            owner, contact = owner[keep], contact[keep]
        first = np.concatenate([[0], np.cumsum(dp[contact])])
        return LayerLayout(contact, owner, first)

    @property
    def n_unknowns(self) -> int:
        """Unknowns of the whole slab (after floor modifications)."""
        return self.layout.n_columns * self.depth - len(self.floor_dropped_columns)

    @property
    def n_equations(self) -> int:
        """Balance equations of the whole slab."""
        return self.rows_per_layer * self.depth

    @property
    def is_square(self) -> bool:
        """Whether unknowns = equations."""
        return self.n_unknowns == self.n_equations

    def support_mask(self, layer: int) -> np.ndarray:
        """Instances of a layer that are support contacts (lower grain below the slab)."""
        span = self.contact_geometry["span"][self.layout.contact]
        return (span > 0) & (layer + span >= self.depth)

    # ------------------------------------------------------------- smooth floor
    @cached_property
    def floor_pattern(self) -> CellPattern | None:
        """Owner-end entries of the layer-crossing contacts made smooth-floor contacts.

        A support contact on a smooth floor pushes its upper grain along ``up`` (one
        unknown, component 0 of the contact); its torque enters the upper grain's torque
        rows when that grain has them (a sphere touches the floor below its centre).
        """
        if self.floor != "smooth":
            return None
        c = self.cell
        d = self.dimension
        ell = c.length_scale
        op = EquilibriumOperator(c)
        ts = op.torque_row_start
        geo = self.contact_geometry
        rows, vals, con = [], [], []
        for ci in np.flatnonzero(geo["span"] > 0):
            g, h = c.between[ci]
            if geo["owner_is_h"][ci]:
                o, arm = h, c.arms_h[ci]
            else:
                o, arm = g, c.arms_g[ci]
            # force on the owner grain per unit unknown: +up
            for comp in range(d):
                rows.append(o * d + comp)
                vals.append(self.up[comp])
                con.append(ci)
            if ts[o] >= 0:
                r = arm / ell
                tq = [r[0] * self.up[1] - r[1] * self.up[0]] if d == 2 else np.cross(r, self.up)
                for k, v in enumerate(np.atleast_1d(tq)):
                    rows.append(ts[o] + k)
                    vals.append(float(v))
                    con.append(ci)
        rows_a = np.array(rows, dtype=np.int64)
        vals_a = np.array(vals, dtype=float)
        con_a = np.array(con, dtype=np.int64)
        keep = vals_a != 0.0
        n = int(keep.sum())
        return CellPattern(
            rows_a[keep],
            c.column_offsets[con_a[keep]],
            np.zeros(n, dtype=np.int64),
            np.zeros((n, self.n_lat), dtype=np.int64),
            np.zeros(n, dtype=np.int64),
            vals_a[keep],
            con_a[keep],
            np.ones(n, dtype=bool),
        )

    @cached_property
    def floor_dropped_columns(self) -> np.ndarray:
        """Global columns removed by a smooth floor (extra components of rough supports)."""
        if self.floor != "smooth":
            return np.zeros(0, dtype=np.int64)
        lay = self.layout
        dp = self.cell.unknowns_per_contact[lay.contact]
        out = []
        for t in range(max(0, self.depth - self.max_span), self.depth):
            sup = self.support_mask(t) & (dp > 1)
            for comp in range(1, self.dimension):
                out.append(t * lay.n_columns + lay.first_col[:-1][sup] + comp)
        return np.sort(np.concatenate(out)) if out else np.zeros(0, dtype=np.int64)

    def column_directions(self, layer: int) -> np.ndarray:
        """Force per unit unknown of every column of a layer, shape (n_columns, d).

        For a frictionless contact the direction is its normal, for a rough one the
        Cartesian axes; smooth-floor supports push along ``up``. Layers without floor
        supports share one read-only array.
        """
        return self._floor_directions.get(layer, self._base_directions)

    def _directions(self, layer: int | None) -> np.ndarray:
        lay = self.layout
        c = self.cell
        d = self.dimension
        dp = c.unknowns_per_contact[lay.contact]
        inst = np.repeat(np.arange(lay.n_instances), dp)
        comp = np.arange(lay.n_columns) - lay.first_col[:-1][inst]
        con = lay.contact[inst]
        dirs = np.where(c.friction[con][:, None], np.eye(d)[comp % d], c.normals[con])
        if layer is not None:
            sup = self.support_mask(layer)[inst]
            sign = np.where(self.contact_geometry["owner_is_h"][con], 1.0, -1.0)
            fl = sign[:, None] * self.up[None, :]
            dirs = np.where(sup[:, None], np.where((comp == 0)[:, None], fl, 0.0), dirs)
        dirs.setflags(write=False)
        return dirs

    @cached_property
    def _base_directions(self) -> np.ndarray:
        return self._directions(None)

    @cached_property
    def _floor_directions(self) -> dict[int, np.ndarray]:
        """Column directions of the layers with smooth-floor supports, by layer."""
        if self.floor != "smooth":
            return {}
        return {
            t: self._directions(t) for t in range(max(0, self.depth - self.max_span), self.depth)
        }

    @cached_property
    def instance_geometry(self) -> dict[str, np.ndarray]:
        """Positions of the contact instances of layer 0 (subtract ``t * M`` for layer t).

        Returns
        -------
        dict
            ``point``, ``g_center``, ``h_center``, ``branch`` (n_inst, d); ``span``,
            ``owner_is_h`` (n_inst,); ``g_lat``, ``h_lat`` lateral cells (n_inst, d - 1),
            ``g_dep``, ``h_dep`` depth offsets of both ends from the owner layer and
            ``g``, ``h`` the grains (n_inst,).
        """
        c = self.cell
        lay = self.layout
        geo = self.contact_geometry
        con = lay.contact
        g_lat = lay.owner + geo["g_lat"][con]
        h_lat = lay.owner + geo["h_lat"][con]
        g_dep = geo["g_dep"][con]
        h_dep = geo["h_dep"][con]
        og = self.cell_origin(g_lat, g_dep)
        g = c.between[con, 0]
        h = c.between[con, 1]
        return {
            "point": og + c.points[con],
            "g_center": og + c.centers[g],
            "h_center": og + c.centers[h] + c.translations[con],
            "branch": c.branch_vectors[con],
            "span": geo["span"][con],
            "owner_is_h": geo["owner_is_h"][con],
            "g_lat": g_lat,
            "h_lat": h_lat,
            "g_dep": g_dep,
            "h_dep": h_dep,
            "g": g,
            "h": h,
        }

    # ------------------------------------------------------------------ loads
    def _check_cell(self, cell: Sequence[int] | int | None) -> tuple[int, ...]:
        if cell is None:
            return tuple(w // 2 for w in self.width)
        c = tuple(int(v) for v in np.atleast_1d(cell))
        if len(c) != self.n_lat:
            raise InputError("at", f"a cell of a {self.dimension}D slab has {self.n_lat} index")
        for v, w in zip(c, self.width, strict=True):
            if not 0 <= v < w:
                raise InputError("at", f"cell index {v} outside 0..{w - 1}")
        return c

    def _check_force(self, force: Sequence[float] | None, default: np.ndarray) -> tuple:
        f = default if force is None else np.asarray(force, dtype=float).reshape(-1)
        if f.shape != (self.dimension,) or not np.all(np.isfinite(f)):
            raise InputError("force", f"must be {self.dimension} finite numbers")
        return tuple(float(v) for v in f)

    def point_load(
        self,
        force: Sequence[float] | None = None,
        cell: Sequence[int] | int | None = None,
        layer: int = 0,
        grain: int | str = 0,
        torque: Sequence[float] | None = None,
    ) -> Load:
        """A point force on one grain.

        Parameters
        ----------
        force : sequence of float, optional
            Force vector; default a unit force perpendicular to the layers, into the slab.
        cell : int or sequence of int, optional
            Lateral cell; default the middle cell ``W // 2``.
        layer : int
            Layer from the top (default 0, the top layer).
        grain : int or str
            Grain of the cell (index or name); default the first grain.
        torque : sequence of float, optional
            External torque on the grain.
        """
        if not 0 <= int(layer) < self.depth:
            raise InputError("layer", f"must be in 0..{self.depth - 1}")
        gi = self.cell.index(grain) if isinstance(grain, str) else int(grain)
        if not 0 <= gi < self.cell.n_grains:
            raise InputError("grain", f"must be in 0..{self.cell.n_grains - 1}")
        tq = None
        if torque is not None:
            tq = tuple(float(v) for v in np.asarray(torque, dtype=float).reshape(-1))
            if len(tq) != self.cell.torque_rows_per_grain:
                raise InputError("torque", f"must have {self.cell.torque_rows_per_grain} values")
        p = PointForce(
            self._check_force(force, -self.up), self._check_cell(cell), int(layer), gi, tq
        )
        return Load((p,), (), "point")

    @cached_property
    def top_grain(self) -> int:
        """The grain of a cell highest along ``up`` (receives a distributed top load)."""
        return int(np.argmax(self.cell.centers @ self.up))

    def distributed_load(self, force: Sequence[float] | None = None) -> Load:
        """A uniform load on the top surface: ``force / prod(width)`` on the top grain of
        every cell of the top layer (``force`` is the total; default unit, downward)."""
        f = np.asarray(self._check_force(force, -self.up)) / self.n_cells_layer
        return Load((), (UniformForce(tuple(f), (self.top_grain,), (0,)),), "distributed")

    def gravity(self, weight: Sequence[float] | float | None = None) -> Load:
        """Self-weight: the same force on every grain of the slab.

        Parameters
        ----------
        weight : float or sequence of float, optional
            A number ``w`` gives ``-w * up`` per grain (default ``w = 1``); a vector is
            the force on each grain.
        """
        if weight is None or np.ndim(weight) == 0:
            w = 1.0 if weight is None else float(weight)
            f = self._check_force(None, -w * self.up)
        else:
            f = self._check_force(weight, -self.up)
        return Load((), (UniformForce(f, tuple(range(self.cell.n_grains)), None),), "gravity")

    def point_rows(self, p: PointForce) -> tuple[int, int, np.ndarray, np.ndarray]:
        """(layer, flat lateral cell, row indices, values) of a point force."""
        c = self.cell
        d = self.dimension
        if len(p.force) != d:
            raise InputError("force", f"must have {d} components")
        cell = self._check_cell(p.cell)
        if not 0 <= p.layer < self.depth:
            raise InputError("layer", f"must be in 0..{self.depth - 1}")
        flat = int(np.ravel_multi_index(cell, self.width))
        rows = list(range(p.grain * d, p.grain * d + d))
        vals = list(p.force)
        if p.torque is not None:
            ts = EquilibriumOperator(c).torque_row_start[p.grain]
            if ts >= 0:
                rows += list(range(ts, ts + c.torque_rows_per_grain))
                vals += [v / c.length_scale for v in p.torque]
        return p.layer, flat, np.array(rows), np.array(vals, dtype=float)

    def uniform_rows(self, u: UniformForce) -> np.ndarray:
        """Row vector (per cell) of a uniform term."""
        d = self.dimension
        v = np.zeros(self.rows_per_cell)
        for g in u.grains:
            v[g * d : g * d + d] += np.asarray(u.force, dtype=float)
        return v

    def load_array(self, load: Load, layers: Sequence[int] | None = None) -> np.ndarray:
        """Dense right-hand side ``F`` of a load, shape (H, prod(width), rows per cell),
        or only for the given layers (len(layers), prod(width), rows per cell)."""
        lay = np.arange(self.depth) if layers is None else np.asarray(layers, dtype=int)
        pos = {int(t): i for i, t in enumerate(lay)}
        F = np.zeros((len(lay), self.n_cells_layer, self.rows_per_cell))
        for u in load.uniform:
            ul = range(self.depth) if u.layers is None else u.layers
            idx = [pos[int(t)] for t in ul if int(t) in pos]
            if idx:
                F[idx] += self.uniform_rows(u)
        for p in load.points:
            t, flat, rows, vals = self.point_rows(p)
            if t in pos:
                F[pos[t], flat, rows] += vals
        return F

    def load_total(self, load: Load) -> np.ndarray:
        """Total external force of a load (d,)."""
        tot = np.zeros(self.dimension)
        for u in load.uniform:
            n_layers = self.depth if u.layers is None else len(u.layers)
            tot += np.asarray(u.force) * len(u.grains) * self.n_cells_layer * n_layers
        for p in load.points:
            tot += np.asarray(p.force)
        return tot

    def load_max(self, load: Load) -> float:
        """Largest force component of any term of a load (the scale of the residual)."""
        vals = [float(np.max(np.abs(p.force))) for p in load.points]
        vals += [float(np.max(np.abs(u.force))) for u in load.uniform]
        return max(vals) if vals else 0.0

    def load_vector(self, load: Load) -> np.ndarray:
        """``F`` flattened in the global row order."""
        return self.load_array(load).reshape(-1)

    # ------------------------------------------------------------------ assembly
    def layer_entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """COO entries of one layer's unknowns: (row in layer, column, depth offset, value).

        The row is in the layer ``dep`` below the owner layer; entries of grains outside
        the slab laterally (walls) are left out, entries of support grains are kept here
        and dropped by the depth test at assembly.

        Returns
        -------
        row, col, dep : ndarray of int, shape (E,)
        value : ndarray, shape (E,)
        """
        return self._layer_entries

    @cached_property
    def _layer_entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self._entries_for(self.pattern, np.ones(self.layout.n_instances, bool))

    def _entries_for(self, pat: CellPattern, inst_mask: np.ndarray):
        lay = self.layout
        W = np.array(self.width)
        E = self.rows_per_cell
        # instances x pattern entries of their contact
        order = np.argsort(pat.entry_contact, kind="stable")
        counts = np.bincount(pat.entry_contact, minlength=self.cell.n_contacts)
        starts = np.concatenate([[0], np.cumsum(counts)])
        inst = np.flatnonzero(inst_mask)
        con = lay.contact[inst]
        n_e = counts[con]
        inst_rep = np.repeat(inst, n_e)
        # index of each entry in the pattern
        offs = np.arange(int(n_e.sum())) - np.repeat(np.cumsum(n_e) - n_e, n_e)
        e = order[np.repeat(starts[con], n_e) + offs]
        cell_lat = lay.owner[inst_rep] + pat.lat[e]
        if self.sides == "periodic":
            cell_lat = np.mod(cell_lat, W)
            ok = np.ones(len(e), dtype=bool)
        else:
            ok = np.all((cell_lat >= 0) & (cell_lat < W), axis=1)
        flat = np.ravel_multi_index(tuple(np.clip(cell_lat, 0, W - 1).T), self.width)
        row = flat * E + pat.row[e]
        col = lay.first_col[:-1][inst_rep] + pat.comp[e]
        return row[ok], col[ok], pat.dep[e][ok], pat.value[e][ok]

    def floor_entries(self, layer: int):
        """Entries of the support instances of ``layer`` with a smooth floor."""
        sup = self.support_mask(layer)
        r, c, dep, v = self._entries_for(self.floor_pattern, sup)
        return r, c, dep, v

    def matrix(self, depth: int | None = None) -> sp.csr_array:
        """The sparse equilibrium matrix of the slab (or of its top ``depth`` layers when
        the slab has that depth), rows and columns in the global order.

        The matrix is assembled in one vectorised pass: the COO pattern of one layer is
        replicated over the layers with index arithmetic.
        """
        H = self.depth if depth is None else int(depth)
        sub = self if H == self.depth else _with_depth(self, H)
        r, c, dep, v = sub.layer_entries()
        R, Cn = sub.rows_per_layer, sub.layout.n_columns
        t = np.arange(H)[:, None]
        rows = (t + dep[None, :]) * R + r[None, :]
        cols = t * Cn + c[None, :]
        keep = (t + dep[None, :]) < H
        vals = np.broadcast_to(v, rows.shape)
        rows, cols, vals = rows[keep], cols[keep], vals[keep]
        if sub.floor == "smooth":
            # replace the support instances' entries by floor entries
            lay = sub.layout
            dp = sub.cell.unknowns_per_contact[lay.contact]
            ext_r, ext_c, ext_v = [rows], [cols], [vals]
            drop_cols = []
            for tt in range(max(0, H - sub.max_span), H):
                sup = sub.support_mask(tt)
                inst_cols = (
                    np.concatenate(
                        [lay.first_col[i] + np.arange(dp[i]) for i in np.flatnonzero(sup)]
                    )
                    if sup.any()
                    else np.zeros(0, np.int64)
                )
                drop_cols.append(tt * Cn + inst_cols)
                fr, fc, fdep, fv = sub.floor_entries(tt)
                ok = tt + fdep < H
                ext_r.append((tt + fdep[ok]) * R + fr[ok])
                ext_c.append(tt * Cn + fc[ok])
                ext_v.append(fv[ok])
            drop = np.concatenate(drop_cols)
            m0 = ~np.isin(cols, drop)
            ext_r[0], ext_c[0], ext_v[0] = rows[m0], cols[m0], vals[m0]
            rows, cols, vals = (np.concatenate(x) for x in (ext_r, ext_c, ext_v))
        n_cols = H * Cn
        A = sp.coo_array((vals, (rows, cols)), shape=(H * R, n_cols)).tocsr()
        A.sum_duplicates()
        dropped = sub.floor_dropped_columns
        if len(dropped):
            keepc = np.setdiff1d(np.arange(n_cols), dropped)
            A = A[:, keepc]
        return A

    def expand(self, x_reduced: np.ndarray) -> np.ndarray:
        """Solution of :meth:`matrix` (columns without smooth-floor drops) as the full
        layer-major vector with zeros in the dropped columns, shape (..., H * n_columns)."""
        dropped = self.floor_dropped_columns
        n = self.depth * self.layout.n_columns
        if not len(dropped):
            return x_reduced
        keepc = np.setdiff1d(np.arange(n), dropped)
        out = np.zeros(x_reduced.shape[:-1] + (n,))
        out[..., keepc] = x_reduced
        return out

    # --------------------------------------------------------------- describe
    def describe(self) -> dict:
        """JSON-ready geometry summary."""
        return {
            "dimension": self.dimension,
            "width": list(self.width),
            "depth": self.depth,
            "layer": self.layer_indices.tolist()
            if self.n_lat > 1
            else self.layer_indices[0].tolist(),
            "stack": self.basis[-1].tolist(),
            "layer_vectors": self.layer_vectors.tolist(),
            "up": self.up.tolist(),
            "layer_spacing": self.layer_spacing,
            "sides": self.sides,
            "floor": self.floor,
            "cells": self.n_cells,
            "grains": self.n_grains,
            "unknowns": self.n_unknowns,
            "equations": self.n_equations,
            "square": self.is_square,
            "max_span": self.max_span,
        }


def _with_depth(slab: Slab, depth: int) -> Slab:
    return Slab(slab.array, slab.cell, slab.basis, slab.width, depth, slab.sides, slab.floor)


def build_slab(
    array: PeriodicArray,
    width: int | Sequence[int],
    depth: int,
    layer: Sequence | None = None,
    sides: str = "periodic",
    floor: str = "rough",
) -> Slab:
    """Cut a finite slab from a periodic array.

    Parameters
    ----------
    array : PeriodicArray
        The periodic array (2D or 3D).
    width : int or sequence of int
        Cells along the layer vector (3D: one number for both layer vectors, or two).
    depth : int
        Number of layers ``H`` (>= 1).
    layer : sequence, optional
        Layer vector(s) in lattice coordinates, see :func:`layer_basis`.
    sides : {"periodic", "walls", "free"}
        Lateral boundary condition (walls and free sides: 2D only).
    floor : {"rough", "smooth"}
        Support contacts as in the array, or frictionless along the floor normal.

    Returns
    -------
    Slab

    Raises
    ------
    InputError
        On a bad size, layer vector or boundary condition, or when a width is too small
        for the contacts to be distinct.
    """
    d = array.dimension
    n_lat = d - 1
    w = np.atleast_1d(np.asarray(width))
    if w.size == 1:
        w = np.repeat(w, n_lat)
    if w.size != n_lat or np.any(w != np.round(w)) or np.any(w < 1):
        raise InputError("width", f"must be {n_lat} positive integer(s)")
    try:
        H = int(depth)
    except (TypeError, ValueError):
        raise InputError("depth", "must be a positive integer") from None
    if H != depth or H < 1:
        raise InputError("depth", "must be a positive integer")
    if sides not in SIDES:
        raise InputError("sides", f"must be one of {', '.join(SIDES)}")
    if floor not in FLOORS:
        raise InputError("floor", f"must be one of {', '.join(FLOORS)}")
    if sides != "periodic" and d != 2:
        raise InputError("sides", "walls and free sides are implemented for 2D slabs only")
    U = layer_basis(array, layer)
    cell = array.with_basis(U)
    width_t = tuple(int(v) for v in w)
    off = cell.offsets
    if sides == "periodic":
        # a contact must not join a grain to itself or to another copy of the same contact
        for k, wk in enumerate(width_t):
            span = int(np.max(np.abs(off[:, k])))
            if 2 * span >= wk:
                raise InputError(
                    "width",
                    f"must exceed {2 * span} cells along layer vector {k + 1} "
                    "(contacts would wrap onto themselves)",
                )
    slab = Slab(array, cell, U, width_t, H, sides, floor)
    if floor == "smooth" and slab.max_span > 1:
        raise InputError("floor", "a smooth floor needs contacts between adjacent layers only")
    return slab
